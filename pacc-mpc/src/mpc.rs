//! Single-rigid-body (SRBD) convex MPC of the ground reaction forces, with the passive arm's
//! end-effector wrench as a known external force and moment.
//!
//! # Model
//! The convex MPC of Di Carlo et al., "Dynamic Locomotion in the MIT Cheetah 3 Through Convex
//! Model-Predictive Control" (IROS 2018): one rigid body with the robot's mass and a
//! constant inertia, linearised about the reference yaw of each step, state (roll, pitch,
//! yaw, CoM position, angular velocity, CoM velocity), inputs the four legs' ground reaction
//! forces (world frame, acting on the robot). The external force `f_e` at the hook and its
//! moment `(p_e - c) x f_e + tau_ext` about the CoM enter the linear and angular dynamics and
//! are held constant over the horizon. The discretisation is exact for piecewise-constant
//! forces (the system matrix is nilpotent); the gyroscopic term `w x I w` is dropped; the
//! constant gravity state of Di Carlo et al.'s formulation is carried as the affine term of the
//! dynamics.
//! Linearisation points of step k (t_k = k dt): yaw `rpy_ref.z + yaw_rate_ref t_k`, moment
//! arms `foot_pos_w_m[k][i] - (com_pos_w_m + t_k (v_ref_x, v_ref_y, 0))`. The z reference is
//! the mean height of the feet in contact at step 0 plus `com_height_ref_m`.
//! Since the states are free variables and the support constraint is soft, the QP is
//! always feasible: failures can only be iteration limits or numerical trouble.
//!
//! # QP
//! Sparse form (states are variables, the dynamics are equality rows), solved by the backend
//! of [`MpcConfig::backend`]: the stage-wise interior point with a Riccati recursion (default,
//! module `riccati`: it reads the stage structure from the same P, q, A, b, and starts each
//! solve from the previous answer advanced to the new measured state,
//! [`MpcConfig::warm_start`]) or Clarabel (the reference backend the other is checked
//! against). [`Mpc::compare_backends`] solves one QP
//! with both; figures and the commands that reproduce them are in `docs/benchmarks.md`.
//! Per stance leg and step: the friction pyramid `|f_x|, |f_y| <= mu f_z` and
//! `f_min <= f_z <= f_max`; a swing leg's force rows are disabled and its dynamics columns
//! zeroed, so its force is decoupled and reported as exactly zero. The sparsity pattern is
//! built once in [`Mpc::new`] (all legs' variables are always present); each solve only
//! rewrites the values of q, A and b (P is constant), with presolve off so that Clarabel
//! accepts data updates without re-allocating.
//!
//! The force cost penalises the deviation from the static share `u_ref`: the weight minus the
//! external force's vertical component, split equally over the stance legs (vertical only).
//! Penalising |u|^2 instead biases the solution towards smaller forces: the body would
//! sag slightly, as the force cost's gradient trades against a small height error.
//!
//! Optional soft support constraint ([`MpcConfig::support`]), here in its default form
//! ([`SupportMode::Static`], [`SupportPhases::ThreeOrFourFeet`]; the dynamic ZMP and the
//! three-feet-only phases are described on those types): for each predicted
//! state x_k (k = 1..N) whose step (k, or N-1 for x_N) has three or four planned contacts,
//! the static ZMP (the CoM xy shifted by the external force's moment,
//! `((c - e)_xy F_z + (e_z - h) F_xy) / (m g - F_z)`, held over the horizon: a front payload
//! moves it forward) is kept inside the convex hull of those feet shrunk by the margin, up to one
//! nonnegative slack per step (the largest violation over the edges) penalised linearly
//! (exact penalty) and slightly quadratically.
//! With fewer feet, the rows are disabled (pattern unchanged).
//!
//! # Failures
//! Solver trouble (iteration limit, infeasibility, numerical error, non-finite result) never
//! panics: the previous plan is shifted by one step, the forces of legs now planned in swing
//! are zeroed, the status is [`SolveStatus::Failed`] and the failure is counted in
//! [`MpcStats`]. Before the first successful solve the "previous plan" is the static share of
//! m g over four legs. Non-finite input is rejected with [`MpcInputError`].
//!
//! # Speed
//! Solve times of both backends, the cost of each setting and where the time goes, with the
//! commands that reproduce them (`cargo run --release -p pacc-mpc --example solve_stats`):
//! `docs/benchmarks.md`.

mod arm_prediction;
mod config;
mod error;
mod model;
mod qp;
mod riccati;
mod support;

pub use arm_prediction::ArmPrediction;
pub use config::{
    ForceLimits, ForceLimitsPatch, MpcConfig, MpcConfigPatch, MpcWeights, MpcWeightsPatch,
    QpBackend, SupportConfig, SupportConfigPatch, SupportMode, SupportPhases, MAX_HORIZON_STEPS,
    MAX_SUPPORT_MARGIN_M,
};
pub use error::{MpcConfigError, MpcInputError};
pub use model::{SrbdParams, SrbdState, GRAVITY_MPS2, NU, NX};

use arm_prediction::{ArmCoupling, ArmStep, ARM_DQ, ARM_Q, NXA};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use model::{ExtWrench, StepModel, ANGVEL, POS, RPY, VEL};
use nalgebra::{Matrix2x3, Matrix3, Vector2, Vector3};
use pacc_check::RangeError;
use qp::{ArmZmp, CostWeights, Layout, PatternRecorder, RowData, ValueWriter};
use riccati::{CscView, RiccatiSettings, RiccatiSolver, RiccatiStatus, Start, VarRole, WarmPoint};
use std::time::Instant;
use support::SupportPolygon;

/// Clarabel's iterative refinement of the KKT solves. Off: the static regularisation error it
/// corrects (1e-8) is far below the solver tolerance, and it costs a large share of the solve
/// time for the same iteration counts (docs/benchmarks.md, "The MPC's defaults").
const ITERATIVE_REFINEMENT: bool = false;

/// Everything the MPC needs for one solve. All vectors are in the world frame.
#[derive(Debug, Clone, Copy)]
pub struct MpcInput<'a> {
    /// CoM position \[m\].
    pub com_pos_w_m: Vector3<f64>,
    /// CoM velocity \[m/s\].
    pub com_vel_w_mps: Vector3<f64>,
    /// Roll, pitch, yaw (ZYX) of the trunk \[rad\].
    pub rpy_rad: Vector3<f64>,
    /// Angular velocity of the trunk \[rad/s\].
    pub angvel_w_radps: Vector3<f64>,
    /// Desired CoM velocity \[m/s\] (z usually 0).
    pub com_vel_ref_w_mps: Vector3<f64>,
    /// Desired yaw rate \[rad/s\].
    pub yaw_rate_ref_radps: f64,
    /// Desired CoM height above the ground \[m\]; the ground height is the mean height of the
    /// feet in contact at step 0 (of all feet if none is).
    pub com_height_ref_m: f64,
    /// Desired roll, pitch, yaw \[rad\] at step 0; the yaw reference advances with
    /// `yaw_rate_ref_radps` over the horizon, and the model is linearised about it.
    pub rpy_ref_rad: Vector3<f64>,
    /// Planned contact of each leg (FL, FR, RL, RR) during step k; at least `horizon_steps`
    /// rows (extra rows are ignored).
    pub contact_plan: &'a [[bool; 4]],
    /// Planned foot ground point of each leg during step k \[m\] (stance feet: current position;
    /// swing feet: planned touchdown); at least `horizon_steps` rows.
    pub foot_pos_w_m: &'a [[Vector3<f64>; 4]],
    /// External force acting on the robot at `hook_pos_w_m` \[N\] (the arm's hook force).
    pub hook_force_w_n: Vector3<f64>,
    /// Point of application of `hook_force_w_n` \[m\].
    pub hook_pos_w_m: Vector3<f64>,
    /// Additional pure external moment \[N m\] (usually zero).
    pub ext_torque_w_nm: Vector3<f64>,
    /// The arm's joint angles \[rad\] (joints 1-3); read by the arm-aware prediction only
    /// ([`MpcConfig::arm_prediction`]).
    pub arm_q_rad: [f64; 3],
    /// The arm's joint rates \[rad/s\]; read by the arm-aware prediction only.
    pub arm_dq_radps: [f64; 3],
}

