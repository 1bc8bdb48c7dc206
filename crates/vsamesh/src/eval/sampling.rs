//! Deterministic surface samples of a triangle mesh: area-uniform points on its faces, and
//! points evenly spaced along its edges.
//!
//! Faces, stratified by triangle (systematic sampling along the cumulative area
//! `C_f = Σ_{g ≤ f} a_g` of total `A`): with one random offset `u ∈ [0, 1)`, face `f` receives
//! `⌊n C_f / A + u⌋ − ⌊n C_{f−1} / A + u⌋` samples, which is `⌊n a_f / A⌋` or `⌈n a_f / A⌉` —
//! exactly `n` in total, and every face with more than `A / n` of area is hit. Inside a face the
//! points are uniform (the parallelogram fold of two uniform numbers).
//!
//! Edges (the edge sampling of Metro: P. Cignoni, C. Rocchini, R. Scopigno, "Metro: measuring
//! error on simplified surfaces", 1998): the distinct edges laid end to end in a fixed order,
//! total length `L`, carry `n` points spaced exactly `L / n` apart, the first at `(1 − u) L / n`
//! (the same systematic rule, lengths for areas): every point of an edge lies within `L / (2n)`
//! of a sample or of one of the edge's two ends.
//!
//! The random numbers come from a counter-based generator (SplitMix64 of `seed`, face and sample
//! index), so the samples are the same whatever the number of threads and are generated in
//! parallel; it is a few lines, and a crate RNG would need one stream per face to do the same.

use super::EvalError;
use crate::geometry::{self, Vec3};
use crate::mesh::halfedge::{half_edge, HalfEdges};
use crate::mesh::TriMesh;
use rayon::prelude::*;

/// Points sampled on a surface, with the face each lies on.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    /// `n` points on the surface.
    pub points: Vec<Vec3>,
    /// `n` input face indices, `faces[i]` holding `points[i]`; non-decreasing.
    pub faces: Vec<u32>,
}

/// Samples `count` points area-uniformly on `mesh`, stratified by triangle, deterministic in
/// `seed`. Fails with [`EvalError::ZeroArea`] when the mesh has no area. O(F + n).
pub fn sample_surface(mesh: &TriMesh, count: usize, seed: u64) -> Result<Samples, EvalError> {
    let nf = mesh.num_faces();
    let areas: Vec<f64> = (0..nf).into_par_iter().map(|f| mesh.face_area(f)).collect();
    let total: f64 = areas.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return Err(EvalError::ZeroArea {
            mesh: "input",
            area: total,
        });
    }
    let offsets = strata(&areas, total, count, uniform(mix(seed, u64::MAX, 0)));
    let mut points = vec![[0.0; 3]; count];
    let mut faces = vec![0u32; count];
    // split the output at face boundaries so each face writes its own slice in parallel
    let mut jobs = Vec::with_capacity(nf);
    let mut rest_p: &mut [Vec3] = &mut points;
    let mut rest_f: &mut [u32] = &mut faces;
    for f in 0..nf {
        let n = offsets[f + 1] - offsets[f];
        if n == 0 {
            continue;
        }
        let (p, tail_p) = rest_p.split_at_mut(n);
        let (q, tail_f) = rest_f.split_at_mut(n);
        rest_p = tail_p;
        rest_f = tail_f;
        jobs.push((f, p, q));
    }
    jobs.into_par_iter().for_each(|(f, p, q)| {
        let [a, b, c] = mesh.corners(f);
        let ab = geometry::sub(b, a);
        let ac = geometry::sub(c, a);
        for (j, (pt, face)) in p.iter_mut().zip(q.iter_mut()).enumerate() {
            let mut s = uniform(mix(seed, f as u64, 2 * j as u64));
            let mut t = uniform(mix(seed, f as u64, 2 * j as u64 + 1));
            if s + t > 1.0 {
                s = 1.0 - s;
                t = 1.0 - t;
            }
            *pt = geometry::add(
                a,
                geometry::add(geometry::scale(ab, s), geometry::scale(ac, t)),
            );
            *face = f as u32;
        }
    });
    Ok(Samples { points, faces })
}

/// Where `count` systematic samples fall among items of the given non-negative `weights`
/// (total `total > 0`): `#items + 1` non-decreasing offsets from 0 to `count`, item `i` holding
/// the samples `offsets[i]..offsets[i + 1]` — those `j` with `⌊n C_{i−1} / W + u⌋ ≤ j <
/// ⌊n C_i / W + u⌋` for the cumulative weights `C`.
fn strata(weights: &[f64], total: f64, count: usize, u: f64) -> Vec<usize> {
    // samples before cumulative weight C: ⌊C n / W + u⌋ (strata of width W / n, offset by u)
    let per_weight = count as f64 / total;
    let mut offsets = Vec::with_capacity(weights.len() + 1);
    offsets.push(0usize);
    let mut cumulative = 0.0;
    let mut taken = 0usize;
    for &w in weights {
        cumulative += w;
        let upto = ((cumulative * per_weight + u).floor() as usize).min(count);
        taken = taken.max(upto);
        offsets.push(taken);
    }
    // rounding may leave the last stratum unassigned: give it to the last item with weight
    if taken < count {
        if let Some(last) = weights.iter().rposition(|&w| w > 0.0) {
            for o in &mut offsets[last + 1..] {
                *o = count;
            }
        }
    }
    offsets
}

