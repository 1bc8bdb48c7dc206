#!/usr/bin/env python3
"""Side-by-side benchmark of vsamesh against CGAL's VSA and QEM decimation (issues 4 and 7).

One command regenerates everything (bench/results.json, bench/RESULTS.md and the two plots):

    python3 bench/run.py                 # full run: every shared mesh >= 10K faces
    python3 bench/run.py --quick         # armadillo + dragon, k = 200, L2,1, 1 repeat

The full run takes one to two hours on the project's 2-core VM, most of it CGAL on the dragon
(40-80 s per run, more on a loaded machine); --quick about fifteen minutes.
    python3 bench/run.py --report-only   # rewrite RESULTS.md and plots from results.json

Needs: cargo (builds the vsamesh CLI in release), g++ and Debian's libcgal-dev (builds
bench/cgal/vsa_driver), python3 with numpy and matplotlib; optional peers from PyPI:
pymeshlab, fast-simplification, meshoptimizer. Every missing piece is reported and its
columns left empty; nothing here is part of CI.

Method: for each mesh x k x metric the tools run interleaved (vsamesh, CGAL, vsamesh, CGAL ...)
`--repeats` times; times are medians (minima kept in results.json), peak memory is the child's
maximum resident set (wait4). Errors are comparable across tools: CGAL's is recomputed by the
driver with the exact formulas vsamesh uses (`error_exact`). Hausdorff distances are symmetric,
by area-uniform sampling (`--samples` per side), relative to the input's bounding-box diagonal,
from `vsamesh eval --json` when the CLI has it, else from pymeshlab's Hausdorff filter with the
same sampling density (cross-checked against vsamesh's within 1 %: crates/vsamesh/tests/
eval_pymeshlab.rs). Output validity is checked here, the same way for every tool: edge-manifold,
consistently oriented, no degenerate or duplicate faces.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
CGAL_DRIVER = BENCH / "cgal" / "vsa_driver"
RESULTS_JSON = BENCH / "results.json"
RESULTS_MD = BENCH / "RESULTS.md"
FIG_DISTORTION = BENCH / "fig_distortion.png"
FIG_HAUSDORFF = BENCH / "fig_hausdorff.png"
# `vsamesh render` pictures (made by scripts/pictures.sh, not by this script)
PICTURES = [
    "## Pictures", "",
    "Made with `vsamesh render` by `bash scripts/pictures.sh` (pictures in docs/pictures/).", "",
    "| fandisk, L2,1, k = 50 | fandisk, L2, k = 50 | L2,1 output mesh |",
    "|---|---|---|",
    "| ![](../docs/pictures/fandisk-l21.png) | ![](../docs/pictures/fandisk-l2.png) "
    "| ![](../docs/pictures/fandisk-l21-output.png) |", "",
    "| armadillo, k = 200 | its output mesh |",
    "|---|---|",
    "| ![](../docs/pictures/scan-partition.png) | ![](../docs/pictures/scan-output.png) |", "",
]


def log(*a):
    print(*a, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------
# running commands


# GNU time reports the peak RSS of the command alone. wait4's ru_maxrss does not: a child forked
# from this (large, once the dragon is loaded for the QEM peers) process starts with its pages.
GNU_TIME = "/usr/bin/time" if Path("/usr/bin/time").exists() else None


def run(cmd, timeout=None, env=None):
    """Runs cmd; returns dict(rc, out, err, wall_s, rss_mb). Peak RSS from GNU time when it is
    installed (from wait4 otherwise, which overstates it after this process has grown)."""
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe, \
            tempfile.NamedTemporaryFile(suffix=".rss") as fr:
        cmd = [str(c) for c in cmd]
        if GNU_TIME:
            cmd = [GNU_TIME, "-q", "-f", "%M", "-o", fr.name] + cmd
        t0 = time.perf_counter()
        try:
            # own process group, so that a timeout kills the command under GNU time too
            p = subprocess.Popen(cmd, stdout=fo, stderr=fe, env=env, start_new_session=True)
        except OSError as e:
            return {"rc": -1, "out": "", "err": str(e), "wall_s": 0.0, "rss_mb": 0.0}
        deadline = None if timeout is None else t0 + timeout
        while True:
            pid, status, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if deadline is not None and time.perf_counter() > deadline:
                os.killpg(p.pid, 9)
                pid, status, ru = os.wait4(p.pid, 0)
                break
            time.sleep(0.01)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        rss_kb = ru.ru_maxrss
        if GNU_TIME:
            try:
                rss_kb = int(Path(fr.name).read_text().split()[-1])
            except (OSError, ValueError, IndexError):
                pass
        return {
            "rc": p.returncode,
            "out": fo.read().decode(errors="replace"),
            "err": fe.read().decode(errors="replace"),
            "wall_s": wall,
            "rss_mb": rss_kb / 1024.0,
        }


def last_json(text):
    """The last line of text that parses as a JSON object, or None."""
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                return json.loads(line)
            except json.JSONDecodeError:
                pass
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return None


# ---------------------------------------------------------------------------------------------
# tools


class Tools:
    def __init__(self, args):
        self.notes = []
        self.vsamesh = None
        self.vsamesh_eval = False
        self.cgal = None
        self.pymeshlab = self.fast_simplification = self.meshoptimizer = None
        self.args = args

    def setup(self):
        a = self.args
        # vsamesh CLI
        exe = Path(a.vsamesh) if a.vsamesh else REPO / "target" / "release" / "vsamesh"
        if not a.vsamesh and not a.no_build and shutil.which("cargo"):
            log("building vsamesh (cargo build --release -p vsamesh-cli) ...")
            r = run(["cargo", "build", "--release", "-q", "-p", "vsamesh-cli",
                     "--manifest-path", REPO / "Cargo.toml"])
            if r["rc"] != 0:
                self.notes.append("vsamesh CLI did not build: " + r["err"].strip()[-300:])
        if exe.exists():
            h = run([exe, "--help"])
            text = h["out"] + h["err"]
            if "approximate" in text:
                self.vsamesh = exe
                e = run([exe, "eval", "--help"])
                self.vsamesh_eval = e["rc"] == 0 and "json" in (e["out"] + e["err"])
            else:
                self.notes.append(f"{exe} has no `approximate` subcommand yet: vsamesh columns empty")
        else:
            self.notes.append("no vsamesh CLI binary: vsamesh columns empty")
        if not self.vsamesh_eval:
            self.notes.append("`vsamesh eval --json` unavailable: Hausdorff distances from pymeshlab's "
                              "filter at the same sampling density")
        # CGAL driver
        src = BENCH / "cgal" / "vsa_driver.cpp"
        if not a.no_build and (not CGAL_DRIVER.exists()
                               or CGAL_DRIVER.stat().st_mtime < src.stat().st_mtime):
            log("building bench/cgal/vsa_driver ...")
            r = run(["bash", BENCH / "cgal" / "build.sh"])
            if r["rc"] != 0:
                self.notes.append("CGAL driver did not build (apt-get install libcgal-dev "
                                  "libgmp-dev libmpfr-dev libboost-dev): " + r["err"].strip()[-300:])
        if CGAL_DRIVER.exists():
            self.cgal = CGAL_DRIVER
        # python peers
        for name in ("pymeshlab", "fast_simplification", "meshoptimizer"):
            try:
                setattr(self, name, __import__(name))
            except Exception as e:  # noqa: BLE001 - any import failure means "not available"
                self.notes.append(f"python package {name} unavailable ({type(e).__name__}: {e})")
        if self.pymeshlab is None and not self.vsamesh_eval:
            self.notes.append("no Hausdorff tool: Hausdorff columns empty")

    def describe(self):
        d = {"python": platform.python_version(), "machine": platform.machine(),
             "cpus": os.cpu_count()}
        if self.cgal:
            header = Path("/usr/include/CGAL/version.h")
            if header.exists():
                for line in header.read_text().splitlines():
                    if line.startswith("#define CGAL_VERSION "):
                        d["cgal"] = line.split()[2]
        for name in ("pymeshlab", "fast_simplification", "meshoptimizer"):
            mod = getattr(self, name)
            if mod is not None:
                try:
                    from importlib.metadata import version
                    d[name] = version(name.replace("_", "-"))
                except Exception:  # noqa: BLE001
                    d[name] = "?"
        if self.vsamesh:
            r = run([self.vsamesh, "--version"])
            d["vsamesh"] = (r["out"] or r["err"]).strip()
        return d


# ---------------------------------------------------------------------------------------------
# meshes


def find_mesh_dir(arg):
    cands = [Path(arg)] if arg else []
    if os.environ.get("VSAMESH_MESHES"):
        cands.append(Path(os.environ["VSAMESH_MESHES"]))
    cands += [REPO.parent / "shared" / "meshes", REPO.parent.parent / "shared" / "meshes"]
    for c in cands:
        if (c / "MANIFEST.tsv").exists():
            return c
    sys.exit("no mesh directory with MANIFEST.tsv found: pass --meshes-dir or set VSAMESH_MESHES")


def manifest(mesh_dir):
    rows = []
    lines = (mesh_dir / "MANIFEST.tsv").read_text().splitlines()
    head = lines[0].split("\t")
    for line in lines[1:]:
        cols = dict(zip(head, line.split("\t")))
        rows.append({"name": cols["name"], "file": mesh_dir / cols["file"],
                     "faces": int(cols["faces"]), "vertices": int(cols["vertices"])})
    return rows


def load_mesh(path):
    """(V, F) numpy arrays as pymeshlab reads them, after merging duplicate vertices and
    removing zero-area faces (the clean-up vsamesh's loader and the CGAL driver also do)."""
    import pymeshlab
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    ms.meshing_remove_duplicate_vertices()
    ms.meshing_remove_null_faces()
    ms.meshing_remove_unreferenced_vertices()
    m = ms.current_mesh()
    return m.vertex_matrix().copy(), m.face_matrix().copy()


def write_off(path, v, faces):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(v)} {len(faces)} 0\n")
        for x in v:
            f.write(f"{float(x[0])!r} {float(x[1])!r} {float(x[2])!r}\n")
        for t in faces:
            f.write(f"{len(t)} " + " ".join(str(int(i)) for i in t) + "\n")


