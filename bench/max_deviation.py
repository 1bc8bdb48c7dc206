"""`vsamesh approximate --max-deviation D` on every shared mesh: per (mesh, D) the output's
vertex count, validity, the k chosen, the figure the command measured (`hausdorff_relative`)
and the symmetric Hausdorff distance `vsamesh eval` reads at its defaults (Metro sampling),
both % of the diagonal; one JSON line per run on stdout.

Usage:
  python bench/max_deviation.py [--d 0.0025,0.005,0.01,0.02] [--mesh a,b] [--skip stanford-dragon]
                                [--timeout 600] [--metric l21] > bench/max_deviation.jsonl
  python bench/max_deviation.py --table bench/max_deviation.jsonl [--base OLD.jsonl]  # RESULTS.md
Needs: target/release/vsamesh; ../shared/meshes (MANIFEST.tsv).
"""
import argparse, json, os, subprocess, sys, time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
BIN = os.environ.get("VSAMESH_BIN", str(REPO / "target/release/vsamesh"))
MESHES = REPO.parent / "shared/meshes"
TMP = os.environ.get("TMPDIR", "/tmp")


def manifest():
    rows = (MESHES / "MANIFEST.tsv").read_text().splitlines()[1:]
    return [(r.split("\t")[0], r.split("\t")[1], int(r.split("\t")[3])) for r in rows if r]


def run(name, path, d, metric, timeout):
    out = f"{TMP}/maxdev_{os.getpid()}.obj"
    cmd = [BIN, "approximate", str(path), "--max-deviation", str(d), "--metric", metric,
           "-o", out, "--json", "-q", "--threads", "2"]
    row = {"mesh": name, "D": d, "metric": metric}
    t0 = time.time()
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        row["timeout_s"] = timeout
        return row
    row["wall_s"] = round(time.time() - t0, 2)
    if r.returncode:
        row["failed"] = r.returncode
        row["stderr"] = r.stderr[-300:]
        return row
    j = json.loads(r.stdout)
    o = j["output"]
    row.update(k=j["proxies"], V=o["vertices"], valid=o["valid"], target_met=o["target_met"],
               H_cmd=o["hausdorff_relative"] * 100, attempts=o["deviation_attempts"],
               threshold=o["deviation_threshold"])
    e = subprocess.run([BIN, "eval", str(path), out, "--json"], capture_output=True, text=True)
    row["H"] = json.loads(e.stdout)["hausdorff_relative"] * 100
    row["ok"] = bool(row["valid"] and row["H"] <= d * 100)
    return row


def table(paths, base=None):
    # several runs: a later row replaces an earlier one of the same (mesh, D)
    keyed = {}
    for path in paths:
        for line in open(path):
            if line.strip():
                r = json.loads(line)
                keyed.pop((r["mesh"], r["D"]), None)
                keyed[(r["mesh"], r["D"])] = r
    rows = list(keyed.values())
    before = {}
    if base:
        for line in open(base):
            r = json.loads(line)
            before[(r["mesh"], r["D"])] = r
    ds = sorted({r["D"] for r in rows})
    names = list(dict.fromkeys(r["mesh"] for r in rows))
    by = {(r["mesh"], r["D"]): r for r in rows}
    print("| mesh | " + " | ".join(f"D = {d * 100:g} %: V, H %, k" for d in ds) + " |")
    print("|---|" + "---|" * len(ds))
    ok = total = 0
    for n in names:
        cells = []
        for d in ds:
            r = by.get((n, d))
            if r is None:
                cells.append("—")
                continue
            total += 1
            if "timeout_s" in r:
                cells.append(f"timeout {r['timeout_s']} s")
            elif "failed" in r:
                cells.append(f"failed (exit {r['failed']})")
            else:
                ok += r["ok"]
                mark = "" if r["ok"] else " **over**" if r["valid"] else " **invalid**"
                b = before.get((n, d), {}).get("V")
                was = f" (was {b})" if b else ""
                cells.append(f"{r['V']}{was}, {r['H']:.3f}, {r['k']}{mark}")
        print(f"| {n} | " + " | ".join(cells) + " |")
    print(f"\nH ≤ D and valid: {ok} / {total}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--d", default="0.0025,0.005,0.01,0.02")
    ap.add_argument("--mesh", default="")
    ap.add_argument("--skip", default="")
    ap.add_argument("--metric", default="l21")
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--table", nargs="+", help="runs to tabulate (later rows replace earlier)")
    ap.add_argument("--base", help="an earlier run whose vertex counts are shown beside")
    a = ap.parse_args()
    if a.table:
        return table(a.table, a.base)
    want = set(filter(None, a.mesh.split(",")))
    skip = set(filter(None, a.skip.split(",")))
    for name, file, _faces in manifest():
        if (want and name not in want) or name in skip:
            continue
        for d in map(float, a.d.split(",")):
            print(json.dumps(run(name, MESHES / file, d, a.metric, a.timeout)), flush=True)


if __name__ == "__main__":
    sys.exit(main())
