//! Parameters, weights and configuration of the SRBD MPC, with their validation.

use super::arm_prediction::ArmPrediction;
use super::error::{check_range, MpcConfigError};
use nalgebra::Vector3;
use pacc_check::Allowed;

pacc_check::settings! {
    /// Diagonal cost weights of the MPC (a scenario's `[controller.weights]` table). The stage
    /// cost of step k is `sum_j w_j (x_kj - xref_kj)^2 + force * |u_k - u_ref_k|^2`, where
    /// `u_ref_k` shares the weight not carried by the external force equally among the stance
    /// legs (vertical only).
    #[derive(Debug, Clone, PartialEq)]
    pub struct MpcWeights {
        keys MpcWeightsPatch {
            /// CoM position x, y, z (world), 1/m^2.
            pub position_per_m2: Vector3<f64> as [f64; 3] = Allowed::Closed(0.0, 1e6),
                serde(with = "pacc_check::fixed_array");
            /// CoM velocity (world), s^2/m^2.
            pub velocity_s2_per_m2: Vector3<f64> as [f64; 3] = Allowed::Closed(0.0, 1e6),
                serde(with = "pacc_check::fixed_array");
            /// Roll, pitch, yaw, 1/rad^2.
            pub attitude_per_rad2: Vector3<f64> as [f64; 3] = Allowed::Closed(0.0, 1e6),
                serde(with = "pacc_check::fixed_array");
            /// Angular velocity (world), s^2/rad^2.
            pub angular_velocity_s2_per_rad2: Vector3<f64> as [f64; 3] = Allowed::Closed(0.0, 1e6),
                serde(with = "pacc_check::fixed_array");
            /// Ground force deviation from the static share, per component, 1/N^2.
            pub force_per_n2: f64 = Allowed::AboveUpTo(0.0, 1.0);
        }
    }
}

pacc_check::settings! {
    /// Friction and normal-force limits of a stance foot (a scenario's `[controller.forces]`
    /// table).
    #[derive(Debug, Clone, PartialEq)]
    pub struct ForceLimits {
        keys ForceLimitsPatch {
            /// Friction pyramid |f_x|, |f_y| <= mu f_z (inscribed in the friction cone).
            pub friction_coefficient: f64 = Allowed::AboveUpTo(0.0, 2.0);
            /// Smallest normal force of a stance foot, N.
            pub min_normal_n: f64 = Allowed::FromBelow(0.0, 1000.0);
            /// Largest normal force of a stance foot, N (above `min_normal_n`).
            pub max_normal_n: f64 = Allowed::AboveUpTo(0.0, 5000.0);
        }
    }
}

impl Default for ForceLimits {
    /// `friction_coefficient = 0.5`: the nominal controller's value. `min_normal_n = 0`,
    /// `max_normal_n = 256`: the nominal controller's bounds, m g of Aliengo with the arm
    /// (26.046 kg x 9.81 m/s^2); set it to m g of another robot.
    fn default() -> Self {
        Self {
            friction_coefficient: 0.5,
            min_normal_n: 0.0,
            max_normal_n: 256.0,
        }
    }
}

/// Which zero-moment point the soft support constraint keeps inside the support polygon, or
/// none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SupportMode {
    /// No support constraint (no slack variables are created).
    Off,
    /// The static ZMP: the CoM shifted by the external force's moment, as if the body were at
    /// rest (`((c - e)_xy F_z + (e_z - h) F_xy) / (m g - F_z)` added to the CoM xy). Rows on the
    /// predicted CoM of x_k, k = 1..N, against the polygon of step k (x_N: step N - 1).
    #[default]
    Static,
    /// The dynamic ZMP of the single rigid body with the external force, linearised about the
    /// static normal load: `c_xy + ((c - e)_xy F_z + (e_z - h) F_xy - h sum f_xy) / (m g - F_z)`,
    /// h the CoM height above the ground. The horizontal ground forces of step k enter the rows
    /// of step k (k = 0..N-1, with the CoM of x_k; x_0 is the measured state), so the
    /// constraint also shapes the forces applied now. The angular-momentum rate is neglected,
    /// as in the study's ZMP metric.
    Dynamic,
}

impl SupportMode {
    /// Every mode.
    pub const ALL: [SupportMode; 3] = [SupportMode::Off, SupportMode::Static, SupportMode::Dynamic];