def read_polygons(path):
    """(V list, polygon list) from an OFF or OBJ file (any polygon size)."""
    path = Path(path)
    text = path.read_text()
    v, faces = [], []
    if path.suffix.lower() == ".off":
        tok = text.split()
        i = 1 if tok[0].upper() == "OFF" else 0
        nv, nf = int(tok[i]), int(tok[i + 1])
        i += 3
        for _ in range(nv):
            v.append(tuple(float(x) for x in tok[i:i + 3]))
            i += 3
        for _ in range(nf):
            n = int(tok[i])
            faces.append([int(x) for x in tok[i + 1:i + 1 + n]])
            i += 1 + n
    else:
        for line in text.splitlines():
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                v.append(tuple(float(x) for x in p[1:4]))
            elif p[0] == "f":
                idx = [int(x.split("/")[0]) for x in p[1:]]
                faces.append([i - 1 if i > 0 else len(v) + i for i in idx])
    return v, faces


def validity(path):
    """Checks a polygon mesh file: every undirected edge in at most two faces, used once in each
    direction (orientable, consistently oriented), no face repeating a vertex, no duplicate
    face. Returns dict(valid, closed, vertices, faces, reason)."""
    try:
        v, faces = read_polygons(path)
    except Exception as e:  # noqa: BLE001 - a file we cannot parse is an invalid output
        return {"valid": False, "closed": False, "vertices": 0, "faces": 0,
                "reason": f"unreadable: {e}"}
    directed = {}
    seen = set()
    reason = None
    for fi, f in enumerate(faces):
        if len(set(f)) != len(f) or len(f) < 3:
            reason = reason or f"face {fi} repeats a vertex"
        key = tuple(sorted(f))
        if key in seen:
            reason = reason or f"face {fi} is a duplicate"
        seen.add(key)
        for a, b in zip(f, f[1:] + f[:1]):
            directed[(a, b)] = directed.get((a, b), 0) + 1
    boundary = 0
    for (a, b), n in directed.items():
        if n > 1:
            reason = reason or f"edge {a}-{b} used {n} times in one direction"
        if (b, a) not in directed:
            boundary += 1
    used = {i for f in faces for i in f}
    return {"valid": reason is None and len(faces) > 0, "closed": boundary == 0,
            "vertices": len(used), "faces": len(faces), "reason": reason}


