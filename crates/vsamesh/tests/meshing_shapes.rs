//! Meshing of procedural shapes with known answers (paper §4).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vsamesh::meshing::{self, ChordCriterion, MeshingOptions, OutputKind};
use vsamesh::{shapes, MetricKind, PartitionOptions, TriMesh};

fn partition(mesh: &TriMesh, k: usize, metric: MetricKind, seed: u64) -> vsamesh::Partition {
    let mut options = PartitionOptions::default();
    options.k = Some(k);
    options.seed = seed;
    options.model.metric = metric;
    vsamesh::partition(mesh, &options).unwrap().0
}

fn mesh_it(mesh: &TriMesh, p: &vsamesh::Partition, output: OutputKind) -> meshing::Meshing {
    let mut options = MeshingOptions::default();
    options.output = output;
    meshing::extract_mesh(mesh, &p.labels, &p.proxies, &options).unwrap()
}

#[test]
fn cube_k6_gives_8_vertices_and_6_quads() {
    for n in [1, 2, 5] {
        let mesh = shapes::cube(n);
        for metric in [MetricKind::L21, MetricKind::L2] {
            let p = partition(&mesh, 6, metric, 0);
            let m = mesh_it(&mesh, &p, OutputKind::Polygons);
            assert!(m.validation.ok, "{:?}", m.validation.problems);
            assert_eq!(m.mesh.positions.len(), 8, "n={n} {metric}");
            assert_eq!(m.mesh.num_faces(), 6, "n={n} {metric}");
            assert!(m.mesh.faces().all(|f| f.len() == 4));
            assert_eq!(m.triangles.len(), 12);
            assert!(m.max_anchor_displacement < 1e-12);
            let t = mesh_it(&mesh, &p, OutputKind::Triangles);
            assert!(t.validation.ok, "{:?}", t.validation.problems);
            assert_eq!(t.mesh.num_faces(), 12);
        }
    }
}

/// Labels by face normal: one label per distinct (rounded) normal direction, in order of first
/// appearance; proxies are the exact face planes.
fn labels_by_normal(mesh: &TriMesh) -> (Vec<u32>, Vec<vsamesh::Proxy>) {
    let mut keys: Vec<([i64; 3], [f64; 3], [f64; 3])> = Vec::new();
    let mut labels = Vec::new();
    for f in 0..mesh.num_faces() {
        let [a, b, c] = mesh.corners(f);
        let n =
            vsamesh::geometry::normalize(vsamesh::geometry::triangle_area_vector(a, b, c)).unwrap();
        let key = n.map(|x| (x * 1e6).round() as i64);
        let l = match keys.iter().position(|k| k.0 == key) {
            Some(l) => l,
            None => {
                keys.push((key, n, a));
                keys.len() - 1
            }
        };
        labels.push(l as u32);
    }
    let proxies = keys
        .iter()
        .map(|&(_, normal, center)| vsamesh::Proxy {
            center,
            normal,
            area: 0.0,
            error: 0.0,
            faces: 0,
        })
        .collect();
    (labels, proxies)
}

/// Labels by component and normal (for several components).
fn labels_by_component_and_normal(
    mesh: &TriMesh,
    split_at_x: f64,
) -> (Vec<u32>, Vec<vsamesh::Proxy>) {
    let (normal_labels, proxies) = labels_by_normal(mesh);
    let k = proxies.len() as u32;
    let mut out_proxies = proxies.clone();
    out_proxies.extend(proxies.iter().map(|p| vsamesh::Proxy {
        center: [p.center[0] + 3.0, p.center[1], p.center[2]],
        ..*p
    }));
    let labels = (0..mesh.num_faces())
        .map(|f| {
            let right = mesh.corners(f)[0][0] > split_at_x;
            normal_labels[f] + if right { k } else { 0 }
        })
        .collect();
    (labels, out_proxies)
}

