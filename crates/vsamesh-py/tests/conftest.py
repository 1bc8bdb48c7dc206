"""Procedural test meshes (numpy only) and the Rust reference binary."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Tuple

import numpy as np
import pytest
from numpy.typing import NDArray

CRATE = Path(__file__).resolve().parents[1]
REPO = CRATE.parents[1]

Mesh = Tuple[NDArray[np.float64], NDArray[np.int64]]


def cube(n: int = 4) -> Mesh:
    """The unit cube [0, 1]³, each side an n×n grid of quads split in two: 12n² faces,
    welded, oriented outwards."""
    t = np.linspace(0.0, 1.0, n + 1)
    verts, tris, base = [], [], 0
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for side in (0.0, 1.0):
            uu, vv = np.meshgrid(t, t, indexing="ij")
            p = np.zeros((n + 1, n + 1, 3))
            p[..., axis], p[..., u], p[..., v] = side, uu, vv
            idx = base + np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
            a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
            tri = np.concatenate(
                [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
            )
            winding = np.cross(np.eye(3)[u], np.eye(3)[v])[axis]
            if winding != (1.0 if side else -1.0):
                tri = tri[:, ::-1]
            verts.append(p.reshape(-1, 3))
            tris.append(tri)
            base += (n + 1) ** 2
    vertices = np.concatenate(verts)
    faces = np.concatenate(tris)
    welded, inverse = np.unique(np.round(vertices * n).astype(np.int64), axis=0, return_inverse=True)
    return welded / n, inverse.reshape(-1)[faces].astype(np.int64)


def grid(n: int = 8) -> Mesh:
    """An open unit square in z = 0: 2n² faces with a boundary."""
    t = np.linspace(0.0, 1.0, n + 1)
    xx, yy = np.meshgrid(t, t, indexing="ij")
    vertices = np.stack([xx, yy, np.zeros_like(xx)], -1).reshape(-1, 3)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return vertices, faces.astype(np.int64)


def bumpy_sphere(n: int = 16) -> Mesh:
    """A sphere with bumps built from the subdivided cube: smooth, no planar parts, so every
    option changes the result."""
    v, f = cube(n)
    p = v - 0.5
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    p *= (1.0 + 0.1 * np.sin(5 * p[:, :1]) * np.cos(3 * p[:, 1:2]))
    return p, f


def concat(*meshes: Mesh) -> Mesh:
    """Disjoint union (several connected components)."""
    vs, fs, base = [], [], 0
    for i, (v, f) in enumerate(meshes):
        vs.append(v + [3.0 * i, 0.0, 0.0])
        fs.append(f + base)
        base += len(v)
    return np.concatenate(vs), np.concatenate(fs)


@pytest.fixture(scope="session")
def reference_bin() -> Path:
    """Path of the `partition_reference` example, built with cargo on first use.

    It gets a target directory of its own: its pyo3 dependency is configured differently
    from maturin's build of the extension, and sharing one directory would rebuild pyo3 on
    every alternation."""
    meta = subprocess.run(
        ["cargo", "metadata", "-q", "--format-version", "1", "--no-deps"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    )
    target = Path(json.loads(meta.stdout)["target_directory"]) / "python-reference"
    subprocess.run(
        ["cargo", "build", "-q", "--release", "-p", "vsamesh-py", "--example", "partition_reference"],
        cwd=REPO,
        check=True,
        env={**os.environ, "CARGO_TARGET_DIR": str(target)},
    )
    exe = target / "release" / "examples" / ("partition_reference" + (".exe" if os.name == "nt" else ""))
    assert exe.is_file(), exe
    return exe
