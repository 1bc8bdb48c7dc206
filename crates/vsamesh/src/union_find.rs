//! Disjoint sets over `0..n` (union–find with path halving): the one used for corner fans,
//! boundary loops, components and vertex-star groups across the crate.

/// Disjoint sets over `0..n`; the smaller id becomes the root, so roots are deterministic.
#[derive(Debug, Clone, Default)]
pub(crate) struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    /// `n` singletons.
    pub(crate) fn new(n: usize) -> Self {
        let mut u = Self::default();
        u.reset(n);
        u
    }

    /// Back to `n` singletons, keeping the allocation (for reuse in loops).
    pub(crate) fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n as u32);
    }

    /// The root of `x`'s set.
    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grand = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grand;
            x = grand;
        }
        x
    }

    /// Joins the sets of `a` and `b`; `true` if they were different.
    pub(crate) fn union(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        self.parent[hi as usize] = lo;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_match_a_brute_force_labelling() {
        let pairs = [(0, 5), (5, 9), (2, 3), (9, 1), (7, 7), (3, 8)];
        let mut u = UnionFind::new(10);
        let mut label: Vec<u32> = (0..10).collect();
        for &(a, b) in &pairs {
            let joined = u.union(a, b);
            let (la, lb) = (label[a as usize], label[b as usize]);
            assert_eq!(joined, la != lb);
            for l in label.iter_mut() {
                if *l == la.max(lb) {
                    *l = la.min(lb);
                }
            }
        }
        for x in 0..10 {
            assert_eq!(u.find(x), label[x as usize], "{x}");
        }
        u.reset(3);
        assert_eq!((u.find(0), u.find(1), u.find(2)), (0, 1, 2));
    }
}
