//! Where the graph keeps what it evaluated per finger set (or per hold, the
//! set of the fingers that stay when one lifts): a slot for each set, keyed
//! by (state, lattice point, sorted cells' code).
//!
//! The lazy mode evaluates few of the sets, so [`SetIndex`] starts as a hash
//! map. The eager mode evaluates every one, so it turns the index dense
//! ([`SetIndex::make_dense`]): per lattice point a slice of slots, a set's
//! slot at the set's rank in the combinatorial number system. One key, one
//! lookup, in either mode.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::error::Result;
use crate::lattice::{self, binomial};

/// A fast hasher for the integer keys of the lazy graph (FxHash's multiply
/// and rotate); the maps' iteration order is never used.
#[derive(Default, Clone, Copy)]
pub(crate) struct FxHasher(u64);

impl Hasher for FxHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u8(&mut self, i: u8) {
        self.write_u64(u64::from(i));
    }
    fn write_u16(&mut self, i: u16) {
        self.write_u64(u64::from(i));
    }
    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
}

/// Hash maps with [`FxHasher`].
pub(crate) type Fx = BuildHasherDefault<FxHasher>;

/// A finger set at a lattice point: (state, point, sorted cells' code, see
/// [`crate::mfg::cells_code`]).
pub(crate) type SetKey = (u16, u32, u64);

/// The slot of a dense index's set not evaluated yet.
const UNSEEN: u32 = u32::MAX;

/// A slot (`u32`, below `u32::MAX`) per finger set of `k` cells among `c`.
pub(crate) enum SetIndex {
    /// The sets evaluated so far.
    Sparse(HashMap<SetKey, u32, Fx>),
    /// Every set of every lattice point.
    Dense(Dense),
}

/// A slot per set of every lattice point, [`UNSEEN`] until it is set.
pub(crate) struct Dense {
    /// Cells C.
    c: u64,
    /// Cells per set.
    k: usize,
    /// binomial(cell, j) at `cell * (k + 1) + j`, for the ranks.
    choose: Vec<u64>,
    /// Sets per lattice point: binomial(C, k).
    per_point: usize,
    /// Each state's first lattice point, counting the points of all states.
    first: Vec<usize>,
    slots: Vec<u32>,
}

impl Dense {
    /// The position of `key`'s slot: its lattice point's slice, then the
    /// set's colexicographic rank Σ_j binomial(cell_j, j + 1) (cells
    /// increasing), a bijection of the k-sets of C cells onto
    /// 0..binomial(C, k).
    fn at(&self, &(s, p, code): &SetKey) -> usize {
        let mut rank = 0;
        let mut rest = code;
        for j in (1..=self.k).rev() {
            let cell = (rest % self.c) as usize;
            rest /= self.c;
            rank += self.choose[cell * (self.k + 1) + j];
        }
        (self.first[s as usize] + p as usize) * self.per_point + rank as usize
    }
}

impl Default for SetIndex {
    fn default() -> Self {
        SetIndex::Sparse(HashMap::default())
    }
}

impl SetIndex {
    /// The slot of `key`, if it has one.
    pub(crate) fn get(&self, key: &SetKey) -> Option<u32> {
        match self {
            SetIndex::Sparse(map) => map.get(key).copied(),
            SetIndex::Dense(d) => Some(d.slots[d.at(key)]).filter(|&s| s != UNSEEN),
        }
    }

    /// Whether the index has a slot for every set (see [`Self::make_dense`]).
    pub(crate) fn is_dense(&self) -> bool {
        matches!(self, SetIndex::Dense(_))
    }

    /// Whether `key` has a slot.
    pub(crate) fn contains(&self, key: &SetKey) -> bool {
        self.get(key).is_some()
    }

    /// Gives `key` the slot `slot` (below `u32::MAX`).
    pub(crate) fn insert(&mut self, key: SetKey, slot: u32) {
        debug_assert!(slot != UNSEEN);
        match self {
            SetIndex::Sparse(map) => {
                map.insert(key, slot);
            }
            SetIndex::Dense(d) => {
                let at = d.at(&key);
                d.slots[at] = slot;
            }
        }
    }

