//! `pacc-runner`: run one closed-loop episode from a scenario file, or a whole study.
//!
//! ```text
//! pacc-runner scenarios/cdc_2kg.toml [--out DIR] [--duration S] [--seed N] [--no-mcap]
//!     [--live [--live-port P] [--realtime-factor F]]
//! pacc-runner sweep scenarios/study.toml [--out DIR] [--jobs N] [--shard I/N] [--dry-run]
//! pacc-runner merge DIR... --out DIR
//! pacc-runner report DIR
//! pacc-runner render RUN_DIR --out run.mp4 [--from S] [--to S] [--width PX] [--height PX]
//!     [--fps N] [--beside OTHER_RUN_DIR] [--still T]
//! ```
//!
//! Exit codes (README, "Exit codes and files on disk"): 0 = every run completed (or the command
//! succeeded), 1 = a run ended early or failed, 2 = the input or the output folder is wrong or
//! taken by another writer (nothing is written), 3 = a file could not be written (the message
//! names it and the OS error), 130 / 143 = stopped by SIGINT / SIGTERM (files finished).

mod cli_help;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use pacc_runner::study::{self, RunResult, Shard, Study, SweepOptions};
use pacc_sim::episode::{check_scene_file, resolve_scene, run_episode, EpisodeOptions};
use pacc_sim::output::files::check_real_dir;
use pacc_sim::output::{stop, FolderLock};
use pacc_sim::scenario::Scenario;
use pacc_sim::summary::{Outcome, RunSummary};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit code: the input or the output folder is wrong, or another process writes into it.
const EXIT_REFUSED: u8 = 2;
/// Exit code: an output file could not be written.
const EXIT_WRITE_FAILED: u8 = 3;

/// `println!` that survives a closed stdout (`pacc-runner sweep ... | head -1`): the line is
/// dropped instead of panicking, and the work goes on to its end (tables written, exit code
/// unchanged). Defined before any use, it replaces the standard macro in this file.
macro_rules! println {
    ($($arg:tt)*) => {
        console::line(console::Stream::Stdout, format_args!($($arg)*))
    };
}

/// `eprintln!` that survives a closed stderr, as `println!` above.
macro_rules! eprintln {
    ($($arg:tt)*) => {
        console::line(console::Stream::Stderr, format_args!($($arg)*))
    };
}

/// Terminal output that never panics on a closed pipe.
mod console {
    use std::io::Write;

    /// Where a line goes.
    pub enum Stream {
        Stdout,
        Stderr,
    }

    /// Prints `error: <e>` on stderr as one line: control characters that a hostile file or
    /// path brings along are escaped, and a message longer than 2000 characters is cut.
    pub fn error(e: &dyn std::fmt::Display) {
        let text = pacc_sim::scenario::printable(&e.to_string(), 2000);
        line(Stream::Stderr, format_args!("error: {text}"));
    }

    /// Writes one line; a failed write (reader gone: `EPIPE`) is ignored, so the process goes
    /// on and ends quietly.
    pub fn line(stream: Stream, args: std::fmt::Arguments<'_>) {
        let _ = match stream {
            Stream::Stdout => writeln!(std::io::stdout().lock(), "{args}"),
            Stream::Stderr => writeln!(std::io::stderr().lock(), "{args}"),
        };
    }
}

/// A path as printed: control characters (a hostile folder name) escaped.
fn shown(path: &std::path::Path) -> String {
    pacc_sim::scenario::printable(&path.display().to_string(), 1000)
}

/// Runs one episode of the quadruped carrying a payload through the passive arm, headless, and
/// writes `summary.json` and `run.mcap` into `<out>/<scenario name>/`; or runs, merges and
/// reports a study (see the subcommands).
#[derive(Parser, Debug)]
#[command(
    name = "pacc-runner",
    version,
    about,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = cli_help::RUN_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Option<StudyCommand>,
    /// Scenario file (TOML; every key is documented in the README).
    #[arg(required = true)]
    scenario: Option<PathBuf>,
    /// Output folder (overrides `output.dir`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Simulated duration in s (overrides `duration_s`).
    #[arg(long)]
    duration: Option<f64>,
    /// Seed of noise and initial perturbations (overrides `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Do not write the MCAP log.
    #[arg(long)]
    no_mcap: bool,
    #[command(flatten)]
    live: LiveArgs,
}

