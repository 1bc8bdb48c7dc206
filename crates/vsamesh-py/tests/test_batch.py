"""vsamesh.batch (issue 17): a real local Dask cluster with 2 worker processes over shared and
malformed meshes, one Dask worker killed mid-run; a local worker process killed mid-run; the
driver killed with kill -9 and resumed; the table (one row per mesh, statuses, Parquet = CSV)
and the outputs, byte-identical to single ``vsamesh approximate`` runs with the same options
and to the CLI's ``vsamesh batch``; limits that fail only their rows."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest
import vsamesh
import vsamesh.batch
from conftest import REPO, cube

DATA = REPO / "data"
# small meshes of the shared collection: at k = 20 beetle has more components than proxies (its
# regions cross components by proximity, issue 16), airplane is non-manifold
SHARED = ["pinion.off", "rotor.off", "couplingdown.off", "airplane.ply", "beetle.obj"]
K = 20


def shared_meshes() -> Path:
    """The shared meshes: VSAMESH_MESHES, or shared/meshes beside the repository (CI) or
    beside the worktree folder."""
    for d in [os.environ.get("VSAMESH_MESHES"), REPO.parent / "shared/meshes",
              REPO.parent.parent / "shared/meshes"]:  # fmt: skip
        if d and (Path(d) / "MANIFEST.tsv").is_file():
            return Path(d)
    if os.environ.get("CI"):
        pytest.fail("the shared meshes are missing (shared/meshes beside the repository)")
    pytest.skip("shared meshes not found (set VSAMESH_MESHES)")


def distributed_module() -> Any:
    try:
        import distributed
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("Dask distributed is not installed: pip install 'dask[distributed]'")
        pytest.skip("Dask distributed is not installed")
    return distributed


def nonmanifold(path: Path) -> None:
    """Two cubes sharing one edge: four faces on it (cut apart by the load-time repair)."""
    v, f = cube(2)
    vsamesh.save(path, np.concatenate([v, v + [1.0, 1.0, 0.0]]), np.concatenate([f, f + len(v)]))


def inputs(folder: Path) -> Path:
    """Shared meshes and malformed files in ``folder``; returns it."""
    folder.mkdir()
    shared = shared_meshes()
    for name in SHARED:
        (folder / name).symlink_to(shared / name)
    for name in ["fandisk.obj", "bunny-small.off"]:
        (folder / name).symlink_to(DATA / name)
    anchor = (DATA / "anchor.off").read_bytes()
    (folder / "truncated.off").write_bytes(anchor[: len(anchor) // 3])
    (folder / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n")
    nonmanifold(folder / "nonmanifold.obj")
    return folder


EXPECTED = {
    "airplane.ply": "ok",
    "beetle.obj": "ok",
    "bunny-small.off": "ok",
    "couplingdown.off": "ok",
    "fandisk.obj": "ok",
    "nan.obj": "input_error",
    "nonmanifold.obj": "ok",
    "pinion.off": "ok",
    "rotor.off": "ok",
    "truncated.off": "input_error",
}


def deterministic(rows: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
    return [{c: v for c, v in r.items() if c not in vsamesh.batch.TIMING_COLUMNS} for r in rows]


def check_table(result: vsamesh.batch.BatchResult, out: Path, cli: Path, tmp: Path) -> None:
    rows = result.rows
    assert [Path(r["path"]).name for r in rows] == sorted(EXPECTED)
    assert {Path(r["path"]).name: r["status"] for r in rows} == EXPECTED
    assert result.counts == {"ok": 8, "input_error": 2, "meshing_failed": 0, "timeout": 0,
                             "crashed": 0}  # fmt: skip
    by_name = {Path(r["path"]).name: r for r in rows}
    assert "nan" in by_name["nan.obj"]["message"].lower()
    assert "truncated" in by_name["truncated.off"]["message"]
    assert by_name["beetle.obj"]["k"] == K
    assert by_name["nonmanifold.obj"]["repair_nonmanifold_edges_cut"] >= 1
    # the files agree with the rows: CSV and Parquet
    assert vsamesh.batch.read_table(out).to_pylist() == rows
    from vsamesh.batch._table import read_csv

    assert read_csv(out / "results.csv") == rows
    for r in rows:
        if r["status"] != "ok":
            assert r["output"] is None and r["message"]
            continue
        assert r["valid"] and r["k"] == K and r["message"] is None
        single = tmp / "single.ply"
        run = subprocess.run(
            [str(cli), "-q", "approximate", r["path"], "-k", str(K), "-o", str(single)],
            capture_output=True,
        )
        assert run.returncode == 0, run.stderr
        assert (out / r["output"]).read_bytes() == single.read_bytes(), r["path"]


def test_dask_cluster_with_a_killed_worker(tmp_path: Path, cli: Path) -> None:
    distributed = distributed_module()
    folder = inputs(tmp_path / "in")
    local = vsamesh.batch.run(folder, tmp_path / "local", k=K, workers=2, progress=False)
    check_table(local, tmp_path / "local", cli, tmp_path)

    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        killed: List[int] = []

        def kill_a_worker(row: Dict[str, Any]) -> None:
            if not killed:
                pid = next(iter(client.run(os.getpid).values()))
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)

        out = tmp_path / "dask"
        result = vsamesh.batch.run(
            folder, out, k=K, engine="dask", address=client, progress=False, on_row=kill_a_worker
        )
        assert killed
        check_table(result, out, cli, tmp_path)
        assert deterministic(result.rows) == deterministic(local.rows)
        for r in result.rows:
            if r["output"]:
                assert (out / r["output"]).read_bytes() == (
                    tmp_path / "local" / r["output"]
                ).read_bytes()
        # resumed through the scheduler's address: nothing left to run
        again = vsamesh.batch.run(
            folder, out, k=K, engine="dask", address=cluster.scheduler_address, progress=False
        )
        assert (again.ran, again.resumed) == (0, len(EXPECTED))
        assert again.rows == result.rows


DRIVER = """
import sys, vsamesh.batch
vsamesh.batch.run(sys.argv[1], sys.argv[2], k=30, iterations=30, workers=2, progress=False)
"""


def children(pid: int) -> List[int]:
    found = []
    for entry in Path("/proc").iterdir():
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        if stat.rsplit(")", 1)[1].split()[1] == str(pid):
            found.append(int(entry.name))
    return found


def batch_workers(pid: int) -> List[int]:
    """The children of ``pid`` that are batch worker processes."""
    found = []
    for child in children(pid):
        try:
            if b"vsamesh.batch._worker" in (Path("/proc") / str(child) / "cmdline").read_bytes():
                found.append(child)
        except OSError:
            pass
    return found


def alive(pid: int) -> bool:
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find the workers")
def test_driver_killed_with_kill_9_resumes_to_the_same_table(tmp_path: Path) -> None:
    folder = tmp_path / "in"
    for i in range(6):
        (folder / f"part{i}").mkdir(parents=True)
        for name in ["fandisk.obj", "bunny-small.off"]:
            (folder / f"part{i}" / name).symlink_to(DATA / name)
    killed: List[int] = []

    def kill_a_worker(row: Dict[str, Any]) -> None:
        # kill -9 one of this driver's worker processes: its mesh runs again on a fresh one
        if not killed and batch_workers(os.getpid()):
            killed.append(batch_workers(os.getpid())[0])
            os.kill(killed[0], signal.SIGKILL)

    reference = vsamesh.batch.run(
        folder,
        tmp_path / "reference",
        k=30,
        iterations=30,
        workers=2,
        progress=False,
        on_row=kill_a_worker,
    )
    assert killed
    assert reference.counts["ok"] == 12

    out = tmp_path / "out"
    driver = subprocess.Popen([sys.executable, "-c", DRIVER, str(folder), str(out)])
    deadline = time.monotonic() + 60
    journal = out / vsamesh.batch.JOURNAL
    workers: List[int] = []
    while time.monotonic() < deadline:
        workers = batch_workers(driver.pid) or workers
        if journal.exists() and len(journal.read_text().splitlines()) >= 2:
            break
        time.sleep(0.01)
    workers = batch_workers(driver.pid) or workers
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    done = len(journal.read_text().splitlines())
    assert 2 <= done < 12, done
    # the table is readable (partial) after the kill; the orphaned workers exit by themselves
    assert len(vsamesh.batch.read_table(out)) <= done
    time.sleep(1.5)
    assert workers and not [w for w in workers if alive(w)]

    resumed = vsamesh.batch.run(folder, out, k=30, iterations=30, workers=2, progress=False)
    assert resumed.resumed >= done - 1 and resumed.ran + resumed.resumed == 12
    assert deterministic(resumed.rows) == deterministic(reference.rows)
    for r in reference.rows:
        assert (out / r["output"]).read_bytes() == (
            tmp_path / "reference" / r["output"]
        ).read_bytes()


def test_limits_fail_only_their_rows(tmp_path: Path) -> None:
    meshes = [DATA / "fandisk.obj", DATA / "bunny-small.off"]
    slow = vsamesh.batch.run(meshes, tmp_path / "t", k=K, timeout=0.001, progress=False)
    assert [r["status"] for r in slow.rows] == ["timeout", "timeout"]
    assert "time limit" in slow.rows[0]["message"]
    small = vsamesh.batch.run(meshes, tmp_path / "m", k=K, max_memory=1, progress=False)
    assert [r["status"] for r in small.rows] == ["crashed", "crashed"], small.rows
    assert all("out of memory" in r["message"] for r in small.rows)
    # a generous limit changes nothing
    fine = vsamesh.batch.run(meshes, tmp_path / "f", k=K, max_memory=4096, timeout=600,
                             progress=False)  # fmt: skip
    assert fine.counts["ok"] == 2


def test_inputs_manifests_and_options(tmp_path: Path) -> None:
    (tmp_path / "list.txt").write_text(f"# meshes\n{DATA / 'fandisk.obj'}\nmissing.off\n")
    (tmp_path / "table.csv").write_text(f"name,path\nbunny,{DATA / 'bunny-small.off'}\n")
    r = vsamesh.batch.run(
        [tmp_path / "list.txt", tmp_path / "table.csv", DATA / "fandisk.obj"],
        tmp_path / "out",
        k=K,
        labels=True,
        partition=True,
        hausdorff=True,
        hausdorff_samples=2000,
        format="obj",
        progress=False,
    )
    # sorted by path; the manifest's fandisk is the same file as the third input
    assert sorted((Path(x["path"]).name, x["status"]) for x in r.rows) == [
        ("bunny-small.off", "ok"),
        ("fandisk.obj", "ok"),
        ("missing.off", "input_error"),
    ]
    assert [x["path"] for x in r.rows] == sorted(x["path"] for x in r.rows)
    ok = next(x for x in r.rows if x["path"].endswith("bunny-small.off"))
    assert ok["output"].endswith(".obj") and ok["hausdorff"] > 0
    labels = (tmp_path / "out" / ok["labels"]).read_text().split()
    assert len(labels) == ok["input_faces"]
    assert len(vsamesh.load(tmp_path / "out" / ok["partition"]).faces) == ok["faces"]
    with pytest.raises(vsamesh.OptionError, match="metric"):
        vsamesh.batch.run([], tmp_path / "x", metric="l3")
    with pytest.raises(vsamesh.OptionError, match="ray"):
        vsamesh.batch.run([], tmp_path / "x", engine="ray")
    # other options, another journal key: everything runs again
    r2 = vsamesh.batch.run(list(DATA.glob("fandisk.obj")), tmp_path / "out", k=10,
                           progress=False)  # fmt: skip
    assert (r2.ran, r2.rows[0]["k"]) == (1, 10)
    json.dumps(r2.rows)  # rows are plain data


def test_cli_batch_writes_the_same_table(tmp_path: Path, cli: Path) -> None:
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ["fandisk.obj", "bunny-small.off"]:
        (folder / name).symlink_to(DATA / name)
    anchor = (DATA / "anchor.off").read_bytes()
    (folder / "truncated.off").write_bytes(anchor[: len(anchor) // 3])
    nonmanifold(folder / "nonmanifold.obj")
    # more components than k, with regions kept inside components: meshing_failed
    v, f = cube(1)
    vsamesh.save(
        folder / "components.off",
        np.concatenate([v + [2.0 * i, 0.0, 0.0] for i in range(K + 1)]),
        np.concatenate([f + len(v) * i for i in range(K + 1)]),
    )
    options = dict(k=K, components="separate", labels=True, hausdorff=True,
                   hausdorff_samples=2000)
    py = vsamesh.batch.run(folder, tmp_path / "py", progress=False, **options)
    run = subprocess.run(
        [str(cli), "-q", "batch", str(folder), "-o", str(tmp_path / "cli"), "-k", str(K),
         "--components", "separate"]
        + ["--write-labels", "--hausdorff", "--hausdorff-samples", "2000"],
        capture_output=True,
    )
    assert run.returncode == 0, run.stderr
    from vsamesh.batch._table import read_csv

    rows = read_csv(tmp_path / "cli" / "results.csv")
    assert [r["status"] for r in rows] == [r["status"] for r in py.rows] == [
        "ok", "meshing_failed", "ok", "ok", "input_error"
    ]  # fmt: skip
    assert deterministic(rows) == deterministic(py.rows)
    for r in py.rows:
        if r["status"] != "ok":
            continue
        for column in ("output", "labels"):
            a, b = tmp_path / "py" / r[column], tmp_path / "cli" / r[column]
            assert a.read_bytes() == b.read_bytes()


_LIMIT_THREADS = """
import resource, sys
import vsamesh
from vsamesh import _vsamesh

