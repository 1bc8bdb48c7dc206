"""Bad arrays and options raise the documented exception classes with clear messages."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import vsamesh
from conftest import cube, grid


@pytest.fixture
def mesh() -> tuple[np.ndarray, np.ndarray]:
    return cube(2)


ERRORS = [
    vsamesh.MeshError,
    vsamesh.RepairError,
    vsamesh.OptionError,
    vsamesh.ApproxError,
    vsamesh.MeshingError,
    vsamesh.EvalError,
    vsamesh.IoError,
    vsamesh.InternalError,
]


def test_hierarchy() -> None:
    for cls in ERRORS:
        assert issubclass(cls, vsamesh.VsameshError)
        base = {vsamesh.IoError: OSError, vsamesh.InternalError: RuntimeError}.get(cls, ValueError)
        assert issubclass(cls, base)
    assert issubclass(vsamesh.RepairError, vsamesh.MeshError)
    assert not issubclass(vsamesh.VsameshError, ValueError)
    assert issubclass(vsamesh.VsameshError, Exception)
    # one class per kind: none of the others is a subclass of another
    kinds = [c for c in ERRORS if c is not vsamesh.RepairError]
    for a in kinds:
        for b in kinds:
            assert a is b or not issubclass(a, b)


@pytest.mark.parametrize(
    ("vertices", "match"),
    [
        (np.zeros((4, 2)), r"vertices must have shape \(V, 3\), got \(4, 2\)"),
        (np.zeros(12), r"vertices must have shape \(V, 3\), got \(12,\)"),
        (np.zeros((2, 4, 3)), r"shape \(V, 3\)"),
        (np.zeros((8, 3), dtype=np.complex128), "float or integer array, got dtype complex128"),
        (np.zeros((8, 3), dtype=bool), "got dtype bool"),
        (np.full((8, 3), "a"), "got dtype <U1"),
        (np.zeros((8, 3), dtype=object), "got dtype object"),
        ([[0, 0, 0], [1, 0]], "not a rectangular array"),
        (np.full((26, 3), 2**60 + 1, dtype=np.int64), "beyond 2\\*\\*53"),
    ],
)
def test_bad_vertices(mesh: Any, vertices: Any, match: str) -> None:
    with pytest.raises(vsamesh.MeshError, match=match):
        vsamesh.partition(vertices, mesh[1], k=6)


def test_longdouble_vertices_refused(mesh: Any) -> None:
    v = mesh[0].astype(np.longdouble)
    if np.finfo(np.longdouble).eps == np.finfo(np.float64).eps:
        pytest.skip("longdouble is float64 on this platform")
    with pytest.raises(vsamesh.MeshError, match="without loss"):
        vsamesh.partition(v, mesh[1], k=6)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_vertices(mesh: Any, bad: float) -> None:
    v = mesh[0].copy()
    v[5, 2] = bad
    with pytest.raises(vsamesh.MeshError, match="vertex 5 has a non-finite coordinate"):
        vsamesh.partition(v, mesh[1], k=6)
    with pytest.raises(vsamesh.MeshError, match="vertex 5"):
        vsamesh.Approximator(v, mesh[1])


@pytest.mark.parametrize(
    ("faces", "match"),
    [
        (np.zeros((4, 4), dtype=np.int64), r"faces must have shape \(F, 3\), got \(4, 4\)"),
        (np.array([], dtype=np.int64), r"faces must have shape \(F, 3\), got \(0,\)"),
        (np.array([[0, 1, 2.5]]), r"face 0 has a non-integer vertex index: \[0.0, 1.0, 2.5\]"),
        (np.array([[0, 1, 2], [0, 1, np.nan]]), "face 1 has a non-integer vertex index"),
        (np.array([[0, 1, 2]], dtype=bool), "integer array, got dtype bool"),
        (np.array([[0, 1, 2], [1, 2, -1]]), r"face 1 has a negative vertex index: \[1, 2, -1\]"),
        (
            np.array([[0, 1, 2], [3, 4, 5], [1, 2, 26]]),
            "face 2 refers to vertex 26, but there are only 26 vertices",
        ),
        (np.array([[0, 1, 2**40]]), "face 0 refers to vertex 1099511627776"),
        (np.array([[0, 1, 2**63 + 5]], dtype=np.uint64), "face 0 refers to vertex"),
    ],
)
def test_bad_faces(mesh: Any, faces: Any, match: str) -> None:
    with pytest.raises(vsamesh.MeshError, match=match):
        vsamesh.partition(mesh[0], faces, k=1)
    with pytest.raises(vsamesh.MeshError, match=match):
        vsamesh.Approximator(mesh[0], faces)


def test_empty_mesh() -> None:
    with pytest.raises(vsamesh.MeshError, match="empty"):
        vsamesh.partition(np.zeros((3, 3)), np.zeros((0, 3), dtype=np.int64), k=1)
    with pytest.raises(vsamesh.MeshError, match="empty"):
        vsamesh.partition(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), k=1)


def test_repeated_vertex_in_face(mesh: Any) -> None:
    f = mesh[1].copy()
    f[3] = [4, 4, 7]
    with pytest.raises(vsamesh.MeshError, match=r"face 3 repeats a vertex: \[4, 4, 7\]"):
        vsamesh.partition(mesh[0], f, k=6)


def test_not_a_mesh() -> None:
    with pytest.raises(vsamesh.MeshError, match=r"\.vertices and \.faces"):
        vsamesh.partition(object())
    with pytest.raises(vsamesh.MeshError, match=r"\.vertices and \.faces"):
        vsamesh.partition(np.zeros((3, 3)))


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"k": 0}, "k = 0 is invalid: expected an integer >= 1"),
        ({"k": -3}, "k = -3 is invalid"),
        ({"k": 49}, r"k = 49 exceeds the number of faces \(48\)"),
        ({"k": 2.0}, "k must be an integer, got 2.0"),
        ({"k": True}, "k must be an integer, got True"),
        ({"k": "6"}, "k must be an integer"),
        ({"metric": "l3"}, 'unknown metric "l3"'),
        ({"metric": 2}, "metric must be a string"),
        ({"seeding": "best"}, 'unknown seeding "best"'),
        ({"seed": -1}, "seed = -1 is invalid"),
        ({"seed": 2**64}, "seed = 18446744073709551616 is invalid"),
        ({"iterations": -1}, "iterations = -1 is invalid"),
        ({"iterations": 1.5}, "iterations must be an integer"),
        ({"teleport_every": -2}, "teleport_every = -2 is invalid"),
        ({"teleport_max": 0}, "teleport_max = 0 is invalid: expected an integer >= 1"),
        (
            {"smooth_normals": True, "smooth_angle": 0.0},
            r"smooth_angle = 0 is invalid: expected a number in \(0, 180\]",
        ),
        ({"smooth_normals": True, "smooth_faces": 0}, "smooth_faces = 0 is invalid"),
        ({"refine_iterations": None}, "refine_iterations must be an integer"),
        ({"tolerance": -0.1}, "tolerance = -0.1 is invalid"),
        ({"tolerance": float("nan")}, "tolerance = NaN is invalid"),
        ({"tolerance": "small"}, "tolerance must be a number"),
        ({"max_error": -1}, "max_error = -1 is invalid"),
        ({"weights": np.ones(47)}, r"expected 48 weights \(one per face\), got 47"),
        ({"weights": np.ones((48, 1))}, r"weights must have shape \(F,\), got \(48, 1\)"),
        ({"weights": np.full(48, -1.0)}, "weight of face 0 is -1; weights must be finite and >= 0"),
        ({"weights": np.r_[np.ones(47), np.nan]}, "weight of face 47 is NaN"),
        ({"weights": ["a"] * 48}, "weights must be a float array"),
    ],
)
def test_bad_options(mesh: Any, options: dict[str, Any], match: str) -> None:
    with pytest.raises(vsamesh.OptionError, match=match):
        vsamesh.partition(mesh[0], mesh[1], **options)


def test_numpy_integers_accepted(mesh: Any) -> None:
    r = vsamesh.partition(mesh[0], mesh[1], k=np.int64(6), seed=np.uint64(3), iterations=np.int8(2))
    assert r.k == 6 and len(r.history) == 2


def test_unknown_keyword(mesh: Any) -> None:
    with pytest.raises(TypeError):
        vsamesh.partition(mesh[0], mesh[1], kk=3)  # type: ignore[call-arg]


def test_option_names_are_case_insensitive(mesh: Any) -> None:
    r = vsamesh.partition(mesh[0], mesh[1], k=6, metric="L2", seeding="Random")
    assert r.metric == "l2"
    assert vsamesh.partition(*grid(2), k=1, metric="L2,1").metric == "l21"
    assert vsamesh.partition(*grid(2), k=1, seeding="farthest").k == 1


def test_approximator_state_errors(mesh: Any) -> None:
    ap = vsamesh.Approximator(*mesh)
    for call in (
        ap.iterate,
        lambda: ap.run(2),
        ap.teleport,
        ap.add_proxies,
        ap.merge_best,
        lambda: ap.run_to_convergence(0.1, 5),
    ):
        with pytest.raises(vsamesh.ApproxError, match="call seed first"):
            call()
    with pytest.raises(vsamesh.ApproxError, match="call seed first"):
        ap.split_regions([0])
    ap.seed(6)
    with pytest.raises(vsamesh.ApproxError, match="no proxy 6: there are 6"):
        ap.split(6)
    with pytest.raises(vsamesh.ApproxError, match="no proxy 7: there are 6"):
        ap.split_regions([0, 7])
    assert ap.num_proxies == 6
    with pytest.raises(vsamesh.ApproxError, match="no proxy 9"):
        ap.merge(0, 9)
    pairs = {tuple(p) for p in ap.adjacent_regions().tolist()}
    i, j = next((i, j) for i in range(6) for j in range(i + 1, 6) if (i, j) not in pairs)
    with pytest.raises(vsamesh.ApproxError, match=f"regions {i} and {j} are not adjacent"):
        ap.merge(i, j)
    with pytest.raises(vsamesh.OptionError, match="k = 49 exceeds"):
        ap.seed(49)
    with pytest.raises(vsamesh.OptionError, match="unknown seeding"):
        ap.seed(6, method="nope")
    with pytest.raises(vsamesh.ApproxError, match="no face 48: there are 48"):
        ap.seed_faces([0, 48])
    with pytest.raises(vsamesh.ApproxError, match="invalid seeds"):
        ap.seed_faces([3, 3])
    with pytest.raises(vsamesh.OptionError, match="tolerance = -1 is invalid"):
        ap.run_to_convergence(-1.0, 3)
    with pytest.raises(vsamesh.OptionError, match="expected 48 weights"):
        ap.set_weights(np.ones(3))
    with pytest.raises(vsamesh.OptionError, match="n = -1 is invalid"):
        ap.add_proxies(-1)


def test_cannot_split_single_face() -> None:
    v, f = grid(1)  # two triangles
    ap = vsamesh.Approximator(v, f)
    ap.seed(2)
    with pytest.raises(vsamesh.ApproxError, match="region 0 has a single face"):
        ap.split(0)


def test_seed_faces_needs_every_component() -> None:
    from conftest import concat

    ap = vsamesh.Approximator(*concat(cube(1), cube(1)))
    with pytest.raises(vsamesh.ApproxError, match="invalid seeds"):
        ap.seed_faces([0, 1])
    ap.seed_faces([0, 12])
    assert ap.num_proxies == 2
