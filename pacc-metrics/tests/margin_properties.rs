//! Property tests of the support polygon and its signed margin against independent brute-force
//! geometry: crossing-number point-in-polygon, point-in-triangle (Caratheodory) and distances to
//! every segment between input points.

use pacc_metrics::{SupportKind, SupportPolygon};
use proptest::prelude::*;

type P = [f64; 2];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}

fn dist(a: P, b: P) -> f64 {
    let d = sub(a, b);
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

fn cross(o: P, a: P, b: P) -> f64 {
    let (u, v) = (sub(a, o), sub(b, o));
    u[0] * v[1] - u[1] * v[0]
}

/// Distance from `p` to the segment `ab`, by projection.
fn seg_dist(p: P, a: P, b: P) -> f64 {
    let ab = sub(b, a);
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    if len2 == 0.0 {
        return dist(p, a);
    }
    let ap = sub(p, a);
    let t = ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0);
    dist(p, [a[0] + t * ab[0], a[1] + t * ab[1]])
}

/// Crossing-number (ray casting) test on a simple polygon given in boundary order.
fn inside_by_ray_casting(poly: &[P], p: P) -> bool {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x_cross = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x_cross {
                inside = !inside;
            }
        }
    }
    inside
}

/// Whether `p` lies in the convex hull of `pts`: by Caratheodory, in some triangle of them.
fn inside_some_triangle(pts: &[P], p: P) -> bool {
    let n = pts.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let (a, b, c) = (pts[i], pts[j], pts[k]);
                let area = cross(a, b, c);
                if area.abs() < 1e-12 {
                    continue;
                }
                let s = [cross(a, b, p), cross(b, c, p), cross(c, a, p)];
                if s.iter().all(|&x| x * area >= 0.0) {
                    return true;
                }
            }
        }
    }
    false
}

/// Distance from an outside point to the hull: the nearest segment between two input points.
fn brute_outside_distance(pts: &[P], p: P) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..pts.len() {
        for j in i..pts.len() {
            best = best.min(seg_dist(p, pts[i], pts[j]));
        }
    }
    best
}

/// Distance from an inside point to the hull boundary: the nearest line through two input
/// points that has all the other points on one side (a hull edge).
fn brute_inside_distance(pts: &[P], p: P) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..pts.len() {
        for j in 0..pts.len() {
            let (a, b) = (pts[i], pts[j]);
            let len = dist(a, b);
            if len < 1e-9 {
                continue;
            }
            if pts.iter().all(|&q| cross(a, b, q) >= -1e-12) {
                best = best.min(cross(a, b, p).abs() / len);
            }
        }
    }
    best
}

/// A strictly convex polygon (3 or 4 vertices, counter-clockwise) on a rotated ellipse.
fn convex_polygon() -> impl Strategy<Value = Vec<P>> {
    (
        (-1.0f64..1.0, -1.0f64..1.0),
        (0.1f64..1.0, 0.1f64..1.0),
        0.0f64..std::f64::consts::TAU,
        prop::collection::vec(0.2f64..1.0, 3..=4),
    )
        .prop_map(|((cx, cy), (rx, ry), phase, gaps)| {
            let total: f64 = gaps.iter().sum();
            let mut angle = phase;
            gaps.iter()
                .map(|g| {
                    angle += g / total * std::f64::consts::TAU;
                    let (s, c) = angle.sin_cos();
                    let (sp, cp) = phase.sin_cos();
                    let (x, y) = (rx * c, ry * s);
                    [cx + cp * x - sp * y, cy + sp * x + cp * y]
                })
                .collect()
        })
}

fn point() -> impl Strategy<Value = P> {
    (-2.5f64..2.5, -2.5f64..2.5).prop_map(|(x, y)| [x, y])
}

