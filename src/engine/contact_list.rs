//! The sub-contact list: every listed feature pair, grouped in blocks (one block per body pair), with the
//! per-step view the force loop reads and, per body, its blocks for the reduction.
//!
//! A refresh of the bodies that moved changes only their blocks: those are retired in place (left in
//! the arrays as dead, open records that the force loop skips at the cost of a comparison) and the
//! fresh ones appended, so that a refresh costs what the moved bodies own, not what the whole list
//! holds. Dead records are squeezed out once they are an eighth of the list. Each body keeps its blocks
//! in the order of the other body's index, not in the order of the arrays: the reduction sums a body's
//! forces in the same order however the list was refreshed, squeezed, or restored from a checkpoint
//! (which holds the live records only), so the list's housekeeping never changes a trajectory.

use super::contacts::{HotPair, SubContact, SubContactKey, TouchRecord};
use crate::math::DVec3;
use rayon::prelude::*;
use smallvec::SmallVec;

/// Dead records are squeezed out when they exceed this fraction of the list.
const SQUEEZE_FRACTION: usize = 8;

/// Blocks a body holds without a heap allocation (a body has about five in a dense packing).
const INLINE_BLOCKS: usize = 6;

/// One block of a body's list: the range of its records, whether the body is the pair's higher-index
/// one (the records' `force_on_high` then acts on it as it is) and the pair's viscous coefficient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockRef {
    /// First record.
    pub first: u32,
    /// One past the last record.
    pub end: u32,
    /// The pair's other body.
    pub other: u32,
    /// Whether the body is the higher-index body of the pair.
    pub high: bool,
    /// Viscous coefficient of the pair's records (one per body pair), N s/m.
    pub viscosity: f64,
}

/// Feature pairs in blocks, their hot view, touching flags and touch records, and each body's blocks.
#[derive(Clone, Debug, Default)]
pub struct ContactList {
    records: Vec<SubContact>,
    hot: Vec<HotPair>,
    touching: Vec<bool>,
    touches: Vec<TouchRecord>,
    /// Per body, its blocks, in increasing order of the other body.
    blocks: Vec<SmallVec<[BlockRef; INLINE_BLOCKS]>>,
    dead: usize,
}

/// The mutable per-step arrays of the list, for the force loop.
pub struct StepArrays<'a> {
    /// The records.
    pub records: &'a mut [SubContact],
    /// Their hot view.
    pub hot: &'a mut [HotPair],
    /// Whether each touched in the last evaluation.
    pub touching: &'a mut [bool],
    /// What the reduction reads of each touching record.
    pub touches: &'a mut [TouchRecord],
}

impl ContactList {
    /// Replaces the list by `records` (blocks contiguous) for `n_bodies` bodies.
    pub fn replace(&mut self, n_bodies: usize, records: Vec<SubContact>) {
        assert!(
            records.len() < u32::MAX as usize,
            "more sub-contacts than the list can index"
        );
        self.records = records;
        self.hot.clear();
        self.hot
            .par_extend(self.records.par_iter().map(HotPair::of));
        self.touching.clear();
        self.touching.resize(self.records.len(), false);
        self.touches.clear();
        self.touches
            .resize(self.records.len(), TouchRecord::default());
        self.dead = 0;
        self.blocks.clear();
        self.blocks.resize(n_bodies, SmallVec::new());
        self.index_blocks(0);
        self.order_by_pair();
    }

    /// Puts the records (all live) in the order of their body pairs, lower body first, and indexes
    /// the blocks again: the force loop then reads the bodies' vertices, and the reduction each body's
    /// records as the pair's lower body, nearly in sequence, instead of in the order the refreshes
    /// appended them. In place, by following the permutation's cycles.
    fn order_by_pair(&mut self) {
        debug_assert_eq!(self.dead, 0);
        let mut destination = vec![0u32; self.records.len()];
        let mut next = 0u32;
        for blocks in &self.blocks {
            for r in blocks.iter().filter(|r| !r.high) {
                for k in r.first..r.end {
                    destination[k as usize] = next;
                    next += 1;
                }
            }
        }
        debug_assert_eq!(next as usize, self.records.len());
        for k in 0..destination.len() {
            while destination[k] as usize != k {
                let j = destination[k] as usize;
                self.records.swap(k, j);
                self.hot.swap(k, j);
                self.touching.swap(k, j);
                self.touches.swap(k, j);
                destination.swap(k, j);
            }
        }
        self.blocks.iter_mut().for_each(SmallVec::clear);
        self.index_blocks(0);
    }

    /// Adds the blocks of `records[from..]` to their bodies' lists.
    fn index_blocks(&mut self, from: usize) {
        let mut k = from;
        while k < self.records.len() {
            let first = k;
            let pair = pair_of(&self.records[k]);
            while k < self.records.len() && pair_of(&self.records[k]) == pair {
                k += 1;
            }
            let viscosity = self.records[first].viscosity;
            debug_assert!(
                self.records[first..k]
                    .iter()
                    .all(|c| c.viscosity == viscosity)
            );
            let block = |other, high| BlockRef {
                first: first as u32,
                end: k as u32,
                other,
                high,
                viscosity,
            };
            insert_by_other(&mut self.blocks[pair.0 as usize], block(pair.1, false));
            insert_by_other(&mut self.blocks[pair.1 as usize], block(pair.0, true));
        }
    }

