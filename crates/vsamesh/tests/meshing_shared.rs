//! Meshing of every shared mesh: validity and conciseness over k and metrics (release-mode
//! tests).
//!
//! Two sweeps over ../shared/meshes × k ∈ {20, 50, 200, 1000} (k ≤ F/10) × both metrics, each
//! partitioned with 5 Lloyd iterations:
//! * raw meshes (only faces repeating a vertex dropped): the closed manifold ones must give valid
//!   output, the others valid output or a specific error (listed);
//! * meshes after load-time repair ([`vsamesh::mesh::repair::repair`], as the CLI runs), plus
//!   the Stanford dragon: every output valid, and concise ([`concise_enough`], with
//!   a list of known exceptions that must only shrink).
//!
//! `VSA_MESHES=a,b` and `VSA_K=20,50` restrict the runs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::time::Instant;
use vsamesh::meshing::{self, Meshing, MeshingOptions};
use vsamesh::{MetricKind, PartitionOptions, TriMesh};

/// One meshing run.
struct Run {
    name: String,
    k: usize,
    metric: MetricKind,
    faces: usize,
    /// Boundary loops of the input.
    loops: usize,
    /// Boundary loops + components + genus of the input.
    features: usize,
    result: Result<Meshing, String>,
    partition_s: f64,
    /// Output triangles facing away from the input surface nearest their centroid.
    against_nearest: usize,
}

/// The conciseness bound, from the figures measured on the shared meshes: at most 10 output
/// vertices per proxy plus 6 per input boundary loop (every loop needs three anchors or more,
/// and the mesh boundary is subdivided like a sharp crease), and at most 20 output faces per
/// proxy plus 6 per input boundary loop. The paper and CGAL give 2–5 vertices per proxy on
/// closed meshes; measured here (5 Lloyd iterations, after repair): median 2.2 vertices per
/// proxy at k = 200, 1.6 at k = 1000, the dragon at k = 200 about 7.5.
fn concise_enough(r: &Run, m: &Meshing) -> bool {
    let (v, f) = (m.validation.vertices, m.validation.faces);
    v <= 10 * r.k + 6 * r.loops && f <= 20 * r.k + 6 * r.loops
}

/// Boundary loops + components + genus of `mesh` (the features besides the proxies that the
/// output must have vertices for).
fn features(mesh: &TriMesh) -> usize {
    let info = vsamesh::mesh::stats::MeshInfo::compute(mesh);
    info.boundary_loops + info.components + info.genus.unwrap_or(0) as usize
}

/// Partitions and meshes `mesh` for every k and metric.
fn sweep(name: &str, mesh: &TriMesh, ks: &[usize], out: &mut Vec<Run>) {
    let nf = mesh.num_faces();
    let bvh = vsamesh::eval::bvh::Bvh::new(mesh);
    let topo = vsamesh::mesh::topology::Topology::new(mesh);
    let loops = vsamesh::mesh::stats::MeshInfo::compute(mesh).boundary_loops;
    let extra = features(mesh);
    for &k in ks {
        if k > nf / 10 {
            continue;
        }
        for metric in [MetricKind::L21, MetricKind::L2] {
            let mut options = PartitionOptions::default();
            options.k = Some(k);
            options.iterations = 5;
            options.raise_k = true;
            options.model.metric = metric;
            let t = Instant::now();
            let (p, _) = match vsamesh::partition(mesh, &options) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("{name} k={k} {metric}: partition error: {e}");
                    continue;
                }
            };
            let partition_s = t.elapsed().as_secs_f64();
            let result =
                meshing::extract_mesh(mesh, &p.labels, &p.proxies, &MeshingOptions::default())
                    .map_err(|e| e.to_string());
            let against_nearest = match &result {
                Ok(m) => against_nearest(mesh, &bvh, &topo, m),
                Err(_) => 0,
            };
            let run = Run {
                name: name.to_string(),
                k: p.proxies.len(),
                metric,
                faces: nf,
                loops,
                features: extra,
                result,
                partition_s,
                against_nearest,
            };
            print_run(&run);
            out.push(run);
        }
    }
}

