//! Closest-point kernels between the features (vertices, edges, faces) of sphero-polyhedral cores.
//!
//! Lengths are in metres; the kernels use relative tolerances only, so no absolute threshold tuned for
//! unit-sized objects enters the DEM loop.

use crate::math::DVec3;

/// Closest point of segment [a, b] to `p`, as the unclamped line parameter t and the clamped point.
#[inline]
pub fn point_segment(p: DVec3, a: DVec3, b: DVec3) -> (f64, DVec3) {
    let e = b - a;
    let t = (p - a).dot(e) / e.length_squared();
    (t, a + e * t.clamp(0.0, 1.0))
}

/// Whether the projection of `p` on the plane of a convex polygon (loop counter-clockwise about
/// `normal`) falls inside it.
#[inline]
pub fn projects_inside(p: DVec3, verts: &[DVec3], loop_: &[usize], normal: DVec3) -> bool {
    // Consecutive corners without an integer division (this runs for every vertex-face pair, every step).
    let mut a = verts[loop_[loop_.len() - 1]];
    for &i in loop_ {
        let b = verts[i];
        if (b - a).cross(normal).dot(p - a) > 0.0 {
            return false;
        }
        a = b;
    }
    true
}

/// Distance from `p` to a convex planar polygon and the closest point on it.
pub fn point_polygon(p: DVec3, verts: &[DVec3], loop_: &[usize], normal: DVec3) -> (f64, DVec3) {
    let a0 = verts[loop_[0]];
    if projects_inside(p, verts, loop_, normal) {
        let h = (p - a0).dot(normal);
        return (h.abs(), p - normal * h);
    }
    let mut best = (f64::INFINITY, p);
    let mut a = verts[loop_[loop_.len() - 1]];
    for &i in loop_ {
        let b = verts[i];
        let (_, q) = point_segment(p, a, b);
        a = b;
        let d = (p - q).length();
        if d < best.0 {
            best = (d, q);
        }
    }
    best
}

/// Parameters (s, t) of the closest points of the lines through segments [a0, a1] and [b0, b1], or None
/// when the segments are parallel (relative tolerance on the cross product).
#[inline]
pub fn line_line(a0: DVec3, a1: DVec3, b0: DVec3, b1: DVec3) -> Option<(f64, f64)> {
    let ea = a1 - a0;
    let eb = b1 - b0;
    let c = ea.dot(ea);
    let d = eb.dot(eb);
    let e = ea.dot(eb);
    let f = c * d - e * e;
    if f <= 1e-12 * c * d {
        return None;
    }
    let v = a0 - b0;
    let a = ea.dot(v);
    let b = eb.dot(v);
    Some(((e * b - a * d) / f, (c * b - e * a) / f))
}

/// How far segment A = [a, a + ea] may move, every point by less than the result, with the line of
/// direction `eb` through the origin fixed, before the closest point of A's line to that line can come
/// past A's start `a` into A; 0 when it already has. Used for the edge-edge activation margins.
///
/// The closest point lies before the start (line parameter s <= 0) exactly when the squared distance
/// to the fixed line grows along A from its start: G = |eb|^2 (a . ea) - (a . eb)(eb . ea) >= 0. G is
/// a^T M ea with |M| = |eb|^2, so a displacement of A's points below delta (|da| < delta, |d ea| < 2
/// delta) changes it by less than |eb|^2 delta (b + 2 delta), b = |ea| + 2 |a_perp|, a_perp the part of
/// `a` normal to `eb`; it keeps its sign while delta < c b / (b^2 + 2 c), c = G / |eb|^2.
#[inline]
pub fn before_start(a: DVec3, ea: DVec3, eb: DVec3) -> f64 {
    let eb2 = eb.length_squared();
    let c = a.dot(ea) - a.dot(eb) * eb.dot(ea) / eb2;
    if !(c > 0.0) {
        return 0.0;
    }
    let b = ea.length() + 2.0 * (a - eb * (a.dot(eb) / eb2)).length();
    c * b / (b * b + 2.0 * c)
}