    /// Room for `more` keys, where the index is a map.
    pub(crate) fn reserve(&mut self, more: usize) {
        if let SetIndex::Sparse(map) = self {
            map.reserve(more);
        }
    }

    /// Turns the index into a dense one over every set of `k` of the `c`
    /// cells at every lattice point, `points[s]` of them in state `s`,
    /// keeping its slots; an error, not an abort, where that cannot be
    /// allocated.
    pub(crate) fn make_dense(&mut self, points: &[usize], c: usize, k: usize) -> Result<()> {
        let mut first = Vec::with_capacity(points.len());
        let mut total = 0usize;
        for &n in points {
            first.push(total);
            total += n;
        }
        let per_point = binomial(c, k);
        let choose = (0..c)
            .flat_map(|cell| (0..=k).map(move |j| binomial(cell, j)))
            .collect();
        let mut slots = Vec::new();
        let count = per_point.saturating_mul(total as u64);
        lattice::reserve(&mut slots, count, "finger set slots")?;
        slots.resize(count as usize, UNSEEN);
        let mut dense = Dense {
            c: c as u64,
            k,
            choose,
            per_point: per_point as usize,
            first,
            slots,
        };
        if let SetIndex::Sparse(map) = self {
            for (key, &slot) in map.iter() {
                let at = dense.at(key);
                dense.slots[at] = slot;
            }
        }
        *self = SetIndex::Dense(dense);
        Ok(())
    }

    /// Bytes held (a map at its capacity plus a control byte per slot).
    pub(crate) fn heap_bytes(&self) -> u64 {
        use std::mem::size_of;
        match self {
            SetIndex::Sparse(map) => (map.capacity() * (size_of::<(SetKey, u32)>() + 1)) as u64,
            SetIndex::Dense(d) => {
                (d.slots.capacity() * size_of::<u32>()
                    + d.choose.capacity() * size_of::<u64>()
                    + d.first.capacity() * size_of::<usize>()) as u64
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::for_each_set;
    use crate::mfg::cells_code;

    #[test]
    fn a_dense_index_ranks_every_set_of_a_point_once() {
        for (c, k) in [(7, 3), (5, 1), (4, 0), (6, 6), (9, 2)] {
            let mut index = SetIndex::default();
            index.make_dense(&[2, 3], c, k).unwrap();
            let SetIndex::Dense(d) = &index else {
                unreachable!()
            };
            let mut seen = vec![false; d.per_point];
            for_each_set(k, c, |set| {
                let at = d.at(&(1, 2, cells_code(set, c)));
                let rank = at - (2 + 2) * d.per_point;
                assert!(!seen[rank], "C = {c}, k = {k}: {set:?} ranked twice");
                seen[rank] = true;
            });
            assert!(seen.iter().all(|&s| s), "C = {c}, k = {k}");
            assert_eq!(d.slots.len(), 5 * binomial(c, k) as usize);
        }
    }

    #[test]
    fn the_dense_index_keeps_what_the_map_held_and_tells_unseen_sets_apart() {
        let mut index = SetIndex::default();
        index.insert((0, 1, cells_code(&[0, 4], 6)), 7);
        index.insert((1, 0, cells_code(&[2, 3], 6)), 0);
        index.make_dense(&[2, 1], 6, 2).unwrap();
        assert_eq!(index.get(&(0, 1, cells_code(&[0, 4], 6))), Some(7));
        assert_eq!(index.get(&(1, 0, cells_code(&[2, 3], 6))), Some(0));
        assert_eq!(index.get(&(1, 0, cells_code(&[2, 4], 6))), None);
        assert_eq!(index.get(&(0, 0, cells_code(&[0, 4], 6))), None);
        index.insert((0, 0, cells_code(&[0, 4], 6)), 3);
        assert_eq!(index.get(&(0, 0, cells_code(&[0, 4], 6))), Some(3));
        assert_eq!(index.get(&(0, 1, cells_code(&[0, 4], 6))), Some(7));
    }
}
