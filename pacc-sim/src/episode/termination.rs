//! When an episode ends early: the termination policy on each physics step's record.

use crate::step::StepRecord;
use crate::summary::Outcome;

/// Why an episode ended, with the reason in words.
#[derive(Debug, Clone, PartialEq)]
pub struct Ending {
    /// How the run ended.
    pub outcome: Outcome,
    /// Why, in words (empty for a completed run).
    pub detail: String,
}

impl Ending {
    /// An ending with its reason.
    pub fn new(outcome: Outcome, detail: impl Into<String>) -> Self {
        Ending {
            outcome,
            detail: detail.into(),
        }
    }
}

/// The limits that end a run as a fall or a dropped payload. The simulator's own failures
/// (divergence), the controller's errors and stop requests end it too; they are reported where
/// they happen, not judged here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Termination {
    /// The trunk lower than this is a fall, m.
    pub min_trunk_height_m: f64,
    /// |roll| or |pitch| larger than this is a fall, rad.
    pub max_tilt_rad: f64,
}

impl Default for Termination {
    fn default() -> Self {
        Termination {
            min_trunk_height_m: super::FALL_TRUNK_HEIGHT_M,
            max_tilt_rad: super::FALL_TILT_RAD,
        }
    }
}

impl Termination {
    /// The ending this step's record calls for, if any.
    pub fn check(&self, record: &StepRecord) -> Option<Ending> {
        let z_m = record.base_pos_w_m[2];
        if z_m < self.min_trunk_height_m {
            return Some(Ending::new(
                Outcome::Fell,
                format!("trunk height {z_m:.3} m < {} m", self.min_trunk_height_m),
            ));
        }
        let (roll, pitch) = (record.roll_rad(), record.pitch_rad());
        if roll.abs() > self.max_tilt_rad || pitch.abs() > self.max_tilt_rad {
            return Some(Ending::new(
                Outcome::Fell,
                format!(
                    "roll {roll:.3} rad, pitch {pitch:.3} rad beyond {} rad",
                    self.max_tilt_rad
                ),
            ));
        }
        if record.payload_on_floor {
            return Some(Ending::new(
                Outcome::PayloadOnFloor,
                format!("payload touched the floor at t = {:.3} s", record.time_s),
            ));
        }
        None
    }
}
