//! The `--json` key sets are a public contract: every key there today stays, with its
//! meaning (renamed vocabulary keeps the old key as an alias). These tests pin the whole set of
//! key paths of `partition` (meshes, point clouds), `approximate` (with and without a
//! deviation target), `info` and `eval` (two meshes, a labelled mesh), so a key can neither disappear nor appear unnoticed: a key added on
//! purpose (to the core's `vsamesh::report`) is added here too.

mod support;

use serde_json::Value;
use std::collections::BTreeSet;
use support::{data, json_of, scratch, vsamesh, vsamesh_ok};

/// The keys of `vsamesh partition --json` on a mesh (`regions[]`: each region's).
const PARTITION_KEYS: &[&str] = &[
    "assign",
    "components",
    "error",
    "faces",
    "file",
    "history",
    "input_faces",
    "input_vertices",
    "iterations",
    "k_raised_from",
    "max_error",
    "max_relative_error",
    "metric",
    "proxies",
    "proximity_links",
    "regions",
    "regions[].area",
    "regions[].center",
    "regions[].error",
    "regions[].face_count",
    "regions[].faces",
    "regions[].normal",
    "repair",
    "repair.degenerate_faces",
    "repair.duplicate_faces",
    "repair.faces_dropped",
    "repair.flipped_faces",
    "repair.non_orientable_components",
    "repair.nonmanifold_edges_cut",
    "repair.nonmanifold_vertices_split",
    "repair.unreferenced_vertices",
    "repair.vertices_added",
    "repair.welded_vertices",
    "seed",
    "seeding",
    "seeding_error",
    "target_error",
    "target_met",
    "timings",
    "timings.iterations_s",
    "timings.load_s",
    "timings.repair_s",
    "timings.seeding_s",
    "timings.setup_s",
    "timings.total_s",
];

/// What `vsamesh approximate --json` adds.
const OUTPUT_KEYS: &[&str] = &[
    "output",
    "output.anchors",
    "output.boundary_loops",
    "output.closed",
    "output.components",
    "output.faces",
    "output.file",
    "output.manifold",
    "output.max_anchor_displacement",
    "output.max_anchor_displacement_relative",
    "output.flatness_relative",
    "output.oriented",
    "output.polygons",
    "output.problems",
    "output.refinement",
    "output.refinement.arc_anchors",
    "output.refinement.boundary",
    "output.refinement.chord_anchors",
    "output.refinement.closed_handles",
    "output.refinement.collapsed_regions",
    "output.refinement.conflict",
    "output.refinement.degenerate",
    "output.refinement.deviation_anchors",
    "output.refinement.deviation_rounds",
    "output.refinement.undone_deviation_rounds",
    "output.refinement.placed_vertices",
    "output.refinement.duplicate",
    "output.refinement.edge",
    "output.refinement.empty",
    "output.refinement.exploded_regions",
    "output.refinement.faces_against_proxy",
    "output.refinement.failed_regions",
    "output.refinement.fixup_anchors",
    "output.refinement.flat_flips",
    "output.refinement.flipped",
    "output.refinement.flips",
    "output.refinement.loop_anchors",
    "output.refinement.merged_regions",
    "output.refinement.pinned_anchors",
    "output.refinement.planar_regions",
    "output.refinement.refined_regions",
    "output.refinement.rejected_regions",
    "output.refinement.rounds",
    "output.refinement.split_regions",
    "output.refinement.steiner_anchors",
    "output.refinement.steiner_regions",
    "output.refinement.topology",
    "output.refinement.vertex",
    "output.relabelled_faces",
    "output.repaired_regions",
    "output.triangles",
    "output.valid",
    "output.validation",
    "output.validation.boundary_edges",
    "output.validation.boundary_loops",
    "output.validation.closed",
    "output.validation.components",
    "output.validation.duplicate_faces",
    "output.validation.faces",
    "output.validation.faces_without_proxy",
    "output.validation.flipped_faces",
    "output.validation.inconsistent_edges",
    "output.validation.invalid_faces",
    "output.validation.manifold",
    "output.validation.nonmanifold_edges",
    "output.validation.nonmanifold_vertices",
    "output.validation.ok",
    "output.validation.oriented",
    "output.validation.problems",
    "output.validation.signed_volume",
    "output.validation.unreferenced_vertices",
    "output.validation.vertices",
    "output.validation.zero_area_faces",
    "output.vertices",
    "timings.meshing",
    "timings.meshing.anchors_s",
    "timings.meshing.polygons_s",
    "timings.meshing.total_s",
    "timings.meshing.triangulation_s",
    "timings.meshing.validation_s",
    "timings.meshing_s",
    "timings.write_s",
];

