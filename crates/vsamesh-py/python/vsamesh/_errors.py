"""Exception classes: one per error kind of the core, all subclasses of :class:`VsameshError`.

The compiled module raises these by name (see ``src/errors.rs``), with the core's message.
"""

__all__ = ["ApproxError", "MeshError", "OptionError", "VsameshError"]


class VsameshError(Exception):
    """Base class of every error raised by vsamesh."""


class MeshError(VsameshError, ValueError):
    """The input is not a valid triangle mesh.

    Raised for arrays of the wrong shape or dtype, non-integral or out-of-range vertex
    indices, non-finite coordinates, empty meshes, faces that repeat a vertex, and meshes
    too large for 32-bit indices.
    """


class ApproxError(VsameshError, ValueError):
    """An approximation request cannot be carried out in the current state.

    Raised for operations on an unseeded approximator, proxy or face indices out of range,
    invalid explicit seeds, merging regions that do not touch, splitting a one-face region.
    """


class OptionError(ApproxError):
    """An option is out of its range, of the wrong type or of the wrong size.

    Examples: an unknown metric or seeding name, ``k = 0``, ``k`` above the number of faces
    or below the number of connected components (without ``raise_k``), weights of the wrong
    length or negative, a negative tolerance.
    """
