//! The DEM engine: owns the state and advances it one explicit step at a time.

use super::bodies::BodyStore;
use super::contact_list::{ContactList, StepArrays};
use super::contacts::{
    HotPair, MAX_FEATURES, SubContact, SubContactKey, TouchRecord, detect_pair_since,
};
use super::counters::Counters;
use super::gather::{Environment, Incidence};
use super::integrator;
use super::kinematics::Kinematics;
use super::links::{Interface, Link};
use super::neighbours::{NeighbourList, Refresh, RefreshedPair};
use super::params::{EngineParams, TimeStep};
use super::state::{BodyState, EngineState, LinkState, WallState};
use super::timestep::critical_time_step;
use super::wall_contacts::{WallContact, WallContactKey};
use crate::geometry::SpheroPolyhedron;
use crate::math::DVec3;
use crate::model::walls::Wall;
use crate::scene::{Scene, SceneInterface};
use rayon::prelude::*;
use std::time::Instant;

/// Interactions below this count are evaluated on one thread.
const PARALLEL_MIN: usize = 1024;

/// Per sub-contact items zipped for the force loop: ((hot part, record), (touching flag, touch record)).
type PairItem<'a> = (
    (&'a mut HotPair, &'a mut SubContact),
    (&'a mut bool, &'a mut TouchRecord),
);

/// Why an engine cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The explicit time step is above the critical estimate.
    #[error(
        "engine.dt = {dt:e} s is above the critical time step {critical:.3e} s (vertex stiffness {k_max:.3e} N/m, smallest body {m_min:.3e} kg); use dt <= {critical:.3e} or dt = \"auto\""
    )]
    TimeStepTooLarge {
        /// Requested step.
        dt: f64,
        /// Critical estimate.
        critical: f64,
        /// Stiffness one vertex may carry.
        k_max: f64,
        /// Smallest body mass.
        m_min: f64,
    },
    /// A parameter is out of range.
    #[error("{0}")]
    Invalid(String),
}

/// The DEM engine. See [`Engine::step`] for the stages of one step.
pub struct Engine {
    params: EngineParams,
    dt: f64,
    critical_dt: f64,
    time: f64,
    shapes: Vec<SpheroPolyhedron>,
    bounding_radius: Vec<f64>,
    vertex_reach: Vec<f64>,
    bodies: BodyStore,
    vertex_start: Vec<u32>,
    vertex_owner: Vec<u32>,
    world_vertices: Vec<DVec3>,
    walls: Vec<Wall>,
    interfaces: Vec<Interface>,
    links: Vec<Link>,
    glued_pairs: Vec<(u32, u32)>,
    neighbours: NeighbourList,
    /// The sector-sector feature pairs, with what the force loop and the reduction read of them.
    contacts: ContactList,
    wall_contacts: Vec<WallContact>,
    /// Per body, its links and wall contacts (the reduction's table).
    incidence: Incidence,
    rebuild_requested: bool,
    broken_last_step: Vec<u32>,
    counters: Counters,
}

impl Engine {
    /// Takes over a scene. Computes the critical step, checks or picks dt, finds the initial contacts and
    /// evaluates the initial forces.
    ///
    /// The parameters are the config's, validated there (`config::EngineConfig`); a value out of range
    /// here is a bug of the caller and panics. What only the scene can tell (a shape with too many
    /// features, a force-driven wall without mass, a fixed dt above the sample's critical step) is an
    /// error.
    pub fn new(scene: Scene, params: EngineParams) -> Result<Self, EngineError> {
        assert_params_in_range(&params);
        check_scene(&scene)?;
        let bodies = body_store(&scene);
        let (dt, critical_dt) = time_step(&scene, &params)?;
        let (vertex_start, vertex_owner) = vertex_index(&bodies, &scene.shapes);
        let (interfaces, links) = build_links(&scene.interfaces);
        let mut engine = Self {
            dt,
            critical_dt,
            time: 0.0,
            bounding_radius: scene.shapes.iter().map(|s| s.bounding_radius()).collect(),
            vertex_reach: scene
                .shapes
                .iter()
                .map(|s| s.bounding_radius() - s.radius)
                .collect(),
            shapes: scene.shapes,
            world_vertices: vec![DVec3::ZERO; vertex_owner.len()],
            vertex_start,
            vertex_owner,
            bodies,
            walls: scene.walls,
            glued_pairs: Vec::new(),
            interfaces,
            links,
            neighbours: NeighbourList::default(),
            contacts: ContactList::default(),
            wall_contacts: Vec::new(),
            incidence: Incidence::default(),
            rebuild_requested: true,
            broken_last_step: Vec::new(),
            counters: Counters::default(),
            params,
        };
        engine.refresh_glued_pairs();
        engine.refresh_world_vertices();
        engine.update_neighbours();
        // Initial forces with a zero tangential increment: no time has passed yet.
        engine.compute_forces(0.0);
        Ok(engine)
    }

