//! The interactive operations of paper §3.5: proxy insertion at the worst faces, deletion
//! (merge), splitting and teleportation.

use super::{ApproxError, Approximator, TeleportFlood};
use crate::flood::UNASSIGNED;
use crate::graph::Neighbours;
use crate::mesh::topology::NO_FACE;
use crate::metric;
use rayon::prelude::*;

/// Up to this many faces, [`Approximator::adjacent_regions`] runs as a plain loop on the
/// calling thread (measured on fandisk, 13K faces, one thread: 115 → 36 instructions per face
/// against the parallel iterator chain).
const SERIAL_FACES: usize = 1 << 16;

/// Faces per chunk of the parallel [`adjacent_pairs`] (armadillo, 86K faces, one thread: the
/// merge candidates took 75 → 57 instructions per face against a parallel iterator chain over
/// single faces collected without a size hint).
const PAIR_CHUNK: usize = 1 << 14;

/// Cheapest first; ties by labels (a total order, for determinism).
fn by_cost(a: &MergeCandidate, b: &MergeCandidate) -> std::cmp::Ordering {
    a.cost
        .total_cmp(&b.cost)
        .then(a.i.cmp(&b.i))
        .then(a.j.cmp(&b.j))
}

/// A candidate merge of two adjacent regions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MergeCandidate {
    /// The lower label.
    pub i: usize,
    /// The higher label.
    pub j: usize,
    /// Distortion added by the merge: `E(R_i ∪ R_j) − E(R_i) − E(R_j)`, from moments.
    pub cost: f64,
}

