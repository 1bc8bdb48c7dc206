"""The user-facing API: :func:`partition`, :func:`approximate` and the stateful
:class:`Approximator`.

Both validate and normalize their inputs here, then delegate to the compiled core
(``vsamesh._vsamesh``), which releases the GIL while it works.
"""

from __future__ import annotations

import copy
import logging
import time
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, NamedTuple, Optional, Sequence, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    import trimesh

from . import _arrays, _vsamesh
from ._errors import MeshingError, OptionError
from ._meshing import OutputMesh

__all__ = [
    "DEFAULT_ITERATIONS",
    "DEFAULT_K",
    "DEFAULT_REFINE_ITERATIONS",
    "DEFAULT_SEED",
    "DEFAULT_SMOOTH_ANGLE",
    "DEFAULT_SMOOTH_FACES",
    "DEFAULT_TELEPORT_EVERY",
    "DEFAULT_TELEPORT_MAX",
    "Approximation",
    "Approximator",
    "Merge",
    "Partition",
    "Progress",
    "Proxies",
    "TargetNotMetWarning",
    "approximate",
    "partition",
]

# The library's defaults (one set for the Rust core, the command line and Python).
DEFAULT_K: int = _vsamesh.DEFAULT_K
DEFAULT_ITERATIONS: int = _vsamesh.DEFAULT_ITERATIONS
DEFAULT_REFINE_ITERATIONS: int = _vsamesh.DEFAULT_REFINE_ITERATIONS
DEFAULT_TELEPORT_EVERY: int = _vsamesh.DEFAULT_TELEPORT_EVERY
DEFAULT_TELEPORT_MAX: int = _vsamesh.DEFAULT_TELEPORT_MAX
DEFAULT_SEED: int = _vsamesh.DEFAULT_SEED
DEFAULT_SMOOTH_ANGLE: float = _vsamesh.DEFAULT_SMOOTH_ANGLE
DEFAULT_SMOOTH_FACES: int = _vsamesh.DEFAULT_SMOOTH_FACES

_log = logging.getLogger("vsamesh")


class TargetNotMetWarning(UserWarning):
    """A distortion target (``max_error``, ``max_relative_error``) was not met: the bound
    ``k`` stopped the search first (the result says so in ``target_met``)."""


class Progress(NamedTuple):
    """What a ``progress=`` callback receives, on the calling thread, after each step.

    Attributes:
        stage: ``"seeded"`` (seeding done), ``"iteration"`` (a Lloyd iteration done),
            ``"inserted"`` (the error-target search inserted a proxy) or ``"meshing"``
            (meshing starts; ``error`` is the partition's).
        iteration: the iteration number, from 1 (``"iteration"`` only, else ``None``).
        k: the number of proxies (``"seeded"``, ``"inserted"``, ``"meshing"``, else ``None``).
        error: the total distortion at that point.
    """

    stage: str
    iteration: Optional[int]
    k: Optional[int]
    error: float


ProgressCallback = Callable[[Progress], Any]


def _progress(callback: Optional[ProgressCallback]) -> Optional[Callable[..., None]]:
    """The raw ``(stage, iteration, k, error)`` callback the compiled module calls: the user's
    callback with a :class:`Progress`, and debug logging. ``None`` when neither is wanted."""
    if not callable(callback) and callback is not None:
        raise OptionError(f"progress must be a callable or None, got {callback!r}")
    logging_on = _log.isEnabledFor(logging.DEBUG)
    if callback is None and not logging_on:
        return None

    def raw(stage: str, iteration: Optional[int], k: Optional[int], error: float) -> None:
        event = Progress(stage, iteration, k, error)
        if logging_on:
            _log.debug("%s", event)
        if callback is not None:
            callback(event)

    return raw


def _threads(threads: Any) -> Optional[int]:
    return None if threads is None else _arrays.as_int("threads", threads, 1)


def _smoothing(
    smooth_normals: Any, smooth_angle: Any, smooth_faces: Any
) -> Optional[tuple[float, int]]:
    if not smooth_normals:
        return None
    return (
        _arrays.as_float("smooth_angle", smooth_angle),
        _arrays.as_int("smooth_faces", smooth_faces),
    )


def _extract(
    engine: _vsamesh.Engine,
    chord_criterion: Any,
    chord_threshold: Any,
    polygon_angle: Any,
    flip_edges: Any,
    allow_invalid: bool,
    max_deviation: Any = None,
    report: bool = False,
    placement: Any = "anchors",
) -> tuple[OutputMesh, Optional[dict[str, Any]]]:
    """The output mesh and, with ``report``, the one-call partition's report completed with
    it (see ``Engine.extract_mesh``)."""
    out = engine.extract_mesh(
        _arrays.as_str("chord_criterion", chord_criterion),
        _arrays.as_optional_float("chord_threshold", chord_threshold),
        _arrays.as_float("polygon_angle", polygon_angle),
        bool(flip_edges),
        _arrays.as_optional_float("max_deviation", max_deviation),
        report,
        _arrays.as_str("placement", placement),
    )
    mesh = OutputMesh._from_dict(out)
    if not mesh.validation.ok and not allow_invalid:
        raise MeshingError(
            f"the output failed validation ({'; '.join(mesh.validation.problems)}); "
            "pass allow_invalid=True to get it anyway"
        )
    return mesh, out.get("report")


