//! Deterministic parallel reduction of interaction forces onto bodies.
//!
//! Interactions (links, sector contacts, wall contacts) are evaluated in parallel into their own records.
//! Each body then sums the records that touch it, in a fixed order: links, then contacts, then wall
//! contacts, each in list order. That is the order of a serial scatter over the three lists, so the
//! resultants are bit-identical to it and do not depend on the number of threads. The per-body index of
//! records (a CSR table) changes only when a list changes: after a neighbour-list rebuild or a break.

use super::bodies::BodyStore;
use super::contacts::SubContact;
use super::links::Link;
use super::wall_contacts::WallContact;
use crate::math::DVec3;
use rayon::prelude::*;

/// Bodies below this count are reduced on one thread.
const PARALLEL_MIN: usize = 2048;

/// Entry tags: the top two bits say which list, the next bit that the body receives the opposite force.
const KIND_SHIFT: u32 = 30;
const LINK: u32 = 0;
const CONTACT: u32 = 1;
const WALL: u32 = 2;
const OPPOSITE: u32 = 1 << 29;
const INDEX_MASK: u32 = OPPOSITE - 1;

/// For every body, the interaction records that act on it, in reduction order (CSR).
#[derive(Clone, Debug, Default)]
pub struct Incidence {
    start: Vec<u32>,
    entries: Vec<u32>,
}

impl Incidence {
    /// Builds the table for `n_bodies` bodies (a counting sort that keeps list order within each body).
    pub fn build(
        n_bodies: usize,
        links: &[Link],
        contacts: &[SubContact],
        wall_contacts: &[WallContact],
    ) -> Self {
        let total = 2 * links.len() + 2 * contacts.len() + wall_contacts.len();
        assert!(
            total < INDEX_MASK as usize,
            "more interactions than the force table can index"
        );
        // Visits (body, tag) in reduction order.
        let visit = |f: &mut dyn FnMut(u32, u32)| {
            for (k, l) in links.iter().enumerate() {
                f(l.b, (LINK << KIND_SHIFT) | k as u32);
                f(l.a, (LINK << KIND_SHIFT) | OPPOSITE | k as u32);
            }
            for (k, c) in contacts.iter().enumerate() {
                f(c.b, (CONTACT << KIND_SHIFT) | k as u32);
                f(c.a, (CONTACT << KIND_SHIFT) | OPPOSITE | k as u32);
            }
            for (k, c) in wall_contacts.iter().enumerate() {
                f(c.body, (WALL << KIND_SHIFT) | k as u32);
            }
        };
        let mut start = vec![0u32; n_bodies + 1];
        visit(&mut |body, _| start[body as usize + 1] += 1);
        for i in 0..n_bodies {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut entries = vec![0u32; total];
        visit(&mut |body, tag| {
            let slot = &mut fill[body as usize];
            entries[*slot as usize] = tag;
            *slot += 1;
        });
        Self { start, entries }
    }

    /// Heap bytes of the table.
    pub fn memory_bytes(&self) -> usize {
        (self.start.capacity() + self.entries.capacity()) * std::mem::size_of::<u32>()
    }

    /// Sets every free body's force to gravity plus the forces of its records, and its torque about the
    /// centre of mass, then applies Cundall's non-local damping with coefficient `cundall` (Rockable's
    /// vector form: each resultant scaled by 1 - alpha sign(F . v), the torque likewise with the angular
    /// velocity). Contacts not `touching` (and wall contacts without overlap) carry nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn reduce(
        &self,
        bodies: &mut BodyStore,
        gravity: DVec3,
        cundall: f64,
        links: &[Link],
        contacts: &[SubContact],
        touching: &[bool],
        wall_contacts: &[WallContact],
    ) {
        let BodyStore {
            position,
            velocity,
            angular_velocity,
            mass,
            driven,
            force,
            torque,
            ..
        } = bodies;
        let one = |i: usize, f_out: &mut DVec3, t_out: &mut DVec3| {
            let x = position[i];
            let mut f = gravity * mass[i];
            let mut t = DVec3::ZERO;
            for &tag in &self.entries[self.start[i] as usize..self.start[i + 1] as usize] {
                let k = (tag & INDEX_MASK) as usize;
                let (fk, pk) = match tag >> KIND_SHIFT {
                    LINK => (links[k].force, links[k].point),
                    CONTACT => {
                        if !touching[k] {
                            continue;
                        }
                        (contacts[k].force, contacts[k].point)
                    }
                    _ => {
                        let c = &wall_contacts[k];
                        if c.overlap <= 0.0 {
                            continue;
                        }
                        (c.force, c.point)
                    }
                };
                if tag & OPPOSITE == 0 {
                    f += fk;
                    t += (pk - x).cross(fk);
                } else {
                    f -= fk;
                    t -= (pk - x).cross(fk);
                }
            }
            if cundall != 0.0 && !driven[i] {
                f *= 1.0 - cundall * sign(f.dot(velocity[i]));
                t *= 1.0 - cundall * sign(t.dot(angular_velocity[i]));
            }
            *f_out = f;
            *t_out = t;
        };
        if force.len() < PARALLEL_MIN {
            for (i, (f, t)) in force.iter_mut().zip(torque.iter_mut()).enumerate() {
                one(i, f, t);
            }
        } else {
            force
                .par_iter_mut()
                .zip(torque.par_iter_mut())
                .enumerate()
                .with_min_len(256)
                .for_each(|(i, (f, t))| one(i, f, t));
        }
    }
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