def vm_size():
    for line in open("/proc/self/status"):
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024

def start():
    try:
        return _vsamesh.start_threads()
    except vsamesh.VsameshError as e:
        return str(e)

first = start() if sys.argv[1] == "early" else None
hard = resource.getrlimit(resource.RLIMIT_AS)[1]
resource.setrlimit(resource.RLIMIT_AS, (vm_size() + (1 << 20), hard))  # no room for a stack
limited = start()
resource.setrlimit(resource.RLIMIT_AS, (hard, hard))
print(first, "|", limited, "|", start())
"""


def test_a_thread_pool_started_before_a_memory_limit_survives_it() -> None:
    # rayon starts its pool on first use, and a pool refused then stays unusable for the
    # process's lifetime: the batch worker starts it before a task's limit applies
    env = dict(os.environ, RAYON_NUM_THREADS="2", MALLOC_ARENA_MAX="1")

    def run(when: str) -> List[str]:
        p = subprocess.run([sys.executable, "-c", _LIMIT_THREADS, when], env=env,
                           capture_output=True, text=True)  # fmt: skip
        assert p.returncode == 0, p.stderr
        return [x.strip() for x in p.stdout.split("|")]

    assert run("early") == ["2", "2", "2"]
    late = run("late")
    assert "cannot start the thread pool" in late[1] and late[2] == late[1], late
    worker = (REPO / "crates/vsamesh-py/python/vsamesh/batch/_worker.py").read_text()
    assert worker.index("start_threads()") < worker.index("_limit_memory(task")
