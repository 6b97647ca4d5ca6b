//! pacc-mpc (work in progress).
