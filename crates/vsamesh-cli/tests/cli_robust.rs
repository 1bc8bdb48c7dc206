//! Robustness of the command line (issue 6): malformed inputs exit 3 naming the file, bad
//! option values exit 2 (bad weights files 3), unwritable outputs exit 4 leaving no file
//! behind; on every failure stdout stays empty and no output file is created or touched.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod support;
use support::{repo, scratch, stderr, vsamesh};

fn malformed_dir() -> PathBuf {
    repo().join("crates/vsamesh/tests/data/malformed")
}

/// Asserts the exit code, an empty stdout and a non-empty `error:` message containing every
/// one of `needles`.
fn assert_fails(out: &Output, code: i32, needles: &[&str], what: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(code), "{what}: {err}");
    assert!(
        out.stdout.is_empty(),
        "{what}: stdout not empty: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(err.contains("error"), "{what}: no error message: {err}");
    for n in needles {
        assert!(
            err.contains(n),
            "{what}: message does not mention {n:?}: {err}"
        );
    }
    assert!(!err.contains("panicked"), "{what}: {err}");
}

/// Files in `dir` (hidden temporaries included).
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Two disjoint tetrahedra (2 components, 8 faces) as OFF.
fn two_tetrahedra(dir: &Path) -> PathBuf {
    let mut s = String::from("OFF\n8 8 0\n");
    for dx in [0.0, 3.0] {
        for p in [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ] {
            s.push_str(&format!("{} {} {}\n", p[0] + dx, p[1], p[2]));
        }
    }
    for o in [0, 4] {
        for [a, b, c] in [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]] {
            s.push_str(&format!("3 {} {} {}\n", a + o, b + o, c + o));
        }
    }
    let path = dir.join("two.off");
    std::fs::write(&path, s).unwrap();
    path
}

