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

/// A scalar metric of a [`RunSummaryMetrics`], for statistics over repetitions.
///
/// Serialised as `rms_q1_rad`, `rms_q2_rad`, `rms_q3_rad`, or the summary's field name for the
/// others.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SummaryMetric {
    /// `rms_q_rad[0]`, rad.
    #[serde(rename = "rms_q1_rad")]
    RmsQ1Rad,
    /// `rms_q_rad[1]`, rad.
    #[serde(rename = "rms_q2_rad")]
    RmsQ2Rad,
    /// `rms_q_rad[2]`, rad.
    #[serde(rename = "rms_q3_rad")]
    RmsQ3Rad,
    /// `a13_rad`, rad.
    #[serde(rename = "a13_rad")]
    A13Rad,
    /// `mean_q_rad[0]`, rad: the post-transient mean of q1 (yaw).
    #[serde(rename = "mean_q1_rad")]
    MeanQ1Rad,
    /// `mean_q_rad[1]`, rad.
    #[serde(rename = "mean_q2_rad")]
    MeanQ2Rad,
    /// `mean_q_rad[2]`, rad.
    #[serde(rename = "mean_q3_rad")]
    MeanQ3Rad,
    /// `rms_q_about_equilibrium_rad[0]`, rad.
    #[serde(rename = "rms_eq_q1_rad")]
    RmsEqQ1Rad,
    /// `rms_q_about_equilibrium_rad[1]`, rad.
    #[serde(rename = "rms_eq_q2_rad")]
    RmsEqQ2Rad,
    /// `rms_q_about_equilibrium_rad[2]`, rad.
    #[serde(rename = "rms_eq_q3_rad")]
    RmsEqQ3Rad,
    /// `a13_about_equilibrium_rad`, rad.
    #[serde(rename = "a13_eq_rad")]
    A13EqRad,
    /// `ee_force_xy_rms_n`, N.
    #[serde(rename = "ee_force_xy_rms_n")]
    EeForceXyRmsN,
    /// `ee_force_xy_peak_n`, N.
    #[serde(rename = "ee_force_xy_peak_n")]
    EeForceXyPeakN,
    /// `zmp_margin_mean_m`, m.
    #[serde(rename = "zmp_margin_mean_m")]
    ZmpMarginMeanM,
    /// `zmp_margin_min_m`, m.
    #[serde(rename = "zmp_margin_min_m")]
    ZmpMarginMinM,
    /// `pct_time_margin_below_0_04`, percent.
    #[serde(rename = "pct_time_margin_below_0_04")]
    PctTimeMarginBelow0_04,
    /// `pct_time_margin_below_0`, percent.
    #[serde(rename = "pct_time_margin_below_0")]
    PctTimeMarginBelow0,
    /// `cop_margin_mean_m`, m.
    #[serde(rename = "cop_margin_mean_m")]
    CopMarginMeanM,
    /// `cop_margin_min_m`, m.
    #[serde(rename = "cop_margin_min_m")]
    CopMarginMinM,
    /// `pct_time_cop_margin_below_0_04`, percent.
    #[serde(rename = "pct_time_cop_margin_below_0_04")]
    PctTimeCopMarginBelow0_04,
    /// `zmp_cop_distance_rms_m`, m.
    #[serde(rename = "zmp_cop_distance_rms_m")]
    ZmpCopDistanceRmsM,
    /// `zmp_cop_distance_max_m`, m.
    #[serde(rename = "zmp_cop_distance_max_m")]
    ZmpCopDistanceMaxM,
    /// `pct_time_static_hook_margin_below_0_04`, percent.
    #[serde(rename = "pct_time_static_hook_margin_below_0_04")]
    PctTimeStaticHookMarginBelow0_04,
    /// `cart_zmp_margin_mean_m`, m: the cart-table ZMP's margin (the study's controller code).
    #[serde(rename = "cart_zmp_margin_mean_m")]
    CartZmpMarginMeanM,
    /// `cart_zmp_margin_min_m`, m.
    #[serde(rename = "cart_zmp_margin_min_m")]
    CartZmpMarginMinM,
    /// `cart_zmp_pct_time_margin_below_0_04`, percent.
    #[serde(rename = "cart_zmp_pct_time_margin_below_0_04")]
    CartZmpPctTimeMarginBelow0_04,
    /// `cart_zmp_pct_time_margin_below_0`, percent.
    #[serde(rename = "cart_zmp_pct_time_margin_below_0")]
    CartZmpPctTimeMarginBelow0,
    /// `rms_q_about_transient_end_rad[0]`, rad.
    #[serde(rename = "rms_end_q1_rad")]
    RmsEndQ1Rad,
    /// `rms_q_about_transient_end_rad[1]`, rad.
    #[serde(rename = "rms_end_q2_rad")]
    RmsEndQ2Rad,
    /// `rms_q_about_transient_end_rad[2]`, rad.
    #[serde(rename = "rms_end_q3_rad")]
    RmsEndQ3Rad,
}