/// Outcome of one solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStatus {
    /// Solved to the configured tolerance.
    Solved,
    /// Stopped early (iteration limit, numerical trouble) at a point that meets the backend's
    /// reduced tolerance (Clarabel's; the Riccati backend uses the same 5e-5); the plan is used.
    AlmostSolved,
    /// The solver failed (reason given); the previous plan, shifted by one step, is kept.
    Failed(&'static str),
}

impl SolveStatus {
    /// Whether the plan comes from this solve.
    pub fn is_ok(&self) -> bool {
        !matches!(self, Self::Failed(_))
    }
}

/// The MPC's plan after a solve.
#[derive(Debug, Clone)]
pub struct MpcSolution {
    /// Ground reaction forces on the robot to apply now (step 0), world frame \[N\]; exactly
    /// zero for legs in swing.
    pub grf_w_n: [Vector3<f64>; 4],
    /// Outcome of the solve.
    pub status: SolveStatus,
    /// Iterations of the QP backend in this solve.
    pub iterations: u32,
    /// Wall time of [`Mpc::solve`] (data update and solver) \[s\].
    pub solve_time_s: f64,
    /// Time spent in the QP backend (data hand-over, factorisations and iterations) \[s\]; the
    /// rest of `solve_time_s` is the data update.
    pub solver_time_s: f64,
    /// Largest support-constraint slack of the plan \[m\] (0 when disabled or satisfied).
    pub support_slack_max_m: f64,
    force_plan_w: Vec<[Vector3<f64>; 4]>,
    predicted: Vec<SrbdState>,
    hook_force_plan_w: Vec<Vector3<f64>>,
    arm_plan_rad: Vec<[f64; 3]>,
}

impl MpcSolution {
    /// The hook force on the robot the plan assumes during steps 0..N, world frame \[N\]:
    /// the input's force held constant, or with the arm-aware prediction the arm model's
    /// output at the start of each step.
    pub fn hook_force_plan_w_n(&self) -> &[Vector3<f64>] {
        &self.hook_force_plan_w
    }

    /// The arm's predicted joint angles at x_0..x_N \[rad\] (the arm-aware prediction; empty
    /// without it).
    pub fn arm_plan_rad(&self) -> &[[f64; 3]] {
        &self.arm_plan_rad
    }

    /// Planned forces of steps 0..N, world frame \[N\].
    pub fn force_plan_w(&self) -> &[[Vector3<f64>; 4]] {
        &self.force_plan_w
    }

    /// Predicted states x_0..x_N (x_0 is the measured state of the solve).
    pub fn predicted_states(&self) -> &[SrbdState] {
        &self.predicted
    }
}

/// Running statistics of the MPC.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MpcStats {
    /// Calls of [`Mpc::solve`] that reached the solver.
    pub solves: u64,
    /// Solves with status [`SolveStatus::Failed`].
    pub failures: u64,
    /// Failures since the last successful solve.
    pub consecutive_failures: u64,
    /// Wall time of the last solve \[s\].
    pub last_solve_time_s: f64,
    /// Longest solve so far \[s\].
    pub max_solve_time_s: f64,
    /// Sum of all solve times \[s\] (mean = total / solves).
    pub total_solve_time_s: f64,
    /// Iterations of the last solve.
    pub last_iterations: u32,
    /// Solves of the Riccati backend that started from the previous answer
    /// ([`MpcConfig::warm_start`]) and converged from it.
    pub warm_starts: u64,
    /// Warm solves that did not converge and were repeated from the cold start.
    pub warm_retries: u64,
}

/// A read-only view of the MPC's current QP, exactly as it is handed to the backends
/// (Clarabel's form), from [`Mpc::qp_data`]:
///
/// ```text
/// minimise   1/2 z' P z + q' z
/// subject to A z + s = b,   s in K = {0}^n_eq x R+^n_ineq
/// ```
///
/// i.e. the first `n_eq` rows of A are equalities (`A z = b`, the dynamics) and the remaining
/// `n_ineq` rows are inequalities (`A z <= b`: friction pyramid, force bounds, support rows
/// and slack signs). Both matrices are in compressed sparse column (CSC) form with 0-based
/// indices: column `j` holds the entries `nzval[colptr[j]..colptr[j + 1]]` at rows
/// `rowval[colptr[j]..colptr[j + 1]]`, rows sorted within a column. P is given by its upper
/// triangle only (row <= column) and is constant for an `Mpc`; A keeps its structural
/// non-zeros even where a value is 0 in this solve (a swing leg's force columns, disabled
/// rows), so the pattern is the same for every solve.
///
/// Columns: the states x_1..x_N (`NX` = 12 each: roll, pitch, yaw, CoM position, angular
/// velocity, CoM velocity; with [`MpcConfig::arm_prediction`] 18, the arm's three joint
/// deviations and rates after them), then the forces u_0..u_{N-1} (`NU` = 12 each: FL, FR, RL, RR, x y
/// z), then, with the support constraint on, one slack per state x_1..x_N. `N` is
/// [`QpData::horizon_steps`].
///
/// The objective omits the constant of the tracking cost (the value the backends report).
/// Before the first [`Mpc::solve`] the data are the nominal set-up data; after a solve they
/// are that solve's (also when the solve failed).
///
/// The example `solve_stats --dump DIR` writes these fields, one QP per JSON line (keys `n`,
/// `m`, `n_eq`, `n_ineq`, `P` and `A` as `{colptr, rowval, nzval}`, `q`, `b`), for the
/// comparison with public solvers in `docs/benchmarks.md` ("Against the public solvers").
///
/// ```
/// use pacc_mpc::mpc::{Mpc, MpcConfig, SrbdParams};
///
/// let mpc = Mpc::new(SrbdParams::aliengo_with_arm(), MpcConfig::default()).unwrap();
/// let qp = mpc.qp_data();
/// assert_eq!(qp.n_eq + qp.n_ineq, qp.m);
/// assert_eq!(qp.p_colptr.len(), qp.n + 1);
/// assert_eq!(qp.a_colptr.len(), qp.n + 1);
/// assert_eq!((qp.q.len(), qp.b.len()), (qp.n, qp.m));
/// assert_eq!(qp.n_eq, 12 * qp.horizon_steps);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct QpData<'a> {
    /// Horizon steps N.
    pub horizon_steps: usize,
    /// Number of variables (columns).
    pub n: usize,
    /// Number of constraint rows, `n_eq + n_ineq`.
    pub m: usize,
    /// Equality rows (zero cone), the first rows of A.
    pub n_eq: usize,
    /// Inequality rows (nonnegative cone), after the equality rows.
    pub n_ineq: usize,
    /// P (upper triangle, CSC): column pointers (`n + 1`).
    pub p_colptr: &'a [usize],
    /// P: row indices.
    pub p_rowval: &'a [usize],
    /// P: values.
    pub p_nzval: &'a [f64],
    /// Linear cost (`n`).
    pub q: &'a [f64],
    /// A (CSC): column pointers (`n + 1`).
    pub a_colptr: &'a [usize],
    /// A: row indices.
    pub a_rowval: &'a [usize],
    /// A: values.
    pub a_nzval: &'a [f64],
    /// Right-hand side (`m`).
    pub b: &'a [f64],
}

