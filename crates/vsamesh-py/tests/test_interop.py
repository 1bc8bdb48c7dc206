"""The files vsamesh writes open in the tools users have: every row of the README's reader
table (crates/vsamesh-py/README.md, "Interop") is checked here by loading the file in that
reader; plus the trimesh and Open3D converters and the glTF structure."""

from __future__ import annotations

import os
import struct
import warnings
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
import trimesh
import vsamesh
from conftest import REPO


def _require(name: str) -> Any:
    """The optional reader `name`; in CI (CI=true) its absence is a failure, not a skip."""
    try:
        return __import__(name)
    except ImportError:
        if os.environ.get("CI") == "true":
            pytest.fail(f"{name} is not installed (crates/vsamesh-py/scripts/test.sh installs it)")
        pytest.skip(f"{name} is not installed")


@pytest.fixture(scope="module")
def result() -> vsamesh.Approximation:
    return vsamesh.approximate(vsamesh.load(REPO / "data" / "fandisk.obj"), k=50)


def faces_trimesh(path: Path) -> int:
    loaded = trimesh.load(path, process=False)
    if isinstance(loaded, trimesh.Scene):
        return sum(len(g.faces) for g in loaded.geometry.values())
    return len(loaded.faces)


def faces_open3d(path: Path) -> int:
    o3d = _require("open3d")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return len(o3d.io.read_triangle_mesh(str(path)).triangles)


def faces_pymeshlab(path: Path) -> int:
    pymeshlab = _require("pymeshlab")
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    return int(ms.current_mesh().face_number())


READERS: dict[str, Callable[[Path], int]] = {
    "trimesh": faces_trimesh,
    "open3d": faces_open3d,
    "pymeshlab": faces_pymeshlab,
}

# (file, save options, reader, reads every triangle) — the README table, row by row
TABLE = [
    ("out.ply", {}, "trimesh", True),
    ("out.ply", {}, "open3d", True),
    ("out.ply", {}, "pymeshlab", True),
    ("out.ply", {"triangles": False}, "trimesh", False),
    ("out.ply", {"triangles": False}, "open3d", True),
    ("out.ply", {"triangles": False}, "pymeshlab", True),
    ("out.obj", {}, "trimesh", True),
    ("out.obj", {}, "open3d", False),
    ("out.obj", {}, "pymeshlab", True),
    ("out.obj", {"triangles": True}, "open3d", True),
    ("out.off", {}, "trimesh", False),
    ("out.off", {}, "open3d", True),
    ("out.off", {}, "pymeshlab", True),
    ("out.off", {"triangles": True}, "trimesh", True),
    ("out.glb", {}, "trimesh", True),
    ("out.glb", {}, "open3d", True),
    ("out.glb", {}, "pymeshlab", True),
]


@pytest.mark.parametrize(
    "name,options,reader,works",
    TABLE,
    ids=[f"{n}{'-' + '-'.join(f'{k}={v}' for k, v in o.items()) if o else ''}-{r}"
         for n, o, r, _ in TABLE],
)
def test_reader_table(
    result: vsamesh.Approximation,
    tmp_path: Path,
    name: str,
    options: dict[str, Any],
    reader: str,
    works: bool,
) -> None:
    path = tmp_path / name
    result.mesh.save(path, **options)
    triangles = len(result.mesh.polygon_triangles()[0])
    try:
        count = READERS[reader](path)
    except Exception as e:  # a reader refusing the file is what "does not work" means
        assert not works, f"{reader} cannot read {name} {options}: {e}"
        return
    if works:
        assert count == triangles, f"{reader} read {count} of {triangles} triangles"
    else:
        assert count != triangles, f"{reader} now reads {name} {options}: update the table"


def test_readme_ply_opens_in_trimesh_with_every_face(
    result: vsamesh.Approximation, tmp_path: Path
) -> None:
    path = tmp_path / "fandisk-50.ply"
    result.mesh.save(path)
    t = trimesh.load(path, process=False)
    tris, polygon = result.mesh.polygon_triangles()
    assert len(t.faces) == len(tris)
    data = t.metadata["_ply_raw"]["face"]["data"]
    np.testing.assert_array_equal(data["polygon"], polygon)
    np.testing.assert_array_equal(data["proxy"], result.mesh.labels[polygon])
    assert set(data["polygon"]) == set(range(result.mesh.num_polygons))


