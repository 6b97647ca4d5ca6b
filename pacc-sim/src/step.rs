//! The one record of a physics step ([`StepRecord`]): what the simulator's truth, the study's
//! measurements on it (ZMP, support polygon, margins, centre of pressure) and the controller's
//! outputs were on that step. It is declared once; every consumer reads it: the run metrics,
//! the event windows, the locomotion and excitation statistics, the termination policy, the
//! Python bindings and the log, whose channels' messages and JSON Schemas are generated from
//! this declaration.
//!
//! Nothing here refers to the simulator or to controller types (the support kind is the
//! metrics' own): the plant fills the truth ([`crate::plant::Plant::record`]), [`StepRecord::measure`]
//! the measurements, the episode loop the controller's part. Units are SI; `_w` is the world
//! frame (x forward, y left, z up, ground at z = 0), `_b` the trunk (base) frame. Per-leg arrays
//! are ordered FL, FR, RL, RR and per-leg joints hip (abduction), thigh, calf.
//!
//! Instant: every field is of the state the step started from (`time_s`), the state the
//! applied torques acted on: MuJoCo's contact forces, centre of mass, hook and payload
//! quantities (and with them the ZMP and the margins) and the joints and the trunk's pose and
//! twist, read before the step.

use pacc_gait::Leg;
pub use pacc_metrics::SupportKind;

use crate::log::channel::Topic;
use crate::log::record::step_record;
pub use crate::log::record::{SupportPolygon, SupportShape, MAX_SUPPORT_POINTS};
use pacc_metrics::{
    GroundReaction, PressureSample, SignedMargin, SupportPolygon as Support, Zmp, ZmpConfig,
    ZmpInput, GRAVITY_W_MPS2,
};

/// Number of leg joints (4 legs x hip, thigh, calf).
pub const N_LEG_JOINTS: usize = 12;
/// Number of passive-arm joints (yaw, pitch, pitch).
pub const N_ARM_JOINTS: usize = 3;