@dataclass(frozen=True, eq=False)
class Proxies:
    """The planar proxies of a partition; row ``l`` belongs to the faces labelled ``l``.

    Attributes:
        centers: ``(k, 3)`` float64 — ``X_i``, a point of each plane: the region's (weighted)
            area barycenter, in input coordinates.
        normals: ``(k, 3)`` float64 — ``N_i``, unit normals, oriented like the region's mean
            face normal.
        areas: ``(k,)`` float64 — total (unweighted) area of each region.
        errors: ``(k,)`` float64 — each region's distortion ``E(R_i, P_i)`` in the chosen
            metric (weighted); they sum to the total error.
        face_counts: ``(k,)`` int64 — number of faces in each region (``faces``, its old
            name, is a deprecated alias).
    """

    centers: NDArray[np.float64]
    normals: NDArray[np.float64]
    areas: NDArray[np.float64]
    errors: NDArray[np.float64]
    face_counts: NDArray[np.int64]

    @property
    def faces(self) -> NDArray[np.int64]:
        """Deprecated alias of :attr:`face_counts`."""
        warnings.warn(
            "Proxies.faces is deprecated: use Proxies.face_counts", DeprecationWarning, 2
        )
        return self.face_counts

    def __len__(self) -> int:
        return len(self.areas)

    def __repr__(self) -> str:
        return f"Proxies(k={len(self)})"


def _proxies(arrays: Any) -> Proxies:
    centers, normals, areas, errors, faces = arrays
    return Proxies(centers=centers, normals=normals, areas=areas, errors=errors, face_counts=faces)


class Merge(NamedTuple):
    """A merge of two adjacent regions ``i < j`` and the distortion it adds
    (``E(R_i ∪ R_j) − E(R_i) − E(R_j)``, computed from additive moments)."""

    i: int
    j: int
    cost: float


def _merge(m: Optional[tuple[int, int, float]]) -> Optional[Merge]:
    return None if m is None else Merge(*m)