    /// One velocity-Verlet step, in the order the physics needs:
    /// 1. half kick and drift of bodies and walls;
    /// 2. world vertices, and neighbour/sub-contact lists when motion has used up the skin;
    /// 3. forces: reset (plus gravity), links, contacts, walls, scatter, Cundall damping;
    /// 4. second half kick;
    /// 5. interfaces with a yielded link break (they acted fully during this step).
    pub fn step(&mut self) {
        self.kick_and_drift();
        self.refresh_world_vertices();
        self.update_neighbours();
        self.compute_forces(self.dt);
        self.final_kick();
        self.break_yielded_interfaces();
        self.time += self.dt;
        self.counters.steps += 1;
    }

    fn kick_and_drift(&mut self) {
        let t0 = Instant::now();
        integrator::half_kick(&mut self.bodies, self.dt);
        integrator::drift(&mut self.bodies, self.dt);
        for w in &mut self.walls {
            w.kick_drift(self.dt);
        }
        self.counters.integration += t0.elapsed();
    }

    fn final_kick(&mut self) {
        let t0 = Instant::now();
        integrator::closing_half_kick(&mut self.bodies, self.dt);
        for w in &mut self.walls {
            w.half_kick(self.dt);
        }
        self.counters.integration += t0.elapsed();
    }

    /// World positions of every vertex, body by body: each body's pose is read once for its vertices
    /// (the vertices of one body are contiguous), in chunks of vertices for the threads.
    fn refresh_world_vertices(&mut self) {
        const CHUNK: usize = 4096;
        let t0 = Instant::now();
        let (b, shapes, start) = (&self.bodies, &self.shapes, &self.vertex_start);
        let owner = &self.vertex_owner;
        let fill = |(c, out): (usize, &mut [DVec3])| {
            let (from, to) = (c * CHUNK, c * CHUNK + out.len());
            let mut k = from;
            while k < to {
                let i = owner[k] as usize;
                let (p, q) = (b.position[i], b.orientation[i]);
                let first = start[i] as usize;
                let local = &shapes[b.shape[i] as usize].vertices;
                let end = (first + local.len()).min(to);
                for (w, v) in out[k - from..end - from]
                    .iter_mut()
                    .zip(&local[k - first..])
                {
                    *w = p + q * *v;
                }
                k = end;
            }
        };
        if self.world_vertices.len() < 8 * PARALLEL_MIN {
            self.world_vertices
                .chunks_mut(CHUNK)
                .enumerate()
                .for_each(fill);
        } else {
            self.world_vertices
                .par_chunks_mut(CHUNK)
                .enumerate()
                .for_each(fill);
        }
        self.counters.integration += t0.elapsed();
    }

    /// Keeps the lists valid: when motion could have closed the skin, refreshes the pairs of the bodies
    /// that moved, or the wall contacts when a wall moved (or rebuilds every list: first build, many
    /// bodies moved, or a rebuild requested after restoring a sample), carrying the tangential history
    /// of surviving feature pairs over. Broken interfaces do not need either (see
    /// `break_yielded_interfaces`).
    fn update_neighbours(&mut self) {
        let skin = self.params.skin;
        let t0 = Instant::now();
        let plan = if self.rebuild_requested {
            Refresh::Full
        } else {
            self.neighbours
                .plan(&self.bodies, &self.vertex_reach, &self.walls, skin)
        };
        self.counters.neighbour_check += t0.elapsed();
        let t0 = Instant::now();
        match plan {
            Refresh::None => return,
            Refresh::Full => {
                self.rebuild_lists();
                self.counters.rebuilds += 1;
            }
            Refresh::Partial { bodies, walls } => {
                if !bodies.is_empty() {
                    self.refresh_lists_of(&bodies);
                    self.counters.partial_rebuilds += 1;
                    self.counters.refreshed_bodies += bodies.len() as u64;
                }
                // After the bodies' refresh, which lists their wall contacts against the walls'
                // references: those are moved to the walls' current positions now.
                if walls {
                    self.relist_wall_contacts();
                    self.counters.wall_refreshes += 1;
                }
            }
        }
        self.refresh_incidence();
        self.rebuild_requested = false;
        self.counters.rebuild += t0.elapsed();
    }

    /// Rebuilds the body-pair list, every feature pair and every wall contact.
    fn rebuild_lists(&mut self) {
        let skin = self.params.skin;
        // The old list's history is kept compactly and the list freed before the new one is made: with
        // every interface broken the list holds ~40 pairs per body, and two copies would double the peak.
        let live: Vec<&SubContact> = self.contacts.live().collect();
        let history = history_of(&live, |c| c.key(), |c| c.tangential);
        drop(live);
        self.contacts = ContactList::default();
        let glued = &self.glued_pairs;
        let pairs: Vec<RefreshedPair> = self
            .neighbours
            .rebuild(
                &self.bodies,
                &self.bounding_radius,
                &self.walls,
                skin,
                |a, b| glued.binary_search(&(a, b)).is_err(),
            )
            .into_iter()
            .map(|(a, b)| RefreshedPair { a, b, moved: 0.0 })
            .collect();
        let fresh = self.detect_feature_pairs(&pairs, &history);
        drop(history);
        self.contacts.replace(self.bodies.len(), fresh);
        let wall_history = history_of(&self.wall_contacts, WallContact::key, |c| c.tangential);
        let everyone: Vec<u32> = (0..self.bodies.len() as u32).collect();
        self.wall_contacts = self.detect_wall_contacts(&everyone, |_| 0.0, &wall_history);
    }

