//! Support polygon of the stance feet and the signed margin of a point (the ZMP) to it.
//!
//! # Conventions
//! Points are horizontal world coordinates `[x, y]` in m (`_w_m`), x forward, y left. The support
//! polygon is the convex hull of the stance feet's ground points (at most
//! [`MAX_SUPPORT_POINTS`] = 4, in any order, duplicates allowed). It is stored in a fixed-size
//! array: building it and evaluating margins never allocates.
//!
//! Hull kinds ([`SupportKind`]): no point -> `None`; all points within
//! [`SUPPORT_TOLERANCE_M`] of one another -> `Point`; all points within the tolerance of one
//! line -> `Line` (a segment between the two extreme points, e.g. trot's diagonal support);
//! otherwise `Polygon` (3 or 4 vertices, counter-clockwise, starting at the smallest x).
//!
//! # Signed margin
//! For a `Polygon`: the distance from the point to the polygon's boundary, **positive inside,
//! zero on the boundary, negative outside** (outside: minus the Euclidean distance to the
//! nearest edge). For a `Line` or a `Point` (zero area, nothing is strictly inside): **minus
//! the distance** to the segment or the point. For `None`: undefined (`None`). The margin is
//! always reported with the kind, so statistics can keep to `Polygon` supports.

use serde::{Deserialize, Serialize};

use crate::error::{ensure_finite_vec, MetricsError};
use crate::zmp::Zmp;

/// Maximum number of ground points of a support polygon (one per foot).
pub const MAX_SUPPORT_POINTS: usize = 4;

/// Geometric tolerance (m): points closer than this are merged, and a point closer than this to
/// the line through two others does not make a polygon corner.
pub const SUPPORT_TOLERANCE_M: f64 = 1e-9;

/// Shape of the support region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupportKind {
    /// No stance foot.
    #[default]
    None,
    /// One contact point (or coincident points).
    Point,
    /// Collinear contact points: a segment (for example trot's diagonal pair).
    Line,
    /// A polygon of finite area (3 or 4 vertices).
    Polygon,
}

impl SupportKind {
    /// The kind's name as serialised: `none`, `point`, `line` or `polygon`.
    ///
    /// ```
    /// assert_eq!(pacc_metrics::SupportKind::Line.as_str(), "line");
    /// ```
    pub fn as_str(self) -> &'static str {
        match self {
            SupportKind::None => "none",
            SupportKind::Point => "point",
            SupportKind::Line => "line",
            SupportKind::Polygon => "polygon",
        }
    }
}

/// A signed margin together with the kind of support it was measured against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SignedMargin {
    /// Kind of the support region.
    pub kind: SupportKind,
    /// Signed margin in m (see the [module docs](self)); `None` when the support is empty or the
    /// ZMP is undefined.
    pub margin_m: Option<f64>,
}

impl SignedMargin {
    /// An undefined margin against a support of `kind` (for example, ZMP undefined).
    pub fn undefined(kind: SupportKind) -> Self {
        Self {
            kind,
            margin_m: None,
        }
    }
}

/// Convex hull of up to four stance-foot ground points.
///
/// ```
/// use pacc_metrics::{SupportKind, SupportPolygon};
/// // Unit square given in a scrambled order with a duplicate.
/// let square = SupportPolygon::from_points(&[[1.0, 1.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])?;
/// assert_eq!(square.kind(), SupportKind::Polygon);
/// assert_eq!(square.vertices_w_m(), &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
/// let inside = square.signed_margin([0.25, 0.5])?;
/// assert_eq!(inside.margin_m, Some(0.25));
/// let outside = square.signed_margin([1.5, 0.5])?;
/// assert_eq!(outside.margin_m, Some(-0.5));
///
/// let diagonal = SupportPolygon::from_points(&[[0.0, 0.0], [1.0, 1.0]])?;
/// assert_eq!(diagonal.kind(), SupportKind::Line);
/// let m = diagonal.signed_margin([1.0, 0.0])?.margin_m.unwrap();
/// assert!((m + 0.5_f64.sqrt()).abs() < 1e-12); // minus the distance to the segment
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportPolygon {
    vertices_w_m: [[f64; 2]; MAX_SUPPORT_POINTS],
    len: usize,
}