/// The distinct undirected edges of `mesh` (pairs of different vertex indices used by a
/// face), `[lower, higher]`, sorted. O(F + V).
pub fn distinct_edges(mesh: &TriMesh) -> Vec<[u32; 2]> {
    let tris = mesh.triangles();
    let half = HalfEdges::with_faces(tris, mesh.num_vertices(), |_| true);
    half.edges()
        .map(|entries| {
            let h = half_edge(entries[0]) as usize;
            let (a, b) = (tris[h / 3][h % 3], tris[h / 3][(h % 3 + 1) % 3]);
            [a.min(b), a.max(b)]
        })
        .collect()
}

/// Points evenly spaced along the edges of a mesh ([`sample_edges`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EdgeSamples {
    /// `n` points on the edges.
    pub points: Vec<Vec3>,
    /// `n` indices into `edges`: `edge_of[i]` holds `points[i]`; non-decreasing.
    pub edge_of: Vec<u32>,
    /// The distinct edges ([`distinct_edges`]) as their end positions.
    pub edges: Vec<[Vec3; 2]>,
    /// Distance between consecutive samples along the edges laid end to end (`L / n`).
    pub spacing: f64,
}

/// Samples `count` points evenly spaced along the distinct edges of `mesh` ([`distinct_edges`]
/// laid end to end, spacing `L / count` for the total length `L`, offset by a random fraction
/// of the spacing), deterministic in `seed`. Fails with [`EvalError::NoEdgeLength`] when the
/// total length is not finite and positive (and `count > 0`). O(F + V + n).
pub fn sample_edges(mesh: &TriMesh, count: usize, seed: u64) -> Result<EdgeSamples, EvalError> {
    if count == 0 {
        return Ok(EdgeSamples::default());
    }
    let p = mesh.positions();
    let edges: Vec<[Vec3; 2]> = distinct_edges(mesh)
        .into_iter()
        .map(|e| e.map(|v| p[v as usize]))
        .collect();
    let lengths: Vec<f64> = edges
        .par_iter()
        .map(|&[a, b]| geometry::distance(a, b))
        .collect();
    let total: f64 = lengths.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return Err(EvalError::NoEdgeLength {
            mesh: "input",
            length: total,
        });
    }
    let u = uniform(mix(seed, u64::MAX, 1));
    let offsets = strata(&lengths, total, count, u);
    // sample j lies at arc length (j + 1 − u) L / n along the edges laid end to end
    let spacing = total / count as f64;
    let mut starts = Vec::with_capacity(edges.len());
    let mut cumulative = 0.0;
    for &l in &lengths {
        starts.push(cumulative);
        cumulative += l;
    }
    let mut points = vec![[0.0; 3]; count];
    let mut edge_of = vec![0u32; count];
    let mut jobs = Vec::with_capacity(edges.len());
    let (mut rest_p, mut rest_e): (&mut [Vec3], &mut [u32]) = (&mut points, &mut edge_of);
    for e in 0..edges.len() {
        let n = offsets[e + 1] - offsets[e];
        if n == 0 {
            continue;
        }
        let (mine_p, tail_p) = rest_p.split_at_mut(n);
        let (mine_e, tail_e) = rest_e.split_at_mut(n);
        rest_p = tail_p;
        rest_e = tail_e;
        jobs.push((e, mine_p, mine_e));
    }
    jobs.into_par_iter().for_each(|(e, out, of)| {
        let [a, b] = edges[e];
        for (i, (pt, o)) in out.iter_mut().zip(of.iter_mut()).enumerate() {
            let j = offsets[e] + i;
            let along = (j as f64 + 1.0 - u) * spacing - starts[e];
            let t = (along / lengths[e]).clamp(0.0, 1.0);
            *pt = lerp(a, b, t);
            *o = e as u32;
        }
    });
    Ok(EdgeSamples {
        points,
        edge_of,
        edges,
        spacing,
    })
}

/// The point `(1 − t) a + t b`: exactly `a` at `t = 0` and `b` at `t = 1` (where
/// `a + t (b − a)` may round past `b`).
#[inline]
pub(crate) fn lerp(a: Vec3, b: Vec3, t: f64) -> Vec3 {
    geometry::add(geometry::scale(a, 1.0 - t), geometry::scale(b, t))
}

/// The distinct vertices referenced by a face, in increasing index order.
pub fn referenced_vertices(mesh: &TriMesh) -> Vec<Vec3> {
    let mut used = vec![false; mesh.num_vertices()];
    for t in mesh.triangles() {
        for &v in t {
            used[v as usize] = true;
        }
    }
    mesh.positions()
        .iter()
        .zip(used)
        .filter_map(|(&p, u)| u.then_some(p))
        .collect()
}