step_record! {
    /// Everything known of one physics step, declared once: the fields below are the record's,
    /// grouped by the JSON channel of the log that carries them (`plain`: none); each channel's
    /// message and JSON Schema are generated from this list (the doc comment of a field is its
    /// schema's description).
    ///
    /// The robot's body poses for `/tf` are passed next to the record
    /// ([`crate::log::RunLogger::log_with_bodies`]); the leg joints go to `/joint_states`.
    ///
    /// [`Default`] is a robot at rest at the world origin with an identity orientation, every
    /// other quantity zero and no support.
    plain {
        /// Simulation time (s), finite and >= 0; it becomes the messages' log time.
        time_s: f64 = 0.0,
        /// Leg joint positions (rad), FL, FR, RL, RR x hip, thigh, calf.
        joint_q_rad: [f64; N_LEG_JOINTS] = [0.0; N_LEG_JOINTS],
        /// Leg joint velocities (rad/s), same order.
        joint_dq_radps: [f64; N_LEG_JOINTS] = [0.0; N_LEG_JOINTS],
        /// Leg joint torques applied (N m), same order.
        joint_tau_nm: [f64; N_LEG_JOINTS] = [0.0; N_LEG_JOINTS],
        /// Acceleration of com_pos_w_m, world frame (m/s^2).
        com_acc_w_mps2: [f64; 3] = [0.0; 3],
        /// Acceleration of payload_pos_w_m, world frame (m/s^2).
        payload_acc_w_mps2: [f64; 3] = [0.0; 3],
        /// Ground point of each foot, world frame (m): the mean of its contact points when in
        /// contact, else its centre projected on the ground.
        foot_ground_w_m: [[f64; 3]; Leg::COUNT] = [[0.0; 3]; Leg::COUNT],
        /// Where push_force_w_n acts (the trunk's centre of mass), world frame (m).
        push_point_w_m: [f64; 3] = [0.0; 3],
        /// The payload touches the floor.
        payload_on_floor: bool = false,
        /// An MPC solve was done on this step (then `/mpc` carries the `mpc_*` fields).
        mpc_solved: bool = false,
        /// The run has disturbance events (then `/disturbance` is written).
        has_events: bool = false,
    }

    /// Trunk pose and twist and the robot's centre of mass (payload excluded).
    channel Base Base {
        /// Trunk origin, world frame (m).
        base_pos_w_m: [f64; 3] = [0.0; 3],
        /// Trunk orientation, world from body, as a unit quaternion (w, x, y, z).
        base_quat_wxyz: [f64; 4] = [1.0, 0.0, 0.0, 0.0],
        /// Roll, pitch, yaw (rad), Z-Y-X Euler angles of base_quat_wxyz.
        base_rpy_rad: [f64; 3] = [0.0; 3],
        /// Trunk linear velocity, world frame (m/s).
        base_linvel_w_mps: [f64; 3] = [0.0; 3],
        /// Trunk angular velocity, body frame (rad/s).
        base_angvel_b_radps: [f64; 3] = [0.0; 3],
        /// Centre of mass of the robot without the payload, world frame (m).
        com_pos_w_m: [f64; 3] = [0.0; 3],
    }

    /// Passive arm joint states, hook and payload positions.
    channel Arm Arm {
        /// Passive-arm joint positions (rad): joint 1 (yaw), 2, 3 (pitch).
        arm_q_rad: [f64; N_ARM_JOINTS] = [0.0; N_ARM_JOINTS],
        /// Passive-arm joint velocities (rad/s).
        arm_dq_radps: [f64; N_ARM_JOINTS] = [0.0; N_ARM_JOINTS],
        /// Hook position, world frame (m).
        hook_pos_w_m: [f64; 3] = [0.0; 3],
        /// Payload centre of mass, world frame (m).
        payload_pos_w_m: [f64; 3] = [0.0; 3],
    }

    /// Force on the robot at the hook: the simulator's and the controller's estimate.
    channel HookForce HookForce {
        /// Force on the robot at the hook in the simulator, world frame (N).
        hook_force_w_n: [f64; 3] = [0.0; 3],
        /// Force on the robot at the hook estimated by the controller, world frame (N).
        hook_force_estimate_w_n: [f64; 3] = [0.0; 3],
    }
    derived {
        /// Horizontal magnitude of hook_force_w_n (N).
        hook_force_xy_n: f64 = |f| f.hook_force_w_n[0].hypot(f.hook_force_w_n[1]),
        /// Horizontal magnitude of hook_force_estimate_w_n (N).
        hook_force_estimate_xy_n: f64 =
            |f| f.hook_force_estimate_w_n[0].hypot(f.hook_force_estimate_w_n[1]),
    }

    /// ZMP (simulator and controller estimate), centre of pressure, margins and support polygon.
    channel Zmp Zmp {
        /// ZMP on the ground from the simulator, world frame (m); null when undefined.
        zmp_w_m: Option<[f64; 2]> = None,
        /// ZMP with the controller's hook-force estimate, world frame (m); null when undefined.
        zmp_estimate_w_m: Option<[f64; 2]> = None,
        /// Signed distance from zmp_w_m to the support boundary (m), > 0 inside.
        zmp_margin_m: Option<f64> = None,
        /// Centre of pressure of the feet's contact forces, world frame (m); null without
        /// normal load.
        cop_w_m: Option<[f64; 2]> = None,
        /// Signed distance from cop_w_m to the support boundary (m), > 0 inside.
        cop_margin_m: Option<f64> = None,
        /// Horizontal distance between zmp_w_m and cop_w_m (m); null when either is undefined.
        zmp_cop_distance_m: Option<f64> = None,
        /// Margin of the ZMP with the hook force replaced by the payload's weight (m).
        static_hook_margin_m: Option<f64> = None,
        /// Margin of the cart-table ZMP (robot and payload as one point mass at the trunk's
        /// height, from the contact forces) (m).
        cart_zmp_margin_m: Option<f64> = None,
        /// Shape of the support region.
        support_kind: SupportShape = SupportShape(SupportKind::None),
        /// Support polygon vertices on the ground, world frame (m).
        support_polygon_w_m: SupportPolygon = SupportPolygon::default(),
    }

    /// Foot contacts, foot positions and ground reaction forces, legs FL, FR, RL, RR.
    channel Contacts Contacts {
        /// Feet in contact in the simulator (a foot with less than 1 mN of normal force is not).
        contact: [bool; Leg::COUNT] = [false; Leg::COUNT],
        /// Feet planned in stance by the gait.
        contact_planned: [bool; Leg::COUNT] = [false; Leg::COUNT],
        /// Foot centres, world frame (m).
        feet_pos_w_m: [[f64; 3]; Leg::COUNT] = [[0.0; 3]; Leg::COUNT],
        /// Ground reaction force on each foot in the simulator, world frame (N).
        grf_w_n: [[f64; 3]; Leg::COUNT] = [[0.0; 3]; Leg::COUNT],
        /// Ground reaction force on each foot planned by the MPC, world frame (N).
        grf_mpc_w_n: [[f64; 3]; Leg::COUNT] = [[0.0; 3]; Leg::COUNT],
    }

    /// What the scenario's events apply on this step.
    channel Disturbance Disturbance {
        /// Push on the trunk at its centre of mass, world frame (N).
        push_force_w_n: [f64; 3] = [0.0; 3],
        /// Force of a hook impulse on the payload at the hook, world frame (N).
        hook_impulse_force_w_n: [f64; 3] = [0.0; 3],
        /// Payload mass (kg).
        payload_mass_kg: f64 = 0.0,
        /// Some event acts on this step.
        event_active: bool = false,
    }

    /// Statistics of one MPC solve (written on the steps with a solve, `mpc_solved`).
    channel Mpc Mpc {
        /// Wall-clock solve time (us).
        mpc_solve_time_us: f64 = 0.0,
        /// Solver iterations.
        mpc_iterations: u32 = 0,
        /// Solver status (`solved`, `almost_solved` or the reason of a failure).
        mpc_status: &'static str = "none",
        /// Failed MPC solves since the start of the run.
        mpc_failures_total: u64 = 0,
    }
}

