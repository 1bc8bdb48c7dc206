"""Same labels, errors and history as the Rust library (`examples/partition_reference.rs`)
for the same mesh, options and seed — bit for bit."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

import vsamesh
from conftest import bumpy_sphere, concat, cube

CASES: list[dict[str, Any]] = [
    {"k": 20},
    {"k": 20, "metric": "l2"},
    {"k": 33, "seeding": "random", "seed": 5},
    {"k": 33, "seeding": "incremental", "seed": 2, "metric": "l2"},
    {"k": 12, "iterations": 0},
    {"k": 12, "iterations": 40, "convergence": 0.01},
    {"k": 25, "teleport_every": 0},
    {"k": 25, "teleport_every": 2, "smooth_normals": True},
    {"k": 1000, "max_error": 0.05},
]


def reference(exe: Path, v: np.ndarray, f: np.ndarray, options: dict[str, Any]) -> dict[str, Any]:
    args = [str(exe)]
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is True:
            args.append(flag)
        else:
            args += [flag, str(value)]
    lines = [f"{len(v)} {len(f)}"]
    lines += [" ".join(repr(float(c)) for c in p) for p in v]
    lines += [" ".join(str(int(i)) for i in t) for t in f]
    out = subprocess.run(args, input="\n".join(lines), capture_output=True, text=True, check=True)
    fields = dict(line.split(" ", 1) if " " in line else (line, "") for line in out.stdout.splitlines())
    return {
        "error": float(fields["error"]),
        "seeding_error": float(fields["seeding_error"]),
        "history": [float(x) for x in fields["history"].split()],
        "labels": [int(x) for x in fields["labels"].split()],
    }


@pytest.mark.parametrize("options", CASES, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
def test_same_as_rust(reference_bin: Path, options: dict[str, Any]) -> None:
    v, f = bumpy_sphere(10)
    expected = reference(reference_bin, v, f, options)
    r = vsamesh.approximate(v, f, **options)
    assert r.error == expected["error"]
    assert r.seeding_error == expected["seeding_error"]
    assert r.history.tolist() == expected["history"]
    assert r.labels.tolist() == expected["labels"]


def test_same_as_rust_on_trimesh_and_components(reference_bin: Path) -> None:
    m = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3)
    v, f = concat((np.asarray(m.vertices), np.asarray(m.faces)), cube(3))
    options = {"k": 1, "raise_k": True, "metric": "l2"}
    expected = reference(reference_bin, v, f, options)
    r = vsamesh.approximate(v, f, **options)
    assert r.k_raised_from == 1 and r.k == 2
    assert r.labels.tolist() == expected["labels"]
    assert r.error == expected["error"]
