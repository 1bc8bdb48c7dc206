//! Lloyd iterations (paper §3.2–3.4): flooding or boundary relaxation, then refitting
//! every proxy (§3.4), the run loops and the bookkeeping of per-region statistics.

use super::approximator::Approximator;
use super::options::AUTO_FLOOD_GAIN;
use super::{ApproxError, Assignment};
use crate::flood::{self, UNASSIGNED};
use crate::metric::{self, MetricKind, Moments, Plane};
use crate::with_metric;
use rayon::prelude::*;
use std::ops::ControlFlow;

impl Approximator {
    /// One Lloyd iteration: with [`Assignment::Flood`], re-seed each region at its face of
    /// least error, flood with the current proxies, refit; with [`Assignment::Boundary`],
    /// relax the region boundaries against the current proxies, refit; with
    /// [`Assignment::Auto`], the first while floods still pay, then the second. Returns the
    /// new total distortion.
    pub fn iterate(&mut self) -> Result<f64, ApproxError> {
        if !self.is_seeded() {
            return Err(ApproxError::NotSeeded);
        }
        self.step();
        self.settle();
        Ok(self.error())
    }

    /// One iteration (see [`Approximator::iterate`]); its distortion goes into the history.
    /// With [`Assignment::Boundary`] the proxies are refitted from incrementally updated
    /// moments and the per-region statistics are left stale (the distortion is the one the
    /// moments give), until [`Approximator::settle`].
    pub(super) fn step(&mut self) -> f64 {
        let e = if self.next_step_floods() {
            let before = self.internal_error();
            let e = self.flood_step();
            // a boundary iteration after this one relaxes the flooded partition
            self.flooded = match self.assignment {
                Assignment::Flood => false,
                Assignment::Boundary => true,
                // relaxation from the first flood that lowers the distortion by less than
                // the fraction AUTO_FLOOD_GAIN (or raises it); `<=`: a zero-error partition
                // relaxes (a no-op) instead of flooding again
                Assignment::Auto => before - e <= AUTO_FLOOD_GAIN * before,
            };
            e
        } else {
            self.relax_step()
        };
        self.history.push(e);
        e
    }

    /// A boundary iteration: relax, then refit the regions that changed; returns the
    /// distortion the moments give.
    pub(super) fn relax_step(&mut self) -> f64 {
        let Self {
            data,
            neighbors,
            extra,
            labels,
            planes,
            moments,
            relax,
            metric,
            fit_errors,
            stale,
            ..
        } = self;
        with_metric!(*metric, M => flood::relax::<M>(
            data, neighbors, extra, labels, moments, relax
        ));
        let metric = *metric;
        // refit the regions that changed (all of them on the first boundary step
        // since the last full refit, which also fills the error of every region)
        let changed: Vec<usize> = if *stale {
            relax.changed().iter().map(|&l| l as usize).collect()
        } else {
            fit_errors.clear();
            fit_errors.resize(planes.len(), 0.0);
            (0..planes.len()).collect()
        };
        let fit = |&l: &usize| metric::fit(metric, &moments[l], &planes[l]);
        let fits: Vec<metric::Fit> = if fits_serially(metric, changed.len()) {
            changed.iter().map(fit).collect()
        } else {
            changed.par_iter().map(fit).collect()
        };
        for (&l, fit) in changed.iter().zip(&fits) {
            planes[l] = fit.plane;
            fit_errors[l] = fit.error;
        }
        *stale = true;
        fit_errors.iter().sum()
    }

    /// Whether the next [`Approximator::step`] floods: always with [`Assignment::Flood`]; with
    /// [`Assignment::Boundary`] when the partition does not come from an iteration; with
    /// [`Assignment::Auto`] also after floods that still lowered the distortion by
    /// [`AUTO_FLOOD_GAIN`] or more (not after a teleportation: its flood counts).
    pub(super) fn next_step_floods(&self) -> bool {
        self.assignment == Assignment::Flood || !self.flooded
    }

