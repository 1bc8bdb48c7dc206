#!/usr/bin/env python3
"""`vsamesh eval` against MeshLab's Hausdorff filter (PyPI pymeshlab), issue 12.

For each mesh, decimates it with pymeshlab's quadric edge collapse to each fraction of its
faces, writes both meshes as OFF (round-trip precision), measures the symmetric Hausdorff
distance with pymeshlab's get_hausdorff_distance (vertex + edge + face sampling, 10^6 samples
per kind, both directions) and with `vsamesh eval` (default sampling, --samples 1000000, and
--sampling faces, the former default), and prints one markdown table row per pair.

Unreferenced vertices are removed from the input first: MeshLab samples every vertex, also
those no face uses (stanford-bunny has 1,113), while vsamesh measures the surface only.

    python3 bench/eval_agreement.py /work/shared/meshes/fandisk.obj ...   # rows to stdout
    python3 bench/eval_agreement.py --fractions 0.1 data/*.obj data/*.off

Needs pymeshlab and a release build of the CLI (target/release/vsamesh, or --vsamesh PATH).
Times: pymeshlab's for both directions of its v+e+f sampling, vsamesh's for the whole command
(reading both OFF files included).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def write_off(path, v, f):
    with open(path, "w") as fh:
        fh.write("OFF\n%d %d 0\n" % (len(v), len(f)))
        for x in v:
            fh.write("%r %r %r\n" % tuple(float(c) for c in x))
        for t in f:
            fh.write("3 %d %d %d\n" % tuple(int(i) for i in t))


def pymeshlab_hausdorff(pml, va, fa, vb, fb, samples):
    ms = pml.MeshSet()
    ms.add_mesh(pml.Mesh(va, fa))
    ms.add_mesh(pml.Mesh(vb, fb))
    t0 = time.perf_counter()
    h = max(
        ms.get_hausdorff_distance(sampledmesh=s, targetmesh=t, samplevert=True, sampleedge=True,
                                  sampleface=True, samplenum=samples,
                                  maxdist=pml.PercentageValue(100))["max"]
        for s, t in ((0, 1), (1, 0))
    )
    return h, time.perf_counter() - t0


def vsamesh_hausdorff(exe, a, b, extra):
    t0 = time.perf_counter()
    out = subprocess.run([exe, "eval", a, b, "--json", *extra], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)["hausdorff"], time.perf_counter() - t0


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("meshes", nargs="+")
    p.add_argument("--fractions", default="0.5,0.1,0.02",
                   help="decimation targets, fractions of the faces (default 0.5,0.1,0.02)")
    p.add_argument("--samples", type=int, default=1_000_000,
                   help="pymeshlab samples per kind (default 1000000)")
    p.add_argument("--vsamesh", default=str(REPO / "target" / "release" / "vsamesh"))
    args = p.parse_args()
    import pymeshlab as pml

    fractions = [float(x) for x in args.fractions.split(",")]
    print("| mesh | decimated to | faces | pymeshlab v+e+f 10^6 | time | vsamesh default | time "
          "| --samples 10^6 | --sampling faces |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as work:
        for src in args.meshes:
            name = Path(src).name.split(".")[0]
            ms = pml.MeshSet()
            ms.load_new_mesh(src)
            ms.meshing_remove_unreferenced_vertices()
            m = ms.current_mesh()
            va, fa = m.vertex_matrix().copy(), m.face_matrix().copy()
            a = os.path.join(work, name + "_a.off")
            write_off(a, va, fa)
            for frac in fractions:
                ms = pml.MeshSet()
                ms.add_mesh(pml.Mesh(va, fa))
                ms.meshing_decimation_quadric_edge_collapse(
                    targetfacenum=max(20, int(len(fa) * frac)))
                d = ms.current_mesh()
                vb, fb = d.vertex_matrix().copy(), d.face_matrix().copy()
                b = os.path.join(work, "%s_%g.off" % (name, frac))
                write_off(b, vb, fb)
                ref, t_ref = pymeshlab_hausdorff(pml, va, fa, vb, fb, args.samples)
                ours, t_ours = vsamesh_hausdorff(args.vsamesh, a, b, [])
                dense, _ = vsamesh_hausdorff(args.vsamesh, a, b, ["--samples", "1000000"])
                faces, _ = vsamesh_hausdorff(args.vsamesh, a, b, ["--sampling", "faces"])
                rel = lambda x: "%+.2f %%" % (100 * (x / ref - 1))  # noqa: E731
                print(f"| {name} | {100 * frac:g} % | {len(fb)} | {ref:.5e} | {t_ref:.1f} s "
                      f"| {rel(ours)} | {t_ours:.1f} s | {rel(dense)} | {rel(faces)} |",
                      flush=True)


if __name__ == "__main__":
    sys.exit(main())
