//! The 3D-view messages, built from Foxglove's official message types (`foxglove` crate):
//!
//! - `/tf` (`foxglove.FrameTransforms`): one transform per body of the [`RobotModel`], parent
//!   body -> body (the root body's parent is [`WORLD_FRAME`]), plus the frames fixed to bodies
//!   (the feet). Without bodies, world -> [`TRUNK_FRAME`] from the frame's base pose.
//! - `/robot` (`foxglove.SceneUpdate`, written once at the start and kept: lifetime 0): one
//!   entity per body, in the body's frame and locked to it, with the body's shapes (boxes,
//!   spheres, ellipsoids, cylinders; a capsule is a cylinder and two spheres).
//! - `/scene` (`foxglove.SceneUpdate`, at the scene rate; each message replaces the entities of
//!   the previous one, same ids):
//!   - `contacts` (frame `world`): a green disc under each foot in contact (ground truth);
//!   - `support`: the support polygon as a closed line on the ground;
//!   - `zmp`: the true ZMP (red), the estimated ZMP (orange) and the robot CoM (blue) as spheres;
//!   - `hook_force`: the true (red) and estimated (green) force on the robot at the hook as arrows
//!     from the hook, [`FORCE_ARROW_M_PER_N`] metres per newton.
//!
//! Coordinates are written at single precision (see `view`). Ground drawings sit
//! [`GROUND_OFFSET_M`] above z = 0 so that the floor does not hide them. A
//! non-finite or negligible force gets no arrow, an undefined ZMP no sphere.

use foxglove::messages::{
    line_primitive, ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform,
    FrameTransforms, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, Timestamp, Vector3 as FgVector3,
};
use nalgebra::{UnitQuaternion, Vector3};

use super::robot::{compose, relative_pose, BodyPose, RobotModel, Shape};
use crate::step::StepRecord;

/// Length of the force arrows per newton (m/N).
pub const FORCE_ARROW_M_PER_N: f64 = 0.01;
/// Height of the ground drawings above z = 0 (m).
pub const GROUND_OFFSET_M: f64 = 0.002;
/// Frame id of the world.
pub const WORLD_FRAME: &str = "world";
/// Frame id of the trunk (the root body when the robot model has none).
pub const TRUNK_FRAME: &str = "trunk";

const MARKER_DIAMETER_M: f64 = 0.03;
const CONTACT_DISC_DIAMETER_M: f64 = 0.07;
/// Forces below this magnitude (N) get no arrow.
const MIN_ARROW_FORCE_N: f64 = 1e-3;

/// A log time (ns) as a Foxglove timestamp.
pub fn timestamp(ns: u64) -> Timestamp {
    Timestamp::new(
        u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
        (ns % 1_000_000_000) as u32,
    )
}

/// A coordinate of the 3D view at single precision (about 1e-7 relative, 0.1 um at 1 m): the
/// view needs no more, and the zero low mantissa bits halve the compressed size of `/tf`. The
/// time series keep full precision.
fn view(x: f64) -> f64 {
    x as f32 as f64
}

fn vec3(p: &[f64; 3]) -> FgVector3 {
    FgVector3 {
        x: view(p[0]),
        y: view(p[1]),
        z: view(p[2]),
    }
}

fn point(p: &[f64; 3]) -> Point3 {
    Point3 {
        x: view(p[0]),
        y: view(p[1]),
        z: view(p[2]),
    }
}

fn quat(q: &[f64; 4]) -> Quaternion {
    Quaternion {
        w: view(q[0]),
        x: view(q[1]),
        y: view(q[2]),
        z: view(q[3]),
    }
}

fn pose(p: &BodyPose) -> Option<Pose> {
    Some(Pose {
        position: Some(vec3(&p.pos_m)),
        orientation: Some(quat(&p.quat_wxyz)),
    })
}

