//! Disturbance events of a scenario (`[[events]]`): what they are in the file, their
//! validation, and when the plant applies what.
//!
//! ```toml
//! [[events]]
//! kind = "push"              # a force on the trunk, at its centre of mass
//! start_s = 30.0
//! duration_s = 0.1
//! force_w_n = [0.0, 80.0, 0.0]
//!
//! [[events]]
//! kind = "hook_impulse"      # an impulse at the hook, spread over duration_s
//! start_s = 40.0
//! impulse_w_ns = [1.5, 0.0, 0.0]
//!
//! [[events]]
//! kind = "payload_mass"      # the payload's mass changes (0: dropped)
//! start_s = 50.0
//! payload_kg = 0.0
//! ```
//!
//! Every event also takes `after_s` (how long after its end its window is measured, 5 s by
//! default; [`pacc_metrics::events`]). The forces are in the world frame; an event acts from
//! `start_s` (inclusive) to `start_s + duration_s` (exclusive) on the physics steps that start
//! in that interval.
//!
//! ```
//! use pacc_sim::scenario::Scenario;
//! let text = "gait = \"cdc\"\npayload_kg = 2.0\n\
//!             [[events]]\nkind = \"push\"\nstart_s = 20.0\nduration_s = 0.1\nforce_w_n = [0.0, 60.0, 0.0]\n";
//! let s = Scenario::from_toml_str(text, "push.toml").unwrap();
//! assert_eq!(s.events[0].kind_name(), "push");
//! let bad = text.replace("0.1\n", "-0.1\n");
//! let e = Scenario::from_toml_str(&bad, "push.toml").unwrap_err();
//! assert_eq!(e.key, "events[0].duration_s");
//! ```

use serde::{Deserialize, Serialize};

use crate::keys::{range, KeyError};

/// Default `after_s` of an event, s.
pub const DEFAULT_AFTER_S: f64 = 5.0;
/// Default `duration_s` of a hook impulse, s.
pub const DEFAULT_IMPULSE_DURATION_S: f64 = 0.01;
/// Largest push force component, N (about 4 times the robot's weight).
pub const MAX_PUSH_N: f64 = 1000.0;
/// Largest hook impulse component, N s.
pub const MAX_HOOK_IMPULSE_NS: f64 = 50.0;
/// Largest payload mass an event can set, kg (as `payload_kg`).
pub const MAX_PAYLOAD_KG: f64 = 10.0;

fn default_after() -> f64 {
    DEFAULT_AFTER_S
}
fn default_impulse_duration() -> f64 {
    DEFAULT_IMPULSE_DURATION_S
}

/// One `[[events]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum EventSpec {
    /// A force on the trunk at its centre of mass.
    Push {
        /// Start, s, in [0, duration of the run).
        start_s: f64,
        /// How long the force acts, s, in (0, 10].
        duration_s: f64,
        /// The force, world frame, N, each component in [-1000, 1000].
        force_w_n: [f64; 3],
        /// Window after the end, s, in (0, 60].
        #[serde(default = "default_after")]
        after_s: f64,
    },
    /// An impulse on the payload at the hook, spread evenly over `duration_s`.
    HookImpulse {
        /// Start, s, in [0, duration of the run).
        start_s: f64,
        /// Over how long the impulse is delivered, s, in [one physics step, 1] (0.01 s).
        #[serde(default = "default_impulse_duration")]
        duration_s: f64,
        /// The impulse, world frame, N s, each component in [-50, 50].
        impulse_w_ns: [f64; 3],
        /// Window after the end, s, in (0, 60].
        #[serde(default = "default_after")]
        after_s: f64,
    },
    /// The payload's mass changes (dropped: 0, added: more), its radius kept.
    PayloadMass {
        /// When, s, in [0, duration of the run).
        start_s: f64,
        /// The new mass, kg, in [0, 10].
        payload_kg: f64,
        /// Window after the change, s, in (0, 60].
        #[serde(default = "default_after")]
        after_s: f64,
    },
}