def triangulated_off(path, out):
    """Fan-triangulates a polygon file into an OFF (for Hausdorff tools needing triangles)."""
    v, faces = read_polygons(path)
    tris = [[f[0], f[i], f[i + 1]] for f in faces for i in range(1, len(f) - 1)]
    write_off(out, v, tris)
    return out


# ---------------------------------------------------------------------------------------------
# one run of each tool


def run_cgal(tools, mesh, k, metric, seeding, iterations, out, meshing=True):
    cmd = [tools.cgal, mesh, "-k", k, "--metric", metric, "--seeding", seeding,
           "--iterations", iterations, "--seed", 0]
    cmd += ["-o", out] if meshing else ["--no-meshing"]
    r = run(cmd)
    j = last_json(r["out"]) if r["rc"] == 0 else None
    if j is None:
        return {"failed": (r["err"] or r["out"]).strip()[-400:] or f"exit {r['rc']}"}
    t = j["timings"]
    return {
        "faces": j["faces"], "proxies": j["proxies"], "error": j["error_exact"],
        "error_cgal": j["error"], "history": j["history"],
        "load_s": t["load_s"], "seeding_s": t["seeding_s"] + t["setup_s"],
        "iterations_s": t["iterations_s"],
        "per_iteration_s": t["per_iteration_s"], "meshing_s": t["meshing_s"],
        "total_s": t["total_s"], "rss_mb": r["rss_mb"],
        "out_vertices": j["output"]["vertices"], "out_faces": j["output"]["faces"],
        "valid_self": j["output"]["valid"], "output": str(out) if meshing else None,
    }


def run_vsamesh(tools, mesh, k, metric, out, extra, threads=None):
    """`vsamesh approximate --json`; when that fails (e.g. exit 5: the output failed vsamesh's
    own validation and was not written), `vsamesh partition --json` with the same options so
    that the partition figures are still measured."""
    common = ["-k", k, "--metric", metric, "--json", "-q"] + list(extra)
    if threads:
        common += ["--threads", threads]
    r = run([tools.vsamesh, "approximate", mesh, "-o", out] + common)
    j = last_json(r["out"]) if r["rc"] == 0 else None
    meshing_failure = None
    if j is None:
        meshing_failure = (r["err"] or r["out"]).strip()[-300:] or f"exit {r['rc']}"
        r = run([tools.vsamesh, "partition", mesh] + common)
        j = last_json(r["out"]) if r["rc"] == 0 else None
        if j is None:
            return {"failed": (r["err"] or r["out"]).strip()[-400:] or f"exit {r['rc']}"}
    t = j.get("timings", {})
    # load excluded, as for CGAL (whose load includes its soup repair)
    before = t.get("load_s", 0.0) + t.get("repair_s", 0.0)
    it = j.get("iterations") or len(j.get("history") or []) or 0
    o = j.get("output", {})
    res = {
        "faces": j.get("faces"), "proxies": j.get("proxies"), "error": j.get("error"),
        "history": j.get("history"), "iterations": it,
        "load_s": t.get("load_s", 0.0), "repair_s": t.get("repair_s"),
        "seeding_s": t.get("seeding_s"), "iterations_s": t.get("iterations_s"),
        "per_iteration_s": (t["iterations_s"] / it) if it and t.get("iterations_s") is not None
        else None,
        "meshing_s": t.get("meshing_s"),
        "total_s": (t["total_s"] - before) if t.get("total_s") is not None else None,
        "rss_mb": r["rss_mb"], "out_vertices": o.get("vertices"), "out_faces": o.get("faces"),
        "valid_self": o.get("valid"), "output": None if meshing_failure else str(out),
    }
    if meshing_failure:
        res["meshing_failed"] = meshing_failure
        res["valid_self"] = False
    return res


def qem(tools, v, f, target_vertices, name, out):
    """Decimates (v, f) to about target_vertices vertices with QEM tool `name`; two passes (the
    second corrects the face target by the vertex count the first one reached)."""
    import numpy as np
    target_faces = max(4, 2 * target_vertices)
    result = None
    for _ in range(2):
        t0 = time.perf_counter()
        if name == "fast-simplification":
            vo, fo = tools.fast_simplification.simplify(
                v.astype(np.float64), f.astype(np.int64),
                target_reduction=max(0.0, min(0.9999, 1.0 - target_faces / len(f))))
        elif name == "pymeshlab":
            pml = tools.pymeshlab
            ms = pml.MeshSet()
            ms.add_mesh(pml.Mesh(v, f))
            ms.meshing_decimation_quadric_edge_collapse(targetfacenum=int(target_faces),
                                                        preservetopology=False)
            m = ms.current_mesh()
            vo, fo = m.vertex_matrix(), m.face_matrix()
        elif name == "meshoptimizer":
            mo = tools.meshoptimizer
            idx = f.astype(np.uint32).ravel()
            dest = np.zeros_like(idx)
            n = mo.simplify(dest, idx, v.astype(np.float32), target_index_count=3 * int(target_faces),
                            target_error=1.0)
            tri = dest[:n].reshape(-1, 3)
            used, inv = np.unique(tri, return_inverse=True)
            vo, fo = v[used], inv.reshape(-1, 3)
        else:
            raise ValueError(name)
        secs = time.perf_counter() - t0
        result = (vo, fo, secs)
        nv = len(vo)
        if nv == 0 or abs(nv - target_vertices) <= 0.02 * target_vertices:
            break
        target_faces = max(4, int(target_faces * target_vertices / nv))
    vo, fo, secs = result
    write_off(out, vo, fo)
    return {"out_vertices": int(len(vo)), "out_faces": int(len(fo)), "time_s": secs,
            "output": str(out)}


