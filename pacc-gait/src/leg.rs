//! Leg identifiers in the fixed order FL, FR, RL, RR.

use core::fmt;

/// One leg of the quadruped.
///
/// The order (and [`Leg::index`]) is FL, FR, RL, RR = 0..3 everywhere in the
/// project. In the study's notation LF = [`Leg::FL`], RF = [`Leg::FR`],
/// LH = [`Leg::RL`], RH = [`Leg::RR`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Leg {
    /// Front left (LF), index 0.
    FL,
    /// Front right (RF), index 1.
    FR,
    /// Rear (hind) left (LH), index 2.
    RL,
    /// Rear (hind) right (RH), index 3.
    RR,
}

impl Leg {
    /// Number of legs: the length of every per-leg array.
    pub const COUNT: usize = 4;

    /// All legs in index order.
    pub const ALL: [Leg; Leg::COUNT] = [Leg::FL, Leg::FR, Leg::RL, Leg::RR];

    /// A leg's joints from the trunk out (hip abduction, thigh, calf): the suffixes of their
    /// names in the MJCF (`FL_hip_joint`, ...) and the order of the per-leg joint arrays.
    pub const JOINTS: [&'static str; 3] = ["hip", "thigh", "calf"];

    /// Study notation: left front.
    pub const LF: Leg = Leg::FL;
    /// Study notation: right front.
    pub const RF: Leg = Leg::FR;
    /// Study notation: left hind.
    pub const LH: Leg = Leg::RL;
    /// Study notation: right hind.
    pub const RH: Leg = Leg::RR;

    /// Index 0..3 in the order FL, FR, RL, RR.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The leg with the given index, `None` for `index > 3`.
    pub const fn from_index(index: usize) -> Option<Leg> {
        match index {
            0 => Some(Leg::FL),
            1 => Some(Leg::FR),
            2 => Some(Leg::RL),
            3 => Some(Leg::RR),
            _ => None,
        }
    }

    /// `true` for the left legs (FL, RL), whose hips sit at +y in the body frame.
    pub const fn is_left(self) -> bool {
        matches!(self, Leg::FL | Leg::RL)
    }

    /// `true` for the front legs (FL, FR).
    pub const fn is_front(self) -> bool {
        matches!(self, Leg::FL | Leg::FR)
    }

    /// +1.0 for left legs, -1.0 for right legs: the sign of the body-frame y
    /// axis pointing outward from the trunk at this leg.
    pub const fn lateral_sign(self) -> f64 {
        if self.is_left() {
            1.0
        } else {
            -1.0
        }
    }

    /// Name in the model's and the logs' notation (`FL`, `FR`, `RL`, `RR`): the prefix of the
    /// leg's joints, bodies and sites in the MJCF.
    pub const fn name(self) -> &'static str {
        match self {
            Leg::FL => "FL",
            Leg::FR => "FR",
            Leg::RL => "RL",
            Leg::RR => "RR",
        }
    }

    /// Name in the study's notation (LF, RF, LH, RH).
    pub const fn study_name(self) -> &'static str {
        match self {
            Leg::FL => "LF",
            Leg::FR => "RF",
            Leg::RL => "LH",
            Leg::RR => "RH",
        }
    }
}

impl fmt::Display for Leg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trips_in_fixed_order() {
        for (i, leg) in Leg::ALL.iter().enumerate() {
            assert_eq!(leg.index(), i);
            assert_eq!(Leg::from_index(i), Some(*leg));
        }
        assert_eq!(Leg::from_index(4), None);
    }

    #[test]
    fn study_aliases_match() {
        assert_eq!(Leg::LF, Leg::FL);
        assert_eq!(Leg::RF, Leg::FR);
        assert_eq!(Leg::LH, Leg::RL);
        assert_eq!(Leg::RH, Leg::RR);
        assert_eq!(Leg::RL.study_name(), "LH");
        assert_eq!(Leg::FR.lateral_sign(), -1.0);
        assert_eq!(Leg::RL.lateral_sign(), 1.0);
    }
}