/// An independent look at the flipped-face rule: output triangles whose normal points against
/// the input surface at the point nearest their centroid (the area vector of the nearest input
/// face and its edge neighbours). Scans are crumpled at the scale of a few faces, so this is a
/// figure to report, not a rule.
fn against_nearest(
    mesh: &TriMesh,
    bvh: &vsamesh::eval::bvh::Bvh,
    topo: &vsamesh::mesh::topology::Topology,
    m: &Meshing,
) -> usize {
    use vsamesh::geometry::{add, cross, dot, scale, sub, triangle_area_vector};
    let area = |f: usize| {
        let [a, b, c] = mesh.corners(f);
        triangle_area_vector(a, b, c)
    };
    m.triangles
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|v| m.mesh.positions[v as usize]);
            let g = scale(add(add(a, b), c), 1.0 / 3.0);
            let f = bvh.closest(g, None).face as usize;
            let mut n = area(f);
            for &o in &topo.neighbors[f] {
                if o != vsamesh::mesh::topology::NO_FACE {
                    n = add(n, area(o as usize));
                }
            }
            dot(cross(sub(b, a), sub(c, a)), n) < 0.0
        })
        .count()
}

fn print_run(r: &Run) {
    match &r.result {
        Ok(m) => {
            let (v, c) = (&m.validation, &m.refinement);
            eprintln!(
                "{:20} F={:7} k={:4} {:3} loops={:3} ok={:5} V={:6} F={:6} V/k={:5.2} rejected={:3} rounds={:2} arc+={:4} steiner+={:4} pinned={:3} planar={:2} collapsed={:2} exploded={:2} failed={} handles={} against_nearest={} disp={:.2e} mesh={:.3}s ({:.2}us/F) part={:.2}s {:?}",
                r.name, r.faces, r.k, r.metric, r.loops, v.ok, v.vertices, v.faces,
                v.vertices as f64 / r.k as f64, c.rejected_regions(), c.rounds, c.arc_anchors,
                c.steiner_anchors, c.pinned_anchors, c.planar_regions, c.collapsed_regions,
                c.exploded_regions, c.failed_regions, c.closed_handles, r.against_nearest,
                m.max_anchor_displacement_relative, m.timings.total_s,
                m.timings.total_s * 1e6 / r.faces as f64, r.partition_s, v.problems
            );
        }
        Err(e) => eprintln!("{} k={} {}: meshing error: {e}", r.name, r.k, r.metric),
    }
}

fn ks() -> Vec<usize> {
    std::env::var("VSA_K")
        .map(|v| v.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or(vec![20, 50, 200, 1000])
}

fn selected(name: &str) -> bool {
    match std::env::var("VSA_MESHES") {
        Ok(f) => f.split(',').any(|x| x == name),
        Err(_) => true,
    }
}

/// Raw shared meshes but the dragon (too slow for this sweep; it runs after repair below): the
/// closed manifold ones must mesh validly, the others validly or with a specific error.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release-mode test: cargo test --release --test meshing_shared"
)]
fn raw_shared_meshes_mesh_validly() {
    let Some(dir) = support::shared_meshes() else {
        eprintln!("no shared meshes; skipped");
        return;
    };
    let mut failures = Vec::new();
    let mut others = Vec::new();
    let mut runs = Vec::new();
    for e in support::manifest(&dir) {
        let (name, path, closed) = (e.name.clone(), e.path.clone(), e.closed_manifold());
        if name == "stanford-dragon" || !selected(&name) {
            continue;
        }
        let mesh = support::load(&path);
        let start = runs.len();
        sweep(&name, &mesh, &ks(), &mut runs);
        for r in &runs[start..] {
            let problem = match &r.result {
                Ok(m) if m.validation.ok => continue,
                Ok(m) => format!("{:?}", m.validation.problems),
                Err(e) => e.clone(),
            };
            let line = format!("{} k={} {}: {problem}", r.name, r.k, r.metric);
            if closed {
                failures.push(line);
            } else {
                others.push(line);
            }
        }
    }
    eprintln!(
        "{} runs; closed manifold meshes: {} invalid; other meshes: {} invalid or errors",
        runs.len(),
        failures.len(),
        others.len()
    );
    for f in &others {
        eprintln!("other mesh: {f}");
    }
    assert!(failures.is_empty(), "invalid outputs: {failures:#?}");
}

