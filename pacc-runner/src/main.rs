fn main() {
    eprintln!("pacc-runner: not yet implemented");
    std::process::exit(2);
}
