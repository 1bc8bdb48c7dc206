//! Boundary relaxation: the fast alternative to re-flooding in a Lloyd iteration.
//!
//! A face on a region boundary moves to an adjacent region when that lowers the distortion of
//! the two regions, each with its best proxy for its new faces (Hartigan's rule for k-means,
//! rather than Lloyd's fixed-proxy one: it finds lower minima). The regions' least distortions
//! come in O(1) from their additive moments ([`Metric::energy`]), which every move updates; a
//! move puts the mover's neighbours back on the work list, so a boundary can travel many faces
//! in one call. Every move lowers the total distortion (by more than the rounding of the
//! closed forms), so the energy never rises and the loop ends. Only boundary faces are
//! visited, a small fraction of the mesh once regions are more than a few faces across.
//!
//! Connectivity is kept by a local test. A face with one neighbour in its own region can
//! always leave it (any path through it enters and leaves by that neighbour). A face with two
//! such neighbours leaves only if they are joined around their common corner by faces of the
//! region (a bounded walk around the vertex); otherwise it stays, which can only keep a
//! better move from happening, never disconnect a region. A face whose region has no other
//! face next to it (the region's last face) never moves, so no region empties. Over extra
//! neighbours ([`crate::graph`]) a face with two or more own-region neighbours, one of them an
//! extra one, leaves only if a bounded breadth-first search inside its region, not through it,
//! reaches all of them from the first.
//!
//! The face order is fixed (Morton order, then the order in which moves put faces back on the
//! list), so the result is deterministic and independent of the number of threads.

use super::CHUNK;
use crate::graph::Neighbours;
use crate::mesh::topology::NO_FACE;
use crate::metric::{FaceData, Metric, Moments};
use rayon::prelude::*;

/// Faces walked around a corner before the connectivity test gives up (and the face stays).
const FAN_LIMIT: usize = 32;
/// Elements the breadth-first connectivity test over extra neighbours visits before it gives
/// up (and the element stays).
const SEARCH_LIMIT: usize = 256;

/// Reusable buffers of [`relax`] (allocated once per mesh).
#[derive(Debug, Clone, Default)]
pub struct RelaxScratch {
    work: Vec<u32>,
    queued: Vec<bool>,
    delta: Vec<Moments>,
    changed: Vec<u32>,
    energy: Vec<f64>,
    /// Memo across calls: the move count (`clock`) when each face was last evaluated, and
    /// when each region last changed. A face none of whose regions (its own and its
    /// neighbours') changed since it was last evaluated would be evaluated on the same moments
    /// and labels again: it is skipped.
    evaluated: Vec<u32>,
    changed_at: Vec<u32>,
    clock: u32,
    /// The breadth-first connectivity test's visit marks (`mark[f] == stamp`: visited) and
    /// its queue.
    mark: Vec<u32>,
    stamp: u32,
    search: Vec<u32>,
}

impl RelaxScratch {
    /// The regions the last [`relax`] call moved faces into or out of, in increasing order.
    pub fn changed(&self) -> &[u32] {
        &self.changed
    }

    /// Drops the memo of evaluated faces: to be called whenever labels or moments change by
    /// anything other than [`relax`].
    pub fn forget(&mut self) {
        self.evaluated.clear();
        self.changed_at.clear();
        self.clock = 1;
    }
}

/// Whether a move of gain `gain` to region `b` beats `best` (larger gain, then lower label).
#[inline]
fn better(gain: f64, b: u32, best: Option<(f64, u32)>) -> bool {
    best.is_none_or(|(g, l)| gain > g || (gain == g && b < l))
}