    /// The paper's iteration: re-seed each region at its face of least error, flood, refit.
    ///
    /// A step that gives back the labels, planes and seeds it started from is a fixed point:
    /// the next step would flood from the same seeds with the same planes into the same
    /// labels and refit the same planes, bit for bit. While the labels, planes and seeds are
    /// still those, the next steps skip the flood and the refit (CAD parts reach such fixed
    /// points within a few iterations: at k = 50 fandisk's 12th iteration gives back its input,
    /// and the last 8 of 20 skip).
    pub(super) fn flood_step(&mut self) -> f64 {
        let seeds: Vec<(u32, u32)> = self
            .stats
            .iter()
            .enumerate()
            .map(|(l, s)| (s.best_face, l as u32))
            .collect();
        if self.at_fixed_point(&seeds) {
            // what the refit of the skipped step would have done besides recomputing
            self.forget_iteration();
            return self.internal_error();
        }
        let planes = self.planes.clone();
        std::mem::swap(&mut self.labels, &mut self.prev_labels);
        self.reflood(&seeds);
        self.refit();
        // (with boundary steps the statistics may lag the labels: no fixed points there)
        let fixed = self.assignment == Assignment::Flood
            && self.labels == self.prev_labels
            && same_planes(&self.planes, &planes)
            && self
                .stats
                .iter()
                .zip(&seeds)
                .all(|(s, &(f, _))| s.best_face == f);
        self.fixed_point = fixed.then_some(FixedPoint { planes, seeds });
        self.internal_error()
    }

    /// Whether the labels, planes and `seeds` are those of the last flood step's fixed point
    /// (see [`Approximator::flood_step`]).
    fn at_fixed_point(&self, seeds: &[(u32, u32)]) -> bool {
        self.fixed_point.as_ref().is_some_and(|p| {
            self.assignment == Assignment::Flood
                && p.seeds == seeds
                && same_planes(&p.planes, &self.planes)
                && self.prev_labels == self.labels
        })
    }

    /// Makes moments, proxies and statistics exact again after boundary steps (a full refit);
    /// the last history entry becomes the exact distortion.
    pub(super) fn settle(&mut self) {
        if self.stale {
            self.stale = false;
            // the labels do not change: the relaxation's memo stays valid
            let (flooded, relax) = (self.flooded, std::mem::take(&mut self.relax));
            self.refit();
            (self.flooded, self.relax) = (flooded, relax);
            let e = self.internal_error();
            if let Some(last) = self.history.last_mut() {
                *last = e;
            }
        }
    }

    /// Runs `n` Lloyd iterations (with teleportation attempts if enabled) and returns the
    /// final distortion.
    pub fn run(&mut self, n: usize) -> Result<f64, ApproxError> {
        self.lloyd(n, None, false, &mut |_, _, _| ControlFlow::Continue(()))
    }

