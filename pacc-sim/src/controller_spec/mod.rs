//! The `[controller]` table of a scenario: a named profile plus overrides of any setting.
//!
//! Every key is optional; a key that is given replaces the profile's value. A key `table.key`
//! sets the controller setting of the same name: the field `key` of the table's own struct in
//! [`ControllerConfig`] (`swing.kp_n_per_m` is `swing_gains.kp_n_per_m`, `footholds.feedback_clip_m`
//! is `footholds.feedback_clip_m`), or the field `table_key` where the setting sits in a flat
//! struct (`swing.height_m` is `swing_height_m`, `arm_wrench.enabled` is `arm_wrench_enabled`,
//! `support.margin_m` is `mpc.support_margin_m`). After the run, the
//! summary records the profile and the table *resolved* ([`ControllerSpec::resolved`]): every
//! key filled with the value the controller ran with, so a run's configuration is complete in
//! its summary and can be pasted back into a scenario.
//!
//! ```
//! use pacc_sim::controller_spec::ControllerSpec;
//! use pacc_sim::scenario::GaitName;
//! let spec: ControllerSpec = toml::from_str(
//!     "profile = \"pacc\"\n[support]\nmargin_m = 0.04\n",
//! ).unwrap();
//! let (config, resolved) = spec.build(GaitName::Cdc, 0.002).unwrap();
//! assert_eq!(config.mpc.support_margin_m, Some(0.04));
//! assert_eq!(resolved.mpc.horizon_steps, Some(20));
//! assert_eq!(resolved.mpc_rate_hz, Some(100.0));
//! ```

mod settings;

use pacc_gait::{GaitName, GaitParams};
use pacc_mpc::mpc::{
    QpBackend, SupportPhases, SupportZmp, MAX_HORIZON_STEPS, MAX_SUPPORT_MARGIN_M,
};
use pacc_mpc::MAX_PAYLOAD_OFFSET_KG;
use pacc_mpc::{ControllerConfig, ControllerProfile, FootholdCentre};
use serde::{Deserialize, Serialize};

pub use crate::keys::Allowed;
pub use crate::keys::KeyError;
use settings::settings_tables;
pub use settings::{settings_markdown, IntoField, SettingInfo, SettingValue};

/// `[controller]`: profile, rates and overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The named settings the other keys override (`pacc`, the study's controller, by default).
    #[serde(default)]
    pub profile: ControllerProfile,
    /// The controller runs every this many physics steps, in [1, 10].
    #[serde(default = "one")]
    pub control_every_n_steps: u32,
    /// MPC solve rate, Hz, in [5, 500] (pacc 100, robust 50).
    pub mpc_rate_hz: Option<f64>,
    /// Fraction of the actuator torque limits the joint torques are clamped to, in (0, 1].
    pub torque_limit_ratio: Option<f64>,
    /// `[controller.mpc]`.
    #[serde(default)]
    pub mpc: MpcSpec,
    /// `[controller.weights]`.
    #[serde(default)]
    pub weights: WeightsSpec,
    /// `[controller.forces]`.
    #[serde(default)]
    pub forces: ForcesSpec,
    /// `[controller.support]`.
    #[serde(default)]
    pub support: SupportSpec,
    /// `[controller.footholds]`.
    #[serde(default)]
    pub footholds: FootholdsSpec,
    /// `[controller.swing]`.
    #[serde(default)]
    pub swing: SwingSpec,
    /// `[controller.gait]`.
    #[serde(default)]
    pub gait: GaitSpec,
    /// `[controller.arm_wrench]`.
    #[serde(default)]
    pub arm_wrench: ArmWrenchSpec,
    /// `[controller.velocity_integral]`.
    #[serde(default)]
    pub velocity_integral: VelocityIntegralSpec,
}

fn one() -> u32 {
    1
}

impl Default for ControllerSpec {
    fn default() -> Self {
        ControllerSpec {
            profile: ControllerProfile::default(),
            control_every_n_steps: 1,
            mpc_rate_hz: None,
            torque_limit_ratio: None,
            mpc: MpcSpec::default(),
            weights: WeightsSpec::default(),
            forces: ForcesSpec::default(),
            support: SupportSpec::default(),
            footholds: FootholdsSpec::default(),
            swing: SwingSpec::default(),
            gait: GaitSpec::default(),
            arm_wrench: ArmWrenchSpec::default(),
            velocity_integral: VelocityIntegralSpec::default(),
        }
    }
}

