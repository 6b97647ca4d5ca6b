//! The arm's excitation after the transient: recorded signals, their power spectra, and (with
//! the arm's linear model) the arm motion and hook force the measured trunk motion predicts.
//!
//! Every physics step is accumulated; one sample per [`SAMPLE_PERIOD_S`] (rounded to whole
//! physics steps) is kept, the mean of its physics steps (a boxcar that keeps the foot impacts'
//! broadband acceleration from aliasing into the arm's band). The trunk's acceleration of a
//! sample is its velocity change over the sample divided by its length: the exact mean of the
//! integrated acceleration (MuJoCo's `qacc` is not that: the integrator treats the joint
//! dampers implicitly). With Welch segments of 2048
//! samples, the spectra resolve 0.05 Hz, a tenth of the crawls' stride frequency. Horizontal vectors are expressed in the heading frame `_h`
//! (world axes turned by the trunk's yaw: x forward, y left, z up).

use crate::arm_model::ArmLinearisation;
use crate::step::StepRecord;
use pacc_metrics::{Psd, WelchSettings, INPUT_CHANNEL_COUNT};
use serde::{Deserialize, Serialize};

/// The recorded signals, in the order of [`ExcitationSummary::spectra`].
pub const SIGNALS: [&str; 11] = [
    "arm_q1_rad",
    "arm_q2_rad",
    "arm_q3_rad",
    "trunk_y_m",
    "trunk_yaw_rad",
    "hook_acc_x_h_mps2",
    "hook_acc_y_h_mps2",
    "hook_acc_z_h_mps2",
    "hook_force_x_h_n",
    "hook_force_y_h_n",
    "hook_force_z_h_n",
];
const N_SIGNALS: usize = SIGNALS.len();

/// Harmonics of the stride frequency reported per signal (k = 1..=N_HARMONICS).
pub const N_HARMONICS: usize = 5;
/// Half width of the band around each harmonic, as a fraction of the stride frequency.
pub const HARMONIC_HALF_WIDTH: f64 = 0.2;
/// Target sample period of the recorded signals, s (100 Hz: the arm's and the gaits' content
/// lies below 20 Hz).
pub const SAMPLE_PERIOD_S: f64 = 0.01;
/// Fewest post-transient samples for spectra (shorter runs have none).
pub const MIN_SAMPLES: usize = 64;

/// Power spectrum of one signal, reduced to what tables need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalSpectrum {
    /// Signal name with its unit (one of [`SIGNALS`]).
    pub signal: String,
    /// RMS about the mean, signal unit.
    pub rms: f64,
    /// Frequency of the spectrum's peak (DC and the lowest bin excluded), Hz.
    pub dominant_frequency_hz: Option<f64>,
    /// Share of the power within the bands around the first harmonics of the stride, 0..1.
    pub stride_harmonic_fraction: f64,
    /// Amplitude at the stride harmonics k = 1..=5, `sqrt(2 P_k)` of the band power, signal
    /// unit.
    pub harmonic_amplitudes: Vec<f64>,
}

/// The arm's linear model at the run's carrying equilibrium and what it predicts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmPrediction {
    /// Carrying equilibrium, rad.
    pub equilibrium_rad: [f64; 3],
    /// Natural frequency of each joint with the others held, Hz.
    pub joint_frequency_hz: [f64; 3],
    /// Damping ratio of each joint with the others held.
    pub joint_damping_ratio: [f64; 3],
    /// Decay time constant of each joint's free oscillation with the others held,
    /// `1 / (2 pi f zeta)`, s (`None`: undamped or without a spring): how long the joint takes
    /// to forget its start to 1/e.
    #[serde(default)]
    pub joint_decay_time_s: [Option<f64>; 3],
    /// `joint_frequency_hz / stride_frequency_hz`.
    pub frequency_ratio: [f64; 3],
    /// Natural frequencies of the coupled arm (undamped modes), Hz, ascending.
    pub modal_frequency_hz: [f64; 3],
    /// RMS of q1..q3 predicted from the measured trunk motion, rad.
    pub rms_q_predicted_rad: [f64; 3],
    /// RMS of q1..q3 in the simulation (same samples), rad.
    pub rms_q_measured_rad: [f64; 3],
    /// RMS of the hook force's fluctuation on the robot, heading frame, predicted, N.
    pub hook_force_rms_predicted_n: [f64; 3],
    /// The same in the simulation, N.
    pub hook_force_rms_measured_n: [f64; 3],
    /// The stride harmonics, Hz.
    pub harmonics_hz: Vec<f64>,
    /// Amplitude of q1..q3 at the harmonics, predicted, rad.
    pub q_amplitude_predicted_rad: [Vec<f64>; 3],
    /// Amplitude of q1..q3 at the harmonics, simulated, rad.
    pub q_amplitude_measured_rad: [Vec<f64>; 3],
}