    /// Lists every body's wall contacts again from the walls' current positions, which become their
    /// references. A body keeps its own reference, so its contacts are listed within the skin plus
    /// the motion it made since then: the list then holds while its motion bound and the walls'
    /// displacements stay below half the skin each, as after a full build.
    fn relist_wall_contacts(&mut self) {
        let wall_history = history_of(&self.wall_contacts, WallContact::key, |c| c.tangential);
        let everyone: Vec<u32> = (0..self.bodies.len() as u32).collect();
        let motion = &self.neighbours.motion;
        self.wall_contacts =
            self.detect_wall_contacts(&everyone, |i| motion[i as usize], &wall_history);
        self.neighbours.reset_wall_references(&self.walls);
    }

    /// Refreshes the pairs and wall contacts of the bodies `moved` (sorted), whose references restart
    /// from their current poses; the other bodies' lists stay as they are.
    fn refresh_lists_of(&mut self, moved: &[u32]) {
        let mut in_set = vec![false; self.bodies.len()];
        for &i in moved {
            in_set[i as usize] = true;
        }
        let history = self.contacts.retire_bodies(moved);
        let glued = &self.glued_pairs;
        let pairs = self.neighbours.refresh_bodies(
            &self.bodies,
            &self.bounding_radius,
            self.params.skin,
            moved,
            &in_set,
            |a, b| glued.binary_search(&(a, b)).is_err(),
        );
        let fresh = self.detect_feature_pairs(&pairs, &history);
        self.contacts.append(&fresh);
        self.contacts.squeeze_if_sparse();
        // The walls keep their references: a refreshed body's wall contacts are listed within the skin
        // plus the walls' displacement since then.
        let wall_motion = self.neighbours.wall_motion(&self.walls);
        let wall_history = history_of(
            &self
                .wall_contacts
                .iter()
                .filter(|c| in_set[c.body as usize])
                .copied()
                .collect::<Vec<_>>(),
            WallContact::key,
            |c| c.tangential,
        );
        self.wall_contacts.retain(|c| !in_set[c.body as usize]);
        let fresh_walls = self.detect_wall_contacts(moved, |_| wall_motion, &wall_history);
        self.wall_contacts.extend_from_slice(&fresh_walls);
        // The list stays in key order (as a rebuild makes it), so that a wall sums its contacts' forces
        // in the same order however the list was refreshed (the fresh run is merged in: a stable sort).
        self.wall_contacts.sort_by_key(WallContact::key);
    }