    /// Runs Lloyd iterations until one lowers the distortion by less than the fraction
    /// `tolerance` of its previous value (or the distortion is zero), at most
    /// `max_iterations`. Returns the final distortion.
    pub fn run_to_convergence(
        &mut self,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<f64, ApproxError> {
        check_nonneg("tolerance", tolerance)?;
        self.lloyd(max_iterations, Some(tolerance), false, &mut |_, _, _| {
            ControlFlow::Continue(())
        })
    }

    /// Like [`Approximator::run`] / [`Approximator::run_to_convergence`], but ends in the
    /// state of least distortion met on the way (Lloyd steps with flooding are not guaranteed
    /// to descend, notably with L² on curved surfaces; boundary steps are). `tolerance = None`
    /// runs all `max_iterations`.
    /// `on_iteration(i, error)` is called after each iteration `i` (from 1).
    pub fn run_keep_best(
        &mut self,
        max_iterations: usize,
        tolerance: Option<f64>,
        on_iteration: &mut dyn FnMut(usize, f64),
    ) -> Result<f64, ApproxError> {
        self.run_keep_best_observed(max_iterations, tolerance, &mut |_, i, e| {
            on_iteration(i, e);
            ControlFlow::Continue(())
        })
    }

    /// [`Approximator::run_keep_best`] for an interactive session: `observe(engine, i, error)`
    /// sees the engine after each iteration `i` (from 1): its labels, error and history are
    /// current (with [`Assignment::Boundary`] the per-region statistics of the proxies may lag
    /// until the run ends). Returning [`ControlFlow::Break`] stops the run there, still ending in
    /// the state of least distortion met.
    pub fn run_keep_best_observed(
        &mut self,
        max_iterations: usize,
        tolerance: Option<f64>,
        observe: &mut dyn FnMut(&Self, usize, f64) -> ControlFlow<()>,
    ) -> Result<f64, ApproxError> {
        if let Some(t) = tolerance {
            check_nonneg("tolerance", t)?;
        }
        self.lloyd(max_iterations, tolerance, true, observe)
    }

    /// The general form of the `run` methods: at most `max_iterations` iterations (stopping
    /// early as [`Approximator::run_to_convergence`] does when `tolerance` is set), ending in
    /// the state of least distortion met with `keep_best` (as [`Approximator::run_keep_best`]);
    /// `on_iteration(i, error)` is called after each iteration `i` (from 1).
    pub fn run_observed(
        &mut self,
        max_iterations: usize,
        tolerance: Option<f64>,
        keep_best: bool,
        on_iteration: &mut dyn FnMut(usize, f64),
    ) -> Result<f64, ApproxError> {
        if let Some(t) = tolerance {
            check_nonneg("tolerance", t)?;
        }
        self.lloyd(max_iterations, tolerance, keep_best, &mut |_, i, e| {
            on_iteration(i, e);
            ControlFlow::Continue(())
        })
    }

    /// The loop of the `run` methods: at most `max_iterations` iterations, a teleportation
    /// attempt after every `teleport_every` (but the last), stopping early when an iteration
    /// lowers the distortion by less than the fraction `tolerance`; with `keep_best`, ending
    /// in the state of least distortion met.
    pub(super) fn lloyd(
        &mut self,
        max_iterations: usize,
        tolerance: Option<f64>,
        keep_best: bool,
        on_iteration: &mut dyn FnMut(&Self, usize, f64) -> ControlFlow<()>,
    ) -> Result<f64, ApproxError> {
        // Only floods and teleportations can raise the distortion (boundary steps never do):
        // the state before each of them is a candidate for the best, and so is the last.
        let mut best = None;
        let mut best_error = f64::INFINITY;
        let mut remember = |ap: &Self, current: f64| {
            if keep_best && current < best_error {
                best = Some(ap.snapshot());
                best_error = current;
            }
        };
        let mut current = self.current_error()?;
        let mut prev = current;
        let mut cancelled = false;
        for i in 0..max_iterations {
            if self.cancel.is_cancelled() {
                cancelled = true;
                break;
            }
            if self.next_step_floods() {
                remember(self, current);
            }
            let e = self.step();
            current = e;
            if on_iteration(self, i + 1, e * self.error_unit).is_break() {
                break;
            }
            if self.teleport_every > 0
                && (i + 1) % self.teleport_every == 0
                && i + 1 < max_iterations
            {
                remember(self, current);
                self.settle();
                let moved = self.teleport_batch(self.teleport_max)?;
                if moved > 0 && self.assignment == Assignment::Auto {
                    // the teleportation's flood stands for the flood the next boundary
                    // iteration would start with
                    self.flooded = true;
                }
                current = self.internal_error();
            }
            if let Some(t) = tolerance {
                if prev <= 0.0 || (prev - e) / prev < t {
                    break;
                }
            }
            prev = e;
        }
        self.settle();
        if let Some(best) = best {
            if self.internal_error() > best_error {
                self.restore(best);
            }
        }
        if cancelled {
            return Err(ApproxError::Cancelled);
        }
        Ok(self.error())
    }

    /// The current labels and proxies (internal order), to return to with `restore`.
    pub(super) fn snapshot(&self) -> (Vec<u32>, Vec<Plane>) {
        (self.labels.clone(), self.planes.clone())
    }

    /// Returns to a snapshot taken by `snapshot` (the history is kept).
    pub(super) fn restore(&mut self, snap: (Vec<u32>, Vec<Plane>)) {
        (self.labels, self.planes) = snap;
        self.refit();
    }

    /// The internal distortion, once seeded.
    pub(super) fn current_error(&self) -> Result<f64, ApproxError> {
        if self.is_seeded() {
            Ok(self.internal_error())
        } else {
            Err(ApproxError::NotSeeded)
        }
    }

    /// Floods from `seeds` (internal face, label) with the current planes, over all faces.
    pub(super) fn reflood(&mut self, seeds: &[(u32, u32)]) {
        self.labels.clear();
        self.labels.resize(self.perm.len(), UNASSIGNED);
        self.flood_labels(seeds);
    }

    /// Refits every proxy to its region and recomputes the region statistics.
    pub(super) fn refit(&mut self) {
        self.forget_iteration();
        self.refit_regions(None);
    }

    /// The labels changed by something else than an iteration: the next boundary iteration
    /// floods first, and evaluates every boundary face.
    pub(super) fn forget_iteration(&mut self) {
        self.flooded = false;
        self.relax.forget();
    }

    /// [`Self::refit`] for the regions `dirty` flags (all with `None`); the others must have
    /// kept their faces and their fitted plane since the last refit, so that their moments,
    /// plane and statistics are already those a full refit would give them (a fit from the
    /// same moments returns the plane it starts from).
    ///
    /// A full refit (`None`) refits only the regions whose faces or plane changed since the
    /// last refit (see [`Approximator::reuse_fitted`]).
    pub(super) fn refit_regions(&mut self, dirty: Option<&[bool]>) {
        let reused = if dirty.is_none() {
            self.reuse_fitted()
        } else {
            None
        };
        let dirty = dirty.or(reused.as_deref());
        let k = self.planes.len();
        let (data, labels, metric) = (&self.data, &self.labels, self.metric);
        let moments = with_metric!(metric, M => flood::region_moments::<M>(data, labels, k, dirty));
        self.moments = match dirty {
            None => moments,
            Some(dirty) => (moments.into_iter().enumerate())
                .map(|(l, m)| if dirty[l] { m } else { self.moments[l] })
                .collect(),
        };
        let fit = |(l, (m, old)): (usize, (&Moments, &mut Plane))| {
            if dirty.is_none_or(|d| d[l]) {
                *old = metric::fit(metric, m, old).plane;
            }
        };
        if !fits_serially(metric, k) {
            self.moments
                .par_iter()
                .zip(self.planes.par_iter_mut())
                .enumerate()
                .for_each(fit);
        } else {
            self.moments
                .iter()
                .zip(self.planes.iter_mut())
                .enumerate()
                .for_each(fit);
        }
        self.update_stats(dirty);
        self.record_fitted();
    }

    /// Recomputes the statistics of the regions `dirty` flags (all with `None`) against the
    /// current planes (no refit).
    pub(super) fn update_stats(&mut self, dirty: Option<&[bool]>) {
        let (data, labels, planes) = (&self.data, &self.labels, &self.planes);
        let stats =
            with_metric!(self.metric, M => flood::region_stats::<M>(data, labels, planes, dirty));
        self.stats = match dirty {
            None => stats,
            Some(dirty) => (stats.into_iter().enumerate())
                .map(|(l, s)| if dirty[l] { s } else { self.stats[l] })
                .collect(),
        };
    }

    /// Before a full refit: the regions that kept their faces and their fitted plane since the
    /// last refit get back the moments and statistics it computed, which are bit for bit those
    /// a full refit computes for them (the same faces summed in the same order, and a fit from
    /// the same moments returns the plane it starts from). Returns the flags of the other
    /// regions, to be refitted; `None` when every region changed or no refit is on record.
    /// After a flood most regions change at first, few once the partition settles (homer
    /// k = 200 L²: 197 of 200 after the first flood step, 47 after the 20th).
    fn reuse_fitted(&mut self) -> Option<Vec<bool>> {
        let fitted = self.fitted.as_ref()?;
        let k = self.planes.len();
        if fitted.planes.len() != k || fitted.labels.len() != self.labels.len() {
            return None;
        }
        let mut dirty: Vec<bool> = (fitted.planes.iter().zip(&self.planes))
            .map(|(a, b)| !same_planes(std::slice::from_ref(a), std::slice::from_ref(b)))
            .collect();
        let mut clean = dirty.iter().filter(|&&d| !d).count();
        // by blocks of labels (most are equal: a flood moves few faces), until no region is
        // left clean
        const BLOCK: usize = 32;
        let blocks = self.labels.chunks(BLOCK).zip(fitted.labels.chunks(BLOCK));
        for (now, then) in blocks {
            if clean == 0 {
                return None;
            }
            if now == then {
                continue;
            }
            for (&l, &m) in now.iter().zip(then) {
                if l != m {
                    for r in [l, m] {
                        let d = &mut dirty[r as usize];
                        clean -= usize::from(!*d);
                        *d = true;
                    }
                }
            }
        }
        if clean == 0 {
            return None;
        }
        self.moments.clone_from(&fitted.moments);
        self.stats.clone_from(&fitted.stats);
        Some(dirty)
    }

    /// Records the state a refit left, for [`Approximator::reuse_fitted`].
    fn record_fitted(&mut self) {
        let f = self.fitted.get_or_insert_with(Box::default);
        f.labels.clone_from(&self.labels);
        f.planes.clone_from(&self.planes);
        f.moments.clone_from(&self.moments);
        f.stats.clone_from(&self.stats);
    }

    /// The plane of internal face `f` (seed proxy).
    pub(super) fn face_plane(&self, f: usize) -> Plane {
        self.data.face_plane(f, [0.0, 0.0, 1.0])
    }

    pub(super) fn check_k(&self, k: usize) -> Result<(), ApproxError> {
        if k == 0 {
            return Err(ApproxError::ZeroK);
        }
        if k > self.num_faces() {
            return Err(ApproxError::KExceedsFaces {
                k,
                faces: self.num_faces(),
            });
        }
        if k < self.num_components {
            return Err(ApproxError::KBelowComponents {
                k,
                components: self.num_components,
            });
        }
        Ok(())
    }
}

/// Whether `n` proxy fits are better run on the calling thread: a fit is too short to pay for
/// a round trip through the thread pool, unless there are many (an L² fit is an
/// eigen-decomposition, an L²,¹ fit a normalization).
fn fits_serially(metric: MetricKind, n: usize) -> bool {
    match metric {
        MetricKind::L21 => n <= 4096,
        MetricKind::L2 => n <= 32,
    }
}

/// The inputs of a flood step that gave them back (its labels are `prev_labels`).
#[derive(Debug, Clone)]
pub(super) struct FixedPoint {
    planes: Vec<Plane>,
    seeds: Vec<(u32, u32)>,
}

/// The labels, fitted planes, moments and statistics a refit left (see
/// [`Approximator::reuse_fitted`]).
#[derive(Debug, Clone, Default)]
pub(super) struct Fitted {
    labels: Vec<u32>,
    planes: Vec<Plane>,
    moments: Vec<Moments>,
    stats: Vec<flood::RegionStats>,
}

/// Whether two plane lists are equal bit for bit.
fn same_planes(a: &[Plane], b: &[Plane]) -> bool {
    let bits = |p: &Plane| (p.point.map(f64::to_bits), p.normal.map(f64::to_bits));
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| bits(p) == bits(q))
}

