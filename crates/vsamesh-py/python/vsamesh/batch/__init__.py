"""Batch processing: approximate many meshes, on one machine or a Dask cluster, resumably,
with a results table — ``vsamesh batch`` for Python.

:func:`run` approximates every input mesh (as :func:`vsamesh.approximate` with the same
options, bit for bit what ``vsamesh approximate`` writes), each in a fresh worker process that
is killed at its time limit and runs under its memory limit, so a bad or hostile mesh only
fails its own row. Finished meshes are appended to ``OUT_DIR/journal.jsonl`` (fsync'd), from
which ``results.csv`` and ``results.parquet`` are rewritten atomically while the batch runs;
a run killed at any moment and started again skips what the journal holds, and ends with the
same table (minus :data:`TIMING_COLUMNS`) as an uninterrupted run, whatever the worker count
or the order the meshes finished in (rows are sorted by input path).

Engines: ``"local"`` (a pool of worker processes on this machine, no extra dependency) and
``"dask"`` (Dask distributed: a local cluster, or ``address=`` of a running scheduler;
``pip install 'vsamesh[dask]'``).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

from .. import _arrays
from .._errors import OptionError
from ._inputs import MANIFEST_SUFFIXES, MESH_SUFFIXES, Item, PathLike, expand
from ._table import (
    COLUMN_NAMES,
    COLUMNS,
    CSV_TABLE,
    JOURNAL,
    PARQUET_TABLE,
    STATUSES,
    TIMING_COLUMNS,
    Journal,
    Row,
    empty_row,
    have_pyarrow,
    optional_module,
    read_csv,
    write_csv,
    write_parquet,
)
from ._task import WorkerPool, execute

__all__ = [
    "COLUMNS",
    "COLUMN_NAMES",
    "CSV_TABLE",
    "JOURNAL",
    "MANIFEST_SUFFIXES",
    "MESH_SUFFIXES",
    "PARQUET_TABLE",
    "STATUSES",
    "TIMING_COLUMNS",
    "BatchResult",
    "read_table",
    "run",
]

ENGINES = ("local", "dask", "ray")


@dataclass(frozen=True)
class BatchResult:
    """What :func:`run` did.

    Attributes:
        rows: one dict per input mesh (columns :data:`COLUMN_NAMES`), sorted by ``path`` —
            the table.
        csv: path of ``results.csv``.
        parquet: path of ``results.parquet``, or ``None`` without pyarrow.
        counts: number of rows per status (every status of :data:`STATUSES` present).
        ran: meshes processed by this call.
        resumed: meshes whose finished row came from the journal of an earlier run.
        elapsed_s: wall time of the call, seconds.
    """

    rows: List[Row]
    csv: Path
    parquet: Optional[Path]
    counts: Dict[str, int]
    ran: int
    resumed: int
    elapsed_s: float


def _choice(name: str, value: Any, choices: Sequence[str]) -> str:
    v = _arrays.as_str(name, value)
    if v not in choices:
        raise OptionError(f"{name} = {v!r} is invalid: expected one of {', '.join(choices)}")
    return v


def _number(
    name: str, value: Any, low: float, high: float = math.inf, open_low: bool = False
) -> Optional[float]:
    if value is None:
        return None
    v = _arrays.as_float(name, value)
    if not (math.isfinite(v) and (v > low if open_low else v >= low) and v <= high):
        raise OptionError(f"{name} = {v} is out of range")
    return v


def _options(kw: Dict[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """Checks the options; returns the load switches and the :func:`vsamesh.approximate`
    keywords (range checks that depend on the mesh, like ``k <= F``, are per mesh)."""
    load = {
        name: bool(kw[name])
        for name in ("repair", "weld_vertices", "drop_duplicate_faces", "orient", "cut_nonmanifold")
    }
    ap: Dict[str, Any] = {
        "k": None if kw["k"] is None else _arrays.as_int("k", kw["k"], 1),
        "metric": _choice("metric", kw["metric"], ("l21", "l2")),
        "seeding": _choice("seeding", kw["seeding"], ("hierarchical", "incremental", "random")),
        "seed": _arrays.as_int("seed", kw["seed"]),
        "iterations": _arrays.as_int("iterations", kw["iterations"]),
        "convergence": _number("convergence", kw["convergence"], 0.0),
        "max_error": _number("max_error", kw["max_error"], 0.0),
        "refine_iterations": _arrays.as_int("refine_iterations", kw["refine_iterations"]),
        "teleport_every": _arrays.as_int("teleport_every", kw["teleport_every"]),
        "teleport_max": _arrays.as_int("teleport_max", kw["teleport_max"], 1),
        "smooth_normals": bool(kw["smooth_normals"]),
        "smooth_angle": _number("smooth_angle", kw["smooth_angle"], 0.0, 180.0, open_low=True),
        "smooth_faces": _arrays.as_int("smooth_faces", kw["smooth_faces"], 1),
        "raise_k": bool(kw["raise_k"]),
        "components": _choice("components", kw["components"], ("auto", "proximity", "separate")),
        "assign": _choice("assign", kw["assign"], ("auto", "flood", "boundary")),
        "chord_criterion": _choice("chord_criterion", kw["chord_criterion"], ("balanced", "paper", "distance")),
        "chord_threshold": _number("chord_threshold", kw["chord_threshold"], 0.0),
        "polygon_angle": _number("polygon_angle", kw["polygon_angle"], 0.0, 90.0),
        "flip_edges": bool(kw["flip_edges"]),
    }
    if ap["polygon_angle"] == 90.0:
        raise OptionError("polygon_angle = 90 is out of range [0, 90)")
    return load, ap


def _options_hash(options: Dict[str, Any]) -> str:
    from .. import __version__

    text = json.dumps({"version": __version__, **options}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class _Progress:
    """A tqdm bar (meshes done, failed, rate, ETA) if tqdm is installed, else a plain line
    on stderr; both only on a terminal."""

    def __init__(self, total: int, initial: int, failed: int, enabled: bool) -> None:
        self.total, self.done, self.failed = total, initial, failed
        self.start, self.initial = time.monotonic(), initial
        self.bar: Any = None
        self.plain = enabled and sys.stderr.isatty()
        if not enabled:
            return
        try:
            tqdm = optional_module("tqdm.auto").tqdm
        except ImportError:
            return
        self.plain = False
        self.bar = tqdm(total=total, initial=initial, unit="mesh", disable=None, smoothing=0.1)
        self.bar.set_postfix(failed=failed, refresh=False)

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += failed
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed, refresh=False)
            self.bar.update(1)
        elif self.plain:
            dt = time.monotonic() - self.start
            rate = (self.done - self.initial) / dt if dt > 0 else 0.0
            eta = (self.total - self.done) / rate if rate > 0 else math.inf
            sys.stderr.write(
                f"\r{self.done}/{self.total} meshes, {self.failed} failed, "
                f"{rate * 60:.1f}/min, ETA {eta:.0f} s   "
            )
            sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.plain:
            sys.stderr.write("\n")


Call = Tuple[int, Dict[str, Any]]


def _local(
    calls: List[Call], workers: int, timeout: Any, retries: int
) -> Iterator[Tuple[int, Row]]:
    from concurrent.futures import ThreadPoolExecutor, as_completed

    # each thread drives one worker process at a time: the threads bound the processes
    processes = WorkerPool()
    try:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            futures = {
                pool.submit(processes.execute, task, timeout, retries): i for i, task in calls
            }
            try:
                for f in as_completed(futures):
                    yield futures[f], f.result()
            finally:
                for f in futures:
                    f.cancel()
    finally:
        processes.close()


def _dask(
    calls: List[Call], address: Any, workers: Optional[int], timeout: Any, retries: int
) -> Iterator[Tuple[int, Row]]:
    try:
        distributed = optional_module("distributed")
    except ImportError:
        raise OptionError(
            "engine='dask' needs Dask distributed: pip install 'vsamesh[dask]' "
            "(or 'dask[distributed]')"
        ) from None
    import logging

    cluster = None
    own_client = True
    if address is None:
        cluster = distributed.LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        client = distributed.Client(cluster)
    elif isinstance(address, distributed.Client):
        client, own_client = address, False
    else:
        client = distributed.Client(address)
    try:
        # a bounded number of tasks in flight keeps the scheduler light for huge batches
        slots = max(64, 4 * sum(client.nthreads().values()))
        pending = iter(calls)
        index: Dict[Any, int] = {}

        def submit() -> Any:
            for i, task in pending:
                f = client.submit(execute, task, timeout, retries, pure=False)
                index[f.key] = i
                return f
            return None

        queue = distributed.as_completed([f for f in (submit() for _ in range(slots)) if f])
        for f in queue:
            i = index.pop(f.key)
            try:
                row = f.result()
            except Exception as e:  # KilledWorker: the task's Dask workers kept dying
                row = {"status": "crashed", "message": f"Dask: {type(e).__name__}: {e}"}
            f.release()
            nxt = submit()
            if nxt is not None:
                queue.add(nxt)
            yield i, row
    finally:
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()


def read_table(output_dir: PathLike) -> Any:
    """The results table of a batch as a ``pyarrow.Table`` (from ``results.parquet``, or
    ``results.csv`` when there is no Parquet file), also while the batch runs (the rows
    finished so far)."""
    from ._table import arrow_table

    out = Path(output_dir)
    if (out / PARQUET_TABLE).exists():
        return optional_module("pyarrow.parquet").read_table(out / PARQUET_TABLE)
    return arrow_table(read_csv(out / CSV_TABLE))


class _Lock:
    """An exclusive lock on the output directory: two batches must not share a journal."""

    def __init__(self, out: Path) -> None:
        self.file = open(out / ".lock", "w")
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return
        try:
            fcntl.flock(self.file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.file.close()
            raise OptionError(f"{out}: another batch is running in this directory") from None

    def release(self) -> None:
        self.file.close()


def run(
    inputs: Union[PathLike, Sequence[PathLike]],
    output_dir: PathLike,
    *,
    k: Optional[int] = 50,
    max_error: Optional[float] = None,
    metric: str = "l21",
    seeding: str = "hierarchical",
    seed: int = 0,
    iterations: int = 20,
    convergence: Optional[float] = None,
    refine_iterations: int = 3,
    teleport_every: int = 5,
    teleport_max: int = 1000,
    smooth_normals: bool = False,
    smooth_angle: float = 10.0,
    smooth_faces: int = 20,
    raise_k: bool = False,
    components: str = "auto",
    assign: str = "flood",
    chord_criterion: str = "balanced",
    chord_threshold: Optional[float] = None,
    polygon_angle: float = 20.0,
    flip_edges: bool = True,
    triangles: bool = False,
    repair: bool = True,
    weld_vertices: bool = True,
    drop_duplicate_faces: bool = True,
    orient: bool = True,
    cut_nonmanifold: bool = True,
    format: str = "ply",
    labels: bool = False,
    partition: bool = False,
    hausdorff: bool = False,
    hausdorff_samples: int = 100_000,
    timeout: Optional[float] = None,
    max_memory: Optional[float] = None,
    retries: int = 1,
    threads: int = 1,
    engine: str = "local",
    address: Any = None,
    workers: Optional[int] = None,
    resume: bool = True,
    progress: bool = True,
    on_row: Optional[Callable[[Row], None]] = None,
) -> BatchResult:
    """Approximates every input mesh into ``output_dir`` and writes the results table.

    Args:
        inputs: a mesh file, a directory (searched recursively for ``.obj``, ``.off``,
            ``.ply``, ``.stl``, skipping ``output_dir``), a manifest (``.txt``/``.lst``: one
            path per line, ``#`` comments; ``.csv``/``.tsv``: a ``path`` or ``file``
            column; relative to the manifest's folder), or a list of these.
        output_dir: created if missing. Receives each output mesh (the input's path
            relative to the deepest folder holding all inputs, extension ``format``), the
            ``.labels.txt`` / ``.partition.ply`` files when asked, ``journal.jsonl``,
            ``results.csv`` and (with pyarrow) ``results.parquet``.
        k, max_error, metric, seeding, seed, iterations, convergence, refine_iterations,
            teleport_every, teleport_max, smooth_normals, smooth_angle, smooth_faces,
            raise_k, components, assign, chord_criterion, chord_threshold, polygon_angle,
            flip_edges:
            as for :func:`vsamesh.approximate` (same defaults).
        triangles: write the output triangles instead of polygons (the CLI's
            ``--triangles``). Default ``False``.
        repair, weld_vertices, drop_duplicate_faces, orient, cut_nonmanifold: load-time
            repair, as for :func:`vsamesh.load` (all on by default).
        format: output mesh format, ``"ply"`` (default), ``"obj"`` or ``"off"``.
        labels: also write ``<name>.labels.txt``, one proxy id per input triangle (``-1``
            for faces dropped by repair), as ``vsamesh approximate --labels`` does.
        partition: also write ``<name>.partition.ply``: the (repaired) input with a
            per-face ``proxy`` property and colours.
        hausdorff: also measure the symmetric Hausdorff distance between the repaired
            input and the output file (``vsamesh eval``), with ``hausdorff_samples``
            (default 100000) samples per surface.
        timeout: seconds a mesh may take in its worker process (from the task's start to
            its row; the worker's own start-up is not counted), or ``None`` (default: no
            limit); then the worker is killed and the row says ``timeout``.
        max_memory: address-space limit of each worker process in MiB (``RLIMIT_AS``, with
            glibc's malloc held to one arena; Python and numpy take about 130 MiB of it), or
            ``None`` (default). A mesh that needs more fails with ``crashed``, "out of
            memory".
        retries: how many more times a mesh runs when its worker process is killed from
            outside (an operator, the OOM killer, a lost Dask worker). Default 1.
        threads: threads of each worker process (``RAYON_NUM_THREADS``). Default 1: the
            parallelism is across meshes.
        engine: ``"local"`` (default: worker processes on this machine) or ``"dask"``
            (Dask distributed). ``"ray"`` is not supported (see the README, "Datasets").
        address: Dask only: the scheduler's address (``"tcp://host:8786"``) or a
            ``distributed.Client``; ``None`` (default) starts a local cluster of
            ``workers`` single-threaded worker processes for the call. The workers need
            vsamesh installed and must see the input and output paths (a shared file
            system).
        workers: meshes processed at once (``local``), or workers of the local Dask
            cluster; default: the number of CPUs.
        resume: skip meshes the journal in ``output_dir`` already has a row for (same
            input path and options); ``False`` starts the journal afresh. Default ``True``.
        progress: show a progress bar on stderr (tqdm if installed) when it is a terminal.
        on_row: called in the driver with each row as it is recorded.

    Returns:
        A :class:`BatchResult`: the table's rows, the table files, counts per status.

    Raises:
        OptionError: an option out of range, an unknown engine, the Dask engine without
            Dask, another batch running in ``output_dir``.

    Example:
        >>> import vsamesh.batch
        >>> r = vsamesh.batch.run(["data/fandisk.obj"], "out", k=20)  # doctest: +SKIP
        >>> r.counts["ok"], r.rows[0]["output"]  # doctest: +SKIP
        (1, 'fandisk.ply')
    """
    t0 = time.monotonic()
    load, ap = _options(locals())
    fmt = _choice("format", format, ("ply", "obj", "off"))
    engine = _choice("engine", engine, ENGINES)
    if engine == "ray":
        raise OptionError(
            "engine='ray' is not supported: use 'dask' (README, \"Datasets\", says why)"
        )
    samples = _arrays.as_int("hausdorff_samples", hausdorff_samples, 1) if hausdorff else None
    limit_s = _number("timeout", timeout, 0.0, open_low=True)
    memory = _number("max_memory", max_memory, 0.0, open_low=True)
    retries = _arrays.as_int("retries", retries)
    threads = _arrays.as_int("threads", threads, 1)
    n = None if workers is None else _arrays.as_int("workers", workers, 1)
    options = {
        "load": load,
        "approximate": ap,
        "triangles": bool(triangles),
        "format": fmt,
        "labels": bool(labels),
        "partition": bool(partition),
        "hausdorff_samples": samples,
    }
    digest = _options_hash(options)

    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    lock = _Lock(out)
    try:
        items = expand(inputs, out, fmt)
        journal = Journal(out, bool(resume))
        try:
            return _drive(
                items, out, journal, digest, options, limit_s, memory, retries, threads,
                engine, address, n, progress, on_row, t0,
            )  # fmt: skip
        finally:
            journal.close()
    finally:
        lock.release()


def _drive(
    items: List[Item],
    out: Path,
    journal: Journal,
    digest: str,
    options: Dict[str, Any],
    timeout: Optional[float],
    memory: Optional[float],
    retries: int,
    threads: int,
    engine: str,
    address: Any,
    workers: Optional[int],
    progress: bool,
    on_row: Optional[Callable[[Row], None]],
    t0: float,
) -> BatchResult:
    parquet = have_pyarrow()
    calls: List[Call] = []
    resumed = failed = 0
    for i, it in enumerate(items):
        row = journal.finished(it.key, digest)
        if row is not None:
            resumed += 1
            failed += row.get("status") != "ok"
            continue
        dest = out / it.output
        dest.parent.mkdir(parents=True, exist_ok=True)
        calls.append(
            (
                i,
                {
                    "input": it.key,
                    "output": str(dest),
                    "labels": str(out / it.sibling(".labels.txt")) if options["labels"] else None,
                    "partition": (
                        str(out / it.sibling(".partition.ply")) if options["partition"] else None
                    ),
                    "load": options["load"],
                    "approximate": options["approximate"],
                    "triangles": options["triangles"],
                    "hausdorff_samples": options["hausdorff_samples"],
                    "max_memory_mb": memory,
                    "threads": threads,
                },
            )
        )

    def table() -> List[Row]:
        return [r for r in (journal.finished(it.key, digest) for it in items) if r is not None]

    def write_tables() -> None:
        rows = table()
        write_csv(out / CSV_TABLE, rows)
        if parquet:
            write_parquet(out / PARQUET_TABLE, rows)

    write_tables()
    bar = _Progress(len(items), resumed, failed, progress)
    n = workers or os.cpu_count() or 1
    rows: Iterator[Tuple[int, Row]]
    if engine == "dask":
        rows = _dask(calls, address, workers, timeout, retries)
    else:
        rows = _local(calls, n, timeout, retries)
    last, cost = time.monotonic(), 0.0
    try:
        for i, worker_row in rows:
            it = items[i]
            row = empty_row(it.path)
            row.update({c: v for c, v in worker_row.items() if c in row and c != "path"})
            if row["status"] == "ok":
                row["output"] = it.output
                row["labels"] = it.sibling(".labels.txt") if options["labels"] else None
                row["partition"] = it.sibling(".partition.ply") if options["partition"] else None
            journal.append(it.key, digest, row)
            bar.update(row["status"] != "ok")
            if on_row is not None:
                on_row(row)
            # the partial table, rewritten at most every couple of seconds (and never
            # taking more than a tenth of the time)
            now = time.monotonic()
            if now - last > max(2.0, 10.0 * cost):
                write_tables()
                last, cost = time.monotonic(), time.monotonic() - now
    finally:
        bar.close()
        write_tables()
    rows_out = table()
    counts = dict.fromkeys(STATUSES, 0)
    for r in rows_out:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return BatchResult(
        rows=rows_out,
        csv=out / CSV_TABLE,
        parquet=out / PARQUET_TABLE if parquet else None,
        counts=counts,
        ran=len(calls),
        resumed=resumed,
        elapsed_s=time.monotonic() - t0,
    )
