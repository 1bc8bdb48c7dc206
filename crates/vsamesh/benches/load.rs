//! Load and repair throughput, per file: the file read, the parse (`read_mesh_bytes` on the
//! bytes in memory) and the repair, each as wall time and CPU time (all threads of the
//! process), with MB/s of the file size.
//!
//! A bench program, not criterion: the point is wall time against CPU time of whole loads on
//! a machine shared with other builds, so it prints the best and the median of `--runs` runs
//! of each stage.
//!
//! ```text
//! cargo bench -p vsamesh --bench load -- [--runs N] [--threads T] FILE...
//! ```
//!
//! Without files: the dragon's ASCII PLY of the shared test set (`../shared/meshes`, or
//! `VSAMESH_MESHES`). CPU time is read from `/proc/self/task/*/schedstat` (Linux); elsewhere
//! it prints as 0.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::time::Instant;
use vsamesh::mesh::io::{read_mesh, read_mesh_bytes, Format};
use vsamesh::mesh::repair::{repair, RepairOptions};

/// CPU time of every thread of the process so far, seconds.
fn cpu_s() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return 0.0;
    };
    let mut ns: u64 = 0;
    for t in tasks.flatten() {
        if let Ok(s) = std::fs::read_to_string(t.path().join("schedstat")) {
            ns += s
                .split_whitespace()
                .next()
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or(0);
        }
    }
    ns as f64 * 1e-9
}

/// Wall and CPU seconds of `f`.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (c, t) = (cpu_s(), Instant::now());
    let out = f();
    (out, t.elapsed().as_secs_f64(), cpu_s() - c)
}

#[derive(Default)]
struct Samples(Vec<(f64, f64)>);

impl Samples {
    fn row(&self, what: &str, mb: f64) -> String {
        let mut wall: Vec<f64> = self.0.iter().map(|s| s.0).collect();
        let mut cpu: Vec<f64> = self.0.iter().map(|s| s.1).collect();
        wall.sort_by(f64::total_cmp);
        cpu.sort_by(f64::total_cmp);
        let (wb, wm) = (wall[0], wall[wall.len() / 2]);
        let (cb, cm) = (cpu[0], cpu[cpu.len() / 2]);
        format!(
            "  {what:<7} wall best {:7.1} ms ({:6.0} MB/s) median {:7.1} ms ({:6.0} MB/s) | \
             cpu best {:7.1} ms median {:7.1} ms ({:6.0} MB/s)",
            wb * 1e3,
            mb / wb,
            wm * 1e3,
            mb / wm,
            cb * 1e3,
            cm * 1e3,
            mb / cm
        )
    }
}

fn bench(path: &Path, runs: usize) {
    let size = std::fs::metadata(path).unwrap().len();
    let mb = size as f64 / 1e6;
    let name = path.display().to_string();
    let [mut read, mut parse, mut load, mut fix] = <[Samples; 4]>::default();
    for _ in 0..runs {
        let (bytes, w, c) = timed(|| std::fs::read(path).unwrap());
        read.0.push((w, c));
        let (_, w, c) = timed(|| read_mesh_bytes(&bytes, Format::from_path(path), &name).unwrap());
        parse.0.push((w, c));
        drop(bytes);
        let (loaded, w, c) = timed(|| read_mesh(path).unwrap());
        load.0.push((w, c));
        let (_, w, c) = timed(|| repair(&loaded.mesh, &RepairOptions::default()).unwrap());
        fix.0.push((w, c));
    }
    println!("{name}: {mb:.1} MB, {runs} runs");
    println!("{}", read.row("read", mb));
    println!("{}", parse.row("parse", mb));
    println!("{}", load.row("load", mb));
    println!("{}", fix.row("repair", mb));
}

fn main() {
    let mut runs = 5;
    let mut threads = 0;
    let mut files = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => runs = args.next().and_then(|v| v.parse().ok()).unwrap_or(runs),
            "--threads" => threads = args.next().and_then(|v| v.parse().ok()).unwrap_or(0),
            "--bench" => {}
            _ => files.push(PathBuf::from(a)),
        }
    }
    if files.is_empty() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        let shared = std::env::var_os("VSAMESH_MESHES")
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join("../shared/meshes"));
        files.push(shared.join("stanford-dragon.ply"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    println!("{} threads", pool.current_num_threads());
    pool.install(|| {
        for f in &files {
            bench(f, runs.max(1));
        }
    });
}
