//! Generates the raw MuJoCo bindings with bindgen and links `libmujoco.so`.
//!
//! Search order for the header folder (the one holding `mujoco/mujoco.h`) and the library folder:
//! `MUJOCO_INCLUDE_DIR` / `MUJOCO_LIB_DIR`, then `MUJOCO_DIR/include` / `MUJOCO_DIR/lib`, then the
//! Debian locations `/usr/include` and `/usr/lib/x86_64-linux-gnu` (plus `/usr/lib`, `/usr/local`).
//! Debian ships no pkg-config file for MuJoCo, so none is consulted.

use std::env;
use std::path::{Path, PathBuf};

const INSTALL_HINT: &str = "install the Debian packages `libmujoco-dev libclang-dev` \
     (apt-get install libmujoco-dev libclang-dev) or point MUJOCO_DIR \
     (or MUJOCO_INCLUDE_DIR and MUJOCO_LIB_DIR) at a MuJoCo 2.2.2 installation";

fn candidates(var_dir: &str, sub: &str, defaults: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(dir) = env::var_os(var_dir) {
        out.push(PathBuf::from(dir));
        return out;
    }
    if let Some(root) = env::var_os("MUJOCO_DIR") {
        out.push(Path::new(&root).join(sub));
        return out;
    }
    out.extend(defaults.iter().map(PathBuf::from));
    out
}

fn find_dir(dirs: &[PathBuf], file: &str) -> Option<PathBuf> {
    dirs.iter().find(|d| d.join(file).is_file()).cloned()
}

fn main() {
    for var in ["MUJOCO_DIR", "MUJOCO_INCLUDE_DIR", "MUJOCO_LIB_DIR"] {
        println!("cargo:rerun-if-env-changed={var}");
    }
    println!("cargo:rerun-if-changed=build.rs");

    let include_dirs = candidates(
        "MUJOCO_INCLUDE_DIR",
        "include",
        &["/usr/include", "/usr/local/include"],
    );
    let lib_dirs = candidates(
        "MUJOCO_LIB_DIR",
        "lib",
        &[
            "/usr/lib/x86_64-linux-gnu",
            "/usr/lib/aarch64-linux-gnu",
            "/usr/lib",
            "/usr/local/lib",
        ],
    );

    let Some(include_dir) = find_dir(&include_dirs, "mujoco/mujoco.h") else {
        panic!("MuJoCo header mujoco/mujoco.h not found in {include_dirs:?}: {INSTALL_HINT}.");
    };
    let Some(lib_dir) = find_dir(&lib_dirs, "libmujoco.so") else {
        panic!("MuJoCo library libmujoco.so not found in {lib_dirs:?}: {INSTALL_HINT}.");
    };

    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=mujoco");
    println!("cargo:include={}", include_dir.display());
    let header = include_dir.join("mujoco/mujoco.h");
    println!("cargo:rerun-if-changed={}", header.display());

    // Generate code for the workspace's minimum Rust version (rust-version = 1.75).
    let rust_target = bindgen::RustTarget::stable(75, 0).expect("1.75 is a known Rust target");
    let builder = bindgen::Builder::default()
        .rust_target(rust_target)
        .header(header.to_string_lossy())
        .clang_arg(format!("-I{}", include_dir.display()))
        .allowlist_function("mj_.*|mju_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*|mju_user_.*")
        .rustified_enum("mjt.*")
        .derive_default(true)
        .layout_tests(true);
    // bindgen panics when libclang cannot be loaded: turn that into the one-sentence hint.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let generated = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| builder.generate()));
    std::panic::set_hook(default_hook);
    let bindings = match generated {
        Ok(Ok(bindings)) => bindings,
        Ok(Err(e)) => panic!(
            "bindgen could not process {} ({e}): {INSTALL_HINT}.",
            header.display()
        ),
        Err(_) => panic!("bindgen could not load libclang: {INSTALL_HINT}."),
    };
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("bindings.rs"))
        .expect("writing bindings.rs into OUT_DIR");
}