/// The excitation part of a run summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExcitationSummary {
    /// Sample period of the recorded signals, s.
    pub sample_period_s: f64,
    /// Post-transient samples.
    pub samples: usize,
    /// The gait's stride frequency, Hz.
    pub stride_frequency_hz: f64,
    /// One spectrum per signal, in the order of [`SIGNALS`].
    pub spectra: Vec<SignalSpectrum>,
    /// The linear model's prediction (`None` when the arm could not be linearised).
    pub arm: Option<ArmPrediction>,
}

/// Accumulates the post-transient signals of an episode.
#[derive(Debug, Clone)]
pub struct ExcitationRecorder {
    transient_s: f64,
    steps_per_sample: u32,
    sample_period_s: f64,
    block_signals: [f64; N_SIGNALS],
    block_inputs: [f64; INPUT_CHANNEL_COUNT],
    block_len: u32,
    yaw_prev_rad: Option<f64>,
    /// Trunk twist at the end of the previous sample (linear world, angular trunk frame).
    twist_prev: Option<([f64; 3], [f64; 3])>,
    yaw_turns_rad: f64,
    signals: Vec<[f64; N_SIGNALS]>,
    inputs: Vec<[f64; INPUT_CHANNEL_COUNT]>,
}

impl ExcitationRecorder {
    /// A recorder for physics steps of `step_s`, starting at `transient_s`, with room for
    /// `duration_s`.
    pub fn new(transient_s: f64, step_s: f64, duration_s: f64) -> Self {
        let steps_per_sample = ((SAMPLE_PERIOD_S / step_s).round() as u32).max(1);
        let sample_period_s = step_s * steps_per_sample as f64;
        let capacity = ((duration_s - transient_s).max(0.0) / sample_period_s) as usize + 1;
        ExcitationRecorder {
            transient_s,
            steps_per_sample,
            sample_period_s,
            block_signals: [0.0; N_SIGNALS],
            block_inputs: [0.0; INPUT_CHANNEL_COUNT],
            block_len: 0,
            yaw_prev_rad: None,
            twist_prev: None,
            yaw_turns_rad: 0.0,
            signals: Vec::with_capacity(capacity),
            inputs: Vec::with_capacity(capacity),
        }
    }

