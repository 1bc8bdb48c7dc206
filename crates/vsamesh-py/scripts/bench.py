"""Binding overhead: `vsamesh.partition` from Python against `vsamesh partition` (the CLI) on
the same file, options and seed. Prints both timings and checks that the errors agree.

Usage (from the repository root, with the package installed and the CLI built by
`cargo build --release -p vsamesh-cli`):

    python crates/vsamesh-py/scripts/bench.py MESH [K]
"""

import json
import subprocess
import sys
import time
from pathlib import Path

import vsamesh


def main() -> None:
    path = sys.argv[1]
    k = int(sys.argv[2]) if len(sys.argv) > 2 else 200
    cli = Path(__file__).resolve().parents[3] / "target" / "release" / "vsamesh"
    t = time.perf_counter()
    mesh = vsamesh.load(path)
    load_s = time.perf_counter() - t
    t = time.perf_counter()
    p = vsamesh.partition(mesh, k=k)
    partition_s = time.perf_counter() - t
    out = subprocess.run(
        [str(cli), "-q", "partition", path, "-k", str(k), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    report = json.loads(out.stdout)
    timings = report["timings"]
    cli_partition_s = timings["total_s"] - timings["load_s"] - timings["repair_s"]
    print(f"{Path(path).name}: {len(mesh.faces)} faces, k = {k}")
    print(f"  python  load+repair {load_s:.3f} s  partition {partition_s:.3f} s")
    cli_load_s = timings["load_s"] + timings["repair_s"]
    print(f"  cli     load+repair {cli_load_s:.3f} s  partition {cli_partition_s:.3f} s")
    print(f"  same error: {p.error == report['error']}")


if __name__ == "__main__":
    main()