class Approximator:
    """The stateful VSA engine for one mesh (paper §3): seed, iterate, insert, merge, split,
    teleport in any order — what an interactive session needs.

    Args:
        mesh_or_vertices: a mesh object with ``.vertices`` and ``.faces`` (e.g. a
            ``trimesh.Trimesh``), a ``(vertices, faces)`` tuple, or the ``(V, 3)`` vertex
            array (any float dtype, or integers; converted to float64 without loss).
        faces: ``(F, 3)`` vertex indices (any integer dtype, or integral floats), when the
            first argument is the vertex array.
        metric: ``"l21"`` (default; normals, paper §2.4) or ``"l2"`` (squared distances).
        weights: ``(F,)`` per-face weights multiplying the face areas in the metric (the
            paper's "painting", finite, >= 0), or ``None`` (default: all 1).
        smooth_normals: smooth the normal field before partitioning (§3.5). Default
            ``False``.
        smooth_angle: smoothing: largest angle to the seed normal, degrees. Default 10,
            range (0, 180].
        smooth_faces: smoothing: most faces collected per neighbourhood. Default 20, >= 1.
        teleport_every: the ``run`` methods attempt a teleportation step after every this
            many iterations (0 = never); default 5, as :func:`partition`.
        teleport_max: most proxies one teleportation step moves; default 1000, as
            :func:`partition` (1: the paper's single teleportation).
        assign: ``"flood"`` (default), ``"auto"`` or ``"boundary"``, see
            :meth:`set_assignment`.
        keep_best: the ``run`` methods end in the state of least distortion met (as
            :func:`partition`); default ``True``. ``False``: the state of the last iteration.
        threads: worker threads of the long calls (``None``, default: all cores, or
            ``RAYON_NUM_THREADS``); results do not depend on it.

    With the defaults, ``seed(k)`` then ``run(n)`` is exactly ``partition(mesh, k=k,
    iterations=n)`` (the same defaults, tested).

    Raises:
        MeshError: invalid arrays (shape, dtype, index range, NaN, repeated vertex in a face).
        OptionError: unknown metric, invalid weights or smoothing options.

    The long calls (``seed``, ``iterate``, the ``run`` methods, ``extract_mesh``) release the
    GIL and stop on Ctrl-C (``KeyboardInterrupt``) within about one Lloyd iteration, leaving
    the approximator in the state of its last completed step. ``copy.copy`` and
    ``copy.deepcopy`` give independent copies; an approximator cannot be pickled (its engine
    is native state): pickle the results of :func:`partition` instead.

    Faces that repeat a vertex are refused; zero-area faces, boundaries, several components
    and non-manifold edges are fine (every connected component gets its own proxies).

    Example:
        >>> import trimesh
        >>> ap = Approximator(trimesh.creation.icosphere(3), metric="l2")
        >>> ap.seed(20)
        >>> error = ap.run(10)
        >>> merged = ap.merge_best()
        >>> ap.add_proxies(2)
        2
        >>> ap.num_proxies, ap.run(5) <= error
        (21, True)
    """

    _engine: _vsamesh.Engine
    _keep_best: bool

    def __init__(
        self,
        mesh_or_vertices: Any,
        faces: Optional[ArrayLike] = None,
        *,
        metric: str = "l21",
        weights: Optional[ArrayLike] = None,
        smooth_normals: bool = False,
        smooth_angle: float = DEFAULT_SMOOTH_ANGLE,
        smooth_faces: int = DEFAULT_SMOOTH_FACES,
        teleport_every: int = DEFAULT_TELEPORT_EVERY,
        teleport_max: int = DEFAULT_TELEPORT_MAX,
        assign: str = "flood",
        keep_best: bool = True,
        threads: Optional[int] = None,
        components: str = "auto",
    ) -> None:
        v, f = _arrays.as_mesh(mesh_or_vertices, faces)
        self._engine = _vsamesh.Engine(
            v,
            f,
            _arrays.as_str("metric", metric),
            _arrays.as_weights(weights),
            _smoothing(smooth_normals, smooth_angle, smooth_faces),
            _threads(threads),
            _arrays.as_str("components", components),
        )
        self.set_teleport_every(teleport_every)
        self.set_teleport_max(teleport_max)
        self.set_assignment(assign)
        self._keep_best = bool(keep_best)

    @classmethod
    def _from_engine(cls, engine: _vsamesh.Engine) -> Approximator:
        ap = cls.__new__(cls)
        ap._engine = engine
        ap._keep_best = True
        return ap

    def __copy__(self) -> Approximator:
        ap = Approximator._from_engine(self._engine.copy())
        ap._keep_best = self._keep_best
        return ap

    def __deepcopy__(self, memo: dict[int, Any]) -> Approximator:
        return self.__copy__()

    def __reduce__(self) -> Any:
        raise TypeError(
            "an Approximator cannot be pickled (its engine is native state); pickle the "
            "result of vsamesh.partition()/approximate() (its approximator is dropped) or "
            "the labels and proxies"
        )

    @property
    def threads(self) -> Optional[int]:
        """Worker threads of the long calls (``None``: all cores); settable."""
        return self._engine.threads

    @threads.setter
    def threads(self, threads: Optional[int]) -> None:
        self._engine.set_threads(_threads(threads))

    @property
    def keep_best(self) -> bool:
        """Whether the ``run`` methods end in the state of least distortion met; settable."""
        return self._keep_best

    @keep_best.setter
    def keep_best(self, keep_best: bool) -> None:
        self._keep_best = bool(keep_best)

    def __repr__(self) -> str:
        return (
            f"Approximator(faces={self.num_faces}, metric={self.metric!r}, "
            f"proxies={self.num_proxies}, error={self.error:.6g})"
        )

    # seeding

    def seed(self, k: int, method: str = "hierarchical", seed: int = 0) -> None:
        """Places ``k`` proxies, replacing any current partition, then floods and fits once.

        Args:
            k: number of proxies, ``num_components <= k <= num_faces``.
            method: ``"hierarchical"`` (default: batches that double the count at the worst
                faces of the worst regions), ``"incremental"`` (farthest-point, one at a
                time, §3.5) or ``"random"`` (area-weighted random faces).
            seed: random seed in ``[0, 2**64)``; default 0. Same seed, same result.

        Raises:
            OptionError: ``k`` out of range, unknown ``method``.
        """
        self._engine.seed(
            _arrays.as_int("k", k, 1),
            _arrays.as_str("method", method),
            _arrays.as_int("seed", seed),
        )

    def seed_faces(self, faces: Sequence[int]) -> None:
        """Seeds one proxy per given face index (every connected component needs one, no
        face twice); each starts with its face's plane, then floods and fits once.

        Raises:
            ApproxError: a face index out of range, repeated, or a component without a seed.
        """
        self._engine.seed_faces(
            [_arrays.as_int("face", f) for f in np.asarray(faces).reshape(-1).tolist()]
        )

    # iterating

    def iterate(self) -> float:
        """One Lloyd iteration (re-seed each region at its best face, flood, refit; or, with
        :meth:`set_assignment` ``"boundary"``, relax the region boundaries, refit; with
        ``"auto"`` the first while floods pay, then the second); returns
        the new total distortion. Raises :class:`ApproxError` before :meth:`seed`."""
        return self._engine.iterate()

    def run(self, iterations: int, *, progress: Optional[ProgressCallback] = None) -> float:
        """Runs ``iterations`` Lloyd iterations (with a teleportation attempt after every
        ``teleport_every``, see :meth:`set_teleport_every`), ending, with ``keep_best`` (the
        default), in the state of least distortion met; returns the total distortion.
        ``progress`` is called with a :class:`Progress` after each iteration."""
        n = _arrays.as_int("iterations", iterations)
        if self._keep_best:
            return self._engine.run_keep_best(n, None, _progress(progress))
        return self._engine.run(n, _progress(progress))

    def run_to_convergence(
        self,
        tolerance: float = 1e-3,
        max_iterations: int = 100,
        *,
        progress: Optional[ProgressCallback] = None,
    ) -> float:
        """Iterates until an iteration lowers the distortion by less than the fraction
        ``tolerance`` (>= 0; default 1e-3) of its previous value, at most
        ``max_iterations`` (default 100) times (ending in the best state met with
        ``keep_best``); returns the total distortion."""
        t = _arrays.as_float("tolerance", tolerance)
        n = _arrays.as_int("max_iterations", max_iterations)
        if self._keep_best:
            return self._engine.run_keep_best(n, t, _progress(progress))
        return self._engine.run_to_convergence(t, n, _progress(progress))

    def run_keep_best(
        self,
        iterations: int,
        tolerance: Optional[float] = None,
        *,
        progress: Optional[ProgressCallback] = None,
    ) -> float:
        """Like :meth:`run` (or, with a ``tolerance``, :meth:`run_to_convergence`) but ends in
        the state of least distortion met on the way whatever ``keep_best`` says — what
        :func:`partition` does (Lloyd steps are not guaranteed to descend, notably with L2
        on curved surfaces). Returns the total distortion."""
        return self._engine.run_keep_best(
            _arrays.as_int("iterations", iterations),
            _arrays.as_optional_float("tolerance", tolerance),
            _progress(progress),
        )

    def set_teleport_every(self, n: int) -> None:
        """Makes the ``run`` methods attempt a teleportation step after every ``n`` iterations
        (0 = never; default 5, as :func:`partition`)."""
        self._engine.set_teleport_every(_arrays.as_int("n", n))

    def set_teleport_max(self, n: int) -> None:
        """Sets how many proxies one teleportation step of the ``run`` methods may move
        (see :meth:`teleport_batch`); default 1000, as :func:`partition` (1: the paper's
        single teleportation). Range >= 1."""
        self._engine.set_teleport_max(_arrays.as_int("n", n, 1))

    def set_assignment(self, assignment: str) -> None:
        """Sets how Lloyd iterations reassign faces: ``"flood"`` (default, the paper's: re-seed
        and flood the whole mesh every iteration), ``"auto"`` (the paper's floods while each
        lowers the distortion by 5 % or more, then boundary relaxation: lower distortion in less
        time, more ragged regions; README, "Assignment") or ``"boundary"`` (after one flood, move faces on region boundaries to
        better-fitting adjacent regions: much faster, never raises the distortion, reaches a
        different partition)."""
        self._engine.set_assignment(_arrays.as_str("assignment", assignment))

    @property
    def assignment(self) -> str:
        """``"flood"``, ``"auto"`` or ``"boundary"`` (see :meth:`set_assignment`)."""
        return self._engine.assignment

    # proxy operations (paper §3.5)

    def add_proxies(self, n: int = 1) -> int:
        """Inserts up to ``n`` proxies (default 1) at the worst faces of the ``n`` regions of
        largest distortion, then floods and refits once; returns how many were inserted
        (regions of a single face cannot give one)."""
        return self._engine.add_proxies(_arrays.as_int("n", n))

    def merge(self, i: int, j: int) -> None:
        """Merges the adjacent regions ``i`` and ``j`` into one proxy labelled ``min(i, j)``;
        labels above ``max(i, j)`` shift down by one. Raises :class:`ApproxError` if they do
        not touch or an index is out of range."""
        self._engine.merge(_arrays.as_int("i", i), _arrays.as_int("j", j))

    def best_merge(self) -> Optional[Merge]:
        """The merge of two adjacent regions that adds the least distortion, without doing
        it; ``None`` when no two regions touch."""
        return _merge(self._engine.best_merge())

    def merge_best(self) -> Optional[Merge]:
        """Performs :meth:`best_merge` (proxy deletion, §3.5); returns it, or ``None`` if no
        two regions touch."""
        return _merge(self._engine.merge_best())

    def split(self, i: int) -> None:
        """Splits region ``i`` in two: its face of least error keeps proxy ``i``, its worst
        face seeds a new proxy (label ``num_proxies``), and the two flood the region's faces
        only. Raises :class:`ApproxError` for a one-face region."""
        self._engine.split(_arrays.as_int("i", i))

    def split_regions(self, regions: Sequence[int]) -> int:
        """Splits each listed region as :meth:`split` does, all with one flood restricted to
        their faces; repeated labels count once, regions of a single face (or whose faces all
        have the same error) are skipped. Returns the number split.

        Raises:
            ApproxError: before :meth:`seed`, or a label out of range.
        """
        return self._engine.split_regions(
            [_arrays.as_int("region", r) for r in np.asarray(regions).reshape(-1).tolist()]
        )

    def teleport(self) -> bool:
        """One teleportation attempt (§3.5): if the cheapest merge adds less than half the
        error of the worst region, merge that pair and re-insert the freed proxy at the worst
        face of the worst region (``k`` is unchanged). Returns whether it happened."""
        return self._engine.teleport()

    def teleport_batch(self, max: int) -> int:
        """Up to ``max`` (>= 1) teleportations decided together and carried out with one
        flood: the ``t``-th cheapest merge of two untouched adjacent regions is paired with
        the ``t``-th worst untouched region, accepted while it passes the paper's test.
        Returns how many were made; ``k`` is unchanged."""
        return self._engine.teleport_batch(_arrays.as_int("max", max, 1))

    def set_weights(self, weights: Optional[ArrayLike]) -> None:
        """Replaces the per-face weights (``(F,)``, finite, >= 0; ``None`` = all 1); the
        partition is kept and its proxies refitted."""
        self._engine.set_weights(_arrays.as_weights(weights))

    def adjacent_regions(self) -> NDArray[np.int64]:
        """``(m, 2)`` int64 pairs ``i < j`` of regions sharing an edge, sorted."""
        return self._engine.adjacent_regions()

    # meshing (paper §4)

    def extract_mesh(
        self,
        *,
        chord_criterion: str = "balanced",
        chord_threshold: Optional[float] = None,
        polygon_angle: float = 20.0,
        flip_edges: bool = True,
        allow_invalid: bool = False,
        max_deviation: Optional[float] = None,
        placement: str = "anchors",
    ) -> OutputMesh:
        """Builds the concise mesh of the current partition: anchors, chords, a discrete
        constrained Delaunay triangulation, edge flips, polygons.

        Args:
            chord_criterion: ``"balanced"`` (default: the output fitted to the partition's
                own deviation ε, the farthest input vertex from its region's plane — a split
                wherever ``d·sin(N_i, N_j)`` exceeds ε, by the paper's test only above ε/4,
                and interior vertices where a region's input strays farther than ε from its
                triangles), ``"paper"`` (split boundary
                arcs while ``d·sin(N_i, N_j)/|ab|`` exceeds the threshold), ``"distance"`` (while
                ``d / diagonal`` does) or ``"deviation"`` (split boundary arcs, and add anchors
                inside regions, until the output and the input are within
                ``threshold · diagonal`` of each other both ways, measured locally).
            chord_threshold: >= 0; ``None`` (default) for 0.01 (deviation), 0.2 (balanced,
                paper) or 0.005 (distance). Smaller is finer.
            max_deviation: a target, fraction of the bounding-box diagonal (> 0): the meshing
                is refined until the output's measured symmetric Hausdorff distance to the
                input is at most this (``OutputMesh.hausdorff_relative``,
                ``OutputMesh.target_met``); the chord criterion is then ``"deviation"``.
                Default ``None`` (off).
            polygon_angle: largest normal deviation, in degrees, when merging triangles into
                polygons. Default 20, range [0, 90).
            flip_edges: run the compactness edge-flip pass. Default ``True``.
            allow_invalid: return an output that fails validation instead of raising.
            placement: where the output vertices go: ``"anchors"`` (default: the paper's
                projected anchors) or ``"quadric"`` (each moved toward the minimum of the
                quadric of the input faces around it, kept only where the output stays valid
                and the local deviation falls; ``OutputMesh.refinement.placed_vertices``
                counts them) — ``vsamesh approximate --placement``.

        Raises:
            ApproxError: before :meth:`seed`.
            MeshingError: a region covers a whole closed component (use at least two proxies
                per closed component), or the output fails validation.
            OptionError: an option out of range.
        """
        return _extract(
            self._engine,
            chord_criterion,
            chord_threshold,
            polygon_angle,
            flip_edges,
            allow_invalid,
            max_deviation,
            placement=placement,
        )[0]

    # state

    @property
    def labels(self) -> NDArray[np.int32]:
        """``(F,)`` int32 region label of each face (input order), in ``0..num_proxies``."""
        return self._engine.labels

    @property
    def proxies(self) -> Proxies:
        """The current :class:`Proxies`."""
        return _proxies(self._engine.proxies)

    @property
    def error(self) -> float:
        """Current total distortion ``Σ E(R_i, P_i)``."""
        return self._engine.error

    @property
    def history(self) -> NDArray[np.float64]:
        """``(n,)`` float64 distortion after each Lloyd iteration since the last seeding."""
        return self._engine.history

    @property
    def seeding_error(self) -> float:
        """Distortion right after the last seeding."""
        return self._engine.seeding_error

    @property
    def face_normals(self) -> NDArray[np.float64]:
        """``(F, 3)`` float64 unit face normals the metric sees (smoothed if enabled; zero
        for zero-area faces)."""
        return self._engine.face_normals

    @property
    def num_proxies(self) -> int:
        """Current number of proxies (0 before seeding)."""
        return self._engine.num_proxies

    @property
    def num_faces(self) -> int:
        """Number of faces ``F``."""
        return self._engine.num_faces

    @property
    def num_components(self) -> int:
        """Number of edge-connected components: the smallest possible ``k``."""
        return self._engine.num_components

    @property
    def metric(self) -> str:
        """``"l21"`` or ``"l2"``."""
        return self._engine.metric


