//! Bindings to the MuJoCo 2.2.2 C library (Debian `libmujoco-dev`) and a safe layer over them.
//!
//! # Layout
//!
//! - [`ffi`]: the raw items bindgen generates from `/usr/include/mujoco/mujoco.h` at build time.
//! - The crate root: the safe layer, [`Model`], [`Data`], typed ids ([`BodyId`], [`JointId`],
//!   ...), [`Contact`] and the [`Error`] type. No public signature of the safe layer is `unsafe`.
//!
//! The safe layer lives inside this `-sys` crate rather than in a crate of its own because the
//! project rule is that only `mujoco-sys` (and the simulation library `pacc-sim` on top of it) may touch MuJoCo: keeping every
//! `unsafe` MuJoCo call in one crate keeps that rule checkable with one grep.
//!
//! # Building
//!
//! `build.rs` runs bindgen (needs libclang: Debian `libclang-dev`) and links `libmujoco.so`
//! (Debian ships no pkg-config file). It looks in `/usr/include` and
//! `/usr/lib/x86_64-linux-gnu` unless `MUJOCO_DIR` (with `include/` and `lib/`) or
//! `MUJOCO_INCLUDE_DIR` and `MUJOCO_LIB_DIR` say otherwise. A missing header or library stops
//! the build with one sentence naming the packages to install: `libmujoco-dev libclang-dev`.
//! At run time [`init`] (called by every load) refuses a library whose `mj_version()` differs
//! from `mjVERSION_HEADER` (222).
//!
//! # Errors, warnings, divergence
//!
//! See [`runtime`]: MuJoCo errors are prevented by validating inputs in Rust; the installed
//! error handler aborts with the message as a last resort (it never returns into MuJoCo and
//! never calls `exit()`). Compiler errors come back as [`Error::Load`] with MuJoCo's text.
//! Warnings are collected ([`take_warnings`], [`Data::warning_count`]) and
//! [`Data::check_divergence`] turns bad-state warnings and NaNs into [`Error::Diverged`].
//!
//! # Threads
//!
//! [`Model`] is `Send + Sync` and is shared as `Arc<Model>` after any parameter edits;
//! [`Data`] is `Send`, created from an `Arc<Model>` which it keeps alive. Loading is
//! serialised by a global mutex. MuJoCo's compiler swaps the global error handlers while it
//! compiles, so a MuJoCo error raised by another thread's step during a load would reach the
//! compiler's handler; the input validation above is what keeps that from happening.
//!
//! # The scene `assets/aliengo_arm.xml`
//!
//! Aliengo (24.638 kg) with a 1.408 kg passive yaw-pitch-pitch arm at the front of the trunk and a
//! payload body at the hook, written from the robot's facts in `docs/robot.md` (primitive geoms).
//! The choices made where the facts were silent are documented in the XML header; the most
//! important ones: the arm joints' spring reference is 0 (the arm sags under the payload to its
//! static equilibrium, which is removed before RMS), the payload body ships with mass 0 and is
//! set per scenario with [`Model::set_body_mass_inertia`], the leg joints use the uniform
//! parameters (armature 0.01, damping 0.6, frictionloss 0.2), the floor friction is 1.5 with
//! elliptic cones (impratio 100), and the inactive equalities `trunk_hold` (weld of the trunk in
//! the standing pose) and `arm_hold1..3` (one arm joint each) provide the fixed-base variant used by
//! the arm tests. The keyframe `stand` puts the trunk at z = 0.3373 m with the feet just touching
//! the floor.
//!
//! A scenario sets the payload with [`Model::set_body_mass_inertia`] on body `payload`; the tests
//! use a solid sphere of the `payload_geom` radius (0.05 m): inertia `0.4 m r^2` on each axis.
//!
//! The force sensor `hook_force` (site `hook_site` in the payload body) reads the force the arm
//! exerts on the payload in the site frame (at rest `+m g` up); the force on the robot is its
//! negative. [`Contact::force_w_n`] is the force `geom1` exerts on `geom2` (floor first).
//!
//! Recorded numbers (checked by the tests; trunk welded in the standing pose, arm D
//! configuration, springref 0): the hook is at (0.5565, 0, 0.0985) m in the trunk frame at
//! q = 0, and the static equilibrium (q1, q2, q3) / hook position in the trunk frame are
//!
//! | payload | k2 (N m/rad) | q (rad) | hook (m) |
//! |---|---|---|---|
//! | 0 kg | 5 | (0, 0.2196, -0.0027) | (0.5378, 0, 0.0539) |
//! | 1 kg | 5 | (0, 0.5729, -0.0924) | (0.5090, 0, -0.0142) |
//! | 2 kg | 10 | (0, 0.4867, -0.1146) | (0.5292, 0, -0.0007) |
//! | 5 kg | 25 | (0, 0.4480, -0.1626) | (0.5475, 0, 0.0048) |
//!
//! (UD configuration, softer joint 3: 0 kg (0, 0.2249, -0.0565), 1 kg (0, 0.7759, -0.5973),
//! 2 kg (0, 0.6217, -0.4549), 5 kg (0, 0.5263, -0.3649).)
//!
//! ```
//! use std::sync::Arc;
//! use mujoco_sys::{Data, Model};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/aliengo_arm.xml");
//! let model = Arc::new(Model::from_xml_path(path)?);
//! let mut data = Data::new(Arc::clone(&model))?;
//! data.reset_to_keyframe_named("stand")?;
//! let hook = model.site("hook_site")?;
//! let hook_z_m = data.site_xpos_w_m(hook)[2];
//! assert!(hook_z_m > 0.3 && hook_z_m < 0.5);
//! # Ok::<(), mujoco_sys::Error>(())
//! ```

#![deny(missing_docs)]

/// Raw bindgen output for `mujoco.h` (MuJoCo 2.2.2). Every item here is `unsafe` to use.
#[allow(
    non_upper_case_globals,
    non_camel_case_types,
    non_snake_case,
    dead_code,
    missing_docs,
    clippy::all,
    rustdoc::all
)]
pub mod ffi {
    include!(concat!(env!("OUT_DIR"), "/bindings.rs"));
}

mod contact;
mod data;
mod error;
mod ids;
mod model;
pub mod runtime;

pub use contact::Contact;
pub use data::{Data, Warning};
pub use error::{DivergenceCause, Error, Result};
pub use ids::{
    ActuatorId, BodyId, EqualityId, GeomId, JointId, KeyframeId, ObjectId, ObjectKind, SensorId,
    SiteId,
};
pub use model::{GeomType, JointType, Model, WeldTarget};
pub use runtime::{init, library_version, library_version_string, take_warnings, HEADER_VERSION};
