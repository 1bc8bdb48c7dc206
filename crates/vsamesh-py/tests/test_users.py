"""What a new user expects (issue 18): honest targets, Ctrl-C, one set of defaults,
picklable results, messages that name the real problem, one vocabulary, info, logging,
progress and threads."""

from __future__ import annotations

import builtins
import copy
import json
import logging
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
import vsamesh
from conftest import REPO, bumpy_sphere, cube

BUNNY = REPO / "data" / "bunny-small.off"
FANDISK = REPO / "data" / "fandisk.obj"


@pytest.fixture(scope="module")
def bunny() -> vsamesh.Mesh:
    return vsamesh.load(BUNNY)


# 1. targets


def test_a_max_error_the_bound_k_keeps_out_of_reach_warns(bunny: vsamesh.Mesh) -> None:
    with pytest.warns(vsamesh.TargetNotMetWarning, match="k = 5"):
        r = vsamesh.partition(bunny, k=5, max_error=0.01)
    assert r.k == 5 and r.target_met is False and r.target_error == 0.01
    assert r.error > 0.01
    # without k the search is unbounded: the target is met, silently
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vsamesh.partition(bunny, max_error=0.2)
    assert r.target_met is True and r.error <= 0.2 and r.k > 5
    # the default k does not bound a target search (it stopped at 50 before)
    assert vsamesh.partition(bunny, max_error=0.05).k > vsamesh.DEFAULT_K
    # no target, no verdict
    r = vsamesh.partition(bunny, k=5)
    assert r.target_met is None and r.target_error is None


def test_max_relative_error_is_scale_free(bunny: vsamesh.Mesh) -> None:
    one = vsamesh.partition(bunny, k=1, iterations=0).error
    r = vsamesh.partition(bunny, max_relative_error=0.05)
    assert r.target_error == pytest.approx(0.05 * one, rel=1e-12)
    assert r.target_met and r.error <= r.target_error
    scaled = vsamesh.partition((bunny.vertices * 1024.0, bunny.faces), max_relative_error=0.05)
    assert scaled.k == r.k
    with pytest.raises(vsamesh.OptionError, match="max_relative_error = 1.5 is invalid"):
        vsamesh.partition(bunny, max_relative_error=1.5)


# 2. Ctrl-C

INTERRUPTED = """
import sys, time, numpy as np, vsamesh
mesh = vsamesh.load({fandisk!r})
which = sys.argv[1]
ap = vsamesh.Approximator(mesh)
ap.seed(50)
calls = {{
    "partition": lambda: vsamesh.partition(mesh, max_error=0.0),
    "approximate": lambda: vsamesh.approximate(mesh, max_error=0.0),
    "run": lambda: ap.run(10**6),
    "seed": lambda: ap.seed(10000, method="incremental"),
    "hausdorff": lambda: vsamesh.eval.hausdorff(mesh, mesh, samples=10**9),
}}
print("started", flush=True)
t0 = time.perf_counter()
try:
    calls[which]()
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", time.perf_counter() - t0, flush=True)
    if which in ("run", "seed"):
        # the approximator stays usable, in the state of its last completed step
        k = ap.num_proxies
        assert (k == 50 if which == "run" else 1 <= k < 10000) and np.isfinite(ap.error)
        assert ap.labels.min() == 0 and ap.labels.max() == k - 1
        ap.run(1)
        print("usable", flush=True)
"""


