//! One mesh of a batch, in a worker process that can be killed: the parent side (spawn the
//! worker — this same program, `batch --worker TASK` — wait with a time limit, classify how it
//! ended) and the worker side (apply the memory limit, run `approximate`, print the row).

use super::table::Row;
use crate::args::BatchArgs;
use crate::commands::approximate::approximate;
use crate::CliError;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::ffi::OsString;
use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use vsamesh::eval::{hausdorff, DistanceOptions};
use vsamesh::mesh::io::{read_mesh, write_mesh, WriteOptions};
use vsamesh::mesh::PolyMesh;

/// What one worker process does.
#[derive(Debug, Serialize, Deserialize)]
pub struct Task {
    /// Input mesh (absolute).
    pub input: PathBuf,
    /// Output mesh.
    pub output: PathBuf,
    /// Labels file to write, if asked.
    pub labels: Option<PathBuf>,
    /// Partition PLY to write, if asked.
    pub partition: Option<PathBuf>,
    /// Address-space limit of the worker, MiB.
    pub max_memory_mb: Option<f64>,
}

/// How the worker processes are started and limited.
pub struct Launcher {
    /// This program.
    pub exe: PathBuf,
    /// Its arguments before the task (the batch's own command line up to `batch`, then `-q`).
    pub head: Vec<OsString>,
    /// Its arguments after the task (the rest of the batch's command line).
    pub tail: Vec<OsString>,
    /// Time limit per mesh.
    pub timeout: Option<Duration>,
    /// Attempts after a kill from outside.
    pub retries: u32,
}

