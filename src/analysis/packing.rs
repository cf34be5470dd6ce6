//! State variables of a packing of tubes observed from the engine: breakage ratio, void ratios,
//! coordination, fragments and axes.
//!
//! "Primarily broken" (the paper's section 6.1): a tube is primarily broken once its sectors no longer
//! form one piece, i.e. once its holding interfaces leave at least two fragments. A single crack opens
//! the ring but keeps its void enclosed; the second one frees a fragment and makes the void accessible.
//! For N_axial > 1 a tube split into two shorter rings also counts as broken.
//!
//! The paper does not say which event makes the inside accessible, so a second definition is measured
//! beside it: a tube is *opened* once a whole generator of its wall is cracked, i.e. every interface
//! along one line between two neighbouring sector columns, through all N_axial slices, is broken. For one
//! ring of sectors (N_axial = 1) that is any broken interface; it is never later than "primarily broken"
//! for a ring, and can be later for N_axial > 1 (a tube cut into two rings is broken, not opened).

use super::sieving::{arc_sectors, sieve_size};
use super::void_ratio::{breakage_ratio, enclosed_void, modified_void_ratio, void_ratio};
use crate::engine::Engine;
use crate::engine::links::Interface;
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
    /// Opened tubes (a whole generator cracked: see the module).
    pub opened: usize,
    /// b of the opened definition: opened / all tubes.
    pub breakage_ratio_opened: f64,
    /// e.
    pub void_ratio: f64,
    /// e*.
    pub modified_void_ratio: f64,
    /// e* with b of the opened definition (V* = (1 - b_opened) sum V_v).
    pub modified_void_ratio_opened: f64,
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
    let opened = opened_tubes(interfaces, layout);
    let b_opened = breakage_ratio(opened, layout.n_tubes);
    let vstar_opened = enclosed_void(b_opened, layout.n_tubes, layout.void_per_tube);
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
        opened,
        breakage_ratio_opened: b_opened,
        void_ratio: void_ratio(total_volume, solid),
        modified_void_ratio: modified_void_ratio(total_volume, solid, vstar),
        modified_void_ratio_opened: modified_void_ratio(total_volume, solid, vstar_opened),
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

/// When each tube broke by either definition (see the module), from the times its interfaces broke.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct TubeBreaks {
    /// Simulated time at which its holding interfaces first left two fragments, s.
    pub fragmented_at: Option<f64>,
    /// Simulated time at which a whole generator of its wall was first cracked, s.
    pub opened_at: Option<f64>,
}

/// Every tube's [`TubeBreaks`], from the interfaces' `broken_at` times (bodies listed axial-major,
/// [`TubeLayout`]): a run's last state holds its whole breakage history.
pub fn tube_breaks(interfaces: &[Interface], layout: &TubeLayout) -> Vec<TubeBreaks> {
    let n = layout.sectors_per_tube();
    interfaces_by_tube(interfaces, layout)
        .iter()
        .enumerate()
        .map(|(t, own)| TubeBreaks {
            fragmented_at: fragmented_at(own, t * n, n),
            opened_at: opened_at(own, t * n, layout),
        })
        .collect()
}

/// Tubes opened so far (a whole generator cracked): what a row needs, without the fragmentation
/// times that [`tube_breaks`] also finds.
pub fn opened_tubes(interfaces: &[Interface], layout: &TubeLayout) -> usize {
    let n = layout.sectors_per_tube();
    interfaces_by_tube(interfaces, layout)
        .iter()
        .enumerate()
        .filter(|(t, own)| opened_at(own, t * n, layout).is_some())
        .count()
}

/// Each tube's own interfaces (both bodies in the tube).
fn interfaces_by_tube<'a>(
    interfaces: &'a [Interface],
    layout: &TubeLayout,
) -> Vec<Vec<&'a Interface>> {
    let n = layout.sectors_per_tube();
    let mut of_tube: Vec<Vec<&Interface>> = vec![Vec::new(); layout.n_tubes];
    for i in interfaces {
        let tube = i.a as usize / n;
        if i.b as usize / n == tube {
            of_tube[tube].push(i);
        }
    }
    of_tube
}

/// The first break time after which the tube's holding interfaces (bodies first..first + n) leave
/// it in two pieces or more.
fn fragmented_at(interfaces: &[&Interface], first: usize, n: usize) -> Option<f64> {
    let mut times: Vec<f64> = interfaces.iter().filter_map(|i| i.broken_at).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    times.into_iter().find(|&t| {
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut pieces = n;
        for i in interfaces
            .iter()
            .filter(|i| i.broken_at.is_none_or(|b| b > t))
        {
            let (a, b) = (
                root(&mut parent, i.a as usize - first),
                root(&mut parent, i.b as usize - first),
            );
            if a != b {
                parent[a] = b;
                pieces -= 1;
            }
        }
        pieces >= 2
    })
}

