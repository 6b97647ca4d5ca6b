//! pacc-runner: MuJoCo scene + controller + metrics (work in progress).