fn run(
    mesh: &TriMesh,
    labels: &[u32],
    proxies: &[vsamesh::Proxy],
    output: OutputKind,
) -> meshing::Meshing {
    // the paper's construction (its chord criterion, no deviation refinement): the exact
    // vertex counts below are its answers
    let mut options = MeshingOptions::default();
    options.output = output;
    options.chord = ChordCriterion::Paper {
        threshold: meshing::DEFAULT_CHORD_THRESHOLD,
    };
    let m = meshing::extract_mesh(mesh, labels, proxies, &options).unwrap();
    assert!(m.validation.ok, "{:?}", m.validation.problems);
    m
}

#[test]
fn open_box_keeps_its_rim() {
    let cube = shapes::cube(3);
    let tris: Vec<[u32; 3]> = (0..cube.num_faces())
        .filter(|&f| cube.corners(f).iter().any(|p| p[2] < 1.0))
        .map(|f| cube.triangles()[f])
        .collect();
    let mesh = TriMesh::new(cube.positions().to_vec(), tris).unwrap();
    // drop the unreferenced centre vertices of the removed side
    let (labels, proxies) = labels_by_normal(&mesh);
    assert_eq!(proxies.len(), 5);
    let m = run(&mesh, &labels, &proxies, OutputKind::Polygons);
    assert_eq!(m.mesh.positions.len(), 8);
    assert_eq!(m.mesh.num_faces(), 5);
    assert!(m.mesh.faces().all(|f| f.len() == 4));
    assert_eq!(m.validation.boundary_loops, 1);
    assert_eq!(m.validation.boundary_edges, 4);
    let t = run(&mesh, &labels, &proxies, OutputKind::Triangles);
    assert_eq!(t.mesh.num_faces(), 10);
}

#[test]
fn two_cubes_stay_two_components() {
    let mesh = shapes::concat(&[
        shapes::cube(2),
        shapes::translated(&shapes::cube(2), [3.0, 0.0, 0.0]),
    ]);
    let (labels, proxies) = labels_by_component_and_normal(&mesh, 1.5);
    let m = run(&mesh, &labels, &proxies, OutputKind::Polygons);
    assert_eq!(m.mesh.positions.len(), 16);
    assert_eq!(m.mesh.num_faces(), 12);
    assert_eq!(m.validation.components, 2);
    assert!(m.validation.closed);
    // the same with a partition
    let p = partition(&mesh, 12, MetricKind::L21, 3);
    let m = mesh_it(&mesh, &p, OutputKind::Polygons);
    assert!(m.validation.ok, "{:?}", m.validation.problems);
    assert_eq!(m.mesh.positions.len(), 16);
    assert_eq!(m.mesh.num_faces(), 12);
}

#[test]
fn open_cylinder_in_six_sectors_is_a_hexagonal_tube() {
    let (nu, nv) = (24, 4);
    let mesh = shapes::open_cylinder(1.0, 2.0, nu, nv);
    // faces come in pairs per quad, quads ordered by angle i then height j
    let labels: Vec<u32> = (0..mesh.num_faces())
        .map(|f| ((f / 2) / nv / (nu / 6)) as u32)
        .collect();
    let proxies: Vec<vsamesh::Proxy> = (0..6)
        .map(|s| {
            let a = (s as f64 + 0.5) / 6.0 * std::f64::consts::TAU;
            let r = (std::f64::consts::PI / 6.0).cos();
            vsamesh::Proxy {
                center: [r * a.cos(), r * a.sin(), 1.0],
                normal: [a.cos(), a.sin(), 0.0],
                area: 0.0,
                error: 0.0,
                faces: 0,
            }
        })
        .collect();
    let m = run(&mesh, &labels, &proxies, OutputKind::Polygons);
    assert_eq!(m.mesh.positions.len(), 12);
    assert_eq!(m.mesh.num_faces(), 6);
    assert!(m.mesh.faces().all(|f| f.len() == 4));
    assert_eq!(m.validation.boundary_loops, 2);
    let t = run(&mesh, &labels, &proxies, OutputKind::Triangles);
    assert_eq!(t.mesh.num_faces(), 12);
}