/// SplitMix64 finalizer over a combination of the three inputs.
#[inline]
fn mix(seed: u64, a: u64, b: u64) -> u64 {
    let mut z = seed
        .wrapping_add(a.wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add(b.wrapping_mul(0xD1B5_4A32_D192_ED03))
        .wrapping_add(0x632B_E59B_D9B4_E019);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform in `[0, 1)` from 53 random bits.
#[inline]
fn uniform(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn counts_are_exact_and_stratified() {
        let mesh = shapes::icosphere(2);
        let total = mesh.area();
        for n in [1usize, 7, 1000, 12345] {
            let s = sample_surface(&mesh, n, 3).unwrap();
            assert_eq!(s.points.len(), n);
            let mut per_face = vec![0usize; mesh.num_faces()];
            for &f in &s.faces {
                per_face[f as usize] += 1;
            }
            for (f, &k) in per_face.iter().enumerate() {
                let share = n as f64 * mesh.face_area(f) / total;
                assert!(
                    k as f64 >= share.floor() - 1e-9 && k as f64 <= share.ceil() + 1e-9,
                    "face {f}: {k} samples for a share of {share}"
                );
            }
        }
    }

    #[test]
    fn points_lie_on_their_face_and_are_deterministic() {
        let mesh = shapes::torus(2.0, 0.5, 16, 8);
        let s = sample_surface(&mesh, 5000, 11).unwrap();
        for (p, &f) in s.points.iter().zip(&s.faces) {
            let [a, b, c] = mesh.corners(f as usize);
            let d2 = super::super::distance::point_triangle_distance2(*p, a, b, c);
            assert!(d2 < 1e-24);
        }
        assert_eq!(s, sample_surface(&mesh, 5000, 11).unwrap());
        assert_ne!(s.points, sample_surface(&mesh, 5000, 12).unwrap().points);
    }

    #[test]
    fn edge_samples_are_evenly_spaced_along_the_distinct_edges() {
        let mesh = shapes::cube(2);
        let edges = distinct_edges(&mesh);
        // a closed genus-0 surface: E = V + F − 2 (Euler)
        assert_eq!(edges.len(), mesh.num_vertices() + mesh.num_faces() - 2);
        assert!(edges.windows(2).all(|w| w[0] < w[1]));
        let total: f64 = edges
            .iter()
            .map(|e| {
                geometry::distance(
                    mesh.positions()[e[0] as usize],
                    mesh.positions()[e[1] as usize],
                )
            })
            .sum();
        for n in [1usize, 10, 777, 5000] {
            let s = sample_edges(&mesh, n, 4).unwrap();
            assert_eq!(s.points.len(), n);
            assert!((s.spacing - total / n as f64).abs() < 1e-12 * s.spacing);
            assert!(s.edge_of.windows(2).all(|w| w[0] <= w[1]));
            for (i, (&p, &e)) in s.points.iter().zip(&s.edge_of).enumerate() {
                let [a, b] = s.edges[e as usize];
                let q = super::super::distance::closest_point_on_segment(p, a, b);
                assert!(geometry::distance(p, q) < 1e-12);
                // consecutive samples on one edge are one spacing apart
                if i > 0 && s.edge_of[i - 1] == e {
                    let d = geometry::distance(p, s.points[i - 1]);
                    assert!(
                        (d - s.spacing).abs() < 1e-9 * s.spacing,
                        "{d} vs {}",
                        s.spacing
                    );
                }
            }
            assert_eq!(s, sample_edges(&mesh, n, 4).unwrap());
        }
        assert_ne!(
            sample_edges(&mesh, 100, 1).unwrap().points,
            sample_edges(&mesh, 100, 2).unwrap().points
        );
        assert!(sample_edges(&mesh, 0, 0).unwrap().points.is_empty());
    }

    #[test]
    fn an_overflowing_edge_length_is_an_error() {
        let p = vec![[-1e308, 0.0, 0.0], [1e308, 0.0, 0.0], [0.0, 1e-300, 0.0]];
        let mesh = TriMesh::new(p, vec![[0, 1, 2]]).unwrap();
        assert!(matches!(
            sample_edges(&mesh, 10, 0),
            Err(EvalError::NoEdgeLength { .. })
        ));
    }

    #[test]
    fn zero_area_is_an_error_and_degenerate_faces_get_nothing() {
        let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let flat = TriMesh::new(p.clone(), vec![[0, 1, 2]]).unwrap();
        assert!(matches!(
            sample_surface(&flat, 10, 0),
            Err(EvalError::ZeroArea { .. })
        ));
        let mixed = TriMesh::new(p, vec![[0, 1, 2], [0, 1, 3], [1, 1, 2]]).unwrap();
        let s = sample_surface(&mixed, 100, 0).unwrap();
        assert!(s.faces.iter().all(|&f| f == 1));
    }
}
