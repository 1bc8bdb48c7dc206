"""vsamesh — Variational Shape Approximation (Cohen-Steiner, Alliez, Desbrun 2004).

Partition a triangle mesh into ``k`` connected regions, each with a best-fitting plane,
under the L2,1 (normals) or L2 (distances) metric, and build a concise polygon mesh from
them — numpy arrays in and out, a ``trimesh.Trimesh`` accepted directly, the GIL released
during the work.

* :func:`partition` — the Lloyd pipeline (options as in ``vsamesh partition``).
* :func:`approximate` — partition + meshing (as ``vsamesh approximate``).
* :class:`Approximator` — the stateful engine: ``seed``, ``run``, ``add_proxies``,
  ``merge_best``, ``split``, ``teleport``, ``extract_mesh``... in any order.
* :func:`load`, :func:`save` — OBJ, OFF, PLY, STL files; :func:`repair` — the load-time
  clean-up (weld, degenerate and duplicate faces, non-manifold cuts, orientation).
* :mod:`vsamesh.eval` — Hausdorff distances and the distortion of labelled meshes.
* :mod:`vsamesh.batch` — many meshes at once, locally or on Dask, resumable, with a table.
* Errors: :class:`VsameshError` and its subclasses :class:`MeshError` (and
  :class:`RepairError`), :class:`OptionError`, :class:`ApproxError`,
  :class:`MeshingError`, :class:`EvalError`, :class:`IoError`, :class:`InternalError`.
"""

from . import batch, eval
from ._api import Approximation, Approximator, Merge, Partition, Proxies, approximate, partition
from ._errors import (
    ApproxError,
    EvalError,
    InternalError,
    IoError,
    MeshError,
    MeshingError,
    OptionError,
    RepairError,
    VsameshError,
)
from ._io import Mesh, Repaired, RepairReport, load, repair, save
from ._meshing import MeshingRefinement, MeshingRepairs, OutputMesh, Validation
from ._vsamesh import __version__

__all__ = [
    "ApproxError",
    "Approximation",
    "Approximator",
    "EvalError",
    "InternalError",
    "IoError",
    "Merge",
    "Mesh",
    "MeshError",
    "MeshingError",
    "MeshingRefinement",
    "MeshingRepairs",
    "OptionError",
    "OutputMesh",
    "Partition",
    "Proxies",
    "RepairError",
    "RepairReport",
    "Repaired",
    "Validation",
    "VsameshError",
    "__version__",
    "approximate",
    "batch",
    "eval",
    "load",
    "partition",
    "repair",
    "save",
]
