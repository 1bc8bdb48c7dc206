//! The flooding priority queue: a 4-ary min-heap of packed `u64` keys behind a small sorted
//! look-ahead buffer.
//!
//! An entry is one `u64`: the error as `f32` bits (non-negative floats order like their bit
//! patterns) in the high 32 bits, then the face id (30 bits) and the slot (2 bits) of the edge
//! through which the face was reached. The label is not stored: it is the label of the face
//! across that edge, which never changes during a flood. Ties are broken by face id, then slot,
//! so the order is total and the flood deterministic.
//!
//! A 4-ary heap halves the depth of a binary heap and keeps the four children of a node in one
//! cache line (32 bytes), which is what a pop-heavy workload wants.
//!
//! The flood is bound by memory latency: a face popped long after it was pushed has left the
//! cache. The look-ahead buffer holds the least [`AHEAD`] entries or fewer, sorted, every one
//! ≤ every heap entry, so the pop order is exactly the heap's; its point is that the faces it
//! holds are known several pops before they are popped, which lets the caller prefetch them
//! (the `on_enter` hook of [`FloodQueue::pop`], and [`FloodQueue::peek`]).

/// Capacity of the look-ahead buffer.
const AHEAD: usize = 32;
/// The buffer is refilled from the heap when it holds fewer entries than this.
const LOW: usize = 16;

/// Min-priority queue of `(error, face, slot)` entries packed into `u64` keys.
#[derive(Debug, Default, Clone)]
pub struct FloodQueue {
    heap: Vec<u64>,
    /// The least entries, sorted descending (the next to pop is `ahead[len - 1]`).
    ahead: [u64; AHEAD],
    len: usize,
}

/// The high half of an entry's key: the error's bits, NaN as +∞ (so it can never corrupt the
/// order), negatives as 0.
#[inline]
pub fn error_key(error: f32) -> u32 {
    if error >= 0.0 {
        error.to_bits()
    } else if error.is_nan() {
        f32::INFINITY.to_bits()
    } else {
        0
    }
}

#[inline]
fn pack_key(error_key: u32, face: u32, slot: u8) -> u64 {
    (u64::from(error_key) << 32) | (u64::from(face) << 2) | u64::from(slot)
}

#[inline]
fn unpack(key: u64) -> (u32, u8) {
    let low = key as u32;
    (low >> 2, (low & 3) as u8)
}

impl FloodQueue {
    /// An empty queue.
    pub fn new() -> Self {
        Self::default()
    }

    /// Removes every entry, keeping the allocation.
    pub fn clear(&mut self) {
        self.heap.clear();
        self.len = 0;
    }

    /// Pushes face `face` (< 2³⁰) reached through edge slot `slot` (< 3) with priority `error`.
    #[cfg(test)]
    pub fn push(&mut self, error: f32, face: u32, slot: u8) {
        self.push_key(error_key(error), face, slot);
    }

    /// [`FloodQueue::push`] with the error already as `error_key`.
    #[inline]
    pub fn push_key(&mut self, error_key: u32, face: u32, slot: u8) {
        let key = pack_key(error_key, face, slot);
        if self.len == 0 || key >= self.ahead[0] {
            self.heap_push(key);
            return;
        }
        if self.len == AHEAD {
            // the buffer's greatest entry is ≤ every heap entry: it becomes the heap's least
            self.heap_push(self.ahead[0]);
            self.ahead.copy_within(1..AHEAD, 0);
            self.len -= 1;
        }
        let mut i = self.len;
        while i > 0 && self.ahead[i - 1] < key {
            self.ahead[i] = self.ahead[i - 1];
            i -= 1;
        }
        self.ahead[i] = key;
        self.len += 1;
    }

    /// Pops the entry of least error as `(face, slot)`. `on_enter` is called with each face
    /// that moves from the heap into the look-ahead buffer (it will be popped within
    /// `AHEAD` pops unless smaller entries are pushed meanwhile).
    #[inline]
    pub fn pop(&mut self, on_enter: impl FnMut(u32)) -> Option<(u32, u8)> {
        if self.len < LOW {
            self.refill(on_enter);
            if self.len == 0 {
                return None;
            }
        }
        self.len -= 1;
        Some(unpack(self.ahead[self.len]))
    }