@pytest.mark.parametrize(
    "which", ["partition", "approximate", "run", "seed", "hausdorff"]
)
def test_ctrl_c_interrupts_long_calls_quickly(which: str, tmp_path: Path) -> None:
    script = tmp_path / "long.py"
    script.write_text(INTERRUPTED.format(fandisk=str(FANDISK)))
    child = subprocess.Popen(
        [sys.executable, str(script), which],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "started"
        time.sleep(0.3)
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        line = child.stdout.readline().split()
        delay = time.perf_counter() - sent
        assert line and line[0] == "interrupted", (line, child.stderr.read() if child.stderr else "")
        assert delay < 0.3, f"KeyboardInterrupt {delay * 1000:.0f} ms after SIGINT"
        if which in ("run", "seed"):
            assert child.stdout.readline().strip() == "usable"
        assert child.wait(timeout=30) == 0
    finally:
        child.kill()


def test_a_raising_progress_callback_stops_the_call(bunny: vsamesh.Mesh) -> None:
    seen: list[vsamesh.Progress] = []

    def stop(p: vsamesh.Progress) -> None:
        seen.append(p)
        if p.stage == "iteration" and p.iteration == 3:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        vsamesh.partition(bunny, k=20, iterations=1000, progress=stop)
    assert [p.iteration for p in seen if p.stage == "iteration"] == [1, 2, 3]


# 3. one set of defaults


def test_approximator_defaults_are_the_partition_defaults(bunny: vsamesh.Mesh) -> None:
    p = vsamesh.partition(bunny, k=20)
    ap = vsamesh.Approximator(bunny)
    ap.seed(20)
    assert ap.run(vsamesh.DEFAULT_ITERATIONS) == p.error
    np.testing.assert_array_equal(ap.labels, p.labels)
    # the paper's plain loop is still there, by option
    plain = vsamesh.Approximator(bunny, teleport_every=0, keep_best=False)
    plain.seed(20)
    assert plain.run(vsamesh.DEFAULT_ITERATIONS) >= p.error


# 5. pickling


def test_results_pickle_and_deepcopy(bunny: vsamesh.Mesh) -> None:
    r = vsamesh.approximate(bunny, k=20)
    back = pickle.loads(pickle.dumps(r))
    assert type(back) is vsamesh.Approximation
    np.testing.assert_array_equal(back.labels, r.labels)
    np.testing.assert_array_equal(back.mesh.indices, r.mesh.indices)
    assert back.error == r.error and back.mesh.validation == r.mesh.validation
    assert back.approximator is None  # native state is not pickled
    p = pickle.loads(pickle.dumps(vsamesh.partition(bunny, k=10)))
    assert p.k == 10
    deep = copy.deepcopy(r)
    assert deep.approximator is not None and deep.approximator is not r.approximator
    deep.approximator.add_proxies(3)
    assert deep.approximator.num_proxies == 23 and r.approximator is not None
    assert r.approximator.num_proxies == 20
    with pytest.raises(TypeError, match="cannot be pickled"):
        pickle.dumps(r.approximator)


# 7. messages


def test_messages_name_the_real_problem(bunny: vsamesh.Mesh, tmp_path: Path) -> None:
    with pytest.raises(vsamesh.MeshError, match=r"did you mean k=50\?"):
        vsamesh.approximate(bunny, 50)  # type: ignore[arg-type]
    with pytest.raises(vsamesh.MeshError, match=r"vsamesh\.load\(path\)"):
        vsamesh.partition(str(BUNNY))
    with pytest.raises(vsamesh.MeshError, match=r"scene\.to_geometry\(\)"):
        vsamesh.partition(trimesh.Scene([trimesh.creation.box()]))
    with pytest.raises(FileNotFoundError) as e:
        vsamesh.load(tmp_path / "missing.obj")
    assert isinstance(e.value, vsamesh.IoError) and "missing.obj" in str(e.value)
    with pytest.raises(vsamesh.IoError, match="is a directory"):
        vsamesh.save(tmp_path, bunny)


# 8. names


def test_one_vocabulary_with_deprecated_aliases(bunny: vsamesh.Mesh, tmp_path: Path) -> None:
    r = vsamesh.approximate(bunny, k=10)
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(r.proxies.faces, r.proxies.face_counts)
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(r.mesh.face_proxy, r.mesh.labels)
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(r.mesh.triangle_proxy, r.mesh.triangle_labels)
    with pytest.warns(DeprecationWarning, match="tolerance"):
        old = vsamesh.partition(bunny, k=10, convergence=0.01)
    assert old.error == vsamesh.partition(bunny, k=10, tolerance=0.01).error
    d = vsamesh.eval.distortion(bunny, labels=r.labels)
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(d.labels, d.region_labels)
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(d.faces, d.face_counts)
    path = tmp_path / "x.ply"
    with pytest.warns(DeprecationWarning):
        vsamesh.save(path, bunny, face_proxy=r.labels)
    m = vsamesh.load(path)
    assert m.labels is not None
    with pytest.warns(DeprecationWarning):
        assert m.face_proxy is not None
    # metric names are case-insensitive, as on the command line
    assert vsamesh.partition(bunny, k=10, metric="L2").metric == "l2"


def test_star_import_leaves_the_builtin_eval_alone() -> None:
    namespace: dict[str, object] = {}
    exec("from vsamesh import *", namespace)
    assert "eval" not in namespace
    assert "partition" in namespace and "info" in namespace
    assert vsamesh.eval.hausdorff is not None and builtins.eval("1 + 1") == 2


# info, logging, threads


def test_info_mirrors_the_command_line(cli: Path) -> None:
    i = vsamesh.info(BUNNY)
    j = json.loads(subprocess.run([cli, "info", str(BUNNY), "--json"], capture_output=True,
                                  check=True).stdout)
    for key in ("vertices", "faces", "components", "boundary_loops", "closed", "genus",
                "euler", "duplicate_faces", "nonmanifold_edges", "diagonal", "area"):
        assert getattr(i, key) == j[key], key
    np.testing.assert_array_equal(i.bbox_min, j["bbox_min"])
    assert i.repair is not None and i.repair.summary == vsamesh.load(BUNNY).repair_report.summary
    # arrays, and a mesh that repair would change
    v, f = cube(2)
    broken = vsamesh.info(v, np.concatenate([f, f[:1]]))
    assert broken.duplicate_faces == 1 and not broken.repair.is_clean  # type: ignore[union-attr]


def test_logging_goes_to_the_vsamesh_logger(
    bunny: vsamesh.Mesh, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.DEBUG, logger="vsamesh"):
        vsamesh.approximate(bunny, k=10, iterations=3)
    messages = [r.getMessage() for r in caplog.records if r.name == "vsamesh"]
    assert any("stage='iteration', iteration=3" in m for m in messages), messages
    assert any(m.startswith("partition: 3674 faces, k = 10") for m in messages), messages
    assert any(m.startswith("meshing:") for m in messages), messages
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="vsamesh"), pytest.warns(
        vsamesh.TargetNotMetWarning
    ):
        vsamesh.partition(bunny, k=3, max_error=0.0)
    assert any("was not met" in r.getMessage() for r in caplog.records)


