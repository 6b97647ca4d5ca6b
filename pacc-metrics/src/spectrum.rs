//! Power spectra of recorded signals (arm joint angles, trunk lateral position and yaw, hook
//! acceleration and force) by Welch's method, for analysis after a run.
//!
//! # Method
//! A signal of `N` samples `x[0..N]`, taken every `T` seconds (sample rate `f_s = 1 / T`), is
//! cut into segments of `L` samples (see [`WelchSettings`] for how `L` is chosen). Each segment
//! has its own mean subtracted (constant detrend), is multiplied by the periodic Hann window
//! `w[n] = 0.5 - 0.5 cos(2 pi n / L)` and transformed with a real FFT into `X[k]`,
//! `k = 0..=L/2`. The squared magnitudes are averaged over the segments and scaled into a
//! one-sided power spectral density:
//!
//! ```text
//! P[k] = c[k] * mean_over_segments(|X[k]|^2) / (f_s * sum(w[n]^2))
//! c[k] = 1 for k = 0 and, when L is even, for k = L/2 (Nyquist); c[k] = 2 otherwise
//! f[k] = k * f_s / L,   bin width df = f_s / L
//! ```
//!
//! # Units and normalisation
//! The density is in the signal's unit squared per hertz: rad^2/Hz for a joint angle, m^2/Hz
//! for a position, N^2/Hz for a force, (m/s^2)^2/Hz for an acceleration. Powers (integrals of
//! the density over frequency) are in the unit squared.
//!
//! The integral is the sum over bins of `P[k] * df` (each bin stands for a band of width `df`
//! around `f[k]`). By Parseval's theorem this sum is exactly
//! `mean_over_segments(sum((w[n] x_d[n])^2) / sum(w[n]^2))`, where `x_d` is the detrended
//! segment: the window-weighted variance of each segment, averaged. For a stationary signal it
//! estimates the signal's variance ([`Psd::total_power`]); a sinusoid of amplitude `A` has
//! power `A^2 / 2`.
//!
//! # Resolution and leakage
//! The Hann window spreads a sinusoid's power over its main lobe, `f0 +- 2 df`, with side lobes
//! at -31 dB and below. A band of half-width `3 df` or more around a peak therefore holds
//! practically all of a sinusoid's power; narrower bands lose part of it. At the default
//! 2048-sample segments and 100 Hz, `df = 0.0488 Hz`, so `+- 0.15 Hz` is enough.
//!
//! # Example: a 1.5 Hz sinusoid of amplitude 0.1 rad
//! ```
//! use pacc_metrics::{Psd, WelchSettings};
//!
//! let sample_period_s = 0.01; // 100 Hz
//! let arm_q_rad: Vec<f64> = (0..5900)
//!     .map(|i| 0.1 * (2.0 * std::f64::consts::PI * 1.5 * i as f64 * sample_period_s).sin())
//!     .collect();
//! let psd = Psd::welch(&arm_q_rad, sample_period_s, WelchSettings::default())?;
//!
//! let f_peak_hz = psd.dominant_frequency_hz().unwrap();
//! assert!((f_peak_hz - 1.5).abs() < 0.1 * psd.bin_width_hz());
//! // Power A^2 / 2 = 0.005 rad^2, within 2 %.
//! let power_rad2 = psd.band_power(1.25, 1.75);
//! assert!((power_rad2 - 0.005).abs() < 0.02 * 0.005);
//! assert!((psd.total_power() - 0.005).abs() < 0.02 * 0.005);
//! # Ok::<(), pacc_metrics::SpectrumError>(())
//! ```

use std::fmt;

use crate::error::RangeError;

use realfft::RealFftPlanner;

/// Default segment length: 2048 samples, 20.48 s and a bin width of 0.0488 Hz at 100 Hz.
///
/// A 59 s record at 100 Hz (5900 samples) then gives 5 averaged segments: bins fine enough to
/// separate a stride frequency (about 1 to 3 Hz) from its harmonics and from slow drift, with
/// enough segments to tame the variance of a single periodogram.
pub const DEFAULT_SEGMENT_LEN: usize = 2048;

/// Default overlap of consecutive segments: half a segment, the usual choice for a Hann
/// window (every sample then carries nearly the same total weight).
pub const DEFAULT_OVERLAP_FRACTION: f64 = 0.5;

/// Shortest segment, and so the fewest samples, accepted: 16.
pub const MIN_SEGMENT_LEN: usize = 16;

