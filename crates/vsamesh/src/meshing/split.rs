//! Splitting a region that covers a whole closed component (a sphere under one proxy): it has
//! no boundary, hence no chord polygon to triangulate. It is split into connected parts, each
//! with its own plane (area-weighted mean normal through the area centroid) for anchor
//! placement; the output faces keep the original proxy id. (Regions that merely fold over
//! their plane need no split: flips are checked against the surface each face replaces.)
//!
//! The split is a two-proxy L²,¹ Lloyd clustering inside the region (paper §3 in miniature):
//! seeds at the face deviating most from the mean normal and the face most opposite to it,
//! then [`LLOYD_ITERATIONS`] rounds of flooding by `‖n_f − N_s‖²` and refitting. Both parts
//! are connected and non-empty.
//!
//! Cost: O(R log R) for a region of R faces.

use super::surface::{Surface, NONE};
use crate::geometry::Plane;
use crate::geometry::{self, Vec3};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Lloyd rounds of the two-part split.
pub const LLOYD_ITERATIONS: usize = 3;

/// Area-weighted centroid and mean unit normal of `faces`, or `fallback`'s normal when the
/// normals cancel.
pub(crate) fn fit(surf: &Surface, faces: &[u32], fallback: Vec3) -> Plane {
    let mut area_vec = [0.0; 3];
    let mut centroid = [0.0; 3];
    let mut area = 0.0;
    for &f in faces {
        let c = corners(surf, f);
        let av = geometry::triangle_area_vector(c[0], c[1], c[2]);
        let a = geometry::norm(av);
        area_vec = geometry::add(area_vec, av);
        let g = geometry::scale(geometry::add(geometry::add(c[0], c[1]), c[2]), 1.0 / 3.0);
        centroid = geometry::add(centroid, geometry::scale(g, a));
        area += a;
    }
    let center = if area > 0.0 {
        geometry::scale(centroid, 1.0 / area)
    } else {
        corners(surf, faces[0])[0]
    };
    Plane {
        point: center,
        normal: geometry::normalize(area_vec).unwrap_or(fallback),
    }
}

fn corners(surf: &Surface, f: u32) -> [Vec3; 3] {
    [0, 1, 2].map(|i| surf.pos[surf.cv[3 * f as usize + i] as usize])
}

/// Smallest dot product of a (non-degenerate) face normal of `faces` with `n`.
pub(crate) fn min_alignment(surf: &Surface, faces: &[u32], n: Vec3) -> f64 {
    faces
        .iter()
        .filter_map(|&f| {
            let c = corners(surf, f);
            geometry::normalize(geometry::triangle_area_vector(c[0], c[1], c[2]))
        })
        .map(|m| geometry::dot(m, n))
        .fold(1.0, f64::min)
}

/// Splits the connected face set `faces` (ascending) into parts until every part's face
/// normals are within `acos(`[`ALIGNMENT`]`)` of its mean normal, or it has a single face, or
/// [`MAX_DEPTH`] halvings were made (at least one halving). Returns the parts, each connected
/// and ascending.
/// `local` is scratch space: `#F` entries, all [`NONE`] on entry and on return.
pub(crate) fn split_region(
    surf: &Surface,
    faces: &[u32],
    fallback: Vec3,
    local: &mut [u32],
) -> Vec<Vec<u32>> {
    let mut out = Vec::new();
    let mut stack = vec![(faces.to_vec(), 0usize)];
    while let Some((part, depth)) = stack.pop() {
        let plane = fit(surf, &part, fallback);
        let done = depth > 0
            && (depth >= MAX_DEPTH || min_alignment(surf, &part, plane.normal) >= ALIGNMENT);
        match (done, split_faces(surf, &part, fallback, local)) {
            (false, Some(second)) => {
                for &f in &second {
                    local[f as usize] = 0;
                }
                let first: Vec<u32> = part
                    .iter()
                    .copied()
                    .filter(|&f| local[f as usize] == NONE)
                    .collect();
                for &f in &second {
                    local[f as usize] = NONE;
                }
                stack.push((second, depth + 1));
                stack.push((first, depth + 1));
            }
            _ => out.push(part),
        }
    }
    out
}

/// Target alignment of a split part: every face normal within about 72° of the part's normal.
pub const ALIGNMENT: f64 = 0.3;

/// Most halvings of one region per meshing attempt.
pub const MAX_DEPTH: usize = 4;

