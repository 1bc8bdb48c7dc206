"""The paper's Fig. 15 as curves per mesh: symmetric Hausdorff distance (`vsamesh eval` at its
defaults, Metro sampling, % of the bounding-box diagonal) against output vertex count V, for
* vsamesh with each chord criterion of --criteria (`balanced`, the default; `paper`, the paper's
  test alone; `deviation`), at k in --ks, both metrics (also with `--placement quadric`:
  "paper-quadric");
* vsamesh `--max-deviation D` (k chosen by the command) for D in --max-dev;
* CGAL's Surface_mesh_approximation (bench/cgal/vsa_driver, hierarchical seeding, 20
  iterations as in bench/run.py) at k in --cgal-ks;
* each QEM peer (meshoptimizer, pymeshlab, fast-simplification) at --qem-points vertex counts
  spread geometrically over the range the other tools cover.

Then, for every vsamesh point (mesh x k x metric, per criterion), the ratios "H / CGAL at equal
V" and "H / best QEM at equal V", each curve interpolated (piecewise linear in log V, log H;
a V outside a curve's range takes its nearest end), summarised as geomean, min, max, wins.

Usage:
  python bench/faithful_curves.py run [--meshes a,b] > bench/faithful_curves.jsonl
  python bench/faithful_curves.py report bench/faithful_curves.jsonl \
      [--max-dev-jsonl bench/max_deviation.jsonl]     # markdown tables + bench/fig_faithful_curves.png
Needs: target/release/vsamesh, bench/cgal/vsa_driver (bench/cgal/build.sh), numpy,
matplotlib and the QEM peers (bench/run.py's helpers drive them); ../shared/meshes.
"""
import argparse, importlib.util, json, math, os, subprocess, sys, tempfile
from pathlib import Path

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
spec = importlib.util.spec_from_file_location("bench_run", BENCH / "run.py")
R = importlib.util.module_from_spec(spec)
spec.loader.exec_module(R)
BIN = os.environ.get("VSAMESH_BIN", str(REPO / "target/release/vsamesh"))
MESHES = REPO.parent / "shared/meshes"
DEFAULT_MESHES = "fandisk,mech-holes-shark,blade,max-planck-decimated,homer,armadillo,stanford-bunny"
QEM = ("meshoptimizer", "pymeshlab", "fast-simplification")
PLOT_FLOOR = 1e-3  # % of the diagonal
CAD = {"fandisk", "mech-holes-shark", "blade", "anchor", "rotor", "couplingdown"}


def files():
    rows = (MESHES / "MANIFEST.tsv").read_text().splitlines()[1:]
    return {r.split("\t")[0]: MESHES / r.split("\t")[1] for r in rows if r}


def hausdorff(a, b):
    r = subprocess.run([BIN, "eval", str(a), str(b), "--json"], capture_output=True, text=True)
    return json.loads(r.stdout)["hausdorff_relative"] * 100 if r.returncode == 0 else None


def vsamesh(path, out, extra):
    r = subprocess.run([BIN, "approximate", str(path), "-o", str(out), "--json", "-q",
                        "--threads", "2"] + extra, capture_output=True, text=True)
    if r.returncode:
        return {"failed": r.returncode, "stderr": r.stderr[-200:]}
    j = json.loads(r.stdout)
    o = j["output"]
    return {"V": o["vertices"], "valid": o["valid"], "k": j["proxies"],
            "meshing_s": j["timings"]["meshing_s"], "H": hausdorff(path, out)}