    /// The bodies' kinematics for the geometry kernels (positions, velocities, world vertices).
    fn kinematics(&self) -> Kinematics<'_> {
        Kinematics::of(
            &self.bodies,
            &self.shapes,
            &self.vertex_start,
            &self.world_vertices,
        )
    }

    /// The feature pairs of body pairs listed with motion bounds `moved` (see [`detect_pair_since`]), in
    /// the order of `pairs`, with the tangential history of `history`.
    fn detect_feature_pairs(
        &self,
        pairs: &[RefreshedPair],
        history: &[(SubContactKey, DVec3)],
    ) -> Vec<SubContact> {
        let skin = self.params.skin;
        let k = self.kinematics();
        let law = &self.params.sector_contact;
        let mass = &self.bodies.mass;
        let found: Vec<Vec<SubContact>> = pairs
            .par_iter()
            .with_min_len(64)
            .map(|p| {
                let (ma, mb) = (mass[p.a as usize], mass[p.b as usize]);
                let mut out = Vec::new();
                let viscosity = law.viscosity(ma * mb / (ma + mb));
                detect_kept_pairs(&k, p.a, p.b, skin, p.moved, viscosity, &mut out);
                out
            })
            .collect();
        let mut fresh: Vec<SubContact> = Vec::with_capacity(found.iter().map(Vec::len).sum());
        for part in found {
            fresh.extend_from_slice(&part);
        }
        carry_history(history, &mut fresh, SubContact::key, |c, t| {
            c.tangential = t
        });
        // A pair apart at the build is open in its first evaluation, which forgets its history.
        for c in fresh.iter_mut().filter(|c| c.gap > 0.0) {
            c.tangential = DVec3::ZERO;
        }
        fresh
    }

    /// The wall contacts of `bodies`: every vertex sphere of body i within the skin plus `margin(i)` of a
    /// wall, wall by wall, with the tangential history of `history`.
    fn detect_wall_contacts(
        &self,
        bodies: &[u32],
        margin: impl Fn(u32) -> f64,
        history: &[(WallContactKey, DVec3)],
    ) -> Vec<WallContact> {
        let k = self.kinematics();
        let law = &self.params.wall_contact;
        let mut fresh = Vec::new();
        for (w, wall) in self.walls.iter().enumerate() {
            for &i in bodies {
                let cutoff = self.params.skin + margin(i);
                let shape = &self.shapes[self.bodies.shape[i as usize] as usize];
                let reach = self.bounding_radius[self.bodies.shape[i as usize] as usize];
                if wall.signed_distance(self.bodies.position[i as usize]) - reach >= cutoff {
                    continue;
                }
                for v in 0..shape.vertices.len() as u16 {
                    if wall.signed_distance(k.vertex(i, v)) - shape.radius < cutoff {
                        let visc = law.viscosity(self.bodies.mass[i as usize]);
                        fresh.push(WallContact::new(w as u32, i, v, visc));
                    }
                }
            }
        }
        carry_history(history, &mut fresh, WallContact::key, |c, t| {
            c.tangential = t
        });
        fresh
    }

    /// Evaluates every interaction, with tangential increments over `dt`, and sums the resultants on
    /// bodies and walls.
    fn compute_forces(&mut self, dt: f64) {
        let t0 = Instant::now();
        {
            let k = Kinematics::of(
                &self.bodies,
                &self.shapes,
                &self.vertex_start,
                &self.world_vertices,
            );
            let law = &self.params.link_law;
            for_each_maybe_parallel(&mut self.links, |l| l.update(&k, law, dt));
            let t1 = Instant::now();
            self.counters.links += t1 - t0;
            let law = &self.params.sector_contact;
            let motion = &self.neighbours.motion;
            let StepArrays {
                records,
                hot,
                touching,
                touches,
            } = self.contacts.step_arrays();
            let update = |((h, c), (touching, touch)): PairItem| {
                *touching = h.update(c, touch, &k, law, dt, motion);
            };
            if records.len() < PARALLEL_MIN {
                hot.iter_mut()
                    .zip(records.iter_mut())
                    .zip(touching.iter_mut().zip(touches.iter_mut()))
                    .for_each(update);
            } else {
                hot.par_iter_mut()
                    .zip(records.par_iter_mut())
                    .zip(touching.par_iter_mut().zip(touches.par_iter_mut()))
                    .with_min_len(256)
                    .for_each(update);
            }
            let t2 = Instant::now();
            self.counters.contacts += t2 - t1;
            let law = &self.params.wall_contact;
            let walls = &self.walls;
            for_each_maybe_parallel(&mut self.wall_contacts, |c| {
                c.update(&k, &walls[c.wall as usize], law, dt)
            });
            self.counters.walls += t2.elapsed();
        }
        let t3 = Instant::now();
        self.scatter_forces();
        self.counters.scatter += t3.elapsed();
    }

    /// Sums interaction forces on bodies (in parallel, in a fixed order per body: see [`Incidence`]) and
    /// on walls, then applies Cundall damping. The result does not depend on the number of threads.
    fn scatter_forces(&mut self) {
        self.incidence.reduce(
            &mut self.bodies,
            &Environment {
                gravity: self.params.gravity,
                cundall: self.params.cundall_damping,
                dt: self.dt,
                walls: &self.walls,
            },
            &self.links,
            &self.contacts,
            &self.wall_contacts,
        );
        for w in &mut self.walls {
            w.force = DVec3::ZERO;
        }
        for c in self.wall_contacts.iter().filter(|c| c.overlap > 0.0) {
            self.walls[c.wall as usize].force -= c.force;
        }
    }

    /// Breaks every interface one of whose links reached phi >= 0 in this step.
    fn break_yielded_interfaces(&mut self) {
        self.broken_last_step.clear();
        for l in &self.links {
            if l.yield_value >= 0.0 && self.interfaces[l.interface as usize].holds() {
                self.interfaces[l.interface as usize].broken_at = Some(self.time + self.dt);
                self.broken_last_step.push(l.interface);
            }
        }
        if self.broken_last_step.is_empty() {
            return;
        }
        let t0 = Instant::now();
        let interfaces = &self.interfaces;
        self.links
            .retain(|l| interfaces[l.interface as usize].holds());
        // The two sectors of a broken interface now meet by contact: their pair is listed at once,
        // with the motion its bodies made since the list was built (no global rebuild).
        let k = Kinematics::of(
            &self.bodies,
            &self.shapes,
            &self.vertex_start,
            &self.world_vertices,
        );
        let mut fresh: Vec<SubContact> = Vec::new();
        for &i in &self.broken_last_step {
            let s = &self.interfaces[i as usize];
            let (a, b) = (s.a.min(s.b), s.a.max(s.b));
            if let Ok(at) = self.glued_pairs.binary_search(&(a, b)) {
                self.glued_pairs.remove(at);
            }
            if !self.contacts.has_pair(a, b)
                && !fresh.iter().any(|c| (c.a.min(c.b), c.a.max(c.b)) == (a, b))
            {
                let (ma, mb) = (self.bodies.mass[a as usize], self.bodies.mass[b as usize]);
                let moved = self.neighbours.motion[a as usize] + self.neighbours.motion[b as usize];
                let viscosity = self.params.sector_contact.viscosity(ma * mb / (ma + mb));
                let skin = self.params.skin;
                detect_kept_pairs(&k, a, b, skin, moved, viscosity, &mut fresh);
            }
        }
        self.contacts.append(&fresh);
        self.refresh_incidence();
        self.counters.breaks += 1;
        self.counters.rebuild += t0.elapsed();
    }

    /// Rebuilds the per-body table of links and wall contacts the reduction reads, after either list
    /// changed.
    fn refresh_incidence(&mut self) {
        self.incidence = Incidence::build(self.bodies.len(), &self.links, &self.wall_contacts);
    }

    fn refresh_glued_pairs(&mut self) {
        self.glued_pairs = self
            .interfaces
            .iter()
            .filter(|i| i.holds())
            .map(|i| (i.a.min(i.b), i.a.max(i.b)))
            .collect();
        self.glued_pairs.sort_unstable();
        self.glued_pairs.dedup();
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Critical time step estimate, s.
    pub fn critical_dt(&self) -> f64 {
        self.critical_dt
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Body state.
    pub fn bodies(&self) -> &BodyStore {
        &self.bodies
    }

    /// Shapes in their body frames.
    pub fn shapes(&self) -> &[SpheroPolyhedron] {
        &self.shapes
    }

    /// Walls, with the forces they received in the last step.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// Imposes a constant velocity on body `i` and holds its rotation: the body then moves kinematically,
    /// like a grip, and its `force` is the reaction it receives.
    pub fn drive_body(&mut self, i: usize, velocity: DVec3) {
        let b = &mut self.bodies;
        b.driven[i] = true;
        b.velocity[i] = velocity;
        b.angular_momentum[i] = DVec3::ZERO;
        b.angular_velocity[i] = DVec3::ZERO;
    }

    /// Mutable wall access, for protocols that drive walls (change their drive or velocity).
    pub fn wall_mut(&mut self, i: usize) -> &mut Wall {
        &mut self.walls[i]
    }

    /// All interfaces, holding or broken.
    pub fn interfaces(&self) -> &[Interface] {
        &self.interfaces
    }

    /// Links of the interfaces that still hold.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Sector-sector feature pairs in the current list (active or not). Records retired by a refresh
    /// and not yet squeezed out are among them, open and without force or history.
    pub fn contacts(&self) -> &[SubContact] {
        self.contacts.records()
    }

    /// Sector-sector feature pairs listed (retired records left out).
    pub fn listed_contacts(&self) -> usize {
        self.contacts.live_count()
    }

    /// Wall feature pairs in the current list.
    pub fn wall_contacts(&self) -> &[WallContact] {
        &self.wall_contacts
    }

    /// Interfaces that broke in the last step.
    pub fn broken_last_step(&self) -> &[u32] {
        &self.broken_last_step
    }

    /// Body pairs with listed feature pairs.
    pub fn neighbour_pairs(&self) -> usize {
        self.contacts.body_pairs()
    }

    /// Timing and event counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Parameters the engine runs with.
    pub fn params(&self) -> &EngineParams {
        &self.params
    }

    /// Heap bytes held by the engine's state and lists (capacities of its vectors): what a run of this
    /// scene needs besides the program itself.
    pub fn memory_bytes(&self) -> usize {
        fn bytes<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        let b = &self.bodies;
        let per_body = bytes(&b.position)
            + bytes(&b.orientation)
            + bytes(&b.velocity)
            + bytes(&b.angular_momentum)
            + bytes(&b.angular_velocity)
            + bytes(&b.mass)
            + bytes(&b.principal_inertia)
            + bytes(&b.shape)
            + bytes(&b.cluster)
            + bytes(&b.driven)
            + bytes(&b.force)
            + bytes(&b.torque);
        per_body
            + bytes(&self.vertex_start)
            + bytes(&self.vertex_owner)
            + bytes(&self.world_vertices)
            + bytes(&self.interfaces)
            + bytes(&self.links)
            + bytes(&self.glued_pairs)
            + self.neighbours.memory_bytes()
            + self.contacts.memory_bytes()
            + bytes(&self.wall_contacts)
            + self.incidence.memory_bytes()
    }

    /// Kinetic energy of all bodies, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.bodies.kinetic_energy()
    }

    /// Elastic energy stored in links and contacts, J: k d^2/2 normal plus |f_t|^2/(2 k_t) tangential.
    pub fn elastic_energy(&self) -> f64 {
        let ll = &self.params.link_law;
        let links: f64 = self
            .links
            .iter()
            .map(|l| {
                l.normal_force.powi(2) / (2.0 * ll.k_normal)
                    + l.tangential.length_squared() / (2.0 * ll.k_tangential)
            })
            .sum();
        let cl = &self.params.sector_contact;
        let contacts: f64 = self
            .contacts
            .live()
            .filter(|c| c.overlap > 0.0)
            .map(|c| {
                0.5 * cl.kn * c.overlap.powi(2) + c.tangential.length_squared() / (2.0 * cl.kt)
            })
            .sum();
        let wl = &self.params.wall_contact;
        let walls: f64 = self
            .wall_contacts
            .iter()
            .filter(|c| c.overlap > 0.0)
            .map(|c| {
                0.5 * wl.kn * c.overlap.powi(2) + c.tangential.length_squared() / (2.0 * wl.kt)
            })
            .sum();
        links + contacts + walls
    }

    /// Snapshot of everything that evolves (see [`EngineState`]).
    pub fn state(&self) -> EngineState {
        let b = &self.bodies;
        EngineState {
            time: self.time,
            steps: self.counters.steps,
            bodies: (0..b.len())
                .map(|i| BodyState {
                    position: b.position[i],
                    orientation: b.orientation[i],
                    velocity: b.velocity[i],
                    angular_momentum: b.angular_momentum[i],
                    force: b.force[i],
                    torque: b.torque[i],
                })
                .collect(),
            broken_at: self.interfaces.iter().map(|i| i.broken_at).collect(),
            links: self
                .links
                .iter()
                .map(|l| LinkState {
                    tangential: l.tangential,
                    normal_force: l.normal_force,
                    force: l.force,
                    point: l.point,
                    yield_value: l.yield_value,
                })
                .collect(),
            contacts: self.contacts.live().copied().collect(),
            walls: self
                .walls
                .iter()
                .map(|w| WallState {
                    position: w.position,
                    velocity: w.velocity,
                    force: w.force,
                })
                .collect(),
            wall_contacts: self.wall_contacts.clone(),
            neighbours: Some(self.neighbours.snapshot()),
        }
    }

    /// Puts the engine in `state`, taken from an engine built from the same scene (same bodies and
    /// interfaces; walls too unless `state.walls` is empty). With the state's walls and neighbour list the
    /// engine goes on exactly as the one the state was taken from; without them (a sample) the neighbour
    /// list is rebuilt at the next step.
    pub fn restore(&mut self, state: &EngineState) -> Result<(), EngineError> {
        let mismatch = |what: &str, found: usize, expected: usize| {
            Err(EngineError::Invalid(format!(
                "state has {found} {what}, the scene has {expected}: the state belongs to another scene"
            )))
        };
        if state.bodies.len() != self.bodies.len() {
            return mismatch("bodies", state.bodies.len(), self.bodies.len());
        }
        if state.broken_at.len() != self.interfaces.len() {
            return mismatch("interfaces", state.broken_at.len(), self.interfaces.len());
        }
        if !state.walls.is_empty() && state.walls.len() != self.walls.len() {
            return mismatch("walls", state.walls.len(), self.walls.len());
        }
        let n = self.bodies.len() as u32;
        if state.contacts.iter().any(|c| c.a >= n || c.b >= n)
            || state.wall_contacts.iter().any(|c| c.body >= n)
        {
            return Err(EngineError::Invalid(
                "state has a contact with a body index out of range".into(),
            ));
        }
        for (i, s) in state.bodies.iter().enumerate() {
            let b = &mut self.bodies;
            b.position[i] = s.position;
            b.orientation[i] = s.orientation;
            b.velocity[i] = s.velocity;
            b.angular_momentum[i] = s.angular_momentum;
            b.force[i] = s.force;
            b.torque[i] = s.torque;
        }
        integrator::refresh_angular_velocity(&mut self.bodies);
        if let Some(k) = (0..self.interfaces.len())
            .find(|&k| !self.interfaces[k].holds() && state.broken_at[k].is_none())
        {
            return Err(EngineError::Invalid(format!(
                "interface {k} is broken in this engine but holds in the state: restore into an engine freshly built from the scene"
            )));
        }
        for (i, &t) in self.interfaces.iter_mut().zip(&state.broken_at) {
            i.broken_at = t;
        }
        let interfaces = &self.interfaces;
        self.links
            .retain(|l| interfaces[l.interface as usize].holds());
        if state.links.len() != self.links.len() {
            return mismatch(
                "links of holding interfaces",
                state.links.len(),
                self.links.len(),
            );
        }
        for (l, s) in self.links.iter_mut().zip(&state.links) {
            l.tangential = s.tangential;
            l.normal_force = s.normal_force;
            l.force = s.force;
            l.point = s.point;
            l.yield_value = s.yield_value;
        }
        self.contacts
            .replace(self.bodies.len(), state.contacts.clone());
        if !state.walls.is_empty() {
            for (w, s) in self.walls.iter_mut().zip(&state.walls) {
                w.position = s.position;
                w.velocity = s.velocity;
                w.force = s.force;
            }
            self.wall_contacts = state.wall_contacts.clone();
        } else {
            self.wall_contacts.clear();
        }
        self.time = state.time;
        self.counters.steps = state.steps;
        self.refresh_glued_pairs();
        self.refresh_world_vertices();
        self.rebuild_requested = true;
        if let Some(n) = &state.neighbours
            && !state.walls.is_empty()
        {
            self.neighbours
                .restore(n, self.bodies.len(), self.walls.len())
                .map_err(EngineError::Invalid)?;
            self.refresh_incidence();
            self.rebuild_requested = false;
        }
        Ok(())
    }

    /// Unbalanced force ratio: mean over free bodies of |resultant of gravity, links and contacts| over
    /// the mean magnitude of the interaction forces carried (links and active contacts). Before Cundall
    /// damping; 0 when nothing is carried and nothing moves. A static packing tends to 0.
    pub fn unbalanced_force_ratio(&self) -> f64 {
        match self.unbalanced_forces() {
            None => 0.0,
            Some((_, _, 0)) => f64::INFINITY,
            Some((mean_net, sum, count)) => mean_net / (sum / count as f64),
        }
    }

    /// Mean over free bodies of |resultant of gravity, links and contacts| (N, 0 without free bodies):
    /// the unbalanced force of [`Self::unbalanced_force_ratio`] before it is scaled.
    pub fn mean_unbalanced_force(&self) -> f64 {
        self.unbalanced_forces().map_or(0.0, |(f, _, _)| f)
    }

    /// (mean |resultant| over free bodies, sum of the magnitudes of the interaction forces carried,
    /// their number); None without free bodies.
    fn unbalanced_forces(&self) -> Option<(f64, f64, usize)> {
        let b = &self.bodies;
        let mut net: Vec<DVec3> = b.mass.iter().map(|&m| self.params.gravity * m).collect();
        let (mut sum, mut count) = (0.0, 0usize);
        let mut carry = |a: Option<u32>, bb: u32, f: DVec3| {
            net[bb as usize] += f;
            if let Some(a) = a {
                net[a as usize] -= f;
            }
            sum += f.length();
            count += 1;
        };
        for l in &self.links {
            carry(Some(l.a), l.b, l.force);
        }
        for c in self.contacts.live().filter(|c| c.overlap > 0.0) {
            carry(Some(c.a), c.b, c.force);
        }
        for c in self.wall_contacts.iter().filter(|c| c.overlap > 0.0) {
            carry(None, c.body, c.force);
        }
        let free: Vec<usize> = (0..b.len()).filter(|&i| !b.driven[i]).collect();
        if free.is_empty() {
            return None;
        }
        let mean_net = free.iter().map(|&i| net[i].length()).sum::<f64>() / free.len() as f64;
        Some((mean_net, sum, count))
    }

    /// Fragment label of every body: bodies joined by holding interfaces share a label (the smallest
    /// body index of their fragment).
    pub fn fragment_labels(&self) -> Vec<u32> {
        let mut parent: Vec<usize> = (0..self.bodies.len()).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for i in self.interfaces.iter().filter(|i| i.holds()) {
            let (ra, rb) = (
                root(&mut parent, i.a as usize),
                root(&mut parent, i.b as usize),
            );
            // Keep the smaller index as the root, so labels do not depend on the interface order.
            parent[ra.max(rb)] = ra.min(rb);
        }
        (0..self.bodies.len())
            .map(|i| root(&mut parent, i) as u32)
            .collect()
    }

    /// Number of fragments: connected groups of bodies joined by interfaces that hold.
    pub fn fragments(&self) -> usize {
        let labels = self.fragment_labels();
        labels
            .iter()
            .enumerate()
            .filter(|&(i, &l)| i as u32 == l)
            .count()
    }
}

