//! Body-pair neighbour list with a skin (Verlet list), rebuilt only when motion uses up the skin.

use super::bodies::BodyStore;
use super::state::NeighbourState;
use crate::math::{DQuat, DVec3};
use crate::model::walls::Wall;
use rayon::prelude::*;
use std::collections::HashMap;

/// Bodies below this count are checked on one thread.
const PARALLEL_MIN: usize = 2048;

/// A refresh takes every body whose motion bound reached this fraction of the skin, so that the bodies
/// about to need one come along (refreshes are batched).
const REFRESH_FRACTION: f64 = 0.25;

/// Above this fraction of the bodies, a refresh rebuilds the whole list (cheaper than picking pairs).
const FULL_REBUILD_FRACTION: f64 = 0.125;

/// What the motion since the last build asks of the lists.
#[derive(Clone, Debug, PartialEq)]
pub enum Refresh {
    /// Every listed pair is still valid.
    None,
    /// Rebuild every list (first build, or many bodies to refresh).
    Full,
    /// Refresh the pairs of `bodies` (sorted, maybe none), whose motion used up their share of the
    /// skin, and with `walls` (a wall moved by half the skin) list every body's wall contacts again
    /// from the walls' current positions: body pairs do not depend on the walls.
    Partial {
        /// The bodies whose pairs are refreshed.
        bodies: Vec<u32>,
        /// Whether the wall contacts are listed again.
        walls: bool,
    },
}

/// A body pair found by a refresh, with the motion bound its bodies had since their references then
/// (the other body's, as the refreshed body starts again from 0): the feature pairs are listed with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefreshedPair {
    /// First body (a < b).
    pub a: u32,
    /// Second body.
    pub b: u32,
    /// Motion bound since the references, m.
    pub moved: f64,
}

/// The reference state of the lists: per body the pose its pairs were listed from, per wall its
/// position, and the motion bounds since then. The body pairs themselves are the sub-contact list's
/// blocks (see [`super::contact_list::ContactList`]).
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// Per body, the bound on the motion of its core points since the build (updated every step).
    pub motion: Vec<f64>,
    reference_position: Vec<DVec3>,
    reference_orientation: Vec<DQuat>,
    reference_wall_position: Vec<DVec3>,
}

impl NeighbourList {
    /// Updates [`NeighbourList::motion`], the bound on how far any core point of each body moved since
    /// the last build (|dx| + R theta, with theta the rotation angle and R the body's largest vertex
    /// distance from its centre of mass), and returns (largest body bound, largest wall displacement).
    pub fn update_motion(
        &mut self,
        bodies: &BodyStore,
        vertex_reach: &[f64],
        walls: &[Wall],
    ) -> (f64, f64) {
        if self.reference_position.len() != bodies.len() {
            self.motion.clear();
            self.motion.resize(bodies.len(), f64::INFINITY);
            return (f64::INFINITY, f64::INFINITY);
        }
        let (reference_position, reference_orientation) =
            (&self.reference_position, &self.reference_orientation);
        let bound = |(i, m): (usize, &mut f64)| {
            let dx = (bodies.position[i] - reference_position[i]).length();
            let dq = reference_orientation[i].inverse() * bodies.orientation[i];
            // atan2 of the vector part: 2 acos(w) loses every rotation below ~2e-8 rad (w rounds to
            // 1), which at the vertex reach is a motion of 1e-10 m, far above the gaps' margin.
            let angle = 2.0 * DVec3::new(dq.x, dq.y, dq.z).length().atan2(dq.w.abs());
            *m = dx + vertex_reach[bodies.shape[i] as usize] * angle;
        };
        if bodies.len() < PARALLEL_MIN {
            self.motion.iter_mut().enumerate().for_each(bound);
        } else {
            self.motion
                .par_iter_mut()
                .enumerate()
                .with_min_len(512)
                .for_each(bound);
        }
        // A maximum does not depend on the order of evaluation.
        let body = self.motion.iter().copied().fold(0.0, f64::max);
        let wall = walls
            .iter()
            .zip(&self.reference_wall_position)
            .map(|(w, p)| (w.position - *p).length())
            .fold(0.0, f64::max);
        (body, wall)
    }