def hausdorff(tools, a_path, b_path, samples, work):
    """Symmetric Hausdorff / mean / RMS between the surfaces of two files (absolute)."""
    b_tri = triangulated_off(b_path, work / (Path(b_path).stem + "_tri.off"))
    if tools.vsamesh_eval:
        r = run([tools.vsamesh, "eval", a_path, b_tri, "--samples", samples, "--json"])
        j = last_json(r["out"]) if r["rc"] == 0 else None
        if j is not None and "hausdorff" in j:
            return {"hausdorff": j["hausdorff"], "mean": j.get("mean"), "rms": j.get("rms"),
                    "tool": "vsamesh eval"}
    if tools.pymeshlab is None:
        return None
    pml = tools.pymeshlab
    ms = pml.MeshSet()
    v, f = mesh_arrays(a_path)
    ms.add_mesh(pml.Mesh(v, f))
    vb, fb = read_polygons(b_tri)
    import numpy as np
    ms.add_mesh(pml.Mesh(np.array(vb, dtype=np.float64), np.array(fb, dtype=np.int32)))
    sides = []
    for s, t in ((0, 1), (1, 0)):
        r = ms.get_hausdorff_distance(sampledmesh=s, targetmesh=t, samplevert=False,
                                      sampleface=True, samplenum=int(samples),
                                      maxdist=pml.PercentageValue(100))
        sides.append(r)
    n = sum(r["n_samples"] for r in sides)
    return {"hausdorff": max(r["max"] for r in sides),
            "mean": sum(r["mean"] * r["n_samples"] for r in sides) / n,
            "rms": math.sqrt(sum(r["RMS"] ** 2 * r["n_samples"] for r in sides) / n),
            "tool": "pymeshlab"}


def diagonal(v):
    lo = v.min(axis=0)
    hi = v.max(axis=0)
    return float(((hi - lo) ** 2).sum() ** 0.5)


# ---------------------------------------------------------------------------------------------
# the experiment


def summarize(runs):
    """Median (and min) of every numeric field over repeated runs; other fields from the first."""
    ok = [r for r in runs if "failed" not in r]
    if not ok:
        return {"failed": runs[0].get("failed") if runs else "not run"}
    out = dict(ok[0])
    for key in ("load_s", "seeding_s", "iterations_s", "per_iteration_s", "meshing_s", "total_s",
                "rss_mb"):
        vals = [r[key] for r in ok if r.get(key) is not None]
        if vals:
            out[key] = statistics.median(vals)
            out[key + "_min"] = min(vals)
    out["repeats"] = len(ok)
    return out


def experiment(args, tools, meshes, all_meshes):
    work = Path(tempfile.mkdtemp(prefix="vsamesh-bench-"))
    log(f"work directory {work}")
    results = {"configs": [], "qem": [], "figure10": [], "figure15": [],
               "started": time.strftime("%Y-%m-%d %H:%M:%S")}
    # the fastest mode: boundary relaxation (`--assign boundary`: one flood, then only the
    # region boundaries move) with 2 threads, CGAL's settings otherwise
    fast = args.fast_flags.split()
    # CGAL's settings: hierarchical seeding, plain Lloyd iterations (CGAL's run() never teleports)
    exact_flags = ["--seeding", "hierarchical", "--seed", "0", "--iterations", str(args.iterations),
                   "--teleport-every", "0"]
    for m in meshes:
        mesh = m["file"]
        for metric in args.metrics:
            for k in args.ks:
                tag = f"{m['name']} k={k} {metric}"
                runs = {"cgal": [], "vs_exact_1t": [], "vs_default": [], "vs_fast_2t": []}
                for rep in range(args.repeats):
                    log(f"[{tag}] repeat {rep + 1}/{args.repeats}")
                    if tools.vsamesh:
                        runs["vs_exact_1t"].append(run_vsamesh(
                            tools, mesh, k, metric, work / f"vs_{m['name']}_{k}_{metric}.obj",
                            exact_flags, threads=1))
                    if tools.cgal:
                        runs["cgal"].append(run_cgal(
                            tools, mesh, k, metric, "hierarchical", args.iterations,
                            work / f"cgal_{m['name']}_{k}_{metric}.off"))
                    if tools.vsamesh:
                        runs["vs_default"].append(run_vsamesh(
                            tools, mesh, k, metric, work / f"vsd_{m['name']}_{k}_{metric}.obj", []))
                        runs["vs_fast_2t"].append(run_vsamesh(
                            tools, mesh, k, metric, work / f"vsf_{m['name']}_{k}_{metric}.obj",
                            exact_flags + fast, threads=2))
                cfg = {"mesh": m["name"], "mesh_faces": m["faces"], "k": k, "metric": metric,
                       "iterations": args.iterations}
                for key, rs in runs.items():
                    if rs:
                        cfg[key] = summarize(rs)
                for key in ("vs_exact_1t", "vs_default", "vs_fast_2t", "cgal"):
                    s = cfg.get(key)
                    if s and s.get("output"):
                        s["validity"] = validity(s["output"])
                results["configs"].append(cfg)
                qem_row(args, tools, m, k, metric, cfg, results, work)
                save(results)
    if not args.no_figures:
        figure10(args, tools, all_meshes, results, work)
        figure15(args, tools, all_meshes, results, work)
    results["finished"] = time.strftime("%Y-%m-%d %H:%M:%S")
    save(results)
    shutil.rmtree(work, ignore_errors=True)
    return results


_loaded = {}


def mesh_arrays(path):
    if path not in _loaded:
        _loaded.clear()
        _loaded[path] = load_mesh(path)
    return _loaded[path]


