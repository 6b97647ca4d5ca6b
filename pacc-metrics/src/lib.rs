//! pacc-metrics (work in progress).
