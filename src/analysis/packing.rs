//! State variables of a packing of tubes observed from the engine: breakage ratio, void ratios,
//! coordination, fragments and axes.
//!
//! "Primarily broken" (the paper's section 6.1): a tube is primarily broken once its sectors no longer
//! form one piece, i.e. once its holding interfaces leave at least two fragments. A single crack opens
//! the ring but keeps its void enclosed; the second one frees a fragment and makes the void accessible.
//! For N_axial > 1 a tube split into two shorter rings also counts as broken.

use super::sieving::{arc_sectors, sieve_size};
use super::void_ratio::{breakage_ratio, enclosed_void, modified_void_ratio, void_ratio};
use crate::engine::Engine;
use crate::geometry::TubeGeometry;
use crate::math::{DQuat, DVec3};

/// How bodies map to tubes: tube t owns bodies t*n..(t+1)*n, listed axial-major as in
/// [`TubeGeometry::placements`].
#[derive(Clone, Debug)]
pub struct TubeLayout {
    /// Tube geometry.
    pub geom: TubeGeometry,
    /// Number of tubes.
    pub n_tubes: usize,
    /// Solid volume of one tube (sum of its sectors' volumes), m^3.
    pub solid_per_tube: f64,
    /// Void enclosed by one intact tube, m^3.
    pub void_per_tube: f64,
    /// The tube axis in a sector's body frame (the same for every sector).
    pub axis_in_body: DVec3,
}

impl TubeLayout {
    /// Layout of `n_tubes` tubes of `geom`; `body_to_reference` is the sector's body-to-reference rotation.
    pub fn new(
        geom: &TubeGeometry,
        n_tubes: usize,
        solid_per_tube: f64,
        body_to_reference: DQuat,
    ) -> Self {
        Self {
            geom: geom.clone(),
            n_tubes,
            solid_per_tube,
            void_per_tube: geom.model_enclosed_void_volume(),
            axis_in_body: body_to_reference.inverse() * DVec3::Z,
        }
    }

    /// Sectors per tube.
    pub fn sectors_per_tube(&self) -> usize {
        self.geom.n_circ * self.geom.n_axial
    }

    /// Tube-scale void ratio E0 = V_v^i / V_s^i of the model.
    pub fn tube_void_ratio(&self) -> f64 {
        self.void_per_tube / self.solid_per_tube
    }
}

/// State variables of the packing at one instant.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PackingState {
    /// Primarily broken tubes.
    pub primarily_broken: usize,
    /// b = primarily broken / all tubes.
    pub breakage_ratio: f64,
    /// e.
    pub void_ratio: f64,
    /// e*.
    pub modified_void_ratio: f64,
    /// Broken interfaces.
    pub broken_interfaces: usize,
    /// Holding interfaces / all interfaces.
    pub bonded_fraction: f64,
    /// Mean number of other tubes a tube touches (2 x touching tube pairs / tubes).
    pub coordination: f64,
    /// Fragments (connected groups of sectors).
    pub fragments: usize,
}

/// Measures the packing in a container of volume `total_volume` (m^3).
pub fn measure(engine: &Engine, layout: &TubeLayout, total_volume: f64) -> PackingState {
    let labels = engine.fragment_labels();
    let n = layout.sectors_per_tube();
    let primarily_broken = (0..layout.n_tubes)
        .filter(|t| {
            let l = &labels[t * n..(t + 1) * n];
            l.iter().any(|&x| x != l[0])
        })
        .count();
    let fragments = labels
        .iter()
        .enumerate()
        .filter(|&(i, &l)| i as u32 == l)
        .count();
    let b = breakage_ratio(primarily_broken, layout.n_tubes);
    let solid = layout.solid_per_tube * layout.n_tubes as f64;
    let vstar = enclosed_void(b, layout.n_tubes, layout.void_per_tube);
    let interfaces = engine.interfaces();
    let broken = interfaces.iter().filter(|i| !i.holds()).count();
    let mut touching: Vec<(u32, u32)> = engine
        .contacts()
        .iter()
        .filter(|c| c.overlap > 0.0)
        .map(|c| (c.a / n as u32, c.b / n as u32))
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    touching.sort_unstable();
    touching.dedup();
    PackingState {
        primarily_broken,
        breakage_ratio: b,
        void_ratio: void_ratio(total_volume, solid),
        modified_void_ratio: modified_void_ratio(total_volume, solid, vstar),
        broken_interfaces: broken,
        bonded_fraction: if interfaces.is_empty() {
            0.0
        } else {
            1.0 - broken as f64 / interfaces.len() as f64
        },
        coordination: 2.0 * touching.len() as f64 / layout.n_tubes as f64,
        fragments,
    }
}

/// Axes of the tubes that are still in one piece (mean of their sectors' axes).
pub fn intact_tube_axes(engine: &Engine, layout: &TubeLayout) -> Vec<DVec3> {
    let labels = engine.fragment_labels();
    let n = layout.sectors_per_tube();
    let q = &engine.bodies().orientation;
    (0..layout.n_tubes)
        .filter(|t| {
            labels[t * n..(t + 1) * n]
                .iter()
                .all(|&l| l == labels[t * n])
        })
        .map(|t| {
            (t * n..(t + 1) * n)
                .map(|i| q[i] * layout.axis_in_body)
                .sum::<DVec3>()
                .normalize()
        })
        .collect()
}

/// Every fragment as (sieve size m, mass kg).
pub fn fragment_sizes(engine: &Engine, layout: &TubeLayout) -> Vec<(f64, f64)> {
    let labels = engine.fragment_labels();
    let n = layout.sectors_per_tube();
    let mass = &engine.bodies().mass;
    let mut members: Vec<(u32, usize)> = labels.iter().enumerate().map(|(i, &l)| (l, i)).collect();
    members.sort_unstable();
    members
        .chunk_by(|a, b| a.0 == b.0)
        .map(|group| {
            let circ: Vec<usize> = group
                .iter()
                .map(|&(_, i)| (i % n) % layout.geom.n_circ)
                .collect();
            let k = arc_sectors(&circ, layout.geom.n_circ);
            let m: f64 = group.iter().map(|&(_, i)| mass[i]).sum();
            (sieve_size(&layout.geom, k), m)
        })
        .collect()
}