#[test]
fn torus_in_twelve_blocks() {
    let (nu, nv) = (24, 12);
    let mesh = shapes::torus(2.0, 0.6, nu, nv);
    // 4 blocks around the axis × 3 around the tube
    let labels: Vec<u32> = (0..mesh.num_faces())
        .map(|f| {
            let (i, j) = ((f / 2) / nv, (f / 2) % nv);
            ((i / (nu / 4)) * 3 + j / (nv / 3)) as u32
        })
        .collect();
    let proxies: Vec<vsamesh::Proxy> = (0..12)
        .map(|l| {
            let faces: Vec<usize> = (0..mesh.num_faces()).filter(|&f| labels[f] == l).collect();
            let mut n = [0.0; 3];
            let mut c = [0.0; 3];
            for &f in &faces {
                let [a, b, cc] = mesh.corners(f);
                n = vsamesh::geometry::add(n, vsamesh::geometry::triangle_area_vector(a, b, cc));
                c = vsamesh::geometry::add(
                    c,
                    vsamesh::geometry::scale(
                        vsamesh::geometry::add(vsamesh::geometry::add(a, b), cc),
                        1.0 / 3.0 / faces.len() as f64,
                    ),
                );
            }
            vsamesh::Proxy {
                center: c,
                normal: vsamesh::geometry::normalize(n).unwrap(),
                area: 0.0,
                error: 0.0,
                faces: faces.len(),
            }
        })
        .collect();
    let m = run(&mesh, &labels, &proxies, OutputKind::Triangles);
    eprintln!(
        "torus: {} vertices, {} faces, {:?}",
        m.mesh.positions.len(),
        m.mesh.num_faces(),
        m.refinement
    );
    assert!(m.validation.closed);
    assert_eq!(m.validation.components, 1);
    // 12 junctions (4 blocks meet at each grid corner) + one chord anchor on each of the 4 arcs
    // that span 90° of the outer equator between blocks at a large angle; genus 1: F = 2V
    assert_eq!(m.refinement.chord_anchors, 4);
    assert_eq!(m.mesh.positions.len(), 16);
    assert_eq!(m.mesh.num_faces(), 32);
}

#[test]
fn every_shape_every_k_both_metrics_is_valid() {
    let shapes_list: Vec<(&str, TriMesh)> = vec![
        ("cube", shapes::cube(4)),
        ("box", shapes::box_mesh(2.0, 1.0, 0.5, 4)),
        ("sphere", shapes::icosphere(3)),
        ("torus", shapes::torus(2.0, 0.6, 32, 16)),
        ("cylinder", shapes::open_cylinder(1.0, 2.0, 24, 6)),
        ("grid", shapes::grid(8)),
        (
            "two cubes",
            shapes::concat(&[
                shapes::cube(3),
                shapes::translated(&shapes::cube(3), [2.0, 0.5, 0.0]),
            ]),
        ),
    ];
    for (name, mesh) in &shapes_list {
        for k in [1usize, 2, 3, 6, 12, 30, 100] {
            for metric in [MetricKind::L21, MetricKind::L2] {
                let mut options = PartitionOptions::default();
                options.k = Some(k);
                options.raise_k = true;
                options.model.metric = metric;
                let Ok((p, _)) = vsamesh::partition(mesh, &options) else {
                    continue;
                };
                for output in [OutputKind::Polygons, OutputKind::Triangles] {
                    let mut options = MeshingOptions::default();
                    options.output = output;
                    let m = meshing::extract_mesh(mesh, &p.labels, &p.proxies, &options).unwrap();
                    assert!(
                        m.validation.ok,
                        "{name} k={k} {metric} {output:?}: {:?}",
                        m.validation.problems
                    );
                    assert_eq!(
                        m.mesh.face_proxy.as_ref().unwrap().len(),
                        m.mesh.num_faces()
                    );
                }
            }
        }
    }
}

