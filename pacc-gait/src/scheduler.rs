//! The gait clock: per-leg phase, stance/swing state, start/stop, and the
//! contact plan over an MPC horizon.
//!
//! The scheduler is split into the validated [`GaitParams`] (built once) and a
//! small `Copy` clock state advanced per tick, so that the horizon contact
//! plan is literally the same clock run forward on a copy of the state.
//!
//! Stance and swing are event-driven: a leg lifts off when its phase crosses
//! the duty factor and touches down when its phase wraps past 1. A leg whose
//! phase is inside the swing window when the gait starts therefore stays in
//! stance until its next lift-off (it is never thrown into the air mid-swing),
//! and while stopping the lift-offs are suppressed so that only the legs
//! already in the air complete their swing.

use crate::{GaitError, GaitParams, Leg};

/// What the scheduler is doing as a whole.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitMode {
    /// All four feet in stance, the gait clock frozen.
    Standing,
    /// The periodic gait runs.
    Walking,
    /// No new lift-offs; legs in swing complete their swing, then the mode
    /// becomes [`GaitMode::Standing`].
    Stopping,
}

/// A stance/swing change of one leg during the last
/// [`GaitScheduler::advance`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegTransition {
    /// The foot left the ground (stance -> swing).
    LiftOff,
    /// The foot reached the ground (swing -> stance).
    TouchDown,
}

/// The state of one leg at the scheduler's current time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegPhase {
    /// `true` in stance (foot on the ground), `false` in swing.
    pub in_stance: bool,
    /// Progress through the current stance or swing, in `[0, 1]`:
    /// `time_in_phase_s / phase_duration_s`; 0 while the duration is infinite.
    pub phase: f64,
    /// Time since the current stance or swing began, in seconds.
    pub time_in_phase_s: f64,
    /// Time until the current stance or swing ends, in seconds;
    /// `f64::INFINITY` for a stance that will not end (standing or stopping).
    pub time_remaining_s: f64,
    /// Duration of the current stance or swing,
    /// `time_in_phase_s + time_remaining_s`, in seconds. A normal stance lasts
    /// `D / f`, a swing `(1 - D) / f`; the first stance after a start can be
    /// longer.
    pub phase_duration_s: f64,
}

/// The mutable part of the scheduler: small and `Copy`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ClockState {
    mode: GaitMode,
    /// Per-leg phase in cycles, `[0, 1)`.
    leg_phase: [f64; 4],
    in_stance: [bool; 4],
    time_in_phase_s: [f64; 4],
    /// Transitions that happened during the last advance.
    transitions: [Option<LegTransition>; 4],
    elapsed_s: f64,
}

impl ClockState {
    fn standing() -> Self {
        ClockState {
            mode: GaitMode::Standing,
            leg_phase: [0.0; 4],
            in_stance: [true; 4],
            time_in_phase_s: [0.0; 4],
            transitions: [None; 4],
            elapsed_s: 0.0,
        }
    }

    fn advance(&mut self, params: &GaitParams, max_phase_step: f64, dt_s: f64) {
        self.transitions = [None; 4];
        if !(dt_s.is_finite() && dt_s >= 0.0) {
            return;
        }
        self.elapsed_s += dt_s;
        if self.mode == GaitMode::Standing {
            for t in self.time_in_phase_s.iter_mut() {
                *t += dt_s;
            }
            return;
        }
        let frequency_hz = params.frequency_hz();
        let total_phase = dt_s * frequency_hz;
        // At most one event per leg per sub-step: the step is shorter than
        // both the stance and the swing window.
        let steps = (total_phase / max_phase_step).ceil().max(1.0) as usize;
        let delta_phase = total_phase / steps as f64;
        let delta_s = dt_s / steps as f64;
        for step in 0..steps {
            if self.mode == GaitMode::Standing {
                let rest_s = delta_s * (steps - step) as f64;
                for t in self.time_in_phase_s.iter_mut() {
                    *t += rest_s;
                }
                return;
            }
            self.sub_step(params, delta_phase, delta_s);
        }
    }

