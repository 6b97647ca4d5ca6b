//! Statistics over repetitions of a condition, and the design map's `Delta = UD - D`.
//!
//! A condition (gait x payload x arm configuration) is run several times with different seeds.
//! [`RepetitionStats`] summarises one metric over those runs (mean, sample standard deviation,
//! minimum, maximum, number of runs); runs where the metric is undefined (for example a margin
//! statistic of a run without polygon support) are counted in `n_undefined` and left out.
//! [`DesignDelta`] compares the underdamped (UD) and damped (D) configurations of one gait and
//! payload: `delta = mean(UD) - mean(D)`, the difference of the repetition means.
//!
//! All statistics carry the unit of the metric they summarise.

use serde::{Deserialize, Serialize};

use crate::error::MetricsError;
use crate::run::RunSummaryMetrics;

/// Declares [`SummaryMetric`] from one table: for each metric its variant, its column name
/// (serde), its field in [`RunSummaryMetrics`] and how its value is read, and its doc; the enum,
/// [`SummaryMetric::ALL`], [`SummaryMetric::name`] and [`SummaryMetric::value`] all come from
/// it, so a new metric is one row.
macro_rules! summary_metrics {
    ($($variant:ident, $column:literal, $field:literal, |$run:ident| $value:expr; $doc:literal;)*) => {
        /// A scalar metric of a [`RunSummaryMetrics`], for statistics over repetitions.
        ///
        /// Serialised as `rms_q1_rad`, `rms_q2_rad`, `rms_q3_rad`, or the summary's field name
        /// for the others.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum SummaryMetric {
            $(
                #[doc = $doc]
                #[serde(rename = $column)]
                $variant,
            )*
        }

        impl SummaryMetric {
            /// Every metric, in the order of the study's tables.
            pub const ALL: [SummaryMetric; [$(stringify!($variant)),*].len()] =
                [$(SummaryMetric::$variant),*];

            /// The metric's field name in [`RunSummaryMetrics`] (with the index for the
            /// per-joint arrays).
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$variant => $field,)*
                }
            }

            /// The metric's value in a run summary; `None` when undefined there.
            pub fn value(self, run: &RunSummaryMetrics) -> Option<f64> {
                match self {
                    $(Self::$variant => { let $run = run; $value })*
                }
            }
        }
    };
}

