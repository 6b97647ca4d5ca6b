//! The linear single-rigid-body model of one prediction step.
//!
//! Continuous model (convex MPC of Di Carlo et al. 2018), linearised about the reference yaw
//! `psi` of the step (small roll and pitch):
//!
//! ```text
//! rpy' = Rz(psi)^T w
//! p'   = v
//! w'   = I_w^-1 (sum_i s_i r_i x f_i + tau_e),   I_w = Rz(psi) I_b Rz(psi)^T
//! v'   = sum_i s_i f_i / m + g + f_e / m
//! ```
//!
//! with `r_i` the lever from the CoM to foot i, `s_i` the planned contact, `f_e` the external
//! force and `tau_e = r_e x f_e + tau_ext` its moment about the CoM. The gyroscopic term
//! `w x I w` is dropped, as in Di Carlo et al. With the forces constant over a step, w and v
//! are linear in time and rpy, p quadratic, so the discretisation below is exact (zero-order
//! hold):
//!
//! ```text
//! w+   = w + dt I_w^-1 (sum_i s_i r_i x f_i + tau_e)      v+ = v + dt (sum_i s_i f_i / m + g + f_e / m)
//! rpy+ = rpy + dt/2 Rz^T (w + w+)                         p+ = p + dt/2 (v + v+)
//! ```
//!
//! The trapezoidal form of the attitude and position rows is the same as the usual
//! `x+ = (I + dt A) x + (dt I + dt^2/2 A) B u`, but couples the forces only to the velocity
//! rows, which keeps the KKT factor sparser. The constant gravity state of Di Carlo et al.'s
//! formulation is carried as an affine term instead (same model, one state fewer).

use super::error::{check_range, MpcConfigError};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// Number of states: roll, pitch, yaw, CoM position, angular velocity, CoM velocity.
pub const NX: usize = 12;
/// Number of inputs: the ground reaction force (world frame) of each of the four legs.
pub const NU: usize = 12;
/// Offset of roll/pitch/yaw in the state vector.
pub(crate) const RPY: usize = 0;
/// Offset of the CoM position (world) in the state vector.
pub(crate) const POS: usize = 3;
/// Offset of the angular velocity (world) in the state vector.
pub(crate) const ANGVEL: usize = 6;
/// Offset of the CoM velocity (world) in the state vector.
pub(crate) const VEL: usize = 9;

/// Gravitational acceleration \[m/s^2\], acting along -z of the world.
pub use pacc_check::GRAVITY_MPS2;

/// Single-rigid-body parameters of the whole robot (trunk, legs and arm; not the payload).
#[derive(Debug, Clone, PartialEq)]
pub struct SrbdParams {
    /// Total mass \[kg\]. Must be positive and finite.
    pub mass_kg: f64,
    /// Rotational inertia about the CoM, in the body frame \[kg m^2\]. Must be symmetric
    /// positive definite.
    pub inertia_b_kgm2: Matrix3<f64>,
}

impl SrbdParams {
    /// Aliengo with the passive arm (24.638 kg + 1.408 kg) and the SRBD inertia of that assembly,
    /// diag (0.25, 1.5, 1.55) kg m^2. Useful for examples and tests.
    pub fn aliengo_with_arm() -> Self {
        Self {
            mass_kg: 26.046,
            inertia_b_kgm2: Matrix3::from_diagonal(&Vector3::new(0.25, 1.5, 1.55)),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), MpcConfigError> {
        check_range("srbd.mass_kg", self.mass_kg, "> 0", |v| v > 0.0)?;
        let i = &self.inertia_b_kgm2;
        if i.iter().any(|v| !v.is_finite()) {
            return Err(MpcConfigError::InertiaNotPositiveDefinite {
                min_eigenvalue: f64::NAN,
            });
        }
        let asym = (i - i.transpose()).abs().max();
        if asym > 1e-9 * i.abs().max().max(1.0) {
            return Err(MpcConfigError::InertiaNotSymmetric {
                max_asymmetry: asym,
            });
        }
        let min_eig = i.symmetric_eigenvalues().min();
        if min_eig.is_nan() || min_eig <= 0.0 {
            return Err(MpcConfigError::InertiaNotPositiveDefinite {
                min_eigenvalue: min_eig,
            });
        }
        Ok(())
    }
}

/// State of the single rigid body.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SrbdState {
    /// Roll, pitch, yaw (ZYX Euler angles) of the trunk \[rad\].
    pub rpy_rad: Vector3<f64>,
    /// CoM position, world frame \[m\].
    pub com_pos_w_m: Vector3<f64>,
    /// Angular velocity, world frame \[rad/s\].
    pub angvel_w_radps: Vector3<f64>,
    /// CoM velocity, world frame \[m/s\].
    pub com_vel_w_mps: Vector3<f64>,
}

