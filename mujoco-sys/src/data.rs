//! [`Data`]: the simulation state of one episode (`mjData`) and the per-step operations.

use std::os::raw::c_int;
use std::ptr::NonNull;
use std::sync::Arc;

use crate::contact::Contact;
use crate::error::{DivergenceCause, Error, Result};
use crate::ffi;
use crate::ids::{BodyId, GeomId, JointId, KeyframeId, SensorId, SiteId};
use crate::model::{raw_slice, raw_slice_mut, Model};

/// MuJoCo warning kinds counted per `mjData` (`mjtWarning`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Warning {
    /// (Near) singular inertia matrix.
    Inertia,
    /// Too many contacts for the contact buffer.
    ContactFull,
    /// Too many constraints for the constraint buffer.
    ConstraintFull,
    /// Too many visual geoms.
    VisualGeomFull,
    /// Bad number in qpos (MuJoCo resets the state).
    BadQpos,
    /// Bad number in qvel (MuJoCo resets the state).
    BadQvel,
    /// Bad number in qacc (MuJoCo resets the state).
    BadQacc,
    /// Bad number in ctrl.
    BadCtrl,
}

impl Warning {
    /// All warning kinds, in MuJoCo's order.
    pub const ALL: [Warning; 8] = [
        Warning::Inertia,
        Warning::ContactFull,
        Warning::ConstraintFull,
        Warning::VisualGeomFull,
        Warning::BadQpos,
        Warning::BadQvel,
        Warning::BadQacc,
        Warning::BadCtrl,
    ];

    fn index(self) -> usize {
        self as usize
    }
}

/// Simulation state of one episode, bound to a shared [`Model`].
///
/// `Data` is `Send` (move it to a worker thread) and keeps its model alive. Freed with
/// `mj_deleteData` on drop. Per-step methods do not allocate.
///
/// ```
/// use std::sync::Arc;
/// use mujoco_sys::{Data, Model};
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/aliengo_arm.xml");
/// let model = Arc::new(Model::from_xml_path(path)?);
/// let mut data = Data::new(model.clone())?;
/// data.reset_to_keyframe(model.keyframe("stand")?);
/// for _ in 0..100 {
///     data.step();
/// }
/// data.check_divergence()?;
/// assert!((data.time_s() - 0.2).abs() < 1e-9);
/// # Ok::<(), mujoco_sys::Error>(())
/// ```
pub struct Data {
    ptr: NonNull<ffi::mjData>,
    model: Arc<Model>,
}