def qem_row(args, tools, m, k, metric, cfg, results, work):
    """Hausdorff of vsamesh / CGAL outputs and of QEM at the same vertex count."""
    if tools.pymeshlab is None:
        return
    # QEM aims at the vertex count of vsamesh at its defaults (what a user runs), else of its
    # exact run, else CGAL's; its time is that of the simplification alone (arrays in memory)
    ref = None
    for key in ("vs_default", "vs_exact_1t", "cgal"):
        s = cfg.get(key)
        if s and s.get("out_vertices") and "meshing_failed" not in s:
            ref = ref or s["out_vertices"]
    if not ref:
        return
    v, f = mesh_arrays(m["file"])
    diag = diagonal(v)
    row = {"mesh": m["name"], "k": k, "metric": metric, "target_vertices": ref, "diagonal": diag}
    d = cfg.get("vs_default") or {}
    if d.get("total_s") is not None and "meshing_failed" not in d:
        row["vs_default"] = {"out_vertices": d.get("out_vertices"), "total_s": d["total_s"]}
    for key in ("vs_exact_1t", "cgal"):
        s = cfg.get(key)
        if s and s.get("output"):
            h = hausdorff(tools, m["file"], s["output"], args.samples, work)
            row[key] = {"out_vertices": s["out_vertices"], **(h or {})}
    for name in ("fast-simplification", "pymeshlab", "meshoptimizer"):
        if getattr(tools, name.replace("-", "_")) is None:
            continue
        try:
            q = qem(tools, v, f, ref, name, work / f"qem_{name}_{m['name']}_{k}.off")
            q["validity"] = validity(q["output"])
            h = hausdorff(tools, m["file"], q["output"], args.samples, work)
            row[name] = {**q, **(h or {})}
        except Exception as e:  # noqa: BLE001 - a peer failing is a result, not a crash
            row[name] = {"failed": f"{type(e).__name__}: {e}"}
    results["qem"].append(row)


def figure10(args, tools, meshes, results, work):
    """Distortion vs iteration (paper fig. 10: Max Planck, 130 and 300 proxies, L2,1)."""
    by_name = {m["name"]: m for m in meshes}
    m = by_name.get("max-planck-decimated") or (meshes[0] if meshes else None)
    if m is None:
        return
    area = None
    if tools.pymeshlab is not None:
        v, f = mesh_arrays(m["file"])
        import numpy as np
        area = float(0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]],
                                                   v[f[:, 2]] - v[f[:, 0]]), axis=1).sum())
    for k in (130, 300):
        for seeding in ("random", "hierarchical"):
            entry = {"mesh": m["name"], "k": k, "seeding": seeding, "area": area}
            if tools.vsamesh:
                r = run_vsamesh(tools, m["file"], k, "l21", work / "f10.obj",
                                ["--seeding", seeding, "--seed", "0", "--iterations",
                                 str(args.fig10_iterations)])
                entry["vsamesh"] = r.get("history")
            if tools.cgal:
                r = run_cgal(tools, m["file"], k, "l21", seeding, args.fig10_iterations,
                             work / "f10.off", meshing=False)
                entry["cgal"] = r.get("history")
            results["figure10"].append(entry)


def figure15(args, tools, meshes, results, work):
    """Hausdorff vs output vertex count, VSA (L2,1) vs QEM (paper fig. 15)."""
    by_name = {m["name"]: m for m in meshes}
    m = by_name.get("armadillo") or (meshes[0] if meshes else None)
    if m is None or tools.pymeshlab is None:
        return
    v, f = mesh_arrays(m["file"])
    diag = diagonal(v)
    for k in args.fig15_ks:
        pts = {"mesh": m["name"], "k": k, "diagonal": diag}
        counts = []
        if tools.vsamesh:
            r = run_vsamesh(tools, m["file"], k, "l21", work / "f15.obj", [])
            if r.get("output") and r.get("out_vertices"):
                h = hausdorff(tools, m["file"], r["output"], args.samples, work)
                pts["vsamesh"] = {"vertices": r["out_vertices"], **(h or {})}
                counts.append(r["out_vertices"])
        if tools.cgal:
            r = run_cgal(tools, m["file"], k, "l21", "hierarchical", args.iterations,
                         work / "f15.off")
            if r.get("output") and r.get("out_vertices"):
                h = hausdorff(tools, m["file"], r["output"], args.samples, work)
                pts["cgal"] = {"vertices": r["out_vertices"], **(h or {})}
                counts.append(r["out_vertices"])
        if counts:
            target = counts[0]
            for name in ("fast-simplification", "pymeshlab", "meshoptimizer"):
                if getattr(tools, name.replace("-", "_")) is None:
                    continue
                try:
                    q = qem(tools, v, f, target, name, work / f"f15_{name}.off")
                    h = hausdorff(tools, m["file"], q["output"], args.samples, work)
                    pts[name] = {"vertices": q["out_vertices"], **(h or {})}
                except Exception as e:  # noqa: BLE001
                    pts[name] = {"failed": str(e)}
        results["figure15"].append(pts)


def save(results):
    RESULTS_JSON.write_text(json.dumps(results, indent=1, default=str) + "\n")


# ---------------------------------------------------------------------------------------------
# report


def fmt(x, unit="", digits=3):
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if unit == "ms":
        return f"{x * 1e3:.{digits}g}"
    if unit == "%":
        return f"{x * 100:.{digits}g}"
    return f"{x:.{digits}g}"


def ratio(a, b):
    """b / a (how many times a is faster / smaller than b)."""
    if a is None or b is None or a <= 0:
        return None
    return b / a


def geomean(xs):
    xs = [x for x in xs if x]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else None


