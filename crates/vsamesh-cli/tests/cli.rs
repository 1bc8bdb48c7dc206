//! The command line's public contract: subcommands, flags, JSON keys, file formats.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;

mod support;
use support::{data, json_of, tmp, vsamesh};

#[test]
fn readme_main_command_writes_a_valid_polygon_mesh() {
    let out_path = tmp("fandisk-50.obj");
    let out = vsamesh(&[
        "approximate",
        &data("fandisk.obj"),
        "-k",
        "50",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = String::from_utf8_lossy(&out.stderr);
    assert!(
        summary.contains("valid: closed, manifold, oriented"),
        "{summary}"
    );
    let text = std::fs::read_to_string(&out_path).unwrap();
    assert!(text.lines().any(|l| l.starts_with("f ")));
}

#[test]
fn assign_boundary_is_reported_and_never_raises_the_error() {
    let run = |assign: &str| {
        json_of(&vsamesh(&[
            "partition",
            &data("bunny-small.off"),
            "-k",
            "30",
            "--json",
            "-q",
            "--teleport-every",
            "0",
            "--assign",
            assign,
        ]))
    };
    let (flood, boundary) = (run("flood"), run("boundary"));
    assert_eq!(flood["assign"], "flood");
    assert_eq!(boundary["assign"], "boundary");
    let history: Vec<f64> = boundary["history"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_f64().unwrap())
        .collect();
    assert_eq!(history.len(), 20);
    assert!(history
        .windows(2)
        .skip(1)
        .all(|w| w[1] <= w[0] * (1.0 + 1e-9)));
    assert_eq!(boundary["error"].as_f64(), history.last().copied());
    assert_ne!(flood["error"], boundary["error"]);
    let bad = vsamesh(&["partition", &data("bunny-small.off"), "--assign", "fast"]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn partition_json_has_the_documented_keys() {
    let labels = tmp("labels.txt");
    let out = vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "-k",
        "30",
        "--json",
        "-q",
        "--iterations",
        "7",
        "--labels",
        labels.to_str().unwrap(),
    ]);
    let v = json_of(&out);
    for key in [
        "faces",
        "proxies",
        "metric",
        "error",
        "history",
        "iterations",
        "timings",
        "seeding_error",
        "regions",
        "repair",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in ["load_s", "seeding_s", "iterations_s", "total_s"] {
        assert!(
            v["timings"][key].as_f64().unwrap() >= 0.0,
            "missing timings.{key}"
        );
    }
    assert_eq!(v["proxies"], 30);
    assert_eq!(v["metric"], "l21");
    assert_eq!(v["faces"], 3674);
    assert_eq!(v["history"].as_array().unwrap().len(), 7);
    assert_eq!(v["iterations"], 7);
    let error = v["error"].as_f64().unwrap();
    assert!(v["history"]
        .as_array()
        .unwrap()
        .iter()
        .all(|e| e.as_f64().unwrap() >= error));
    // labels: one integer per line, input face order, values in 0..k
    let text = std::fs::read_to_string(&labels).unwrap();
    let l: Vec<i64> = text.lines().map(|s| s.parse().unwrap()).collect();
    assert_eq!(l.len(), 3674);
    assert!(l.iter().all(|&x| (0..30).contains(&x)));
    // the labels reproduce the reported distortion
    let sum: f64 = v["regions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["error"].as_f64().unwrap())
        .sum();
    assert!((sum - error).abs() <= 1e-9 * error);
}

#[test]
fn same_options_and_seed_give_identical_output_with_any_thread_count() {
    let run = |threads: &str, seeding: &str| {
        let labels = tmp(&format!("det-{threads}-{seeding}.txt"));
        let out = vsamesh(&[
            "partition",
            &data("anchor.off"),
            "-k",
            "40",
            "--metric",
            "l2",
            "--seeding",
            seeding,
            "--seed",
            "7",
            "--threads",
            threads,
            "--json",
            "-q",
            "--labels",
            labels.to_str().unwrap(),
        ]);
        let v = json_of(&out);
        (
            v["error"].as_f64().unwrap().to_bits(),
            std::fs::read_to_string(labels).unwrap(),
        )
    };
    for seeding in ["random", "hierarchical"] {
        let a = run("1", seeding);
        let b = run("2", seeding);
        let c = run("2", seeding);
        assert_eq!(a, b, "{seeding}: 1 vs 2 threads");
        assert_eq!(b, c, "{seeding}: two runs");
    }
}

#[test]
fn approximate_json_reports_output_and_meshing_time() {
    let out_path = tmp("anchor.ply");
    let v = json_of(&vsamesh(&[
        "approximate",
        &data("anchor.off"),
        "-k",
        "60",
        "--metric",
        "l2",
        "--triangles",
        "--json",
        "-q",
        "-o",
        out_path.to_str().unwrap(),
    ]));
    assert!(v["timings"]["meshing_s"].as_f64().unwrap() >= 0.0);
    // the meshing's stages, each within the whole
    let stages = &v["timings"]["meshing"];
    let mut sum = 0.0;
    for key in ["anchors_s", "triangulation_s", "polygons_s", "validation_s"] {
        let t = stages[key].as_f64().unwrap();
        assert!(t >= 0.0, "{key}");
        sum += t;
    }
    assert!(sum <= v["timings"]["meshing_s"].as_f64().unwrap() + 1e-6);
    let o = &v["output"];
    assert_eq!(o["valid"], true);
    assert_eq!(o["closed"], true);
    assert!(o["vertices"].as_u64().unwrap() > 3);
    // built from the partition as given
    assert_eq!(o["relabelled_faces"], 0);
    // the PLY carries proxy ids: eval reads them back as a labelled mesh
    let d = json_of(&vsamesh(&["eval", out_path.to_str().unwrap(), "--json"]));
    assert!(d["l2"]["error"].as_f64().unwrap() >= 0.0);
    assert_eq!(d["l21"]["regions"], 60);
}

#[test]
fn partition_ply_output_keeps_proxy_ids_and_eval_distortion_matches() {
    let out_path = tmp("bunny.ply");
    let v = json_of(&vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "-k",
        "25",
        "--json",
        "-q",
        "-o",
        out_path.to_str().unwrap(),
    ]));
    let d = json_of(&vsamesh(&[
        "eval",
        out_path.to_str().unwrap(),
        "--metric",
        "l21",
        "--json",
    ]));
    let (a, b) = (
        v["error"].as_f64().unwrap(),
        d["l21"]["error"].as_f64().unwrap(),
    );
    assert!((a - b).abs() <= 1e-9 * a, "{a} vs {b}");
}

#[test]
fn eval_json_has_the_documented_keys() {
    let approx = tmp("fandisk-eval.obj");
    assert!(vsamesh(&[
        "approximate",
        &data("fandisk.obj"),
        "-k",
        "40",
        "-q",
        "-o",
        approx.to_str().unwrap()
    ])
    .status
    .success());
    let v = json_of(&vsamesh(&[
        "eval",
        &data("fandisk.obj"),
        approx.to_str().unwrap(),
        "--samples",
        "5000",
        "--json",
    ]));
    for key in [
        "hausdorff",
        "mean",
        "rms",
        "hausdorff_relative",
        "mean_relative",
        "rms_relative",
        "a_to_b",
        "b_to_a",
        "samples_a",
        "samples_b",
        "sampling",
        "include_vertices",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let h = v["hausdorff"].as_f64().unwrap();
    assert!(h > 0.0 && h < 0.1 * v["diagonal"].as_f64().unwrap());
    assert!(
        (v["hausdorff_relative"].as_f64().unwrap() - h / v["diagonal"].as_f64().unwrap()).abs()
            < 1e-12
    );
    // the default sampling: every vertex, --samples edge and face samples
    assert_eq!(v["sampling"], "metro");
    let side = &v["a_to_b"];
    assert_eq!(side["face_samples"], 5000);
    assert_eq!(side["samples"], 5000);
    assert_eq!(side["edge_samples"], 5000);
    assert_eq!(side["vertex_samples"], 6475);
    assert!(["vertex", "edge", "face"].contains(&side["max_on"].as_str().unwrap()));
    let bare = json_of(&vsamesh(&[
        "eval",
        &data("fandisk.obj"),
        approx.to_str().unwrap(),
        "--samples",
        "5000",
        "--sampling",
        "faces",
        "--no-vertices",
        "--json",
    ]));
    assert_eq!(bare["sampling"], "faces");
    assert_eq!(bare["include_vertices"], false);
    assert_eq!(bare["b_to_a"]["edge_samples"], 0);
    assert_eq!(bare["b_to_a"]["vertex_samples"], 0);
    assert_eq!(bare["b_to_a"]["max_on"], "face");
    // the same face samples: the same mean; the maximum over fewer samples is no larger
    assert_eq!(bare["mean"], v["mean"]);
    assert!(bare["hausdorff"].as_f64().unwrap() <= h);
    assert_eq!(v["hausdorff_upper"], Value::Null);
    let bounded = json_of(&vsamesh(&[
        "eval",
        &data("fandisk.obj"),
        approx.to_str().unwrap(),
        "--samples",
        "5000",
        "--upper-bound",
        "--json",
    ]));
    let u = bounded["hausdorff_upper"].as_f64().unwrap();
    assert!(u >= h && u <= 1.02 * h, "{u} vs {h}");
    assert_eq!(bounded["upper_converged"], true);
    assert!(bounded["a_to_b"]["max_upper"].as_f64().unwrap() <= u);
    // the text report says where each side's farthest sample is, as the JSON's max_at
    let text = vsamesh(&[
        "eval",
        &data("fandisk.obj"),
        approx.to_str().unwrap(),
        "--samples",
        "5000",
    ]);
    let text = String::from_utf8(text.stdout).unwrap();
    let at: Vec<f64> = side["max_at"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let line = text.lines().find(|l| l.starts_with("A -> B")).unwrap();
    let shown = format!("at {:.6e} {:.6e} {:.6e})", at[0], at[1], at[2]);
    assert!(line.contains(&shown), "{line} lacks {shown}");
    let bad = vsamesh(&[
        "eval",
        &data("fandisk.obj"),
        approx.to_str().unwrap(),
        "--sampling",
        "edges",
    ]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn info_json_reports_topology() {
    let v = json_of(&vsamesh(&["info", &data("anchor.off"), "--json"]));
    assert_eq!(v["faces"], 7598);
    assert_eq!(v["components"], 1);
    assert_eq!(v["closed"], true);
    assert_eq!(v["genus"], 4);
    assert_eq!(v["nonmanifold_edges"], 0);
}

#[test]
fn weights_change_the_partition_and_are_validated() {
    let n = 3674;
    let w = tmp("weights.txt");
    // paint one half heavily
    let text: String = (0..n)
        .map(|i| if i < n / 2 { "10\n" } else { "1\n" })
        .collect();
    std::fs::write(&w, text).unwrap();
    let plain = json_of(&vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "-k",
        "20",
        "--json",
        "-q",
    ]));
    let painted = json_of(&vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "-k",
        "20",
        "--json",
        "-q",
        "--weights",
        w.to_str().unwrap(),
    ]));
    assert_ne!(plain["error"], painted["error"]);
    std::fs::write(&w, "1\n2\n").unwrap();
    let bad = vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "-k",
        "20",
        "--weights",
        w.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(3));
    assert!(bad.stdout.is_empty());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("2 weights for 3674 faces"));
}

