//! The `[controller]` table of a scenario: a named profile plus overrides of any setting.
//!
//! Every key is optional; a key that is given replaces the profile's value. After the run, the
//! summary records the profile and the table *resolved* ([`ControllerSpec::resolved`]): every
//! key filled with the value the controller ran with, so a run's configuration is complete in
//! its summary and can be pasted back into a scenario.
//!
//! ```
//! use pacc_sim::controller_spec::ControllerSpec;
//! let spec: ControllerSpec = toml::from_str(
//!     "profile = \"pacc\"\n[support]\nmargin_m = 0.04\n",
//! ).unwrap();
//! let (config, resolved) = spec.build("cdc", 0.002).unwrap();
//! assert_eq!(config.mpc.support_margin_m, Some(0.04));
//! assert_eq!(resolved.mpc.horizon_steps, Some(20));
//! assert_eq!(resolved.mpc_rate_hz, Some(100.0));
//! ```

use pacc_gait::{FootholdParams, GaitParams};
use pacc_mpc::mpc::{QpBackend, SupportPhases, SupportZmp};
use pacc_mpc::{ControllerConfig, ControllerProfile, FootholdCentre};
use serde::{Deserialize, Serialize};

pub use crate::scenario::KeyError;

/// `[controller]`: profile, rates and overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// `pacc` (the study's controller, default) or `robust`.
    #[serde(default = "default_profile")]
    pub profile: String,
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

fn default_profile() -> String {
    ControllerProfile::Pacc.name().to_string()
}
fn one() -> u32 {
    1
}

impl Default for ControllerSpec {
    fn default() -> Self {
        ControllerSpec {
            profile: default_profile(),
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

/// `[controller.mpc]`: prediction and solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MpcSpec {
    /// Prediction steps, in [1, 100].
    pub horizon_steps: Option<u32>,
    /// Duration of one prediction step, s, in [0.005, 0.2].
    pub step_s: Option<f64>,
    /// Also solve at every lift-off and touchdown.
    pub solve_on_contact_change: Option<bool>,
    /// Solver gap and feasibility tolerance, in [1e-9, 1e-2].
    pub tolerance: Option<f64>,
    /// Solver iteration limit, in [1, 500].
    pub max_iterations: Option<u32>,
    /// QP solver: `riccati` (stage-wise interior point, default) or `clarabel` (reference).
    pub backend: Option<String>,
}

/// `[controller.weights]`: diagonal MPC cost weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct WeightsSpec {
    /// CoM position x, y, z, 1/m^2, each in [0, 1e6].
    #[serde(default, with = "crate::fixed_array")]
    pub position_per_m2: Option<[f64; 3]>,
    /// CoM velocity x, y, z, s^2/m^2, each in [0, 1e6].
    #[serde(default, with = "crate::fixed_array")]
    pub velocity_s2_per_m2: Option<[f64; 3]>,
    /// Roll, pitch, yaw, 1/rad^2, each in [0, 1e6].
    #[serde(default, with = "crate::fixed_array")]
    pub attitude_per_rad2: Option<[f64; 3]>,
    /// Angular velocity x, y, z, s^2/rad^2, each in [0, 1e6].
    #[serde(default, with = "crate::fixed_array")]
    pub angular_velocity_s2_per_rad2: Option<[f64; 3]>,
    /// Ground force deviation from the static share, 1/N^2, in (0, 1].
    pub force_per_n2: Option<f64>,
}

/// `[controller.forces]`: friction and normal-force limits of a stance foot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ForcesSpec {
    /// Friction coefficient of the friction pyramid, in (0, 2].
    pub friction_coefficient: Option<f64>,
    /// Smallest normal force, N, in [0, 1000).
    pub min_normal_n: Option<f64>,
    /// Largest normal force, N, in (min_normal_n, 5000].
    pub max_normal_n: Option<f64>,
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

/// In which phases the support constraint acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupportPhaseName {
    /// Three planned contacts.
    ThreeFeet,
    /// Three or four planned contacts.
    ThreeOrFourFeet,
}

