//! The arm-aware prediction: the single rigid body coupled with the passive arm's linear model
//! (the model and its discretisation: [`ArmPrediction`]).

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, UnitQuaternion, Vector3};
use pacc_metrics::{ArmLinearModel, ArmMatrices, OutputMatrices};

use crate::arm::ArmParams;

use super::error::MpcConfigError;
use super::model::{ANGVEL, GRAVITY_MPS2, NU, NX, POS, RPY, VEL};
use pacc_check::RangeError;

/// Arm states in the MPC: three joint deviations and their rates.
pub(crate) const NA: usize = 6;
/// States of the arm-aware model.
pub(crate) const NXA: usize = NX + NA;
/// Offset of the arm's joint deviations from the equilibrium \[rad\] in the arm-aware state.
pub(crate) const ARM_Q: usize = NX;
/// Offset of the arm's joint rates \[rad/s\] in the arm-aware state.
pub(crate) const ARM_DQ: usize = NX + 3;

type MatX = SMatrix<f64, NXA, NXA>;
type MatXU = SMatrix<f64, NXA, NU>;
type VecX = SVector<f64, NXA>;
type Mat6 = SMatrix<f64, 6, 6>;

/// The passive arm's linear model at its carrying equilibrium, for the arm-aware MPC.
///
/// With an [`ArmPrediction`] in [`crate::mpc::MpcConfig::arm_prediction`], the MPC's state
/// grows by the arm's three joint deviations from the carrying equilibrium and their rates,
/// and the payload's force at the hook is no longer held constant over the horizon: it is the
/// output of the arm's linear model, driven by the planned trunk motion.
///
/// # The coupled model
/// The arm's linear model (`pacc_metrics::arm_response`; frames and signs there) in the heading
/// frame of a step (yaw `psi`, `R = Rz(psi)`), with `xi` the joint deviations:
///
/// ```text
/// M xi'' + D xi' + K xi = B_a,lin R' a + B_a,ang R' alpha + B_t theta
/// dF = R (C_xdd xi'' + C_a,lin R' a + C_a,ang R' alpha)          (the hook force's fluctuation)
/// ```
///
/// with `a`, `alpha` the trunk's linear and angular acceleration (world), `theta` = (roll,
/// pitch, 0) its tilt. The trunk is the single rigid body of the plain model ([`crate::mpc`])
/// with the hook force `F_s + d + dF` at the hook (lever `l` from the CoM, held over the
/// horizon as in the plain model), `F_s = -m_p g e_z` the payload's weight (`m_p` =
/// [`ArmPrediction::payload_mass_kg`]) and `d` the correction to the measured force (below):
///
/// ```text
/// m a       = sum_i s_i f_i + m g + F_s + d + dF
/// I_w alpha = sum_i s_i r_i x f_i + l x (F_s + d + dF) + (R J xi) x F_s + tau_ext
/// ```
///
/// where `J = -C_xdd / m_p` is the hook's Jacobian: the arm's deflection moves the payload's
/// weight and so its moment. `dF` depends on the accelerations it causes (the payload's inertia
/// adds to the trunk's); the 6 x 6 system in `(a, alpha)` is solved exactly, so the model is
/// `X' = A X + B u + c` in `X = (rpy, p, w, v, xi, xi')` with `u` the twelve leg forces.
///
/// Neglected: the trunk origin's acceleration is taken as the CoM's (the linear model's input
/// is the trunk origin's; they differ by `alpha x r`, with `r` the few centimetres between
/// them); the lever `l` does not follow the trunk's rotation (as the feet's levers do not);
/// the arm links' own inertia forces on the trunk are not modelled (the links are part of the
/// rigid body; only the payload's force is external).
///
/// # Discretisation
/// The trapezoidal rule with the forces held over the step:
/// `(I - dt/2 A) X+ = (I + dt/2 A) X + dt (B u + c)`. For the rigid body alone (no arm coupling)
/// it is the exact discretisation of the plain model ([`crate::mpc`]); for the arm it is
/// A-stable and keeps an undamped oscillation's amplitude (implicit Euler would damp it,
/// explicit Euler grow it), with a frequency error of `tan(w dt / 2) / (w dt / 2) - 1`: 1.2 %
/// for 3 Hz at 0.02 s, 4.9 % at 0.04 s. The QP gets the explicit form
/// `X+ = Phi X + Gamma u + c_d`.
///
/// # The hook force in the support rows
/// Over step k the force is evaluated at the step's start (`X_k`, `u_k`): `dF = G_x X_k + G_u
/// u_k + g_0`. The dynamic ZMP of step k uses it (stage-local in `(X_k, u_k)`); the static ZMP,
/// which ignores accelerations, uses its quasi-static part (the trunk at rest).
///
/// # The force the plan starts from, and the arm's energy
/// `d` is [`crate::mpc::MpcInput::hook_force_w_n`] (the wrench estimate) minus the model's force
/// at the measured state under the forces applied when the solve starts (the last plan's
/// first step), held over the horizon: it absorbs what the linear model misses (a payload
/// lighter or heavier than modelled, a dropped one, large swings). The arm's states carry a
/// terminal cost at x_N, the payload's mechanical energy relative to the trunk (see
/// `docs/controller.md`, "Profile `arm_aware`", for the weight and why).
///
/// # The model's data
///
/// `model` must have three outputs, the x, y, z components of the force the payload exerts on
/// the robot at the hook \[N\] (its fluctuation about the payload's weight), in the model's
/// frame: the trunk's heading frame, as `pacc_sim::arm_model::linearise_arm` makes it from a
/// MuJoCo scene. A robot without MuJoCo fills [`pacc_metrics::ArmMatrices`] and
/// [`pacc_metrics::OutputMatrices`] from its own identification.
///
/// ```
/// use pacc_metrics::{ArmLinearModel, ArmMatrices, OutputMatrices};
/// use pacc_mpc::mpc::ArmPrediction;
///
/// // A 2 kg payload on three uncoupled joints (inertia, stiffness, damping), hanging 0.3 m
/// // below joint 2: the outputs are its inertial force at the hook.
/// let mut arm = ArmMatrices::decoupled([0.05, 0.2, 0.05], [10.0, 30.0, 10.0], [1.0, 1.5, 1.0]);
/// arm.base_acc_gain[1][0] = 2.0 * 0.3; // forward trunk acceleration swings joint 2
/// let mut out = OutputMatrices::zeros(3);
/// out.c_xdd[0][1] = 2.0 * 0.3; // the payload lags: x_p = -0.3 q_2
/// for i in 0..3 {
///     out.c_a[i][i] = -2.0;
/// }
/// let prediction = ArmPrediction {
///     model: ArmLinearModel::new(arm, out).unwrap(),
///     equilibrium_rad: [0.0, 0.3, -0.2],
///     payload_mass_kg: 2.0,
/// };
/// assert!(prediction.validate().is_ok());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ArmPrediction {
    /// The arm's linear model with the three hook-force outputs.
    pub model: ArmLinearModel,
    /// The joint angles at the carrying equilibrium \[rad\] (joints 1-3).
    pub equilibrium_rad: [f64; 3],
    /// The payload mass the model was made for \[kg\]; its weight is the hook force at the
    /// equilibrium.
    pub payload_mass_kg: f64,
}