impl StepRecord {
    /// The valid support-polygon vertices (at most [`MAX_SUPPORT_POINTS`]).
    pub fn support_points(&self) -> &[[f64; 2]] {
        self.support_polygon_w_m.points()
    }

    /// Roll of the trunk (rad), `base_rpy_rad[0]`.
    pub fn roll_rad(&self) -> f64 {
        self.base_rpy_rad[0]
    }

    /// Pitch of the trunk (rad), `base_rpy_rad[1]`.
    pub fn pitch_rad(&self) -> f64 {
        self.base_rpy_rad[1]
    }

    /// Yaw of the trunk (rad), `base_rpy_rad[2]`.
    pub fn yaw_rad(&self) -> f64 {
        self.base_rpy_rad[2]
    }

    /// The ZMP's margin with the kind of support it was measured against.
    pub fn zmp_margin(&self) -> SignedMargin {
        self.margin(self.zmp_margin_m)
    }

    /// The support seen through the true contact forces (the `cop_*`, `static_hook_*` and
    /// `cart_zmp_*` fields) as the metrics take it.
    pub fn pressure(&self) -> PressureSample {
        PressureSample {
            cop_margin: self.margin(self.cop_margin_m),
            zmp_cop_distance_m: self.zmp_cop_distance_m,
            static_hook_margin: self.margin(self.static_hook_margin_m),
            cart_zmp_margin: self.margin(self.cart_zmp_margin_m),
        }
    }

    fn margin(&self, margin_m: Option<f64>) -> SignedMargin {
        SignedMargin {
            kind: self.support_kind.0,
            margin_m,
        }
    }