/// Distance between segments [a0, a1] and [b0, b1] (closest points clamped to the segments; parallel
/// segments included), after Ericson, Real-Time Collision Detection, 5.1.9.
pub fn segment_segment_distance(a0: DVec3, a1: DVec3, b0: DVec3, b1: DVec3) -> f64 {
    let d1 = a1 - a0;
    let d2 = b1 - b0;
    let r = a0 - b0;
    let a = d1.dot(d1);
    let e = d2.dot(d2);
    let f = d2.dot(r);
    let c = d1.dot(r);
    let b = d1.dot(d2);
    let denom = a * e - b * b;
    // Closest point on line 1 to line 2, clamped; parallel lines: any s, take 0.
    let mut s = if denom > 1e-12 * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    ((a0 + d1 * s) - (b0 + d2 * t)).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_projection_and_clamping() {
        let (t, q) = point_segment(DVec3::new(0.5, 1.0, 0.0), DVec3::ZERO, DVec3::X);
        assert!((t - 0.5).abs() < 1e-15 && (q - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15);
        let (t, q) = point_segment(DVec3::new(2.0, 1.0, 0.0), DVec3::ZERO, DVec3::X);
        assert!(t > 1.0 && (q - DVec3::X).length() < 1e-15);
    }

    #[test]
    fn polygon_distance_inside_and_outside() {
        let v = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let l = [0, 1, 2, 3];
        let (d, q) = point_polygon(DVec3::new(0.3, 0.4, 2.0), &v, &l, DVec3::Z);
        assert!((d - 2.0).abs() < 1e-15 && (q - DVec3::new(0.3, 0.4, 0.0)).length() < 1e-15);
        let (d, _) = point_polygon(DVec3::new(2.0, 0.5, 0.0), &v, &l, DVec3::Z);
        assert!((d - 1.0).abs() < 1e-15);
    }

    #[test]
    fn segment_distances_crossing_parallel_and_end_to_end() {
        let d = |a0: [f64; 3], a1: [f64; 3], b0: [f64; 3], b1: [f64; 3]| {
            let v = |p: [f64; 3]| DVec3::from_array(p);
            segment_segment_distance(v(a0), v(a1), v(b0), v(b1))
        };
        // Crossing at height 1.
        assert!((d([-1., 0., 0.], [1., 0., 0.], [0., -1., 1.], [0., 1., 1.]) - 1.0).abs() < 1e-15);
        // Parallel and overlapping, 0.5 apart.
        assert!((d([0., 0., 0.], [2., 0., 0.], [1., 0.5, 0.], [3., 0.5, 0.]) - 0.5).abs() < 1e-15);
        // Parallel, end to end along the same line: gap 1.
        assert!((d([0., 0., 0.], [1., 0., 0.], [2., 0., 0.], [3., 0., 0.]) - 1.0).abs() < 1e-15);
        // Lines cross outside both segments: closest points are the near endpoints.
        assert!(
            (d([0., 0., 0.], [1., 0., 0.], [2., 1., 0.], [2., 2., 0.]) - 2f64.sqrt()).abs() < 1e-15
        );
    }

    #[test]
    fn crossing_lines() {
        let (s, t) = line_line(
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, -1.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        )
        .unwrap();
        assert!((s - 0.5).abs() < 1e-15 && (t - 0.5).abs() < 1e-15);
        assert!(line_line(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)).is_none());
    }

    #[test]
    fn margin_before_an_edge_start_by_hand() {
        // Fixed line: the z axis. A from (1, 1, 0) along +x, length 2: its line comes closest to the axis
        // at (0, 1, 0), half a length before its start. c = a . ea = 2, b = |ea| + 2 |a_perp| = 2 + 2
        // sqrt 2, margin = c b / (b^2 + 2 c).
        let b = 2.0 + 2.0 * 2f64.sqrt();
        let m = before_start(
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::Z,
        );
        assert!((m - 2.0 * b / (b * b + 4.0)).abs() < 1e-15, "{m}");
        // Shifting A by 1 along -x brings the closest point to its start: the margin is below that.
        assert!(m < 1.0);
        // Closest point inside A, or A parallel to the line: no margin.
        let inside = before_start(
            DVec3::new(-1.0, 1.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::Z,
        );
        assert_eq!(inside, 0.0);
        assert_eq!(before_start(DVec3::X, DVec3::Z, DVec3::Z), 0.0);
    }

    #[test]
    fn no_displacement_within_the_margin_brings_the_closest_point_past_the_start() {
        use rand::{Rng, SeedableRng, rngs::StdRng};
        let mut rng = StdRng::seed_from_u64(3);
        let v = |rng: &mut StdRng, scale: f64| {
            DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * scale
        };
        let mut tested = 0;
        for _ in 0..200_000 {
            let (a, ea, eb) = (v(&mut rng, 1.0), v(&mut rng, 1.0), v(&mut rng, 1.0));
            let margin = before_start(a, ea, eb);
            if margin == 0.0 {
                continue;
            }
            tested += 1;
            // Each end of A moved by just under the margin, in random directions.
            let end = a + ea;
            let unit = |rng: &mut StdRng| v(rng, 1.0).normalize_or(DVec3::X);
            let a2 = a + unit(&mut rng) * (0.999_999 * margin);
            let end2 = end + unit(&mut rng) * (0.999_999 * margin);
            let (ea2, eb2) = (end2 - a2, eb.length_squared());
            let g = a2.dot(ea2) - a2.dot(eb) * eb.dot(ea2) / eb2;
            assert!(
                g > 0.0,
                "a {a} ea {ea} eb {eb}: margin {margin} lets G reach {g}"
            );
        }
        assert!(tested > 50_000, "{tested}");
    }
}
