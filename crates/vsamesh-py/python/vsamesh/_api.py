"""The user-facing API: :func:`approximate` and the stateful :class:`Approximator`.

Both validate and normalize their inputs here, then delegate to the compiled core
(``vsamesh._vsamesh``), which releases the GIL while it works.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple, Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _vsamesh

__all__ = ["Approximation", "Approximator", "Merge", "Proxies", "approximate"]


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
        faces: ``(k,)`` int64 — number of faces in each region.
    """

    centers: NDArray[np.float64]
    normals: NDArray[np.float64]
    areas: NDArray[np.float64]
    errors: NDArray[np.float64]
    faces: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.areas)

    def __repr__(self) -> str:
        return f"Proxies(k={len(self)})"


def _proxies(arrays: Any) -> Proxies:
    centers, normals, areas, errors, faces = arrays
    return Proxies(centers=centers, normals=normals, areas=areas, errors=errors, faces=faces)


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
        smooth_normals: smooth the normal field before partitioning (§3.5; 10° threshold,
            20-face cap; affects ``"l21"`` only). Default ``False``.

    Raises:
        MeshError: invalid arrays (shape, dtype, index range, NaN, repeated vertex in a face).
        OptionError: unknown metric, invalid weights.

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

    def __init__(
        self,
        mesh_or_vertices: Any,
        faces: Optional[ArrayLike] = None,
        *,
        metric: str = "l21",
        weights: Optional[ArrayLike] = None,
        smooth_normals: bool = False,
    ) -> None:
        v, f = _arrays.as_mesh(mesh_or_vertices, faces)
        self._engine = _vsamesh.Engine(
            v,
            f,
            _arrays.as_str("metric", metric),
            _arrays.as_weights(weights),
            bool(smooth_normals),
        )

    @classmethod
    def _from_engine(cls, engine: _vsamesh.Engine) -> Approximator:
        ap = cls.__new__(cls)
        ap._engine = engine
        return ap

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
        """One Lloyd iteration (re-seed each region at its best face, flood, refit); returns
        the new total distortion. Raises :class:`ApproxError` before :meth:`seed`."""
        return self._engine.iterate()

    def run(self, iterations: int) -> float:
        """Runs ``iterations`` Lloyd iterations (with a teleportation attempt after every
        ``teleport_every``, see :meth:`set_teleport_every`); returns the total distortion."""
        return self._engine.run(_arrays.as_int("iterations", iterations))

    def run_to_convergence(self, tolerance: float = 1e-3, max_iterations: int = 100) -> float:
        """Iterates until an iteration lowers the distortion by less than the fraction
        ``tolerance`` (>= 0; default 1e-3) of its previous value, at most
        ``max_iterations`` (default 100) times; returns the total distortion."""
        return self._engine.run_to_convergence(
            _arrays.as_float("tolerance", tolerance),
            _arrays.as_int("max_iterations", max_iterations),
        )

    def set_teleport_every(self, n: int) -> None:
        """Makes :meth:`run` attempt a teleportation after every ``n`` iterations (0 = never,
        the default for an :class:`Approximator`; :func:`approximate` uses 5)."""
        self._engine.set_teleport_every(_arrays.as_int("n", n))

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

    def teleport(self) -> bool:
        """One teleportation attempt (§3.5): if the cheapest merge adds less than half the
        error of the worst region, merge that pair and re-insert the freed proxy at the worst
        face of the worst region (``k`` is unchanged). Returns whether it happened."""
        return self._engine.teleport()

    def set_weights(self, weights: Optional[ArrayLike]) -> None:
        """Replaces the per-face weights (``(F,)``, finite, >= 0; ``None`` = all 1); the
        partition is kept and its proxies refitted."""
        self._engine.set_weights(_arrays.as_weights(weights))

    def adjacent_regions(self) -> NDArray[np.int64]:
        """``(m, 2)`` int64 pairs ``i < j`` of regions sharing an edge, sorted."""
        return self._engine.adjacent_regions()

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
class Approximation:
    """The result of :func:`approximate`.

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
        approximator: the engine in its final state, for further edits.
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
    approximator: Approximator

    @property
    def k(self) -> int:
        """Number of proxies."""
        return len(self.proxies)

    def __repr__(self) -> str:
        return (
            f"Approximation(faces={len(self.labels)}, k={self.k}, metric={self.metric!r}, "
            f"error={self.error:.6g}, iterations={len(self.history)})"
        )


def approximate(
    mesh_or_vertices: Any,
    faces: Optional[ArrayLike] = None,
    *,
    k: Optional[int] = 50,
    metric: str = "l21",
    seeding: str = "hierarchical",
    seed: int = 0,
    iterations: int = 20,
    convergence: Optional[float] = None,
    max_error: Optional[float] = None,
    refine_iterations: int = 3,
    teleport_every: int = 5,
    smooth_normals: bool = False,
    weights: Optional[ArrayLike] = None,
    raise_k: bool = False,
) -> Approximation:
    """Partitions a triangle mesh into ``k`` planar proxies (Variational Shape Approximation,
    Cohen-Steiner, Alliez, Desbrun 2004). Options mirror ``vsamesh partition``.

    Args:
        mesh_or_vertices: a mesh object with ``.vertices`` and ``.faces`` (e.g. a
            ``trimesh.Trimesh``), a ``(vertices, faces)`` tuple, or the ``(V, 3)`` vertex
            array (any float dtype, or integers; converted to float64 without loss).
        faces: ``(F, 3)`` vertex indices (any integer dtype, or integral floats), when the
            first argument is the vertex array.
        k: number of proxies, default 50, ``num_components <= k <= F``. With ``max_error``,
            the upper bound of the search (``None``: up to ``F``).
        metric: ``"l21"`` (default) or ``"l2"``.
        seeding: ``"hierarchical"`` (default), ``"incremental"`` or ``"random"``.
        seed: random seed in ``[0, 2**64)``, default 0: same inputs and seed, same result.
        iterations: Lloyd iterations after seeding, default 20 (the maximum when
            ``convergence`` is set).
        convergence: stop once an iteration lowers the distortion by less than this fraction
            (>= 0). Default ``None``: run all ``iterations``.
        max_error: absolute distortion target (>= 0): proxies are inserted one at a time
            (each followed by ``refine_iterations`` iterations) until the error is at most
            this — the smallest ``k`` found by insertion. Default ``None``.
        refine_iterations: iterations after each insertion of the ``max_error`` search,
            default 3.
        teleport_every: attempt a teleportation (§3.5) after every this many iterations;
            0 = never. Default 5.
        smooth_normals: smooth the normal field first (§3.5). Default ``False``.
        weights: ``(F,)`` per-face weights (finite, >= 0) multiplying the face areas in the
            metric, or ``None`` (default: all 1).
        raise_k: when ``k`` is below the number of connected components, raise it (reported
            in ``k_raised_from``) instead of failing. Default ``False``.

    Returns:
        An :class:`Approximation` with ``labels``, ``proxies``, ``error``, ``history``...

    Raises:
        MeshError: invalid arrays (shape, dtype, index range, NaN, repeated vertex in a face).
        OptionError: an option out of range or of the wrong type.

    Example:
        >>> import trimesh, vsamesh
        >>> result = vsamesh.approximate(trimesh.creation.box(), k=6)
        >>> result.k, round(result.error, 12)
        (6, 0.0)
    """
    v, f = _arrays.as_mesh(mesh_or_vertices, faces)
    engine, out = _vsamesh.partition(
        v,
        f,
        k=None if k is None else _arrays.as_int("k", k, 1),
        metric=_arrays.as_str("metric", metric),
        seeding=_arrays.as_str("seeding", seeding),
        seed=_arrays.as_int("seed", seed),
        iterations=_arrays.as_int("iterations", iterations),
        convergence=_arrays.as_optional_float("convergence", convergence),
        max_error=_arrays.as_optional_float("max_error", max_error),
        refine_iterations=_arrays.as_int("refine_iterations", refine_iterations),
        teleport_every=_arrays.as_int("teleport_every", teleport_every),
        smooth_normals=bool(smooth_normals),
        weights=_arrays.as_weights(weights),
        raise_k=bool(raise_k),
    )
    return Approximation(
        labels=out["labels"],
        proxies=_proxies(out["proxies"]),
        error=out["error"],
        seeding_error=out["seeding_error"],
        history=out["history"],
        metric=engine.metric,
        k_raised_from=out["k_raised_from"],
        seeding_s=out["seeding_s"],
        iterations_s=out["iterations_s"],
        approximator=Approximator._from_engine(engine),
    )
