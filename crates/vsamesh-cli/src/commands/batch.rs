//! `vsamesh batch`: approximate many meshes into a folder, in parallel worker processes, with
//! a results table — resumable.
//!
//! Each mesh runs in its own worker process (this program, `batch --worker TASK`, with the
//! batch's command line: the same options, parsed the same way, through the same code as
//! `approximate`), so a mesh that crashes, exhausts `--max-memory` or outlives `--timeout`
//! fails its own row only. A bounded pool of `--jobs` threads drives the processes; the main
//! thread appends each finished row to `OUT_DIR/journal.jsonl` (fsync'd) and rewrites
//! `OUT_DIR/results.csv` from it atomically (at most every couple of seconds while running,
//! and at the end). `--resume` skips the meshes the journal has a row for (same absolute path,
//! same options), so a run killed at any moment ends, once resumed, with the table of an
//! uninterrupted run (timings and memory aside): rows are sorted by input path, whatever the
//! number of jobs or the order the meshes finish in. The Parquet table is written by the
//! Python `vsamesh.batch`, which shares these files and columns.

mod inputs;
mod table;
mod worker;

use crate::args::{BatchArgs, FormatArg};
use crate::options::{check_partition_options, meshing_options};
use crate::CliError;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use inputs::{absolute, expand, Item};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::ffi::OsString;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use table::{empty_row, write_csv, Journal, Row, CSV_TABLE};
use worker::{Launcher, Task};

/// Row statuses.
const STATUSES: [&str; 5] = ["ok", "input_error", "meshing_failed", "timeout", "crashed"];

fn check(a: &BatchArgs) -> Result<(), CliError> {
    let o = &a.approximate.partition;
    if o.labels.is_some() {
        return Err(CliError::Usage(
            "batch: --labels names one file; use --write-labels for one per mesh".into(),
        ));
    }
    if o.weights.is_some() {
        return Err(CliError::Usage(
            "batch: --weights is per mesh and not supported here".into(),
        ));
    }
    if a.jobs == Some(0) {
        return Err(CliError::Usage("--jobs must be at least 1".into()));
    }
    for (name, v) in [("--timeout", a.timeout), ("--max-memory", a.max_memory)] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return Err(CliError::Usage(format!(
                    "{name} {v} is invalid: expected a finite number > 0"
                )));
            }
        }
    }
    if a.hausdorff_samples == 0 {
        return Err(CliError::Usage(
            "--hausdorff-samples must be at least 1".into(),
        ));
    }
    check_partition_options(o)?;
    meshing_options(&a.approximate)?;
    Ok(())
}

