//! pacc-runner: MuJoCo scene + controller + metrics in one process, headless.

pub mod log;
pub mod noise;
pub mod scenario;