@dataclass(frozen=True, eq=False)
class Partition:
    """The result of :func:`partition` (and the partition part of :func:`approximate`).

    Attributes:
        labels: ``(F,)`` int32 region of each face, in input face order, in ``0..k``.
        proxies: the ``k`` planar :class:`Proxies`.
        error: total distortion ``Σ E(R_i, P_i)`` (the sum of ``proxies.errors``).
        seeding_error: distortion right after seeding.
        history: ``(n,)`` float64 distortion after each Lloyd iteration.
        metric: ``"l21"`` or ``"l2"``.
        k_raised_from: the requested ``k`` when ``raise_k`` raised it to the number of
            connected components, else ``None``.
        seeding_s: seconds spent seeding.
        iterations_s: seconds spent in the Lloyd iterations after seeding.
        target_error: the absolute distortion a ``max_error`` / ``max_relative_error``
            search aimed at (the smaller of the two), ``None`` without a target.
        target_met: whether ``error <= target_error``; ``False`` when the bound ``k`` stopped
            the search first (a :class:`TargetNotMetWarning` is also issued), ``None``
            without a target.
        approximator: the engine in its final state, for further edits (this result is a
            snapshot: it does not follow them). ``None`` in a result that was pickled
            (the engine is native state and is not pickled); ``copy.deepcopy`` copies it.
        report: the run's report as a dict of plain Python values, the keys of
            ``vsamesh partition --json`` (``vsamesh approximate --json`` for an
            :class:`Approximation`, with ``output``): the library's one report, so both front
            ends carry the same fields. ``file`` is ``None`` (arrays, not a file), the
            ``repair`` counts are 0 (no load-time repair) and the timings of loading are 0.

    Results pickle (for multiprocessing, joblib, dask) and deep-copy; everything but the
    ``approximator`` survives a pickle round trip.
    """

    labels: NDArray[np.int32]
    proxies: Proxies
    error: float
    seeding_error: float
    history: NDArray[np.float64]
    metric: str
    k_raised_from: Optional[int]
    seeding_s: float
    iterations_s: float
    target_error: Optional[float]
    target_met: Optional[bool]
    approximator: Optional[Approximator]
    report: dict[str, Any]

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["approximator"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)

    def __deepcopy__(self, memo: dict[int, Any]) -> Partition:
        new = object.__new__(type(self))
        for name, value in self.__dict__.items():
            object.__setattr__(new, name, copy.deepcopy(value, memo))
        return new

    @property
    def k(self) -> int:
        """Number of proxies."""
        return len(self.proxies)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(faces={len(self.labels)}, k={self.k}, metric={self.metric!r}, "
            f"error={self.error:.6g}, iterations={len(self.history)})"
        )


