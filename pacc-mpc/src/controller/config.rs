//! The robot's description and the controller's settings, with their validation.

use nalgebra::{Matrix3, Vector3};
use pacc_check::{Allowed, RangeError};
pub use pacc_gait::FootholdCentre;
use pacc_gait::{FootholdParams, GaitParams};

use super::ControllerError;
use crate::arm::{ArmEstimatorConfig, ArmParams};
use crate::leg::{LegParams, SwingConfig};
use crate::mpc::{
    ArmPrediction, MpcConfig, MpcWeights, SrbdParams, SupportConfig, SupportMode, SupportPhases,
};
use crate::GRAVITY_MPS2;

/// Largest [`ArmWrenchConfig::payload_offset_kg`] either way, kg.
pub const MAX_PAYLOAD_OFFSET_KG: f64 = 10.0;

/// Everything the controller needs to know about the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotParams {
    /// Mass of the robot with the arm, without the payload (the payload is seen through the
    /// arm), kg.
    pub mass_kg: f64,
    /// Single-rigid-body inertia about the CoM, trunk frame, kg m^2.
    pub inertia_b_kgm2: Matrix3<f64>,
    /// CoM of the robot with the arm, trunk frame, m.
    pub com_offset_b_m: Vector3<f64>,
    /// Leg geometry and torque limits.
    pub legs: LegParams,
    /// The passive arm; `None` for a robot without one (no payload wrench is estimated).
    pub arm: Option<ArmParams>,
    /// Trunk height above the ground the controller holds, m.
    pub nominal_trunk_height_m: f64,
}

impl RobotParams {
    /// Unitree Aliengo (24.638 kg) with the front passive arm (1.408 kg) of our scene.
    ///
    /// Mass properties computed from the link tables of `docs/robot.md` in the standing pose
    /// (legs at (0, 0.9, -1.8) rad) with the arm at q = 0 (link inertias as listed, the hook
    /// body a point mass):
    ///
    /// - CoM (0.0192, 0.0020, -0.0019) m in the trunk frame (robot alone: (-0.0026, 0.0021,
    ///   -0.0142); the arm moves it 2.2 cm forward).
    /// - Inertia about that CoM [[0.314, 0, -0.143], [0, 1.204, 0], [-0.143, 0, 1.152]] kg m^2
    ///   (robot alone diag (0.233, 0.895, 0.920)). These computed values treat the arm as rigid
    ///   (its joints are soft, so they slightly overstate the pitch and yaw inertia); the
    ///   study's nominal controller's inertia for Aliengo alone is not used
    ///   (`docs/controller.md`, "Values taken from the study's controllers").
    pub fn aliengo_with_arm() -> Self {
        #[rustfmt::skip]
        let inertia_b_kgm2 = Matrix3::new(
            0.3137, 0.0, -0.1428,
            0.0, 1.2037, 0.0,
            -0.1428, 0.0, 1.1516,
        );
        Self {
            mass_kg: 26.046,
            inertia_b_kgm2,
            com_offset_b_m: Vector3::new(0.01919, 0.00203, -0.00195),
            legs: LegParams::aliengo(),
            arm: Some(ArmParams::pacc_default()),
            nominal_trunk_height_m: 0.35,
        }
    }

    /// The single-rigid-body parameters of the MPC.
    pub fn srbd(&self) -> SrbdParams {
        SrbdParams {
            mass_kg: self.mass_kg,
            inertia_b_kgm2: self.inertia_b_kgm2,
        }
    }

    /// Checks every field (mass, inertia, CoM, legs, arm, height).
    pub fn validate(&self) -> Result<(), ControllerError> {
        self.srbd().validate()?;
        self.legs.validate().map_err(ControllerError::Leg)?;
        if let Some(arm) = &self.arm {
            arm.validate().map_err(ControllerError::Arm)?;
        }
        if let Some(&value) = self.com_offset_b_m.iter().find(|v| !v.is_finite()) {
            return Err(ControllerError::InvalidParam(RangeError {
                field: "robot.com_offset_b_m",
                value,
                allowed: "finite",
            }));
        }
        let h = self.nominal_trunk_height_m;
        let max_h = self.legs.thigh_length_m + self.legs.calf_length_m + self.legs.foot_radius_m;
        if !(h > 0.0 && h < max_h) {
            return Err(ControllerError::InvalidParam(RangeError {
                field: "robot.nominal_trunk_height_m",
                value: h,
                allowed: "> 0 and below the stretched leg (thigh + calf + foot radius)",
            }));
        }
        Ok(())
    }
}