/// Bins at the bottom of the spectrum that [`Psd::dominant_frequency_hz`] skips: the DC bin and
/// bin 1, which the Hann window fills from any residual mean and the slowest drift.
pub const DOMINANT_SKIPPED_BINS: usize = 2;

/// How [`Psd::welch`] cuts a signal into segments.
///
/// **Segment length rule.** The length used is `segment_len` when the signal has at least that
/// many samples; otherwise it is the largest power of two not above the number of samples (a
/// 1000-sample signal is analysed in 512-sample segments).
///
/// **Placement rule.** Consecutive segments start `floor(L * (1 - overlap_fraction))` samples
/// apart (at least 1), as many as are needed to reach the end of the signal; they are then
/// spread evenly so that the first starts at the first sample and the last ends at the last.
/// Every sample is used, and the overlap is at least `overlap_fraction` (5900 samples in
/// 2048-sample segments with 50 % overlap: 5 segments, 963 samples apart).
///
/// The default is [`DEFAULT_SEGMENT_LEN`] = 2048 samples with [`DEFAULT_OVERLAP_FRACTION`] =
/// 0.5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchSettings {
    /// Samples per segment, at least [`MIN_SEGMENT_LEN`]; any length works, powers of two are
    /// the fastest.
    pub segment_len: usize,
    /// Fraction of a segment shared with the next, in `[0, 1)`.
    pub overlap_fraction: f64,
}

impl Default for WelchSettings {
    fn default() -> Self {
        Self {
            segment_len: DEFAULT_SEGMENT_LEN,
            overlap_fraction: DEFAULT_OVERLAP_FRACTION,
        }
    }
}

impl WelchSettings {
    /// Settings with the given segment length and overlap fraction.
    ///
    /// # Errors
    /// [`SpectrumError::BadSettings`] for a segment shorter than [`MIN_SEGMENT_LEN`] or an
    /// overlap fraction outside `[0, 1)`.
    pub fn new(segment_len: usize, overlap_fraction: f64) -> Result<Self, SpectrumError> {
        let settings = Self {
            segment_len,
            overlap_fraction,
        };
        settings.validate()?;
        Ok(settings)
    }

    /// Checks the fields (the struct's fields are public, so [`Psd::welch`] checks again).
    fn validate(&self) -> Result<(), SpectrumError> {
        if self.segment_len < MIN_SEGMENT_LEN {
            return Err(SpectrumError::BadSettings(RangeError {
                field: "segment_len",
                value: self.segment_len as f64,
                allowed: ">= 16",
            }));
        }
        if !(0.0..1.0).contains(&self.overlap_fraction) {
            return Err(SpectrumError::BadSettings(RangeError {
                field: "overlap_fraction",
                value: self.overlap_fraction,
                allowed: "0 <= overlap_fraction < 1",
            }));
        }
        Ok(())
    }

    /// Segment length used for a signal of `sample_count` samples (the length rule above).
    fn effective_segment_len(&self, sample_count: usize) -> usize {
        if sample_count >= self.segment_len {
            self.segment_len
        } else {
            // Largest power of two <= sample_count; sample_count >= 1 here.
            1 << (usize::BITS - 1 - sample_count.leading_zeros())
        }
    }
}

/// Why a spectrum could not be computed.
///
/// Every message names the offending value and the allowed range.
#[derive(Debug, Clone, PartialEq)]
pub enum SpectrumError {
    /// The signal is shorter than [`MIN_SEGMENT_LEN`] samples.
    TooFewSamples {
        /// Number of samples given.
        count: usize,
        /// Fewest samples accepted.
        min: usize,
    },
    /// A sample is NaN or infinite.
    NonFiniteSample {
        /// Index of the first such sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The sample period is not a finite positive number with a finite reciprocal.
    BadSamplePeriod {
        /// The rejected period, in seconds.
        value: f64,
    },
    /// A field of [`WelchSettings`] is out of range.
    BadSettings(RangeError),
    /// The samples are so large (or the period so long) that the density overflows `f64`.
    Overflow {
        /// The total power that came out (infinite or NaN).
        total_power: f64,
    },
}

impl fmt::Display for SpectrumError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSamples { count, min } => write!(
                f,
                "the signal has {count} samples (allowed: at least {min})"
            ),
            Self::NonFiniteSample { index, value } => write!(
                f,
                "samples[{index}] = {value} is not finite (allowed: a finite number)"
            ),
            Self::BadSamplePeriod { value } => write!(
                f,
                "sample_period_s = {value} is out of range (allowed: finite and > 0, with a \
                 finite sample rate 1 / sample_period_s)"
            ),
            Self::BadSettings(e) => e.fmt(f),
            Self::Overflow { total_power } => write!(
                f,
                "the power spectral density overflows (total power {total_power}; allowed: \
                 samples and a sample period whose spectrum is finite in f64)"
            ),
        }
    }
}