@dataclass(frozen=True, eq=False, repr=False)
class Approximation(Partition):
    """The result of :func:`approximate`: a :class:`Partition` and its output mesh.

    Attributes:
        mesh: the :class:`OutputMesh` (polygons, triangles, validation).
    """

    mesh: OutputMesh

    def __repr__(self) -> str:
        return f"{super().__repr__()[:-1]}, mesh={self.mesh!r})"

    def to_trimesh(self) -> trimesh.Trimesh:
        """The output triangulation as a ``trimesh.Trimesh`` (see
        :meth:`OutputMesh.to_trimesh`)."""
        return self.mesh.to_trimesh()


_PARTITION_ARGS = """
Args:
        mesh_or_vertices: a mesh object with ``.vertices`` and ``.faces`` (e.g. a
            ``trimesh.Trimesh`` or a :class:`Mesh` from :func:`load`), a
            ``(vertices, faces)`` tuple, or the ``(V, 3)`` vertex array (any float dtype, or
            integers; converted to float64 without loss).
        faces: ``(F, 3)`` vertex indices (any integer dtype, or integral floats), when the
            first argument is the vertex array.
        k: number of proxies, ``num_components <= k <= F``; ``None`` (default) means
            ``DEFAULT_K`` (50). With a target (``max_error``, ``max_relative_error``), the
            upper bound of the search, ``None`` meaning no bound but ``F``; when the bound
            stops the search before the target, ``target_met`` is ``False`` and a
            :class:`TargetNotMetWarning` is issued.
        metric: ``"l21"`` (default) or ``"l2"``.
        seeding: ``"hierarchical"`` (default), ``"incremental"`` or ``"random"``.
        seed: random seed in ``[0, 2**64)``, default 0: same inputs and seed, same result.
        iterations: Lloyd iterations after seeding, default 20 (the maximum when
            ``convergence`` is set).
        tolerance: stop once an iteration lowers the distortion by less than this fraction
            (>= 0; the CLI's ``--tolerance``). Default ``None``: run all ``iterations``.
            ``convergence=`` is its deprecated old name.
        max_error: absolute distortion target (>= 0): proxies are inserted one at a time
            (each followed by ``refine_iterations`` iterations) until the error is at most
            this — the smallest ``k`` found by insertion. Default ``None``.
        max_relative_error: relative distortion target in [0, 1]: a fraction of the
            distortion with one proxy per connected component (scale-free, as CGAL's
            ``min_error_drop``); with ``max_error`` too, the smaller target applies. Default
            ``None``.
        refine_iterations: iterations after each insertion of the ``max_error`` search,
            default 3.
        teleport_every: attempt a teleportation step (§3.5) after every this many iterations;
            0 = never. Default 5.
        teleport_max: most proxies moved by one teleportation step (all in one flood, see
            :meth:`Approximator.teleport_batch`). Default 1000, >= 1; 1 is the paper's single
            teleportation.
        smooth_normals: smooth the normal field first (§3.5). Default ``False``.
        smooth_angle: smoothing: largest angle to the seed normal, degrees. Default 10,
            range (0, 180].
        smooth_faces: smoothing: most faces collected per neighbourhood. Default 20, >= 1.
        weights: ``(F,)`` per-face weights (finite, >= 0) multiplying the face areas in the
            metric, or ``None`` (default: all 1).
        raise_k: when ``k`` is below the number of connected components, raise it (reported
            in ``k_raised_from``) instead of failing. Default ``False``.
        components: whether regions may span connected components (the CLI's
            ``--components``): ``"auto"`` (default: proximity adjacency when ``k`` is below
            the number of components and ``raise_k`` is off), ``"proximity"`` (always link
            nearby components, bridging far ones) or ``"separate"`` (one proxy per component
            at least). README, "Many parts: proximity adjacency".
        assign: how each Lloyd iteration reassigns faces: ``"flood"`` (default, the paper's,
            every iteration), ``"auto"`` (floods while each lowers the distortion by 5 % or
            more, then boundary relaxation; README, "Assignment") or ``"boundary"``
            (one flood, then boundary relaxation: much faster, never raises the distortion, a
            different partition; README, "Assignment").
        threads: worker threads for this call (``None``, default: all cores, or
            ``RAYON_NUM_THREADS``); the result does not depend on it.
        progress: called on the calling thread with a :class:`Progress` after seeding, each
            iteration and each insertion (an exception it raises stops the call and
            propagates). Progress is also logged at DEBUG level to the ``"vsamesh"`` logger.

    The call releases the GIL and stops on Ctrl-C (``KeyboardInterrupt``) within about one
    Lloyd iteration."""


