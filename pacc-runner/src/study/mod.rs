//! The study at scale: a matrix of runs from one study file, executed in parallel and
//! resumably, sharded across machines, merged, tabulated and drawn.
//!
//! - [`spec`]: the study file and its expansion into scenarios ([`Study`]);
//! - [`grid`]: the `[impedance]` grid, the arm's stiffness and damping as a factor;
//! - [`folder`]: the output folder's layout and each run's state ([`StudyFolder`]);
//! - [`shard`]: deterministic slices of the run list ([`Shard`]);
//! - [`sweep`](mod@sweep): worker threads, resume, failure capture ([`sweep()`]);
//! - [`tables`]: `runs.csv` and `table.csv`;
//! - [`presets`]: `presets.csv`, the presets' arm facts a grid study's report marks on its maps;
//! - [`merge`](mod@merge): combining shard folders ([`merge()`]);
//! - [`report`](mod@report): figures and `report.md` ([`report()`]);
//! - [`envelope`]: push-recovery envelopes, the largest push survived per direction.
//!
//! The user documentation is `docs/study.md`.
//!
//! ```
//! use pacc_runner::study::{Shard, Study};
//! let study = Study::from_toml_str(
//!     "name = \"s\"\ngaits = [\"bdc\", \"cc\"]\npayloads_kg = [0, 5]\nrepetitions = 3\n",
//!     "s.toml",
//! )
//! .unwrap();
//! assert_eq!(study.runs().len(), 2 * 2 * 2 * 3);
//! let shard = Shard::parse("2/4").unwrap();
//! let mine = (0..study.runs().len()).filter(|k| shard.contains(*k)).count();
//! assert_eq!(mine, 6);
//! ```

pub mod csv;
pub mod envelope;
pub mod error;
pub mod folder;
pub mod grid;
pub mod merge;
pub mod presets;
pub mod report;
pub mod shard;
pub mod spec;
pub mod sweep;
pub mod tables;

pub use error::StudyError;
pub use folder::{RunState, StudyFolder};
pub use grid::{GridKind, GridPoint, ImpedanceGrid};
pub use merge::{merge, MergeReport};
pub use report::{report, ReportOutput};
pub use shard::Shard;
pub use spec::{ArmLevel, Condition, Study, StudyRun, StudySpec};
pub use sweep::{
    default_episode, plan, sweep, sweep_with, EpisodeFn, PlannedRun, RunEvent, RunResult,
    SweepOptions, SweepPlan, SweepReport,
};
