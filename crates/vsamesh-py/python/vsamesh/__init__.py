"""vsamesh — Variational Shape Approximation (Cohen-Steiner, Alliez, Desbrun 2004).

Partition a triangle mesh into ``k`` connected regions, each with a best-fitting plane,
under the L2,1 (normals) or L2 (distances) metric — numpy arrays in and out, a
``trimesh.Trimesh`` accepted directly, the GIL released during the work.

* :func:`approximate` — the one-call pipeline (options as in ``vsamesh partition``).
* :class:`Approximator` — the stateful engine: ``seed``, ``run``, ``add_proxies``,
  ``merge_best``, ``split``, ``teleport``... in any order.
* Errors: :class:`VsameshError` and its subclasses :class:`MeshError`,
  :class:`ApproxError`, :class:`OptionError`.
"""

from ._api import Approximation, Approximator, Merge, Proxies, approximate
from ._errors import ApproxError, MeshError, OptionError, VsameshError
from ._vsamesh import __version__

__all__ = [
    "ApproxError",
    "Approximation",
    "Approximator",
    "Merge",
    "MeshError",
    "OptionError",
    "Proxies",
    "VsameshError",
    "__version__",
    "approximate",
]
