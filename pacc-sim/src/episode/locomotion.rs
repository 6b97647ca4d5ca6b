//! Post-transient locomotion statistics of an episode (speed, attitude, stance, height,
//! hook-force estimate error), on the metrics crate's streaming accumulators.

use crate::step::StepRecord;
use pacc_metrics::RunningStats;

/// Streaming locomotion statistics; samples before `transient_s` are ignored.
#[derive(Debug, Clone)]
pub struct LocomotionStats {
    transient_s: f64,
    step_s: f64,
    forward_mps: RunningStats,
    lateral_mps: RunningStats,
    abs_roll_rad: RunningStats,
    abs_pitch_rad: RunningStats,
    stance_feet: RunningStats,
    trunk_height_m: RunningStats,
    estimate_error_sq_n2: RunningStats,
    below_three_since_s: Option<f64>,
    max_below_three_s: f64,
}

/// The statistics at the end of a run (`None`: no post-transient sample), part of the run's
/// summary (`summary.json`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LocomotionSummary {
    /// Mean forward (heading-frame) trunk velocity, m/s.
    pub mean_forward_velocity_mps: Option<f64>,
    /// Mean lateral (heading-frame) trunk velocity, m/s.
    pub mean_lateral_velocity_mps: Option<f64>,
    /// Largest |roll|, rad.
    pub max_abs_roll_rad: Option<f64>,
    /// Largest |pitch|, rad.
    pub max_abs_pitch_rad: Option<f64>,
    /// Fewest feet in contact.
    pub min_stance_feet: Option<u32>,
    /// Longest interval with fewer than three feet in contact, s.
    pub max_time_below_three_feet_s: f64,
    /// Trunk height (min, max), m.
    pub trunk_height_range_m: Option<(f64, f64)>,
    /// RMS of the hook-force estimate's error (estimate - truth, 3D), N.
    #[serde(alias = "ee_force_est_error_rms_n")]
    pub hook_force_estimate_error_rms_n: Option<f64>,
}

impl LocomotionStats {
    /// Statistics that start at `transient_s`, for samples `step_s` apart.
    pub fn new(transient_s: f64, step_s: f64) -> Self {
        LocomotionStats {
            transient_s,
            step_s,
            forward_mps: RunningStats::new(),
            lateral_mps: RunningStats::new(),
            abs_roll_rad: RunningStats::new(),
            abs_pitch_rad: RunningStats::new(),
            stance_feet: RunningStats::new(),
            trunk_height_m: RunningStats::new(),
            estimate_error_sq_n2: RunningStats::new(),
            below_three_since_s: None,
            max_below_three_s: 0.0,
        }
    }

    /// Adds one physics step's record (with the controller's hook-force estimate). Non-finite
    /// values are not counted.
    pub fn push(&mut self, record: &StepRecord) {
        let t_s = record.time_s;
        if t_s < self.transient_s {
            return;
        }
        let v = record.base_linvel_w_mps;
        let (s, c) = record.yaw_rad().sin_cos();
        let _ = self.forward_mps.push(c * v[0] + s * v[1]);
        let _ = self.lateral_mps.push(-s * v[0] + c * v[1]);
        let _ = self.abs_roll_rad.push(record.roll_rad().abs());
        let _ = self.abs_pitch_rad.push(record.pitch_rad().abs());
        let feet = record.contact.iter().filter(|c| **c).count();
        let _ = self.stance_feet.push(feet as f64);
        if feet < 3 {
            let since = *self.below_three_since_s.get_or_insert(t_s);
            self.max_below_three_s = self.max_below_three_s.max(t_s - since + self.step_s);
        } else {
            self.below_three_since_s = None;
        }
        let _ = self.trunk_height_m.push(record.base_pos_w_m[2]);
        let err2: f64 = record
            .hook_force_estimate_w_n
            .iter()
            .zip(&record.hook_force_w_n)
            .map(|(e, t)| (e - t).powi(2))
            .sum();
        let _ = self.estimate_error_sq_n2.push(err2);
    }

    /// The statistics so far.
    pub fn summary(&self) -> LocomotionSummary {
        LocomotionSummary {
            mean_forward_velocity_mps: self.forward_mps.mean(),
            mean_lateral_velocity_mps: self.lateral_mps.mean(),
            max_abs_roll_rad: self.abs_roll_rad.max(),
            max_abs_pitch_rad: self.abs_pitch_rad.max(),
            min_stance_feet: self.stance_feet.min().map(|f| f as u32),
            max_time_below_three_feet_s: self.max_below_three_s,
            trunk_height_range_m: self.trunk_height_m.min().zip(self.trunk_height_m.max()),
            hook_force_estimate_error_rms_n: self.estimate_error_sq_n2.mean().map(f64::sqrt),
        }
    }
}
