//! A bucket sort for the large key sorts of loading and set-up (half-edges by edge, faces by
//! Morton code, vertices by position): a counting sort on a leading part of the key, then a
//! comparison sort inside each (small) bucket. Linear passes instead of `log n` partitioning
//! passes over the whole array, and every bucket sort runs in cache.

/// Sorts `items` as `items.sort_unstable()` would, given `bucket(item) < buckets` that never
/// decreases along that order (a leading part of the key). Items must be pairwise distinct
/// (e.g. they carry their own index), so that the result is the one sorted order.
pub(crate) fn bucket_sort<T: Ord + Copy>(
    items: &[T],
    buckets: usize,
    bucket: impl Fn(&T) -> usize,
) -> Vec<T> {
    let mut start = vec![0u32; buckets + 1];
    for t in items {
        start[bucket(t) + 1] += 1;
    }
    for b in 0..buckets {
        start[b + 1] += start[b];
    }
    let mut out = items.to_vec();
    let mut next = start.clone();
    for &t in items {
        let slot = &mut next[bucket(&t)];
        out[*slot as usize] = t;
        *slot += 1;
    }
    for w in start.windows(2) {
        let run = &mut out[w[0] as usize..w[1] as usize];
        if run.len() > 1 {
            run.sort_unstable();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_sort_unstable() {
        let mut s = 12345u64;
        let items: Vec<(u64, u32)> = (0..5000u32)
            .map(|i| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                ((s >> 40) % 3000, i)
            })
            .collect();
        let mut want = items.clone();
        want.sort_unstable();
        assert_eq!(bucket_sort(&items, 300, |&(k, _)| (k / 10) as usize), want);
        assert_eq!(bucket_sort(&items, 1, |_| 0), want);
        assert!(bucket_sort::<(u64, u32)>(&[], 4, |_| 0).is_empty());
    }
}