impl EventSpec {
    /// The `kind` of the file (`push`, `hook_impulse`, `payload_mass`).
    pub fn kind_name(&self) -> &'static str {
        match self {
            EventSpec::Push { .. } => "push",
            EventSpec::HookImpulse { .. } => "hook_impulse",
            EventSpec::PayloadMass { .. } => "payload_mass",
        }
    }

    /// Start, s.
    pub fn start_s(&self) -> f64 {
        match *self {
            EventSpec::Push { start_s, .. }
            | EventSpec::HookImpulse { start_s, .. }
            | EventSpec::PayloadMass { start_s, .. } => start_s,
        }
    }

    /// How long it acts, s (0 for a mass change).
    pub fn duration_s(&self) -> f64 {
        match *self {
            EventSpec::Push { duration_s, .. } | EventSpec::HookImpulse { duration_s, .. } => {
                duration_s
            }
            EventSpec::PayloadMass { .. } => 0.0,
        }
    }

    /// The window measured after its end, s.
    pub fn after_s(&self) -> f64 {
        match *self {
            EventSpec::Push { after_s, .. }
            | EventSpec::HookImpulse { after_s, .. }
            | EventSpec::PayloadMass { after_s, .. } => after_s,
        }
    }

    /// Its times for the event metrics.
    pub fn times(&self) -> pacc_metrics::events::EventTimes {
        pacc_metrics::events::EventTimes {
            start_s: self.start_s(),
            end_s: self.start_s() + self.duration_s(),
            after_s: self.after_s(),
        }
    }

    /// Checks the event `index` of a run of `run_duration_s` with physics step `timestep_s`;
    /// the error's key is `events[index].<field>`.
    pub fn validate(
        &self,
        index: usize,
        run_duration_s: f64,
        timestep_s: f64,
    ) -> Result<(), KeyError> {
        let key = |field: &str| format!("events[{index}].{field}");
        let range = |field: &str, v: f64, lo: f64, hi: f64, lo_open: bool| {
            range(&key(field), v, lo, hi, lo_open)
        };
        let start_s = self.start_s();
        if !(start_s.is_finite() && (0.0..run_duration_s).contains(&start_s)) {
            return Err(KeyError::new(
                key("start_s"),
                format!(
                    "value {start_s} is out of range, expected [0, {run_duration_s}) \
                     (inside the run's duration_s)"
                ),
            ));
        }
        range("after_s", self.after_s(), 0.0, 60.0, true)?;
        match self {
            EventSpec::Push {
                duration_s,
                force_w_n,
                ..
            } => {
                range("duration_s", *duration_s, 0.0, 10.0, true)?;
                for (i, f) in force_w_n.iter().enumerate() {
                    range(
                        &format!("force_w_n[{i}]"),
                        *f,
                        -MAX_PUSH_N,
                        MAX_PUSH_N,
                        false,
                    )?;
                }
            }
            EventSpec::HookImpulse {
                duration_s,
                impulse_w_ns,
                ..
            } => {
                range("duration_s", *duration_s, timestep_s, 1.0, false)?;
                for (i, p) in impulse_w_ns.iter().enumerate() {
                    range(
                        &format!("impulse_w_ns[{i}]"),
                        *p,
                        -MAX_HOOK_IMPULSE_NS,
                        MAX_HOOK_IMPULSE_NS,
                        false,
                    )?;
                }
            }
            EventSpec::PayloadMass { payload_kg, .. } => {
                range("payload_kg", *payload_kg, 0.0, MAX_PAYLOAD_KG, false)?;
            }
        }
        Ok(())
    }
}

/// What the events apply on one physics step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance {
    /// Sum of the active pushes on the trunk (at its centre of mass), world frame, N.
    pub push_force_w_n: [f64; 3],
    /// Sum of the active hook impulses' forces on the payload, world frame, N.
    pub hook_force_w_n: [f64; 3],
    /// A payload mass that takes effect on this step, kg.
    pub payload_kg: Option<f64>,
    /// Some event acts on this step (a mass change only on its step).
    pub active: bool,
}

/// The events of a run in time: what acts on each physics step.
#[derive(Debug, Clone, PartialEq)]
pub struct EventSchedule {
    events: Vec<EventSpec>,
    mass_changed: Vec<bool>,
}

