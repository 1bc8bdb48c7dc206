//! Exact-position lookup of vertices: an open-addressing hash table of vertex ids keyed by the
//! bits of their coordinates (`-0.0` and `0.0` are one position), for welding. Shared by the
//! ASCII STL reader (corners welded as they are read) and [`repair`](super::repair) (its weld
//! step); binary STL, whose corners are all known before welding, uses [`weld_f32`] (the same
//! numbering, by a cache of recent positions and a parallel sort).
//!
//! Linear probing in a power-of-two table kept at most half full, multiplicative hashing of
//! the three coordinate words (the top bits, which depend on every bit of the key). The ids
//! are stored, not the keys: a probe compares against the position of the id it finds.
//! O(1) expected per lookup; 4 bytes per slot.

use super::stats::analysis::position_key;
use crate::geometry::Vec3;
use rayon::prelude::*;

/// An empty slot.
const EMPTY: u32 = u32::MAX;

/// Vertex ids by exact position (see the module documentation).
#[derive(Debug)]
pub(crate) struct PositionTable {
    slots: Vec<u32>,
    /// Number of ids stored.
    len: usize,
}

impl PositionTable {
    /// A table that holds `n` positions without growing.
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            slots: vec![EMPTY; n.saturating_mul(2).next_power_of_two().max(2)],
            len: 0,
        }
    }

    #[inline]
    fn slot(&self, key: [u64; 3]) -> usize {
        const C: u64 = 0x9E37_79B9_7F4A_7C15;
        let shift = 64 - self.slots.len().trailing_zeros();
        let h = ((key[0].wrapping_mul(C) ^ key[1]).wrapping_mul(C) ^ key[2]).wrapping_mul(C);
        // `shift` < 64: the table has at least 2 slots
        (h >> shift) as usize
    }

    /// The id stored at exactly the position `p`, or, when there is none, `None` after storing
    /// `id` for it. `positions[w]` is the position of every stored id `w` (`id` itself need
    /// not be in `positions` yet: it is read from the next call on); ids are below `u32::MAX`.
    #[inline]
    pub(crate) fn get_or_insert(&mut self, positions: &[Vec3], p: Vec3, id: u32) -> Option<u32> {
        if 2 * (self.len + 1) > self.slots.len() {
            self.grow(positions);
        }
        let key = position_key(p);
        let mask = self.slots.len() - 1;
        let mut s = self.slot(key) & mask;
        loop {
            let w = self.slots[s];
            if w == EMPTY {
                break;
            }
            if position_key(positions[w as usize]) == key {
                return Some(w);
            }
            s = (s + 1) & mask;
        }
        self.slots[s] = id;
        self.len += 1;
        None
    }

    /// Doubles the table (the stored ids are re-inserted by their positions).
    #[cold]
    fn grow(&mut self, positions: &[Vec3]) {
        let size = 2 * self.slots.len();
        let old = std::mem::replace(&mut self.slots, vec![EMPTY; size]);
        let mask = self.slots.len() - 1;
        for w in old.into_iter().filter(|&w| w != EMPTY) {
            let mut s = self.slot(position_key(positions[w as usize])) & mask;
            while self.slots[s] != EMPTY {
                s = (s + 1) & mask;
            }
            self.slots[s] = w;
        }
    }
}

/// Welds `n` single-precision corners, `position(c)` for corner `c`, by exact position
/// (`-0.0` and `0.0` are one position): the vertex id of every corner, ids numbered by first
/// occurrence, and the first corner of each id — what [`PositionTable`] gives corner by
/// corner, found instead by sorting (binary STL: no probe per corner into a table larger than
/// the caches). In parallel over blocks of corners, a corner whose position a small cache of
/// its block's recent corners holds points to that earlier corner (in a mesh's faces, most
/// corners repeat one a few faces back); the others, keyed `(position bits, corner)`, are
/// sorted together, and each run of equal positions points to its first corner. `n` must be
/// below `u32::MAX`.
pub(crate) fn weld_f32(
    n: usize,
    position: impl Fn(usize) -> [f32; 3] + Sync,
) -> (Vec<u32>, Vec<u32>) {
    let bits = |x: f32| -> u128 {
        let b = x.to_bits();
        // -0.0 is 0.0
        u128::from(if b == 0x8000_0000 { 0 } else { b })
    };
    // per block: an earlier corner at the same position (or the corner itself), and at the
    // start of the block's share of `keyed`, the keys of the corners the cache did not hold
    // (zeroed memory: the pages no key reaches are never touched)
    let mut first = vec![0u32; n];
    let mut keyed = vec![0u128; n];
    let counts: Vec<usize> = first
        .par_chunks_mut(BLOCK)
        .zip(keyed.par_chunks_mut(BLOCK))
        .enumerate()
        .map(|(b, (earlier, keys))| {
            // (empty: no finite position has all bits set; 256 KiB, on the heap, not on a
            // worker's stack)
            let mut cache = vec![u128::MAX; CACHE];
            let mut m = 0;
            for (i, e) in earlier.iter_mut().enumerate() {
                let c = b * BLOCK + i;
                let p = position(c);
                let key = (bits(p[0]) << 96) | (bits(p[1]) << 64) | (bits(p[2]) << 32);
                let slot = &mut cache[cache_slot(key)];
                if *slot >> 32 == key >> 32 {
                    *e = *slot as u32;
                } else {
                    *e = c as u32;
                    *slot = key | c as u128;
                    keys[m] = *slot;
                    m += 1;
                }
            }
            m
        })
        .collect();
    // the blocks' keys moved down into one run
    let mut len = 0;
    for (b, &m) in counts.iter().enumerate() {
        keyed.copy_within(b * BLOCK..b * BLOCK + m, len);
        len += m;
    }
    keyed.truncate(len);
    keyed.par_sort_unstable();
    // every sorted corner's first corner at its position: the first of its run of equal keys
    let mut run_key = u128::MAX;
    let mut run_first = 0u32;
    for &k in &keyed {
        let (key, c) = (k >> 32, k as u32);
        if key != run_key {
            run_key = key;
            run_first = c;
        }
        first[c as usize] = run_first;
    }
    drop(keyed);
    // ids by first occurrence: a corner that is its position's first takes the next id; the
    // others, the id of an earlier corner at their position
    let mut ids = vec![0u32; n];
    let mut firsts = Vec::new();
    for c in 0..n {
        let f = first[c] as usize;
        ids[c] = if f == c {
            firsts.push(c as u32);
            (firsts.len() - 1) as u32
        } else {
            ids[f]
        };
    }
    (ids, firsts)
}

