//! MCAP run log (in progress).