impl SupportPolygon {
    /// The empty support (no stance foot).
    pub fn empty() -> Self {
        Self {
            vertices_w_m: [[0.0; 2]; MAX_SUPPORT_POINTS],
            len: 0,
        }
    }

    /// Convex hull of `points_w_m` (any order, duplicates allowed).
    ///
    /// # Errors
    /// More than [`MAX_SUPPORT_POINTS`] points, or a non-finite coordinate.
    pub fn from_points(points_w_m: &[[f64; 2]]) -> Result<Self, MetricsError> {
        if points_w_m.len() > MAX_SUPPORT_POINTS {
            return Err(MetricsError::TooManyPoints {
                field: "points_w_m",
                count: points_w_m.len(),
                max: MAX_SUPPORT_POINTS,
            });
        }
        let mut unique = [[0.0; 2]; MAX_SUPPORT_POINTS];
        let mut n = 0;
        for &p in points_w_m {
            ensure_finite_vec(["points_w_m[i][0]", "points_w_m[i][1]"], p)?;
            if !unique[..n]
                .iter()
                .any(|&q| distance(p, q) <= SUPPORT_TOLERANCE_M)
            {
                unique[n] = p;
                n += 1;
            }
        }
        let unique = &mut unique[..n];
        unique.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        Ok(convex_hull_of_sorted(unique))
    }

    /// Support of the feet in stance, in the leg order FL, FR, RL, RR.
    ///
    /// # Errors
    /// A non-finite coordinate of a foot in stance (feet in swing are ignored).
    pub fn from_stance(
        feet_xy_w_m: [[f64; 2]; 4],
        in_stance: [bool; 4],
    ) -> Result<Self, MetricsError> {
        let mut points = [[0.0; 2]; 4];
        let mut n = 0;
        for (foot, stance) in feet_xy_w_m.into_iter().zip(in_stance) {
            if stance {
                points[n] = foot;
                n += 1;
            }
        }
        Self::from_points(&points[..n])
    }

    /// Kind of the support region.
    pub fn kind(&self) -> SupportKind {
        match self.len {
            0 => SupportKind::None,
            1 => SupportKind::Point,
            2 => SupportKind::Line,
            _ => SupportKind::Polygon,
        }
    }

    /// Hull vertices (world x, y in m): counter-clockwise from the smallest x for a polygon, the
    /// two end points for a line, one point, or none.
    pub fn vertices_w_m(&self) -> &[[f64; 2]] {
        &self.vertices_w_m[..self.len]
    }

    /// Area in m^2 (0 for anything but a polygon).
    pub fn area_m2(&self) -> f64 {
        let v = self.vertices_w_m();
        if v.len() < 3 {
            return 0.0;
        }
        (1..v.len() - 1)
            .map(|i| 0.5 * cross(v[0], v[i], v[i + 1]))
            .sum()
    }

    /// Signed margin of `point_xy_w_m` (see the [module docs](self) for the sign convention).
    ///
    /// # Errors
    /// A non-finite coordinate.
    pub fn signed_margin(&self, point_xy_w_m: [f64; 2]) -> Result<SignedMargin, MetricsError> {
        ensure_finite_vec(["point_xy_w_m[0]", "point_xy_w_m[1]"], point_xy_w_m)?;
        Ok(self.margin_of_finite(point_xy_w_m))
    }

    /// Signed margin of a ZMP; undefined (with this support's kind) when the ZMP is undefined.
    pub fn zmp_margin(&self, zmp: &Zmp) -> SignedMargin {
        match zmp.xy_w() {
            Some(p) => self.margin_of_finite(p),
            None => SignedMargin::undefined(self.kind()),
        }
    }

    fn margin_of_finite(&self, p: [f64; 2]) -> SignedMargin {
        let v = self.vertices_w_m();
        let margin_m = match self.kind() {
            SupportKind::None => None,
            SupportKind::Point => Some(-distance(p, v[0])),
            SupportKind::Line => Some(-distance_to_segment(p, v[0], v[1])),
            SupportKind::Polygon => Some(polygon_margin(v, p)),
        }
        // On the boundary the margin is +0, not -0 (which would read as a violation in logs).
        .map(|m| m + 0.0);
        SignedMargin {
            kind: self.kind(),
            margin_m,
        }
    }
}