/// An independent check of the flipped-face rule on surfaces with a closed-form normal: every
/// output triangle of a sphere and a torus, meshed from partitions with both metrics, faces the
/// same side as the analytic normal averaged over the triangle (normal of the surface point
/// nearest each sample; the input triangles all do).
#[test]
fn output_triangles_face_like_the_analytic_surface() {
    use vsamesh::geometry::{add, cross, dot, normalize, scale, sub};
    let sphere_normal = |p: [f64; 3]| normalize(p).unwrap();
    let torus_normal = |p: [f64; 3]| {
        let ring = normalize([p[0], p[1], 0.0]).unwrap();
        normalize(sub(p, scale(ring, 2.0))).unwrap()
    };
    type Normal<'a> = &'a dyn Fn([f64; 3]) -> [f64; 3];
    let cases: Vec<(&str, TriMesh, Normal)> = vec![
        ("sphere", shapes::icosphere(4), &sphere_normal),
        ("torus", shapes::torus(2.0, 0.6, 48, 24), &torus_normal),
    ];
    for (name, mesh, normal) in cases {
        // the triangle's normal against the analytic normal integrated over the triangle
        // (a 15-point barycentric grid; one point is not enough for a triangle spanning a
        // quarter of the torus' ring at k = 50, whose centroid's nearest surface point faces
        // down while its corners' face sideways like the triangle)
        let facing = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
            let n = cross(sub(b, a), sub(c, a));
            let mut s = 0.0;
            for i in 0..5 {
                for j in 0..5 - i {
                    let (u, v) = ((i as f64 + 0.5) / 5.5, (j as f64 + 0.5) / 5.5);
                    let g = add(add(scale(a, 1.0 - u - v), scale(b, u)), scale(c, v));
                    s += dot(n, normal(g));
                }
            }
            s
        };
        // the orientation of the input relative to the analytic normal
        let sign = {
            let [a, b, c] = mesh.corners(0);
            facing(a, b, c).signum()
        };
        for f in 0..mesh.num_faces() {
            let [a, b, c] = mesh.corners(f);
            assert!(facing(a, b, c) * sign > 0.0);
        }
        // (from k = 20 on, the triangles are small against the tube: at k = 6 a triangle can
        // span the torus' hole, and the normal at its centroid's nearest point means nothing)
        for k in [20, 50, 200] {
            for metric in [MetricKind::L21, MetricKind::L2] {
                let p = partition(&mesh, k, metric, 1);
                let m = mesh_it(&mesh, &p, OutputKind::Triangles);
                assert!(
                    m.validation.ok,
                    "{name} k={k} {metric}: {:?}",
                    m.validation.problems
                );
                let pos = &m.mesh.positions;
                for t in &m.triangles {
                    let [a, b, c] = t.map(|v| pos[v as usize]);
                    assert!(
                        facing(a, b, c) * sign > 0.0,
                        "{name} k={k} {metric}: triangle {t:?} faces the wrong way"
                    );
                }
            }
        }
    }
}

/// The symmetric Hausdorff distance between a mesh and a meshing's triangulation, over the
/// diagonal.
fn deviation(mesh: &TriMesh, m: &meshing::Meshing) -> f64 {
    let out = TriMesh::new(m.mesh.positions.clone(), m.triangles.clone()).unwrap();
    let mut options = vsamesh::eval::DistanceOptions::default();
    options.samples = 100_000;
    vsamesh::eval::hausdorff(mesh, &out, &options)
        .unwrap()
        .hausdorff_relative
}

#[test]
fn deviation_criterion_brings_curved_regions_within_the_threshold() {
    // a sphere and a torus at small k: the paper's chords and boundary-only regions leave the
    // surface far away; the deviation criterion refines arcs and interiors until the output
    // is close (measured globally; the refinement's measure is local, flips and polygons may
    // add a quarter of the threshold, and the global measure samples inside input faces)
    for (name, mesh) in [
        ("sphere", shapes::icosphere(4)),
        ("torus", shapes::torus(2.0, 0.6, 48, 24)),
    ] {
        for metric in [MetricKind::L21, MetricKind::L2] {
            let p = partition(&mesh, 12, metric, 0);
            let paper = meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &{
                let mut meshing = MeshingOptions::default();
                meshing.chord = ChordCriterion::Paper {
                    threshold: meshing::DEFAULT_CHORD_THRESHOLD,
                };
                meshing
            })
            .unwrap();
            let threshold = 0.01;
            let dev = meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &{
                let mut meshing = MeshingOptions::default();
                meshing.chord = ChordCriterion::Deviation { threshold };
                meshing
            })
            .unwrap();
            assert!(
                dev.validation.ok,
                "{name} {metric}: {:?}",
                dev.validation.problems
            );
            let (hp, hd) = (deviation(&mesh, &paper), deviation(&mesh, &dev));
            assert!(dev.refinement.deviation_anchors > 0, "{name} {metric}");
            assert!(hd < hp, "{name} {metric}: deviation {hd} vs paper {hp}");
            assert!(hd <= 1.5 * threshold, "{name} {metric}: {hd}");
        }
    }
}