    /// Appends `fresh` (blocks contiguous, none of a body pair already listed).
    pub fn append(&mut self, fresh: &[SubContact]) {
        let from = self.records.len();
        assert!(
            from + fresh.len() < u32::MAX as usize,
            "more sub-contacts than the list can index"
        );
        self.records.extend_from_slice(fresh);
        self.hot.extend(fresh.iter().map(HotPair::of));
        self.touching.resize(self.records.len(), false);
        self.touches
            .resize(self.records.len(), TouchRecord::default());
        self.index_blocks(from);
    }

    /// Retires every block of `bodies` and returns their tangential history, sorted by key.
    pub fn retire_bodies(&mut self, bodies: &[u32]) -> Vec<(SubContactKey, DVec3)> {
        let mut history = Vec::new();
        for &i in bodies {
            for BlockRef { first, end, .. } in std::mem::take(&mut self.blocks[i as usize]) {
                let (a, b) = pair_of(&self.records[first as usize]);
                // Taken off the other body's list too: a block between two bodies of the set is
                // retired once, from the first met.
                let other = if a == i { b } else { a };
                self.blocks[other as usize].retain(|r| r.first != first);
                for k in first as usize..end as usize {
                    let c = &mut self.records[k];
                    history.push((c.key(), c.tangential));
                    *c = SubContact {
                        gap: f64::INFINITY,
                        ..SubContact::new(c.a, c.b, c.kind, c.fa, c.fb, 0.0)
                    };
                    self.hot[k] = HotPair::of(c);
                    self.touching[k] = false;
                }
                self.dead += (end - first) as usize;
            }
        }
        history.sort_unstable_by_key(|h| h.0);
        history
    }

    /// Squeezes the dead records out once they are [`SQUEEZE_FRACTION`] of the list or more, in place
    /// (the arrays keep their capacity, so the next appends do not move them).
    pub fn squeeze_if_sparse(&mut self) {
        if self.dead * SQUEEZE_FRACTION < self.records.len() || self.dead == 0 {
            return;
        }
        let mut kept = 0;
        for k in 0..self.records.len() {
            if !is_dead(&self.records[k]) {
                self.records[kept] = self.records[k];
                self.hot[kept] = self.hot[k];
                self.touching[kept] = self.touching[k];
                self.touches[kept] = self.touches[k];
                kept += 1;
            }
        }
        self.records.truncate(kept);
        self.hot.truncate(kept);
        self.touching.truncate(kept);
        self.touches.truncate(kept);
        self.dead = 0;
        self.blocks.iter_mut().for_each(SmallVec::clear);
        self.index_blocks(0);
        self.order_by_pair();
    }

    /// The live records in the order of their body pairs (lower body first; a block's records in
    /// list order): what a checkpoint keeps and what sums over the list read, in an order that does
    /// not depend on how the list was refreshed or squeezed.
    pub fn live(&self) -> impl Iterator<Item = &SubContact> {
        self.blocks.iter().flat_map(move |blocks| {
            blocks
                .iter()
                .filter(|r| !r.high)
                .flat_map(move |r| &self.records[r.first as usize..r.end as usize])
        })
    }

    /// Every record, dead ones (open, with no force or history) included.
    pub fn records(&self) -> &[SubContact] {
        &self.records
    }

    /// Live records.
    pub fn live_count(&self) -> usize {
        self.records.len() - self.dead
    }

    /// Whether bodies a and b have a block.
    pub fn has_pair(&self, a: u32, b: u32) -> bool {
        let (lo, hi) = (a.min(b), a.max(b));
        self.blocks[lo as usize]
            .iter()
            .any(|r| pair_of(&self.records[r.first as usize]) == (lo, hi))
    }

    /// Body pairs with a block.
    pub fn body_pairs(&self) -> usize {
        self.blocks.iter().map(|b| b.len()).sum::<usize>() / 2
    }

    /// The blocks of body `i`, in increasing order of the other body.
    #[inline]
    pub fn blocks_of(&self, i: usize) -> &[BlockRef] {
        &self.blocks[i]
    }

    /// Touching flags and touch records of the last evaluation.
    pub fn touching(&self) -> (&[bool], &[TouchRecord]) {
        (&self.touching, &self.touches)
    }

    /// The arrays the force loop updates.
    pub fn step_arrays(&mut self) -> StepArrays<'_> {
        StepArrays {
            records: &mut self.records,
            hot: &mut self.hot,
            touching: &mut self.touching,
            touches: &mut self.touches,
        }
    }

    /// Heap bytes.
    pub fn memory_bytes(&self) -> usize {
        fn bytes<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        bytes(&self.records)
            + bytes(&self.hot)
            + bytes(&self.touching)
            + bytes(&self.touches)
            + bytes(&self.blocks)
            + self
                .blocks
                .iter()
                .filter(|b| b.spilled())
                .map(|b| b.capacity() * std::mem::size_of::<BlockRef>())
                .sum::<usize>()
    }
}