/// The SRBD MPC: set up once, then [`Mpc::solve`] per MPC tick without allocation.
///
/// ```
/// use nalgebra::Vector3;
/// use pacc_mpc::mpc::{Mpc, MpcConfig, MpcInput, SrbdParams, SupportMode, GRAVITY_MPS2};
///
/// let srbd = SrbdParams::aliengo_with_arm();
/// let mass = srbd.mass_kg;
/// let mut config = MpcConfig::default();
/// config.support.mode = SupportMode::Off;
/// let n = config.horizon_steps;
/// let mut mpc = Mpc::new(srbd, config).unwrap();
///
/// let feet = [
///     Vector3::new(0.2399, 0.134, 0.0),
///     Vector3::new(0.2399, -0.134, 0.0),
///     Vector3::new(-0.2399, 0.134, 0.0),
///     Vector3::new(-0.2399, -0.134, 0.0),
/// ];
/// let contact_plan = vec![[true; 4]; n];
/// let foot_pos_w_m = vec![feet; n];
/// let input = MpcInput {
///     com_pos_w_m: Vector3::new(0.0, 0.0, 0.35),
///     com_vel_w_mps: Vector3::zeros(),
///     rpy_rad: Vector3::zeros(),
///     angvel_w_radps: Vector3::zeros(),
///     com_vel_ref_w_mps: Vector3::zeros(),
///     yaw_rate_ref_radps: 0.0,
///     com_height_ref_m: 0.35,
///     rpy_ref_rad: Vector3::zeros(),
///     contact_plan: &contact_plan,
///     foot_pos_w_m: &foot_pos_w_m,
///     hook_force_w_n: Vector3::zeros(),
///     hook_pos_w_m: Vector3::zeros(),
///     ext_torque_w_nm: Vector3::zeros(),
///     arm_q_rad: [0.0; 3],
///     arm_dq_radps: [0.0; 3],
/// };
/// let solution = mpc.solve(&input).unwrap();
/// assert!(solution.status.is_ok());
/// let fz_sum: f64 = solution.grf_w_n.iter().map(|f| f.z).sum();
/// assert!((fz_sum - mass * GRAVITY_MPS2).abs() < 0.01 * mass * GRAVITY_MPS2);
/// ```
pub struct Mpc {
    srbd: SrbdParams,
    inertia_inv_b: Matrix3<f64>,
    config: MpcConfig,
    layout: Layout,
    limits: ForceLimits,
    weights: CostWeights,
    solver: DefaultSolver<f64>,
    riccati: RiccatiSolver,
    /// The constant P (upper triangle), for objective values.
    p: CscMatrix<f64>,
    /// The variables of the last solve (either backend).
    z: Vec<f64>,
    /// Column pointers and row indices of A (CSC), for residuals.
    a_colptr: Vec<usize>,
    a_rowval: Vec<usize>,
    a_nzval: Vec<f64>,
    a_slot: Vec<usize>,
    a_coords: Vec<(usize, usize)>,
    q: Vec<f64>,
    b: Vec<f64>,
    steps: Vec<StepModel>,
    support: Vec<SupportPolygon>,
    zmp_force_gain_m_per_n: f64,
    x_ref: Vec<[f64; NX]>,
    u_ref_z: Vec<[f64; 4]>,
    /// The arm-aware prediction's coupling, its step models and support-group ZMP maps
    /// (empty without it).
    arm: Option<ArmCoupling>,
    arm_steps: Vec<ArmStep>,
    arm_zmp: Vec<ArmZmp>,
    /// The measured state of the current QP (the first `layout.nx()` entries used).
    x0: [f64; NXA],
    /// The hook force of the current QP's plain model, world frame \[N\].
    hook_force_w_n: Vector3<f64>,
    /// The warm start: the last successful Riccati solve's variables, slacks and duals (QP
    /// order; NaN for rows that were not live) and measured state, and the point shifted from
    /// them for the current QP.
    warm: WarmStart,
    solution: MpcSolution,
    stats: MpcStats,
}

/// Buffers of the Riccati backend's warm start (sized at set-up).
#[derive(Debug, Clone)]
struct WarmStart {
    prev_valid: bool,
    prev_x0: [f64; NXA],
    prev_z: Vec<f64>,
    prev_s: Vec<f64>,
    prev_lam: Vec<f64>,
    /// Whether `z`, `s`, `lam` hold a start point for the current QP.
    ready: bool,
    z: Vec<f64>,
    s: Vec<f64>,
    lam: Vec<f64>,
}

impl WarmStart {
    fn new(layout: &Layout) -> Self {
        let (nv, ni) = (layout.n_var(), layout.n_ineq());
        Self {
            prev_valid: false,
            prev_x0: [0.0; NXA],
            prev_z: vec![0.0; nv],
            prev_s: vec![0.0; ni],
            prev_lam: vec![0.0; ni],
            ready: false,
            z: vec![0.0; nv],
            s: vec![0.0; ni],
            lam: vec![0.0; ni],
        }
    }

    /// The previous answer advanced to the current measured state `x0`: by the number of
    /// steps (0, 1 or 2) whose predicted CoM position is nearest to it. Step k of the new plan
    /// takes step k + shift of the old one (the old plan's last step where it ends); inputs,
    /// states, slacks, and the slacks and duals of the rows of that step.
    fn shift(&mut self, layout: &Layout, x0: &[f64]) {
        let n = layout.n;
        let old_pos = |k: usize, j: usize| {
            if k == 0 {
                self.prev_x0[POS + j]
            } else {
                self.prev_z[layout.x(k, POS + j)]
            }
        };
        let mut shift = 0;
        let mut best = f64::INFINITY;
        for k in 0..=n.min(2) {
            let d: f64 = (0..3).map(|j| (x0[POS + j] - old_pos(k, j)).powi(2)).sum();
            if d < best {
                best = d;
                shift = k;
            }
        }
        let nx = layout.nx();
        let n_eq = layout.n_eq();
        // The step nearest to `src` (`src`, then the next, then the previous, in `first..=last`)
        // whose row `row(step)` was live: a leg that lands or lifts off a step earlier or later
        // than in the old plan takes its rows from the old plan's neighbouring step.
        let prev_s = &self.prev_s;
        let near = |src: usize, first: usize, last: usize, row: &dyn Fn(usize) -> usize| {
            [src, src + 1, src.wrapping_sub(1)]
                .into_iter()
                .find(|&c| c >= first && c <= last && prev_s[row(c) - n_eq].is_finite())
                .unwrap_or(src)
        };
        for k in 1..=n {
            let src = (k + shift).min(n);
            for j in 0..nx {
                self.z[layout.x(k, j)] = self.prev_z[layout.x(src, j)];
            }
            if layout.support {
                self.z[layout.slack(k)] = self.prev_z[layout.slack(src)];
                for e in 0..support::MAX_EDGES {
                    let se = near(src, 1, n, &|g| layout.support_row(g, e));
                    let (r, rs) = (layout.support_row(k, e), layout.support_row(se, e));
                    self.s[r - n_eq] = self.prev_s[rs - n_eq];
                    self.lam[r - n_eq] = self.prev_lam[rs - n_eq];
                }
                let (r, rs) = (layout.slack_row(k), layout.slack_row(src));
                self.s[r - n_eq] = self.prev_s[rs - n_eq];
                self.lam[r - n_eq] = self.prev_lam[rs - n_eq];
            }
        }
        for k in 0..n {
            let src = (k + shift).min(n - 1);
            for leg in 0..4 {
                let sl = near(src, 0, n - 1, &|st| layout.force_row(st, leg, 0));
                for c in 0..3 {
                    self.z[layout.u(k, leg, c)] = self.prev_z[layout.u(sl, leg, c)];
                }
                for r in 0..layout.force_rows_per_leg() {
                    let (row, rs) = (layout.force_row(k, leg, r), layout.force_row(sl, leg, r));
                    self.s[row - n_eq] = self.prev_s[rs - n_eq];
                    self.lam[row - n_eq] = self.prev_lam[rs - n_eq];
                }
            }
        }
        self.ready = true;
    }
}