    fn sub_step(&mut self, params: &GaitParams, delta_phase: f64, delta_s: f64) {
        let duty = params.duty_factor();
        let frequency_hz = params.frequency_hz();
        let lift_offs_allowed = self.mode == GaitMode::Walking;
        for i in 0..4 {
            let old = self.leg_phase[i];
            let mut new = old + delta_phase;
            if self.in_stance[i] && lift_offs_allowed && old < duty && new >= duty {
                self.in_stance[i] = false;
                self.time_in_phase_s[i] = (new - duty) / frequency_hz;
                self.transitions[i] = Some(LegTransition::LiftOff);
            } else if new >= 1.0 {
                new -= 1.0;
                if self.in_stance[i] {
                    self.time_in_phase_s[i] += delta_s;
                } else {
                    self.in_stance[i] = true;
                    self.time_in_phase_s[i] = new / frequency_hz;
                    self.transitions[i] = Some(LegTransition::TouchDown);
                }
            } else {
                self.time_in_phase_s[i] += delta_s;
            }
            self.leg_phase[i] = new;
        }
        if self.mode == GaitMode::Stopping && self.in_stance.iter().all(|s| *s) {
            self.mode = GaitMode::Standing;
        }
    }
}

/// Periodic gait scheduler for the four legs.
///
/// Starts in [`GaitMode::Standing`]. [`start`](Self::start) sets the gait
/// clock to its origin, the instant of full stance just after the last group
/// of the sequence touched down, so the first lift-off is the first group of
/// the sequence after a short four-foot phase (`(D - max offset) / f`: 0.1 s
/// for the default crawls, 0.107 s for the default trot).
/// [`stop`](Self::stop) lets the legs in the air land and lifts no more.
///
/// Per tick, [`advance`](Self::advance) moves the clock; it does not allocate.
///
/// ```
/// use pacc_gait::{GaitParams, GaitScheduler, Leg};
///
/// let mut gait = GaitScheduler::new(GaitParams::trot())?;
/// assert_eq!(gait.contact(), [true; 4]);
/// gait.start();
/// gait.advance(0.2); // past the first lift-off at 0.107 s
/// assert!(!gait.leg_phase(Leg::FL).in_stance && !gait.leg_phase(Leg::RR).in_stance);
/// assert!(gait.leg_phase(Leg::FR).in_stance && gait.leg_phase(Leg::RL).in_stance);
///
/// // Contact at the start of each of 10 MPC steps of 0.02 s (first step 0.01 s).
/// let mut plan = [[false; 4]; 10];
/// gait.contact_plan(0.01, 0.02, &mut plan);
/// assert_eq!(plan[0], gait.contact());
/// # Ok::<(), pacc_gait::GaitError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct GaitScheduler {
    params: GaitParams,
    max_phase_step: f64,
    state: ClockState,
}

impl GaitScheduler {
    /// A scheduler for a validated gait, standing (all feet in stance).
    ///
    /// The parameters are checked again here (they are normally valid by
    /// construction), so that a scheduler only exists for a schedulable gait.
    pub fn new(params: GaitParams) -> Result<Self, GaitError> {
        params.validate()?;
        let max_phase_step = 0.5 * params.duty_factor().min(1.0 - params.duty_factor());
        Ok(GaitScheduler {
            params,
            max_phase_step,
            state: ClockState::standing(),
        })
    }

    /// The gait being scheduled.
    pub fn params(&self) -> &GaitParams {
        &self.params
    }

    /// Standing, walking or stopping.
    pub fn mode(&self) -> GaitMode {
        self.state.mode
    }

    /// Seconds advanced since construction.
    pub fn elapsed_s(&self) -> f64 {
        self.state.elapsed_s
    }

    /// Start (or resume) the gait.
    ///
    /// From standing, the clock is set to its origin (every leg at its phase
    /// offset); legs whose offset lies in the swing window stay in stance
    /// until their next lift-off. While stopping, the gait resumes where the
    /// clock is. While walking, nothing changes.
    pub fn start(&mut self) {
        match self.state.mode {
            GaitMode::Standing => {
                self.state.leg_phase = self.params.phase_offsets();
                self.state.mode = GaitMode::Walking;
            }
            GaitMode::Stopping => self.state.mode = GaitMode::Walking,
            GaitMode::Walking => {}
        }
    }