pacc_check::settings! {
    /// The arm's force estimate in the MPC (a scenario's `[controller.arm_wrench]` table).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct ArmWrenchConfig {
        keys ArmWrenchConfigPatch {
            /// Give the arm's hook-force estimate to the MPC (and the footholds). Default true;
            /// false turns the controller into a plain SRBD MPC that treats the payload as an
            /// unknown disturbance.
            pub enabled: bool = Allowed::Any("bool");
            /// Low-pass on that estimate, s (0: off). Default 0: the quasi-static estimate is
            /// smooth with noise-free encoders, and every filter delays the force the MPC
            /// compensates; about 0.02 s (an 8 Hz corner, well above the arm's 1-2 Hz modes)
            /// suits noisy encoder rates.
            pub filter_time_constant_s: f64 = Allowed::Closed(0.0, 1.0);
            /// Payload error the controller believes, kg (+: heavier than it is; the run's
            /// true payload is unchanged): the estimated hook force gets this times g more
            /// downward force. Default 0; no effect with `enabled` off.
            // Left out of a written table when unset: scenarios (and the fingerprints of
            // study folders) written before the key existed stay the same.
            pub payload_offset_kg: f64 = Allowed::Closed(-MAX_PAYLOAD_OFFSET_KG, MAX_PAYLOAD_OFFSET_KG),
                serde(skip_serializing_if = "Option::is_none");
        }
    }
}

impl Default for ArmWrenchConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            filter_time_constant_s: 0.0,
            payload_offset_kg: 0.0,
        }
    }
}

pacc_check::settings! {
    /// The integral correction of the MPC's velocity reference (a scenario's
    /// `[controller.velocity_integral]` table). It removes the steady speed shortfall left by
    /// the joints' damping and friction loss, which the SRBD model does not know.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct VelocityIntegralConfig {
        keys VelocityIntegralConfigPatch {
            /// Gain of the integral correction of the velocity reference, 1/s (0: off).
            /// Default 0.3: a 3.3 s time constant, longer than a crawl cycle so that the
            /// within-cycle sway is averaged out.
            pub gain_per_s: f64 = Allowed::Closed(0.0, 10.0);
            /// Its clamp per heading axis, m/s. Default 0.05: half the study's speed, several
            /// times the shortfall the correction removes.
            pub limit_mps: f64 = Allowed::Closed(0.0, 0.5);
        }
    }
}

impl Default for VelocityIntegralConfig {
    fn default() -> Self {
        Self {
            gain_per_s: 0.3,
            limit_mps: 0.05,
        }
    }
}