/// Appends to `out` the feature pairs of bodies a and b found by [`detect_pair_since`] that can touch
/// before their bodies are refreshed: every body is refreshed before its motion bound reaches half the
/// skin, so a pair whose gap (its motion budget) is a skin or more would only ever be skipped, and is
/// not kept.
fn detect_kept_pairs(
    k: &Kinematics,
    a: u32,
    b: u32,
    skin: f64,
    moved: f64,
    viscosity: f64,
    out: &mut Vec<SubContact>,
) {
    let listed = out.len();
    detect_pair_since(k, a, b, skin, moved, viscosity, out);
    let mut kept = listed;
    for i in listed..out.len() {
        if out[i].gap < skin {
            out[kept] = out[i];
            kept += 1;
        }
    }
    out.truncate(kept);
}

fn for_each_maybe_parallel<T: Send>(items: &mut [T], f: impl Fn(&mut T) + Sync + Send) {
    if items.len() < PARALLEL_MIN {
        items.iter_mut().for_each(f);
    } else {
        items.par_iter_mut().with_min_len(256).for_each(f);
    }
}

/// The tangential history of a list, sorted by key (keys are unique, so an unstable sort gives one
/// order), taken before the list is rebuilt.
fn history_of<T: Sync, K: Ord + Copy + Send + Sync>(
    old: &[T],
    key: impl Fn(&T) -> K + Sync + Send,
    get: impl Fn(&T) -> DVec3 + Sync + Send,
) -> Vec<(K, DVec3)> {
    let mut history: Vec<(K, DVec3)> = old.par_iter().map(|c| (key(c), get(c))).collect();
    history.par_sort_unstable_by_key(|h| h.0);
    history
}

