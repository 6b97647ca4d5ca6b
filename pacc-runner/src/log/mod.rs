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
//! Real runs compress less than this smooth synthetic data: the 60 s `scenarios/cdc_2kg.toml`
//! run with the defaults (100 Hz scalars, 50 Hz scene) writes 11.1 MB (`trot_2kg`: 10.9 MB),
//! and logging adds about 1 s to its 13.5 s wall time. Per channel (10 s of that run, zstd):
//! `/scene` 0.49 MB, `/joints` 0.35, `/contacts` 0.32, `/base` 0.20, `/zmp` 0.12, `/arm` 0.10,
//! `/ee_force` 0.09, `/tf` 0.04, `/mpc` 0.01. Higher zstd levels gain under 10 % (level 9).
//!
//! The default keeps 100 Hz scalars (one sample per MPC solve, 20 per cycle of a 5 Hz arm
//! oscillation) and a 50 Hz scene; the run's metrics are computed in-process at the full rate,
//! the log is for inspection and plots.
//!
//! Encoding a frame does not allocate (messages borrow the frame and are serialised into one
//! reused buffer); the MCAP writer's chunk and index buffers grow amortised.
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
