//! The study's application layer on top of `pacc-sim`: study files, the resumable parallel
//! sweep, merging shards, tables and the report with its figures; videos and stills of runs
//! drawn from their logs ([`render`]).
//!
//! The `pacc-runner` binary (`src/main.rs`) is the command line over this library and
//! `pacc-sim`.

pub mod render;
pub mod study;
