//! Cross-check of `eval::hausdorff` against MeshLab's Hausdorff filter (PyPI `pymeshlab`) on
//! the meshes in `data/` against their quadric-decimated version (pymeshlab's own
//! `meshing_decimation_quadric_edge_collapse`, to 10 % of the faces), both directions:
//!
//! * issue 4: at equal sampling density (face samples only), the one-sided max, mean and RMS
//!   agree within 2 %;
//! * issue 12: the default (Metro) sampling — vertices, edges and faces, 10⁵ each — agrees
//!   with MeshLab's vertex + edge + face sampling at 10⁶ within 1 % on the symmetric Hausdorff
//!   distance, where the former default (10⁵ face samples and the vertices) reads more than
//!   1 % low on fandisk.
//!
//! The Python side (run with `$VSAMESH_PYTHON -c`, default `python3 -c`) loads the mesh, decimates it, writes both meshes as
//! OFF with round-trip float precision and measures them with pymeshlab from exactly those
//! arrays; this side reads the same files. Sampled maxima are noisy estimates from below, so
//! for the face-only check both tools sample densely (`SAMPLES`) and each tool's figure is the
//! largest over `RUNS` sampling seeds — a tighter estimate of the same supremum, obtained the
//! same way on both sides.
//!
//! Skipped (with a message) when `python3 -c "import pymeshlab"` fails, unless
//! `VSAMESH_REQUIRE_PYMESHLAB=1` is set, which makes that a failure. Ignored in debug builds
//! (minutes there, ≈ 60 s in release): `cargo test --release -p vsamesh --test eval_pymeshlab`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;
use vsamesh::eval::{self, DistanceOptions, Sampling};
use vsamesh::TriMesh;

/// Face samples per direction, for both tools.
const SAMPLES: usize = 1_000_000;
/// Runs per tool (different sampling seeds) whose largest maximum is kept.
const RUNS: usize = 3;
const TOLERANCE: f64 = 0.02;
/// Samples per kind (vertices: all) of MeshLab's vertex + edge + face sampling.
const METRO_SAMPLES: usize = 1_000_000;
/// Largest relative difference of the symmetric Hausdorff distance, default sampling.
const METRO_TOLERANCE: f64 = 0.01;

const MESHES: [&str; 3] = ["fandisk.obj", "bunny-small.off", "anchor.off"];

const PYTHON: &str = r#"
import json, sys, pymeshlab
src, out, n, runs, metro = (sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]),
                            int(sys.argv[5]))