    /// The name users type (`off`, `static`, `dynamic`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Off => "off",
            Self::Static => "static",
            Self::Dynamic => "dynamic",
        }
    }
}

impl Default for MpcWeights {
    /// The weights of the study's nominal controller (`docs/controller.md`, "Values taken from
    /// the study's controllers"): position (0, 0, 1500), x and y left free so that the velocity
    /// command is tracked without a position spring; velocity 200 on each axis; roll and pitch
    /// 500, the upper end of its 200-500, because the arm's payload pitches the trunk; yaw 0
    /// (the heading is commanded through the yaw rate); angular rate (20, 20, 50); force 1e-3.
    fn default() -> Self {
        Self {
            attitude_per_rad2: Vector3::new(500.0, 500.0, 0.0),
            position_per_m2: Vector3::new(0.0, 0.0, 1500.0),
            angular_velocity_s2_per_rad2: Vector3::new(20.0, 20.0, 50.0),
            velocity_s2_per_m2: Vector3::new(200.0, 200.0, 200.0),
            force_per_n2: 1e-3,
        }
    }
}

/// In which planned support phases the soft support constraint is active.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SupportPhases {
    /// Steps with exactly three planned contacts (a crawl's swing phases).
    ThreeFeet,
    /// Steps with three or four planned contacts.
    #[default]
    ThreeOrFourFeet,
}

impl SupportPhases {
    /// Both choices.
    pub const ALL: [SupportPhases; 2] = [SupportPhases::ThreeFeet, SupportPhases::ThreeOrFourFeet];

    /// The name users type (`three_feet`, `three_or_four_feet`).
    pub fn name(self) -> &'static str {
        match self {
            Self::ThreeFeet => "three_feet",
            Self::ThreeOrFourFeet => "three_or_four_feet",
        }
    }

    /// Whether a step with `stance_feet` planned contacts is constrained.
    pub fn applies_to(self, stance_feet: usize) -> bool {
        match self {
            Self::ThreeFeet => stance_feet == 3,
            Self::ThreeOrFourFeet => stance_feet >= 3,
        }
    }
}

pacc_check::settings! {
    /// The soft support constraint (a scenario's `[controller.support]` table): with `mode`
    /// other than [`SupportMode::Off`], the zero-moment point `mode` names is kept, in every
    /// step of the phases `phases` chooses, inside the support polygon of the step's planned
    /// contacts shrunk by `margin_m`; violations are paid through nonnegative slacks.
    #[derive(Debug, Clone, PartialEq)]
    pub struct SupportConfig {
        keys SupportConfigPatch {
            /// Soft constraint keeping the ZMP (with the arm's force) inside the support
            /// polygon: off, the static ZMP, or the dynamic ZMP (with the ground forces'
            /// horizontal term).
            pub mode: SupportMode = Allowed::Any("`off`, `static`, `dynamic`");
            /// Distance kept from the polygon's edges, m.
            pub margin_m: f64 = Allowed::Closed(0.0, MAX_SUPPORT_MARGIN_M);
            /// Linear cost of a violation (the step's largest over the polygon's edges), per
            /// metre and step.
            pub slack_cost_per_m: f64 = Allowed::AboveUpTo(0.0, 1e7);
            /// Quadratic cost of a violation, per m^2 and step (keeps the slack problem
            /// strictly convex).
            pub slack_quadratic_cost_per_m2: f64 = Allowed::Closed(0.0, 1e9);
            /// Which planned support phases are constrained.
            pub phases: SupportPhases = Allowed::Any("`three_feet`, `three_or_four_feet`");
        }
    }
}

impl SupportConfig {
    /// The constraint on the ZMP of `mode` with `margin_m`, or off when `margin_m` is `None`;
    /// the slack costs and phases [`SupportConfig::default`]'s.
    pub fn with_margin(mode: SupportMode, margin_m: Option<f64>) -> Self {
        let default = Self::default();
        Self {
            mode: if margin_m.is_some() {
                mode
            } else {
                SupportMode::Off
            },
            margin_m: margin_m.unwrap_or(default.margin_m),
            ..default
        }
    }

    /// The margin when the constraint is on, else `None`.
    pub fn margin_if_on_m(&self) -> Option<f64> {
        (self.mode != SupportMode::Off).then_some(self.margin_m)
    }
}