/// A unit cube split into 2×2 squares per side (48 faces) as OBJ.
fn cube(dir: &Path) -> PathBuf {
    let m = vsamesh::shapes::cube(2);
    let mut s = String::new();
    for p in m.positions() {
        s.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in m.triangles() {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    let path = dir.join("cube.obj");
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn malformed_files_exit_3_naming_the_file() {
    let dir = scratch("malformed");
    let out_path = dir.join("out.obj");
    let out_str = out_path.to_str().unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(malformed_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            !name.ends_with(".tsv") && !name.ends_with(".py")
        })
        .collect();
    files.sort();
    assert!(files.len() >= 50, "the malformed corpus is there");
    // plus a missing file and a folder
    files.push(dir.join("does-not-exist.obj"));
    files.push(dir.clone());
    let expected = std::fs::read_to_string(malformed_dir().join("EXPECTED.tsv")).unwrap();
    let location = |name: &str| {
        expected
            .lines()
            .skip(1)
            .map(|l| l.split('\t').collect::<Vec<_>>())
            .find(|c| c[0] == name)
            .and_then(|c| c.get(2).map(|s| s.to_string()))
            .unwrap_or_default()
    };
    for f in &files {
        let path = f.to_str().unwrap();
        let name = f.file_name().unwrap().to_str().unwrap();
        // the message names the file and, where the corpus lists one, the line or element
        let at = location(name);
        for args in [
            vec!["info", path],
            vec!["info", path, "--json"],
            vec!["partition", path, "-k", "2", "--json"],
            vec!["approximate", path, "-k", "4", "-o", out_str],
        ] {
            let out = vsamesh(&args);
            assert_fails(&out, 3, &[name, &at], &format!("{args:?}"));
        }
        assert!(!out_path.exists(), "{name}: output written for a bad input");
    }
    assert!(
        listing(&dir).is_empty(),
        "nothing left behind: {:?}",
        listing(&dir)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn failing_runs_leave_an_existing_output_untouched() {
    let dir = scratch("untouched");
    let out = dir.join("out.obj");
    std::fs::write(&out, "previous contents\n").unwrap();
    let bad = malformed_dir().join("off_truncated.off");
    let cube = cube(&dir);
    for args in [
        vec![
            "approximate",
            bad.to_str().unwrap(),
            "-k",
            "4",
            "-o",
            out.to_str().unwrap(),
        ],
        vec![
            "approximate",
            cube.to_str().unwrap(),
            "-k",
            "0",
            "-o",
            out.to_str().unwrap(),
        ],
        vec![
            "partition",
            bad.to_str().unwrap(),
            "-k",
            "4",
            "-o",
            out.to_str().unwrap(),
        ],
    ] {
        let r = vsamesh(&args);
        assert!(!r.status.success(), "{args:?}");
        assert!(r.stdout.is_empty(), "{args:?}");
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            "previous contents\n",
            "{args:?}"
        );
    }
    assert_eq!(listing(&dir), ["cube.obj", "out.obj"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_option_values_exit_2_with_a_clear_message() {
    let dir = scratch("options");
    let cube = cube(&dir);
    let two = two_tetrahedra(&dir);
    let (c, t) = (cube.to_str().unwrap(), two.to_str().unwrap());
    let out = dir.join("out.obj");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (vec!["partition", c, "-k", "0"], &["k"]),
        (vec!["partition", c, "-k", "49"], &["49", "48"]),
        (vec!["partition", c, "-k", "-3"], &["-3"]),
        (vec!["partition", c, "-k", "many"], &["many"]),
        (
            vec!["partition", t, "-k", "1", "--components", "separate"],
            &["k = 1 is below the number of connected components (2)"],
        ),
        (
            vec![
                "approximate",
                t,
                "-k",
                "1",
                "-o",
                o,
                "--components",
                "separate",
            ],
            &["component"],
        ),
        (
            vec!["partition", t, "-k", "1", "--components", "sideways"],
            &["--components"],
        ),
        (vec!["partition", c, "--tolerance", "-0.5"], &["tolerance"]),
        (vec!["partition", c, "--tolerance", "NaN"], &["tolerance"]),
        (vec!["partition", c, "--tolerance", "inf"], &["tolerance"]),
        (vec!["partition", c, "--max-error", "-1"], &["max-error"]),
        (vec!["partition", c, "--max-error", "nan"], &["max-error"]),
        (vec!["partition", c, "--metric", "l3"], &["l3"]),
        (vec!["partition", c, "--metric", ""], &["metric"]),
        (vec!["partition", c, "--seeding", "best"], &["best"]),
        (vec!["partition", c, "--threads", "0"], &["threads"]),
        (
            vec!["partition", c, "--smooth-normals", "--smooth-angle", "-1"],
            &["smooth-angle"],
        ),
        (
            vec!["partition", c, "--smooth-normals", "--smooth-angle", "nan"],
            &["smooth-angle"],
        ),
        (
            vec![
                "approximate",
                c,
                "-k",
                "6",
                "-o",
                o,
                "--chord-threshold",
                "-1",
            ],
            &["chord-threshold"],
        ),
        (
            vec![
                "approximate",
                c,
                "-k",
                "6",
                "-o",
                o,
                "--chord-threshold",
                "nan",
            ],
            &["chord-threshold"],
        ),
        (
            vec![
                "approximate",
                c,
                "-k",
                "6",
                "-o",
                o,
                "--polygon-angle",
                "-5",
            ],
            &["angle"],
        ),
        (
            vec![
                "approximate",
                c,
                "-k",
                "6",
                "-o",
                o,
                "--polygon-angle",
                "95",
            ],
            &["angle"],
        ),
        (
            vec![
                "approximate",
                c,
                "-k",
                "6",
                "-o",
                o,
                "--polygon-angle",
                "nan",
            ],
            &["angle"],
        ),
        (vec!["approximate", c, "-k", "6"], &["--output"]),
        (
            vec![
                "approximate",
                c,
                "-k",
                "6",
                "-o",
                o,
                "--polygons",
                "--triangles",
            ],
            &["--triangles"],
        ),
        (vec!["partition", c, "--frobnicate"], &["--frobnicate"]),
        (vec!["eval", c, c, "--samples", "0"], &["samples"]),
    ];
    for (args, needles) in &cases {
        let r = vsamesh(args);
        assert_fails(&r, 2, needles, &format!("{args:?}"));
    }
    assert!(!out.exists());
    // --raise-k turns the component error into a note
    let r = vsamesh(&["partition", t, "-k", "1", "--raise-k", "--json"]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(stderr(&r).contains("raised"), "{}", stderr(&r));
    // by default (--components auto) k below the components links them by proximity
    for mode in ["auto", "proximity"] {
        let r = vsamesh(&["partition", t, "-k", "1", "--components", mode, "--json"]);
        assert!(r.status.success(), "{}", stderr(&r));
        let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
        assert_eq!(v["proxies"], 1, "{mode}");
        assert_eq!(v["k_raised_from"], serde_json::Value::Null);
        assert!(v["proximity_links"].as_u64().unwrap() >= 1, "{mode}");
    }
    let r = vsamesh(&["approximate", t, "-k", "1", "-o", o, "--json", "-q"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["output"]["valid"], true, "{v}");
    let _ = std::fs::remove_file(o);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_weights_files_exit_3_naming_the_file() {
    let dir = scratch("weights");
    let cube = cube(&dir);
    let c = cube.to_str().unwrap();
    let ones = |n: usize| "1\n".repeat(n);
    let cases: Vec<(&str, String, &[&str])> = vec![
        ("short.txt", ones(47), &["47", "48"]),
        ("long.txt", ones(49), &["49", "48"]),
        ("empty.txt", String::new(), &["0", "48"]),
        ("negative.txt", format!("{}-1\n", ones(47)), &["-1", ":48"]),
        ("nan.txt", format!("nan\n{}", ones(47)), &["NaN", ":1"]),
        ("inf.txt", format!("{}inf\n", ones(47)), &["inf"]),
        (
            "word.txt",
            format!("{}heavy\n", ones(47)),
            &["heavy", ":48"],
        ),
    ];
    for (name, text, needles) in &cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let mut needles = needles.to_vec();
        needles.push(name);
        let r = vsamesh(&[
            "partition",
            c,
            "-k",
            "6",
            "--weights",
            path.to_str().unwrap(),
        ]);
        assert_fails(&r, 3, &needles, name);
    }
    let missing = dir.join("missing.txt");
    let r = vsamesh(&[
        "partition",
        c,
        "-k",
        "6",
        "--weights",
        missing.to_str().unwrap(),
    ]);
    assert_fails(&r, 3, &["missing.txt"], "missing weights file");
    // comments and blank lines are fine, zeros too
    let ok = dir.join("ok.txt");
    std::fs::write(&ok, format!("# weights\n\n0\n{}", ones(47))).unwrap();
    let r = vsamesh(&["partition", c, "-k", "6", "--weights", ok.to_str().unwrap()]);
    assert!(r.status.success(), "{}", stderr(&r));
    let _ = std::fs::remove_dir_all(&dir);
}

/// How to run the binary so that it cannot write into a read-only folder: as this process
/// when it is not root, else as user `nobody` through `setpriv` (root ignores permissions);
/// `None` when neither works.
fn unprivileged() -> Option<Vec<String>> {
    use std::os::unix::fs::PermissionsExt;
    let bin = env!("CARGO_BIN_EXE_vsamesh").to_owned();
    let probe =
        std::env::temp_dir().join(format!("vsamesh-cli-robust-probe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&probe);
    std::fs::create_dir_all(&probe).unwrap();
    let mode = |m| std::fs::Permissions::from_mode(m);
    std::fs::set_permissions(&probe, mode(0o555)).unwrap();
    let root = std::fs::write(probe.join("x"), "x").is_ok();
    std::fs::set_permissions(&probe, mode(0o755)).unwrap();
    let _ = std::fs::remove_dir_all(&probe);
    if !root {
        return Some(vec![bin]);
    }
    let setpriv = ["--reuid=65534", "--regid=65534", "--clear-groups"];
    let works = Command::new("setpriv")
        .args(setpriv)
        .arg(&bin)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    works.then(|| {
        let mut v = vec!["setpriv".to_owned()];
        v.extend(setpriv.iter().map(|s| (*s).to_owned()));
        v.push(bin);
        v
    })
}

#[test]
fn unwritable_outputs_exit_4_and_leave_nothing() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("unwritable");
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    let cube = cube(&dir);
    let c = cube.to_str().unwrap();
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let ro = dir.join("read-only");
    std::fs::create_dir_all(&ro).unwrap();
    std::fs::write(ro.join("existing.obj"), "old").unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let direct = vec![env!("CARGO_BIN_EXE_vsamesh").to_owned()];
    let mut targets = vec![
        // parent is a regular file: no one can create anything below it
        (direct.clone(), blocker.join("out.obj"), blocker.clone()),
        // parent does not exist
        (direct, dir.join("no/such/dir/out.obj"), dir.clone()),
    ];
    match unprivileged() {
        Some(cmd) => {
            targets.push((cmd.clone(), ro.join("out.obj"), ro.clone()));
            // an existing output is replaced atomically or not at all
            targets.push((cmd, ro.join("existing.obj"), ro.clone()));
        }
        None => eprintln!("note: cannot run unprivileged; skipped the read-only folder cases"),
    }
    for (cmd, out, watch) in &targets {
        let before = if watch.is_dir() {
            listing(watch)
        } else {
            Vec::new()
        };
        let existing = std::fs::read(out).ok();
        let o = out.to_str().unwrap();
        for args in [
            vec!["approximate", c, "-k", "6", "-o", o],
            vec!["approximate", c, "-k", "6", "-o", o, "--json"],
            vec!["partition", c, "-k", "6", "-o", &o.replace(".obj", ".ply")],
            vec![
                "partition",
                c,
                "-k",
                "6",
                "--labels",
                &o.replace(".obj", ".txt"),
            ],
        ] {
            let r = Command::new(&cmd[0])
                .args(&cmd[1..])
                .args(&args)
                .output()
                .unwrap();
            let name = out.file_stem().unwrap().to_str().unwrap();
            assert_fails(&r, 4, &[name], &format!("{cmd:?} {args:?}"));
            assert_eq!(
                std::fs::read(out).ok(),
                existing,
                "{args:?}: output touched"
            );
            if watch.is_dir() {
                assert_eq!(listing(watch), before, "{args:?}: something left behind");
            }
        }
    }
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unsupported_output_format_is_a_usage_error_before_any_work() {
    let dir = scratch("format");
    let cube = cube(&dir);
    let c = cube.to_str().unwrap();
    for ext in ["stl", "xyz", ""] {
        let out = dir.join(format!("out.{ext}"));
        let r = vsamesh(&["approximate", c, "-k", "6", "-o", out.to_str().unwrap()]);
        assert_fails(&r, 2, &["out."], ext);
        assert!(!out.exists());
    }
    assert_eq!(listing(&dir), ["cube.obj"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_successful_run_leaves_only_its_outputs() {
    let dir = scratch("success");
    let cube = cube(&dir);
    let out = dir.join("out.ply");
    let labels = dir.join("labels.txt");
    let r = vsamesh(&[
        "approximate",
        cube.to_str().unwrap(),
        "-k",
        "6",
        "-o",
        out.to_str().unwrap(),
        "--labels",
        labels.to_str().unwrap(),
        "--json",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(listing(&dir), ["cube.obj", "labels.txt", "out.ply"]);
    let text = std::fs::read_to_string(&labels).unwrap();
    assert_eq!(text.lines().count(), 48);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A small messy OBJ: a cube whose first face is duplicated (reversed) and second flipped,
/// plus a face repeating a vertex and a duplicate vertex position used by a fin on edge 0–1.
fn messy_cube(dir: &Path) -> (PathBuf, usize) {
    let m = vsamesh::shapes::cube(1);
    let mut t: Vec<[u32; 3]> = m.triangles().to_vec();
    let mut p = m.positions().to_vec();
    t[1].swap(1, 2); // flipped
    let dup = [t[0][0], t[0][2], t[0][1]];
    t.push(dup); // duplicate (reversed) of face 0: label of face 0
    t.push([2, 2, 3]); // degenerate: label -1
    p.push(p[0]); // duplicate position of vertex 0 (welded)
    p.push([0.5, -1.0, 0.5]);
    t.push([8, 1, 9]); // fin on edge 0-1 through the duplicate vertex: non-manifold edge
    let mut s = String::new();
    for q in &p {
        s.push_str(&format!("v {} {} {}\n", q[0], q[1], q[2]));
    }
    for f in &t {
        s.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    let path = dir.join("messy.obj");
    std::fs::write(&path, s).unwrap();
    (path, t.len())
}

#[test]
fn repair_is_reported_and_labels_map_back_to_input_faces() {
    let dir = scratch("repair");
    let (messy, faces) = messy_cube(&dir);
    let m = messy.to_str().unwrap();
    let r = vsamesh(&["info", m, "--json"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let info: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let rep = &info["repair"];
    assert_eq!(rep["welded_vertices"], 1, "{rep}");
    assert_eq!(rep["degenerate_faces"], 1, "{rep}");
    assert_eq!(rep["duplicate_faces"], 1, "{rep}");
    assert!(rep["flipped_faces"].as_u64().unwrap() >= 1, "{rep}");
    assert_eq!(rep["nonmanifold_edges_cut"], 1, "{rep}");
    assert_eq!(rep["faces_dropped"], 2, "{rep}");
    assert_eq!(info["after_repair"]["manifold"], true);
    assert_eq!(info["after_repair"]["consistently_oriented"], true);
    // the text summary names the repairs too
    let r = vsamesh(&["info", m]);
    let text = String::from_utf8_lossy(&r.stdout).into_owned();
    assert!(
        text.contains("repair on load") && text.contains("welded 1 vertex"),
        "{text}"
    );

    let labels = dir.join("labels.txt");
    let r = vsamesh(&[
        "partition",
        m,
        "-k",
        "7",
        "--labels",
        labels.to_str().unwrap(),
        "--json",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let j: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(j["input_faces"], faces);
    assert_eq!(j["faces"], faces - 2);
    assert_eq!(j["repair"]["faces_dropped"], 2);
    let l: Vec<i64> = std::fs::read_to_string(&labels)
        .unwrap()
        .lines()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(l.len(), faces, "one label per input face");
    assert_eq!(l[12], l[0], "a dropped duplicate gets its twin's label");
    assert_eq!(l[13], -1, "a dropped degenerate face gets -1");
    assert!(l.iter().enumerate().all(|(f, &x)| f == 13 || x >= 0));

    // with repair off the non-manifold mesh is still partitioned, or refused with exit 3
    let r = vsamesh(&["partition", m, "-k", "7", "--no-repair", "--json"]);
    assert!(
        r.status.success() || r.status.code() == Some(3),
        "{:?} {}",
        r.status,
        stderr(&r)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Stdout closed by its reader before the data is written (`vsamesh info M --json | head -c
/// 0`) is not a bug: the command ends quietly with 141, as a Unix tool ended by SIGPIPE, where
/// `print!`'s panic used to be reported as an internal error (exit 1).
#[test]
fn a_closed_stdout_ends_quietly() {
    for args in [
        vec!["info", "--json"],
        vec!["eval", "--json"],
        vec!["partition", "-k", "6", "--json"],
    ] {
        let mesh = support::data("fandisk.obj");
        let mut all: Vec<&str> = args.clone();
        all.insert(1, &mesh);
        if args[0] == "eval" {
            all.insert(2, &mesh);
        }
        let mut child = Command::new(support::EXE)
            .args(&all)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // the reader goes before anything is written: the first write fails
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(141), "{all:?}: {err}");
        assert!(err.is_empty(), "{all:?}: {err}");
    }
}