impl std::fmt::Debug for Mpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpc")
            .field("srbd", &self.srbd)
            .field("config", &self.config)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl Mpc {
    /// Validates the parameters and sets up the QP (pattern, solver, buffers).
    pub fn new(srbd: SrbdParams, config: MpcConfig) -> Result<Self, MpcConfigError> {
        srbd.validate()?;
        config.validate()?;
        let inertia_inv_b = srbd.inertia_b_kgm2.try_inverse().ok_or(
            MpcConfigError::InertiaNotPositiveDefinite {
                min_eigenvalue: 0.0,
            },
        )?;
        let n = config.horizon_steps;
        let layout = Layout {
            n,
            support: config.support.mode != SupportMode::Off,
            f_min_row: config.forces.min_normal_n > 0.0,
            dynamic_support: config.support.mode == SupportMode::Dynamic,
            arm: config.arm_prediction.is_some(),
        };
        let arm = config
            .arm_prediction
            .as_ref()
            .map(|p| ArmCoupling::new(p, srbd.mass_kg, &srbd.inertia_b_kgm2))
            .transpose()?;
        let limits = config.forces.clone();
        let w = &config.weights;
        let weights = CostWeights {
            state: model::pack_state(
                &w.attitude_per_rad2,
                &w.position_per_m2,
                &w.angular_velocity_s2_per_rad2,
                &w.velocity_s2_per_m2,
            ),
            arm: arm
                .as_ref()
                .map(|c| c.terminal_weight(&w.velocity_s2_per_m2, n)),
            force: w.force_per_n2,
            slack_linear: config.support.slack_cost_per_m,
            slack_quadratic: config.support.slack_quadratic_cost_per_m2,
        };

        // Nominal data for the set-up (a typical quadruped standing at rest, every support edge
        // active): Clarabel computes its equilibration from these values once, so every row
        // must be non-zero and the magnitudes typical. They only affect the solver's scaling.
        let nominal_height_m = 0.35;
        let nominal_feet = [
            Vector3::new(0.24, 0.13, -nominal_height_m),
            Vector3::new(0.24, -0.13, -nominal_height_m),
            Vector3::new(-0.24, 0.13, -nominal_height_m),
            Vector3::new(-0.24, -0.13, -nominal_height_m),
        ];
        let no_wrench = ExtWrench {
            force_w: Vector3::zeros(),
            moment_w: Vector3::zeros(),
        };
        let nominal_step = StepModel::new(
            &srbd,
            &inertia_inv_b,
            config.step_s,
            0.0,
            nominal_feet,
            [true; 4],
            &no_wrench,
        );
        let steps = vec![nominal_step; n];
        let mut nominal_poly = SupportPolygon::of_contacts(&nominal_feet, &[true; 4]);
        nominal_poly.active = [true; 4];
        let support = vec![nominal_poly; n];

        let mut recorder = PatternRecorder::default();
        let nominal_zmp_gain_m_per_n = nominal_height_m / (srbd.mass_kg * GRAVITY_MPS2);
        let (arm_steps, arm_zmp) = match &arm {
            Some(coupling) => {
                let nominal_hook_lever_m = Vector3::new(0.3, 0.0, 0.1);
                let heading = coupling.heading(
                    config.step_s,
                    0.0,
                    &nominal_hook_lever_m,
                    &Vector3::zeros(),
                    &Vector3::zeros(),
                );
                let mut step = ArmStep::zeros();
                heading.step(&nominal_feet, &[true; 4], &mut step);
                let mut zmp = ArmZmp::com();
                if layout.dynamic_support {
                    for leg in 0..4 {
                        zmp.zu[(0, 3 * leg)] = -nominal_zmp_gain_m_per_n;
                        zmp.zu[(1, 3 * leg + 1)] = -nominal_zmp_gain_m_per_n;
                    }
                }
                (vec![step; n], vec![zmp; n])
            }
            None => (Vec::new(), Vec::new()),
        };
        let rows = RowData {
            limits: &limits,
            steps: &steps,
            support: &support,
            zmp_force_gain_m_per_n: nominal_zmp_gain_m_per_n,
            arm_steps: &arm_steps,
            arm_zmp: &arm_zmp,
        };
        qp::fill_constraint_matrix(&layout, &rows, &mut recorder);
        let n_rows = layout.n_eq() + layout.n_ineq();
        let pattern = recorder.into_csc(n_rows, layout.n_var());
        let p: CscMatrix<f64> = qp::cost_matrix(&layout, &weights);
        let x0 = SrbdState {
            com_pos_w_m: Vector3::new(0.0, 0.0, nominal_height_m),
            ..SrbdState::default()
        };
        let x_ref = vec![x0.to_array(); n];
        let static_share_n = srbd.mass_kg * GRAVITY_MPS2 / 4.0;
        let u_ref_z = vec![[static_share_n; 4]; n];
        // q = 0 for the set-up: equilibrating with a nominal q cost 3 more iterations (12
        // instead of 9) in the benchmark.
        let q = vec![0.0; layout.n_var()];
        let mut b = vec![0.0; n_rows];
        let mut x0_full = [0.0; NXA];
        x0_full[..NX].copy_from_slice(&x0.to_array());
        qp::fill_rhs(
            &layout,
            &rows,
            config.support.margin_if_on_m().unwrap_or(0.0),
            &x0_full[..layout.nx()],
            &mut b,
        );
        let cones = [
            SupportedConeT::ZeroConeT(layout.n_eq()),
            SupportedConeT::NonnegativeConeT(layout.n_ineq()),
        ];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(config.max_iterations)
            .time_limit(config.time_limit_s.unwrap_or(f64::INFINITY))
            .tol_gap_abs(config.tolerance)
            .tol_gap_rel(config.tolerance)
            .tol_feas(config.tolerance)
            .equilibrate_enable(config.equilibrate)
            .iterative_refinement_enable(ITERATIVE_REFINEMENT)
            .build()
            .map_err(|e| MpcConfigError::SolverSetup(e.to_string()))?;
        let solver = DefaultSolver::new(&p, &q, &pattern.matrix, &b, &cones, settings)
            .map_err(|e| MpcConfigError::SolverSetup(e.to_string()))?;
        let riccati = riccati_for(&layout, &pattern.matrix, &p, &config)?;
        if !solver.is_data_update_allowed() {
            return Err(MpcConfigError::SolverSetup(
                "Clarabel does not accept data updates with these settings".into(),
            ));
        }

        let static_share = Vector3::new(0.0, 0.0, static_share_n);
        let solution = MpcSolution {
            grf_w_n: [static_share; 4],
            status: SolveStatus::Failed("not solved yet"),
            iterations: 0,
            solve_time_s: 0.0,
            solver_time_s: 0.0,
            support_slack_max_m: 0.0,
            force_plan_w: vec![[static_share; 4]; n],
            predicted: vec![x0; n + 1],
            hook_force_plan_w: vec![Vector3::zeros(); n],
            arm_plan_rad: match &arm {
                Some(c) => vec![c.equilibrium_rad.into(); n + 1],
                None => Vec::new(),
            },
        };
        Ok(Self {
            srbd,
            inertia_inv_b,
            layout,
            limits,
            weights,
            solver,
            riccati,
            z: vec![0.0; layout.n_var()],
            a_colptr: pattern.matrix.colptr.clone(),
            a_rowval: pattern.matrix.rowval.clone(),
            p,
            a_nzval: pattern.matrix.nzval.clone(),
            a_slot: pattern.slot,
            a_coords: pattern.coords,
            q,
            b,
            steps,
            support,
            zmp_force_gain_m_per_n: nominal_zmp_gain_m_per_n,
            x_ref,
            u_ref_z,
            arm,
            arm_steps,
            arm_zmp,
            x0: x0_full,
            hook_force_w_n: Vector3::zeros(),
            warm: WarmStart::new(&layout),
            solution,
            stats: MpcStats::default(),
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// Changes the solver's iteration limit at run time (e.g. to bound the solve time of an
    /// embedding that overruns its period). Allocates; call it outside the control loop.
    pub fn set_max_iter(&mut self, max_iter: u32) -> Result<(), MpcConfigError> {
        if max_iter == 0 {
            return Err(MpcConfigError::OutOfRange(RangeError {
                field: "max_iterations",
                value: 0.0,
                allowed: ">= 1",
            }));
        }
        let mut settings = self.solver.settings().clone();
        settings.max_iter = max_iter;
        self.solver
            .update_settings(settings)
            .map_err(|e| MpcConfigError::SolverSetup(e.to_string()))?;
        self.riccati.set_max_iter(max_iter);
        self.config.max_iterations = max_iter;
        Ok(())
    }

    /// Takes over `previous`'s solve statistics (a controller that rebuilds its MPC for a new
    /// configuration keeps counting its solves and failures).
    pub(crate) fn continue_stats_of(&mut self, previous: &Mpc) {
        self.stats = previous.stats.clone();
    }

    /// The rigid-body parameters.
    pub fn srbd(&self) -> &SrbdParams {
        &self.srbd
    }

    /// Running statistics.
    pub fn stats(&self) -> &MpcStats {
        &self.stats
    }

    /// The current QP (P, q, A, b and the cone sizes) in the form the backends receive it;
    /// see [`QpData`]. Read-only; does not allocate.
    pub fn qp_data(&self) -> QpData<'_> {
        QpData {
            horizon_steps: self.layout.n,
            n: self.layout.n_var(),
            m: self.b.len(),
            n_eq: self.layout.n_eq(),
            n_ineq: self.layout.n_ineq(),
            p_colptr: &self.p.colptr,
            p_rowval: &self.p.rowval,
            p_nzval: &self.p.nzval,
            q: &self.q,
            a_colptr: &self.a_colptr,
            a_rowval: &self.a_rowval,
            a_nzval: &self.a_nzval,
            b: &self.b,
        }
    }

    /// The plan of the last solve (the static share before the first one).
    pub fn solution(&self) -> &MpcSolution {
        &self.solution
    }

    /// Solves the MPC for `input`. Returns `Err` only for invalid input (the MPC is then
    /// unchanged); solver trouble gives `Ok` with [`SolveStatus::Failed`] and the previous
    /// plan shifted by one step. Does not allocate.
    pub fn solve(&mut self, input: &MpcInput) -> Result<&MpcSolution, MpcInputError> {
        validate_input(input, self.layout.n)?;
        let start = Instant::now();
        self.update_problem(input);
        let x0 = SrbdState {
            rpy_rad: input.rpy_rad,
            com_pos_w_m: input.com_pos_w_m,
            angvel_w_radps: input.angvel_w_radps,
            com_vel_w_mps: input.com_vel_w_mps,
        };
        let solver_start = Instant::now();
        let riccati = self.config.backend == QpBackend::Riccati;
        self.warm.ready = false;
        if riccati && self.config.warm_start && self.warm.prev_valid {
            self.warm.shift(&self.layout, &self.x0[..self.layout.nx()]);
        }
        let (status, iterations) = self.solve_qp(self.config.backend);
        self.solution.solver_time_s = solver_start.elapsed().as_secs_f64();
        let status = match status {
            SolveStatus::Failed(_) => status,
            _ => {
                let z = std::mem::take(&mut self.z);
                let read = self.read_solution(&z, &x0, input.contact_plan, status);
                self.z = z;
                read
            }
        };
        if riccati {
            match self.riccati.start() {
                Start::Warm => self.stats.warm_starts += 1,
                Start::WarmThenCold => self.stats.warm_retries += 1,
                Start::Cold => {}
            }
            // The next solve starts from this answer (after a failure: cold).
            self.warm.prev_valid = status.is_ok() && self.config.warm_start;
            if self.warm.prev_valid {
                let w = &mut self.warm;
                w.prev_z.copy_from_slice(&self.z);
                self.riccati.write_duals(&mut w.prev_s, &mut w.prev_lam);
                w.prev_x0 = self.x0;
            }
        }
        if !status.is_ok() {
            self.shift_previous_plan(input.contact_plan);
        }
        let elapsed_s = start.elapsed().as_secs_f64();
        let sol = &mut self.solution;
        sol.status = status;
        sol.iterations = iterations;
        sol.solve_time_s = elapsed_s;
        let st = &mut self.stats;
        st.solves += 1;
        if status.is_ok() {
            st.consecutive_failures = 0;
        } else {
            st.failures += 1;
            st.consecutive_failures += 1;
        }
        st.last_solve_time_s = elapsed_s;
        st.max_solve_time_s = st.max_solve_time_s.max(elapsed_s);
        st.total_solve_time_s += elapsed_s;
        st.last_iterations = sol.iterations;
        Ok(&self.solution)
    }

    /// Step models, support polygons and references from the input.
    fn update_problem(&mut self, input: &MpcInput) {
        let n = self.layout.n;
        let dt = self.config.step_s;
        let lever_e = input.hook_pos_w_m - input.com_pos_w_m;
        // The arm-aware prediction holds the payload's weight plus its correction to the
        // measured force here and adds the arm model's fluctuation in its own rows.
        self.fill_measured_state(input);
        let (hook_force_w_n, hook_offset_w_n) = match &self.arm {
            Some(arm) => {
                let offset = self.measured_hook_force_offset(arm, input, &lever_e);
                (arm.static_force_w_n + offset, offset)
            }
            None => (input.hook_force_w_n, Vector3::zeros()),
        };
        self.hook_force_w_n = hook_force_w_n;
        let ext = ExtWrench {
            force_w: hook_force_w_n,
            moment_w: lever_e.cross(&hook_force_w_n) + input.ext_torque_w_nm,
        };
        let vel_xy = Vector3::new(input.com_vel_ref_w_mps.x, input.com_vel_ref_w_mps.y, 0.0);
        let ground_z = ground_height(&input.foot_pos_w_m[0], &input.contact_plan[0]);
        let weight_n = self.srbd.mass_kg * GRAVITY_MPS2 - hook_force_w_n.z;
        // The ZMP of the body with the external force, relative to the CoM xy:
        // ((c - e)_xy F_z + (e_z - h_F) F_xy - h sum f_xy) / (m g - F_z), heights above the
        // ground. The static ZMP takes the ground forces at rest (sum f_xy = -F_xy, so
        // h_F = 0); the dynamic ZMP keeps them as variables (h_F = h, the force term in the
        // rows). The support constraint keeps this point, not the bare CoM, inside the polygon
        // (a front payload moves it forward).
        let dynamic = self.layout.dynamic_support;
        let com_h_m = input.com_height_ref_m;
        // With the arm-aware prediction, the ZMP's first-order change with the hook force's
        // fluctuation dF: d shift / dF (2 x 3).
        let (zmp_shift_xy, zmp_gain, zmp_per_force) = if weight_n > 1.0 {
            let f = &hook_force_w_n;
            let e_h = input.hook_pos_w_m.z - ground_z - if dynamic { com_h_m } else { 0.0 };
            let shift = Vector2::new(
                (-lever_e.x * f.z + e_h * f.x) / weight_n,
                (-lever_e.y * f.z + e_h * f.y) / weight_n,
            );
            let per_force = Matrix2x3::new(
                e_h / weight_n,
                0.0,
                (shift.x - lever_e.x) / weight_n,
                0.0,
                e_h / weight_n,
                (shift.y - lever_e.y) / weight_n,
            );
            (shift, com_h_m / weight_n, per_force)
        } else {
            (Vector2::zeros(), 0.0, Matrix2x3::zeros())
        };
        self.zmp_force_gain_m_per_n = zmp_gain;
        let phases = self.config.support.phases;
        let mut heading = None;
        for k in 0..n {
            let t_s = k as f64 * dt;
            let yaw = input.rpy_ref_rad.z + input.yaw_rate_ref_radps * t_s;
            let com_ref = input.com_pos_w_m + vel_xy * t_s;
            let feet = &input.foot_pos_w_m[k];
            let contact = input.contact_plan[k];
            let levers = [
                feet[0] - com_ref,
                feet[1] - com_ref,
                feet[2] - com_ref,
                feet[3] - com_ref,
            ];
            self.steps[k] = StepModel::new(
                &self.srbd,
                &self.inertia_inv_b,
                dt,
                yaw,
                levers,
                contact,
                &ext,
            );
            if let Some(arm) = &self.arm {
                // The heading part is shared by the steps of one yaw (all of them when the
                // yaw rate is zero).
                if heading.as_ref().is_none_or(|(y, _)| *y != yaw) {
                    let h =
                        arm.heading(dt, yaw, &lever_e, &input.ext_torque_w_nm, &hook_offset_w_n);
                    heading = Some((yaw, h));
                }
                if let Some((_, h)) = &heading {
                    h.step(&levers, &contact, &mut self.arm_steps[k]);
                }
            }
            let n_stance = contact.iter().filter(|c| **c).count();
            let share_n = (weight_n / n_stance.max(1) as f64).clamp(
                self.config.forces.min_normal_n,
                self.config.forces.max_normal_n,
            );
            for (u_ref, in_contact) in self.u_ref_z[k].iter_mut().zip(contact) {
                *u_ref = if in_contact { share_n } else { 0.0 };
            }
            // Reference and support polygon of x_{k+1}.
            let t1 = t_s + dt;
            let xr = &mut self.x_ref[k];
            xr[RPY] = input.rpy_ref_rad.x;
            xr[RPY + 1] = input.rpy_ref_rad.y;
            xr[RPY + 2] = input.rpy_ref_rad.z + input.yaw_rate_ref_radps * t1;
            xr[POS] = input.com_pos_w_m.x + vel_xy.x * t1;
            xr[POS + 1] = input.com_pos_w_m.y + vel_xy.y * t1;
            xr[POS + 2] = ground_z + input.com_height_ref_m;
            xr[ANGVEL] = 0.0;
            xr[ANGVEL + 1] = 0.0;
            xr[ANGVEL + 2] = input.yaw_rate_ref_radps;
            for j in 0..3 {
                xr[VEL + j] = input.com_vel_ref_w_mps[j];
            }
            if self.layout.support {
                // Support group k + 1: x_{k+1} with step k + 1's contacts (static), or x_k and
                // u_k with step k's (dynamic).
                let ks = if dynamic { k } else { (k + 1).min(n - 1) };
                let contact = &input.contact_plan[ks];
                let stance = contact.iter().filter(|c| **c).count();
                self.support[k] = if phases.applies_to(stance) {
                    SupportPolygon::of_contacts(&input.foot_pos_w_m[ks], contact)
                        .shifted_by(-zmp_shift_xy)
                } else {
                    SupportPolygon::INACTIVE
                };
                if let Some((_, h)) = &heading {
                    // The ZMP with the predicted hook force: over step k from (x_k, u_k)
                    // (dynamic), or its quasi-static part at x_{k+1} (static).
                    let mut zmp = ArmZmp::com();
                    if dynamic {
                        let st = &self.arm_steps[k];
                        zmp.zx += zmp_per_force * st.force_x;
                        zmp.zu = zmp_per_force * st.force_u;
                        zmp.z0 = zmp_per_force * st.force_0;
                        for (leg, on) in contact.iter().enumerate() {
                            if *on {
                                zmp.zu[(0, 3 * leg)] -= zmp_gain;
                                zmp.zu[(1, 3 * leg + 1)] -= zmp_gain;
                            }
                        }
                    } else {
                        zmp.zx += zmp_per_force * h.force_qs_x;
                    }
                    self.arm_zmp[k] = zmp;
                }
            }
        }
        let mut writer = ValueWriter {
            nzval: &mut self.a_nzval,
            slot: &self.a_slot,
            coords: &self.a_coords,
            next: 0,
        };
        let rows = RowData {
            limits: &self.limits,
            steps: &self.steps,
            support: &self.support,
            zmp_force_gain_m_per_n: self.zmp_force_gain_m_per_n,
            arm_steps: &self.arm_steps,
            arm_zmp: &self.arm_zmp,
        };
        qp::fill_constraint_matrix(&self.layout, &rows, &mut writer);
        debug_assert_eq!(writer.next, self.a_slot.len());
        qp::fill_rhs(
            &self.layout,
            &rows,
            self.config.support.margin_if_on_m().unwrap_or(0.0),
            &self.x0[..self.layout.nx()],
            &mut self.b,
        );
        qp::fill_linear_cost(
            &self.layout,
            &self.weights,
            &self.x_ref,
            &self.u_ref_z,
            &mut self.q,
        );
    }

    /// The measured state x_0 of the QP (with the arm's deviations and rates).
    fn fill_measured_state(&mut self, input: &MpcInput) {
        let srbd_x0 = model::pack_state(
            &input.rpy_rad,
            &input.com_pos_w_m,
            &input.angvel_w_radps,
            &input.com_vel_w_mps,
        );
        self.x0[..NX].copy_from_slice(&srbd_x0);
        if let Some(arm) = &self.arm {
            for j in 0..3 {
                self.x0[ARM_Q + j] = input.arm_q_rad[j] - arm.equilibrium_rad[j];
                self.x0[ARM_DQ + j] = input.arm_dq_radps[j];
            }
        }
    }

    /// The arm-aware prediction's correction to the measured hook force: the input's force
    /// (the wrench estimate) minus the model's at the measured state under the forces applied
    /// now (the last plan's first step), held over the horizon. It absorbs what the linear
    /// model misses (a payload heavier or lighter than modelled, a dropped one, the
    /// nonlinearity of large swings), so that the plan starts from the force the robot feels.
    fn measured_hook_force_offset(
        &self,
        arm: &ArmCoupling,
        input: &MpcInput,
        hook_lever_w_m: &Vector3<f64>,
    ) -> Vector3<f64> {
        let dt = self.config.step_s;
        let zero = Vector3::zeros();
        let heading = arm.heading(
            dt,
            input.rpy_ref_rad.z,
            hook_lever_w_m,
            &input.ext_torque_w_nm,
            &zero,
        );
        let feet = &input.foot_pos_w_m[0];
        let levers = feet.map(|f| f - input.com_pos_w_m);
        let mut step = ArmStep::zeros();
        heading.step(&levers, &input.contact_plan[0], &mut step);
        let applied = &self.solution.grf_w_n;
        let mut model = arm.static_force_w_n + step.force_0;
        for r in 0..3 {
            for j in 0..NXA {
                model[r] += step.force_x[(r, j)] * self.x0[j];
            }
            for c in 0..NU {
                model[r] += step.force_u[(r, c)] * applied[c / 3][c % 3];
            }
        }
        input.hook_force_w_n - model
    }

    /// Solves the current QP data (q, A, b) with `backend`; on success the variables are in
    /// `self.z`. Returns the status and the iteration count.
    fn solve_qp(&mut self, backend: QpBackend) -> (SolveStatus, u32) {
        match backend {
            QpBackend::Clarabel => {
                let status = match self.push_data() {
                    Ok(()) => {
                        self.solver.solve();
                        let status = clarabel_status(self.solver.solution.status);
                        if status.is_ok() {
                            self.z.copy_from_slice(&self.solver.solution.x);
                        }
                        status
                    }
                    Err(reason) => SolveStatus::Failed(reason),
                };
                (status, self.solver.info.iterations)
            }
            QpBackend::Riccati => {
                let warm = self.warm.ready.then_some(WarmPoint {
                    z: &self.warm.z,
                    s: &self.warm.s,
                    lam: &self.warm.lam,
                });
                let status = match self.riccati.load(&self.a_nzval, &self.q, &self.b) {
                    Ok(()) => match self.riccati.solve_from(warm) {
                        RiccatiStatus::Solved => {
                            self.riccati.write_solution(&mut self.z);
                            SolveStatus::Solved
                        }
                        RiccatiStatus::AlmostSolved => {
                            self.riccati.write_solution(&mut self.z);
                            SolveStatus::AlmostSolved
                        }
                        RiccatiStatus::Failed(reason) => SolveStatus::Failed(reason),
                    },
                    Err(reason) => SolveStatus::Failed(reason),
                };
                (status, self.riccati.iterations())
            }
        }
    }

    /// Solves the QP of the last [`Mpc::solve`] again with every backend (in
    /// [`QpBackend::ALL`] order) and compares the answers: a cross-check of the backends on
    /// real data for tests and benchmarks. Leaves the plan unchanged. Allocates. The Riccati
    /// backend starts from the point the last solve started from (its warm start, when that
    /// solve was the Riccati backend's and had one), so its answer is that solve's.
    pub fn compare_backends(&mut self) -> BackendComparison {
        let l = self.layout;
        let saved = self.z.clone();
        let mut plans = Vec::new();
        let mut results = Vec::new();
        for backend in QpBackend::ALL {
            let (status, iterations) = self.solve_qp(backend);
            results.push(BackendResult {
                backend,
                status,
                ok: status.is_ok() && self.z.iter().all(|v| v.is_finite()),
                iterations,
                objective: qp_objective(&self.p, &self.q, &self.z),
                max_violation: self.max_violation(),
            });
            let mut plan = Vec::with_capacity(l.n * NU);
            for (k, step) in self.steps.iter().enumerate().take(l.n) {
                for leg in 0..4 {
                    for c in 0..3 {
                        let on = step.contact[leg];
                        plan.push(if on { self.z[l.u(k, leg, c)] } else { 0.0 });
                    }
                }
            }
            plans.push(plan);
        }
        let max_force_diff_n = plans[0]
            .iter()
            .zip(&plans[1])
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        self.z = saved;
        BackendComparison {
            results,
            max_force_diff_n,
        }
    }

    /// Largest violation of the constraints by `self.z`: `|A z - b|` of the equality rows,
    /// `max(0, A z - b)` of the inequality rows.
    fn max_violation(&self) -> f64 {
        let mut az = vec![0.0; self.b.len()];
        for (col, zc) in self.z.iter().enumerate() {
            for nz in self.a_colptr[col]..self.a_colptr[col + 1] {
                az[self.a_rowval[nz]] += self.a_nzval[nz] * zc;
            }
        }
        let n_eq = self.layout.n_eq();
        az.iter()
            .zip(&self.b)
            .enumerate()
            .map(|(row, (a, b))| {
                if row < n_eq {
                    (a - b).abs()
                } else {
                    (a - b).max(0.0)
                }
            })
            .fold(0.0, f64::max)
    }

    /// Hands q, A and b to Clarabel.
    fn push_data(&mut self) -> Result<(), &'static str> {
        self.solver
            .update_A(&self.a_nzval)
            .and_then(|_| self.solver.update_q(&self.q))
            .and_then(|_| self.solver.update_b(&self.b))
            .map_err(|_| "data update rejected")
    }

    /// Reads a backend's variables `z` into the plan; returns the status.
    fn read_solution(
        &mut self,
        z: &[f64],
        x0: &SrbdState,
        plan: &[[bool; 4]],
        status: SolveStatus,
    ) -> SolveStatus {
        if z.iter().any(|v| !v.is_finite()) {
            return SolveStatus::Failed("non-finite solution");
        }
        let l = &self.layout;
        for k in 0..l.n {
            for leg in 0..4 {
                self.solution.force_plan_w[k][leg] = if plan[k][leg] {
                    Vector3::new(z[l.u(k, leg, 0)], z[l.u(k, leg, 1)], z[l.u(k, leg, 2)])
                } else {
                    Vector3::zeros()
                };
            }
        }
        self.solution.predicted[0] = *x0;
        for k in 1..=l.n {
            self.solution.predicted[k] = SrbdState::from_slice(&z[l.x(k, 0)..l.x(k, 0) + NX]);
        }
        let mut slack_max: f64 = 0.0;
        if l.support {
            for k in 1..=l.n {
                slack_max = slack_max.max(z[l.slack(k)]);
            }
        }
        self.solution.support_slack_max_m = slack_max;
        self.solution.grf_w_n = self.solution.force_plan_w[0];
        self.read_arm_plan(z);
        status
    }

    /// The hook force (and with the arm-aware prediction the arm's angles) along the plan `z`.
    fn read_arm_plan(&mut self, z: &[f64]) {
        let l = self.layout;
        let sol = &mut self.solution;
        let Some(arm) = &self.arm else {
            sol.hook_force_plan_w.fill(self.hook_force_w_n);
            return;
        };
        let state = |k: usize, j: usize| {
            if k == 0 {
                self.x0[j]
            } else {
                z[l.x(k, j)]
            }
        };
        for k in 0..=l.n {
            sol.arm_plan_rad[k] =
                std::array::from_fn(|j| arm.equilibrium_rad[j] + state(k, ARM_Q + j));
        }
        for (k, st) in self.arm_steps.iter().enumerate() {
            let mut f = self.hook_force_w_n + st.force_0;
            for r in 0..3 {
                for j in 0..NXA {
                    f[r] += st.force_x[(r, j)] * state(k, j);
                }
                for c in 0..NU {
                    f[r] += st.force_u[(r, c)] * z[l.u(k, c / 3, c % 3)];
                }
            }
            sol.hook_force_plan_w[k] = f;
        }
    }

    /// Failure fallback: the previous plan advanced by one step, swing legs zeroed.
    fn shift_previous_plan(&mut self, plan: &[[bool; 4]]) {
        let n = self.layout.n;
        let sol = &mut self.solution;
        sol.force_plan_w.copy_within(1..n, 0);
        sol.predicted.copy_within(1..=n, 0);
        sol.hook_force_plan_w.copy_within(1..n, 0);
        if !sol.arm_plan_rad.is_empty() {
            sol.arm_plan_rad.copy_within(1..=n, 0);
        }
        for (forces, contact) in sol.force_plan_w.iter_mut().zip(plan) {
            for (f, in_contact) in forces.iter_mut().zip(contact) {
                if !in_contact {
                    *f = Vector3::zeros();
                }
            }
        }
        sol.grf_w_n = sol.force_plan_w[0];
    }
}

/// One backend's answer in [`Mpc::compare_backends`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackendResult {
    /// The backend.
    pub backend: QpBackend,
    /// Its status.
    pub status: SolveStatus,
    /// Whether it solved the QP (finite variables).
    pub ok: bool,
    /// Its iterations.
    pub iterations: u32,
    /// `1/2 z'Pz + q'z` at its answer (without the constant of the tracking cost).
    pub objective: f64,
    /// Largest constraint violation of its answer (equality residual or inequality excess).
    pub max_violation: f64,
}