fn at(position: [f64; 3]) -> Option<Pose> {
    pose(&BodyPose {
        pos_m: position,
        ..BodyPose::IDENTITY
    })
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

const STANCE_COLOR: Color = rgba(0.1, 0.75, 0.2, 0.8);
const SUPPORT_COLOR: Color = rgba(0.1, 0.45, 0.95, 1.0);
const TRUE_COLOR: Color = rgba(0.9, 0.1, 0.1, 1.0);
const ESTIMATE_COLOR: Color = rgba(1.0, 0.55, 0.0, 1.0);
const FORCE_ESTIMATE_COLOR: Color = rgba(0.1, 0.7, 0.3, 1.0);
const COM_COLOR: Color = rgba(0.1, 0.2, 0.9, 1.0);

fn sphere(centre: [f64; 3], diameters_m: [f64; 3], color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: at(centre),
        size: Some(vec3(&diameters_m)),
        color: Some(color),
    }
}

fn entity(stamp: Timestamp, frame_id: &str, id: &str) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp),
        frame_id: frame_id.to_owned(),
        id: id.to_owned(),
        ..SceneEntity::default()
    }
}

/// An arrow from `tail` along `force_n`, or `None` for a negligible or non-finite force.
fn force_arrow(tail: &[f64; 3], force_n: &[f64; 3], color: Color) -> Option<ArrowPrimitive> {
    let force = Vector3::from(*force_n);
    let magnitude = force.norm();
    if !magnitude.is_finite() || magnitude < MIN_ARROW_FORCE_N {
        return None;
    }
    // The rotation taking +x onto the force (a half turn about z if opposite).
    let rotation = UnitQuaternion::rotation_between(&Vector3::x(), &(force / magnitude))
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        });
    let length = magnitude * FORCE_ARROW_M_PER_N;
    let head_length = (0.3 * length).min(0.04);
    Some(ArrowPrimitive {
        pose: pose(&BodyPose {
            pos_m: *tail,
            quat_wxyz: [rotation.w, rotation.i, rotation.j, rotation.k],
        }),
        shaft_length: length - head_length,
        shaft_diameter: 0.01,
        head_length,
        head_diameter: 0.025,
        color: Some(color),
    })
}

/// `/tf` for one tick: `bodies_w` holds the world pose of every body of `robot` (same order),
/// or is empty (then the trunk's pose comes from `frame`).
pub fn frame_transforms(
    robot: &RobotModel,
    frame: &StepRecord,
    bodies_w: &[BodyPose],
    stamp: Timestamp,
) -> FrameTransforms {
    let transform = |parent: &str, child: &str, p: &BodyPose| FrameTransform {
        timestamp: Some(stamp),
        parent_frame_id: parent.to_owned(),
        child_frame_id: child.to_owned(),
        translation: Some(vec3(&p.pos_m)),
        rotation: Some(quat(&p.quat_wxyz)),
    };
    if bodies_w.is_empty() {
        let base = BodyPose {
            pos_m: frame.base_pos_w_m,
            quat_wxyz: frame.base_quat_wxyz,
        };
        return FrameTransforms {
            transforms: vec![transform(WORLD_FRAME, TRUNK_FRAME, &base)],
        };
    }
    let mut transforms = Vec::with_capacity(robot.bodies.len() + robot.fixed_frames.len());
    for (body, pose_w) in robot.bodies.iter().zip(bodies_w) {
        transforms.push(match body.parent {
            None => transform(WORLD_FRAME, &body.name, pose_w),
            Some(p) => transform(
                &robot.bodies[p].name,
                &body.name,
                &relative_pose(&bodies_w[p], pose_w),
            ),
        });
    }
    for fixed in &robot.fixed_frames {
        transforms.push(transform(
            &robot.bodies[fixed.body].name,
            &fixed.name,
            &fixed.pose_b,
        ));
    }
    FrameTransforms { transforms }
}

