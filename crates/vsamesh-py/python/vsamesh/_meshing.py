"""The output mesh of :func:`vsamesh.approximate` / :meth:`vsamesh.Approximator.extract_mesh`
(paper §4: anchors, chords, discrete constrained Delaunay triangulation, polygons)."""

from __future__ import annotations

import importlib
import os
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, List, Optional, Tuple

import numpy as np
from numpy.typing import NDArray

from . import _vsamesh

if TYPE_CHECKING:
    import trimesh

__all__ = ["MeshingRefinement", "MeshingRepairs", "OutputMesh", "Validation"]


@dataclass(frozen=True)
class Validation:
    """The validator's verdict on an output mesh (polygons).

    Attributes:
        ok: no defect found, and the output keeps the input's boundary loops, components and
            orientation.
        problems: the failures, in words (empty when ``ok``).
        vertices, faces: counts.
        closed: no boundary edge.  manifold: no non-manifold edge or vertex.
        oriented: every interior edge is used once in each direction.
        invalid_faces, nonmanifold_edges, nonmanifold_vertices, inconsistent_edges,
            boundary_edges, boundary_loops, components, duplicate_faces, zero_area_faces,
            flipped_faces (against their proxy normal), faces_without_proxy,
            unreferenced_vertices: counts.
        signed_volume: signed volume (meaningful for closed outputs).
    """

    ok: bool
    problems: Tuple[str, ...]
    vertices: int
    faces: int
    closed: bool
    manifold: bool
    oriented: bool
    invalid_faces: int
    nonmanifold_edges: int
    nonmanifold_vertices: int
    inconsistent_edges: int
    boundary_edges: int
    boundary_loops: int
    components: int
    duplicate_faces: int
    zero_area_faces: int
    flipped_faces: int
    faces_without_proxy: int
    unreferenced_vertices: int
    signed_volume: float


@dataclass(frozen=True)
class MeshingRefinement:
    """What the meshing's refinement did: anchors added by each stage, regions whose first
    discrete triangulation was rejected (by reason), and the fallbacks used.

    Attributes (all ``int``; the Rust library's ``RefineCounts``, same names):
        loop_anchors: anchors added so that every boundary loop has at least three.
        chord_anchors: anchors added by chord subdivision.
        fixup_anchors: anchors added so that no two chords join the same anchors.
        rejected_regions: regions whose first discrete triangulation was rejected, all
            reasons together; by reason: ``empty``, ``degenerate``, ``flipped``, ``boundary``,
            ``edge``, ``duplicate``, ``topology``, ``vertex``, ``conflict``.
        refined_regions: regions that needed at least one refinement round.
        arc_anchors: anchors added on boundary arcs by the refinement.
        steiner_regions, steiner_anchors: regions that got interior anchors, and how many.
        pinned_anchors: anchors moved back to their input vertex.
        planar_regions: regions triangulated in their proxy plane.
        collapsed_regions: regions triangulated by simplifying their input faces.
        exploded_regions: regions meshed face by face (the last resort).
        failed_regions: regions that could not be meshed (see :class:`Validation`).
        closed_handles: handles inside one region closed over (the output's genus is the
            input's minus this).
        rounds: refinement rounds after the first triangulation.
        split_regions: regions covering a whole closed component, split before meshing.
        flat_flips: zero-area output triangles removed by an edge flip.
        merged_regions: regions that could not be meshed, merged into a neighbour.
        faces_against_proxy: output faces whose normal points against their proxy's.
        flips: compactness edge flips made.
        deviation_anchors, deviation_rounds: anchors added, and rounds made, by the deviation
            refinement (``chord_criterion="deviation"`` or ``max_deviation``; under the
            default ``"balanced"``, the interior vertices of curved regions).
        undone_deviation_rounds: deviation rounds undone because the refinement could not
            make every region valid again after them: the output is the valid one from before
            them.
        placed_vertices: output vertices moved from their anchor by the quadric placement
            (``placement="quadric"``, ``vsamesh approximate --placement quadric``; 0 with the
            default ``placement="anchors"``).
    """

    loop_anchors: int
    chord_anchors: int
    fixup_anchors: int
    rejected_regions: int
    empty: int
    degenerate: int
    flipped: int
    boundary: int
    edge: int
    duplicate: int
    topology: int
    vertex: int
    conflict: int
    refined_regions: int
    arc_anchors: int
    steiner_regions: int
    steiner_anchors: int
    pinned_anchors: int
    planar_regions: int
    collapsed_regions: int
    exploded_regions: int
    failed_regions: int
    closed_handles: int
    rounds: int
    split_regions: int
    flat_flips: int
    merged_regions: int
    faces_against_proxy: int
    flips: int
    deviation_anchors: int
    deviation_rounds: int
    undone_deviation_rounds: int
    placed_vertices: int


MeshingRepairs = MeshingRefinement
"""Deprecated alias of :class:`MeshingRefinement` (its old name), kept for one release."""