/// Result of [`Mpc::compare_backends`].
#[derive(Debug, Clone, PartialEq)]
pub struct BackendComparison {
    /// One entry per backend, in [`QpBackend::ALL`] order.
    pub results: Vec<BackendResult>,
    /// Largest difference of any planned force component between the first two backends
    /// (swing legs count as zero) \[N\].
    pub max_force_diff_n: f64,
}

/// Verdict of [`BackendComparison::verdict`].
#[derive(Debug, Clone, PartialEq)]
pub enum BackendVerdict {
    /// Same forces and objective within the tolerances.
    Agree,
    /// The reference (the first backend, Clarabel) stopped with a constraint violation above
    /// the given bound or at reduced accuracy; the objectives agree and the other answer is
    /// feasible, but the forces are not compared.
    ReferenceInaccurate,
    /// A failure or a difference beyond the tolerances (explained).
    Disagree(String),
}

impl BackendComparison {
    /// `|obj_a - obj_b| / max(1, |obj_a|)` of the first two backends.
    pub fn objective_rel_diff(&self) -> f64 {
        let (a, b) = (self.results[0].objective, self.results[1].objective);
        (a - b).abs() / a.abs().max(1.0)
    }

    /// Whether the second backend reproduces the first (the reference): both solved (fully or
    /// almost), the
    /// second's answer violates no constraint by more than `violation_max`, objectives within
    /// `objective_rel_tol` ([`Self::objective_rel_diff`]), and, when the reference itself is
    /// accurate (fully solved, violation at most `violation_max`), every planned force within
    /// `force_tol_n`.
    pub fn verdict(
        &self,
        force_tol_n: f64,
        objective_rel_tol: f64,
        violation_max: f64,
    ) -> BackendVerdict {
        let (reference, other) = (&self.results[0], &self.results[1]);
        if !reference.ok || !other.ok {
            return BackendVerdict::Disagree(format!("not solved: {:?}", self.results));
        }
        if other.max_violation > violation_max {
            return BackendVerdict::Disagree(format!("infeasible answer: {other:?}"));
        }
        let obj = self.objective_rel_diff();
        if obj > objective_rel_tol {
            return BackendVerdict::Disagree(format!(
                "objectives differ by {obj:.2e} (relative): {:?}",
                self.results
            ));
        }
        if reference.status != SolveStatus::Solved || reference.max_violation > violation_max {
            return BackendVerdict::ReferenceInaccurate;
        }
        if self.max_force_diff_n > force_tol_n {
            return BackendVerdict::Disagree(format!(
                "forces differ by {:.4} N: {:?}",
                self.max_force_diff_n, self.results
            ));
        }
        BackendVerdict::Agree
    }
}