/// Live view options of the single-run form.
#[derive(clap::Args, Debug)]
struct LiveArgs {
    /// Serve the run live to Foxglove (WebSocket on 127.0.0.1) while it goes, paced to real
    /// time; the MCAP log is written as well unless --no-mcap.
    #[arg(long)]
    live: bool,
    /// Port of the live view on 127.0.0.1 (0: any free port, printed at the start).
    #[arg(long, default_value_t = 8765, requires = "live")]
    live_port: u16,
    /// Simulated seconds per wall-clock second in the live view, in (0, 100].
    #[arg(long, default_value_t = 1.0, requires = "live")]
    realtime_factor: f64,
}

impl LiveArgs {
    /// The episode's live options, checked; `None` without `--live`.
    fn options(&self) -> Result<Option<pacc_sim::log::LiveOptions>, String> {
        if !self.live {
            return Ok(None);
        }
        let options = pacc_sim::log::LiveOptions {
            port: self.live_port,
            realtime_factor: self.realtime_factor,
        };
        options
            .validate()
            .map_err(|_| {
                format!(
                    "--realtime-factor {}: must be a number in (0, 100]",
                    self.realtime_factor
                )
            })
            .map(|()| Some(options))
    }
}

/// Study commands (documented in docs/study.md).
#[derive(Subcommand, Debug)]
enum StudyCommand {
    /// Run a study's matrix in parallel, resumably: finished runs are skipped.
    #[command(after_help = cli_help::SWEEP_HELP)]
    Sweep {
        /// Study file (TOML).
        study: PathBuf,
        /// Output folder [default: out/<study name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads, >= 1 [default: the available cores].
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        jobs: Option<u32>,
        /// Run only slice I of N (1-based, round-robin over the run list); inside a Slurm
        /// job array SLURM_ARRAY_TASK_ID/COUNT are used when this is absent.
        #[arg(long)]
        shard: Option<String>,
        /// List the shard's runs, their seeds and what the output folder already holds;
        /// run and write nothing.
        #[arg(long)]
        dry_run: bool,
    },
    /// Combine the output folders of one study's shards into one folder.
    #[command(after_help = cli_help::MERGE_HELP)]
    Merge {
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Target folder (new, empty, or holding the same study).
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw the figures and write report.md into DIR/report/.
    #[command(after_help = cli_help::REPORT_HELP)]
    Report {
        /// Study output folder.
        dir: PathBuf,
    },
    /// Draw a run's log into a video (.mp4, .gif) or a still (.png): the robot in a side and
    /// a top view, the support polygon, the ZMP and the hook force, the time and the ZMP
    /// margin on each frame; two runs side by side with --beside.
    #[command(after_help = cli_help::RENDER_HELP)]
    Render(RenderArgs),
}

/// The arguments of `render`.
#[derive(clap::Args, Debug)]
struct RenderArgs {
    /// A run's output folder (holding run.mcap), or the .mcap file itself.
    run: PathBuf,
    /// Output file: .mp4 (H.264) or .gif by its extension; .png with --still.
    #[arg(long)]
    out: PathBuf,
    /// Start of the window, simulation time in s [default: the log's start].
    #[arg(long, value_name = "S", conflicts_with = "still")]
    from: Option<f64>,
    /// End of the window, simulation time in s [default: the log's end].
    #[arg(long, value_name = "S", conflicts_with = "still")]
    to: Option<f64>,
    /// Frame width in pixels, in [160, 7680] (even for .mp4).
    #[arg(long, value_name = "PX", default_value_t = 1280)]
    width: u32,
    /// Frame height in pixels, in [160, 7680] (even for .mp4).
    #[arg(long, value_name = "PX", default_value_t = 720)]
    height: u32,
    /// Frames per simulated second, in [1, 120] (the video plays at real time).
    #[arg(long, value_name = "N", default_value_t = 30, conflicts_with = "still")]
    fps: u32,
    /// A second run drawn beside the first (right half), at the same scale and times.
    #[arg(long, value_name = "OTHER_RUN_DIR")]
    beside: Option<PathBuf>,
    /// Draw one frame at this simulation time (s) into a .png instead of a video (no ffmpeg).
    #[arg(long, value_name = "T")]
    still: Option<f64>,
}

/// The arguments of the single-run form.
struct RunArgs<'a> {
    scenario: &'a PathBuf,
    out: &'a Option<PathBuf>,
    duration: Option<f64>,
    seed: Option<u64>,
    no_mcap: bool,
    live: &'a LiveArgs,
}

