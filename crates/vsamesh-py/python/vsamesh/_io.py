"""Mesh files and load-time repair: :func:`load`, :func:`save`, :func:`repair`."""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _vsamesh
from ._errors import MeshError, OptionError, RepairError

if TYPE_CHECKING:
    import trimesh

__all__ = ["Mesh", "MeshInfo", "RepairReport", "Repaired", "info", "load", "repair", "save"]

PathLike = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class RepairReport:
    """What load-time repair changed; all counts refer to the input mesh.

    Attributes:
        welded_vertices: vertices merged onto an earlier vertex at exactly the same position.
        degenerate_faces: faces dropped because they repeat a vertex index (after welding).
        duplicate_faces: faces dropped as extra copies of an earlier face (any order or
            orientation).
        flipped_faces: faces whose orientation was reversed to agree with their component.
        non_orientable_components: components that cannot be oriented, left as given.
        nonmanifold_edges_cut: edges with three or more faces that were cut.
        nonmanifold_vertices_split: vertices with two or more fans that were split.
        vertices_added: vertex copies created by the splits.
        unreferenced_vertices: vertices removed because no kept face uses them.
        summary: one line naming what happened, e.g. ``"welded 28 vertices, flipped 1 face"``
            or ``"nothing to repair"``.
    """

    welded_vertices: int
    degenerate_faces: int
    duplicate_faces: int
    flipped_faces: int
    non_orientable_components: int
    nonmanifold_edges_cut: int
    nonmanifold_vertices_split: int
    vertices_added: int
    unreferenced_vertices: int
    summary: str

    def __str__(self) -> str:
        return self.summary

    @property
    def is_clean(self) -> bool:
        """Whether the mesh came out exactly as it went in."""
        return self.summary == "nothing to repair"


def _trimesh(vertices: NDArray[Any], faces: NDArray[Any]) -> trimesh.Trimesh:
    try:
        import trimesh
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_trimesh() needs trimesh: pip install trimesh") from e
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh read by :func:`load`; accepted wherever a mesh is.

    Attributes:
        vertices: ``(V, 3)`` float64 positions.
        faces: ``(F, 3)`` int64 vertex indices (polygons of the file triangulated: a fan when
            convex, ear clipping otherwise).
        source_face: ``(F,)`` int64 — the face of the file (0-based, in file order) each
            triangle comes from.
        labels: ``(F,)`` int32 per-triangle ``proxy`` property of a PLY file written by
            vsamesh (the region of each face), else ``None``. ``face_proxy`` is its
            deprecated old name.
        format: ``"obj"``, ``"off"``, ``"ply"`` or ``"stl"``.
        file_vertices: number of vertices in the file (STL: 3 × triangles, before welding).
        file_faces: number of faces in the file, skipped ones included.
        skipped_faces: faces of the file with fewer than 3 vertices (no triangle).
        repair_report: what the load-time repair changed, or ``None`` if it was not run.
        input_face: ``(T,)`` int64, one entry per triangle as read (before repair): the face
            of this mesh that carries its label — itself, the kept copy of a dropped
            duplicate, or ``-1`` for a dropped degenerate face.
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    source_face: NDArray[np.int64]
    labels: Optional[NDArray[np.int32]]
    format: str
    file_vertices: int
    file_faces: int
    skipped_faces: int
    repair_report: Optional[RepairReport]
    input_face: NDArray[np.int64]

    @property
    def face_proxy(self) -> Optional[NDArray[np.int32]]:
        """Deprecated alias of :attr:`labels`."""
        warnings.warn("Mesh.face_proxy is deprecated: use Mesh.labels", DeprecationWarning, 2)
        return self.labels

    def to_input_faces(self, values: ArrayLike, missing: Any = -1) -> NDArray[Any]:
        """Carries per-face values (e.g. ``labels``) back to the triangles as read, before
        repair — the order of ``vsamesh partition --labels``; dropped degenerate faces get
        ``missing`` (default -1)."""
        return _to_input_faces(self.input_face, len(self.faces), values, missing)

    def to_trimesh(self) -> trimesh.Trimesh:
        """A ``trimesh.Trimesh`` of the same arrays (``process=False``: nothing is merged
        or reordered, so face ``i`` stays face ``i``)."""
        return _trimesh(self.vertices, self.faces)

    def __repr__(self) -> str:
        return (
            f"Mesh(vertices={len(self.vertices)}, faces={len(self.faces)}, format={self.format!r})"
        )


