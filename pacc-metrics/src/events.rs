//! What one disturbance did to a run: the margins during the event's window, how long the robot
//! needed to come back to the motion it held before, and how far the arm swung.
//!
//! An [`EventRecorder`] is given the event's times and fed every sample of the run (the same
//! [`MetricsSample`]s as [`crate::RunMetrics`]); it keeps what it needs from three intervals:
//!
//! ```text
//!   before: [start - before_s, start)   the band each signal held (minimum to maximum)
//!   event:  [start, end)                the disturbance acts
//!   window: [start, end + after_s]      margins, time below the thresholds, arm excursion
//! ```
//!
//! **Recovery.** The signals are the ZMP margin (polygon supports, as in the run's metrics) and
//! the three arm joints. Each one's band is its range over the `before` interval, widened on
//! both sides by [`EventMetricsConfig::band_tolerance`] of its width. A sample is *out of band*
//! when any signal it carries lies outside its band. The recovery time is the time from the
//! event's start to the last out-of-band sample of the window (0 when none); the robot has
//! *recovered* when the signals then stayed in band for at least
//! [`EventMetricsConfig::hold_s`] before the window (or the run) ended.
//!
//! **Margins.** For each margin definition of a sample (the ZMP's, the centre of pressure's, the
//! ZMP with a static hook force, the cart-table ZMP) the window's minimum and the time spent
//! strictly below the violation and near-boundary thresholds, counted on polygon supports.
//!
//! ```
//! use pacc_metrics::events::{EventMetricsConfig, EventRecorder, EventTimes};
//! use pacc_metrics::{MetricsSample, SignedMargin, SupportKind};
//! let times = EventTimes { start_s: 6.0, end_s: 6.2, after_s: 3.0 };
//! let mut rec = EventRecorder::new(times, EventMetricsConfig::default())?;
//! for i in 0..1000 {
//!     let time_s = i as f64 * 0.01;
//!     // A steady 0.08 m margin, knocked down to -0.02 m for 0.5 s by the event.
//!     let margin_m = if (6.0..6.5).contains(&time_s) { -0.02 } else { 0.08 };
//!     let q1 = 0.01 * (time_s * 6.0).sin();
//!     rec.push(&MetricsSample {
//!         time_s,
//!         arm_q_rad: [q1, 0.4, 0.0],
//!         hook_force_w_n: [0.0, 0.0, -19.6],
//!         zmp_margin: SignedMargin { kind: SupportKind::Polygon, margin_m: Some(margin_m) },
//!         pressure: None,
//!     });
//! }
//! let m = rec.summary(None);
//! assert_eq!(m.zmp.min_m, Some(-0.02));
//! assert!((m.zmp.time_below_violation_s - 0.5).abs() < 1e-9);
//! assert!(m.recovered);
//! assert!((m.recovery_time_s.unwrap() - 0.49).abs() < 1e-9); // the last low sample, t = 6.49 s
//! # Ok::<(), pacc_metrics::MetricsError>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{ensure_finite, MetricsError, RangeError};
use crate::run::{MetricsSample, DEFAULT_NEAR_BOUNDARY_MARGIN_M, DEFAULT_VIOLATION_MARGIN_M};
use crate::support::{SignedMargin, SupportKind};

/// When an event acts and how long its effect is watched, s (simulation time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventTimes {
    /// The disturbance starts, s.
    pub start_s: f64,
    /// The disturbance ends, s (`>= start_s`; equal for an instantaneous change).
    pub end_s: f64,
    /// How long after `end_s` the window lasts, s (`> 0`).
    pub after_s: f64,
}

impl EventTimes {
    /// The end of the event's window, s.
    pub fn window_end_s(&self) -> f64 {
        self.end_s + self.after_s
    }
}

/// How an event's window is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventMetricsConfig {
    /// Length of the interval before the event that gives each signal's band, s (5 s).
    pub before_s: f64,
    /// How long the signals must stay in band to count as recovered, s (1 s).
    pub hold_s: f64,
    /// Widening of each band on both sides, as a fraction of its width (0.1).
    pub band_tolerance: f64,
    /// Near-boundary margin threshold, m (the run's, 0.04 m by default).
    pub near_boundary_margin_m: f64,
    /// Violation margin threshold, m (0 m by default).
    pub violation_margin_m: f64,
}

impl Default for EventMetricsConfig {
    fn default() -> Self {
        Self {
            before_s: 5.0,
            hold_s: 1.0,
            band_tolerance: 0.1,
            near_boundary_margin_m: DEFAULT_NEAR_BOUNDARY_MARGIN_M,
            violation_margin_m: DEFAULT_VIOLATION_MARGIN_M,
        }
    }
}