impl ArmPrediction {
    /// Checks the output count, the equilibrium and the payload mass.
    pub fn validate(&self) -> Result<(), MpcConfigError> {
        let outputs = self.model.output_count();
        if outputs != 3 {
            return Err(MpcConfigError::OutOfRange(RangeError {
                field: "arm_prediction.model outputs",
                value: outputs as f64,
                allowed: "3 (the hook force's x, y, z)",
            }));
        }
        if let Some(q) = self.equilibrium_rad.iter().find(|q| !q.is_finite()) {
            return Err(MpcConfigError::OutOfRange(RangeError {
                field: "arm_prediction.equilibrium_rad",
                value: *q,
                allowed: "finite",
            }));
        }
        let m = self.payload_mass_kg;
        if !(m >= 0.0 && m.is_finite()) {
            return Err(MpcConfigError::OutOfRange(RangeError {
                field: "arm_prediction.payload_mass_kg",
                value: m,
                allowed: ">= 0 and finite",
            }));
        }
        Ok(())
    }
}

/// Step of the central differences of [`ArmPrediction::of_point_masses`], rad.
const POINT_MASS_STEP_RAD: f64 = 1e-6;
/// Newton iterations of the carrying equilibrium, and the torque residual that ends them.
const EQUILIBRIUM_ITERATIONS: usize = 50;
const EQUILIBRIUM_TOL_NM: f64 = 1e-10;

