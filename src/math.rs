//! Vector types and small linear-algebra helpers shared by every module.
//!
//! The vector library is glam (f64), the one parry and rapier use, re-exported through parry so that
//! there is exactly one vector type in the hot path.

pub use parry3d_f64::glamx::{DMat3, DQuat, DVec3, Vec3};

/// Median of a non-empty slice (the mean of the two middle values for an even length).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations.
///
/// Returns the eigenvalues (ascending) and a right-handed rotation matrix whose columns are the matching
/// unit eigenvectors. Jacobi is used rather than the closed form because it stays accurate when
/// eigenvalues are (nearly) equal, as for a sphero-cube's inertia.
#[allow(clippy::needless_range_loop)] // index form mirrors the textbook Jacobi rotation
pub fn symmetric_eigen(m: DMat3) -> (DVec3, DMat3) {
    let mut a = [[0.0f64; 3]; 3];
    for (c, col) in [m.x_axis, m.y_axis, m.z_axis].iter().enumerate() {
        a[0][c] = col.x;
        a[1][c] = col.y;
        a[2][c] = col.z;
    }
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let scale = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= 1e-30 * scale.max(f64::MIN_POSITIVE) {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let akp = a[k][p];
                let akq = a[k][q];
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let apk = a[p][k];
                let aqk = a[q][k];
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in v.iter_mut() {
                let vp = row[p];
                let vq = row[q];
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
    let vals = DVec3::new(
        a[order[0]][order[0]],
        a[order[1]][order[1]],
        a[order[2]][order[2]],
    );
    let col = |k: usize| DVec3::new(v[0][k], v[1][k], v[2][k]);
    let (c0, c1) = (col(order[0]), col(order[1]));
    // Third axis from the cross product keeps the frame right-handed.
    let c2 = c0.cross(c1);
    (vals, DMat3::from_cols(c0, c1, c2))
}

/// A number as the docs write it, for messages: 0.1, 10, 1e12, 1e-6, 1e308 (not its 309 digits;
/// NaN and infinities as Rust prints them).
pub fn shown(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-3..1e4).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }

    /// The decomposition rebuilds `m` and its frame is a rotation.
    fn assert_decomposes(m: DMat3, vals: DVec3, vecs: DMat3) {
        let back = vecs * DMat3::from_diagonal(vals) * vecs.transpose();
        for (a, b) in [
            (back.x_axis, m.x_axis),
            (back.y_axis, m.y_axis),
            (back.z_axis, m.z_axis),
        ] {
            assert!((a - b).length() < 1e-12);
        }
        let ortho = vecs.transpose() * vecs;
        assert!(
            (ortho.x_axis - DVec3::X).length() < 1e-12
                && (ortho.y_axis - DVec3::Y).length() < 1e-12
        );
        assert!((vecs.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn jacobi_recovers_a_rotated_diagonal_matrix() {
        let r = DMat3::from_quat(DQuat::from_axis_angle(
            DVec3::new(1.0, 2.0, 3.0).normalize(),
            0.7,
        ));
        let d = DMat3::from_diagonal(DVec3::new(3.0, 1.0, 2.0));
        let m = r * d * r.transpose();
        let (vals, vecs) = symmetric_eigen(m);
        assert!((vals - DVec3::new(1.0, 2.0, 3.0)).abs().max_element() < 1e-12);
        assert_decomposes(m, vals, vecs);
    }

    #[test]
    fn jacobi_handles_equal_eigenvalues() {
        // A double eigenvalue in a rotated frame (the case of a sphero-cube or an axisymmetric body).
        let r = DMat3::from_quat(DQuat::from_axis_angle(
            DVec3::new(0.3, -1.0, 0.7).normalize(),
            1.1,
        ));
        let m = r * DMat3::from_diagonal(DVec3::new(2.0, 2.0, 5.0)) * r.transpose();
        let (vals, vecs) = symmetric_eigen(m);
        assert!((vals - DVec3::new(2.0, 2.0, 5.0)).length() < 1e-12);
        assert_decomposes(m, vals, vecs);
    }
}
