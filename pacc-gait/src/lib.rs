//! pacc-gait (work in progress).