    /// Adds one physics step's record (the trunk's twist is the one the step ended with).
    pub fn push(&mut self, record: &StepRecord) {
        let base_twist = (record.base_linvel_w_mps, record.base_angvel_b_radps);
        // The yaw is unwrapped from the first step on, so that a turn never jumps by 2 pi.
        let yaw = match self.yaw_prev_rad {
            Some(prev) => {
                let mut d = record.yaw_rad() - prev;
                d -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
                self.yaw_turns_rad += d;
                self.yaw_turns_rad
            }
            None => {
                self.yaw_turns_rad = record.yaw_rad();
                record.yaw_rad()
            }
        };
        self.yaw_prev_rad = Some(record.yaw_rad());
        if record.time_s < self.transient_s {
            self.twist_prev = Some(base_twist);
            return;
        }
        let (s, c) = record.yaw_rad().sin_cos();
        let to_h = |v: [f64; 3]| [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]];
        let acc_h = to_h(record.payload_acc_w_mps2);
        let force_h = to_h(record.hook_force_w_n);
        let q = record.arm_q_rad;
        let signals = [
            q[0],
            q[1],
            q[2],
            record.base_pos_w_m[1],
            yaw,
            acc_h[0],
            acc_h[1],
            acc_h[2],
            force_h[0],
            force_h[1],
            force_h[2],
        ];
        // Rotations are averaged over the sample; accelerations are set when it closes.
        let inputs = [
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            record.roll_rad(),
            record.pitch_rad(),
            yaw,
        ];
        for (b, v) in self.block_signals.iter_mut().zip(signals) {
            *b += v;
        }
        for (b, v) in self.block_inputs.iter_mut().zip(inputs) {
            *b += v;
        }
        self.block_len += 1;
        if self.block_len == self.steps_per_sample {
            let n = self.block_len as f64;
            let mut inputs = self.block_inputs.map(|v| v / n);
            let (lin_w, ang_b) = base_twist;
            let (lin_prev, ang_prev) = self.twist_prev.unwrap_or(base_twist);
            let t = self.sample_period_s;
            let acc_h = to_h([0, 1, 2].map(|i| (lin_w[i] - lin_prev[i]) / t));
            inputs[..3].copy_from_slice(&acc_h);
            for i in 0..3 {
                inputs[3 + i] = (ang_b[i] - ang_prev[i]) / t;
            }
            self.twist_prev = Some(base_twist);
            self.signals.push(self.block_signals.map(|v| v / n));
            self.inputs.push(inputs);
            self.block_signals = [0.0; N_SIGNALS];
            self.block_inputs = [0.0; INPUT_CHANNEL_COUNT];
            self.block_len = 0;
        }
    }

    /// Post-transient samples so far.
    pub fn samples(&self) -> usize {
        self.signals.len()
    }

    /// The recorded signal `index` (of [`SIGNALS`]).
    fn column(&self, index: usize) -> Vec<f64> {
        self.signals.iter().map(|s| s[index]).collect()
    }

    /// Spectra of the recorded signals and, with `arm`, the arm model's prediction; `None`
    /// when fewer than `MIN_SAMPLES` (64) were recorded or a signal is not finite.
    pub fn summarise(
        &self,
        stride_frequency_hz: f64,
        arm: Option<&ArmLinearisation>,
    ) -> Option<ExcitationSummary> {
        if self.samples() < MIN_SAMPLES {
            return None;
        }
        let dt = self.sample_period_s;
        let mut spectra = Vec::with_capacity(N_SIGNALS);
        for (i, name) in SIGNALS.iter().enumerate() {
            let series = self.column(i);
            let psd = Psd::welch(&series, dt, WelchSettings::default()).ok()?;
            spectra.push(reduce(name, &series, &psd, stride_frequency_hz));
        }
        let arm = arm.and_then(|a| self.predict(a, stride_frequency_hz));
        Some(ExcitationSummary {
            sample_period_s: dt,
            samples: self.samples(),
            stride_frequency_hz,
            spectra,
            arm,
        })
    }

    fn predict(&self, arm: &ArmLinearisation, f0_hz: f64) -> Option<ArmPrediction> {
        let dt = self.sample_period_s;
        let prediction = arm.model.predict(&self.inputs, dt).ok()?;
        let measured_q: [Vec<f64>; 3] = [0, 1, 2].map(|j| self.column(j));
        let rms_q_measured_rad = [0, 1, 2].map(|j| rms_about_mean(&measured_q[j]));
        let hook_force_rms_measured_n = [8, 9, 10].map(|j| rms_about_mean(&self.column(j)));
        let rms_y = prediction.rms_y();
        let hook_force_rms_predicted_n = [0, 1, 2].map(|j| rms_y.get(j).copied().unwrap_or(0.0));
        let harmonics_hz: Vec<f64> = (1..=N_HARMONICS).map(|k| k as f64 * f0_hz).collect();
        let amplitudes = |series: &[f64]| -> Option<Vec<f64>> {
            let psd = Psd::welch(series, dt, WelchSettings::default()).ok()?;
            Some(harmonic_amplitudes(&psd, f0_hz))
        };
        let predicted: Vec<Vec<f64>> = (0..3)
            .map(|j| prediction.x_rad().iter().map(|x| x[j]).collect())
            .collect();
        let q_amplitude_predicted_rad = [
            amplitudes(&predicted[0])?,
            amplitudes(&predicted[1])?,
            amplitudes(&predicted[2])?,
        ];
        let q_amplitude_measured_rad = [
            amplitudes(&measured_q[0])?,
            amplitudes(&measured_q[1])?,
            amplitudes(&measured_q[2])?,
        ];
        Some(ArmPrediction {
            equilibrium_rad: arm.equilibrium_rad,
            joint_frequency_hz: arm.joint_frequency_hz,
            joint_damping_ratio: arm.joint_damping_ratio,
            joint_decay_time_s: std::array::from_fn(|j| {
                let rate = 2.0
                    * std::f64::consts::PI
                    * arm.joint_frequency_hz[j]
                    * arm.joint_damping_ratio[j];
                (rate > 0.0 && rate.is_finite()).then(|| 1.0 / rate)
            }),
            frequency_ratio: arm.joint_frequency_hz.map(|f| f / f0_hz),
            modal_frequency_hz: arm.model.natural_frequencies_hz().ok()?,
            rms_q_predicted_rad: prediction.rms_x(),
            rms_q_measured_rad,
            hook_force_rms_predicted_n,
            hook_force_rms_measured_n,
            harmonics_hz,
            q_amplitude_predicted_rad,
            q_amplitude_measured_rad,
        })
    }
}

fn harmonic_amplitudes(psd: &Psd, f0_hz: f64) -> Vec<f64> {
    psd.harmonic_powers(f0_hz, N_HARMONICS, HARMONIC_HALF_WIDTH * f0_hz)
        .into_iter()
        .map(|p| (2.0 * p).sqrt())
        .collect()
}

/// RMS of `v` about its mean.
fn rms_about_mean(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt()
}

fn reduce(name: &str, series: &[f64], psd: &Psd, f0_hz: f64) -> SignalSpectrum {
    SignalSpectrum {
        signal: name.to_string(),
        rms: rms_about_mean(series),
        dominant_frequency_hz: psd.dominant_frequency_hz(),
        stride_harmonic_fraction: psd.harmonic_fraction(
            f0_hz,
            N_HARMONICS,
            HARMONIC_HALF_WIDTH * f0_hz,
        ),
        harmonic_amplitudes: harmonic_amplitudes(psd, f0_hz),
    }
}