/// Settings of the [`crate::Controller`].
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// The gait (default: the back-diagonal crawl, [`GaitParams::bdc`]).
    pub gait: GaitParams,
    /// The MPC (horizon, step, weights, constraints, solver settings). Default (`robust`): the
    /// MPC's own defaults ([`MpcConfig::default`]) with three changes:
    ///
    /// - roll weight 3000 instead of 500: only the arm's yaw spring holds the payload's
    ///   sideways swing, and a rolled trunk tips the payload further to the low side;
    /// - the soft support constraint off (`support.mode` [`SupportMode::Off`]): on, it cost some 5 kg
    ///   crawls with the underdamped arm their payload or their speed, while every condition
    ///   walks without it (with [`FootholdCentre::LoadedCom`]);
    /// - solver tolerance 1e-4 instead of 1e-5: the same walking with faster solves.
    ///
    /// The MuJoCo runs behind each: `docs/controller.md`, "Profile `robust`".
    pub mpc: MpcConfig,
    /// Solve the MPC every this many control ticks (and at every lift-off and touchdown, see
    /// [`MpcConfig::solve_on_contact_change`]). Default 10: 50 Hz at the 500 Hz control rate,
    /// inside the 20-100 Hz range common for convex MPC; it walks every study condition as
    /// 100 Hz does, at half the MPC cost (`docs/controller.md`, "Profile `robust`").
    pub mpc_period_ticks: u32,
    /// The swing legs' curves and Cartesian control.
    pub swing: SwingConfig,
    /// Torques are clamped to this fraction of the actuator limits. Default 0.9, the study's
    /// nominal controller's value (`docs/controller.md`).
    pub torque_limit_ratio: f64,
    /// Foothold planner parameters. Default centre [`FootholdCentre::LoadedCom`]: with a
    /// front payload the crawl's support triangles must contain the CoM of robot and payload,
    /// which sits ahead of the trunk's centre (`docs/controller.md`, "Profile `robust`").
    pub footholds: FootholdParams,
    /// The arm's wrench estimator settings.
    pub arm_estimator: ArmEstimatorConfig,
    /// The arm's force estimate in the MPC.
    pub arm_wrench: ArmWrenchConfig,
    /// The integral correction of the velocity reference.
    pub velocity_integral: VelocityIntegralConfig,
    /// Time standing on four feet after construction before the gait may start, s. Default
    /// 0.5: lets the trunk settle at its height before the first lift-off.
    pub stand_time_s: f64,
}

/// Named controller settings.
///
/// - [`ControllerProfile::Pacc`]: the payload-aware collaborative controller of the study, as
///   close as its published settings allow (see [`ControllerConfig::pacc`] and
///   `docs/controller.md`).
/// - [`ControllerProfile::PaccUpstream`]: the same controller with the gait timing and swing
///   height of the lab's upstream code (crawls 0.5 Hz, duty factor 0.8; apex 0.08 m), the
///   `pacc` profile of earlier releases, kept so that studies can compare the two.
/// - [`ControllerProfile::Robust`]: a tuning for robustness across every gait, payload and arm
///   (see [`ControllerConfig::robust`]).
/// - [`ControllerProfile::ArmAware`]: `pacc` with the arm-aware prediction: the MPC predicts
///   the arm's motion and the hook force over its horizon from the arm's linear model
///   ([`crate::mpc::ArmPrediction`]), which the profile needs from its user
///   ([`ControllerConfig::arm_aware`]; the simulation makes it from the scene).
///
/// A profile may set its own crawl timing ([`ControllerProfile::crawl_timing`]); apply it to a
/// gait with [`ControllerProfile::gait`]:
///
/// ```
/// use pacc_gait::GaitParams;
/// use pacc_mpc::ControllerProfile;
/// let bdc = ControllerProfile::Pacc.gait(GaitParams::bdc());
/// assert_eq!((bdc.frequency_hz(), bdc.duty_factor()), (0.4, 0.78));
/// // The trot keeps its own timing; `robust` keeps the table's.
/// assert_eq!(ControllerProfile::Pacc.gait(GaitParams::trot()), GaitParams::trot());
/// assert_eq!(ControllerProfile::Robust.gait(GaitParams::bdc()), GaitParams::bdc());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum ControllerProfile {
    /// The study's controller.
    #[default]
    Pacc,
    /// The study's controller with the upstream gait timing and swing height.
    PaccUpstream,
    /// Robustness tuning (high roll weight, no support constraint, 50 Hz MPC).
    Robust,
    /// The study's controller with the arm-aware prediction.
    ArmAware,
}

impl ControllerProfile {
    /// Every profile, in documentation order.
    pub const ALL: [ControllerProfile; 4] = [
        ControllerProfile::Pacc,
        ControllerProfile::PaccUpstream,
        ControllerProfile::Robust,
        ControllerProfile::ArmAware,
    ];