/// Which ZMP the soft support constraint holds, or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupportMode {
    /// No support constraint.
    Off,
    /// The static ZMP (CoM shifted by the arm force's moment).
    Static,
    /// The dynamic ZMP (plus the horizontal ground forces' term).
    Dynamic,
}

settings_tables! {
    /// `[controller.mpc]`: prediction and solver.
    mpc: MpcSpec {
        /// Prediction steps.
        horizon_steps: u32 = Allowed::Closed(1.0, MAX_HORIZON_STEPS as f64)
            => |c| c.mpc.horizon_steps;
        /// Duration of one prediction step, s.
        step_s: f64 = Allowed::Closed(0.005, 0.2) => |c| c.mpc.step_s;
        /// Also solve at every lift-off and touchdown.
        solve_on_contact_change: bool = Allowed::Any("bool") => |c| c.solve_on_contact_change;
        /// QP gap and feasibility tolerance.
        tolerance: f64 = Allowed::Closed(1e-9, 1e-2) => |c| c.mpc.tolerance;
        /// QP iteration limit (reaching it keeps the previous plan, counted).
        max_iterations: u32 = Allowed::Closed(1.0, 500.0) => |c| c.mpc.max_iterations;
        /// QP solver: the stage-wise Riccati interior point, or Clarabel (the reference); the
        /// same answers (docs/benchmarks.md).
        backend: QpBackend = Allowed::Any("`riccati`, `clarabel`") => |c| c.mpc.backend;
    }
    /// `[controller.weights]`: diagonal MPC cost weights.
    weights: WeightsSpec {
        /// CoM position x, y, z, 1/m^2.
        position_per_m2: [f64; 3], with "crate::fixed_array" = Allowed::Closed(0.0, 1e6)
            => |c| c.mpc.weights.position_per_m2;
        /// CoM velocity, s^2/m^2.
        velocity_s2_per_m2: [f64; 3], with "crate::fixed_array" = Allowed::Closed(0.0, 1e6)
            => |c| c.mpc.weights.velocity_s2_per_m2;
        /// Roll, pitch, yaw, 1/rad^2.
        attitude_per_rad2: [f64; 3], with "crate::fixed_array" = Allowed::Closed(0.0, 1e6)
            => |c| c.mpc.weights.attitude_per_rad2;
        /// Angular velocity, s^2/rad^2.
        angular_velocity_s2_per_rad2: [f64; 3], with "crate::fixed_array"
            = Allowed::Closed(0.0, 1e6) => |c| c.mpc.weights.angular_velocity_s2_per_rad2;
        /// Ground force deviation from the static share, 1/N^2.
        force_per_n2: f64 = Allowed::AboveUpTo(0.0, 1.0) => |c| c.mpc.weights.force_per_n2;
    }
    /// `[controller.forces]`: friction and normal-force limits of a stance foot.
    forces: ForcesSpec {
        /// Friction pyramid |f_x|, |f_y| <= mu f_z.
        friction_coefficient: f64 = Allowed::AboveUpTo(0.0, 2.0) => |c| c.mpc.friction_coefficient;
        /// Smallest normal force of a stance foot, N.
        min_normal_n: f64 = Allowed::FromBelow(0.0, 1000.0) => |c| c.mpc.min_normal_n;
        /// Largest normal force of a stance foot, N (above `min_normal_n`).
        max_normal_n: f64 = Allowed::AboveUpTo(0.0, 5000.0) => |c| c.mpc.max_normal_n;
    }
    /// `[controller.support]`: the MPC's soft ZMP-in-support-polygon constraint.
    support: SupportSpec {
        /// Soft constraint keeping the ZMP (with the arm's force) inside the support polygon:
        /// off, the static ZMP, or the dynamic ZMP (with the ground forces' horizontal term).
        mode: SupportMode = Allowed::Any("`off`, `static`, `dynamic`");
        /// Distance kept from the polygon's edges, m.
        margin_m: f64 = Allowed::Closed(0.0, MAX_SUPPORT_MARGIN_M);
        /// Linear cost of a violation, per metre and step.
        slack_cost_per_m: f64 = Allowed::AboveUpTo(0.0, 1e7) => |c| c.mpc.support_slack_cost_per_m;
        /// Quadratic cost of a violation, per m^2 and step.
        slack_quadratic_cost_per_m2: f64 = Allowed::Closed(0.0, 1e9)
            => |c| c.mpc.support_slack_quadratic_cost_per_m2;
        /// Which planned support phases are constrained.
        phases: SupportPhases = Allowed::Any("`three_feet`, `three_or_four_feet`")
            => |c| c.mpc.support_phases;
    }
    /// `[controller.footholds]`: the Raibert-style foothold rule.
    footholds: FootholdsSpec {
        /// Foothold pattern under the hips, or around the CoM of robot and estimated payload.
        centre: FootholdCentre = Allowed::Any("`trunk`, `loaded_com`") => |c| c.foothold_centre;
        /// Touchdown outboard of the hip joint, m.
        lateral_offset_m: f64 = Allowed::Closed(0.0, 0.3) => |c| c.footholds.lateral_offset_m;
        /// Gain on half a stance of commanded velocity.
        velocity_gain: f64 = Allowed::Closed(0.0, 2.0) => |c| c.footholds.velocity_gain;
        /// Gain on the capture-point velocity feedback.
        feedback_gain: f64 = Allowed::Closed(0.0, 5.0) => |c| c.footholds.feedback_gain;
        /// Clip of that term per axis, m.
        feedback_clip_m: f64 = Allowed::Closed(0.0, 0.5) => |c| c.footholds.feedback_clip_m;
    }
    /// `[controller.swing]`: swing curves and the swing legs' Cartesian control.
    swing: SwingSpec {
        /// Apex above the higher end point, m.
        height_m: f64 = Allowed::Closed(0.0, 0.3) => |c| c.swing_height_m;
        /// The swing curve ends this far below the touchdown point, m.
        touchdown_depth_m: f64 = Allowed::FromBelow(0.0, 0.1) => |c| c.swing_touchdown_depth_m;
        /// Swing Cartesian stiffness x, y, z (body frame), N/m.
        kp_n_per_m: [f64; 3], with "crate::fixed_array" = Allowed::Closed(0.0, 1e5)
            => |c| c.swing_gains.kp_n_per_m;
        /// Swing Cartesian damping, N s/m.
        kd_ns_per_m: [f64; 3], with "crate::fixed_array" = Allowed::Closed(0.0, 1e4)
            => |c| c.swing_gains.kd_ns_per_m;
        /// Lumped leg mass of the swing feed-forward, kg.
        feedforward_mass_kg: f64 = Allowed::Closed(0.0, 10.0)
            => |c| c.swing_gains.feedforward_mass_kg;
        /// Touchdown re-planned until this fraction of the swing.
        retarget_until_phase: f64 = Allowed::Closed(0.0, 1.0) => |c| c.swing_retarget_until_phase;
    }
    /// `[controller.gait]`: timing of the scenario's gait.
    gait: GaitSpec {
        /// Step frequency, Hz.
        frequency_hz: f64 = Allowed::AboveUpTo(0.0, 5.0);
        /// Stance fraction of a cycle; crawls must keep three feet down.
        duty_factor: f64 = Allowed::Open(0.0, 1.0);
        /// Custom footfall: phase offsets FL, FR, RL, RR, cycles (a larger offset lifts off
        /// earlier).
        phase_offsets: [f64; 4], with "crate::fixed_array" = Allowed::FromBelow(0.0, 1.0);
    }
    /// `[controller.arm_wrench]`: the arm's force estimate in the MPC.
    arm_wrench: ArmWrenchSpec {
        /// Give the arm's hook-force estimate to the MPC.
        enabled: bool = Allowed::Any("bool") => |c| c.arm_wrench_enabled;
        /// Low-pass on that estimate, s (0: off).
        filter_time_constant_s: f64 = Allowed::Closed(0.0, 1.0)
            => |c| c.arm_wrench_filter_time_constant_s;
        /// Payload error the controller believes, kg (+: heavier than it is; the run's true
        /// payload is unchanged).
        // Left out of the scenario's JSON when unset: scenarios (and the fingerprints of
        // study folders) written before the key existed stay the same.
        payload_offset_kg [skip_serializing_if = "Option::is_none"]: f64
            = Allowed::Closed(-MAX_PAYLOAD_OFFSET_KG, MAX_PAYLOAD_OFFSET_KG)
            => |c| c.arm_wrench_payload_offset_kg;
    }
    /// `[controller.velocity_integral]`: integral correction of the velocity reference.
    velocity_integral: VelocityIntegralSpec {
        /// Gain of the integral correction of the velocity reference, 1/s (0: off).
        gain_per_s: f64 = Allowed::Closed(0.0, 10.0) => |c| c.velocity_integral_gain_per_s;
        /// Its clamp per heading axis, m/s.
        limit_mps: f64 = Allowed::Closed(0.0, 0.5) => |c| c.velocity_integral_limit_mps;
    }
}

