//! The flooding priority queue.
//!
//! An entry is one `u64`: the error as `f32` bits (non-negative floats order like their bit
//! patterns) in the high 32 bits, then the face id (30 bits) and the slot (2 bits) of the edge
//! through which the face was reached. The label is not stored: it is the label of the face
//! across that edge, which never changes during a flood. Ties are broken by face id, then slot,
//! so the order is total and the flood deterministic.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Min-priority queue of `(error, face, slot)` entries packed into `u64` keys.
#[derive(Debug, Default, Clone)]
pub struct FloodQueue {
    heap: BinaryHeap<Reverse<u64>>,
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

    /// Pushes face `face` (< 2³⁰) reached through edge slot `slot` (< 3) with priority `error`
    /// (≥ 0; NaN is treated as +∞ so it can never corrupt the order).
    #[inline]
    pub fn push(&mut self, error: f64, face: u32, slot: u8) {
        let e = error as f32;
        let bits = if e >= 0.0 {
            e.to_bits()
        } else if e.is_nan() {
            f32::INFINITY.to_bits()
        } else {
            0
        };
        let key = (u64::from(bits) << 32) | (u64::from(face) << 2) | u64::from(slot);
        self.heap.push(Reverse(key));
    }

    /// Pops the entry of least error as `(face, slot)`.
    #[inline]
    pub fn pop(&mut self) -> Option<(u32, u8)> {
        self.heap.pop().map(|Reverse(key)| {
            let low = key as u32;
            (low >> 2, (low & 3) as u8)
        })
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
        q.push(f64::NAN, 1, 0);
        q.push(0.0, 100, 1);
        let order: Vec<_> = std::iter::from_fn(|| q.pop()).collect();
        assert_eq!(order, vec![(100, 1), (3, 0), (9, 2), (7, 1), (1, 0)]);
    }
}