    /// Stop the gait at a safe point: no further lift-offs, legs in swing
    /// complete their swing and touch down, then the scheduler is standing.
    /// Immediate if all feet are already down.
    pub fn stop(&mut self) {
        if self.state.mode == GaitMode::Walking {
            self.state.mode = if self.state.in_stance.iter().all(|s| *s) {
                GaitMode::Standing
            } else {
                GaitMode::Stopping
            };
        }
    }

    /// Advance the clock by `dt_s` seconds (finite, >= 0; any other value is
    /// ignored). Any step size works: long steps are split internally so that
    /// no lift-off or touchdown is skipped.
    pub fn advance(&mut self, dt_s: f64) {
        debug_assert!(
            dt_s.is_finite() && dt_s >= 0.0,
            "advance: dt_s = {dt_s} must be finite and >= 0"
        );
        self.state.advance(&self.params, self.max_phase_step, dt_s);
    }

    /// Current contact state per leg (order FL, FR, RL, RR), `true` = stance.
    pub fn contact(&self) -> [bool; 4] {
        self.state.in_stance
    }

    /// Number of feet in stance now.
    pub fn stance_count(&self) -> usize {
        self.state.in_stance.iter().filter(|s| **s).count()
    }

    /// The leg's gait-clock phase in cycles, `[0, 1)`: stance while below the
    /// duty factor (unless held down by a start or stop).
    pub fn clock_phase(&self, leg: Leg) -> f64 {
        self.state.leg_phase[leg.index()]
    }

    /// The stance/swing change of `leg` during the last
    /// [`advance`](Self::advance), if any (the later one if a long step
    /// contained both a lift-off and a touchdown).
    pub fn transition(&self, leg: Leg) -> Option<LegTransition> {
        self.state.transitions[leg.index()]
    }

    /// State of one leg now.
    pub fn leg_phase(&self, leg: Leg) -> LegPhase {
        let i = leg.index();
        let in_stance = self.state.in_stance[i];
        let time_in_phase_s = self.state.time_in_phase_s[i];
        let time_remaining_s = if in_stance {
            self.time_to_liftoff_s(leg)
        } else {
            self.time_to_touchdown_s(leg)
        };
        let phase_duration_s = time_in_phase_s + time_remaining_s;
        let phase = if phase_duration_s.is_finite() && phase_duration_s > 0.0 {
            (time_in_phase_s / phase_duration_s).clamp(0.0, 1.0)
        } else {
            0.0
        };
        LegPhase {
            in_stance,
            phase,
            time_in_phase_s,
            time_remaining_s,
            phase_duration_s,
        }
    }

    /// State of all legs now, order FL, FR, RL, RR.
    pub fn leg_phases(&self) -> [LegPhase; 4] {
        Leg::ALL.map(|leg| self.leg_phase(leg))
    }

    /// Seconds until `leg` next lifts off (> 0 while walking), or
    /// `f64::INFINITY` while standing or stopping. For a leg in swing: its
    /// touchdown plus a full stance. While walking, later lift-offs follow
    /// every [`GaitParams::period_s`].
    pub fn time_to_liftoff_s(&self, leg: Leg) -> f64 {
        if self.state.mode != GaitMode::Walking {
            return f64::INFINITY;
        }
        let i = leg.index();
        let phi = self.state.leg_phase[i];
        let duty = self.params.duty_factor();
        let cycles = if self.state.in_stance[i] {
            if phi < duty {
                duty - phi
            } else {
                // Held in stance through a swing window: lifts at the next crossing.
                1.0 - phi + duty
            }
        } else {
            1.0 - phi + duty
        };
        cycles / self.params.frequency_hz()
    }

