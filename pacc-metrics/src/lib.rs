//! Measurements of the passive-arm carrying study: zero-moment point, support polygon, signed
//! ZMP margin, arm-oscillation and interaction-force statistics, run summaries, statistics
//! over repetitions and power spectra of recorded signals.
//!
//! Pure Rust, no simulator and no controller: any live loop or log replay can feed it. Per-sample
//! work never allocates (fixed-size arrays, streaming accumulators); construction validates.
//! The power spectra ([`spectrum`]) work on a whole recorded signal after the run.
//!
//! # Conventions
//! - World frame `w`: x forward, y left, z up; gravity `(0, 0, -9.81)` m/s^2; flat ground
//!   `z = 0` unless configured. SI units, written in the names (`_m`, `_n`, `_rad`, `_s`,
//!   `_mps2`); percentages (`pct_`) are in 0..100.
//! - Planar points are `[f64; 2]` (world x, y); spatial vectors are `[f64; 3]`.
//! - **ZMP** ([`zmp_on_ground`]): the point on the ground where the horizontal moment of the
//!   ground reaction vanishes, from the robot's (all but the payload) mass, CoM and CoM
//!   acceleration and the force **on the robot** at the hook, with the angular-momentum rate
//!   neglected:
//!   `p_x = (c_x A_z - c_z A_x - e_x F_z + e_z F_x) / (A_z - F_z)`, likewise `p_y`, with
//!   `A = m (a - g)`. Undefined (`None`, never NaN) when the normal load `A_z - F_z` is below
//!   1 N. Derivation and checks in [`zmp`].
//! - **Support polygon** ([`SupportPolygon`]): convex hull of up to 4 stance-foot ground points,
//!   any order, duplicates allowed; kinds polygon / line / point / none.
//! - **Signed margin** ([`SignedMargin`]): distance to the polygon boundary, positive inside,
//!   zero on the boundary, negative outside; minus the distance for a line or point support;
//!   undefined for no support or an undefined ZMP. Always paired with the support kind.
//! - **Run metrics** ([`RunMetrics`] -> [`RunSummaryMetrics`]): the study's post-settling
//!   statistics (`docs/protocol.md`, "Metrics of a run"); samples before the transient are
//!   counted as excluded, non-finite samples as invalid; margin statistics keep to polygon
//!   supports (trot's line support is counted in `samples_margin_not_polygon`). See [`run`].
//! - **Repetitions** ([`RepetitionStats`], [`DesignDelta`]): mean, sample standard deviation,
//!   min, max over repetitions and the design map's `Delta = UD - D`.
//! - **Power spectra** ([`Psd::welch`]): one-sided power spectral density by Welch's method
//!   (Hann window, mean removed per segment), in the signal's unit squared per hertz, normalised
//!   so that its integral over frequency is the signal's variance; band powers, the dominant
//!   frequency and the power in the harmonics of a stride frequency. See [`spectrum`].
//! - **Arm response** ([`ArmLinearModel`]): the passive arm linearised about its carrying
//!   equilibrium and driven by the base's acceleration and small rotation; natural frequencies,
//!   frequency response, FFT prediction of the steady-state oscillation from a recorded base
//!   motion, and a joint's spring/damper from a target frequency and damping ratio. Works on
//!   whole records (it allocates), unlike the per-sample measurements. See [`arm_response`].
//!
//! # Choices where the study is silent
//! - ZMP undefined below a normal load of 1 N ([`DEFAULT_MIN_NORMAL_LOAD_N`], configurable):
//!   the ground cannot pull, and near zero the quotient is meaningless.
//! - Geometric tolerance [`SUPPORT_TOLERANCE_M`] = 1e-9 m: closer points are duplicates, a
//!   corner closer than that to the line through its neighbours is dropped (the support is then
//!   a `Line`). Points on the boundary have margin `+0`.
//! - Percentages count samples (the caller samples at a fixed rate) and use strict `<`: a margin
//!   of exactly 0.04 m is not "below 0.04 m", a ZMP exactly on the boundary is no violation.
//! - Margin statistics use only samples with a `Polygon` support and a defined margin; the
//!   others are counted (`samples_margin_not_polygon`, `samples_margin_undefined`).
//! - The force RMS is the RMS of the magnitude `|f_xy|` about zero (its mean is reported
//!   separately); the joint RMS is about the post-settling mean, as the study defines it.
//! - A sample with any non-finite field is invalid as a whole, also inside the transient; time
//!   must strictly increase (a repeated or earlier time is an error, not a sample).
//! - The transient length is the caller's (scenario's) choice: [`RunMetricsConfig::new`] has no
//!   default for it.
//! - `Delta = mean(UD) - mean(D)` over repetitions, with the standard error
//!   `sqrt(s_UD^2/n_UD + s_D^2/n_D)` beside it.
//!
//! # Example: one sample of a standing robot carrying 2 kg
//! ```
//! use pacc_metrics::*;
//!
//! let feet_xy_w_m = [[0.24, 0.13], [0.24, -0.13], [-0.24, 0.13], [-0.24, -0.13]];
//! let support = SupportPolygon::from_stance(feet_xy_w_m, [true; 4])?;
//! let zmp = zmp_on_ground(
//!     &ZmpInput {
//!         robot_mass_kg: 24.0,
//!         com_w_m: [0.0, 0.0, 0.42],
//!         com_acc_w_mps2: [0.0; 3],
//!         hook_force_w_n: [0.0, 0.0, -2.0 * 9.81],
//!         hook_w_m: [0.52, 0.0, 0.45],
//!         push_force_w_n: [0.0; 3],
//!         push_point_w_m: [0.0; 3],
//!     },
//!     &ZmpConfig::default(),
//! )?;
//! let margin = support.zmp_margin(&zmp);
//! assert_eq!(margin.kind, SupportKind::Polygon);
//! // ZMP at x = 2 * 0.52 / 26 = 0.04 m: 0.2 m from the front edge, 0.13 m from the sides.
//! assert!((margin.margin_m.unwrap() - 0.13).abs() < 1e-12);
//!
//! let mut run = RunMetrics::new(RunMetricsConfig::new(10.0)?);
//! run.push(&MetricsSample {
//!     time_s: 12.0,
//!     arm_q_rad: [0.0, -0.6, 0.1],
//!     hook_force_w_n: [0.0, 0.0, -2.0 * 9.81],
//!     zmp_margin: margin,
//!     pressure: None,
//! })?;
//! let summary = run.summary();
//! assert_eq!(summary.samples_used, 1);
//! assert_eq!(summary.pct_time_margin_near_boundary, Some(0.0));
//! # Ok::<(), MetricsError>(())
//! ```

