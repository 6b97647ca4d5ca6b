//! Support polygon of the planned contacts as half-planes in the ground (xy) plane.

use nalgebra::{Vector2, Vector3};
use pacc_metrics::SupportKind;

/// Maximum number of edges (four feet).
pub(crate) const MAX_EDGES: usize = 4;

/// Edges shorter than this are ignored \[m\].
const MIN_EDGE_LENGTH_M: f64 = 1e-4;

/// Half-planes `normal . p_xy <= offset` whose intersection is the support polygon.
/// Inactive edges (fewer than three feet, degenerate hull) have `active == false`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SupportPolygon {
    /// Outward unit normal of each edge.
    pub normal: [Vector2<f64>; MAX_EDGES],
    /// `normal . a` for a point `a` on the edge \[m\].
    pub offset_m: [f64; MAX_EDGES],
    /// Whether the edge constrains the CoM.
    pub active: [bool; MAX_EDGES],
}

impl SupportPolygon {
    /// No active edge.
    pub const INACTIVE: Self = Self {
        normal: [Vector2::new(0.0, 0.0); MAX_EDGES],
        offset_m: [0.0; MAX_EDGES],
        active: [false; MAX_EDGES],
    };

    /// The same polygon translated by `offset_xy_m` (inactive edges stay inactive).
    pub fn shifted_by(mut self, offset_xy_m: Vector2<f64>) -> Self {
        for e in 0..MAX_EDGES {
            if self.active[e] {
                self.offset_m[e] += self.normal[e].dot(&offset_xy_m);
            }
        }
        self
    }

    /// The convex hull of the xy positions of the feet in contact (the metrics' support
    /// polygon, [`pacc_metrics::SupportPolygon`]), when three or four feet are in contact and
    /// their hull has an area; otherwise [`SupportPolygon::INACTIVE`].
    pub fn of_contacts(feet_w: &[Vector3<f64>; 4], contact: &[bool; 4]) -> Self {
        let feet_xy = feet_w.map(|f| [f.x, f.y]);
        let hull = match pacc_metrics::SupportPolygon::from_stance(feet_xy, *contact) {
            Ok(hull) if hull.kind() == SupportKind::Polygon => hull,
            _ => return Self::INACTIVE,
        };
        let vertices = hull.vertices_w_m();
        let mut poly = Self::INACTIVE;
        for (e, a) in vertices.iter().enumerate() {
            let a = Vector2::from(*a);
            let d = Vector2::from(vertices[(e + 1) % vertices.len()]) - a;
            let len = d.norm();
            if len < MIN_EDGE_LENGTH_M {
                continue;
            }
            let normal = Vector2::new(d.y, -d.x) / len;
            poly.normal[e] = normal;
            poly.offset_m[e] = normal.dot(&a);
            poly.active[e] = true;
        }
        poly
    }

    /// Signed distance of `p_xy` inside the polygon (positive inside) \[m\]; `None` when inactive.
    #[cfg(test)]
    pub fn depth_m(&self, p_xy: &Vector2<f64>) -> Option<f64> {
        (0..MAX_EDGES)
            .filter(|&e| self.active[e])
            .map(|e| self.offset_m[e] - self.normal[e].dot(p_xy))
            .reduce(f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stance_feet() -> [Vector3<f64>; 4] {
        [
            Vector3::new(0.24, 0.134, 0.0),
            Vector3::new(0.24, -0.134, 0.0),
            Vector3::new(-0.24, 0.134, 0.0),
            Vector3::new(-0.24, -0.134, 0.0),
        ]
    }

    #[test]
    fn four_feet_rectangle_depth() {
        let poly = SupportPolygon::of_contacts(&stance_feet(), &[true; 4]);
        assert_eq!(poly.active.iter().filter(|a| **a).count(), 4);
        let d = poly.depth_m(&Vector2::new(0.0, 0.0)).unwrap();
        assert!((d - 0.134).abs() < 1e-12, "{d}");
        let d = poly.depth_m(&Vector2::new(0.3, 0.0)).unwrap();
        assert!((d + 0.06).abs() < 1e-12, "{d}");
    }

    #[test]
    fn triangle_excludes_the_centre_line() {
        // FR in swing: triangle FL, RL, RR; the centre lies on the FL-RR diagonal.
        let poly = SupportPolygon::of_contacts(&stance_feet(), &[true, false, true, true]);
        assert_eq!(poly.active.iter().filter(|a| **a).count(), 3);
        assert!(poly.depth_m(&Vector2::new(0.0, 0.0)).unwrap().abs() < 1e-12);
        // A point towards RL is inside, towards FR outside.
        assert!(poly.depth_m(&Vector2::new(-0.05, 0.03)).unwrap() > 0.0);
        assert!(poly.depth_m(&Vector2::new(0.05, -0.03)).unwrap() < 0.0);
    }

    #[test]
    fn two_feet_or_collinear_are_inactive() {
        let poly = SupportPolygon::of_contacts(&stance_feet(), &[true, false, false, true]);
        assert!(poly.depth_m(&Vector2::zeros()).is_none());
        let mut feet = stance_feet();
        feet[2] = Vector3::new(0.0, 0.0, 0.0); // on the FL-RR diagonal
        let poly = SupportPolygon::of_contacts(&feet, &[true, false, true, true]);
        assert!(poly.depth_m(&Vector2::zeros()).is_none());
    }
}