summary_metrics! {
    RmsQ1Rad, "rms_q1_rad", "rms_q_rad[0]", |run| run.rms_q_rad.map(|q| q[0]);
        "`rms_q_rad[0]`, rad.";
    RmsQ2Rad, "rms_q2_rad", "rms_q_rad[1]", |run| run.rms_q_rad.map(|q| q[1]);
        "`rms_q_rad[1]`, rad.";
    RmsQ3Rad, "rms_q3_rad", "rms_q_rad[2]", |run| run.rms_q_rad.map(|q| q[2]);
        "`rms_q_rad[2]`, rad.";
    A13Rad, "a13_rad", "a13_rad", |run| run.a13_rad;
        "`a13_rad`, rad.";
    MeanQ1Rad, "mean_q1_rad", "mean_q_rad[0]", |run| run.mean_q_rad.map(|q| q[0]);
        "`mean_q_rad[0]`, rad: the post-transient mean of q1 (yaw).";
    MeanQ2Rad, "mean_q2_rad", "mean_q_rad[1]", |run| run.mean_q_rad.map(|q| q[1]);
        "`mean_q_rad[1]`, rad.";
    MeanQ3Rad, "mean_q3_rad", "mean_q_rad[2]", |run| run.mean_q_rad.map(|q| q[2]);
        "`mean_q_rad[2]`, rad.";
    RmsEqQ1Rad, "rms_eq_q1_rad", "rms_q_about_equilibrium_rad[0]", |run| run.rms_q_about_equilibrium_rad.map(|q| q[0]);
        "`rms_q_about_equilibrium_rad[0]`, rad.";
    RmsEqQ2Rad, "rms_eq_q2_rad", "rms_q_about_equilibrium_rad[1]", |run| run.rms_q_about_equilibrium_rad.map(|q| q[1]);
        "`rms_q_about_equilibrium_rad[1]`, rad.";
    RmsEqQ3Rad, "rms_eq_q3_rad", "rms_q_about_equilibrium_rad[2]", |run| run.rms_q_about_equilibrium_rad.map(|q| q[2]);
        "`rms_q_about_equilibrium_rad[2]`, rad.";
    A13EqRad, "a13_eq_rad", "a13_about_equilibrium_rad", |run| run.a13_about_equilibrium_rad;
        "`a13_about_equilibrium_rad`, rad.";
    HookForceXyRmsN, "hook_force_xy_rms_n", "hook_force_xy_rms_n", |run| run.hook_force_xy_rms_n;
        "`hook_force_xy_rms_n`, N.";
    HookForceXyPeakN, "hook_force_xy_peak_n", "hook_force_xy_peak_n", |run| run.hook_force_xy_peak_n;
        "`hook_force_xy_peak_n`, N.";
    ZmpMarginMeanM, "zmp_margin_mean_m", "zmp_margin_mean_m", |run| run.zmp_margin_mean_m;
        "`zmp_margin_mean_m`, m.";
    ZmpMarginMinM, "zmp_margin_min_m", "zmp_margin_min_m", |run| run.zmp_margin_min_m;
        "`zmp_margin_min_m`, m.";
    PctTimeMarginNearBoundary, "pct_time_margin_near_boundary", "pct_time_margin_near_boundary", |run| run.pct_time_margin_near_boundary;
        "`pct_time_margin_near_boundary`, percent.";
    PctTimeMarginViolation, "pct_time_margin_violation", "pct_time_margin_violation", |run| run.pct_time_margin_violation;
        "`pct_time_margin_violation`, percent.";
    CopMarginMeanM, "cop_margin_mean_m", "cop_margin_mean_m", |run| run.cop_margin_mean_m;
        "`cop_margin_mean_m`, m.";
    CopMarginMinM, "cop_margin_min_m", "cop_margin_min_m", |run| run.cop_margin_min_m;
        "`cop_margin_min_m`, m.";
    PctTimeCopMarginNearBoundary, "pct_time_cop_margin_near_boundary", "pct_time_cop_margin_near_boundary", |run| run.pct_time_cop_margin_near_boundary;
        "`pct_time_cop_margin_near_boundary`, percent.";
    ZmpCopDistanceRmsM, "zmp_cop_distance_rms_m", "zmp_cop_distance_rms_m", |run| run.zmp_cop_distance_rms_m;
        "`zmp_cop_distance_rms_m`, m.";
    ZmpCopDistanceMaxM, "zmp_cop_distance_max_m", "zmp_cop_distance_max_m", |run| run.zmp_cop_distance_max_m;
        "`zmp_cop_distance_max_m`, m.";
    PctTimeStaticHookMarginNearBoundary, "pct_time_static_hook_margin_near_boundary", "pct_time_static_hook_margin_near_boundary", |run| run.pct_time_static_hook_margin_near_boundary;
        "`pct_time_static_hook_margin_near_boundary`, percent.";
    CartZmpMarginMeanM, "cart_zmp_margin_mean_m", "cart_zmp_margin_mean_m", |run| run.cart_zmp_margin_mean_m;
        "`cart_zmp_margin_mean_m`, m: the cart-table ZMP's margin (the study's controller code).";
    CartZmpMarginMinM, "cart_zmp_margin_min_m", "cart_zmp_margin_min_m", |run| run.cart_zmp_margin_min_m;
        "`cart_zmp_margin_min_m`, m.";
    CartZmpPctTimeMarginNearBoundary, "cart_zmp_pct_time_margin_near_boundary", "cart_zmp_pct_time_margin_near_boundary", |run| run.cart_zmp_pct_time_margin_near_boundary;
        "`cart_zmp_pct_time_margin_near_boundary`, percent.";
    CartZmpPctTimeMarginViolation, "cart_zmp_pct_time_margin_violation", "cart_zmp_pct_time_margin_violation", |run| run.cart_zmp_pct_time_margin_violation;
        "`cart_zmp_pct_time_margin_violation`, percent.";
    RmsEndQ1Rad, "rms_end_q1_rad", "rms_q_about_transient_end_rad[0]", |run| run.rms_q_about_transient_end_rad.map(|q| q[0]);
        "`rms_q_about_transient_end_rad[0]`, rad.";
    RmsEndQ2Rad, "rms_end_q2_rad", "rms_q_about_transient_end_rad[1]", |run| run.rms_q_about_transient_end_rad.map(|q| q[1]);
        "`rms_q_about_transient_end_rad[1]`, rad.";
    RmsEndQ3Rad, "rms_end_q3_rad", "rms_q_about_transient_end_rad[2]", |run| run.rms_q_about_transient_end_rad.map(|q| q[2]);
        "`rms_q_about_transient_end_rad[2]`, rad.";
}