ms = pymeshlab.MeshSet()
ms.load_new_mesh(src)
m = ms.current_mesh()
v0, f0 = m.vertex_matrix().copy(), m.face_matrix().copy()
ms.add_mesh(pymeshlab.Mesh(v0, f0))
ms.meshing_decimation_quadric_edge_collapse(targetfacenum=len(f0) // 10)
d = ms.current_mesh()
v1, f1 = d.vertex_matrix().copy(), d.face_matrix().copy()
def write(path, v, f):
    with open(path, "w") as fh:
        fh.write("OFF\n%d %d 0\n" % (len(v), len(f)))
        for x in v:
            fh.write("%r %r %r\n" % tuple(float(c) for c in x))
        for t in f:
            fh.write("3 %d %d %d\n" % tuple(int(i) for i in t))
write(out + "_a.off", v0, f0)
write(out + "_b.off", v1, f1)
ms = pymeshlab.MeshSet()
ms.add_mesh(pymeshlab.Mesh(v0, f0))
ms.add_mesh(pymeshlab.Mesh(v1, f1))
res = {}
for name, s, t in (("a_to_b", 0, 1), ("b_to_a", 1, 0)):
    rs = [ms.get_hausdorff_distance(sampledmesh=s, targetmesh=t, samplevert=False,
                                    sampleface=True, samplenum=n,
                                    maxdist=pymeshlab.PercentageValue(100))
          for _ in range(runs)]
    res[name] = {"max": max(r["max"] for r in rs), "mean": rs[0]["mean"],
                 "rms": rs[0]["RMS"], "samples": rs[0]["n_samples"]}
    r = ms.get_hausdorff_distance(sampledmesh=s, targetmesh=t, samplevert=True,
                                  sampleedge=True, sampleface=True, samplenum=metro,
                                  maxdist=pymeshlab.PercentageValue(100))
    res["metro_" + name] = {"max": r["max"]}
print(json.dumps(res))
"#;

/// The interpreter: `VSAMESH_PYTHON` (the test command points it at its venv), else `python3`.
fn python() -> std::ffi::OsString {
    std::env::var_os("VSAMESH_PYTHON").unwrap_or_else(|| "python3".into())
}

fn python_has_pymeshlab() -> bool {
    Command::new(python())
        .args(["-c", "import pymeshlab"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

/// The meshes shipped in the repository's `data/`.
fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data")
}

/// Reads the OFF files the Python side writes (`OFF`, counts, `x y z` lines, `3 i j k` lines).
fn read_off(path: &Path) -> TriMesh {
    let text = std::fs::read_to_string(path).unwrap();
    let mut tok = text.split_whitespace();
    assert_eq!(tok.next(), Some("OFF"));
    let mut next = || tok.next().unwrap();
    let nv: usize = next().parse().unwrap();
    let nf: usize = next().parse().unwrap();
    let _edges = next();
    let positions = (0..nv)
        .map(|_| [0; 3].map(|_| next().parse::<f64>().unwrap()))
        .collect();
    let triangles = (0..nf)
        .map(|_| {
            assert_eq!(next(), "3");
            [0; 3].map(|_| next().parse::<u32>().unwrap())
        })
        .collect();
    TriMesh::new(positions, triangles).unwrap()
}

fn json_number(json: &str, side: &str, key: &str) -> f64 {
    let start = json.find(&format!("\"{side}\"")).unwrap();
    let rest = &json[start..];
    let k = rest.find(&format!("\"{key}\": ")).unwrap() + key.len() + 4;
    let end = rest[k..].find([',', '}']).unwrap();
    rest[k..k + end].trim().parse().unwrap()
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes in a debug build: cargo test --release -p vsamesh --test eval_pymeshlab"
)]
fn hausdorff_agrees_with_pymeshlab_by_face_and_by_metro_sampling() {
    if !python_has_pymeshlab() {
        assert!(
            std::env::var_os("VSAMESH_REQUIRE_PYMESHLAB").is_none(),
            "VSAMESH_REQUIRE_PYMESHLAB is set but python3 cannot import pymeshlab"
        );
        eprintln!("skipped: python3 cannot import pymeshlab (pip install pymeshlab)");
        return;
    }
    let dir = data_dir();
    let tmp = std::env::temp_dir().join(format!("vsamesh-eval-pymeshlab-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut failures = Vec::new();
    for name in MESHES {
        let stem = tmp.join(name.split('.').next().unwrap());
        let out = Command::new(python())
            .args(["-c", PYTHON])
            .arg(dir.join(name))
            .arg(&stem)
            .arg(SAMPLES.to_string())
            .arg(RUNS.to_string())
            .arg(METRO_SAMPLES.to_string())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: pymeshlab script failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json = String::from_utf8(out.stdout).unwrap();
        let a = read_off(&PathBuf::from(format!("{}_a.off", stem.display())));
        let b = read_off(&PathBuf::from(format!("{}_b.off", stem.display())));
        // the default sampling against MeshLab's vertex + edge + face sampling
        let theirs = json_number(&json, "metro_a_to_b", "max").max(json_number(
            &json,
            "metro_b_to_a",
            "max",
        ));
        let t0 = std::time::Instant::now();
        let ours = eval::hausdorff(&a, &b, &DistanceOptions::default()).unwrap();
        let dt = t0.elapsed().as_secs_f64();
        let mut former = DistanceOptions::default();
        former.sampling = Sampling::Faces;
        let former = eval::hausdorff(&a, &b, &former).unwrap().hausdorff;
        let rel = |x: f64| (x - theirs) / theirs;
        eprintln!(
            "{name} symmetric H: vsamesh {:.6e} ({dt:.2} s) pymeshlab v+e+f {theirs:.6e} \
             ({:+.2} %); face sampling {former:.6e} ({:+.2} %)",
            ours.hausdorff,
            100.0 * rel(ours.hausdorff),
            100.0 * rel(former)
        );
        if rel(ours.hausdorff).abs() > METRO_TOLERANCE {
            failures.push(format!(
                "{name} symmetric H, default sampling: {} vs pymeshlab v+e+f {theirs}",
                ours.hausdorff
            ));
        }
        if name == "fandisk.obj" && rel(former) > -METRO_TOLERANCE {
            failures.push(format!(
                "{name}: face sampling no longer reads low ({former} vs {theirs}): \
                 the case does not show what the edge samples are for"
            ));
        }
        let t0 = std::time::Instant::now();
        let runs: Vec<_> = (1..=RUNS as u64)
            .map(|seed| {
                let mut o = DistanceOptions::default();
                o.samples = SAMPLES;
                o.seed = seed;
                o.include_vertices = false;
                o.sampling = Sampling::Faces;
                o.upper_bound = false;
                eval::hausdorff(&a, &b, &o).unwrap()
            })
            .collect();
        eprintln!(
            "{name}: vsamesh {:.2} s for {RUNS} runs",
            t0.elapsed().as_secs_f64()
        );
        // maxima over the runs, means and RMS from the first
        let mut r = runs[0];
        for x in &runs[1..] {
            r.a_to_b.max = r.a_to_b.max.max(x.a_to_b.max);
            r.b_to_a.max = r.b_to_a.max.max(x.b_to_a.max);
        }
        for (side, ours) in [("a_to_b", r.a_to_b), ("b_to_a", r.b_to_a)] {
            for (key, value) in [("max", ours.max), ("mean", ours.mean), ("rms", ours.rms)] {
                let theirs = json_number(&json, side, key);
                let rel = (value - theirs).abs() / theirs.abs().max(1e-300);
                eprintln!(
                    "{name} {side} {key}: vsamesh {value:.6e} pymeshlab {theirs:.6e} ({:+.2} %)",
                    100.0 * (value - theirs) / theirs
                );
                if rel > TOLERANCE {
                    failures.push(format!("{name} {side} {key}: {value} vs {theirs}"));
                }
            }
        }
    }
    std::fs::remove_dir_all(&tmp).ok();
    assert!(failures.is_empty(), "disagreements: {failures:#?}");
}