    /// Seconds until `leg` next touches down: the end of its swing, or for a
    /// leg in stance the end of its next swing; `f64::INFINITY` for a leg in
    /// stance while standing or stopping. While walking, later touchdowns
    /// follow every [`GaitParams::period_s`] (a horizon longer than a cycle,
    /// e.g. 20 x 0.04 s with the 0.71 s trot, sees two).
    pub fn time_to_touchdown_s(&self, leg: Leg) -> f64 {
        let i = leg.index();
        if self.state.in_stance[i] {
            self.time_to_liftoff_s(leg) + self.params.swing_duration_s()
        } else {
            (1.0 - self.state.leg_phase[i]) / self.params.frequency_hz()
        }
    }

    /// Fill `out` with the planned contact (`true` = stance, columns FL, FR,
    /// RL, RR) over an MPC horizon, by running a copy of the clock forward.
    ///
    /// Row `k` is the contact at the **start** of MPC step `k`: row 0 is the
    /// contact now, row 1 after `first_dt_s`, row `k >= 1` after
    /// `first_dt_s + (k - 1) * dt_s`. Sampling at the step start means row 0
    /// always matches the legs' actual state, and a leg touching down during
    /// step `k` gets no force before step `k + 1`. The plan includes pending
    /// start/stop behaviour. Does not allocate.
    pub fn contact_plan(&self, first_dt_s: f64, dt_s: f64, out: &mut [[bool; 4]]) {
        let mut state = self.state;
        for (k, row) in out.iter_mut().enumerate() {
            match k {
                0 => {}
                1 => state.advance(&self.params, self.max_phase_step, first_dt_s),
                _ => state.advance(&self.params, self.max_phase_step, dt_s),
            }
            *row = state.in_stance;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    const CRAWLS: [&str; 3] = ["bdc", "cdc", "cc"];

    fn started(name: &str) -> GaitScheduler {
        let mut gait = GaitScheduler::new(GaitParams::from_name(name).unwrap()).unwrap();
        gait.start();
        gait
    }

    /// Lift-off events as (tick, leg), from a start, over `cycles` cycles.
    fn liftoff_events(name: &str, dt_s: f64, cycles: f64) -> Vec<(usize, Leg)> {
        let mut gait = started(name);
        let ticks = (cycles * gait.params().period_s() / dt_s).round() as usize;
        let mut events = Vec::new();
        for tick in 0..ticks {
            gait.advance(dt_s);
            for leg in Leg::ALL {
                if gait.transition(leg) == Some(LegTransition::LiftOff) {
                    events.push((tick, leg));
                }
            }
        }
        events
    }

    #[test]
    fn executed_crawl_liftoff_order_is_the_named_sequence() {
        let expected: [(&str, [Leg; 4]); 6] = [
            ("bdc", [Leg::LF, Leg::RH, Leg::RF, Leg::LH]),
            ("cdc", [Leg::LF, Leg::RF, Leg::LH, Leg::RH]),
            ("cc", [Leg::LF, Leg::RF, Leg::RH, Leg::LH]),
            // The orders the lab's gait generator executes.
            ("bdc_lab", [Leg::LF, Leg::LH, Leg::RF, Leg::RH]),
            ("cdc_lab", [Leg::LF, Leg::RH, Leg::LH, Leg::RF]),
            ("cc_lab", [Leg::LF, Leg::LH, Leg::RH, Leg::RF]),
        ];
        for (name, sequence) in expected {
            let events = liftoff_events(name, 0.002, 4.0);
            assert_eq!(events.len(), 16, "{name}");
            for (k, (_, leg)) in events.iter().enumerate() {
                assert_eq!(*leg, sequence[k % 4], "{name}: lift-off #{k}");
            }
            // One lift-off at a time, a quarter cycle (0.5 s = 250 ticks) apart.
            for pair in events.windows(2) {
                assert_eq!(pair[1].0 - pair[0].0, 250, "{name}");
            }
        }
    }

    #[test]
    fn executed_trot_liftoff_order_is_diagonal_pairs() {
        let events = liftoff_events("trot", 0.001, 4.0);
        assert_eq!(events.len(), 16);
        for (k, pair) in events.chunks(2).enumerate() {
            // The two legs of a pair lift off in the same tick (FL before RR
            // only because events are listed in leg order).
            assert_eq!(pair[0].0, pair[1].0, "pair #{k}");
            let legs = [pair[0].1, pair[1].1];
            if k % 2 == 0 {
                assert_eq!(legs, [Leg::LF, Leg::RH], "pair #{k}");
            } else {
                assert_eq!(legs, [Leg::RF, Leg::LH], "pair #{k}");
            }
        }
    }

    #[test]
    fn trot_diagonals_switch_together() {
        let mut gait = started("trot");
        let mut switches = 0;
        for _ in 0..5000 {
            let before = gait.contact();
            gait.advance(0.002);
            let c = gait.contact();
            assert_eq!(c[Leg::FL.index()], c[Leg::RR.index()]);
            assert_eq!(c[Leg::FR.index()], c[Leg::RL.index()]);
            assert!(gait.stance_count() >= 2);
            switches += (before != c) as usize;
        }
        // 10 s at 1.4 Hz: 14 cycles, 4 contact changes per cycle.
        assert_eq!(switches, 56);
    }

    #[test]
    fn first_liftoff_follows_a_four_foot_phase() {
        for (name, expected_s) in [("bdc", 0.1), ("cc", 0.1), ("trot", 0.15 / 1.4)] {
            let mut gait = GaitScheduler::new(GaitParams::from_name(name).unwrap()).unwrap();
            // Standing: the clock does not move, no leg lifts.
            for _ in 0..1000 {
                gait.advance(0.002);
                assert_eq!(gait.contact(), [true; 4]);
                assert_eq!(gait.time_to_liftoff_s(Leg::FL), f64::INFINITY);
            }
            gait.start();
            assert!(
                (gait.time_to_liftoff_s(Leg::FL) - expected_s).abs() < 1e-12,
                "{name}"
            );
            let dt_s = 0.001;
            let mut t_s = 0.0_f64;
            while gait.stance_count() == 4 {
                gait.advance(dt_s);
                t_s += dt_s;
            }
            assert!((t_s - expected_s).abs() <= dt_s + 1e-12, "{name}: {t_s}");
            assert!(!gait.leg_phase(Leg::FL).in_stance, "{name}");
        }
    }

    #[test]
    fn measured_frequency_and_duty_factor_match_the_parameters() {
        let dt_s = 0.001;
        for name in ["bdc", "cdc", "cc", "trot"] {
            let mut gait = started(name);
            let (f, d) = (gait.params().frequency_hz(), gait.params().duty_factor());
            let mut liftoff_ticks: [Vec<usize>; 4] = Default::default();
            let mut stance_ticks = [0usize; 4];
            let ticks = (10.0 / f / dt_s).round() as usize;
            // Skip the first cycle (the start), then measure over whole cycles.
            let warmup = (1.0 / f / dt_s).round() as usize;
            for tick in 0..ticks {
                gait.advance(dt_s);
                for leg in Leg::ALL {
                    let i = leg.index();
                    if gait.transition(leg) == Some(LegTransition::LiftOff) {
                        liftoff_ticks[i].push(tick);
                    }
                    if tick >= warmup && gait.contact()[i] {
                        stance_ticks[i] += 1;
                    }
                }
            }
            for leg in Leg::ALL {
                let lifts = &liftoff_ticks[leg.index()];
                assert!(lifts.len() >= 9, "{name} {leg}");
                let n = lifts.len() - 1;
                let period_s = (lifts[n] - lifts[0]) as f64 * dt_s / n as f64;
                assert!(
                    (1.0 / period_s - f).abs() / f < 1e-3,
                    "{name} {leg}: {period_s}"
                );
                let duty = stance_ticks[leg.index()] as f64 / (ticks - warmup) as f64;
                assert!((duty - d).abs() < 2e-3, "{name} {leg}: duty {duty}");
            }
            // The phase durations reported per leg equal D/f and (1-D)/f.
            for leg in Leg::ALL {
                let phase = gait.leg_phase(leg);
                let expected = if phase.in_stance {
                    d / f
                } else {
                    (1.0 - d) / f
                };
                assert!(
                    (phase.phase_duration_s - expected).abs() < 1e-9,
                    "{name} {leg}"
                );
            }
        }
    }

    #[test]
    fn leg_phase_times_are_consistent_with_events() {
        let mut gait = started("cdc");
        let dt_s = 0.002;
        let mut previous = gait.leg_phases();
        let mut previous_touchdown_s = Leg::ALL.map(|leg| gait.time_to_touchdown_s(leg));
        for _ in 0..5000 {
            gait.advance(dt_s);
            for leg in Leg::ALL {
                let i = leg.index();
                let now = gait.leg_phase(leg);
                assert!(now.time_in_phase_s >= 0.0 && now.time_remaining_s >= 0.0);
                assert!((0.0..=1.0).contains(&now.phase));
                match gait.transition(leg) {
                    Some(LegTransition::TouchDown) => {
                        assert!(previous_touchdown_s[i] <= dt_s + 1e-9);
                        assert!(now.in_stance && now.time_in_phase_s < dt_s + 1e-9);
                    }
                    Some(LegTransition::LiftOff) => {
                        assert!(previous[i].time_remaining_s <= dt_s + 1e-9);
                        assert!(!now.in_stance && now.time_in_phase_s < dt_s + 1e-9);
                    }
                    None => {
                        assert_eq!(now.in_stance, previous[i].in_stance);
                        assert!(
                            (now.time_remaining_s - (previous[i].time_remaining_s - dt_s)).abs()
                                < 1e-9
                        );
                        assert!(
                            (gait.time_to_touchdown_s(leg) - (previous_touchdown_s[i] - dt_s))
                                .abs()
                                < 1e-9
                        );
                    }
                }
                previous[i] = now;
                previous_touchdown_s[i] = gait.time_to_touchdown_s(leg);
            }
        }
    }

    #[test]
    fn stop_lets_swing_legs_land_then_stands() {
        let mut gait = started("bdc");
        gait.advance(0.3); // LF lifted at 0.1 s, lands at 0.5 s
        assert!(!gait.leg_phase(Leg::FL).in_stance);
        gait.stop();
        assert_eq!(gait.mode(), GaitMode::Stopping);
        assert!((gait.time_to_touchdown_s(Leg::FL) - 0.2).abs() < 1e-9);
        assert_eq!(gait.time_to_liftoff_s(Leg::RR), f64::INFINITY);
        let mut t_s = 0.0_f64;
        while gait.mode() != GaitMode::Standing {
            gait.advance(0.002);
            t_s += 0.002;
            assert!(gait.stance_count() >= 3);
            assert_ne!(gait.transition(Leg::RR), Some(LegTransition::LiftOff));
        }
        assert!((t_s - 0.2).abs() < 0.0021, "{t_s}");
        assert_eq!(gait.contact(), [true; 4]);
        let frozen = gait.clock_phase(Leg::RR);
        gait.advance(1.0);
        assert_eq!(gait.clock_phase(Leg::RR), frozen);
        assert_eq!(gait.leg_phase(Leg::RR).time_remaining_s, f64::INFINITY);
        // A restart begins again with LF after the four-foot phase.
        gait.start();
        gait.advance(0.102);
        assert_eq!(gait.transition(Leg::FL), Some(LegTransition::LiftOff));
    }

    #[test]
    fn stop_in_four_foot_phase_is_immediate_and_resume_keeps_the_clock() {
        let mut gait = started("cc");
        gait.advance(0.05);
        gait.stop();
        assert_eq!(gait.mode(), GaitMode::Standing);

        let mut gait = started("cc");
        gait.advance(0.2);
        gait.stop();
        gait.advance(0.1);
        let phase = gait.clock_phase(Leg::FR);
        gait.start(); // resume from stopping
        assert_eq!(gait.mode(), GaitMode::Walking);
        assert_eq!(gait.clock_phase(Leg::FR), phase);
    }

    #[test]
    fn long_steps_do_not_skip_events() {
        let mut fine = started("trot");
        let mut coarse = fine.clone();
        for _ in 0..1000 {
            fine.advance(0.001);
        }
        coarse.advance(1.0);
        assert_eq!(fine.contact(), coarse.contact());
        for leg in Leg::ALL {
            assert!((fine.clock_phase(leg) - coarse.clock_phase(leg)).abs() < 1e-9);
            let (a, b) = (fine.leg_phase(leg), coarse.leg_phase(leg));
            assert!((a.time_in_phase_s - b.time_in_phase_s).abs() < 1e-9);
        }
    }

    #[test]
    fn custom_gait_with_offset_in_swing_window_is_held_down_at_start() {
        // Pace: left pair then right pair, FL and RL start inside their swing window.
        let params = GaitParams::new("pace", &[0.7, 0.2, 0.7, 0.2], 1.0, 0.6, 2).unwrap();
        let mut gait = GaitScheduler::new(params).unwrap();
        gait.start();
        assert_eq!(gait.contact(), [true; 4]);
        assert!((gait.time_to_liftoff_s(Leg::FL) - 0.9).abs() < 1e-12);
        assert!((gait.time_to_liftoff_s(Leg::FR) - 0.4).abs() < 1e-12);
        gait.advance(0.3);
        assert_eq!(gait.contact(), [true; 4]);
        gait.advance(0.2);
        assert_eq!(gait.contact(), [true, false, true, false]);
    }

    fn gait_name() -> impl Strategy<Value = &'static str> {
        prop::sample::select(vec!["bdc", "cdc", "cc", "trot"])
    }

    proptest! {
        // Fixed seed: CI runs are reproducible; no regression files in the tree.
        #![proptest_config(ProptestConfig {
            cases: 64,
            rng_seed: RngSeed::Fixed(0x5eed0001),
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        #[test]
        fn crawls_keep_three_feet_down(
            crawl in prop::sample::select(CRAWLS.to_vec()),
            dt_s in 1e-5f64..=0.005,
            duration_s in 0.0f64..12.0,
            stop_at_s in 0.0f64..12.0,
            restart_after_s in 0.0f64..2.0,
        ) {
            let mut gait = started(crawl);
            let mut t_s = 0.0;
            let mut stopped = false;
            let mut restarted = false;
            while t_s < duration_s {
                gait.advance(dt_s);
                t_s += dt_s;
                prop_assert!(gait.stance_count() >= 3, "{} feet at t = {}", gait.stance_count(), t_s);
                if !stopped && t_s >= stop_at_s {
                    gait.stop();
                    stopped = true;
                }
                if stopped && !restarted && t_s >= stop_at_s + restart_after_s {
                    gait.start();
                    restarted = true;
                }
            }
        }

        #[test]
        fn contact_plan_equals_the_clock_run_forward(
            name in gait_name(),
            elapsed_s in 0.0f64..5.0,
            first_dt_s in 0.0f64..0.05,
            dt_s in 0.001f64..0.08,
            stop in any::<bool>(),
        ) {
            let mut gait = started(name);
            let mut t_s = 0.0;
            while t_s < elapsed_s {
                gait.advance(0.002);
                t_s += 0.002;
            }
            if stop {
                gait.stop();
            }
            let mut plan = [[false; 4]; 25];
            gait.contact_plan(first_dt_s, dt_s, &mut plan);
            let mut clock = gait.clone();
            prop_assert_eq!(plan[0], clock.contact());
            clock.advance(first_dt_s);
            prop_assert_eq!(plan[1], clock.contact());
            for row in &plan[2..] {
                clock.advance(dt_s);
                prop_assert_eq!(*row, clock.contact());
            }
            // And against the next touchdown/lift-off times of the legs now.
            for leg in Leg::ALL {
                let i = leg.index();
                let t_change_s = if gait.contact()[i] {
                    gait.time_to_liftoff_s(leg)
                } else {
                    gait.time_to_touchdown_s(leg)
                };
                for (k, row) in plan.iter().enumerate().skip(1) {
                    let t_row_s = first_dt_s + (k - 1) as f64 * dt_s;
                    if t_row_s < t_change_s - 1e-9 {
                        prop_assert_eq!(row[i], gait.contact()[i], "leg {} row {}", leg, k);
                    } else if t_row_s > t_change_s + 1e-9 {
                        break;
                    }
                }
            }
        }
    }
}