/// Copies the history into the new entries with the same key (in parallel: the result does not depend
/// on the order of work).
fn carry_history<T: Send, K: Ord + Copy + Send + Sync>(
    history: &[(K, DVec3)],
    fresh: &mut [T],
    key: impl Fn(&T) -> K + Sync + Send,
    set: impl Fn(&mut T, DVec3) + Sync + Send,
) {
    fresh.par_iter_mut().with_min_len(1024).for_each(|c| {
        if let Ok(i) = history.binary_search_by(|h| h.0.cmp(&key(c))) {
            set(c, history[i].1);
        }
    });
}

/// Panics on a parameter the config should have refused (see [`Engine::new`]).
fn assert_params_in_range(params: &EngineParams) {
    assert!(params.skin > 0.0, "skin = {} m must be > 0", params.skin);
    assert!(
        (0.0..1.0).contains(&params.cundall_damping),
        "cundall_damping = {} must be in [0, 1)",
        params.cundall_damping
    );
}

/// Refuses a scene the engine cannot run: a shape with more features than the contact detection's
/// masks hold, or a force-driven wall without a positive mass to accelerate.
fn check_scene(scene: &Scene) -> Result<(), EngineError> {
    if let Some(s) = scene
        .shapes
        .iter()
        .find(|s| s.vertices.len().max(s.edges.len()).max(s.faces.len()) > MAX_FEATURES)
    {
        return Err(EngineError::Invalid(format!(
            "a shape has {} vertices, {} edges and {} faces; the contact detection handles at most {MAX_FEATURES} of each",
            s.vertices.len(),
            s.edges.len(),
            s.faces.len()
        )));
    }
    for w in &scene.walls {
        let force_driven = w
            .drive
            .iter()
            .any(|d| matches!(d, crate::model::walls::AxisDrive::Force(_)));
        if force_driven && !(w.mass.is_finite() && w.mass > 0.0) {
            return Err(EngineError::Invalid(format!(
                "wall {}: mass = {} kg must be a positive number for a force-driven axis",
                w.name, w.mass
            )));
        }
    }
    Ok(())
}

