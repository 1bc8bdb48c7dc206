//! Initial seeding (paper §3.3 "Initial Seeding", §3.5 "Farthest-point Initialization").

use super::{ApproxError, Approximator, Seeding, TeleportFlood};
use crate::flood::UNASSIGNED;
use crate::metric::Metric;
use crate::with_metric;
use rand_pcg::Pcg64Mcg;

/// Deterministic random source: PCG-64 (MCG variant), stable across platforms and versions.
pub(super) struct Rng(Pcg64Mcg);

impl Rng {
    pub(super) fn new(seed: u64) -> Self {
        // spread the user seed so that nearby seeds give unrelated streams
        let s = u128::from(seed).wrapping_mul(0x9E37_79B9_7F4A_7C15_F39C_C060_5CED_C835) | 1;
        Rng(Pcg64Mcg::new(s))
    }

    /// Uniform in [0, 1).
    pub(super) fn uniform(&mut self) -> f64 {
        use rand::Rng as _;
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

impl Approximator {
    /// Seeds `k` proxies with `method` and random `seed`, replacing any current partition,
    /// then floods and fits once. Validates `1 ≤ #components ≤ k ≤ #F`; with
    /// [`crate::Components::Auto`], a k below the number of components first links the
    /// components by proximity ([`Approximator::link_components`]).
    ///
    /// The cancellation token ([`Approximator::set_cancel`]) is polled between the levels of
    /// hierarchical seeding and the floods of incremental seeding: a cancelled seeding leaves
    /// a valid partition with fewer proxies and returns [`ApproxError::Cancelled`].
    pub fn seed(&mut self, k: usize, method: Seeding, seed: u64) -> Result<(), ApproxError> {
        self.link_components_for(k);
        self.check_k(k)?;
        let mut rng = Rng::new(seed);
        let first = self.component_seeds(&mut rng);
        match method {
            Seeding::Random => {
                let faces = self.random_faces(k, &first, &mut rng);
                self.start_from_faces(&faces);
            }
            Seeding::Incremental => self.seed_incremental(k, &first),
            Seeding::Hierarchical => {
                self.start_from_faces(&first);
                while self.num_proxies() < k && !self.cancel.is_cancelled() {
                    let want = self.num_proxies().min(k - self.num_proxies());
                    let regions = self.worst_regions(want);
                    if self.split_regions(&regions) == 0 {
                        break;
                    }
                    // re-place proxies stuck on flat areas before the next doubling (with
                    // teleportation enabled): makes piecewise-planar parts come out exact
                    if self.teleport_every > 0 {
                        let local = match self.teleport_flood {
                            TeleportFlood::Full => false,
                            TeleportFlood::Local => true,
                            TeleportFlood::Seeding => self.num_proxies() < k,
                        };
                        self.teleport_with(self.teleport_max, local)?;
                    }
                }
            }
        }
        self.history.clear();
        self.seeding_error = self.internal_error();
        self.check_cancel()
    }

    /// Seeds one proxy per given face (input face ids; every component must have one, no face
    /// twice), each starting with its face's plane, then floods and fits once.
    pub fn seed_faces(&mut self, faces: &[usize]) -> Result<(), ApproxError> {
        self.link_components_for(faces.len());
        self.check_k(faces.len())?;
        let nf = self.num_faces();
        let mut internal = Vec::with_capacity(faces.len());
        let mut used = vec![false; nf];
        let mut covered = vec![false; self.num_components];
        for &f in faces {
            if f >= nf {
                return Err(ApproxError::NoSuchFace {
                    index: f,
                    count: nf,
                });
            }
            let i = self.inv[f] as usize;
            if used[i] {
                return Err(ApproxError::InvalidSeeds(format!(
                    "face {f} is given twice"
                )));
            }
            used[i] = true;
            covered[self.component[i] as usize] = true;
            internal.push(i as u32);
        }
        if let Some(c) = covered.iter().position(|&c| !c) {
            let face = (0..nf)
                .find(|&i| self.component[i] as usize == c)
                .map(|i| self.perm[i]);
            return Err(ApproxError::InvalidSeeds(format!(
                "the component containing face {} has no seed",
                face.unwrap_or(0)
            )));
        }
        self.start_from_faces(&internal);
        self.history.clear();
        self.seeding_error = self.internal_error();
        Ok(())
    }

    /// Starts a partition from seed faces (internal ids), each with its own plane.
    pub(super) fn start_from_faces(&mut self, faces: &[u32]) {
        self.planes = faces.iter().map(|&f| self.face_plane(f as usize)).collect();
        let seeds: Vec<(u32, u32)> = faces
            .iter()
            .enumerate()
            .map(|(l, &f)| (f, l as u32))
            .collect();
        self.reflood(&seeds);
        self.refit();
    }

    /// One random face per component, area-weighted (uniform where a component has no area).
    fn component_seeds(&self, rng: &mut Rng) -> Vec<u32> {
        let c = self.num_components;
        let mut chosen = vec![u32::MAX; c];
        let mut total = vec![0.0f64; c];
        let mut count = vec![0u32; c];
        for (f, (&comp, &a)) in self.component.iter().zip(self.raw_area()).enumerate() {
            let comp = comp as usize;
            count[comp] += 1;
            // weighted reservoir sampling; zero-area faces only win in zero-area components
            let take = if a > 0.0 {
                total[comp] += a;
                rng.uniform() * total[comp] < a
            } else {
                total[comp] == 0.0 && rng.uniform() * f64::from(count[comp]) < 1.0
            };
            if take || chosen[comp] == u32::MAX {
                chosen[comp] = f as u32;
            }
        }
        chosen
    }

    /// `k` distinct faces: `first` plus area-weighted random draws.
    fn random_faces(&self, k: usize, first: &[u32], rng: &mut Rng) -> Vec<u32> {
        let nf = self.num_faces();
        let mut taken = vec![false; nf];
        let mut faces = first.to_vec();
        for &f in first {
            taken[f as usize] = true;
        }
        let mut cumulative = Vec::with_capacity(nf);
        let mut acc = 0.0;
        for &a in self.raw_area() {
            acc += a;
            cumulative.push(acc);
        }
        let mut tries = 0usize;
        while faces.len() < k && tries < 64 * k && acc > 0.0 {
            tries += 1;
            let u = rng.uniform() * acc;
            let f = cumulative.partition_point(|&c| c <= u).min(nf - 1);
            if !taken[f] && self.raw_area()[f] > 0.0 {
                taken[f] = true;
                faces.push(f as u32);
            }
        }
        // rare: too few faces of positive area, or unlucky draws — fill uniformly
        let mut f = (rng.uniform() * nf as f64) as usize % nf;
        while faces.len() < k {
            if !taken[f] {
                taken[f] = true;
                faces.push(f as u32);
            }
            f = (f + 1) % nf;
        }
        faces
    }

    /// Farthest-point initialization: add one seed at a time at the face of largest error
    /// against its region's (unfitted) seed plane, re-flooding after each.
    fn seed_incremental(&mut self, k: usize, first: &[u32]) {
        let mut faces = first.to_vec();
        let mut is_seed = vec![false; self.num_faces()];
        for &f in first {
            is_seed[f as usize] = true;
        }
        self.planes = faces.iter().map(|&f| self.face_plane(f as usize)).collect();
        loop {
            let seeds: Vec<(u32, u32)> = faces
                .iter()
                .enumerate()
                .map(|(l, &f)| (f, l as u32))
                .collect();
            self.reflood(&seeds);
            if faces.len() >= k || self.cancel.is_cancelled() {
                break;
            }
            let worst = with_metric!(self.metric, M => self.worst_face::<M>(&is_seed));
            let Some(w) = worst else { break };
            is_seed[w as usize] = true;
            faces.push(w);
            self.planes.push(self.face_plane(w as usize));
        }
        self.refit();
    }

    /// Face of largest error against its region's current plane, excluding seeds.
    fn worst_face<M: Metric>(&self, exclude: &[bool]) -> Option<u32> {
        let mut best: Option<(f64, u32)> = None;
        for (f, &l) in self.labels.iter().enumerate() {
            if exclude[f] || l == UNASSIGNED {
                continue;
            }
            let e = M::face_error(&self.data, f, &self.planes[l as usize]);
            if best.is_none_or(|(be, _)| e > be) {
                best = Some((e, f as u32));
            }
        }
        best.map(|(_, f)| f)
    }
}
