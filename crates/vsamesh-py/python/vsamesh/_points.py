"""Point clouds: :func:`partition_points` (``vsamesh partition cloud.ply``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _vsamesh
from ._api import ProgressCallback, _partition_options, _progress
from ._errors import MeshError

DEFAULT_NEIGHBORS: int = _vsamesh.DEFAULT_NEIGHBORS


@dataclass(frozen=True, eq=False)
class PointPartition:
    """The result of :func:`partition_points`.

    Attributes:
        labels: ``(P,)`` int32 region of each input point, in ``0..k`` (an exact duplicate
            gets its first copy's label).
        normals: ``(P, 3)`` float64 unit normals used (given, or estimated and oriented).
        areas: ``(P,)`` float64 area each point stands for (``pi r_k^2 / k``; 1 with
            ``density_weights=False``).
        centers: ``(k, 3)`` a point of each proxy plane (its region's weighted barycenter).
        proxy_normals: ``(k, 3)`` unit normal of each proxy plane.
        proxy_areas: ``(k,)`` area of each region (sum of its points' areas).
        proxy_errors: ``(k,)`` distortion of each region.
        rms: ``(k,)`` RMS distance of each region's points to its plane (each point once).
        max_distance: ``(k,)`` largest distance of a region's point to its plane.
        point_counts: ``(k,)`` int64 points per region.
        extents: ``k`` arrays ``(m, 3)``: the convex hull of each region's points projected
            on its plane, counter-clockwise about the normal.
        extent_areas: ``(k,)`` area of each extent polygon.
        error: total distortion; seeding_error: after seeding; history: after each iteration.
        metric: ``"l21"`` or ``"l2"``.
        k_raised_from, target_error, target_met: as in :class:`vsamesh.Partition`.
        duplicates: input points merged into an identical earlier one.
        neighbors: neighbours per point; components: separate parts of the kNN graph.
        estimated_normals: whether normals were estimated.
        prepare_s, seeding_s, iterations_s: seconds per stage.
        report: the run's report as a dict of plain Python values, the keys of
            ``vsamesh partition cloud.ply --json`` (``file`` and ``format`` are ``None``:
            arrays, not a file).
    """

    labels: NDArray[np.int32]
    normals: NDArray[np.float64]
    areas: NDArray[np.float64]
    centers: NDArray[np.float64]
    proxy_normals: NDArray[np.float64]
    proxy_areas: NDArray[np.float64]
    proxy_errors: NDArray[np.float64]
    rms: NDArray[np.float64]
    max_distance: NDArray[np.float64]
    point_counts: NDArray[np.int64]
    extents: List[NDArray[np.float64]]
    extent_areas: NDArray[np.float64]
    error: float
    seeding_error: float
    history: NDArray[np.float64]
    metric: str
    k_raised_from: Optional[int]
    target_error: Optional[float]
    target_met: Optional[bool]
    duplicates: int
    neighbors: int
    components: int
    estimated_normals: bool
    prepare_s: float
    seeding_s: float
    iterations_s: float
    report: dict[str, Any]

    @property
    def k(self) -> int:
        """Number of proxies."""
        return len(self.rms)


def _as_points(name: str, x: Any) -> NDArray[np.float64]:
    # an Open3D or trimesh point cloud, or anything array-like
    for attr in ("points", "vertices"):
        if hasattr(x, attr) and not isinstance(x, np.ndarray):
            x = np.asarray(getattr(x, attr))
            break
    try:
        return _arrays.as_vertices(x)
    except MeshError as e:
        raise MeshError(str(e).replace("vertices", name).replace("(V, 3)", "(P, 3)")) from None


def partition_points(
    points: Any,
    normals: Optional[ArrayLike] = None,
    *,
    k: Optional[int] = None,
    neighbors: int = DEFAULT_NEIGHBORS,
    metric: str = "l21",
    seeding: str = "hierarchical",
    seed: int = _vsamesh.DEFAULT_SEED,
    iterations: int = _vsamesh.DEFAULT_ITERATIONS,
    tolerance: Optional[float] = None,
    max_error: Optional[float] = None,
    max_relative_error: Optional[float] = None,
    refine_iterations: int = _vsamesh.DEFAULT_REFINE_ITERATIONS,
    teleport_every: int = _vsamesh.DEFAULT_TELEPORT_EVERY,
    teleport_max: int = _vsamesh.DEFAULT_TELEPORT_MAX,
    weights: Optional[ArrayLike] = None,
    raise_k: bool = False,
    assign: str = "flood",
    estimate_normals: bool = False,
    density_weights: bool = True,
    threads: Optional[int] = None,
    progress: Optional[ProgressCallback] = None,
) -> PointPartition:
    """Partitions a point cloud into ``k`` planar proxies (VSA on points; README, "Point
    clouds") — ``vsamesh partition cloud.ply``.

    Args:
        points: ``(P, 3)`` positions (float or integer array), or an Open3D / trimesh point
            cloud.
        normals: ``(P, 3)`` normals (normalised here), or ``None`` to estimate them (PCA over
            the ``neighbors`` nearest points, oriented consistently).
        k: number of proxies (default 50; with ``max_error``: the bound of the search).
        neighbors: nearest neighbours per point for normals, density and the flood graph.
        estimate_normals: estimate normals even when given.
        density_weights: weigh points by the area they stand for (``False``: all 1).
        weights: ``(P,)`` per-point weights multiplying the areas.
        metric, seeding, seed, iterations, tolerance, max_error, max_relative_error,
        refine_iterations, teleport_every, teleport_max, raise_k, assign, threads, progress:
            as in :func:`vsamesh.partition`.

    Returns:
        A :class:`PointPartition`.

    Raises:
        MeshError: invalid points or normals (shape, NaN, fewer than 3 distinct points, all
            collinear, zero normal).
        OptionError: an option out of range (``k`` above the number of points, ``neighbors``
            out of ``2..P-1``, weights of the wrong length...).

    Example:
        >>> import numpy as np, vsamesh
        >>> g = (np.arange(10) + 0.5) / 10
        >>> u, v = [a.ravel() for a in np.meshgrid(g, g)]
        >>> o, l = np.zeros_like(u), np.ones_like(u)
        >>> faces = [np.c_[s, u, v] for s in (o, l)] + [np.c_[u, s, v] for s in (o, l)]
        >>> cube = np.vstack(faces + [np.c_[u, v, s] for s in (o, l)])
        >>> result = vsamesh.partition_points(cube, k=6, metric="l2")
        >>> result.k, bool(result.rms.max() < 1e-9)
        (6, True)
    """
    p = _as_points("points", points)
    n = None
    if normals is not None:
        n = _as_points("normals", normals)
    out = _vsamesh.partition_points(
        p,
        n,
        _partition_options(
            k,
            metric,
            seeding,
            seed,
            iterations,
            tolerance,
            max_error,
            max_relative_error,
            refine_iterations,
            teleport_every,
            teleport_max,
            None,
            weights,
            raise_k,
            assign,
            "auto",
        ),
        neighbors=_arrays.as_int("neighbors", neighbors),
        estimate_normals=bool(estimate_normals),
        density_weights=bool(density_weights),
        threads=None if threads is None else _arrays.as_int("threads", threads),
        progress=_progress(progress),
    )
    return PointPartition(
        labels=out["labels"],
        normals=out["normals"],
        areas=out["areas"],
        centers=out["center"],
        proxy_normals=out["normal"],
        proxy_areas=out["area"],
        proxy_errors=out["proxy_error"],
        rms=out["rms"],
        max_distance=out["max_distance"],
        point_counts=out["point_count"],
        extents=list(out["extent"]),
        extent_areas=out["extent_area"],
        error=out["error"],
        seeding_error=out["seeding_error"],
        history=out["history"],
        metric=out["metric"],
        k_raised_from=out["k_raised_from"],
        target_error=out["target_error"],
        target_met=out["target_met"],
        duplicates=out["duplicates"],
        neighbors=out["neighbors"],
        components=out["components"],
        estimated_normals=out["estimated_normals"],
        prepare_s=out["prepare_s"],
        seeding_s=out["seeding_s"],
        iterations_s=out["iterations_s"],
        report=out["report"],
    )