/// One margin definition over an event's window.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WindowMargin {
    /// Smallest margin in the window, m (`None`: no polygon sample with a defined margin).
    pub min_m: Option<f64>,
    /// Time with the margin strictly below the violation threshold, s.
    pub time_below_violation_s: f64,
    /// Time with the margin strictly below the near-boundary threshold, s.
    pub time_below_near_boundary_s: f64,
}

impl WindowMargin {
    fn add(&mut self, margin: &SignedMargin, dt_s: f64, config: &EventMetricsConfig) {
        if let (SupportKind::Polygon, Some(m)) = (margin.kind, margin.margin_m) {
            if !m.is_finite() {
                return;
            }
            self.min_m = Some(self.min_m.map_or(m, |x| x.min(m)));
            if m < config.violation_margin_m {
                self.time_below_violation_s += dt_s;
            }
            if m < config.near_boundary_margin_m {
                self.time_below_near_boundary_s += dt_s;
            }
        }
    }
}

/// What an event did (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EventMetrics {
    /// The ZMP margin (the study's metric).
    pub zmp: WindowMargin,
    /// The margin of the centre of pressure of the true contact forces.
    pub cop: WindowMargin,
    /// The ZMP margin with the hook force held at the payload's static weight.
    pub static_hook: WindowMargin,
    /// The cart-table ZMP's margin.
    pub cart_zmp: WindowMargin,
    /// From the event's start to the last out-of-band sample of the window, s (`None`: no
    /// sample before the event to form the bands, or none in the window).
    pub recovery_time_s: Option<f64>,
    /// The signals were back in band for at least the hold time before the window ended.
    pub recovered: bool,
    /// Largest deviation of each arm joint from its mean before the event, in the window, rad.
    pub arm_peak_excursion_rad: Option<[f64; 3]>,
    /// The run ended with a fall at or after the event's start.
    pub fell: bool,
    /// Samples in the window.
    pub samples: u64,
}

/// Minimum and maximum of one signal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Band {
    lo: f64,
    hi: f64,
}

impl Band {
    const EMPTY: Band = Band {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };

    fn add(&mut self, v: f64) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
    }

    fn is_set(&self) -> bool {
        self.lo <= self.hi
    }

    fn widened(&self, tolerance: f64) -> Band {
        let pad = tolerance * (self.hi - self.lo);
        Band {
            lo: self.lo - pad,
            hi: self.hi + pad,
        }
    }

    fn contains(&self, v: f64) -> bool {
        !self.is_set() || (self.lo..=self.hi).contains(&v)
    }
}

/// Streaming measurement of one event's window (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecorder {
    times: EventTimes,
    config: EventMetricsConfig,
    /// Bands of the ZMP margin and of q1..q3 before the event (widened when the window opens).
    bands: [Band; 4],
    arm_sum_rad: [f64; 3],
    before_samples: u64,
    bands_closed: bool,
    last_time_s: Option<f64>,
    last_out_of_band_s: Option<f64>,
    last_window_time_s: Option<f64>,
    metrics: EventMetrics,
    arm_peak_rad: [f64; 3],
}

impl EventRecorder {
    /// A recorder of the event at `times`.
    ///
    /// # Errors
    /// A non-finite time or setting, `end_s < start_s`, `after_s <= 0`, a negative `before_s`,
    /// `hold_s` or `band_tolerance`, or `violation_margin_m > near_boundary_margin_m`.
    pub fn new(times: EventTimes, config: EventMetricsConfig) -> Result<Self, MetricsError> {
        for (field, v) in [
            ("start_s", times.start_s),
            ("end_s", times.end_s),
            ("after_s", times.after_s),
            ("before_s", config.before_s),
            ("hold_s", config.hold_s),
            ("band_tolerance", config.band_tolerance),
            ("near_boundary_margin_m", config.near_boundary_margin_m),
            ("violation_margin_m", config.violation_margin_m),
        ] {
            ensure_finite(field, v)?;
        }
        let range = |field, value, allowed| {
            Err(MetricsError::OutOfRange(RangeError {
                field,
                value,
                allowed,
            }))
        };
        if times.end_s < times.start_s {
            return range("end_s", times.end_s, ">= start_s");
        }
        if times.after_s <= 0.0 {
            return range("after_s", times.after_s, "> 0");
        }
        for (field, v) in [
            ("before_s", config.before_s),
            ("hold_s", config.hold_s),
            ("band_tolerance", config.band_tolerance),
        ] {
            if v < 0.0 {
                return range(field, v, ">= 0");
            }
        }
        if config.violation_margin_m > config.near_boundary_margin_m {
            return range(
                "violation_margin_m",
                config.violation_margin_m,
                "<= near_boundary_margin_m",
            );
        }
        Ok(Self {
            times,
            config,
            bands: [Band::EMPTY; 4],
            arm_sum_rad: [0.0; 3],
            before_samples: 0,
            bands_closed: false,
            last_time_s: None,
            last_out_of_band_s: None,
            last_window_time_s: None,
            metrics: EventMetrics::default(),
            arm_peak_rad: [0.0; 3],
        })
    }

