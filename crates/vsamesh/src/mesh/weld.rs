//! Exact-position lookup of vertices: an open-addressing hash table of vertex ids keyed by the
//! bits of their coordinates (`-0.0` and `0.0` are one position), for welding. Shared by the
//! STL reader (corners welded as they are read) and [`repair`](super::repair) (its weld step).
//!
//! Linear probing in a power-of-two table kept at most half full, multiplicative hashing of
//! the three coordinate words (the top bits, which depend on every bit of the key). The ids
//! are stored, not the keys: a probe compares against the position of the id it finds.
//! O(1) expected per lookup; 4 bytes per slot.

use super::stats::analysis::position_key;
use crate::geometry::Vec3;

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

#[cfg(test)]
mod tests {
    use super::*;

    /// The first id at each position, against a brute-force scan; `-0.0` welds with `0.0`;
    /// the table grows from the smallest size on the way.
    #[test]
    fn finds_the_first_id_at_each_position() {
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        let mut points: Vec<Vec3> = Vec::new();
        for i in 0..5000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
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
}
