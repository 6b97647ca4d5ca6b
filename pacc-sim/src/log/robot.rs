//! Plain-data description of the robot for the 3D view: its bodies (one frame each on `/tf`),
//! the shapes attached to them (drawn once on `/robot`) and the names of its joints
//! (`/joint_states`).
//!
//! The episode fills a [`RobotModel`] from the simulator's model once per run and a slice of
//! [`BodyPose`]s per logged tick; nothing here refers to the simulator.

use crate::step::{N_ARM_JOINTS, N_LEG_JOINTS};

/// A pose: position (m) and orientation as a unit quaternion (w, x, y, z), of a child frame in
/// a parent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPose {
    /// Position of the child's origin in the parent frame (m).
    pub pos_m: [f64; 3],
    /// Orientation, parent from child, unit quaternion (w, x, y, z).
    pub quat_wxyz: [f64; 4],
}

impl BodyPose {
    /// The identity pose.
    pub const IDENTITY: BodyPose = BodyPose {
        pos_m: [0.0; 3],
        quat_wxyz: [1.0, 0.0, 0.0, 0.0],
    };
}

impl Default for BodyPose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// Shape of a drawn part, sizes in metres, centred on its pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box with these half sizes along x, y, z.
    Box {
        /// Half sizes (m).
        half_sizes_m: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius_m: f64,
    },
    /// An ellipsoid with these semi-axes along x, y, z.
    Ellipsoid {
        /// Semi-axes (m).
        semi_axes_m: [f64; 3],
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius (m).
        radius_m: f64,
        /// Half length along z (m).
        half_length_m: f64,
    },
    /// A capsule along z: a cylinder with a hemisphere at each end.
    Capsule {
        /// Radius (m).
        radius_m: f64,
        /// Half length of the cylinder part along z (m).
        half_length_m: f64,
    },
}

/// One drawn part of a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// Index of the body it is attached to in [`RobotModel::bodies`].
    pub body: usize,
    /// Pose in the body's frame.
    pub pose_b: BodyPose,
    /// Shape and size.
    pub shape: Shape,
    /// Colour: red, green, blue, alpha in [0, 1].
    pub rgba: [f64; 4],
}

/// A rigid body: a frame of the TF tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Frame id (the body's name).
    pub name: String,
    /// Index of the parent body in [`RobotModel::bodies`]; `None` for a body attached to the
    /// world (its frame's parent is [`super::WORLD_FRAME`]).
    pub parent: Option<usize>,
}

/// An extra frame fixed to a body (for example a foot centre).
#[derive(Debug, Clone, PartialEq)]
pub struct FixedFrame {
    /// Frame id.
    pub name: String,
    /// Index of the body it is fixed to in [`RobotModel::bodies`].
    pub body: usize,
    /// Pose in the body's frame.
    pub pose_b: BodyPose,
}

/// What the 3D view draws of the robot and what its frames and joints are called.
///
/// [`Default`] is an unknown robot: no bodies, no parts; `/tf` then carries the trunk frame
/// only (from [`super::StepRecord::base_pos_w_m`]) and the joints get generic names.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// Bodies, parents before children.
    pub bodies: Vec<Body>,
    /// Frames fixed to bodies.
    pub fixed_frames: Vec<FixedFrame>,
    /// Drawn parts.
    pub parts: Vec<Part>,
    /// Names of the 12 leg joints, in [`super::StepRecord::joint_q_rad`]'s order.
    pub leg_joint_names: [String; N_LEG_JOINTS],
    /// Names of the 3 arm joints, in [`super::StepRecord::arm_q_rad`]'s order.
    pub arm_joint_names: [String; N_ARM_JOINTS],
}

impl Default for RobotModel {
    fn default() -> Self {
        use pacc_gait::Leg;
        Self {
            bodies: Vec::new(),
            fixed_frames: Vec::new(),
            parts: Vec::new(),
            leg_joint_names: std::array::from_fn(|j| {
                format!("{}_{}_joint", Leg::ALL[j / 3].name(), Leg::JOINTS[j % 3])
            }),
            arm_joint_names: std::array::from_fn(|j| format!("arm_joint{}", j + 1)),
        }
    }
}

impl RobotModel {
    /// Check the indices: every parent comes before its child, every part and fixed frame
    /// names an existing body, names are unique. Returns a message naming the culprit.
    ///
    /// ```
    /// use pacc_sim::log::{Body, RobotModel};
    /// let mut robot = RobotModel::default();
    /// robot.bodies.push(Body { name: "trunk".into(), parent: None });
    /// robot.bodies.push(Body { name: "hip".into(), parent: Some(0) });
    /// assert!(robot.validate().is_ok());
    /// robot.bodies[0].parent = Some(1);
    /// assert!(robot.validate().unwrap_err().to_string().contains("trunk"));
    /// ```
    pub fn validate(&self) -> Result<(), RobotModelError> {
        let mut names = std::collections::BTreeSet::new();
        for (i, body) in self.bodies.iter().enumerate() {
            if body.parent.is_some_and(|p| p >= i) {
                return Err(RobotModelError::ParentAfterChild {
                    body: body.name.clone(),
                    parent: body.parent,
                    index: i,
                });
            }
            if !names.insert(body.name.as_str()) || body.name == super::WORLD_FRAME {
                return Err(RobotModelError::DuplicateName(body.name.clone()));
            }
        }
        for frame in &self.fixed_frames {
            if frame.body >= self.bodies.len() || !names.insert(frame.name.as_str()) {
                return Err(RobotModelError::FixedFrame {
                    name: frame.name.clone(),
                    body: frame.body,
                });
            }
        }
        if let Some(part) = self.parts.iter().find(|p| p.body >= self.bodies.len()) {
            return Err(RobotModelError::PartBody {
                body: part.body,
                bodies: self.bodies.len(),
            });
        }
        Ok(())
    }
}