fn margin(poly: &SupportPolygon, p: P) -> f64 {
    poly.signed_margin(p).unwrap().margin_m.unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn polygon_margin_matches_independent_geometry(
        (convex, shuffled) in convex_polygon().prop_flat_map(|c| (Just(c.clone()), Just(c).prop_shuffle())),
        p in point(),
    ) {
        let support = SupportPolygon::from_points(&shuffled).unwrap();
        prop_assert_eq!(support.kind(), SupportKind::Polygon);
        prop_assert_eq!(support.vertices_w_m().len(), convex.len());
        let m = margin(&support, p);
        let inside = inside_by_ray_casting(&convex, p);
        if m.abs() > 1e-9 {
            prop_assert_eq!(m > 0.0, inside, "margin {} at {:?}", m, p);
            prop_assert_eq!(inside_some_triangle(&convex, p), inside);
        }
        let expected = if inside {
            brute_inside_distance(&convex, p)
        } else {
            -brute_outside_distance(&convex, p)
        };
        prop_assert!((m - expected).abs() < 1e-9, "margin {} vs brute force {}", m, expected);
    }

    #[test]
    fn margin_is_invariant_to_order_and_duplicates(
        triangle in prop::collection::vec(point(), 3),
        order in Just(vec![0usize, 1, 2, 0]).prop_shuffle(),
        p in point(),
    ) {
        // Three arbitrary points plus a duplicate of the first, in a random order.
        let with_duplicate: Vec<P> = order.iter().map(|&i| triangle[i]).collect();
        let a = SupportPolygon::from_points(&triangle).unwrap();
        let b = SupportPolygon::from_points(&with_duplicate).unwrap();
        prop_assert_eq!(a.kind(), b.kind());
        prop_assert_eq!(a.vertices_w_m(), b.vertices_w_m());
        prop_assert_eq!(margin(&a, p), margin(&b, p));
    }

    #[test]
    fn arbitrary_point_sets_have_consistent_margins(
        pts in prop::collection::vec(point(), 1..=4),
        p in point(),
        q in point(),
    ) {
        let support = SupportPolygon::from_points(&pts).unwrap();
        let m = margin(&support, p);
        // Every input point lies in the hull (margin >= 0 for a polygon).
        if support.kind() == SupportKind::Polygon {
            for &v in &pts {
                prop_assert!(margin(&support, v) >= -1e-12);
            }
            let inside = inside_some_triangle(&pts, p);
            if m.abs() > 1e-9 {
                prop_assert_eq!(m > 0.0, inside);
            }
            let expected = if inside {
                brute_inside_distance(&pts, p)
            } else {
                -brute_outside_distance(&pts, p)
            };
            prop_assert!((m - expected).abs() < 1e-9);
        } else {
            prop_assert!(m <= 0.0);
            prop_assert!((m + brute_outside_distance(&pts, p)).abs() < 1e-9);
        }
        // A distance to a boundary is 1-Lipschitz.
        prop_assert!((margin(&support, q) - m).abs() <= dist(p, q) + 1e-12);
    }

    #[test]
    fn collinear_points_make_a_line_with_minus_distance(
        a in point(),
        b in point(),
        ts in prop::collection::vec(0.0f64..1.0, 0..=2),
        p in point(),
    ) {
        prop_assume!(dist(a, b) > 1e-3);
        let mut pts = vec![b, a];
        pts.extend(ts.iter().map(|t| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]));
        let support = SupportPolygon::from_points(&pts).unwrap();
        prop_assert_eq!(support.kind(), SupportKind::Line);
        prop_assert_eq!(support.area_m2(), 0.0);
        prop_assert!((margin(&support, p) + seg_dist(p, a, b)).abs() < 1e-9);
    }
}

#[test]
fn unit_square_from_every_vertex_order() {
    let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let probes = [
        ([0.5, 0.5], 0.5),
        ([0.2, 0.9], 0.1),
        ([1.0, 0.5], 0.0),
        ([-0.3, 0.5], -0.3),
        ([1.3, 1.4], -0.5),
    ];
    // All 24 permutations of the four vertices.
    let mut idx = [0usize, 1, 2, 3];
    let mut permutations = 0;
    permute(&mut idx, 0, &mut |order| {
        permutations += 1;
        let pts: Vec<P> = order.iter().map(|&i| square[i]).collect();
        let support = SupportPolygon::from_points(&pts).unwrap();
        assert_eq!(support.vertices_w_m(), &square);
        for (p, expected) in probes {
            assert!(
                (margin(&support, p) - expected).abs() < 1e-15,
                "{order:?} {p:?}"
            );
        }
    });
    assert_eq!(permutations, 24);
}

fn permute(idx: &mut [usize; 4], k: usize, visit: &mut impl FnMut(&[usize; 4])) {
    if k == idx.len() {
        visit(idx);
        return;
    }
    for i in k..idx.len() {
        idx.swap(k, i);
        permute(idx, k + 1, visit);
        idx.swap(k, i);
    }
}