/// `1/2 z'Pz + q'z` with P given by its upper triangle.
fn qp_objective(p: &CscMatrix<f64>, q: &[f64], z: &[f64]) -> f64 {
    let mut obj: f64 = q.iter().zip(z).map(|(a, b)| a * b).sum();
    for col in 0..p.n {
        for nz in p.colptr[col]..p.colptr[col + 1] {
            let row = p.rowval[nz];
            let w = if row == col { 0.5 } else { 1.0 };
            obj += w * p.nzval[nz] * z[row] * z[col];
        }
    }
    obj
}

/// The MPC's status for Clarabel's.
fn clarabel_status(status: SolverStatus) -> SolveStatus {
    match status {
        SolverStatus::Solved => SolveStatus::Solved,
        SolverStatus::AlmostSolved => SolveStatus::AlmostSolved,
        SolverStatus::MaxIterations => SolveStatus::Failed("iteration limit"),
        SolverStatus::MaxTime => SolveStatus::Failed("time limit"),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            SolveStatus::Failed("infeasible")
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
            SolveStatus::Failed("unbounded")
        }
        SolverStatus::NumericalError => SolveStatus::Failed("numerical error"),
        SolverStatus::InsufficientProgress => SolveStatus::Failed("insufficient progress"),
        _ => SolveStatus::Failed("not solved"),
    }
}

