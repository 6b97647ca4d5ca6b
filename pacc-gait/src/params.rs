//! Gait descriptions: the table of named gaits and validated parameters.
//!
//! Phase convention (the one of the scheduler): every leg has a phase
//! `phi_i = (c + offset_i) mod 1`, where `c` is the gait clock in cycles; the
//! leg is in stance while `phi_i < duty_factor` and in swing otherwise. Leg
//! `i` lifts off when `phi_i` reaches the duty factor, i.e. at clock value
//! `c = duty_factor - offset_i (mod 1)`: a **larger offset lifts off
//! earlier**.
//!
//! # Named gaits
//!
//! Each is a row of a table (lift-off sequence, frequency, duty factor,
//! required stance feet); the offsets follow from the sequence (see
//! [`GaitParams::from_liftoff_sequence`]).
//!
//! | name | gait | lift-off sequence | offsets FL, FR, RL, RR | f (Hz) | D | feet down |
//! |---|---|---|---|---|---|---|
//! | `bdc` | back-diagonal crawl | LF-RH-RF-LH | 0.75, 0.25, 0, 0.5 | 0.5 | 0.8 | >= 3 |
//! | `cdc` | cross-diagonal crawl | LF-RF-LH-RH | 0.75, 0.5, 0.25, 0 | 0.5 | 0.8 | >= 3 |
//! | `cc` | circular crawl | LF-RF-RH-LH | 0.75, 0.5, 0, 0.25 | 0.5 | 0.8 | >= 3 |
//! | `trot` | trot | (LF+RH)-(RF+LH) | 0.5, 0, 0, 0.5 | 1.4 | 0.65 | >= 2 |
//! | `bdc_lab` | back-diagonal crawl as executed by the lab's gait generator | LF-LH-RF-RH | 0.75, 0.25, 0.5, 0 | 0.5 | 0.8 | >= 3 |
//! | `cdc_lab` | cross-diagonal crawl as executed by the lab's gait generator | LF-RH-LH-RF | 0.75, 0, 0.25, 0.5 | 0.5 | 0.8 | >= 3 |
//! | `cc_lab` | circular crawl as executed by the lab's gait generator | LF-LH-RH-RF | 0.75, 0, 0.5, 0.25 | 0.5 | 0.8 | >= 3 |
//!
//! The `_lab` rows are the footfall orders that the study's public gait generator executes
//! with its crawl offsets (a larger offset lifts off earlier there too, so its
//! back-diagonal offsets FL 0, FR 0.5, RL 0.75, RR 0.25 lift LF, LH, RF, RH in turn); they
//! differ from the orders the study's text writes. `cdc_lab` and `cc_lab` are the left-right
//! mirror images of `cdc` and `cc`; `bdc_lab` is a different order (both sides' legs in
//! turn, a lateral-sequence crawl). Which of the two the study ran is not known, so both are
//! offered (`docs/protocol.md`, "Gaits").
//!
//! Why these defaults (the study's gaits: `docs/protocol.md`, "Gaits"):
//! - Crawls, 0.5 Hz and D = 0.8: the upper end of the 0.4-0.5 Hz and
//!   0.78-0.8 the study's controllers use (`docs/controller.md`, "Values
//!   taken from the study's controllers"). Lift-offs are 0.25 cycle apart
//!   and a swing lasts 0.2 cycle (0.4 s), so three feet are always down and
//!   a 0.05 cycle (0.1 s) four-foot phase separates the swings: time for the
//!   body to shift from one support triangle to the next (D = 0.78 would
//!   leave 0.06 s). At the study's 0.1 m/s the stride is 0.2 m, and a
//!   20 x 0.04 s MPC horizon sees a whole swing and the next lift-off. (A controller
//!   profile may set its own crawl timing: the study's `pacc` profile runs them at 0.4 Hz
//!   and D = 0.78, the study author's configuration.)
//! - Trot, 1.4 Hz and D = 0.65, the study's trot: swing 0.25 s,
//!   stance 0.46 s, 0.15 cycle (0.11 s) of four-foot support between the
//!   diagonal pairs; stride 0.07 m at 0.1 m/s.