pub mod arm_response;
pub mod error;
pub mod events;
pub mod repetition;
pub mod run;
pub mod spectrum;
pub mod stats;
pub mod support;
pub mod zmp;

pub use arm_response::{
    impedance_for_target, single_joint_frequency_hz, target_for_impedance, ArmFrequencyResponse,
    ArmLinearModel, ArmMatrices, ArmModelError, InputChannel, OutputMatrices, Prediction,
    INPUT_CHANNEL_COUNT, MASS_SYMMETRY_TOLERANCE,
};
pub use error::{MetricsError, RangeError};
pub use repetition::{DesignDelta, RepetitionStats, SummaryMetric, WelchTest};
pub use run::{
    MetricsSample, PressureSample, RunMetrics, RunMetricsConfig, RunSummaryMetrics, SampleClass,
    DEFAULT_NEAR_BOUNDARY_MARGIN_M, DEFAULT_VIOLATION_MARGIN_M,
};
pub use spectrum::{
    Psd, SpectrumError, WelchSettings, DEFAULT_OVERLAP_FRACTION, DEFAULT_SEGMENT_LEN,
    DOMINANT_SKIPPED_BINS, MIN_SEGMENT_LEN,
};
pub use stats::{FractionBelow, RunningStats};
pub use support::{
    SignedMargin, SupportKind, SupportPolygon, MAX_SUPPORT_POINTS, SUPPORT_TOLERANCE_M,
};
pub use zmp::{
    cart_table_zmp_xy_w, zmp_on_ground, GroundReaction, Zmp, ZmpConfig, ZmpInput,
    DEFAULT_MIN_NORMAL_LOAD_N, GRAVITY_W_MPS2,
};