def report(results):
    cfgs = results.get("configs", [])
    lines = [
        "# vsamesh side by side: CGAL VSA and QEM decimation",
        "",
        "Regenerate everything (results.json, this file, the plots) with one command from the "
        "repository root:",
        "",
        "```",
        "python3 bench/run.py            # full run (all shared meshes >= 10K faces; long)",
        "python3 bench/run.py --quick    # armadillo + dragon, k = 200, L2,1, one repeat",
        "python3 bench/run.py --report-only   # rewrite this file and the plots from results.json",
        "```",
        "",
        f"Run {results.get('started', '?')} – {results.get('finished', 'unfinished')}; "
        f"command `{results.get('command', '?')}`.",
        "",
        "Machine and tools: " + ", ".join(f"{k} {v}" for k, v in results.get("env", {}).items()),
        "",
    ]
    for n in results.get("notes", []):
        lines.append(f"- note: {n}")
    if results.get("notes"):
        lines.append("")
    lines += [
        "Method: tools interleaved per configuration (vsamesh exact 1 thread, CGAL, vsamesh "
        "defaults, vsamesh fastest mode = `--assign boundary` with 2 threads: one flood, then "
        "boundary relaxation), times are medians over the "
        "repeats; CGAL runs its default pipeline (hierarchical seeding with 5 relaxations, then `iterations` Lloyd "
        "iterations, then `extract_mesh` with subdivision ratio 5), built `-O3 -march=native`, "
        "sequential. Errors are total distortions with the exact formulas (CGAL's recomputed by "
        "the driver from its final labels and proxies). `seed` includes CGAL's metric setup. "
        "`total` excludes loading. Memory is the peak resident set of the whole process. Valid = "
        "edge-manifold, consistently oriented, no degenerate or duplicate face (checked by "
        "bench/run.py on the written output, the same way for every tool).",
        "",
    ]
    # headline ratios (issue 7)
    lines += headline(results)
    # main table
    lines += [
        "## Per configuration",
        "",
        "Times in ms (per iteration, seeding, meshing, total) ; ratio = CGAL / vsamesh.",
        "",
        "| mesh | faces | k | metric | iter vs 1t | iter vs fast | iter vs dflt | iter CGAL | ratio 1t "
        "| ratio fast | error vs fast | seed vs | "
        "seed CGAL | ratio | mesh vs | mesh CGAL | ratio | total vs | total CGAL | ratio | "
        "RSS MB vs | RSS MB CGAL | error vs 1t | error vs | error CGAL | err ratio | valid vs | "
        "valid CGAL |",
        "|" + "---|" * 28,
    ]
    for c in cfgs:
        v = c.get("vs_exact_1t", {})
        d = c.get("vs_default", {})
        fa = c.get("vs_fast_2t", {})
        g = c.get("cgal", {})
        # a run whose meshing failed was re-run as `partition`: no meshing, total or memory
        meshed = "meshing_failed" not in d
        d_total = d.get("total_s") if meshed else None
        d_rss = d.get("rss_mb") if meshed else None
        row = [c["mesh"], str(g.get("faces") or v.get("faces") or c["mesh_faces"]), str(c["k"]),
               c["metric"],
               fmt(v.get("per_iteration_s"), "ms"), fmt(fa.get("per_iteration_s"), "ms"),
               fmt(d.get("per_iteration_s"), "ms"),
               fmt(g.get("per_iteration_s"), "ms"),
               fmt(ratio(v.get("per_iteration_s"), g.get("per_iteration_s"))),
               fmt(ratio(fa.get("per_iteration_s"), g.get("per_iteration_s"))),
               fmt(fa.get("error"), digits=4),
               fmt(d.get("seeding_s"), "ms"), fmt(g.get("seeding_s"), "ms"),
               fmt(ratio(d.get("seeding_s"), g.get("seeding_s"))),
               fmt(d.get("meshing_s"), "ms") if meshed else "failed",
               fmt(g.get("meshing_s"), "ms"),
               fmt(ratio(d.get("meshing_s"), g.get("meshing_s"))),
               fmt(d_total, "ms"), fmt(g.get("total_s"), "ms"),
               fmt(ratio(d_total, g.get("total_s"))),
               fmt(d_rss, digits=4), fmt(g.get("rss_mb"), digits=4),
               fmt(v.get("error"), digits=4), fmt(d.get("error"), digits=4),
               fmt(g.get("error"), digits=4),
               fmt(ratio(g.get("error"), d.get("error"))),
               fmt((d.get("validity") or {}).get("valid")) if meshed else "rejected",
               fmt((g.get("validity") or {}).get("valid"))]
        if "failed" in g:
            row[7] = "failed"
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        "`vs 1t`: vsamesh with CGAL's settings (hierarchical seeding, same iterations, no "
        "teleportation), `--threads 1`; `vs fast`: the same with `--assign boundary`, "
        "`--threads 2`; `vs dflt` / `vs`: vsamesh at its defaults (all threads). "
        "`err ratio` = vsamesh default / CGAL (< 1: vsamesh lower). `rejected`: vsamesh's own "
        "validation refused its output (exit 5); that configuration's partition figures come from "
        "`vsamesh partition` with the same options, and it has no meshing, total or memory figure.",
        "",
    ]
    # QEM table
    lines += [
        "## Symmetric Hausdorff distance at equal output vertex count",
        "",
        "Distances in % of the input's bounding-box diagonal; `V` is the output vertex count "
        "(QEM targets that of vsamesh at its defaults, else of its exact run, else CGAL's). "
        "`t` columns: ms to that vertex count, load excluded — vsamesh's `total` at its defaults "
        "(seeding, iterations, meshing, write; all threads), the QEM peers' simplification call "
        "alone on arrays in memory (their Python bindings, one thread).",
        "",
        "| mesh | k | metric | V vsamesh | H vsamesh | V CGAL | H CGAL | V fast-simpl. | H | valid | "
        "V pymeshlab | H | valid | V meshopt | H | valid | via | V vs dflt | t vs dflt | "
        "t fast-simpl. | t pymeshlab | t meshopt |",
        "|" + "---|" * 22,
    ]
    for q in results.get("qem", []):
        diag = q["diagonal"]

        def h(key):
            e = q.get(key) or {}
            return fmt(e["hausdorff"] / diag, "%") if e.get("hausdorff") is not None else "–"

        def vv(key):
            e = q.get(key) or {}
            return str(e.get("out_vertices", "–")) if "failed" not in e else "failed"

        def ok(key):
            e = q.get(key) or {}
            return fmt((e.get("validity") or {}).get("valid"))

        via = next((q[k].get("tool") for k in ("vs_exact_1t", "cgal", "pymeshlab")
                    if isinstance(q.get(k), dict) and q[k].get("tool")), "–")
        def t(key, field="time_s"):
            e = q.get(key) or {}
            return fmt(e.get(field), "ms") if "failed" not in e else "failed"

        lines.append("| " + " | ".join([
            q["mesh"], str(q["k"]), q["metric"], vv("vs_exact_1t"), h("vs_exact_1t"), vv("cgal"),
            h("cgal"), vv("fast-simplification"), h("fast-simplification"),
            ok("fast-simplification"), vv("pymeshlab"), h("pymeshlab"), ok("pymeshlab"),
            vv("meshoptimizer"), h("meshoptimizer"), ok("meshoptimizer"), via,
            vv("vs_default"), t("vs_default", "total_s"), t("fast-simplification"),
            t("pymeshlab"), t("meshoptimizer")]) + " |")
    lines += ["", f"![distortion vs iteration]({FIG_DISTORTION.name})", "",
              f"![Hausdorff vs vertex count]({FIG_HAUSDORFF.name})", ""]
    lines += PICTURES
    # the hand-written sections (session reports, profiles of the targets not met) are kept
    # beside this script, so that a regenerated file keeps them: edit them there
    profiles = BENCH / "PROFILES.md"
    if profiles.exists():
        lines += ["", "The sections below are hand-written (bench/PROFILES.md; kept when this "
                  "file is regenerated).", "", profiles.read_text().rstrip()]
    RESULTS_MD.write_text("\n".join(lines) + "\n")