use crate::error::{require_positive, GaitError, RangeError};
use crate::table::NAMED_GAITS;
use crate::Leg;

pacc_check::settings! {
    /// A gait's timing as a file sets it (a scenario's `[controller.gait]` table): the
    /// settings of [`GaitParams`] a user may change; [`GaitParams::with_timing`] applies them,
    /// with the gait's own checks (a crawl keeps three feet down).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct GaitTiming {
        keys GaitTimingPatch {
            /// Step frequency, Hz.
            pub frequency_hz: f64 = pacc_check::Allowed::AboveUpTo(0.0, 5.0);
            /// Stance fraction of a cycle; crawls must keep three feet down.
            pub duty_factor: f64 = pacc_check::Allowed::Open(0.0, 1.0);
            /// Custom footfall: phase offsets FL, FR, RL, RR, cycles (a larger offset lifts off
            /// earlier).
            pub phase_offsets: [f64; 4] = pacc_check::Allowed::FromBelow(0.0, 1.0),
                serde(with = "pacc_check::fixed_array");
        }
    }
}

/// A validated periodic gait: per-leg phase offsets, step frequency and duty
/// factor.
///
/// Fields are private so that every value in use has passed validation:
/// - `duty_factor` in the open interval (0, 1),
/// - `frequency_hz` finite and > 0,
/// - four offsets (FL, FR, RL, RR), each in `[0, 1)` cycles,
/// - the schedule never has fewer than `min_stance_feet` feet in stance
///   (3 for the crawls, 2 for trot).
///
/// See the [module documentation](self) for the phase convention.
///
/// ```
/// use pacc_gait::{GaitParams, Leg};
///
/// let bdc = GaitParams::from_name("bdc")?;
/// assert_eq!(bdc.frequency_hz(), 0.5);
/// assert_eq!(bdc.duty_factor(), 0.8);
/// // Footfall order as the study writes it: LF, RH, RF, LH.
/// assert_eq!(bdc.liftoff_order(), [Leg::LF, Leg::RH, Leg::RF, Leg::LH]);
///
/// // Too short a stance for a crawl: two feet would be in the air together.
/// assert!(GaitParams::bdc().with_duty_factor(0.7).is_err());
/// # Ok::<(), pacc_gait::GaitError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct GaitParams {
    name: String,
    phase_offsets: [f64; 4],
    frequency_hz: f64,
    duty_factor: f64,
    min_stance_feet: usize,
}

impl GaitParams {
    /// A custom gait from per-leg phase offsets (cycles, in `[0, 1)`, order
    /// FL, FR, RL, RR; a larger offset lifts off earlier), step frequency,
    /// duty factor and the number of feet that must be in stance at all times.
    pub fn new(
        name: &str,
        phase_offsets: &[f64],
        frequency_hz: f64,
        duty_factor: f64,
        min_stance_feet: usize,
    ) -> Result<Self, GaitError> {
        let offsets: [f64; 4] = phase_offsets
            .try_into()
            .map_err(|_| GaitError::OffsetCount {
                count: phase_offsets.len(),
            })?;
        let params = GaitParams {
            name: name.to_owned(),
            phase_offsets: offsets,
            frequency_hz,
            duty_factor,
            min_stance_feet,
        };
        params.validate()?;
        Ok(params)
    }

    /// A custom gait from its lift-off sequence: `sequence[k]` is the group of
    /// legs lifting off together as the `k`-th event of a cycle; the groups are
    /// spaced `1 / sequence.len()` cycles apart, and every leg appears exactly
    /// once. The first group lifts off first after the scheduler starts.
    pub fn from_liftoff_sequence(
        name: &str,
        sequence: &[&[Leg]],
        frequency_hz: f64,
        duty_factor: f64,
        min_stance_feet: usize,
    ) -> Result<Self, GaitError> {
        let offsets = offsets_from_sequence(sequence)?;
        Self::new(name, &offsets, frequency_hz, duty_factor, min_stance_feet)
    }