#[test]
fn flat_shapes_need_no_deviation_anchors() {
    // a cube at k = 6: every output face lies on its input faces
    let mesh = shapes::cube(4);
    let p = partition(&mesh, 6, MetricKind::L21, 0);
    let mut options = MeshingOptions::default();
    options.chord = ChordCriterion::Deviation { threshold: 0.001 };
    let m = meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &options).unwrap();
    assert_eq!(m.refinement.deviation_anchors, 0);
    assert_eq!(m.mesh.positions.len(), 8);
    assert!(deviation(&mesh, &m) < 1e-9);
}

#[test]
fn a_deviation_target_keeps_the_most_concise_output_within_it() {
    // the first attempt (at 0.75 D) is within D here; the search may only find fewer vertices
    let mesh = shapes::torus(2.0, 0.6, 48, 24);
    let p = partition(&mesh, 20, MetricKind::L2, 0);
    let d = 0.01;
    let first = meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &{
        let mut meshing = MeshingOptions::default();
        meshing.chord = ChordCriterion::Deviation {
            threshold: 0.75 * d,
        };
        meshing
    })
    .unwrap();
    assert!(deviation(&mesh, &first) <= d);
    let t =
        meshing::extract_mesh_within(&mesh, &p.labels, &p.proxies, &MeshingOptions::default(), d)
            .unwrap();
    assert!(t.target_met && t.hausdorff_relative <= d && t.meshing.validation.ok);
    assert!(
        t.meshing.mesh.positions.len() <= first.mesh.positions.len(),
        "{} vertices, the first attempt {}",
        t.meshing.mesh.positions.len(),
        first.mesh.positions.len()
    );
}

#[test]
fn a_deviation_target_is_met_as_measured() {
    let mesh = shapes::torus(2.0, 0.6, 48, 24);
    let p = partition(&mesh, 20, MetricKind::L2, 0);
    let mut last = 0;
    for d in [0.02, 0.01, 0.005] {
        let t = meshing::extract_mesh_within(
            &mesh,
            &p.labels,
            &p.proxies,
            &MeshingOptions::default(),
            d,
        )
        .unwrap();
        assert!(t.target_met, "D = {d}: {}", t.hausdorff_relative);
        assert!(t.hausdorff_relative <= d);
        // the figure reported is the one measured
        let h = deviation(&mesh, &t.meshing);
        assert!(
            (h - t.hausdorff_relative).abs() <= 0.1 * d,
            "{h} vs {}",
            t.hausdorff_relative
        );
        // exactly what the full measure at the target's sampling reads (the search measures
        // the maximum alone)
        let out = TriMesh::new(
            t.meshing.mesh.positions.clone(),
            t.meshing.triangles.clone(),
        )
        .unwrap();
        let mut options = vsamesh::eval::DistanceOptions::default();
        options.samples = meshing::TARGET_SAMPLES;
        let full = vsamesh::eval::hausdorff(&mesh, &out, &options).unwrap();
        assert_eq!(t.hausdorff_relative, full.hausdorff_relative, "D = {d}");
        assert!(t.meshing.validation.ok);
        // a tighter target needs more vertices (the working thresholds differ from attempt to
        // attempt: allow a tenth)
        let n = t.meshing.mesh.positions.len();
        assert!(
            10 * n >= 9 * last,
            "D = {d}: {n} vertices, {last} at the looser target"
        );
        last = t.meshing.mesh.positions.len();
    }
    assert!(meshing::extract_mesh_within(
        &mesh,
        &p.labels,
        &p.proxies,
        &MeshingOptions::default(),
        0.0
    )
    .is_err());
}

