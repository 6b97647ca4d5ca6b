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

#[cfg(test)]
mod tests {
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