/// Serialised as `{"kind": ..., "vertices_w_m": [[x, y], ...]}` (for logs).
impl Serialize for SupportPolygon {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut state = serializer.serialize_struct("SupportPolygon", 2)?;
        state.serialize_field("kind", &self.kind())?;
        state.serialize_field("vertices_w_m", self.vertices_w_m())?;
        state.end()
    }
}

impl Default for SupportPolygon {
    /// The empty support.
    fn default() -> Self {
        Self::empty()
    }
}

/// The hull of distinct, lexicographically sorted points (at most four).
fn convex_hull_of_sorted(points: &[[f64; 2]]) -> SupportPolygon {
    let mut hull = SupportPolygon::empty();
    if points.len() <= 2 {
        hull.vertices_w_m[..points.len()].copy_from_slice(points);
        hull.len = points.len();
        return hull;
    }
    let mut chain = [[0.0; 2]; 2 * MAX_SUPPORT_POINTS];
    let n = convex_hull_of_sorted_into(points, &mut chain);
    hull.vertices_w_m[..n].copy_from_slice(&chain[..n]);
    hull.len = n;
    hull
}

/// Convex hull of `points` (distinct within [`SUPPORT_TOLERANCE_M`], sorted by x then y) by
/// Andrew's monotone chain: the vertices counter-clockwise from the first point, without
/// vertices that do not make a strict left turn (within the tolerance), written to
/// `chain[..n]`; returns n. Fewer than three points are copied as they are. Allocation-free:
/// `chain` must hold `2 * points.len()` entries.
///
/// ```
/// use pacc_metrics::support::convex_hull_of_sorted_into;
/// let square = [[0.0, 0.0], [0.0, 1.0], [0.5, 0.5], [1.0, 0.0], [1.0, 1.0]];
/// let mut chain = [[0.0; 2]; 10];
/// let n = convex_hull_of_sorted_into(&square, &mut chain);
/// assert_eq!(&chain[..n], &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
/// ```
///
/// # Panics
/// When `chain` is shorter than `2 * points.len()`.
pub fn convex_hull_of_sorted_into(points: &[[f64; 2]], chain: &mut [[f64; 2]]) -> usize {
    assert!(chain.len() >= 2 * points.len(), "chain too short");
    if points.len() <= 2 {
        chain[..points.len()].copy_from_slice(points);
        return points.len();
    }
    // Lower then upper chain; the closing point (the first again) is dropped.
    let mut k = 0;
    for &p in points {
        push_left_turn(chain, &mut k, 0, p);
    }
    let lower_len = k - 1;
    for &p in points.iter().rev().skip(1) {
        push_left_turn(chain, &mut k, lower_len, p);
    }
    k - 1
}

/// Convex hull of any finite points (any order, duplicates allowed), counter-clockwise from the
/// smallest (x, y): [`convex_hull_of_sorted_into`] after sorting and merging duplicates. For
/// tools and figures (it allocates); the support polygon itself uses the fixed-size path.
///
/// ```
/// let hull = pacc_metrics::support::convex_hull_ccw(&[[1.0, 1.0], [0.0, 0.0], [1.0, 0.0], [0.2, 0.1]]);
/// assert_eq!(hull, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
/// ```
pub fn convex_hull_ccw(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut sorted: Vec<[f64; 2]> = points.to_vec();
    sorted.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    sorted.dedup_by(|a, b| distance(*a, *b) <= SUPPORT_TOLERANCE_M);
    let mut chain = vec![[0.0; 2]; 2 * sorted.len()];
    let n = convex_hull_of_sorted_into(&sorted, &mut chain);
    chain.truncate(n);
    chain
}

/// Appends `p` to `chain[..*k]` after dropping the trailing vertices above `floor` that would not
/// make a strict left turn (within [`SUPPORT_TOLERANCE_M`]) towards `p`.
fn push_left_turn(chain: &mut [[f64; 2]], k: &mut usize, floor: usize, p: [f64; 2]) {
    while *k >= floor + 2
        && cross(chain[*k - 2], chain[*k - 1], p)
            <= SUPPORT_TOLERANCE_M * distance(chain[*k - 2], p)
    {
        *k -= 1;
    }
    chain[*k] = p;
    *k += 1;
}

