//! Long computations that Ctrl-C interrupts and that report progress to Python.
//!
//! Python runs signal handlers on the main thread only, and only when that thread runs Python
//! code; a computation on the calling thread with the GIL released would hold a Ctrl-C back
//! until it returns. So the computation runs on a worker thread (inside a rayon pool of the
//! requested size, when `threads` is given) and the calling thread, without the GIL, waits for
//! it: every [`POLL`] and on every progress event it takes the GIL to run the signal handlers
//! (`PyErr_CheckSignals`) and the `progress` callback. A signal handler that raises
//! (`KeyboardInterrupt`) or a callback that raises sets the core's [`Cancel`] token; the worker
//! stops at its next step boundary and the exception propagates.
//!
//! Computations that poll the token ([`interruptible`]: the Lloyd loop, seeding, the
//! error-target search) stop within one step. Those that do not poll it yet (meshing and
//! evaluation: [`abandonable`]) own their inputs, so the call returns at once and the worker
//! finishes in the background, its result dropped.

use crate::errors::{Error, Kind};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{channel, RecvTimeoutError, Sender};
use std::time::Duration;
use vsamesh::{Cancel, Progress};

/// How often the waiting thread checks for signals.
const POLL: Duration = Duration::from_millis(20);

/// Messages from the worker to the waiting thread.
enum Msg<T> {
    Progress(Progress),
    Done(Result<T, Error>),
}

/// How the call went, seen from the waiting thread.
enum Outcome<T> {
    Done(Result<T, Error>),
    /// A Python exception (signal handler, callback) to raise.
    Raised(PyErr),
}

/// Runs `f` on the calling thread, or inside a rayon pool of `threads` threads.
fn in_pool<T, F>(threads: Option<usize>, f: F) -> Result<T, Error>
where
    T: Send,
    F: FnOnce() -> Result<T, Error> + Send,
{
    let caught = |f: F| match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            Err(Error::new(
                Kind::Internal,
                format!(
                    "internal error in vsamesh (a bug: please report it with the input): {what}"
                ),
            ))
        }
    };
    match threads {
        None => caught(f),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Error::new(Kind::Option, format!("cannot start {n} threads: {e}")))?;
            pool.install(|| caught(f))
        }
    }
}

/// Checks `threads` (`None`: rayon's global pool, all cores or `RAYON_NUM_THREADS`).
pub(crate) fn check_threads(threads: Option<usize>) -> Result<(), Error> {
    if threads == Some(0) {
        return Err(Error::new(
            Kind::Option,
            "threads = 0 is invalid: expected an integer >= 1 (or None: all cores)",
        ));
    }
    Ok(())
}

/// The waiting side: signals, progress callbacks, until the worker is done (or, with
/// `abandon`, until an exception is to be raised).
fn wait<T>(
    rx: &std::sync::mpsc::Receiver<Msg<T>>,
    progress: Option<&Py<PyAny>>,
    cancel: &Cancel,
    abandon: bool,
) -> Outcome<T> {
    let mut raised: Option<PyErr> = None;
    loop {
        let event = match rx.recv_timeout(POLL) {
            Ok(Msg::Done(r)) => {
                return match raised {
                    Some(e) => Outcome::Raised(e),
                    None => Outcome::Done(r),
                }
            }
            Ok(Msg::Progress(p)) => Some(p),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => {
                return Outcome::Done(Err(Error::new(
                    Kind::Internal,
                    "internal error in vsamesh: the worker thread ended without a result",
                )))
            }
        };
        if raised.is_some() {
            // already cancelled: only wait for the worker to stop
            continue;
        }
        let result = Python::attach(|py| -> PyResult<()> {
            py.check_signals()?;
            if let (Some(cb), Some(p)) = (progress, event) {
                let (stage, iteration, k, error) = describe(p);
                cb.call1(py, (stage, iteration, k, error))?;
            }
            Ok(())
        });
        if let Err(e) = result {
            cancel.cancel();
            if abandon {
                return Outcome::Raised(e);
            }
            raised = Some(e);
        }
    }
}

/// `(stage, iteration, k, error)` of a core progress event (`iteration` and `k` may be None).
fn describe(p: Progress) -> (&'static str, Option<usize>, Option<usize>, f64) {
    match p {
        Progress::Seeded { k, error } => ("seeded", None, Some(k), error),
        Progress::Iteration {
            iteration, error, ..
        } => ("iteration", Some(iteration), None, error),
        Progress::Inserted { k, error } => ("inserted", None, Some(k), error),
    }
}

fn finish<T>(outcome: Outcome<T>) -> PyResult<T> {
    match outcome {
        Outcome::Done(r) => r.map_err(PyErr::from),
        Outcome::Raised(e) => Err(e),
    }
}

/// Runs `work(cancel, progress)` on a worker thread that may borrow from the caller; Ctrl-C or
/// a raising `progress` callback cancels it through the token it polls. Returns once the
/// worker has stopped.
pub(crate) fn interruptible<T, F>(
    py: Python<'_>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
    work: F,
) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&Cancel, &mut dyn FnMut(Progress)) -> Result<T, Error> + Send,
{
    check_threads(threads)?;
    let cancel = Cancel::new();
    let outcome = py.detach(|| {
        let (tx, rx) = channel::<Msg<T>>();
        std::thread::scope(|s| {
            let worker_cancel = cancel.clone();
            let spawned = std::thread::Builder::new()
                .name("vsamesh".into())
                .spawn_scoped(s, move || {
                    let events: Sender<Msg<T>> = tx.clone();
                    let r = in_pool(threads, || {
                        work(&worker_cancel, &mut |p| {
                            // the receiver outlives the worker (same scope)
                            let _ = events.send(Msg::Progress(p));
                        })
                    });
                    let _ = tx.send(Msg::Done(r));
                });
            match spawned {
                Ok(_) => wait(&rx, progress.as_ref(), &cancel, false),
                Err(e) => Outcome::Done(Err(Error::new(
                    Kind::Internal,
                    format!("cannot start a worker thread: {e}"),
                ))),
            }
        })
    });
    finish(outcome)
}

/// Runs `work` (which owns its inputs and does not poll a token) on a worker thread; on Ctrl-C
/// the call returns at once and the worker's result is dropped when it ends.
pub(crate) fn abandonable<T, F>(py: Python<'_>, threads: Option<usize>, work: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> Result<T, Error> + Send + 'static,
{
    check_threads(threads)?;
    let cancel = Cancel::new();
    let outcome = py.detach(|| {
        let (tx, rx) = channel::<Msg<T>>();
        let spawned = std::thread::Builder::new()
            .name("vsamesh".into())
            .spawn(move || {
                let _ = tx.send(Msg::Done(in_pool(threads, work)));
            });
        match spawned {
            Ok(_) => wait(&rx, None, &cancel, true),
            Err(e) => Outcome::Done(Err(Error::new(
                Kind::Internal,
                format!("cannot start a worker thread: {e}"),
            ))),
        }
    });
    finish(outcome)
}

/// Starts rayon's global thread pool now, if it has not started, and returns its size.
///
/// rayon starts its global pool on first use, and a pool that cannot start then (its threads'
/// stacks refused under an address-space limit) stays unusable for the process's lifetime. The
/// batch worker calls this before it applies a task's memory limit, so that a limit fails only
/// its own task.
#[pyfunction]
pub(crate) fn start_threads(py: Python<'_>) -> PyResult<usize> {
    py.detach(|| catch_unwind(rayon::current_num_threads))
        .map_err(|_| {
            Error::new(
                Kind::Internal,
                "cannot start the thread pool (out of memory or threads)",
            )
            .into()
        })
}