def headline(results):
    cfgs = results.get("configs", [])

    def meshed(c):
        return "meshing_failed" not in c.get("vs_default", {})

    def collect(fn):
        return [x for x in (fn(c) for c in cfgs) if x]

    per_iter = collect(lambda c: ratio(c.get("vs_exact_1t", {}).get("per_iteration_s"),
                                       c.get("cgal", {}).get("per_iteration_s")))
    fast = collect(lambda c: ratio(c.get("vs_fast_2t", {}).get("per_iteration_s"),
                                   c.get("cgal", {}).get("per_iteration_s")))
    def fast_error(c):
        return ratio(c.get("vs_exact_1t", {}).get("error"), c.get("vs_fast_2t", {}).get("error"))

    fast_err = collect(fast_error)
    fast_cgal = collect(lambda c: ratio(c.get("cgal", {}).get("error"),
                                        c.get("vs_fast_2t", {}).get("error")))
    fast_by_metric = {m: collect(lambda c, m=m: fast_error(c) if c["metric"] == m else None)
                      for m in ("l21", "l2")}
    seed = collect(lambda c: ratio(c.get("vs_default", {}).get("seeding_s"),
                                   c.get("cgal", {}).get("seeding_s")))
    mesh = collect(lambda c: ratio(c.get("vs_default", {}).get("meshing_s"),
                                   c.get("cgal", {}).get("meshing_s")) if meshed(c) else None)
    total = collect(lambda c: ratio(c.get("vs_default", {}).get("total_s"),
                                    c.get("cgal", {}).get("total_s")) if meshed(c) else None)
    err = collect(lambda c: ratio(c.get("cgal", {}).get("error"),
                                  c.get("vs_default", {}).get("error")))
    mem = collect(lambda c: ratio(c.get("vs_default", {}).get("rss_mb"),
                                  c.get("cgal", {}).get("rss_mb"))
                  if c["mesh"] == "stanford-dragon" and meshed(c) else None)
    # issue 15: the dragon at k = 200, defaults, against meshoptimizer at the same vertex count
    dragon = next((q for q in results.get("qem", []) if q["mesh"] == "stanford-dragon"
                   and q["k"] == 200 and q["metric"] == "l21"), None)
    dragon_row = "not measured"
    if dragon and (dragon.get("vs_default") or {}).get("total_s") \
            and (dragon.get("meshoptimizer") or {}).get("time_s"):
        vs, mo = dragon["vs_default"], dragon["meshoptimizer"]
        dragon_row = (f"vsamesh {vs['total_s']:.2f} s (V = {vs.get('out_vertices')}), "
                      f"meshoptimizer {mo['time_s']:.2f} s (V = {mo.get('out_vertices')}): "
                      f"{vs['total_s'] / mo['time_s']:.2f}×")
    cgal_ns = [(c["mesh_faces"], c["cgal"]["per_iteration_s"] / c["cgal"]["faces"] * 1e9)
               for c in cfgs if c.get("cgal", {}).get("per_iteration_s")]
    # flatness: per (metric, k), max / min over meshes of vsamesh's time per face; worst group
    groups = {}
    for c in cfgs:
        v = c.get("vs_exact_1t", {})
        if v.get("per_iteration_s") and v.get("faces"):
            groups.setdefault((c["metric"], c["k"]), []).append(v["per_iteration_s"] / v["faces"])
    spreads = [max(x) / min(x) for x in groups.values() if len(x) >= 2]
    flat = max(spreads) if spreads else None

    def g(xs):
        return f"{fmt(geomean(xs))}× (geomean over {len(xs)}; min {fmt(min(xs))}, max {fmt(max(xs))})" \
            if xs else "not measured"

    lines = [
        "## Headline (issue 7 targets; ratios CGAL / vsamesh measured in this run)",
        "",
        "| figure | target | measured |",
        "|---|---|---|",
        f"| one Lloyd iteration, exact, 1 thread | ≥ 4.5× | {g(per_iter)} |",
        f"| one Lloyd iteration, fastest mode, 2 threads | ≥ 10× | {g(fast)} |",
        f"| final error, fastest mode / exact 1 thread | within 0.5 % | {g(fast_err)}; "
        f"above 1.005 in {sum(x > 1.005 for x in fast_err)}, below 0.995 in "
        f"{sum(x < 0.995 for x in fast_err)}; "
        + "; ".join(f"{m}: {fmt(geomean(xs))}×" for m, xs in fast_by_metric.items() if xs)
        + " |",
        f"| final error, fastest mode / CGAL | ≤ 1 | {g(fast_cgal)}; above 1 in "
        f"{sum(x > 1 for x in fast_cgal)} |",
        f"| seeding (defaults) vs CGAL hierarchical | ≥ 10× | {g(seed)} |",
        f"| meshing | ≥ 10× | {g(mesh)} |",
        f"| total, defaults vs CGAL default pipeline (load excluded) | ≥ 10× | {g(total)} |",
        f"| final error, vsamesh defaults / CGAL | ≤ 1 | {g(err)} |",
        f"| peak memory on the dragon, CGAL / vsamesh | ≥ 4× | {g(mem)} |",
        f"| dragon -k 200 total vs meshoptimizer (vsamesh defaults, load excluded / QEM "
        f"simplification to the same V) | ≤ 1× | {dragon_row} |",
        f"| vsamesh time per face per iteration, max / min over meshes (worst metric, k) | ≤ 2 | "
        f"{fmt(flat) if flat else 'not measured'} |",
        "",
    ]
    if cgal_ns:
        lines.append("CGAL per-iteration cost per face: " + ", ".join(
            f"{c['mesh']} k={c['k']} {c['metric']}: "
            f"{c['cgal']['per_iteration_s'] / c['cgal']['faces'] * 1e9:.0f} ns"
            for c in cfgs if c.get("cgal", {}).get("per_iteration_s")) + ".")
        lines.append("")
    return lines


