"""vsamesh — Variational Shape Approximation (Cohen-Steiner, Alliez, Desbrun 2004).

Partition a triangle mesh into ``k`` connected regions, each with a best-fitting plane,
under the L2,1 (normals) or L2 (distances) metric, and build a concise polygon mesh from
them — numpy arrays in and out, a ``trimesh.Trimesh`` accepted directly, the GIL released
during the work.

* :func:`partition` — the Lloyd pipeline (options as in ``vsamesh partition``).
* :func:`approximate` — partition + meshing (as ``vsamesh approximate``).
* :func:`partition_points` — planar proxies of a point cloud (as ``vsamesh partition cloud.ply``).
* :class:`Approximator` — the stateful engine: ``seed``, ``run``, ``add_proxies``,
  ``merge_best``, ``split``, ``teleport``, ``extract_mesh``... in any order.
* :func:`load`, :func:`save` — OBJ, OFF, PLY, STL files; :func:`repair` — the load-time
  clean-up (weld, degenerate and duplicate faces, non-manifold cuts, orientation).
* :func:`info` — what ``vsamesh info`` reports about a mesh.
* :mod:`vsamesh.batch` — many meshes at once, locally or on Dask, resumable, with a table.
* :mod:`vsamesh.eval` — Hausdorff distances and the distortion of labelled meshes (not in
  ``__all__``: ``from vsamesh import *`` leaves the builtin ``eval`` alone).
* Errors: :class:`VsameshError` and its subclasses :class:`MeshError` (and
  :class:`RepairError`), :class:`OptionError`, :class:`ApproxError`,
  :class:`MeshingError`, :class:`EvalError`, :class:`IoError`, :class:`InternalError`.
"""

from . import batch, eval
from ._api import (
    DEFAULT_ITERATIONS,
    DEFAULT_K,
    DEFAULT_REFINE_ITERATIONS,
    DEFAULT_SEED,
    DEFAULT_SMOOTH_ANGLE,
    DEFAULT_SMOOTH_FACES,
    DEFAULT_TELEPORT_EVERY,
    DEFAULT_TELEPORT_MAX,
    Approximation,
    Approximator,
    Merge,
    Partition,
    Progress,
    Proxies,
    TargetNotMetWarning,
    approximate,
    partition,
)
from ._errors import (
    ApproxError,
    EvalError,
    InternalError,
    IoError,
    MeshError,
    MeshFileNotFoundError,
    MeshingError,
    OptionError,
    RepairError,
    VsameshError,
)
from ._io import Mesh, MeshInfo, Repaired, RepairReport, info, load, repair, save
from ._meshing import MeshingRefinement, MeshingRepairs, OutputMesh, Validation
from ._points import DEFAULT_NEIGHBORS, PointPartition, partition_points
from ._vsamesh import __version__

__all__ = [
    "DEFAULT_NEIGHBORS",
    "PointPartition",
    "partition_points",
    "DEFAULT_ITERATIONS",
    "DEFAULT_K",
    "DEFAULT_REFINE_ITERATIONS",
    "DEFAULT_SEED",
    "DEFAULT_SMOOTH_ANGLE",
    "DEFAULT_SMOOTH_FACES",
    "DEFAULT_TELEPORT_EVERY",
    "DEFAULT_TELEPORT_MAX",
    "ApproxError",
    "Approximation",
    "Approximator",
    "EvalError",
    "InternalError",
    "IoError",
    "Merge",
    "Mesh",
    "MeshError",
    "MeshFileNotFoundError",
    "MeshInfo",
    "MeshingError",
    "MeshingRefinement",
    "MeshingRepairs",
    "OptionError",
    "OutputMesh",
    "Partition",
    "Progress",
    "Proxies",
    "RepairError",
    "RepairReport",
    "Repaired",
    "TargetNotMetWarning",
    "Validation",
    "VsameshError",
    "__version__",
    "approximate",
    "batch",
    "info",
    "load",
    "partition",
    "repair",
    "save",
]
