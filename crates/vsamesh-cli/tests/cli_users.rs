//! What a new user of the command line expects (issue 18): honest distortion targets, logs
//! that reach a pipe, messages that name the real problem, files other tools open.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;

mod support;
use support::{data, json_of, tmp, vsamesh};

#[test]
fn a_max_error_the_bound_k_keeps_out_of_reach_is_reported_not_silent() {
    let bunny = data("bunny-small.off");
    let out = vsamesh(&[
        "partition",
        &bunny,
        "-k",
        "5",
        "--max-error",
        "0.01",
        "--json",
    ]);
    let v = json_of(&out);
    assert_eq!(v["proxies"], 5);
    assert_eq!(v["target_met"], false);
    assert_eq!(v["target_error"], 0.01);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("warning: the distortion target") && stderr.contains("k = 5"),
        "{stderr}"
    );
    // without -k the search is unbounded and meets the target, silently
    let out = vsamesh(&["partition", &bunny, "--max-error", "0.2", "--json"]);
    let v = json_of(&out);
    assert_eq!(v["target_met"], true);
    assert!(v["error"].as_f64().unwrap() <= 0.2);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
    // no target: no verdict
    let v = json_of(&vsamesh(&["partition", &bunny, "-k", "5", "--json", "-q"]));
    assert_eq!(v["target_met"], Value::Null);
    // per-region face counts under the Python name too
    let regions = v["regions"].as_array().unwrap();
    assert!(regions.iter().all(|r| r["face_count"] == r["faces"]));
    let total: u64 = regions
        .iter()
        .map(|r| r["face_count"].as_u64().unwrap())
        .sum();
    assert_eq!(total, 3674);
}

#[test]
fn max_relative_error_is_a_fraction_of_the_one_proxy_error() {
    let bunny = data("bunny-small.off");
    let one = json_of(&vsamesh(&[
        "partition",
        &bunny,
        "-k",
        "1",
        "--iterations",
        "0",
        "--json",
        "-q",
    ]));
    let one_proxy = one["error"].as_f64().unwrap();
    let v = json_of(&vsamesh(&[
        "partition",
        &bunny,
        "--max-relative-error",
        "0.05",
        "--json",
        "-q",
    ]));
    let target = v["target_error"].as_f64().unwrap();
    assert!(
        (target - 0.05 * one_proxy).abs() <= 1e-12 * one_proxy,
        "{target}"
    );
    assert_eq!(v["target_met"], true);
    assert!(v["error"].as_f64().unwrap() <= target);
    assert!(v["proxies"].as_u64().unwrap() > 1);
    // the same fraction on a scaled copy gives the same k: the target is scale-free
    let scaled = tmp("bunny-scaled.off");
    // OFF: header, comments, counts, then the vertices
    let text = std::fs::read_to_string(&bunny).unwrap();
    let mut out = String::new();
    let mut vertices_left = None;
    for line in text.lines() {
        match vertices_left {
            _ if line == "OFF" || line.starts_with('#') => out.push_str(line),
            None => {
                out.push_str(line);
                vertices_left = Some(line.split_whitespace().next().unwrap().parse().unwrap());
            }
            Some(0usize) => out.push_str(line),
            Some(n) => {
                let p: Vec<f64> = line
                    .split_whitespace()
                    .map(|t| t.parse::<f64>().unwrap() * 1024.0)
                    .collect();
                out.push_str(&format!("{:?} {:?} {:?}", p[0], p[1], p[2]));
                vertices_left = Some(n - 1);
            }
        }
        out.push('\n');
    }
    std::fs::write(&scaled, out).unwrap();
    let w = json_of(&vsamesh(&[
        "partition",
        scaled.to_str().unwrap(),
        "--max-relative-error",
        "0.05",
        "--json",
        "-q",
    ]));
    assert_eq!(w["proxies"], v["proxies"]);
    for bad in ["-0.1", "1.5", "nan"] {
        let out = vsamesh(&["partition", &bunny, "--max-relative-error", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("--max-relative-error"), "{stderr}");
    }
}

#[test]
fn verbose_logs_reach_a_pipe() {
    // the test harness captures stderr: not a terminal
    let out = vsamesh(&[
        "-v",
        "partition",
        &data("bunny-small.off"),
        "-k",
        "10",
        "--iterations",
        "3",
    ]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    for line in [
        "loaded 3674 triangles",
        "seeded 10 proxies",
        "iteration 1: error",
        "iteration 3: error",
    ] {
        assert!(stderr.contains(line), "{line:?} missing from:\n{stderr}");
    }
    let out = vsamesh(&[
        "-v",
        "approximate",
        &data("bunny-small.off"),
        "--max-error",
        "0.5",
        "-o",
        tmp("v.obj").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("inserted proxy"), "{stderr}");
    assert!(stderr.contains("meshed in"), "{stderr}");
    // -q silences them
    let out = vsamesh(&[
        "-q",
        "-v",
        "partition",
        &data("bunny-small.off"),
        "-k",
        "10",
    ]);
    assert!(out.stderr.is_empty());
}

#[test]
fn an_output_directory_is_named_as_such() {
    let dir = std::env::temp_dir();
    let out = vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "-k",
        "10",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("is a directory"), "{stderr}");
}

#[test]
fn option_names_are_case_insensitive_like_the_library() {
    let v = json_of(&vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "-k",
        "10",
        "--metric",
        "L2",
        "--seeding",
        "Farthest",
        "--json",
        "-q",
    ]));
    assert_eq!(v["metric"], "l2");
    assert_eq!(v["seeding"], "incremental");
}