/// Splits the connected face set `faces` (ascending) into two connected parts; returns the
/// faces of the second part (ascending), or `None` for a single face.
fn split_faces(
    surf: &Surface,
    faces: &[u32],
    fallback: Vec3,
    scratch: &mut [u32],
) -> Option<Vec<u32>> {
    if faces.len() < 2 {
        return None;
    }
    for (i, &f) in faces.iter().enumerate() {
        scratch[f as usize] = i as u32;
    }
    let result = split_indexed(surf, faces, fallback, scratch);
    for &f in faces {
        scratch[f as usize] = NONE;
    }
    result
}

/// [`split_faces`] with `scratch[f]` = index of `f` in `faces` (NONE for other faces).
fn split_indexed(
    surf: &Surface,
    faces: &[u32],
    fallback: Vec3,
    scratch: &[u32],
) -> Option<Vec<u32>> {
    let local = |f: u32| {
        let i = scratch[f as usize];
        (i != NONE).then_some(i as usize)
    };
    let n = faces.len();
    let normals: Vec<Vec3> = faces
        .iter()
        .map(|&f| {
            let c = corners(surf, f);
            geometry::normalize(geometry::triangle_area_vector(c[0], c[1], c[2]))
                .unwrap_or([0.0; 3])
        })
        .collect();
    let areas: Vec<f64> = faces
        .iter()
        .map(|&f| {
            let c = corners(surf, f);
            geometry::norm(geometry::triangle_area_vector(c[0], c[1], c[2]))
        })
        .collect();
    let mean = fit(surf, faces, fallback).normal;
    let argmin = |score: &dyn Fn(usize) -> f64| {
        (0..n)
            .min_by(|&a, &b| score(a).total_cmp(&score(b)))
            .unwrap_or(0)
    };
    let s0 = argmin(&|i| geometry::dot(normals[i], mean));
    let mut s1 = argmin(&|i| geometry::dot(normals[i], normals[s0]));
    if s1 == s0 || geometry::dot(normals[s1], normals[s0]) > 1.0 - 1e-12 {
        // uniform normals: split by distance instead
        let c0 = corners(surf, faces[s0])[0];
        s1 = argmin(&|i| -geometry::distance(corners(surf, faces[i])[0], c0));
    }
    if s1 == s0 {
        return None;
    }
    let mut seeds = [s0, s1];
    let mut side_normal = [normals[s0], normals[s1]];
    let mut side = vec![NONE; n];
    let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
    for _ in 0..LLOYD_ITERATIONS {
        // flood by L2,1 error from the two seeds
        side.fill(NONE);
        heap.clear();
        for (s, &seed) in seeds.iter().enumerate() {
            heap.push(Reverse((0, seed as u32, s as u32)));
        }
        while let Some(Reverse((_, i, s))) = heap.pop() {
            if side[i as usize] != NONE {
                continue;
            }
            side[i as usize] = s;
            for k in 0..3 {
                let o = surf.opp[3 * faces[i as usize] as usize + k];
                if o == NONE {
                    continue;
                }
                if let Some(j) = local(o / 3) {
                    if side[j] == NONE {
                        let e = areas[j]
                            * geometry::norm2(geometry::sub(normals[j], side_normal[s as usize]));
                        heap.push(Reverse((e.to_bits(), j as u32, s)));
                    }
                }
            }
        }
        // refit the two normals, move the seeds to their best faces
        for s in 0..2 {
            let mut sum = [0.0; 3];
            for i in 0..n {
                if side[i] == s as u32 {
                    sum = geometry::add(sum, geometry::scale(normals[i], areas[i]));
                }
            }
            side_normal[s] = geometry::normalize(sum).unwrap_or(side_normal[s]);
            let best = (0..n).filter(|&i| side[i] == s as u32).min_by(|&a, &b| {
                let ea = geometry::norm2(geometry::sub(normals[a], side_normal[s]));
                let eb = geometry::norm2(geometry::sub(normals[b], side_normal[s]));
                ea.total_cmp(&eb)
            });
            if let Some(b) = best {
                seeds[s] = b;
            }
        }
    }
    let second: Vec<u32> = (0..n).filter(|&i| side[i] == 1).map(|i| faces[i]).collect();
    if second.is_empty() || second.len() == n {
        return None;
    }
    Some(second)
}