/// Every shared mesh after load-time repair (as the CLI loads it), the dragon included: valid
/// and concise output for every run.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release-mode test: cargo test --release --test meshing_shared"
)]
fn repaired_shared_meshes_mesh_validly_and_concisely() {
    let Some(dir) = support::shared_meshes() else {
        eprintln!("no shared meshes; skipped");
        return;
    };
    let mut runs = Vec::new();
    for support::Entry { name, path, .. } in support::manifest(&dir) {
        if !selected(&name) {
            continue;
        }
        let loaded = vsamesh::mesh::io::read_mesh(&path).unwrap().mesh;
        let mesh = vsamesh::mesh::repair::repair(&loaded, &Default::default())
            .unwrap()
            .mesh;
        sweep(&name, &mesh, &ks(), &mut runs);
    }
    let mut bad = Vec::new();
    let mut verbose = Vec::new();
    for r in &runs {
        match &r.result {
            Ok(m) if !m.validation.ok => bad.push(format!(
                "{} k={} {}: invalid: {:?}",
                r.name, r.k, r.metric, m.validation.problems
            )),
            Ok(m) if !concise_enough(r, m) => {
                eprintln!(
                    "{} k={} {}: {} vertices, {} faces for {} proxies, {} input loops and {} \
                     features in all (loops, components, handles)",
                    r.name,
                    r.k,
                    r.metric,
                    m.validation.vertices,
                    m.validation.faces,
                    r.k,
                    r.loops,
                    r.features
                );
                verbose.push(format!("{} k={} {}", r.name, r.k, r.metric));
            }
            Ok(_) => {}
            Err(e) => bad.push(format!("{} k={} {}: {e}", r.name, r.k, r.metric)),
        }
    }
    let ok: Vec<&Meshing> = runs.iter().filter_map(|r| r.result.as_ref().ok()).collect();
    let worst_disp = ok
        .iter()
        .map(|m| m.max_anchor_displacement_relative)
        .fold(0.0, f64::max);
    eprintln!(
        "{} runs after repair; {} invalid; {} over the conciseness bound; worst anchor \
         displacement {worst_disp:.4} of the diagonal",
        runs.len(),
        bad.len(),
        verbose.len()
    );
    // validity is the guarantee: no exception
    assert!(bad.is_empty(), "{bad:#?}");
    // conciseness is a target not met everywhere yet: these runs are over the bound today
    // (all valid). The list must shrink, never grow: a new entry fails, and so does a fixed
    // one (remove it from the list when it is fixed).
    // The run left: the dragon (genus 55) at k = 20 with L² needs vertices for its handles
    // beyond the proxies. The interior vertices of curved regions took 8 runs off the list
    // (the elephant's holes, 3ds Max's components, fertility, the armadillo and the dragon at
    // k = 20 L²,¹ and k = 50: the paper's test no longer splits arcs within a quarter of the
    // partition's flatness) and put the tardis at k = 20 with L² on it (217 vertices for
    // 200); measuring the anchors no output triangle uses (5a2650d) took it off again (189).
    const KNOWN_VERBOSE: &[&str] = &["stanford-dragon k=20 l2"];
    let known: Vec<String> = KNOWN_VERBOSE.iter().map(|s| s.to_string()).collect();
    let mut got = verbose.clone();
    got.sort();
    let mut want = known.clone();
    want.sort();
    if runs.iter().any(|r| r.name == "stanford-dragon") {
        assert_eq!(got, want, "runs over the conciseness bound changed");
    } else {
        // without the dragon (debug builds skip it) compare the rest
        want.retain(|w| !w.starts_with("stanford-dragon"));
        assert_eq!(got, want, "runs over the conciseness bound changed");
    }
}