_F = TypeVar("_F", bound=Callable[..., Any])


def _with_partition_args(f: _F) -> _F:
    """Puts the shared argument list in place of ``{args}`` in ``f``'s docstring."""
    if f.__doc__:
        f.__doc__ = f.__doc__.replace("{args}", _PARTITION_ARGS.strip("\n"))
    return f


def _partition_options(
    k: Any,
    metric: Any,
    seeding: Any,
    seed: Any,
    iterations: Any,
    tolerance: Any,
    max_error: Any,
    max_relative_error: Any,
    refine_iterations: Any,
    teleport_every: Any,
    teleport_max: Any,
    smoothing: Optional[tuple[float, int]],
    weights: Any,
    raise_k: Any,
    assign: Any,
    components: Any,
) -> _vsamesh._PartitionOptions:
    """The partition options checked and converted, as the compiled module takes them (one
    dict for meshes and point clouds: ``_vsamesh.pyi``'s ``_PartitionOptions``)."""
    return {
        "k": None if k is None else _arrays.as_int("k", k, 1),
        "metric": _arrays.as_str("metric", metric),
        "seeding": _arrays.as_str("seeding", seeding),
        "seed": _arrays.as_int("seed", seed),
        "iterations": _arrays.as_int("iterations", iterations),
        "tolerance": _arrays.as_optional_float("tolerance", tolerance),
        "max_error": _arrays.as_optional_float("max_error", max_error),
        "max_relative_error": _arrays.as_optional_float("max_relative_error", max_relative_error),
        "refine_iterations": _arrays.as_int("refine_iterations", refine_iterations),
        "teleport_every": _arrays.as_int("teleport_every", teleport_every),
        "teleport_max": _arrays.as_int("teleport_max", teleport_max, 1),
        "smoothing": smoothing,
        "weights": _arrays.as_weights(weights),
        "raise_k": bool(raise_k),
        "assign": _arrays.as_str("assign", assign),
        "components": _arrays.as_str("components", components),
    }


