//! [`Contact`]: one active contact and its force in the world frame.

use crate::ffi;
use crate::ids::GeomId;

/// One active contact, read from `mjData.contact` and `mj_contactForce`.
///
/// MuJoCo's contact frame has its x axis along the normal, pointing from `geom1` to `geom2`.
/// `force_w_n` / `torque_w_nm` is the wrench that `geom1` exerts on `geom2`, rotated into the
/// world frame (so a foot standing on the floor, with the floor as `geom1`, receives
/// `force_w_n` pointing up); use [`Contact::force_on_w_n`] to get it for either geom.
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