fn load(cli: &RunArgs) -> Result<Scenario, String> {
    let mut s = Scenario::from_file(cli.scenario).map_err(|e| e.to_string())?;
    let mut text = s.to_toml();
    // Command-line overrides go through the same validation as the file.
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| e.to_string())?;
    if let Some(d) = cli.duration {
        table.insert("duration_s".into(), toml::Value::Float(d));
        // A shortened run keeps a transient of at most half its length.
        if d.is_finite() && d > 0.0 && s.transient_s >= d {
            let t = 0.5 * d;
            eprintln!(
                "note: transient_s lowered from {} s to {t} s for --duration {d}",
                s.transient_s
            );
            table.insert("transient_s".into(), toml::Value::Float(t));
        }
    }
    if let Some(seed) = cli.seed {
        let v = i64::try_from(seed)
            .map_err(|_| format!("--seed: {}", pacc_sim::scenario::seed_range_message(seed)))?;
        table.insert("seed".into(), toml::Value::Integer(v));
    }
    if cli.duration.is_some() || cli.seed.is_some() {
        text = toml::to_string(&table).map_err(|e| e.to_string())?;
        let label = format!("{} (with command-line overrides)", cli.scenario.display());
        s = Scenario::from_toml_str(&text, &label).map_err(|e| e.to_string())?;
    }
    if let Some(out) = &cli.out {
        s.output.dir = out.clone();
    }
    if cli.no_mcap {
        s.output.mcap = false;
    }
    check_scene_file(&resolve_scene(&s.sim.scene))
        .map_err(|why| format!("{}: `sim.scene`: {why}", cli.scenario.display()))?;
    Ok(s)
}

