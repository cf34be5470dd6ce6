//! Deterministic parallel reduction of interaction forces onto bodies.
//!
//! Interactions (links, sector contacts, wall contacts) are evaluated in parallel into their own records.
//! Each body then sums the records that touch it, in a fixed order: links in list order, then
//! sub-contacts by the other body's index (each pair's feature pairs in list order), then wall contacts
//! in list order (the wall-contact list is kept in key order). That order depends neither on the number
//! of threads nor on how the lists were refreshed, so neither changes a result. The per-body index of
//! links and wall contacts (a CSR table) changes only when one of those lists changes; the sub-contacts
//! come in blocks that the contact list itself indexes per body (see [`ContactList`]).

use super::bodies::BodyStore;
use super::contact_list::ContactList;
use super::contacts::TouchRecord;
use super::implicit_damping::{DampingMatrix, KickBody, kick_forces};
use super::links::Link;
use super::wall_contacts::WallContact;
use crate::math::{DQuat, DVec3};
use crate::model::walls::Wall;
use rayon::prelude::*;

/// Bodies below this count are reduced on one thread.
const PARALLEL_MIN: usize = 2048;

/// Bodies reduced together: their kicks are then solved side by side.
const GROUP: usize = 16;

/// Damping-implicit kicks solved side by side (see [`kick_forces`]).
const KICK_LANES: usize = 4;

/// Entry tags: the top two bits say which list, the next bit that the body receives the opposite force.
const KIND_SHIFT: u32 = 30;
const LINK: u32 = 0;
const WALL: u32 = 2;
const OPPOSITE: u32 = 1 << 29;
const INDEX_MASK: u32 = OPPOSITE - 1;

/// What the reduction needs besides the interaction records.
pub struct Environment<'a> {
    /// Gravity, m/s^2.
    pub gravity: DVec3,
    /// Cundall damping coefficient.
    pub cundall: f64,
    /// Time step, s: the damping-implicit kick depends on it.
    pub dt: f64,
    /// The walls, whose normals at the wall contacts the damping-implicit kick reads.
    pub walls: &'a [Wall],
}

/// For every body, the links and wall contacts that act on it, in reduction order (a CSR table).
///
/// Sub-contacts come in blocks, one per body pair, which the contact list indexes per body: the
/// reduction scans a block's touching flags, which are contiguous, and reads only the records that
/// touch. With every interface broken a body has ~40 sub-contacts in a handful of blocks.
#[derive(Clone, Debug, Default)]
pub struct Incidence {
    start: Vec<u32>,
    entries: Vec<u32>,
}

impl Incidence {
    /// Builds the table for `n_bodies` bodies (a counting sort that keeps list order within each body).
    pub fn build(n_bodies: usize, links: &[Link], wall_contacts: &[WallContact]) -> Self {
        let total = 2 * links.len() + wall_contacts.len();
        assert!(
            total < INDEX_MASK as usize,
            "more interactions than the force table can index"
        );
        // Links, then wall contacts, as (body, tag) in reduction order.
        let visit = |f: &mut dyn FnMut(u32, u32)| {
            for (k, l) in links.iter().enumerate() {
                f(l.b, (LINK << KIND_SHIFT) | k as u32);
                f(l.a, (LINK << KIND_SHIFT) | OPPOSITE | k as u32);
            }
            for (k, c) in wall_contacts.iter().enumerate() {
                f(c.body, (WALL << KIND_SHIFT) | k as u32);
            }
        };
        let (start, entries) = counting_sort(n_bodies, total, visit);
        Self { start, entries }
    }

    /// Heap bytes of the table.
    pub fn memory_bytes(&self) -> usize {
        (self.start.capacity() + self.entries.capacity()) * std::mem::size_of::<u32>()
    }