/// The GLB container: header, JSON chunk, BIN chunk (glTF 2.0 §4.4).
fn glb_json(bytes: &[u8]) -> (Value, usize) {
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(u32_at(4), 2);
    assert_eq!(u32_at(8), bytes.len());
    let n = u32_at(12);
    assert_eq!(&bytes[16..20], b"JSON");
    let json = serde_json::from_slice(&bytes[20..20 + n]).unwrap();
    let bin = 20 + n;
    assert_eq!(&bytes[bin + 4..bin + 8], b"BIN\0");
    (json, u32_at(bin))
}

#[test]
fn approximate_writes_a_valid_glb() {
    let path = tmp("bunny.glb");
    let v = json_of(&vsamesh(&[
        "approximate",
        &data("bunny-small.off"),
        "-k",
        "20",
        "-o",
        path.to_str().unwrap(),
        "--json",
        "-q",
    ]));
    let bytes = std::fs::read(&path).unwrap();
    let (g, bin_len) = glb_json(&bytes);
    assert_eq!(g["asset"]["version"], "2.0");
    let prim = &g["meshes"][0]["primitives"][0];
    assert_eq!(prim["mode"], 4);
    let accessors = g["accessors"].as_array().unwrap();
    let views = g["bufferViews"].as_array().unwrap();
    for a in accessors {
        let view = &views[a["bufferView"].as_u64().unwrap() as usize];
        let end = view["byteOffset"].as_u64().unwrap() + view["byteLength"].as_u64().unwrap();
        assert!(end as usize <= bin_len);
    }
    let position = &accessors[prim["attributes"]["POSITION"].as_u64().unwrap() as usize];
    assert!(position["min"].is_array() && position["max"].is_array());
    let count = position["count"].as_u64().unwrap();
    for name in ["_PROXY", "COLOR_0"] {
        let a = &accessors[prim["attributes"][name].as_u64().unwrap() as usize];
        assert_eq!(a["count"].as_u64().unwrap(), count, "{name}");
    }
    let indices = &accessors[prim["indices"].as_u64().unwrap() as usize];
    assert_eq!(
        indices["count"].as_u64().unwrap(),
        3 * v["output"]["triangles"].as_u64().unwrap()
    );
    assert_eq!(g["meshes"][0]["extras"]["proxies"], 20);
    // a .glb cannot be read back, and says so
    let out = vsamesh(&["info", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stderr).contains("written, not read"));
}
