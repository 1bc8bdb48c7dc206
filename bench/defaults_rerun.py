#!/usr/bin/env python3
"""Re-runs vsamesh's default pipeline (the `vs_default` column of bench/run.py) on every
configuration of a committed bench/results.json, with one or two binaries in alternation, and
compares each final distortion with that run's CGAL figure and with the committed vsamesh
default's. Times: this run's `timings.total_s` minus load (both binaries alike), the committed
CGAL total beside it (another run: a rough ratio, not a side-by-side one).

    python3 bench/defaults_rerun.py --bin target/release/vsamesh [--flags="--assign auto"] \
        [--base OTHER_OR_SAME_BINARY [--base-flags=...]] [--results bench/results.json] \
        [--meshes-dir ../shared/meshes] > rerun.jsonl

Prints one JSON row per configuration and binary, then a markdown summary on stderr.
"""
import argparse, json, math, subprocess, sys, tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def run(binary, flags, mesh, k, metric, out):
    r = subprocess.run([binary, "approximate", str(mesh), "-o", str(out), "-k", str(k),
                        "--metric", metric, "--json", "-q"] + flags.split(),
                       capture_output=True, text=True)
    if r.returncode:
        return {"failed": r.returncode}
    j = json.loads(r.stdout)
    t = j["timings"]
    return {"error": j["error"], "total_s": t["total_s"] - t.get("load_s", 0.0),
            "iterations_s": t.get("iterations_s"), "seeding_s": t.get("seeding_s"),
            "meshing_s": t.get("meshing_s"), "V": j["output"]["vertices"],
            "valid": j["output"]["valid"]}


def geomean(xs):
    return math.exp(sum(map(math.log, xs)) / len(xs)) if xs else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--flags", default="", help="extra options of --bin's runs")
    ap.add_argument("--base")
    ap.add_argument("--base-flags", default="", help="extra options of --base's runs")
    ap.add_argument("--results", default=str(REPO / "bench/results.json"))
    ap.add_argument("--meshes-dir", default=str(REPO.parent / "shared/meshes"))
    a = ap.parse_args()
    files = {}
    for line in (Path(a.meshes_dir) / "MANIFEST.tsv").read_text().splitlines()[1:]:
        if line:
            name, f = line.split("\t")[:2]
            files[name] = Path(a.meshes_dir) / f
    bins = {"this": (a.bin, a.flags)} | ({"base": (a.base, a.base_flags)} if a.base else {})
    rows = {b: [] for b in bins}
    work = Path(tempfile.mkdtemp(prefix="rerun-"))
    for c in json.load(open(a.results))["configs"]:
        cg, old = c.get("cgal", {}), c.get("vs_default", {})
        for b, (binary, flags) in bins.items():
            r = run(binary, flags, files[c["mesh"]], c["k"], c["metric"], work / "out.obj")
            r.update(mesh=c["mesh"], k=c["k"], metric=c["metric"], binary=b,
                     cgal_error=cg.get("error"), cgal_total_s=cg.get("total_s"),
                     committed_error=old.get("error"))
            rows[b].append(r)
            print(json.dumps(r), flush=True)
    for b, rs in rows.items():
        ok = [r for r in rs if "error" in r and r["cgal_error"]]
        # a zero error (an exact CAD partition) counts as at or below CGAL's
        vs_cgal = [r["error"] / r["cgal_error"] for r in ok if r["error"] > 0]
        le = sum(r["error"] <= r["cgal_error"] for r in ok)
        vs_old = [r["error"] / r["committed_error"] for r in ok
                  if r["error"] > 0 and r["committed_error"]]
        speed = [r["cgal_total_s"] / r["total_s"] for r in ok if r["cgal_total_s"]]
        print(f"| {b} ({' '.join(bins[b]).strip()}) | error <= CGAL's {le} / {len(ok)}, max ratio "
              f"{max(vs_cgal):.3f} | error / committed default {geomean(vs_old):.3f} | "
              f"CGAL total / total: geomean {geomean(speed):.2f}, min {min(speed):.2f} | "
              f"valid {sum(bool(r.get('valid')) for r in ok)} |", file=sys.stderr)


if __name__ == "__main__":
    main()