impl ArmPrediction {
    /// The arm's linear model made from its kinematics and masses alone ([`ArmParams`], the
    /// arm estimator's description), for a robot without a physics engine: every link a point
    /// mass at its centre of mass, the hook body and a payload of `payload_kg` point masses at
    /// the hook, the trunk level at the standing pose. The carrying equilibrium is found by
    /// Newton's method on the joints' torque balance (springs about `spring_ref_rad`, gravity
    /// of links, hook and payload); the matrices are the same first-order expansion a MuJoCo
    /// scene's linearisation makes, without the links' rotational inertia and the joints'
    /// armature (measured against the scene's in `pacc-sim`'s `arm_model` test).
    ///
    /// ```
    /// use pacc_mpc::arm::ArmParams;
    /// use pacc_mpc::mpc::ArmPrediction;
    ///
    /// let arm = ArmPrediction::of_point_masses(&ArmParams::pacc_default(), 2.0).unwrap();
    /// assert_eq!(arm.payload_mass_kg, 2.0);
    /// assert!(arm.equilibrium_rad[1] > 0.0); // the payload pulls link 2 down
    /// ```
    ///
    /// # Errors
    /// [`MpcConfigError::OutOfRange`] for invalid arm parameters or payload mass, a mass matrix
    /// that is not positive definite, or an equilibrium that Newton's method does not find
    /// (a joint that gravity overturns).
    pub fn of_point_masses(arm: &ArmParams, payload_kg: f64) -> Result<Self, MpcConfigError> {
        arm.validate().map_err(MpcConfigError::OutOfRange)?;
        if !(payload_kg >= 0.0 && payload_kg.is_finite()) {
            return Err(MpcConfigError::OutOfRange(RangeError {
                field: "payload_kg",
                value: payload_kg,
                allowed: ">= 0 and finite",
            }));
        }
        let h = POINT_MASS_STEP_RAD;
        let g_level = Vector3::new(0.0, 0.0, -GRAVITY_MPS2);
        let k_spring = Vector3::from(arm.stiffness_nm_per_rad);
        let q_ref = Vector3::from(arm.spring_ref_rad);
        // Gravity torques of links, hook and payload with gravity `g_b` in the trunk frame.
        let gravity_torque = |q: &Vector3<f64>, g_b: &Vector3<f64>| -> Vector3<f64> {
            let kin = arm.kinematics(&[q.x, q.y, q.z]);
            let links = Vector3::from(arm.gravity_torques_nm(&kin, g_b));
            links + kin.hook_jacobian_b().transpose() * (g_b * payload_kg)
        };
        let balance =
            |q: &Vector3<f64>| gravity_torque(q, &g_level) - k_spring.component_mul(&(q - q_ref));
        let jacobian = |f: &dyn Fn(&Vector3<f64>) -> Vector3<f64>, q: &Vector3<f64>| {
            let mut j = Matrix3::zeros();
            for c in 0..3 {
                let mut dq = Vector3::zeros();
                dq[c] = h;
                j.set_column(c, &((f(&(q + dq)) - f(&(q - dq))) / (2.0 * h)));
            }
            j
        };
        let mut q = q_ref;
        let mut residual = balance(&q);
        for _ in 0..EQUILIBRIUM_ITERATIONS {
            if residual.amax() < EQUILIBRIUM_TOL_NM {
                break;
            }
            // A joint without total stiffness (a free yaw joint) keeps its angle.
            let j = jacobian(&balance, &q) - Matrix3::identity() * 1e-12;
            let step = j.lu().solve(&residual).unwrap_or_else(Vector3::zeros);
            q -= step;
            residual = balance(&q);
        }
        let worst = residual.amax();
        if !worst.is_finite() || worst >= 1e-6 {
            return Err(MpcConfigError::OutOfRange(RangeError {
                field: "arm: carrying equilibrium, torque residual N m",
                value: residual.amax(),
                allowed: "a static equilibrium (< 1e-6 N m)",
            }));
        }
        let q_arr = [q.x, q.y, q.z];
        let kin = arm.kinematics(&q_arr);
        // Point masses and their Jacobians d p / d q (trunk frame).
        let point_jacobian = |point: &dyn Fn(&crate::arm::ArmKinematics) -> Vector3<f64>| {
            let mut j = Matrix3::zeros();
            for c in 0..3 {
                let (mut plus, mut minus) = (q_arr, q_arr);
                plus[c] += h;
                minus[c] -= h;
                let d = point(&arm.kinematics(&plus)) - point(&arm.kinematics(&minus));
                j.set_column(c, &(d / (2.0 * h)));
            }
            j
        };
        let mut points: Vec<(f64, Vector3<f64>, Matrix3<f64>)> = (0..3)
            .map(|i| {
                let jac = point_jacobian(&|k: &crate::arm::ArmKinematics| k.link_com_b_m[i]);
                (arm.links[i].mass_kg, kin.link_com_b_m[i], jac)
            })
            .collect();
        let hook_jac = kin.hook_jacobian_b();
        points.push((arm.hook_mass_kg + payload_kg, kin.hook_b_m, hook_jac));
        let mut mass = Matrix3::zeros();
        let mut ba_lin = Matrix3::zeros();
        let mut ba_ang = Matrix3::zeros();
        for (m, p, j) in &points {
            mass += *m * j.transpose() * j;
            // Minus the arm-to-trunk block of the mass matrix: a point moves by v + w x p.
            ba_lin -= *m * j.transpose();
            ba_ang += *m * j.transpose() * p.cross_matrix();
        }
        let stiffness =
            Matrix3::from_diagonal(&k_spring) - jacobian(&|x| gravity_torque(x, &g_level), &q);
        // Trunk rotation theta about its own axes: gravity in the trunk frame turns the other way.
        let mut bt = Matrix3::zeros();
        for c in 0..3 {
            let axis = Vector3::ith_axis(c);
            let g_at = |s: f64| {
                UnitQuaternion::from_axis_angle(&axis, s).inverse_transform_vector(&g_level)
            };
            let d = (gravity_torque(&q, &g_at(h)) - gravity_torque(&q, &g_at(-h))) / (2.0 * h);
            bt.set_column(c, &d);
        }
        let rows3 = |m: &Matrix3<f64>| -> [[f64; 3]; 3] {
            std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
        };
        let matrices = ArmMatrices {
            mass_kgm2: rows3(&(0.5 * (mass + mass.transpose()))),
            stiffness_nm_per_rad: rows3(&stiffness),
            damping_nms_per_rad: rows3(&Matrix3::from_diagonal(&Vector3::from(
                arm.damping_nms_per_rad,
            ))),
            base_acc_gain: std::array::from_fn(|r| {
                std::array::from_fn(|c| {
                    if c < 3 {
                        ba_lin[(r, c)]
                    } else {
                        ba_ang[(r, c - 3)]
                    }
                })
            }),
            base_rot_gain_nm_per_rad: rows3(&bt),
        };
        // The payload's force on the robot: -m_p (J q'' + a + alpha x p_hook).
        let mut outputs = OutputMatrices::zeros(3);
        let hook_x = kin.hook_b_m.cross_matrix();
        for r in 0..3 {
            for c in 0..3 {
                outputs.c_xdd[r][c] = -payload_kg * hook_jac[(r, c)];
                outputs.c_a[r][c] = if r == c { -payload_kg } else { 0.0 };
                outputs.c_a[r][3 + c] = payload_kg * hook_x[(r, c)];
            }
        }
        let model = ArmLinearModel::new(matrices, outputs).map_err(|e| {
            MpcConfigError::OutOfRange(RangeError {
                field: "arm: point-mass model",
                value: f64::NAN,
                allowed: match e {
                    pacc_metrics::ArmModelError::NotPositiveDefinite { .. } => {
                        "a positive definite mass matrix (every joint moves a mass)"
                    }
                    _ => "finite matrices",
                },
            })
        })?;
        Ok(Self {
            model,
            equilibrium_rad: q_arr,
            payload_mass_kg: payload_kg,
        })
    }
}