/// Margin inside/outside a counter-clockwise convex polygon.
fn polygon_margin(v: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let edges = || (0..v.len()).map(|i| (v[i], v[(i + 1) % v.len()]));
    let min_signed_edge_distance = edges()
        .map(|(a, b)| cross(a, b, p) / distance(a, b))
        .fold(f64::INFINITY, f64::min);
    if min_signed_edge_distance >= 0.0 {
        // Inside a convex polygon the nearest boundary point is the foot of the perpendicular
        // on the nearest edge line.
        min_signed_edge_distance
    } else {
        -edges()
            .map(|(a, b)| distance_to_segment(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }
}

/// `(a - o) x (b - o)`: positive when `o -> a -> b` turns left.
fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    distance(p, [a[0] + t * ab[0], a[1] + t * ab[1]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::zmp::{zmp_on_ground, ZmpConfig, ZmpInput, GRAVITY_W_MPS2};

    fn margin(poly: &SupportPolygon, p: [f64; 2]) -> f64 {
        poly.signed_margin(p).unwrap().margin_m.unwrap()
    }

    #[test]
    fn kinds_for_zero_to_four_points() {
        let kind = |pts: &[[f64; 2]]| SupportPolygon::from_points(pts).unwrap().kind();
        assert_eq!(kind(&[]), SupportKind::None);
        assert_eq!(kind(&[[0.1, 0.2]]), SupportKind::Point);
        assert_eq!(kind(&[[0.1, 0.2], [0.1, 0.2]]), SupportKind::Point);
        assert_eq!(kind(&[[0.0, 0.0], [1.0, 1.0]]), SupportKind::Line);
        assert_eq!(
            kind(&[[0.0, 0.0], [2.0, 2.0], [1.0, 1.0]]),
            SupportKind::Line
        );
        assert_eq!(
            kind(&[[0.0, 0.0], [3.0, 0.0], [1.0, 0.0], [2.0, 0.0]]),
            SupportKind::Line
        );
        assert_eq!(
            kind(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
            SupportKind::Polygon
        );
        assert_eq!(
            kind(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]),
            SupportKind::Polygon
        );
    }

    #[test]
    fn collinear_line_keeps_the_extreme_points() {
        let line = SupportPolygon::from_points(&[[1.0, 1.0], [0.0, 0.0], [2.0, 2.0]]).unwrap();
        assert_eq!(line.vertices_w_m(), &[[0.0, 0.0], [2.0, 2.0]]);
        assert_eq!(line.area_m2(), 0.0);
    }

    #[test]
    fn interior_fourth_point_is_dropped() {
        let tri =
            SupportPolygon::from_points(&[[0.0, 0.0], [0.2, 0.2], [1.0, 0.0], [0.0, 1.0]]).unwrap();
        assert_eq!(tri.vertices_w_m(), &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        assert!((tri.area_m2() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn unit_square_known_margins() {
        let sq =
            SupportPolygon::from_points(&[[0.0, 1.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]]).unwrap();
        assert_eq!(sq.area_m2(), 1.0);
        assert_eq!(margin(&sq, [0.5, 0.5]), 0.5);
        assert_eq!(margin(&sq, [0.1, 0.7]), 0.1);
        assert_eq!(margin(&sq, [1.0, 0.3]), 0.0); // on an edge
        assert_eq!(margin(&sq, [0.0, 0.0]), 0.0); // on a corner
        assert_eq!(margin(&sq, [0.5, -0.25]), -0.25);
        assert!((margin(&sq, [2.0, 2.0]) + 2.0_f64.sqrt()).abs() < 1e-15); // corner region
    }

    #[test]
    fn triangle_known_margins() {
        // Right triangle (0,0), (3,0), (0,4): the hypotenuse 4x + 3y = 12 has length 5.
        let tri = SupportPolygon::from_points(&[[0.0, 4.0], [0.0, 0.0], [3.0, 0.0]]).unwrap();
        assert!((tri.area_m2() - 6.0).abs() < 1e-14);
        // Incentre at (1, 1) with inradius (3 + 4 - 5) / 2 = 1.
        assert!((margin(&tri, [1.0, 1.0]) - 1.0).abs() < 1e-14);
        assert!((margin(&tri, [0.5, 2.0]) - 0.5).abs() < 1e-14);
        // Outside beyond the hypotenuse: (3, 4) is at (12 + 12 - 12) / 5 = 2.4.
        assert!((margin(&tri, [3.0, 4.0]) + 2.4).abs() < 1e-14);
        // Outside past the vertex (3, 0) along +x.
        assert!((margin(&tri, [4.0, -1.0]) + 2.0_f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn line_and_point_margins_are_minus_the_distance() {
        let line = SupportPolygon::from_points(&[[0.0, 0.0], [2.0, 0.0]]).unwrap();
        assert_eq!(margin(&line, [1.0, 0.3]), -0.3);
        assert_eq!(margin(&line, [1.0, 0.0]), 0.0);
        assert_eq!(margin(&line, [3.0, 0.0]), -1.0);
        let point = SupportPolygon::from_points(&[[1.0, 1.0]]).unwrap();
        assert_eq!(margin(&point, [4.0, 5.0]), -5.0);
        let none = SupportPolygon::empty();
        assert_eq!(
            none.signed_margin([0.0, 0.0]).unwrap(),
            SignedMargin::undefined(SupportKind::None)
        );
    }

    #[test]
    fn stance_selection_follows_leg_order() {
        let feet = [[0.3, 0.15], [0.3, -0.15], [-0.3, 0.15], [-0.3, -0.15]];
        let trot = SupportPolygon::from_stance(feet, [true, false, false, true]).unwrap();
        assert_eq!(trot.kind(), SupportKind::Line);
        assert_eq!(trot.vertices_w_m(), &[[-0.3, -0.15], [0.3, 0.15]]);
        let crawl = SupportPolygon::from_stance(feet, [false, true, true, true]).unwrap();
        assert_eq!(crawl.kind(), SupportKind::Polygon);
        assert!((crawl.area_m2() - 0.5 * 0.6 * 0.3).abs() < 1e-15);
        // A swing foot's garbage position is ignored.
        let mut with_nan = feet;
        with_nan[0] = [f64::NAN, 0.0];
        assert!(SupportPolygon::from_stance(with_nan, [false, true, true, true]).is_ok());
        assert!(SupportPolygon::from_stance(with_nan, [true, true, true, true]).is_err());
    }

    #[test]
    fn serialises_kind_and_vertices() {
        let line = SupportPolygon::from_points(&[[1.0, 0.5], [0.0, 0.0]]).unwrap();
        assert_eq!(
            serde_json::to_string(&line).unwrap(),
            r#"{"kind":"line","vertices_w_m":[[0.0,0.0],[1.0,0.5]]}"#
        );
        let margin = line.signed_margin([0.0, 0.0]).unwrap();
        assert_eq!(
            serde_json::to_string(&margin).unwrap(),
            r#"{"kind":"line","margin_m":0.0}"#
        );
    }

    #[test]
    fn invalid_points_are_rejected() {
        assert_eq!(
            SupportPolygon::from_points(&[[0.0; 2]; 5]),
            Err(MetricsError::TooManyPoints {
                field: "points_w_m",
                count: 5,
                max: 4
            })
        );
        assert!(SupportPolygon::from_points(&[[0.0, f64::INFINITY]]).is_err());
        let sq = SupportPolygon::from_points(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).unwrap();
        assert!(sq.signed_margin([f64::NAN, 0.0]).is_err());
    }

    #[test]
    fn zmp_margin_of_a_standing_robot_and_of_an_undefined_zmp() {
        let sq =
            SupportPolygon::from_points(&[[-0.3, -0.15], [0.3, -0.15], [0.3, 0.15], [-0.3, 0.15]])
                .unwrap();
        let mut input = ZmpInput {
            robot_mass_kg: 24.0,
            com_w_m: [0.2, 0.0, 0.4],
            com_acc_w_mps2: [0.0; 3],
            hook_force_w_n: [0.0; 3],
            hook_w_m: [0.0; 3],
            push_force_w_n: [0.0; 3],
            push_point_w_m: [0.0; 3],
        };
        let zmp = zmp_on_ground(&input, &ZmpConfig::default()).unwrap();
        let m = sq.zmp_margin(&zmp);
        assert_eq!(m.kind, SupportKind::Polygon);
        assert!((m.margin_m.unwrap() - 0.1).abs() < 1e-12);
        input.com_acc_w_mps2 = GRAVITY_W_MPS2;
        let zmp = zmp_on_ground(&input, &ZmpConfig::default()).unwrap();
        assert_eq!(
            sq.zmp_margin(&zmp),
            SignedMargin::undefined(SupportKind::Polygon)
        );
    }
}