    /// Updates the motion bounds and says what must be refreshed. Every body has its own reference
    /// pose, so a listed pair stays valid while the motion bounds of its two bodies sum to less than the
    /// skin, and a body and a wall while the body's bound plus the wall's displacement does: the lists
    /// hold while every body moved less than half the skin and the walls less than half the skin. When a
    /// body reaches half the skin only the pairs of the bodies past [`REFRESH_FRACTION`] of it are
    /// refreshed (too many bodies rebuild everything); a wall past half the skin has the wall contacts
    /// listed again.
    pub fn plan(
        &mut self,
        bodies: &BodyStore,
        vertex_reach: &[f64],
        walls: &[Wall],
        skin: f64,
    ) -> Refresh {
        let (body, wall) = self.update_motion(bodies, vertex_reach, walls);
        if !body.is_finite() {
            return Refresh::Full;
        }
        let walls = 2.0 * wall >= skin;
        if 2.0 * body < skin {
            return if walls {
                Refresh::Partial {
                    bodies: Vec::new(),
                    walls,
                }
            } else {
                Refresh::None
            };
        }
        let moved: Vec<u32> = (0..self.motion.len() as u32)
            .filter(|&i| self.motion[i as usize] >= REFRESH_FRACTION * skin)
            .collect();
        if moved.len() as f64 > FULL_REBUILD_FRACTION * self.motion.len() as f64 {
            Refresh::Full
        } else {
            Refresh::Partial {
                bodies: moved,
                walls,
            }
        }
    }

    /// Takes the walls' current positions as their references (after their contacts were listed again).
    pub fn reset_wall_references(&mut self, walls: &[Wall]) {
        self.reference_wall_position = walls.iter().map(|w| w.position).collect();
    }

    /// Largest displacement of a wall since its contacts were listed, m.
    pub fn wall_motion(&self, walls: &[Wall]) -> f64 {
        walls
            .iter()
            .zip(&self.reference_wall_position)
            .map(|(w, p)| (w.position - *p).length())
            .fold(0.0, f64::max)
    }

    /// The pairs the bodies `refreshed` (sorted; `in_set` flags them) now have (a pair with a body
    /// outside the set needs its bounding spheres within the skin plus that body's motion bound, since
    /// that body keeps its reference), sorted, with the motion bound each is listed with; resets the
    /// references of those bodies. Deterministic.
    pub fn refresh_bodies(
        &mut self,
        bodies: &BodyStore,
        bounding: &[f64],
        skin: f64,
        refreshed: &[u32],
        in_set: &[bool],
        keep: impl Fn(u32, u32) -> bool + Sync,
    ) -> Vec<RefreshedPair> {
        let motion = &self.motion;
        let moved_of = |j: u32| {
            if in_set[j as usize] {
                0.0
            } else {
                motion[j as usize]
            }
        };
        let rmax = bounding.iter().copied().fold(0.0, f64::max);
        // Bodies outside the set moved less than REFRESH_FRACTION of the skin.
        let grid = Grid::of(bodies, 2.0 * rmax + skin * (1.0 + REFRESH_FRACTION));
        let found: Vec<Vec<RefreshedPair>> = refreshed
            .par_iter()
            .with_min_len(64)
            .map(|&i| {
                let pi = bodies.position[i as usize];
                let ri = bounding[bodies.shape[i as usize] as usize];
                let mut mine = Vec::new();
                grid.for_each_near(pi, |j| {
                    // A pair of two refreshed bodies is found once, from its first body.
                    if j == i || (in_set[j as usize] && j < i) {
                        return;
                    }
                    let rj = bounding[bodies.shape[j as usize] as usize];
                    let moved = moved_of(j);
                    let d = (bodies.position[j as usize] - pi).length();
                    let (a, b) = (i.min(j), i.max(j));
                    if d < ri + rj + skin + moved && keep(a, b) {
                        mine.push(RefreshedPair { a, b, moved });
                    }
                });
                mine
            })
            .collect();
        let mut fresh: Vec<RefreshedPair> = found.into_iter().flatten().collect();
        fresh.sort_unstable_by_key(|p| (p.a, p.b));
        for &i in refreshed {
            let i = i as usize;
            self.reference_position[i] = bodies.position[i];
            self.reference_orientation[i] = bodies.orientation[i];
            self.motion[i] = 0.0;
        }
        fresh
    }

