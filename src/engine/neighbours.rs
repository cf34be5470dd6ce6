//! Body-pair neighbour list with a skin (Verlet list), rebuilt only when motion uses up the skin.

use super::bodies::BodyStore;
use super::state::NeighbourState;
use super::walls::Wall;
use crate::math::{DQuat, DVec3};
use rayon::prelude::*;
use std::collections::HashMap;

/// Bodies below this count are checked on one thread.
const PARALLEL_MIN: usize = 2048;

/// Candidate body pairs and the reference state they were built from.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// Body pairs (a < b, sorted) whose bounding spheres are within the skin.
    pub pairs: Vec<(u32, u32)>,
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
            let angle = 2.0 * dq.w.abs().min(1.0).acos();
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

    /// Updates the motion bounds and says whether the list must be rebuilt: two bodies may have closed
    /// the skin, or a body and a wall.
    pub fn needs_rebuild(
        &mut self,
        bodies: &BodyStore,
        vertex_reach: &[f64],
        walls: &[Wall],
        skin: f64,
    ) -> bool {
        let (body, wall) = self.update_motion(bodies, vertex_reach, walls);
        2.0 * body >= skin || body + wall >= skin
    }

    /// Adds the pair (a < b) if absent, keeping the list sorted; returns whether it was added.
    pub fn insert_pair(&mut self, a: u32, b: u32) -> bool {
        match self.pairs.binary_search(&(a, b)) {
            Ok(_) => false,
            Err(at) => {
                self.pairs.insert(at, (a, b));
                true
            }
        }
    }

    /// The list and its reference state, for an exact restore.
    pub fn snapshot(&self) -> NeighbourState {
        NeighbourState {
            pairs: self.pairs.clone(),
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
        let n = bodies as u32;
        if let Some(p) = s.pairs.iter().find(|&&(a, b)| !(a < b && b < n)) {
            return Err(format!("neighbours: pair {p:?} is not (a < b < {n})"));
        }
        if !s.pairs.windows(2).all(|w| w[0] < w[1]) {
            return Err("neighbours: pairs are not sorted and unique".into());
        }
        let finite = s.reference_position.iter().all(|p| p.is_finite())
            && s.reference_orientation.iter().all(|q| q.is_finite())
            && s.reference_wall_position.iter().all(|p| p.is_finite());
        if !finite {
            return Err("neighbours: a reference position or orientation is not finite".into());
        }
        self.pairs = s.pairs.clone();
        self.reference_position = s.reference_position.clone();
        self.reference_orientation = s.reference_orientation.clone();
        self.reference_wall_position = s.reference_wall_position.clone();
        self.motion.clear();
        self.motion.resize(bodies, 0.0);
        Ok(())
    }

    /// Heap bytes of the list and its reference state.
    pub fn memory_bytes(&self) -> usize {
        self.pairs.capacity() * std::mem::size_of::<(u32, u32)>()
            + self.motion.capacity() * std::mem::size_of::<f64>()
            + self.reference_position.capacity() * std::mem::size_of::<DVec3>()
            + self.reference_orientation.capacity() * std::mem::size_of::<DQuat>()
            + self.reference_wall_position.capacity() * std::mem::size_of::<DVec3>()
    }

    /// Rebuilds the pair list with a uniform grid on bounding spheres. `bounding` is the bounding radius
    /// of each shape; pairs accepted by `keep` are stored. Deterministic: the output is sorted.
    pub fn rebuild(
        &mut self,
        bodies: &BodyStore,
        bounding: &[f64],
        walls: &[Wall],
        skin: f64,
        keep: impl Fn(u32, u32) -> bool + Sync,
    ) {
        let n = bodies.len();
        self.reference_position = bodies.position.clone();
        self.motion.clear();
        self.motion.resize(n, 0.0);
        self.reference_orientation = bodies.orientation.clone();
        self.reference_wall_position = walls.iter().map(|w| w.position).collect();
        self.pairs.clear();
        if n < 2 {
            return;
        }
        let rmax = bounding.iter().copied().fold(0.0, f64::max);
        let cell = 2.0 * rmax + skin;
        let key = |p: DVec3| {
            let c = (p / cell).floor();
            (c.x as i64, c.y as i64, c.z as i64)
        };
        let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
        for i in 0..n {
            grid.entry(key(bodies.position[i]))
                .or_default()
                .push(i as u32);
        }
        let found: Vec<Vec<(u32, u32)>> = (0..n as u32)
            .into_par_iter()
            .with_min_len(256)
            .map(|i| {
                let pi = bodies.position[i as usize];
                let ri = bounding[bodies.shape[i as usize] as usize];
                let (cx, cy, cz) = key(pi);
                let mut mine = Vec::new();
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            let Some(list) = grid.get(&(cx + dx, cy + dy, cz + dz)) else {
                                continue;
                            };
                            for &j in list {
                                if j <= i {
                                    continue;
                                }
                                let rj = bounding[bodies.shape[j as usize] as usize];
                                let d = (bodies.position[j as usize] - pi).length();
                                if d < ri + rj + skin && keep(i, j) {
                                    mine.push((i, j));
                                }
                            }
                        }
                    }
                }
                mine.sort_unstable();
                mine
            })
            .collect();
        self.pairs = found.into_iter().flatten().collect();
    }
}
