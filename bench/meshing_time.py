"""Meshing time of two vsamesh builds, paired: per configuration, 5 runs of each in
alternation, the median of `timings.meshing_s` (`vsamesh approximate --json`, 2 threads), their
ratio, and the geomean of the ratios.

Usage: python3 bench/meshing_time.py OLD_BIN NEW_BIN [--runs 5]
Needs: ../shared/meshes.
"""
import argparse, json, math, statistics, subprocess, tempfile
from pathlib import Path

MESHES = Path(__file__).resolve().parent.parent.parent / "shared/meshes"
CONFIGS = [("fandisk.obj", 50, "l21"), ("fandisk.obj", 1000, "l2"), ("armadillo.obj", 200, "l2"),
           ("armadillo.obj", 50, "l21"), ("stanford-bunny.obj", 200, "l21"), ("homer.obj", 50, "l2"),
           ("mech-holes-shark.off", 1000, "l2"), ("blade.off", 200, "l21"),
           ("fertility.off", 100, "l2"), ("screwdriver.off", 50, "l21")]


def meshing_s(binary, mesh, k, metric, out):
    r = subprocess.run([binary, "approximate", str(MESHES / mesh), "-k", str(k), "--metric", metric,
                        "-o", out, "--json", "-q", "--threads", "2"],
                       capture_output=True, text=True, check=True)
    return json.loads(r.stdout)["timings"]["meshing_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    out = str(Path(tempfile.mkdtemp()) / "out.obj")
    ratios = []
    for mesh, k, metric in CONFIGS:
        old, new = [], []
        for _ in range(a.runs):
            old.append(meshing_s(a.old, mesh, k, metric, out))
            new.append(meshing_s(a.new, mesh, k, metric, out))
        mo, mn = statistics.median(old), statistics.median(new)
        ratios.append(mn / mo)
        print(f"{mesh} k={k} {metric}: {mo:.4f} s -> {mn:.4f} s ({mn / mo:.2f}x)", flush=True)
    print(f"geomean {math.exp(sum(map(math.log, ratios)) / len(ratios)):.3f}x")


if __name__ == "__main__":
    main()
