//! The flooding priority queue: a 4-ary min-heap of packed `u64` keys.
//!
//! An entry is one `u64`: the error as `f32` bits (non-negative floats order like their bit
//! patterns) in the high 32 bits, then the face id (30 bits) and the slot (2 bits) of the edge
//! through which the face was reached. The label is not stored: it is the label of the face
//! across that edge, which never changes during a flood. Ties are broken by face id, then slot,
//! so the order is total and the flood deterministic.
//!
//! A 4-ary heap halves the depth of a binary heap and keeps the four children of a node in one
//! cache line (32 bytes), which is what a pop-heavy workload wants.

/// Min-priority queue of `(error, face, slot)` entries packed into `u64` keys.
#[derive(Debug, Default, Clone)]
pub struct FloodQueue {
    heap: Vec<u64>,
}

/// Packs an entry. NaN sorts last (as +∞) so it can never corrupt the order.
#[inline]
pub fn pack(error: f32, face: u32, slot: u8) -> u64 {
    let bits = if error >= 0.0 {
        error.to_bits()
    } else if error.is_nan() {
        f32::INFINITY.to_bits()
    } else {
        0
    };
    (u64::from(bits) << 32) | (u64::from(face) << 2) | u64::from(slot)
}

impl FloodQueue {
    /// An empty queue.
    pub fn new() -> Self {
        Self::default()
    }

    /// Removes every entry, keeping the allocation.
    pub fn clear(&mut self) {
        self.heap.clear();
    }

    /// Pushes face `face` (< 2³⁰) reached through edge slot `slot` (< 3) with priority `error`.
    #[inline]
    pub fn push(&mut self, error: f32, face: u32, slot: u8) {
        self.push_key(pack(error, face, slot));
    }

    #[inline]
    fn push_key(&mut self, key: u64) {
        let h = &mut self.heap;
        let mut i = h.len();
        h.push(key);
        while i > 0 {
            let parent = (i - 1) / 4;
            let p = h[parent];
            if p <= key {
                break;
            }
            h[i] = p;
            i = parent;
        }
        h[i] = key;
    }

    /// Pops the entry of least error as `(face, slot)`.
    #[inline]
    pub fn pop(&mut self) -> Option<(u32, u8)> {
        let top = *self.heap.first()?;
        let last = self.heap.pop().unwrap_or(top);
        let n = self.heap.len();
        if n > 0 {
            let h = &mut self.heap;
            let mut i = 0;
            loop {
                let c = 4 * i + 1;
                if c >= n {
                    break;
                }
                // smallest of up to four children
                let mut m = c;
                let mut mk = h[c];
                for (j, &key) in h.iter().enumerate().take((c + 4).min(n)).skip(c + 1) {
                    if key < mk {
                        mk = key;
                        m = j;
                    }
                }
                if mk >= last {
                    break;
                }
                h[i] = mk;
                i = m;
            }
            h[i] = last;
        }
        let low = top as u32;
        Some((low >> 2, (low & 3) as u8))
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Whether the queue is empty.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_error_then_face_order() {
        let mut q = FloodQueue::new();
        q.push(0.5, 7, 1);
        q.push(0.25, 9, 2);
        q.push(0.25, 3, 0);
        q.push(f32::NAN, 1, 0);
        q.push(0.0, 100, 1);
        let order: Vec<_> = std::iter::from_fn(|| q.pop()).collect();
        assert_eq!(order, vec![(100, 1), (3, 0), (9, 2), (7, 1), (1, 0)]);
    }

    #[test]
    fn matches_a_sorted_order_on_random_keys() {
        let mut q = FloodQueue::new();
        let mut s = 99u64;
        let mut all = Vec::new();
        for round in 0..2000u32 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let e = (s >> 40) as f32 / 1000.0;
            q.push(e, round, (round % 3) as u8);
            all.push(pack(e, round, (round % 3) as u8));
        }
        all.sort_unstable();
        let popped: Vec<(u32, u8)> = std::iter::from_fn(|| q.pop()).collect();
        let expected: Vec<(u32, u8)> = all
            .iter()
            .map(|&k| ((k as u32) >> 2, (k as u32 & 3) as u8))
            .collect();
        assert_eq!(popped, expected);
    }
}
