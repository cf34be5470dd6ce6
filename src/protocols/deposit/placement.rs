//! Initial placement of a deposit: tubes without contact on the nodes of a cylindrical grid, each with an
//! orientation drawn from a mode, reproducible from a seed.

use crate::math::{DQuat, DVec3};
use rand::Rng;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How tube axes are drawn (the paper's specimens Oedo.r, Oedo.V, Oedo.H, Oedo.v, Oedo.h).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrientationMode {
    /// Axis uniform on the sphere (Oedo.r).
    Random,
    /// Axis within `tolerance` of the vertical, uniform on that cap (Oedo.V).
    Vertical,
    /// Axis within `tolerance` of the horizontal plane, uniform on that band (Oedo.H).
    Horizontal,
    /// A `fraction` of the tubes drawn as `vertical`, the others at random (Oedo.v).
    MostlyVertical,
    /// A `fraction` of the tubes drawn as `horizontal`, the others at random (Oedo.h).
    MostlyHorizontal,
}

/// Draws the rotation of one tube (tube frame axis z to the world): the axis by `mode`, the spin about
/// the axis uniform. `tolerance` in radians, `fraction` in [0, 1].
pub fn draw_orientation(
    mode: OrientationMode,
    tolerance: f64,
    fraction: f64,
    rng: &mut StdRng,
) -> DQuat {
    // Every mode draws the same number of variates per tube, so changing the mode keeps the stream.
    let pick: f64 = rng.random();
    let u: f64 = rng.random();
    let azimuth = 2.0 * PI * rng.random::<f64>();
    let spin = 2.0 * PI * rng.random::<f64>();
    let flip = rng.random::<bool>();
    let vertical = || (1.0 - u * (1.0 - tolerance.cos())).clamp(-1.0, 1.0);
    let horizontal = || (2.0 * u - 1.0) * tolerance.sin();
    let random = || 2.0 * u - 1.0;
    let mut cos = match mode {
        OrientationMode::Random => random(),
        OrientationMode::Vertical => vertical(),
        OrientationMode::Horizontal => horizontal(),
        OrientationMode::MostlyVertical if pick < fraction => vertical(),
        OrientationMode::MostlyHorizontal if pick < fraction => horizontal(),
        OrientationMode::MostlyVertical | OrientationMode::MostlyHorizontal => random(),
    };
    if flip
        && matches!(
            mode,
            OrientationMode::Vertical | OrientationMode::MostlyVertical
        )
    {
        cos = -cos;
    }
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let axis = DVec3::new(sin * azimuth.cos(), sin * azimuth.sin(), cos);
    (DQuat::from_rotation_arc(DVec3::Z, axis) * DQuat::from_rotation_z(spin)).normalize()
}

/// Nodes of a cylindrical grid in a cell of radius `cell_radius` above z = `bottom`: layers spaced
/// `spacing`, each with a centre node and rings of radius k*spacing carrying as many nodes as keep
/// neighbours `spacing` apart (chord, not arc). A node holds a sphere of radius `reach` <= spacing/2
/// inside the cell with `gap` to spare. Returns the first `count` nodes, bottom layer first, or None when
/// a layer holds no node.
pub fn cylindrical_grid(
    count: usize,
    cell_radius: f64,
    bottom: f64,
    reach: f64,
    spacing: f64,
    gap: f64,
) -> Option<Vec<DVec3>> {
    let max_ring = cell_radius - reach - gap;
    if max_ring < 0.0 {
        return None;
    }
    let mut layer = vec![DVec3::ZERO];
    let mut k = 1;
    // Rings past the first `count` nodes would hold none of them.
    while k as f64 * spacing <= max_ring && layer.len() < count {
        let rho = k as f64 * spacing;
        let n = (PI / (spacing / (2.0 * rho)).min(1.0).asin()).floor() as usize;
        for j in 0..n {
            // Alternate the ring phase so that rings do not line up radially.
            let a = 2.0 * PI * (j as f64 + 0.5 * (k % 2) as f64) / n as f64;
            layer.push(DVec3::new(rho * a.cos(), rho * a.sin(), 0.0));
        }
        k += 1;
    }
    let z0 = bottom + reach + gap;
    Some(
        (0..count)
            .map(|i| layer[i % layer.len()] + DVec3::Z * (z0 + (i / layer.len()) as f64 * spacing))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn grid_nodes_are_spaced_and_inside() {
        let (r, reach, s, gap) = (0.08, 0.012, 0.025, 0.001);
        let nodes = cylindrical_grid(300, r, 0.0, reach, s, gap).unwrap();
        for (i, a) in nodes.iter().enumerate() {
            assert!(a.truncate().length() + reach <= r - gap + 1e-12);
            assert!(a.z - reach >= gap - 1e-12);
            for b in &nodes[..i] {
                assert!((*a - *b).length() >= s - 1e-12);
            }
        }
        assert!(cylindrical_grid(1, 0.01, 0.0, reach, s, gap).is_none());
    }

    #[test]
    fn modes_draw_the_intended_cosines() {
        let tol = 10f64.to_radians();
        let stats = |mode, fraction| {
            let mut rng = StdRng::seed_from_u64(7);
            let c: Vec<f64> = (0..20_000)
                .map(|_| {
                    (draw_orientation(mode, tol, fraction, &mut rng) * DVec3::Z)
                        .z
                        .abs()
                })
                .collect();
            let mean = c.iter().sum::<f64>() / c.len() as f64;
            let near_v =
                c.iter().filter(|&&x| x >= tol.cos() - 1e-12).count() as f64 / c.len() as f64;
            let near_h =
                c.iter().filter(|&&x| x <= tol.sin() + 1e-12).count() as f64 / c.len() as f64;
            (mean, near_v, near_h)
        };
        let (mean, _, _) = stats(OrientationMode::Random, 0.0);
        assert!((mean - 0.5).abs() < 0.01, "random: mean |cos| {mean}");
        let (_, v, _) = stats(OrientationMode::Vertical, 0.0);
        assert_eq!(v, 1.0);
        let (_, _, h) = stats(OrientationMode::Horizontal, 0.0);
        assert_eq!(h, 1.0);
        // Mostly vertical, 80 %: 0.8 + 0.2 (1 - cos tol) within the cap.
        let (_, v, _) = stats(OrientationMode::MostlyVertical, 0.8);
        let expect = 0.8 + 0.2 * (1.0 - tol.cos());
        assert!((v - expect).abs() < 0.01, "mostly vertical {v} vs {expect}");
        let (_, _, h) = stats(OrientationMode::MostlyHorizontal, 0.8);
        let expect = 0.8 + 0.2 * tol.sin();
        assert!(
            (h - expect).abs() < 0.01,
            "mostly horizontal {h} vs {expect}"
        );
    }
}
