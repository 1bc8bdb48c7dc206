#!/usr/bin/env python3
"""Parse rate of `vsamesh` per file format: `vsamesh info FILE --json` run `--runs` times per
file (all cores), in rotation over the files (a loaded machine slows all alike); per file the best and the
median of `timings.load_s` (read and parse, wall) and `timings.repair_s`, and the rate in MB/s
of the file's size over the load time.

    python3 bench/load_rate.py --bin target/release/vsamesh --runs 7 \
        ../shared/meshes/stanford-dragon.ply dragon.obj dragon.off dragon.stl ...

Other formats of one mesh can be written with trimesh (`trimesh.load(p, process=False)
.export("dragon.obj")`; binary PLY: `trimesh.exchange.ply.export_ply(m, encoding="binary")`).
"""

import argparse
import json
import statistics
import subprocess
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/vsamesh")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("files", nargs="+", type=Path)
    a = ap.parse_args()
    times = {f: {"load_s": [], "repair_s": []} for f in a.files}
    for _ in range(a.runs):
        for f in a.files:
            cmd = [a.bin, "info", str(f), "--json"]
            t = json.loads(subprocess.run(cmd, check=True, capture_output=True).stdout)["timings"]
            for k in times[f]:
                times[f][k].append(t[k])
    print("| file | MB | load best (s) | load median (s) | MB/s (best) | MB/s (median) | repair median (s) |")
    print("|---|---|---|---|---|---|---|")
    for f in a.files:
        mb = f.stat().st_size / 1e6
        lo = times[f]["load_s"]
        best, med = min(lo), statistics.median(lo)
        rep = statistics.median(times[f]["repair_s"])
        print(f"| {f.name} | {mb:.1f} | {best:.3f} | {med:.3f} | {mb / best:.0f} | {mb / med:.0f} | {rep:.3f} |")


if __name__ == "__main__":
    main()