/// The scene's bodies in the engine's store, in scene order.
fn body_store(scene: &Scene) -> BodyStore {
    let mut bodies = BodyStore::default();
    for b in &scene.bodies {
        bodies.push(
            b.position,
            b.orientation,
            b.velocity,
            b.angular_velocity,
            b.mass,
            b.inertia,
            b.shape,
            b.cluster,
        );
    }
    bodies
}

/// The step and the critical step of the scene: `(dt, critical_dt)`, dt picked as a fraction of the
/// critical step or the config's fixed one, refused when above it.
fn time_step(scene: &Scene, params: &EngineParams) -> Result<(f64, f64), EngineError> {
    let k_max = params.max_vertex_stiffness();
    // The lightest body of each shape sets that shape's step (the bodies of one shape may differ in
    // mass, as an imported sample's can).
    let mut lightest = vec![None; scene.shapes.len()];
    for b in &scene.bodies {
        let slot = &mut lightest[b.shape as usize];
        if slot.is_none_or(|l: &crate::scene::SceneBody| b.mass < l.mass) {
            *slot = Some(b);
        }
    }
    let m_min = scene
        .bodies
        .iter()
        .map(|b| b.mass)
        .fold(f64::INFINITY, f64::min);
    let critical_dt = scene
        .shapes
        .iter()
        .zip(&lightest)
        .filter_map(|(shape, b)| b.map(|b| critical_time_step(shape, b.mass, b.inertia, k_max)))
        .fold(f64::INFINITY, f64::min);
    Ok((chosen_time_step(params, critical_dt, m_min)?, critical_dt))
}

