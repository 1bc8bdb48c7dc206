#!/usr/bin/env python3
"""Per-stage time of `vsamesh approximate` at defaults, from its `--json` timings.

Runs each mesh `--runs` times per thread count and prints a markdown table of the median
seconds of every stage (load, repair, setup = topology and per-face data, seeding, Lloyd
iterations, meshing, write, and the rest of the process) with each stage's share of the total.
A stage's median and the total's are taken separately, so the shares need not add up to 100 %.

    python3 bench/stages.py --bin target/release/vsamesh --meshes ../shared/meshes \
        --mesh fandisk mech-holes-shark armadillo stanford-bunny stanford-dragon --threads 1 2

With `--base OTHER_BINARY` the two binaries run in alternation (base, then this one, `--runs`
pairs per mesh and thread count, so that a loaded machine slows both alike) and the table
gives this binary's medians with the base's in brackets and, last, the median of the per-pair
ratios of the totals (this / base).
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

STAGES = ["load_s", "repair_s", "setup_s", "seeding_s", "iterations_s", "meshing_s", "write_s"]
EXTENSIONS = [".obj", ".off", ".ply", ".stl"]


def find_mesh(root: Path, name: str) -> Path:
    for ext in [""] + EXTENSIONS:
        p = root / f"{name}{ext}"
        if p.is_file():
            return p
    sys.exit(f"no mesh {name!r} in {root}")


def run_once(binary: str, mesh: Path, threads: int, extra: list[str]) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.obj"
        cmd = [binary, "approximate", str(mesh), "-o", str(out), "--json", "-q",
               "--threads", str(threads), *extra]
        res = subprocess.run(cmd, capture_output=True, text=True, check=True)
    t = json.loads(res.stdout)["timings"]
    row = {k: float(t.get(k, 0.0)) for k in STAGES}
    row["total_s"] = float(t["total_s"])
    row["other_s"] = max(0.0, row["total_s"] - sum(row[k] for k in STAGES))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="target/release/vsamesh")
    ap.add_argument("--meshes", default="../shared/meshes")
    ap.add_argument("--mesh", nargs="+", default=["fandisk", "mech-holes-shark", "armadillo"])
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--base", help="a second binary run in alternation (paired timings)")
    ap.add_argument("--json", help="also write the medians to this file")
    ap.add_argument("extra", nargs="*", help="more `approximate` options, after --")
    a = ap.parse_args()
    root = Path(a.meshes)
    cols = STAGES + ["other_s", "total_s"]
    head = "| mesh | threads | " + " | ".join(c[:-2] for c in cols)
    print(head + (" | ratio |" if a.base else " |"))
    print("|---|---:|" + "---:|" * (len(cols) + (1 if a.base else 0)))
    results = []
    for name in a.mesh:
        mesh = find_mesh(root, name)
        for threads in a.threads:
            runs, base_runs = [], []
            for _ in range(a.runs):
                if a.base:
                    base_runs.append(run_once(a.base, mesh, threads, a.extra))
                runs.append(run_once(a.bin, mesh, threads, a.extra))
            med = {c: statistics.median(r[c] for r in runs) for c in cols}
            total = med["total_s"]
            if a.base:
                bmed = {c: statistics.median(r[c] for r in base_runs) for c in cols}
                ratio = statistics.median(
                    r["total_s"] / b["total_s"] for r, b in zip(runs, base_runs))
                cells = [f"{med[c]:.3f} ({bmed[c]:.3f})" for c in cols]
                print(f"| {name} | {threads} | " + " | ".join(cells) + f" | {ratio:.3f} |")
                results.append({"mesh": name, "threads": threads, **med,
                                "base": bmed, "total_ratio": ratio})
            else:
                cells = [f"{med[c]:.3f} ({100 * med[c] / total:.0f} %)"
                         for c in STAGES + ["other_s"]]
                print(f"| {name} | {threads} | " + " | ".join(cells) + f" | {total:.3f} |")
                results.append({"mesh": name, "threads": threads, **med})
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
