//! MCAP run log and live view: the time series of one episode, readable by any MCAP tool and
//! viewable in Foxglove: the robot drawn from its model's own shapes on a frame per body, the
//! arm and payload, joint states, support polygon, ZMP, CoM and hook force.
//!
//! The logger takes plain data only (a [`StepRecord`], whose declaration is that of the logged
//! fields, and [`BodyPose`]s per step, a [`RobotModel`] once, filled by the episode loop from the
//! simulator and the controller's public outputs) and knows nothing of either.
//!
//! # Choice: Foxglove's official SDK
//! The 3D-view channels use the message types and schemas of the official `foxglove` crate
//! (`foxglove::messages`, protobuf-encoded, with the `FileDescriptorSet` schemas it ships), and
//! the live view its WebSocket server; only its `websocket` and `zstd` features are enabled (no
//! TLS, no lz4, no derive macros). The file itself is written with the `mcap` crate (the same
//! version the SDK uses) so that write errors reach the caller, sequences count from 0 and the
//! metadata records come first; each message is encoded once and the same bytes go to the file
//! and to the live view. The time series stay JSON with the project's JSON Schemas (`pacc.*`),
//! so that any MCAP reader and Foxglove's plots read them without a protobuf decoder.
//!
//! # File layout
//! - Metadata records `scenario` (`name`, `toml`, `seed`) and `software` (`name`, `version`,
//!   `log_format` = [`LOG_FORMAT`]),
//!   written at the start of the data section.
//! - Channels: see [`Topic`] for the list; log time = publish time = simulation time (ns).
//!   Non-finite numbers are written as `null` in JSON.
//! - `/robot` holds one message (the robot's shapes, kept by Foxglove); `/tf` moves them.
//! - Chunks compressed with zstd (bundled C library, no system dependency), indexed, with a
//!   summary, so that the file can be read by time ranges.
//!
//! # Rates and size
//! [`LogOptions`] decimates by frame count; with one frame per 2 ms physics step the scenario
//! defaults write the scalar channels at 100 Hz, `/tf` and `/scene` at 50 Hz and `/mpc` at
//! every solve. The 60 s `scenarios/cdc_2kg.toml` run writes about 6 MB (see the README for
//! the command and the per-channel split).
//!
//! Encoding a JSON frame does not allocate (messages borrow the frame and are serialised into
//! one reused buffer); the protobuf messages are built per sample (a few small allocations).
//!
//! # Early ends
//! Dropping the [`RunLogger`] without calling [`RunLogger::finish`] (an error return, or a panic
//! that unwinds) still finishes the file. Only a process that is killed or aborts leaves a
//! truncated file (its complete chunks can still be recovered by MCAP tools).

pub(crate) mod channel;
mod error;
mod live;
mod logger;
mod messages;
mod metadata;
pub(crate) mod record;
mod robot;
mod scene;
mod schema;

pub use crate::step::{
    StepRecord, SupportKind, SupportPolygon, SupportShape, MAX_SUPPORT_POINTS, N_ARM_JOINTS,
    N_LEG_JOINTS,
};
pub use channel::{Encoding, Topic};
pub use error::LogError;
pub use live::{LiveOptions, LiveServer, Pacer, LIVE_HOST};
pub use logger::{LogOptions, LogStats, LogTarget, RunLogger, LOG_FORMAT};
pub use metadata::LogMetadata;
pub use record::FieldSchema;
pub use robot::{
    compose, relative_pose, Body, BodyPose, FixedFrame, Part, RobotModel, RobotModelError, Shape,
};
pub use scene::{FORCE_ARROW_M_PER_N, GROUND_OFFSET_M, TRUNK_FRAME, WORLD_FRAME};
pub use schema::{channel_schema, json_schema};