// SAFETY: an mjData is owned exclusively by this value and only mutated through `&mut self`;
// the model it refers to is kept alive by the Arc and is itself Send + Sync.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: allocated by mj_makeData, freed exactly once, before the model (held by Arc).
        unsafe { ffi::mj_deleteData(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Data {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data")
            .field("time_s", &self.time_s())
            .finish()
    }
}

/// Row `i` of a table of `N`-entry rows (one per object).
fn row<const N: usize>(s: &[f64], i: usize) -> [f64; N] {
    let mut out = [0.0; N];
    out.copy_from_slice(&s[N * i..N * i + N]);
    out
}

/// Declares the accessors of the per-object arrays of `mjData`, one line each: the accessor,
/// its id type, the entries per object, the `mjData` field and the model's object count
/// (MuJoCo's own `mjxmacro.h` lists its arrays the same way). An id out of range panics.
macro_rules! object_rows {
    ($(
        $(#[doc = $doc:literal])*
        $name:ident($id:ident: $Id:ty) -> [$n:literal] = $field:ident per $count:ident;
    )*) => {$(
        $(#[doc = $doc])*
        pub fn $name(&self, $id: $Id) -> [f64; $n] {
            // SAFETY: the field holds `$n` entries for each of the model's `$count` objects.
            let all = unsafe { raw_slice(self.raw().$field, $n * self.model.$count()) };
            row(all, $id.index())
        }
    )*};
}

impl Data {
    /// Allocates the state for `model`, reset to `qpos0`, with `mj_forward` already applied.
    pub fn new(model: Arc<Model>) -> Result<Data> {
        // SAFETY: the model is valid for as long as the Arc lives, which outlives the data.
        let raw = unsafe { ffi::mj_makeData(model.raw()) };
        let ptr = NonNull::new(raw).ok_or(Error::Allocation { what: "mjData" })?;
        let mut data = Data { ptr, model };
        data.forward();
        Ok(data)
    }

    /// An independent copy of the whole state (`mj_copyData`), sharing the same model.
    pub fn try_clone(&self) -> Result<Data> {
        // SAFETY: the model is valid; the new data is owned by the returned value.
        let raw = unsafe { ffi::mj_makeData(self.m()) };
        let ptr = NonNull::new(raw).ok_or(Error::Allocation {
            what: "mjData copy",
        })?;
        // SAFETY: both are data of the same model; the destination was just allocated.
        unsafe { ffi::mj_copyData(ptr.as_ptr(), self.m(), self.raw()) };
        Ok(Data {
            ptr,
            model: Arc::clone(&self.model),
        })
    }

    /// The model this state belongs to.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Mutable access to the model between steps, `None` unless this `Data` is the model's only
    /// owner (no other `Arc` clone or weak reference alive). Only parameters may be edited this
    /// way (the `Model` methods never change array sizes); for example, moving the pose a weld
    /// holds ([`Model::set_weld_target`]) step by step.
    pub fn model_mut(&mut self) -> Option<&mut Model> {
        Arc::get_mut(&mut self.model)
    }

    fn raw(&self) -> &ffi::mjData {
        // SAFETY: valid for the lifetime of self.
        unsafe { self.ptr.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut ffi::mjData {
        // SAFETY: valid, and &mut self gives exclusive access.
        unsafe { self.ptr.as_mut() }
    }

    fn m(&self) -> *const ffi::mjModel {
        self.model.as_ptr()
    }

    /// Raw pointer to the underlying `mjData`, for code that must call MuJoCo directly.
    /// Dereferencing it is the caller's `unsafe` responsibility; it lives as long as `self`.
    pub fn as_mut_ptr(&mut self) -> *mut ffi::mjData {
        self.ptr.as_ptr()
    }

    // ----- stepping -----

    /// One full time step (`mj_step`).
    pub fn step(&mut self) {
        // SAFETY: model and data are valid and belong together.
        unsafe { ffi::mj_step(self.m(), self.ptr.as_ptr()) }
    }

    /// First half of a step (`mj_step1`: positions, velocities, sensors up to velocity). Write
    /// `ctrl` and then call [`Data::step2`].
    pub fn step1(&mut self) {
        // SAFETY: as in `step`.
        unsafe { ffi::mj_step1(self.m(), self.ptr.as_ptr()) }
    }

    /// Second half of a step (`mj_step2`: forces, accelerations, integration).
    pub fn step2(&mut self) {
        // SAFETY: as in `step`.
        unsafe { ffi::mj_step2(self.m(), self.ptr.as_ptr()) }
    }

    /// Forward dynamics without integration (`mj_forward`): recomputes every derived quantity
    /// from the current qpos, qvel and ctrl.
    pub fn forward(&mut self) {
        // SAFETY: as in `step`.
        unsafe { ffi::mj_forward(self.m(), self.ptr.as_ptr()) }
    }

    /// Resets to `qpos0`, zero velocity and time (`mj_resetData`), then `mj_forward`.
    pub fn reset(&mut self) {
        // SAFETY: as in `step`.
        unsafe { ffi::mj_resetData(self.m(), self.ptr.as_ptr()) }
        self.forward();
    }

    /// Resets to a keyframe (`mj_resetDataKeyframe`), then `mj_forward`.
    pub fn reset_to_keyframe(&mut self, key: KeyframeId) {
        assert!(key.index() < self.model.nkey(), "keyframe id out of range");
        // SAFETY: the keyframe index is in range.
        unsafe { ffi::mj_resetDataKeyframe(self.m(), self.ptr.as_ptr(), key.index() as c_int) }
        self.forward();
    }

    /// Resets to the keyframe with this name.
    pub fn reset_to_keyframe_named(&mut self, name: &str) -> Result<()> {
        let key = self.model.keyframe(name)?;
        self.reset_to_keyframe(key);
        Ok(())
    }

    /// Recomputes `subtree_linvel` and `subtree_angmom` (`mj_subtreeVel`); call after a step
    /// or forward before [`Data::subtree_linvel_w_mps`].
    pub fn update_subtree_velocities(&mut self) {
        // SAFETY: as in `step`.
        unsafe { ffi::mj_subtreeVel(self.m(), self.ptr.as_ptr()) }
    }

    /// Recomputes `cacc`, `cfrc_int`, `cfrc_ext` (`mj_rnePostConstraint`). The shipped scene
    /// has acceleration and force sensors, so MuJoCo already does this in every step/forward.
    pub fn update_body_accelerations(&mut self) {
        // SAFETY: as in `step`.
        unsafe { ffi::mj_rnePostConstraint(self.m(), self.ptr.as_ptr()) }
    }

    // ----- state vectors -----

    /// Simulation time, s.
    pub fn time_s(&self) -> f64 {
        self.raw().time
    }

    /// Generalised positions (length nq).
    pub fn qpos(&self) -> &[f64] {
        // SAFETY: qpos has nq entries.
        unsafe { raw_slice(self.raw().qpos, self.model.nq()) }
    }
    /// Mutable generalised positions; call [`Data::forward`] after editing.
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        let n = self.model.nq();
        // SAFETY: qpos has nq entries; exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().qpos, n) }
    }
    /// Generalised velocities (length nv).
    pub fn qvel(&self) -> &[f64] {
        // SAFETY: qvel has nv entries.
        unsafe { raw_slice(self.raw().qvel, self.model.nv()) }
    }
    /// Mutable generalised velocities.
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        let n = self.model.nv();
        // SAFETY: qvel has nv entries; exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().qvel, n) }
    }
    /// Generalised accelerations of the last forward pass (length nv).
    pub fn qacc(&self) -> &[f64] {
        // SAFETY: qacc has nv entries.
        unsafe { raw_slice(self.raw().qacc, self.model.nv()) }
    }
    /// Controls (length nu; actuator id = index).
    pub fn ctrl(&self) -> &[f64] {
        // SAFETY: ctrl has nu entries.
        unsafe { raw_slice(self.raw().ctrl, self.model.nu()) }
    }
    /// Mutable controls; write before `step` (or between `step1` and `step2`).
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        let n = self.model.nu();
        // SAFETY: ctrl has nu entries; exclusive access.
        unsafe { raw_slice_mut(self.raw_mut().ctrl, n) }
    }
    /// The qpos entries of one joint (7 free, 4 ball, 1 hinge/slide).
    pub fn joint_qpos(&self, joint: JointId) -> &[f64] {
        let adr = self.model.joint_qpos_adr(joint);
        &self.qpos()[adr..adr + self.model.joint_type(joint).nq()]
    }
    /// The qvel entries of one joint (6 free, 3 ball, 1 hinge/slide).
    pub fn joint_qvel(&self, joint: JointId) -> &[f64] {
        let adr = self.model.joint_dof_adr(joint);
        &self.qvel()[adr..adr + self.model.joint_type(joint).nv()]
    }
    /// All sensor values.
    pub fn sensordata(&self) -> &[f64] {
        // SAFETY: sensordata has nsensordata entries.
        unsafe { raw_slice(self.raw().sensordata, self.model.nsensordata()) }
    }
    /// The values of one sensor (in the sensor's own frame and units).
    pub fn sensor(&self, sensor: SensorId) -> &[f64] {
        let adr = self.model.sensor_adr(sensor);
        &self.sensordata()[adr..adr + self.model.sensor_dim(sensor)]
    }
    /// Bias forces (Coriolis, centrifugal, gravity), `qfrc_bias` (length nv).
    pub fn qfrc_bias(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { raw_slice(self.raw().qfrc_bias, self.model.nv()) }
    }
    /// Passive forces (springs, dampers), `qfrc_passive` (length nv).
    pub fn qfrc_passive(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { raw_slice(self.raw().qfrc_passive, self.model.nv()) }
    }
    /// Actuator forces, `qfrc_actuator` (length nv).
    pub fn qfrc_actuator(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { raw_slice(self.raw().qfrc_actuator, self.model.nv()) }
    }
    /// Constraint forces, `qfrc_constraint` (length nv).
    pub fn qfrc_constraint(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { raw_slice(self.raw().qfrc_constraint, self.model.nv()) }
    }

    /// The external force (N) and torque (N m) applied to `body` at its centre of mass, both in
    /// the world frame (MuJoCo's `xfrc_applied` row; it stays until changed). Non-finite
    /// values are refused, naming the body.
    ///
    /// ```no_run
    /// # use mujoco_sys::{Data, Model};
    /// # use std::sync::Arc;
    /// # let model = Arc::new(Model::from_xml_path("scene.xml")?);
    /// let mut data = Data::new(Arc::clone(&model))?;
    /// let trunk = model.body("trunk")?;
    /// data.set_body_applied_wrench_w(trunk, [0.0, 50.0, 0.0], [0.0; 3])?; // 50 N to the left
    /// data.step();
    /// data.set_body_applied_wrench_w(trunk, [0.0; 3], [0.0; 3])?; // and off again
    /// # Ok::<(), mujoco_sys::Error>(())
    /// ```
    pub fn set_body_applied_wrench_w(
        &mut self,
        body: BodyId,
        force_w_n: [f64; 3],
        torque_w_nm: [f64; 3],
    ) -> Result<()> {
        if let Some(v) = force_w_n
            .iter()
            .chain(&torque_w_nm)
            .find(|v| !v.is_finite())
        {
            return Err(Error::OutOfRange {
                field: "xfrc_applied",
                object: self.model.describe(body),
                value: *v,
                allowed: "finite",
            });
        }
        let nbody = self.model.nbody();
        let i = body.index();
        // SAFETY: xfrc_applied holds 6 entries per body; &mut self gives exclusive access.
        let all = unsafe { raw_slice_mut(self.raw_mut().xfrc_applied, 6 * nbody) };
        all[6 * i..6 * i + 3].copy_from_slice(&force_w_n);
        all[6 * i + 3..6 * i + 6].copy_from_slice(&torque_w_nm);
        Ok(())
    }

    /// The force (N) and torque (N m) applied to `body` at its centre of mass, world frame
    /// ([`Data::set_body_applied_wrench_w`]).
    pub fn body_applied_wrench_w(&self, body: BodyId) -> ([f64; 3], [f64; 3]) {
        // SAFETY: xfrc_applied holds 6 entries per body.
        let all = unsafe { raw_slice(self.raw().xfrc_applied, 6 * self.model.nbody()) };
        let r: [f64; 6] = row(all, body.index());
        ([r[0], r[1], r[2]], [r[3], r[4], r[5]])
    }

    /// Dense joint-space mass matrix (including armature) into `out`, row-major nv x nv
    /// (`mj_fullM`).
    pub fn mass_matrix(&self, out: &mut [f64]) -> Result<()> {
        let nv = self.model.nv();
        if out.len() != nv * nv {
            return Err(Error::BufferLength {
                buffer: "mass matrix",
                expected: nv * nv,
                actual: out.len(),
            });
        }
        // SAFETY: out has nv*nv entries; qM is valid after forward.
        unsafe { ffi::mj_fullM(self.m(), out.as_mut_ptr(), self.raw().qM) }
        Ok(())
    }

    // ----- kinematics -----

    fn nbody(&self) -> usize {
        self.model.nbody()
    }

    /// `mj_objectVelocity` or `mj_objectAcceleration` of a body's CoM, world orientation.
    fn object_motion(
        &self,
        f: unsafe extern "C" fn(
            *const ffi::mjModel,
            *const ffi::mjData,
            c_int,
            c_int,
            *mut f64,
            c_int,
        ),
        body: BodyId,
    ) -> [f64; 6] {
        assert!(body.index() < self.nbody(), "body id out of range");
        let mut out = [0.0; 6];
        // SAFETY: id in range, out has 6 entries.
        unsafe {
            f(
                self.m(),
                self.raw(),
                ffi::mjtObj::mjOBJ_BODY as c_int,
                body.index() as c_int,
                out.as_mut_ptr(),
                0,
            )
        }
        out
    }

    object_rows! {
        /// Body frame origin in the world frame, m.
        body_xpos_w_m(body: BodyId) -> [3] = xpos per nbody;
        /// Body frame orientation, quaternion (w, x, y, z), body to world.
        body_xquat_w(body: BodyId) -> [4] = xquat per nbody;
        /// Body frame orientation, rotation matrix body to world, row-major.
        body_xmat_w(body: BodyId) -> [9] = xmat per nbody;
        /// Orientation of a body's inertial frame (the principal axes of
        /// [`Model::body_inertia_kgm2`](crate::Model::body_inertia_kgm2)), rotation matrix to
        /// world, row-major.
        body_ximat_w(body: BodyId) -> [9] = ximat per nbody;
        /// Body CoM in the world frame, m.
        body_com_w_m(body: BodyId) -> [3] = xipos per nbody;
        /// CoM of the subtree rooted at a body, world frame, m.
        subtree_com_w_m(body: BodyId) -> [3] = subtree_com per nbody;
        /// Linear velocity of the subtree CoM, world frame, m/s. Valid after
        /// [`Data::update_subtree_velocities`].
        subtree_linvel_w_mps(body: BodyId) -> [3] = subtree_linvel per nbody;
        /// Angular momentum of the subtree about its CoM, world frame, kg m^2/s. Valid after
        /// [`Data::update_subtree_velocities`].
        subtree_angmom_w(body: BodyId) -> [3] = subtree_angmom per nbody;
        /// Spatial velocity of a body `cvel` = (angular, linear), world orientation, expressed at
        /// the CoM of the whole model (MuJoCo's com-based convention).
        body_cvel(body: BodyId) -> [6] = cvel per nbody;
        /// Joint anchor point (`xanchor`), world frame, m.
        joint_anchor_w_m(joint: JointId) -> [3] = xanchor per njnt;
        /// Joint axis (`xaxis`, unit vector), world frame.
        joint_axis_w(joint: JointId) -> [3] = xaxis per njnt;
        /// Site position, world frame, m.
        site_xpos_w_m(site: SiteId) -> [3] = site_xpos per nsite;
        /// Site orientation, rotation matrix site to world, row-major.
        site_xmat_w(site: SiteId) -> [9] = site_xmat per nsite;
        /// Geom centre, world frame, m.
        geom_xpos_w_m(geom: GeomId) -> [3] = geom_xpos per ngeom;
        /// Geom orientation, rotation matrix geom to world, row-major.
        geom_xmat_w(geom: GeomId) -> [9] = geom_xmat per ngeom;
    }
    /// Velocity of a body's CoM: (angular rad/s, linear m/s), world frame
    /// (`mj_objectVelocity`, world orientation).
    pub fn body_com_vel_w(&self, body: BodyId) -> [f64; 6] {
        self.object_motion(ffi::mj_objectVelocity, body)
    }
    /// Kinematic acceleration of a body's CoM: (angular rad/s^2, linear m/s^2), world frame,
    /// including the velocity-product term (`mj_objectAcceleration`, world orientation).
    ///
    /// MuJoCo's `cacc` carries the gravity offset (a body at rest has `+9.81` up, what an
    /// accelerometer reads); it is removed here, so a body at rest returns zero. Uses `cacc`
    /// from the last step/forward, which MuJoCo computes when the model has acceleration or
    /// force sensors (the shipped scene has both); otherwise call
    /// [`Data::update_body_accelerations`] first.
    pub fn body_com_acc_w(&self, body: BodyId) -> [f64; 6] {
        let mut out = self.object_motion(ffi::mj_objectAcceleration, body);
        let g = self.model.gravity_w_mps2();
        for k in 0..3 {
            out[3 + k] += g[k];
        }
        out
    }

    /// Fills `jacp` and `jacr` (3 x nv each) with one of MuJoCo's Jacobian functions
    /// (`mj_jacSite`, `mj_jacBody`, `mj_jacBodyCom`: the same signature) for object `id`.
    fn jacobian(
        &self,
        kernel: unsafe extern "C" fn(
            *const ffi::mjModel,
            *const ffi::mjData,
            *mut f64,
            *mut f64,
            c_int,
        ),
        id: usize,
        jacp: &mut [f64],
        jacr: &mut [f64],
    ) -> Result<()> {
        let n = 3 * self.model.nv();
        for (buffer, b) in [("jacp", &*jacp), ("jacr", &*jacr)] {
            if b.len() != n {
                return Err(Error::BufferLength {
                    buffer,
                    expected: n,
                    actual: b.len(),
                });
            }
        }
        // SAFETY: both buffers have 3*nv entries; the callers check `id` against the model.
        unsafe {
            kernel(
                self.m(),
                self.raw(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                id as c_int,
            )
        }
        Ok(())
    }

    /// Translational (`jacp`) and rotational (`jacr`) Jacobians of a site, world frame,
    /// row-major 3 x nv each (`mj_jacSite`).
    pub fn jac_site(&self, site: SiteId, jacp: &mut [f64], jacr: &mut [f64]) -> Result<()> {
        assert!(site.index() < self.model.nsite(), "site id out of range");
        self.jacobian(ffi::mj_jacSite, site.index(), jacp, jacr)
    }

    /// Jacobians of a body's frame origin, world frame, 3 x nv each (`mj_jacBody`).
    pub fn jac_body(&self, body: BodyId, jacp: &mut [f64], jacr: &mut [f64]) -> Result<()> {
        assert!(body.index() < self.nbody(), "body id out of range");
        self.jacobian(ffi::mj_jacBody, body.index(), jacp, jacr)
    }

    /// Jacobians of a body's CoM, world frame, 3 x nv each (`mj_jacBodyCom`).
    pub fn jac_body_com(&self, body: BodyId, jacp: &mut [f64], jacr: &mut [f64]) -> Result<()> {
        assert!(body.index() < self.nbody(), "body id out of range");
        self.jacobian(ffi::mj_jacBodyCom, body.index(), jacp, jacr)
    }

    // ----- contacts -----

    /// Number of active contacts.
    pub fn contact_count(&self) -> usize {
        usize::try_from(self.raw().ncon).unwrap_or(0)
    }

    /// One contact with its force; `index < contact_count()`.
    pub fn contact(&self, index: usize) -> Contact {
        assert!(index < self.contact_count(), "contact index out of range");
        // SAFETY: contact has at least ncon entries.
        let c = unsafe { &*self.raw().contact.add(index) };
        let mut wrench_c = [0.0; 6];
        // SAFETY: index < ncon, result has 6 entries.
        unsafe {
            ffi::mj_contactForce(self.m(), self.raw(), index as c_int, wrench_c.as_mut_ptr())
        };
        Contact::from_raw(c, &wrench_c)
    }

    /// Iterates over the active contacts (no allocation).
    pub fn contacts(&self) -> impl Iterator<Item = Contact> + '_ {
        (0..self.contact_count()).map(move |i| self.contact(i))
    }

    // ----- warnings and divergence -----

    /// How many times MuJoCo raised a warning of this kind since the data was created or
    /// reset.
    pub fn warning_count(&self, warning: Warning) -> u32 {
        u32::try_from(self.raw().warning[warning.index()].number).unwrap_or(0)
    }

    /// Errors with [`Error::Diverged`] if MuJoCo flagged a bad qpos/qvel/qacc (it then resets
    /// the state to qpos0 and continues) or if the state holds a non-finite value.
    /// Call after each step (cost: one pass over qpos, qvel, qacc).
    pub fn check_divergence(&self) -> Result<()> {
        let time_s = self.time_s();
        for (w, cause) in [
            (Warning::BadQpos, DivergenceCause::BadQpos),
            (Warning::BadQvel, DivergenceCause::BadQvel),
            (Warning::BadQacc, DivergenceCause::BadQacc),
        ] {
            if self.warning_count(w) > 0 {
                return Err(Error::Diverged { time_s, cause });
            }
        }
        let finite = |s: &[f64]| s.iter().all(|x| x.is_finite());
        if !(finite(self.qpos()) && finite(self.qvel()) && finite(self.qacc())) {
            return Err(Error::Diverged {
                time_s,
                cause: DivergenceCause::NonFiniteState,
            });
        }
        Ok(())
    }
}