impl std::error::Error for SpectrumError {}

/// One-sided power spectral density of a uniformly sampled real signal, by Welch's method
/// (method and normalisation in the [module documentation](self)).
///
/// Bins are at `f[k] = k * bin_width_hz()`, `k = 0..=L/2`. Every value returned is finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    frequencies_hz: Vec<f64>,
    density: Vec<f64>,
    bin_width_hz: f64,
    total_power: f64,
    segment_len: usize,
    segment_count: usize,
}

impl Psd {
    /// Welch power spectral density of `samples`, taken every `sample_period_s` seconds.
    ///
    /// # Errors
    /// - [`SpectrumError::BadSettings`]: `settings` out of range.
    /// - [`SpectrumError::BadSamplePeriod`]: `sample_period_s` not finite and positive, or so
    ///   small that the sample rate is infinite.
    /// - [`SpectrumError::TooFewSamples`]: fewer than [`MIN_SEGMENT_LEN`] samples.
    /// - [`SpectrumError::NonFiniteSample`]: a NaN or infinite sample (the first is named).
    /// - [`SpectrumError::Overflow`]: samples so large that their power is not finite.
    pub fn welch(
        samples: &[f64],
        sample_period_s: f64,
        settings: WelchSettings,
    ) -> Result<Self, SpectrumError> {
        settings.validate()?;
        let sample_rate_hz = 1.0 / sample_period_s;
        if !(sample_period_s > 0.0 && sample_period_s.is_finite() && sample_rate_hz.is_finite()) {
            return Err(SpectrumError::BadSamplePeriod {
                value: sample_period_s,
            });
        }
        if samples.len() < MIN_SEGMENT_LEN {
            return Err(SpectrumError::TooFewSamples {
                count: samples.len(),
                min: MIN_SEGMENT_LEN,
            });
        }
        if let Some((index, &value)) = samples.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SpectrumError::NonFiniteSample { index, value });
        }

        let segment_len = settings.effective_segment_len(samples.len());
        let starts = segment_starts(samples.len(), segment_len, settings.overlap_fraction);
        let segment_count = starts.len();

        let window: Vec<f64> = (0..segment_len)
            .map(|n| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * n as f64 / segment_len as f64).cos())
            .collect();
        let window_power: f64 = window.iter().map(|w| w * w).sum();

        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(segment_len);
        let mut input = fft.make_input_vec();
        let mut spectrum = fft.make_output_vec();
        let mut scratch = fft.make_scratch_vec();
        let mut summed_power = vec![0.0; spectrum.len()];

        for start in starts {
            let segment = &samples[start..start + segment_len];
            let mean = segment.iter().sum::<f64>() / segment_len as f64;
            for ((dst, &x), &w) in input.iter_mut().zip(segment).zip(&window) {
                *dst = (x - mean) * w;
            }
            // The buffers come from the plan itself, so their lengths are right: the only
            // failure realfft reports for a forward transform cannot happen.
            let result = fft.process_with_scratch(&mut input, &mut spectrum, &mut scratch);
            debug_assert!(result.is_ok(), "realfft buffer lengths: {result:?}");
            for (sum, x) in summed_power.iter_mut().zip(&spectrum) {
                *sum += x.norm_sqr();
            }
        }

        let bin_width_hz = sample_rate_hz / segment_len as f64;
        let scale = 1.0 / (sample_rate_hz * window_power * segment_count as f64);
        let last = summed_power.len() - 1;
        let density: Vec<f64> = summed_power
            .iter()
            .enumerate()
            .map(|(k, &p)| {
                let one_sided = if k == 0 || (k == last && segment_len.is_multiple_of(2)) {
                    1.0
                } else {
                    2.0
                };
                one_sided * p * scale
            })
            .collect();
        let frequencies_hz: Vec<f64> = (0..density.len())
            .map(|k| k as f64 * bin_width_hz)
            .collect();
        let total_power = density.iter().sum::<f64>() * bin_width_hz;
        // A finite, non-negative total bounds every partial sum, so band powers and fractions
        // are finite too.
        if !total_power.is_finite() || density.iter().any(|p| !p.is_finite()) {
            return Err(SpectrumError::Overflow { total_power });
        }

        Ok(Self {
            frequencies_hz,
            density,
            bin_width_hz,
            total_power,
            segment_len,
            segment_count,
        })
    }

    /// Bin centre frequencies, in Hz: `0, df, 2 df, ..`, up to the Nyquist frequency for an
    /// even segment length.
    pub fn frequencies_hz(&self) -> &[f64] {
        &self.frequencies_hz
    }

    /// One-sided power spectral density at [`Self::frequencies_hz`], in the signal's unit
    /// squared per hertz (rad^2/Hz for an angle in rad).
    pub fn density(&self) -> &[f64] {
        &self.density
    }

    /// Frequency spacing of the bins, `df = 1 / (segment_len * sample_period_s)`, in Hz.
    pub fn bin_width_hz(&self) -> f64 {
        self.bin_width_hz
    }

    /// Samples per segment actually used (see [`WelchSettings`] for the rule).
    pub fn segment_len(&self) -> usize {
        self.segment_len
    }

    /// Number of segments averaged.
    pub fn segment_count(&self) -> usize {
        self.segment_count
    }

    /// Integral of the density over all bins, `sum(P[k]) * df`, in the signal's unit squared:
    /// the Welch estimate of the signal's variance (exactly the window-weighted variance of the
    /// detrended segments, averaged).
    pub fn total_power(&self) -> f64 {
        self.total_power
    }

    /// Power in the bins whose centre frequency lies in `[f_lo_hz, f_hi_hz]` (both ends
    /// included), `sum(P[k]) * df`, in the signal's unit squared.
    ///
    /// An empty band (`f_hi_hz < f_lo_hz`, a band between two bins or beyond the Nyquist
    /// frequency) or a NaN bound gives 0.
    pub fn band_power(&self, f_lo_hz: f64, f_hi_hz: f64) -> f64 {
        self.bins()
            .filter(|&(f, _)| f_lo_hz <= f && f <= f_hi_hz)
            .map(|(_, p)| p)
            .sum::<f64>()
            * self.bin_width_hz
    }

    /// Frequency of the highest peak, in Hz, skipping the DC bin and bin 1
    /// ([`DOMINANT_SKIPPED_BINS`]): [`Self::dominant_frequency_above_hz`] with a minimum of
    /// `2 * bin_width_hz()`.
    pub fn dominant_frequency_hz(&self) -> Option<f64> {
        self.dominant_frequency_above_hz(DOMINANT_SKIPPED_BINS as f64 * self.bin_width_hz)
    }

    /// Frequency of the highest peak at or above `min_frequency_hz`, in Hz.
    ///
    /// The bin of largest density with `f[k] >= min_frequency_hz` is found (the lowest such bin
    /// on a tie). When it is a local maximum with a neighbour on each side, its frequency is
    /// refined by the vertex of the parabola through the logarithms of the three densities
    /// around it, `f = (k + d) df` with `d = (ln P[k-1] - ln P[k+1]) / (2 (ln P[k-1] -
    /// 2 ln P[k] + ln P[k+1]))`, limited to `[-1/2, 1/2]`. The log parabola is exact for a
    /// Gaussian peak and, for a Hann-windowed sinusoid, within 0.02 bin; if a
    /// neighbour's density is 0 the parabola goes through the densities themselves.
    ///
    /// `None` when no bin lies at or above `min_frequency_hz` (or it is NaN), or when the
    /// density there is zero everywhere (a constant signal).
    pub fn dominant_frequency_above_hz(&self, min_frequency_hz: f64) -> Option<f64> {
        let (k, peak) = self
            .density
            .iter()
            .enumerate()
            .filter(|&(k, _)| self.frequencies_hz[k] >= min_frequency_hz)
            .fold(None, |best: Option<(usize, f64)>, (k, &p)| match best {
                Some((_, best_p)) if best_p >= p => best,
                _ => Some((k, p)),
            })?;
        if peak <= 0.0 {
            return None;
        }
        let offset_bins = match (k.checked_sub(1), self.density.get(k + 1)) {
            (Some(below), Some(&above)) => {
                let below = self.density[below];
                if below <= peak && above <= peak {
                    parabolic_vertex_offset(below, peak, above)
                } else {
                    0.0
                }
            }
            _ => 0.0,
        };
        Some((k as f64 + offset_bins) * self.bin_width_hz)
    }

    /// Power around each of the first `n` harmonics of `f0_hz`: element `k - 1` is the power
    /// in the bins within `half_width_hz` of `k * f0_hz` (both ends included), for
    /// `k = 1..=n`, in the signal's unit squared.
    ///
    /// A bin counts only for the harmonic nearest to it, so the bands never share a bin, even
    /// when `half_width_hz >= f0_hz / 2`. Harmonics beyond the Nyquist frequency have power 0;
    /// so do all of them for an `f0_hz` that is not finite and positive or a `half_width_hz`
    /// that is not finite and non-negative.
    pub fn harmonic_powers(&self, f0_hz: f64, n: usize, half_width_hz: f64) -> Vec<f64> {
        let mut powers = vec![0.0; n];
        for (harmonic, power) in self.harmonic_bins(f0_hz, n, half_width_hz) {
            powers[harmonic - 1] += power;
        }
        powers
    }

    /// Share of the total power in the first `n` harmonics of `f0_hz`: the sum of
    /// [`Self::harmonic_powers`] over [`Self::total_power`], in `[0, 1]`; 0 for a signal
    /// without power.
    pub fn harmonic_fraction(&self, f0_hz: f64, n: usize, half_width_hz: f64) -> f64 {
        if self.total_power <= 0.0 {
            return 0.0;
        }
        let harmonic_power: f64 = self
            .harmonic_bins(f0_hz, n, half_width_hz)
            .map(|(_, power)| power)
            .sum();
        (harmonic_power / self.total_power).min(1.0)
    }

    /// `(harmonic k in 1..=n, bin power P[k] df)` of every bin in a harmonic band (the rule of
    /// [`Self::harmonic_powers`]); none for invalid arguments.
    fn harmonic_bins(
        &self,
        f0_hz: f64,
        n: usize,
        half_width_hz: f64,
    ) -> impl Iterator<Item = (usize, f64)> + '_ {
        let valid =
            f0_hz.is_finite() && f0_hz > 0.0 && half_width_hz.is_finite() && half_width_hz >= 0.0;
        self.bins()
            .take_while(move |_| valid) // nothing at all when invalid
            .filter_map(move |(f, p)| {
                let harmonic = (f / f0_hz).round();
                let in_band = harmonic >= 1.0
                    && harmonic <= n as f64
                    && (f - harmonic * f0_hz).abs() <= half_width_hz;
                in_band.then_some((harmonic as usize, p * self.bin_width_hz))
            })
    }

    /// `(frequency_hz, density)` of every bin.
    fn bins(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.frequencies_hz
            .iter()
            .copied()
            .zip(self.density.iter().copied())
    }
}

