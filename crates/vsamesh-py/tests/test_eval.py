"""`vsamesh.eval`: Hausdorff distances against closed forms, distortion against the partition."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import vsamesh
from conftest import REPO, bumpy_sphere, cube, grid


def translated(
    mesh: tuple[np.ndarray, np.ndarray], offset: list[float]
) -> tuple[np.ndarray, np.ndarray]:
    return mesh[0] + offset, mesh[1]


def test_identical_meshes() -> None:
    m = trimesh.creation.icosphere(3)
    d = vsamesh.eval.hausdorff(m, m, samples=5000)
    assert max(d.hausdorff, d.mean, d.rms) < 1e-15  # rounding of the closest-point computation
    assert d.a_to_b.samples == 5000 and d.a_to_b.vertex_samples == len(m.vertices)
    assert d.a_to_b.edge_samples == 5000 and d.sampling == "metro"
    assert d.diagonal == pytest.approx(np.linalg.norm(m.bounds[1] - m.bounds[0]))


def test_parallel_planes_closed_form() -> None:
    a = grid(4)
    b = translated(grid(4), [0.0, 0.0, 0.25])
    d = vsamesh.eval.hausdorff(a, b, samples=2000)
    assert d.hausdorff == pytest.approx(0.25, rel=1e-12)
    assert d.mean == pytest.approx(0.25, rel=1e-12) and d.rms == pytest.approx(0.25, rel=1e-12)
    assert d.hausdorff_relative == pytest.approx(0.25 / np.sqrt(2), rel=1e-12)


def test_upper_bound() -> None:
    a = grid(4)
    b = translated(grid(4), [0.0, 0.0, 0.25])
    d = vsamesh.eval.hausdorff(a, b, samples=2000)
    assert d.hausdorff_upper is None and d.a_to_b.max_upper is None and d.upper_converged is None
    u = vsamesh.eval.hausdorff(a, b, samples=2000, upper_bound=True)
    assert u.hausdorff_upper == pytest.approx(0.25, rel=1e-12) and u.upper_converged
    assert u.hausdorff_upper_relative == pytest.approx(0.25 / np.sqrt(2), rel=1e-12)
    s = vsamesh.eval.hausdorff(bumpy_sphere(8), trimesh.creation.icosphere(2), upper_bound=True)
    assert s.hausdorff <= s.hausdorff_upper <= 1.01 * s.hausdorff + 1e-15
    assert s.a_to_b.max_upper is not None and s.a_to_b.max <= s.a_to_b.max_upper


def test_shifted_plane_one_sided() -> None:
    # B is A shifted sideways by 0.5 within its plane: from A's far strip to B is up to 0.5
    a = grid(8)
    b = translated(grid(8), [0.5, 0.0, 0.0])
    d = vsamesh.eval.hausdorff(a, b, samples=20000)
    assert d.a_to_b.max == pytest.approx(0.5, rel=1e-12)  # the vertices at x = 0
    assert d.b_to_a.max == pytest.approx(0.5, rel=1e-12)
    # half of each square is covered by the other: mean = ∫ distance = 0.5 · 0.25 = 0.125
    assert d.a_to_b.mean == pytest.approx(0.125, rel=0.02)
    assert d.a_to_b.max_at.shape == (3,)
    assert d.a_to_b.max_at[0] == pytest.approx(0.0)
    no_vertices = vsamesh.eval.hausdorff(a, b, samples=20000, include_vertices=False)
    assert no_vertices.a_to_b.vertex_samples == 0
    assert no_vertices.a_to_b.max <= 0.5


def test_sampling_metro_and_faces() -> None:
    # a square pyramid of height 1 over the unit square: the apex (a vertex) is the farthest
    # point; face samples come close to it, the vertex sample reaches it (and the search along
    # the edges around the largest edge samples, up to rounding)
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]], dtype=float)
    f = np.array([[0, 2, 1], [0, 3, 2], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    square = grid(4)
    metro = vsamesh.eval.hausdorff((v, f), square, samples=5000)
    assert metro.a_to_b.max == 1.0 and metro.a_to_b.max_on == "vertex"
    np.testing.assert_array_equal(metro.a_to_b.max_at, [0.5, 0.5, 1.0])
    faces = vsamesh.eval.hausdorff((v, f), square, samples=5000, sampling="faces")
    assert faces.sampling == "faces" and faces.a_to_b.edge_samples == 0
    assert faces.a_to_b.max == 1.0  # the vertices are still samples
    bare = vsamesh.eval.hausdorff(
        (v, f), square, samples=5000, sampling="faces", include_vertices=False
    )
    assert 0.9 < bare.a_to_b.max < 1.0 and bare.a_to_b.max_on == "face"
    edges = vsamesh.eval.hausdorff((v, f), square, samples=5000, include_vertices=False)
    assert edges.a_to_b.max == pytest.approx(1.0, abs=1e-15) and edges.a_to_b.max_on == "edge"
    # the means are over the face samples in both samplings
    assert metro.mean == faces.mean and metro.rms == faces.rms
    with pytest.raises(vsamesh.OptionError, match="unknown sampling"):
        vsamesh.eval.hausdorff((v, f), square, sampling="edges")
    with pytest.raises(vsamesh.OptionError, match="sampling must be a string"):
        vsamesh.eval.hausdorff((v, f), square, sampling=1)


def test_deterministic_and_seeded() -> None:
    a, b = bumpy_sphere(8), trimesh.creation.icosphere(3)
    x = vsamesh.eval.hausdorff(a, b, samples=3000, seed=1)
    y = vsamesh.eval.hausdorff(a, b, samples=3000, seed=1)
    z = vsamesh.eval.hausdorff(a, b, samples=3000, seed=2)
    assert x.mean == y.mean and x.hausdorff == y.hausdorff
    assert x.mean != z.mean


def test_hausdorff_errors() -> None:
    flat = (np.zeros((3, 3)), np.array([[0, 1, 2]]))
    with pytest.raises(vsamesh.EvalError, match="surface area"):
        vsamesh.eval.hausdorff(cube(1), flat)
    with pytest.raises(vsamesh.OptionError, match="samples"):
        vsamesh.eval.hausdorff(cube(1), cube(1), samples=0)
    with pytest.raises(vsamesh.MeshError, match="vertices must have shape"):
        vsamesh.eval.hausdorff(cube(1), (np.zeros((3, 2)), [[0, 1, 2]]))


@pytest.mark.parametrize("metric", ["l21", "l2"])
def test_distortion_equals_partition_error(metric: str) -> None:
    m = vsamesh.load(REPO / "data" / "fandisk.obj")
    r = vsamesh.partition(m, k=40, metric=metric)
    d = vsamesh.eval.distortion(m, labels=r.labels, metric=metric)
    assert d.metric == metric
    assert d.error == pytest.approx(r.error, rel=1e-9)
    np.testing.assert_array_equal(d.region_labels, np.arange(40))
    np.testing.assert_array_equal(d.face_counts, r.proxies.face_counts)
    np.testing.assert_allclose(d.areas, r.proxies.areas, rtol=1e-12)
    np.testing.assert_allclose(d.errors, r.proxies.errors, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(np.abs((d.normals * r.proxies.normals).sum(axis=1)), 1.0, atol=1e-9)
    assert d.area == pytest.approx(m.to_trimesh().area, rel=1e-12)


def test_distortion_any_label_values() -> None:
    v, f = cube(3)
    side = np.argmax(np.abs(trimesh.Trimesh(v, f, process=False).face_normals), axis=1)
    sign = trimesh.Trimesh(v, f, process=False).face_normals.sum(axis=1) > 0
    labels = (side * 2 + sign) * 7 + 100
    d = vsamesh.eval.distortion(v, f, labels=labels)
    assert d.error < 1e-12
    np.testing.assert_array_equal(d.region_labels, np.unique(labels))
    one = vsamesh.eval.distortion(v, f, labels=np.zeros(len(f), dtype=np.uint8), metric="l2")
    assert one.error > 0 and len(one.region_labels) == 1


def test_distortion_errors() -> None:
    v, f = cube(1)
    with pytest.raises(vsamesh.EvalError, match="expected 12 labels"):
        vsamesh.eval.distortion(v, f, labels=np.zeros(11, dtype=int))
    with pytest.raises(vsamesh.OptionError, match=r"labels must be in \[0, 2\*\*32\)"):
        vsamesh.eval.distortion(v, f, labels=np.full(12, -1))
    with pytest.raises(vsamesh.OptionError, match="integer array"):
        vsamesh.eval.distortion(v, f, labels=np.zeros(12))
    with pytest.raises(vsamesh.OptionError, match=r"shape \(F,\)"):
        vsamesh.eval.distortion(v, f, labels=np.zeros((12, 1), dtype=int))
    with pytest.raises(vsamesh.OptionError, match="unknown metric"):
        vsamesh.eval.distortion(v, f, labels=np.zeros(12, dtype=int), metric="l1")