    /// A gait of the table by the name users type: `bdc`, `cdc`, `cc`, `trot`,
    /// `bdc_lab`, `cdc_lab` or `cc_lab` (case-insensitive), with its default frequency and
    /// duty factor.
    pub fn from_name(name: &str) -> Result<Self, GaitError> {
        let row = NAMED_GAITS
            .iter()
            .find(|row| row.name.eq_ignore_ascii_case(name.trim()))
            .ok_or_else(|| GaitError::UnknownGait {
                name: name.to_owned(),
            })?;
        Self::from_liftoff_sequence(
            row.name,
            row.sequence,
            row.frequency_hz,
            row.duty_factor,
            row.min_stance_feet,
        )
    }

    /// Names of the table's gaits with a short description each.
    pub fn named_gaits() -> impl Iterator<Item = (&'static str, &'static str)> {
        NAMED_GAITS.iter().map(|row| (row.name, row.description))
    }

    /// Back-diagonal crawl (LF-RH-RF-LH), 0.5 Hz, duty factor 0.8.
    pub fn bdc() -> Self {
        Self::named_default("bdc")
    }

    /// Cross-diagonal crawl (LF-RF-LH-RH), 0.5 Hz, duty factor 0.8.
    pub fn cdc() -> Self {
        Self::named_default("cdc")
    }

    /// Circular crawl (LF-RF-RH-LH), 0.5 Hz, duty factor 0.8.
    pub fn cc() -> Self {
        Self::named_default("cc")
    }

    /// Trot ((LF+RH)-(RF+LH)), 1.4 Hz, duty factor 0.65.
    pub fn trot() -> Self {
        Self::named_default("trot")
    }

    fn named_default(name: &str) -> Self {
        match Self::from_name(name) {
            Ok(params) => params,
            // The table is constant and covered by tests.
            Err(err) => unreachable!("named gait table entry {name} is invalid: {err}"),
        }
    }

    /// The same gait with another step frequency (validated).
    pub fn with_frequency_hz(mut self, frequency_hz: f64) -> Result<Self, GaitError> {
        self.frequency_hz = frequency_hz;
        self.validate()?;
        Ok(self)
    }

    /// The same gait with another duty factor (validated, including the
    /// minimum number of stance feet).
    pub fn with_duty_factor(mut self, duty_factor: f64) -> Result<Self, GaitError> {
        self.duty_factor = duty_factor;
        self.validate()?;
        Ok(self)
    }

    /// Name of the gait (`"bdc"`, ..., or the custom name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Phase offsets in cycles, order FL, FR, RL, RR.
    pub fn phase_offsets(&self) -> [f64; 4] {
        self.phase_offsets
    }

    /// Phase offset of one leg in cycles.
    pub fn phase_offset(&self, leg: Leg) -> f64 {
        self.phase_offsets[leg.index()]
    }