/// The label pairs `l << 32 | m`, `l < m`, of the faces across every edge and extra neighbour
/// pair of faces labelled `l` and `m`, sorted and deduplicated: on the calling thread with
/// `serial` (a plain loop), otherwise by chunks of [`PAIR_CHUNK`] faces in parallel, each chunk
/// sorted and deduplicated before they are merged (the same set, sorted: the same result).
fn adjacent_pairs(
    labels: &[u32],
    neighbors: &[[u32; 3]],
    extra: &Neighbours,
    serial: bool,
) -> Vec<u64> {
    // the pairs of faces `base..base + chunk.len()`, sorted and deduplicated
    let pairs_of = |base: usize, chunk: &[u32]| {
        let pair = |l: u32, g: u32| {
            // NO_FACE is out of range
            let m = *labels.get(g as usize)?;
            (l < m).then_some((u64::from(l) << 32) | u64::from(m))
        };
        let mut pairs = Vec::new();
        for (&l, nb) in chunk.iter().zip(&neighbors[base..]) {
            pairs.extend(nb.iter().filter_map(|&g| pair(l, g)));
        }
        if !extra.is_empty() {
            for (i, &l) in chunk.iter().enumerate() {
                pairs.extend(extra.of(base + i).iter().filter_map(|&g| pair(l, g)));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        pairs
    };
    if serial {
        return pairs_of(0, labels);
    }
    let parts: Vec<Vec<u64>> = (labels.par_chunks(PAIR_CHUNK).enumerate())
        .map(|(c, chunk)| pairs_of(c * PAIR_CHUNK, chunk))
        .collect();
    let mut pairs = parts.concat();
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// Removes the entries of `v` that `gone` flags, keeping the others in order.
fn drop_flagged<T>(v: &mut Vec<T>, gone: &[bool]) {
    let mut i = 0;
    v.retain(|_| {
        i += 1;
        !gone[i - 1]
    });
}

impl Approximator {
    /// Up to `n` regions that can take another proxy (two faces or more, not all of equal
    /// error), by decreasing error of their worst face; ties by label.
    pub(super) fn worst_regions(&self, n: usize) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.num_proxies())
            .filter(|&l| {
                self.stats[l].faces > 1 && self.stats[l].worst_face != self.stats[l].best_face
            })
            .collect();
        // largest error first; ties by label for determinism
        order.sort_by(|&a, &b| {
            self.stats[b]
                .worst_error
                .total_cmp(&self.stats[a].worst_error)
                .then(a.cmp(&b))
        });
        order.truncate(n);
        order
    }

    /// Inserts up to `n` proxies (paper §3.5 insertion): the worst face of each of the `n`
    /// regions of largest distortion becomes a new seed; then floods and refits once. Regions
    /// of a single face are skipped. Returns the number inserted.
    pub fn add_proxies(&mut self, n: usize) -> Result<usize, ApproxError> {
        if !self.is_seeded() {
            return Err(ApproxError::NotSeeded);
        }
        let order = self.worst_regions(n);
        let n_new = order.len();
        if n_new == 0 {
            return Ok(0);
        }
        let mut seeds: Vec<(u32, u32)> = self
            .stats
            .iter()
            .enumerate()
            .map(|(l, s)| (s.best_face, l as u32))
            .collect();
        for &l in &order {
            let w = self.stats[l].worst_face;
            seeds.push((w, self.planes.len() as u32));
            self.planes.push(self.face_plane(w as usize));
        }
        self.reflood(&seeds);
        self.refit();
        Ok(n_new)
    }

    /// Pairs `(i, j)`, `i < j`, of regions sharing at least one edge (or an extra
    /// neighbour pair, see [`crate::graph`]), sorted.
    pub fn adjacent_regions(&self) -> Vec<(usize, usize)> {
        let serial = self.labels.len() <= SERIAL_FACES;
        adjacent_pairs(&self.labels, &self.neighbors, &self.extra, serial)
            .into_iter()
            .map(|p| ((p >> 32) as usize, (p & 0xffff_ffff) as usize))
            .collect()
    }

    /// Every merge of two adjacent regions with its cost (simulated with additive moments:
    /// O(1) per pair), in pair order.
    pub fn merge_candidates(&self) -> Vec<MergeCandidate> {
        let metric = self.metric;
        let own: Vec<f64> = self
            .moments
            .iter()
            .zip(&self.planes)
            .map(|(m, p)| metric::fit_error(metric, m, p))
            .collect();
        self.adjacent_regions()
            .into_par_iter()
            .map(|(i, j)| {
                let merged = self.moments[i].merged(&self.moments[j]);
                let e = metric::fit_error(metric, &merged, &self.planes[i]);
                MergeCandidate {
                    i,
                    j,
                    cost: e - own[i] - own[j],
                }
            })
            .collect()
    }

    /// The merge of two adjacent regions that adds the least distortion, or `None` when no
    /// two regions touch.
    pub fn best_merge(&self) -> Option<MergeCandidate> {
        let mut best = self.merge_candidates().into_iter().min_by(by_cost)?;
        best.cost = self.public_error(best.cost);
        Some(best)
    }

    /// Merges regions `i` and `j` (which must be adjacent) into one proxy: the merged region
    /// takes label `min(i, j)`, labels above `max(i, j)` shift down by one. O(F).
    pub fn merge(&mut self, i: usize, j: usize) -> Result<(), ApproxError> {
        let k = self.num_proxies();
        if !self.is_seeded() {
            return Err(ApproxError::NotSeeded);
        }
        for index in [i, j] {
            if index >= k {
                return Err(ApproxError::NoSuchProxy { index, count: k });
            }
        }
        if i == j || !self.regions_touch(i, j) {
            return Err(ApproxError::NotAdjacent(i, j));
        }
        let (keep, gone) = (i.min(j) as u32, i.max(j) as u32);
        for l in self.labels.iter_mut() {
            if *l == gone {
                *l = keep;
            } else if *l > gone {
                *l -= 1;
            }
        }
        self.planes.remove(gone as usize);
        self.refit();
        Ok(())
    }

    fn regions_touch(&self, i: usize, j: usize) -> bool {
        let (i, j) = (i as u32, j as u32);
        self.labels.par_iter().enumerate().any(|(f, &l)| {
            l == i
                && self.neighbors[f]
                    .iter()
                    .chain(self.extra.of(f))
                    .any(|&g| g != NO_FACE && self.labels[g as usize] == j)
        })
    }

    /// Deletes one proxy by the least-cost merge (§3.5 deletion). Returns the merged pair
    /// and its cost, or `None` if no two regions are adjacent.
    pub fn merge_best(&mut self) -> Result<Option<MergeCandidate>, ApproxError> {
        if !self.is_seeded() {
            return Err(ApproxError::NotSeeded);
        }
        let Some(c) = self.best_merge() else {
            return Ok(None);
        };
        self.merge(c.i, c.j)?;
        Ok(Some(c))
    }

    /// Splits region `i` in two: its face of least error keeps proxy `i`, its worst face
    /// seeds a new proxy (label `k`), and the two flood the region's faces only. The region
    /// must have at least two faces.
    pub fn split(&mut self, i: usize) -> Result<(), ApproxError> {
        let k = self.num_proxies();
        if !self.is_seeded() {
            return Err(ApproxError::NotSeeded);
        }
        if i >= k {
            return Err(ApproxError::NoSuchProxy { index: i, count: k });
        }
        let s = self.stats[i];
        if s.faces < 2 {
            return Err(ApproxError::CannotSplit(i));
        }
        if self.split_regions(&[i]) == 0 {
            return Err(ApproxError::CannotSplit(i));
        }
        Ok(())
    }

    /// Inserts a proxy at input face `face` (§3.5 insertion at the face of the user's
    /// choice): the face's region is flooded again from two seeds, its face of least error
    /// (which keeps the region's proxy) and `face` (seeding a new proxy with its own plane,
    /// label `k`); the other regions do not change. `face` ends in the new region. Returns the
    /// new label. The region must have at least two faces.
    pub fn insert_proxy_at(&mut self, face: usize) -> Result<usize, ApproxError> {
        if !self.is_seeded() {
            return Err(ApproxError::NotSeeded);
        }
        let nf = self.num_faces();
        if face >= nf {
            return Err(ApproxError::NoSuchFace {
                index: face,
                count: nf,
            });
        }
        let f = self.inv[face];
        let region = self.labels[f as usize];
        let s = self.stats[region as usize];
        if s.faces < 2 {
            return Err(ApproxError::CannotSplit(region as usize));
        }
        // the region keeps a seed other than the clicked face
        let keeper = [s.best_face, s.worst_face]
            .into_iter()
            .find(|&g| g != f)
            .or_else(|| (0..nf as u32).find(|&g| g != f && self.labels[g as usize] == region))
            .ok_or(ApproxError::CannotSplit(region as usize))?;
        let new = self.planes.len();
        self.planes.push(self.face_plane(f as usize));
        for l in self.labels.iter_mut() {
            if *l == region {
                *l = UNASSIGNED;
            }
        }
        self.flood_labels(&[(keeper, region), (f, new as u32)]);
        let mut dirty = vec![false; new + 1];
        dirty[region as usize] = true;
        dirty[new] = true;
        self.forget_iteration();
        self.refit_regions(Some(&dirty));
        Ok(new)
    }

    /// Splits each listed region (distinct labels) in two, as [`Approximator::split`] does, with
    /// one flood restricted to those regions' faces: each keeps its proxy at its face of least
    /// error and gains a new proxy at its worst face. Regions of a single face, or whose faces
    /// all have the same error, are skipped. Returns the number split.
    pub fn split_regions(&mut self, regions: &[usize]) -> usize {
        let k = self.num_proxies();
        let mut split = vec![false; k];
        let mut seeds = Vec::with_capacity(2 * regions.len());
        for &i in regions {
            if i >= k || split[i] {
                continue;
            }
            let s = self.stats[i];
            if s.faces < 2 || s.worst_face == s.best_face {
                continue;
            }
            split[i] = true;
            seeds.push((s.best_face, i as u32));
            seeds.push((s.worst_face, self.planes.len() as u32));
            self.planes.push(self.face_plane(s.worst_face as usize));
        }
        if seeds.is_empty() {
            return 0;
        }
        for l in self.labels.iter_mut() {
            if split[*l as usize] {
                *l = UNASSIGNED;
            }
        }
        self.flood_labels(&seeds);
        // the regions not split kept their faces and fitted planes
        split.resize(self.planes.len(), true);
        self.forget_iteration();
        self.refit_regions(Some(&split));
        seeds.len() / 2
    }

    /// Region teleportation (§3.5): if the cheapest merge adds less than half the error of the
    /// worst region, merge that pair and re-insert the freed proxy at the worst face of the
    /// worst region. Returns whether a teleportation happened. k is unchanged.
    pub fn teleport(&mut self) -> Result<bool, ApproxError> {
        Ok(self.teleport_batch(1)? == 1)
    }

    /// Up to `max` teleportations decided together and carried out with a single flood: the
    /// `t`-th cheapest merge of two untouched adjacent regions is paired with the `t`-th worst
    /// untouched region, and accepted while it passes the paper's test (merge cost < half that
    /// region's error). Returns the number made; k is unchanged.
    ///
    /// One flood instead of one per teleport makes it cheap to move many proxies at once,
    /// which is what CAD parts with many flat regions need (see the README's measurements).
    pub fn teleport_batch(&mut self, max: usize) -> Result<usize, ApproxError> {
        self.teleport_with(max, self.teleport_flood == TeleportFlood::Local)
    }

    /// [`Approximator::teleport_batch`], re-partitioning locally with `local` (see
    /// [`TeleportFlood::Local`]), otherwise by a full flood.
    pub(super) fn teleport_with(&mut self, max: usize, local: bool) -> Result<usize, ApproxError> {
        if !self.is_seeded() {
            return Err(ApproxError::NotSeeded);
        }
        let moves = self.teleport_moves(max);
        if moves.is_empty() {
            return Ok(0);
        }
        if local {
            self.teleport_locally(&moves);
        } else {
            self.teleport_flooding(&moves);
        }
        Ok(moves.len())
    }

    /// The moves of a teleportation step (see [`Approximator::teleport_batch`]): up to `max`
    /// pairs of a merge and the region that receives the freed proxy.
    fn teleport_moves(&self, max: usize) -> Vec<(MergeCandidate, usize)> {
        let k = self.num_proxies();
        let mut candidates = self.merge_candidates();
        candidates.sort_by(by_cost);
        // regions that can receive a proxy, worst first
        let mut receivers: Vec<usize> = (0..k)
            .filter(|&l| {
                let s = &self.stats[l];
                s.faces > 1 && s.worst_face != s.best_face && s.error > 0.0
            })
            .collect();
        receivers.sort_by(|&a, &b| {
            self.stats[b]
                .error
                .total_cmp(&self.stats[a].error)
                .then(a.cmp(&b))
        });
        let mut used = vec![false; k];
        let mut moves: Vec<(MergeCandidate, usize)> = Vec::new();
        for c in candidates {
            if moves.len() >= max {
                break;
            }
            if used[c.i] || used[c.j] {
                continue;
            }
            let Some(&w) = receivers
                .iter()
                .find(|&&w| !used[w] && w != c.i && w != c.j)
            else {
                break;
            };
            if c.cost >= 0.5 * self.stats[w].error {
                break;
            }
            used[c.i] = true;
            used[c.j] = true;
            used[w] = true;
            moves.push((c, w));
        }
        moves
    }

    /// Carries out teleportation `moves` (merge, receiving region) with one full flood:
    /// survivors keep their order, each merged pair lives on in its lower label (with the
    /// plane fitted to both), the freed proxies follow, seeded at the worst faces of their
    /// receiving regions; every region is re-seeded at its face of least error.
    fn teleport_flooding(&mut self, moves: &[(MergeCandidate, usize)]) {
        let k = self.num_proxies();
        let metric = self.metric;
        let mut gone = vec![false; k];
        let mut merged_with = vec![usize::MAX; k];
        for (c, _) in moves {
            gone[c.j] = true;
            merged_with[c.i] = c.j;
        }
        let mut planes = Vec::with_capacity(k);
        let mut seeds = Vec::with_capacity(k);
        for l in 0..k {
            if gone[l] {
                continue;
            }
            let plane = match merged_with[l] {
                usize::MAX => self.planes[l],
                j => {
                    metric::fit(
                        metric,
                        &self.moments[l].merged(&self.moments[j]),
                        &self.planes[l],
                    )
                    .plane
                }
            };
            seeds.push((self.stats[l].best_face, planes.len() as u32));
            planes.push(plane);
        }
        for &(_, w) in moves {
            let f = self.stats[w].worst_face;
            seeds.push((f, planes.len() as u32));
            planes.push(self.face_plane(f as usize));
        }
        self.planes = planes;
        self.reflood(&seeds);
        self.refit();
    }

    /// Carries out teleportation `moves` without a full flood ([`TeleportFlood::Local`]):
    /// labels as [`Self::teleport_flooding`] numbers them, each merged pair relabelled into
    /// one region (refitted), then the receiving regions split by one flood restricted to their
    /// faces ([`Approximator::split_regions`]); the other regions keep faces, planes and
    /// statistics.
    fn teleport_locally(&mut self, moves: &[(MergeCandidate, usize)]) {
        let k = self.num_proxies();
        let mut gone = vec![false; k];
        let mut into = (0..k).collect::<Vec<usize>>();
        for (c, _) in moves {
            gone[c.j] = true;
            into[c.j] = c.i;
        }
        // new label of every old one: survivors in order, a merged label that of its pair
        let mut new = vec![0u32; k];
        for (next, l) in (0..k).filter(|&l| !gone[l]).enumerate() {
            new[l] = next as u32;
        }
        for l in (0..k).filter(|&l| gone[l]) {
            new[l] = new[into[l]];
        }
        for l in self.labels.iter_mut() {
            *l = new[*l as usize];
        }
        drop_flagged(&mut self.planes, &gone);
        drop_flagged(&mut self.moments, &gone);
        drop_flagged(&mut self.stats, &gone);
        let mut merged = vec![false; self.planes.len()];
        for (c, _) in moves {
            merged[new[c.i] as usize] = true;
        }
        self.forget_iteration();
        self.refit_regions(Some(&merged));
        let receivers: Vec<usize> = moves.iter().map(|&(_, w)| new[w] as usize).collect();
        let split = self.split_regions(&receivers);
        // receivers have two faces or more, not all of equal error
        debug_assert_eq!(split, moves.len());
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::mesh::topology::Topology;

    /// The plain loop and the parallel pass give the same pairs, with and without extra
    /// neighbours, and both are the brute-force set (one chunk, and several).
    #[test]
    fn adjacent_pairs_serial_equals_parallel() {
        let grid = crate::shapes::grid(120);
        assert!(grid.num_faces() > PAIR_CHUNK);
        for mesh in [crate::shapes::icosphere(3), grid] {
            check_adjacent_pairs(&mesh);
        }
    }

    fn check_adjacent_pairs(mesh: &crate::mesh::TriMesh) {
        let topo = Topology::new(mesh);
        let n = mesh.num_faces();
        let labels: Vec<u32> = (0..n as u32).map(|f| (f * 7 + f / 11) % 13).collect();
        let extra = Neighbours::from_pairs(
            n,
            (0..n as u32)
                .filter(|f| f % 9 == 0)
                .map(|f| (f, (f * 5 + 17) % n as u32)),
        )
        .unwrap()
        .without_edges_of(&topo.neighbors);
        for extra in [Neighbours::none(), extra] {
            let serial = adjacent_pairs(&labels, &topo.neighbors, &extra, true);
            let parallel = adjacent_pairs(&labels, &topo.neighbors, &extra, false);
            assert_eq!(serial, parallel);
            let mut brute = std::collections::BTreeSet::new();
            for f in 0..n {
                for &g in topo.neighbors[f].iter().chain(extra.of(f)) {
                    if g != NO_FACE && labels[f] < labels[g as usize] {
                        brute.insert(u64::from(labels[f]) << 32 | u64::from(labels[g as usize]));
                    }
                }
            }
            assert_eq!(serial, brute.into_iter().collect::<Vec<_>>());
            assert!(!serial.is_empty());
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod teleport_tests {
    use super::*;
    use crate::lloyd::{ModelOptions, Seeding};
    use crate::metric::MetricKind;

    /// Whether every one of the `k` regions of `labels` is non-empty and connected through
    /// `neighbors` (a depth-first search per piece).
    fn regions_connected(neighbors: &[[u32; 3]], labels: &[u32], k: usize) -> bool {
        let mut seen = vec![false; labels.len()];
        let mut found = vec![false; k];
        for f in 0..labels.len() {
            if seen[f] {
                continue;
            }
            let l = labels[f] as usize;
            if found[l] {
                return false; // a second piece of region l
            }
            found[l] = true;
            let mut stack = vec![f];
            seen[f] = true;
            while let Some(g) = stack.pop() {
                for &h in &neighbors[g] {
                    if h != NO_FACE && !seen[h as usize] && labels[h as usize] as usize == l {
                        seen[h as usize] = true;
                        stack.push(h as usize);
                    }
                }
            }
        }
        found.iter().all(|&x| x)
    }

    /// A local teleportation makes the moves the full one makes; every face outside the
    /// merged and receiving regions keeps its region (renumbered as the full teleportation
    /// numbers them), merged faces share their pair's label, the receivers' faces take a
    /// receiver's label or a new one; the regions are connected and non-empty; and the moments, planes
    /// and statistics it refits for the touched regions only are those of a full refit.
    #[test]
    fn local_teleport_is_local_and_refits_like_a_full_refit() {
        let mut moved = 0;
        for metric in [MetricKind::L21, MetricKind::L2] {
            for (mesh, k) in [
                (crate::shapes::box_mesh(1.0, 2.0, 0.5, 6), 14),
                (crate::shapes::icosphere(3), 30),
                (crate::shapes::torus(2.0, 0.5, 24, 12), 20),
            ] {
                let options = ModelOptions {
                    metric,
                    ..ModelOptions::default()
                };
                let mut ap = Approximator::new(&mesh, &options).unwrap();
                ap.seed(k, Seeding::Random, 3).unwrap();
                ap.run(2).unwrap();
                let before = ap.labels.clone();
                let moves = ap.teleport_moves(1000);
                assert_eq!(ap.clone().teleport_with(1000, false).unwrap(), moves.len());
                assert_eq!(ap.teleport_with(1000, true).unwrap(), moves.len());
                moved += moves.len();
                assert_eq!(ap.num_proxies(), k);
                assert!(regions_connected(&ap.neighbors, &ap.labels, k));
                // brute force: the label each old region's faces may take
                let gone: Vec<bool> = (0..k)
                    .map(|l| moves.iter().any(|(c, _)| c.j == l))
                    .collect();
                let rank = |l: usize| (0..l).filter(|&m| !gone[m]).count() as u32;
                let survivors = (k - moves.len()) as u32;
                for (f, &l) in before.iter().enumerate() {
                    let l = l as usize;
                    let got = ap.labels[f];
                    if let Some((c, _)) = moves.iter().find(|(c, _)| c.i == l || c.j == l) {
                        assert_eq!(got, rank(c.i), "face {f} of merged region {l}");
                    } else if moves.iter().any(|&(_, w)| w == l) {
                        // the receivers are flooded together (as split_regions does): a face
                        // may go to any receiver's region, kept or new
                        let receiver = moves.iter().any(|&(_, w)| rank(w) == got);
                        assert!(receiver || got >= survivors, "face {f} of receiver {l}");
                    } else {
                        assert_eq!(got, rank(l), "face {f} of untouched region {l}");
                    }
                }
                let mut refitted = ap.clone();
                // a refit from scratch, not one that keeps unchanged regions
                refitted.fitted = None;
                refitted.refit();
                assert_eq!(ap.stats, refitted.stats);
                assert_eq!(ap.moments, refitted.moments);
                for (a, b) in ap.planes.iter().zip(&refitted.planes) {
                    assert_eq!((a.point, a.normal), (b.point, b.normal));
                }
            }
        }
        assert!(moved > 0, "no teleportation was tested");
    }
}