/// The keys of `vsamesh partition --json` on a point cloud.
const POINT_KEYS: &[&str] = &[
    "assign",
    "components",
    "degenerate_neighborhoods",
    "density_weights",
    "distinct_points",
    "duplicates",
    "error",
    "file",
    "format",
    "history",
    "input",
    "iterations",
    "k_raised_from",
    "max_error",
    "max_relative_error",
    "metric",
    "neighbors",
    "normals",
    "points",
    "proxies",
    "regions",
    "regions[].area",
    "regions[].center",
    "regions[].error",
    "regions[].extent",
    "regions[].extent_area",
    "regions[].max_distance",
    "regions[].normal",
    "regions[].points",
    "regions[].rms",
    "seed",
    "seeding",
    "seeding_error",
    "target_error",
    "target_met",
    "timings",
    "timings.iterations_s",
    "timings.load_s",
    "timings.prepare_s",
    "timings.seeding_s",
    "timings.total_s",
];

/// What a deviation target adds to `output`.
const DEVIATION_KEYS: &[&str] = &[
    "output.deviation_attempts",
    "output.deviation_criterion",
    "output.deviation_threshold",
    "output.hausdorff_relative",
    "output.max_deviation",
    "output.target_met",
];

/// The keys of `vsamesh info --json`.
const INFO_KEYS: &[&str] = &[
    "after_repair",
    "after_repair.area",
    "after_repair.bbox_max",
    "after_repair.bbox_min",
    "after_repair.boundary_edges",
    "after_repair.boundary_loops",
    "after_repair.closed",
    "after_repair.components",
    "after_repair.consistently_oriented",
    "after_repair.degenerate_faces",
    "after_repair.diagonal",
    "after_repair.duplicate_faces",
    "after_repair.duplicate_vertices",
    "after_repair.edges",
    "after_repair.euler",
    "after_repair.faces",
    "after_repair.genus",
    "after_repair.inconsistent_edges",
    "after_repair.manifold",
    "after_repair.non_orientable_components",
    "after_repair.nonmanifold_edges",
    "after_repair.nonmanifold_vertices",
    "after_repair.referenced_vertices",
    "after_repair.unreferenced_vertices",
    "after_repair.vertices",
    "after_repair.zero_area_faces",
    "area",
    "bbox_max",
    "bbox_min",
    "boundary_edges",
    "boundary_loops",
    "closed",
    "components",
    "consistently_oriented",
    "degenerate_faces",
    "diagonal",
    "duplicate_faces",
    "duplicate_vertices",
    "edges",
    "euler",
    "faces",
    "file",
    "file_faces",
    "file_vertices",
    "format",
    "genus",
    "inconsistent_edges",
    "manifold",
    "non_orientable_components",
    "nonmanifold_edges",
    "nonmanifold_vertices",
    "referenced_vertices",
    "repair",
    "repair.degenerate_faces",
    "repair.duplicate_faces",
    "repair.faces_dropped",
    "repair.flipped_faces",
    "repair.non_orientable_components",
    "repair.nonmanifold_edges_cut",
    "repair.nonmanifold_vertices_split",
    "repair.unreferenced_vertices",
    "repair.vertices_added",
    "repair.welded_vertices",
    "stl_welded_vertices",
    "timings",
    "timings.load_s",
    "timings.repair_s",
    "unreferenced_vertices",
    "vertices",
    "zero_area_faces",
];

/// The keys of `vsamesh eval A B --json`.
const EVAL_KEYS: &[&str] = &[
    "a",
    "a_to_b",
    "a_to_b.edge_samples",
    "a_to_b.face_samples",
    "a_to_b.max",
    "a_to_b.max_at",
    "a_to_b.max_on",
    "a_to_b.max_relative",
    "a_to_b.max_upper",
    "a_to_b.mean",
    "a_to_b.mean_relative",
    "a_to_b.rms",
    "a_to_b.rms_relative",
    "a_to_b.samples",
    "a_to_b.vertex_samples",
    "b",
    "b_to_a",
    "b_to_a.edge_samples",
    "b_to_a.face_samples",
    "b_to_a.max",
    "b_to_a.max_at",
    "b_to_a.max_on",
    "b_to_a.max_relative",
    "b_to_a.max_upper",
    "b_to_a.mean",
    "b_to_a.mean_relative",
    "b_to_a.rms",
    "b_to_a.rms_relative",
    "b_to_a.samples",
    "b_to_a.vertex_samples",
    "diagonal",
    "hausdorff",
    "hausdorff_relative",
    "hausdorff_upper",
    "hausdorff_upper_relative",
    "include_vertices",
    "mean",
    "mean_relative",
    "rms",
    "rms_relative",
    "samples_a",
    "samples_b",
    "sampling",
    "upper_converged",
];

/// The keys of `vsamesh eval A --json` (a labelled mesh: one entry per metric).
const DISTORTION_KEYS: &[&str] = &[
    "l2",
    "l2.area",
    "l2.error",
    "l2.regions",
    "l21",
    "l21.area",
    "l21.error",
    "l21.regions",
];

