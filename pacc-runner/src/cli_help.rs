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

Study commands: pacc-runner sweep|merge|report --help; videos of runs: pacc-runner render --help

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

/// Shown after `pacc-runner render --help`.
pub const RENDER_HELP: &str = "\
Each frame: the run's name, the time and the ZMP margin (orange below 0.04 m, red below 0);
a side view (x-z, the robot seen from its right, walking to the right) and a top view (x-y)
that follow the trunk, with the support polygon (blue), the ZMP (red) and the hook force
(purple arrow from the hook: 1 cm/N in the side view, its horizontal part 5 cm/N in the top
view). Videos play at real time: round((to - from) * fps) frames.

Examples:
  # A 10 s window of a run, 1280x720 at 30 fps
  pacc-runner render out/cdc_2kg --from 10 --to 20 --out cdc_2kg.mp4
  # Damped against underdamped arm, side by side, as a small GIF
  pacc-runner render out/study/runs/cc_5kg_D_pacc_r0 --beside out/study/runs/cc_5kg_UD_pacc_r0 \\
    --from 20 --to 26 --width 960 --height 540 --fps 15 --out cc_5kg_D_vs_UD.gif
  # One frame at t = 20 s as a PNG (no ffmpeg needed)
  pacc-runner render out/cdc_2kg/run.mcap --still 20 --out cdc_2kg.png

Videos are encoded by the system's ffmpeg (Debian: apt-get install --no-install-recommends
ffmpeg; scripts/setup.sh installs it). ffmpeg writes a hidden .<name>.partial beside the
output, renamed into place once it has finished: a failure leaves nothing under that name.

Environment:
  PACC_FFMPEG       the ffmpeg program [default: ffmpeg on the PATH]
  PACC_REPORT_FONT  a .ttf/.otf file for the text [default: the first found of DejaVu Sans,
                    Liberation Sans, FreeSans (Linux), Arial (macOS)]

Exit codes: 0 done; 2 refused, nothing written (unknown extension, odd MP4 size, a window
outside the log's time range, a log without the needed channels, ffmpeg missing); 3 the
file could not be written (ffmpeg failed, full disk).";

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
