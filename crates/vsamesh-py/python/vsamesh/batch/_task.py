"""Meshes of a batch, run in worker processes (:mod:`vsamesh.batch._worker`) that can be
killed: a timeout, a crash or a memory blow-up fails that mesh's row, never the batch.

A worker process serves one task at a time and is reused for the next (starting Python and
numpy costs far more than a small mesh); one that timed out or crashed is discarded and a
fresh one started. :func:`execute` is what every engine runs — on a thread of the local
driver, or as a Dask task on a cluster worker — and returns a plain dict (picklable, no
vsamesh objects).
"""

from __future__ import annotations

import atexit
import json
import os
import queue
import signal
import subprocess
import sys
import tempfile
import threading
import time
from typing import IO, Any, Dict, List, Optional, Tuple

Row = Dict[str, Any]

# the worker's numeric libraries get one thread each: the parallelism is across meshes, and
# every thread reserves address space that a memory limit (RLIMIT_AS) counts
_ONE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
# how long a worker process may take to start (import Python, numpy, vsamesh)
_START_TIMEOUT = 120.0


def _peak_rss_mb(pid: int) -> Optional[float]:
    """Peak resident memory of a live process (Linux ``VmHWM``), MiB."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        pass
    return None


def _tail(text: str, limit: int = 600) -> str:
    """The last ``limit`` characters of ``text``, on one line."""
    text = text.strip()
    text = text if len(text) <= limit else "..." + text[-limit:]
    return " | ".join(text.splitlines())


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


class _Lost(Exception):
    """The worker process ended without answering."""


class _Worker:
    """One worker process and the thread that reads its answers."""

    def __init__(self, threads: int, limited: bool) -> None:
        env = dict(os.environ)
        env["RAYON_NUM_THREADS"] = str(threads)
        for name in _ONE_THREAD:
            env.setdefault(name, "1")
        if limited:
            # glibc reserves 64 MiB of address space per thread arena: with one arena the
            # address-space limit tracks the heap
            env.setdefault("MALLOC_ARENA_MAX", "1")
        self.kind = (threads, limited)
        self.stderr: IO[bytes] = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "vsamesh.batch._worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.stderr,
            env=env,
            text=True,
            bufsize=1,
        )
        self.lines: "queue.Queue[Optional[str]]" = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        try:
            ready = self._answer(_START_TIMEOUT)
        except queue.Empty:
            self.kill()
            raise _Lost(f"the worker process did not start within {_START_TIMEOUT:g} s") from None
        if ready is None or not json.loads(ready).get("ready"):
            raise _Lost(self.failure()[0])

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line)
        self.lines.put(None)

    def _answer(self, timeout: Optional[float]) -> Optional[str]:
        return self.lines.get(timeout=timeout)

    def run(self, task: Dict[str, Any], timeout: Optional[float]) -> Row:
        """Sends ``task`` and waits for its row; raises ``queue.Empty`` on timeout and
        :class:`_Lost` if the process dies."""
        assert self.proc.stdin is not None
        self.stderr_at = self.stderr.tell()
        try:
            self.proc.stdin.write(json.dumps(task) + "\n")
            self.proc.stdin.flush()
        except OSError:
            raise _Lost("the worker process is gone") from None
        line = self._answer(timeout)
        if line is None:
            raise _Lost("the worker process died")
        row: Row = json.loads(line)
        return row

    def failure(self) -> Tuple[str, bool]:
        """Why the process ended (after :class:`_Lost`): a message, and whether it was killed
        from outside (a new attempt may succeed)."""
        try:
            rc = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            rc = self.proc.wait()
        self.stderr.seek(getattr(self, "stderr_at", 0))
        err = self.stderr.read().decode("utf-8", "replace")
        # an allocation, or a thread's stack, refused under the address-space limit
        out_of_memory = any(
            m in err for m in ("memory allocation of", "MemoryError", "failed to spawn thread")
        )
        what = (
            f"worker killed by {_signal_name(-rc)}"
            if rc < 0
            else f"worker exited with code {rc} and no result"
        )
        if out_of_memory:
            what += ": out of memory"
        detail = _tail(err)
        return what + (f"; stderr: {detail}" if detail else ""), rc < 0 and not out_of_memory

    def kill(self) -> None:
        """Ends the process at once."""
        try:
            self.proc.kill()
            self.proc.wait()
        except OSError:
            pass
        self.stderr.close()

    def close(self) -> None:
        """Ends the process after its current task (end of its input)."""
        try:
            if self.proc.stdin is not None:
                self.proc.stdin.close()
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.kill()
        self.stderr.close()


class WorkerPool:
    """Idle worker processes, handed out one per task (to any number of threads)."""

    def __init__(self) -> None:
        self._idle: List[_Worker] = []
        self._lock = threading.Lock()

    def _take(self, threads: int, limited: bool) -> _Worker:
        with self._lock:
            for i, w in enumerate(self._idle):
                if w.kind == (threads, limited):
                    return self._idle.pop(i)
        return _Worker(threads, limited)

    def _attempt(self, task: Dict[str, Any], timeout: Optional[float]) -> Tuple[Row, bool]:
        try:
            w = self._take(task["threads"], task.get("max_memory_mb") is not None)
        except (OSError, _Lost) as e:
            return {"status": "crashed", "message": f"cannot start a worker process: {e}"}, True
        # the task's time (and time limit) starts once its process is up
        start = time.perf_counter()
        try:
            row = w.run(task, timeout)
        except queue.Empty:
            peak = _peak_rss_mb(w.proc.pid)
            w.kill()
            return {
                "status": "timeout",
                "message": f"no result within the time limit of {timeout:g} s (worker killed)",
                "total_s": time.perf_counter() - start,
                "peak_memory_mb": peak,
            }, False
        except _Lost:
            message, again = w.failure()
            w.kill()
            limit = task.get("max_memory_mb")
            if limit and "out of memory" in message:
                message = message.replace(
                    "out of memory", f"out of memory (max_memory {limit:g} MiB)", 1
                )
            return {
                "status": "crashed",
                "message": message,
                "total_s": time.perf_counter() - start,
            }, again
        row["total_s"] = time.perf_counter() - start
        with self._lock:
            self._idle.append(w)
        return row, False

    def execute(self, task: Dict[str, Any], timeout: Optional[float], retries: int) -> Row:
        """Runs ``task`` on an idle (or new) worker process, again on a fresh one (at most
        ``retries`` more times) if the process is killed from outside; returns the row's
        columns (``status``, ``message``, counts, errors, timings) as a plain dict."""
        attempts = 0
        while True:
            attempts += 1
            row, again = self._attempt(task, timeout)
            if not again or attempts > retries:
                return row

    def close(self) -> None:
        """Ends the idle worker processes."""
        with self._lock:
            idle, self._idle = self._idle, []
        for w in idle:
            w.close()


# the worker processes of this process's Dask tasks (one Dask worker process: a pool)
_POOL = WorkerPool()
atexit.register(_POOL.close)


def execute(task: Dict[str, Any], timeout: Optional[float] = None, retries: int = 1) -> Row:
    """:meth:`WorkerPool.execute` on this process's pool (what a Dask task runs)."""
    return _POOL.execute(task, timeout, retries)
