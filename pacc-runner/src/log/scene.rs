//! JSON bodies of the 3D-view channels: `/tf` (`foxglove.FrameTransforms`, world -> trunk) and
//! `/scene` (`foxglove.SceneUpdate`).
//!
//! The scene has one entity per group so that each can be told apart in Foxglove:
//! - `trunk` (frame `trunk`, follows `/tf`): a box with the trunk's collision half-sizes;
//! - `legs` (frame `world`): one line strip per leg through hip, thigh, knee and foot, and the
//!   feet as spheres, green in contact and grey in swing (ground truth);
//! - `arm` (frame `world`): a line strip through the arm joints to the hook, and the payload as a
//!   sphere of radius [`PAYLOAD_RADIUS_M`] at its centre of mass;
//! - `support` (frame `world`): the support polygon as a closed line on the ground;
//! - `zmp` (frame `world`): the true ZMP (red), the estimated ZMP (orange) and the robot CoM
//!   (blue) as spheres;
//! - `ee_force` (frame `world`): the true (red) and estimated (green) force on the robot at the
//!   hook as arrows from the hook, [`FORCE_ARROW_M_PER_N`] metres per newton.
//!
//! Ground drawings sit [`GROUND_OFFSET_M`] above z = 0 so that they are not hidden by the floor.
//! Non-finite coordinates are written as `null` like everywhere in the log (Foxglove does not
//! draw such a primitive); a non-finite or negligible force gets no arrow.

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use super::frame::{LogFrame, MAX_SUPPORT_POINTS};

/// Half sizes of the trunk box (m), the trunk's collision box.
pub const TRUNK_HALF_SIZES_M: [f64; 3] = [0.18, 0.075, 0.056];
/// Radius of the payload sphere (m).
pub const PAYLOAD_RADIUS_M: f64 = 0.05;
/// Radius of the foot spheres (m), the feet's collision radius.
pub const FOOT_RADIUS_M: f64 = 0.0265;
/// Length of the force arrows per newton (m/N).
pub const FORCE_ARROW_M_PER_N: f64 = 0.01;
/// Height of the ground drawings above z = 0 (m).
pub const GROUND_OFFSET_M: f64 = 0.002;
/// Frame id of the world.
pub const WORLD_FRAME: &str = "world";
/// Frame id of the trunk.
pub const TRUNK_FRAME: &str = "trunk";

const LINK_THICKNESS_M: f64 = 0.02;
const MARKER_DIAMETER_M: f64 = 0.03;
/// Forces below this magnitude (N) get no arrow.
const MIN_ARROW_FORCE_N: f64 = 1e-3;

/// Seconds and nanoseconds (Foxglove `time` and `duration`).
#[derive(Serialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stamp {
    sec: u64,
    nsec: u32,
}

impl Stamp {
    /// Split a time in nanoseconds.
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }

    const ZERO: Stamp = Stamp { sec: 0, nsec: 0 };
}

#[derive(Serialize, Clone, Copy)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

impl Vec3 {
    fn new(p: &[f64; 3]) -> Self {
        Self {
            x: p[0],
            y: p[1],
            z: p[2],
        }
    }

    fn ground(p: &[f64; 2]) -> Self {
        Self {
            x: p[0],
            y: p[1],
            z: GROUND_OFFSET_M,
        }
    }

    const ZERO: Vec3 = Vec3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };
}

