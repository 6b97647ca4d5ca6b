//! Per-run metrics over the post-settling interval, fed one sample at a time.
//!
//! # Sample classes
//! Every sample given to [`RunMetrics::push`] falls in exactly one class
//! ([`SampleClass`]), so `samples_total = samples_used + samples_excluded_transient +
//! samples_invalid`:
//! 1. **invalid**: a non-finite time, arm angle, force component or (defined) margin — counted,
//!    never averaged in, wherever it occurs in time;
//! 2. **transient**: a valid sample with `time_s < transient_s` — counted as excluded;
//! 3. **used**: all other samples (`time_s >= transient_s`).
//!
//! # Metrics of the used samples
//! The study's definitions (`docs/protocol.md`, "Metrics of a run"):
//! - `rms_q_rad[i] = sqrt(mean((q_i - mean(q_i))^2))`: the post-settling mean is the joint's
//!   reference value; `a13_rad = sqrt(rms_q1^2 + rms_q3^2)`.
//! - `|f_xy| = hypot(f_x, f_y)` of the end-effector force: RMS about zero (`sqrt(mean(|f_xy|^2))`),
//!   peak and mean.
//! - ZMP margin: mean, minimum and the percentages of samples with a margin **strictly below**
//!   the near-boundary threshold (0.04 m by default) and the violation threshold (0 m by
//!   default). Only samples whose support is a [`SupportKind::Polygon`] **and** whose margin is
//!   defined enter them; samples on a line, point or empty support (trot's diagonal support,
//!   flight) are counted in `samples_margin_not_polygon`, and polygon samples with an undefined
//!   ZMP in `samples_margin_undefined`.
//!
//! Percentages are fractions of samples, in percent (0..100); they equal fractions of time
//! because samples are expected at a fixed rate. A statistic without any sample to compute it
//! from is `None` (serialised as `null`).

use serde::{Deserialize, Serialize};

use crate::error::{ensure_finite, MetricsError, RangeError};
use crate::stats::{FractionBelow, RunningStats};
use crate::support::{SignedMargin, SupportKind};

/// Default near-boundary margin threshold, in m: the study's 0.04 m (`docs/protocol.md`).
pub const DEFAULT_NEAR_BOUNDARY_MARGIN_M: f64 = 0.04;

/// Default violation margin threshold, in m (below it the ZMP is outside the support polygon).
pub const DEFAULT_VIOLATION_MARGIN_M: f64 = 0.0;

/// Post-settling window and margin thresholds of a run.
///
/// ```
/// use pacc_metrics::RunMetricsConfig;
/// let config = RunMetricsConfig::new(10.0)?;
/// assert_eq!(config.near_boundary_margin_m(), 0.04);
/// assert_eq!(config.violation_margin_m(), 0.0);
/// let custom = config.with_margin_thresholds_m(0.05, -0.01)?;
/// assert_eq!(custom.near_boundary_margin_m(), 0.05);
/// assert!(RunMetricsConfig::new(-1.0).is_err());
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunMetricsConfig {
    transient_s: f64,
    near_boundary_margin_m: f64,
    violation_margin_m: f64,
    arm_reference_rad: Option<[f64; 3]>,
}

impl RunMetricsConfig {
    /// Discards samples with `time_s < transient_s`; default margin thresholds
    /// ([`DEFAULT_NEAR_BOUNDARY_MARGIN_M`], [`DEFAULT_VIOLATION_MARGIN_M`]).
    ///
    /// # Errors
    /// `transient_s` not finite or negative.
    pub fn new(transient_s: f64) -> Result<Self, MetricsError> {
        ensure_finite("transient_s", transient_s)?;
        if transient_s < 0.0 {
            return Err(MetricsError::OutOfRange(RangeError {
                field: "transient_s",
                value: transient_s,
                allowed: ">= 0",
            }));
        }
        Ok(Self {
            transient_s,
            near_boundary_margin_m: DEFAULT_NEAR_BOUNDARY_MARGIN_M,
            violation_margin_m: DEFAULT_VIOLATION_MARGIN_M,
            arm_reference_rad: None,
        })
    }

    /// Sets the arm's carrying equilibrium (q1, q2, q3, rad): the pose it rests in under its
    /// payload. The summary then also reports each joint's RMS about it
    /// ([`RunSummaryMetrics::rms_q_about_equilibrium_rad`]): unlike the RMS about the mean, it
    /// shows a joint that parks away from its equilibrium (e.g. an arm yawed to one side).
    ///
    /// # Errors
    /// A non-finite angle.
    pub fn with_arm_equilibrium_rad(self, q_rad: [f64; 3]) -> Result<Self, MetricsError> {
        for q in q_rad {
            ensure_finite("arm_equilibrium_rad", q)?;
        }
        Ok(Self {
            arm_reference_rad: Some(q_rad),
            ..self
        })
    }

    /// Replaces the margin thresholds (m).
    ///
    /// # Errors
    /// A non-finite threshold, or `violation_margin_m > near_boundary_margin_m`.
    pub fn with_margin_thresholds_m(
        self,
        near_boundary_margin_m: f64,
        violation_margin_m: f64,
    ) -> Result<Self, MetricsError> {
        ensure_finite("near_boundary_margin_m", near_boundary_margin_m)?;
        ensure_finite("violation_margin_m", violation_margin_m)?;
        if violation_margin_m > near_boundary_margin_m {
            return Err(MetricsError::OutOfRange(RangeError {
                field: "violation_margin_m",
                value: violation_margin_m,
                allowed: "<= near_boundary_margin_m",
            }));
        }
        Ok(Self {
            near_boundary_margin_m,
            violation_margin_m,
            ..self
        })
    }