#[test]
fn meshing_returns_the_partition_it_was_built_from() {
    // a 2 x 1 rectangle with a zero-area face (a, b, m) along its bottom edge, m the midpoint
    // of ab: given a region of its own, that face has nothing a valid output face could
    // stand for, and the meshing gives it to the region around it
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [2.0, 1.0, 0.0],
        [0.5, 0.0, 0.0],
    ];
    let (a, b, c, d, e, f, m) = (0, 1, 2, 3, 4, 5, 6);
    let t = vec![
        [a, m, d],
        [m, b, e],
        [m, e, d],
        [b, c, f],
        [b, f, e],
        [a, b, m],
    ];
    let mesh = TriMesh::new(p, t).unwrap();
    let plane = vsamesh::Proxy {
        center: [1.0, 0.5, 0.0],
        normal: [0.0, 0.0, 1.0],
        area: 2.0,
        error: 0.0,
        faces: 5,
    };
    let labels = vec![0, 0, 0, 0, 0, 1];
    let out = meshing::extract_mesh(&mesh, &labels, &[plane, plane], &Default::default()).unwrap();
    assert!(out.validation.ok, "{:?}", out.validation.problems);
    assert_eq!(out.labels, vec![0; 6]);
    assert_eq!(out.relabelled_faces, 1);
    assert!(out.mesh.face_proxy.unwrap().iter().all(|&l| l == 0));

    // an ordinary partition comes back as given
    let mesh = shapes::cube(2);
    let p = partition(&mesh, 6, MetricKind::L21, 0);
    let out = mesh_it(&mesh, &p, OutputKind::Polygons);
    assert_eq!((out.labels, out.relabelled_faces), (p.labels, 0));
}

fn mesh_placed(
    mesh: &TriMesh,
    p: &vsamesh::Partition,
    chord: ChordCriterion,
    output: OutputKind,
    placement: meshing::Placement,
) -> meshing::Meshing {
    let mut options = MeshingOptions::default();
    options.chord = chord;
    options.output = output;
    options.placement = placement;
    meshing::extract_mesh(mesh, &p.labels, &p.proxies, &options).unwrap()
}

#[test]
fn quadric_placement_keeps_the_cube_exact() {
    // every anchor of a cube at k = 6 is a corner, on the three planes of its cells' faces:
    // the quadric's minimum is the corner itself
    for n in [1, 3] {
        let mesh = shapes::cube(n);
        let p = partition(&mesh, 6, MetricKind::L21, 0);
        let paper = ChordCriterion::Paper {
            threshold: meshing::DEFAULT_CHORD_THRESHOLD,
        };
        let a = mesh_placed(
            &mesh,
            &p,
            paper,
            OutputKind::Polygons,
            meshing::Placement::Anchors,
        );
        let q = mesh_placed(
            &mesh,
            &p,
            paper,
            OutputKind::Polygons,
            meshing::Placement::Quadric,
        );
        assert!(q.validation.ok, "{:?}", q.validation.problems);
        assert_eq!(q.mesh.positions.len(), 8);
        assert_eq!(q.refinement.placed_vertices, 0, "n = {n}");
        assert_eq!(q.mesh.positions, a.mesh.positions);
        assert!(q.max_anchor_displacement < 1e-12);
    }
}