/// Inserts `block` among a body's blocks in the order of the other body's index: each body sums its
/// blocks in that order whatever order the arrays hold them in, so how the list was refreshed,
/// squeezed or restored does not change the sums.
fn insert_by_other(blocks: &mut SmallVec<[BlockRef; INLINE_BLOCKS]>, block: BlockRef) {
    let at = blocks.partition_point(|r| r.other < block.other);
    blocks.insert(at, block);
}

/// The body pair of a record (smaller body first).
#[inline]
fn pair_of(c: &SubContact) -> (u32, u32) {
    (c.a.min(c.b), c.a.max(c.b))
}

/// Whether a record was retired (live records have a gap below the skin).
#[inline]
fn is_dead(c: &SubContact) -> bool {
    c.gap == f64::INFINITY
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::contacts::FeatureKind;

    fn block(a: u32, b: u32, n: u16) -> Vec<SubContact> {
        (0..n)
            .map(|k| SubContact {
                tangential: DVec3::new(f64::from(k), f64::from(a), f64::from(b)),
                gap: 1e-6,
                ..SubContact::new(a, b, FeatureKind::VertexFace, k, 0, 1.0)
            })
            .collect()
    }

    /// Retiring a body's blocks and appending new ones keeps each body's blocks in the order of the
    /// other body, and a squeeze gives the list a fresh build of its live records gives.
    #[test]
    fn retire_append_and_squeeze_keep_every_body_in_order_of_the_other_body() {
        let mut list = ContactList::default();
        let first: Vec<SubContact> = [
            block(0, 1, 2),
            block(1, 2, 3),
            block(0, 2, 1),
            block(2, 3, 2),
        ]
        .concat();
        list.replace(4, first);
        assert_eq!(list.body_pairs(), 4);
        let history = list.retire_bodies(&[1]);
        assert_eq!(history.len(), 5, "the blocks (0, 1) and (1, 2)");
        assert!(history.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(list.live_count(), 3);
        assert!(!list.has_pair(0, 1) && list.has_pair(2, 0));
        list.append(&[block(1, 3, 2), block(0, 1, 1)].concat());
        assert_eq!(list.body_pairs(), 4);
        for i in 0..4 {
            let b = list.blocks_of(i);
            assert!(
                b.windows(2).all(|w| w[0].other < w[1].other),
                "body {i}: {b:?}"
            );
            for r in b {
                let (lo, hi) = pair_of(&list.records[r.first as usize]);
                assert_eq!(r.high, hi as usize == i, "body {i}: block of ({lo}, {hi})");
                assert_eq!(r.other, if r.high { lo } else { hi });
            }
        }
        let live: Vec<SubContact> = list.live().copied().collect();
        let mut fresh = ContactList::default();
        fresh.replace(4, live.clone());
        list.dead = list.records.len();
        list.squeeze_if_sparse();
        assert_eq!(list.records, live);
        for i in 0..4 {
            assert_eq!(list.blocks_of(i), fresh.blocks_of(i), "body {i}");
        }
    }

    /// The same blocks held in another order of the arrays give every body the same sequence of
    /// blocks: the reduction's sums do not depend on how the list was refreshed.
    #[test]
    fn a_body_sees_its_blocks_in_the_same_order_whatever_the_array_order() {
        let blocks = [
            block(0, 3, 2),
            block(0, 1, 1),
            block(1, 3, 3),
            block(0, 2, 2),
        ];
        let (mut forward, mut backward) = (ContactList::default(), ContactList::default());
        forward.replace(4, blocks.concat());
        backward.replace(4, blocks.iter().rev().cloned().collect::<Vec<_>>().concat());
        let contents = |list: &ContactList, i: usize| -> Vec<Vec<SubContact>> {
            list.blocks_of(i)
                .iter()
                .map(|r| list.records()[r.first as usize..r.end as usize].to_vec())
                .collect()
        };
        for i in 0..4 {
            assert_eq!(contents(&forward, i), contents(&backward, i), "body {i}");
        }
        assert_eq!(
            forward
                .blocks_of(0)
                .iter()
                .map(|r| r.other)
                .collect::<Vec<_>>(),
            [1, 2, 3]
        );
    }

    /// Two bodies of one refresh that share a block retire it once.
    #[test]
    fn a_block_between_two_retired_bodies_is_retired_once() {
        let mut list = ContactList::default();
        list.replace(3, [block(0, 1, 2), block(1, 2, 1)].concat());
        let history = list.retire_bodies(&[0, 1]);
        assert_eq!(history.len(), 3);
        assert_eq!(list.live_count(), 0);
        assert!(list.blocks_of(2).is_empty());
    }
}