/// `[controller.support]`: the MPC's soft ZMP-in-support-polygon constraint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// `off`, `static` or `dynamic`.
    pub mode: Option<SupportMode>,
    /// Distance kept from the polygon's edges, m, in [0, 0.2].
    pub margin_m: Option<f64>,
    /// Linear cost of a violation, per metre and step, in (0, 1e7].
    pub slack_cost_per_m: Option<f64>,
    /// Quadratic cost of a violation, per m^2 and step, in [0, 1e9].
    pub slack_quadratic_cost_per_m2: Option<f64>,
    /// `three_feet` or `three_or_four_feet`.
    pub phases: Option<SupportPhaseName>,
}

/// Centre of the foothold pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FootholdCentreName {
    /// Under the hips of the trunk.
    Trunk,
    /// Around the CoM of robot and estimated payload.
    LoadedCom,
}

/// `[controller.footholds]`: the Raibert-style foothold rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FootholdsSpec {
    /// `trunk` or `loaded_com`.
    pub centre: Option<FootholdCentreName>,
    /// Outward shift of the touchdown from the hip joint, m, in [0, 0.3].
    pub lateral_offset_m: Option<f64>,
    /// Gain on half a stance of commanded velocity, in [0, 2].
    pub velocity_gain: Option<f64>,
    /// Gain on the capture-point velocity feedback, in [0, 5].
    pub feedback_gain: Option<f64>,
    /// Clip of the feedback term per axis, m, in [0, 0.5].
    pub feedback_clip_m: Option<f64>,
}

/// `[controller.swing]`: swing curves and the swing legs' Cartesian control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SwingSpec {
    /// Apex height above the higher end point, m, in [0, 0.3].
    pub height_m: Option<f64>,
    /// Curve ends this far below the touchdown point, m, in [0, 0.1).
    pub touchdown_depth_m: Option<f64>,
    /// Cartesian stiffness x, y, z (body frame), N/m, each in [0, 1e5].
    #[serde(default, with = "crate::fixed_array")]
    pub kp_n_per_m: Option<[f64; 3]>,
    /// Cartesian damping x, y, z, N s/m, each in [0, 1e4].
    #[serde(default, with = "crate::fixed_array")]
    pub kd_ns_per_m: Option<[f64; 3]>,
    /// Lumped leg mass of the feed-forward, kg, in [0, 10].
    pub feedforward_mass_kg: Option<f64>,
    /// Touchdown re-planned until this fraction of the swing, in [0, 1].
    pub retarget_until_phase: Option<f64>,
}

/// `[controller.gait]`: timing of the scenario's gait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct GaitSpec {
    /// Step frequency, Hz, in (0, 5].
    pub frequency_hz: Option<f64>,
    /// Fraction of a cycle in stance, in (0, 1).
    pub duty_factor: Option<f64>,
    /// Custom footfall: phase offsets FL, FR, RL, RR, cycles, each in [0, 1) (a larger offset
    /// lifts off earlier).
    #[serde(default, with = "crate::fixed_array")]
    pub phase_offsets: Option<[f64; 4]>,
}

/// `[controller.arm_wrench]`: the arm's force estimate in the MPC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ArmWrenchSpec {
    /// Give the estimated hook force and moment to the MPC.
    pub enabled: Option<bool>,
    /// Low-pass time constant on the estimate, s, in [0, 1] (0: off).
    pub filter_time_constant_s: Option<f64>,
}

/// `[controller.velocity_integral]`: integral correction of the velocity reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct VelocityIntegralSpec {
    /// Gain, 1/s, in [0, 10] (0: off).
    pub gain_per_s: Option<f64>,
    /// Clamp per heading axis, m/s, in [0, 0.5].
    pub limit_mps: Option<f64>,
}