impl EventSchedule {
    /// The schedule of validated `events`.
    pub fn new(events: &[EventSpec]) -> Self {
        Self {
            events: events.to_vec(),
            mass_changed: vec![false; events.len()],
        }
    }

    /// No event at all.
    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
    }

    /// What acts on the physics step that starts at `time_s` (a mass change is reported once,
    /// on the first step at or after its time).
    pub fn at(&mut self, time_s: f64) -> Disturbance {
        let mut d = Disturbance::default();
        for (event, changed) in self.events.iter().zip(&mut self.mass_changed) {
            let start = event.start_s();
            let acting = time_s >= start && time_s < start + event.duration_s();
            match *event {
                EventSpec::Push { force_w_n, .. } if acting => {
                    for (total, f) in d.push_force_w_n.iter_mut().zip(force_w_n) {
                        *total += f;
                    }
                    d.active = true;
                }
                EventSpec::HookImpulse {
                    impulse_w_ns,
                    duration_s,
                    ..
                } if acting => {
                    for (total, j) in d.hook_force_w_n.iter_mut().zip(impulse_w_ns) {
                        *total += j / duration_s;
                    }
                    d.active = true;
                }
                EventSpec::PayloadMass { payload_kg, .. } if !*changed && time_s >= start => {
                    *changed = true;
                    d.payload_kg = Some(payload_kg);
                    d.active = true;
                }
                _ => {}
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn push(start_s: f64, duration_s: f64, fy: f64) -> EventSpec {
        EventSpec::Push {
            start_s,
            duration_s,
            force_w_n: [0.0, fy, 0.0],
            after_s: DEFAULT_AFTER_S,
        }
    }

    #[test]
    fn schedule_sums_overlapping_forces_and_changes_the_mass_once() {
        let mut s = EventSchedule::new(&[
            push(1.0, 0.5, 10.0),
            push(1.2, 0.5, 5.0),
            EventSpec::HookImpulse {
                start_s: 1.0,
                duration_s: 0.01,
                impulse_w_ns: [0.5, 0.0, 0.0],
                after_s: 1.0,
            },
            EventSpec::PayloadMass {
                start_s: 2.0,
                payload_kg: 0.0,
                after_s: 1.0,
            },
        ]);
        assert_eq!(s.at(0.998), Disturbance::default());
        let d = s.at(1.0);
        assert_eq!(d.push_force_w_n, [0.0, 10.0, 0.0]);
        assert!((d.hook_force_w_n[0] - 50.0).abs() < 1e-9);
        assert!(d.active);
        assert_eq!(s.at(1.3).push_force_w_n, [0.0, 15.0, 0.0]);
        assert_eq!(s.at(1.3).hook_force_w_n, [0.0; 3]);
        assert_eq!(s.at(1.5).push_force_w_n, [0.0, 5.0, 0.0]); // the end is exclusive
        assert_eq!(s.at(2.001).payload_kg, Some(0.0));
        assert_eq!(s.at(2.003).payload_kg, None);
        assert!(!s.at(2.5).active);
    }

    #[test]
    fn out_of_range_values_name_the_event_and_field() {
        let key = |e: EventSpec| e.validate(3, 60.0, 0.002).unwrap_err().key;
        assert_eq!(key(push(60.0, 0.1, 1.0)), "events[3].start_s");
        assert_eq!(key(push(1.0, 0.0, 1.0)), "events[3].duration_s");
        assert_eq!(key(push(1.0, 0.1, 1e4)), "events[3].force_w_n[1]");
        assert_eq!(
            key(EventSpec::HookImpulse {
                start_s: 1.0,
                duration_s: 0.001,
                impulse_w_ns: [0.0; 3],
                after_s: 1.0
            }),
            "events[3].duration_s"
        );
        assert_eq!(
            key(EventSpec::PayloadMass {
                start_s: 1.0,
                payload_kg: -1.0,
                after_s: 1.0
            }),
            "events[3].payload_kg"
        );
        assert_eq!(
            key(EventSpec::PayloadMass {
                start_s: 1.0,
                payload_kg: 1.0,
                after_s: f64::NAN
            }),
            "events[3].after_s"
        );
        assert!(push(1.0, 0.1, 100.0).validate(0, 60.0, 0.002).is_ok());
    }
}