impl SummaryMetric {
    /// Every metric, in the order of the study's tables.
    pub const ALL: [SummaryMetric; 30] = [
        SummaryMetric::RmsQ1Rad,
        SummaryMetric::RmsQ2Rad,
        SummaryMetric::RmsQ3Rad,
        SummaryMetric::A13Rad,
        SummaryMetric::MeanQ1Rad,
        SummaryMetric::MeanQ2Rad,
        SummaryMetric::MeanQ3Rad,
        SummaryMetric::RmsEqQ1Rad,
        SummaryMetric::RmsEqQ2Rad,
        SummaryMetric::RmsEqQ3Rad,
        SummaryMetric::A13EqRad,
        SummaryMetric::EeForceXyRmsN,
        SummaryMetric::EeForceXyPeakN,
        SummaryMetric::ZmpMarginMeanM,
        SummaryMetric::ZmpMarginMinM,
        SummaryMetric::PctTimeMarginBelow0_04,
        SummaryMetric::PctTimeMarginBelow0,
        SummaryMetric::CopMarginMeanM,
        SummaryMetric::CopMarginMinM,
        SummaryMetric::PctTimeCopMarginBelow0_04,
        SummaryMetric::ZmpCopDistanceRmsM,
        SummaryMetric::ZmpCopDistanceMaxM,
        SummaryMetric::PctTimeStaticHookMarginBelow0_04,
        SummaryMetric::CartZmpMarginMeanM,
        SummaryMetric::CartZmpMarginMinM,
        SummaryMetric::CartZmpPctTimeMarginBelow0_04,
        SummaryMetric::CartZmpPctTimeMarginBelow0,
        SummaryMetric::RmsEndQ1Rad,
        SummaryMetric::RmsEndQ2Rad,
        SummaryMetric::RmsEndQ3Rad,
    ];

    /// The three quantities of the study's design map, in its panel order: % time with margin
    /// below 0.04 m, % time below 0 (both meaningful for crawls only), A13 (all gaits).
    pub const DESIGN_MAP: [SummaryMetric; 3] = [
        SummaryMetric::PctTimeMarginBelow0_04,
        SummaryMetric::PctTimeMarginBelow0,
        SummaryMetric::A13Rad,
    ];

