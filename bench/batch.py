#!/usr/bin/env python3
"""Throughput of batch processing (issue 17): meshes per minute and faces per second over the
shared meshes, for 1 and 2 workers, the CLI (`vsamesh batch`), the Python local engine and
Dask distributed; and the overhead per task of each engine, measured on a batch of copies of
a tiny mesh.

    python3 bench/batch.py                # prints a Markdown section (bench/RESULTS.md)
    python3 bench/batch.py --json out.json

Needs: the CLI built (cargo build --release), the Python package installed in the running
interpreter with dask[distributed] and pyarrow (crates/vsamesh-py/scripts/test.sh sets up
target/python-venv). Each configuration runs `--repeats` times (best time kept: the machine
is shared); the Dask cluster is started once per worker count, outside the timings (its start
is reported on its own).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def shared_meshes(arg: str | None) -> Path:
    for d in [arg, os.environ.get("VSAMESH_MESHES"), REPO.parent / "shared/meshes",
              REPO.parent.parent / "shared/meshes"]:  # fmt: skip
        if d and (Path(d) / "MANIFEST.tsv").is_file():
            return Path(d)
    sys.exit("shared meshes not found: pass --meshes-dir")


def manifest(dir: Path, max_faces: int) -> list[Path]:
    lines = (dir / "MANIFEST.tsv").read_text().splitlines()
    head = lines[0].split("\t")
    col, faces = head.index("file"), head.index("faces")
    return [
        dir / r[col]
        for r in (ln.split("\t") for ln in lines[1:])
        if int(r[faces]) <= max_faces
    ]


def cli_run(cli: Path, inputs: list[Path], out: Path, jobs: int, k: int) -> float:
    shutil.rmtree(out, ignore_errors=True)
    t = time.perf_counter()
    subprocess.run(
        [
            str(cli),
            "-q",
            "batch",
            *map(str, inputs),
            "-o",
            str(out),
            "-k",
            str(k),
            "-j",
            str(jobs),
        ],
        check=True,
    )
    return time.perf_counter() - t


def py_run(inputs: list[Path], out: Path, k: int, **kw: Any) -> tuple[float, Any]:
    import vsamesh.batch

    shutil.rmtree(out, ignore_errors=True)
    t = time.perf_counter()
    r = vsamesh.batch.run(inputs, out, k=k, progress=False, **kw)
    return time.perf_counter() - t, r


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--meshes-dir")
    p.add_argument("--max-faces", type=int, default=100_000, help="skip larger meshes")
    p.add_argument("-k", type=int, default=50)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument(
        "--tiny-copies", type=int, default=100, help="tasks of the overhead batch"
    )
    p.add_argument("--json", help="also write the figures here")
    a = p.parse_args()

    import distributed
    import vsamesh
    import vsamesh.batch

    cli = REPO / "target/release/vsamesh"
    meshes = manifest(shared_meshes(a.meshes_dir), a.max_faces)
    tmp = Path(tempfile.mkdtemp(prefix="vsamesh-batch-bench-"))
    # the overhead batch: copies of a 4-face tetrahedron (its own compute is ~0.1 ms)
    tiny = tmp / "tiny"
    tiny.mkdir()
    for i in range(a.tiny_copies):
        (tiny / f"t{i:04}.off").write_text(
            "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n"
        )
    tiny_inputs = sorted(tiny.iterdir())

    results: dict[str, Any] = {"k": a.k, "meshes": [m.name for m in meshes], "runs": []}
    load_before = os.getloadavg()[0]
    best: dict[tuple[str, int, str], float] = {}
    faces = None

    def record(engine: str, workers: int, what: str, seconds: float) -> None:
        key = (engine, workers, what)
        best[key] = min(best.get(key, float("inf")), seconds)

    for _ in range(a.repeats):
        for w in (1, 2):
            record("cli", w, "shared", cli_run(cli, meshes, tmp / "cli", w, a.k))
            record("cli", w, "tiny", cli_run(cli, tiny_inputs, tmp / "cli", w, 4))
            s, r = py_run(meshes, tmp / "py", a.k, workers=w)
            faces = sum(x["input_faces"] or 0 for x in r.rows if x["status"] == "ok")
            results["statuses"] = r.counts
            record("local", w, "shared", s)
            record("local", w, "tiny", py_run(tiny_inputs, tmp / "py", 4, workers=w)[0])
            t = time.perf_counter()
            with (
                distributed.LocalCluster(
                    n_workers=w,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                ) as cluster,
                distributed.Client(cluster) as client,
            ):
                record("dask", w, "start", time.perf_counter() - t)
                # the first batch on a fresh cluster also starts its worker processes
                record("dask", w, "shared",
                       py_run(meshes, tmp / "dask", a.k, engine="dask", address=client)[0])  # fmt: skip
                record("dask", w, "tiny",
                       py_run(tiny_inputs, tmp / "dask", 4, engine="dask", address=client)[0])  # fmt: skip

    # in-process compute of the tiny mesh, to subtract from the per-task time
    t = time.perf_counter()
    for f in tiny_inputs:
        vsamesh.approximate(vsamesh.load(f), k=4)
    tiny_compute = (time.perf_counter() - t) / len(tiny_inputs)

    n = len(meshes)
    print(f"### Batch throughput (issue 17): {n} shared meshes up to {a.max_faces} faces, "
          f"k = {a.k}\n")  # fmt: skip
    load = (load_before, os.getloadavg()[0])
    results["load_average"] = load
    print(
        f"{faces} input faces in all; statuses {results['statuses']}; best of {a.repeats}; "
        f"{os.cpu_count()} CPUs, load average {load[0]:.1f} before and {load[1]:.1f} after "
        "(the machine is shared with other jobs).\n"
    )
    print(
        "| engine | workers | wall s | meshes/min | faces/s | overhead per task, ms |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for engine in ("cli", "local", "dask"):
        for w in (1, 2):
            s = best[(engine, w, "shared")]
            over = (
                (best[(engine, w, "tiny")] / len(tiny_inputs) - tiny_compute) * w * 1000
            )
            name = {"cli": "CLI `vsamesh batch -j`", "local": "Python local",
                    "dask": "Python Dask"}[engine]  # fmt: skip
            print(
                f"| {name} | {w} | {s:.2f} | {n / s * 60:.0f} | {faces / s:,.0f} | {over:.1f} |"
            )
            results["runs"].append({"engine": engine, "workers": w, "wall_s": s,
                                    "meshes_per_min": n / s * 60, "faces_per_s": faces / s,
                                    "overhead_ms": over})  # fmt: skip
    print(f"\nDask cluster start (not in the times): "
          f"{best[('dask', 1, 'start')]:.1f} s (1 worker), {best[('dask', 2, 'start')]:.1f} s "
          f"(2 workers). Overhead per task: wall time per task of a batch of "
          f"{len(tiny_inputs)} 4-face meshes × workers, minus their in-process compute "
          f"({tiny_compute * 1000:.2f} ms).")  # fmt: skip
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
