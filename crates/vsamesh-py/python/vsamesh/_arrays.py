"""Input normalization: any mesh-like input to float64 vertices and uint32 faces.

Conversions are accepted only when they lose nothing: float16/32/64 and integer coordinates
(exactly representable), integer or integral-float indices in range. Everything else raises
:class:`~vsamesh.MeshError` / :class:`~vsamesh.OptionError` with the offending element named.
Value checks that the core also makes (non-finite coordinates, empty meshes) are left to it,
so that Python and Rust report them with the same message.
"""

from __future__ import annotations

import numbers
import operator
import os
from typing import Any, Optional, Tuple

import numpy as np
from numpy.typing import NDArray

from ._errors import MeshError, OptionError

_U64_MAX = 2**64 - 1
_U32_MAX = 2**32 - 1


def _asarray(name: str, x: Any) -> NDArray[Any]:
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise MeshError(f"{name} is not a rectangular array: {e}") from e
    return a


def _check_rows3(name: str, symbol: str, a: NDArray[Any]) -> None:
    if a.ndim != 2 or a.shape[1] != 3:
        raise MeshError(f"{name} must have shape ({symbol}, 3), got {a.shape}")


def as_vertices(x: Any) -> NDArray[np.float64]:
    """``(V, 3)`` float64 copy-free view or lossless conversion of ``x``."""
    a = _asarray("vertices", x)
    _check_rows3("vertices", "V", a)
    if a.dtype.kind == "f":
        if not np.can_cast(a.dtype, np.float64, casting="safe"):
            raise MeshError(
                f"vertices of dtype {a.dtype} cannot be converted to float64 without loss"
            )
        return a.astype(np.float64, copy=False)
    if a.dtype.kind in "iu":
        v = a.astype(np.float64)
        # 64-bit integers beyond 2**53 are not exactly representable
        if a.dtype.itemsize > 4 and not np.array_equal(v.astype(a.dtype), a):
            raise MeshError(
                "integer vertices beyond 2**53 cannot be converted to float64 without loss"
            )
        return v
    raise MeshError(f"vertices must be a float or integer array, got dtype {a.dtype}")


def as_faces(x: Any, num_vertices: int) -> NDArray[np.uint32]:
    """``(F, 3)`` uint32 vertex indices from integer (or integral float) ``x``, each in
    ``0..num_vertices``."""
    a = _asarray("faces", x)
    _check_rows3("faces", "F", a)
    if a.dtype.kind == "f":
        bad = ~np.isfinite(a) | (a != np.round(a))
        if bad.any():
            f = int(np.flatnonzero(bad.any(axis=1))[0])
            raise MeshError(f"face {f} has a non-integer vertex index: {a[f].tolist()}")
    elif a.dtype.kind not in "iu":
        raise MeshError(f"faces must be an integer array, got dtype {a.dtype}")
    low = a.min(axis=1) < 0
    if low.any():
        f = int(np.flatnonzero(low)[0])
        raise MeshError(f"face {f} has a negative vertex index: {a[f].tolist()}")
    high = a.max(axis=1) >= num_vertices
    if high.any():
        f = int(np.flatnonzero(high)[0])
        index = int(a[f].max())
        raise MeshError(
            f"face {f} refers to vertex {index}, but there are only {num_vertices} vertices"
        )
    # indices are < num_vertices: below this bound the uint32 cast cannot wrap
    if num_vertices > _U32_MAX + 1:
        raise MeshError(f"too many vertices for 32-bit indices: {num_vertices}")
    return a.astype(np.uint32)


