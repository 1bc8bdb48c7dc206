"""`vsamesh.partition`: arrays in and out, every option, determinism, trimesh."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import vsamesh
from conftest import bumpy_sphere, concat, cube, grid

METRICS = ["l21", "l2"]
SEEDINGS = ["hierarchical", "incremental", "random"]


def check_result(r: vsamesh.Partition, num_faces: int) -> None:
    k = r.k
    assert r.labels.dtype == np.int32 and r.labels.shape == (num_faces,)
    assert r.labels.min() == 0 and r.labels.max() == k - 1
    assert set(np.unique(r.labels)) == set(range(k))
    p = r.proxies
    assert len(p) == k
    assert p.centers.dtype == np.float64 and p.centers.shape == (k, 3)
    assert p.normals.dtype == np.float64 and p.normals.shape == (k, 3)
    np.testing.assert_allclose(np.linalg.norm(p.normals, axis=1), 1.0, rtol=1e-12)
    for a in (p.areas, p.errors):
        assert a.dtype == np.float64 and a.shape == (k,)
    assert p.face_counts.dtype == np.int64 and p.face_counts.shape == (k,)
    np.testing.assert_array_equal(p.face_counts, np.bincount(r.labels, minlength=k))
    assert p.face_counts.sum() == num_faces
    assert np.isfinite(r.error) and r.error >= 0
    assert r.error == pytest.approx(p.errors.sum(), rel=1e-9, abs=1e-12)
    assert r.history.dtype == np.float64
    # the pipeline ends in the state of least distortion met on the way
    best = min([r.seeding_error, *r.history.tolist()])
    assert r.error == pytest.approx(best, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("metric", METRICS)
@pytest.mark.parametrize("seeding", SEEDINGS)
def test_cube_k6_six_planes_zero_error(metric: str, seeding: str) -> None:
    v, f = cube(4)
    r = vsamesh.partition(v, f, k=6, metric=metric, seeding=seeding)
    check_result(r, len(f))
    assert r.error < 1e-12
    assert r.metric == metric
    # one proxy per side: normals are the six axis directions, areas 1
    np.testing.assert_allclose(np.sort(np.abs(r.proxies.normals).max(axis=1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(r.proxies.areas, 1.0, rtol=1e-12)
    np.testing.assert_array_equal(r.proxies.face_counts, 32)


def test_proxy_areas_sum_to_mesh_area() -> None:
    v, f = bumpy_sphere(8)
    r = vsamesh.partition(v, f, k=30)
    check_result(r, len(f))
    area = trimesh.Trimesh(v, f, process=False).area
    assert r.proxies.areas.sum() == pytest.approx(area, rel=1e-12)


def test_plane_k1_zero_error() -> None:
    v, f = grid(6)
    r = vsamesh.partition(v, f, k=1)
    check_result(r, len(f))
    assert r.error == 0.0
    np.testing.assert_allclose(np.abs(r.proxies.normals[0]), [0, 0, 1], atol=1e-15)


@pytest.mark.parametrize("metric", METRICS)
def test_error_decreases_with_k(metric: str) -> None:
    m = trimesh.creation.icosphere(3)
    errors = [vsamesh.partition(m, k=k, metric=metric).error for k in (4, 16, 64)]
    assert errors[0] > errors[1] > errors[2] > 0


def test_input_forms_agree() -> None:
    v, f = bumpy_sphere(6)
    mesh = trimesh.Trimesh(v, f, process=False)
    a = vsamesh.partition(v, f, k=12)
    for other in (
        vsamesh.partition(mesh, k=12),
        vsamesh.partition((v, f), k=12),
        vsamesh.partition(v.tolist(), f.tolist(), k=12),
        vsamesh.partition(np.asfortranarray(v), np.asfortranarray(f), k=12),
    ):
        np.testing.assert_array_equal(other.labels, a.labels)
        assert other.error == a.error


@pytest.mark.parametrize(
    "vdtype", [np.float64, np.float32, np.float16, np.int32, np.int64, np.uint16, np.int8]
)
@pytest.mark.parametrize(
    "fdtype", [np.int64, np.int32, np.uint32, np.uint16, np.int16, np.float64, np.float32]
)
def test_dtypes_converted_without_loss(vdtype: type, fdtype: type) -> None:
    v, f = cube(2)
    vi = (v * 2).astype(vdtype)  # integral coordinates survive every dtype
    r = vsamesh.partition(vi, f.astype(fdtype), k=6)
    ref = vsamesh.partition(v * 2, f, k=6)
    np.testing.assert_array_equal(r.labels, ref.labels)
    assert r.error == ref.error


def test_strided_views() -> None:
    v, f = bumpy_sphere(6)
    wide = np.zeros((len(v), 6))
    wide[:, ::2] = v
    faces_rev = np.ascontiguousarray(f[::-1])[::-1]
    r = vsamesh.partition(wide[:, ::2], faces_rev, k=10)
    ref = vsamesh.partition(v, f, k=10)
    np.testing.assert_array_equal(r.labels, ref.labels)


def test_inputs_not_modified() -> None:
    v, f = bumpy_sphere(4)
    v0, f0 = v.copy(), f.copy()
    w = np.linspace(0.5, 2.0, len(f))
    w0 = w.copy()
    vsamesh.partition(v, f, k=5, weights=w)
    np.testing.assert_array_equal(v, v0)
    np.testing.assert_array_equal(f, f0)
    np.testing.assert_array_equal(w, w0)


@pytest.mark.parametrize("metric", METRICS)
@pytest.mark.parametrize("seeding", SEEDINGS)
def test_deterministic(metric: str, seeding: str) -> None:
    v, f = bumpy_sphere(6)
    runs = [vsamesh.partition(v, f, k=17, metric=metric, seeding=seeding, seed=7) for _ in range(3)]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.labels, runs[0].labels)
        assert r.error == runs[0].error
        np.testing.assert_array_equal(r.history, runs[0].history)
        np.testing.assert_array_equal(r.proxies.centers, runs[0].proxies.centers)


def test_seed_changes_random_seeding() -> None:
    v, f = bumpy_sphere(6)
    labels = {
        vsamesh.partition(v, f, k=17, seeding="random", seed=s).labels.tobytes() for s in range(4)
    }
    assert len(labels) > 1


def test_iterations_and_history() -> None:
    v, f = bumpy_sphere(6)
    for n in (0, 1, 7):
        r = vsamesh.partition(v, f, k=10, iterations=n)
        assert len(r.history) == n
    r = vsamesh.partition(v, f, k=10, iterations=0)
    assert r.error == r.seeding_error


def test_history_never_rises_much() -> None:
    r = vsamesh.partition(trimesh.creation.icosphere(3), k=25, teleport_every=0, iterations=30)
    steps = np.diff(np.concatenate([[r.seeding_error], r.history]))
    assert steps.max() <= 1e-9 * r.seeding_error


def test_convergence_stops_early() -> None:
    v, f = bumpy_sphere(8)
    full = vsamesh.partition(v, f, k=20, iterations=50, teleport_every=0)
    early = vsamesh.partition(v, f, k=20, iterations=50, tolerance=0.05, teleport_every=0)
    assert 1 <= len(early.history) < len(full.history) == 50


def test_max_error_finds_small_k() -> None:
    v, f = bumpy_sphere(8)
    target = vsamesh.partition(v, f, k=30).error
    r = vsamesh.partition(v, f, k=None, max_error=target)
    assert r.error <= target
    assert 1 <= r.k <= len(f)
    with pytest.warns(vsamesh.TargetNotMetWarning):
        bounded = vsamesh.partition(v, f, k=5, max_error=0.0)
    assert bounded.k == 5 and bounded.target_met is False


def test_refine_iterations_change_max_error_search() -> None:
    v, f = bumpy_sphere(8)
    target = vsamesh.partition(v, f, k=20).error
    a = vsamesh.partition(v, f, k=None, max_error=target, refine_iterations=0)
    b = vsamesh.partition(v, f, k=None, max_error=target, refine_iterations=5)
    assert a.error <= target and b.error <= target
    assert not np.array_equal(a.labels, b.labels) or a.k != b.k


def test_teleport_options_are_used() -> None:
    v, f = bumpy_sphere(10)
    results = {vsamesh.partition(v, f, k=40, teleport_every=t).labels.tobytes() for t in (0, 1, 5)}
    assert len(results) > 1
    single = vsamesh.partition(v, f, k=40, teleport_every=1, teleport_max=1)
    batch = vsamesh.partition(v, f, k=40, teleport_every=1, teleport_max=1000)
    assert single.labels.tobytes() != batch.labels.tobytes()


def noisy_sphere() -> tuple[np.ndarray, np.ndarray]:
    v, f = bumpy_sphere(10)
    return v + np.random.default_rng(1).normal(scale=2e-3, size=v.shape), f


def test_smooth_normals_changes_l21() -> None:
    v, f = noisy_sphere()
    plain = vsamesh.partition(v, f, k=20)
    smooth = vsamesh.partition(v, f, k=20, smooth_normals=True)
    check_result(smooth, len(f))
    assert smooth.error != plain.error
    wider = vsamesh.partition(v, f, k=20, smooth_normals=True, smooth_angle=30.0, smooth_faces=40)
    assert wider.error != smooth.error
    # the smoothing options only matter when smoothing is on
    off = vsamesh.partition(v, f, k=20, smooth_angle=30.0, smooth_faces=40)
    np.testing.assert_array_equal(off.labels, plain.labels)
    # the smoothed normals are what the metric sees
    ap = vsamesh.Approximator(v, f, smooth_normals=True)
    raw = vsamesh.Approximator(v, f).face_normals
    assert np.abs(ap.face_normals - raw).max() > 1e-3
    np.testing.assert_allclose(np.linalg.norm(ap.face_normals, axis=1), 1.0, rtol=1e-12)


def test_smooth_normals_does_not_change_l2() -> None:
    # smoothing is a property of the L2,1 normal field (paper section 3.5): L2 ignores it
    v, f = noisy_sphere()
    l2 = vsamesh.partition(v, f, k=20, metric="l2")
    l2s = vsamesh.partition(v, f, k=20, metric="l2", smooth_normals=True)
    np.testing.assert_array_equal(l2.labels, l2s.labels)


def test_weights() -> None:
    v, f = bumpy_sphere(8)
    ones = vsamesh.partition(v, f, k=15, weights=np.ones(len(f)))
    none = vsamesh.partition(v, f, k=15)
    np.testing.assert_array_equal(ones.labels, none.labels)
    assert ones.error == none.error
    # uniform scaling of the weights scales the error and keeps the partition
    twice = vsamesh.partition(v, f, k=15, weights=np.full(len(f), 2, dtype=np.int32))
    np.testing.assert_array_equal(twice.labels, none.labels)
    assert twice.error == pytest.approx(2 * none.error, rel=1e-9)
    # painting one half heavier moves proxies there
    w = np.where(v[f].mean(axis=1)[:, 2] > 0, 10.0, 1.0)
    painted = vsamesh.partition(v, f, k=15, weights=w.tolist())
    top = v[f].mean(axis=1)[:, 2] > 0
    assert len(np.unique(painted.labels[top])) > len(np.unique(none.labels[top]))


def test_raise_k_with_components() -> None:
    v, f = concat(cube(2), cube(2), cube(2))
    with pytest.raises(vsamesh.OptionError, match="connected components"):
        vsamesh.partition(v, f, k=2, components="separate")
    r = vsamesh.partition(v, f, k=2, raise_k=True)
    assert r.k == 3 and r.k_raised_from == 2
    # every component gets its own regions
    for c in range(3):
        assert len(np.unique(r.labels[c * 48 : (c + 1) * 48])) == 1
    assert vsamesh.partition(v, f, k=18).k_raised_from is None


def test_components_keyword() -> None:
    # three unit cubes in a row, 2 apart: with proximity one region may span several
    v, f = concat(cube(2), cube(2), cube(2))
    r = vsamesh.partition(v, f, k=2)  # auto: k below the 3 components
    assert r.k == 2 and r.k_raised_from is None
    assert len(np.unique(r.labels)) == 2
    p = vsamesh.partition(v, f, k=2, components="proximity", threads=1)
    assert np.array_equal(p.labels, vsamesh.partition(v, f, k=2, components="proximity").labels)
    assert np.array_equal(p.labels, r.labels)
    ap = vsamesh.Approximator(v, f, components="proximity")
    assert ap.num_components == 1
    ap.seed(1)
    assert len(np.unique(ap.labels)) == 1
    with pytest.raises(vsamesh.OptionError, match="components mode"):
        vsamesh.partition(v, f, k=2, components="sideways")


def test_result_keeps_the_engine() -> None:
    v, f = bumpy_sphere(6)
    r = vsamesh.partition(v, f, k=12)
    ap = r.approximator
    assert ap.num_proxies == 12 and ap.error == r.error
    np.testing.assert_array_equal(ap.labels, r.labels)
    ap.add_proxies(3)
    ap.run(2)
    assert ap.num_proxies == 15
    assert r.k == 12  # the result is a snapshot


def test_timings_and_repr() -> None:
    r = vsamesh.partition(trimesh.creation.icosphere(2), k=8)
    assert r.seeding_s >= 0 and r.iterations_s >= 0
    assert "k=8" in repr(r) and "Proxies(k=8)" == repr(r.proxies)


def test_trimesh_round_trip() -> None:
    mesh = trimesh.creation.icosphere(3)
    r = vsamesh.partition(mesh, k=12, metric="l2")
    # the labels index trimesh's faces: color the partition and rebuild per-region meshes
    palette = np.random.default_rng(0).integers(0, 256, size=(r.k, 4), dtype=np.uint8)
    colored = mesh.copy()
    colored.visual.face_colors = palette[r.labels]
    np.testing.assert_array_equal(colored.visual.face_colors, palette[r.labels])
    parts = [mesh.submesh([np.flatnonzero(r.labels == label)], append=True) for label in range(r.k)]
    assert sum(len(p.faces) for p in parts) == len(mesh.faces)
    for label, part in enumerate(parts):
        assert part.area == pytest.approx(r.proxies.areas[label], rel=1e-12)
    assert region_pieces(mesh, r.labels) == r.k


def region_pieces(mesh: trimesh.Trimesh, labels: np.ndarray) -> int:
    """Number of edge-connected pieces of all regions (== k when every region is connected)."""
    parent = np.arange(len(labels))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return int(x)

    for a, b in mesh.face_adjacency:
        if labels[a] == labels[b]:
            parent[find(a)] = find(b)
    return len({find(x) for x in range(len(labels))})


@pytest.mark.parametrize("metric", METRICS)
def test_assign_boundary(metric: str) -> None:
    v, f = bumpy_sphere(10)
    flood = vsamesh.partition(v, f, k=30, metric=metric, teleport_every=0, assign="flood")
    r = vsamesh.partition(v, f, k=30, metric=metric, teleport_every=0, assign="boundary")
    check_result(r, len(f))
    assert len(r.history) == 20
    assert not np.array_equal(r.labels, flood.labels)
    # after its first iteration (a flood) boundary relaxation never raises the distortion
    steps = np.diff(r.history)
    assert steps.max() <= 1e-9 * r.history[0]
    again = vsamesh.partition(v, f, k=30, metric=metric, teleport_every=0, assign="boundary")
    np.testing.assert_array_equal(r.labels, again.labels)
    assert r.error == again.error
    with pytest.raises(vsamesh.OptionError, match="assignment"):
        vsamesh.partition(v, f, k=30, assign="fast")


def test_approximator_set_assignment() -> None:
    v, f = bumpy_sphere(8)
    ap = vsamesh.Approximator(v, f)
    assert ap.assignment == "flood"
    ap.set_assignment("boundary")
    assert ap.assignment == "boundary"
    ap.seed(12)
    first = ap.iterate()
    errors = [ap.iterate() for _ in range(5)]
    assert max(np.diff([first, *errors])) <= 1e-9 * first
    with pytest.raises(vsamesh.OptionError):
        ap.set_assignment("nope")
