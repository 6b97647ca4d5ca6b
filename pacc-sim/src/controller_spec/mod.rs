//! The `[controller]` table of a scenario: a named profile plus overrides of any setting.
//!
//! Every key is optional; a key that is given replaces the profile's value. Each subtable is
//! the settings of one library struct, with the struct's field names as its keys and the
//! struct's declared ranges ([`TABLES`]): `[controller.mpc]` is [`MpcConfig`]'s,
//! `[controller.weights]` its `weights` ([`MpcWeights`]), `forces` ([`ForceLimits`]) and
//! `support` ([`SupportConfig`]); `[controller.footholds]` is [`FootholdParams`]',
//! `[controller.swing]` [`SwingConfig`]'s, `[controller.gait]` the gait's [`GaitTiming`],
//! `[controller.arm_wrench]` [`ArmWrenchConfig`]'s and `[controller.velocity_integral]`
//! [`VelocityIntegralConfig`]'s: a new setting is a field of its struct, declared there with its
//! range and meaning, and nothing here changes. After the run, the summary records the profile
//! and the table *resolved* ([`ControllerSpec::resolved`]): every key filled with the value the
//! controller ran with, so a run's configuration is complete in its summary and can be pasted
//! back into a scenario.
//!
//! ```
//! use pacc_sim::controller_spec::ControllerSpec;
//! use pacc_sim::scenario::GaitName;
//! let spec: ControllerSpec = toml::from_str(
//!     "profile = \"pacc\"\n[support]\nmargin_m = 0.04\n",
//! ).unwrap();
//! let (config, resolved) = spec.build(GaitName::Cdc, 0.002).unwrap();
//! assert_eq!(config.mpc.support.margin_if_on_m(), Some(0.04));
//! assert_eq!(resolved.mpc.horizon_steps, Some(20));
//! assert_eq!(resolved.mpc_rate_hz, Some(100.0));
//! ```

mod settings;

use pacc_check::Setting;
use pacc_gait::{
    FootholdParams, FootholdParamsPatch, GaitName, GaitParams, GaitTiming, GaitTimingPatch,
};
pub use pacc_mpc::mpc::SupportMode;
use pacc_mpc::mpc::{
    ForceLimits, ForceLimitsPatch, MpcConfig, MpcConfigError, MpcConfigPatch, MpcWeights,
    MpcWeightsPatch, SupportConfig, SupportConfigPatch,
};
use pacc_mpc::{
    ArmWrenchConfig, ArmWrenchConfigPatch, ControllerConfig, ControllerError, ControllerProfile,
    SwingConfig, SwingConfigPatch, VelocityIntegralConfig, VelocityIntegralConfigPatch,
};
use serde::{Deserialize, Serialize};

use crate::keys::setting_error;
pub use crate::keys::Allowed;
pub use crate::keys::KeyError;
pub use settings::settings_markdown;

/// `[controller.mpc]`: prediction and solver ([`MpcConfig`]'s settings).
pub type MpcSpec = MpcConfigPatch;
/// `[controller.weights]`: diagonal MPC cost weights ([`MpcWeights`]).
pub type WeightsSpec = MpcWeightsPatch;
/// `[controller.forces]`: friction and normal-force limits of a stance foot ([`ForceLimits`]).
pub type ForcesSpec = ForceLimitsPatch;
/// `[controller.support]`: the MPC's soft ZMP-in-support-polygon constraint
/// ([`SupportConfig`]).
pub type SupportSpec = SupportConfigPatch;
/// `[controller.footholds]`: the Raibert-style foothold rule ([`FootholdParams`]).
pub type FootholdsSpec = FootholdParamsPatch;
/// `[controller.swing]`: swing curves and the swing legs' Cartesian control ([`SwingConfig`]).
pub type SwingSpec = SwingConfigPatch;
/// `[controller.gait]`: timing of the scenario's gait ([`GaitTiming`]).
pub type GaitSpec = GaitTimingPatch;
/// `[controller.arm_wrench]`: the arm's force estimate in the MPC ([`ArmWrenchConfig`]).
pub type ArmWrenchSpec = ArmWrenchConfigPatch;
/// `[controller.velocity_integral]`: integral correction of the velocity reference
/// ([`VelocityIntegralConfig`]).
pub type VelocityIntegralSpec = VelocityIntegralConfigPatch;