/// Checks `v` against `[lo, hi]` (or `(lo, hi]` when `lo_open`); the error names the key.
fn check(key: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<f64, KeyError> {
    let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(v)
    } else {
        let l = if lo_open { "(" } else { "[" };
        Err(KeyError::new(
            key.to_string(),
            format!("value {v} is out of range, expected {l}{lo}, {hi}]"),
        ))
    }
}

fn check3(key: &str, v: [f64; 3], lo: f64, hi: f64) -> Result<[f64; 3], KeyError> {
    for (i, x) in v.iter().enumerate() {
        check(&format!("{key}[{i}]"), *x, lo, hi, false)?;
    }
    Ok(v)
}

fn check_count(key: &str, v: u32, lo: u32, hi: u32) -> Result<u32, KeyError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(KeyError::new(
            key.to_string(),
            format!("value {v} is out of range, expected [{lo}, {hi}]"),
        ))
    }
}

impl ControllerSpec {
    /// The profile named by `profile`, or an error naming the key.
    pub fn profile(&self) -> Result<ControllerProfile, KeyError> {
        ControllerProfile::from_name(&self.profile).ok_or_else(|| {
            let names: Vec<&str> = ControllerProfile::ALL.iter().map(|p| p.name()).collect();
            KeyError::new(
                "profile".to_string(),
                format!(
                    "unknown profile {:?}, expected one of {}",
                    self.profile,
                    names.join(", ")
                ),
            )
        })
    }