fn check_nonneg(name: &'static str, value: f64) -> Result<(), ApproxError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ApproxError::InvalidOption {
            name,
            value,
            expected: "a finite number >= 0",
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::lloyd::{ModelOptions, Seeding};

    fn bits(ap: &Approximator) -> (Vec<u32>, Vec<[u64; 6]>, Vec<u64>) {
        let planes = ap.planes.iter().map(|p| {
            let [a, b, c] = p.point.map(f64::to_bits);
            let [d, e, f] = p.normal.map(f64::to_bits);
            [a, b, c, d, e, f]
        });
        let history = ap.history.iter().map(|e| e.to_bits()).collect();
        (ap.labels.clone(), planes.collect(), history)
    }

    /// Skipping the floods at a fixed point gives, step by step, what flooding every step
    /// gives (labels, planes, statistics and history bit for bit), on shapes that reach fixed
    /// points (boxes: flat faces) and one that keeps moving (a sphere), with both metrics;
    /// the skip does happen; and changing the weights at a fixed point ends the skipping.
    #[test]
    fn fixed_point_skip_equals_flooding_every_step() {
        let mut skipped = 0;
        for metric in [MetricKind::L21, MetricKind::L2] {
            for (mesh, k) in [
                (crate::shapes::cube(4), 6),
                (crate::shapes::box_mesh(1.0, 2.0, 0.5, 5), 9),
                (crate::shapes::icosphere(2), 10),
            ] {
                let options = ModelOptions {
                    metric,
                    ..ModelOptions::default()
                };
                let mut skip = Approximator::new(&mesh, &options).unwrap();
                skip.seed(k, Seeding::Hierarchical, 1).unwrap();
                let mut every = skip.clone();
                for i in 0..12 {
                    if i == 8 {
                        let w: Vec<f64> = (0..mesh.num_faces())
                            .map(|f| 1.0 + (f % 3) as f64)
                            .collect();
                        skip.set_weights(Some(&w)).unwrap();
                        every.set_weights(Some(&w)).unwrap();
                        assert!(skip.fixed_point.is_none());
                    }
                    let seeds: Vec<(u32, u32)> = (skip.stats.iter().enumerate())
                        .map(|(l, s)| (s.best_face, l as u32))
                        .collect();
                    skipped += usize::from(skip.at_fixed_point(&seeds));
                    skip.step();
                    every.fixed_point = None;
                    every.step();
                    assert_eq!(bits(&skip), bits(&every), "{metric:?} k = {k}, step {i}");
                    assert_eq!(skip.stats, every.stats);
                }
            }
        }
        assert!(skipped > 10, "{skipped} steps skipped");
    }

    /// A refit that keeps the regions unchanged since the last refit gives what a refit from
    /// scratch gives (moments, planes and statistics bit for bit), after flood steps, boundary
    /// steps and teleportations, with both metrics; and it does keep regions.
    #[test]
    fn refit_keeping_unchanged_regions_equals_a_refit_from_scratch() {
        let mut kept = 0;
        for metric in [MetricKind::L21, MetricKind::L2] {
            for (mesh, k) in [
                (crate::shapes::box_mesh(1.0, 2.0, 0.5, 5), 9),
                (crate::shapes::icosphere(3), 24),
                (crate::shapes::torus(2.0, 0.5, 24, 12), 16),
            ] {
                for assignment in [Assignment::Flood, Assignment::Boundary] {
                    let options = ModelOptions {
                        metric,
                        ..ModelOptions::default()
                    };
                    let mut ap = Approximator::new(&mesh, &options).unwrap();
                    ap.set_assignment(assignment);
                    ap.seed(k, Seeding::Hierarchical, 2).unwrap();
                    for i in 0..10 {
                        let before = ap.fitted.clone();
                        ap.iterate().unwrap();
                        if i % 4 == 3 {
                            ap.teleport_batch(4).unwrap();
                        }
                        let mut probe = ap.clone();
                        probe.fitted = before;
                        kept += probe
                            .reuse_fitted()
                            .map_or(0, |d| d.iter().filter(|&&d| !d).count());
                        let mut scratch = ap.clone();
                        scratch.fitted = None;
                        scratch.refit();
                        let what = format!("{metric:?} k = {k} {assignment:?}, step {i}");
                        assert_eq!(bits(&ap).1, bits(&scratch).1, "{what}");
                        assert_eq!(ap.moments, scratch.moments, "{what}");
                        assert_eq!(ap.stats, scratch.stats, "{what}");
                    }
                }
            }
        }
        assert!(kept > 50, "{kept} regions kept");
    }
}
