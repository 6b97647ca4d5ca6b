//! MCAP run log: the time series of one episode, readable by any MCAP tool and viewable in
//! Foxglove with a 3D view of the robot, arm, payload, support polygon and ZMP.
//!
//! The logger takes plain data only ([`LogFrame`], filled by the episode loop from the
//! simulator and the controller's public outputs) and knows nothing of either.
//!
//! # File layout
//! - Metadata records `scenario` (`name`, `toml`, `seed`) and `software` (`name`, `version`),
//!   written at the start of the data section.
//! - Channels, all JSON messages with a JSON Schema, log time = publish time = simulation time
//!   (ns): see [`Topic`] for the list (`/tf` and `/scene` use Foxglove's well-known schemas
//!   `foxglove.FrameTransforms` and `foxglove.SceneUpdate`; the others are `pacc.*`).
//!   Non-finite numbers are written as `null`.
//! - Chunks compressed with zstd (bundled C library, no system dependency), indexed, with a
//!   summary, so that the file can be read by time ranges.
//!
//! # Rates and size
//! [`LogOptions`] decimates by frame count; with one frame per 2 ms tick the defaults write
//! the scalar channels at 250 Hz, `/tf` and `/scene` at 50 Hz and `/mpc` at every solve.
//! Measured on a synthetic 60 s walk (30 000 frames, MPC every 5th frame; the ignored test
//! `measure_size_of_a_60_s_run` in `tests/mcap_log.rs`), file size and time to write it:
//!
//! | scalar rate | scene rate | compression | size    | write time |
//! |-------------|------------|-------------|---------|------------|
//! | 500 Hz      | 500 Hz     | zstd        | 34.3 MB | 1.6 s      |
//! | 500 Hz      | 50 Hz      | zstd        | 23.6 MB | 1.2 s      |
//! | 250 Hz      | 50 Hz      | zstd        | 12.4 MB | 0.7 s      |
//! | 250 Hz      | 50 Hz      | none        | 58.2 MB | 0.4 s      |
//! | 100 Hz      | 50 Hz      | zstd        | 5.4 MB  | 0.5 s      |
//!
//! The scalar channels dominate (full-precision JSON numbers compress about 4.7:1). The default,
//! 100 Hz scalars (10 samples per MPC period, still 20 samples per cycle of a 5 Hz arm
//! oscillation) and a 50 Hz scene, keeps a sweep of many one-minute runs at about 5 MB each.
//! The run's metrics are computed in-process at the full rate; the log is for inspection.
//!
//! # Early ends
//! Dropping the [`RunLogger`] without calling [`RunLogger::finish`] (an error return, or a panic
//! that unwinds) still finishes the file. Only a process that is killed or aborts leaves a
//! truncated file (its complete chunks can still be recovered by MCAP tools).

mod channel;
mod error;
mod frame;
mod logger;
mod messages;
mod scene;
mod schema;

pub use channel::{Topic, MESSAGE_ENCODING, SCHEMA_ENCODING};
pub use error::LogError;
pub use frame::{
    LogFrame, LogMetadata, MpcSolveLog, SupportKind, MAX_SUPPORT_POINTS, N_ARM_JOINTS, N_LEGS,
    N_LEG_JOINTS,
};
pub use logger::{LogOptions, LogStats, RunLogger};
pub use scene::{
    FOOT_RADIUS_M, FORCE_ARROW_M_PER_N, GROUND_OFFSET_M, PAYLOAD_RADIUS_M, TRUNK_FRAME,
    TRUNK_HALF_SIZES_M, WORLD_FRAME,
};