    /// The event's times.
    pub fn times(&self) -> &EventTimes {
        &self.times
    }

    /// Takes one sample of the run (samples in increasing time; a sample with a non-finite
    /// time or arm angle is skipped).
    pub fn push(&mut self, sample: &MetricsSample) {
        let t = sample.time_s;
        if !t.is_finite() || sample.arm_q_rad.iter().any(|q| !q.is_finite()) {
            return;
        }
        let dt_s = self.last_time_s.map_or(0.0, |last| (t - last).max(0.0));
        self.last_time_s = Some(t);
        let zmp_margin_m = match (sample.zmp_margin.kind, sample.zmp_margin.margin_m) {
            (SupportKind::Polygon, Some(m)) if m.is_finite() => Some(m),
            _ => None,
        };
        let (start, window_end) = (self.times.start_s, self.times.window_end_s());
        if t < start {
            if t >= start - self.config.before_s {
                if let Some(m) = zmp_margin_m {
                    self.bands[0].add(m);
                }
                for k in 0..3 {
                    self.bands[1 + k].add(sample.arm_q_rad[k]);
                    self.arm_sum_rad[k] += sample.arm_q_rad[k];
                }
                self.before_samples += 1;
            }
            return;
        }
        if t > window_end {
            return;
        }
        if !self.bands_closed {
            self.bands_closed = true;
            for b in &mut self.bands {
                *b = b.widened(self.config.band_tolerance);
            }
        }
        let config = self.config;
        let m = &mut self.metrics;
        m.samples += 1;
        m.zmp.add(&sample.zmp_margin, dt_s, &config);
        if let Some(p) = &sample.pressure {
            m.cop.add(&p.cop_margin, dt_s, &config);
            m.static_hook.add(&p.static_hook_margin, dt_s, &config);
            m.cart_zmp.add(&p.cart_zmp_margin, dt_s, &config);
        }
        if self.before_samples > 0 {
            let n = self.before_samples as f64;
            for k in 0..3 {
                let dev = (sample.arm_q_rad[k] - self.arm_sum_rad[k] / n).abs();
                self.arm_peak_rad[k] = self.arm_peak_rad[k].max(dev);
            }
            let in_band = zmp_margin_m.is_none_or(|v| self.bands[0].contains(v))
                && (0..3).all(|k| self.bands[1 + k].contains(sample.arm_q_rad[k]));
            if !in_band {
                self.last_out_of_band_s = Some(t);
            }
        }
        self.last_window_time_s = Some(t);
    }