#[derive(Serialize, Clone, Copy)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl Quat {
    const IDENTITY: Quat = Quat {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    fn from_wxyz(q: &[f64; 4]) -> Self {
        Self {
            w: q[0],
            x: q[1],
            y: q[2],
            z: q[3],
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Pose {
    position: Vec3,
    orientation: Quat,
}

impl Pose {
    fn at(position: Vec3) -> Self {
        Self {
            position,
            orientation: Quat::IDENTITY,
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

const TRUNK_COLOR: Color = rgba(0.55, 0.57, 0.62, 0.9);
const LEG_COLOR: Color = rgba(0.25, 0.25, 0.3, 1.0);
const STANCE_COLOR: Color = rgba(0.1, 0.75, 0.2, 1.0);
const SWING_COLOR: Color = rgba(0.6, 0.6, 0.6, 1.0);
const ARM_COLOR: Color = rgba(0.9, 0.6, 0.1, 1.0);
const PAYLOAD_COLOR: Color = rgba(0.45, 0.3, 0.15, 1.0);
const SUPPORT_COLOR: Color = rgba(0.1, 0.45, 0.95, 1.0);
const TRUE_COLOR: Color = rgba(0.9, 0.1, 0.1, 1.0);
const ESTIMATE_COLOR: Color = rgba(1.0, 0.55, 0.0, 1.0);
const FORCE_ESTIMATE_COLOR: Color = rgba(0.1, 0.7, 0.3, 1.0);
const COM_COLOR: Color = rgba(0.1, 0.2, 0.9, 1.0);

/// A cube or a sphere (same fields in Foxglove).
#[derive(Serialize, Clone, Copy)]
struct Solid {
    pose: Pose,
    size: Vec3,
    color: Color,
}

impl Solid {
    fn sphere(centre: Vec3, diameter_m: f64, color: Color) -> Self {
        Self {
            pose: Pose::at(centre),
            size: Vec3 {
                x: diameter_m,
                y: diameter_m,
                z: diameter_m,
            },
            color,
        }
    }

    const HIDDEN: Solid = Solid {
        pose: Pose {
            position: Vec3::ZERO,
            orientation: Quat::IDENTITY,
        },
        size: Vec3::ZERO,
        color: rgba(0.0, 0.0, 0.0, 0.0),
    };
}

#[derive(Serialize, Clone, Copy)]
struct Arrow {
    pose: Pose,
    shaft_length: f64,
    shaft_diameter: f64,
    head_length: f64,
    head_diameter: f64,
    color: Color,
}

impl Arrow {
    /// An arrow from `tail` along `force_n`, or `None` for a negligible or non-finite force.
    fn force(tail: &[f64; 3], force_n: &[f64; 3], color: Color) -> Option<Self> {
        let force = Vector3::from(*force_n);
        let magnitude = force.norm();
        if !magnitude.is_finite() || magnitude < MIN_ARROW_FORCE_N {
            return None;
        }
        let rotation = x_axis_to(&(force / magnitude));
        let length = magnitude * FORCE_ARROW_M_PER_N;
        let head_length = (0.3 * length).min(0.04);
        Some(Self {
            pose: Pose {
                position: Vec3::new(tail),
                orientation: Quat {
                    x: rotation.i,
                    y: rotation.j,
                    z: rotation.k,
                    w: rotation.w,
                },
            },
            shaft_length: length - head_length,
            shaft_diameter: 0.01,
            head_length,
            head_diameter: 0.025,
            color,
        })
    }

    const HIDDEN: Arrow = Arrow {
        pose: Pose {
            position: Vec3::ZERO,
            orientation: Quat::IDENTITY,
        },
        shaft_length: 0.0,
        shaft_diameter: 0.0,
        head_length: 0.0,
        head_diameter: 0.0,
        color: rgba(0.0, 0.0, 0.0, 0.0),
    };
}

/// The rotation taking +x onto the unit vector `direction` (a half turn about z if opposite).
fn x_axis_to(direction: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), direction).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

#[derive(Serialize, Clone, Copy)]
struct Line<'a> {
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: &'a [Vec3],
    color: Color,
    colors: [Color; 0],
    indices: [u32; 0],
}

const LINE_STRIP: u8 = 0;
const LINE_LOOP: u8 = 1;

impl<'a> Line<'a> {
    fn new(kind: u8, points: &'a [Vec3], thickness: f64, color: Color) -> Self {
        Self {
            kind,
            pose: Pose::at(Vec3::ZERO),
            thickness,
            scale_invariant: false,
            points,
            color,
            colors: [],
            indices: [],
        }
    }
}

/// Placeholder element type of the primitive lists this log never fills.
type Unused = [(); 0];

#[derive(Serialize)]
struct Entity<'a> {
    timestamp: Stamp,
    frame_id: &'static str,
    id: &'static str,
    lifetime: Stamp,
    frame_locked: bool,
    metadata: Unused,
    arrows: &'a [Arrow],
    cubes: &'a [Solid],
    spheres: &'a [Solid],
    cylinders: Unused,
    lines: &'a [Line<'a>],
    triangles: Unused,
    texts: Unused,
    models: Unused,
}

impl<'a> Entity<'a> {
    fn world(stamp: Stamp, id: &'static str) -> Self {
        Self {
            timestamp: stamp,
            frame_id: WORLD_FRAME,
            id,
            lifetime: Stamp::ZERO,
            frame_locked: false,
            metadata: [],
            arrows: &[],
            cubes: &[],
            spheres: &[],
            cylinders: [],
            lines: &[],
            triangles: [],
            texts: [],
            models: [],
        }
    }
}

#[derive(Serialize)]
struct SceneUpdate<'a> {
    deletions: Unused,
    entities: &'a [Entity<'a>],
}