@dataclass(frozen=True, eq=False)
class OutputMesh:
    """The concise mesh built from a partition: polygons, and the triangulation they merge.

    Attributes:
        vertices: ``(V, 3)`` float64 anchor positions.
        indices: ``(n,)`` int64 polygon corners, concatenated; polygon ``i`` is
            ``indices[offsets[i]:offsets[i + 1]]``, counter-clockwise seen from outside.
        offsets: ``(P + 1,)`` int64, starting at 0.
        labels: ``(P,)`` int32 proxy (region) of each polygon (``face_proxy``: deprecated
            alias).
        triangles: ``(T, 3)`` int64 triangulation (before polygon merging).
        triangle_labels: ``(T,)`` int32 proxy of each triangle (``triangle_proxy``:
            deprecated alias).
        anchors: number of anchors (``V``).
        max_anchor_displacement: largest distance between an anchor and its input vertex
            (input units); ``max_anchor_displacement_relative``: the same over the input's
            bounding-box diagonal.
        flatness_relative: with the default ``chord_criterion="balanced"``, the partition's
            flatness the chords and interior vertices were fitted to (largest distance of an
            input vertex to its region's proxy plane, over the diagonal); ``None`` otherwise.
        validation: the validator's :class:`Validation`.
        refinement: the :class:`MeshingRefinement` counts (``repairs``: its deprecated old
            name, kept for one release).
        meshing_s: seconds spent meshing.
        meshing_stages: seconds per stage of the meshing: ``anchors_s`` (cut surface, loops,
            anchors, chords, placement), ``triangulation_s`` (flooding, extraction, checks and
            refinement), ``polygons_s`` (flips, polygon merging), ``validation_s``.
        hausdorff_relative, target_met: with ``max_deviation``, the measured symmetric
            Hausdorff distance to the input over the diagonal, and whether it is within the
            target; ``None`` otherwise.
        input_labels: ``(F,)`` int32 proxy of each input face in the partition the output
            was actually built from: the partition's labels, except where the meshing had to
            change them (a region it could not mesh joins a neighbour; flat slivers are
            absorbed); ``relabelled_faces`` counts the faces that changed (0 on every shared
            test mesh).
    """

    vertices: NDArray[np.float64]
    indices: NDArray[np.int64]
    offsets: NDArray[np.int64]
    labels: NDArray[np.int32]
    triangles: NDArray[np.int64]
    triangle_labels: NDArray[np.int32]
    anchors: int
    max_anchor_displacement: float
    max_anchor_displacement_relative: float
    validation: Validation
    refinement: MeshingRefinement
    meshing_s: float
    meshing_stages: dict[str, float]
    hausdorff_relative: Optional[float] = None
    target_met: Optional[bool] = None
    input_labels: Optional[NDArray[np.int32]] = None
    relabelled_faces: int = 0
    flatness_relative: Optional[float] = None

    @classmethod
    def _from_dict(cls, d: dict[str, Any]) -> OutputMesh:
        v = dict(d["validation"])
        v["problems"] = tuple(v["problems"])
        return cls(
            vertices=d["vertices"],
            indices=d["indices"],
            offsets=d["offsets"],
            labels=d["face_proxy"],
            triangles=d["triangles"],
            triangle_labels=d["triangle_proxy"],
            anchors=d["anchors"],
            max_anchor_displacement=d["max_anchor_displacement"],
            max_anchor_displacement_relative=d["max_anchor_displacement_relative"],
            validation=Validation(**v),
            refinement=MeshingRefinement(**d["refinement"]),
            meshing_s=d["meshing_s"],
            meshing_stages=dict(d["meshing_stages"]),
            hausdorff_relative=d.get("hausdorff_relative"),
            target_met=d.get("target_met"),
            input_labels=d["input_labels"],
            relabelled_faces=d["relabelled_faces"],
            flatness_relative=d["flatness_relative"],
        )

    @property
    def repairs(self) -> MeshingRefinement:
        """Deprecated: the old name of :attr:`refinement`, kept for one release."""
        warnings.warn("OutputMesh.repairs is deprecated: use OutputMesh.refinement",
                      DeprecationWarning, stacklevel=2)
        return self.refinement

    @property
    def num_polygons(self) -> int:
        """Number of polygons ``P``."""
        return len(self.offsets) - 1

    @property
    def num_triangles(self) -> int:
        """Number of triangles ``T``."""
        return len(self.triangles)

    def polygons(self) -> List[NDArray[np.int64]]:
        """The polygons as a list of ``P`` int64 index arrays."""
        return np.split(self.indices, self.offsets[1:-1])

    @property
    def face_proxy(self) -> NDArray[np.int32]:
        """Deprecated alias of :attr:`labels`."""
        warnings.warn(
            "OutputMesh.face_proxy is deprecated: use OutputMesh.labels", DeprecationWarning, 2
        )
        return self.labels

    @property
    def triangle_proxy(self) -> NDArray[np.int32]:
        """Deprecated alias of :attr:`triangle_labels`."""
        warnings.warn(
            "OutputMesh.triangle_proxy is deprecated: use OutputMesh.triangle_labels",
            DeprecationWarning,
            2,
        )
        return self.triangle_labels

    def polygon_triangles(self) -> Tuple[NDArray[np.int64], NDArray[np.int64]]:
        """The polygons triangulated (a fan when convex, ear clipping otherwise):
        ``(T', 3)`` int64 triangles and ``(T',)`` int64 polygon of each triangle; the
        triangles of polygon ``i`` are consecutive and cover exactly that polygon."""
        return _vsamesh.triangulate(
            self.vertices, self.indices.astype(np.uint32), self.offsets.astype(np.uint32)
        )

    def to_trimesh(self) -> trimesh.Trimesh:
        """The polygons, triangulated, as a ``trimesh.Trimesh`` (``process=False``: nothing
        merged or reordered): ``face_attributes["polygon"]`` (int64) is the polygon of each
        triangle, ``face_attributes["proxy"]`` (int32) its proxy, and the face colours are
        the proxy colours of the PLY/GLB writers."""
        from ._io import _trimesh

        tris, polygon = self.polygon_triangles()
        t = _trimesh(self.vertices, tris)
        proxy = self.labels[polygon]
        t.face_attributes["polygon"] = polygon
        t.face_attributes["proxy"] = proxy
        visual: Any = t.visual  # ColorVisuals for a mesh built from arrays
        visual.face_colors = _colors(proxy)
        return t

    def to_open3d(self, legacy: bool = False) -> Any:
        """The polygons, triangulated, as an Open3D mesh.

        Default: an ``open3d.t.geometry.TriangleMesh`` (tensor API) with the triangle
        attributes ``"polygon"`` (int64), ``"proxy"`` (int32) and ``"colors"`` (float32 RGB
        in [0, 1], the proxy colours). ``legacy=True``: an ``open3d.geometry.TriangleMesh``
        with the proxy of each triangle in ``triangle_material_ids`` and per-vertex colours
        left empty (the legacy type has no other per-triangle data); ``.to_legacy()`` of the
        default result gives the same.
        """
        try:
            # untyped on purpose: open3d's bundled stubs disagree with its tensor API
            o3d: Any = importlib.import_module("open3d")
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_open3d() needs open3d: pip install open3d") from e
        tris, polygon = self.polygon_triangles()
        proxy = self.labels[polygon]
        if legacy:
            m = o3d.geometry.TriangleMesh(
                o3d.utility.Vector3dVector(self.vertices),
                o3d.utility.Vector3iVector(tris.astype(np.int32)),
            )
            m.triangle_material_ids = o3d.utility.IntVector(proxy.astype(np.int32))
            return m
        m = o3d.t.geometry.TriangleMesh()
        m.vertex.positions = o3d.core.Tensor(self.vertices)
        m.triangle.indices = o3d.core.Tensor(tris.astype(np.int32))
        m.triangle["polygon"] = o3d.core.Tensor(polygon)
        m.triangle["proxy"] = o3d.core.Tensor(proxy.astype(np.int32))
        m.triangle["colors"] = o3d.core.Tensor((_colors(proxy) / 255.0).astype(np.float32))
        return m

    def save(
        self,
        path: str | os.PathLike[str],
        *,
        triangles: Optional[bool] = None,
        ply_encoding: str = "binary_little_endian",
        obj_groups: bool = True,
        colors: bool = True,
    ) -> str:
        """Writes the mesh with its proxies, as :func:`vsamesh.save` does; returns the format
        written (by the extension: ``.obj``, ``.off``, ``.ply``, ``.glb``).

        ``triangles``: ``None`` (default) writes polygons to OBJ and OFF, polygons to PLY
        when they all have the same size and triangles otherwise (trimesh's binary PLY
        reader assumes one face size), with an ``int polygon`` property naming each
        triangle's polygon, and triangles to GLB (glTF has no polygons). ``True``: the
        polygons triangulated, in every format. ``False``: the polygons as they are (GLB
        still triangulates). See the README's table of which reader opens which file."""
        from ._io import _save_polygons

        return _save_polygons(
            path,
            self.vertices,
            self.indices,
            self.offsets,
            self.labels,
            ply_encoding,
            obj_groups,
            colors,
            triangles,
        )

    def __repr__(self) -> str:
        return (
            f"OutputMesh(vertices={len(self.vertices)}, polygons={self.num_polygons}, "
            f"triangles={self.num_triangles}, valid={self.validation.ok})"
        )


def _colors(labels: NDArray[Any]) -> NDArray[np.uint8]:
    """``(n, 3)`` uint8 proxy colours (the writers' palette)."""
    return _vsamesh.proxy_colors(np.asarray(labels, dtype=np.uint32))