def load(
    path: PathLike,
    *,
    repair: bool = True,
    weld_vertices: bool = True,
    drop_duplicate_faces: bool = True,
    orient: bool = True,
    cut_nonmanifold: bool = True,
) -> Mesh:
    """Reads an OBJ, OFF, PLY (ASCII or binary) or STL file.

    The format comes from the extension, or from the content when the extension is missing
    or unknown. With ``repair`` (the default, as on the command line) the load-time repair
    of :func:`repair` runs — degenerate faces are always dropped, the other steps follow the
    switches (the CLI's ``--no-weld``, ``--keep-duplicates``, ``--no-orient``,
    ``--keep-nonmanifold``; ``repair=False`` is ``--no-repair``). Its report is in
    ``repair_report``.

    Raises:
        IoError: the file cannot be read or is malformed (the message names the file and
            the line, element or byte); :class:`MeshFileNotFoundError` (also a
            ``FileNotFoundError``) when it does not exist.
        RepairError: every face repeats a vertex index.

    Example:
        >>> mesh = vsamesh.load("data/fandisk.obj")  # doctest: +SKIP
        >>> result = vsamesh.approximate(mesh, k=50)  # doctest: +SKIP
    """
    out = _vsamesh.load(
        os.fspath(path),
        repair=bool(repair),
        weld_vertices=bool(weld_vertices),
        drop_duplicate_faces=bool(drop_duplicate_faces),
        orient=bool(orient),
        cut_nonmanifold=bool(cut_nonmanifold),
    )
    report = out["repair"]
    return Mesh(
        vertices=out["vertices"],
        faces=out["faces"],
        source_face=out["source_face"],
        labels=out["face_proxy"],
        format=out["format"],
        file_vertices=out["file_vertices"],
        file_faces=out["file_faces"],
        skipped_faces=out["skipped_faces"],
        repair_report=None if report is None else RepairReport(**report),
        input_face=out["input_face"],
    )


def _to_input_faces(
    input_face: NDArray[np.int64], faces: int, values: ArrayLike, missing: Any
) -> NDArray[Any]:
    v = np.asarray(values)
    if len(v) != faces:
        raise MeshError(f"expected {faces} values (one per face), got {len(v)}")
    kept = input_face >= 0
    out = np.full(
        (len(input_face),) + v.shape[1:], missing, dtype=np.result_type(v, np.asarray(missing))
    )
    out[kept] = v[input_face[kept]]
    return out


