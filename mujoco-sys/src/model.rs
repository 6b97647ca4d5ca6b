//! [`Model`]: a compiled MuJoCo model (`mjModel`), its name look-ups and parameter editing.

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int};
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use crate::error::{Error, Result};
use crate::ffi;
use crate::ids::{
    ActuatorId, BodyId, EqualityId, GeomId, JointId, KeyframeId, ObjectId, ObjectKind, SensorId,
    SiteId,
};
use crate::runtime;

/// Size of the buffer receiving MuJoCo's load error or warning text.
const ERROR_BUFFER_LEN: usize = 1000;

/// Joint types (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// 6-DoF free joint: 7 qpos (position, quaternion w x y z), 6 dofs.
    Free,
    /// 3-DoF ball joint: 4 qpos (quaternion), 3 dofs.
    Ball,
    /// 1-DoF prismatic joint.
    Slide,
    /// 1-DoF revolute joint.
    Hinge,
}

impl JointType {
    /// Number of qpos entries of this joint type.
    pub fn nq(self) -> usize {
        match self {
            JointType::Free => 7,
            JointType::Ball => 4,
            JointType::Slide | JointType::Hinge => 1,
        }
    }

    /// Number of degrees of freedom (qvel entries) of this joint type.
    pub fn nv(self) -> usize {
        match self {
            JointType::Free => 6,
            JointType::Ball => 3,
            JointType::Slide | JointType::Hinge => 1,
        }
    }
}

/// Geom shapes (`mjtGeom`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeomType {
    /// Infinite plane (size: half extents of the drawn rectangle, grid spacing).
    Plane,
    /// Height field.
    HeightField,
    /// Sphere (size\[0\]: radius).
    Sphere,
    /// Capsule along the geom's z axis (size\[0\]: radius, size\[1\]: half length of the
    /// cylinder part).
    Capsule,
    /// Ellipsoid (size: the three semi-axes).
    Ellipsoid,
    /// Cylinder along the geom's z axis (size\[0\]: radius, size\[1\]: half length).
    Cylinder,
    /// Box (size: the three half sizes).
    Box,
    /// Triangle mesh.
    Mesh,
}

/// What a weld equality holds (`eq_data` of an `mjEQ_WELD` constraint, MuJoCo 2.2 layout).
///
/// MuJoCo drives two things to zero: the distance between the point `anchor_body1_m` of body 1
/// and the point `anchor_body2_m` of body 2 (each in its body's frame), and the vector part of
/// `conj(q2) * q1 * relquat` (`q1`, `q2`: the bodies' world orientations). A weld is thus
/// satisfied when body 1 sits with that point on body 2's point and with orientation
/// `q1 = q2 * conj(relquat)`. With body 2 the world (a weld with `body1` only),
/// `anchor_body2_m` is a world point and `conj(relquat)` body 1's world orientation: moving
/// them between steps moves the pose the weld holds body 1 in.
///
/// The compiler fills these when it compiles the model: for the shipped scene's `trunk_hold`
/// (no `anchor`, no `relpose`) the held point is the trunk point that lies on the world origin
/// at `qpos0`, `(0, 0, -0.3373)` in the trunk's frame, and `relquat` is the identity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeldTarget {
    /// The held point in body 2's frame, m (`eq_data[0..3]`).
    pub anchor_body2_m: [f64; 3],
    /// The held point in body 1's frame, m (`eq_data[3..6]`).
    pub anchor_body1_m: [f64; 3],
    /// The relative orientation, unit quaternion (w, x, y, z) (`eq_data[6..10]`).
    pub relquat: [f64; 4],
    /// Scale of the rotational part of the constraint (`eq_data[10]`).
    pub torquescale: f64,
}

/// A compiled MuJoCo model.
///
/// Load it once, edit parameters if needed (`&mut self` methods), then share it read-only as
/// `Arc<Model>` between threads; every [`Data`](crate::Data) keeps its model alive. Freed with
/// `mj_deleteModel` on drop.
///
/// ```
/// use mujoco_sys::Model;
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/aliengo_arm.xml");
/// let mut model = Model::from_xml_path(path)?;
/// let payload = model.body("payload")?;
/// model.set_body_mass_inertia(payload, 2.0, [0.002; 3])?;
/// assert_eq!(model.body_mass_kg(payload), 2.0);
/// assert_eq!((model.nq(), model.nv(), model.nu()), (22, 21, 12));
/// # Ok::<(), mujoco_sys::Error>(())
/// ```
pub struct Model {
    ptr: NonNull<ffi::mjModel>,
    path: PathBuf,
    load_warning: Option<String>,
}