def _partition(
    mesh_or_vertices: Any,
    faces: Any,
    k: Any,
    metric: Any,
    seeding: Any,
    seed: Any,
    iterations: Any,
    tolerance: Any,
    convergence: Any,
    max_error: Any,
    max_relative_error: Any,
    refine_iterations: Any,
    teleport_every: Any,
    teleport_max: Any,
    smooth_normals: Any,
    smooth_angle: Any,
    smooth_faces: Any,
    weights: Any,
    raise_k: Any,
    assign: Any,
    components: Any,
    threads: Any,
    progress: Any,
) -> tuple[_vsamesh.Engine, dict[str, Any]]:
    v, f = _arrays.as_mesh(mesh_or_vertices, faces, k_hint=True)
    if convergence is not None:
        warnings.warn(
            "convergence= is deprecated: use tolerance= (the CLI's --tolerance)",
            DeprecationWarning,
            3,
        )
        if tolerance is None:
            tolerance = convergence
    t0 = time.perf_counter()
    engine, out = _vsamesh.partition(
        v,
        f,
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
            _smoothing(smooth_normals, smooth_angle, smooth_faces),
            weights,
            raise_k,
            assign,
            components,
        ),
        threads=_threads(threads),
        progress=_progress(progress),
    )
    _log.info(
        "partition: %d faces, k = %d, %s error %.6e, %d iterations, %.3f s",
        len(f),
        len(out["proxies"][2]),
        engine.metric,
        out["error"],
        len(out["history"]),
        time.perf_counter() - t0,
    )
    if out["target_warning"] is not None:
        _log.warning("%s", out["target_warning"])
        warnings.warn(out["target_warning"], TargetNotMetWarning, 3)
    return engine, out


def _fields(engine: _vsamesh.Engine, out: dict[str, Any]) -> dict[str, Any]:
    return dict(
        labels=out["labels"],
        proxies=_proxies(out["proxies"]),
        error=out["error"],
        seeding_error=out["seeding_error"],
        history=out["history"],
        metric=engine.metric,
        k_raised_from=out["k_raised_from"],
        seeding_s=out["seeding_s"],
        iterations_s=out["iterations_s"],
        target_error=out["target_error"],
        target_met=out["target_met"],
        approximator=Approximator._from_engine(engine),
        report=out["report"],
    )