    /// Sets every body's force to gravity plus the forces of its records, and its torque about the
    /// centre of mass, then applies Cundall's non-local damping with coefficient `cundall` to the free
    /// bodies (Rockable's vector form: each resultant scaled by 1 - alpha sign(F . v), the torque likewise
    /// with the angular velocity). Only sub-contacts flagged in `touching` and wall contacts with overlap
    /// act. Per body: links, then sub-contacts, then wall contacts (see the module's order).
    ///
    /// A free body with damped contacts then gets the force and torque of its damping-implicit kick (see
    /// [`super::implicit_damping`]): what the half kicks integrate, not the bare resultant (which
    /// [`super::core::Engine::unbalanced_force_ratio`] recomputes from the records).
    pub fn reduce(
        &self,
        bodies: &mut BodyStore,
        env: &Environment,
        links: &[Link],
        contact_list: &ContactList,
        wall_contacts: &[WallContact],
    ) {
        let (touching, touches) = contact_list.touching();
        let BodyStore {
            position,
            orientation,
            velocity,
            angular_velocity,
            mass,
            principal_inertia,
            driven,
            force,
            torque,
            ..
        } = bodies;
        let Environment {
            gravity,
            cundall,
            dt,
            walls,
        } = *env;
        let reduction = Reduction {
            incidence: self,
            position,
            orientation,
            velocity,
            angular_velocity,
            mass,
            principal_inertia,
            driven,
            gravity,
            cundall,
            dt,
            walls,
            links,
            contact_list,
            touching,
            touches,
            wall_contacts,
        };
        if force.len() < PARALLEL_MIN {
            for (g, (f, t)) in force
                .chunks_mut(GROUP)
                .zip(torque.chunks_mut(GROUP))
                .enumerate()
            {
                reduction.reduce_group(g * GROUP, f, t);
            }
        } else {
            force
                .par_chunks_mut(GROUP)
                .zip(torque.par_chunks_mut(GROUP))
                .enumerate()
                .with_min_len(256 / GROUP)
                .for_each(|(g, (f, t))| reduction.reduce_group(g * GROUP, f, t));
        }
    }
}

/// What [`Incidence::reduce`] reads: the bodies' state (their forces and torques, which it writes, are
/// apart), the environment and the interaction records.
struct Reduction<'a> {
    incidence: &'a Incidence,
    position: &'a [DVec3],
    orientation: &'a [DQuat],
    velocity: &'a [DVec3],
    angular_velocity: &'a [DVec3],
    mass: &'a [f64],
    principal_inertia: &'a [DVec3],
    driven: &'a [bool],
    gravity: DVec3,
    cundall: f64,
    dt: f64,
    walls: &'a [Wall],
    links: &'a [Link],
    contact_list: &'a ContactList,
    touching: &'a [bool],
    touches: &'a [TouchRecord],
    wall_contacts: &'a [WallContact],
}

