"""The process that approximates the meshes of a batch: ``python -m vsamesh.batch._worker``.

Prints ``{"ready": true}`` once imported, then reads tasks (one JSON object per line) on
stdin and for each one applies its memory limit, loads, approximates and writes the outputs
(each file atomically), and prints one JSON line on stdout: the row's columns it knows
(status, message, counts, errors, timings, peak memory of that task). A failure of the mesh
is a row; only a crash (a signal, the memory limit) ends the process without one — and
then the process is not reused. It exits at the end of its input, and soon after its parent
dies, so killing a driver or a Dask worker leaves no orphan computing.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from typing import Any, Dict

Row = Dict[str, Any]


def _watch_parent(interval: float = 0.5) -> None:
    parent = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(interval)
            if os.getppid() != parent:
                os._exit(70)

    threading.Thread(target=watch, daemon=True).start()


def _limit_memory(mib: Any) -> None:
    import resource

    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    soft = hard if mib is None else int(float(mib) * 1024 * 1024)
    if hard != resource.RLIM_INFINITY:
        soft = min(soft, hard)
    resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _reset_peak_memory() -> None:
    try:  # Linux: VmHWM restarts from the current resident size
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass


def _peak_memory_mb() -> float:
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        pass
    import resource

    # the process's lifetime peak: kilobytes on Linux, bytes on macOS
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0) if sys.platform == "darwin" else peak / 1024.0


def _write_text(path: str, text: str) -> None:
    from pathlib import Path

    from ._table import replace_atomically

    replace_atomically(Path(path), lambda f: f.write(text))


# what a refused allocation or thread stack reads like, in the core's errors and panics
_REFUSED = (
    "out of memory",
    "cannot allocate memory",
    "failed to spawn thread",
    "resource temporarily unavailable",
)


def _message(e: BaseException) -> str:
    text = str(e) or type(e).__name__
    if isinstance(e, MemoryError) and not text.startswith("out of memory"):
        return f"out of memory ({text})"
    return text


def process(task: Dict[str, Any]) -> Row:
    """Runs one task; returns the columns of its row known here."""
    import vsamesh
    import vsamesh.eval

    row: Row = {}
    stage = "load"
    try:
        t = time.perf_counter()
        mesh = vsamesh.load(task["input"], **task["load"])
        row["load_s"] = time.perf_counter() - t
        row["input_vertices"] = mesh.file_vertices
        row["input_faces"] = len(mesh.input_face)
        row["faces"] = len(mesh.faces)
        if mesh.repair_report is not None:
            for name, value in vars(mesh.repair_report).items():
                if name != "summary":
                    row["repair_" + name] = value

        stage = "approximate"
        r = vsamesh.approximate(mesh, **task["approximate"])
        row["k"] = r.k
        row["k_raised_from"] = r.k_raised_from
        row["error"] = r.error
        row["seeding_error"] = r.seeding_error
        row["iterations"] = len(r.history)
        row["partition_s"] = r.seeding_s + r.iterations_s
        row["meshing_s"] = r.mesh.meshing_s
        v = r.mesh.validation
        row["output_vertices"] = v.vertices
        row["output_faces"] = v.faces
        row["output_triangles"] = r.mesh.num_triangles
        row["valid"] = v.ok
        row["closed"] = v.closed
        row["manifold"] = v.manifold

        stage = "write"
        # as `vsamesh approximate -o` writes: triangles when asked, else the writer's choice
        # (polygons, or triangles with their polygon ids in a PLY of mixed face sizes)
        r.mesh.save(task["output"], triangles=True if task["triangles"] else None)
        if task.get("labels"):
            labels = mesh.to_input_faces(r.labels)
            _write_text(task["labels"], "".join(f"{x}\n" for x in labels.tolist()))
        if task.get("partition"):
            vsamesh.save(task["partition"], mesh, face_proxy=r.labels)

        if task.get("hausdorff_samples"):
            stage = "hausdorff"
            t = time.perf_counter()
            out = vsamesh.load(task["output"], repair=False)
            d = vsamesh.eval.hausdorff(mesh, out, samples=task["hausdorff_samples"])
            row["hausdorff"] = d.hausdorff
            row["hausdorff_relative"] = d.hausdorff_relative
            row["hausdorff_s"] = time.perf_counter() - t
        row["status"] = "ok"
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as e:  # a panic of the core is a BaseException
        text = str(e).lower()
        if isinstance(e, MemoryError) or (
            task.get("max_memory_mb") is not None and any(m in text for m in _REFUSED)
        ):
            # refused memory is the limit's doing, not the mesh's fault
            row["status"] = "crashed"
            e = MemoryError(f"out of memory (max_memory {task.get('max_memory_mb')} MiB): {e}")
        elif stage == "load" or isinstance(e, vsamesh.MeshError):
            row["status"] = "input_error"
        elif stage == "approximate" and isinstance(e, vsamesh.VsameshError):
            row["status"] = "meshing_failed"
        else:
            row["status"] = "crashed"
        prefix = {"write": "cannot write the outputs: ", "hausdorff": "hausdorff: "}
        row["message"] = prefix.get(stage, "") + _message(e)
        if row["status"] == "crashed" and not isinstance(e, (MemoryError, vsamesh.VsameshError)):
            row["message"] = f"internal error ({type(e).__name__}): {row['message']}"
    row["peak_memory_mb"] = _peak_memory_mb()
    return row


def main() -> None:
    """Entry point: tasks on stdin, rows on stdout, one JSON object per line."""
    _watch_parent()
    import vsamesh
    import vsamesh.eval  # noqa: F401  (imported before any memory limit applies)
    from vsamesh import _vsamesh

    # rayon's global pool starts on first use, and one refused under a task's memory limit
    # would stay unusable for the worker's later tasks: start it before any limit applies
    _vsamesh.start_threads()

    out = sys.stdout
    # a stray print of a library must not pass for a row
    sys.stdout = sys.stderr
    out.write(json.dumps({"ready": True}) + "\n")
    out.flush()
    for line in sys.stdin:
        if not line.strip():
            continue
        task = json.loads(line)
        _limit_memory(task.get("max_memory_mb"))
        _reset_peak_memory()
        row = process(task)
        out.write(json.dumps(row) + "\n")
        out.flush()


if __name__ == "__main__":
    main()