    /// The name users type (`"pacc"`, `"pacc_upstream"`, `"robust"`, `"arm_aware"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Pacc => "pacc",
            Self::PaccUpstream => "pacc_upstream",
            Self::Robust => "robust",
            Self::ArmAware => "arm_aware",
        }
    }

    /// Whether the profile needs the arm's linear model in
    /// [`crate::mpc::MpcConfig::arm_prediction`] ([`ControllerConfig::arm_aware`]); its
    /// [`ControllerProfile::config`] leaves it `None`, to be filled.
    pub fn needs_arm_prediction(self) -> bool {
        self == Self::ArmAware
    }

    /// The crawl timing the profile sets, (step frequency Hz, duty factor), or `None` to keep
    /// the gait table's (0.5 Hz, 0.8). `pacc`: 0.4 Hz and 0.78, the crawl of the study
    /// author's controller configuration (`docs/controller.md`, "Profile `pacc`").
    pub fn crawl_timing(self) -> Option<(f64, f64)> {
        match self {
            Self::Pacc | Self::ArmAware => Some((0.4, 0.78)),
            Self::PaccUpstream | Self::Robust => None,
        }
    }

    /// `gait` with the profile's crawl timing when it is a crawl (a gait that keeps three
    /// feet down) and the profile sets one; otherwise `gait` unchanged.
    pub fn gait(self, gait: GaitParams) -> GaitParams {
        match self.crawl_timing() {
            Some((frequency_hz, duty_factor)) if gait.min_stance_feet() >= 3 => {
                let timed = gait
                    .clone()
                    .with_frequency_hz(frequency_hz)
                    .and_then(|g| g.with_duty_factor(duty_factor));
                // 0.78 keeps three feet down with lift-offs 0.25 cycle apart; a custom crawl
                // that the timing would break keeps its own.
                timed.unwrap_or(gait)
            }
            _ => gait,
        }
    }

    /// The profile of a name (exact, lower case), or `None`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The profile's settings (the back-diagonal crawl in the profile's timing; for another gait
    /// set `config.gait = profile.gait(GaitParams::...)`, [`ControllerProfile::gait`]).
    /// [`ControllerProfile::ArmAware`]'s are `pacc`'s, its arm model still to be set
    /// ([`ControllerProfile::needs_arm_prediction`]).
    pub fn config(self) -> ControllerConfig {
        match self {
            Self::Pacc | Self::ArmAware => ControllerConfig::pacc(),
            Self::PaccUpstream => ControllerConfig::pacc_upstream(),
            Self::Robust => ControllerConfig::robust(),
        }
    }
}

pacc_check::serde_by_name!(ControllerProfile, "profile");

impl ControllerConfig {
    /// The study's controller ([`ControllerProfile::Pacc`]): the settings published for it,
    /// and the project's choice where they are silent or disagree (each setting and its reason:
    /// `docs/controller.md`, "Profile `pacc`").
    ///
    /// - MPC weights roll/pitch/yaw (1000, 1200, 0) 1/rad^2, angular velocity (20, 20, 600)
    ///   s^2/rad^2, position (0, 0, 1500) 1/m^2, velocity 200 s^2/m^2 per axis, forces 1e-3
    ///   1/N^2 (the collaborative variant's weights).
    /// - Horizon 20 x 0.04 s = 0.8 s, solved at 100 Hz (`mpc_period_ticks = 5` at 500 Hz) and
    ///   at every contact change: the study author's crawl configuration. It sees a whole
    ///   0.55 s crawl swing and the next lift-off; 25 x 0.02 s (0.5 s, kept by
    ///   [`ControllerConfig::pacc_upstream`]) does not, and then a 5 kg cross-diagonal crawl
    ///   with the underdamped arm can fall in its first cycle (`docs/controller.md`).
    /// - Soft support constraint on the dynamic ZMP with the arm's force
    ///   ([`crate::mpc::SupportMode::Dynamic`]), in three-foot phases only, margin 0.02 m (the
    ///   value of the study's own code; 0.03 and 0.04 m also walk every condition:
    ///   `docs/study.md`, "The support margin"), linear slack cost 1000 per metre and step
    ///   (the top of the published 100-1000: the constraint is the point of the profile) plus
    ///   the quadratic 1e3 that keeps the slack problem strictly convex.
    /// - Footholds 0.1 m outboard of the hip joint (+-0.151 m from the trunk axis),
    ///   centred on the CoM of robot and estimated payload.
    /// - Swing apex 0.07 m (0.2 x the 0.35 m hip height, the study author's configuration);
    ///   crawls at 0.4 Hz with duty factor 0.78 ([`ControllerProfile::crawl_timing`], applied
    ///   to any gait by [`ControllerProfile::gait`]; here to the back-diagonal crawl).
    /// - Everything else as [`ControllerConfig::robust`]: Cartesian gains 500 N/m and
    ///   10 N s/m, swing curves ending 0.03 m below the touchdown point, the arm's wrench
    ///   estimate in the MPC unfiltered, the integral velocity correction, solver tolerance
    ///   1e-4.
    pub fn pacc() -> Self {
        let upstream = Self::pacc_upstream();
        Self {
            gait: ControllerProfile::Pacc.gait(GaitParams::bdc()),
            mpc: MpcConfig {
                horizon_steps: 20,
                step_s: 0.04,
                ..upstream.mpc.clone()
            },
            swing: SwingConfig {
                height_m: 0.07,
                ..upstream.swing
            },
            ..upstream
        }
    }