/// The arm model's matrices in the heading frame, and the rigid body's constants.
#[derive(Debug, Clone)]
pub(crate) struct ArmCoupling {
    mass_kg: f64,
    inertia_b_kgm2: Matrix3<f64>,
    m_inv: Matrix3<f64>,
    k: Matrix3<f64>,
    d: Matrix3<f64>,
    ba_lin: Matrix3<f64>,
    ba_ang: Matrix3<f64>,
    bt: Matrix3<f64>,
    cxdd: Matrix3<f64>,
    ca_lin: Matrix3<f64>,
    ca_ang: Matrix3<f64>,
    /// The hook's Jacobian with respect to the joints (heading frame), `-C_xdd / m_p`.
    hook_jac: Matrix3<f64>,
    pub equilibrium_rad: Vector3<f64>,
    /// The payload's weight on the robot, world frame \[N\].
    pub static_force_w_n: Vector3<f64>,
}

/// The parts of one step's model that depend on the heading and the hook lever only.
#[derive(Debug, Clone)]
pub(crate) struct ArmHeading {
    /// `Q = (I - dt/2 A)^-1`.
    q: MatX,
    /// `Phi = Q (I + dt/2 A)`.
    pub phi: MatX,
    /// `N^-1` of the acceleration system.
    n_inv: Mat6,
    /// `R_x`: the acceleration system's right-hand side per unit state.
    r_x: SMatrix<f64, 6, NXA>,
    /// Its constant part (gravity, the payload's weight, the pure moment).
    r_0: SVector<f64, 6>,
    /// `[W_a W_alpha]`: the hook force per unit trunk acceleration.
    w_acc: SMatrix<f64, 3, 6>,
    /// The quasi-static hook force per unit state (the trunk at rest).
    pub force_qs_x: SMatrix<f64, 3, NXA>,
    /// `T`: the joint accelerations per unit trunk acceleration.
    t_acc: SMatrix<f64, 3, 6>,
    dt_s: f64,
}

/// One step of the arm-aware model in the QP's explicit form, with its hook-force map.
#[derive(Debug, Clone)]
pub(crate) struct ArmStep {
    /// `X+ = phi X + gamma u + c`.
    pub phi: MatX,
    pub gamma: MatXU,
    pub c: VecX,
    /// Hook force fluctuation at the step's start: `dF = force_x X + force_u u + force_0` \[N\].
    pub force_x: SMatrix<f64, 3, NXA>,
    pub force_u: SMatrix<f64, 3, NU>,
    pub force_0: Vector3<f64>,
}

impl ArmStep {
    /// A step with no input coupling (for set-up patterns and buffers).
    pub fn zeros() -> Self {
        Self {
            phi: MatX::identity(),
            gamma: MatXU::zeros(),
            c: VecX::zeros(),
            force_x: SMatrix::zeros(),
            force_u: SMatrix::zeros(),
            force_0: Vector3::zeros(),
        }
    }
}