/// Start indices of the segments: the placement rule of [`WelchSettings`].
fn segment_starts(sample_count: usize, segment_len: usize, overlap_fraction: f64) -> Vec<usize> {
    let span = sample_count - segment_len;
    let step = ((segment_len as f64 * (1.0 - overlap_fraction)).floor() as usize).max(1);
    let count = 1 + span.div_ceil(step);
    if count == 1 {
        return vec![0];
    }
    (0..count)
        .map(|i| ((i * span) as f64 / (count - 1) as f64).round() as usize)
        .collect()
}

/// Offset, in bins, of the vertex of the parabola through three densities around a local
/// maximum `peak >= below, above > 0`: through their logarithms when all are positive, else
/// through the values. In `[-1/2, 1/2]`; 0 for a flat top.
fn parabolic_vertex_offset(below: f64, peak: f64, above: f64) -> f64 {
    let (a, b, c) = if below > 0.0 && above > 0.0 {
        (below.ln(), peak.ln(), above.ln())
    } else {
        (below, peak, above)
    };
    let curvature = a - 2.0 * b + c;
    if curvature < 0.0 {
        (0.5 * (a - c) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const PERIOD_S: f64 = 0.01;
    /// 59 s at 100 Hz: the record of the [`DEFAULT_SEGMENT_LEN`] example.
    const SAMPLES: usize = 5900;

    /// `sum(a sin(2 pi f t + phase))` over `(a, f, phase)`, at 100 Hz.
    fn sinusoids(components: &[(f64, f64, f64)], count: usize) -> Vec<f64> {
        (0..count)
            .map(|i| {
                let t = i as f64 * PERIOD_S;
                components
                    .iter()
                    .map(|&(a, f, phase)| a * (2.0 * PI * f * t + phase).sin())
                    .sum()
            })
            .collect()
    }

    /// Deterministic standard normal numbers: a 64-bit LCG feeding Box-Muller.
    fn white_noise(count: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // Top 53 bits, shifted into (0, 1].
            ((state >> 11) as f64 + 1.0) / (1u64 << 53) as f64
        };
        (0..count)
            .map(|_| {
                let (u1, u2) = (uniform(), uniform());
                (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
            })
            .collect()
    }

    fn variance(x: &[f64]) -> f64 {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64
    }

    fn welch(x: &[f64]) -> Psd {
        Psd::welch(x, PERIOD_S, WelchSettings::default()).unwrap()
    }

    fn assert_rel(actual: f64, expected: f64, tolerance: f64) {
        assert!(
            (actual - expected).abs() <= tolerance * expected.abs(),
            "{actual} vs {expected} (tolerance {tolerance})"
        );
    }

    #[test]
    fn default_settings_on_a_59_s_record() {
        let psd = welch(&vec![0.0; SAMPLES]);
        assert_eq!(psd.segment_len(), 2048);
        assert_eq!(psd.segment_count(), 5);
        assert_rel(psd.bin_width_hz(), 100.0 / 2048.0, 1e-12);
        assert_eq!(psd.frequencies_hz().len(), 1025);
        assert_eq!(psd.density().len(), 1025);
        assert_rel(*psd.frequencies_hz().last().unwrap(), 50.0, 1e-12);
    }

    #[test]
    fn segments_cover_the_signal_with_at_least_the_requested_overlap() {
        assert_eq!(
            segment_starts(5900, 2048, 0.5),
            vec![0, 963, 1926, 2889, 3852]
        );
        assert_eq!(segment_starts(2048, 2048, 0.5), vec![0]);
        assert_eq!(segment_starts(2048 + 1024, 2048, 0.5), vec![0, 1024]);
        assert_eq!(segment_starts(2049, 2048, 0.5), vec![0, 1]);
        assert_eq!(segment_starts(100, 32, 0.0), vec![0, 23, 45, 68]);
        // The smallest step is one sample.
        assert_eq!(segment_starts(20, 16, 0.999), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn a_short_signal_uses_the_largest_power_of_two_that_fits() {
        let psd = welch(&white_noise(1000, 1));
        assert_eq!((psd.segment_len(), psd.segment_count()), (512, 3));
        assert_rel(psd.bin_width_hz(), 100.0 / 512.0, 1e-12);
        let psd = welch(&white_noise(16, 1));
        assert_eq!((psd.segment_len(), psd.segment_count()), (16, 1));
        let psd = welch(&white_noise(31, 1));
        assert_eq!((psd.segment_len(), psd.segment_count()), (16, 3));
    }

    #[test]
    fn parseval_total_power_is_the_window_weighted_variance() {
        // One segment, even and odd lengths: the sum of the bins is exactly
        // sum((w x_d)^2) / sum(w^2), computed here without an FFT.
        for len in [64, 333] {
            let x: Vec<f64> = white_noise(len, 7).iter().map(|v| 0.3 * v + 2.0).collect();
            let settings = WelchSettings::new(len, 0.5).unwrap();
            let psd = Psd::welch(&x, PERIOD_S, settings).unwrap();
            assert_eq!(psd.segment_count(), 1);
            let mean = x.iter().sum::<f64>() / len as f64;
            let w = |n: usize| 0.5 - 0.5 * (2.0 * PI * n as f64 / len as f64).cos();
            let weighted: f64 = (0..len).map(|n| (w(n) * (x[n] - mean)).powi(2)).sum();
            let window_power: f64 = (0..len).map(|n| w(n).powi(2)).sum();
            assert_rel(psd.total_power(), weighted / window_power, 1e-10);
            let integral: f64 = psd.density().iter().sum::<f64>() * psd.bin_width_hz();
            assert_rel(integral, psd.total_power(), 1e-12);
            assert_rel(psd.band_power(0.0, f64::INFINITY), psd.total_power(), 1e-12);
        }
    }

    #[test]
    fn white_noise_total_power_is_its_variance_and_its_density_is_flat() {
        let x: Vec<f64> = white_noise(SAMPLES, 42).iter().map(|v| 0.02 * v).collect();
        let psd = welch(&x);
        let var = variance(&x);
        assert_rel(psd.total_power(), var, 0.04);
        // Flat: each half of the band 0..50 Hz holds half the power.
        assert_rel(psd.band_power(0.0, 25.0), 0.5 * psd.total_power(), 0.05);
        // Mean one-sided density 2 sigma^2 / f_s.
        let mean_density = psd.density().iter().sum::<f64>() / psd.density().len() as f64;
        assert_rel(mean_density, var / 50.0, 0.04);
    }

    #[test]
    fn sinusoid_frequency_and_power() {
        for (amplitude, f_hz, phase) in [(0.1, 1.5, 0.0), (0.35, 2.37, 1.0), (2.0, 0.8, 2.5)] {
            let psd = welch(&sinusoids(&[(amplitude, f_hz, phase)], SAMPLES));
            let df = psd.bin_width_hz();
            let peak_hz = psd.dominant_frequency_hz().unwrap();
            assert!(
                (peak_hz - f_hz).abs() < 0.05 * df,
                "peak {peak_hz} Hz vs {f_hz} Hz"
            );
            let power = amplitude * amplitude / 2.0;
            assert_rel(psd.band_power(f_hz - 0.25, f_hz + 0.25), power, 0.02);
            assert_rel(psd.total_power(), power, 0.02);
        }
    }

    #[test]
    fn dominant_frequency_within_0_02_bin_across_a_bin() {
        let df = 100.0 / 2048.0;
        for i in 0..=20 {
            let f_hz = (30.0 + i as f64 / 20.0) * df;
            let psd = welch(&sinusoids(&[(1.0, f_hz, 0.4)], SAMPLES));
            let error_bins = (psd.dominant_frequency_hz().unwrap() - f_hz).abs() / df;
            assert!(error_bins < 0.02, "{f_hz} Hz: {error_bins} bins off");
        }
    }

    #[test]
    fn peak_on_a_bin_is_not_moved() {
        let df = 100.0 / 2048.0;
        let psd = welch(&sinusoids(&[(1.0, 40.0 * df, 0.3)], 2048 * 3));
        assert_rel(psd.dominant_frequency_hz().unwrap(), 40.0 * df, 1e-3);
    }

    #[test]
    fn two_sinusoids_have_separate_powers() {
        let psd = welch(&sinusoids(&[(0.2, 1.0, 0.0), (0.05, 3.0, 0.7)], SAMPLES));
        assert_rel(psd.band_power(0.75, 1.25), 0.02, 0.02);
        assert_rel(psd.band_power(2.75, 3.25), 0.00125, 0.02);
        assert!(psd.band_power(1.5, 2.5) < 1e-4 * 0.00125);
        assert!((psd.dominant_frequency_hz().unwrap() - 1.0).abs() < 0.05 * psd.bin_width_hz());
        // Above 2 Hz the smaller one dominates.
        let f = psd.dominant_frequency_above_hz(2.0).unwrap();
        assert!((f - 3.0).abs() < 0.05 * psd.bin_width_hz());
    }

    #[test]
    fn harmonics_of_the_stride_frequency() {
        let f0_hz = 1.6;
        let x = sinusoids(
            &[
                (0.1, f0_hz, 0.0),
                (0.05, 2.0 * f0_hz, 1.0),
                (0.02, 3.0 * f0_hz, 2.0),
            ],
            SAMPLES,
        );
        let psd = welch(&x);
        let powers = psd.harmonic_powers(f0_hz, 4, 0.2);
        assert_eq!(powers.len(), 4);
        assert_rel(powers[0], 0.005, 0.02);
        assert_rel(powers[1], 0.00125, 0.02);
        assert_rel(powers[2], 0.0002, 0.02);
        assert!(powers[3] < 1e-6 * powers[2]);
        let fraction = psd.harmonic_fraction(f0_hz, 3, 0.2);
        assert!(fraction > 0.99 && fraction <= 1.0, "{fraction}");

        // A sinusoid half-way between two harmonics.
        let off = welch(&sinusoids(&[(0.1, 1.5 * f0_hz, 0.0)], SAMPLES));
        let fraction = off.harmonic_fraction(f0_hz, 3, 0.2);
        assert!((0.0..0.01).contains(&fraction), "{fraction}");
    }

    #[test]
    fn wide_harmonic_bands_share_no_bin() {
        let psd = welch(&white_noise(SAMPLES, 3));
        let f0_hz = 2.0;
        let powers = psd.harmonic_powers(f0_hz, 24, 5.0);
        let sum: f64 = powers.iter().sum();
        // Harmonics 1..=24 with each bin counted once cover 1..49 Hz.
        assert_rel(sum, psd.band_power(1.0 + 1e-9, 49.0), 1e-9);
        assert!(psd.harmonic_fraction(f0_hz, 100, 5.0) <= 1.0);
        assert_rel(
            psd.harmonic_fraction(f0_hz, usize::MAX, 5.0),
            psd.band_power(1.0, 50.0) / psd.total_power(),
            1e-9,
        );
    }

    #[test]
    fn degenerate_queries_give_zero_or_none_never_nan() {
        let psd = welch(&vec![1.25; SAMPLES]);
        assert_eq!(psd.total_power(), 0.0);
        assert_eq!(psd.dominant_frequency_hz(), None);
        assert_eq!(psd.harmonic_fraction(1.0, 3, 0.1), 0.0);

        let psd = welch(&sinusoids(&[(0.1, 1.5, 0.0)], SAMPLES));
        assert_eq!(psd.band_power(2.0, 1.0), 0.0);
        assert_eq!(psd.band_power(f64::NAN, 1.0), 0.0);
        assert_eq!(psd.band_power(60.0, 70.0), 0.0);
        assert_eq!(psd.dominant_frequency_above_hz(f64::NAN), None);
        assert_eq!(psd.dominant_frequency_above_hz(51.0), None);
        for f0_hz in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(psd.harmonic_powers(f0_hz, 2, 0.1), vec![0.0, 0.0]);
            assert_eq!(psd.harmonic_fraction(f0_hz, 2, 0.1), 0.0);
        }
        assert_eq!(psd.harmonic_powers(1.5, 2, -0.1), vec![0.0, 0.0]);
        assert_eq!(psd.harmonic_powers(1.5, 2, f64::NAN), vec![0.0, 0.0]);
        assert!(psd.harmonic_powers(1.5, 0, 0.1).is_empty());
        // Harmonics beyond the Nyquist frequency (here 60 and 90 Hz) have no power.
        assert_eq!(psd.harmonic_powers(30.0, 3, 0.5)[1..], [0.0, 0.0]);
    }

    #[test]
    fn rejects_bad_input_with_messages_naming_value_and_range() {
        let ok = white_noise(100, 5);
        let settings = WelchSettings::default();

        let err = Psd::welch(&ok[..15], PERIOD_S, settings).unwrap_err();
        assert_eq!(err, SpectrumError::TooFewSamples { count: 15, min: 16 });
        assert_eq!(
            err.to_string(),
            "the signal has 15 samples (allowed: at least 16)"
        );
        assert!(Psd::welch(&[], PERIOD_S, settings).is_err());

        let mut bad = ok.clone();
        bad[3] = f64::NAN;
        bad[7] = f64::INFINITY;
        let err = Psd::welch(&bad, PERIOD_S, settings).unwrap_err();
        assert!(matches!(
            err,
            SpectrumError::NonFiniteSample { index: 3, value } if value.is_nan()
        ));
        assert_eq!(
            err.to_string(),
            "samples[3] = NaN is not finite (allowed: a finite number)"
        );

        for period in [0.0, -0.01, f64::NAN, f64::INFINITY, 1e-320] {
            let err = Psd::welch(&ok, period, settings).unwrap_err();
            assert!(
                matches!(err, SpectrumError::BadSamplePeriod { .. }),
                "{period}"
            );
        }
        assert_eq!(
            Psd::welch(&ok, -0.01, settings).unwrap_err().to_string(),
            "sample_period_s = -0.01 is out of range (allowed: finite and > 0, with a finite \
             sample rate 1 / sample_period_s)"
        );

        let err = WelchSettings::new(8, 0.5).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`segment_len` = 8 is out of range (allowed: >= 16)"
        );
        for overlap in [1.0, -0.1, f64::NAN] {
            assert!(WelchSettings::new(64, overlap).is_err(), "{overlap}");
            let settings = WelchSettings {
                segment_len: 64,
                overlap_fraction: overlap,
            };
            assert!(matches!(
                Psd::welch(&ok, PERIOD_S, settings),
                Err(SpectrumError::BadSettings(RangeError {
                    field: "overlap_fraction",
                    ..
                }))
            ));
        }
        assert_eq!(
            WelchSettings::new(64, 1.0).unwrap_err().to_string(),
            "`overlap_fraction` = 1 is out of range (allowed: 0 <= overlap_fraction < 1)"
        );

        let huge: Vec<f64> = ok.iter().map(|v| v * 1e200).collect();
        let err = Psd::welch(&huge, PERIOD_S, settings).unwrap_err();
        assert!(matches!(err, SpectrumError::Overflow { .. }), "{err}");
        // Large but representable samples are fine.
        let large: Vec<f64> = ok.iter().map(|v| v * 1e100).collect();
        let psd = Psd::welch(&large, PERIOD_S, settings).unwrap();
        assert!(psd.total_power().is_finite() && psd.total_power() > 0.0);
    }

    #[test]
    fn error_is_a_std_error() {
        let err: Box<dyn std::error::Error> =
            Box::new(SpectrumError::BadSamplePeriod { value: 0.0 });
        assert!(err.to_string().starts_with("sample_period_s = 0"));
    }
}