/// The deviation criterion on shared meshes it was not tuned on (the tuning used fandisk,
/// mech-holes-shark, max-planck, homer and armadillo): every output valid, and the measured
/// symmetric Hausdorff distance within 1.5 times the threshold (the refinement's measure is
/// local and at vertices, centroids and triangle samples; flips and polygons may add a
/// quarter of the threshold).
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release-mode test: cargo test --release --test meshing_shared"
)]
fn deviation_criterion_is_valid_and_within_its_threshold_on_shared_meshes() {
    let Some(dir) = support::shared_meshes() else {
        eprintln!("no shared meshes; skipped");
        return;
    };
    let threshold = 0.01;
    let mut bad = Vec::new();
    for support::Entry { name, path, .. } in support::manifest(&dir) {
        if ![
            "fertility",
            "rotor",
            "anchor",
            "bunny-small",
            "couplingdown",
            "screwdriver",
        ]
        .contains(&name.as_str())
        {
            continue;
        }
        let mesh = support::load(&path);
        for metric in [MetricKind::L21, MetricKind::L2] {
            let mut options = PartitionOptions::default();
            options.k = Some(50);
            options.iterations = 5;
            options.raise_k = true;
            options.model.metric = metric;
            let (p, _) = vsamesh::partition(&mesh, &options).unwrap();
            let m = meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &{
                let mut meshing = MeshingOptions::default();
                meshing.chord = meshing::ChordCriterion::Deviation { threshold };
                meshing
            })
            .unwrap();
            let out = TriMesh::new(m.mesh.positions.clone(), m.triangles.clone()).unwrap();
            let h = vsamesh::eval::hausdorff(&mesh, &out, &{
                let mut distance = vsamesh::eval::DistanceOptions::default();
                distance.samples = 100_000;
                distance
            })
            .unwrap()
            .hausdorff_relative;
            eprintln!(
                "{name} k=50 {metric}: {} vertices, H = {:.3} %",
                m.validation.vertices,
                100.0 * h
            );
            assert!(
                m.validation.ok,
                "{name} {metric}: {:?}",
                m.validation.problems
            );
            if h > 1.5 * threshold {
                bad.push(format!("{name} {metric}"));
            }
        }
    }
    // (couplingdown L²,¹ read 1.77 % while the regions simplified by collapses went unmeasured
    // and long input slivers were checked at their centroids only; 1.02 % since)
    assert!(bad.is_empty(), "runs over 1.5x the threshold: {bad:?}");
}

/// The default chords (balanced) on a piecewise-planar CAD part: blade at k = 200 is exact
/// (every crease and border kink gets its vertex) where the paper's test cuts a border corner
/// (H = 0.20 % of the diagonal), for about the same vertices.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release-mode test: cargo test --release --test meshing_shared"
)]
fn balanced_chords_make_the_blade_exact() {
    let Some(dir) = support::shared_meshes() else {
        eprintln!("no shared meshes; skipped");
        return;
    };
    let Some(entry) = support::manifest(&dir)
        .into_iter()
        .find(|e| e.name == "blade")
    else {
        eprintln!("no blade in the shared meshes; skipped");
        return;
    };
    let mesh = support::load(&entry.path);
    for metric in [MetricKind::L21, MetricKind::L2] {
        let mut options = PartitionOptions::default();
        options.k = Some(200);
        options.model.metric = metric;
        let (p, _) = vsamesh::partition(&mesh, &options).unwrap();
        let run = |chord: meshing::ChordCriterion| {
            let mut meshing = MeshingOptions::default();
            meshing.chord = chord;
            let m = meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &meshing).unwrap();
            assert!(m.validation.ok, "{chord:?}: {:?}", m.validation.problems);
            let out = TriMesh::new(m.mesh.positions.clone(), m.triangles.clone()).unwrap();
            let h = vsamesh::eval::hausdorff(&mesh, &out, &Default::default())
                .unwrap()
                .hausdorff_relative;
            (m.validation.vertices, h)
        };
        let t = meshing::DEFAULT_CHORD_THRESHOLD;
        let (vb, hb) = run(MeshingOptions::default().chord);
        let (vp, hp) = run(meshing::ChordCriterion::Paper { threshold: t });
        eprintln!("blade k=200 {metric}: balanced {vb} V, H {hb:.2e}; paper {vp} V, H {hp:.2e}");
        assert!(hb < 1e-5, "{metric}: balanced H {hb}");
        assert!(hp > 1e-3, "{metric}: paper H {hp}");
        assert!(
            vb as f64 <= 1.05 * vp as f64,
            "{metric}: {vb} vs {vp} vertices"
        );
    }
}

