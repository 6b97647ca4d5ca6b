//! pacc-runner: MuJoCo scene + controller + metrics in one process, headless.

pub mod controller_spec;
pub mod episode;
pub mod log;
pub mod noise;
pub mod output;
pub mod plant;
pub mod scenario;
pub mod study;
pub mod summary;
