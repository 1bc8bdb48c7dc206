//! Normal-field smoothing (paper §3.5, "Smoothing the Normal Field").
//!
//! For every face, a local flooding from that face alone collects the most similar connected
//! neighbourhood: faces are popped by increasing angle to the seed normal, accepted while the
//! angle stays below `angle_degrees` and until `max_faces` are collected. The face's normal is
//! replaced by the area-weighted average of the collected normals. The process is not
//! iterative (each face reads only original normals) and, since it never crosses a crease
//! sharper than the threshold, it preserves normal discontinuities.
//!
//! Cost: O(F · m log m) for `m = max_faces`; faces are processed in parallel, results do not
//! depend on the number of threads.

use crate::geometry::{self, Vec3};
use crate::mesh::topology::NO_FACE;
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Default of [`SmoothingOptions::angle_degrees`] (the paper's).
pub const DEFAULT_ANGLE_DEGREES: f64 = 10.0;
/// Default of [`SmoothingOptions::max_faces`].
pub const DEFAULT_MAX_FACES: usize = 20;

/// Options of [`smooth_normals`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SmoothingOptions {
    /// Largest angle between a collected face's normal and the seed's, in degrees.
    /// Default 10 (the paper's), range (0, 180].
    pub angle_degrees: f64,
    /// Most faces collected per neighbourhood, seed included. Default 20, range ≥ 1.
    pub max_faces: usize,
}

impl Default for SmoothingOptions {
    fn default() -> Self {
        Self {
            angle_degrees: DEFAULT_ANGLE_DEGREES,
            max_faces: DEFAULT_MAX_FACES,
        }
    }
}

/// Returns the smoothed normals (`#F`) from unit `normals`, face `areas` and the face
/// adjacency `neighbors` (as in [`crate::mesh::topology::Topology::neighbors`]). Zero normals
/// (degenerate faces) stay zero and are never collected.
pub fn smooth_normals(
    normals: &[Vec3],
    areas: &[f64],
    neighbors: &[[u32; 3]],
    options: &SmoothingOptions,
) -> Vec<Vec3> {
    let cos_limit = options.angle_degrees.to_radians().cos();
    let cap = options.max_faces.max(1);
    normals
        .par_iter()
        .enumerate()
        .map_init(
            || (BinaryHeap::new(), Vec::new()),
            |(heap, visited): &mut (BinaryHeap<(Reverse<u64>, u32)>, Vec<u32>), (f, &n0)| {
                if geometry::norm2(n0) == 0.0 {
                    return n0;
                }
                heap.clear();
                visited.clear();
                visited.push(f as u32);
                let mut sum = geometry::scale(n0, areas[f]);
                let mut taken = 1;
                let push = |g: u32, heap: &mut BinaryHeap<_>, visited: &mut Vec<u32>| {
                    if g == NO_FACE || visited.contains(&g) {
                        return;
                    }
                    visited.push(g);
                    let c = geometry::dot(normals[g as usize], n0);
                    if c >= cos_limit && geometry::norm2(normals[g as usize]) > 0.0 {
                        // priority: 1 - cos (angle), as f64 bits (non-negative: orders like value)
                        heap.push((Reverse((1.0 - c).max(0.0).to_bits()), g));
                    }
                };
                for &g in &neighbors[f] {
                    push(g, heap, visited);
                }
                while taken < cap {
                    let Some((_, g)) = heap.pop() else { break };
                    let gi = g as usize;
                    sum = geometry::add(sum, geometry::scale(normals[gi], areas[gi]));
                    taken += 1;
                    for &h in &neighbors[gi] {
                        push(h, heap, visited);
                    }
                }
                geometry::normalize(sum).unwrap_or(n0)
            },
        )
        .collect()
}
