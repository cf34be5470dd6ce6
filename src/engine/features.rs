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
}