/// Corners per block of [`weld_f32`]'s cache pass.
const BLOCK: usize = 1 << 18;

/// Slots of the cache of recent corners (direct-mapped).
const CACHE: usize = 1 << 14;

/// The cache slot of a position key (its coordinate bits above bit 32): the top bits of a
/// multiplicative hash of all of them.
fn cache_slot(key: u128) -> usize {
    const K0: u64 = 0x9E37_79B9_7F4A_7C15;
    const K1: u64 = 0xC2B2_AE3D_27D4_EB4F;
    let h = ((key >> 32) as u64).wrapping_mul(K0) ^ ((key >> 96) as u64).wrapping_mul(K1);
    (h >> (64 - CACHE.trailing_zeros())) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The next value of a xorshift generator (deterministic test data).
    fn xorshift(x: &mut u64) -> u64 {
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
        *x
    }

    /// The first id at each position, against a brute-force scan; `-0.0` welds with `0.0`;
    /// the table grows from the smallest size on the way.
    #[test]
    fn finds_the_first_id_at_each_position() {
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        let mut points: Vec<Vec3> = Vec::new();
        for i in 0..5000 {
            xorshift(&mut x);
            let p = if i % 3 == 0 && !points.is_empty() {
                points[(x % points.len() as u64) as usize]
            } else {
                [
                    (x % 7) as f64,
                    ((x >> 8) % 5) as f64,
                    ((x >> 16) % 3) as f64 - 1.0,
                ]
            };
            points.push(p.map(|c| {
                if x & 1 << 40 != 0 && c == 0.0 {
                    -0.0
                } else {
                    c
                }
            }));
        }
        let mut table = PositionTable::with_capacity(0);
        let mut stored: Vec<Vec3> = Vec::new();
        for &p in &points {
            let id = stored.len() as u32;
            let brute = stored.iter().position(|&q| q == p).map(|i| i as u32);
            let got = table.get_or_insert(&stored, p, id);
            assert_eq!(got, brute, "{p:?}");
            if got.is_none() {
                stored.push(p);
            }
        }
        assert!(stored.len() < 7 * 5 * 3 + 1);
        assert!(table.len == stored.len());
    }

    /// The sorted weld of single-precision corners numbers the positions as the table does,
    /// corner by corner (first occurrence first; `-0.0` with `0.0`): over more than two blocks
    /// of its cache pass, with more distinct positions than cache slots, and repeats a few
    /// corners back (cache hits), far back and in earlier blocks (found by the sort).
    #[test]
    fn sorted_weld_numbers_positions_as_the_table_does() {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut corners: Vec<[f32; 3]> = Vec::new();
        for _ in 0..2 * BLOCK + 1000 {
            xorshift(&mut x);
            let n = corners.len() as u64;
            let p = match x % 4 {
                0 | 1 if n > 8 => corners[(n - 1 - (x >> 2) % 8) as usize],
                2 if n > 0 => corners[((x >> 2) % n) as usize],
                _ => [
                    ((x >> 2) % 40) as f32 * 0.1,
                    ((x >> 10) % 37) as f32,
                    ((x >> 18) % 31) as f32 - 15.0,
                ],
            };
            let negative = x & 1 << 40 != 0;
            corners.push(p.map(|c| if negative && c == 0.0 { -0.0 } else { c }));
        }
        let (ids, firsts) = weld_f32(corners.len(), |c| corners[c]);
        let mut table = PositionTable::with_capacity(0);
        let mut stored: Vec<Vec3> = Vec::new();
        let mut want = Vec::new();
        let mut want_firsts = Vec::new();
        for (c, p) in corners.iter().enumerate() {
            let p = p.map(f64::from);
            let next = stored.len() as u32;
            want.push(table.get_or_insert(&stored, p, next).unwrap_or_else(|| {
                stored.push(p);
                want_firsts.push(c as u32);
                next
            }));
        }
        assert_eq!(ids, want);
        assert_eq!(firsts, want_firsts);
        assert!(firsts.len() > 2 * CACHE && firsts.len() <= 40 * 37 * 31);
    }
}
