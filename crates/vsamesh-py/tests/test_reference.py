"""Same results as the command line for the same file, options and seed — bit for bit:
labels (in input face order, as `--labels` writes them), errors, history, and the output
mesh file of `vsamesh approximate`."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
import vsamesh
from conftest import REPO, bumpy_sphere, concat, cube

FANDISK = REPO / "data" / "fandisk.obj"
BUNNY = REPO / "data" / "bunny-small.off"

# Python option -> command-line flag
FLAGS = {
    "k": "--proxies",
    "metric": "--metric",
    "seeding": "--seeding",
    "seed": "--seed",
    "iterations": "--iterations",
    "tolerance": "--tolerance",
    "max_error": "--max-error",
    "teleport_every": "--teleport-every",
    "teleport_max": "--teleport-max",
    "smooth_normals": "--smooth-normals",
    "smooth_angle": "--smooth-angle",
    "smooth_faces": "--smooth-faces",
    "raise_k": "--raise-k",
    "chord_criterion": "--chord-criterion",
    "chord_threshold": "--chord-threshold",
    "polygon_angle": "--polygon-angle",
}


def run_cli(
    cli: Path, command: str, mesh: Path, tmp: Path, options: dict[str, Any], *extra: str
) -> tuple[dict[str, Any], list[int]]:
    args = [
        str(cli),
        "-q",
        command,
        str(mesh),
        "--json",
        "--labels",
        str(tmp / "labels.txt"),
        *extra,
    ]
    for name, value in options.items():
        if name == "weights":
            (tmp / "weights.txt").write_text("\n".join(repr(float(w)) for w in value))
            args += ["--weights", str(tmp / "weights.txt")]
        elif value is True:
            args.append(FLAGS[name])
        else:
            args += [FLAGS[name], str(value)]
    out = subprocess.run(args, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    labels = [int(x) for x in (tmp / "labels.txt").read_text().split()]
    return json.loads(out.stdout), labels


def check_partition(
    r: vsamesh.Partition, mesh: vsamesh.Mesh, report: dict[str, Any], labels: list[int]
) -> None:
    assert mesh.to_input_faces(r.labels).tolist() == labels
    assert r.error == report["error"]
    assert r.seeding_error == report["seeding_error"]
    assert r.history.tolist() == report["history"]
    assert r.k == report["proxies"]
    assert r.k_raised_from == report["k_raised_from"]
    assert r.proxies.areas.tolist() == [g["area"] for g in report["regions"]]
    assert r.proxies.normals.tolist() == [g["normal"] for g in report["regions"]]


CASES: list[dict[str, Any]] = [
    {"k": 20},
    {"k": 20, "metric": "l2"},
    {"k": 33, "seeding": "random", "seed": 5},
    {"k": 33, "seeding": "incremental", "seed": 2, "metric": "l2"},
    {"k": 12, "iterations": 0},
    {"k": 12, "iterations": 40, "tolerance": 0.01},
    {"k": 25, "teleport_every": 0},
    {"k": 25, "teleport_every": 2, "smooth_normals": True},
    {"k": 40, "teleport_every": 1, "teleport_max": 1},
    {"k": 25, "smooth_normals": True, "smooth_angle": 25.0, "smooth_faces": 8},
    {"k": 1000, "max_error": 0.05},
    {"k": 18, "weights": np.linspace(0.1, 3.0, 1200)},
]


@pytest.mark.parametrize(
    "options",
    CASES,
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items() if k != "weights") or "weights",
)
def test_partition_same_as_cli(cli: Path, tmp_path: Path, options: dict[str, Any]) -> None:
    path = tmp_path / "sphere.ply"
    vsamesh.save(path, *bumpy_sphere(10))
    report, labels = run_cli(cli, "partition", path, tmp_path, options)
    mesh = vsamesh.load(path)
    check_partition(vsamesh.partition(mesh, **options), mesh, report, labels)


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"k": 200, "metric": "l2", "seeding": "incremental"},
        {"k": 120, "seeding": "random", "seed": 9},
    ],
    ids=["defaults", "l2-incremental", "random"],
)
def test_partition_same_as_cli_on_fandisk(
    cli: Path, tmp_path: Path, options: dict[str, Any]
) -> None:
    report, labels = run_cli(cli, "partition", FANDISK, tmp_path, options)
    mesh = vsamesh.load(FANDISK)
    check_partition(vsamesh.partition(mesh, **options), mesh, report, labels)


def test_partition_same_as_cli_on_a_messy_file(cli: Path, tmp_path: Path) -> None:
    """A triangle soup with duplicate, degenerate and flipped faces and two components:
    both sides repair it the same way, and labels come back in the file's face order."""
    m = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3)
    v, f = concat((np.asarray(m.vertices), np.asarray(m.faces)), cube(3))
    f = np.concatenate([f, f[:5], [[0, 0, 1]], f[10:12, ::-1]])
    f[20] = f[20, ::-1]
    path = tmp_path / "messy.obj"
    vsamesh.save(path, v[f].reshape(-1, 3), np.arange(3 * len(f)).reshape(-1, 3))
    options = {"k": 1, "raise_k": True, "metric": "l2"}
    report, labels = run_cli(cli, "partition", path, tmp_path, options)
    mesh = vsamesh.load(path)
    assert mesh.repair_report is not None
    assert (
        report["repair"]["faces_dropped"]
        == 8
        == mesh.repair_report.degenerate_faces + mesh.repair_report.duplicate_faces
    )
    r = vsamesh.partition(mesh, **options)
    assert r.k_raised_from == 1 and r.k == 2
    check_partition(r, mesh, report, labels)
    assert labels.count(-1) == 1


@pytest.mark.parametrize(
    ("mesh", "options"),
    [
        (FANDISK, {"k": 50}),
        (
            FANDISK,
            {"k": 80, "metric": "l2", "chord_criterion": "distance", "chord_threshold": 0.002},
        ),
        (BUNNY, {"k": 60, "polygon_angle": 10.0}),
    ],
    ids=["fandisk", "fandisk-l2-distance", "bunny"],
)
def test_approximate_same_as_cli(
    cli: Path, tmp_path: Path, mesh: Path, options: dict[str, Any]
) -> None:
    report, labels = run_cli(
        cli, "approximate", mesh, tmp_path, options, "-o", str(tmp_path / "cli.ply")
    )
    m = vsamesh.load(mesh)
    r = vsamesh.approximate(m, **options)
    check_partition(r, m, report, labels)
    out = report["output"]
    assert (out["vertices"], out["faces"], out["triangles"]) == (
        len(r.mesh.vertices),
        r.mesh.num_polygons,
        r.mesh.num_triangles,
    )
    assert out["valid"] == r.mesh.validation.ok and out["closed"] == r.mesh.validation.closed
    assert out["max_anchor_displacement"] == r.mesh.max_anchor_displacement
    r.mesh.save(tmp_path / "py.ply")
    assert (tmp_path / "py.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()