    /// The list and its reference state, for an exact restore.
    pub fn snapshot(&self) -> NeighbourState {
        NeighbourState {
            earlier_pairs: serde::de::IgnoredAny,
            reference_position: self.reference_position.clone(),
            reference_orientation: self.reference_orientation.clone(),
            reference_wall_position: self.reference_wall_position.clone(),
        }
    }

    /// Puts back a list taken by [`Self::snapshot`] from an engine of `bodies` bodies and `walls` walls;
    /// an error says what does not fit. The motion bounds are recomputed at the next step.
    pub fn restore(
        &mut self,
        s: &NeighbourState,
        bodies: usize,
        walls: usize,
    ) -> Result<(), String> {
        if s.reference_position.len() != bodies || s.reference_orientation.len() != bodies {
            return Err(format!(
                "neighbours: {} reference positions and {} orientations for {bodies} bodies",
                s.reference_position.len(),
                s.reference_orientation.len()
            ));
        }
        if s.reference_wall_position.len() != walls {
            return Err(format!(
                "neighbours: {} reference wall positions for {walls} walls",
                s.reference_wall_position.len()
            ));
        }
        let finite = s.reference_position.iter().all(|p| p.is_finite())
            && s.reference_orientation.iter().all(|q| q.is_finite())
            && s.reference_wall_position.iter().all(|p| p.is_finite());
        if !finite {
            return Err("neighbours: a reference position or orientation is not finite".into());
        }
        self.reference_position = s.reference_position.clone();
        self.reference_orientation = s.reference_orientation.clone();
        self.reference_wall_position = s.reference_wall_position.clone();
        self.motion.clear();
        self.motion.resize(bodies, 0.0);
        Ok(())
    }

    /// Heap bytes of the list and its reference state.
    pub fn memory_bytes(&self) -> usize {
        self.motion.capacity() * std::mem::size_of::<f64>()
            + self.reference_position.capacity() * std::mem::size_of::<DVec3>()
            + self.reference_orientation.capacity() * std::mem::size_of::<DQuat>()
            + self.reference_wall_position.capacity() * std::mem::size_of::<DVec3>()
    }

    /// Takes every body's and wall's current pose as its reference and returns the body pairs whose
    /// bounding spheres are within the skin (a uniform grid on bounding spheres; `bounding` is the
    /// bounding radius of each shape) and which `keep` accepts. Deterministic: the output is sorted.
    pub fn rebuild(
        &mut self,
        bodies: &BodyStore,
        bounding: &[f64],
        walls: &[Wall],
        skin: f64,
        keep: impl Fn(u32, u32) -> bool + Sync,
    ) -> Vec<(u32, u32)> {
        let n = bodies.len();
        self.reference_position = bodies.position.clone();
        self.motion.clear();
        self.motion.resize(n, 0.0);
        self.reference_orientation = bodies.orientation.clone();
        self.reset_wall_references(walls);
        if n < 2 {
            return Vec::new();
        }
        let rmax = bounding.iter().copied().fold(0.0, f64::max);
        let grid = Grid::of(bodies, 2.0 * rmax + skin);
        let found: Vec<Vec<(u32, u32)>> = (0..n as u32)
            .into_par_iter()
            .with_min_len(256)
            .map(|i| {
                let pi = bodies.position[i as usize];
                let ri = bounding[bodies.shape[i as usize] as usize];
                let mut mine = Vec::new();
                grid.for_each_near(pi, |j| {
                    if j <= i {
                        return;
                    }
                    let rj = bounding[bodies.shape[j as usize] as usize];
                    let d = (bodies.position[j as usize] - pi).length();
                    if d < ri + rj + skin && keep(i, j) {
                        mine.push((i, j));
                    }
                });
                mine.sort_unstable();
                mine
            })
            .collect();
        found.into_iter().flatten().collect()
    }
}