    /// The metric's field name in [`RunSummaryMetrics`] (with the index for `rms_q_rad`).
    pub fn name(self) -> &'static str {
        match self {
            Self::RmsQ1Rad => "rms_q_rad[0]",
            Self::RmsQ2Rad => "rms_q_rad[1]",
            Self::RmsQ3Rad => "rms_q_rad[2]",
            Self::A13Rad => "a13_rad",
            Self::MeanQ1Rad => "mean_q_rad[0]",
            Self::MeanQ2Rad => "mean_q_rad[1]",
            Self::MeanQ3Rad => "mean_q_rad[2]",
            Self::RmsEqQ1Rad => "rms_q_about_equilibrium_rad[0]",
            Self::RmsEqQ2Rad => "rms_q_about_equilibrium_rad[1]",
            Self::RmsEqQ3Rad => "rms_q_about_equilibrium_rad[2]",
            Self::A13EqRad => "a13_about_equilibrium_rad",
            Self::EeForceXyRmsN => "ee_force_xy_rms_n",
            Self::EeForceXyPeakN => "ee_force_xy_peak_n",
            Self::ZmpMarginMeanM => "zmp_margin_mean_m",
            Self::ZmpMarginMinM => "zmp_margin_min_m",
            Self::PctTimeMarginBelow0_04 => "pct_time_margin_below_0_04",
            Self::PctTimeMarginBelow0 => "pct_time_margin_below_0",
            Self::CopMarginMeanM => "cop_margin_mean_m",
            Self::CopMarginMinM => "cop_margin_min_m",
            Self::PctTimeCopMarginBelow0_04 => "pct_time_cop_margin_below_0_04",
            Self::ZmpCopDistanceRmsM => "zmp_cop_distance_rms_m",
            Self::ZmpCopDistanceMaxM => "zmp_cop_distance_max_m",
            Self::PctTimeStaticHookMarginBelow0_04 => "pct_time_static_hook_margin_below_0_04",
            Self::CartZmpMarginMeanM => "cart_zmp_margin_mean_m",
            Self::CartZmpMarginMinM => "cart_zmp_margin_min_m",
            Self::CartZmpPctTimeMarginBelow0_04 => "cart_zmp_pct_time_margin_below_0_04",
            Self::CartZmpPctTimeMarginBelow0 => "cart_zmp_pct_time_margin_below_0",
            Self::RmsEndQ1Rad => "rms_q_about_transient_end_rad[0]",
            Self::RmsEndQ2Rad => "rms_q_about_transient_end_rad[1]",
            Self::RmsEndQ3Rad => "rms_q_about_transient_end_rad[2]",
        }
    }

    /// The metric's value in a run summary; `None` when undefined there.
    pub fn value(self, run: &RunSummaryMetrics) -> Option<f64> {
        match self {
            Self::RmsQ1Rad => run.rms_q_rad.map(|q| q[0]),
            Self::RmsQ2Rad => run.rms_q_rad.map(|q| q[1]),
            Self::RmsQ3Rad => run.rms_q_rad.map(|q| q[2]),
            Self::A13Rad => run.a13_rad,
            Self::MeanQ1Rad => run.mean_q_rad.map(|q| q[0]),
            Self::MeanQ2Rad => run.mean_q_rad.map(|q| q[1]),
            Self::MeanQ3Rad => run.mean_q_rad.map(|q| q[2]),
            Self::RmsEqQ1Rad => run.rms_q_about_equilibrium_rad.map(|q| q[0]),
            Self::RmsEqQ2Rad => run.rms_q_about_equilibrium_rad.map(|q| q[1]),
            Self::RmsEqQ3Rad => run.rms_q_about_equilibrium_rad.map(|q| q[2]),
            Self::A13EqRad => run.a13_about_equilibrium_rad,
            Self::EeForceXyRmsN => run.ee_force_xy_rms_n,
            Self::EeForceXyPeakN => run.ee_force_xy_peak_n,
            Self::ZmpMarginMeanM => run.zmp_margin_mean_m,
            Self::ZmpMarginMinM => run.zmp_margin_min_m,
            Self::PctTimeMarginBelow0_04 => run.pct_time_margin_below_0_04,
            Self::PctTimeMarginBelow0 => run.pct_time_margin_below_0,
            Self::CopMarginMeanM => run.cop_margin_mean_m,
            Self::CopMarginMinM => run.cop_margin_min_m,
            Self::PctTimeCopMarginBelow0_04 => run.pct_time_cop_margin_below_0_04,
            Self::ZmpCopDistanceRmsM => run.zmp_cop_distance_rms_m,
            Self::ZmpCopDistanceMaxM => run.zmp_cop_distance_max_m,
            Self::PctTimeStaticHookMarginBelow0_04 => run.pct_time_static_hook_margin_below_0_04,
            Self::CartZmpMarginMeanM => run.cart_zmp_margin_mean_m,
            Self::CartZmpMarginMinM => run.cart_zmp_margin_min_m,
            Self::CartZmpPctTimeMarginBelow0_04 => run.cart_zmp_pct_time_margin_below_0_04,
            Self::CartZmpPctTimeMarginBelow0 => run.cart_zmp_pct_time_margin_below_0,
            Self::RmsEndQ1Rad => run.rms_q_about_transient_end_rad.map(|q| q[0]),
            Self::RmsEndQ2Rad => run.rms_q_about_transient_end_rad.map(|q| q[1]),
            Self::RmsEndQ3Rad => run.rms_q_about_transient_end_rad.map(|q| q[2]),
        }
    }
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

/// One design-map cell: `delta = ud.mean - d.mean` for one gait and payload.
///
/// ```
/// use pacc_metrics::{DesignDelta, RepetitionStats};
/// let ud = RepetitionStats::from_values("a13_rad", [0.30, 0.34, 0.32])?;
/// let d = RepetitionStats::from_values("a13_rad", [0.10, 0.11, 0.12])?;
/// let cell = DesignDelta::new(ud, d);
/// assert!((cell.delta - 0.21).abs() < 1e-12);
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
        Self {
            ud,
            d,
            delta: ud.mean - d.mean,
            delta_std_error,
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
                    ee_force_w_n: [0.0; 3],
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
            RepetitionStats::from_values("pct_time_margin_below_0", [None::<f64>, None]),
            Err(MetricsError::NoDefinedValues {
                field: "pct_time_margin_below_0",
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
        let near = DesignDelta::from_runs(SummaryMetric::PctTimeMarginBelow0_04, &ud, &d).unwrap();
        // UD: 50 % in both runs; D: 0 % and 25 %.
        assert!((near.delta - (50.0 - 12.5)).abs() < 1e-12);
        let viol = DesignDelta::from_runs(SummaryMetric::PctTimeMarginBelow0, &ud, &d).unwrap();
        assert!((viol.delta - 25.0).abs() < 1e-12);
    }

    #[test]
    fn trot_margin_delta_is_undefined_but_a13_is_not() {
        let trot = [run(0.2, &[0.1, -0.1], SupportKind::Line)];
        assert!(matches!(
            DesignDelta::from_runs(SummaryMetric::PctTimeMarginBelow0, &trot, &trot),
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
            r#"["pct_time_margin_below_0_04","pct_time_margin_below_0","a13_rad"]"#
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