impl SummaryMetric {
    /// The three quantities of the study's design map, in its panel order: % time with margin
    /// below 0.04 m, % time below 0 (both meaningful for crawls only), A13 (all gaits).
    pub const DESIGN_MAP: [SummaryMetric; 3] = [
        SummaryMetric::PctTimeMarginNearBoundary,
        SummaryMetric::PctTimeMarginViolation,
        SummaryMetric::A13Rad,
    ];
}

/// Mean and dispersion of one metric over the repetitions of a condition.
///
/// ```
/// use pacc_metrics::RepetitionStats;
/// let a13 = RepetitionStats::from_values("a13_rad", [0.10, 0.12, 0.14])?;
/// assert_eq!(a13.n, 3);
/// assert!((a13.mean - 0.12).abs() < 1e-15);
/// assert!((a13.std_sample.unwrap() - 0.02).abs() < 1e-15);
/// assert_eq!((a13.min, a13.max), (0.10, 0.14));
/// // Undefined values (None) are counted and left out.
/// let pct = RepetitionStats::from_values("pct", [Some(2.0), None, Some(4.0)])?;
/// assert_eq!((pct.n, pct.n_undefined, pct.mean), (2, 1, 3.0));
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RepetitionStats {
    /// Number of repetitions with a defined value.
    pub n: usize,
    /// Number of repetitions where the value was undefined (left out).
    pub n_undefined: usize,
    /// Mean over the defined values.
    pub mean: f64,
    /// Sample standard deviation (divisor `n - 1`); `None` when `n < 2`.
    pub std_sample: Option<f64>,
    /// Smallest defined value.
    pub min: f64,
    /// Largest defined value.
    pub max: f64,
}

impl RepetitionStats {
    /// Statistics of `values` (plain `f64` or `Option<f64>`, `None` = undefined) of the
    /// quantity named `field`.
    ///
    /// # Errors
    /// A non-finite value, or no defined value at all.
    pub fn from_values<I, T>(field: &'static str, values: I) -> Result<Self, MetricsError>
    where
        I: IntoIterator<Item = T>,
        T: Into<Option<f64>>,
    {
        let mut n = 0usize;
        let mut n_undefined = 0usize;
        let mut mean = 0.0;
        let mut m2 = 0.0;
        let mut min = f64::INFINITY;
        let mut max = f64::NEG_INFINITY;
        for value in values {
            let Some(x) = value.into() else {
                n_undefined += 1;
                continue;
            };
            if !x.is_finite() {
                return Err(MetricsError::NonFinite { field, value: x });
            }
            n += 1;
            let d = x - mean;
            mean += d / n as f64;
            m2 += d * (x - mean);
            min = min.min(x);
            max = max.max(x);
        }
        if n == 0 {
            return Err(MetricsError::NoDefinedValues {
                field,
                count: n_undefined,
            });
        }
        Ok(Self {
            n,
            n_undefined,
            mean,
            std_sample: (n >= 2).then(|| (m2 / (n - 1) as f64).sqrt()),
            min,
            max,
        })
    }

    /// Statistics of `metric` over the run summaries of one condition's repetitions.
    ///
    /// # Errors
    /// As [`RepetitionStats::from_values`].
    pub fn from_runs(
        metric: SummaryMetric,
        runs: &[RunSummaryMetrics],
    ) -> Result<Self, MetricsError> {
        Self::from_values(metric.name(), runs.iter().map(|run| metric.value(run)))
    }
}

/// One design-map cell: `delta = ud.mean - d.mean` for one gait and payload, with Welch's
/// unequal-variance t interval and test (the D and UD runs have their own seeds, so the
/// comparison is unpaired).
///
/// ```
/// use pacc_metrics::{DesignDelta, RepetitionStats};
/// let ud = RepetitionStats::from_values("a13_rad", [0.30, 0.34, 0.32])?;
/// let d = RepetitionStats::from_values("a13_rad", [0.10, 0.11, 0.12])?;
/// let cell = DesignDelta::new(ud, d);
/// assert!((cell.delta - 0.21).abs() < 1e-12);
/// let welch = cell.welch.unwrap();
/// let (lo, hi) = welch.ci95;
/// assert!(lo > 0.15 && hi < 0.27 && welch.p_value < 0.001);
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DesignDelta {
    /// Statistics of the underdamped configuration.
    pub ud: RepetitionStats,
    /// Statistics of the damped (reference) configuration.
    pub d: RepetitionStats,
    /// `ud.mean - d.mean`, in the metric's unit.
    pub delta: f64,
    /// Standard error of `delta`, `sqrt(s_ud^2 / n_ud + s_d^2 / n_d)`; `None` when either side
    /// has fewer than two repetitions.
    pub delta_std_error: Option<f64>,
    /// Welch's t interval and test of `delta` (`None` when either side has fewer than two
    /// repetitions, or both have no spread).
    #[serde(default)]
    pub welch: Option<WelchTest>,
}

/// Welch's t interval and test of a difference of two means.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WelchTest {
    /// Welch-Satterthwaite degrees of freedom.
    pub dof: f64,
    /// 95 % confidence interval of the difference, in the metric's unit.
    pub ci95: (f64, f64),
    /// Two-sided p-value of "no difference".
    pub p_value: f64,
}