/// The earliest time at which every interface along one generator (between sector columns g and
/// g + 1, mod N_circ, through all N_axial slices) is broken; interfaces between axial neighbours cut
/// no generator.
fn opened_at(interfaces: &[&Interface], first: usize, layout: &TubeLayout) -> Option<f64> {
    let (n_circ, n_axial) = (layout.geom.n_circ, layout.geom.n_axial);
    // Per generator: how many of its interfaces broke, and when the last of them did.
    let mut cracked = vec![(0usize, f64::NEG_INFINITY); n_circ];
    for i in interfaces {
        let Some(at) = i.broken_at else { continue };
        let (a, b) = (i.a as usize - first, i.b as usize - first);
        if a / n_circ != b / n_circ {
            continue;
        }
        let (lo, hi) = ((a % n_circ).min(b % n_circ), (a % n_circ).max(b % n_circ));
        let generator = if hi - lo == 1 {
            lo
        } else if lo == 0 && hi == n_circ - 1 {
            hi
        } else {
            continue;
        };
        let g = &mut cracked[generator];
        *g = (g.0 + 1, g.1.max(at));
    }
    cracked
        .iter()
        .filter(|(count, _)| *count >= n_axial)
        .map(|&(_, last)| last)
        .min_by(f64::total_cmp)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tubes of 4 x 2 sectors, bodies axial-major (tube t, slice k, column j is body 8 t + 4 k + j),
    /// with every interface of a ring and between slices; `broken` gives (a, b, time) of those that broke.
    fn breaks(broken: &[(u32, u32, f64)]) -> Vec<TubeBreaks> {
        let geom = TubeGeometry {
            n_circ: 4,
            n_axial: 2,
            ..TubeGeometry::default()
        };
        let layout = TubeLayout::new(&geom, 2, 1.0, DQuat::IDENTITY);
        let mut interfaces = Vec::new();
        for t in 0..2u32 {
            for k in 0..2u32 {
                for j in 0..4u32 {
                    let body = 8 * t + 4 * k + j;
                    interfaces.push((body, 8 * t + 4 * k + (j + 1) % 4));
                    if k == 0 {
                        interfaces.push((body, body + 4));
                    }
                }
            }
        }
        let interfaces: Vec<Interface> = interfaces
            .into_iter()
            .map(|(a, b)| Interface {
                a,
                b,
                broken_at: broken
                    .iter()
                    .find(|&&(x, y, _)| (x, y) == (a, b) || (y, x) == (a, b))
                    .map(|&(_, _, t)| t),
            })
            .collect();
        tube_breaks(&interfaces, &layout)
    }

    #[test]
    fn a_tube_is_opened_once_one_generator_is_cracked_through_every_slice() {
        let opened = |b: &[(u32, u32, f64)]| -> Vec<Option<f64>> {
            breaks(b).iter().map(|t| t.opened_at).collect()
        };
        assert_eq!(opened(&[]), [None, None]);
        // Columns 1 | 2 in slice 0 only: the crack stops half-way along the tube.
        assert_eq!(opened(&[(1, 2, 1.0)]), [None, None]);
        // ... and in slice 1 later: the generator is open when its last interface breaks.
        assert_eq!(opened(&[(1, 2, 1.0), (5, 6, 3.0)]), [Some(3.0), None]);
        // Two half cracks on different generators open nothing.
        assert_eq!(opened(&[(1, 2, 1.0), (6, 7, 2.0)]), [None, None]);
        // The generator between the last column and the first, in the second tube; the earlier of two.
        assert_eq!(
            opened(&[(11, 8, 1.0), (15, 12, 5.0), (9, 10, 2.0), (13, 14, 4.0)]),
            [None, Some(4.0)]
        );
        // Axial interfaces cut the tube into rings, not along a generator.
        assert_eq!(
            opened(&[(0, 4, 1.0), (1, 5, 1.0), (2, 6, 1.0), (3, 7, 1.0)]),
            [None, None]
        );
    }

    #[test]
    fn a_tube_is_fragmented_once_its_holding_interfaces_leave_two_pieces() {
        let fragmented = |b: &[(u32, u32, f64)]| -> Vec<Option<f64>> {
            breaks(b).iter().map(|t| t.fragmented_at).collect()
        };
        // One open generator through the whole tube leaves it in one piece.
        assert_eq!(fragmented(&[(1, 2, 1.0), (5, 6, 2.0)]), [None, None]);
        // A second one frees a strip of two columns at the time of its last break.
        assert_eq!(
            fragmented(&[(1, 2, 1.0), (5, 6, 2.0), (3, 0, 3.0), (7, 4, 6.0)]),
            [Some(6.0), None]
        );
        // Cut into two rings: every axial interface broken.
        assert_eq!(
            fragmented(&[(8, 12, 1.0), (9, 13, 2.0), (10, 14, 3.0), (11, 15, 4.0)]),
            [None, Some(4.0)]
        );
        // A broken ring interface with a whole tube around it keeps one piece.
        assert_eq!(fragmented(&[(0, 1, 1.0)]), [None, None]);
    }
}
