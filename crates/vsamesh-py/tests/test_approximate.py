"""`vsamesh.approximate` and `Approximator.extract_mesh`: the output mesh (paper §4)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import trimesh
import vsamesh
import vsamesh._api
from conftest import REPO, bumpy_sphere, concat, cube, grid

FANDISK = REPO / "data" / "fandisk.obj"


@pytest.fixture(scope="module")
def fandisk() -> vsamesh.Mesh:
    return vsamesh.load(FANDISK)


def check_output(m: vsamesh.OutputMesh, k: int) -> None:
    v = m.validation
    assert v.ok and v.problems == ()
    assert m.vertices.dtype == np.float64 and m.vertices.ndim == 2 and m.vertices.shape[1] == 3
    assert m.anchors == len(m.vertices) == v.vertices
    assert m.indices.dtype == np.int64 and m.offsets.dtype == np.int64
    assert m.offsets[0] == 0 and m.offsets[-1] == len(m.indices)
    assert (np.diff(m.offsets) >= 3).all()
    assert m.num_polygons == len(m.labels) == v.faces
    assert m.labels.dtype == np.int32 and m.labels.min() >= 0 and m.labels.max() < k
    assert m.triangles.dtype == np.int64 and m.triangles.shape == (m.num_triangles, 3)
    assert m.triangle_labels.dtype == np.int32 and m.triangle_labels.shape == (m.num_triangles,)
    assert m.indices.min() >= 0 and m.indices.max() < len(m.vertices)
    assert m.triangles.max() < len(m.vertices)
    polys = m.polygons()
    assert len(polys) == m.num_polygons
    np.testing.assert_array_equal(np.concatenate(polys), m.indices)
    # every proxy has polygons and triangles
    assert set(np.unique(m.labels)) == set(range(k)) == set(np.unique(m.triangle_labels))
    assert m.meshing_s >= 0 and m.max_anchor_displacement >= 0
    stages = ("anchors_s", "triangulation_s", "polygons_s", "validation_s")
    assert sorted(m.meshing_stages) == sorted(stages)
    assert all(m.meshing_stages[s] >= 0 for s in stages)
    assert sum(m.meshing_stages.values()) <= m.meshing_s + 1e-6


def test_approximate_fandisk(fandisk: vsamesh.Mesh) -> None:
    r = vsamesh.approximate(fandisk, k=50)
    assert isinstance(r, vsamesh.Approximation) and isinstance(r, vsamesh.Partition)
    check_output(r.mesh, 50)
    v = r.mesh.validation
    assert v.closed and v.manifold and v.oriented and v.components == 1 and v.boundary_loops == 0
    assert v.signed_volume > 0
    # the partition part is exactly partition()'s
    p = vsamesh.partition(fandisk, k=50)
    np.testing.assert_array_equal(r.labels, p.labels)
    assert r.error == p.error
    # and the output was built from that partition, unchanged
    np.testing.assert_array_equal(r.mesh.input_labels, p.labels)
    assert r.mesh.relabelled_faces == 0
    # a concise mesh: far fewer faces than the input, close to it
    assert r.mesh.num_polygons < 150
    d = vsamesh.eval.hausdorff(fandisk, r.mesh, samples=20_000)
    assert d.hausdorff_relative < 0.05
    t = r.to_trimesh()
    assert t.is_watertight and t.is_winding_consistent
    polygon = t.face_attributes["polygon"]
    np.testing.assert_array_equal(t.face_attributes["proxy"], r.mesh.labels[polygon])
    # the validator measures the (slightly non-planar) polygons, trimesh the triangles
    assert t.volume == pytest.approx(v.signed_volume, rel=1e-2)
    assert "valid=True" in repr(r) and "polygons=" in repr(r.mesh)


def test_more_proxies_finer_mesh(fandisk: vsamesh.Mesh) -> None:
    coarse = vsamesh.approximate(fandisk, k=20)
    fine = vsamesh.approximate(fandisk, k=150)
    assert fine.mesh.anchors > coarse.mesh.anchors
    a = vsamesh.eval.hausdorff(fandisk, coarse.mesh, samples=20_000)
    b = vsamesh.eval.hausdorff(fandisk, fine.mesh, samples=20_000)
    assert b.mean < a.mean


def test_meshing_options(fandisk: vsamesh.Mesh) -> None:
    ap = vsamesh.partition(fandisk, k=40).approximator
    base = ap.extract_mesh()
    finer = ap.extract_mesh(chord_threshold=0.05)
    assert finer.anchors > base.anchors
    dist = ap.extract_mesh(chord_criterion="distance", chord_threshold=0.001)
    assert dist.anchors > base.anchors
    strict = ap.extract_mesh(polygon_angle=1.0)
    assert strict.num_polygons > base.num_polygons
    no_flips = ap.extract_mesh(flip_edges=False)
    assert no_flips.refinement.flips == 0 and base.refinement.flips > 0
    quadric = ap.extract_mesh(placement="quadric")
    assert quadric.refinement.placed_vertices > 0 and base.refinement.placed_vertices == 0
    assert not np.array_equal(quadric.vertices, base.vertices)
    for m in (base, finer, dist, strict, no_flips, quadric):
        check_output(m, 40)


def test_extract_mesh_after_edits() -> None:
    ap = vsamesh.Approximator(trimesh.creation.icosphere(4), metric="l2")
    with pytest.raises(vsamesh.ApproxError, match="call seed first"):
        ap.extract_mesh()
    ap.seed(30)
    ap.run(5)
    ap.merge_best()
    ap.split(0)
    ap.add_proxies(4)
    check_output(ap.extract_mesh(), ap.num_proxies)
    assert ap.num_proxies == 34


def test_open_and_disconnected_inputs() -> None:
    r = vsamesh.approximate(*grid(8), k=4)
    check_output(r.mesh, 4)
    assert r.mesh.validation.boundary_loops == 1 and not r.mesh.validation.closed
    two = vsamesh.approximate(*concat(bumpy_sphere(6), cube(3)), k=20)
    check_output(two.mesh, 20)
    assert two.mesh.validation.components == 2


def test_cube_k6_is_a_box() -> None:
    r = vsamesh.approximate(*cube(4), k=6)
    check_output(r.mesh, 6)
    assert r.mesh.num_polygons == 6 and len(r.mesh.vertices) == 8
    np.testing.assert_array_equal(np.diff(r.mesh.offsets), 4)
    np.testing.assert_allclose(np.sort(np.unique(r.mesh.vertices)), [0.0, 1.0], atol=1e-12)


def test_meshing_errors() -> None:
    # (a single proxy on a closed component is no longer an error: meshing splits it)
    v, f = bumpy_sphere(4)
    with pytest.raises(vsamesh.OptionError, match="unknown chord_criterion"):
        vsamesh.approximate(v, f, k=10, chord_criterion="angle")
    with pytest.raises(vsamesh.OptionError, match="chord threshold = -1 is invalid"):
        vsamesh.approximate(v, f, k=10, chord_threshold=-1.0)
    with pytest.raises(
        vsamesh.OptionError, match=r"polygon angle = 95 is invalid: degrees in \[0, 90\)"
    ):
        vsamesh.approximate(v, f, k=10, polygon_angle=95.0)
    with pytest.raises(vsamesh.OptionError, match="polygon_angle must be a number"):
        vsamesh.approximate(v, f, k=10, polygon_angle="wide")
    with pytest.raises(vsamesh.OptionError, match='unknown placement "middle"'):
        vsamesh.approximate(v, f, k=10, placement="middle")


def test_invalid_output_is_refused_unless_allowed(monkeypatch: pytest.MonkeyPatch) -> None:
    real = vsamesh._api.OutputMesh._from_dict

    def broken(d: dict) -> vsamesh.OutputMesh:  # type: ignore[type-arg]
        m = real(d)
        return dataclasses.replace(
            m, validation=dataclasses.replace(m.validation, ok=False, problems=("2 flipped faces",))
        )

    monkeypatch.setattr(vsamesh._api.OutputMesh, "_from_dict", staticmethod(broken))
    v, f = bumpy_sphere(4)
    with pytest.raises(vsamesh.MeshingError, match=r"failed validation \(2 flipped faces\)"):
        vsamesh.approximate(v, f, k=10)
    r = vsamesh.approximate(v, f, k=10, allow_invalid=True)
    assert not r.mesh.validation.ok


def test_deterministic(fandisk: vsamesh.Mesh) -> None:
    a = vsamesh.approximate(fandisk, k=60, seeding="random", seed=4)
    b = vsamesh.approximate(fandisk, k=60, seeding="random", seed=4)
    for name in ("vertices", "indices", "offsets", "labels", "triangles", "triangle_labels"):
        np.testing.assert_array_equal(getattr(a.mesh, name), getattr(b.mesh, name))


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".off"])
def test_save_output_mesh(fandisk: vsamesh.Mesh, tmp_path: Path, suffix: str) -> None:
    m = vsamesh.approximate(fandisk, k=30).mesh
    path = tmp_path / f"out{suffix}"
    assert m.save(path) == suffix[1:]
    back = vsamesh.load(path, repair=False)
    np.testing.assert_array_equal(back.vertices, m.vertices)
    tris, polygon = m.polygon_triangles()
    if suffix == ".ply":
        # polygons of mixed sizes: triangles by default, each naming its polygon
        assert back.file_faces == len(tris)
        np.testing.assert_array_equal(back.faces, tris)
        assert back.labels is not None
        np.testing.assert_array_equal(back.labels, m.labels[polygon])
    else:
        assert back.file_faces == m.num_polygons
    kept = tmp_path / f"poly{suffix}"
    m.save(kept, triangles=False)
    assert vsamesh.load(kept, repair=False).file_faces == m.num_polygons
    tri = tmp_path / f"tri{suffix}"
    m.save(tri, triangles=True, ply_encoding="ascii")
    back = vsamesh.load(tri, repair=False)
    np.testing.assert_array_equal(back.faces, tris)
    if suffix == ".ply":
        np.testing.assert_array_equal(back.labels, m.labels[polygon])


def test_output_mesh_is_a_mesh(fandisk: vsamesh.Mesh) -> None:
    m = vsamesh.approximate(fandisk, k=30).mesh
    # its triangles can be fed back anywhere a mesh goes
    again = vsamesh.partition(m, k=10)
    assert again.labels.shape == (m.num_triangles,)
    d = vsamesh.eval.hausdorff(m, (m.vertices, m.triangles), samples=1000)
    assert d.hausdorff_relative < 1e-12
