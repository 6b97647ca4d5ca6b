//! Typed object ids returned by the [`Model`](crate::Model) name look-ups.
//!
//! An id is a plain index into the model's arrays of that kind. Ids are only obtained from a
//! `Model` (look-up by name or by index with a bounds check), so they are always in range for the
//! model that produced them; using an id with another model is a logic error that is caught by a
//! bounds check (panic), never undefined behaviour.
//!
//! ```
//! use mujoco_sys::{BodyId, Model, ObjectId, ObjectKind};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/aliengo_arm.xml");
//! let model = Model::from_xml_path(path)?;
//! let trunk: BodyId = model.id("trunk")?;
//! assert_eq!(trunk.index(), 1); // body 0 is the world
//! assert_eq!(model.name(trunk), Some("trunk"));
//! assert_eq!(BodyId::KIND, ObjectKind::Body);
//! # Ok::<(), mujoco_sys::Error>(())
//! ```

use std::fmt;

use crate::ffi;

/// The kinds of named MuJoCo objects the safe layer looks up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjectKind {
    /// A body (`mjOBJ_BODY`).
    Body,
    /// A joint (`mjOBJ_JOINT`).
    Joint,
    /// A geom (`mjOBJ_GEOM`).
    Geom,
    /// A site (`mjOBJ_SITE`).
    Site,
    /// A sensor (`mjOBJ_SENSOR`).
    Sensor,
    /// An actuator (`mjOBJ_ACTUATOR`).
    Actuator,
    /// A keyframe (`mjOBJ_KEY`).
    Keyframe,
    /// An equality constraint (`mjOBJ_EQUALITY`).
    Equality,
}

impl ObjectKind {
    pub(crate) fn mj_obj(self) -> ffi::mjtObj {
        match self {
            ObjectKind::Body => ffi::mjtObj::mjOBJ_BODY,
            ObjectKind::Joint => ffi::mjtObj::mjOBJ_JOINT,
            ObjectKind::Geom => ffi::mjtObj::mjOBJ_GEOM,
            ObjectKind::Site => ffi::mjtObj::mjOBJ_SITE,
            ObjectKind::Sensor => ffi::mjtObj::mjOBJ_SENSOR,
            ObjectKind::Actuator => ffi::mjtObj::mjOBJ_ACTUATOR,
            ObjectKind::Keyframe => ffi::mjtObj::mjOBJ_KEY,
            ObjectKind::Equality => ffi::mjtObj::mjOBJ_EQUALITY,
        }
    }
}

impl fmt::Display for ObjectKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            ObjectKind::Body => "body",
            ObjectKind::Joint => "joint",
            ObjectKind::Geom => "geom",
            ObjectKind::Site => "site",
            ObjectKind::Sensor => "sensor",
            ObjectKind::Actuator => "actuator",
            ObjectKind::Keyframe => "keyframe",
            ObjectKind::Equality => "equality",
        };
        f.write_str(s)
    }
}

pub(crate) mod sealed {
    /// Construction of ids is reserved to this crate, so that every id came from a model.
    pub trait FromIndex {
        fn from_index(index: usize) -> Self;
    }
}

/// Common behaviour of the typed ids (implemented only by this crate's id types).
pub trait ObjectId: Copy + sealed::FromIndex {
    /// The object kind this id refers to.
    const KIND: ObjectKind;
    /// The index into the model's arrays of this kind.
    fn index(self) -> usize;
}

macro_rules! typed_id {
    ($(#[$doc:meta])* $name:ident, $kind:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub(crate) usize);

        impl ObjectId for $name {
            const KIND: ObjectKind = ObjectKind::$kind;
            fn index(self) -> usize {
                self.0
            }
        }

        impl sealed::FromIndex for $name {
            fn from_index(index: usize) -> Self {
                Self(index)
            }
        }

        impl $name {
            /// The index into the model's arrays of this kind.
            pub fn index(self) -> usize {
                self.0
            }
        }
    };
}

typed_id!(
    /// Id of a body; body 0 is the world.
    BodyId, Body
);
typed_id!(
    /// Id of a joint.
    JointId, Joint
);
typed_id!(
    /// Id of a geom.
    GeomId, Geom
);
typed_id!(
    /// Id of a site.
    SiteId, Site
);
typed_id!(
    /// Id of a sensor.
    SensorId, Sensor
);
typed_id!(
    /// Id of an actuator (its index into `ctrl`).
    ActuatorId, Actuator
);
typed_id!(
    /// Id of a keyframe.
    KeyframeId, Keyframe
);
typed_id!(
    /// Id of an equality constraint.
    EqualityId, Equality
);