/// Moves boundary faces to adjacent regions where that lowers the distortion (see the module
/// docs), updating `labels` (all `< moments.len()`) and `moments` (each region's; the moments
/// of the moved faces are subtracted and added). Returns the number of moves.
///
/// `neighbors` are the faces' neighbour triples ([`NO_FACE`] across barriers), `extra` their
/// extra neighbours and `data.triangles` their corners, in the same (internal) order as
/// `labels`.
pub fn relax<M: Metric>(
    data: &FaceData,
    neighbors: &[[u32; 3]],
    extra: &Neighbours,
    labels: &mut [u32],
    moments: &mut [Moments],
    scratch: &mut RelaxScratch,
) -> usize {
    let n = labels.len();
    let k = moments.len();
    let RelaxScratch {
        work,
        queued,
        delta,
        changed,
        energy,
        evaluated,
        changed_at,
        clock,
        mark,
        stamp,
        search,
    } = scratch;
    // (a call makes at most `budget` moves, below)
    if *clock == 0
        || u64::from(*clock) + 20 * n as u64 + 16 > u64::from(u32::MAX)
        || evaluated.len() != n
    {
        evaluated.clear();
        changed_at.clear();
        *clock = 1;
    }
    evaluated.resize(n, 0);
    changed_at.resize(k, 0);
    energy.clear();
    energy.resize(k, f64::NAN);
    queued.clear();
    queued.resize(n, false);
    delta.clear();
    delta.resize(k, Moments::default());
    // the boundary faces, in face order (chunks collected in order: thread-independent)
    work.clear();
    {
        let labels: &[u32] = labels;
        let parts: Vec<Vec<u32>> = neighbors
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let base = c * CHUNK;
                chunk
                    .iter()
                    .enumerate()
                    .filter(|&(i, nb)| {
                        let l = labels[base + i];
                        nb.iter().any(|&g| g != NO_FACE && labels[g as usize] != l)
                            || extra.of(base + i).iter().any(|&g| labels[g as usize] != l)
                    })
                    .map(|(i, _)| (base + i) as u32)
                    .collect()
            })
            .collect();
        for p in parts {
            work.extend_from_slice(&p);
        }
    }
    for &f in work.iter() {
        queued[f as usize] = true;
    }
    // regions with `changed_at` past this changed in this call
    let start = *clock;
    // The budget only bounds pathological inputs (the state is valid whenever it stops).
    let budget = 16 * n + work.len();
    // the current moments of region l (the ones on entry plus this call's moves) and their
    // least distortion, cached until the region changes
    let current = |delta: &[Moments], l: usize| moments[l].merged(&delta[l]);
    let mut moves = 0;
    let mut i = 0;
    while i < work.len() && i < budget {
        let f = work[i] as usize;
        i += 1;
        queued[f] = false;
        let a = labels[f];
        let nb = neighbors[f];
        let ex = extra.of(f);
        let own_edges = nb
            .iter()
            .filter(|&&g| g != NO_FACE && labels[g as usize] == a)
            .count();
        let own = own_edges + ex.iter().filter(|&&g| labels[g as usize] == a).count();
        // (no other region to move to: every neighbour slot is own, or every real one)
        let interior = own == 3 + ex.len()
            || (!ex.is_empty() && own == ex.len() + nb.iter().filter(|&&g| g != NO_FACE).count());
        if own == 0 || interior || data.area[f] <= 0.0 {
            continue;
        }
        let seen = evaluated[f];
        if seen > 0
            && changed_at[a as usize] < seen
            && nb
                .iter()
                .all(|&g| g == NO_FACE || changed_at[labels[g as usize] as usize] < seen)
            && ex
                .iter()
                .all(|&g| changed_at[labels[g as usize] as usize] < seen)
        {
            continue;
        }
        evaluated[f] = *clock;
        let ai = a as usize;
        let mut best: Option<(f64, u32)> = None;
        let mf = M::face_moments(data, f);
        let ma = current(delta, ai);
        let ea = *cached(energy, ai, || M::energy(&ma));
        let mut ma_less = ma;
        ma_less.sub(&mf);
        let ea_less = M::energy(&ma_less);
        for &g in nb.iter().chain(ex) {
            if g == NO_FACE {
                continue;
            }
            let b = labels[g as usize];
            if b == a || best.is_some_and(|(_, l)| l == b) {
                continue;
            }
            let bi = b as usize;
            let mb = current(delta, bi);
            let eb = *cached(energy, bi, || M::energy(&mb));
            let gain = ea + eb - ea_less - M::energy(&mb.merged(&mf));
            let noise = M::energy_noise(&ma) + M::energy_noise(&mb);
            if gain > noise && better(gain, b, best) {
                best = Some((gain, b));
            }
        }
        let Some((_, b)) = best else { continue };
        if own >= 2 {
            let keeps = if own == 2 && own_edges == 2 {
                joined_around_corner(f, a, &nb, data, neighbors, labels)
            } else {
                joined_without(f, a, neighbors, extra, labels, mark, stamp, search)
            };
            if !keeps {
                continue;
            }
        }
        labels[f] = b;
        moves += 1;
        *clock += 1;
        changed_at[ai] = *clock;
        changed_at[b as usize] = *clock;
        delta[ai].sub(&mf);
        delta[b as usize].add(&mf);
        energy[ai] = f64::NAN;
        energy[b as usize] = f64::NAN;
        for &g in nb.iter().chain(ex) {
            if g != NO_FACE && !queued[g as usize] {
                queued[g as usize] = true;
                work.push(g);
            }
        }
    }
    if std::env::var("VSA_DEBUG").is_ok() {
        eprintln!(
            "relax: processed {} of work {} moves {}",
            i,
            work.len(),
            moves
        );
    }
    changed.clear();
    for (l, (m, d)) in moments.iter_mut().zip(delta.iter()).enumerate() {
        if changed_at[l] > start {
            m.add(d);
            changed.push(l as u32);
        }
    }
    moves
}