/// The stage-wise solver for the MPC's QP: the stages of the state and force columns come
/// from the layout, the slacks' from their rows.
fn riccati_for(
    layout: &Layout,
    a: &CscMatrix<f64>,
    p: &CscMatrix<f64>,
    config: &MpcConfig,
) -> Result<RiccatiSolver, MpcConfigError> {
    let mut known = vec![None; layout.n_var()];
    for k in 1..=layout.n {
        for j in 0..layout.nx() {
            known[layout.x(k, j)] = Some(VarRole::State { stage: k, index: j });
        }
    }
    for k in 0..layout.n {
        for leg in 0..4 {
            for c in 0..3 {
                known[layout.u(k, leg, c)] = Some(VarRole::Input { stage: k });
            }
        }
    }
    fn view(m: &CscMatrix<f64>) -> CscView<'_> {
        CscView {
            n_rows: m.m,
            n_cols: m.n,
            colptr: &m.colptr,
            rowval: &m.rowval,
            nzval: &m.nzval,
        }
    }
    let settings = RiccatiSettings {
        max_iter: config.max_iterations,
        tol: config.tolerance,
        time_limit_s: config.time_limit_s,
    };
    RiccatiSolver::new(
        layout.n + 1,
        &known,
        &view(a),
        layout.n_eq(),
        &view(p),
        settings,
    )
    .map_err(|e| MpcConfigError::SolverSetup(format!("stage-wise QP: {e}")))
}