#[test]
fn quadric_placement_keeps_every_output_valid() {
    let shapes_list: Vec<(&str, TriMesh)> = vec![
        ("box", shapes::box_mesh(2.0, 1.0, 0.5, 4)),
        ("sphere", shapes::icosphere(3)),
        ("torus", shapes::torus(2.0, 0.6, 32, 16)),
        ("cylinder", shapes::open_cylinder(1.0, 2.0, 24, 6)),
        ("grid", shapes::grid(8)),
    ];
    for (name, mesh) in &shapes_list {
        for k in [3usize, 12, 30] {
            for metric in [MetricKind::L21, MetricKind::L2] {
                let p = partition(mesh, k, metric, 0);
                for chord in [
                    ChordCriterion::Paper {
                        threshold: meshing::DEFAULT_CHORD_THRESHOLD,
                    },
                    ChordCriterion::Deviation { threshold: 0.01 },
                ] {
                    for output in [OutputKind::Polygons, OutputKind::Triangles] {
                        let m = mesh_placed(mesh, &p, chord, output, meshing::Placement::Quadric);
                        assert!(
                            m.validation.ok,
                            "{name} k={k} {metric} {chord:?} {output:?}: {:?}",
                            m.validation.problems
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn quadric_placement_brings_curved_outputs_closer() {
    // a sphere and a torus from their boundary anchors only (the paper's chords): the output
    // triangles cut inside the surface, and moving their corners to the faces' quadric
    // minimum (outwards) narrows the gap where the local measure allows it; measured: never
    // farther, closer on the sphere (L²) and the torus (L²,¹), equal where the worst point
    // lies where no move lowers the local deviation
    let mut closer = 0;
    for (name, mesh) in [
        ("sphere", shapes::icosphere(4)),
        ("torus", shapes::torus(2.0, 0.6, 48, 24)),
    ] {
        for metric in [MetricKind::L21, MetricKind::L2] {
            let p = partition(&mesh, 12, metric, 0);
            let paper = ChordCriterion::Paper {
                threshold: meshing::DEFAULT_CHORD_THRESHOLD,
            };
            let a = mesh_placed(
                &mesh,
                &p,
                paper,
                OutputKind::Triangles,
                meshing::Placement::Anchors,
            );
            let q = mesh_placed(
                &mesh,
                &p,
                paper,
                OutputKind::Triangles,
                meshing::Placement::Quadric,
            );
            assert!(
                q.validation.ok,
                "{name} {metric}: {:?}",
                q.validation.problems
            );
            assert!(q.refinement.placed_vertices > 0, "{name} {metric}");
            let (ha, hq) = (deviation(&mesh, &a), deviation(&mesh, &q));
            assert!(hq <= ha, "{name} {metric}: quadric {hq} vs anchors {ha}");
            closer += usize::from(hq < ha);
        }
    }
    assert!(closer >= 2, "closer in {closer} of 4");
}

/// A flat unit square of 20 × 20 cells with a notch one cell wide and deep in its bottom
/// border: one plane fits it exactly, but the notch strays from any chord across it by 1/20
/// of the side only.
fn notched_square() -> TriMesh {
    let grid = shapes::grid(20);
    let p = grid.positions();
    let kept: Vec<[u32; 3]> = grid
        .triangles()
        .iter()
        .copied()
        .filter(|t| {
            let c = t.map(|v| p[v as usize]);
            let (x, y) = (
                (c[0][0] + c[1][0] + c[2][0]) / 3.0,
                (c[0][1] + c[1][1] + c[2][1]) / 3.0,
            );
            !((0.45..0.5).contains(&x) && y < 0.05)
        })
        .collect();
    TriMesh::new(p.to_vec(), kept).unwrap()
}

/// A deviation target on a flat part: the default chords' output is exact with the fewest
/// vertices, so the target keeps it (the deviation criterion would stop at its threshold with
/// more vertices) and says so.
#[test]
fn a_deviation_target_keeps_the_default_chords_when_they_are_within() {
    let mesh = notched_square();
    let p = partition(&mesh, 1, MetricKind::L21, 0);
    let t = meshing::extract_mesh_within(
        &mesh,
        &p.labels,
        &p.proxies,
        &MeshingOptions::default(),
        0.01,
    )
    .unwrap();
    assert!(t.target_met && t.meshing.validation.ok);
    assert!(t.hausdorff_relative < 1e-9, "{}", t.hausdorff_relative);
    assert_eq!(t.chord.name(), "balanced");
    assert_eq!(t.threshold, 0.0);
    let direct =
        meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &MeshingOptions::default()).unwrap();
    assert_eq!(t.meshing.mesh.positions, direct.mesh.positions);
    // the default chords' attempt, then at least one of the deviation criterion
    assert!(t.attempts >= 2);
}

#[test]
fn balanced_chords_keep_a_flat_parts_border_exact() {
    // k = 1 on the notched square: the partition is exact (flatness 0), so every arc vertex
    // off its chord is the worst part of the output and gets an anchor; the paper's test
    // (d / |ab| ≤ 0.2 on a border) cuts the notch off
    let mesh = notched_square();
    let p = partition(&mesh, 1, MetricKind::L21, 0);
    let run = |chord| {
        let mut options = MeshingOptions::default();
        options.chord = chord;
        options.output = OutputKind::Triangles;
        meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &options).unwrap()
    };
    let t = meshing::DEFAULT_CHORD_THRESHOLD;
    let (paper, balanced) = (
        run(ChordCriterion::Paper { threshold: t }),
        run(ChordCriterion::Balanced { threshold: t }),
    );
    assert_eq!(
        MeshingOptions::default().chord,
        ChordCriterion::Balanced { threshold: t }
    );
    assert!(balanced.validation.ok, "{:?}", balanced.validation.problems);
    let (hp, hb) = (deviation(&mesh, &paper), deviation(&mesh, &balanced));
    assert!(hp > 0.01, "paper {hp}");
    assert!(hb < 1e-9, "balanced {hb}");
    // the border's 8 corners, and no vertex between collinear border vertices (the flatness
    // floor keeps rounding noise from splitting anything)
    assert!(
        balanced.mesh.positions.len() <= 8 + 3,
        "{}",
        balanced.mesh.positions.len()
    );
}

/// Largest distance of an input vertex (and one face sample) to the output, over the diagonal.
fn vertex_deviation(mesh: &TriMesh, m: &meshing::Meshing) -> f64 {
    let out = TriMesh::new(m.mesh.positions.clone(), m.triangles.clone()).unwrap();
    let mut options = vsamesh::eval::DistanceOptions::default();
    options.samples = 1;
    options.sampling = vsamesh::eval::Sampling::Faces;
    vsamesh::eval::hausdorff(mesh, &out, &options)
        .unwrap()
        .a_to_b
        .max_relative
}

#[test]
fn balanced_outputs_are_valid_and_within_the_flatness_at_the_input_vertices() {
    // the balanced criterion adds interior vertices where a region's input strays farther
    // than the partition's flatness from the region's triangles, so every input vertex ends
    // within it (before the compactness flips, which are free to move the surface); the
    // chords within a quarter of it are not split by the paper's test, so on exact flat
    // parts nothing is added either
    let mut interior = 0;
    for (name, mesh) in [
        ("sphere", shapes::icosphere(3)),
        ("torus", shapes::torus(2.0, 0.6, 48, 24)),
        ("cylinder", shapes::open_cylinder(1.0, 2.0, 32, 8)),
        ("box", shapes::box_mesh(1.0, 2.0, 3.0, 4)),
    ] {
        for metric in [MetricKind::L21, MetricKind::L2] {
            for k in [6, 12, 40] {
                let p = partition(&mesh, k, metric, 0);
                let run = |flip_edges| {
                    let mut options = MeshingOptions::default();
                    options.flip_edges = flip_edges;
                    meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &options).unwrap()
                };
                let (m, unflipped) = (run(true), run(false));
                let at = format!("{name} {metric} k={k}");
                assert!(m.validation.ok, "{at}: {:?}", m.validation.problems);
                assert!(
                    unflipped.validation.ok,
                    "{at}: {:?}",
                    unflipped.validation.problems
                );
                let flatness = m.flatness_relative.expect("balanced reports its flatness");
                let d = vertex_deviation(&mesh, &unflipped);
                assert!(
                    d <= flatness * (1.0 + 1e-6) + 1e-12,
                    "{at}: {d} > {flatness}"
                );
                interior += m.refinement.deviation_anchors;
                if name == "box" && k == 6 {
                    assert!(flatness < 1e-5 && d < 1e-9, "{at}: {flatness} {d}");
                    assert_eq!(m.mesh.positions.len(), 8, "{at}");
                }
            }
        }
    }
    assert!(interior > 0, "no curved region got an interior vertex");
}