/// A [`RobotModel`] whose frames do not form a tree ([`RobotModel::validate`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RobotModelError {
    /// A body's parent index is not below its own.
    ParentAfterChild {
        /// The body's name.
        body: String,
        /// Its parent index.
        parent: Option<usize>,
        /// Its own index.
        index: usize,
    },
    /// Two frames share a name (or a body is named like the world frame).
    DuplicateName(String),
    /// A fixed frame names no body, or a taken name.
    FixedFrame {
        /// The frame's name.
        name: String,
        /// Its body index.
        body: usize,
    },
    /// A part on a body index out of range.
    PartBody {
        /// The part's body index.
        body: usize,
        /// The number of bodies.
        bodies: usize,
    },
}

impl std::fmt::Display for RobotModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::ParentAfterChild {
                body,
                parent,
                index,
            } => write!(
                f,
                "body {body:?}: parent index {parent:?} must be below {index}"
            ),
            Self::DuplicateName(name) => write!(f, "body {name:?}: duplicate frame name"),
            Self::FixedFrame { name, body } => write!(
                f,
                "fixed frame {name:?}: body index {body} out of range or duplicate name"
            ),
            Self::PartBody { body, bodies } => {
                write!(f, "part on body index {body}: out of range (0..{bodies})")
            }
        }
    }
}

impl std::error::Error for RobotModelError {}

/// `a * b` for unit quaternions (w, x, y, z).
pub(crate) fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let [aw, ax, ay, az] = *a;
    let [bw, bx, by, bz] = *b;
    [
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ]
}

/// Rotate `v` by the unit quaternion `q` (w, x, y, z).
pub(crate) fn rotate(q: &[f64; 4], v: &[f64; 3]) -> [f64; 3] {
    let p = quat_mul(&quat_mul(q, &[0.0, v[0], v[1], v[2]]), &conjugate(q));
    [p[1], p[2], p[3]]
}

fn conjugate(q: &[f64; 4]) -> [f64; 4] {
    [q[0], -q[1], -q[2], -q[3]]
}

/// The pose of `child` in `parent`'s frame, both given in a common frame.
pub fn relative_pose(parent: &BodyPose, child: &BodyPose) -> BodyPose {
    let inv = conjugate(&parent.quat_wxyz);
    let d: [f64; 3] = std::array::from_fn(|i| child.pos_m[i] - parent.pos_m[i]);
    BodyPose {
        pos_m: rotate(&inv, &d),
        quat_wxyz: quat_mul(&inv, &child.quat_wxyz),
    }
}

/// `outer` composed with `inner` (`inner` given in `outer`'s child frame).
pub fn compose(outer: &BodyPose, inner: &BodyPose) -> BodyPose {
    let r = rotate(&outer.quat_wxyz, &inner.pos_m);
    BodyPose {
        pos_m: std::array::from_fn(|i| outer.pos_m[i] + r[i]),
        quat_wxyz: quat_mul(&outer.quat_wxyz, &inner.quat_wxyz),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn relative_pose_inverts_compose() {
        let half = 0.3_f64;
        let parent = BodyPose {
            pos_m: [1.0, -2.0, 0.5],
            quat_wxyz: [half.cos(), 0.0, 0.0, half.sin()],
        };
        let n = (1.0f64 + 4.0 + 9.0).sqrt();
        let local = BodyPose {
            pos_m: [0.2, 0.1, -0.3],
            quat_wxyz: [0.8, 0.6 / n, 1.2 / n, 1.8 / n],
        };
        let child = compose(&parent, &local);
        let back = relative_pose(&parent, &child);
        assert!(close(&back.pos_m, &local.pos_m), "{back:?}");
        assert!(close(&back.quat_wxyz, &local.quat_wxyz), "{back:?}");
        // A quarter turn about z takes +x to +y.
        let quarter = std::f64::consts::FRAC_PI_4;
        let r = rotate(&[quarter.cos(), 0.0, 0.0, quarter.sin()], &[1.0, 0.0, 0.0]);
        assert!(close(&r, &[0.0, 1.0, 0.0]), "{r:?}");
    }

    #[test]
    fn default_joint_names_follow_the_frame_order() {
        let robot = RobotModel::default();
        assert_eq!(robot.leg_joint_names[0], "FL_hip_joint");
        assert_eq!(robot.leg_joint_names[11], "RR_calf_joint");
        assert_eq!(robot.arm_joint_names[2], "arm_joint3");
        assert!(robot.validate().is_ok());
    }
}