/// A stable 64-bit FNV-1a digest of what decides the outputs: the options (not the paths,
/// threads or limits) and the program's version.
fn options_hash(a: &BatchArgs) -> String {
    let mut ap = a.approximate.clone();
    ap.partition.mesh = Default::default();
    ap.output = Default::default();
    ap.partition.threads = None;
    ap.partition.json = false;
    let text = format!(
        "{} {ap:?} {:?} {} {} {} {}",
        env!("CARGO_PKG_VERSION"),
        a.format,
        a.write_labels,
        a.write_partition,
        a.hausdorff,
        a.hausdorff_samples
    );
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The worker processes' command line: this program's own, with `-q` (unless there) and
/// `--worker TASK` put right after the `batch` subcommand (before any `--`).
fn launcher(a: &BatchArgs, quiet: bool) -> Result<Launcher, CliError> {
    let exe = std::env::current_exe()
        .map_err(|e| CliError::Output(format!("cannot find this program: {e}")))?;
    let args: Vec<OsString> = std::env::args_os().skip(1).collect();
    let at = args
        .iter()
        .position(|s| s == "batch")
        .map_or(args.len(), |i| i + 1);
    let mut head = args[..at].to_vec();
    if !quiet {
        head.push("-q".into());
    }
    Ok(Launcher {
        exe,
        head,
        tail: args[at..].to_vec(),
        timeout: a.timeout.map(Duration::from_secs_f64),
        retries: a.retries,
    })
}

fn bar(quiet: bool, len: u64, done: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    if let Ok(style) = ProgressStyle::with_template(
        "[{bar:30}] {pos}/{len} meshes, {msg}, {rate}, {elapsed} (ETA {eta})",
    ) {
        let rate = |s: &ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{:.1} meshes/min", 60.0 * s.per_sec());
        };
        bar.set_style(style.with_key("rate", rate).progress_chars("=> "));
    }
    bar.set_position(done);
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// Runs `batch` (or, with the hidden `--worker`, one mesh of it).
pub fn run(a: &BatchArgs, quiet: bool) -> Result<(), CliError> {
    if let Some(task) = &a.worker {
        return worker::run_worker(a, task);
    }
    let t0 = Instant::now();
    check(a)?;
    let out_dir = &a.approximate.output;
    std::fs::create_dir_all(out_dir)
        .map_err(|e| CliError::Output(format!("{}: {e}", out_dir.display())))?;
    let ext = match a.format {
        FormatArg::Ply => "ply",
        FormatArg::Obj => "obj",
        FormatArg::Off => "off",
    };
    let mut inputs = vec![a.approximate.partition.mesh.clone()];
    inputs.extend(a.more.iter().cloned());
    let items = expand(&inputs, out_dir, ext)?;
    let hash = options_hash(a);
    let mut journal = Journal::open(out_dir, a.resume)?;
    let out_abs = absolute(out_dir);
    let key = |it: &Item| it.key.display().to_string();
    let finished = |j: &Journal, it: &Item| j.finished(&key(it), &hash).is_some();
    let todo: Vec<usize> = (0..items.len())
        .filter(|&i| !finished(&journal, &items[i]))
        .collect();
    let resumed = items.len() - todo.len();
    let failed_before = items
        .iter()
        .filter_map(|it| journal.finished(&key(it), &hash))
        .filter(|r| r.get("status") != Some(&json!("ok")))
        .count();
    let tasks: Vec<Task> = todo
        .iter()
        .map(|&i| {
            let it = &items[i];
            let dest = out_abs.join(&it.output);
            if let Some(parent) = dest.parent() {
                std::fs::create_dir_all(parent)
                    .map_err(|e| CliError::Output(format!("{}: {e}", parent.display())))?;
            }
            Ok(Task {
                input: it.key.clone(),
                output: dest,
                labels: a
                    .write_labels
                    .then(|| out_abs.join(it.sibling(".labels.txt"))),
                partition: a
                    .write_partition
                    .then(|| out_abs.join(it.sibling(".partition.ply"))),
                max_memory_mb: a.max_memory,
            })
        })
        .collect::<Result<_, CliError>>()?;
    let csv = out_dir.join(CSV_TABLE);
    let table = |j: &Journal| -> Vec<Row> {
        items
            .iter()
            .filter_map(|it| j.finished(&key(it), &hash).cloned())
            .collect()
    };
    write_csv(&csv, &table(&journal))?;

    let launch = launcher(a, quiet)?;
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .min(tasks.len().max(1));
    let progress = bar(quiet, items.len() as u64, resumed as u64);
    let mut failed = failed_before;
    progress.set_message(format!("{failed} failed"));
    let next = AtomicUsize::new(0);
    let result = std::thread::scope(|s| -> Result<(), CliError> {
        let (tx, rx) = mpsc::channel::<(usize, Row)>();
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, tasks, launch) = (&next, &tasks, &launch);
            s.spawn(move || loop {
                let t = next.fetch_add(1, Ordering::Relaxed);
                let Some(task) = tasks.get(t) else { break };
                if tx.send((t, launch.execute(task))).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        let (mut last, mut cost) = (Instant::now(), Duration::ZERO);
        for (t, worker_row) in rx {
            let it = &items[todo[t]];
            let mut row = empty_row(&it.path);
            for (c, v) in worker_row {
                if row.contains_key(&c) && c != "path" {
                    row.insert(c, v);
                }
            }
            if row.get("status") == Some(&json!("ok")) {
                row.insert("output".into(), json!(it.output));
                if a.write_labels {
                    row.insert("labels".into(), json!(it.sibling(".labels.txt")));
                }
                if a.write_partition {
                    row.insert("partition".into(), json!(it.sibling(".partition.ply")));
                }
            } else {
                failed += 1;
                progress.set_message(format!("{failed} failed"));
            }
            journal
                .append(&key(it), &hash, row)
                .map_err(|e| CliError::Output(format!("{}: {e}", table::JOURNAL)))?;
            progress.inc(1);
            // the partial table: rewritten at most every couple of seconds, and never taking
            // more than a tenth of the time
            if last.elapsed() > (cost * 10).max(Duration::from_secs(2)) {
                let t = Instant::now();
                write_csv(&csv, &table(&journal))?;
                (last, cost) = (Instant::now(), t.elapsed());
            }
        }
        Ok(())
    });
    progress.finish_and_clear();
    let rows = table(&journal);
    write_csv(&csv, &rows)?;
    result?;
    summary(a, quiet, &rows, tasks.len(), resumed, &csv, t0);
    Ok(())
}

fn summary(
    a: &BatchArgs,
    quiet: bool,
    rows: &[Row],
    ran: usize,
    resumed: usize,
    csv: &Path,
    t0: Instant,
) {
    let mut counts: BTreeMap<&str, usize> = STATUSES.iter().map(|s| (*s, 0)).collect();
    for r in rows {
        if let Some(Value::String(s)) = r.get("status") {
            if let Some(n) = counts.get_mut(s.as_str()) {
                *n += 1;
            }
        }
    }
    let elapsed = t0.elapsed().as_secs_f64();
    if a.approximate.partition.json {
        println!(
            "{}",
            json!({
                "meshes": rows.len(), "counts": counts, "ran": ran, "resumed": resumed,
                "table": csv.display().to_string(), "elapsed_s": elapsed,
            })
        );
    } else if !quiet {
        let parts: Vec<String> = STATUSES
            .iter()
            .filter(|s| counts[*s] > 0 || **s == "ok")
            .map(|s| format!("{} {s}", counts[s]))
            .collect();
        eprintln!(
            "{} meshes: {} ({ran} run, {resumed} resumed) in {elapsed:.1} s; table {}",
            rows.len(),
            parts.join(", "),
            csv.display()
        );
    }
}