    /// Length of the discarded initial transient, in s.
    pub fn transient_s(&self) -> f64 {
        self.transient_s
    }

    /// Near-boundary margin threshold, in m.
    pub fn near_boundary_margin_m(&self) -> f64 {
        self.near_boundary_margin_m
    }

    /// Violation margin threshold, in m.
    pub fn violation_margin_m(&self) -> f64 {
        self.violation_margin_m
    }

    /// The arm's carrying equilibrium, if set, in rad.
    pub fn arm_equilibrium_rad(&self) -> Option<[f64; 3]> {
        self.arm_reference_rad
    }
}

/// One sample of a run's ground truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsSample {
    /// Simulation time, in s (strictly increasing from sample to sample).
    pub time_s: f64,
    /// Passive-arm joint angles q1 (yaw), q2 (pitch), q3 (distal pitch), in rad.
    pub arm_q_rad: [f64; 3],
    /// Force exerted by the payload on the robot at the hook, world frame, in N (only its
    /// horizontal magnitude enters the metrics, so the sign convention does not matter here).
    pub hook_force_w_n: [f64; 3],
    /// ZMP margin and the kind of support it was measured against.
    pub zmp_margin: SignedMargin,
    /// The same support seen through the true contact forces (when the source has them).
    pub pressure: Option<PressureSample>,
}

/// What the true contact forces say about the same sample: the centre of pressure (CoP) of
/// the ground reaction and a ZMP whose hook force is held at its static value.
///
/// The CoP of the actual contact forces always lies in the convex hull of the contact points,
/// so its margin is never negative on a polygon of those points; the ZMP of the metric is a
/// model (the robot as a point mass plus the hook force, angular momentum neglected) and may
/// leave it. Their distance is the model's error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureSample {
    /// Signed margin of the contact forces' CoP to the support polygon of the sample.
    pub cop_margin: SignedMargin,
    /// Horizontal distance between the ZMP and the CoP, in m (`None`: either undefined).
    pub zmp_cop_distance_m: Option<f64>,
    /// ZMP margin with the hook force replaced by the payload's static weight (the hook where
    /// it is): the margin change it shows against `zmp_margin` is the hook force's dynamic
    /// part.
    pub static_hook_margin: SignedMargin,
    /// Signed margin of the cart-table ZMP ([`crate::cart_table_zmp_xy_w`]) to the same
    /// support polygon: the stability metric the study's own controller code logs.
    pub cart_zmp_margin: SignedMargin,
}

/// Mean, minimum and the two threshold fractions of one margin series (polygon supports).
#[derive(Debug, Clone, Copy, PartialEq)]
struct MarginSeries {
    margin_m: RunningStats,
    below_near: FractionBelow,
    below_violation: FractionBelow,
}

impl MarginSeries {
    fn new(config: &RunMetricsConfig) -> Self {
        Self {
            margin_m: RunningStats::new(),
            below_near: FractionBelow::with_finite_threshold(config.near_boundary_margin_m),
            below_violation: FractionBelow::with_finite_threshold(config.violation_margin_m),
        }
    }

    /// Adds the margin when it is measured against a polygon.
    fn add(&mut self, margin: &SignedMargin) {
        if let (SupportKind::Polygon, Some(m)) = (margin.kind, margin.margin_m) {
            self.margin_m.add_finite(m);
            self.below_near.add_finite(m);
            self.below_violation.add_finite(m);
        }
    }
}

/// How [`RunMetrics::push`] classified a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SampleClass {
    /// Accumulated into the post-settling statistics.
    Used,
    /// Valid, but inside the initial transient: counted as excluded.
    Transient,
    /// Contains a non-finite value: counted, not accumulated.
    Invalid,
}

/// Streaming accumulator of a run's metrics (see the [module docs](self)).
///
/// ```
/// use pacc_metrics::{MetricsSample, RunMetrics, RunMetricsConfig, SignedMargin, SupportKind};
/// let mut run = RunMetrics::new(RunMetricsConfig::new(1.0)?);
/// for i in 0..400 {
///     let time_s = i as f64 * 0.01;
///     let q1 = if i % 2 == 0 { 0.1 } else { -0.1 };
///     run.push(&MetricsSample {
///         time_s,
///         arm_q_rad: [q1, 0.5, 0.0],
///         hook_force_w_n: [3.0, 4.0, -20.0],
///         zmp_margin: SignedMargin { kind: SupportKind::Polygon, margin_m: Some(0.05) },
///         pressure: None,
///     })?;
/// }
/// let summary = run.summary();
/// assert_eq!(summary.samples_used, 300);
/// assert_eq!(summary.samples_excluded_transient, 100);
/// assert!((summary.a13_rad.unwrap() - 0.1).abs() < 1e-12);
/// assert!((summary.hook_force_xy_peak_n.unwrap() - 5.0).abs() < 1e-12);
/// assert_eq!(summary.pct_time_margin_near_boundary, Some(0.0));
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetrics {
    config: RunMetricsConfig,
    last_time_s: Option<f64>,
    first_used_time_s: Option<f64>,
    last_used_time_s: Option<f64>,
    arm_q_rad: [RunningStats; 3],
    hook_force_xy_n: RunningStats,
    zmp_margin_m: RunningStats,
    margin_below_near: FractionBelow,
    margin_below_violation: FractionBelow,
    cop_margin_m: RunningStats,
    cop_margin_below_near: FractionBelow,
    zmp_cop_distance_m: RunningStats,
    static_hook_margin: MarginSeries,
    cart_zmp_margin: MarginSeries,
    arm_transient_end_rad: Option<[f64; 3]>,
    samples_total: u64,
    samples_excluded_transient: u64,
    samples_invalid: u64,
    samples_margin_not_polygon: u64,
    samples_margin_undefined: u64,
}