    /// The controller configuration for `gait` (a gait name) at a control tick of `tick_s`,
    /// and this table resolved (every key set to the value used). Errors name the key below
    /// `controller` and its allowed range.
    pub fn build(
        &self,
        gait: &str,
        tick_s: f64,
    ) -> Result<(ControllerConfig, ControllerSpec), KeyError> {
        let profile = self.profile()?;
        let mut c = profile.config();
        check_count("control_every_n_steps", self.control_every_n_steps, 1, 10)?;
        let profile_rate_hz = 1.0 / (c.mpc_period_ticks as f64 * PROFILE_TICK_S);
        let rate_hz = check(
            "mpc_rate_hz",
            self.mpc_rate_hz.unwrap_or(profile_rate_hz),
            5.0,
            500.0,
            false,
        )?;
        c.mpc_period_ticks = ((1.0 / (rate_hz * tick_s)).round() as u32).max(1);
        if let Some(v) = self.torque_limit_ratio {
            c.torque_limit_ratio = check("torque_limit_ratio", v, 0.0, 1.0, true)?;
        }

        let m = &self.mpc;
        if let Some(v) = m.horizon_steps {
            c.mpc.horizon_steps = check_count("mpc.horizon_steps", v, 1, 100)? as usize;
        }
        if let Some(v) = m.step_s {
            c.mpc.dt_s = check("mpc.step_s", v, 0.005, 0.2, false)?;
        }
        if let Some(v) = m.solve_on_contact_change {
            c.solve_on_contact_change = v;
        }
        if let Some(v) = m.tolerance {
            c.mpc.tol = check("mpc.tolerance", v, 1e-9, 1e-2, false)?;
        }
        if let Some(v) = m.max_iterations {
            c.mpc.max_iter = check_count("mpc.max_iterations", v, 1, 500)?;
        }
        if let Some(v) = &m.backend {
            c.mpc.backend = QpBackend::from_name(v).map_err(|_| {
                let names: Vec<&str> = QpBackend::ALL.iter().map(|b| b.name()).collect();
                KeyError::new(
                    "mpc.backend".to_string(),
                    format!(
                        "unknown backend {v:?}, expected one of {}",
                        names.join(", ")
                    ),
                )
            })?;
        }

        let w = &self.weights;
        let big = 1e6;
        if let Some(v) = w.position_per_m2 {
            c.mpc.weights.pos = check3("weights.position_per_m2", v, 0.0, big)?.into();
        }
        if let Some(v) = w.velocity_s2_per_m2 {
            c.mpc.weights.vel = check3("weights.velocity_s2_per_m2", v, 0.0, big)?.into();
        }
        if let Some(v) = w.attitude_per_rad2 {
            c.mpc.weights.rpy = check3("weights.attitude_per_rad2", v, 0.0, big)?.into();
        }
        if let Some(v) = w.angular_velocity_s2_per_rad2 {
            c.mpc.weights.angvel =
                check3("weights.angular_velocity_s2_per_rad2", v, 0.0, big)?.into();
        }
        if let Some(v) = w.force_per_n2 {
            c.mpc.weights.force = check("weights.force_per_n2", v, 0.0, 1.0, true)?;
        }

        let f = &self.forces;
        if let Some(v) = f.friction_coefficient {
            c.mpc.mu = check("forces.friction_coefficient", v, 0.0, 2.0, true)?;
        }
        if let Some(v) = f.min_normal_n {
            c.mpc.f_min_n = check("forces.min_normal_n", v, 0.0, 1000.0, false)?;
        }
        if let Some(v) = f.max_normal_n {
            c.mpc.f_max_n = check("forces.max_normal_n", v, 0.0, 5000.0, true)?;
        }
        if c.mpc.f_max_n <= c.mpc.f_min_n {
            return Err(KeyError::new(
                "forces.max_normal_n",
                format!(
                    "value {} must be above forces.min_normal_n = {}",
                    c.mpc.f_max_n, c.mpc.f_min_n
                ),
            ));
        }

        let s = &self.support;
        let margin_m = match s.margin_m {
            Some(v) => check("support.margin_m", v, 0.0, 0.2, false)?,
            None => c.mpc.support_margin_m.unwrap_or(DEFAULT_SUPPORT_MARGIN_M),
        };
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
                            self.profile
                        ),
                    ));
                }
            }
        }
        if let Some(v) = s.slack_cost_per_m {
            c.mpc.support_slack_weight = check("support.slack_cost_per_m", v, 0.0, 1e7, true)?;
        }
        if let Some(v) = s.slack_quadratic_cost_per_m2 {
            c.mpc.support_slack_quadratic_weight =
                check("support.slack_quadratic_cost_per_m2", v, 0.0, 1e9, false)?;
        }
        if let Some(v) = s.phases {
            c.mpc.support_phases = match v {
                SupportPhaseName::ThreeFeet => SupportPhases::ThreeFeet,
                SupportPhaseName::ThreeOrFourFeet => SupportPhases::ThreeOrFourFeet,
            };
        }

        let fh = &self.footholds;
        if let Some(v) = fh.centre {
            c.foothold_centre = match v {
                FootholdCentreName::Trunk => FootholdCentre::Trunk,
                FootholdCentreName::LoadedCom => FootholdCentre::LoadedCom,
            };
        }
        if let Some(v) = fh.lateral_offset_m {
            c.footholds.lateral_offset_m = check("footholds.lateral_offset_m", v, 0.0, 0.3, false)?;
        }
        if let Some(v) = fh.velocity_gain {
            c.footholds.velocity_gain = check("footholds.velocity_gain", v, 0.0, 2.0, false)?;
        }
        if let Some(v) = fh.feedback_gain {
            c.footholds.feedback_gain = check("footholds.feedback_gain", v, 0.0, 5.0, false)?;
        }
        if let Some(v) = fh.feedback_clip_m {
            c.footholds.feedback_term_clip_m =
                check("footholds.feedback_clip_m", v, 0.0, 0.5, false)?;
        }

        let sw = &self.swing;
        if let Some(v) = sw.height_m {
            c.swing_height_m = check("swing.height_m", v, 0.0, 0.3, false)?;
        }
        if let Some(v) = sw.touchdown_depth_m {
            c.swing_touchdown_depth_m = check("swing.touchdown_depth_m", v, 0.0, 0.0999, false)?;
        }
        if let Some(v) = sw.kp_n_per_m {
            c.swing_gains.kp_npm = check3("swing.kp_n_per_m", v, 0.0, 1e5)?.into();
        }
        if let Some(v) = sw.kd_ns_per_m {
            c.swing_gains.kd_nspm = check3("swing.kd_ns_per_m", v, 0.0, 1e4)?.into();
        }
        if let Some(v) = sw.feedforward_mass_kg {
            c.swing_gains.feedforward_mass_kg =
                check("swing.feedforward_mass_kg", v, 0.0, 10.0, false)?;
        }
        if let Some(v) = sw.retarget_until_phase {
            c.retarget_until_swing_phase = check("swing.retarget_until_phase", v, 0.0, 1.0, false)?;
        }

        c.gait = self.gait_params(profile, gait)?;

        let a = &self.arm_wrench;
        if let Some(v) = a.enabled {
            c.use_arm_wrench = v;
        }
        if let Some(v) = a.filter_time_constant_s {
            c.wrench_filter_time_constant_s =
                check("arm_wrench.filter_time_constant_s", v, 0.0, 1.0, false)?;
        }
        let vi = &self.velocity_integral;
        if let Some(v) = vi.gain_per_s {
            c.velocity_integral_gain_per_s =
                check("velocity_integral.gain_per_s", v, 0.0, 10.0, false)?;
        }
        if let Some(v) = vi.limit_mps {
            c.velocity_integral_limit_mps =
                check("velocity_integral.limit_mps", v, 0.0, 0.5, false)?;
        }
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

    /// The gait of the scenario with the table's timing overrides.
    fn gait_params(&self, profile: ControllerProfile, gait: &str) -> Result<GaitParams, KeyError> {
        let named =
            GaitParams::from_name(gait).map_err(|e| KeyError::new("gait", e.to_string()))?;
        let named = profile.gait(named);
        let g = &self.gait;
        let frequency_hz = match g.frequency_hz {
            Some(v) => check("gait.frequency_hz", v, 0.0, 5.0, true)?,
            None => named.frequency_hz(),
        };
        let duty_factor = match g.duty_factor {
            Some(v) => check("gait.duty_factor", v, 0.0, 1.0, true)?,
            None => named.duty_factor(),
        };
        let offsets = match g.phase_offsets {
            Some(v) => {
                for (i, x) in v.iter().enumerate() {
                    if !(x.is_finite() && (0.0..1.0).contains(x)) {
                        return Err(KeyError::new(
                            format!("gait.phase_offsets[{i}]"),
                            format!("value {x} is out of range, expected [0, 1)"),
                        ));
                    }
                }
                v
            }
            None => named.phase_offsets(),
        };
        GaitParams::new(
            named.name(),
            &offsets,
            frequency_hz,
            duty_factor,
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
                key.to_string(),
                format!(
                    "{e} (a {gait} keeps at least {} feet down)",
                    named.min_stance_feet()
                ),
            )
        })
    }

    /// This table with every key set from `c`, the configuration it produced.
    fn resolve_from(&self, c: &ControllerConfig, rate_hz: f64) -> ControllerSpec {
        let mpc = &c.mpc;
        let fh: &FootholdParams = &c.footholds;
        ControllerSpec {
            profile: self.profile.clone(),
            control_every_n_steps: self.control_every_n_steps,
            mpc_rate_hz: Some(rate_hz),
            torque_limit_ratio: Some(c.torque_limit_ratio),
            mpc: MpcSpec {
                horizon_steps: Some(mpc.horizon_steps as u32),
                step_s: Some(mpc.dt_s),
                solve_on_contact_change: Some(c.solve_on_contact_change),
                tolerance: Some(mpc.tol),
                max_iterations: Some(mpc.max_iter),
                backend: Some(mpc.backend.name().to_string()),
            },
            weights: WeightsSpec {
                position_per_m2: Some(mpc.weights.pos.into()),
                velocity_s2_per_m2: Some(mpc.weights.vel.into()),
                attitude_per_rad2: Some(mpc.weights.rpy.into()),
                angular_velocity_s2_per_rad2: Some(mpc.weights.angvel.into()),
                force_per_n2: Some(mpc.weights.force),
            },
            forces: ForcesSpec {
                friction_coefficient: Some(mpc.mu),
                min_normal_n: Some(mpc.f_min_n),
                max_normal_n: Some(mpc.f_max_n),
            },
            support: SupportSpec {
                mode: Some(match (mpc.support_margin_m, mpc.support_zmp) {
                    (None, _) => SupportMode::Off,
                    (Some(_), SupportZmp::Static) => SupportMode::Static,
                    (Some(_), SupportZmp::Dynamic) => SupportMode::Dynamic,
                }),
                margin_m: mpc.support_margin_m,
                slack_cost_per_m: Some(mpc.support_slack_weight),
                slack_quadratic_cost_per_m2: Some(mpc.support_slack_quadratic_weight),
                phases: Some(match mpc.support_phases {
                    SupportPhases::ThreeFeet => SupportPhaseName::ThreeFeet,
                    SupportPhases::ThreeOrFourFeet => SupportPhaseName::ThreeOrFourFeet,
                }),
            },
            footholds: FootholdsSpec {
                centre: Some(match c.foothold_centre {
                    FootholdCentre::Trunk => FootholdCentreName::Trunk,
                    FootholdCentre::LoadedCom => FootholdCentreName::LoadedCom,
                }),
                lateral_offset_m: Some(fh.lateral_offset_m),
                velocity_gain: Some(fh.velocity_gain),
                feedback_gain: Some(fh.feedback_gain),
                feedback_clip_m: Some(fh.feedback_term_clip_m),
            },
            swing: SwingSpec {
                height_m: Some(c.swing_height_m),
                touchdown_depth_m: Some(c.swing_touchdown_depth_m),
                kp_n_per_m: Some(c.swing_gains.kp_npm.into()),
                kd_ns_per_m: Some(c.swing_gains.kd_nspm.into()),
                feedforward_mass_kg: Some(c.swing_gains.feedforward_mass_kg),
                retarget_until_phase: Some(c.retarget_until_swing_phase),
            },
            gait: GaitSpec {
                frequency_hz: Some(c.gait.frequency_hz()),
                duty_factor: Some(c.gait.duty_factor()),
                phase_offsets: Some(c.gait.phase_offsets()),
            },
            arm_wrench: ArmWrenchSpec {
                enabled: Some(c.use_arm_wrench),
                filter_time_constant_s: Some(c.wrench_filter_time_constant_s),
            },
            velocity_integral: VelocityIntegralSpec {
                gain_per_s: Some(c.velocity_integral_gain_per_s),
                limit_mps: Some(c.velocity_integral_limit_mps),
            },
        }
    }

    /// [`ControllerSpec::build`]'s resolved table alone (tools and tests; an episode records
    /// the one it built its controller from).
    pub fn resolved(&self, gait: &str, tick_s: f64) -> Result<ControllerSpec, KeyError> {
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
        let (pacc, r) = spec("").build("bdc", 0.002).unwrap();
        assert_eq!(pacc, ControllerProfile::Pacc.config());
        assert_eq!(
            (pacc.gait.frequency_hz(), pacc.gait.duty_factor()),
            (0.4, 0.78)
        );
        let (upstream, _) = spec("profile = \"pacc_upstream\"")
            .build("bdc", 0.002)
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
        let (robust, r) = spec("profile = \"robust\"").build("bdc", 0.002).unwrap();
        assert_eq!(robust, ControllerConfig::robust());
        assert_eq!(r.mpc_rate_hz, Some(50.0));
        assert_eq!(r.support.mode, Some(SupportMode::Off));
    }

    /// The `robust` profile is the tuning the study ran with before profiles existed (its 96
    /// runs are reproduced bit for bit by `robust` runs with the same seeds): pin its values.
    #[test]
    fn robust_profile_keeps_its_values() {
        let r = spec("profile = \"robust\"").resolved("cdc", 0.002).unwrap();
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
        assert_eq!(r.footholds.centre, Some(FootholdCentreName::LoadedCom));
        assert_eq!(r.velocity_integral.gain_per_s, Some(0.3));
        assert_eq!(r.swing.touchdown_depth_m, Some(0.03));
        let p = spec("").resolved("cdc", 0.002).unwrap();
        assert_eq!(p.profile, "pacc");
        assert_eq!((p.mpc.horizon_steps, p.mpc.step_s), (Some(20), Some(0.04)));
        assert_eq!(p.weights.attitude_per_rad2, Some([1000.0, 1200.0, 0.0]));
        assert_eq!(
            p.weights.angular_velocity_s2_per_rad2,
            Some([20.0, 20.0, 600.0])
        );
        assert_eq!(p.support.margin_m, Some(0.02));
        assert_eq!(p.support.phases, Some(SupportPhaseName::ThreeFeet));
        assert_eq!(p.support.slack_cost_per_m, Some(1000.0));
        assert_eq!(p.footholds.lateral_offset_m, Some(0.1));
    }

    #[test]
    fn resolved_table_rebuilds_the_same_configuration() {
        let text = "profile = \"robust\"\nmpc_rate_hz = 80\n[support]\nmode = \"static\"\n\
                    margin_m = 0.03\n[gait]\nduty_factor = 0.85\n[weights]\nforce_per_n2 = 0.01\n";
        let (c, resolved) = spec(text).build("cc", 0.002).unwrap();
        let (again, resolved_again) = resolved.build("cc", 0.002).unwrap();
        assert_eq!(c, again);
        assert_eq!(resolved, resolved_again);
        assert_eq!(c.mpc_period_ticks, 6); // 80 Hz at 500 Hz rounds to every 6 ticks
        let text = toml::to_string(&resolved).unwrap();
        assert_eq!(spec(&text), resolved);
    }

    #[test]
    fn bad_values_name_their_key() {
        let e = spec("profile = \"fast\"").build("cc", 0.002).unwrap_err();
        assert_eq!(e.key, "profile");
        assert!(
            e.message.contains("pacc, pacc_upstream, robust"),
            "{}",
            e.message
        );
        let e = spec("[support]\nmargin_m = 0.5")
            .build("cc", 0.002)
            .unwrap_err();
        assert_eq!(e.key, "support.margin_m");
        assert!(e.message.contains("[0, 0.2]"), "{}", e.message);
        let e = spec("[weights]\nattitude_per_rad2 = [1, -1, 0]")
            .build("cc", 0.002)
            .unwrap_err();
        assert_eq!(e.key, "weights.attitude_per_rad2[1]");
        let e = spec("[gait]\nduty_factor = 0.6")
            .build("cc", 0.002)
            .unwrap_err();
        assert_eq!(e.key, "gait.duty_factor");
        let e = spec("[forces]\nmin_normal_n = 300\n")
            .build("cc", 0.002)
            .unwrap_err();
        assert_eq!(e.key, "forces.max_normal_n");
        let e = spec("profile = \"robust\"\n[support]\nmargin_m = 0.03")
            .build("cc", 0.002)
            .unwrap_err();
        assert_eq!(e.key, "support.margin_m");
        assert!(toml::from_str::<ControllerSpec>("[support]\nmode = \"on\"").is_err());
        let e = spec("[mpc]\nbackend = \"osqp\"")
            .build("cc", 0.002)
            .unwrap_err();
        assert_eq!(e.key, "mpc.backend");
        assert!(e.message.contains("clarabel, riccati"), "{}", e.message);
        let unknown = toml::from_str::<ControllerSpec>("[swing]\napex_m = 0.1").unwrap_err();
        assert!(unknown.to_string().contains("apex_m"), "{unknown}");
    }

    #[test]
    fn custom_footfall_offsets() {
        let (c, _) = spec("[gait]\nphase_offsets = [0.5, 0.0, 0.25, 0.75]")
            .build("cc", 0.002)
            .unwrap();
        assert_eq!(c.gait.phase_offsets(), [0.5, 0.0, 0.25, 0.75]);
        assert_eq!(c.gait.min_stance_feet(), 3);
    }
}
