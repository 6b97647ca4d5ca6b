//! [`Contact`]: one active contact and its force in the world frame.

use crate::ffi;
use crate::ids::GeomId;

/// One active contact, read from `mjData.contact` and `mj_contactForce`.
///
/// MuJoCo's contact frame has its x axis along the normal, pointing from `geom1` to `geom2`.
/// `force_w_n` / `torque_w_nm` is the wrench that `geom1` exerts on `geom2`, rotated into the
/// world frame (so a foot standing on the floor, with the floor as `geom1`, receives
/// `force_w_n` pointing up); use [`Contact::force_on_w_n`] to get it for either geom.
///
/// ```
/// use std::sync::Arc;
/// use mujoco_sys::{Data, Model};
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/aliengo_arm.xml");
/// let model = Arc::new(Model::from_xml_path(path)?);
/// let mut data = Data::new(Arc::clone(&model))?;
/// data.reset_to_keyframe_named("stand")?;
/// for _ in 0..50 {
///     data.step();
/// }
/// let foot = model.geom("FL_foot")?;
/// let f_up_n: f64 = data.contacts().filter_map(|c| c.force_on_w_n(foot)).map(|f| f[2]).sum();
/// assert!(f_up_n > 0.0, "the floor pushes the foot up");
/// # Ok::<(), mujoco_sys::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// First geom.
    pub geom1: GeomId,
    /// Second geom.
    pub geom2: GeomId,
    /// Contact point (midpoint between the surfaces), world frame, m.
    pub pos_w_m: [f64; 3],
    /// Contact frame, row-major; row 0 is the normal (geom1 -> geom2), rows 1, 2 the tangents.
    pub frame_w: [f64; 9],
    /// Signed distance between the surfaces, m (negative = penetration).
    pub dist_m: f64,
    /// Force exerted by geom1 on geom2, world frame, N.
    pub force_w_n: [f64; 3],
    /// Torque exerted by geom1 on geom2 (only with condim > 3), world frame, N m.
    pub torque_w_nm: [f64; 3],
}

fn frame_to_world(frame: &[f64; 9], v_c: &[f64]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, vk) in v_c.iter().enumerate().take(3) {
        for (j, o) in out.iter_mut().enumerate() {
            *o += frame[3 * k + j] * vk;
        }
    }
    out
}

impl Contact {
    pub(crate) fn from_raw(c: &ffi::mjContact, wrench_c: &[f64; 6]) -> Contact {
        Contact {
            geom1: GeomId(usize::try_from(c.geom1).unwrap_or(0)),
            geom2: GeomId(usize::try_from(c.geom2).unwrap_or(0)),
            pos_w_m: c.pos,
            frame_w: c.frame,
            dist_m: c.dist,
            force_w_n: frame_to_world(&c.frame, &wrench_c[..3]),
            torque_w_nm: frame_to_world(&c.frame, &wrench_c[3..]),
        }
    }

    /// Whether the contact involves this geom.
    pub fn involves(&self, geom: GeomId) -> bool {
        self.geom1 == geom || self.geom2 == geom
    }

    /// The contact force acting on `geom` (world frame, N), `None` if the contact does not
    /// involve it.
    pub fn force_on_w_n(&self, geom: GeomId) -> Option<[f64; 3]> {
        let [x, y, z] = self.force_w_n;
        if geom == self.geom2 {
            Some([x, y, z])
        } else if geom == self.geom1 {
            Some([-x, -y, -z])
        } else {
            None
        }
    }

    /// The geom other than `geom`, `None` if the contact does not involve it.
    pub fn other(&self, geom: GeomId) -> Option<GeomId> {
        if geom == self.geom1 {
            Some(self.geom2)
        } else if geom == self.geom2 {
            Some(self.geom1)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact_with_frame(frame: [f64; 9], wrench_c: [f64; 6]) -> Contact {
        let raw = ffi::mjContact {
            frame,
            geom1: 0,
            geom2: 3,
            ..Default::default()
        };
        Contact::from_raw(&raw, &wrench_c)
    }

    #[test]
    fn contact_frame_rows_are_the_world_axes_of_the_components() {
        // normal along world +y, tangent 1 along world +z, tangent 2 along world +x
        let frame = [0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
        let c = contact_with_frame(frame, [10.0, 2.0, -3.0, 0.0, 0.0, 0.5]);
        assert_eq!(c.force_w_n, [-3.0, 10.0, 2.0]);
        assert_eq!(c.torque_w_nm, [0.5, 0.0, 0.0]);
    }

    #[test]
    fn force_on_each_geom_is_action_and_reaction() {
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let c = contact_with_frame(identity, [5.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(c.force_on_w_n(GeomId(3)), Some([5.0, 1.0, 0.0]));
        assert_eq!(c.force_on_w_n(GeomId(0)), Some([-5.0, -1.0, 0.0]));
        assert_eq!(c.force_on_w_n(GeomId(7)), None);
        assert_eq!(c.other(GeomId(0)), Some(GeomId(3)));
        assert!(c.involves(GeomId(3)) && !c.involves(GeomId(1)));
    }
}
