"""`vsamesh.load`, `vsamesh.save`, `vsamesh.repair` on the shipped meshes and made-up files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
import vsamesh
from conftest import REPO, cube, grid

FANDISK = REPO / "data" / "fandisk.obj"
BUNNY = REPO / "data" / "bunny-small.off"


def test_load_fandisk() -> None:
    m = vsamesh.load(FANDISK)
    assert m.format == "obj"
    assert m.vertices.dtype == np.float64 and m.vertices.shape == (6475, 3)
    assert m.faces.dtype == np.int64 and m.faces.shape == (12946, 3)
    assert m.file_faces == 12946 and m.skipped_faces == 0
    np.testing.assert_array_equal(m.source_face, np.arange(12946))
    assert m.labels is None
    assert m.repair_report is not None and m.repair_report.is_clean
    assert str(m.repair_report) == "nothing to repair"
    assert np.isfinite(m.vertices).all()
    assert "faces=12946" in repr(m)


def test_load_accepts_str_and_path() -> None:
    a = vsamesh.load(str(BUNNY))
    b = vsamesh.load(BUNNY, repair=False)
    assert a.format == b.format == "off"
    assert b.repair_report is None
    assert len(a.faces) > 0


def test_loaded_mesh_is_a_mesh_everywhere() -> None:
    m = vsamesh.load(FANDISK)
    r = vsamesh.partition(m, k=30, iterations=5)
    assert r.labels.shape == (len(m.faces),)
    ap = vsamesh.Approximator(m)
    ap.seed(30)
    t = m.to_trimesh()
    assert isinstance(t, trimesh.Trimesh)
    np.testing.assert_array_equal(t.faces, m.faces)
    np.testing.assert_array_equal(t.vertices, m.vertices)
    np.testing.assert_array_equal(vsamesh.partition(t, k=30, iterations=5).labels, r.labels)


@pytest.mark.parametrize(
    ("name", "encoding"),
    [
        ("out.ply", "binary_little_endian"),
        ("out.ply", "binary_big_endian"),
        ("out.ply", "ascii"),
        ("out.obj", "binary_little_endian"),
        ("OUT.OFF", "binary_little_endian"),
    ],
)
def test_save_load_round_trip(tmp_path: Path, name: str, encoding: str) -> None:
    m = vsamesh.load(FANDISK)
    r = vsamesh.partition(m, k=40, iterations=3)
    path = tmp_path / name
    assert (
        vsamesh.save(path, m, labels=r.labels, ply_encoding=encoding) == path.suffix[1:].lower()
    )
    back = vsamesh.load(path, repair=False)
    np.testing.assert_array_equal(back.vertices, m.vertices)  # bit-identical
    np.testing.assert_array_equal(back.faces, m.faces)
    if path.suffix == ".ply":
        assert back.labels is not None
        np.testing.assert_array_equal(back.labels, r.labels)
    else:
        assert back.labels is None


def test_save_arrays_without_proxies(tmp_path: Path) -> None:
    v, f = cube(2)
    vsamesh.save(tmp_path / "c.obj", v, f)
    vsamesh.save(tmp_path / "c.ply", (v, f), colors=False)
    for p in ("c.obj", "c.ply"):
        back = vsamesh.load(tmp_path / p)
        np.testing.assert_array_equal(back.faces, f)
        assert back.labels is None


def test_repair_on_load_welds_a_soup(tmp_path: Path) -> None:
    v, f = cube(2)
    soup_v = v[f].reshape(-1, 3)
    soup_f = np.arange(len(soup_v)).reshape(-1, 3)
    vsamesh.save(tmp_path / "soup.obj", soup_v, soup_f)
    raw = vsamesh.load(tmp_path / "soup.obj", repair=False)
    assert len(raw.vertices) == 3 * len(f)
    fixed = vsamesh.load(tmp_path / "soup.obj")
    assert fixed.repair_report is not None
    assert fixed.repair_report.welded_vertices == 3 * len(f) - len(v)
    assert "welded" in fixed.repair_report.summary
    assert len(fixed.vertices) == len(v)
    # the welded soup is one closed component again: k = 6 gives the six sides exactly
    assert vsamesh.partition(fixed, k=6).error < 1e-12
    with pytest.raises(vsamesh.OptionError, match="connected components"):
        vsamesh.partition(raw, k=6, components="separate")
    # by default the 12 loose triangles are linked by proximity: the six sides again
    assert vsamesh.partition(raw, k=6).error < 1e-12


def test_polygons_are_triangulated_with_source_faces(tmp_path: Path) -> None:
    path = tmp_path / "quads.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6 3\n")
    m = vsamesh.load(path)
    assert m.file_faces == 2 and len(m.faces) == 4
    np.testing.assert_array_equal(m.source_face, [0, 0, 1, 1])


def test_repair_arrays() -> None:
    v, f = grid(3)
    bad = np.concatenate([f, [[0, 0, 1]], f[:2], f[:1, ::-1]])  # degenerate, duplicates
    rep = vsamesh.repair(v, bad)
    assert rep.report.degenerate_faces == 1
    assert rep.report.duplicate_faces == 3
    assert rep.faces.dtype == np.int64 and len(rep.faces) == len(f)
    np.testing.assert_array_equal(rep.face_map, np.arange(len(f)))
    assert rep.input_face[len(f)] == -1
    np.testing.assert_array_equal(rep.input_face[len(f) + 1 :], [0, 1, 0])
    labels = vsamesh.partition(rep.vertices, rep.faces, k=2).labels
    back = rep.to_input_faces(labels)
    assert back.shape == (len(bad),) and back[len(f)] == -1
    np.testing.assert_array_equal(back[: len(f)], labels)
    np.testing.assert_array_equal(back[len(f) + 1 : len(f) + 3], labels[:2])
    with pytest.raises(vsamesh.MeshError, match="expected 18 values"):
        rep.to_input_faces(labels[:-1])
    assert isinstance(rep.to_trimesh(), trimesh.Trimesh)


def test_repair_steps_switch_off() -> None:
    v, f = grid(2)
    flipped = f.copy()
    flipped[0] = flipped[0, ::-1]
    assert vsamesh.repair(v, flipped).report.flipped_faces == 1
    off = vsamesh.repair(v, flipped, orient=False)
    assert off.report.flipped_faces == 0
    np.testing.assert_array_equal(off.faces, flipped)
    none = vsamesh.repair(
        v,
        np.concatenate([f, f[:1]]),
        weld_vertices=False,
        drop_degenerate_faces=False,
        drop_duplicate_faces=False,
        orient=False,
        cut_nonmanifold=False,
    )
    assert none.report.is_clean and len(none.faces) == len(f) + 1


def test_repair_errors() -> None:
    v = np.zeros((3, 3))
    with pytest.raises(vsamesh.RepairError, match="all 2 faces are degenerate"):
        vsamesh.repair(v, [[0, 0, 1], [1, 1, 2]])
    assert issubclass(vsamesh.RepairError, vsamesh.MeshError)
    with pytest.raises(vsamesh.MeshError, match="face 0 refers to vertex 3"):
        vsamesh.repair(v, [[0, 1, 3]])


def test_io_errors(tmp_path: Path) -> None:
    assert issubclass(vsamesh.IoError, OSError) and issubclass(
        vsamesh.IoError, vsamesh.VsameshError
    )
    with pytest.raises(vsamesh.IoError, match="missing.obj: No such file"):
        vsamesh.load(tmp_path / "missing.obj")
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 x\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(vsamesh.IoError, match=r"bad.obj, line 2.*malformed number \"x\""):
        vsamesh.load(bad)
    trunc = tmp_path / "t.off"
    trunc.write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n")
    with pytest.raises(vsamesh.IoError, match="truncated"):
        vsamesh.load(trunc)
    empty = tmp_path / "e.ply"
    empty.write_text("")
    with pytest.raises(vsamesh.IoError, match="empty mesh"):
        vsamesh.load(empty)
    v, f = cube(1)
    with pytest.raises(vsamesh.IoError, match="can write .obj, .off, .ply and .glb"):
        vsamesh.save(tmp_path / "x.stl", v, f)
    with pytest.raises(vsamesh.IoError, match="No such file"):
        vsamesh.save(tmp_path / "no" / "dir.ply", v, f)
    with pytest.raises(vsamesh.OptionError, match="unknown ply_encoding"):
        vsamesh.save(tmp_path / "x.ply", v, f, ply_encoding="utf8")
    with pytest.raises(vsamesh.OptionError, match=r"labels must have shape \(12,\)"):
        vsamesh.save(tmp_path / "x.ply", v, f, labels=[0, 1])
    with pytest.raises(vsamesh.OptionError, match="labels values must be in"):
        vsamesh.save(tmp_path / "x.ply", v, f, labels=np.full(12, -1))
    with pytest.raises(vsamesh.OptionError, match="integer array"):
        vsamesh.save(tmp_path / "x.ply", v, f, labels=np.zeros(12))
    assert not list(tmp_path.glob("x.*"))


def test_load_binary_stl(tmp_path: Path) -> None:
    """An STL is a triangle soup: the reader welds exactly equal corners."""
    v, f = cube(2)
    tris = v[f].astype("<f4")
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]).astype("<f4")
    record = np.zeros(len(f), dtype=[("n", "<f4", 3), ("p", "<f4", (3, 3)), ("attr", "<u2")])
    record["n"], record["p"] = normals, tris
    path = tmp_path / "cube.stl"
    path.write_bytes(
        b"solid but binary".ljust(80, b" ") + np.uint32(len(f)).tobytes() + record.tobytes()
    )
    m = vsamesh.load(path)
    assert m.format == "stl" and m.file_vertices == 3 * len(f)
    assert len(m.vertices) == len(v) and len(m.faces) == len(f)
    assert vsamesh.partition(m, k=6).error < 1e-12