impl RunMetrics {
    /// An empty accumulator.
    pub fn new(config: RunMetricsConfig) -> Self {
        Self {
            config,
            last_time_s: None,
            first_used_time_s: None,
            last_used_time_s: None,
            arm_q_rad: [RunningStats::new(); 3],
            hook_force_xy_n: RunningStats::new(),
            zmp_margin_m: RunningStats::new(),
            margin_below_near: FractionBelow::with_finite_threshold(config.near_boundary_margin_m),
            margin_below_violation: FractionBelow::with_finite_threshold(config.violation_margin_m),
            cop_margin_m: RunningStats::new(),
            cop_margin_below_near: FractionBelow::with_finite_threshold(
                config.near_boundary_margin_m,
            ),
            zmp_cop_distance_m: RunningStats::new(),
            static_hook_margin: MarginSeries::new(&config),
            cart_zmp_margin: MarginSeries::new(&config),
            arm_transient_end_rad: None,
            samples_total: 0,
            samples_excluded_transient: 0,
            samples_invalid: 0,
            samples_margin_not_polygon: 0,
            samples_margin_undefined: 0,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &RunMetricsConfig {
        &self.config
    }

    /// Classifies and accumulates one sample. Does not allocate.
    ///
    /// # Errors
    /// A finite `time_s` not later than the previous finite `time_s`; the sample is then
    /// ignored entirely (not counted).
    pub fn push(&mut self, sample: &MetricsSample) -> Result<SampleClass, MetricsError> {
        let t = sample.time_s;
        if t.is_finite() {
            if let Some(previous_s) = self.last_time_s.filter(|&previous| t <= previous) {
                return Err(MetricsError::TimeNotIncreasing {
                    previous_s,
                    time_s: t,
                });
            }
            self.last_time_s = Some(t);
        }
        self.samples_total += 1;
        let class = if !is_finite_sample(sample) {
            self.samples_invalid += 1;
            SampleClass::Invalid
        } else if t < self.config.transient_s {
            self.samples_excluded_transient += 1;
            SampleClass::Transient
        } else {
            self.accumulate(sample);
            SampleClass::Used
        };
        Ok(class)
    }

    fn accumulate(&mut self, sample: &MetricsSample) {
        self.first_used_time_s.get_or_insert(sample.time_s);
        self.arm_transient_end_rad.get_or_insert(sample.arm_q_rad);
        self.last_used_time_s = Some(sample.time_s);
        for (stats, q) in self.arm_q_rad.iter_mut().zip(sample.arm_q_rad) {
            stats.add_finite(q);
        }
        let [fx, fy, _] = sample.hook_force_w_n;
        self.hook_force_xy_n.add_finite(fx.hypot(fy));
        match sample.zmp_margin {
            SignedMargin {
                kind: SupportKind::Polygon,
                margin_m: Some(m),
            } => {
                self.zmp_margin_m.add_finite(m);
                self.margin_below_near.add_finite(m);
                self.margin_below_violation.add_finite(m);
            }
            SignedMargin {
                kind: SupportKind::Polygon,
                margin_m: None,
            } => self.samples_margin_undefined += 1,
            _ => self.samples_margin_not_polygon += 1,
        }
        if let Some(p) = &sample.pressure {
            if let Some(d) = p.zmp_cop_distance_m {
                self.zmp_cop_distance_m.add_finite(d);
            }
            if let (SupportKind::Polygon, Some(m)) = (p.cop_margin.kind, p.cop_margin.margin_m) {
                self.cop_margin_m.add_finite(m);
                self.cop_margin_below_near.add_finite(m);
            }
            self.static_hook_margin.add(&p.static_hook_margin);
            self.cart_zmp_margin.add(&p.cart_zmp_margin);
        }
    }

    /// Number of samples accumulated so far.
    pub fn samples_used(&self) -> u64 {
        self.hook_force_xy_n.count()
    }

    /// The run's metrics over the samples so far.
    pub fn summary(&self) -> RunSummaryMetrics {
        let rms_q: Option<[f64; 3]> = match self.arm_q_rad.map(|s| s.rms_about_mean()) {
            [Some(q1), Some(q2), Some(q3)] => Some([q1, q2, q3]),
            _ => None,
        };
        let mean_q: Option<[f64; 3]> = match self.arm_q_rad.map(|s| s.mean()) {
            [Some(q1), Some(q2), Some(q3)] => Some([q1, q2, q3]),
            _ => None,
        };
        // RMS about a fixed reference from the mean and the RMS about the mean:
        // mean((q - r)^2) = var(q) + (mean(q) - r)^2.
        let eq = self.config.arm_reference_rad;
        let rms_about = |reference: Option<[f64; 3]>| match (reference, mean_q, rms_q) {
            (Some(r), Some(m), Some(s)) => Some([0, 1, 2].map(|i| s[i].hypot(m[i] - r[i]))),
            _ => None,
        };
        let rms_eq = rms_about(eq);
        let (sh, cz) = (&self.static_hook_margin, &self.cart_zmp_margin);
        RunSummaryMetrics {
            transient_s: self.config.transient_s,
            first_used_time_s: self.first_used_time_s,
            last_used_time_s: self.last_used_time_s,
            samples_total: self.samples_total,
            samples_used: self.samples_used(),
            samples_excluded_transient: self.samples_excluded_transient,
            samples_invalid: self.samples_invalid,
            mean_q_rad: mean_q,
            rms_q_rad: rms_q,
            a13_rad: rms_q.map(|[q1, _, q3]| q1.hypot(q3)),
            arm_equilibrium_rad: eq,
            rms_q_about_equilibrium_rad: rms_eq,
            a13_about_equilibrium_rad: rms_eq.map(|[q1, _, q3]| q1.hypot(q3)),
            arm_transient_end_rad: self.arm_transient_end_rad,
            rms_q_about_transient_end_rad: rms_about(self.arm_transient_end_rad),
            hook_force_xy_rms_n: self.hook_force_xy_n.rms(),
            hook_force_xy_peak_n: self.hook_force_xy_n.max(),
            hook_force_xy_mean_n: self.hook_force_xy_n.mean(),
            zmp_margin_mean_m: self.zmp_margin_m.mean(),
            zmp_margin_min_m: self.zmp_margin_m.min(),
            pct_time_margin_near_boundary: self.margin_below_near.percent_below(),
            pct_time_margin_violation: self.margin_below_violation.percent_below(),
            margin_near_boundary_threshold_m: self.config.near_boundary_margin_m,
            margin_violation_threshold_m: self.config.violation_margin_m,
            samples_margin_used: self.zmp_margin_m.count(),
            samples_margin_not_polygon: self.samples_margin_not_polygon,
            samples_margin_undefined: self.samples_margin_undefined,
            cop_margin_mean_m: self.cop_margin_m.mean(),
            cop_margin_min_m: self.cop_margin_m.min(),
            pct_time_cop_margin_near_boundary: self.cop_margin_below_near.percent_below(),
            zmp_cop_distance_rms_m: self.zmp_cop_distance_m.rms(),
            zmp_cop_distance_max_m: self.zmp_cop_distance_m.max(),
            static_hook_margin_mean_m: sh.margin_m.mean(),
            pct_time_static_hook_margin_near_boundary: sh.below_near.percent_below(),
            pct_time_static_hook_margin_violation: sh.below_violation.percent_below(),
            cart_zmp_margin_mean_m: cz.margin_m.mean(),
            cart_zmp_margin_min_m: cz.margin_m.min(),
            cart_zmp_pct_time_margin_near_boundary: cz.below_near.percent_below(),
            cart_zmp_pct_time_margin_violation: cz.below_violation.percent_below(),
        }
    }
}

fn is_finite_sample(s: &MetricsSample) -> bool {
    s.time_s.is_finite()
        && s.arm_q_rad.iter().all(|q| q.is_finite())
        && s.hook_force_w_n.iter().all(|f| f.is_finite())
        && s.zmp_margin.margin_m.iter().all(|m| m.is_finite())
        && s.pressure.iter().all(|p| {
            p.cop_margin.margin_m.iter().all(|m| m.is_finite())
                && p.zmp_cop_distance_m.iter().all(|d| d.is_finite())
                && p.static_hook_margin.margin_m.iter().all(|m| m.is_finite())
                && p.cart_zmp_margin.margin_m.iter().all(|m| m.is_finite())
        })
}

/// A run's metrics over its post-settling interval (see the [module docs](crate::run)).
///
/// Units are in the field names; `pct_` fields are percentages (0..100). `None` (JSON `null`)
/// marks a statistic without samples to compute it from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummaryMetrics {
    /// Length of the discarded initial transient, in s.
    pub transient_s: f64,
    /// Time of the first used sample, in s.
    pub first_used_time_s: Option<f64>,
    /// Time of the last used sample, in s.
    pub last_used_time_s: Option<f64>,
    /// All samples pushed: used + excluded (transient) + invalid.
    pub samples_total: u64,
    /// Samples in the post-settling interval that entered the statistics.
    pub samples_used: u64,
    /// Valid samples inside the transient (`time_s < transient_s`).
    pub samples_excluded_transient: u64,
    /// Samples with a non-finite value (anywhere in time).
    pub samples_invalid: u64,
    /// Post-settling mean (reference value) of q1, q2, q3, in rad.
    pub mean_q_rad: Option<[f64; 3]>,
    /// Oscillation RMS of q1, q2, q3 about their post-settling means, in rad.
    pub rms_q_rad: Option<[f64; 3]>,
    /// Horizontal-arm oscillation index `sqrt(rms_q1^2 + rms_q3^2)`, in rad.
    pub a13_rad: Option<f64>,
    /// The arm's carrying equilibrium the next two fields refer to, in rad (when configured,
    /// see [`RunMetricsConfig::with_arm_equilibrium_rad`]).
    #[serde(default)]
    pub arm_equilibrium_rad: Option<[f64; 3]>,
    /// RMS of q1, q2, q3 about the carrying equilibrium, `sqrt(rms^2 + (mean - q_eq)^2)`, in
    /// rad: the oscillation plus the offset of the mean pose.
    #[serde(default)]
    pub rms_q_about_equilibrium_rad: Option<[f64; 3]>,
    /// `sqrt(rms_eq_q1^2 + rms_eq_q3^2)` about the carrying equilibrium, in rad.
    #[serde(default)]
    pub a13_about_equilibrium_rad: Option<f64>,
    /// q1, q2, q3 at the end of the transient (the first used sample), in rad.
    #[serde(default)]
    pub arm_transient_end_rad: Option<[f64; 3]>,
    /// RMS of q1, q2, q3 about their values at the end of the transient,
    /// `sqrt(rms^2 + (mean - q_end)^2)`, in rad: large when the arm was still settling then.
    #[serde(default)]
    pub rms_q_about_transient_end_rad: Option<[f64; 3]>,
    /// RMS of the horizontal end-effector force magnitude `|f_xy|`, in N.
    #[serde(alias = "ee_force_xy_rms_n")]
    pub hook_force_xy_rms_n: Option<f64>,
    /// Peak of `|f_xy|`, in N.
    #[serde(alias = "ee_force_xy_peak_n")]
    pub hook_force_xy_peak_n: Option<f64>,
    /// Mean of `|f_xy|`, in N.
    #[serde(alias = "ee_force_xy_mean_n")]
    pub hook_force_xy_mean_n: Option<f64>,
    /// Mean ZMP margin over polygon-support samples, in m.
    pub zmp_margin_mean_m: Option<f64>,
    /// Minimum ZMP margin over polygon-support samples, in m.
    pub zmp_margin_min_m: Option<f64>,
    /// Percentage of polygon-support samples with margin `< margin_near_boundary_threshold_m`
    /// (0.04 m unless configured otherwise).
    #[serde(alias = "pct_time_margin_below_0_04")]
    pub pct_time_margin_near_boundary: Option<f64>,
    /// Percentage of polygon-support samples with margin `< margin_violation_threshold_m`
    /// (0 m unless configured otherwise).
    #[serde(alias = "pct_time_margin_below_0")]
    pub pct_time_margin_violation: Option<f64>,
    /// Threshold behind `pct_time_margin_near_boundary`, in m.
    pub margin_near_boundary_threshold_m: f64,
    /// Threshold behind `pct_time_margin_violation`, in m.
    pub margin_violation_threshold_m: f64,
    /// Used samples that entered the margin statistics (polygon support, defined margin).
    pub samples_margin_used: u64,
    /// Used samples whose support was a line, a point or empty (excluded from margin stats).
    pub samples_margin_not_polygon: u64,
    /// Used samples on a polygon support whose margin was undefined (ZMP undefined).
    pub samples_margin_undefined: u64,
    /// Mean margin of the contact forces' centre of pressure, polygon supports, in m (`None`
    /// also when the source gave no [`PressureSample`]).
    #[serde(default)]
    pub cop_margin_mean_m: Option<f64>,
    /// Minimum CoP margin, polygon supports, in m.
    #[serde(default)]
    pub cop_margin_min_m: Option<f64>,
    /// Percentage of polygon-support samples whose CoP margin is below the near-boundary
    /// threshold.
    #[serde(default)]
    #[serde(alias = "pct_time_cop_margin_below_0_04")]
    pub pct_time_cop_margin_near_boundary: Option<f64>,
    /// RMS of the horizontal ZMP-CoP distance over the used samples, in m.
    #[serde(default)]
    pub zmp_cop_distance_rms_m: Option<f64>,
    /// Largest ZMP-CoP distance, in m.
    #[serde(default)]
    pub zmp_cop_distance_max_m: Option<f64>,
    /// Mean ZMP margin with the hook force at its static value, polygon supports, in m.
    #[serde(default)]
    pub static_hook_margin_mean_m: Option<f64>,
    /// `pct_time_margin_near_boundary` with the hook force at its static value.
    #[serde(default)]
    #[serde(alias = "pct_time_static_hook_margin_below_0_04")]
    pub pct_time_static_hook_margin_near_boundary: Option<f64>,
    /// `pct_time_margin_violation` with the hook force at its static value.
    #[serde(default)]
    #[serde(alias = "pct_time_static_hook_margin_below_0")]
    pub pct_time_static_hook_margin_violation: Option<f64>,
    /// Mean margin of the cart-table ZMP ([`crate::cart_table_zmp_xy_w`], the stability
    /// metric of the study's controller code), polygon supports, in m.
    #[serde(default)]
    pub cart_zmp_margin_mean_m: Option<f64>,
    /// Minimum cart-table ZMP margin, polygon supports, in m.
    #[serde(default)]
    pub cart_zmp_margin_min_m: Option<f64>,
    /// `pct_time_margin_near_boundary` of the cart-table ZMP.
    #[serde(default)]
    #[serde(alias = "cart_zmp_pct_time_margin_below_0_04")]
    pub cart_zmp_pct_time_margin_near_boundary: Option<f64>,
    /// `pct_time_margin_violation` of the cart-table ZMP.
    #[serde(default)]
    #[serde(alias = "cart_zmp_pct_time_margin_below_0")]
    pub cart_zmp_pct_time_margin_violation: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const POLY: SupportKind = SupportKind::Polygon;

    fn sample(
        time_s: f64,
        q: [f64; 3],
        f: [f64; 3],
        kind: SupportKind,
        m: Option<f64>,
    ) -> MetricsSample {
        MetricsSample {
            time_s,
            arm_q_rad: q,
            hook_force_w_n: f,
            zmp_margin: SignedMargin { kind, margin_m: m },
            pressure: None,
        }
    }

    #[test]
    fn sinusoid_over_whole_periods_has_rms_amplitude_over_sqrt2() {
        // q1 = 0.2 + 0.1 sin, q2 = -0.8 + 0.05 cos, q3 = 0.3 sin(2 w t); 1 kHz, 2 Hz, 10 s used.
        let transient_s = 5.0;
        let mut run = RunMetrics::new(RunMetricsConfig::new(transient_s).unwrap());
        let w = 2.0 * std::f64::consts::PI * 2.0;
        for i in 0..15_000 {
            let t = i as f64 * 1e-3;
            // Large excursions during the transient must not leak in.
            let k = if t < transient_s { 50.0 } else { 1.0 };
            let q = [
                0.2 + k * 0.1 * (w * t).sin(),
                -0.8 + k * 0.05 * (w * t).cos(),
                k * 0.3 * (2.0 * w * t).sin(),
            ];
            let f = [k * 2.0 * (w * t).sin(), 0.0, -20.0];
            let class = run.push(&sample(t, q, f, POLY, Some(0.1))).unwrap();
            assert_eq!(class == SampleClass::Transient, t < transient_s);
        }
        let s = run.summary();
        assert_eq!(s.samples_used, 10_000);
        assert_eq!(s.samples_excluded_transient, 5_000);
        assert_eq!(s.samples_total, 15_000);
        let rms = s.rms_q_rad.unwrap();
        let expected = [0.1, 0.05, 0.3].map(|a: f64| a / 2.0_f64.sqrt());
        for i in 0..3 {
            assert!(
                (rms[i] - expected[i]).abs() < 1e-12,
                "q{}: {}",
                i + 1,
                rms[i]
            );
        }
        let mean = s.mean_q_rad.unwrap();
        assert!((mean[0] - 0.2).abs() < 1e-12 && (mean[1] + 0.8).abs() < 1e-12);
        assert!((s.a13_rad.unwrap() - expected[0].hypot(expected[2])).abs() < 1e-12);
        assert!((s.hook_force_xy_rms_n.unwrap() - 2.0 / 2.0_f64.sqrt()).abs() < 1e-12);
        assert!((s.hook_force_xy_peak_n.unwrap() - 2.0).abs() < 1e-6);
        assert_eq!(s.first_used_time_s, Some(5.0));
        assert!((s.last_used_time_s.unwrap() - 14.999).abs() < 1e-9);
        // At t = 5 s (the end of the transient) the sines are at zero and the cosine at one:
        // q = (0.2, -0.75, 0); q2's mean sits 0.05 rad below that value.
        let end = s.arm_transient_end_rad.unwrap();
        assert!((end[0] - 0.2).abs() < 1e-12 && (end[1] + 0.75).abs() < 1e-12);
        let about_end = s.rms_q_about_transient_end_rad.unwrap();
        assert!((about_end[0] - expected[0]).abs() < 1e-9);
        assert!((about_end[1] - expected[1].hypot(0.05)).abs() < 1e-9);
        assert!((about_end[2] - expected[2]).abs() < 1e-9);
    }

    #[test]
    fn pressure_statistics_have_known_values() {
        // 1000 used samples: CoP margin alternates 0.03 / 0.05 m, the ZMP-CoP distance is
        // 3 mm or 4 mm, the static-hook margin is 0.02 m on a quarter of the samples.
        let mut run = RunMetrics::new(RunMetricsConfig::new(0.0).unwrap());
        for i in 0..1000 {
            let odd = i % 2 == 1;
            let poly = |m: f64| SignedMargin {
                kind: POLY,
                margin_m: Some(m),
            };
            let mut s = sample(i as f64 * 0.01, [0.0; 3], [0.0; 3], POLY, Some(0.1));
            s.pressure = Some(PressureSample {
                cop_margin: poly(if odd { 0.05 } else { 0.03 }),
                zmp_cop_distance_m: Some(if odd { 0.004 } else { 0.003 }),
                static_hook_margin: poly(if i % 4 == 0 { 0.02 } else { 0.08 }),
                cart_zmp_margin: poly(if i % 10 == 0 { -0.01 } else { 0.06 }),
            });
            run.push(&s).unwrap();
        }
        // A sample on a line support counts for the distance only.
        let mut line = sample(10.0, [0.0; 3], [0.0; 3], SupportKind::Line, Some(-0.01));
        line.pressure = Some(PressureSample {
            cop_margin: SignedMargin::undefined(SupportKind::Line),
            zmp_cop_distance_m: Some(0.01),
            static_hook_margin: SignedMargin::undefined(SupportKind::Line),
            cart_zmp_margin: SignedMargin::undefined(SupportKind::Line),
        });
        run.push(&line).unwrap();
        let s = run.summary();
        assert!((s.cop_margin_mean_m.unwrap() - 0.04).abs() < 1e-12);
        assert_eq!(s.cop_margin_min_m, Some(0.03));
        assert_eq!(s.pct_time_cop_margin_near_boundary, Some(50.0));
        let rms = ((500.0 * 9e-6 + 500.0 * 16e-6 + 1e-4) / 1001.0_f64).sqrt();
        assert!((s.zmp_cop_distance_rms_m.unwrap() - rms).abs() < 1e-12);
        assert_eq!(s.zmp_cop_distance_max_m, Some(0.01));
        assert_eq!(s.pct_time_static_hook_margin_near_boundary, Some(25.0));
        assert_eq!(s.pct_time_static_hook_margin_violation, Some(0.0));
        assert!((s.static_hook_margin_mean_m.unwrap() - 0.065).abs() < 1e-12);
        assert!((s.cart_zmp_margin_mean_m.unwrap() - (0.1 * -0.01 + 0.9 * 0.06)).abs() < 1e-12);
        assert_eq!(s.cart_zmp_margin_min_m, Some(-0.01));
        assert_eq!(s.cart_zmp_pct_time_margin_near_boundary, Some(10.0));
        assert_eq!(s.cart_zmp_pct_time_margin_violation, Some(10.0));
        // Without pressure samples the fields stay undefined.
        let mut bare = RunMetrics::new(RunMetricsConfig::new(0.0).unwrap());
        bare.push(&sample(0.0, [0.0; 3], [0.0; 3], POLY, Some(0.1)))
            .unwrap();
        assert_eq!(bare.summary().cop_margin_mean_m, None);
    }

    #[test]
    fn rms_about_the_equilibrium_adds_the_parked_offset() {
        // q1 parks 0.2 rad beside its equilibrium and oscillates 0.1 sin about that mean; q3
        // oscillates 0.3 sin about its equilibrium -0.5.
        let eq = [0.0, 0.4, -0.5];
        let config = RunMetricsConfig::new(0.0)
            .unwrap()
            .with_arm_equilibrium_rad(eq)
            .unwrap();
        assert!(RunMetricsConfig::new(0.0)
            .unwrap()
            .with_arm_equilibrium_rad([0.0, f64::NAN, 0.0])
            .is_err());
        let mut run = RunMetrics::new(config);
        let w = 2.0 * std::f64::consts::PI;
        for i in 0..10_000 {
            let t = i as f64 * 1e-3;
            let q = [0.2 + 0.1 * (w * t).sin(), 0.4, -0.5 + 0.3 * (w * t).sin()];
            run.push(&sample(t, q, [0.0; 3], POLY, Some(0.1))).unwrap();
        }
        let s = run.summary();
        let r = 0.5_f64.sqrt();
        let expected = [(0.1 * r).hypot(0.2), 0.0, 0.3 * r];
        let got = s.rms_q_about_equilibrium_rad.unwrap();
        for i in 0..3 {
            assert!(
                (got[i] - expected[i]).abs() < 1e-9,
                "q{}: {}",
                i + 1,
                got[i]
            );
        }
        // About the mean the parked offset is invisible.
        assert!((s.rms_q_rad.unwrap()[0] - 0.1 * r).abs() < 1e-9);
        let a13_eq = s.a13_about_equilibrium_rad.unwrap();
        assert!((a13_eq - expected[0].hypot(expected[2])).abs() < 1e-9);
        assert!(a13_eq > s.a13_rad.unwrap() + 0.05); // 0.300 vs 0.224
        assert_eq!(s.arm_equilibrium_rad, Some(eq));
    }

    #[test]
    fn percentages_are_fractions_of_post_settling_polygon_samples() {
        let mut run = RunMetrics::new(RunMetricsConfig::new(1.0).unwrap());
        // Transient samples with violations: must not count.
        for i in 0..10 {
            run.push(&sample(
                0.1 * i as f64,
                [0.0; 3],
                [0.0; 3],
                POLY,
                Some(-1.0),
            ))
            .unwrap();
        }
        let margins = [0.10, 0.05, 0.04, 0.039, 0.0, -0.02, 0.2, 0.3];
        for (i, &m) in margins.iter().enumerate() {
            run.push(&sample(
                1.0 + 0.1 * i as f64,
                [0.0; 3],
                [0.0; 3],
                POLY,
                Some(m),
            ))
            .unwrap();
        }
        // Line support (trot) and an undefined ZMP: excluded from margin stats, counted.
        run.push(&sample(
            2.0,
            [0.0; 3],
            [0.0; 3],
            SupportKind::Line,
            Some(-0.5),
        ))
        .unwrap();
        run.push(&sample(2.1, [0.0; 3], [0.0; 3], POLY, None))
            .unwrap();
        run.push(&sample(2.2, [0.0; 3], [0.0; 3], SupportKind::None, None))
            .unwrap();
        let s = run.summary();
        assert_eq!(s.samples_used, 11);
        assert_eq!(s.samples_excluded_transient, 10);
        assert_eq!(s.samples_margin_used, 8);
        assert_eq!(s.samples_margin_not_polygon, 2);
        assert_eq!(s.samples_margin_undefined, 1);
        // Below 0.04: 0.039, 0.0, -0.02 -> 3 of 8. Below 0: -0.02 -> 1 of 8.
        assert_eq!(s.pct_time_margin_near_boundary, Some(37.5));
        assert_eq!(s.pct_time_margin_violation, Some(12.5));
        assert_eq!(s.zmp_margin_min_m, Some(-0.02));
        let mean = margins.iter().sum::<f64>() / 8.0;
        assert!((s.zmp_margin_mean_m.unwrap() - mean).abs() < 1e-15);
    }

    #[test]
    fn configured_thresholds_are_used_and_reported() {
        let config = RunMetricsConfig::new(0.0)
            .unwrap()
            .with_margin_thresholds_m(0.1, 0.05)
            .unwrap();
        let mut run = RunMetrics::new(config);
        for (i, m) in [0.2, 0.09, 0.04, 0.06].into_iter().enumerate() {
            run.push(&sample(i as f64, [0.0; 3], [0.0; 3], POLY, Some(m)))
                .unwrap();
        }
        let s = run.summary();
        assert_eq!(s.pct_time_margin_near_boundary, Some(75.0));
        assert_eq!(s.pct_time_margin_violation, Some(25.0));
        assert_eq!(s.margin_near_boundary_threshold_m, 0.1);
        assert_eq!(s.margin_violation_threshold_m, 0.05);
    }

    #[test]
    fn non_finite_samples_are_counted_as_invalid_and_never_averaged() {
        let mut run = RunMetrics::new(RunMetricsConfig::new(1.0).unwrap());
        let ok = |t| sample(t, [0.1, 0.2, 0.3], [1.0, 0.0, 0.0], POLY, Some(0.1));
        let bad = [
            sample(0.5, [f64::NAN, 0.0, 0.0], [0.0; 3], POLY, Some(0.1)), // in the transient
            sample(2.0, [0.0, 0.0, f64::INFINITY], [0.0; 3], POLY, Some(0.1)),
            sample(3.0, [0.0; 3], [0.0, f64::NAN, 0.0], POLY, Some(0.1)),
            sample(4.0, [0.0; 3], [0.0; 3], POLY, Some(f64::NAN)),
            sample(f64::NAN, [0.0; 3], [0.0; 3], POLY, Some(0.1)),
        ];
        for b in &bad {
            assert_eq!(run.push(b).unwrap(), SampleClass::Invalid);
        }
        for t in [5.0, 6.0] {
            assert_eq!(run.push(&ok(t)).unwrap(), SampleClass::Used);
        }
        let s = run.summary();
        assert_eq!(s.samples_invalid, 5);
        assert_eq!(s.samples_used, 2);
        assert_eq!(s.samples_excluded_transient, 0);
        assert_eq!(s.rms_q_rad, Some([0.0; 3]));
        assert_eq!(s.mean_q_rad, Some([0.1, 0.2, 0.3]));
        assert_eq!(s.zmp_margin_mean_m, Some(0.1));
        assert_eq!(s.hook_force_xy_peak_n, Some(1.0));
    }

    #[test]
    fn time_must_increase() {
        let mut run = RunMetrics::new(RunMetricsConfig::new(0.0).unwrap());
        let s = |t| sample(t, [0.0; 3], [0.0; 3], POLY, Some(0.1));
        run.push(&s(1.0)).unwrap();
        assert_eq!(
            run.push(&s(1.0)),
            Err(MetricsError::TimeNotIncreasing {
                previous_s: 1.0,
                time_s: 1.0
            })
        );
        assert!(run.push(&s(0.5)).is_err());
        run.push(&s(1.5)).unwrap();
        assert_eq!(run.summary().samples_total, 2);
    }

    #[test]
    fn empty_run_has_null_statistics_in_json() {
        let run = RunMetrics::new(RunMetricsConfig::new(10.0).unwrap());
        let s = run.summary();
        assert_eq!(s.rms_q_rad, None);
        assert_eq!(s.a13_rad, None);
        let json = serde_json::to_value(&s).unwrap();
        assert!(json["rms_q_rad"].is_null());
        assert!(json["zmp_margin_min_m"].is_null());
        assert!(json["pct_time_margin_violation"].is_null());
        assert_eq!(json["samples_used"], 0);
        let back: RunSummaryMetrics = serde_json::from_value(json).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn trot_line_support_leaves_margin_statistics_undefined() {
        let mut run = RunMetrics::new(RunMetricsConfig::new(0.0).unwrap());
        for i in 0..5 {
            run.push(&sample(
                i as f64,
                [0.0; 3],
                [0.0; 3],
                SupportKind::Line,
                Some(-0.01),
            ))
            .unwrap();
        }
        let s = run.summary();
        assert_eq!(s.samples_margin_not_polygon, 5);
        assert_eq!(s.zmp_margin_mean_m, None);
        assert_eq!(s.pct_time_margin_near_boundary, None);
        assert_eq!(s.a13_rad, Some(0.0));
    }

    #[test]
    fn summary_field_names_match_the_study_tables() {
        let json =
            serde_json::to_value(RunMetrics::new(RunMetricsConfig::new(0.0).unwrap()).summary())
                .unwrap();
        for key in [
            "rms_q_rad",
            "a13_rad",
            "hook_force_xy_rms_n",
            "hook_force_xy_peak_n",
            "zmp_margin_mean_m",
            "zmp_margin_min_m",
            "pct_time_margin_near_boundary",
            "pct_time_margin_violation",
            "samples_used",
            "samples_excluded_transient",
            "samples_invalid",
            "samples_margin_not_polygon",
        ] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
    }

    #[test]
    fn config_validation() {
        assert!(RunMetricsConfig::new(f64::NAN).is_err());
        assert!(RunMetricsConfig::new(0.0).is_ok());
        let c = RunMetricsConfig::new(1.0).unwrap();
        assert!(c.with_margin_thresholds_m(0.0, 0.04).is_err());
        assert!(c.with_margin_thresholds_m(f64::INFINITY, 0.0).is_err());
    }
}