/// Peak resident memory of a process (Linux `VmHWM`), MiB.
fn peak_rss_mb(pid: Option<u32>) -> Option<f64> {
    let path = match pid {
        Some(pid) => format!("/proc/{pid}/status"),
        None => "/proc/self/status".to_string(),
    };
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn signal_name(n: i32) -> String {
    match n {
        4 => "SIGILL".into(),
        6 => "SIGABRT".into(),
        7 => "SIGBUS".into(),
        9 => "SIGKILL".into(),
        11 => "SIGSEGV".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

#[cfg(unix)]
fn killed_by(status: std::process::ExitStatus) -> Option<i32> {
    use std::os::unix::process::ExitStatusExt;
    status.signal()
}

#[cfg(not(unix))]
fn killed_by(_: std::process::ExitStatus) -> Option<i32> {
    None
}

/// The last 600 characters of `text`, on one line.
fn tail(text: &str) -> String {
    let t = text.trim();
    let t = match t.char_indices().rev().nth(600) {
        Some((i, _)) => format!("...{}", &t[i..]),
        None => t.to_string(),
    };
    t.lines().collect::<Vec<_>>().join(" | ")
}

impl Launcher {
    /// Runs `task` in a worker process (again, at most `retries` more times, when the process
    /// is killed from outside); returns the row's columns known there.
    pub fn execute(&self, task: &Task) -> Row {
        let mut attempt = 0;
        loop {
            let (row, again) = self.attempt(task);
            if !again || attempt >= self.retries {
                return row;
            }
            attempt += 1;
        }
    }

    fn attempt(&self, task: &Task) -> (Row, bool) {
        let fail = |status: &str, message: String| {
            let mut row = Row::new();
            row.insert("status".into(), json!(status));
            row.insert("message".into(), json!(message));
            row
        };
        let spec = match serde_json::to_string(task) {
            Ok(s) => s,
            Err(e) => {
                return (
                    fail("crashed", format!("cannot encode the task: {e}")),
                    false,
                )
            }
        };
        let start = Instant::now();
        let mut command = Command::new(&self.exe);
        if task.max_memory_mb.is_some() && std::env::var_os("MALLOC_ARENA_MAX").is_none() {
            // glibc reserves 64 MiB of address space per thread arena: with one arena the
            // address-space limit tracks the heap
            command.env("MALLOC_ARENA_MAX", "1");
        }
        let spawned = command
            .args(&self.head)
            .arg("--worker")
            .arg(spec)
            .args(&self.tail)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn();
        let mut child = match spawned {
            Ok(c) => c,
            Err(e) => {
                return (
                    fail("crashed", format!("cannot start a worker process: {e}")),
                    true,
                )
            }
        };
        let (mut stdout, mut stderr) = (child.stdout.take(), child.stderr.take());
        let (mut out, mut err) = (String::new(), String::new());
        let mut peak = None;
        let mut timed_out = false;
        let status = std::thread::scope(|s| {
            // the pipes are drained while the worker runs, so it never blocks on a full one
            s.spawn(|| stdout.as_mut().map(|p| p.read_to_string(&mut out)));
            s.spawn(|| stderr.as_mut().map(|p| p.read_to_string(&mut err)));
            let mut pause = Duration::from_millis(1);
            loop {
                match child.try_wait() {
                    Ok(Some(status)) => return Some(status),
                    Ok(None) => {}
                    Err(_) => return None,
                }
                peak = peak_rss_mb(Some(child.id())).or(peak);
                if self.timeout.is_some_and(|t| start.elapsed() >= t) {
                    timed_out = true;
                    let _ = child.kill();
                    return child.wait().ok();
                }
                std::thread::sleep(pause);
                pause = (pause * 2).min(Duration::from_millis(20));
            }
        });
        let total_s = start.elapsed().as_secs_f64();
        if timed_out {
            let limit = self.timeout.map_or(0.0, |t| t.as_secs_f64());
            let mut row = fail(
                "timeout",
                format!("no result within the time limit of {limit} s (worker killed)"),
            );
            row.insert("total_s".into(), json!(total_s));
            row.insert("peak_memory_mb".into(), json!(peak));
            return (row, false);
        }
        if let Some(status) = status.filter(|s| s.success()) {
            let _ = status;
            if let Some(Ok(Value::Object(mut row))) =
                out.lines().last().map(serde_json::from_str::<Value>)
            {
                row.insert("total_s".into(), json!(total_s));
                if row.get("peak_memory_mb").is_none_or(Value::is_null) {
                    row.insert("peak_memory_mb".into(), json!(peak));
                }
                return (row, false);
            }
        }
        // an allocation, or a thread's stack, refused under the address-space limit
        let out_of_memory = err.contains("memory allocation of")
            || (task.max_memory_mb.is_some() && err.contains("failed to spawn thread"));
        let mut what = match status.map(|s| (killed_by(s), s.code())) {
            Some((Some(sig), _)) => format!("worker killed by {}", signal_name(sig)),
            Some((None, Some(code))) => format!("worker exited with code {code} and no result"),
            _ => "worker lost".to_string(),
        };
        if out_of_memory {
            match task.max_memory_mb {
                Some(mb) => what.push_str(&format!(": out of memory (--max-memory {mb} MiB)")),
                None => what.push_str(": out of memory"),
            }
        }
        let detail = tail(&err);
        if !detail.is_empty() {
            what.push_str(&format!("; stderr: {detail}"));
        }
        let killed = status.is_some_and(|s| killed_by(s).is_some());
        let mut row = fail("crashed", what);
        row.insert("total_s".into(), json!(total_s));
        row.insert("peak_memory_mb".into(), json!(peak));
        (row, killed && !out_of_memory)
    }
}

/// Ends this process soon after its parent dies: killing a batch leaves no orphan computing.
#[cfg(unix)]
fn watch_parent() {
    let parent = std::os::unix::process::parent_id();
    std::thread::spawn(move || loop {
        std::thread::sleep(Duration::from_millis(500));
        if std::os::unix::process::parent_id() != parent {
            std::process::exit(70);
        }
    });
}

#[cfg(not(unix))]
fn watch_parent() {}

#[cfg(unix)]
fn limit_memory(mib: f64) -> Result<(), CliError> {
    let bytes = (mib * 1024.0 * 1024.0) as u64;
    rlimit::setrlimit(rlimit::Resource::AS, bytes, bytes)
        .map_err(|e| CliError::Usage(format!("--max-memory {mib}: cannot set the limit: {e}")))
}

#[cfg(not(unix))]
fn limit_memory(_: f64) -> Result<(), CliError> {
    Err(CliError::Usage(
        "--max-memory needs a POSIX system (setrlimit)".into(),
    ))
}

/// `value[key]` for each of `keys` (`null` when absent).
fn pick<'a>(value: &'a Value, keys: &[&str]) -> &'a Value {
    keys.iter()
        .fold(value, |v, k| v.get(*k).unwrap_or(&Value::Null))
}

fn sum(a: &Value, b: &Value) -> Value {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => json!(x + y),
        _ => Value::Null,
    }
}

const REPAIR_COUNTS: [&str; 9] = [
    "welded_vertices",
    "degenerate_faces",
    "duplicate_faces",
    "flipped_faces",
    "non_orientable_components",
    "nonmanifold_edges_cut",
    "nonmanifold_vertices_split",
    "vertices_added",
    "unreferenced_vertices",
];

