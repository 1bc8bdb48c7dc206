"""Evaluation: distances between two surfaces, and the distortion of a labelled mesh.

* :func:`hausdorff` — symmetric and one-sided Hausdorff, mean and RMS distances by Metro's
  vertex + edge + face sampling and exact point–triangle distances (``vsamesh eval A B``).
* :func:`distortion` — the L2 or L2,1 distortion of a partition given as face labels, each
  region against its best-fitting plane (``vsamesh eval A --labels``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _vsamesh
from ._errors import OptionError

__all__ = ["DistanceReport", "DistortionReport", "OneSided", "distortion", "hausdorff"]


@dataclass(frozen=True, eq=False)
class OneSided:
    """Distances from the samples of one surface to the other surface.

    Attributes:
        max: largest sample distance (face, edge and vertex samples).
        mean: mean distance over the area samples.
        rms: root mean square distance over the area samples.
        max_relative, mean_relative, rms_relative: the same over the diagonal of A's
            bounding box.
        samples: number of area (face) samples (``face_samples``: the same, as the CLI's
            JSON names it too).  vertex_samples: number of vertex samples.
        edge_samples: number of edge samples (0 with ``sampling="faces"``).
        max_at: ``(3,)`` float64 sample at which ``max`` is attained.
        max_on: what kind of sample ``max_at`` is: ``"face"``, ``"edge"`` or ``"vertex"``.
        max_upper: with ``upper_bound=True``, a certified upper bound on the one-sided
            distance (refined only as far as the symmetric bound needs), else ``None``.
    """

    max: float
    mean: float
    rms: float
    max_relative: float
    mean_relative: float
    rms_relative: float
    samples: int
    face_samples: int
    vertex_samples: int
    edge_samples: int
    max_at: NDArray[np.float64]
    max_on: str
    max_upper: Optional[float]


@dataclass(frozen=True, eq=False)
class DistanceReport:
    """Result of :func:`hausdorff`.

    Attributes:
        hausdorff: symmetric Hausdorff distance ``max(a_to_b.max, b_to_a.max)``.
        mean, rms: symmetric mean and RMS distances, over the union of both sides' samples.
        hausdorff_relative, mean_relative, rms_relative: the same over ``diagonal``.
        diagonal: diagonal of A's bounding box (the unit of every ``*_relative`` value).
        a_to_b: from samples of A to the surface B.  b_to_a: from samples of B to A.
        samples_a, samples_b: area samples of A and of B.
        sampling: the sampling used, ``"metro"`` or ``"faces"``.
        include_vertices: whether the vertices were samples (the option).
        hausdorff_upper: with ``upper_bound=True``, a certified upper bound on the symmetric
            Hausdorff distance (the true distance lies in ``[hausdorff, hausdorff_upper]``),
            else ``None``.  hausdorff_upper_relative: the same over ``diagonal``.
        upper_converged: with ``upper_bound=True``, whether the bound was refined to 1 %
            above the estimate within its work budget (if not it is still a bound, only
            looser), else ``None``.
    """

    hausdorff: float
    mean: float
    rms: float
    hausdorff_relative: float
    mean_relative: float
    rms_relative: float
    diagonal: float
    a_to_b: OneSided
    b_to_a: OneSided
    samples_a: int
    samples_b: int
    sampling: str
    include_vertices: bool
    hausdorff_upper: Optional[float]
    hausdorff_upper_relative: Optional[float]
    upper_converged: Optional[bool]


def hausdorff(
    a: Any,
    b: Any,
    *,
    samples: int = 100_000,
    seed: int = 0,
    include_vertices: bool = True,
    sampling: str = "metro",
    upper_bound: bool = False,
    threads: Optional[int] = None,
) -> DistanceReport:
    """Symmetric Hausdorff, mean and RMS distances between the surfaces ``a`` and ``b``.

    Args:
        a, b: triangle meshes: a ``trimesh.Trimesh``, a :class:`vsamesh.Mesh`, a
            :class:`vsamesh.OutputMesh` (its triangles), or a ``(vertices, faces)`` tuple.
        samples: area-uniform samples on each surface, and as many edge samples with
            ``sampling="metro"``. Default 100000 (as ``vsamesh eval``), range >= 1.
        seed: sampling seed, default 0; the result is deterministic in it.
        include_vertices: also use every referenced vertex as a sample for the maxima (not
            for the means). Default ``True``.
        sampling: ``"metro"`` (default: the face samples, ``samples`` points evenly spaced
            along the edges by length and the vertices, as Metro and MeshLab's Hausdorff
            filter) or ``"faces"`` (the face samples and the vertices). The means and RMS are
            over the face samples in both.
        upper_bound: also compute ``hausdorff_upper``, a certified upper bound (branch and
            bound over the triangles, refined to 1 % above the estimate where its work budget
            allows). Default ``False``.
        threads: worker threads for this call (``None``: all cores); the result does not
            depend on it.

    The call releases the GIL; on Ctrl-C it raises ``KeyboardInterrupt`` at once (the
    computation finishes in the background and is discarded).

    Raises:
        EvalError: a surface has zero area.
        OptionError: ``samples`` < 1, unknown ``sampling``.
        MeshError: invalid arrays.

    Example:
        >>> import trimesh
        >>> box = trimesh.creation.box()
        >>> r = hausdorff(box, box.copy().apply_translation([0, 0, 0.1]), samples=1000)
        >>> round(r.hausdorff, 12), round(r.a_to_b.max, 12)
        (0.1, 0.1)
    """
    va, fa = _arrays.as_mesh(a)
    vb, fb = _arrays.as_mesh(b)
    d = _vsamesh.hausdorff(
        va,
        fa,
        vb,
        fb,
        samples=_arrays.as_int("samples", samples),
        seed=_arrays.as_int("seed", seed),
        include_vertices=bool(include_vertices),
        sampling=_arrays.as_str("sampling", sampling),
        upper_bound=bool(upper_bound),
        threads=None if threads is None else _arrays.as_int("threads", threads, 1),
    )
    # the keys of `vsamesh eval A B --json` (the core's report), file names aside
    def one_sided(s: dict) -> OneSided:
        return OneSided(**{**s, "max_at": np.asarray(s["max_at"], dtype=np.float64)})

    return DistanceReport(
        **{k: v for k, v in d.items() if k not in ("a_to_b", "b_to_a")},
        a_to_b=one_sided(d["a_to_b"]),
        b_to_a=one_sided(d["b_to_a"]),
    )


@dataclass(frozen=True, eq=False)
class DistortionReport:
    """Result of :func:`distortion`; the region arrays are by increasing label.

    Attributes:
        metric: ``"l21"`` or ``"l2"``.
        error: total distortion (L2,1 in units of area, L2 in area × length²).
        area: total surface area.
        region_labels: ``(k,)`` int64 the distinct labels, one per region (``labels``:
            deprecated alias).
        face_counts: ``(k,)`` int64 faces per region (``faces``: deprecated alias).
        areas: ``(k,)`` float64 region areas.
        errors: ``(k,)`` float64 region distortions against their best proxy.
        centers, normals: ``(k, 3)`` float64 best proxy of each region.
    """

    metric: str
    error: float
    area: float
    region_labels: NDArray[np.int64]
    face_counts: NDArray[np.int64]
    areas: NDArray[np.float64]
    errors: NDArray[np.float64]
    centers: NDArray[np.float64]
    normals: NDArray[np.float64]

    @property
    def labels(self) -> NDArray[np.int64]:
        """Deprecated alias of :attr:`region_labels`."""
        warnings.warn(
            "DistortionReport.labels is deprecated: use region_labels", DeprecationWarning, 2
        )
        return self.region_labels

    @property
    def faces(self) -> NDArray[np.int64]:
        """Deprecated alias of :attr:`face_counts`."""
        warnings.warn(
            "DistortionReport.faces is deprecated: use face_counts", DeprecationWarning, 2
        )
        return self.face_counts


def distortion(
    mesh_or_vertices: Any,
    faces: Optional[ArrayLike] = None,
    *,
    labels: ArrayLike,
    metric: str = "l21",
    threads: Optional[int] = None,
) -> DistortionReport:
    """Distortion of the partition of a mesh given by per-face ``labels`` (``(F,)``
    non-negative integers, any values: one region per distinct value), each region measured
    against its best-fitting plane under ``metric`` (``"l21"``, default, or ``"l2"``).

    For the labels of :func:`vsamesh.partition` this equals the partition's ``error`` up to
    rounding (the partition's proxies are the best fits of its regions).

    Raises:
        EvalError: ``labels`` does not have one entry per face.
        OptionError: unknown metric, labels not non-negative integers.
        MeshError: invalid arrays.
    """
    v, f = _arrays.as_mesh(mesh_or_vertices, faces)
    lab = np.asarray(labels)
    if lab.ndim != 1:
        raise OptionError(f"labels must have shape (F,), got {lab.shape}")
    d = _vsamesh.distortion(
        v,
        f,
        _as_label_values(lab),
        _arrays.as_str("metric", metric),
        None if threads is None else _arrays.as_int("threads", threads, 1),
    )
    d["region_labels"] = d.pop("labels")
    d["face_counts"] = d.pop("faces")
    return DistortionReport(**d)


def _as_label_values(lab: NDArray[Any]) -> NDArray[np.uint32]:
    if lab.dtype.kind not in "iu":
        raise OptionError(f"labels must be an integer array, got dtype {lab.dtype}")
    if lab.size and (lab.min() < 0 or lab.max() > 2**32 - 1):
        raise OptionError("labels must be in [0, 2**32)")
    return lab.astype(np.uint32)