#[derive(Serialize)]
struct FrameTransform {
    timestamp: Stamp,
    parent_frame_id: &'static str,
    child_frame_id: &'static str,
    translation: Vec3,
    rotation: Quat,
}

#[derive(Serialize)]
struct FrameTransforms {
    transforms: [FrameTransform; 1],
}

/// Encode the world -> trunk transform of `frame` into `out`.
pub fn write_tf(frame: &LogFrame, stamp: Stamp, out: &mut Vec<u8>) -> serde_json::Result<()> {
    let message = FrameTransforms {
        transforms: [FrameTransform {
            timestamp: stamp,
            parent_frame_id: WORLD_FRAME,
            child_frame_id: TRUNK_FRAME,
            translation: Vec3::new(&frame.base_pos_w),
            rotation: Quat::from_wxyz(&frame.base_quat_wxyz),
        }],
    };
    serde_json::to_writer(out, &message)
}

/// Encode the scene of `frame` into `out`.
pub fn write_scene(frame: &LogFrame, stamp: Stamp, out: &mut Vec<u8>) -> serde_json::Result<()> {
    let [hx, hy, hz] = TRUNK_HALF_SIZES_M;
    let trunk_box = [Solid {
        pose: Pose::at(Vec3::ZERO),
        size: Vec3 {
            x: 2.0 * hx,
            y: 2.0 * hy,
            z: 2.0 * hz,
        },
        color: TRUNK_COLOR,
    }];

    let leg_points = frame.leg_chain_w.map(|chain| chain.map(|p| Vec3::new(&p)));
    let leg_lines: [Line; 4] = std::array::from_fn(|leg| {
        Line::new(LINE_STRIP, &leg_points[leg], LINK_THICKNESS_M, LEG_COLOR)
    });
    let feet: [Solid; 4] = std::array::from_fn(|leg| {
        let color = if frame.contact_true[leg] {
            STANCE_COLOR
        } else {
            SWING_COLOR
        };
        Solid::sphere(
            Vec3::new(&frame.feet_pos_w[leg]),
            2.0 * FOOT_RADIUS_M,
            color,
        )
    });

    let arm_points = frame.arm_chain_w.map(|p| Vec3::new(&p));
    let arm_lines = [Line::new(
        LINE_STRIP,
        &arm_points,
        LINK_THICKNESS_M,
        ARM_COLOR,
    )];
    let payload = [Solid::sphere(
        Vec3::new(&frame.payload_pos_w),
        2.0 * PAYLOAD_RADIUS_M,
        PAYLOAD_COLOR,
    )];

    let mut support_points = [Vec3::ZERO; MAX_SUPPORT_POINTS];
    let support = frame.support_points();
    for (dst, src) in support_points.iter_mut().zip(support) {
        *dst = Vec3::ground(src);
    }
    let support_lines = [Line::new(
        LINE_LOOP,
        &support_points[..support.len()],
        0.01,
        SUPPORT_COLOR,
    )];

    let mut markers = [Solid::HIDDEN; 3];
    let mut n_markers = 0;
    for (point, color) in [(frame.zmp_w, TRUE_COLOR), (frame.zmp_est_w, ESTIMATE_COLOR)] {
        if let Some(p) = point {
            markers[n_markers] = Solid::sphere(Vec3::ground(&p), MARKER_DIAMETER_M, color);
            n_markers += 1;
        }
    }
    markers[n_markers] = Solid::sphere(Vec3::new(&frame.com_w), MARKER_DIAMETER_M, COM_COLOR);
    n_markers += 1;

    let mut arrows = [Arrow::HIDDEN; 2];
    let mut n_arrows = 0;
    for (force, color) in [
        (&frame.ee_force_true_w, TRUE_COLOR),
        (&frame.ee_force_est_w, FORCE_ESTIMATE_COLOR),
    ] {
        if let Some(arrow) = Arrow::force(&frame.hook_pos_w, force, color) {
            arrows[n_arrows] = arrow;
            n_arrows += 1;
        }
    }

    let entities = [
        Entity {
            frame_id: TRUNK_FRAME,
            frame_locked: true,
            cubes: &trunk_box,
            ..Entity::world(stamp, "trunk")
        },
        Entity {
            lines: &leg_lines,
            spheres: &feet,
            ..Entity::world(stamp, "legs")
        },
        Entity {
            lines: &arm_lines,
            spheres: &payload,
            ..Entity::world(stamp, "arm")
        },
        Entity {
            lines: &support_lines,
            ..Entity::world(stamp, "support")
        },
        Entity {
            spheres: &markers[..n_markers],
            ..Entity::world(stamp, "zmp")
        },
        Entity {
            arrows: &arrows[..n_arrows],
            ..Entity::world(stamp, "ee_force")
        },
    ];
    serde_json::to_writer(
        out,
        &SceneUpdate {
            deletions: [],
            entities: &entities,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    #[test]
    fn stamp_splits_nanoseconds() {
        assert_eq!(Stamp::from_ns(61_000_000_123), Stamp { sec: 61, nsec: 123 });
    }

    #[test]
    fn arrow_points_along_the_force() {
        for force in [
            [3.0, 0.0, 0.0],
            [0.0, -2.0, 1.0],
            [-5.0, 0.0, 0.0],
            [0.0, 0.0, -19.6],
        ] {
            let arrow = Arrow::force(&[0.0; 3], &force, TRUE_COLOR).unwrap();
            let o = arrow.pose.orientation;
            let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z));
            let f = Vector3::from(force);
            let tip = q * Vector3::x();
            assert!((tip - f.normalize()).norm() < 1e-12, "{force:?}");
            let length = arrow.shaft_length + arrow.head_length;
            assert!((length - f.norm() * FORCE_ARROW_M_PER_N).abs() < 1e-12);
        }
        assert!(Arrow::force(&[0.0; 3], &[0.0; 3], TRUE_COLOR).is_none());
        assert!(Arrow::force(&[0.0; 3], &[f64::NAN, 0.0, 1.0], TRUE_COLOR).is_none());
    }

    #[test]
    fn scene_has_the_documented_entities() {
        let frame = LogFrame {
            support_count: 3,
            support_polygon_w: [[0.2, 0.1], [0.2, -0.1], [-0.2, 0.1], [9.0, 9.0]],
            zmp_w: Some([0.05, 0.0]),
            ee_force_true_w: [0.0, 0.0, -19.6],
            ..LogFrame::default()
        };
        let mut out = Vec::new();
        write_scene(&frame, Stamp::from_ns(2_000_000), &mut out).unwrap();
        let scene: Value = serde_json::from_slice(&out).unwrap();
        let entities = scene["entities"].as_array().unwrap();
        let ids: Vec<&str> = entities.iter().map(|e| e["id"].as_str().unwrap()).collect();
        assert_eq!(ids, ["trunk", "legs", "arm", "support", "zmp", "ee_force"]);
        let trunk = &entities[0];
        assert_eq!(trunk["frame_id"], "trunk");
        assert_eq!(trunk["cubes"][0]["size"]["y"], 0.15);
        assert_eq!(entities[1]["lines"].as_array().unwrap().len(), 4);
        assert_eq!(entities[2]["spheres"][0]["size"]["x"], 0.1);
        let support = &entities[3]["lines"][0];
        assert_eq!(support["type"], 1);
        assert_eq!(support["points"].as_array().unwrap().len(), 3);
        assert_eq!(entities[4]["spheres"].as_array().unwrap().len(), 2);
        assert_eq!(entities[5]["arrows"].as_array().unwrap().len(), 1);
        assert_eq!(trunk["timestamp"]["nsec"], 2_000_000);
    }
}
