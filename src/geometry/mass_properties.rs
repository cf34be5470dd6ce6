//! Mass properties of a sphero-polyhedron: exact volume, numerically integrated centre of mass and inertia.

use super::sphero_polyhedron::SpheroPolyhedron;
use crate::math::{DMat3, DVec3, symmetric_eigen};
use rayon::prelude::*;

/// Mass, centre of mass and inertia of a solid of uniform density.
#[derive(Clone, Copy, Debug)]
pub struct MassProperties {
    /// Exact volume (Steiner formula), m^3.
    pub volume: f64,
    /// Volume found by the numerical integration; its agreement with `volume` measures the quadrature error.
    pub volume_numeric: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the shape's frame, m.
    pub center_of_mass: DVec3,
    /// Inertia tensor about the centre of mass, in the shape's frame, kg m^2.
    pub inertia: DMat3,
    /// Principal moments (ascending), kg m^2.
    pub principal_inertia: DVec3,
    /// Columns are the principal axes (right-handed), in the shape's frame.
    pub principal_axes: DMat3,
}

/// Number of grid cells used for the quadrature; the smooth boundary weight makes the error second order
/// in the cell size (about 1e-4 relative on a sector at this count).
const TARGET_CELLS: f64 = 6.0e5;

impl MassProperties {
    /// Integrates `shape` at uniform `density` (kg/m^3) on a regular grid of its bounding box. Each cell
    /// centre at distance d from the core gets the weight clamp(1/2 + (r - d)/h_n, 0, 1), with h_n the cell's
    /// extent along the surface normal, i.e. the fraction of the cell inside a locally flat boundary.
    pub fn of(shape: &SpheroPolyhedron, density: f64) -> Self {
        let r = shape.radius;
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for v in &shape.vertices {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        lo -= DVec3::splat(r);
        hi += DVec3::splat(r);
        let ext = hi - lo;
        let h = (ext.x * ext.y * ext.z / TARGET_CELLS)
            .cbrt()
            .min(ext.min_element() / 24.0);
        let nf = (ext / h).ceil();
        let n = (nf.x as u32, nf.y as u32, nf.z as u32);
        let cell = ext / nf;
        let dv = cell.x * cell.y * cell.z;
        // Per z-slice partial sums, summed in slice order, so the result does not depend on thread count.
        let slices: Vec<[f64; 10]> = (0..n.2)
            .into_par_iter()
            .map(|k| {
                let mut s = [0.0f64; 10];
                let z = lo.z + (k as f64 + 0.5) * cell.z;
                for j in 0..n.1 {
                    let y = lo.y + (j as f64 + 0.5) * cell.y;
                    for i in 0..n.0 {
                        let p = DVec3::new(lo.x + (i as f64 + 0.5) * cell.x, y, z);
                        let (d, q) = shape.core_distance(p);
                        let w = if d <= 0.0 {
                            1.0
                        } else {
                            let nrm = (p - q) / d;
                            let hn = nrm.abs().dot(cell);
                            (0.5 + (r - d) / hn).clamp(0.0, 1.0)
                        };
                        if w > 0.0 {
                            let m = w * dv;
                            s[0] += m;
                            s[1] += m * p.x;
                            s[2] += m * p.y;
                            s[3] += m * p.z;
                            s[4] += m * p.x * p.x;
                            s[5] += m * p.y * p.y;
                            s[6] += m * p.z * p.z;
                            s[7] += m * p.x * p.y;
                            s[8] += m * p.y * p.z;
                            s[9] += m * p.z * p.x;
                        }
                    }
                }
                s
            })
            .collect();
        let mut s = [0.0f64; 10];
        for sl in &slices {
            for (a, b) in s.iter_mut().zip(sl) {
                *a += b;
            }
        }
        let volume = shape.volume();
        let vn = s[0];
        let com = DVec3::new(s[1], s[2], s[3]) / vn;
        // Second moments about the centre of mass, per unit volume of the numerical solid.
        let xx = s[4] / vn - com.x * com.x;
        let yy = s[5] / vn - com.y * com.y;
        let zz = s[6] / vn - com.z * com.z;
        let xy = s[7] / vn - com.x * com.y;
        let yz = s[8] / vn - com.y * com.z;
        let zx = s[9] / vn - com.z * com.x;
        let mass = density * volume;
        let inertia = DMat3::from_cols(
            DVec3::new(yy + zz, -xy, -zx),
            DVec3::new(-xy, zz + xx, -yz),
            DVec3::new(-zx, -yz, xx + yy),
        ) * mass;
        let (principal_inertia, principal_axes) = symmetric_eigen(inertia);
        Self {
            volume,
            volume_numeric: vn,
            mass,
            center_of_mass: com,
            inertia,
            principal_inertia,
            principal_axes,
        }
    }
}
