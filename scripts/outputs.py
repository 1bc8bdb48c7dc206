#!/usr/bin/env python3
"""Fingerprints of `vsamesh approximate` outputs, to check that a change is pure refactoring
or pure speed: the output mesh, the labels file, the final error, history and k of every
configuration, hashed. Run it before and after a change and diff the two listings.

Usage: python3 scripts/outputs.py [--bin target/release/vsamesh] [--meshes DIR]
           [--mesh NAME ...] [--k 50 200 1000] [--metric l21 l2] [--threads N] > before.txt
Default configurations: fandisk, mech-holes-shark, armadillo, stanford-dragon × k ∈
{50, 200, 1000} × {l21, l2} (24 runs, about 3 minutes on 2 cores).
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FILES = {"fandisk": "fandisk.obj", "mech-holes-shark": "mech-holes-shark.off",
         "armadillo": "armadillo.obj", "stanford-dragon": "stanford-dragon.ply",
         "max-planck-decimated": "max-planck-decimated.obj", "homer": "homer.obj",
         "blade": "blade.off", "stanford-bunny": "stanford-bunny.obj"}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=str(REPO / "target/release/vsamesh"))
    ap.add_argument("--meshes", default=str(REPO.parent / "shared/meshes"))
    ap.add_argument("--mesh", nargs="*", default=["fandisk", "mech-holes-shark", "armadillo",
                                                  "stanford-dragon"])
    ap.add_argument("--k", nargs="*", type=int, default=[50, 200, 1000])
    ap.add_argument("--metric", nargs="*", default=["l21", "l2"])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--extra", default="", help="extra approximate arguments")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.mesh:
            path = Path(a.meshes) / FILES.get(name, name)
            for k in a.k:
                for metric in a.metric:
                    out, lab = Path(tmp) / "out.obj", Path(tmp) / "labels.txt"
                    cmd = [a.bin, "approximate", str(path), "-k", str(k), "--metric", metric,
                           "-o", str(out), "--labels", str(lab), "--json", "-q",
                           "--threads", str(a.threads), *a.extra.split()]
                    r = subprocess.run(cmd, capture_output=True, text=True)
                    if r.returncode != 0:
                        print(f"{name} k={k} {metric}: exit {r.returncode} "
                              f"{r.stderr.strip()[:200]}")
                        continue
                    j = json.loads(r.stdout)
                    h = hashlib.sha256()
                    h.update(out.read_bytes())
                    h.update(lab.read_bytes())
                    # the report's figures that the output depends on (keys added later to the
                    # report do not change the fingerprint)
                    h.update(json.dumps([j["error"], j["history"], j["proxies"]]).encode())
                    print(f"{name} k={k} {metric}: V={j['output']['vertices']} "
                          f"F={j['output']['faces']} {h.hexdigest()[:16]}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