/// The keys of `[controller]` itself, for the README's table: (key, allowed, meaning).
pub const ROOT_SETTINGS: [(&str, &str, &str); 4] = [
    (
        "profile",
        "`pacc`, `pacc_upstream`, `robust`, `arm_aware`",
        "the named settings below",
    ),
    (
        "control_every_n_steps",
        "[1, 10]",
        "controller period in physics steps",
    ),
    (
        "mpc_rate_hz",
        "[5, 500]",
        "MPC solve rate, Hz, at any `control_every_n_steps` (the period is rounded to whole \
         controller ticks), plus a solve at every contact change",
    ),
    (
        "torque_limit_ratio",
        "(0, 1]",
        "joint torques clamped to this fraction of the actuator limits",
    ),
];

/// Checks `v` against `allowed`; the error names the key.
fn check(key: &str, v: f64, allowed: Allowed) -> Result<f64, KeyError> {
    f64::check(v, key, allowed)
}

impl ControllerSpec {
    /// The controller configuration for `gait` at a control tick of `tick_s`, and this table
    /// resolved (every key set to the value used). Errors name the key below `controller` and
    /// its allowed range.
    pub fn build(
        &self,
        gait: GaitName,
        tick_s: f64,
    ) -> Result<(ControllerConfig, ControllerSpec), KeyError> {
        let profile = self.profile;
        let mut c = profile.config();
        u32::check(
            self.control_every_n_steps,
            "control_every_n_steps",
            Allowed::Closed(1.0, 10.0),
        )?;
        let profile_rate_hz = 1.0 / (c.mpc_period_ticks as f64 * PROFILE_TICK_S);
        let rate_hz = check(
            "mpc_rate_hz",
            self.mpc_rate_hz.unwrap_or(profile_rate_hz),
            Allowed::Closed(5.0, 500.0),
        )?;
        c.mpc_period_ticks = ((1.0 / (rate_hz * tick_s)).round() as u32).max(1);
        if let Some(v) = self.torque_limit_ratio {
            c.torque_limit_ratio = check("torque_limit_ratio", v, Allowed::AboveUpTo(0.0, 1.0))?;
        }
        // Every subtable key checked against its range; the plain ones set.
        self.apply_tables(&mut c)?;

        // The keys that interact with others.
        if c.mpc.max_normal_n <= c.mpc.min_normal_n {
            return Err(KeyError::new(
                "forces.max_normal_n",
                format!(
                    "value {} must be above forces.min_normal_n = {}",
                    c.mpc.max_normal_n, c.mpc.min_normal_n
                ),
            ));
        }
        let s = &self.support;
        let margin_m = s
            .margin_m
            .unwrap_or(c.mpc.support_margin_m.unwrap_or(DEFAULT_SUPPORT_MARGIN_M));
        match s.mode {
            Some(SupportMode::Off) => c.mpc.support_margin_m = None,
            Some(SupportMode::Static) => {
                c.mpc.support_margin_m = Some(margin_m);
                c.mpc.support_zmp = SupportZmp::Static;
            }
            Some(SupportMode::Dynamic) => {
                c.mpc.support_margin_m = Some(margin_m);
                c.mpc.support_zmp = SupportZmp::Dynamic;
            }
            None => {
                if c.mpc.support_margin_m.is_some() {
                    c.mpc.support_margin_m = Some(margin_m);
                } else if s.margin_m.is_some() {
                    return Err(KeyError::new(
                        "support.margin_m",
                        format!(
                            "the {} profile has no support constraint: set support.mode = \
                             \"static\" or \"dynamic\" with it",
                            self.profile.name()
                        ),
                    ));
                }
            }
        }
        c.gait = self.gait_params(profile, gait)?;

        // The library's own checks as a backstop (they cover cross-field rules).
        c.validate().map_err(|e| {
            KeyError::new(
                String::new(),
                format!("the controller rejects this table: {e}"),
            )
        })?;
        let resolved = self.resolve_from(&c, rate_hz);
        Ok((c, resolved))
    }