def run(a):
    tools = R.Tools(argparse.Namespace(vsamesh=BIN, no_build=True))
    tools.setup()
    f = files()
    work = Path(tempfile.mkdtemp(prefix="fcurves-"))
    emit = lambda row: print(json.dumps(row), flush=True)
    for name in a.meshes.split(","):
        path = f[name]
        vs_V = []
        for metric in a.metrics.split(","):
            for k in map(int, a.ks.split(",")):
                for crit in a.criteria.split(","):
                    # "paper", "deviation", or either with a placement: "paper-quadric"
                    c, _, place = crit.partition("-")
                    extra = ["--placement", place] if place else []
                    r = vsamesh(path, work / "vs.obj", ["-k", str(k), "--metric", metric,
                                                        "--chord-criterion", c] + extra)
                    emit({"mesh": name, "metric": metric, "tool": f"vsamesh-{crit}", "k": k, **r})
                    vs_V += [r["V"]] if "V" in r else []
            for d in map(float, filter(None, a.max_dev.split(","))):
                r = vsamesh(path, work / "vs.obj", ["--max-deviation", str(d), "--metric", metric])
                emit({"mesh": name, "metric": metric, "tool": "vsamesh-max-deviation", "D": d, **r})
                vs_V += [r["V"]] if "V" in r else []
            if tools.cgal and not a.vsamesh_only:
                for k in map(int, a.cgal_ks.split(",")):
                    out = work / "cgal.off"
                    c = R.run_cgal(tools, str(path), k, metric, "hierarchical", 20, out)
                    row = {"mesh": name, "metric": metric, "tool": "cgal", "k": k}
                    if "failed" in c:
                        row["failed"] = c["failed"][-200:]
                    else:
                        row.update(V=c["out_vertices"], valid=c["valid_self"],
                                   H=hausdorff(path, out), meshing_s=c["meshing_s"])
                    emit(row)
        if not vs_V or a.vsamesh_only:
            continue
        lo, hi = max(8, min(vs_V) * 0.7), max(vs_V) * 1.4
        n = a.qem_points
        targets = sorted({int(round(lo * (hi / lo) ** (i / (n - 1)))) for i in range(n)})
        v, fc = R.mesh_arrays(str(path))
        for q in QEM:
            if getattr(tools, q.replace("-", "_")) is None:
                continue
            for t in targets:
                out = work / "qem.off"
                try:
                    r = R.qem(tools, v, fc, t, q, out)
                except Exception as e:  # noqa: BLE001 - a peer's failure is a data point
                    emit({"mesh": name, "tool": q, "target": t, "failed": str(e)[-200:]})
                    continue
                emit({"mesh": name, "tool": q, "target": t, "V": r["out_vertices"],
                      "H": hausdorff(path, out)})


def interp(curve, V):
    """H at V along curve [(V, H)], piecewise linear in log-log; nearest end outside."""
    pts = sorted({(p[0], p[1]) for p in curve if p[1] and p[1] > 0})
    if not pts:
        return None
    if V <= pts[0][0]:
        return pts[0][1]
    if V >= pts[-1][0]:
        return pts[-1][1]
    # a QEM curve is not monotone everywhere: lower envelope of consecutive points
    for (v0, h0), (v1, h1) in zip(pts, pts[1:]):
        if v0 <= V <= v1:
            if v1 == v0:
                return min(h0, h1)
            t = (math.log(V) - math.log(v0)) / (math.log(v1) - math.log(v0))
            return math.exp((1 - t) * math.log(h0) + t * math.log(h1))
    return None


def stats(xs):
    if not xs:
        return "—"
    g = math.exp(sum(map(math.log, xs)) / len(xs))
    wins = sum(x < 1 for x in xs)
    return f"{g:.2f} | {min(xs):.2f} | {max(xs):.2f} | {wins} / {len(xs)}"