/// The step of `params` for bodies whose critical step is `critical_dt` (the lightest of mass `m_min`):
/// the auto fraction of it, or the fixed step, refused when above it. Also the check a protocol makes
/// before any work, against the sectors of its config's tube.
pub fn chosen_time_step(
    params: &EngineParams,
    critical_dt: f64,
    m_min: f64,
) -> Result<f64, EngineError> {
    match params.time_step {
        TimeStep::Auto { safety } => {
            assert!(
                safety > 0.0 && safety <= 1.0,
                "dt_safety = {safety} must be in (0, 1]"
            );
            Ok(safety * critical_dt)
        }
        TimeStep::Fixed(dt) => {
            assert!(dt > 0.0, "dt = {dt} s must be > 0");
            if dt > critical_dt {
                return Err(EngineError::TimeStepTooLarge {
                    dt,
                    critical: critical_dt,
                    k_max: params.max_vertex_stiffness(),
                    m_min,
                });
            }
            Ok(dt)
        }
    }
}

/// Where each body's vertices start in the world-vertex array, and the owner of each vertex there.
fn vertex_index(bodies: &BodyStore, shapes: &[SpheroPolyhedron]) -> (Vec<u32>, Vec<u32>) {
    let mut vertex_start = Vec::with_capacity(bodies.len());
    let mut vertex_owner = Vec::new();
    for (i, &s) in bodies.shape.iter().enumerate() {
        vertex_start.push(vertex_owner.len() as u32);
        vertex_owner.extend(std::iter::repeat_n(
            i as u32,
            shapes[s as usize].vertices.len(),
        ));
    }
    (vertex_start, vertex_owner)
}

fn build_links(spec: &[SceneInterface]) -> (Vec<Interface>, Vec<Link>) {
    let mut interfaces = Vec::with_capacity(spec.len());
    let mut links = Vec::new();
    for (k, s) in spec.iter().enumerate() {
        interfaces.push(Interface {
            a: s.a,
            b: s.b,
            broken_at: None,
        });
        for l in &s.links {
            links.push(Link::new(
                s.a,
                s.b,
                l.va,
                l.vb,
                k as u32,
                l.rest_length,
                l.strength,
            ));
        }
    }
    (interfaces, links)
}