/// `cache[l]`, computed by `value` if it is not known yet (NaN).
#[inline]
fn cached(cache: &mut [f64], l: usize, value: impl FnOnce() -> f64) -> &f64 {
    if cache[l].is_nan() {
        cache[l] = value();
    }
    &cache[l]
}

/// Whether the neighbours of `f` labelled `a` (its own label; at least two, edge or extra ones)
/// are joined by elements labelled `a` other than `f`: a breadth-first search from the first,
/// inside region `a` without `f`, of at most [`SEARCH_LIMIT`] elements.
#[allow(clippy::too_many_arguments)]
fn joined_without(
    f: usize,
    a: u32,
    neighbors: &[[u32; 3]],
    extra: &Neighbours,
    labels: &[u32],
    mark: &mut Vec<u32>,
    stamp: &mut u32,
    search: &mut Vec<u32>,
) -> bool {
    let n = labels.len();
    if mark.len() != n || *stamp == u32::MAX {
        mark.clear();
        mark.resize(n, 0);
        *stamp = 0;
    }
    *stamp += 1;
    let s = *stamp;
    let own = |g: &u32| *g != NO_FACE && labels[*g as usize] == a;
    let mut targets: Vec<u32> = neighbors[f]
        .iter()
        .chain(extra.of(f))
        .copied()
        .filter(own)
        .collect();
    let Some(start) = targets.pop() else {
        return true;
    };
    mark[f] = s;
    mark[start as usize] = s;
    search.clear();
    search.push(start);
    let mut remaining = targets.len();
    let mut head = 0;
    while head < search.len() && remaining > 0 {
        if search.len() > SEARCH_LIMIT {
            return false;
        }
        let g = search[head] as usize;
        head += 1;
        for &h in neighbors[g].iter().chain(extra.of(g)) {
            if !own(&h) || mark[h as usize] == s {
                continue;
            }
            mark[h as usize] = s;
            if targets.contains(&h) {
                remaining -= 1;
            }
            search.push(h);
        }
    }
    remaining == 0
}

