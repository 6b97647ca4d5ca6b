//! Streaming statistics of a scalar series: no stored time series, no allocation.

use crate::error::{ensure_finite, MetricsError};

/// Count, mean, spread, RMS, minimum and maximum of a stream of finite values, updated one value
/// at a time with Welford's numerically stable recurrence:
///
/// ```text
/// n += 1;  d = x - mean;  mean += d / n;  M2 += d * (x - mean)
/// ```
///
/// so `M2 = sum((x - mean)^2)` without the cancellation of `sum(x^2) - n mean^2`.
///
/// ```
/// use pacc_metrics::RunningStats;
/// let mut s = RunningStats::new();
/// for x in [1.0, 2.0, 3.0, 4.0] {
///     s.push(x)?;
/// }
/// assert_eq!(s.mean(), Some(2.5));
/// assert_eq!(s.rms_about_mean(), Some(1.25_f64.sqrt())); // sqrt(mean((x - 2.5)^2))
/// assert_eq!(s.rms(), Some(7.5_f64.sqrt()));             // sqrt(mean(x^2))
/// assert_eq!((s.min(), s.max()), (Some(1.0), Some(4.0)));
/// assert!(s.push(f64::NAN).is_err());
/// assert_eq!(s.count(), 4);
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningStats {
    count: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl RunningStats {
    /// No values yet.
    pub fn new() -> Self {
        Self {
            count: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    /// Adds one value.
    ///
    /// # Errors
    /// A non-finite value, which is not added.
    pub fn push(&mut self, value: f64) -> Result<(), MetricsError> {
        self.add_finite(ensure_finite("value", value)?);
        Ok(())
    }

    /// Adds a value known to be finite.
    pub(crate) fn add_finite(&mut self, x: f64) {
        debug_assert!(x.is_finite());
        self.count += 1;
        let d = x - self.mean;
        self.mean += d / self.count as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Number of values added.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Arithmetic mean; `None` without values.
    pub fn mean(&self) -> Option<f64> {
        self.defined(self.mean)
    }

    /// Smallest value; `None` without values.
    pub fn min(&self) -> Option<f64> {
        self.defined(self.min)
    }

    /// Largest value; `None` without values.
    pub fn max(&self) -> Option<f64> {
        self.defined(self.max)
    }

    /// Population variance `mean((x - mean)^2)`; `None` without values.
    pub fn variance_population(&self) -> Option<f64> {
        self.defined(self.m2 / self.count as f64)
    }

    /// RMS about the mean, `sqrt(mean((x - mean)^2))` (the study's oscillation RMS);
    /// `None` without values.
    pub fn rms_about_mean(&self) -> Option<f64> {
        self.variance_population().map(f64::sqrt)
    }

    /// RMS about zero, `sqrt(mean(x^2)) = sqrt(mean^2 + variance)`; `None` without values.
    pub fn rms(&self) -> Option<f64> {
        self.variance_population()
            .map(|var| (self.mean * self.mean + var).sqrt())
    }

    /// Sample standard deviation (divisor `n - 1`); `None` with fewer than two values.
    pub fn std_sample(&self) -> Option<f64> {
        (self.count >= 2).then(|| (self.m2 / (self.count - 1) as f64).sqrt())
    }

    fn defined(&self, value: f64) -> Option<f64> {
        (self.count > 0).then_some(value)
    }
}

impl Default for RunningStats {
    fn default() -> Self {
        Self::new()
    }
}

/// How many values of a stream fall strictly below a threshold.
///
/// ```
/// use pacc_metrics::FractionBelow;
/// let mut near = FractionBelow::new(0.04)?;
/// for margin_m in [0.10, 0.03, 0.04, -0.01] {
///     near.push(margin_m)?;
/// }
/// assert_eq!(near.below(), 2); // 0.03 and -0.01; 0.04 itself is not below
/// assert_eq!(near.percent_below(), Some(50.0));
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FractionBelow {
    threshold: f64,
    below: u64,
    total: u64,
}

impl FractionBelow {
    /// Counts values `< threshold`.
    ///
    /// # Errors
    /// A non-finite threshold.
    pub fn new(threshold: f64) -> Result<Self, MetricsError> {
        Ok(Self::with_finite_threshold(ensure_finite(
            "threshold",
            threshold,
        )?))
    }

    /// Counts values `< threshold`, for a threshold known to be finite.
    pub(crate) fn with_finite_threshold(threshold: f64) -> Self {
        debug_assert!(threshold.is_finite());
        Self {
            threshold,
            below: 0,
            total: 0,
        }
    }

    /// Adds one value.
    ///
    /// # Errors
    /// A non-finite value, which is not counted.
    pub fn push(&mut self, value: f64) -> Result<(), MetricsError> {
        self.add_finite(ensure_finite("value", value)?);
        Ok(())
    }

    pub(crate) fn add_finite(&mut self, x: f64) {
        debug_assert!(x.is_finite());
        self.total += 1;
        if x < self.threshold {
            self.below += 1;
        }
    }

    /// The threshold.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// Number of values strictly below the threshold.
    pub fn below(&self) -> u64 {
        self.below
    }

    /// Number of values counted.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// `100 * below / total`, in percent (0..100); `None` without values.
    pub fn percent_below(&self) -> Option<f64> {
        (self.total > 0).then(|| 100.0 * self.below as f64 / self.total as f64)
    }
}

/// `ln Γ(x)` for `x > 0` (Lanczos approximation, g = 7, nine coefficients; relative error
/// below 1e-13 on the range the t distribution needs).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 - x) = π / sin(π x).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function `I_x(a, b)` (continued fraction, modified Lentz).
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    // The fraction converges fast for x < (a + 1) / (a + b + 2); use the symmetry otherwise.
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    const TINY: f64 = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    d = if d.abs() < TINY { TINY } else { d };
    d = 1.0 / d;
    let mut f = d;
    for m in 1..300 {
        let m = m as f64;
        for num in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + num * d;
            d = if d.abs() < TINY { TINY } else { d };
            c = 1.0 + num / c;
            c = if c.abs() < TINY { TINY } else { c };
            d = 1.0 / d;
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-15 {
            break;
        }
    }
    front * f / a
}

/// Two-sided p-value of Student's t statistic `t` with `dof` degrees of freedom (`dof > 0`):
/// the probability of a |T| at least as large under the null hypothesis.
///
/// ```
/// use pacc_metrics::stats::student_t_two_sided_p;
/// assert!((student_t_two_sided_p(2.0, 10.0) - 0.073388).abs() < 1e-6);
/// assert!((student_t_two_sided_p(0.0, 3.0) - 1.0).abs() < 1e-12);
/// ```
pub fn student_t_two_sided_p(t: f64, dof: f64) -> f64 {
    if !(t.is_finite() && dof > 0.0) {
        return f64::NAN;
    }
    incomplete_beta(dof / (dof + t * t), 0.5 * dof, 0.5)
}

/// The `t` with a two-sided p-value of `1 - level` (e.g. `level = 0.95`: the 97.5 % quantile)
/// for `dof > 0` degrees of freedom, by bisection to 1e-10.
///
/// ```
/// use pacc_metrics::stats::student_t_critical;
/// assert!((student_t_critical(0.95, 2.0) - 4.302653).abs() < 1e-6);
/// assert!((student_t_critical(0.95, 1e6) - 1.959966).abs() < 1e-5);
/// ```
pub fn student_t_critical(level: f64, dof: f64) -> f64 {
    if !(level > 0.0 && level < 1.0 && dof > 0.0) {
        return f64::NAN;
    }
    let (mut lo, mut hi) = (0.0_f64, 1e4_f64);
    while hi - lo > 1e-10 * hi.max(1.0) {
        let mid = 0.5 * (lo + hi);
        if student_t_two_sided_p(mid, dof) > 1.0 - level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    #[test]
    fn student_t_matches_tabulated_values() {
        for (dof, t) in [
            (1.0, 12.706205),
            (4.0, 2.776445),
            (10.0, 2.228139),
            (30.0, 2.042272),
        ] {
            assert!((student_t_critical(0.95, dof) - t).abs() < 1e-5, "{dof}");
        }
        assert!((student_t_critical(0.99, 5.0) - 4.032143).abs() < 1e-5);
        assert!((student_t_two_sided_p(3.0, 2.0) - 0.095466).abs() < 1e-5);
        // Fractional degrees of freedom (Welch) lie between their neighbours.
        let t = student_t_critical(0.95, 3.5);
        assert!(t < student_t_critical(0.95, 3.0) && t > student_t_critical(0.95, 4.0));
        assert!(student_t_two_sided_p(f64::NAN, 3.0).is_nan());
        assert!(student_t_critical(0.95, 0.0).is_nan());
    }

    use super::*;
    use proptest::prelude::*;

    /// Straightforward two-pass reference.
    fn two_pass(xs: &[f64]) -> (f64, f64, f64, f64, f64) {
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let rms = (xs.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        let min = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let max = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (mean, var.sqrt(), rms, min, max)
    }

    fn collect(xs: &[f64]) -> RunningStats {
        let mut s = RunningStats::new();
        for &x in xs {
            s.push(x).unwrap();
        }
        s
    }

    proptest! {
        #[test]
        fn welford_agrees_with_two_pass(
            offset in -10.0f64..10.0,
            xs in prop::collection::vec(-1.0f64..1.0, 1..500),
        ) {
            let xs: Vec<f64> = xs.iter().map(|x| offset + x).collect();
            let s = collect(&xs);
            let (mean, rms_about_mean, rms, min, max) = two_pass(&xs);
            prop_assert_eq!(s.count(), xs.len() as u64);
            prop_assert!((s.mean().unwrap() - mean).abs() < 1e-9);
            prop_assert!((s.rms_about_mean().unwrap() - rms_about_mean).abs() < 1e-9);
            prop_assert!((s.rms().unwrap() - rms).abs() < 1e-9);
            prop_assert_eq!(s.min().unwrap(), min);
            prop_assert_eq!(s.max().unwrap(), max);
            if xs.len() >= 2 {
                let n = xs.len() as f64;
                let std = (rms_about_mean.powi(2) * n / (n - 1.0)).sqrt();
                prop_assert!((s.std_sample().unwrap() - std).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn welford_is_stable_with_a_large_offset() {
        // A joint angle near 1e4 rad with 1e-3 rad oscillation: the naive sum of squares loses it.
        let xs: Vec<f64> = (0..10_000)
            .map(|i| 1.0e4 + 1.0e-3 * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let s = collect(&xs);
        assert!((s.rms_about_mean().unwrap() - 1.0e-3).abs() < 1e-9);
    }

    #[test]
    fn empty_statistics_are_undefined() {
        let s = RunningStats::new();
        assert_eq!(s.count(), 0);
        assert_eq!(s.mean(), None);
        assert_eq!(s.min(), None);
        assert_eq!(s.max(), None);
        assert_eq!(s.rms(), None);
        assert_eq!(s.rms_about_mean(), None);
        assert_eq!(s.std_sample(), None);
        let one = collect(&[3.0]);
        assert_eq!(one.rms_about_mean(), Some(0.0));
        assert_eq!(one.std_sample(), None);
    }

    #[test]
    fn non_finite_values_are_rejected_and_not_counted() {
        let mut s = collect(&[1.0, 3.0]);
        assert!(s.push(f64::INFINITY).is_err());
        assert!(s.push(f64::NAN).is_err());
        assert_eq!(s, collect(&[1.0, 3.0]));
        let mut f = FractionBelow::new(0.0).unwrap();
        assert!(f.push(f64::NEG_INFINITY).is_err());
        assert_eq!(f.total(), 0);
        assert_eq!(f.percent_below(), None);
        assert!(FractionBelow::new(f64::NAN).is_err());
    }

    #[test]
    fn fraction_below_is_strict() {
        let mut f = FractionBelow::new(0.0).unwrap();
        for x in [0.0, -1e-12, 1.0, 2.0] {
            f.push(x).unwrap();
        }
        assert_eq!((f.below(), f.total()), (1, 4));
        assert_eq!(f.percent_below(), Some(25.0));
        assert_eq!(f.threshold(), 0.0);
    }
}