#[test]
fn max_error_finds_a_k_meeting_the_tolerance() {
    let v = json_of(&vsamesh(&[
        "partition",
        &data("bunny-small.off"),
        "--max-error",
        "0.2",
        "--json",
        "-q",
    ]));
    assert!(v["error"].as_f64().unwrap() <= 0.2);
    assert!(v["proxies"].as_u64().unwrap() >= 1);
}

#[test]
fn usage_errors_exit_2_with_nothing_on_stdout() {
    for args in [
        vec!["partition", "DATA", "-k", "0"],
        vec!["partition", "DATA", "-k", "100000"],
        vec!["partition", "DATA", "--tolerance", "-1"],
        vec!["partition", "DATA", "--metric", "l3"],
        vec![
            "approximate",
            "DATA",
            "-k",
            "10",
            "--polygon-angle",
            "95",
            "-o",
            "/tmp/never.obj",
        ],
    ] {
        let d = data("bunny-small.off");
        let args: Vec<&str> = args
            .into_iter()
            .map(|a| if a == "DATA" { d.as_str() } else { a })
            .collect();
        let out = vsamesh(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

/// `-v` under a deviation target logs every attempt with its verdict: within, over or invalid.
#[test]
fn deviation_attempts_are_logged_with_their_verdict() {
    let out = tmp("attempts.obj").display().to_string();
    let run = vsamesh(&[
        "approximate",
        &data("bunny-small.off"),
        "-k",
        "12",
        "--iterations",
        "2",
        "--max-deviation",
        "0.01",
        "-o",
        &out,
        "-v",
    ]);
    assert!(run.status.success(), "{}", support::stderr(&run));
    let log = support::stderr(&run);
    let attempts: Vec<&str> = log
        .lines()
        .filter(|l| l.starts_with("deviation attempt "))
        .collect();
    assert!(attempts.len() >= 2, "{log}");
    for a in &attempts {
        assert!(
            [" (within)", " (over)", " (invalid)"]
                .iter()
                .any(|v| a.ends_with(v)),
            "{a}"
        );
    }
    assert!(attempts.iter().any(|a| a.ends_with(" (within)")), "{log}");
}