/// Whether the two neighbours of `f` labelled `a` (its own label; `f` has exactly two) are
/// joined by faces labelled `a` around their common corner, not through `f`.
fn joined_around_corner(
    f: usize,
    a: u32,
    nb: &[u32; 3],
    data: &FaceData,
    neighbors: &[[u32; 3]],
    labels: &[u32],
) -> bool {
    // edge i of f runs from corner i to corner i + 1: the two own-label edges share the corner
    // that is not on the third (other-label or barrier) edge's ends
    let Some(other) = (0..3).find(|&i| nb[i] == NO_FACE || labels[nb[i] as usize] != a) else {
        return true;
    };
    let v = data.triangles[f][(other + 2) % 3];
    let start = nb[(other + 1) % 3];
    let goal = nb[(other + 2) % 3];
    let (mut prev, mut cur) = (f as u32, start);
    for _ in 0..FAN_LIMIT {
        if cur == goal {
            return true;
        }
        if cur as usize == f || labels[cur as usize] != a {
            return false;
        }
        let t = data.triangles[cur as usize];
        let Some(c) = (0..3).find(|&c| t[c] == v) else {
            return false;
        };
        // the two edges of `cur` at corner v: edge c (v → next) and edge c + 2 (prev → v)
        let (e1, e2) = (
            neighbors[cur as usize][c],
            neighbors[cur as usize][(c + 2) % 3],
        );
        let next = if e1 == prev {
            e2
        } else if e2 == prev {
            e1
        } else {
            return false;
        };
        if next == NO_FACE {
            return false;
        }
        (prev, cur) = (cur, next);
    }
    false
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::mesh::topology::Topology;
    use crate::metric::{L2, L21};

    /// Whether every label's faces form one connected piece (over edge and extra neighbours).
    fn connected_over(
        neighbors: &[[u32; 3]],
        extra: &Neighbours,
        labels: &[u32],
        k: usize,
    ) -> bool {
        let mut seen = vec![false; labels.len()];
        let mut pieces = vec![0usize; k];
        for s in 0..labels.len() {
            if seen[s] {
                continue;
            }
            pieces[labels[s] as usize] += 1;
            seen[s] = true;
            let mut stack = vec![s];
            while let Some(f) = stack.pop() {
                for &g in neighbors[f].iter().chain(extra.of(f)) {
                    if g != NO_FACE && !seen[g as usize] && labels[g as usize] == labels[f] {
                        seen[g as usize] = true;
                        stack.push(g as usize);
                    }
                }
            }
        }
        pieces.iter().all(|&p| p == 1)
    }

    /// Whether every label's faces form one edge-connected piece.
    fn connected(neighbors: &[[u32; 3]], labels: &[u32], k: usize) -> bool {
        connected_over(neighbors, &Neighbours::none(), labels, k)
    }

    /// Regions grown breadth-first from `k` spread seeds (connected by construction).
    fn bfs_partition(neighbors: &[[u32; 3]], k: usize, salt: usize) -> Vec<u32> {
        bfs_partition_over(neighbors, &Neighbours::none(), k, salt)
    }

    /// [`bfs_partition`] over edge and extra neighbours.
    fn bfs_partition_over(
        neighbors: &[[u32; 3]],
        extra: &Neighbours,
        k: usize,
        salt: usize,
    ) -> Vec<u32> {
        let n = neighbors.len();
        let mut labels = vec![u32::MAX; n];
        let mut queue = std::collections::VecDeque::new();
        for l in 0..k {
            let f = (l * n / k + salt * 7) % n;
            if labels[f] == u32::MAX {
                labels[f] = l as u32;
                queue.push_back(f);
            }
        }
        while let Some(f) = queue.pop_front() {
            for &g in neighbors[f].iter().chain(extra.of(f)) {
                if g != NO_FACE && labels[g as usize] == u32::MAX {
                    labels[g as usize] = labels[f];
                    queue.push_back(g as usize);
                }
            }
        }
        labels
    }

    /// Σ of the regions' least distortions, from moments recomputed from the labels.
    fn energy<M: Metric>(data: &FaceData, labels: &[u32], k: usize) -> f64 {
        let fallback = data.face_plane(0, [0.0, 0.0, 1.0]);
        super::super::region_moments::<M>(data, labels, k, None)
            .iter()
            .map(|m| M::fit(m, &fallback).error)
            .sum()
    }

    /// Relaxes a breadth-first partition of `mesh`; returns the moves.
    fn check<M: Metric>(mesh: &crate::TriMesh, k: usize, salt: usize) -> usize {
        check_over::<M>(mesh, &Neighbours::none(), k, salt)
    }

    /// [`check`] with extra neighbours.
    fn check_over<M: Metric>(
        mesh: &crate::TriMesh,
        extra: &Neighbours,
        k: usize,
        salt: usize,
    ) -> usize {
        let data = FaceData::from_mesh(mesh);
        let topo = Topology::new(mesh);
        let mut labels = bfs_partition_over(&topo.neighbors, extra, k, salt);
        let k = labels.iter().max().map_or(0, |&l| l as usize + 1);
        let mut moments = super::super::region_moments::<M>(&data, &labels, k, None);
        let initial = moments.clone();
        let before = energy::<M>(&data, &labels, k);
        let mut scratch = RelaxScratch::default();
        let moves = relax::<M>(
            &data,
            &topo.neighbors,
            extra,
            &mut labels,
            &mut moments,
            &mut scratch,
        );
        let after = energy::<M>(&data, &labels, k);
        let tol = 1e-12 * before.max(1e-300);
        assert!(after <= before + tol, "{after} > {before}");
        assert!(moves == 0 || after < before);
        assert!(
            connected_over(&topo.neighbors, extra, &labels, k),
            "a region split"
        );
        // the moments stay those of the labels
        let exact = super::super::region_moments::<M>(&data, &labels, k, None);
        for (m, e) in moments.iter().zip(&exact) {
            assert!((m.area - e.area).abs() <= 1e-9 * e.area.max(1.0));
            for d in 0..3 {
                assert!((m.normal_sum[d] - e.normal_sum[d]).abs() <= 1e-9 * e.area.max(1.0));
                assert!((m.first[d] - e.first[d]).abs() <= 1e-9 * e.area.max(1.0));
            }
        }
        // every region that gained or lost a face is reported as changed
        for (l, (m, e)) in initial.iter().zip(&exact).enumerate() {
            if m.area != e.area {
                assert!(scratch.changed().contains(&(l as u32)), "region {l}");
            }
        }
        // a second call (moves the corner test held back, or gains that grew as the regions
        // changed) keeps lowering the energy, and moves fewer faces
        let again = relax::<M>(
            &data,
            &topo.neighbors,
            extra,
            &mut labels,
            &mut moments,
            &mut scratch,
        );
        assert!(energy::<M>(&data, &labels, k) <= after + tol);
        assert!(again <= moves, "{again} moves after {moves}");
        assert!(
            connected_over(&topo.neighbors, extra, &labels, k),
            "a region split"
        );
        moves
    }

    #[test]
    fn moves_lower_the_energy_and_keep_regions_connected() {
        for (mesh, k) in [
            (crate::shapes::icosphere(3), 12),
            (crate::shapes::icosphere(3), 60),
            (crate::shapes::open_cylinder(1.0, 2.0, 24, 8), 9),
            (crate::shapes::cube(5), 6),
            (crate::shapes::torus(2.0, 0.7, 24, 12), 16),
        ] {
            let mut moves = [0, 0];
            for salt in 0..4 {
                moves[0] += check::<L21>(&mesh, k, salt);
                moves[1] += check::<L2>(&mesh, k, salt);
            }
            assert!(moves[0] > 0 && moves[1] > 0, "{moves:?} moves, k = {k}");
        }
    }

    /// Over extra neighbours (links between two separate spheres and a few long links within
    /// each, as proximity adds them) moves still lower the energy and keep regions connected,
    /// and regions that span both spheres appear.
    #[test]
    fn moves_keep_regions_connected_over_extra_neighbours() {
        let a = crate::shapes::icosphere(3);
        let n = a.num_faces() as u32;
        let mut p = a.positions().to_vec();
        let nv = p.len() as u32;
        p.extend(a.positions().iter().map(|q| [q[0] + 2.5, q[1], q[2]]));
        let mut t = a.triangles().to_vec();
        t.extend(a.triangles().iter().map(|f| f.map(|v| v + nv)));
        let mesh = crate::TriMesh::new(p, t).unwrap();
        let topo = Topology::new(&mesh);
        let pairs = (0..n).step_by(37).map(|f| (f, n + (f * 11) % n));
        let extra = Neighbours::from_pairs(2 * n as usize, pairs)
            .unwrap()
            .without_edges_of(&topo.neighbors);
        let mut moves = [0, 0];
        for (k, salt) in [(2, 0), (5, 1), (12, 2), (30, 3)] {
            moves[0] += check_over::<L21>(&mesh, &extra, k, salt);
            moves[1] += check_over::<L2>(&mesh, &extra, k, salt);
        }
        assert!(moves[0] > 0 && moves[1] > 0, "{moves:?}");
    }

    /// The breadth-first connectivity test against a brute-force check, on every element with
    /// two or more own-label neighbours of random partitions of a graph of extra neighbours
    /// only (a point cloud's).
    #[test]
    fn search_test_never_disconnects() {
        let n = 400u32;
        let lone = vec![[NO_FACE; 3]; n as usize];
        let extra = Neighbours::from_pairs(
            n as usize,
            (0..n).flat_map(|e| [(e, (e + 1) % n), (e, (e * 7 + 20) % n), (e, (e + 20) % n)]),
        )
        .unwrap();
        let mut scratch = RelaxScratch::default();
        let (mut joined, mut refused) = (0, 0);
        for salt in 0..30 {
            let k = 2 + salt % 13;
            let labels = bfs_partition_over(&lone, &extra, k, salt);
            let k = *labels.iter().max().unwrap() as usize + 1;
            for f in 0..n as usize {
                let a = labels[f];
                let own = extra
                    .of(f)
                    .iter()
                    .filter(|&&g| labels[g as usize] == a)
                    .count();
                if own < 2 {
                    continue;
                }
                let RelaxScratch {
                    mark,
                    stamp,
                    search,
                    ..
                } = &mut scratch;
                let mut l2 = labels.clone();
                l2[f] = k as u32;
                let truth = connected_over(&lone, &extra, &l2, k + 1);
                if joined_without(f, a, &lone, &extra, &labels, mark, stamp, search) {
                    joined += 1;
                    assert!(truth, "element {f} (salt {salt})");
                } else if !truth {
                    refused += 1;
                }
            }
        }
        assert!(joined > 0 && refused > 0, "{joined} {refused}");
    }

    /// Skipping the faces whose regions did not change since their last evaluation changes
    /// nothing: calls with the memo and calls with it dropped move the same faces.
    #[test]
    fn the_memo_of_evaluated_faces_changes_nothing() {
        let mesh = crate::shapes::torus(2.0, 0.7, 48, 24);
        let data = FaceData::from_mesh(&mesh);
        let topo = Topology::new(&mesh);
        let none = Neighbours::none();
        for k in [7, 40] {
            let start = bfs_partition(&topo.neighbors, k, 3);
            let k = start.iter().max().map_or(0, |&l| l as usize + 1);
            let (mut with, mut without) = (start.clone(), start);
            let mut mw = super::super::region_moments::<L2>(&data, &with, k, None);
            let mut mo = mw.clone();
            let (mut sw, mut so) = (RelaxScratch::default(), RelaxScratch::default());
            for call in 0..8 {
                so.forget();
                let a = relax::<L2>(&data, &topo.neighbors, &none, &mut with, &mut mw, &mut sw);
                let b = relax::<L2>(
                    &data,
                    &topo.neighbors,
                    &none,
                    &mut without,
                    &mut mo,
                    &mut so,
                );
                assert_eq!((a, &with), (b, &without), "k = {k}, call {call}");
            }
        }
    }

    /// The corner test against a brute-force connectivity check, on every face with two
    /// own-label neighbours of many random partitions.
    #[test]
    fn corner_test_never_disconnects() {
        let mesh = crate::shapes::icosphere(2);
        let data = FaceData::from_mesh(&mesh);
        let topo = Topology::new(&mesh);
        let nb = &topo.neighbors;
        let mut joined = 0;
        for salt in 0..40 {
            let labels = bfs_partition(nb, 3 + salt % 17, salt);
            for f in 0..labels.len() {
                let a = labels[f];
                let own = nb[f]
                    .iter()
                    .filter(|&&g| g != NO_FACE && labels[g as usize] == a)
                    .count();
                if own != 2 {
                    continue;
                }
                if joined_around_corner(f, a, &nb[f], &data, nb, &labels) {
                    joined += 1;
                    // relabel f to a fresh label: region a must stay connected
                    let mut l2 = labels.clone();
                    let k = *labels.iter().max().unwrap() as usize + 1;
                    l2[f] = k as u32;
                    assert!(connected(nb, &l2, k + 1), "face {f} (salt {salt})");
                }
            }
        }
        assert!(joined > 0);
    }
}