/// Mean height of the feet in contact (all feet if none is) \[m\].
fn ground_height(feet_w: &[Vector3<f64>; 4], contact: &[bool; 4]) -> f64 {
    let (sum, count) = feet_w
        .iter()
        .zip(contact)
        .filter(|(_, c)| **c)
        .fold((0.0, 0usize), |(s, n), (f, _)| (s + f.z, n + 1));
    if count == 0 {
        feet_w.iter().map(|f| f.z).sum::<f64>() / 4.0
    } else {
        sum / count as f64
    }
}

fn validate_input(input: &MpcInput, n: usize) -> Result<(), MpcInputError> {
    let vectors = [
        ("com_pos_w_m", &input.com_pos_w_m),
        ("com_vel_w_mps", &input.com_vel_w_mps),
        ("rpy_rad", &input.rpy_rad),
        ("angvel_w_radps", &input.angvel_w_radps),
        ("com_vel_ref_w_mps", &input.com_vel_ref_w_mps),
        ("rpy_ref_rad", &input.rpy_ref_rad),
        ("hook_force_w_n", &input.hook_force_w_n),
        ("hook_pos_w_m", &input.hook_pos_w_m),
        ("ext_torque_w_nm", &input.ext_torque_w_nm),
    ];
    for (field, v) in vectors {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(MpcInputError::NonFinite { field });
        }
    }
    for (field, v) in [
        ("yaw_rate_ref_radps", input.yaw_rate_ref_radps),
        ("com_height_ref_m", input.com_height_ref_m),
    ] {
        if !v.is_finite() {
            return Err(MpcInputError::NonFinite { field });
        }
    }
    for (field, v) in [
        ("arm_q_rad", &input.arm_q_rad),
        ("arm_dq_radps", &input.arm_dq_radps),
    ] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(MpcInputError::NonFinite { field });
        }
    }
    for (field, len) in [
        ("contact_plan", input.contact_plan.len()),
        ("foot_pos_w_m", input.foot_pos_w_m.len()),
    ] {
        if len < n {
            return Err(MpcInputError::PlanTooShort {
                field,
                len,
                required: n,
            });
        }
    }
    for (step, feet) in input.foot_pos_w_m.iter().take(n).enumerate() {
        for (leg, f) in feet.iter().enumerate() {
            if f.iter().any(|x| !x.is_finite()) {
                return Err(MpcInputError::NonFiniteFoot { step, leg });
            }
        }
    }
    Ok(())
}