impl Reduction<'_> {
    /// The resultant of body i with Cundall damping applied; its dashpots are added to `damping`.
    #[inline]
    fn resultant(&self, i: usize, damping: &mut DampingMatrix) -> (DVec3, DVec3) {
        // The inputs as locals, as the closure this was captured them: the loops read plain slices.
        let Reduction {
            incidence,
            position,
            velocity,
            angular_velocity,
            mass,
            driven,
            gravity,
            cundall,
            walls,
            links,
            contact_list,
            touching,
            touches,
            wall_contacts,
            ..
        } = *self;
        let x = position[i];
        let mut f = gravity * mass[i];
        let mut t = DVec3::ZERO;
        let entries =
            &incidence.entries[incidence.start[i] as usize..incidence.start[i + 1] as usize];
        // Links come first in the table, wall contacts last.
        let walls_from = entries.partition_point(|tag| tag >> KIND_SHIFT == LINK);
        for &tag in &entries[..walls_from] {
            let k = (tag & INDEX_MASK) as usize;
            let (fk, pk) = (links[k].force, links[k].point);
            if tag & OPPOSITE == 0 {
                f += fk;
                t += (pk - x).cross(fk);
            } else {
                f -= fk;
                t -= (pk - x).cross(fk);
            }
        }
        for block in contact_list.blocks_of(i) {
            for k in block.first as usize..block.end as usize {
                if !touching[k] {
                    continue;
                }
                let c = &touches[k];
                let arm = c.point - x;
                if block.high {
                    f += c.force_on_high;
                    t += arm.cross(c.force_on_high);
                } else {
                    f -= c.force_on_high;
                    t -= arm.cross(c.force_on_high);
                }
                if block.viscosity > 0.0 {
                    damping.add(block.viscosity, c.normal.as_dvec3(), arm);
                }
            }
        }
        for &tag in &entries[walls_from..] {
            let c = &wall_contacts[(tag & INDEX_MASK) as usize];
            if c.overlap > 0.0 {
                f += c.force;
                t += (c.point - x).cross(c.force);
                if c.viscosity > 0.0 {
                    let (_, n) = walls[c.wall as usize].distance_and_normal(c.point);
                    damping.add(c.viscosity, n, c.point - x);
                }
            }
        }
        if !driven[i] && cundall != 0.0 {
            f *= 1.0 - cundall * sign(f.dot(velocity[i]));
            t *= 1.0 - cundall * sign(t.dot(angular_velocity[i]));
        }
        (f, t)
    }

    /// The forces and torques of the bodies from `first` on, into `f_out` and `t_out`: resultants one
    /// by one, then the kicks of the free bodies with dashpots, KICK_LANES at a time.
    #[inline]
    fn reduce_group(&self, first: usize, f_out: &mut [DVec3], t_out: &mut [DVec3]) {
        let Reduction {
            orientation,
            mass,
            principal_inertia,
            driven,
            dt,
            ..
        } = *self;
        let mut damping = [DampingMatrix::default(); GROUP];
        let mut kicked = [0usize; GROUP];
        let mut n_kicked = 0;
        for (j, (f, t)) in f_out.iter_mut().zip(t_out.iter_mut()).enumerate() {
            let i = first + j;
            (*f, *t) = self.resultant(i, &mut damping[j]);
            if !driven[i] && !damping[j].is_zero() {
                kicked[n_kicked] = j;
                n_kicked += 1;
            }
        }
        let body = |j: usize, f: DVec3, t: DVec3| KickBody {
            mass: mass[first + j],
            orientation: orientation[first + j],
            inertia: principal_inertia[first + j],
            force: f,
            torque: t,
        };
        let mut lanes = kicked[..n_kicked].chunks_exact(KICK_LANES);
        for js in lanes.by_ref() {
            let kicks = kick_forces::<KICK_LANES>(
                std::array::from_fn(|n| &damping[js[n]]),
                dt,
                std::array::from_fn(|n| body(js[n], f_out[js[n]], t_out[js[n]])),
            );
            for (&j, kick) in js.iter().zip(kicks) {
                (f_out[j], t_out[j]) = kick;
            }
        }
        for &j in lanes.remainder() {
            let i = first + j;
            (f_out[j], t_out[j]) = damping[j].kick_force(
                dt,
                mass[i],
                orientation[i],
                principal_inertia[i],
                f_out[j],
                t_out[j],
            );
        }
    }
}

/// A CSR table for `n` bodies from `visit`, which calls its argument with (body, tag) in reduction
/// order: a counting sort, so list order is kept within each body.
fn counting_sort(
    n: usize,
    total: usize,
    visit: impl Fn(&mut dyn FnMut(u32, u32)),
) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    visit(&mut |body, _| start[body as usize + 1] += 1);
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut entries = vec![0u32; total];
    visit(&mut |body, tag| {
        let slot = &mut fill[body as usize];
        entries[*slot as usize] = tag;
        *slot += 1;
    });
    (start, entries)
}

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