/// The MPC's 12-vector layout (rpy, CoM position, angular velocity, CoM velocity) of four
/// 3-vectors: the state itself, or anything indexed like it (its cost weights).
pub(crate) fn pack_state(
    rpy: &Vector3<f64>,
    pos: &Vector3<f64>,
    angvel: &Vector3<f64>,
    vel: &Vector3<f64>,
) -> [f64; NX] {
    let mut x = [0.0; NX];
    for j in 0..3 {
        x[RPY + j] = rpy[j];
        x[POS + j] = pos[j];
        x[ANGVEL + j] = angvel[j];
        x[VEL + j] = vel[j];
    }
    x
}

impl SrbdState {
    /// The state as the MPC's 12-vector (rpy, p, w, v).
    pub fn to_array(&self) -> [f64; NX] {
        pack_state(
            &self.rpy_rad,
            &self.com_pos_w_m,
            &self.angvel_w_radps,
            &self.com_vel_w_mps,
        )
    }

    /// The state from the MPC's 12-vector (rpy, p, w, v).
    pub fn from_slice(x: &[f64]) -> Self {
        let v = |o: usize| Vector3::new(x[o], x[o + 1], x[o + 2]);
        Self {
            rpy_rad: v(RPY),
            com_pos_w_m: v(POS),
            angvel_w_radps: v(ANGVEL),
            com_vel_w_mps: v(VEL),
        }
    }
}

/// Input blocks of one leg in one step: the leg force's effect on the next angular and
/// linear velocity (the attitude and position rows do not see the forces directly, see
/// [`StepModel`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LegBlocks {
    /// d w+ / d f_i.
    pub angvel: Matrix3<f64>,
    /// d v+ / d f_i = vel * identity.
    pub vel: f64,
}

/// External wrench acting on the body, held over the horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ExtWrench {
    /// Force on the robot, world frame \[N\].
    pub force_w: Vector3<f64>,
    /// Its moment about the CoM plus any pure moment, world frame \[N m\].
    pub moment_w: Vector3<f64>,
}

/// Exact discrete model of one prediction step (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepModel {
    /// Step duration \[s\].
    pub dt_s: f64,
    /// Total mass \[kg\].
    pub mass_kg: f64,
    /// Rz(psi)^T: maps the world angular velocity to Euler-angle rates (small roll/pitch).
    pub rpy_rate_from_angvel: Matrix3<f64>,
    /// Inverse world-frame inertia Rz I_b^-1 Rz^T \[1/(kg m^2)\].
    pub inertia_inv_w: Matrix3<f64>,
    /// Lever from the CoM to each foot, world frame \[m\].
    pub foot_lever_w: [Vector3<f64>; 4],
    /// Planned contact of each leg during the step.
    pub contact: [bool; 4],
    /// Linear acceleration not due to the legs: g + f_e / m \[m/s^2\].
    pub accel_ext_w: Vector3<f64>,
    /// Angular acceleration not due to the legs: I_w^-1 tau_e \[rad/s^2\].
    pub angaccel_ext_w: Vector3<f64>,
}

impl StepModel {
    /// Model of one step linearised about yaw `yaw_rad`, with levers `foot_lever_w` from the
    /// CoM to the feet and the external wrench `ext`.
    pub fn new(
        srbd: &SrbdParams,
        inertia_inv_b: &Matrix3<f64>,
        dt_s: f64,
        yaw_rad: f64,
        foot_lever_w: [Vector3<f64>; 4],
        contact: [bool; 4],
        ext: &ExtWrench,
    ) -> Self {
        let rz = *Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_rad).matrix();
        let inertia_inv_w = rz * inertia_inv_b * rz.transpose();
        Self {
            dt_s,
            mass_kg: srbd.mass_kg,
            rpy_rate_from_angvel: rz.transpose(),
            inertia_inv_w,
            foot_lever_w,
            contact,
            accel_ext_w: Vector3::new(0.0, 0.0, -GRAVITY_MPS2) + ext.force_w / srbd.mass_kg,
            angaccel_ext_w: inertia_inv_w * ext.moment_w,
        }
    }

    /// Input blocks of leg `leg`; zero for a leg in swing (its force does not act).
    pub(crate) fn leg_blocks(&self, leg: usize) -> LegBlocks {
        if !self.contact[leg] {
            return LegBlocks {
                angvel: Matrix3::zeros(),
                vel: 0.0,
            };
        }
        let dt = self.dt_s;
        LegBlocks {
            angvel: self.inertia_inv_w * self.foot_lever_w[leg].cross_matrix() * dt,
            vel: dt / self.mass_kg,
        }
    }

    /// Affine term of the velocity rows (gravity and the external wrench): (w+, v+) offsets.
    pub(crate) fn velocity_affine(&self) -> (Vector3<f64>, Vector3<f64>) {
        (
            self.angaccel_ext_w * self.dt_s,
            self.accel_ext_w * self.dt_s,
        )
    }
}
