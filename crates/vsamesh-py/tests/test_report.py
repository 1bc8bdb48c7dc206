"""The reports: `Partition.report`, `Approximation.report` and `PointPartition.report` are the
library's one report (`vsamesh::report`), the dicts of `vsamesh partition --json` and
`vsamesh approximate --json`: the same keys for the same run, so a field added to the report
appears in both front ends at once."""

from __future__ import annotations

import copy
import json
import pickle
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import vsamesh
from conftest import REPO

BUNNY = REPO / "data" / "bunny-small.off"

# what only the command line can say: it writes the output file
CLI_ONLY = {"timings.write_s"}


def key_paths(v: Any, prefix: str = "") -> set[str]:
    """Every key path of `v`: `a.b` for nested dicts, `a[].b` for the dicts of a list."""
    out: set[str] = set()
    if isinstance(v, dict):
        for k, x in v.items():
            path = f"{prefix}.{k}" if prefix else k
            out.add(path)
            out |= key_paths(x, path)
    elif isinstance(v, list):
        for x in v:
            if isinstance(x, dict):
                out |= key_paths(x, prefix + "[]")
    return out


def cli_json(cli: Path, *args: str) -> dict[str, Any]:
    out = subprocess.run([str(cli), "-q", *args, "--json"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    report: dict[str, Any] = json.loads(out.stdout)
    return report


def test_partition_report_has_the_keys_of_the_cli_json(cli: Path) -> None:
    report = cli_json(cli, "partition", str(BUNNY), "-k", "20")
    r = vsamesh.partition(vsamesh.load(BUNNY), k=20)
    assert key_paths(r.report) == key_paths(report)
    # the same run: the same values (the file was clean: nothing repaired)
    for key in ["error", "seeding_error", "history", "proxies", "metric", "seeding", "regions"]:
        assert r.report[key] == report[key], key
    assert r.report["file"] is None
    assert r.report["error"] == r.error
    assert r.report["repair"] == report["repair"]


def test_approximate_report_has_the_keys_of_the_cli_json(cli: Path, tmp_path: Path) -> None:
    out = str(tmp_path / "out.ply")
    report = cli_json(cli, "approximate", str(BUNNY), "-k", "20", "-o", out)
    r = vsamesh.approximate(vsamesh.load(BUNNY), k=20)
    assert key_paths(r.report) == key_paths(report) - CLI_ONLY
    for key in ["vertices", "faces", "triangles", "refinement", "validation", "anchors"]:
        assert r.report["output"][key] == report["output"][key], key
    assert r.report["output"]["validation"]["ok"] == r.mesh.validation.ok
    assert r.report["output"]["refinement"] == {
        name: getattr(r.mesh.refinement, name) for name in r.report["output"]["refinement"]
    }
    # a deviation target adds the same keys to both
    report = cli_json(
        cli, "approximate", str(BUNNY), "-k", "20", "--max-deviation", "0.05", "-o", out
    )
    r = vsamesh.approximate(vsamesh.load(BUNNY), k=20, max_deviation=0.05)
    assert key_paths(r.report) == key_paths(report) - CLI_ONLY
    assert r.report["output"]["hausdorff_relative"] == report["output"]["hausdorff_relative"]


def test_point_report_has_the_keys_of_the_cli_json(cli: Path, tmp_path: Path) -> None:
    u, v = np.meshgrid(np.linspace(0, 1, 20), np.linspace(0, 1, 10))
    u, v = u.ravel(), v.ravel()
    points = np.concatenate(
        [np.stack([u, v, 0 * u], 1), np.stack([u, 0 * u, 0.05 + v], 1)]
    )
    path = tmp_path / "two-planes.xyz"
    path.write_text("".join(f"{float(x)!r} {float(y)!r} {float(z)!r}\n" for x, y, z in points))
    report = cli_json(cli, "partition", str(path), "-k", "2")
    r = vsamesh.partition_points(points, k=2)
    assert key_paths(r.report) == key_paths(report)
    assert r.report["error"] == report["error"]
    assert r.report["regions"] == report["regions"]
    assert (r.report["file"], r.report["format"]) == (None, None)


def test_reports_are_plain_data() -> None:
    r = vsamesh.approximate(vsamesh.load(BUNNY), k=12, iterations=2)
    json.dumps(r.report)
    assert pickle.loads(pickle.dumps(r)).report == r.report
    assert copy.deepcopy(r).report == r.report
    # the engine meshes again (its one-call report was used up: the result keeps it)
    assert r.approximator is not None
    assert r.approximator.extract_mesh().validation.ok
    assert r.report["output"]["valid"]


def test_hausdorff_report_has_the_fields_of_the_cli_json(cli: Path) -> None:
    # `vsamesh eval A B --json` and `vsamesh.eval.hausdorff` are the core's one distance
    # report: the same fields (the CLI adds the two file names) and, for the same meshes and
    # options, the same values
    fandisk = REPO / "data" / "fandisk.obj"
    report = cli_json(cli, "eval", str(fandisk), str(BUNNY), "--samples", "2000")
    a, b = vsamesh.load(fandisk, repair=False), vsamesh.load(BUNNY, repair=False)
    d = vsamesh.eval.hausdorff(a, b, samples=2000)
    fields = {f for f in d.__dataclass_fields__}
    assert fields == set(report) - {"a", "b"}
    for side in ("a_to_b", "b_to_a"):
        s = getattr(d, side)
        assert set(s.__dataclass_fields__) == set(report[side])
        assert s.max == report[side]["max"] and s.max_on == report[side]["max_on"]
        assert s.max_at.tolist() == report[side]["max_at"]
    for key in ("hausdorff", "mean", "rms", "samples_a", "samples_b", "sampling"):
        assert getattr(d, key) == report[key], key
