#!/usr/bin/env python3
"""Proximity adjacency on meshes with many parts: error at k below the number of connected
components (`--components auto`, which links them) against the error at k = #components with
`--components separate` (the only choice before), and wall time. Prints a Markdown table (the
README's "Many parts: proximity adjacency") and writes the rows as JSON lines.

Usage: python3 bench/many_parts.py [--bin target/release/vsamesh] [--meshes DIR]
           [--out bench/many_parts.jsonl] [--threads 2]
The many-part mesh is generated (numpy only): 60 loose parts on a 5×4×3 lattice, cubes and
UV spheres alternately, each randomly rotated and scaled (seed 7), written to a temp file.
"""
import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def cube(n=3):
    t = np.linspace(-0.5, 0.5, n + 1)
    verts, tris = [], []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for side in (-0.5, 0.5):
            base = len(verts)
            for i in range(n + 1):
                for j in range(n + 1):
                    p = [0.0, 0.0, 0.0]
                    p[axis], p[u], p[v] = side, t[i], t[j]
                    verts.append(p)
            for i in range(n):
                for j in range(n):
                    a = base + i * (n + 1) + j
                    b, c, d = a + n + 1, a + n + 2, a + 1
                    q = [a, b, c, d] if (side > 0) == (axis != 1) else [a, d, c, b]
                    tris += [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    return np.array(verts), np.array(tris)


def sphere(nu=16, nv=10):
    verts = [[0, 0, -0.5], [0, 0, 0.5]]
    for j in range(1, nv):
        th = np.pi * j / nv
        for i in range(nu):
            ph = 2 * np.pi * i / nu
            verts.append([0.5 * np.sin(th) * np.cos(ph), 0.5 * np.sin(th) * np.sin(ph),
                          -0.5 * np.cos(th)])
    ring = lambda j, i: 2 + (j - 1) * nu + i % nu  # noqa: E731
    tris = []
    for i in range(nu):
        tris.append([0, ring(1, i + 1), ring(1, i)])
        tris.append([1, ring(nv - 1, i), ring(nv - 1, i + 1)])
    for j in range(1, nv - 1):
        for i in range(nu):
            a, b, c, d = ring(j, i), ring(j, i + 1), ring(j + 1, i + 1), ring(j + 1, i)
            tris += [[a, b, c], [a, c, d]]
    return np.array(verts, float), np.array(tris)


def many_parts(path):
    rng = np.random.default_rng(7)
    vs, fs, base = [], [], 0
    for idx in range(60):
        v, f = cube() if idx % 2 == 0 else sphere()
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        v = (v * rng.uniform(0.6, 1.2)) @ q.T
        v = v + np.array([idx % 5, (idx // 5) % 4, idx // 20]) * 2.0
        vs.append(v)
        fs.append(f + base)
        base += len(v)
    v, f = np.concatenate(vs), np.concatenate(fs)
    with open(path, "w") as out:
        out.writelines(f"v {a:.9g} {b:.9g} {c:.9g}\n" for a, b, c in v)
        out.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)


def run(bin_, mesh, k, components, threads, approximate=False):
    cmd = [bin_, "approximate" if approximate else "partition", str(mesh), "-k", str(k),
           "--components", components, "--json", "--threads", str(threads)]
    if approximate:
        cmd += ["-o", str(Path(tempfile.gettempdir()) / "many_parts_out.obj"), "-q"]
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        return {"error": None, "message": r.stderr.strip()[:120], "wall_s": wall}
    j = json.loads(r.stdout)
    out = {"error": j["error"], "proxies": j["proxies"], "links": j.get("proximity_links"),
           "wall_s": wall}
    if approximate:
        out["valid"] = j["output"]["valid"]
        out["polygons"] = j["output"]["faces"]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=str(REPO / "target/release/vsamesh"))
    ap.add_argument("--meshes", default=str(REPO.parent / "shared/meshes"))
    ap.add_argument("--out", default=str(REPO / "bench/many_parts.jsonl"))
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        generated = Path(tmp) / "sixty-parts.obj"
        many_parts(generated)
        meshes = [("beetle", Path(a.meshes) / "beetle.obj"),
                  ("3dsmax-export", Path(a.meshes) / "3dsmax-export.stl"),
                  ("airplane", Path(a.meshes) / "airplane.ply"),
                  ("sixty-parts (generated)", generated)]
        rows = []
        for name, path in meshes:
            info = json.loads(subprocess.run([a.bin, "info", str(path), "--json"],
                                             capture_output=True, text=True).stdout)
            c = info["after_repair"]["components"]
            faces = info["after_repair"]["faces"]
            base = run(a.bin, path, c, "separate", a.threads)
            for k in sorted({max(1, c // 4), max(1, c // 2), c}):
                auto = run(a.bin, path, k, "auto" if k < c else "proximity", a.threads)
                mesh_k = run(a.bin, path, k, "auto" if k < c else "proximity", a.threads,
                             approximate=True)
                row = {"mesh": name, "faces": faces, "components": c, "k": k,
                       "error": auto["error"], "links": auto.get("links"),
                       "partition_s": auto["wall_s"], "valid": mesh_k.get("valid"),
                       "polygons": mesh_k.get("polygons"),
                       "separate_error_at_c": base["error"],
                       "separate_s_at_c": base["wall_s"]}
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    with open(a.out, "w") as out:
        out.writelines(json.dumps(r) + "\n" for r in rows)
    print("| mesh | faces | components C | k | mode | error at k | error at k = C, separate "
          "| ratio | links | partition time (s) | meshing valid (polygons) |")
    print("|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---|")
    for r in rows:
        mode = "auto" if r["k"] < r["components"] else "proximity"
        ratio = r["error"] / r["separate_error_at_c"] if r["separate_error_at_c"] else float("nan")
        print(f"| {r['mesh']} | {r['faces']} | {r['components']} | {r['k']} | {mode} | "
              f"{r['error']:.4g} | {r['separate_error_at_c']:.4g} | {ratio:.2f} | {r['links']} | "
              f"{r['partition_s']:.2f} (separate at C: {r['separate_s_at_c']:.2f}) | "
              f"{r['valid']} ({r['polygons']}) |")


if __name__ == "__main__":
    main()
