//! `vsamesh partition` on point clouds: detection, outputs, JSON keys, errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn vsamesh(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vsamesh"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vsamesh-cli-points-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// Points at cell centres of the unit cube's faces, as XYZ text.
fn cube_xyz(m: usize) -> String {
    let mut s = String::from("# the unit cube's faces\n");
    for axis in 0..3 {
        for side in [0.0, 1.0] {
            for i in 0..m {
                for j in 0..m {
                    let mut q = [0.0; 3];
                    q[axis] = side;
                    q[(axis + 1) % 3] = (i as f64 + 0.5) / m as f64;
                    q[(axis + 2) % 3] = (j as f64 + 0.5) / m as f64;
                    s.push_str(&format!("{} {} {}\n", q[0], q[1], q[2]));
                }
            }
        }
    }
    s
}

fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn an_xyz_cube_gives_six_planes_and_a_labelled_ply_that_reads_back_as_points() {
    let xyz = tmp("cube.xyz");
    std::fs::write(&xyz, cube_xyz(10)).unwrap();
    let ply = tmp("cube-labelled.ply");
    let labels = tmp("cube.labels");
    let out = vsamesh(&[
        "partition",
        xyz.to_str().unwrap(),
        "-k",
        "6",
        "--metric",
        "l2",
        "--json",
        "-o",
        ply.to_str().unwrap(),
        "--labels",
        labels.to_str().unwrap(),
    ]);
    let v = json_of(&out);
    assert_eq!(v["input"], "points");
    assert_eq!(v["format"], "xyz");
    assert_eq!(v["points"], 600);
    assert_eq!(v["proxies"], 6);
    assert_eq!(v["normals"], "estimated");
    assert!(v["error"].as_f64().unwrap() < 1e-12);
    let regions = v["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 6);
    for r in regions {
        assert!(r["rms"].as_f64().unwrap() < 1e-9);
        assert_eq!(r["points"], 100);
        assert_eq!(r["extent"].as_array().unwrap().len(), 4);
        for key in [
            "center",
            "normal",
            "area",
            "error",
            "max_distance",
            "extent_area",
        ] {
            assert!(!r[key].is_null(), "{key}");
        }
    }
    for key in [
        "load_s",
        "prepare_s",
        "seeding_s",
        "iterations_s",
        "total_s",
    ] {
        assert!(v["timings"][key].as_f64().is_some(), "{key}");
    }
    let text = std::fs::read_to_string(&labels).unwrap();
    assert_eq!(text.lines().count(), 600);
    // the labelled PLY has no faces: it is detected as a point cloud, with its normals
    let bytes = std::fs::read(&ply).unwrap();
    let header = String::from_utf8_lossy(&bytes[..400.min(bytes.len())]).to_string();
    assert!(header.contains("property int proxy") && header.contains("property uchar red"));
    let v = json_of(&vsamesh(&[
        "partition",
        ply.to_str().unwrap(),
        "-k",
        "6",
        "--metric",
        "l2",
        "--json",
    ]));
    assert_eq!(
        (v["format"].as_str(), v["normals"].as_str()),
        (Some("ply"), Some("file"))
    );
    assert!(v["error"].as_f64().unwrap() < 1e-12);
    // the JSON report as a file
    let report = tmp("cube.json");
    let out = vsamesh(&[
        "partition",
        xyz.to_str().unwrap(),
        "-k",
        "6",
        "-q",
        "-o",
        report.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(v["proxies"], 6);
}

#[test]
fn point_cloud_errors_are_clear_with_meaningful_exit_codes() {
    let xyz = tmp("small.xyz");
    std::fs::write(&xyz, cube_xyz(4)).unwrap();
    let x = xyz.to_str().unwrap();
    let fails = |args: &[&str], code: i32, text: &str| {
        let out = vsamesh(args);
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(text), "{args:?}: {err}");
        assert!(!err.contains("internal error"), "{err}");
        assert!(out.stdout.is_empty());
    };
    fails(
        &["partition", x, "-k", "97"],
        2,
        "exceeds the number of distinct points (96)",
    );
    fails(
        &["partition", x, "-k", "6", "--neighbors", "96"],
        3,
        "too few points: --neighbors = 96 is invalid",
    );
    fails(
        &["partition", x, "-k", "6", "--neighbors", "1"],
        2,
        "--neighbors = 1 is invalid",
    );
    fails(
        &["partition", x, "-k", "6", "--smooth-normals"],
        2,
        "does not apply to point clouds",
    );
    fails(
        &["partition", x, "-k", "6", "-o", "out.obj"],
        2,
        "written as .ply or .json",
    );
    let w = tmp("w.txt");
    std::fs::write(&w, "1\n2\n").unwrap();
    fails(
        &["partition", x, "-k", "6", "--weights", w.to_str().unwrap()],
        3,
        "2 weights for 96 points",
    );
    std::fs::write(&w, "1\n-2\n").unwrap();
    fails(
        &["partition", x, "-k", "6", "--weights", w.to_str().unwrap()],
        3,
        "line 2: weight -2",
    );
    let nan = tmp("nan.xyz");
    std::fs::write(&nan, "0 0 0\n1 0 0\n0 nan 1\n").unwrap();
    fails(
        &["partition", nan.to_str().unwrap()],
        3,
        "line 3: non-finite",
    );
    let line = tmp("line.xyz");
    std::fs::write(&line, "0 0 0\n1 1 1\n2 2 2\n3 3 3\n4 4 4\n").unwrap();
    fails(
        &["partition", line.to_str().unwrap(), "-k", "1"],
        3,
        "collinear",
    );
    let one = tmp("one.pts");
    std::fs::write(&one, "1\n1 2 3\n").unwrap();
    fails(
        &["partition", one.to_str().unwrap(), "-k", "1"],
        3,
        "at least 3 distinct points",
    );
    let empty = tmp("empty.xyz");
    std::fs::write(&empty, "# nothing\n").unwrap();
    fails(&["partition", empty.to_str().unwrap()], 3, "empty");
    // a point cloud given to a command that needs a mesh
    fails(
        &["approximate", x, "-o", tmp("a.obj").to_str().unwrap()],
        3,
        "only `vsamesh partition` reads point clouds",
    );
}
