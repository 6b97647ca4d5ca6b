//! What one physics step shows: the simulator's truth and what the study measures on it (ZMP,
//! support polygon, signed margin), computed once and shared by the metrics, the termination
//! policy and the log.

use crate::plant::{Plant, Truth};
use pacc_metrics::{
    GroundReaction, PressureSample, SignedMargin, SupportPolygon, Zmp, ZmpConfig, ZmpInput,
    GRAVITY_W_MPS2,
};

/// One physics step's truth and measurements.
#[derive(Debug, Clone)]
pub struct Observation {
    /// The simulator's ground truth of the state the step started from.
    pub truth: Truth,
    /// Trunk origin, world, m.
    pub base_pos_w_m: [f64; 3],
    /// Trunk orientation (trunk to world), quaternion w, x, y, z.
    pub base_quat_wxyz: [f64; 4],
    /// Trunk origin velocity, world, m/s.
    pub base_linvel_w_mps: [f64; 3],
    /// Roll, pitch, yaw of the trunk (ZYX), rad.
    pub roll_rad: f64,
    /// See `roll_rad`.
    pub pitch_rad: f64,
    /// See `roll_rad`.
    pub yaw_rad: f64,
    /// Exact arm joints q1..q3, rad.
    pub arm_q_rad: [f64; 3],
    /// The ZMP of the robot with the hook force (`None` when undefined).
    pub zmp: Option<Zmp>,
    /// The support polygon of the feet in contact.
    pub support: SupportPolygon,
    /// The ZMP's signed margin to that polygon.
    pub margin: SignedMargin,
    /// The centre of pressure of the feet's true contact forces (`None`: no normal load).
    pub cop: Option<Zmp>,
    /// The CoP's margin, the ZMP-CoP distance and the margin with a static hook force.
    pub pressure: PressureSample,
}

impl Observation {
    /// Measures the plant's current truth.
    pub fn of(plant: &Plant, zmp_config: &ZmpConfig) -> Self {
        let truth = plant.truth();
        let (pos, quat) = plant.base_pose_w();
        let (roll_rad, pitch_rad, yaw_rad) = quat.euler_angles();
        let zmp = pacc_metrics::zmp_on_ground(&truth.zmp_input(), zmp_config).ok();
        let feet_xy = truth.foot_ground_w_m.map(|p| [p[0], p[1]]);
        let support = SupportPolygon::from_stance(feet_xy, truth.foot_contact)
            .unwrap_or_else(|_| SupportPolygon::empty());
        let margin = match &zmp {
            Some(z) => support.zmp_margin(z),
            None => SignedMargin::undefined(support.kind()),
        };
        let mut reaction = GroundReaction::new();
        for leg in 0..4 {
            if truth.foot_contact[leg] {
                let _ = reaction.add_force(truth.foot_ground_w_m[leg], truth.grf_w_n[leg]);
            }
        }
        let cop = Some(reaction.zero_moment_point(zmp_config)).filter(Zmp::is_defined);
        let static_hook = ZmpInput {
            hook_force_w_n: GRAVITY_W_MPS2.map(|g| truth.payload_mass_kg * g),
            ..truth.zmp_input()
        };
        let static_zmp = pacc_metrics::zmp_on_ground(&static_hook, zmp_config).ok();
        let margin_of = |z: &Option<Zmp>| match z {
            Some(z) => support.zmp_margin(z),
            None => SignedMargin::undefined(support.kind()),
        };
        let xy = |z: &Option<Zmp>| z.as_ref().and_then(Zmp::xy_w);
        // The whole system (robot, arm, payload) as one point mass at the trunk's height.
        let total_kg = truth.robot_mass_kg + truth.payload_mass_kg;
        let com_xy_w_m: [f64; 2] = std::array::from_fn(|i| {
            (truth.robot_mass_kg * truth.com_w_m[i] + truth.payload_mass_kg * truth.payload_w_m[i])
                / total_kg
        });
        let cart_zmp_xy_w_m = pacc_metrics::cart_table_zmp_xy_w(
            com_xy_w_m,
            pos[2] - zmp_config.ground_height_m(),
            reaction.force_w_n(),
            total_kg,
        )
        .ok();
        let pressure = PressureSample {
            cop_margin: margin_of(&cop),
            zmp_cop_distance_m: xy(&zmp)
                .zip(xy(&cop))
                .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1])),
            static_hook_margin: margin_of(&static_zmp),
            cart_zmp_margin: cart_zmp_xy_w_m
                .and_then(|p| support.signed_margin(p).ok())
                .unwrap_or_else(|| SignedMargin::undefined(support.kind())),
        };
        Observation {
            cop,
            pressure,
            truth,
            base_pos_w_m: pos.into(),
            base_quat_wxyz: [quat.w, quat.i, quat.j, quat.k],
            base_linvel_w_mps: plant.base_linvel_w_mps().into(),
            roll_rad,
            pitch_rad,
            yaw_rad,
            arm_q_rad: plant.arm_q_rad(),
            zmp,
            support,
            margin,
        }
    }
}
