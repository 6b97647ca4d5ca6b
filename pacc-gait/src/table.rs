//! The table of named gaits (data, not code), read by the gait parameters and by the error
//! messages that list the known names. The defaults are explained in the [`params`] module's
//! documentation.
//!
//! [`params`]: crate::params

use crate::Leg;

/// One row of the table of named gaits: data, not code.
pub(crate) struct NamedGait {
    pub(crate) name: &'static str,
    pub(crate) description: &'static str,
    /// Lift-off groups in footfall order; the groups are equally spaced in the cycle.
    pub(crate) sequence: &'static [&'static [Leg]],
    pub(crate) frequency_hz: f64,
    pub(crate) duty_factor: f64,
    pub(crate) min_stance_feet: usize,
}

/// The gaits of the study (defaults explained in the module documentation).
pub(crate) const NAMED_GAITS: [NamedGait; 7] = [
    NamedGait {
        name: "bdc",
        description: "back-diagonal crawl, LF-RH-RF-LH",
        sequence: &[&[Leg::FL], &[Leg::RR], &[Leg::FR], &[Leg::RL]],
        frequency_hz: 0.5,
        duty_factor: 0.8,
        min_stance_feet: 3,
    },
    NamedGait {
        name: "cdc",
        description: "cross-diagonal crawl, LF-RF-LH-RH",
        sequence: &[&[Leg::FL], &[Leg::FR], &[Leg::RL], &[Leg::RR]],
        frequency_hz: 0.5,
        duty_factor: 0.8,
        min_stance_feet: 3,
    },
    NamedGait {
        name: "cc",
        description: "circular crawl, LF-RF-RH-LH",
        sequence: &[&[Leg::FL], &[Leg::FR], &[Leg::RR], &[Leg::RL]],
        frequency_hz: 0.5,
        duty_factor: 0.8,
        min_stance_feet: 3,
    },
    NamedGait {
        name: "trot",
        description: "trot, (LF+RH)-(RF+LH)",
        sequence: &[&[Leg::FL, Leg::RR], &[Leg::FR, Leg::RL]],
        frequency_hz: 1.4,
        duty_factor: 0.65,
        min_stance_feet: 2,
    },
    NamedGait {
        name: "bdc_lab",
        description: "back-diagonal crawl as the lab's generator executes it, LF-LH-RF-RH",
        sequence: &[&[Leg::FL], &[Leg::RL], &[Leg::FR], &[Leg::RR]],
        frequency_hz: 0.5,
        duty_factor: 0.8,
        min_stance_feet: 3,
    },
    NamedGait {
        name: "cdc_lab",
        description: "cross-diagonal crawl as the lab's generator executes it, LF-RH-LH-RF",
        sequence: &[&[Leg::FL], &[Leg::RR], &[Leg::RL], &[Leg::FR]],
        frequency_hz: 0.5,
        duty_factor: 0.8,
        min_stance_feet: 3,
    },
    NamedGait {
        name: "cc_lab",
        description: "circular crawl as the lab's generator executes it, LF-LH-RH-RF",
        sequence: &[&[Leg::FL], &[Leg::RL], &[Leg::RR], &[Leg::FR]],
        frequency_hz: 0.5,
        duty_factor: 0.8,
        min_stance_feet: 3,
    },
];

/// Comma-separated names of the table, for error messages.
pub(crate) fn write_gait_names(f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
    for (k, row) in NAMED_GAITS.iter().enumerate() {
        if k > 0 {
            f.write_str(", ")?;
        }
        f.write_str(row.name)?;
    }
    Ok(())
}