impl WelchTest {
    /// The test of `delta` with the two sides' variances of the mean `v_a = s_a^2 / n_a`.
    fn new(delta: f64, a: &RepetitionStats, b: &RepetitionStats) -> Option<Self> {
        let (sa, sb) = (a.std_sample?, b.std_sample?);
        let (va, vb) = (sa * sa / a.n as f64, sb * sb / b.n as f64);
        let se2 = va + vb;
        if !(se2 > 0.0 && se2.is_finite()) {
            return None;
        }
        let dof = se2 * se2 / (va * va / (a.n as f64 - 1.0) + vb * vb / (b.n as f64 - 1.0));
        let se = se2.sqrt();
        let half = crate::stats::student_t_critical(0.95, dof) * se;
        Some(WelchTest {
            dof,
            ci95: (delta - half, delta + half),
            p_value: crate::stats::student_t_two_sided_p(delta / se, dof),
        })
    }
}

impl DesignDelta {
    /// Compares the UD and D statistics of one metric.
    pub fn new(ud: RepetitionStats, d: RepetitionStats) -> Self {
        let delta_std_error = match (ud.std_sample, d.std_sample) {
            (Some(s_ud), Some(s_d)) => {
                Some((s_ud * s_ud / ud.n as f64 + s_d * s_d / d.n as f64).sqrt())
            }
            _ => None,
        };
        let delta = ud.mean - d.mean;
        Self {
            ud,
            d,
            delta,
            delta_std_error,
            welch: WelchTest::new(delta, &ud, &d),
        }
    }