/// The polygons a user opens, triangulated as a viewer does (a fan from each polygon's first
/// vertex).
fn fan(m: &Meshing) -> TriMesh {
    let p = &m.mesh;
    let tris = (0..p.offsets.len() - 1)
        .flat_map(|f| {
            let face = &p.indices[p.offsets[f] as usize..p.offsets[f + 1] as usize];
            (1..face.len() - 1).map(move |i| [face[0], face[i], face[i + 1]])
        })
        .collect();
    TriMesh::new(p.positions.clone(), tris).unwrap()
}

/// A deviation target holds for the polygon output as a viewer triangulates it, also when
/// the default chords' output is the one kept (pinion at 1 %: its polygons once read 1.02 %
/// fanned while its triangles read 0.53 %).
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release-mode test: cargo test --release --test meshing_shared"
)]
fn a_deviation_target_holds_for_fanned_polygons() {
    let Some(dir) = support::shared_meshes() else {
        eprintln!("no shared meshes; skipped");
        return;
    };
    for support::Entry { name, path, .. } in support::manifest(&dir) {
        if !["pinion", "fandisk", "blade"].contains(&name.as_str()) {
            continue;
        }
        let mesh = support::load(&path);
        let mut options = PartitionOptions::default();
        options.k = Some(50);
        let (p, _) = vsamesh::partition(&mesh, &options).unwrap();
        for d in [0.005, 0.01] {
            let t = meshing::extract_mesh_within(
                &mesh,
                &p.labels,
                &p.proxies,
                &MeshingOptions::default(),
                d,
            )
            .unwrap();
            assert!(t.target_met && t.meshing.validation.ok, "{name} {d}");
            let h = vsamesh::eval::hausdorff(&mesh, &fan(&t.meshing), &Default::default())
                .unwrap()
                .hausdorff_relative;
            eprintln!(
                "{name} D={d}: {} chords, {} vertices, H {:.4} % (fanned {:.4} %)",
                t.chord.name(),
                t.meshing.validation.vertices,
                100.0 * t.hausdorff_relative,
                100.0 * h
            );
            assert!(h <= d, "{name} D = {d}: fanned polygons at {h}");
        }
    }
}

/// The tips of a scan's thin folds reach the output: on the Stanford dragon at k = 1,600 a
/// deviation target of 0.25 % was missed (0.271 %, the tip of a fold under the belly) because
/// the anchor put there made a cell inside one other cell, which no output triangle used, and
/// the refinement took an anchor for on the output. Now such an anchor is measured like any
/// vertex, and two vertices around its cell take anchors.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release-mode test: cargo test --release --test meshing_shared"
)]
fn a_deviation_target_reaches_the_tips_of_scan_folds() {
    let Some(dir) = support::shared_meshes() else {
        eprintln!("no shared meshes; skipped");
        return;
    };
    let Some(dragon) = support::manifest(&dir)
        .into_iter()
        .find(|e| e.name == "stanford-dragon")
    else {
        eprintln!("no dragon; skipped");
        return;
    };
    let loaded = vsamesh::mesh::io::read_mesh(&dragon.path).unwrap().mesh;
    let mesh = vsamesh::mesh::repair::repair(&loaded, &Default::default())
        .unwrap()
        .mesh;
    let mut options = PartitionOptions::default();
    options.k = Some(1600);
    let (p, _) = vsamesh::partition(&mesh, &options).unwrap();
    let d = 0.0025;
    let t =
        meshing::extract_mesh_within(&mesh, &p.labels, &p.proxies, &MeshingOptions::default(), d)
            .unwrap();
    let out = TriMesh::new(
        t.meshing.mesh.positions.clone(),
        t.meshing.triangles.clone(),
    )
    .unwrap();
    let h = vsamesh::eval::hausdorff(&loaded, &out, &Default::default())
        .unwrap()
        .hausdorff_relative;
    eprintln!(
        "dragon k=1600 D={d}: {} vertices, H {:.4} % (measured by the search {:.4} %)",
        t.meshing.validation.vertices,
        100.0 * h,
        100.0 * t.hausdorff_relative
    );
    assert!(
        t.meshing.validation.ok,
        "{:?}",
        t.meshing.validation.problems
    );
    assert!(t.target_met && h <= d, "H = {h}");
}