fn matrix3(rows: [[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| rows[r][c])
}

impl ArmCoupling {
    /// The coupling of `prediction` with a rigid body of `mass_kg` and body inertia
    /// `inertia_b_kgm2`.
    pub fn new(
        prediction: &ArmPrediction,
        mass_kg: f64,
        inertia_b_kgm2: &Matrix3<f64>,
    ) -> Result<Self, MpcConfigError> {
        prediction.validate()?;
        let arm = prediction.model.arm();
        let out = prediction.model.outputs();
        let mass = matrix3(arm.mass_kgm2);
        let m_sym = 0.5 * (mass + mass.transpose());
        let m_inv = m_sym
            .try_inverse()
            .ok_or(MpcConfigError::OutOfRange(RangeError {
                field: "arm_prediction.model mass_kgm2",
                value: m_sym.determinant(),
                allowed: "positive definite",
            }))?;
        let cols = |rows: &[[f64; 6]; 3], from: usize| Matrix3::from_fn(|r, c| rows[r][from + c]);
        let c_a: [[f64; 6]; 3] = [out.c_a[0], out.c_a[1], out.c_a[2]];
        let cxdd = matrix3([out.c_xdd[0], out.c_xdd[1], out.c_xdd[2]]);
        let m_p = prediction.payload_mass_kg;
        Ok(Self {
            mass_kg,
            inertia_b_kgm2: *inertia_b_kgm2,
            m_inv,
            k: matrix3(arm.stiffness_nm_per_rad),
            d: matrix3(arm.damping_nms_per_rad),
            ba_lin: cols(&arm.base_acc_gain, 0),
            ba_ang: cols(&arm.base_acc_gain, 3),
            bt: matrix3(arm.base_rot_gain_nm_per_rad),
            cxdd,
            ca_lin: cols(&c_a, 0),
            ca_ang: cols(&c_a, 3),
            hook_jac: if m_p > 0.0 {
                -cxdd / m_p
            } else {
                Matrix3::zeros()
            },
            equilibrium_rad: Vector3::from(prediction.equilibrium_rad),
            static_force_w_n: Vector3::new(0.0, 0.0, -m_p * GRAVITY_MPS2),
        })
    }

    /// The terminal weight of the arm's states at the end of the horizon: the payload's
    /// mechanical energy relative to the trunk, `1/2 m_p |J xi'|^2 + 1/2 xi' K_s xi` (kinetic,
    /// and the potential of the springs and of gravity, `K_s` the symmetric part of `K` with
    /// negative eigenvalues dropped), weighted by `w / m_p` per step over `horizon_steps`
    /// steps, `w` the trunk's velocity weight (mean over the axes): the payload's velocity
    /// relative to the trunk costs what the trunk's own velocity error costs, for one more
    /// horizon (the energy a plan leaves in a lightly damped arm outlasts the horizon). Without
    /// it the MPC treats the arm's motion as free and pumps a soft joint's slow mode to shape
    /// the hook force; as a stage cost it makes the trunk follow the swinging payload
    /// (`docs/controller.md`, "Profile `arm_aware`"). Zero without a payload.
    pub fn terminal_weight(
        &self,
        vel_weight: &Vector3<f64>,
        horizon_steps: usize,
    ) -> SMatrix<f64, 6, 6> {
        let mut w = SMatrix::<f64, 6, 6>::zeros();
        let m_p = -self.static_force_w_n.z / GRAVITY_MPS2;
        if m_p <= 0.0 {
            return w;
        }
        let per_energy = vel_weight.mean() / m_p * horizon_steps as f64;
        let j = self.hook_jac;
        let kinetic = j.transpose() * j * (m_p * per_energy);
        let k_sym = 0.5 * (self.k + self.k.transpose());
        let eig = k_sym.symmetric_eigen();
        let potential = eig.eigenvectors
            * Matrix3::from_diagonal(&eig.eigenvalues.map(|l| l.max(0.0)))
            * eig.eigenvectors.transpose()
            * per_energy;
        for r in 0..3 {
            for c in 0..3 {
                w[(r, c)] = 0.5 * (potential[(r, c)] + potential[(c, r)]);
                w[(3 + r, 3 + c)] = 0.5 * (kinetic[(r, c)] + kinetic[(c, r)]);
            }
        }
        w
    }

    /// The heading-dependent part of a step of `dt_s` at yaw `yaw_rad`, with the hook at
    /// `hook_lever_w_m` from the CoM, a pure external moment `torque_w_nm` and a constant
    /// force `offset_w_n` at the hook besides the payload's weight and the model's fluctuation
    /// (the correction to the measured force, see [`super::Mpc`]).
    pub fn heading(
        &self,
        dt_s: f64,
        yaw_rad: f64,
        hook_lever_w_m: &Vector3<f64>,
        torque_w_nm: &Vector3<f64>,
        offset_w_n: &Vector3<f64>,
    ) -> ArmHeading {
        let rz = *Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_rad).matrix();
        let rt = rz.transpose();
        let inertia_w = rz * self.inertia_b_kgm2 * rt;
        let lever_x = hook_lever_w_m.cross_matrix();
        let f_s = self.static_force_w_n;
        // dF = W_a a + W_alpha alpha + (quasi-static part R_r X).
        let cm = self.cxdd * self.m_inv;
        let w_a = rz * (cm * self.ba_lin + self.ca_lin) * rt;
        let w_alpha = rz * (cm * self.ba_ang + self.ca_ang) * rt;
        let w_theta = rz * cm * self.bt;
        let w_d = -rz * cm * self.d;
        let w_q = -rz * cm * self.k;
        let mut force_qs_x = SMatrix::<f64, 3, NXA>::zeros();
        for r in 0..3 {
            for c in 0..2 {
                force_qs_x[(r, RPY + c)] = w_theta[(r, c)];
            }
            for c in 0..3 {
                force_qs_x[(r, ARM_Q + c)] = w_q[(r, c)];
                force_qs_x[(r, ARM_DQ + c)] = w_d[(r, c)];
            }
        }
        // The acceleration system N (a, alpha) = B_f u + R_x X + r_0.
        let mut n = Mat6::zeros();
        let lw_a = lever_x * w_a;
        let lw_alpha = lever_x * w_alpha;
        for r in 0..3 {
            for c in 0..3 {
                let eye = if r == c { 1.0 } else { 0.0 };
                n[(r, c)] = self.mass_kg * eye - w_a[(r, c)];
                n[(r, 3 + c)] = -w_alpha[(r, c)];
                n[(3 + r, c)] = -lw_a[(r, c)];
                n[(3 + r, 3 + c)] = inertia_w[(r, c)] - lw_alpha[(r, c)];
            }
        }
        // N is the trunk's mass and inertia plus the payload's reaction: invertible for any
        // physical arm; a singular N (a model error) falls back to the rigid body alone.
        let n_inv = n.try_inverse().unwrap_or_else(|| {
            let mut d = Mat6::zeros();
            let i_inv = inertia_w.try_inverse().unwrap_or_else(Matrix3::identity);
            for r in 0..3 {
                d[(r, r)] = 1.0 / self.mass_kg;
                for c in 0..3 {
                    d[(3 + r, 3 + c)] = i_inv[(r, c)];
                }
            }
            d
        });
        let lever_qs = lever_x * force_qs_x;
        let weight_lever = -f_s.cross_matrix() * rz * self.hook_jac;
        let mut r_x = SMatrix::<f64, 6, NXA>::zeros();
        for r in 0..3 {
            for c in 0..NXA {
                r_x[(r, c)] = force_qs_x[(r, c)];
                r_x[(3 + r, c)] = lever_qs[(r, c)];
            }
            for c in 0..3 {
                r_x[(3 + r, ARM_Q + c)] += weight_lever[(r, c)];
            }
        }
        let gravity = Vector3::new(0.0, 0.0, -GRAVITY_MPS2 * self.mass_kg);
        let f_held = f_s + offset_w_n;
        let moment = hook_lever_w_m.cross(&f_held) + torque_w_nm;
        let mut r_0 = SVector::<f64, 6>::zeros();
        for r in 0..3 {
            r_0[r] = gravity[r] + f_held[r];
            r_0[3 + r] = moment[r];
        }
        let mut w_acc = SMatrix::<f64, 3, 6>::zeros();
        let mut t_acc = SMatrix::<f64, 3, 6>::zeros();
        let t_lin = self.m_inv * self.ba_lin * rt;
        let t_ang = self.m_inv * self.ba_ang * rt;
        for r in 0..3 {
            for c in 0..3 {
                w_acc[(r, c)] = w_a[(r, c)];
                w_acc[(r, 3 + c)] = w_alpha[(r, c)];
                t_acc[(r, c)] = t_lin[(r, c)];
                t_acc[(r, 3 + c)] = t_ang[(r, c)];
            }
        }
        // The continuous A: kinematic rows, the accelerations' state part, the arm's own terms.
        let mut a = MatX::zeros();
        for r in 0..3 {
            for c in 0..3 {
                a[(RPY + r, ANGVEL + c)] = rt[(r, c)];
            }
            a[(POS + r, VEL + r)] = 1.0;
            a[(ARM_Q + r, ARM_DQ + r)] = 1.0;
        }
        let acc_x = n_inv * r_x;
        let arm_x = t_acc * acc_x;
        let mk = -self.m_inv * self.k;
        let md = -self.m_inv * self.d;
        let mt = self.m_inv * self.bt;
        for c in 0..NXA {
            for r in 0..3 {
                a[(VEL + r, c)] = acc_x[(r, c)];
                a[(ANGVEL + r, c)] = acc_x[(3 + r, c)];
                a[(ARM_DQ + r, c)] = arm_x[(r, c)];
            }
        }
        for r in 0..3 {
            for c in 0..3 {
                a[(ARM_DQ + r, ARM_Q + c)] += mk[(r, c)];
                a[(ARM_DQ + r, ARM_DQ + c)] += md[(r, c)];
            }
            for c in 0..2 {
                a[(ARM_DQ + r, RPY + c)] += mt[(r, c)];
            }
        }
        let half = 0.5 * dt_s * a;
        let eye = MatX::identity();
        let q = (eye - half).try_inverse().unwrap_or(eye);
        let phi = q * (eye + half);
        ArmHeading {
            q,
            phi,
            n_inv,
            r_x,
            r_0,
            w_acc,
            force_qs_x,
            t_acc,
            dt_s,
        }
    }
}