def as_mesh(
    mesh_or_vertices: Any, faces: Any = None, k_hint: bool = False
) -> Tuple[NDArray[np.float64], NDArray[np.uint32]]:
    """Vertices and faces from a mesh object (``.vertices`` and ``.faces``: a
    ``trimesh.Trimesh``, a :class:`vsamesh.Mesh`; or ``.vertices`` and ``.triangles``: a
    :class:`vsamesh.OutputMesh`), a ``(vertices, faces)`` tuple, or two arrays.

    ``k_hint``: the caller's second positional parameter is ``faces`` but users mean ``k``
    (``partition(mesh, 50)``): say so."""
    m = mesh_or_vertices
    if isinstance(m, (str, bytes, os.PathLike)):
        raise MeshError(
            f"expected a mesh, got the path {m!r}: read it with vsamesh.load(path) and pass "
            "the result"
        )
    if isinstance(faces, numbers.Number) and not isinstance(faces, (bool, np.bool_)):
        hint = f" (did you mean k={faces!r}? k is keyword-only)" if k_hint else ""
        raise MeshError(
            f"faces must be an (F, 3) index array, got the number {faces!r}{hint}"
        )
    if faces is None and hasattr(m, "geometry") and not hasattr(m, "faces"):
        raise MeshError(
            f"expected a single mesh, got a {type(m).__module__}.{type(m).__name__} (a scene "
            "of several geometries): pass scene.to_geometry() (older trimesh: "
            "scene.dump(concatenate=True)), or one of scene.geometry.values()"
        )
    if faces is None:
        if isinstance(m, tuple) and len(m) == 2:
            vertices, faces = m
        elif hasattr(m, "vertices") and hasattr(m, "faces"):
            vertices, faces = m.vertices, m.faces
        elif hasattr(m, "vertices") and hasattr(m, "triangles"):
            vertices, faces = m.vertices, m.triangles
        else:
            raise MeshError(
                "expected a mesh with .vertices and .faces (e.g. a trimesh.Trimesh), "
                "a (vertices, faces) tuple, or vertices with faces="
            )
    else:
        vertices = m
    v = as_vertices(vertices)
    return v, as_faces(faces, len(v))


def as_weights(x: Any) -> Optional[NDArray[np.float64]]:
    """``(F,)`` float64 weights, or ``None``. Length and values are checked by the core."""
    if x is None:
        return None
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise OptionError(f"weights is not an array: {e}") from e
    if a.dtype.kind not in "fiu" or not np.can_cast(a.dtype, np.float64, casting="safe"):
        raise OptionError(f"weights must be a float array, got dtype {a.dtype}")
    if a.ndim != 1:
        raise OptionError(f"weights must have shape (F,), got {a.shape}")
    return a.astype(np.float64, copy=False)


def as_labels(name: str, x: Any, num_faces: int) -> Optional[NDArray[np.uint32]]:
    """``(F,)`` uint32 per-face ids from non-negative integers, or ``None``."""
    if x is None:
        return None
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise OptionError(f"{name} is not an array: {e}") from e
    if a.dtype.kind not in "iu":
        raise OptionError(f"{name} must be an integer array, got dtype {a.dtype}")
    if a.shape != (num_faces,):
        raise OptionError(f"{name} must have shape ({num_faces},) (one per face), got {a.shape}")
    if a.size and (a.min() < 0 or a.max() > _U32_MAX):
        raise OptionError(f"{name} values must be in [0, {_U32_MAX}]")
    return a.astype(np.uint32)


def as_int(name: str, value: Any, minimum: int = 0, maximum: int = _U64_MAX) -> int:
    """``value`` as a Python int in ``minimum..=maximum`` (bools are refused)."""
    if isinstance(value, (bool, np.bool_)):
        raise OptionError(f"{name} must be an integer, got {value!r}")
    try:
        v = operator.index(value)
    except TypeError:
        raise OptionError(f"{name} must be an integer, got {value!r}") from None
    if not minimum <= v <= maximum:
        expected = f">= {minimum}" if maximum == _U64_MAX else f"in [{minimum}, {maximum}]"
        raise OptionError(f"{name} = {v} is invalid: expected an integer {expected}")
    return v


def as_float(name: str, value: Any) -> float:
    """``value`` as a Python float (range checks are the core's)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise OptionError(f"{name} must be a number, got {value!r}")
    return float(value)


def as_optional_float(name: str, value: Any) -> Optional[float]:
    """``None`` or ``as_float(name, value)``."""
    return None if value is None else as_float(name, value)


def as_str(name: str, value: Any) -> str:
    """``value`` if it is a string (names are parsed by the core)."""
    if not isinstance(value, str):
        raise OptionError(f"{name} must be a string, got {value!r}")
    return value
