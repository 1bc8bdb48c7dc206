//! Morton (Z-order) ordering of faces by centroid.
//!
//! Flooding touches faces in spatially coherent waves; storing faces along a Z-order curve keeps
//! neighbours close in memory. The order depends only on geometry (ties by input index), so it
//! also makes results independent of how the input file happens to order its faces.

use crate::geometry::Vec3;
use rayon::prelude::*;

/// Spreads the low 21 bits of `x` so that there are two zero bits between consecutive bits.
#[inline]
fn spread(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Returns the permutation `perm` (new position → original index) that sorts `points` along
/// a Morton curve over their bounding box.
pub fn morton_order(points: &[Vec3]) -> Vec<u32> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let extent = (0..3).map(|d| hi[d] - lo[d]).fold(0.0, f64::max);
    let scale = if extent > 0.0 {
        ((1u64 << 21) - 1) as f64 / extent
    } else {
        0.0
    };
    let keyed: Vec<(u64, u32)> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let q = |d: usize| (((p[d] - lo[d]) * scale) as u64).min((1 << 21) - 1);
            (
                spread(q(0)) | (spread(q(1)) << 1) | (spread(q(2)) << 2),
                i as u32,
            )
        })
        .collect();
    // keys have 63 bits: bucketed by their top ≈ log2(#points) bits
    let bits = (usize::BITS - points.len().leading_zeros()).clamp(1, 20);
    let shift = 63 - bits;
    let keyed = crate::sort::bucket_sort(&keyed, 1 << bits, |&(key, _)| (key >> shift) as usize);
    keyed.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_interleaves() {
        assert_eq!(spread(0b101), 0b1000001);
        let p = vec![[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert_eq!(morton_order(&p), vec![1, 2, 0]);
    }
}