    /// Step (cycle) frequency in Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.frequency_hz
    }

    /// Fraction of a cycle each leg spends in stance.
    pub fn duty_factor(&self) -> f64 {
        self.duty_factor
    }

    /// The gait's timing (frequency, duty factor, phase offsets).
    pub fn timing(&self) -> GaitTiming {
        GaitTiming {
            frequency_hz: self.frequency_hz,
            duty_factor: self.duty_factor,
            phase_offsets: self.phase_offsets,
        }
    }

    /// This gait (its name and the feet it keeps down) with another timing, checked as
    /// [`GaitParams::new`] checks it.
    pub fn with_timing(&self, timing: &GaitTiming) -> Result<Self, GaitError> {
        timing.check_settings().map_err(GaitError::Setting)?;
        Self::new(
            &self.name,
            &timing.phase_offsets,
            timing.frequency_hz,
            timing.duty_factor,
            self.min_stance_feet,
        )
    }

    /// Feet that the schedule keeps in stance at all times.
    pub fn min_stance_feet(&self) -> usize {
        self.min_stance_feet
    }

    /// Cycle period `1 / f` in seconds.
    pub fn period_s(&self) -> f64 {
        1.0 / self.frequency_hz
    }

    /// Stance duration `D / f` in seconds.
    pub fn stance_duration_s(&self) -> f64 {
        self.duty_factor / self.frequency_hz
    }

    /// Swing duration `(1 - D) / f` in seconds.
    pub fn swing_duration_s(&self) -> f64 {
        (1.0 - self.duty_factor) / self.frequency_hz
    }

    /// The clock value (cycles, in `[0, 1)`) at which `leg` lifts off:
    /// `duty_factor - offset (mod 1)`.
    pub fn liftoff_cycle_phase(&self, leg: Leg) -> f64 {
        (self.duty_factor - self.phase_offset(leg)).rem_euclid(1.0)
    }

    /// Legs sorted by the time of their lift-off after the clock's origin
    /// (where the scheduler starts): the footfall order. Ties keep the order
    /// FL, FR, RL, RR.
    pub fn liftoff_order(&self) -> [Leg; 4] {
        let mut legs = Leg::ALL;
        legs.sort_by(|a, b| {
            self.liftoff_cycle_phase(*a)
                .total_cmp(&self.liftoff_cycle_phase(*b))
        });
        legs
    }

    /// The fewest feet in stance over a cycle, and a cycle phase where it
    /// occurs. Exact: the stance count is piecewise constant between the
    /// lift-off and touchdown events, so it is evaluated once per interval.
    pub fn min_stance_count(&self) -> (usize, f64) {
        let mut events = [0.0; 9];
        for leg in Leg::ALL {
            let offset = self.phase_offset(leg);
            events[2 * leg.index()] = (-offset).rem_euclid(1.0);
            events[2 * leg.index() + 1] = (self.duty_factor - offset).rem_euclid(1.0);
        }
        events[..8].sort_by(f64::total_cmp);
        events[8] = events[0] + 1.0;
        let mut best = (4, 0.0);
        for pair in events.windows(2) {
            if pair[1] - pair[0] <= 0.0 {
                continue;
            }
            let c = 0.5 * (pair[0] + pair[1]);
            let count = Leg::ALL
                .iter()
                .filter(|leg| (c + self.phase_offset(**leg)).rem_euclid(1.0) < self.duty_factor)
                .count();
            if count < best.0 {
                best = (count, c.rem_euclid(1.0));
            }
        }
        best
    }

    pub(crate) fn validate(&self) -> Result<(), GaitError> {
        require_positive("frequency_hz", self.frequency_hz)?;
        if !(self.duty_factor > 0.0 && self.duty_factor < 1.0) {
            return Err(GaitError::OutOfRange(RangeError {
                field: "duty_factor",
                value: self.duty_factor,
                allowed: "(0, 1)",
            }));
        }
        for leg in Leg::ALL {
            let value = self.phase_offset(leg);
            if !(value.is_finite() && (0.0..1.0).contains(&value)) {
                return Err(GaitError::OffsetOutOfRange { leg, value });
            }
        }
        if !(1..=4).contains(&self.min_stance_feet) {
            return Err(GaitError::MinStanceFeetOutOfRange {
                value: self.min_stance_feet,
            });
        }
        let (found, at_cycle_phase) = self.min_stance_count();
        if found < self.min_stance_feet {
            return Err(GaitError::TooFewStanceFeet {
                required: self.min_stance_feet,
                found,
                at_cycle_phase,
                duty_factor: self.duty_factor,
            });
        }
        Ok(())
    }
}

