//! `vsamesh batch` (issue 17): one row per input with the right status, outputs identical to
//! single `approximate` runs, bad meshes and exceeded limits failing only their own rows, and
//! a run killed with `kill -9` (a worker, then the driver) resuming to the table of an
//! uninterrupted run.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;
use support::{data_path, scratch, vsamesh_ok, EXE};

/// Columns that vary between runs of the same batch.
const TIMING: [&str; 6] = [
    "load_s",
    "partition_s",
    "meshing_s",
    "hausdorff_s",
    "total_s",
    "peak_memory_mb",
];

/// Parses a CSV written by `batch` (quoted fields may hold commas, quotes and newlines).
fn read_csv(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut records, mut record, mut field) = (Vec::new(), Vec::new(), String::new());
    let (mut quoted, mut chars) = (false, text.chars().peekable());
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => record.push(std::mem::take(&mut field)),
            (false, '\n') => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
            }
            (false, c) => field.push(c),
        }
    }
    let head = records.remove(0);
    records
        .into_iter()
        .map(|r| head.iter().cloned().zip(r).collect())
        .collect()
}

fn without_timings(rows: Vec<BTreeMap<String, String>>) -> Vec<BTreeMap<String, String>> {
    rows.into_iter()
        .map(|mut r| {
            for c in TIMING {
                r.remove(c);
            }
            r
        })
        .collect()
}