fn process(a: &BatchArgs, task: &Task) -> Result<Row, (&'static str, String)> {
    let mut ap = a.approximate.clone();
    ap.partition.mesh = task.input.clone();
    ap.output = task.output.clone();
    ap.partition.labels = task.labels.clone();
    ap.partition.json = true;
    let limited = task.max_memory_mb.is_some();
    let done = approximate(&ap, true, false).map_err(|e| match e {
        // refused memory is the limit's doing, not the mesh's fault
        CliError::Input(m) | CliError::Output(m)
            if limited
                && (m.to_lowercase().contains("out of memory")
                    || m.to_lowercase().contains("cannot allocate memory")) =>
        {
            ("crashed", format!("out of memory (--max-memory): {m}"))
        }
        CliError::Input(m) => ("input_error", m),
        CliError::Usage(m) | CliError::Meshing(m) => ("meshing_failed", m),
        CliError::Output(m) => ("crashed", format!("cannot write the outputs: {m}")),
    })?;
    let j = done.json.unwrap_or(Value::Null);
    let mut row = Row::new();
    for (col, keys) in [
        ("input_vertices", &["input_vertices"][..]),
        ("input_faces", &["input_faces"]),
        ("faces", &["faces"]),
        ("k", &["proxies"]),
        ("k_raised_from", &["k_raised_from"]),
        ("error", &["error"]),
        ("seeding_error", &["seeding_error"]),
        ("iterations", &["iterations"]),
        ("output_vertices", &["output", "vertices"]),
        ("output_faces", &["output", "faces"]),
        ("output_triangles", &["output", "triangles"]),
        ("valid", &["output", "valid"]),
        ("closed", &["output", "closed"]),
        ("manifold", &["output", "manifold"]),
        ("meshing_s", &["timings", "meshing_s"]),
    ] {
        row.insert(col.into(), pick(&j, keys).clone());
    }
    for name in REPAIR_COUNTS {
        row.insert(
            format!("repair_{name}"),
            pick(&j, &["repair", name]).clone(),
        );
    }
    let t = |k: &str| pick(&j, &["timings", k]);
    row.insert("load_s".into(), sum(t("load_s"), t("repair_s")));
    row.insert("partition_s".into(), sum(t("seeding_s"), t("iterations_s")));
    let mesh = &done.input.repaired.mesh;
    if let Some(path) = &task.partition {
        let poly = PolyMesh::from_triangles(
            mesh.positions().to_vec(),
            mesh.triangles(),
            Some(done.partition.labels.clone()),
        );
        write_mesh(path, &poly, &WriteOptions::default())
            .map_err(|e| ("crashed", format!("cannot write the outputs: {e}")))?;
    }
    if a.hausdorff {
        let t0 = Instant::now();
        let out = read_mesh(&task.output).map_err(|e| ("crashed", format!("hausdorff: {e}")))?;
        let mut options = DistanceOptions::default();
        options.samples = a.hausdorff_samples;
        options.seed = 0;
        let d = hausdorff(mesh, &out.mesh, &options)
            .map_err(|e| ("crashed", format!("hausdorff: {e}")))?;
        row.insert("hausdorff".into(), json!(d.hausdorff));
        row.insert("hausdorff_relative".into(), json!(d.hausdorff_relative));
        row.insert("hausdorff_s".into(), json!(t0.elapsed().as_secs_f64()));
    }
    Ok(row)
}

/// What the row of a mesh that loaded but failed later can still say: its counts and repair
/// report (the mesh is loaded again: failures are rare, and `approximate` keeps its input).
fn input_counts(a: &BatchArgs, task: &Task, row: &mut Row) {
    let Ok(input) = crate::input::load(&task.input, &a.approximate.partition.repair) else {
        return;
    };
    let r = &input.repaired.report;
    for (name, value) in [
        ("input_vertices", input.input_vertices),
        ("input_faces", input.input_faces),
        ("faces", input.repaired.mesh.num_faces()),
        ("repair_welded_vertices", r.welded_vertices),
        ("repair_degenerate_faces", r.degenerate_faces),
        ("repair_duplicate_faces", r.duplicate_faces),
        ("repair_flipped_faces", r.flipped_faces),
        (
            "repair_non_orientable_components",
            r.non_orientable_components,
        ),
        ("repair_nonmanifold_edges_cut", r.nonmanifold_edges_cut),
        (
            "repair_nonmanifold_vertices_split",
            r.nonmanifold_vertices_split,
        ),
        ("repair_vertices_added", r.vertices_added),
        ("repair_unreferenced_vertices", r.unreferenced_vertices),
    ] {
        row.insert(name.into(), json!(value));
    }
    row.insert("load_s".into(), json!(input.load_s + input.repair_s));
}

/// The worker side: processes the task and prints its row (one JSON line) on stdout. A
/// failure of the mesh is a row; only a crash ends the process without one.
pub fn run_worker(a: &BatchArgs, task: &str) -> Result<(), CliError> {
    watch_parent();
    let task: Task = serde_json::from_str(task)
        .map_err(|e| CliError::Usage(format!("--worker: not a task: {e}")))?;
    if let Some(mb) = task.max_memory_mb {
        limit_memory(mb)?;
    }
    let mut row = match process(a, &task) {
        Ok(mut row) => {
            row.insert("status".into(), json!("ok"));
            row
        }
        Err((status, message)) => {
            let mut row = Row::new();
            if status == "meshing_failed" {
                input_counts(a, &task, &mut row);
            }
            row.insert("status".into(), json!(status));
            row.insert("message".into(), json!(message));
            row
        }
    };
    row.insert("peak_memory_mb".into(), json!(peak_rss_mb(None)));
    println!("{}", Value::Object(row));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_round_trip() {
        let t = Task {
            input: "/a b/c.obj".into(),
            output: "/o/c.ply".into(),
            labels: None,
            partition: Some("/o/c.partition.ply".into()),
            max_memory_mb: Some(512.0),
        };
        let back: Task = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert_eq!(back.partition, t.partition);
        assert_eq!(tail(&"x".repeat(700)).len(), 604);
        assert_eq!(pick(&json!({"a": {"b": 2}}), &["a", "b"]), &json!(2));
        assert_eq!(pick(&json!({"a": 1}), &["a", "b"]), &Value::Null);
    }
}