/// `/robot`: the robot's shapes, one entity per body, locked to the body's frame, kept.
pub fn robot_scene(robot: &RobotModel, stamp: Timestamp) -> SceneUpdate {
    let mut entities: Vec<SceneEntity> = robot
        .bodies
        .iter()
        .map(|b| SceneEntity {
            frame_locked: true,
            ..entity(stamp, &b.name, &b.name)
        })
        .collect();
    for part in &robot.parts {
        let e = &mut entities[part.body];
        let [r, g, b, a] = part.rgba;
        let color = Some(rgba(r, g, b, a));
        let solid = |diameters: [f64; 3]| SpherePrimitive {
            pose: pose(&part.pose_b),
            size: Some(vec3(&diameters)),
            color,
        };
        let cylinder = |radius: f64, half_length: f64| CylinderPrimitive {
            pose: pose(&part.pose_b),
            size: Some(vec3(&[2.0 * radius, 2.0 * radius, 2.0 * half_length])),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        };
        match part.shape {
            Shape::Box { half_sizes_m } => e.cubes.push(CubePrimitive {
                pose: pose(&part.pose_b),
                size: Some(vec3(&half_sizes_m.map(|h| 2.0 * h))),
                color,
            }),
            Shape::Sphere { radius_m } => e.spheres.push(solid([2.0 * radius_m; 3])),
            Shape::Ellipsoid { semi_axes_m } => e.spheres.push(solid(semi_axes_m.map(|h| 2.0 * h))),
            Shape::Cylinder {
                radius_m,
                half_length_m,
            } => e.cylinders.push(cylinder(radius_m, half_length_m)),
            Shape::Capsule {
                radius_m,
                half_length_m,
            } => {
                e.cylinders.push(cylinder(radius_m, half_length_m));
                for end in [-half_length_m, half_length_m] {
                    let cap = compose(
                        &part.pose_b,
                        &BodyPose {
                            pos_m: [0.0, 0.0, end],
                            ..BodyPose::IDENTITY
                        },
                    );
                    e.spheres.push(SpherePrimitive {
                        pose: pose(&cap),
                        ..solid([2.0 * radius_m; 3])
                    });
                }
            }
        }
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// `/scene` for one tick: contacts, support polygon, ZMP and CoM markers, hook forces.
pub fn dynamic_scene(frame: &StepRecord, stamp: Timestamp) -> SceneUpdate {
    let ground = |p: &[f64; 2]| [p[0], p[1], GROUND_OFFSET_M];
    let contacts = frame
        .feet_pos_w_m
        .iter()
        .zip(frame.contact)
        .filter(|(_, c)| *c)
        .map(|(p, _)| {
            let d = CONTACT_DISC_DIAMETER_M;
            sphere([p[0], p[1], GROUND_OFFSET_M], [d, d, 0.004], STANCE_COLOR)
        })
        .collect();
    let support = LinePrimitive {
        r#type: line_primitive::Type::LineLoop as i32,
        pose: at([0.0; 3]),
        thickness: 0.01,
        scale_invariant: false,
        points: frame
            .support_points()
            .iter()
            .map(|p| point(&ground(p)))
            .collect(),
        color: Some(SUPPORT_COLOR),
        colors: Vec::new(),
        indices: Vec::new(),
    };
    let d = [MARKER_DIAMETER_M; 3];
    let mut markers: Vec<SpherePrimitive> = [
        (frame.zmp_w_m, TRUE_COLOR),
        (frame.zmp_estimate_w_m, ESTIMATE_COLOR),
    ]
    .into_iter()
    .filter_map(|(p, color)| p.map(|p| sphere(ground(&p), d, color)))
    .collect();
    markers.push(sphere(frame.com_pos_w_m, d, COM_COLOR));
    let arrows = [
        (&frame.hook_force_w_n, TRUE_COLOR),
        (&frame.hook_force_estimate_w_n, FORCE_ESTIMATE_COLOR),
    ]
    .into_iter()
    .filter_map(|(f, color)| force_arrow(&frame.hook_pos_w_m, f, color))
    .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![
            SceneEntity {
                spheres: contacts,
                ..entity(stamp, WORLD_FRAME, "contacts")
            },
            SceneEntity {
                lines: vec![support],
                ..entity(stamp, WORLD_FRAME, "support")
            },
            SceneEntity {
                spheres: markers,
                ..entity(stamp, WORLD_FRAME, "zmp")
            },
            SceneEntity {
                arrows,
                ..entity(stamp, WORLD_FRAME, "hook_force")
            },
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::super::robot::{Body, FixedFrame, Part};
    use super::*;
    use crate::step::SupportPolygon;

    #[test]
    fn timestamp_splits_nanoseconds() {
        let t = timestamp(61_000_000_123);
        assert_eq!((t.sec(), t.nsec()), (61, 123));
    }

    #[test]
    fn arrow_points_along_the_force() {
        for force in [
            [3.0, 0.0, 0.0],
            [0.0, -2.0, 1.0],
            [-5.0, 0.0, 0.0],
            [0.0, 0.0, -19.6],
        ] {
            let arrow = force_arrow(&[0.0; 3], &force, TRUE_COLOR).unwrap();
            let o = arrow.pose.unwrap().orientation.unwrap();
            let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z));
            let f = Vector3::from(force);
            let tip = q * Vector3::x();
            // Single precision in the view.
            assert!((tip - f.normalize()).norm() < 1e-6, "{force:?}");
            let length = arrow.shaft_length + arrow.head_length;
            assert!((length - f.norm() * FORCE_ARROW_M_PER_N).abs() < 1e-12);
        }
        assert!(force_arrow(&[0.0; 3], &[0.0; 3], TRUE_COLOR).is_none());
        assert!(force_arrow(&[0.0; 3], &[f64::NAN, 0.0, 1.0], TRUE_COLOR).is_none());
    }

    #[test]
    fn dynamic_scene_has_the_documented_entities() {
        let frame = StepRecord {
            support_polygon_w_m: SupportPolygon {
                points_w_m: [[0.2, 0.1], [0.2, -0.1], [-0.2, 0.1], [9.0, 9.0]],
                count: 3,
            },
            zmp_w_m: Some([0.05, 0.0]),
            hook_force_w_n: [0.0, 0.0, -19.6],
            contact: [true, false, true, true],
            ..StepRecord::default()
        };
        let scene = dynamic_scene(&frame, timestamp(2_000_000));
        let ids: Vec<&str> = scene.entities.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids, ["contacts", "support", "zmp", "hook_force"]);
        assert_eq!(scene.entities[0].spheres.len(), 3);
        let support = &scene.entities[1].lines[0];
        assert_eq!(support.r#type, line_primitive::Type::LineLoop as i32);
        assert_eq!(support.points.len(), 3);
        assert_eq!(support.points[1].y, view(-0.1));
        assert_eq!(support.points[1].z, view(GROUND_OFFSET_M));
        assert!((view(-0.1) + 0.1).abs() < 1e-8);
        // True ZMP and CoM (no estimated ZMP).
        assert_eq!(scene.entities[2].spheres.len(), 2);
        assert_eq!(scene.entities[3].arrows.len(), 1);
        assert!(scene.entities.iter().all(|e| e.frame_id == WORLD_FRAME));
        assert_eq!(scene.entities[0].timestamp.unwrap().nsec(), 2_000_000);
    }

    /// A trunk at (1, 0, 0.3) turned a quarter about z, with a leg 0.2 m to its left.
    fn two_bodies() -> (RobotModel, [BodyPose; 2]) {
        let robot = RobotModel {
            bodies: vec![
                Body {
                    name: "trunk".into(),
                    parent: None,
                },
                Body {
                    name: "leg".into(),
                    parent: Some(0),
                },
            ],
            fixed_frames: vec![FixedFrame {
                name: "foot".into(),
                body: 1,
                pose_b: BodyPose {
                    pos_m: [0.0, 0.0, -0.25],
                    ..BodyPose::IDENTITY
                },
            }],
            parts: vec![
                Part {
                    body: 0,
                    pose_b: BodyPose::IDENTITY,
                    shape: Shape::Box {
                        half_sizes_m: [0.2, 0.1, 0.05],
                    },
                    rgba: [0.5, 0.5, 0.5, 1.0],
                },
                Part {
                    body: 1,
                    pose_b: BodyPose {
                        pos_m: [0.0, 0.0, -0.1],
                        ..BodyPose::IDENTITY
                    },
                    shape: Shape::Capsule {
                        radius_m: 0.02,
                        half_length_m: 0.1,
                    },
                    rgba: [1.0, 0.5, 0.0, 1.0],
                },
            ],
            ..RobotModel::default()
        };
        let q = std::f64::consts::FRAC_PI_4;
        let turn = [q.cos(), 0.0, 0.0, q.sin()];
        let trunk = BodyPose {
            pos_m: [1.0, 0.0, 0.3],
            quat_wxyz: turn,
        };
        // 0.2 m along the trunk's +x, which points along world +y.
        let leg = BodyPose {
            pos_m: [1.0, 0.2, 0.3],
            quat_wxyz: turn,
        };
        (robot, [trunk, leg])
    }

    #[test]
    fn transforms_are_parent_relative_and_include_fixed_frames() {
        let (robot, poses) = two_bodies();
        let tf = frame_transforms(&robot, &StepRecord::default(), &poses, timestamp(0));
        let names: Vec<(&str, &str)> = tf
            .transforms
            .iter()
            .map(|t| (t.parent_frame_id.as_str(), t.child_frame_id.as_str()))
            .collect();
        assert_eq!(
            names,
            [("world", "trunk"), ("trunk", "leg"), ("leg", "foot")]
        );
        let leg = tf.transforms[1].translation.unwrap();
        assert!((leg.x - 0.2).abs() < 1e-7 && leg.y.abs() < 1e-7, "{leg:?}");
        assert!((tf.transforms[1].rotation.unwrap().w - 1.0).abs() < 1e-7);
        assert_eq!(tf.transforms[2].translation.unwrap().z, -0.25); // exact in f32
                                                                    // Without body poses: the trunk from the frame's base pose.
        let frame = StepRecord {
            base_pos_w_m: [0.5, 0.0, 0.35],
            ..StepRecord::default()
        };
        let tf = frame_transforms(&robot, &frame, &[], timestamp(0));
        assert_eq!(tf.transforms.len(), 1);
        assert_eq!(tf.transforms[0].child_frame_id, TRUNK_FRAME);
        assert_eq!(tf.transforms[0].translation.unwrap().x, 0.5); // exact in f32
    }

    #[test]
    fn robot_scene_draws_each_part_on_its_body() {
        let (robot, _) = two_bodies();
        let scene = robot_scene(&robot, timestamp(0));
        assert_eq!(scene.entities.len(), 2);
        let trunk = &scene.entities[0];
        assert_eq!(
            (trunk.frame_id.as_str(), trunk.frame_locked),
            ("trunk", true)
        );
        assert_eq!(trunk.lifetime, None, "kept until replaced");
        assert_eq!(trunk.cubes[0].size.unwrap().x, view(0.4));
        let leg = &scene.entities[1];
        assert_eq!(leg.cylinders.len(), 1);
        assert_eq!(leg.cylinders[0].size.unwrap().z, view(0.2));
        let caps: Vec<f64> = leg
            .spheres
            .iter()
            .map(|s| s.pose.unwrap().position.unwrap().z)
            .collect();
        assert_eq!(caps.len(), 2);
        assert!(
            (caps[0] + 0.2).abs() < 1e-7 && caps[1].abs() < 1e-7,
            "{caps:?}"
        );
        assert_eq!(leg.spheres[0].size.unwrap().x, view(0.04));
    }
}