    /// The gait of the scenario with the table's timing overrides (already range-checked).
    fn gait_params(
        &self,
        profile: ControllerProfile,
        gait: GaitName,
    ) -> Result<GaitParams, KeyError> {
        let named = profile.gait(gait.params());
        let g = &self.gait;
        GaitParams::new(
            named.name(),
            &g.phase_offsets.unwrap_or(named.phase_offsets()),
            g.frequency_hz.unwrap_or(named.frequency_hz()),
            g.duty_factor.unwrap_or(named.duty_factor()),
            named.min_stance_feet(),
        )
        .map_err(|e| {
            let key = if g.phase_offsets.is_some() {
                "gait.phase_offsets"
            } else if g.duty_factor.is_some() {
                "gait.duty_factor"
            } else {
                "gait.frequency_hz"
            };
            KeyError::new(
                key,
                format!(
                    "{e} (a {gait} keeps at least {} feet down)",
                    named.min_stance_feet()
                ),
            )
        })
    }

    /// This table with every key set from `c`, the configuration it produced.
    fn resolve_from(&self, c: &ControllerConfig, rate_hz: f64) -> ControllerSpec {
        let mut r = ControllerSpec {
            profile: self.profile,
            control_every_n_steps: self.control_every_n_steps,
            mpc_rate_hz: Some(rate_hz),
            torque_limit_ratio: Some(c.torque_limit_ratio),
            ..ControllerSpec::default()
        };
        r.resolve_tables(c);
        let mpc = &c.mpc;
        r.support.mode = Some(match (mpc.support_margin_m, mpc.support_zmp) {
            (None, _) => SupportMode::Off,
            (Some(_), SupportZmp::Static) => SupportMode::Static,
            (Some(_), SupportZmp::Dynamic) => SupportMode::Dynamic,
        });
        r.support.margin_m = mpc.support_margin_m;
        r.gait = GaitSpec {
            frequency_hz: Some(c.gait.frequency_hz()),
            duty_factor: Some(c.gait.duty_factor()),
            phase_offsets: Some(c.gait.phase_offsets()),
        };
        r
    }