/// Every key path of `v`: `a.b` for nested objects, `a[].b` for the objects of an array.
fn key_paths(v: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                let path = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                key_paths(x, &path, out);
                out.insert(path);
            }
        }
        Value::Array(items) => {
            for x in items.iter().filter(|x| x.is_object()) {
                key_paths(x, &format!("{prefix}[]"), out);
            }
        }
        _ => {}
    }
}

/// Asserts that `v`'s key paths are exactly `expected`, naming the lost and the new ones.
fn assert_keys(v: &Value, expected: &[&[&str]]) {
    let mut got = BTreeSet::new();
    key_paths(v, "", &mut got);
    let want: BTreeSet<String> = expected
        .iter()
        .flat_map(|e| e.iter().map(|k| k.to_string()))
        .collect();
    let lost: Vec<_> = want.difference(&got).collect();
    let new: Vec<_> = got.difference(&want).collect();
    assert!(
        lost.is_empty() && new.is_empty(),
        "JSON keys lost: {lost:?}; keys not pinned here (add them if meant): {new:?}"
    );
}

#[test]
fn partition_json_keeps_every_key() {
    let v = json_of(&vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "-k",
        "12",
        "--iterations",
        "2",
        "--json",
        "-q",
    ]));
    assert_keys(&v, &[PARTITION_KEYS]);
}

#[test]
fn approximate_json_keeps_every_key() {
    let dir = scratch("approximate_json_keeps_every_key");
    let out = dir.join("out.obj");
    let out = out.to_str().unwrap();
    let v = json_of(&vsamesh(&[
        "approximate",
        &data("bunny-small.off"),
        "-k",
        "12",
        "--iterations",
        "2",
        "-o",
        out,
        "--json",
        "-q",
    ]));
    assert_keys(&v, &[PARTITION_KEYS, OUTPUT_KEYS]);
    // the aliases keep their meaning
    assert_eq!(
        v["output"]["repaired_regions"],
        v["output"]["refinement"]["rejected_regions"]
    );
    for r in v["regions"].as_array().unwrap() {
        assert_eq!(r["faces"], r["face_count"]);
    }
    assert_eq!(v["output"]["valid"], v["output"]["validation"]["ok"]);
    // a deviation target adds its own keys
    let v = json_of(&vsamesh(&[
        "approximate",
        &data("bunny-small.off"),
        "-k",
        "12",
        "--iterations",
        "2",
        "--max-deviation",
        "0.05",
        "-o",
        out,
        "--json",
        "-q",
    ]));
    assert_keys(&v, &[PARTITION_KEYS, OUTPUT_KEYS, DEVIATION_KEYS]);
}

#[test]
fn point_partition_json_keeps_every_key() {
    let dir = scratch("point_partition_json_keeps_every_key");
    let cloud = dir.join("two-planes.xyz");
    // 400 points on two perpendicular unit squares
    let mut text = String::new();
    for i in 0..20 {
        for j in 0..10 {
            let (u, v) = (f64::from(i) / 19.0, f64::from(j) / 9.0);
            text.push_str(&format!("{u} {v} 0\n{u} 0 {}\n", 0.05 + v));
        }
    }
    std::fs::write(&cloud, text).unwrap();
    let v = json_of(&vsamesh(&[
        "partition",
        cloud.to_str().unwrap(),
        "-k",
        "2",
        "--json",
        "-q",
    ]));
    assert_keys(&v, &[POINT_KEYS]);
}

#[test]
fn info_json_keeps_every_key() {
    let v = json_of(&vsamesh(&["info", &data("fandisk.obj"), "--json"]));
    assert_keys(&v, &[INFO_KEYS]);
    assert_eq!(v["after_repair"]["manifold"], v["manifold"]);
}

#[test]
fn eval_json_keeps_every_key() {
    let v = json_of(&vsamesh(&[
        "eval",
        &data("fandisk.obj"),
        &data("bunny-small.off"),
        "--samples",
        "500",
        "--json",
    ]));
    assert_keys(&v, &[EVAL_KEYS]);
    // the alias keeps its meaning
    assert_eq!(v["a_to_b"]["samples"], v["a_to_b"]["face_samples"]);
    assert_eq!(v["samples_b"], v["b_to_a"]["samples"]);
    let dir = scratch("eval_json_keeps_every_key");
    let out = dir.join("labelled.ply");
    let out = out.to_str().unwrap();
    vsamesh_ok(&[
        "approximate",
        &data("bunny-small.off"),
        "-k",
        "6",
        "-o",
        out,
        "-q",
    ]);
    let v = json_of(&vsamesh(&["eval", out, "--json"]));
    assert_keys(&v, &[DISTORTION_KEYS]);
}