@dataclass(frozen=True, eq=False)
class Repaired:
    """The result of :func:`repair`.

    Attributes:
        vertices: ``(V_out, 3)`` float64 positions (bit-identical copies of input vertices).
        faces: ``(F_out, 3)`` int64 vertex indices.
        face_map: ``(F_out,)`` int64 — the input face each output face comes from
            (strictly increasing).
        input_face: ``(F_in,)`` int64 — the output face that carries each input face's
            label (itself, or the kept copy of a dropped duplicate), ``-1`` for a dropped
            degenerate face.
        vertex_source: ``(V_out,)`` int64 — the input vertex each output vertex copies.
        report: what was changed.
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    face_map: NDArray[np.int64]
    input_face: NDArray[np.int64]
    vertex_source: NDArray[np.int64]
    report: RepairReport

    def to_input_faces(self, values: ArrayLike, missing: Any = -1) -> NDArray[Any]:
        """Carries ``(F_out, ...)`` per-output-face values (e.g. labels) back to the
        ``F_in`` input faces; dropped degenerate faces get ``missing`` (default -1)."""
        return _to_input_faces(self.input_face, len(self.faces), values, missing)

    def to_trimesh(self) -> trimesh.Trimesh:
        """A ``trimesh.Trimesh`` of the repaired arrays (``process=False``)."""
        return _trimesh(self.vertices, self.faces)


def repair(
    mesh_or_vertices: Any,
    faces: Optional[ArrayLike] = None,
    *,
    weld_vertices: bool = True,
    drop_degenerate_faces: bool = True,
    drop_duplicate_faces: bool = True,
    orient: bool = True,
    cut_nonmanifold: bool = True,
) -> Repaired:
    """Cleans a triangle mesh as :func:`load` does; every step is on by default.

    Steps, in order: weld vertices at exactly equal positions; drop faces that repeat a
    vertex index; drop duplicate faces (keeping the first); cut non-manifold edges and
    vertices; orient each component consistently (flipping the minority). Zero-area faces
    with three distinct vertices are kept. Unreferenced vertices are removed.

    Args:
        mesh_or_vertices, faces: as for :func:`approximate` (faces repeating a vertex are
            allowed here).
        weld_vertices, drop_degenerate_faces, drop_duplicate_faces, orient,
            cut_nonmanifold: switch the steps (default ``True``).

    Raises:
        MeshError: invalid arrays.
        RepairError: every face repeats a vertex index.

    Example:
        >>> import numpy as np
        >>> r = repair(np.eye(3), [[0, 1, 2], [2, 1, 0], [0, 0, 1]])
        >>> r.report.summary
        'dropped 1 degenerate face, dropped 1 duplicate face'
        >>> r.faces.tolist(), r.input_face.tolist()
        ([[0, 1, 2]], [0, 0, -1])
    """
    v, f = _arrays.as_mesh(mesh_or_vertices, faces)
    out = _vsamesh.repair(
        v,
        f,
        weld_vertices=bool(weld_vertices),
        drop_degenerate_faces=bool(drop_degenerate_faces),
        drop_duplicate_faces=bool(drop_duplicate_faces),
        orient=bool(orient),
        cut_nonmanifold=bool(cut_nonmanifold),
    )
    return Repaired(
        vertices=out["vertices"],
        faces=out["faces"],
        face_map=out["face_map"],
        input_face=out["input_face"],
        vertex_source=out["vertex_source"],
        report=RepairReport(**out["report"]),
    )


def save(
    path: PathLike,
    mesh_or_vertices: Any,
    faces: Optional[ArrayLike] = None,
    *,
    labels: Optional[ArrayLike] = None,
    triangles: Optional[bool] = None,
    ply_encoding: str = "binary_little_endian",
    obj_groups: bool = True,
    colors: bool = True,
    face_proxy: Optional[ArrayLike] = None,
) -> str:
    """Writes a triangle mesh as OBJ, OFF, PLY or glTF binary (by the path's extension),
    atomically.

    Args:
        path: ``.obj``, ``.off``, ``.ply`` or ``.glb``.
        mesh_or_vertices, faces: a triangle mesh, as for :func:`approximate` (an
            :class:`OutputMesh` has its own :meth:`~OutputMesh.save`, which keeps polygons).
        labels: ``(F,)`` non-negative integer region (proxy) id per face, e.g. a partition's
            ``labels``, or ``None``. PLY gets a per-face ``proxy`` property (read back by
            :func:`load`) and, like OFF and GLB, per-face colours; OBJ a ``g proxy_N``
            group per run of faces; GLB a ``_PROXY`` vertex attribute. ``face_proxy=`` is
            its deprecated old name.
        triangles: ``True`` writes triangles (PLY with an ``int polygon`` face property),
            ``False`` the faces as they are; ``None`` (default): the format's best — see
            :meth:`OutputMesh.save`.
        ply_encoding: ``"binary_little_endian"`` (default), ``"binary_big_endian"`` or
            ``"ascii"``.
        obj_groups: write the OBJ groups (default ``True``).
        colors: write the PLY/OFF/GLB face colours (default ``True``).

    Returns:
        The format written: ``"obj"``, ``"off"``, ``"ply"`` or ``"glb"``.

    Raises:
        IoError: unsupported extension, a directory, or the file cannot be written
            (nothing is left behind).
        MeshError, OptionError: invalid arrays or options.
    """
    if face_proxy is not None:
        warnings.warn("save(face_proxy=) is deprecated: use labels=", DeprecationWarning, 2)
        if labels is None:
            labels = face_proxy
    v, f = _arrays.as_mesh(mesh_or_vertices, faces)
    return _save_polygons(
        path,
        v,
        f.reshape(-1),
        np.arange(0, 3 * len(f) + 1, 3),
        _arrays.as_labels("labels", labels, len(f)),
        ply_encoding,
        obj_groups,
        colors,
        triangles,
    )


def _save_polygons(
    path: PathLike,
    vertices: NDArray[np.float64],
    indices: NDArray[Any],
    offsets: NDArray[Any],
    face_proxy: Optional[NDArray[Any]],
    ply_encoding: str,
    obj_groups: bool,
    colors: bool,
    triangles: Optional[bool],
) -> str:
    if triangles is not None and not isinstance(triangles, (bool, np.bool_)):
        raise OptionError(f"triangles must be True, False or None, got {triangles!r}")
    return _vsamesh.save(
        os.fspath(path),
        vertices,
        indices.astype(np.uint32),
        offsets.astype(np.uint32),
        None if face_proxy is None else face_proxy.astype(np.uint32),
        ply_encoding=_arrays.as_str("ply_encoding", ply_encoding),
        obj_groups=bool(obj_groups),
        colors=bool(colors),
        triangles=None if triangles is None else bool(triangles),
    )


@dataclass(frozen=True)
class MeshInfo:
    """What :func:`info` finds (``vsamesh info``); counts refer to the mesh as given.

    Attributes:
        vertices, faces, referenced_vertices, unreferenced_vertices, edges: counts.
        bbox_min, bbox_max: ``(3,)`` float64 corners of the bounding box.
        diagonal: its diagonal.  area: total surface area.
        components: edge-connected components (the smallest possible ``k``).
        boundary_edges, boundary_loops: the boundary.  closed: no boundary edge.
        nonmanifold_edges, nonmanifold_vertices: non-manifold elements.
            manifold: none of them.
        duplicate_vertices: vertices at an earlier vertex's exact position.
        duplicate_faces: faces repeating an earlier face's vertex set.
        degenerate_faces: faces repeating a vertex index.  zero_area_faces: faces of zero
            area.
        inconsistent_edges, consistently_oriented, non_orientable_components: orientation.
        euler: Euler characteristic ``V - E + F``.  genus: for a closed orientable manifold
            with one component, else ``None``.
        repair: what the load-time repair would change (:class:`RepairReport`); ``None``
            when it would leave nothing (every face repeats a vertex).
    """

    vertices: int
    faces: int
    referenced_vertices: int
    unreferenced_vertices: int
    bbox_min: NDArray[np.float64]
    bbox_max: NDArray[np.float64]
    diagonal: float
    area: float
    edges: int
    components: int
    boundary_edges: int
    boundary_loops: int
    nonmanifold_edges: int
    nonmanifold_vertices: int
    duplicate_vertices: int
    duplicate_faces: int
    degenerate_faces: int
    zero_area_faces: int
    inconsistent_edges: int
    consistently_oriented: bool
    non_orientable_components: int
    closed: bool
    manifold: bool
    euler: int
    genus: Optional[int]
    repair: Optional[RepairReport]


def info(mesh_or_path: Any, faces: Optional[ArrayLike] = None) -> MeshInfo:
    """Counts, bounding box, components, boundary, non-manifold elements, duplicates,
    degenerate faces, orientation, Euler characteristic and genus of a mesh — and what the
    load-time repair would change: ``vsamesh info`` from Python.

    Args:
        mesh_or_path: a mesh (as for :func:`approximate`), or a file path (read without
            repair, as ``vsamesh info`` does).
        faces: with vertices as first argument, the faces.

    Example:
        >>> import trimesh
        >>> i = info(trimesh.creation.box())
        >>> i.faces, i.closed, i.genus, i.repair.is_clean
        (12, True, 0, True)
    """
    if isinstance(mesh_or_path, (str, os.PathLike)) and faces is None:
        mesh_or_path = load(mesh_or_path, repair=False)
    v, f = _arrays.as_mesh(mesh_or_path, faces)
    d = _vsamesh.info(v, f)
    try:
        report: Optional[RepairReport] = repair(v, f).report
    except RepairError:
        report = None
    return MeshInfo(**d, repair=report)