    /// [`ControllerSpec::build`]'s resolved table alone (tools and tests; an episode records
    /// the one it built its controller from).
    pub fn resolved(&self, gait: GaitName, tick_s: f64) -> Result<ControllerSpec, KeyError> {
        self.build(gait, tick_s).map(|(_, r)| r)
    }
}

/// The control tick the profiles' MPC periods are counted in (500 Hz), s.
const PROFILE_TICK_S: f64 = 0.002;

/// Margin used when `support.mode` turns the constraint on in a profile without one, m.
const DEFAULT_SUPPORT_MARGIN_M: f64 = 0.02;

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> ControllerSpec {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn profiles_resolve_to_their_settings() {
        let (pacc, r) = spec("").build(GaitName::Bdc, 0.002).unwrap();
        assert_eq!(pacc, ControllerProfile::Pacc.config());
        assert_eq!(
            (pacc.gait.frequency_hz(), pacc.gait.duty_factor()),
            (0.4, 0.78)
        );
        let (upstream, _) = spec("profile = \"pacc_upstream\"")
            .build(GaitName::Bdc, 0.002)
            .unwrap();
        assert_eq!(upstream, {
            let mut c = ControllerConfig::pacc_upstream();
            c.gait = GaitParams::bdc();
            c
        });
        assert_eq!(upstream.swing_height_m, 0.08);
        assert_eq!(pacc.swing_height_m, 0.07);
        assert_eq!(r.mpc_rate_hz, Some(100.0));
        assert_eq!(r.support.mode, Some(SupportMode::Dynamic));
        let (robust, r) = spec("profile = \"robust\"")
            .build(GaitName::Bdc, 0.002)
            .unwrap();
        assert_eq!(robust, ControllerConfig::robust());
        assert_eq!(r.mpc_rate_hz, Some(50.0));
        assert_eq!(r.support.mode, Some(SupportMode::Off));
    }

    /// The `robust` profile is the tuning the study ran with before profiles existed (its 96
    /// runs are reproduced bit for bit by `robust` runs with the same seeds): pin its values.
    #[test]
    fn robust_profile_keeps_its_values() {
        let r = spec("profile = \"robust\"")
            .resolved(GaitName::Cdc, 0.002)
            .unwrap();
        assert_eq!(r.mpc_rate_hz, Some(50.0));
        assert_eq!(r.mpc.horizon_steps, Some(10));
        assert_eq!(r.mpc.step_s, Some(0.05));
        assert_eq!(r.mpc.tolerance, Some(1e-4));
        assert_eq!(r.weights.attitude_per_rad2, Some([3000.0, 500.0, 0.0]));
        assert_eq!(
            r.weights.angular_velocity_s2_per_rad2,
            Some([20.0, 20.0, 50.0])
        );
        assert_eq!(r.support.mode, Some(SupportMode::Off));
        assert_eq!(r.footholds.lateral_offset_m, Some(0.083));
        assert_eq!(r.footholds.centre, Some(FootholdCentre::LoadedCom));
        assert_eq!(r.velocity_integral.gain_per_s, Some(0.3));
        assert_eq!(r.swing.touchdown_depth_m, Some(0.03));
        let p = spec("").resolved(GaitName::Cdc, 0.002).unwrap();
        assert_eq!(p.profile, ControllerProfile::Pacc);
        assert_eq!((p.mpc.horizon_steps, p.mpc.step_s), (Some(20), Some(0.04)));
        assert_eq!(p.weights.attitude_per_rad2, Some([1000.0, 1200.0, 0.0]));
        assert_eq!(
            p.weights.angular_velocity_s2_per_rad2,
            Some([20.0, 20.0, 600.0])
        );
        assert_eq!(p.support.margin_m, Some(0.02));
        assert_eq!(p.support.phases, Some(SupportPhases::ThreeFeet));
        assert_eq!(p.support.slack_cost_per_m, Some(1000.0));
        assert_eq!(p.footholds.lateral_offset_m, Some(0.1));
    }

    #[test]
    fn resolved_table_rebuilds_the_same_configuration() {
        let text = "profile = \"robust\"\nmpc_rate_hz = 80\n[support]\nmode = \"static\"\n\
                    margin_m = 0.03\n[gait]\nduty_factor = 0.85\n[weights]\nforce_per_n2 = 0.01\n";
        let (c, resolved) = spec(text).build(GaitName::Cc, 0.002).unwrap();
        let (again, resolved_again) = resolved.build(GaitName::Cc, 0.002).unwrap();
        assert_eq!(c, again);
        assert_eq!(resolved, resolved_again);
        assert_eq!(c.mpc_period_ticks, 6); // 80 Hz at 500 Hz rounds to every 6 ticks
        let text = toml::to_string(&resolved).unwrap();
        assert_eq!(spec(&text), resolved);
    }

    #[test]
    fn bad_values_name_their_key() {
        // A name that is no profile or backend does not parse: the file's loader names the key.
        for (text, names) in [
            (
                "profile = \"fast\"",
                "unknown profile \"fast\", expected one of pacc, pacc_upstream, robust, arm_aware",
            ),
            (
                "[mpc]\nbackend = \"osqp\"",
                "unknown backend \"osqp\", expected one of clarabel, riccati",
            ),
        ] {
            let e = toml::from_str::<ControllerSpec>(text).unwrap_err();
            assert_eq!(e.message(), names);
        }
        let e = spec("[support]\nmargin_m = 0.5")
            .build(GaitName::Cc, 0.002)
            .unwrap_err();
        assert_eq!(e.key, "support.margin_m");
        assert!(e.message.contains("[0, 0.2]"), "{}", e.message);
        let e = spec("[weights]\nattitude_per_rad2 = [1, -1, 0]")
            .build(GaitName::Cc, 0.002)
            .unwrap_err();
        assert_eq!(e.key, "weights.attitude_per_rad2[1]");
        let e = spec("[gait]\nduty_factor = 0.6")
            .build(GaitName::Cc, 0.002)
            .unwrap_err();
        assert_eq!(e.key, "gait.duty_factor");
        let e = spec("[forces]\nmin_normal_n = 300\n")
            .build(GaitName::Cc, 0.002)
            .unwrap_err();
        assert_eq!(e.key, "forces.max_normal_n");
        let e = spec("profile = \"robust\"\n[support]\nmargin_m = 0.03")
            .build(GaitName::Cc, 0.002)
            .unwrap_err();
        assert_eq!(e.key, "support.margin_m");
        assert!(toml::from_str::<ControllerSpec>("[support]\nmode = \"on\"").is_err());
        let unknown = toml::from_str::<ControllerSpec>("[swing]\napex_m = 0.1").unwrap_err();
        assert!(unknown.to_string().contains("apex_m"), "{unknown}");
    }

    #[test]
    fn custom_footfall_offsets() {
        let (c, _) = spec("[gait]\nphase_offsets = [0.5, 0.0, 0.25, 0.75]")
            .build(GaitName::Cc, 0.002)
            .unwrap();
        assert_eq!(c.gait.phase_offsets(), [0.5, 0.0, 0.25, 0.75]);
        assert_eq!(c.gait.min_stance_feet(), 3);
    }
}
