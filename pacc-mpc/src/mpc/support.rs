//! Support polygon of the planned contacts as half-planes in the ground (xy) plane.

use nalgebra::{Vector2, Vector3};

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

    /// The convex hull of the xy positions of the feet in contact, when three or four feet are
    /// in contact; otherwise [`SupportPolygon::INACTIVE`].
    pub fn of_contacts(feet_w: &[Vector3<f64>; 4], contact: &[bool; 4]) -> Self {
        let mut pts = [Vector2::zeros(); 4];
        let mut n = 0;
        for leg in 0..4 {
            if contact[leg] {
                pts[n] = feet_w[leg].xy();
                n += 1;
            }
        }
        if n < 3 {
            return Self::INACTIVE;
        }
        let mut hull = [Vector2::zeros(); 4];
        let n_hull = convex_hull_ccw(&mut pts[..n], &mut hull);
        let mut poly = Self::INACTIVE;
        if n_hull < 3 {
            return poly;
        }
        for e in 0..n_hull {
            let a = hull[e];
            let d = hull[(e + 1) % n_hull] - a;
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

/// Andrew's monotone chain for at most four points; writes the hull counter-clockwise (no
/// collinear vertices) into `hull` and returns its vertex count. Sorts `pts` in place.
fn convex_hull_ccw(pts: &mut [Vector2<f64>], hull: &mut [Vector2<f64>; 4]) -> usize {
    // Insertion sort by (x, y): at most four points, no allocation.
    for i in 1..pts.len() {
        let mut j = i;
        while j > 0 && (pts[j].x, pts[j].y) < (pts[j - 1].x, pts[j - 1].y) {
            pts.swap(j, j - 1);
            j -= 1;
        }
    }
    let cross = |o: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>| (a - o).perp(&(b - o));
    // Lower then upper chain in one buffer of size 2n.
    let mut buf = [Vector2::zeros(); 8];
    let mut k = 0;
    for &p in pts.iter() {
        while k >= 2 && cross(buf[k - 2], buf[k - 1], p) <= 1e-12 {
            k -= 1;
        }
        buf[k] = p;
        k += 1;
    }
    let lower = k + 1;
    for &p in pts.iter().rev().skip(1) {
        while k >= lower && cross(buf[k - 2], buf[k - 1], p) <= 1e-12 {
            k -= 1;
        }
        buf[k] = p;
        k += 1;
    }
    let n = (k - 1).min(4);
    hull[..n].copy_from_slice(&buf[..n]);
    n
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