// SAFETY: an mjModel is a plain block of memory owned by this value. It is only mutated through
// `&mut self`, and MuJoCo documents that one mjModel may be read by many threads at once.
unsafe impl Send for Model {}
// SAFETY: see above; `&Model` only allows reads.
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: the pointer came from mj_loadXML and is freed exactly once.
        unsafe { ffi::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("path", &self.path)
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .finish()
    }
}

/// Builds a slice from a MuJoCo array pointer; empty when the array is absent.
///
/// # Safety
/// `ptr` must be null with `len == 0`, or point to `len` initialised values that live as long as
/// the returned borrow.
pub(crate) unsafe fn raw_slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if ptr.is_null() || len == 0 {
        &[]
    } else {
        std::slice::from_raw_parts(ptr, len)
    }
}

/// Mutable variant of [`raw_slice`].
///
/// # Safety
/// As for [`raw_slice`], and the memory must not be aliased during the borrow.
pub(crate) unsafe fn raw_slice_mut<'a, T>(ptr: *mut T, len: usize) -> &'a mut [T] {
    if ptr.is_null() || len == 0 {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(ptr, len)
    }
}

fn usize_of(n: c_int) -> usize {
    usize::try_from(n).unwrap_or(0)
}

fn check_finite_nonnegative(field: &'static str, object: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::OutOfRange {
            field,
            object: object.to_owned(),
            value,
            allowed: "finite and >= 0",
        })
    }
}

impl Model {
    /// Loads and compiles an MJCF (or URDF) file.
    ///
    /// Errors: [`Error::InvalidPath`] for a missing file, [`Error::Load`] with MuJoCo's message
    /// when the compiler rejects it, [`Error::VersionMismatch`] when the library is not 2.2.2.
    /// A warning left by the compiler on success is kept in [`Model::load_warning`].
    pub fn from_xml_path(path: impl AsRef<Path>) -> Result<Model> {
        runtime::init()?;
        let path = path.as_ref();
        if !path.is_file() {
            return Err(Error::InvalidPath {
                path: path.to_owned(),
                reason: "no such file",
            });
        }
        let c_path = path
            .to_str()
            .and_then(|s| CString::new(s).ok())
            .ok_or_else(|| Error::InvalidPath {
                path: path.to_owned(),
                reason: "not valid UTF-8 or contains a NUL byte",
            })?;
        let mut buffer = vec![0 as c_char; ERROR_BUFFER_LEN];
        let raw = {
            let _guard = runtime::load_lock();
            // SAFETY: c_path is NUL-terminated, vfs may be NULL, the buffer has the stated size.
            let raw = unsafe {
                ffi::mj_loadXML(
                    c_path.as_ptr(),
                    std::ptr::null(),
                    buffer.as_mut_ptr(),
                    ERROR_BUFFER_LEN as c_int,
                )
            };
            // SAFETY: releases MuJoCo's copy of the parsed XML (global state, under the lock).
            unsafe { ffi::mj_freeLastXML() };
            raw
        };
        // SAFETY: MuJoCo NUL-terminates the buffer (it was zeroed, and is never fully written).
        let message = unsafe { CStr::from_ptr(buffer.as_ptr()) }
            .to_string_lossy()
            .trim()
            .to_owned();
        match NonNull::new(raw) {
            None => Err(Error::Load {
                path: path.to_owned(),
                message: if message.is_empty() {
                    String::from("unknown error")
                } else {
                    message
                },
            }),
            Some(ptr) => Ok(Model {
                ptr,
                path: path.to_owned(),
                load_warning: (!message.is_empty()).then_some(message),
            }),
        }
    }

    /// An independent deep copy (`mj_copyModel`), e.g. to edit parameters per scenario without
    /// reloading the file.
    pub fn try_clone(&self) -> Result<Model> {
        // SAFETY: valid source model; a NULL destination makes MuJoCo allocate a new model.
        let raw = unsafe { ffi::mj_copyModel(std::ptr::null_mut(), self.raw()) };
        let ptr = NonNull::new(raw).ok_or(Error::Allocation {
            what: "mjModel copy",
        })?;
        Ok(Model {
            ptr,
            path: self.path.clone(),
            load_warning: self.load_warning.clone(),
        })
    }

