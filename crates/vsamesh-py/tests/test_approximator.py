"""The stateful `vsamesh.Approximator`: the interactive sequence of paper §3.5."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import trimesh
import vsamesh
from conftest import bumpy_sphere, concat, cube


def assert_valid(ap: vsamesh.Approximator) -> None:
    k = ap.num_proxies
    labels = ap.labels
    assert labels.dtype == np.int32 and labels.shape == (ap.num_faces,)
    np.testing.assert_array_equal(np.unique(labels), np.arange(k))
    p = ap.proxies
    assert len(p) == k
    np.testing.assert_array_equal(p.face_counts, np.bincount(labels, minlength=k))
    assert ap.error == pytest.approx(p.errors.sum(), rel=1e-9, abs=1e-12)


def test_same_as_approximate() -> None:
    v, f = bumpy_sphere(8)
    for metric in ("l21", "l2"):
        for seeding in ("hierarchical", "incremental", "random"):
            r = vsamesh.partition(v, f, k=20, metric=metric, seeding=seeding, seed=3, iterations=12)
            ap = vsamesh.Approximator(v, f, metric=metric)
            ap.set_teleport_every(5)
            ap.set_teleport_max(1000)
            ap.seed(20, method=seeding, seed=3)
            assert ap.seeding_error == r.seeding_error
            assert ap.run_keep_best(12) == r.error
            np.testing.assert_array_equal(ap.labels, r.labels)
            np.testing.assert_array_equal(ap.history, r.history)
            np.testing.assert_array_equal(ap.proxies.normals, r.proxies.normals)


def test_interactive_sequence() -> None:
    v, f = bumpy_sphere(8)
    ap = vsamesh.Approximator(v, f, metric="l2")
    assert ap.num_proxies == 0 and ap.num_faces == len(f) and ap.num_components == 1
    assert ap.metric == "l2"
    assert len(ap.history) == 0
    ap.seed(10, method="incremental", seed=1)
    assert ap.num_proxies == 10 and ap.error == ap.seeding_error
    assert_valid(ap)

    e1 = ap.iterate()
    assert len(ap.history) == 1 and ap.history[0] == e1 == ap.error
    e5 = ap.run(4)
    assert len(ap.history) == 5 and e5 <= e1 * (1 + 1e-9)
    assert_valid(ap)

    assert ap.add_proxies(3) == 3 and ap.num_proxies == 13
    assert_valid(ap)
    ap.run(3)

    best = ap.best_merge()
    assert isinstance(best, vsamesh.Merge) and best.i < best.j and best.cost >= -1e-12
    before = ap.error
    merged = ap.merge_best()
    assert merged == best
    assert ap.num_proxies == 12
    assert ap.error == pytest.approx(before + best.cost, rel=1e-9, abs=1e-15)
    assert_valid(ap)

    pair = ap.adjacent_regions()
    assert pair.dtype == np.int64 and pair.shape[1] == 2
    assert (pair[:, 0] < pair[:, 1]).all()
    i, j = pair[0]
    ap.merge(int(i), int(j))
    assert ap.num_proxies == 11
    assert_valid(ap)

    worst = int(np.argmax(ap.proxies.errors))
    ap.split(worst)
    assert ap.num_proxies == 12
    assert_valid(ap)

    assert ap.split_regions([0, 3, 3, 5]) == 3
    assert ap.num_proxies == 15
    assert_valid(ap)
    ap.merge_best()
    ap.merge_best()
    ap.merge_best()
    assert ap.num_proxies == 12

    assert isinstance(ap.teleport(), bool)
    assert ap.num_proxies == 12
    assert_valid(ap)
    moved = ap.teleport_batch(4)
    assert 0 <= moved <= 4 and ap.num_proxies == 12
    assert_valid(ap)

    e = ap.run_to_convergence(1e-4, 50)
    assert e == ap.error and ap.num_proxies == 12
    assert_valid(ap)

    n = len(ap.history)
    e = ap.run_keep_best(6, tolerance=None)
    assert len(ap.history) == n + 6
    assert e == ap.error and e <= min(ap.history[n:]) * (1 + 1e-12)
    assert_valid(ap)
    assert "proxies=12" in repr(ap)


def test_merge_relabels() -> None:
    ap = vsamesh.Approximator(*cube(3))
    ap.seed(6)
    before = ap.labels
    i, j = (int(x) for x in ap.adjacent_regions()[-1])
    ap.merge(i, j)
    after = ap.labels
    expected = np.where(before == j, i, before)
    expected = np.where(expected > j, expected - 1, expected)
    np.testing.assert_array_equal(after, expected)


def test_seed_faces() -> None:
    v, f = cube(3)
    ap = vsamesh.Approximator(v, f)
    # one face on each side of the cube
    sides = np.argmax(np.abs(trimesh.Trimesh(v, f, process=False).face_normals) * [1, 2, 4], axis=1)
    signs = trimesh.Trimesh(v, f, process=False).face_normals.sum(axis=1) > 0
    side_id = sides * 2 + signs
    seeds = [int(np.flatnonzero(side_id == s)[0]) for s in range(6)]
    ap.seed_faces(np.array(seeds))
    assert ap.num_proxies == 6 and ap.error < 1e-12
    np.testing.assert_array_equal(ap.labels[seeds], np.arange(6))
    for s in range(6):
        assert len(np.unique(ap.labels[side_id == s])) == 1


def test_set_weights_refits_and_keeps_labels() -> None:
    v, f = bumpy_sphere(6)
    ap = vsamesh.Approximator(v, f)
    ap.seed(8)
    labels, error = ap.labels, ap.error
    ap.set_weights(np.full(len(f), 3.0))
    np.testing.assert_array_equal(ap.labels, labels)
    assert ap.error == pytest.approx(3 * error, rel=1e-9)
    ap.set_weights(None)
    assert ap.error == pytest.approx(error, rel=1e-12)
    weighted = vsamesh.Approximator(v, f, weights=np.full(len(f), 3.0))
    weighted.seed(8)
    assert weighted.error == pytest.approx(3 * error, rel=1e-9)


def test_teleport_every_and_max_in_run() -> None:
    v, f = bumpy_sphere(10)
    results = set()
    for every, most in ((0, 1), (1, 1), (3, 1), (1, 50)):
        ap = vsamesh.Approximator(v, f)
        ap.set_teleport_every(every)
        ap.set_teleport_max(most)
        ap.seed(30, method="random", seed=2)
        ap.run(10)
        results.add(ap.labels.tobytes())
    assert len(results) > 2


def test_components_get_their_own_proxies() -> None:
    ap = vsamesh.Approximator(*concat(cube(2), cube(2)), components="separate")
    assert ap.num_components == 2
    with pytest.raises(vsamesh.OptionError, match="connected components"):
        ap.seed(1)
    ap.seed(2)
    assert len(np.unique(ap.labels[:48])) == 1 and len(np.unique(ap.labels[48:])) == 1
    # no region spans both cubes, so they never touch
    assert ap.best_merge() is None and ap.merge_best() is None
    assert ap.adjacent_regions().shape == (0, 2)


def test_add_proxies_reports_how_many() -> None:
    ap = vsamesh.Approximator(*bumpy_sphere(2))
    ap.seed(4)
    while True:
        before = ap.num_proxies
        n = ap.add_proxies(5)
        assert ap.num_proxies == before + n
        assert_valid(ap)
        if n == 0:
            break
    assert ap.num_proxies <= ap.num_faces


@pytest.mark.parametrize("call", ["partition", "approximate", "hausdorff"])
def test_gil_released_during_work(call: str) -> None:
    mesh = trimesh.creation.icosphere(6)  # 81,920 faces
    work = {
        "partition": lambda: vsamesh.partition(mesh, k=200, iterations=10),
        "approximate": lambda: vsamesh.approximate(mesh, k=200, iterations=2),
        "hausdorff": lambda: vsamesh.eval.hausdorff(mesh, mesh, samples=400_000),
    }[call]
    done = threading.Event()
    ticks = 0

    def run() -> None:
        work()
        done.set()

    t = threading.Thread(target=run)
    start = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    # with the GIL held the main thread could not tick at all until the call returned
    assert elapsed > 0.05, "the work is too small to measure"
    assert ticks > 10
