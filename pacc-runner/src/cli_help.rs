//! The command line's examples and environment variables (shown after each `--help`), and the
//! listing printed by `sweep --dry-run`.

use pacc_runner::study::{PlannedRun, RunState, Study};
use std::path::Path;

/// Shown after `pacc-runner --help`.
pub const RUN_HELP: &str = "\
Examples:
  # The default scenario: 60 s cross-diagonal crawl, 2 kg, damped arm, into out/cdc_2kg/
  pacc-runner scenarios/cdc_2kg.toml
  # 5 s with another seed, into /tmp/runs/cdc_2kg/, without the MCAP log
  pacc-runner scenarios/cdc_2kg.toml --duration 5 --seed 3 --out /tmp/runs --no-mcap
  # Watch it walk in Foxglove (Open connection > Foxglove WebSocket > ws://127.0.0.1:8765)
  pacc-runner scenarios/trot_2kg.toml --live
  # Live at half speed on another port
  pacc-runner scenarios/cdc_2kg.toml --live --live-port 9000 --realtime-factor 0.5

Study commands: pacc-runner sweep|merge|report --help

Exit codes (the same for every command; README, \"Exit codes and files on disk\"):
  0        completed (sweep: every run of the plan; merge, report, --dry-run: done)
  1        a run ended early (fell, diverged, payload on the floor, controller error);
           sweep: a run ended early or failed; report: a summary damaged or no run completed
  2        refused before anything ran: a wrong input file, scene or setting, an output
           folder that holds something else or has a symbolic link below --out, a port in
           use, or another process writing the folder (nothing is written)
  3        a file could not be written (full disk, read-only, no permission): the message
           names the path and the OS error
  130/143  stopped by SIGINT / SIGTERM (files finished; sweep: run again to resume)

Environment: none read by a single run (see `sweep --help` and `report --help`).";

/// Shown after `pacc-runner sweep --help`.
pub const SWEEP_HELP: &str = "\
Examples:
  # The 96-run study on 2 threads; re-run the same command to resume after an interruption
  pacc-runner sweep scenarios/study.toml --out out/study --jobs 2
  # What would run: every run of the shard with its seed and what the folder already holds
  pacc-runner sweep scenarios/study.toml --out out/study --dry-run
  # Slice 2 of 4 (round-robin over the run list), e.g. on a second machine
  pacc-runner sweep scenarios/study.toml --out out/study_2 --shard 2/4

Environment:
  SLURM_ARRAY_TASK_ID     inside a Slurm job array and without --shard: this task's id
  SLURM_ARRAY_TASK_COUNT  the array's number of tasks (the shard count)
  SLURM_ARRAY_TASK_MIN    the array's first id (default 0), so --array=0-3 and 1-4 both work;
                          the shard is ID - MIN of COUNT. Set by Slurm, not by hand.

Exit codes: 0 done, 1 a run ended early or failed, 2 refused before anything ran (input,
output folder, lock), 3 a file could not be written, 130/143 SIGINT/SIGTERM (`pacc-runner
--help` lists them in full).";

/// Shown after `pacc-runner merge --help`.
pub const MERGE_HELP: &str = "\
Examples:
  # Four shard folders of one study into one folder, then its report
  pacc-runner merge out/study_1 out/study_2 out/study_3 out/study_4 --out out/study
  pacc-runner report out/study

Environment: none.

Exit codes: 0 done, 1 a run ended early or failed, 2 refused before anything ran (input,
output folder, lock), 3 a file could not be written, 130/143 SIGINT/SIGTERM (`pacc-runner
--help` lists them in full).";

/// Shown after `pacc-runner report --help`.
pub const REPORT_HELP: &str = "\
Examples:
  # Figures (SVG and PNG) and report.md into out/study/report/
  pacc-runner report out/study
  # With a given TrueType font
  PACC_REPORT_FONT=/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf \\
    pacc-runner report out/study

Environment:
  PACC_REPORT_FONT  a .ttf/.otf file for the figures' text [default: the first found of
                    DejaVu Sans, Liberation Sans, FreeSans (Linux), Arial (macOS)]

Exit codes: 0 done, 1 a run ended early or failed, 2 refused before anything ran (input,
output folder, lock), 3 a file could not be written, 130/143 SIGINT/SIGTERM (`pacc-runner
--help` lists them in full).";

/// One line a run: matrix position, name, seed, state; then a count per state.
pub fn print_dry_run(study: &Study, out: &Path, planned: &[PlannedRun<'_>]) {
    println!(
        "sweep {:?} into {} (dry run, nothing is run or written): {} of {} runs in this shard",
        study.spec.name,
        pacc_sim::scenario::printable(&out.display().to_string(), 1000),
        planned.len(),
        study.runs().len()
    );
    let width = planned
        .iter()
        .map(|p| p.run.scenario.name.len())
        .max()
        .unwrap_or(3)
        .max(3);
    println!("{:>4}  {:<width$}  {:>20}  state", "#", "run", "seed");
    let (mut finished, mut failed, mut missing) = (0, 0, 0);
    for p in planned {
        let state = match &p.state {
            RunState::Finished(s) => {
                finished += 1;
                format!("finished ({})", s.outcome.as_str())
            }
            RunState::Failed(why) => {
                failed += 1;
                format!("failed, to rerun ({why})")
            }
            RunState::Interrupted(why) => {
                failed += 1;
                format!("interrupted, to rerun ({why})")
            }
            RunState::Unreadable(why) => {
                failed += 1;
                format!("damaged summary, to rerun ({why})")
            }
            RunState::Missing => {
                missing += 1;
                "to run".to_string()
            }
        };
        println!(
            "{:>4}  {:<width$}  {:>20}  {state}",
            p.index + 1,
            p.run.scenario.name,
            p.run.scenario.seed
        );
    }
    println!(
        "{finished} finished (skipped), {} to run ({failed} failed before, {missing} never run)",
        failed + missing
    );
}