/// Every subtable of `[controller]` and the settings of the library struct it sets, in the
/// README's order.
pub const TABLES: [(&str, &[Setting]); 9] = [
    ("mpc", MpcConfig::SETTINGS),
    ("weights", MpcWeights::SETTINGS),
    ("forces", ForceLimits::SETTINGS),
    ("support", SupportConfig::SETTINGS),
    ("footholds", FootholdParams::SETTINGS),
    ("swing", SwingConfig::SETTINGS),
    ("gait", GaitTiming::SETTINGS),
    ("arm_wrench", ArmWrenchConfig::SETTINGS),
    ("velocity_integral", VelocityIntegralConfig::SETTINGS),
];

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
    crate::keys::check(key, v, allowed)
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
        check(
            "control_every_n_steps",
            self.control_every_n_steps as f64,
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
        // Every subtable's keys checked against their ranges and set on the library struct
        // of the table.
        let at = |table: &'static str| move |e| setting_error(table, e);
        self.mpc.apply_to(&mut c.mpc).map_err(at("mpc"))?;
        self.weights
            .apply_to(&mut c.mpc.weights)
            .map_err(at("weights"))?;
        self.forces
            .apply_to(&mut c.mpc.forces)
            .map_err(at("forces"))?;
        self.support
            .apply_to(&mut c.mpc.support)
            .map_err(at("support"))?;
        self.footholds
            .apply_to(&mut c.footholds)
            .map_err(at("footholds"))?;
        self.swing.apply_to(&mut c.swing).map_err(at("swing"))?;
        self.arm_wrench
            .apply_to(&mut c.arm_wrench)
            .map_err(at("arm_wrench"))?;
        self.velocity_integral
            .apply_to(&mut c.velocity_integral)
            .map_err(at("velocity_integral"))?;

        // The rule between keys the library does not know (it has no notion of a key left unset).
        if self.support.mode.is_none()
            && self.support.margin_m.is_some()
            && c.mpc.support.mode == SupportMode::Off
        {
            return Err(KeyError::new(
                "support.margin_m",
                format!(
                    "the {} profile has no support constraint: set support.mode = \
                     \"static\" or \"dynamic\" with it",
                    self.profile.name()
                ),
            ));
        }
        c.gait = self.gait_params(profile, gait)?;

        // The library's rules between settings (`forces.max_normal_n` above
        // `forces.min_normal_n`): the error's field is the key where the field is one.
        c.validate().map_err(|e| {
            let key = match &e {
                ControllerError::Mpc(MpcConfigError::OutOfRange(r))
                | ControllerError::InvalidParam(r) => r.field,
                _ => "",
            };
            KeyError::new(key, format!("the controller rejects this table: {e}"))
        })?;
        let resolved = self.resolve_from(&c, rate_hz);
        Ok((c, resolved))
    }

    /// The gait of the scenario with the table's timing overrides.
    fn gait_params(
        &self,
        profile: ControllerProfile,
        gait: GaitName,
    ) -> Result<GaitParams, KeyError> {
        let named = profile.gait(gait.params());
        let mut timing = named.timing();
        self.gait
            .apply_to(&mut timing)
            .map_err(|e| setting_error("gait", e))?;
        named.with_timing(&timing).map_err(|e| {
            let g = &self.gait;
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
        r.mpc = MpcConfigPatch::of(&c.mpc);
        r.weights = MpcWeightsPatch::of(&c.mpc.weights);
        r.forces = ForceLimitsPatch::of(&c.mpc.forces);
        r.support = SupportConfigPatch::of(&c.mpc.support);
        if c.mpc.support.mode == SupportMode::Off {
            // No margin is kept when there is no constraint.
            r.support.margin_m = None;
        }
        r.footholds = FootholdParamsPatch::of(&c.footholds);
        r.swing = SwingConfigPatch::of(&c.swing);
        r.gait = GaitTimingPatch::of(&c.gait.timing());
        r.arm_wrench = ArmWrenchConfigPatch::of(&c.arm_wrench);
        r.velocity_integral = VelocityIntegralConfigPatch::of(&c.velocity_integral);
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

#[cfg(test)]
mod tests {
    use super::*;
    use pacc_mpc::mpc::SupportPhases;
    use pacc_mpc::FootholdCentre;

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
        assert_eq!(upstream.swing.height_m, 0.08);
        assert_eq!(pacc.swing.height_m, 0.07);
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