    /// The face that will be popped after `d` more pops (if no smaller entry is pushed), when
    /// the look-ahead buffer knows it.
    #[inline]
    pub fn peek(&self, d: usize) -> Option<u32> {
        (d < self.len).then(|| unpack(self.ahead[self.len - 1 - d]).0)
    }

    #[inline(never)]
    fn refill(&mut self, mut on_enter: impl FnMut(u32)) {
        let m = (AHEAD - self.len).min(self.heap.len());
        if m == 0 {
            return;
        }
        self.ahead.copy_within(0..self.len, m);
        for j in (0..m).rev() {
            let key = self.heap_pop();
            on_enter(unpack(key).0);
            self.ahead[j] = key;
        }
        self.len += m;
    }

    #[inline]
    fn heap_push(&mut self, key: u64) {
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

    /// Removes and returns the heap's least key; the heap must not be empty.
    #[inline]
    fn heap_pop(&mut self) -> u64 {
        let h = &mut self.heap;
        let top = h[0];
        let last = h.pop().unwrap_or(top);
        let n = h.len();
        if n == 0 {
            return top;
        }
        let mut i = 0;
        loop {
            let c = 4 * i + 1;
            // the least of up to four children (keys are distinct but for equal entries of
            // the unfiltered flood, which are interchangeable, so the pop order is the same
            // whichever of two equal children moves up)
            let (m, mk) = if let Some(ch) = h.get(c..c + 4) {
                // branch-free (the comparisons are coin flips a predictor cannot learn):
                // the least of each pair, then of the two winners, and its index by
                // arithmetic on the comparison bits
                let low = usize::from(ch[1] < ch[0]);
                let high = 2 + usize::from(ch[3] < ch[2]);
                let (k_low, k_high) = (ch[0].min(ch[1]), ch[2].min(ch[3]));
                let pick = usize::from(k_high < k_low);
                (c + low + pick * (high - low), k_low.min(k_high))
            } else if c < n {
                let mut m = c;
                let mut mk = h[c];
                for (j, &key) in h[c + 1..n].iter().enumerate() {
                    if key < mk {
                        mk = key;
                        m = c + 1 + j;
                    }
                }
                (m, mk)
            } else {
                break;
            };
            if mk >= last {
                break;
            }
            h[i] = mk;
            i = m;
        }
        h[i] = last;
        top
    }

    /// Number of entries.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.heap.len() + self.len
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pack(error: f32, face: u32, slot: u8) -> u64 {
        pack_key(error_key(error), face, slot)
    }

    #[test]
    fn pops_in_error_then_face_order() {
        let mut q = FloodQueue::new();
        q.push(0.5, 7, 1);
        q.push(0.25, 9, 2);
        q.push(0.25, 3, 0);
        q.push(f32::NAN, 1, 0);
        q.push(0.0, 100, 1);
        let order: Vec<_> = std::iter::from_fn(|| q.pop(|_| ())).collect();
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
        let popped: Vec<(u32, u8)> = std::iter::from_fn(|| q.pop(|_| ())).collect();
        let expected: Vec<(u32, u8)> = all
            .iter()
            .map(|&k| ((k as u32) >> 2, (k as u32 & 3) as u8))
            .collect();
        assert_eq!(popped, expected);
    }

    #[test]
    fn interleaved_pushes_and_pops_match_a_sorted_set() {
        let mut q = FloodQueue::new();
        let mut reference = std::collections::BTreeSet::new();
        let mut s = 7u64;
        let mut face = 0u32;
        for _ in 0..20000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // bursts of pushes (some tiny, landing in the buffer) and of pops
            if (s >> 60) < 9 {
                let e = ((s >> 33) % 500) as f32 / 64.0;
                let slot = ((s >> 20) % 3) as u8;
                q.push(e, face, slot);
                reference.insert(pack(e, face, slot));
                face += 1;
            } else {
                let want = reference.pop_first().map(unpack);
                if let Some(d) = reference.iter().nth(3) {
                    if let Some(p) = q.peek(4) {
                        assert_eq!(p, unpack(*d).0);
                    }
                }
                assert_eq!(q.pop(|_| ()), want);
            }
            assert_eq!(q.len(), reference.len());
        }
        while let Some(k) = reference.pop_first() {
            assert_eq!(q.pop(|_| ()), Some(unpack(k)));
        }
        assert!(q.pop(|_| ()).is_none());
    }
}