impl Default for SupportConfig {
    /// The static ZMP in three- and four-foot phases, margin 0.02 m: the lower end of the
    /// nominal controller's 0.02-0.04 m (with a front payload the CoM sits ahead of the
    /// polygon's centre, and a wider margin leaves more to the slack and needs more
    /// iterations). Slack cost 1e4 per metre and step makes a violation of 1 cm cost as much
    /// as a 0.7 m/s velocity error in one step (weight 200), so the slack is only used where
    /// the margin cannot be met without a violent motion; the quadratic 1e3 keeps the slack
    /// strictly convex.
    fn default() -> Self {
        Self {
            mode: SupportMode::Static,
            margin_m: 0.02,
            slack_cost_per_m: 1e4,
            slack_quadratic_cost_per_m2: 1e3,
            phases: SupportPhases::ThreeOrFourFeet,
        }
    }
}

pacc_check::settings! {
    /// Configuration of the MPC. All fields are public; [`MpcConfig::default`] documents the
    /// reason for each default value. The settings (the first six fields) are a scenario's
    /// `[controller.mpc]` table; `weights`, `forces` and `support` are tables of their own.
    #[derive(Debug, Clone, PartialEq)]
    pub struct MpcConfig {
        keys MpcConfigPatch {
            /// Prediction steps.
            pub horizon_steps: usize = Allowed::Closed(1.0, MAX_HORIZON_STEPS as f64);
            /// Duration of one prediction step, s.
            pub step_s: f64 = Allowed::Closed(0.005, 0.2);
            /// Also solve at every lift-off and touchdown (read by the controller, which
            /// decides when the MPC solves).
            pub solve_on_contact_change: bool = Allowed::Any("bool");
            /// QP gap and feasibility tolerance (Clarabel: absolute and relative; Riccati:
            /// relative to the data's scale).
            pub tolerance: f64 = Allowed::Closed(1e-12, 1e-2);
            /// QP iteration limit (reaching it keeps the previous plan, counted; an
            /// almost-solved answer is used when it meets the reduced tolerance).
            pub max_iterations: u32 = Allowed::Closed(1.0, 500.0);
            /// QP solver: the stage-wise Riccati interior point, or Clarabel (the reference);
            /// the same answers (docs/benchmarks.md).
            pub backend: QpBackend = Allowed::Any("`riccati`, `clarabel`");
        }
        /// Cost weights.
        pub weights: MpcWeights,
        /// Friction and normal-force limits of a stance foot.
        pub forces: ForceLimits,
        /// The soft support constraint.
        pub support: SupportConfig,
        /// Optional wall-time limit of one solve \[s\] (> 0); reaching it counts as a failed
        /// solve (previous plan kept). `None`: only `max_iterations` bounds the solve.
        pub time_limit_s: Option<f64>,
        /// Clarabel's Ruiz equilibration. The scaling is computed once in
        /// [`crate::mpc::Mpc::new`] (data updates reuse it).
        pub equilibrate: bool,
        /// Riccati backend: start each solve from the previous solve's answer, shifted to the
        /// new measured state (falls back to the cold start where that point does not fit the
        /// new QP, and repeats a warm solve that does not converge from the cold start).
        /// Clarabel always starts cold.
        pub warm_start: bool,
        /// The arm-aware prediction: with `Some(arm)`, the state grows by the arm's joint
        /// deviations and rates, and the hook force over the horizon is the arm's linear
        /// model's output driven by the planned trunk motion, instead of
        /// [`crate::mpc::MpcInput`]'s `hook_force_w_n` held constant (see
        /// [`crate::mpc::ArmPrediction`]). `None`: the plain single rigid body.
        pub arm_prediction: Option<ArmPrediction>,
    }
}

/// The QP solver of the MPC. Both solve the same QP (same data).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QpBackend {
    /// Clarabel, a general sparse interior-point solver: the reference backend the Riccati
    /// backend is checked against.
    Clarabel,
    /// The stage-wise interior-point solver with a Riccati recursion per iteration (see the
    /// [`crate::mpc`] module documentation). The default: the same answers as Clarabel on
    /// the QPs of MuJoCo episodes (forces within 0.01 N, objectives within 1e-6; tested),
    /// the same closed-loop walking (tested), no allocation per solve, and faster (figures
    /// in docs/benchmarks.md).
    #[default]
    Riccati,
}

impl QpBackend {
    /// Every backend.
    pub const ALL: [QpBackend; 2] = [QpBackend::Clarabel, QpBackend::Riccati];