/// A uniform grid of body centres: any two centres closer than the cell size are in neighbouring cells.
struct Grid {
    cell: f64,
    cells: HashMap<(i64, i64, i64), Vec<u32>>,
}

impl Grid {
    fn of(bodies: &BodyStore, cell: f64) -> Self {
        let mut grid = Self {
            cell,
            cells: HashMap::new(),
        };
        for (i, &p) in bodies.position.iter().enumerate() {
            grid.cells.entry(grid.key(p)).or_default().push(i as u32);
        }
        grid
    }

    fn key(&self, p: DVec3) -> (i64, i64, i64) {
        let c = (p / self.cell).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    }

    /// Calls `f` with every body in the 27 cells around `p`, cell by cell in a fixed order, each cell's
    /// bodies in increasing index.
    fn for_each_near(&self, p: DVec3, mut f: impl FnMut(u32)) {
        let (cx, cy, cz) = self.key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.cells.get(&(cx + dx, cy + dy, cz + dz)) {
                        list.iter().copied().for_each(&mut f);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// After refreshes of a few bodies that moved (their pairs dropped and the refreshed ones added, as
    /// the contact list does), the pairs are unique, hold every pair a fresh build finds, and none
    /// farther apart than the moves allow.
    #[test]
    fn refreshed_pair_list_is_sorted_and_holds_every_pair_a_fresh_build_finds() {
        let mut rng = StdRng::seed_from_u64(3);
        let mut bodies = BodyStore::default();
        for k in 0..600 {
            let p = DVec3::new(
                rng.random_range(0.0..0.1),
                rng.random_range(0.0..0.1),
                rng.random_range(0.0..0.1),
            );
            bodies.push(
                p,
                DQuat::IDENTITY,
                DVec3::ZERO,
                DVec3::ZERO,
                1.0,
                DVec3::ONE,
                0,
                k,
            );
        }
        let (bounding, skin) = ([0.006], 0.002);
        let keep = |a: u32, b: u32| !(a + b).is_multiple_of(7);
        let mut list = NeighbourList::default();
        let mut pairs = list.rebuild(&bodies, &bounding, &[], skin, keep);
        for round in 0..20 {
            let moved: Vec<u32> = (0..bodies.len() as u32)
                .filter(|i| (i * 31 + round) % 17 == 0)
                .collect();
            let mut in_set = vec![false; bodies.len()];
            for &i in &moved {
                in_set[i as usize] = true;
                let dir = DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                bodies.position[i as usize] += dir.normalize_or(DVec3::X) * 0.4 * skin;
            }
            list.update_motion(&bodies, &[0.0], &[]);
            let refreshed = list.refresh_bodies(&bodies, &bounding, skin, &moved, &in_set, keep);
            assert!(
                refreshed
                    .windows(2)
                    .all(|w| (w[0].a, w[0].b) < (w[1].a, w[1].b)),
                "round {round}: refreshed pairs not sorted and unique"
            );
            pairs.retain(|&(a, b)| !in_set[a as usize] && !in_set[b as usize]);
            pairs.extend(refreshed.iter().map(|p| (p.a, p.b)));
            pairs.sort_unstable();
            assert!(
                pairs.windows(2).all(|w| w[0] < w[1]),
                "round {round}: a pair listed twice"
            );
            // Every pair within the skin is listed; every listed pair is within the skin plus the
            // motion its bodies may have made since their references.
            let fresh = NeighbourList::default().rebuild(&bodies, &bounding, &[], skin, keep);
            for p in &fresh {
                assert!(
                    pairs.binary_search(p).is_ok(),
                    "round {round}: {p:?} missing"
                );
            }
            for &(a, b) in &pairs {
                let d = (bodies.position[a as usize] - bodies.position[b as usize]).length();
                assert!(
                    d < 2.0 * bounding[0] + 3.0 * skin,
                    "round {round}: ({a}, {b}) at {d}"
                );
            }
        }
    }
}