def test_glb_structure_attributes_and_colours(
    result: vsamesh.Approximation, tmp_path: Path
) -> None:
    pygltflib = _require("pygltflib")
    path = tmp_path / "out.glb"
    assert result.mesh.save(path) == "glb"
    g = pygltflib.GLTF2().load(str(path))
    assert g.asset.version == "2.0" and len(g.meshes) == 1 and g.scene == 0
    prim = g.meshes[0].primitives[0]
    assert prim.mode == pygltflib.TRIANGLES
    blob = g.binary_blob()
    assert len(blob) == g.buffers[0].byteLength

    def read(index: int, dtype: str, width: int) -> np.ndarray:
        a = g.accessors[index]
        view = g.bufferViews[a.bufferView]
        assert view.byteOffset % 4 == 0
        start = view.byteOffset + (a.byteOffset or 0)
        n = a.count * width
        return np.frombuffer(blob, dtype=dtype, count=n, offset=start).reshape(a.count, width)

    pos = read(prim.attributes.POSITION, "<f4", 3)
    a = g.accessors[prim.attributes.POSITION]
    np.testing.assert_allclose(pos.min(axis=0), a.min)
    np.testing.assert_allclose(pos.max(axis=0), a.max)
    proxy = read(prim.attributes._PROXY, "<f4", 1)[:, 0]  # type: ignore[attr-defined]
    color = read(prim.attributes.COLOR_0, "u1", 4)
    idx = read(prim.indices, "<u4", 1)[:, 0].reshape(-1, 3)
    tris, polygon = result.mesh.polygon_triangles()
    assert len(idx) == len(tris) and idx.max() < len(pos)
    # every triangle lies in one proxy, with that proxy's colour, at the right place
    per_face = proxy[idx]
    assert (per_face == per_face[:, :1]).all()
    np.testing.assert_array_equal(per_face[:, 0], result.mesh.labels[polygon])
    np.testing.assert_array_equal(
        color[idx[:, 0], :3], vsamesh._meshing._colors(result.mesh.labels[polygon])
    )
    np.testing.assert_allclose(pos[idx], result.mesh.vertices[tris], atol=1e-6 * 200)
    # trimesh sees the proxy attribute too
    scene = trimesh.load(path, process=False)
    (geometry,) = scene.geometry.values()
    assert "_PROXY" in geometry.vertex_attributes
    header = path.read_bytes()[:12]
    assert struct.unpack("<4sII", header) == (b"glTF", 2, path.stat().st_size)


def test_to_trimesh_and_to_open3d(result: vsamesh.Approximation) -> None:
    out = result.mesh
    tris, polygon = out.polygon_triangles()
    t = out.to_trimesh()
    assert t.is_watertight and len(t.faces) == len(tris)
    np.testing.assert_array_equal(t.face_attributes["polygon"], polygon)
    np.testing.assert_array_equal(t.face_attributes["proxy"], out.labels[polygon])
    np.testing.assert_array_equal(t.visual.face_colors[:, :3], vsamesh._meshing._colors(out.labels[polygon]))
    _require("open3d")
    m = out.to_open3d()
    np.testing.assert_array_equal(m.triangle.indices.numpy(), tris)
    np.testing.assert_array_equal(m.triangle["polygon"].numpy(), polygon)
    np.testing.assert_array_equal(m.triangle["proxy"].numpy(), out.labels[polygon])
    legacy = out.to_open3d(legacy=True)
    assert len(legacy.triangles) == len(tris) and legacy.is_watertight()
    np.testing.assert_array_equal(np.asarray(legacy.triangle_material_ids), out.labels[polygon])
    # the polygons cover the same surface as the validated triangulation (up to their slight
    # non-planarity: another triangulation of the same corners)
    assert t.area == pytest.approx(trimesh.Trimesh(out.vertices, out.triangles).area, rel=1e-3)