    /// The event's metrics from the samples so far; `fell_at_s`: the time of the run's fall,
    /// if it fell.
    pub fn summary(&self, fell_at_s: Option<f64>) -> EventMetrics {
        let mut m = self.metrics.clone();
        m.fell = fell_at_s.is_some_and(|t| t >= self.times.start_s);
        if self.before_samples > 0 {
            m.arm_peak_excursion_rad = (m.samples > 0).then_some(self.arm_peak_rad);
            if let Some(last_s) = self.last_window_time_s {
                let back_s = self.last_out_of_band_s.unwrap_or(self.times.start_s);
                m.recovery_time_s = Some(back_s - self.times.start_s);
                m.recovered = !m.fell && last_s - back_s >= self.config.hold_s - 1e-9;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::PressureSample;

    fn sample(time_s: f64, margin_m: f64, q1_rad: f64) -> MetricsSample {
        let polygon = |m| SignedMargin {
            kind: SupportKind::Polygon,
            margin_m: Some(m),
        };
        MetricsSample {
            time_s,
            arm_q_rad: [q1_rad, 0.5, -0.1],
            hook_force_w_n: [0.0, 0.0, -20.0],
            zmp_margin: polygon(margin_m),
            pressure: Some(PressureSample {
                cop_margin: polygon(margin_m + 0.01),
                zmp_cop_distance_m: Some(0.01),
                static_hook_margin: polygon(margin_m - 0.01),
                cart_zmp_margin: polygon(margin_m + 0.02),
            }),
        }
    }

    fn times() -> EventTimes {
        EventTimes {
            start_s: 10.0,
            end_s: 10.1,
            after_s: 4.0,
        }
    }

    /// A walk whose margin oscillates in [0.05, 0.09] m and whose arm yaw swings by 0.02 rad;
    /// the event knocks the margin to `low_m` and swings the arm by 0.3 rad, decaying over
    /// `settle_s`.
    fn run(low_m: f64, settle_s: f64, until_s: f64) -> EventRecorder {
        let mut rec = EventRecorder::new(times(), EventMetricsConfig::default()).unwrap();
        let dt = 0.002;
        for i in 0..=(until_s / dt).round() as usize {
            let t = i as f64 * dt;
            let walk = (t * 2.0 * std::f64::consts::PI).sin();
            let (mut margin, mut q1) = (0.07 + 0.02 * walk, 0.02 * walk);
            if t >= 10.0 && t < 10.0 + settle_s {
                let fade = 1.0 - (t - 10.0) / settle_s;
                margin = margin.min(0.07 - (0.07 - low_m) * fade);
                q1 += 0.3 * fade;
            }
            rec.push(&sample(t, margin, q1));
        }
        rec
    }

    #[test]
    fn margins_recovery_and_excursion_of_a_known_disturbance() {
        let m = run(-0.03, 1.5, 20.0).summary(None);
        assert!((m.zmp.min_m.unwrap() + 0.03).abs() < 1e-3, "{m:?}");
        assert!((m.cop.min_m.unwrap() - (m.zmp.min_m.unwrap() + 0.01)).abs() < 1e-12);
        assert!((m.cart_zmp.min_m.unwrap() - (m.zmp.min_m.unwrap() + 0.02)).abs() < 1e-12);
        // Below 0 while 0.07 - 0.1 * fade < 0, i.e. for the first 0.3 of 1.5 s (with the
        // walking oscillation only lowering it further where it is already below).
        assert!((m.zmp.time_below_violation_s - 0.45).abs() < 0.06, "{m:?}");
        assert!(m.zmp.time_below_near_boundary_s > m.zmp.time_below_violation_s);
        assert!(m.recovered);
        let rec_s = m.recovery_time_s.unwrap();
        assert!(rec_s > 1.0 && rec_s < 1.5, "{rec_s}");
        let peak = m.arm_peak_excursion_rad.unwrap();
        assert!((peak[0] - 0.3).abs() < 0.02, "{peak:?}");
        assert!(peak[1].abs() < 1e-12 && peak[2].abs() < 1e-12);
        assert!(!m.fell);
        assert_eq!(m.samples, 2051); // 10.0 ..= 14.1 s at 2 ms
    }

    #[test]
    fn a_disturbance_that_never_settles_is_not_recovered() {
        // Still out of band when the window ends at 14.1 s.
        let m = run(0.0, 6.0, 20.0).summary(None);
        assert!(!m.recovered);
        assert!(m.recovery_time_s.unwrap() > 4.0);
    }

    #[test]
    fn a_fall_is_not_a_recovery() {
        let m = run(-0.03, 1.5, 11.0).summary(Some(11.0));
        assert!(m.fell && !m.recovered, "{m:?}");
        // A fall before the event is not the event's.
        let before = run(-0.03, 1.5, 20.0).summary(Some(5.0));
        assert!(!before.fell);
    }

    #[test]
    fn no_samples_before_the_event_gives_no_band() {
        let mut rec = EventRecorder::new(
            EventTimes {
                start_s: 0.0,
                end_s: 0.1,
                after_s: 1.0,
            },
            EventMetricsConfig::default(),
        )
        .unwrap();
        for i in 0..600 {
            rec.push(&sample(i as f64 * 0.002, 0.05, 0.0));
        }
        let m = rec.summary(None);
        assert_eq!(m.recovery_time_s, None);
        assert!(!m.recovered);
        assert_eq!(m.arm_peak_excursion_rad, None);
        assert_eq!(m.zmp.min_m, Some(0.05));
    }

    #[test]
    fn bad_times_are_refused_by_name() {
        let bad = |times, config| EventRecorder::new(times, config).unwrap_err().to_string();
        let c = EventMetricsConfig::default();
        let t = times();
        assert!(bad(EventTimes { end_s: 9.0, ..t }, c).contains("end_s"));
        assert!(bad(EventTimes { after_s: 0.0, ..t }, c).contains("after_s"));
        assert!(bad(
            EventTimes {
                start_s: f64::NAN,
                ..t
            },
            c
        )
        .contains("start_s"));
        assert!(bad(t, EventMetricsConfig { hold_s: -1.0, ..c }).contains("hold_s"));
    }
}