def report(paths, plot, max_dev=None):
    # several runs: a later row replaces an earlier one of the same point
    keyed = {}
    for path in paths:
        for line in open(path):
            if line.strip():
                r = json.loads(line)
                key = (r["mesh"], r.get("metric"), r["tool"], r.get("k"), r.get("D"),
                       r.get("target"))
                keyed.pop(key, None)
                keyed[key] = r
    rows = list(keyed.values())
    if max_dev:
        # bench/max_deviation.py rows (L2,1) as this script's --max-deviation points
        names = {r["mesh"] for r in rows}
        for line in open(max_dev):
            r = json.loads(line)
            if r["mesh"] in names and "V" in r:
                rows.append({"mesh": r["mesh"], "metric": r.get("metric", "l21"),
                             "tool": "vsamesh-max-deviation", "D": r["D"], "k": None,
                             "V": r["V"], "H": r["H"], "valid": r["valid"]})
    ok = [r for r in rows if r.get("V") and r.get("H")]
    meshes = list(dict.fromkeys(r["mesh"] for r in rows))
    ratios = {}  # (criterion, 'cgal'|'qem', subset) -> list
    detail = []
    for r in ok:
        if not r["tool"].startswith("vsamesh-"):
            continue
        m = r["mesh"]
        cg = [(x["V"], x["H"]) for x in ok if x["tool"] == "cgal" and x["mesh"] == m
              and x["metric"] == r["metric"]]
        best = None
        for q in QEM:
            h = interp([(x["V"], x["H"]) for x in ok if x["tool"] == q and x["mesh"] == m], r["V"])
            if h is not None and (best is None or h < best):
                best = h
        hc = interp(cg, r["V"])
        crit = r["tool"][len("vsamesh-"):]
        for key, h in (("cgal", hc), ("qem", best)):
            if h:
                ratios.setdefault((crit, key, "all"), []).append(r["H"] / h)
                if m in CAD:
                    ratios.setdefault((crit, key, "cad"), []).append(r["H"] / h)
        detail.append((m, r["metric"], crit,
                       r.get("k") if "D" not in r else f"D = {r['D'] * 100:g} %",
                       r["V"], r["H"], hc, best, r.get("valid")))
    print("| vsamesh | versus | meshes | geomean | min | max | wins |")
    print("|---|---|---|---|---|---|---|")
    crits = list(dict.fromkeys(c for c, _, _ in ratios))
    for crit in crits:
        for key, label in (("qem", "best QEM at equal V"), ("cgal", "CGAL at equal V")):
            for sub in ("all", "cad"):
                xs = ratios.get((crit, key, sub))
                if xs:
                    print(f"| {crit} | H / {label} | {'CAD parts' if sub == 'cad' else 'all'} | "
                          f"{stats(xs)} |")
    print()
    print("| mesh | metric | vsamesh | k | V | H % | CGAL H % at V | best QEM H % at V | valid |")
    print("|---|---|---|---|---|---|---|---|---|")
    for m, met, crit, k, V, H, hc, hq, valid in detail:
        f = lambda x: f"{x:.3f}" if x else "—"
        print(f"| {m} | {met} | {crit} | {k} | {V} | {H:.3f} | {f(hc)} | {f(hq)} | {valid} |")
    if plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        n = len(meshes)
        cols = 4
        fig, axs = plt.subplots((n + cols - 1) // cols, cols, figsize=(4 * cols, 3.3 * ((n + cols - 1) // cols)))
        axs = axs.ravel()
        style = {"vsamesh-balanced": "*-", "vsamesh-paper": "o-", "vsamesh-paper-quadric": "o:",
                 "vsamesh-deviation": "s-", "vsamesh-deviation-quadric": "s:",
                 "vsamesh-max-deviation": "D-",
                 "cgal": "^-", "meshoptimizer": "x--", "pymeshlab": "v--",
                 "fast-simplification": "+--"}
        for ax, m in zip(axs, meshes):
            for tool, st in style.items():
                for metric in ("l21", "l2") if tool.startswith(("vsamesh", "cgal")) else (None,):
                    # (an exact output, H ~ 0, is drawn at the plot's floor)
                    pts = sorted((x["V"], max(x["H"], PLOT_FLOOR)) for x in ok if x["mesh"] == m and x["tool"] == tool
                                 and (metric is None or x.get("metric") == metric))
                    if pts:
                        lab = tool + (f" {metric}" if metric else "")
                        color = f"C{list(style).index(tool)}"
                        ax.plot(*zip(*pts), st, label=lab, ms=4, lw=1, color=color,
                                alpha=1.0 if metric in (None, "l21") else 0.45)
            ax.set_xscale("log"); ax.set_yscale("log"); ax.set_title(m, fontsize=9)
            ax.set_xlabel("output vertices", fontsize=8); ax.set_ylabel("Hausdorff % diag", fontsize=8)
            ax.tick_params(labelsize=7)
        for ax in axs[n:]:
            ax.axis("off")
        handles = {}
        for ax in axs[:n]:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(lab, h)
        fig.legend(handles.values(), handles.keys(), fontsize=7, loc="lower right")
        fig.tight_layout()
        fig.savefig(plot, dpi=110)


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--meshes", default=DEFAULT_MESHES)
    r.add_argument("--metrics", default="l21,l2")
    r.add_argument("--ks", default="50,200,1000")
    r.add_argument("--criteria", default="balanced,paper,deviation",
                   help="vsamesh variants: a chord criterion, optionally -PLACEMENT "
                        "(paper-quadric: --placement quadric)")
    r.add_argument("--cgal-ks", default="25,50,100,200,500,1000,2000")
    r.add_argument("--max-dev", default="0.0025,0.005,0.01,0.02")
    r.add_argument("--qem-points", type=int, default=8)
    r.add_argument("--vsamesh-only", action="store_true", help="no CGAL and QEM runs")
    p = sub.add_parser("report")
    p.add_argument("jsonl", nargs="+")
    p.add_argument("--plot", default=str(BENCH / "fig_faithful_curves.png"))
    p.add_argument("--max-dev-jsonl", help="bench/max_deviation.py output to add as points")
    a = ap.parse_args()
    if a.cmd == "run":
        run(a)
    else:
        report(a.jsonl, a.plot, a.max_dev_jsonl)


if __name__ == "__main__":
    sys.exit(main())
