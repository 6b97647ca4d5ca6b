//! The controller's robot description read from the MuJoCo model, so that the scene is the one
//! source of the robot's facts (mass properties, leg geometry, torque limits, foot radius, the
//! arm's chain and impedance).
//!
//! The controller crate keeps its hand-written preset ([`RobotParams::aliengo_with_arm`]) for
//! users without MuJoCo; `tests/robot_params.rs` checks that the two agree.
//!
//! Everything is read in the scene's standing pose (keyframe `stand`) with the arm at q = 0,
//! the pose the controller's single rigid body is defined in: the trunk level, the legs at the
//! keyframe's angles, the arm treated as rigid.

use crate::plant::{PlantError, ARM_JOINT_NAMES};
use mujoco_sys::{BodyId, Data, Model};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use pacc_gait::Leg;
use pacc_mpc::arm::{ArmLinkParams, ArmParams};
use pacc_mpc::leg::LegParams;
use pacc_mpc::RobotParams;
use std::sync::Arc;

const ARM_LINKS: [&str; 3] = ["arm_link1", "arm_link2", "arm_link3"];

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

fn m3(a: [f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(&a)
}

/// The robot's parameters for the controller, read from a configured model (payload and arm
/// impedance as the scenario sets them). `nominal_trunk_height_m` is the controller's choice of
/// trunk height, not a fact of the model.
///
/// ```no_run
/// use pacc_sim::robot::robot_params;
/// let model = mujoco_sys::Model::from_xml_path(std::path::Path::new("assets/aliengo_arm.xml"))?;
/// let robot = robot_params(&std::sync::Arc::new(model), 0.35)?;
/// println!("{:.3} kg", robot.mass_kg);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn robot_params(
    model: &Arc<Model>,
    nominal_trunk_height_m: f64,
) -> Result<RobotParams, PlantError> {
    let m = model.as_ref();
    let mut d = Data::new(Arc::clone(model))?;
    d.reset_to_keyframe_named("stand")?;
    for name in ARM_JOINT_NAMES {
        let a = m.joint_qpos_adr(m.joint(name)?);
        d.qpos_mut()[a] = 0.0;
    }
    d.forward();
    let trunk = m.body("trunk")?;
    let payload = m.body("payload")?;
    let x_t = v3(d.body_xpos_w_m(trunk));
    let r_t = m3(d.body_xmat_w(trunk));
    let in_trunk = |p_w: [f64; 3]| r_t.transpose() * (v3(p_w) - x_t);

    // Single rigid body: every body but the world and the payload.
    let bodies: Vec<BodyId> = (1..m.nbody())
        .filter_map(|i| m.id_from_index::<BodyId>(i))
        .filter(|b| *b != payload)
        .collect();
    let mass_kg: f64 = bodies.iter().map(|b| m.body_mass_kg(*b)).sum();
    let com_w = bodies
        .iter()
        .map(|b| m.body_mass_kg(*b) * v3(d.body_com_w_m(*b)))
        .sum::<Vector3<f64>>()
        / mass_kg;
    let mut inertia_w = Matrix3::zeros();
    for b in &bodies {
        let r = m3(d.body_ximat_w(*b));
        let principal = Matrix3::from_diagonal(&v3(m.body_inertia_kgm2(*b)));
        let c = v3(d.body_com_w_m(*b)) - com_w;
        inertia_w += r * principal * r.transpose()
            + m.body_mass_kg(*b) * (Matrix3::identity() * c.norm_squared() - c * c.transpose());
    }

    // Legs: joint anchors of FL (lengths and offsets), every hip, the torque limits.
    let anchor = |name: &str| -> Result<Vector3<f64>, PlantError> {
        Ok(in_trunk(d.joint_anchor_w_m(m.joint(name)?)))
    };
    let mut hip_pos_b_m = [Vector3::zeros(); 4];
    for (leg, name) in Leg::ALL.iter().enumerate() {
        hip_pos_b_m[leg] = anchor(&format!("{name}_hip_joint"))?;
    }
    let (hip, thigh, calf) = (
        anchor("FL_hip_joint")?,
        anchor("FL_thigh_joint")?,
        anchor("FL_calf_joint")?,
    );
    let foot = m.geom("FL_foot")?;
    let foot_b = in_trunk(d.geom_xpos_w_m(foot));
    let limit = |name: &str| -> Result<f64, PlantError> {
        let (lo, hi) = m
            .actuator_ctrl_range(m.actuator(name)?)
            .unwrap_or((0.0, 0.0));
        Ok(hi.min(-lo))
    };
    let legs = LegParams {
        hip_pos_b_m,
        thigh_offset_m: (thigh - hip).y.abs(),
        thigh_length_m: (calf - thigh).norm(),
        calf_length_m: (foot_b - calf).norm(),
        foot_radius_m: m.geom_size_m(foot)[0],
        torque_limit_nm: [
            limit("FL_hip_motor")?,
            limit("FL_thigh_motor")?,
            limit("FL_calf_motor")?,
        ],
        thigh_calf_mass_kg: [
            m.body_mass_kg(m.body("FL_thigh")?),
            m.body_mass_kg(m.body("FL_calf")?),
        ],
    };

    // Arm chain at q = 0: each link's frame in its parent's, its joint and CoM in its own.
    let mut parent = (x_t, r_t);
    let mut links = [ArmLinkParams {
        pos_in_parent_m: Vector3::zeros(),
        joint_pos_link_m: Vector3::zeros(),
        joint_axis_link: Vector3::z(),
        mass_kg: 0.0,
        com_link_m: Vector3::zeros(),
    }; 3];
    let mut mount_rot_b = UnitQuaternion::identity();
    let mut stiffness_nm_per_rad = [0.0; 3];
    let mut damping_nms_per_rad = [0.0; 3];
    let mut spring_ref_rad = [0.0; 3];
    for (i, name) in ARM_LINKS.iter().enumerate() {
        let body = m.body(name)?;
        let joint = m.joint(ARM_JOINT_NAMES[i])?;
        let x = v3(d.body_xpos_w_m(body));
        let r = m3(d.body_xmat_w(body));
        if i == 0 {
            mount_rot_b = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                r_t.transpose() * r,
            ));
        }
        links[i] = ArmLinkParams {
            pos_in_parent_m: parent.1.transpose() * (x - parent.0),
            joint_pos_link_m: r.transpose() * (v3(d.joint_anchor_w_m(joint)) - x),
            joint_axis_link: r.transpose() * v3(d.joint_axis_w(joint)),
            mass_kg: m.body_mass_kg(body),
            com_link_m: v3(m.body_ipos_b_m(body)),
        };
        stiffness_nm_per_rad[i] = m.joint_stiffness(joint);
        damping_nms_per_rad[i] = m.joint_damping(joint);
        spring_ref_rad[i] = m.joint_springref(joint);
        parent = (x, r);
    }
    let hook = m.body("hook")?;
    let arm = ArmParams {
        mount_rot_b,
        links,
        hook_pos_link3_m: parent.1.transpose() * (v3(d.body_xpos_w_m(hook)) - parent.0),
        hook_mass_kg: m.body_mass_kg(hook),
        stiffness_nm_per_rad,
        damping_nms_per_rad,
        spring_ref_rad,
    };
    Ok(RobotParams {
        mass_kg,
        inertia_b_kgm2: r_t.transpose() * inertia_w * r_t,
        com_offset_b_m: r_t.transpose() * (com_w - x_t),
        legs,
        arm: Some(arm),
        nominal_trunk_height_m,
    })
}
