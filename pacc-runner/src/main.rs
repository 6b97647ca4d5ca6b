//! `pacc-runner`: run one closed-loop episode from a scenario file.
//!
//! ```text
//! pacc-runner scenarios/cdc_2kg.toml [--out DIR] [--duration S] [--seed N] [--no-mcap]
//! ```

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use pacc_runner::episode::{resolve_scene, run_episode, EpisodeOptions};
use pacc_runner::scenario::Scenario;
use pacc_runner::summary::{Outcome, RunSummary};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// Runs one episode of the quadruped carrying a payload through the passive arm, headless, and
/// writes `summary.json` and `run.mcap` into `<out>/<scenario name>/`.
#[derive(Parser, Debug)]
#[command(name = "pacc-runner", version, about)]
struct Cli {
    /// Scenario file (TOML; every key is documented in the README).
    scenario: PathBuf,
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
}

fn load(cli: &Cli) -> Result<Scenario, String> {
    let mut s = Scenario::from_file(&cli.scenario).map_err(|e| e.to_string())?;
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
        let v = i64::try_from(seed).map_err(|_| format!("--seed {seed}: must be < 2^63"))?;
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
    let scene = resolve_scene(&s.sim.scene);
    if !scene.exists() {
        return Err(format!(
            "{}: `sim.scene`: file {} not found",
            cli.scenario.display(),
            scene.display()
        ));
    }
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
        f(s.mean_forward_velocity_mps, 4),
        s.scenario.command.forward_mps
    );
    println!(
        "attitude       max |roll| {} rad, max |pitch| {} rad",
        f(s.max_abs_roll_rad, 4),
        f(s.max_abs_pitch_rad, 4)
    );
    let m = &s.metrics;
    let rms = m.rms_q_rad.map_or("n/a".into(), |q| {
        format!("{:.4} {:.4} {:.4}", q[0], q[1], q[2])
    });
    println!("arm RMS q1..3  {rms} rad, A13 {} rad", f(m.a13_rad, 4));
    println!(
        "hook |f_xy|    RMS {} N, peak {} N",
        f(m.ee_force_xy_rms_n, 3),
        f(m.ee_force_xy_peak_n, 3)
    );
    println!(
        "ZMP margin     mean {} m, min {} m, <0.04 m {} %, <0 {} %",
        f(m.zmp_margin_mean_m, 4),
        f(m.zmp_margin_min_m, 4),
        f(m.pct_time_margin_below_0_04, 2),
        f(m.pct_time_margin_below_0, 2)
    );
    println!(
        "MPC            {} solves, median {} us, p99 {} us, {} failures",
        s.mpc_solves,
        f(s.mpc_solve_us_median, 0),
        f(s.mpc_solve_us_p99, 0),
        s.mpc_failures
    );
    println!("files          {}", dir.display());
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let scenario = match load(&cli) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let run_dir = scenario.output.dir.join(&scenario.name);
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
        },
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    match result {
        Ok(summary) => {
            print_summary(&summary, &run_dir);
            if summary.outcome == Outcome::Completed {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
