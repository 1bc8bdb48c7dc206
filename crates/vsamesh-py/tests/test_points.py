"""vsamesh.partition_points: numpy in and out, closed-form answers, bad inputs."""

from __future__ import annotations

import doctest

import numpy as np
import pytest
import vsamesh
import vsamesh._points


def cube(m: int = 10) -> np.ndarray:
    g = (np.arange(m) + 0.5) / m
    u, v = [a.ravel() for a in np.meshgrid(g, g)]
    o, l = np.zeros_like(u), np.ones_like(u)
    faces = [np.c_[s, u, v] for s in (o, l)] + [np.c_[u, s, v] for s in (o, l)]
    return np.vstack(faces + [np.c_[u, v, s] for s in (o, l)])


def test_docstring_example() -> None:
    result = doctest.testmod(vsamesh._points, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_cube_gives_six_exact_planes_with_shapes_and_dtypes() -> None:
    pts = cube(10)
    r = vsamesh.partition_points(pts, k=6, metric="l2")
    assert r.k == 6
    assert r.labels.shape == (600,) and r.labels.dtype == np.int32
    assert r.normals.shape == (600, 3) and r.areas.shape == (600,)
    assert r.centers.shape == (6, 3) and r.proxy_normals.shape == (6, 3)
    assert np.all(r.rms < 1e-9) and r.error < 1e-12
    assert list(r.point_counts) == [100] * 6
    assert all(e.shape == (4, 3) for e in r.extents)
    assert np.allclose(r.extent_areas, 0.9**2)
    # every face is one region
    assert all(len(set(r.labels[f * 100 : (f + 1) * 100])) == 1 for f in range(6))
    assert r.estimated_normals and r.duplicates == 0


def test_given_normals_and_noisy_plane_rms() -> None:
    rng = np.random.default_rng(0)
    sigma = 0.002
    pts = np.c_[rng.random((20000, 2)), sigma * rng.standard_normal(20000)]
    r = vsamesh.partition_points(pts, normals=np.tile([0.0, 0.0, 2.0], (20000, 1)), k=1)
    assert not r.estimated_normals
    assert abs(r.rms[0] / sigma - 1) < 0.03
    np.testing.assert_allclose(r.normals, np.tile([0.0, 0.0, 1.0], (20000, 1)))


def test_open3d_style_objects_threads_and_determinism() -> None:
    class Cloud:
        points = cube(8) + 0.001 * np.random.default_rng(1).standard_normal((384, 3))

    a = vsamesh.partition_points(Cloud(), k=7, threads=1)
    b = vsamesh.partition_points(Cloud.points, k=7, threads=2)
    assert np.array_equal(a.labels, b.labels) and a.error == b.error


@pytest.mark.parametrize(
    "kwargs, exc, text",
    [
        ({"points": [[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]}, vsamesh.MeshError, "non-finite"),
        ({"points": [[1.0, 2.0, 3.0]]}, vsamesh.MeshError, "at least 3 distinct points"),
        ({"points": [[1.0, 2.0, 3.0]] * 20}, vsamesh.MeshError, "1 distinct position"),
        ({"points": [[i, i, i] for i in range(20)]}, vsamesh.MeshError, "collinear"),
        ({"points": np.zeros((5, 2))}, vsamesh.MeshError, "shape (P, 3)"),
        ({"points": cube(4), "k": 97}, vsamesh.OptionError, "exceeds the number of distinct"),
        ({"points": cube(4), "k": 6, "neighbors": 96}, vsamesh.OptionError, "neighbors = 96"),
        ({"points": cube(4), "k": 6, "weights": [1.0]}, vsamesh.OptionError, "one per point"),
        ({"points": cube(4), "normals": np.zeros((96, 3))}, vsamesh.MeshError, "non-zero"),
        ({"points": cube(4), "metric": "l3"}, vsamesh.OptionError, "unknown metric"),
    ],
)
def test_bad_inputs_raise_clear_errors(kwargs: dict, exc: type, text: str) -> None:
    args = dict(kwargs)
    pts = args.pop("points")
    with pytest.raises(exc, match=None) as info:
        vsamesh.partition_points(pts, **args)
    assert text in str(info.value)


def test_duplicates_share_labels() -> None:
    pts = cube(6)
    r = vsamesh.partition_points(np.vstack([pts, pts]), k=6, metric="l2")
    assert r.duplicates == len(pts)
    assert np.array_equal(r.labels[: len(pts)], r.labels[len(pts) :])
