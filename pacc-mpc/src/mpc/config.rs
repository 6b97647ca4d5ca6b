//! Parameters, weights and configuration of the SRBD MPC, with their validation.

use super::arm_prediction::ArmPrediction;
use super::error::{check_range, MpcConfigError};
use nalgebra::Vector3;
use pacc_check::RangeError;

/// Diagonal cost weights of the MPC. The stage cost of step k is
/// `sum_j w_j (x_kj - xref_kj)^2 + force * |u_k - u_ref_k|^2`, where `u_ref_k` shares the
/// weight not carried by the external force equally among the stance legs (vertical only).
#[derive(Debug, Clone, PartialEq)]
pub struct MpcWeights {
    /// Roll, pitch, yaw error \[1/rad^2\].
    pub attitude_per_rad2: Vector3<f64>,
    /// CoM position error, world x, y, z \[1/m^2\].
    pub position_per_m2: Vector3<f64>,
    /// Angular velocity error, world frame \[s^2/rad^2\].
    pub angular_velocity_s2_per_rad2: Vector3<f64>,
    /// CoM velocity error, world frame \[s^2/m^2\].
    pub velocity_s2_per_m2: Vector3<f64>,
    /// Ground reaction force deviation from the static share, per component \[1/N^2\].
    pub force_per_n2: f64,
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

/// Which zero-moment point the soft support constraint keeps inside the support polygon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SupportZmp {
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

/// Configuration of the MPC. All fields are public; [`MpcConfig::default`] documents the
/// reason for each default value.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcConfig {
    /// Number of prediction steps N (1..=200).
    pub horizon_steps: usize,
    /// Duration of one prediction step \[s\].
    pub step_s: f64,
    /// Friction coefficient of the (inner) friction pyramid, |f_x|, |f_y| <= mu f_z.
    pub friction_coefficient: f64,
    /// Minimum normal force of a stance leg \[N\] (>= 0).
    pub min_normal_n: f64,
    /// Maximum normal force of a stance leg \[N\] (> f_min_n).
    pub max_normal_n: f64,
    /// Cost weights.
    pub weights: MpcWeights,
    /// Soft support constraint: when `Some(margin)`, the zero-moment point chosen by
    /// `support_zmp` is kept, in every step of the phases chosen by `support_phases`, inside the
    /// support polygon of the step's planned contacts shrunk by `margin` \[m\]; violations are
    /// paid through nonnegative slacks. `None` disables it (no slack variables are created).
    pub support_margin_m: Option<f64>,
    /// Linear cost of the support slack of one step (its largest violation over the polygon's
    /// edges) \[1/m\] (> 0 when the support constraint is enabled).
    pub support_slack_cost_per_m: f64,
    /// Quadratic cost of a support slack \[1/m^2\] (>= 0), keeps the slack problem strictly convex.
    pub support_slack_quadratic_cost_per_m2: f64,
    /// Which ZMP the support constraint keeps inside (see [`SupportZmp`]).
    pub support_zmp: SupportZmp,
    /// Which support phases are constrained (see [`SupportPhases`]).
    pub support_phases: SupportPhases,
    /// Iteration limit of the QP backend (>= 1). Reaching it counts as a failed solve (an
    /// almost-solved one when the reduced tolerance is met).
    pub max_iterations: u32,
    /// Optional wall-time limit of one solve \[s\] (> 0); reaching it counts as a failed solve
    /// (previous plan kept). `None`: only `max_iter` bounds the solve.
    pub time_limit_s: Option<f64>,
    /// Gap and feasibility tolerance of the QP backend, in (0, 1e-2] (Clarabel: absolute and
    /// relative; Riccati: relative to the data's scale, see `riccati.rs`).
    pub tolerance: f64,
    /// Clarabel's Ruiz equilibration. The scaling is computed once in [`crate::mpc::Mpc::new`]
    /// (data updates reuse it).
    pub equilibrate: bool,
    /// The QP solver. `max_iter`, `time_limit_s` and `tol` apply to either.
    pub backend: QpBackend,
    /// Riccati backend: start each solve from the previous solve's answer, shifted to the new
    /// measured state (falls back to the cold start where that point does not fit the new QP,
    /// and repeats a warm solve that does not converge from the cold start). Clarabel always
    /// starts cold.
    pub warm_start: bool,
    /// The arm-aware prediction: with `Some(arm)`, the state grows by the arm's joint
    /// deviations and rates, and the hook force over the horizon is the arm's linear model's
    /// output driven by the planned trunk motion, instead of [`crate::mpc::MpcInput`]'s
    /// `hook_force_w_n` held constant (see [`crate::mpc::ArmPrediction`]). `None`: the plain
    /// single rigid body.
    pub arm_prediction: Option<ArmPrediction>,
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

crate::names::serde_by_name!(QpBackend, "backend");
crate::names::serde_by_name!(SupportPhases, "support phases");

impl Default for MpcConfig {
    /// Defaults for a crawl at 0.1 m/s with a payload on the arm. The values taken from the
    /// study's nominal controller are listed in `docs/controller.md` ("Values taken from the
    /// study's controllers"); the solve-time measurements behind the others, with the command
    /// that reproduces them, in `docs/benchmarks.md` ("The MPC's defaults").
    ///
    /// - `horizon_steps = 10`, `dt_s = 0.05`: 0.5 s, one full crawl swing (0.4-0.49 s at
    ///   0.45-0.5 Hz, duty 0.78-0.8) plus the four-foot phase before it; finer steps over the
    ///   same time cost more per solve for the same closed-loop crawl.
    /// - `mu = 0.5`: the nominal controller's value; the pyramid is inscribed in the friction
    ///   cone.
    /// - `f_min_n = 0`, `f_max_n = 256`: the nominal controller's bounds, f_max = m g of Aliengo
    ///   with the arm (26.046 kg x 9.81 m/s^2). Set `f_max_n` to m g of another robot.
    /// - `weights`: see [`MpcWeights::default`].
    /// - `support_margin_m = Some(0.02)`: the lower end of the nominal controller's 0.02-0.04 m;
    ///   with a front payload the CoM sits ahead of the polygon's centre, and a wider margin
    ///   leaves more to the slack and needs more iterations. `support_slack_cost_per_m = 1e4` per
    ///   metre and step makes a violation of 1 cm cost as much as a 0.7 m/s velocity error in
    ///   one step (weight 200), so the slack is only used where the margin cannot be met
    ///   without a violent motion; `support_slack_quadratic_cost_per_m2 = 1e3` keeps the slack
    ///   strictly convex.
    /// - `max_iter = 40`: several times the iterations a crawl needs (median 9), while bounding
    ///   the worst case to a few milliseconds.
    /// - `time_limit_s = None`: the iteration limit already bounds the solve; an embedding
    ///   with a hard deadline can set it.
    /// - `tol = 1e-5`: the forces are within 0.01 N of a 1e-9 solve (tested); tighter
    ///   tolerances add iterations.
    /// - `equilibrate = true`: Ruiz scaling saves iterations.
    /// - `backend`: see [`QpBackend::default`].
    /// - `warm_start = true`: 2-3 times fewer iterations on the recorded crawls
    ///   (docs/benchmarks.md, "Warm start and the swing legs' forces").
    fn default() -> Self {
        Self {
            horizon_steps: 10,
            step_s: 0.05,
            friction_coefficient: 0.5,
            min_normal_n: 0.0,
            max_normal_n: 256.0,
            weights: MpcWeights::default(),
            support_margin_m: Some(0.02),
            support_slack_cost_per_m: 1e4,
            support_slack_quadratic_cost_per_m2: 1e3,
            support_zmp: SupportZmp::Static,
            support_phases: SupportPhases::ThreeOrFourFeet,
            max_iterations: 40,
            time_limit_s: None,
            tolerance: 1e-5,
            equilibrate: true,
            backend: QpBackend::default(),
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

    pub(crate) fn validate(&self) -> Result<(), MpcConfigError> {
        if self.horizon_steps == 0 || self.horizon_steps > MAX_HORIZON_STEPS {
            return Err(MpcConfigError::OutOfRange(RangeError {
                field: "horizon_steps",
                value: self.horizon_steps as f64,
                allowed: "1..=200 (MAX_HORIZON_STEPS)",
            }));
        }
        check_range("step_s", self.step_s, "> 0 and <= 1", |v| {
            v > 0.0 && v <= 1.0
        })?;
        check_range(
            "friction_coefficient",
            self.friction_coefficient,
            "> 0",
            |v| v > 0.0,
        )?;
        check_range("min_normal_n", self.min_normal_n, ">= 0", |v| v >= 0.0)?;
        let f_min = self.min_normal_n;
        check_range("max_normal_n", self.max_normal_n, "> min_normal_n", |v| {
            v > f_min
        })?;
        let w = &self.weights;
        for (field, v) in [
            ("weights.attitude_per_rad2", &w.attitude_per_rad2),
            ("weights.position_per_m2", &w.position_per_m2),
            (
                "weights.angular_velocity_s2_per_rad2",
                &w.angular_velocity_s2_per_rad2,
            ),
            ("weights.velocity_s2_per_m2", &w.velocity_s2_per_m2),
        ] {
            for x in v.iter() {
                check_range(field, *x, ">= 0", |x| x >= 0.0)?;
            }
        }
        check_range("weights.force_per_n2", w.force_per_n2, "> 0", |v| v > 0.0)?;
        if let Some(margin) = self.support_margin_m {
            check_range("support_margin_m", margin, "0..=0.2", |v| {
                (0.0..=MAX_SUPPORT_MARGIN_M).contains(&v)
            })?;
            check_range(
                "support_slack_cost_per_m",
                self.support_slack_cost_per_m,
                "> 0",
                |v| v > 0.0,
            )?;
            check_range(
                "support_slack_quadratic_cost_per_m2",
                self.support_slack_quadratic_cost_per_m2,
                ">= 0",
                |v| v >= 0.0,
            )?;
        }
        if self.max_iterations == 0 {
            return Err(MpcConfigError::OutOfRange(RangeError {
                field: "max_iterations",
                value: 0.0,
                allowed: ">= 1",
            }));
        }
        if let Some(limit) = self.time_limit_s {
            check_range("time_limit_s", limit, "> 0", |v| v > 0.0)?;
        }
        check_range("tolerance", self.tolerance, "> 0 and <= 1e-2", |v| {
            v > 0.0 && v <= 1e-2
        })?;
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