    /// [`ControllerProfile::ArmAware`]: [`ControllerConfig::pacc`] with the arm-aware
    /// prediction of `arm` ([`crate::mpc::MpcConfig::arm_prediction`]): the MPC's state holds
    /// the arm's joints and rates, and the hook force over the horizon follows the planned
    /// trunk motion. Everything else is `pacc`'s.
    ///
    /// ```
    /// use pacc_mpc::mpc::ArmPrediction;
    /// use pacc_mpc::{Controller, ControllerConfig, RobotParams};
    ///
    /// let robot = RobotParams::aliengo_with_arm();
    /// // The arm model from the arm's description and the payload it carries (2 kg).
    /// let arm = ArmPrediction::of_point_masses(robot.arm.as_ref().unwrap(), 2.0).unwrap();
    /// let controller = Controller::new(robot, ControllerConfig::arm_aware(arm)).unwrap();
    /// assert!(controller.config().mpc.arm_prediction.is_some());
    /// ```
    pub fn arm_aware(arm: ArmPrediction) -> Self {
        let mut c = Self::pacc();
        c.mpc.arm_prediction = Some(arm);
        c
    }

    /// [`ControllerProfile::PaccUpstream`]: [`ControllerConfig::pacc`] with the swing apex at
    /// 0.08 m (inside the 0.07-0.09 m of the lab's configurations) and the gait table's crawl
    /// timing (0.5 Hz, duty factor 0.8, the lab's upstream values).
    pub fn pacc_upstream() -> Self {
        let robust = Self::robust();
        let mpc = MpcConfig {
            horizon_steps: 25,
            step_s: 0.02,
            weights: MpcWeights {
                attitude_per_rad2: Vector3::new(1000.0, 1200.0, 0.0),
                angular_velocity_s2_per_rad2: Vector3::new(20.0, 20.0, 600.0),
                ..MpcWeights::default()
            },
            support: SupportConfig {
                mode: SupportMode::Dynamic,
                margin_m: 0.02,
                slack_cost_per_m: 1000.0,
                slack_quadratic_cost_per_m2: 1e3,
                phases: SupportPhases::ThreeFeet,
            },
            ..robust.mpc.clone()
        };
        Self {
            mpc,
            mpc_period_ticks: 5,
            footholds: FootholdParams {
                lateral_offset_m: 0.1,
                ..robust.footholds
            },
            ..robust
        }
    }