/// Offsets that make group `k` of `n` lift off at clock `k / n + (D - (n-1)/n)`:
/// group `k` gets offset `(n - 1 - k) / n`, so the first group has the largest
/// offset and lifts off first after the clock's origin, and the origin itself
/// is the instant the last group touches down.
fn offsets_from_sequence(sequence: &[&[Leg]]) -> Result<[f64; 4], GaitError> {
    if sequence.is_empty() || sequence.iter().any(|group| group.is_empty()) {
        return Err(GaitError::InvalidSequence {
            reason: "the sequence and each of its groups must name at least one leg",
        });
    }
    let n = sequence.len() as f64;
    let mut offsets = [f64::NAN; 4];
    for (k, group) in sequence.iter().enumerate() {
        for leg in group.iter() {
            if !offsets[leg.index()].is_nan() {
                return Err(GaitError::InvalidSequence {
                    reason: "a leg appears more than once",
                });
            }
            offsets[leg.index()] = (n - 1.0 - k as f64) / n;
        }
    }
    if offsets.iter().any(|o| o.is_nan()) {
        return Err(GaitError::InvalidSequence {
            reason: "every leg must appear once",
        });
    }
    Ok(offsets)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_gaits_have_expected_defaults_and_order() {
        let cases: [(&str, [Leg; 4], f64, f64); 6] = [
            ("bdc", [Leg::LF, Leg::RH, Leg::RF, Leg::LH], 0.5, 0.8),
            ("cdc", [Leg::LF, Leg::RF, Leg::LH, Leg::RH], 0.5, 0.8),
            ("cc", [Leg::LF, Leg::RF, Leg::RH, Leg::LH], 0.5, 0.8),
            ("bdc_lab", [Leg::LF, Leg::LH, Leg::RF, Leg::RH], 0.5, 0.8),
            ("cdc_lab", [Leg::LF, Leg::RH, Leg::LH, Leg::RF], 0.5, 0.8),
            ("cc_lab", [Leg::LF, Leg::LH, Leg::RH, Leg::RF], 0.5, 0.8),
        ];
        for (name, order, f, d) in cases {
            let g = GaitParams::from_name(name).unwrap();
            assert_eq!(g.liftoff_order(), order, "{name}");
            assert_eq!(g.frequency_hz(), f);
            assert_eq!(g.duty_factor(), d);
            assert_eq!(g.min_stance_count().0, 3, "{name}");
        }
        let trot = GaitParams::trot();
        assert_eq!(trot.phase_offset(Leg::FL), trot.phase_offset(Leg::RR));
        assert_eq!(trot.phase_offset(Leg::FR), trot.phase_offset(Leg::RL));
        assert_eq!(trot.min_stance_count().0, 2);
        assert!((trot.stance_duration_s() - 0.65 / 1.4).abs() < 1e-15);
    }

    #[test]
    fn offsets_are_those_documented_in_the_table() {
        let cases: [(&str, [f64; 4]); 7] = [
            ("bdc", [0.75, 0.25, 0.0, 0.5]),
            ("cdc", [0.75, 0.5, 0.25, 0.0]),
            ("cc", [0.75, 0.5, 0.0, 0.25]),
            ("trot", [0.5, 0.0, 0.0, 0.5]),
            ("bdc_lab", [0.75, 0.25, 0.5, 0.0]),
            ("cdc_lab", [0.75, 0.0, 0.25, 0.5]),
            ("cc_lab", [0.75, 0.0, 0.5, 0.25]),
        ];
        for (name, offsets) in cases {
            assert_eq!(
                GaitParams::from_name(name).unwrap().phase_offsets(),
                offsets,
                "{name}"
            );
        }
        let names: Vec<_> = GaitParams::named_gaits().map(|(n, _)| n).collect();
        assert_eq!(
            names,
            ["bdc", "cdc", "cc", "trot", "bdc_lab", "cdc_lab", "cc_lab"]
        );
    }

    /// The lab's gait generator gives a leg the phase `(c + offset) mod 1` and keeps it in
    /// stance below the duty factor, as ours does: its back-diagonal offsets (FL 0, FR 0.5,
    /// RL 0.75, RR 0.25) execute the order of `bdc_lab`, and `cdc_lab` / `cc_lab` are the
    /// left-right mirrors of the text's `cdc` / `cc`.
    #[test]
    fn lab_orders_are_what_the_lab_offsets_execute_and_mirror_the_text() {
        let lab_bdc = GaitParams::new("lab", &[0.0, 0.5, 0.75, 0.25], 0.5, 0.8, 3).unwrap();
        let order = lab_bdc.liftoff_order();
        let start = order.iter().position(|l| *l == Leg::FL).unwrap();
        let from_fl: Vec<Leg> = (0..4).map(|k| order[(start + k) % 4]).collect();
        assert_eq!(
            from_fl,
            GaitParams::from_name("bdc_lab").unwrap().liftoff_order()
        );
        let mirror = |l: Leg| match l {
            Leg::FL => Leg::FR,
            Leg::FR => Leg::FL,
            Leg::RL => Leg::RR,
            Leg::RR => Leg::RL,
        };
        for (text, lab) in [("cdc", "cdc_lab"), ("cc", "cc_lab")] {
            let mirrored = GaitParams::from_name(text)
                .unwrap()
                .liftoff_order()
                .map(mirror);
            // Cyclic order of the mirror, read from LF.
            let start = mirrored.iter().position(|l| *l == Leg::FL).unwrap();
            let from_fl: Vec<Leg> = (0..4).map(|k| mirrored[(start + k) % 4]).collect();
            assert_eq!(
                from_fl,
                GaitParams::from_name(lab).unwrap().liftoff_order(),
                "{lab}"
            );
        }
    }

    #[test]
    fn from_name_is_case_insensitive_and_rejects_unknown() {
        assert_eq!(GaitParams::from_name("TROT").unwrap(), GaitParams::trot());
        let err = GaitParams::from_name("gallop").unwrap_err();
        assert_eq!(
            err,
            GaitError::UnknownGait {
                name: "gallop".into()
            }
        );
        assert!(err.to_string().contains("bdc, cdc, cc, trot"));
    }

    #[test]
    fn bad_parameters_are_rejected_with_field_and_value() {
        let offsets = [0.75, 0.25, 0.0, 0.5];
        for bad in [0.0, 1.0, -0.1, 1.5, f64::NAN] {
            let err = GaitParams::new("x", &offsets, 0.5, bad, 3).unwrap_err();
            assert!(
                matches!(
                    err,
                    GaitError::OutOfRange(RangeError {
                        field: "duty_factor",
                        ..
                    })
                ),
                "{err}"
            );
        }
        for bad in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            let err = GaitParams::new("x", &offsets, bad, 0.8, 3).unwrap_err();
            assert!(
                matches!(
                    err,
                    GaitError::OutOfRange(RangeError {
                        field: "frequency_hz",
                        ..
                    })
                ),
                "{err}"
            );
        }
        let err = GaitParams::new("x", &offsets[..3], 0.5, 0.8, 3).unwrap_err();
        assert_eq!(err, GaitError::OffsetCount { count: 3 });
        assert_eq!(
            err.to_string(),
            "phase_offsets has 3 entries, expected 4 (FL, FR, RL, RR)"
        );
        let err = GaitParams::new("x", &[0.75, 1.25, 0.0, 0.5], 0.5, 0.8, 3).unwrap_err();
        assert_eq!(
            err,
            GaitError::OffsetOutOfRange {
                leg: Leg::FR,
                value: 1.25
            }
        );
        let err = GaitParams::new("x", &offsets, 0.5, 0.8, 5).unwrap_err();
        assert_eq!(err, GaitError::MinStanceFeetOutOfRange { value: 5 });
        let err = GaitParams::from_liftoff_sequence("x", &[&[Leg::FL], &[Leg::FL]], 0.5, 0.8, 3)
            .unwrap_err();
        assert!(matches!(err, GaitError::InvalidSequence { .. }));
    }

    #[test]
    fn crawl_leaving_two_feet_down_is_rejected() {
        // Swing 0.3 cycle > 0.25 cycle spacing: two legs swing together.
        let err = GaitParams::cc().with_duty_factor(0.7).unwrap_err();
        match err.clone() {
            GaitError::TooFewStanceFeet {
                required, found, ..
            } => {
                assert_eq!((required, found), (3, 2));
                assert!(err.to_string().contains("duty_factor = 0.7"), "{err}");
            }
            other => panic!("unexpected {other}"),
        }
        // Custom offsets: FR lifts 0.05 cycle after FL, inside FL's swing.
        let err = GaitParams::new("x", &[0.75, 0.7, 0.25, 0.0], 0.5, 0.8, 3).unwrap_err();
        assert!(matches!(
            err,
            GaitError::TooFewStanceFeet {
                required: 3,
                found: 2,
                ..
            }
        ));
        // Exactly 0.75: one leg lands as the next lifts, still three down.
        assert!(GaitParams::cc().with_duty_factor(0.75).is_ok());
        // A trot with duty 0.45 has instants with no foot down.
        let err = GaitParams::trot().with_duty_factor(0.45).unwrap_err();
        assert!(matches!(
            err,
            GaitError::TooFewStanceFeet {
                required: 2,
                found: 0,
                ..
            }
        ));
    }
}