@_with_partition_args
def partition(
    mesh_or_vertices: Any,
    faces: Optional[ArrayLike] = None,
    *,
    k: Optional[int] = None,
    metric: str = "l21",
    seeding: str = "hierarchical",
    seed: int = DEFAULT_SEED,
    iterations: int = DEFAULT_ITERATIONS,
    tolerance: Optional[float] = None,
    max_error: Optional[float] = None,
    max_relative_error: Optional[float] = None,
    refine_iterations: int = DEFAULT_REFINE_ITERATIONS,
    teleport_every: int = DEFAULT_TELEPORT_EVERY,
    teleport_max: int = DEFAULT_TELEPORT_MAX,
    smooth_normals: bool = False,
    smooth_angle: float = DEFAULT_SMOOTH_ANGLE,
    smooth_faces: int = DEFAULT_SMOOTH_FACES,
    weights: Optional[ArrayLike] = None,
    raise_k: bool = False,
    assign: str = "flood",
    threads: Optional[int] = None,
    progress: Optional[ProgressCallback] = None,
    convergence: Optional[float] = None,
    components: str = "auto",
) -> Partition:
    """Partitions a triangle mesh into ``k`` regions with planar proxies (Variational Shape
    Approximation, Cohen-Steiner, Alliez, Desbrun 2004) — ``vsamesh partition``.

    {args}

    Returns:
        A :class:`Partition` with ``labels``, ``proxies``, ``error``, ``history``...

    Raises:
        MeshError: invalid arrays (shape, dtype, index range, NaN, repeated vertex in a face).
        OptionError: an option out of range or of the wrong type.

    Example:
        >>> import trimesh, vsamesh
        >>> result = vsamesh.partition(trimesh.creation.box(), k=6)
        >>> result.k, result.error < 1e-12
        (6, True)
    """
    engine, out = _partition(
        mesh_or_vertices,
        faces,
        k,
        metric,
        seeding,
        seed,
        iterations,
        tolerance,
        convergence,
        max_error,
        max_relative_error,
        refine_iterations,
        teleport_every,
        teleport_max,
        smooth_normals,
        smooth_angle,
        smooth_faces,
        weights,
        raise_k,
        assign,
        components,
        threads,
        progress,
    )
    return Partition(**_fields(engine, out))


@_with_partition_args
def approximate(
    mesh_or_vertices: Any,
    faces: Optional[ArrayLike] = None,
    *,
    k: Optional[int] = None,
    metric: str = "l21",
    seeding: str = "hierarchical",
    seed: int = DEFAULT_SEED,
    iterations: int = DEFAULT_ITERATIONS,
    tolerance: Optional[float] = None,
    max_error: Optional[float] = None,
    max_relative_error: Optional[float] = None,
    refine_iterations: int = DEFAULT_REFINE_ITERATIONS,
    teleport_every: int = DEFAULT_TELEPORT_EVERY,
    teleport_max: int = DEFAULT_TELEPORT_MAX,
    smooth_normals: bool = False,
    smooth_angle: float = DEFAULT_SMOOTH_ANGLE,
    smooth_faces: int = DEFAULT_SMOOTH_FACES,
    weights: Optional[ArrayLike] = None,
    raise_k: bool = False,
    assign: str = "flood",
    threads: Optional[int] = None,
    progress: Optional[ProgressCallback] = None,
    convergence: Optional[float] = None,
    components: str = "auto",
    chord_criterion: str = "balanced",
    chord_threshold: Optional[float] = None,
    polygon_angle: float = 20.0,
    flip_edges: bool = True,
    allow_invalid: bool = False,
    max_deviation: Optional[float] = None,
    placement: str = "anchors",
) -> Approximation:
    """Partitions a triangle mesh into ``k`` planar proxies, then builds the concise
    polygon mesh of the partition (paper §3 and §4) — ``vsamesh approximate``.

    {args}
        chord_criterion, chord_threshold, polygon_angle, flip_edges, allow_invalid,
            max_deviation, placement: meshing options, see :meth:`Approximator.extract_mesh` (with
            ``max_deviation``, ``k`` is used as given: the CLI chooses it when ``-k`` is absent).

    Returns:
        An :class:`Approximation`: the :class:`Partition` fields and ``mesh``, the
        :class:`OutputMesh`.

    Raises:
        MeshError: invalid arrays (shape, dtype, index range, NaN, repeated vertex in a face).
        OptionError: an option out of range or of the wrong type.
        MeshingError: a region covers a whole closed component, or the output fails
            validation (see ``allow_invalid``).

    Example:
        >>> import trimesh, vsamesh
        >>> result = vsamesh.approximate(trimesh.creation.icosphere(3), k=20)
        >>> result.mesh.validation.closed, result.mesh.num_polygons < 100
        (True, True)
    """
    engine, out = _partition(
        mesh_or_vertices,
        faces,
        k,
        metric,
        seeding,
        seed,
        iterations,
        tolerance,
        convergence,
        max_error,
        max_relative_error,
        refine_iterations,
        teleport_every,
        teleport_max,
        smooth_normals,
        smooth_angle,
        smooth_faces,
        weights,
        raise_k,
        assign,
        components,
        threads,
        progress,
    )
    if progress is not None:
        progress(Progress("meshing", None, len(out["proxies"][2]), out["error"]))
    mesh, report = _extract(
        engine,
        chord_criterion,
        chord_threshold,
        polygon_angle,
        flip_edges,
        allow_invalid,
        max_deviation,
        report=True,
        placement=placement,
    )
    _log.info(
        "meshing: %d polygons, %d vertices, %.3f s",
        mesh.num_polygons,
        len(mesh.vertices),
        mesh.meshing_s,
    )
    fields = _fields(engine, out)
    fields["report"] = report
    return Approximation(**fields, mesh=mesh)