    pub(crate) fn raw(&self) -> &ffi::mjModel {
        // SAFETY: the pointer is valid for the lifetime of self.
        unsafe { self.ptr.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut ffi::mjModel {
        // SAFETY: valid, and `&mut self` guarantees exclusive access.
        unsafe { self.ptr.as_mut() }
    }

    /// Raw pointer to the underlying `mjModel`, for code that must call MuJoCo directly.
    /// Dereferencing it is the caller's `unsafe` responsibility; it lives as long as `self`.
    pub fn as_ptr(&self) -> *const ffi::mjModel {
        self.ptr.as_ptr()
    }

    /// The file the model was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The compiler's warning text, when loading succeeded with a warning.
    pub fn load_warning(&self) -> Option<&str> {
        self.load_warning.as_deref()
    }

    /// Number of generalised coordinates.
    pub fn nq(&self) -> usize {
        usize_of(self.raw().nq)
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        usize_of(self.raw().nv)
    }
    /// Number of actuators (controls).
    pub fn nu(&self) -> usize {
        usize_of(self.raw().nu)
    }
    /// Number of bodies, including the world body 0.
    pub fn nbody(&self) -> usize {
        usize_of(self.raw().nbody)
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        usize_of(self.raw().njnt)
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        usize_of(self.raw().ngeom)
    }
    /// Number of sites.
    pub fn nsite(&self) -> usize {
        usize_of(self.raw().nsite)
    }
    /// Number of sensors.
    pub fn nsensor(&self) -> usize {
        usize_of(self.raw().nsensor)
    }
    /// Total length of the sensor data vector.
    pub fn nsensordata(&self) -> usize {
        usize_of(self.raw().nsensordata)
    }
    /// Number of keyframes.
    pub fn nkey(&self) -> usize {
        usize_of(self.raw().nkey)
    }
    /// Number of equality constraints.
    pub fn neq(&self) -> usize {
        usize_of(self.raw().neq)
    }
    /// Number of objects of a kind.
    pub fn count(&self, kind: ObjectKind) -> usize {
        match kind {
            ObjectKind::Body => self.nbody(),
            ObjectKind::Joint => self.njnt(),
            ObjectKind::Geom => self.ngeom(),
            ObjectKind::Site => self.nsite(),
            ObjectKind::Sensor => self.nsensor(),
            ObjectKind::Actuator => self.nu(),
            ObjectKind::Keyframe => self.nkey(),
            ObjectKind::Equality => self.neq(),
        }
    }

    /// Integration time step, s.
    pub fn timestep_s(&self) -> f64 {
        self.raw().opt.timestep
    }

    /// Gravity vector in the world frame, m/s^2.
    pub fn gravity_w_mps2(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }

    /// Looks up an object of type `I` by name.
    pub fn id<I: ObjectId>(&self, name: &str) -> Result<I> {
        let unknown = || Error::UnknownName {
            kind: I::KIND,
            name: name.to_owned(),
        };
        let c_name = CString::new(name).map_err(|_| unknown())?;
        // SAFETY: the model is valid and c_name is NUL-terminated.
        let id = unsafe { ffi::mj_name2id(self.raw(), I::KIND.mj_obj() as c_int, c_name.as_ptr()) };
        usize::try_from(id)
            .map(I::from_index)
            .map_err(|_| unknown())
    }

    /// Converts an index into a typed id, checking it is in range.
    pub fn id_from_index<I: ObjectId>(&self, index: usize) -> Option<I> {
        (index < self.count(I::KIND)).then(|| I::from_index(index))
    }

    /// The name of an object, `None` when it is unnamed.
    pub fn name<I: ObjectId>(&self, id: I) -> Option<&str> {
        assert!(
            id.index() < self.count(I::KIND),
            "{} id out of range",
            I::KIND
        );
        // SAFETY: the id is in range; the returned pointer points into m->names (or is NULL).
        let ptr =
            unsafe { ffi::mj_id2name(self.raw(), I::KIND.mj_obj() as c_int, id.index() as c_int) };
        if ptr.is_null() {
            return None;
        }
        // SAFETY: names are NUL-terminated and live as long as the model.
        let s = unsafe { CStr::from_ptr(ptr) }.to_str().ok()?;
        (!s.is_empty()).then_some(s)
    }

    pub(crate) fn describe<I: ObjectId>(&self, id: I) -> String {
        match self.name(id) {
            Some(n) => format!("{} {n:?}", I::KIND),
            None => format!("{} #{}", I::KIND, id.index()),
        }
    }

    /// Body id by name.
    pub fn body(&self, name: &str) -> Result<BodyId> {
        self.id(name)
    }
    /// Joint id by name.
    pub fn joint(&self, name: &str) -> Result<JointId> {
        self.id(name)
    }
    /// Geom id by name.
    pub fn geom(&self, name: &str) -> Result<GeomId> {
        self.id(name)
    }
    /// Site id by name.
    pub fn site(&self, name: &str) -> Result<SiteId> {
        self.id(name)
    }
    /// Sensor id by name.
    pub fn sensor(&self, name: &str) -> Result<SensorId> {
        self.id(name)
    }
    /// Actuator id by name.
    pub fn actuator(&self, name: &str) -> Result<ActuatorId> {
        self.id(name)
    }
    /// Keyframe id by name.
    pub fn keyframe(&self, name: &str) -> Result<KeyframeId> {
        self.id(name)
    }
    /// Equality constraint id by name.
    pub fn equality(&self, name: &str) -> Result<EqualityId> {
        self.id(name)
    }

    // ----- bodies -----

    fn body_slice(&self, ptr: *const f64, width: usize) -> &[f64] {
        // SAFETY: MuJoCo body arrays have nbody * width entries.
        unsafe { raw_slice(ptr, self.nbody() * width) }
    }

    /// Mass of one body, kg.
    pub fn body_mass_kg(&self, body: BodyId) -> f64 {
        self.body_slice(self.raw().body_mass, 1)[body.0]
    }

    /// Diagonal inertia of one body in its principal frame, kg m^2.
    pub fn body_inertia_kgm2(&self, body: BodyId) -> [f64; 3] {
        let s = &self.body_slice(self.raw().body_inertia, 3)[3 * body.0..3 * body.0 + 3];
        [s[0], s[1], s[2]]
    }

    /// Mass of the subtree rooted at a body, kg (valid after any edit: recomputed by
    /// `mj_setConst`).
    pub fn body_subtree_mass_kg(&self, body: BodyId) -> f64 {
        self.body_slice(self.raw().body_subtreemass, 1)[body.0]
    }

    /// CoM position of a body in its own frame, m.
    pub fn body_ipos_b_m(&self, body: BodyId) -> [f64; 3] {
        let s = &self.body_slice(self.raw().body_ipos, 3)[3 * body.0..3 * body.0 + 3];
        [s[0], s[1], s[2]]
    }

    /// Parent of a body (the world body is its own parent).
    pub fn body_parent(&self, body: BodyId) -> BodyId {
        // SAFETY: body_parentid has nbody entries.
        let parents = unsafe { raw_slice(self.raw().body_parentid, self.nbody()) };
        BodyId(usize_of(parents[body.0]))
    }

    /// Sum of all body masses, kg (`mj_getTotalmass`).
    pub fn total_mass_kg(&self) -> f64 {
        // SAFETY: valid model.
        unsafe { ffi::mj_getTotalmass(self.raw()) }
    }

    // ----- joints -----

    /// Type of a joint.
    pub fn joint_type(&self, joint: JointId) -> JointType {
        // SAFETY: jnt_type has njnt entries.
        let t = unsafe { raw_slice(self.raw().jnt_type, self.njnt()) }[joint.0];
        match t {
            0 => JointType::Free,
            1 => JointType::Ball,
            2 => JointType::Slide,
            _ => JointType::Hinge,
        }
    }

    /// Index of the joint's first entry in `qpos`.
    pub fn joint_qpos_adr(&self, joint: JointId) -> usize {
        // SAFETY: jnt_qposadr has njnt entries.
        usize_of(unsafe { raw_slice(self.raw().jnt_qposadr, self.njnt()) }[joint.0])
    }

    /// Index of the joint's first entry in `qvel` (its first dof).
    pub fn joint_dof_adr(&self, joint: JointId) -> usize {
        // SAFETY: jnt_dofadr has njnt entries.
        usize_of(unsafe { raw_slice(self.raw().jnt_dofadr, self.njnt()) }[joint.0])
    }

    /// Joint stiffness, N m/rad (hinge) or N/m (slide).
    pub fn joint_stiffness(&self, joint: JointId) -> f64 {
        // SAFETY: jnt_stiffness has njnt entries.
        (unsafe { raw_slice(self.raw().jnt_stiffness, self.njnt()) })[joint.0]
    }

    /// Spring reference position of a hinge/slide joint (`qpos_spring`), rad or m.
    pub fn joint_springref(&self, joint: JointId) -> f64 {
        // SAFETY: qpos_spring has nq entries.
        (unsafe { raw_slice(self.raw().qpos_spring, self.nq()) })[self.joint_qpos_adr(joint)]
    }

    /// Damping of the joint's first dof, N m s/rad (hinge) or N s/m (slide).
    pub fn joint_damping(&self, joint: JointId) -> f64 {
        // SAFETY: dof_damping has nv entries.
        (unsafe { raw_slice(self.raw().dof_damping, self.nv()) })[self.joint_dof_adr(joint)]
    }

    /// Armature (rotor inertia) of the joint's first dof, kg m^2.
    pub fn joint_armature(&self, joint: JointId) -> f64 {
        // SAFETY: dof_armature has nv entries.
        (unsafe { raw_slice(self.raw().dof_armature, self.nv()) })[self.joint_dof_adr(joint)]
    }

    /// Joint range `(lower, upper)` if the joint is limited.
    pub fn joint_range(&self, joint: JointId) -> Option<(f64, f64)> {
        // SAFETY: jnt_limited has njnt entries, jnt_range 2 * njnt.
        let limited = unsafe { raw_slice(self.raw().jnt_limited, self.njnt()) }[joint.0] != 0;
        let range = unsafe { raw_slice(self.raw().jnt_range, 2 * self.njnt()) };
        limited.then(|| (range[2 * joint.0], range[2 * joint.0 + 1]))
    }

    /// Body a joint belongs to.
    pub fn joint_body(&self, joint: JointId) -> BodyId {
        // SAFETY: jnt_bodyid has njnt entries.
        BodyId(usize_of(
            unsafe { raw_slice(self.raw().jnt_bodyid, self.njnt()) }[joint.0],
        ))
    }

    // ----- sensors, actuators, geoms, sites -----

    /// Index of the sensor's first value in `sensordata`.
    pub fn sensor_adr(&self, sensor: SensorId) -> usize {
        // SAFETY: sensor_adr has nsensor entries.
        usize_of(unsafe { raw_slice(self.raw().sensor_adr, self.nsensor()) }[sensor.0])
    }

    /// Number of values of a sensor.
    pub fn sensor_dim(&self, sensor: SensorId) -> usize {
        // SAFETY: sensor_dim has nsensor entries.
        usize_of(unsafe { raw_slice(self.raw().sensor_dim, self.nsensor()) }[sensor.0])
    }

    /// Control range of an actuator, if it is limited.
    pub fn actuator_ctrl_range(&self, actuator: ActuatorId) -> Option<(f64, f64)> {
        // SAFETY: actuator_ctrllimited has nu entries, actuator_ctrlrange 2 * nu.
        let limited =
            (unsafe { raw_slice(self.raw().actuator_ctrllimited, self.nu()) })[actuator.0] != 0;
        let range = unsafe { raw_slice(self.raw().actuator_ctrlrange, 2 * self.nu()) };
        limited.then(|| (range[2 * actuator.0], range[2 * actuator.0 + 1]))
    }

    /// Joint driven by an actuator, if its transmission is a joint.
    pub fn actuator_joint(&self, actuator: ActuatorId) -> Option<JointId> {
        // SAFETY: actuator_trntype has nu entries, actuator_trnid 2 * nu.
        let trn_type = unsafe { raw_slice(self.raw().actuator_trntype, self.nu()) }[actuator.0];
        let trn_id = unsafe { raw_slice(self.raw().actuator_trnid, 2 * self.nu()) }[2 * actuator.0];
        (trn_type == ffi::mjtTrn::mjTRN_JOINT as c_int)
            .then(|| self.id_from_index(usize_of(trn_id)))
            .flatten()
    }

    /// Body a geom is attached to.
    pub fn geom_body(&self, geom: GeomId) -> BodyId {
        // SAFETY: geom_bodyid has ngeom entries.
        BodyId(usize_of(
            unsafe { raw_slice(self.raw().geom_bodyid, self.ngeom()) }[geom.0],
        ))
    }

    /// Shape of a geom.
    pub fn geom_type(&self, geom: GeomId) -> GeomType {
        // SAFETY: geom_type has ngeom entries.
        match unsafe { raw_slice(self.raw().geom_type, self.ngeom()) }[geom.0] {
            0 => GeomType::Plane,
            1 => GeomType::HeightField,
            2 => GeomType::Sphere,
            3 => GeomType::Capsule,
            4 => GeomType::Ellipsoid,
            5 => GeomType::Cylinder,
            6 => GeomType::Box,
            _ => GeomType::Mesh,
        }
    }

    /// Position of a geom in its body's frame, m.
    pub fn geom_pos_b_m(&self, geom: GeomId) -> [f64; 3] {
        // SAFETY: geom_pos has 3 * ngeom entries.
        let s = unsafe { raw_slice(self.raw().geom_pos, 3 * self.ngeom()) };
        [s[3 * geom.0], s[3 * geom.0 + 1], s[3 * geom.0 + 2]]
    }

    /// Orientation of a geom in its body's frame, unit quaternion (w, x, y, z).
    pub fn geom_quat_b(&self, geom: GeomId) -> [f64; 4] {
        // SAFETY: geom_quat has 4 * ngeom entries.
        let s = unsafe { raw_slice(self.raw().geom_quat, 4 * self.ngeom()) };
        std::array::from_fn(|i| s[4 * geom.0 + i])
    }

    /// Colour of a geom (red, green, blue, alpha in [0, 1]; float precision).
    pub fn geom_rgba(&self, geom: GeomId) -> [f32; 4] {
        // SAFETY: geom_rgba has 4 * ngeom entries.
        let s = unsafe { raw_slice(self.raw().geom_rgba, 4 * self.ngeom()) };
        std::array::from_fn(|i| s[4 * geom.0 + i])
    }

    /// Geom size parameters (meaning depends on the geom type), m.
    pub fn geom_size_m(&self, geom: GeomId) -> [f64; 3] {
        // SAFETY: geom_size has 3 * ngeom entries.
        let s = unsafe { raw_slice(self.raw().geom_size, 3 * self.ngeom()) };
        [s[3 * geom.0], s[3 * geom.0 + 1], s[3 * geom.0 + 2]]
    }

    /// Body a site is attached to.
    pub fn site_body(&self, site: SiteId) -> BodyId {
        // SAFETY: site_bodyid has nsite entries.
        BodyId(usize_of(
            unsafe { raw_slice(self.raw().site_bodyid, self.nsite()) }[site.0],
        ))
    }

    /// Whether an equality constraint is active.
    pub fn equality_active(&self, eq: EqualityId) -> bool {
        // SAFETY: eq_active has neq entries.
        (unsafe { raw_slice(self.raw().eq_active, self.neq()) })[eq.0] != 0
    }

    // ----- parameter editing -----

    /// Recomputes the quantities MuJoCo derives from masses at qpos0 (`mj_setConst`: subtree
    /// masses, `dof_M0`, inverse weights used by the constraint solver, actuator
    /// accelerations). The spring reference `qpos_spring` is preserved.
    fn recompute_constants(&mut self) -> Result<()> {
        let nq = self.nq();
        // SAFETY: qpos_spring has nq entries.
        let saved_spring = unsafe { raw_slice(self.raw().qpos_spring, nq) }.to_vec();
        // SAFETY: valid model; the scratch data is freed below.
        let data = unsafe { ffi::mj_makeData(self.raw()) };
        if data.is_null() {
            return Err(Error::Allocation {
                what: "mjData for mj_setConst",
            });
        }
        // SAFETY: model and data are valid and belong together.
        unsafe {
            ffi::mj_setConst(self.raw_mut(), data);
            ffi::mj_deleteData(data);
        }
        // SAFETY: as above, and &mut self gives exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().qpos_spring, nq) }.copy_from_slice(&saved_spring);
        Ok(())
    }

    /// Sets a body's mass (kg) and principal inertia (kg m^2), keeping its CoM and principal
    /// axes, then recomputes the derived constants. Mass and inertia must be finite and
    /// non-negative and the inertia must satisfy the triangle inequality (`a + b >= c`).
    /// Mass 0 is accepted (MuJoCo allows a massless body welded to its parent).
    pub fn set_body_mass_inertia(
        &mut self,
        body: BodyId,
        mass_kg: f64,
        inertia_kgm2: [f64; 3],
    ) -> Result<()> {
        let object = self.describe(body);
        check_finite_nonnegative("body_mass", &object, mass_kg)?;
        for i in inertia_kgm2 {
            check_finite_nonnegative("body_inertia", &object, i)?;
        }
        let [a, b, c] = inertia_kgm2;
        let tol = 1e-12 * (a + b + c);
        for (x, y, z) in [(a, b, c), (b, c, a), (c, a, b)] {
            if x + y + tol < z {
                return Err(Error::OutOfRange {
                    field: "body_inertia",
                    object,
                    value: z,
                    allowed: "each principal moment <= the sum of the other two",
                });
            }
        }
        let nbody = self.nbody();
        let m = self.raw_mut();
        // SAFETY: body_mass has nbody entries, body_inertia 3 * nbody; exclusive access.
        unsafe {
            raw_slice_mut(m.body_mass, nbody)[body.0] = mass_kg;
            raw_slice_mut(m.body_inertia, 3 * nbody)[3 * body.0..3 * body.0 + 3]
                .copy_from_slice(&inertia_kgm2);
        }
        self.recompute_constants()
    }

    fn scalar_joint_check(&self, joint: JointId) -> Result<String> {
        let object = self.describe(joint);
        match self.joint_type(joint) {
            JointType::Hinge | JointType::Slide => Ok(object),
            _ => Err(Error::Unsupported {
                object,
                requirement: "only hinge and slide joints can be edited",
            }),
        }
    }

    /// Sets a hinge/slide joint's spring stiffness (`jnt_stiffness`, N m/rad or N/m, >= 0).
    pub fn set_joint_stiffness(&mut self, joint: JointId, stiffness: f64) -> Result<()> {
        let object = self.scalar_joint_check(joint)?;
        check_finite_nonnegative("jnt_stiffness", &object, stiffness)?;
        let njnt = self.njnt();
        // SAFETY: jnt_stiffness has njnt entries; exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().jnt_stiffness, njnt)[joint.0] = stiffness };
        Ok(())
    }

    /// Sets a hinge/slide joint's spring reference (`qpos_spring`, rad or m, finite).
    pub fn set_joint_springref(&mut self, joint: JointId, reference: f64) -> Result<()> {
        let object = self.scalar_joint_check(joint)?;
        if !reference.is_finite() {
            return Err(Error::OutOfRange {
                field: "qpos_spring",
                object,
                value: reference,
                allowed: "finite",
            });
        }
        let (nq, adr) = (self.nq(), self.joint_qpos_adr(joint));
        // SAFETY: qpos_spring has nq entries; exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().qpos_spring, nq)[adr] = reference };
        Ok(())
    }

    /// Sets a hinge/slide joint's viscous damping (`dof_damping`, N m s/rad or N s/m, >= 0).
    pub fn set_joint_damping(&mut self, joint: JointId, damping: f64) -> Result<()> {
        let object = self.scalar_joint_check(joint)?;
        check_finite_nonnegative("dof_damping", &object, damping)?;
        let (nv, adr) = (self.nv(), self.joint_dof_adr(joint));
        // SAFETY: dof_damping has nv entries; exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().dof_damping, nv)[adr] = damping };
        Ok(())
    }

    /// Sets the physics timestep (`opt.timestep`, s, finite and > 0).
    pub fn set_timestep_s(&mut self, timestep_s: f64) -> Result<()> {
        if !(timestep_s.is_finite() && timestep_s > 0.0) {
            return Err(Error::OutOfRange {
                field: "opt.timestep",
                object: "model options".to_owned(),
                value: timestep_s,
                allowed: "finite and > 0",
            });
        }
        self.raw_mut().opt.timestep = timestep_s;
        Ok(())
    }

    /// Sets the gravity vector (`opt.gravity`, world frame, m/s^2, each component finite).
    pub fn set_gravity_w_mps2(&mut self, gravity_w_mps2: [f64; 3]) -> Result<()> {
        if let Some(&value) = gravity_w_mps2.iter().find(|g| !g.is_finite()) {
            return Err(Error::OutOfRange {
                field: "opt.gravity",
                object: "model options".to_owned(),
                value,
                allowed: "finite",
            });
        }
        self.raw_mut().opt.gravity = gravity_w_mps2;
        Ok(())
    }

    /// Enables or disables an equality constraint (`eq_active`).
    pub fn set_equality_active(&mut self, eq: EqualityId, active: bool) {
        let neq = self.neq();
        // SAFETY: eq_active has neq entries; exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().eq_active, neq)[eq.0] = u8::from(active) };
    }

    /// Sets the value at which a single-joint equality (`<joint joint1=.../>` without `joint2`)
    /// holds its joint: `q = qpos0 + offset` (`eq_data[0]`), rad or m.
    pub fn set_joint_equality_offset(&mut self, eq: EqualityId, offset: f64) -> Result<()> {
        let object = self.describe(eq);
        let neq = self.neq();
        // SAFETY: eq_type and eq_obj2id have neq entries.
        let (eq_type, obj2) = unsafe {
            (
                raw_slice(self.raw().eq_type, neq)[eq.0],
                raw_slice(self.raw().eq_obj2id, neq)[eq.0],
            )
        };
        if eq_type != ffi::mjtEq::mjEQ_JOINT as c_int || obj2 >= 0 {
            return Err(Error::Unsupported {
                object,
                requirement: "must be a joint equality with joint1 only",
            });
        }
        if !offset.is_finite() {
            return Err(Error::OutOfRange {
                field: "eq_data",
                object,
                value: offset,
                allowed: "finite",
            });
        }
        let width = ffi::mjNEQDATA as usize;
        // SAFETY: eq_data has neq * mjNEQDATA entries; exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().eq_data, neq * width)[eq.0 * width] = offset };
        Ok(())
    }

    fn weld_check(&self, eq: EqualityId) -> Result<String> {
        let object = self.describe(eq);
        // SAFETY: eq_type has neq entries.
        let eq_type = unsafe { raw_slice(self.raw().eq_type, self.neq()) }[eq.0];
        if eq_type == ffi::mjtEq::mjEQ_WELD as c_int {
            Ok(object)
        } else {
            Err(Error::Unsupported {
                object,
                requirement: "must be a weld equality",
            })
        }
    }

    /// The pose a weld equality holds ([`WeldTarget`]).
    ///
    /// Errors: [`Error::Unsupported`] if the equality is not a weld.
    pub fn weld_target(&self, eq: EqualityId) -> Result<WeldTarget> {
        self.weld_check(eq)?;
        let width = ffi::mjNEQDATA as usize;
        // SAFETY: eq_data has neq * mjNEQDATA entries (mjNEQDATA = 11, all read here).
        let d = &unsafe { raw_slice(self.raw().eq_data, self.neq() * width) }
            [eq.0 * width..eq.0 * width + width];
        Ok(WeldTarget {
            anchor_body2_m: [d[0], d[1], d[2]],
            anchor_body1_m: [d[3], d[4], d[5]],
            relquat: [d[6], d[7], d[8], d[9]],
            torquescale: d[10],
        })
    }

    /// Sets the pose a weld equality holds ([`WeldTarget`]); takes effect at the next
    /// `mj_forward` / `mj_step` (between steps, through [`Data::model_mut`](crate::Data::model_mut)
    /// when the model is shared). The quaternion is normalised.
    ///
    /// Errors: [`Error::Unsupported`] if the equality is not a weld; [`Error::OutOfRange`] for a
    /// non-finite value, a quaternion of norm below 1e-9 or a negative torque scale.
    pub fn set_weld_target(&mut self, eq: EqualityId, target: &WeldTarget) -> Result<()> {
        let object = self.weld_check(eq)?;
        let values = target
            .anchor_body2_m
            .iter()
            .chain(&target.anchor_body1_m)
            .chain(&target.relquat)
            .chain(std::iter::once(&target.torquescale));
        for &value in values {
            if !value.is_finite() {
                return Err(Error::OutOfRange {
                    field: "eq_data",
                    object,
                    value,
                    allowed: "finite",
                });
            }
        }
        let norm = target.relquat.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm < 1e-9 {
            return Err(Error::OutOfRange {
                field: "eq_data (relpose quaternion norm)",
                object,
                value: norm,
                allowed: ">= 1e-9",
            });
        }
        check_finite_nonnegative("eq_data (torquescale)", &object, target.torquescale)?;
        let (neq, width) = (self.neq(), ffi::mjNEQDATA as usize);
        // SAFETY: eq_data has neq * mjNEQDATA entries; exclusive access.
        let d = &mut unsafe { raw_slice_mut(self.raw_mut().eq_data, neq * width) }
            [eq.0 * width..eq.0 * width + width];
        d[0..3].copy_from_slice(&target.anchor_body2_m);
        d[3..6].copy_from_slice(&target.anchor_body1_m);
        for (slot, v) in d[6..10].iter_mut().zip(target.relquat) {
            *slot = v / norm;
        }
        d[10] = target.torquescale;
        Ok(())
    }
}