def plots(results):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception as e:  # noqa: BLE001
        log(f"no plots: matplotlib unavailable ({e})")
        return
    f10 = results.get("figure10", [])
    if f10:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        normalized = all(e.get("area") for e in f10)
        for i, e in enumerate(f10):
            for tool, style in (("vsamesh", "-"), ("cgal", "--")):
                h = e.get(tool)
                if h:
                    y = [x / e["area"] for x in h] if normalized else h
                    ax.plot(range(1, len(h) + 1), y, style, color=colours[i % len(colours)],
                            label=f"{tool} k={e['k']} {e['seeding']}")
        ax.set_xlabel("Lloyd iteration")
        ax.set_ylabel("L2,1 distortion / surface area" if normalized else "L2,1 distortion")
        ax.set_yscale("log")
        ax.set_title(f"Distortion vs iteration ({f10[0]['mesh']}), cf. paper fig. 10")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(FIG_DISTORTION, dpi=120)
        plt.close(fig)
    f15 = results.get("figure15", [])
    if f15:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for tool, marker in (("vsamesh", "o-"), ("cgal", "s-"), ("fast-simplification", "^--"),
                             ("pymeshlab", "v--"), ("meshoptimizer", "x--")):
            pts = sorted((p[tool]["vertices"], p[tool]["hausdorff"] / p["diagonal"] * 100)
                         for p in f15 if isinstance(p.get(tool), dict)
                         and p[tool].get("hausdorff") is not None)
            if pts:
                ax.plot([x for x, _ in pts], [y for _, y in pts], marker,
                        label=tool if tool not in ("vsamesh", "cgal") else f"{tool} VSA L2,1")
        ax.set_xscale("log")
        ax.set_xlabel("output vertices")
        ax.set_ylabel("symmetric Hausdorff (% of bbox diagonal)")
        ax.set_title(f"Hausdorff vs vertex count ({f15[0]['mesh']}), cf. paper fig. 15")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        fig.savefig(FIG_HAUSDORFF, dpi=120)
        plt.close(fig)


# ---------------------------------------------------------------------------------------------


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true",
                   help="armadillo and stanford-dragon, k = 200, L2,1, 1 repeat")
    p.add_argument("--report-only", action="store_true",
                   help="rewrite RESULTS.md and plots from results.json")
    p.add_argument("--meshes-dir", help="directory with MANIFEST.tsv (default ../shared/meshes)")
    p.add_argument("--meshes", help="comma-separated mesh names (default: all >= --min-faces)")
    p.add_argument("--min-faces", type=int, default=10_000)
    p.add_argument("--ks", default="50,200,1000", help="proxy counts (default 50,200,1000)")
    p.add_argument("--metrics", default="l21,l2", help="default l21,l2")
    p.add_argument("--iterations", type=int, default=20, help="Lloyd iterations (default 20)")
    p.add_argument("--repeats", type=int, default=3, help="interleaved repeats (default 3)")
    p.add_argument("--samples", type=int, default=1_000_000,
                   help="Hausdorff samples per surface (default 1,000,000)")
    p.add_argument("--fast-flags", default="--assign boundary",
                   help="extra vsamesh flags for its fastest mode (run with 2 threads; default "
                        "'--assign boundary')")
    p.add_argument("--fig10-iterations", type=int, default=40)
    p.add_argument("--fig15-ks", default="25,50,100,200,400,800")
    p.add_argument("--no-figures", action="store_true", help="skip the figure runs")
    p.add_argument("--vsamesh", help="vsamesh binary (default target/release/vsamesh, built)")
    p.add_argument("--no-build", action="store_true", help="do not build vsamesh or the driver")
    args = p.parse_args()
    if args.report_only:
        results = json.loads(RESULTS_JSON.read_text())
        report(results)
        plots(results)
        log(f"wrote {RESULTS_MD}")
        return
    if args.quick:
        args.meshes = args.meshes or "armadillo,stanford-dragon"
        args.ks = "200"
        args.metrics = "l21"
        args.repeats = 1
        args.fig15_ks = "50,200,800"
    args.ks = [int(k) for k in str(args.ks).split(",")]
    args.metrics = str(args.metrics).split(",")
    args.fig15_ks = [int(k) for k in str(args.fig15_ks).split(",")]
    mesh_dir = find_mesh_dir(args.meshes_dir)
    all_rows = rows = manifest(mesh_dir)
    if args.meshes:
        wanted = args.meshes.split(",")
        rows = [r for r in rows if r["name"] in wanted]
    else:
        rows = [r for r in rows if r["faces"] >= args.min_faces]
    rows.sort(key=lambda r: r["faces"])
    tools = Tools(args)
    tools.setup()
    for n in tools.notes:
        log("note:", n)
    results = experiment(args, tools, rows, all_rows)
    results["env"] = tools.describe()
    results["notes"] = tools.notes
    results["command"] = "python3 bench/run.py " + " ".join(sys.argv[1:])
    save(results)
    report(results)
    plots(results)
    log(f"wrote {RESULTS_JSON}, {RESULTS_MD}")


if __name__ == "__main__":
    main()