fn print_summary(s: &RunSummary, dir: &std::path::Path) {
    let f =
        |v: Option<f64>, digits: usize| v.map_or("n/a".to_string(), |x| format!("{x:.digits$}"));
    println!("run            {}", s.name);
    println!("outcome        {} {}", s.outcome.as_str(), s.outcome_detail);
    println!(
        "time           {:.2} s simulated in {:.2} s ({:.1}x real time)",
        s.sim_time_s,
        s.wall_time_s,
        s.sim_time_s / s.wall_time_s.max(1e-9)
    );
    println!(
        "velocity       {} m/s forward (command {:.3})",
        f(s.locomotion.mean_forward_velocity_mps, 4),
        s.scenario.command.forward_mps
    );
    println!(
        "attitude       max |roll| {} rad, max |pitch| {} rad",
        f(s.locomotion.max_abs_roll_rad, 4),
        f(s.locomotion.max_abs_pitch_rad, 4)
    );
    let m = &s.metrics;
    let rms = m.rms_q_rad.map_or("n/a".into(), |q| {
        format!("{:.4} {:.4} {:.4}", q[0], q[1], q[2])
    });
    println!("arm RMS q1..3  {rms} rad, A13 {} rad", f(m.a13_rad, 4));
    println!(
        "hook |f_xy|    RMS {} N, peak {} N",
        f(m.hook_force_xy_rms_n, 3),
        f(m.hook_force_xy_peak_n, 3)
    );
    println!(
        "ZMP margin     mean {} m, min {} m, <0.04 m {} %, <0 {} %",
        f(m.zmp_margin_mean_m, 4),
        f(m.zmp_margin_min_m, 4),
        f(m.pct_time_margin_near_boundary, 2),
        f(m.pct_time_margin_violation, 2)
    );
    println!(
        "MPC            {} solves, median {} us, p99 {} us, {} failures",
        s.mpc_solves,
        f(s.mpc_solve_us_median, 0),
        f(s.mpc_solve_us_p99, 0),
        s.mpc_failures
    );
    println!("files          {}", shown(dir));
    if s.scenario.output.mcap && s.output_error.is_none() {
        let log = shown(&dir.join(pacc_sim::output::files::LOG_FILE));
        println!(
            "next           open {log} in Foxglove (Open local file), then Layouts > Import \
             from file > assets/foxglove_layout.json; or check it: bash scripts/check-mcap.sh {log}"
        );
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match &cli.command {
        Some(command) => study_main(command),
        None => {
            let args = RunArgs {
                scenario: cli.scenario.as_ref().expect("clap requires the scenario"),
                out: &cli.out,
                duration: cli.duration,
                seed: cli.seed,
                no_mcap: cli.no_mcap,
                live: &cli.live,
            };
            run_main(&args)
        }
    }
}

/// Makes SIGINT / SIGTERM stop runs cleanly (the commands that run episodes call this; `merge`
/// and `report` keep the default: a signal ends them at once, their files are written
/// atomically).
fn install_stop_handlers() {
    if let Err(e) = stop::install_handlers() {
        eprintln!("warning: SIGINT / SIGTERM will not stop runs cleanly: {e}");
    }
}

/// Locks the run folder `<out>/<name>` (created when missing) for this process. A run folder
/// of a study folder (`<study>/runs/<name>`) belongs to the study: the study folder is locked
/// whole as well, so a single run and a sweep, `merge` or `report` of that study exclude each
/// other. A folder holding a study run's `failure.txt` is refused (`sweep` reruns it).
fn lock_run_dir(run_dir: &std::path::Path) -> Result<Vec<FolderLock>, (u8, String)> {
    use pacc_sim::output::LockError;
    study::folder::check_is_folder(run_dir).map_err(|e| (EXIT_REFUSED, e.to_string()))?;
    check_real_dir(run_dir)
        .map_err(|why| (EXIT_REFUSED, format!("{}: {why}", run_dir.display())))?;
    let code = |e: LockError| match e {
        LockError::Held { .. } | LockError::Link { .. } => (EXIT_REFUSED, e.to_string()),
        LockError::Io { .. } => (EXIT_WRITE_FAILED, e.to_string()),
    };
    let mut locks = Vec::new();
    if let Some(study_dir) = study::folder::enclosing_study(run_dir) {
        locks.push(FolderLock::whole(&study_dir).map_err(code)?);
    }
    let failure = run_dir.join(pacc_sim::output::files::FAILURE_FILE);
    if std::fs::symlink_metadata(&failure).is_ok() {
        return Err((
            EXIT_REFUSED,
            format!(
                "{}: holds the failure record of a study run; a single run does not replace \
                 it, nothing was changed: rerun it with `pacc-runner sweep` or choose another \
                 output folder",
                run_dir.display()
            ),
        ));
    }
    locks.push(FolderLock::whole(run_dir).map_err(code)?);
    Ok(locks)
}

/// The exit code of a finished single run: a write error first, then a stop signal, then
/// the outcome.
fn run_exit_code(summary: &RunSummary) -> ExitCode {
    if summary.output_error.is_some() {
        return ExitCode::from(EXIT_WRITE_FAILED);
    }
    if let Some(signal) = stop::requested() {
        return ExitCode::from(signal.exit_code());
    }
    if summary.outcome == Outcome::Completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn run_main(cli: &RunArgs) -> ExitCode {
    install_stop_handlers();
    let (scenario, live) = match load(cli).and_then(|s| Ok((s, cli.live.options()?))) {
        Ok(loaded) => loaded,
        Err(e) => {
            console::error(&e);
            return ExitCode::from(EXIT_REFUSED);
        }
    };
    let run_dir = scenario.output.dir.join(&scenario.name);
    let _lock = match lock_run_dir(&run_dir) {
        Ok(lock) => lock,
        Err((code, e)) => {
            console::error(&e);
            return ExitCode::from(code);
        }
    };
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new((scenario.duration_s * 1000.0) as u64);
        b.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {elapsed_precise} eta {eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b.set_message(scenario.name.clone());
        Some(b)
    } else {
        None
    };
    let mut progress = |t: f64, _total: f64| {
        if let Some(b) = &bar {
            b.set_position((t * 1000.0) as u64);
        }
    };
    let result = run_episode(
        &scenario,
        EpisodeOptions {
            scene: resolve_scene(&scenario.sim.scene),
            run_dir: Some(run_dir.clone()),
            progress: Some(&mut progress),
            live,
        },
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    match result {
        Ok(summary) => {
            print_summary(&summary, &run_dir);
            if let Some(e) = &summary.output_error {
                console::error(&e);
            }
            run_exit_code(&summary)
        }
        Err(e) => {
            console::error(&e);
            ExitCode::from(if e.is_output() {
                EXIT_WRITE_FAILED
            } else {
                EXIT_REFUSED
            })
        }
    }
}

fn study_main(command: &StudyCommand) -> ExitCode {
    let result = match command {
        StudyCommand::Sweep {
            study,
            out,
            jobs,
            shard,
            dry_run,
        } => {
            if *dry_run {
                dry_run_main(study, out.as_ref(), shard.as_deref())
            } else {
                sweep_main(study, out.as_ref(), *jobs, shard.as_deref())
            }
        }
        StudyCommand::Merge { dirs, out } => merge_main(dirs, out),
        StudyCommand::Report { dir } => report_main(dir),
        StudyCommand::Render(args) => return render_main(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            console::error(&e);
            ExitCode::from(match e {
                study::StudyError::Io { .. } => EXIT_WRITE_FAILED,
                _ => EXIT_REFUSED,
            })
        }
    }
}

/// The shard: `--shard I/N`, else the Slurm array task, else every run.
fn shard_of(shard: Option<&str>) -> Result<Shard, study::StudyError> {
    match shard {
        Some(text) => Shard::parse(text),
        None => Ok(Shard::from_slurm_env()?.unwrap_or(Shard::ALL)),
    }
}

/// The output folder: `--out`, else `out/<study name>`.
fn out_of(study: &Study, out: Option<&PathBuf>) -> PathBuf {
    out.cloned()
        .unwrap_or_else(|| PathBuf::from("out").join(&study.spec.name))
}

/// `sweep --dry-run`: list the runs, touch nothing.
fn dry_run_main(
    path: &std::path::Path,
    out: Option<&PathBuf>,
    shard: Option<&str>,
) -> Result<ExitCode, study::StudyError> {
    let study = Study::from_file(path)?;
    let out = out_of(&study, out);
    let planned = study::plan(&study, &out, shard_of(shard)?)?;
    cli_help::print_dry_run(&study, &out, &planned);
    Ok(ExitCode::SUCCESS)
}

fn sweep_main(
    path: &std::path::Path,
    out: Option<&PathBuf>,
    jobs: Option<u32>,
    shard: Option<&str>,
) -> Result<ExitCode, study::StudyError> {
    install_stop_handlers();
    let study = Study::from_file(path)?;
    if let Some(run) = study.runs().first() {
        check_scene_file(&resolve_scene(&run.scenario.sim.scene)).map_err(|why| {
            study::StudyError::File {
                file: path.display().to_string(),
                key: "base.sim.scene".into(),
                message: why.to_string(),
            }
        })?;
    }
    let shard = shard_of(shard)?;
    let jobs = jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let out = out_of(&study, out);
    if study.spec.push_envelope.is_some() {
        return envelope_main(&study, &out, jobs, shard);
    }
    let bar: Option<ProgressBar> = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template(
                "[{bar:40}] {pos}/{len} runs, {elapsed_precise} elapsed, eta {eta} {msg}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b
    });
    let mut failures = 0usize;
    let mut on_plan = |plan: &study::SweepPlan| {
        println!(
            "sweep {:?} into {}: {} runs in the matrix, {} in shard {shard}, {} already finished \
             (skipped), {} to run on {jobs} worker(s)",
            study.spec.name,
            shown(&out),
            plan.matrix_runs,
            plan.shard_runs,
            plan.skipped,
            plan.to_run
        );
        if let Some(b) = &bar {
            b.set_length(plan.to_run as u64);
            b.set_message("failures: 0");
        }
    };
    let mut on_run = |ev: &study::RunEvent| {
        let what = match &ev.result {
            RunResult::Finished(o) => o.as_str().to_string(),
            RunResult::Failed(why) | RunResult::OutputError(why) => format!("failed: {why}"),
        };
        let completed = matches!(ev.result, RunResult::Finished(Outcome::Completed));
        if !completed {
            failures += 1;
        }
        match &bar {
            Some(b) => {
                if !completed {
                    b.println(format!("{}: {what}", ev.name));
                }
                b.set_message(format!("failures: {failures}"));
                b.inc(1);
            }
            None => println!(
                "[{}/{}] {} {what} ({:.1} s)",
                ev.done, ev.total, ev.name, ev.wall_time_s
            ),
        }
    };
    let report = study::sweep(
        &study,
        &out,
        SweepOptions { jobs, shard },
        &mut on_plan,
        &mut on_run,
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let report = report?;
    println!(
        "ran {} of {} runs in {:.1} s: {} completed, {} ended early, {} failed; tables {} and {}",
        report.plan.to_run - report.not_started,
        report.plan.to_run,
        report.wall_time_s,
        report.completed,
        report.ended_early.len(),
        report.failed.len(),
        shown(&out.join("runs.csv")),
        shown(&out.join("table.csv"))
    );
    for (name, o) in &report.ended_early {
        println!("  ended early: {name} ({})", o.as_str());
    }
    for (name, why) in &report.failed {
        println!("  failed: {name} ({why})");
    }
    println!(
        "next: pacc-runner report {}   (figures and report.md in {})",
        shown(&out),
        shown(&out.join("report"))
    );
    Ok(sweep_exit_code(&report))
}

/// A `[push_envelope]` study: a bisection per condition and direction (not sharded).
fn envelope_main(
    study: &Study,
    out: &std::path::Path,
    jobs: usize,
    shard: Shard,
) -> Result<ExitCode, study::StudyError> {
    use study::envelope::{sweep_envelope, ENVELOPE_FILE};
    if shard != Shard::parse("1/1")? {
        return Err(study::StudyError::Shard {
            value: shard.to_string(),
            message: "a [push_envelope] study is not sharded; run it whole (the bisections \
                      resume from the runs already in the folder)"
                .into(),
        });
    }
    let spec = study
        .spec
        .push_envelope
        .as_ref()
        .expect("an envelope study");
    println!(
        "envelope {:?} into {}: {} condition(s) x {} directions, up to {} probes each, on {jobs} \
         worker(s)",
        study.spec.name,
        shown(out),
        study.runs().len(),
        spec.directions,
        spec.max_probes()
    );
    let mut on_point = |p: &study::envelope::EnvelopePoint, done: usize, total: usize| {
        let failed = p
            .failed_n
            .map_or("none up to the maximum".into(), |f| format!("{f} N"));
        println!(
            "[{done}/{total}] {} at {:.0} deg: survived {} N, failed {failed} ({} probes){}",
            p.run.scenario.name,
            p.direction_deg,
            p.survived_n,
            p.probes,
            if p.problems.is_empty() {
                String::new()
            } else {
                format!("; {}", p.problems.join("; "))
            }
        );
    };
    let report = sweep_envelope(study, out, jobs, &study::default_episode, &mut on_point)?;
    println!("table {}", shown(&out.join(ENVELOPE_FILE)));
    println!(
        "next: pacc-runner report {}   (polar plots and report.md in {})",
        shown(out),
        shown(&out.join("report"))
    );
    if let Some(signal) = pacc_sim::output::stop::requested() {
        println!(
            "stopped by {}: run the same command again to resume",
            signal.name()
        );
        return Ok(ExitCode::from(signal.exit_code()));
    }
    if report.points.iter().all(|p| p.problems.is_empty()) {
        Ok(ExitCode::SUCCESS)
    } else {
        Ok(ExitCode::from(1))
    }
}

/// The exit code of a sweep: a write error first, then a stop signal, then the runs' outcomes.
fn sweep_exit_code(report: &study::SweepReport) -> ExitCode {
    if !report.output_errors.is_empty() {
        return ExitCode::from(EXIT_WRITE_FAILED);
    }
    if let Some(signal) = report.stopped_by {
        println!(
            "stopped by {}: {} run(s) interrupted, {} not started; run the same command again \
             to resume",
            signal.name(),
            report.interrupted.len(),
            report.not_started
        );
        return ExitCode::from(signal.exit_code());
    }
    if report.all_completed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn merge_main(dirs: &[PathBuf], out: &std::path::Path) -> Result<ExitCode, study::StudyError> {
    let r = study::merge(dirs, out)?;
    println!(
        "merged {} folder(s) into {}: {} runs copied, {} already there, {} without a summary",
        dirs.len(),
        shown(out),
        r.copied,
        r.already_present,
        r.not_finished.len()
    );
    for name in &r.not_finished {
        println!("  not finished: {name}");
    }
    println!("next: pacc-runner report {}", shown(out));
    Ok(ExitCode::SUCCESS)
}

fn report_main(dir: &std::path::Path) -> Result<ExitCode, study::StudyError> {
    let r = study::report(dir)?;
    println!(
        "report written to {} ({} files)",
        shown(&r.dir),
        r.files.len()
    );
    if let Some(why) = &r.time_series_missing {
        println!("  time-series figure not drawn: {why}");
    }
    if let Some(why) = &r.presets_missing {
        eprintln!("note: the presets are not marked on the grid maps: {why}");
    }
    for (name, state) in &r.not_completed {
        println!("  not completed: {name}: {state}");
    }
    if !r.unreadable.is_empty() || r.completed == 0 {
        eprintln!(
            "error: {} of {} runs completed, {} summaries damaged: the report shows no result \
             for them",
            r.completed,
            r.completed + r.not_completed.len(),
            r.unreadable.len()
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn render_main(args: &RenderArgs) -> ExitCode {
    use pacc_runner::render::{render_still, render_video, RenderError, VideoOptions};
    let mut runs = vec![args.run.as_path()];
    if let Some(other) = &args.beside {
        runs.push(other.as_path());
    }
    let result = match args.still {
        Some(t) => render_still(&runs, t, &args.out, (args.width, args.height)),
        None => {
            let options = VideoOptions {
                from_s: args.from,
                to_s: args.to,
                width_px: args.width,
                height_px: args.height,
                fps: args.fps,
            };
            let bar = std::io::stderr().is_terminal().then(|| {
                let b = ProgressBar::new(0);
                b.set_style(
                    ProgressStyle::with_template("frames [{bar:40}] {pos}/{len} eta {eta}")
                        .expect("valid template")
                        .progress_chars("=> "),
                );
                b
            });
            let mut progress = |done: usize, total: usize| {
                if let Some(b) = &bar {
                    b.set_length(total as u64);
                    b.set_position(done as u64);
                }
            };
            let r = render_video(&runs, &args.out, &options, &mut progress);
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            r
        }
    };
    match result {
        Ok(r) => {
            println!(
                "{}: {} frame(s), {}x{} px, t = {:.3}..{:.3} s",
                shown(&r.path),
                r.frames,
                r.size_px.0,
                r.size_px.1,
                r.window_s.0,
                r.window_s.1
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            console::error(&e);
            ExitCode::from(match e {
                RenderError::Output { .. } => EXIT_WRITE_FAILED,
                RenderError::Refused(_) | RenderError::FfmpegMissing { .. } => EXIT_REFUSED,
            })
        }
    }
}