    /// Lower-case name (`clarabel`, `riccati`).
    pub fn name(&self) -> &'static str {
        match self {
            QpBackend::Clarabel => "clarabel",
            QpBackend::Riccati => "riccati",
        }
    }

    /// The backend called `name` (see [`QpBackend::name`]).
    pub fn from_name(name: &str) -> Result<Self, MpcConfigError> {
        Self::ALL
            .into_iter()
            .find(|b| b.name() == name)
            .ok_or_else(|| {
                MpcConfigError::SolverSetup(format!(
                    "backend = \"{name}\" is not a QP backend (allowed: clarabel, riccati)"
                ))
            })
    }
}

pacc_check::serde_by_name!(QpBackend, "backend");
pacc_check::serde_by_name!(SupportPhases, "support phases");
pacc_check::serde_by_name!(SupportMode, "support mode");
pacc_check::any_setting_value!(QpBackend, SupportPhases, SupportMode);

impl Default for MpcConfig {
    /// Defaults for a crawl at 0.1 m/s with a payload on the arm. The values taken from the
    /// study's nominal controller are listed in `docs/controller.md` ("Values taken from the
    /// study's controllers"); the solve-time measurements behind the others, with the command
    /// that reproduces them, in `docs/benchmarks.md` ("The MPC's defaults").
    ///
    /// - `horizon_steps = 10`, `step_s = 0.05`: 0.5 s, one full crawl swing (0.4-0.49 s at
    ///   0.45-0.5 Hz, duty 0.78-0.8) plus the four-foot phase before it; finer steps over the
    ///   same time cost more per solve for the same closed-loop crawl.
    /// - `solve_on_contact_change = true`: otherwise a new stance leg carries no force for up
    ///   to one MPC period.
    /// - `weights`, `forces`, `support`: see [`MpcWeights::default`],
    ///   [`ForceLimits::default`], [`SupportConfig::default`].
    /// - `max_iterations = 40`: several times the iterations a crawl needs (median 9), while
    ///   bounding the worst case to a few milliseconds.
    /// - `time_limit_s = None`: the iteration limit already bounds the solve; an embedding
    ///   with a hard deadline can set it.
    /// - `tolerance = 1e-5`: the forces are within 0.01 N of a 1e-9 solve (tested); tighter
    ///   tolerances add iterations.
    /// - `equilibrate = true`: Ruiz scaling saves iterations.
    /// - `backend`: see [`QpBackend::default`].
    /// - `warm_start = true`: 2-3 times fewer iterations on the recorded crawls
    ///   (docs/benchmarks.md, "Warm start and the swing legs' forces").
    fn default() -> Self {
        Self {
            horizon_steps: 10,
            step_s: 0.05,
            solve_on_contact_change: true,
            tolerance: 1e-5,
            max_iterations: 40,
            backend: QpBackend::default(),
            weights: MpcWeights::default(),
            forces: ForceLimits::default(),
            support: SupportConfig::default(),
            time_limit_s: None,
            equilibrate: true,
            warm_start: true,
            arm_prediction: None,
        }
    }
}

impl MpcConfig {
    /// Horizon length \[s\].
    pub fn horizon_s(&self) -> f64 {
        self.horizon_steps as f64 * self.step_s
    }

    /// Every setting against its allowed values, and the rules between them.
    pub(crate) fn validate(&self) -> Result<(), MpcConfigError> {
        self.check_settings()?;
        self.weights.check_settings()?;
        self.forces.check_settings()?;
        self.support.check_settings()?;
        let f_min = self.forces.min_normal_n;
        check_range(
            "forces.max_normal_n",
            self.forces.max_normal_n,
            "> forces.min_normal_n",
            |v| v > f_min,
        )?;
        if let Some(limit) = self.time_limit_s {
            check_range("time_limit_s", limit, "> 0", |v| v > 0.0)?;
        }
        if let Some(arm) = &self.arm_prediction {
            arm.validate()?;
        }
        Ok(())
    }
}

/// Longest accepted horizon (a guard against accidental huge allocations).
pub const MAX_HORIZON_STEPS: usize = 200;

/// Largest support margin, m: beyond it the margin-shrunk polygon of a three-foot support of a
/// robot of Aliengo's size (feet about 0.27 m apart sideways) is empty.
pub const MAX_SUPPORT_MARGIN_M: f64 = 0.2;