/// An OBJ whose second vertex has a NaN coordinate.
fn nan_obj(path: &Path) {
    std::fs::write(
        path,
        "v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
}

/// Two 2×2-grid cubes sharing one edge (welded on load): four faces on that edge, cut apart
/// by the load-time repair.
fn nonmanifold_obj(path: &Path) {
    let m = vsamesh::shapes::cube(2);
    let mut s = String::new();
    for d in [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]] {
        for p in m.positions() {
            s.push_str(&format!(
                "v {} {} {}\n",
                p[0] + d[0],
                p[1] + d[1],
                p[2] + d[2]
            ));
        }
    }
    let n = m.positions().len();
    for o in [0, n] {
        for t in m.triangles() {
            s.push_str(&format!(
                "f {} {} {}\n",
                t[0] as usize + 1 + o,
                t[1] as usize + 1 + o,
                t[2] as usize + 1 + o
            ));
        }
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn rows_statuses_and_outputs_match_approximate() {
    let dir = scratch("rows");
    let input = dir.join("in");
    std::fs::create_dir_all(input.join("sub")).unwrap();
    for m in ["fandisk.obj", "anchor.off"] {
        std::fs::copy(data_path(m), input.join(m)).unwrap();
    }
    std::fs::copy(
        data_path("bunny-small.off"),
        input.join("sub/bunny-small.off"),
    )
    .unwrap();
    let anchor = std::fs::read(data_path("anchor.off")).unwrap();
    std::fs::write(input.join("truncated.off"), &anchor[..anchor.len() / 3]).unwrap();
    nan_obj(&input.join("nan.obj"));
    nonmanifold_obj(&input.join("nonmanifold.obj"));
    std::fs::write(dir.join("more.txt"), "missing.obj\nin/fandisk.obj\n").unwrap();
    let out = dir.join("out");
    let manifest = dir.join("more.txt");
    let args = [
        "batch",
        input.to_str().unwrap(),
        manifest.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-k",
        "20",
        "-j",
        "2",
        "--write-labels",
        "--hausdorff",
        "--hausdorff-samples",
        "2000",
        "--json",
    ];
    let summary: Value = serde_json::from_slice(&vsamesh_ok(&args).stdout).unwrap();
    assert_eq!(summary["meshes"], 7, "{summary}");
    assert_eq!(summary["counts"]["ok"], 4, "{summary}");
    assert_eq!(summary["counts"]["input_error"], 3, "{summary}");

    let rows = read_csv(&out.join("results.csv"));
    let status: Vec<(String, &str)> = rows
        .iter()
        .map(|r| {
            let p = Path::new(&r["path"]);
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                r["status"].as_str(),
            )
        })
        .collect();
    // sorted by path as the inputs name them; the manifest's fandisk is the same file
    assert_eq!(
        status,
        [
            ("anchor.off".into(), "ok"),
            ("fandisk.obj".into(), "ok"),
            ("nan.obj".into(), "input_error"),
            ("nonmanifold.obj".into(), "ok"),
            ("bunny-small.off".into(), "ok"),
            ("truncated.off".into(), "input_error"),
            ("missing.obj".into(), "input_error"),
        ]
    );
    let by_name = |n: &str| rows.iter().find(|r| r["path"].ends_with(n)).unwrap();
    assert!(by_name("nan.obj")["message"].to_lowercase().contains("nan"));
    assert!(by_name("truncated.off")["message"].contains("truncated"));
    assert!(by_name("missing.obj")["message"].contains("missing.obj"));
    let nm = by_name("nonmanifold.obj");
    assert!(
        nm["repair_nonmanifold_edges_cut"].parse::<u32>().unwrap() >= 1,
        "{nm:?}"
    );
    for r in rows.iter().filter(|r| r["status"] == "ok") {
        assert_eq!(r["valid"], "true");
        assert_eq!(r["k"], "20");
        assert!(r["hausdorff"].parse::<f64>().unwrap() > 0.0);
        assert!(r["message"].is_empty());
        // the output and labels are those of a single `approximate` run
        let single = dir.join("single.ply");
        let labels = dir.join("single.labels.txt");
        vsamesh_ok(&[
            "-q",
            "approximate",
            &r["path"],
            "-k",
            "20",
            "-o",
            single.to_str().unwrap(),
            "--labels",
            labels.to_str().unwrap(),
        ]);
        assert_eq!(
            std::fs::read(out.join(&r["output"])).unwrap(),
            std::fs::read(&single).unwrap(),
            "{}",
            r["path"]
        );
        assert_eq!(
            std::fs::read(out.join(&r["labels"])).unwrap(),
            std::fs::read(&labels).unwrap()
        );
    }
    for r in rows.iter().filter(|r| r["status"] != "ok") {
        assert!(r["output"].is_empty());
    }
    assert_eq!(
        by_name("bunny-small.off")["output"],
        "in/sub/bunny-small.ply"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The direct children of `pid` (Linux `/proc`).
fn children(pid: u32) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| {
        let e = e.ok()?;
        let child: u32 = e.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
        // pid (comm) state ppid ...
        let ppid: u32 = stat
            .rsplit(')')
            .next()?
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()?;
        (ppid == pid).then_some(child)
    })
    .collect()
}

fn journal_lines(out: &Path) -> usize {
    std::fs::read_to_string(out.join("journal.jsonl")).map_or(0, |t| t.lines().count())
}

#[test]
fn killed_worker_and_driver_resume_to_the_same_table() {
    let dir = scratch("resume");
    let input = dir.join("in");
    for i in 0..8 {
        let sub = input.join(format!("part{i}"));
        std::fs::create_dir_all(&sub).unwrap();
        std::fs::copy(data_path("fandisk.obj"), sub.join("fandisk.obj")).unwrap();
        std::fs::copy(data_path("bunny-small.off"), sub.join("bunny.off")).unwrap();
    }
    let run = |out: &Path, resume: bool| {
        let mut c = Command::new(EXE);
        c.args([
            "-q",
            "batch",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["-k", "30", "-j", "2", "--iterations", "30"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
        if resume {
            c.arg("--resume");
        }
        c
    };
    let reference = dir.join("reference");
    assert!(run(&reference, false).status().unwrap().success());

    let out = dir.join("out");
    let mut driver = run(&out, false).spawn().unwrap();
    let t0 = Instant::now();
    // kill -9 one worker process as soon as one runs: its mesh runs again
    let mut killed_worker = false;
    while !killed_worker && t0.elapsed() < Duration::from_secs(20) {
        if let Some(&w) = children(driver.id()).first() {
            killed_worker = Command::new("kill")
                .args(["-9", &w.to_string()])
                .status()
                .is_ok_and(|s| s.success());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(killed_worker, "no worker process seen");
    // then kill -9 the driver once a few meshes are done
    while journal_lines(&out) < 3 && t0.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(5));
    }
    driver.kill().unwrap();
    driver.wait().unwrap();
    let done = journal_lines(&out);
    assert!(
        done < 16,
        "the batch finished before it was killed ({done} rows)"
    );
    let partial = read_csv(&out.join("results.csv"));
    assert!(partial.len() <= done);

    let resumed = run(&out, true).output().unwrap();
    assert!(resumed.status.success());
    let a = without_timings(read_csv(&reference.join("results.csv")));
    let b = without_timings(read_csv(&out.join("results.csv")));
    assert_eq!(a.len(), 16);
    assert!(a.iter().all(|r| r["status"] == "ok"), "{a:?}");
    assert_eq!(a, b);
    for r in &a {
        assert_eq!(
            std::fs::read(reference.join(&r["output"])).unwrap(),
            std::fs::read(out.join(&r["output"])).unwrap()
        );
    }
    // resuming a finished batch runs nothing
    let again = run(&out, true)
        .arg("--json")
        .stdout(Stdio::piped())
        .output()
        .unwrap();
    let summary: Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(summary["ran"], 0);
    assert_eq!(summary["resumed"], 16);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn exceeded_limits_fail_only_their_rows() {
    let dir = scratch("limits");
    let fandisk = data_path("fandisk.obj");
    let f = fandisk.to_str().unwrap();
    for (flags, status, needle) in [
        (["--timeout", "0.01"], "timeout", "time limit"),
        (["--max-memory", "4"], "crashed", "out of memory"),
    ] {
        let out = dir.join(status);
        vsamesh_ok(&[
            "-q",
            "batch",
            f,
            "-o",
            out.to_str().unwrap(),
            "-k",
            "20",
            flags[0],
            flags[1],
        ]);
        let rows = read_csv(&out.join("results.csv"));
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0]["status"], status, "{rows:?}");
        assert!(rows[0]["message"].contains(needle), "{rows:?}");
        assert!(!out.join("fandisk.ply").exists());
    }
    // options are checked before any mesh runs
    let bad = Command::new(EXE)
        .args([
            "batch",
            f,
            "-o",
            dir.join("bad").to_str().unwrap(),
            "--polygon-angle",
            "95",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(!dir.join("bad").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
