"""vsamesh — Variational Shape Approximation (Cohen-Steiner, Alliez, Desbrun 2004).

Partition a triangle mesh into ``k`` connected regions, each with a best-fitting plane,
under the L2,1 (normals) or L2 (distances) metric — numpy arrays in and out, a
``trimesh.Trimesh`` accepted directly, the GIL released during the work.

* :func:`approximate` — the one-call pipeline (options as in ``vsamesh partition``).
* :class:`Approximator` — the stateful engine: ``seed``, ``run``, ``add_proxies``,
  ``merge_best``, ``split``, ``teleport``... in any order.
* :func:`load`, :func:`save` — OBJ, OFF, PLY, STL files; :func:`repair` — the load-time
  clean-up (weld, degenerate and duplicate faces, non-manifold cuts, orientation).
* Errors: :class:`VsameshError` and its subclasses :class:`MeshError` (and
  :class:`RepairError`), :class:`ApproxError` (and :class:`OptionError`), :class:`IoError`.
"""

from ._api import Approximation, Approximator, Merge, Proxies, approximate
from ._errors import ApproxError, IoError, MeshError, OptionError, RepairError, VsameshError
from ._io import Mesh, RepairReport, Repaired, load, repair, save
from ._vsamesh import __version__

__all__ = [
    "ApproxError",
    "Approximation",
    "Approximator",
    "IoError",
    "Merge",
    "Mesh",
    "MeshError",
    "OptionError",
    "Proxies",
    "RepairError",
    "RepairReport",
    "Repaired",
    "VsameshError",
    "__version__",
    "approximate",
    "load",
    "repair",
    "save",
]