def test_progress_and_threads(bunny: vsamesh.Mesh) -> None:
    events: list[vsamesh.Progress] = []
    r1 = vsamesh.approximate(bunny, k=15, iterations=4, threads=1, progress=events.append)
    stages = [e.stage for e in events]
    assert stages == ["seeded"] + ["iteration"] * 4 + ["meshing"], stages
    assert events[0].k == 15 and events[-1].error == r1.error
    r2 = vsamesh.approximate(bunny, k=15, iterations=4, threads=2)
    np.testing.assert_array_equal(r1.labels, r2.labels)
    np.testing.assert_array_equal(r1.mesh.indices, r2.mesh.indices)
    inserted: list[vsamesh.Progress] = []
    vsamesh.partition(bunny, max_error=0.5, progress=inserted.append)
    assert [e.stage for e in inserted][1:] and {e.stage for e in inserted[1:]} == {"inserted"}
    ap = vsamesh.Approximator(bunny, threads=1)
    ap.seed(10)
    ticks: list[vsamesh.Progress] = []
    ap.run(3, progress=ticks.append)
    assert [t.iteration for t in ticks] == [1, 2, 3]
    with pytest.raises(vsamesh.OptionError, match="threads = 0"):
        vsamesh.partition(bunny, k=5, threads=0)
    with pytest.raises(vsamesh.OptionError, match="progress must be a callable"):
        vsamesh.partition(bunny, k=5, progress=3)  # type: ignore[arg-type]


# 9. extreme coordinates


@pytest.mark.parametrize(
    "scale",
    [2.0**-133, 2.0**-66, 2.0**-21, 2.0**-19, 2.0**19, 2.0**21, 2.0**66, 2.0**133],
    ids=["1e-40", "1e-20", "band-", "in-band-", "in-band+", "band+", "1e20", "1e40"],
)
def test_extreme_scales_give_the_same_partition(scale: float) -> None:
    # before: 22x the error at 2^-100 and beyond (f32 flood records under/overflowing)
    v, f = bumpy_sphere(8)
    for metric, power in (("l21", 2), ("l2", 4)):
        ref = vsamesh.partition(v, f, k=20, metric=metric)
        r = vsamesh.partition(v * scale, f, k=20, metric=metric)
        np.testing.assert_array_equal(r.labels, ref.labels)
        assert r.error == pytest.approx(ref.error * scale**power, rel=1e-9)
    # and the meshing of it (measured: valid, the same 36 polygons at every scale)
    out = vsamesh.approximate(v * scale, f, k=20).mesh
    assert out.validation.ok
    assert out.num_polygons == vsamesh.approximate(v, f, k=20).mesh.num_polygons


def test_unrepresentable_scales_are_refused_clearly() -> None:
    v, f = bumpy_sphere(4)
    for e in (-300, 300):
        with pytest.raises(vsamesh.MeshError, match="rescale the mesh"):
            vsamesh.partition(v * 2.0**e, f, k=10, metric="l2")