impl ArmHeading {
    /// The step with the feet at `foot_lever_w_m` from the CoM and the planned `contact`;
    /// written into `out`.
    pub fn step(&self, foot_lever_w_m: &[Vector3<f64>; 4], contact: &[bool; 4], out: &mut ArmStep) {
        let mut b_f = SMatrix::<f64, 6, NU>::zeros();
        for leg in 0..4 {
            if !contact[leg] {
                continue;
            }
            let lever = foot_lever_w_m[leg].cross_matrix();
            for r in 0..3 {
                b_f[(r, 3 * leg + r)] = 1.0;
                for c in 0..3 {
                    b_f[(3 + r, 3 * leg + c)] = lever[(r, c)];
                }
            }
        }
        let acc_u = self.n_inv * b_f;
        let acc_0 = self.n_inv * self.r_0;
        let arm_u = self.t_acc * acc_u;
        let arm_0 = self.t_acc * acc_0;
        let mut b = MatXU::zeros();
        let mut c = VecX::zeros();
        for r in 0..3 {
            for col in 0..NU {
                b[(VEL + r, col)] = acc_u[(r, col)];
                b[(ANGVEL + r, col)] = acc_u[(3 + r, col)];
                b[(ARM_DQ + r, col)] = arm_u[(r, col)];
            }
            c[VEL + r] = acc_0[r];
            c[ANGVEL + r] = acc_0[3 + r];
            c[ARM_DQ + r] = arm_0[r];
        }
        out.phi = self.phi;
        out.gamma = self.dt_s * self.q * b;
        out.c = self.dt_s * self.q * c;
        out.force_x = self.w_acc * self.n_inv * self.r_x + self.force_qs_x;
        out.force_u = self.w_acc * acc_u;
        out.force_0 = self.w_acc * acc_0;
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A 2 kg payload 0.3 m below a pitch joint, stiff in the other two.
    fn pendulum(stiffness: f64, damping: f64) -> ArmPrediction {
        let (m_p, l) = (2.0, 0.3);
        let mut arm = ArmMatrices::decoupled(
            [0.05, m_p * l * l, 0.05],
            [1e3, stiffness, 1e3],
            [1.0, damping, 1.0],
        );
        arm.base_acc_gain[1][0] = m_p * l;
        let mut out = OutputMatrices::zeros(3);
        out.c_xdd[0][1] = m_p * l;
        for i in 0..3 {
            out.c_a[i][i] = -m_p;
        }
        ArmPrediction {
            model: ArmLinearModel::new(arm, out).unwrap(),
            equilibrium_rad: [0.0; 3],
            payload_mass_kg: m_p,
        }
    }

    /// A step at yaw `yaw_rad` with the hook at the CoM and one foot, under the CoM, carrying
    /// the forces (no moment from the legs).
    fn one_foot_under_the_com(
        coupling: &ArmCoupling,
        dt_s: f64,
        yaw_rad: f64,
    ) -> (ArmHeading, ArmStep) {
        let zero = Vector3::zeros();
        let heading = coupling.heading(dt_s, yaw_rad, &zero, &zero, &zero);
        let mut step = ArmStep::zeros();
        heading.step(&[zero; 4], &[true, false, false, false], &mut step);
        (heading, step)
    }

    /// A 2 kg payload 0.5 m ahead of the yaw joint and 0.3 m below pitch joint 2, lightly
    /// damped (both joints couple into the hook force).
    pub(in crate::mpc) fn two_joint_arm() -> ArmPrediction {
        let m_p = 2.0;
        let (ahead, below) = (0.5, 0.3);
        let mut arm = ArmMatrices::decoupled(
            [m_p * ahead * ahead, m_p * below * below, 0.05],
            [20.0, 12.0, 1e3],
            [0.3, 0.2, 1.0],
        );
        // Lateral trunk acceleration turns the yaw joint against it; forward acceleration
        // swings the payload back (q_2 > 0).
        arm.base_acc_gain[0][1] = -m_p * ahead;
        arm.base_acc_gain[1][0] = m_p * below;
        let mut out = OutputMatrices::zeros(3);
        out.c_xdd[0][1] = m_p * below;
        out.c_xdd[1][0] = -m_p * ahead;
        for i in 0..3 {
            out.c_a[i][i] = -m_p;
        }
        ArmPrediction {
            model: ArmLinearModel::new(arm, out).unwrap(),
            equilibrium_rad: [0.0, 0.2, 0.0],
            payload_mass_kg: m_p,
        }
    }

    #[test]
    fn prescribed_trunk_motion_gives_the_linear_models_hook_force() {
        // A trunk so heavy that the payload does not move it, driven by leg forces (levers zero)
        // to a known acceleration: the predicted joint angles and hook force are the arm's linear
        // model's steady-state response to that motion (pacc_metrics' frequency-domain
        // prediction), over whole periods once the start-up transient has decayed.
        let arm = two_joint_arm();
        let mass = 1e8;
        let coupling = ArmCoupling::new(&arm, mass, &(1e8 * Matrix3::identity())).unwrap();
        let (dt, f_hz): (f64, f64) = (0.005, 1.25);
        let period = (1.0 / (f_hz * dt)).round() as usize;
        let (heading, step) = one_foot_under_the_com(&coupling, dt, 0.3);
        let omega = 2.0 * std::f64::consts::PI / (period as f64 * dt);
        let (warm, record) = (60 * period, 4 * period);
        let mut x = VecX::zeros();
        let (mut inputs, mut joints, mut forces) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..warm + record {
            let t = (k as f64 + 0.5) * dt;
            let acc_w = Vector3::new(0.4 * (omega * t).sin(), 0.3 * (omega * t).cos(), 0.0);
            let f =
                mass * (acc_w + Vector3::new(0.0, 0.0, GRAVITY_MPS2)) - coupling.static_force_w_n;
            let u = SVector::<f64, NU>::from_fn(|i, _| if i < 3 { f[i] } else { 0.0 });
            let next = heading.phi * x + step.gamma * u + step.c;
            // Compared at the step's midpoint, the time of its (held) acceleration.
            let mid = 0.5 * (x + next);
            let df = step.force_x * mid + step.force_u * u + step.force_0;
            if k >= warm {
                // The model's inputs are in the heading frame (yaw 0.3 rad).
                let a_w = (next.fixed_rows::<3>(VEL) - x.fixed_rows::<3>(VEL)) / dt;
                let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
                let a_h = rz.inverse() * a_w;
                let df_h = rz.inverse() * df;
                inputs.push([a_h.x, a_h.y, a_h.z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
                joints.push([mid[ARM_Q], mid[ARM_Q + 1], mid[ARM_Q + 2]]);
                forces.push([df_h.x, df_h.y, df_h.z]);
            }
            x = next;
        }
        let expected = arm.model.predict(&inputs, dt).unwrap();
        let mean = |v: &[[f64; 3]], j: usize| v.iter().map(|r| r[j]).sum::<f64>() / v.len() as f64;
        for j in 0..2 {
            let scale = expected.rms_x()[j];
            let m = mean(&joints, j);
            let worst = joints
                .iter()
                .zip(expected.x_rad())
                .map(|(a, b)| (a[j] - m - b[j]).abs())
                .fold(0.0, f64::max);
            assert!(scale > 1e-3, "joint {j} not driven: {scale}");
            assert!(
                worst < 0.01 * scale,
                "joint {j}: error {worst} of {scale} rad"
            );
        }
        for i in 0..2 {
            let scale = expected.rms_y()[i];
            let m = mean(&forces, i);
            let worst = forces
                .iter()
                .zip(expected.y())
                .map(|(a, b)| (a[i] - m - b[i]).abs())
                .fold(0.0, f64::max);
            assert!(scale > 0.1, "force {i} not driven: {scale} N");
            assert!(
                worst < 0.01 * scale,
                "force {i}: error {worst} of {scale} N"
            );
        }
    }

    #[test]
    fn stiff_arm_adds_the_payload_to_the_trunk_mass() {
        // With a nearly rigid arm the payload moves with the trunk: a horizontal force F on the
        // feet accelerates trunk and payload together, a = F / (m + m_p).
        let arm = pendulum(1e7, 1e3);
        let mass = 20.0;
        let coupling = ArmCoupling::new(&arm, mass, &Matrix3::identity()).unwrap();
        let (heading, step) = one_foot_under_the_com(&coupling, 1e-3, 0.0);
        let mut x = VecX::zeros();
        let mut u = SVector::<f64, NU>::zeros();
        u[0] = 10.0; // forward
        u[2] = (mass + 2.0) * GRAVITY_MPS2; // weight of trunk and payload
        for _ in 0..100 {
            x = heading.phi * x + step.gamma * u + step.c;
        }
        let a = x[VEL] / 0.1;
        assert!((a - 10.0 / 22.0).abs() < 2e-3 * 10.0 / 22.0, "a = {a}");
        assert!(x[VEL + 2].abs() < 1e-9, "vertical {}", x[VEL + 2]);
    }

    #[test]
    fn free_payload_oscillates_undamped_at_its_frequency() {
        // Trunk held at rest (forces balance the weight), the joint displaced: the trapezoidal
        // rule keeps the amplitude of an undamped oscillation.
        let arm = pendulum(30.0, 0.0);
        let coupling = ArmCoupling::new(&arm, 1e6, &(1e6 * Matrix3::identity())).unwrap();
        let heading = coupling.heading(
            0.01,
            0.0,
            &Vector3::zeros(),
            &Vector3::zeros(),
            &Vector3::zeros(),
        );
        let mut x = VecX::zeros();
        x[ARM_Q + 1] = 0.1;
        let mut step = ArmStep::zeros();
        heading.step(&[Vector3::zeros(); 4], &[false; 4], &mut step);
        let mut peak: f64 = 0.0;
        for k in 0..2000 {
            x = heading.phi * x;
            if k > 1000 {
                peak = peak.max(x[ARM_Q + 1].abs());
            }
        }
        assert!((peak - 0.1).abs() < 2e-3, "amplitude {peak}");
    }
}