    /// Compares `metric` between the UD and D repetitions of one gait and payload.
    ///
    /// # Errors
    /// As [`RepetitionStats::from_values`], for either side.
    pub fn from_runs(
        metric: SummaryMetric,
        ud_runs: &[RunSummaryMetrics],
        d_runs: &[RunSummaryMetrics],
    ) -> Result<Self, MetricsError> {
        Ok(Self::new(
            RepetitionStats::from_runs(metric, ud_runs)?,
            RepetitionStats::from_runs(metric, d_runs)?,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{MetricsSample, RunMetrics, RunMetricsConfig};
    use crate::support::{SignedMargin, SupportKind};

    /// A run whose q1 alternates +-amp (RMS amp) and whose margins are `margins_m`.
    fn run(amp_q1: f64, margins_m: &[f64], kind: SupportKind) -> RunSummaryMetrics {
        let mut metrics = RunMetrics::new(RunMetricsConfig::new(0.0).unwrap());
        for (i, &m) in margins_m.iter().enumerate() {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            metrics
                .push(&MetricsSample {
                    time_s: i as f64,
                    arm_q_rad: [sign * amp_q1, 0.0, 0.0],
                    hook_force_w_n: [0.0; 3],
                    pressure: None,
                    zmp_margin: SignedMargin {
                        kind,
                        margin_m: Some(m),
                    },
                })
                .unwrap();
        }
        metrics.summary()
    }

    #[test]
    fn repetition_statistics_known_values() {
        let s = RepetitionStats::from_values("x", [1.0, 2.0, 3.0, 6.0]).unwrap();
        assert_eq!(s.n, 4);
        assert_eq!(s.mean, 3.0);
        // sum of squared deviations 4 + 1 + 0 + 9 = 14, / 3.
        assert!((s.std_sample.unwrap() - (14.0_f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!((s.min, s.max), (1.0, 6.0));
        let one = RepetitionStats::from_values("x", [5.0]).unwrap();
        assert_eq!(one.std_sample, None);
    }

    #[test]
    fn undefined_and_invalid_values() {
        assert_eq!(
            RepetitionStats::from_values("pct_time_margin_violation", [None::<f64>, None]),
            Err(MetricsError::NoDefinedValues {
                field: "pct_time_margin_violation",
                count: 2
            })
        );
        assert!(RepetitionStats::from_values("x", Vec::<f64>::new()).is_err());
        match RepetitionStats::from_values("x", [1.0, f64::NAN]) {
            Err(MetricsError::NonFinite { field, value }) => {
                assert_eq!(field, "x");
                assert!(value.is_nan());
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn design_delta_from_runs() {
        // UD: q1 amplitude 0.3, 0.5 (A13 = amplitude); D: 0.1, 0.1.
        let margins = [0.1, 0.03, -0.01, 0.2];
        let ud = [
            run(0.3, &margins, SupportKind::Polygon),
            run(0.5, &margins, SupportKind::Polygon),
        ];
        let d = [
            run(0.1, &[0.1, 0.1, 0.1, 0.1], SupportKind::Polygon),
            run(0.1, &[0.1, 0.1, 0.1, 0.03], SupportKind::Polygon),
        ];
        let a13 = DesignDelta::from_runs(SummaryMetric::A13Rad, &ud, &d).unwrap();
        assert!((a13.delta - 0.3).abs() < 1e-12);
        assert!((a13.ud.std_sample.unwrap() - 0.02_f64.sqrt()).abs() < 1e-12);
        // Std error = sqrt(0.02 / 2 + 0 / 2) = 0.1.
        assert!((a13.delta_std_error.unwrap() - 0.1).abs() < 1e-12);
        let near =
            DesignDelta::from_runs(SummaryMetric::PctTimeMarginNearBoundary, &ud, &d).unwrap();
        // UD: 50 % in both runs; D: 0 % and 25 %.
        assert!((near.delta - (50.0 - 12.5)).abs() < 1e-12);
        let viol = DesignDelta::from_runs(SummaryMetric::PctTimeMarginViolation, &ud, &d).unwrap();
        assert!((viol.delta - 25.0).abs() < 1e-12);
    }

    #[test]
    fn trot_margin_delta_is_undefined_but_a13_is_not() {
        let trot = [run(0.2, &[0.1, -0.1], SupportKind::Line)];
        assert!(matches!(
            DesignDelta::from_runs(SummaryMetric::PctTimeMarginViolation, &trot, &trot),
            Err(MetricsError::NoDefinedValues { count: 1, .. })
        ));
        let a13 = DesignDelta::from_runs(SummaryMetric::A13Rad, &trot, &trot).unwrap();
        assert_eq!(a13.delta, 0.0);
        assert_eq!(a13.delta_std_error, None);
    }

    #[test]
    fn metrics_serialise_by_their_summary_names() {
        let json = serde_json::to_string(&SummaryMetric::DESIGN_MAP).unwrap();
        assert_eq!(
            json,
            r#"["pct_time_margin_near_boundary","pct_time_margin_violation","a13_rad"]"#
        );
        let back: SummaryMetric = serde_json::from_str(r#""rms_q2_rad""#).unwrap();
        assert_eq!(back, SummaryMetric::RmsQ2Rad);
    }

    #[test]
    fn metric_names_are_summary_json_keys() {
        let summary = run(0.1, &[0.1], SupportKind::Polygon);
        let json = serde_json::to_value(&summary).unwrap();
        // `field` or `field[i]` (an entry of an array field).
        for metric in SummaryMetric::ALL {
            let name = metric.name();
            let in_json = match name.split_once('[') {
                Some((field, rest)) => {
                    let i: usize = rest.trim_end_matches(']').parse().unwrap();
                    json[field][i].as_f64()
                }
                None => json[name].as_f64(),
            };
            assert_eq!(in_json, metric.value(&summary), "{name}");
        }
    }
}