    /// A profile's settings adapted to another robot: every value that depends on the robot is
    /// derived from `robot` instead of being Aliengo's.
    ///
    /// - normal-force cap `mpc.forces.max_normal_n` = m g (Aliengo with the arm: 256 N), so that two
    ///   feet can carry the weight in a trot;
    /// - footholds: lateral offset from the legs (the thigh offset for `robust`; scaled by
    ///   0.1 / 0.083 for `pacc`, whose 0.1 m is Aliengo's 0.083 m thigh offset widened),
    ///   foot radius from the legs, velocity-term clip 1.5 x the nominal trunk height;
    /// - swing feed-forward mass: the calf plus half the thigh (most of the thigh's mass sits
    ///   near the hip), or the profile's 0.6 kg when the leg masses are unknown (zero).
    ///
    /// ```
    /// use pacc_mpc::{Controller, ControllerConfig, ControllerProfile, RobotParams};
    /// let mut robot = RobotParams::aliengo_with_arm();
    /// robot.mass_kg = 60.0;
    /// let config = ControllerConfig::for_robot(&robot, ControllerProfile::Robust);
    /// assert!((config.mpc.forces.max_normal_n - 60.0 * 9.81).abs() < 1e-9);
    /// assert!(Controller::new(robot, config).is_ok());
    /// ```
    pub fn for_robot(robot: &RobotParams, profile: ControllerProfile) -> Self {
        let mut c = profile.config();
        let legs = &robot.legs;
        c.mpc.forces.max_normal_n = robot.mass_kg * GRAVITY_MPS2;
        let aliengo_thigh_offset_m = 0.083;
        let widening = c.footholds.lateral_offset_m / aliengo_thigh_offset_m;
        c.footholds.lateral_offset_m = legs.thigh_offset_m * widening;
        c.footholds.foot_radius_m = legs.foot_radius_m;
        c.footholds.velocity_clip_m = 1.5 * robot.nominal_trunk_height_m;
        let [thigh_kg, calf_kg] = legs.thigh_calf_mass_kg;
        if thigh_kg + calf_kg > 0.0 {
            c.swing.feedforward_mass_kg = calf_kg + 0.5 * thigh_kg;
        }
        c
    }

    /// The robustness tuning ([`ControllerProfile::Robust`]); the reason for each value is on
    /// its field, the measurements behind them in `docs/controller.md`, "Profile `robust`".
    pub fn robust() -> Self {
        Self {
            gait: GaitParams::bdc(),
            mpc: {
                let mut mpc = MpcConfig {
                    tolerance: 1e-4,
                    ..MpcConfig::default()
                };
                mpc.support.mode = SupportMode::Off;
                mpc.weights.attitude_per_rad2.x = 3000.0;
                mpc
            },
            mpc_period_ticks: 10,
            swing: SwingConfig::default(),
            torque_limit_ratio: 0.9,
            footholds: FootholdParams {
                centre: FootholdCentre::LoadedCom,
                ..FootholdParams::default()
            },
            arm_estimator: ArmEstimatorConfig::default(),
            arm_wrench: ArmWrenchConfig::default(),
            velocity_integral: VelocityIntegralConfig::default(),
            stand_time_s: 0.5,
        }
    }
}

impl Default for ControllerConfig {
    /// [`ControllerConfig::robust`].
    fn default() -> Self {
        Self::robust()
    }
}

impl ControllerConfig {
    /// Checks the controller's own fields and the MPC configuration (the gait and foothold
    /// parameters are checked when their objects are built).
    pub fn validate(&self) -> Result<(), ControllerError> {
        self.mpc.validate()?;
        let invalid = |field, value, allowed| {
            Err(ControllerError::InvalidParam(RangeError {
                field,
                value,
                allowed,
            }))
        };
        if self.mpc_period_ticks == 0 {
            return invalid("mpc_period_ticks", 0.0, ">= 1");
        }
        self.swing.check_settings()?;
        if !(self.torque_limit_ratio > 0.0 && self.torque_limit_ratio <= 1.0) {
            return invalid("torque_limit_ratio", self.torque_limit_ratio, "(0, 1]");
        }
        self.arm_wrench.check_settings()?;
        self.velocity_integral.check_settings()?;
        self.footholds.check_settings()?;
        if !(self.stand_time_s >= 0.0 && self.stand_time_s.is_finite()) {
            return invalid("stand_time_s", self.stand_time_s, ">= 0 and finite");
        }
        Ok(())
    }
}