    /// The metrics' sample of this step.
    pub fn metrics_sample(&self) -> pacc_metrics::MetricsSample {
        pacc_metrics::MetricsSample {
            time_s: self.time_s,
            arm_q_rad: self.arm_q_rad,
            hook_force_w_n: self.hook_force_w_n,
            zmp_margin: self.zmp_margin(),
            pressure: Some(self.pressure()),
        }
    }

    /// The ZMP's input of this step for a robot of `robot_mass_kg` (without the payload): its
    /// centre of mass and acceleration, the payload's force on it at the hook and an event's
    /// push on the trunk.
    pub fn zmp_input(&self, robot_mass_kg: f64) -> ZmpInput {
        ZmpInput {
            robot_mass_kg,
            com_w_m: self.com_pos_w_m,
            com_acc_w_mps2: self.com_acc_w_mps2,
            hook_force_w_n: self.hook_force_w_n,
            hook_w_m: self.hook_pos_w_m,
            push_force_w_n: self.push_force_w_n,
            push_point_w_m: self.push_point_w_m,
        }
    }

    /// Fills the measurements from the truth fields: the ZMP, the support polygon of the feet
    /// in contact and the ZMP's margin to it, the contact forces' centre of pressure and its
    /// margin, the ZMP-CoP distance, the margin with a static hook force and the cart-table
    /// ZMP's margin. `robot_mass_kg`: the robot without the payload.
    pub fn measure(&mut self, robot_mass_kg: f64, zmp_config: &ZmpConfig) {
        let input = self.zmp_input(robot_mass_kg);
        let zmp = pacc_metrics::zmp_on_ground(&input, zmp_config).ok();
        let feet_xy = self.foot_ground_w_m.map(|p| [p[0], p[1]]);
        let support =
            Support::from_stance(feet_xy, self.contact).unwrap_or_else(|_| Support::empty());
        let margin_m = |z: Option<&Zmp>| z.and_then(|z| support.zmp_margin(z).margin_m);
        let mut reaction = GroundReaction::new();
        for leg in 0..Leg::COUNT {
            if self.contact[leg] {
                let _ = reaction.add_force(self.foot_ground_w_m[leg], self.grf_w_n[leg]);
            }
        }
        let cop = Some(reaction.zero_moment_point(zmp_config)).filter(Zmp::is_defined);
        let static_hook = ZmpInput {
            hook_force_w_n: GRAVITY_W_MPS2.map(|g| self.payload_mass_kg * g),
            ..input
        };
        let static_zmp = pacc_metrics::zmp_on_ground(&static_hook, zmp_config).ok();
        // The whole system (robot, arm, payload) as one point mass at the trunk's height.
        let total_kg = robot_mass_kg + self.payload_mass_kg;
        let com_xy_w_m: [f64; 2] = std::array::from_fn(|i| {
            (robot_mass_kg * self.com_pos_w_m[i] + self.payload_mass_kg * self.payload_pos_w_m[i])
                / total_kg
        });
        let cart_zmp_xy_w_m = pacc_metrics::cart_table_zmp_xy_w(
            com_xy_w_m,
            self.base_pos_w_m[2] - zmp_config.ground_height_m(),
            reaction.force_w_n(),
            total_kg,
        )
        .ok();
        self.zmp_w_m = zmp.as_ref().and_then(Zmp::xy_w);
        self.zmp_margin_m = margin_m(zmp.as_ref());
        self.cop_w_m = cop.as_ref().and_then(Zmp::xy_w);
        self.cop_margin_m = margin_m(cop.as_ref());
        self.zmp_cop_distance_m = self
            .zmp_w_m
            .zip(self.cop_w_m)
            .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]));
        self.static_hook_margin_m = margin_m(static_zmp.as_ref());
        self.cart_zmp_margin_m =
            cart_zmp_xy_w_m.and_then(|p| support.signed_margin(p).ok()?.margin_m);
        self.support_kind = SupportShape(support.kind());
        self.support_polygon_w_m = SupportPolygon::new(support.vertices_w_m());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 20 kg robot at rest over the centre of a 0.4 m x 0.2 m stance, each foot carrying a
    /// quarter of its weight, with no payload.
    fn standing() -> StepRecord {
        let feet = [[0.2, 0.1], [0.2, -0.1], [-0.2, 0.1], [-0.2, -0.1]];
        let weight_n = 20.0 * 9.81;
        StepRecord {
            base_pos_w_m: [0.0, 0.0, 0.4],
            com_pos_w_m: [0.0, 0.0, 0.4],
            foot_ground_w_m: feet.map(|[x, y]| [x, y, 0.0]),
            contact: [true; 4],
            grf_w_n: [[0.0, 0.0, weight_n / 4.0]; 4],
            ..StepRecord::default()
        }
    }

    #[test]
    fn a_robot_at_rest_has_its_zmp_and_cop_over_its_com() {
        let mut r = standing();
        r.measure(20.0, &ZmpConfig::default());
        assert_eq!(r.support_kind, SupportShape(SupportKind::Polygon));
        assert_eq!(r.support_points().len(), 4);
        let zmp = r.zmp_w_m.unwrap();
        let cop = r.cop_w_m.unwrap();
        for v in [zmp[0], zmp[1], cop[0], cop[1]] {
            assert!(v.abs() < 1e-12, "{zmp:?} {cop:?}");
        }
        // The nearest edge is 0.1 m away (the stance is 0.2 m wide).
        for m in [
            r.zmp_margin_m,
            r.cop_margin_m,
            r.static_hook_margin_m,
            r.cart_zmp_margin_m,
        ] {
            assert!((m.unwrap() - 0.1).abs() < 1e-12, "{m:?}");
        }
        assert!(r.zmp_cop_distance_m.unwrap() < 1e-12);
        let sample = r.metrics_sample();
        assert_eq!(sample.zmp_margin, r.zmp_margin());
        assert_eq!(sample.zmp_margin.kind, SupportKind::Polygon);
    }

    #[test]
    fn a_forward_hook_force_moves_the_zmp_but_not_the_static_one() {
        let mut r = standing();
        // A 2 kg payload hangs at the hook, 0.3 m ahead at the CoM's height, pulled backwards
        // by 5 N as well as down by its weight; the feet carry it all (static balance aside).
        r.payload_mass_kg = 2.0;
        r.hook_pos_w_m = [0.3, 0.0, 0.4];
        r.payload_pos_w_m = [0.3, 0.0, 0.2];
        r.hook_force_w_n = [-5.0, 0.0, -2.0 * 9.81];
        r.measure(20.0, &ZmpConfig::default());
        let static_r = {
            let mut s = r;
            s.hook_force_w_n = [0.0, 0.0, -2.0 * 9.81];
            s.measure(20.0, &ZmpConfig::default());
            s
        };
        // The static ZMP is the dynamic one of a hook force equal to the payload's weight.
        assert_eq!(r.static_hook_margin_m, static_r.zmp_margin_m);
        // The backward pull at 0.4 m height moves the ZMP backwards by 5 * 0.4 / R_z.
        let rz = 22.0 * 9.81;
        let shift = r.zmp_w_m.unwrap()[0] - static_r.zmp_w_m.unwrap()[0];
        assert!((shift + 5.0 * 0.4 / rz).abs() < 1e-12, "{shift}");
    }

    #[test]
    fn no_foot_in_contact_is_no_support() {
        let mut r = StepRecord {
            contact: [false; 4],
            ..standing()
        };
        r.measure(20.0, &ZmpConfig::default());
        assert_eq!(r.support_kind, SupportShape(SupportKind::None));
        assert_eq!(r.zmp_margin_m, None);
        assert_eq!(r.cop_w_m, None);
        assert_eq!(r.pressure().cop_margin.kind, SupportKind::None);
    }
}
