"""Exception classes: one per error kind of the core, all subclasses of :class:`VsameshError`.

The compiled module raises these by name (see ``src/errors.rs``), with the core's message.
Every class but :class:`IoError` (an :class:`OSError`) and :class:`InternalError` (a
:class:`RuntimeError`) is also a :class:`ValueError`.
"""

__all__ = [
    "ApproxError",
    "EvalError",
    "InternalError",
    "IoError",
    "MeshError",
    "MeshFileNotFoundError",
    "MeshingError",
    "OptionError",
    "RepairError",
    "VsameshError",
]


class VsameshError(Exception):
    """Base class of every error raised by vsamesh."""


class MeshError(VsameshError, ValueError):
    """The input is not a valid triangle mesh.

    Raised for arrays of the wrong shape or dtype, non-integral or out-of-range vertex
    indices, non-finite coordinates, empty meshes, faces that repeat a vertex (see
    :func:`vsamesh.repair`), and meshes too large for 32-bit indices.
    """


class RepairError(MeshError):
    """Repair leaves nothing to work with (every face repeats a vertex index)."""


class OptionError(VsameshError, ValueError):
    """An option is out of its range, of the wrong type or of the wrong size.

    Examples: an unknown metric, seeding or chord criterion, ``k = 0``, ``k`` above the
    number of faces or below the number of connected components (without ``raise_k``),
    weights of the wrong length or negative, a negative tolerance, zero samples.
    """


class ApproxError(VsameshError, ValueError):
    """An operation the approximator's current state does not allow.

    Raised for operations on an unseeded approximator, proxy or face indices out of range,
    invalid explicit seeds, merging regions that do not touch, splitting a one-face region.
    """


class MeshingError(VsameshError, ValueError):
    """The partition cannot be turned into a valid output mesh.

    Raised when a region covers a whole closed component (it has no boundary to build a
    polygon from: use at least two proxies per closed component), when no face is usable,
    and when the output fails validation (unless ``allow_invalid=True``).
    """


class EvalError(VsameshError, ValueError):
    """An evaluation cannot be carried out: a surface of zero area cannot be sampled, or the
    labels do not have one entry per face."""


class IoError(VsameshError, OSError):
    """A mesh file cannot be read or written.

    The message names the file and, for malformed content, the line, element or byte offset:
    missing or unreadable files, unknown formats, truncated files, malformed numbers or
    records, counts that do not match, out-of-range indices, non-finite coordinates,
    unsupported PLY properties, empty meshes.
    """


class MeshFileNotFoundError(IoError, FileNotFoundError):
    """A mesh file does not exist: an :class:`IoError` that ``except FileNotFoundError``
    also catches."""


class InternalError(VsameshError, RuntimeError):
    """A bug in vsamesh (the core hit a state it never expects); please report it with the
    input. An :class:`Approximator` that raised it may be left inconsistent: build a new one."""
