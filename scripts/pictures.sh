#!/usr/bin/env bash
# Regenerates every picture of the README and bench/RESULTS.md with `vsamesh render` (and the
# viewer's screenshot in headless Chromium) into docs/pictures/. Meshes from data/, and the
# armadillo scan from /work/shared/meshes when present.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p vsamesh-cli
V=target/release/vsamesh
OUT=docs/pictures
S=360x270
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$OUT"

# fandisk with L2,1 and L2, k = 50 (the paper's Fig. 16), and the L2,1 output mesh
for m in l21 l2; do
  $V partition data/fandisk.obj -k 50 --metric $m -o "$tmp/fandisk-$m.ply" -q
  $V render "$tmp/fandisk-$m.ply" -o "$OUT/fandisk-$m.png" --view iso-back --size $S -q
done
$V approximate data/fandisk.obj -k 50 -o "$tmp/fandisk-out.ply" -q
$V render "$tmp/fandisk-out.ply" -o "$OUT/fandisk-l21-output.png" --view iso-back --size $S -q

# a scan: its partition and its output mesh
scan=/work/shared/meshes/armadillo.obj
[ -f "$scan" ] || scan=data/bunny-small.off
$V partition "$scan" -k 200 -o "$tmp/scan.ply" -q
$V render "$tmp/scan.ply" -o "$OUT/scan-partition.png" --view front --size $S -q
$V approximate "$scan" -k 200 -o "$tmp/scan-out.ply" -q
$V render "$tmp/scan-out.ply" -o "$OUT/scan-output.png" --view front --size $S -q

# painting (the paper's Fig. 9): weight 20 on the bunny's head (faces above y = 6.5), k = 30
python3 - data/bunny-small.off "$tmp/head.txt" <<'PY'
import sys
lines = [l.split() for l in open(sys.argv[1]) if l.strip() and not l.startswith('#')]
nv, nf = int(lines[1][0]), int(lines[1][1])
ys = [float(l[1]) for l in lines[2:2 + nv]]
with open(sys.argv[2], 'w') as out:
    for l in lines[2 + nv:2 + nv + nf]:
        idx = [int(i) for i in l[1:1 + int(l[0])]]
        out.write('20\n' if sum(ys[i] for i in idx) / len(idx) > 6.5 else '1\n')
PY
$V partition data/bunny-small.off -k 30 -o "$tmp/bunny.ply" -q
$V partition data/bunny-small.off -k 30 --weights "$tmp/head.txt" -o "$tmp/bunny-painted.ply" -q
$V render "$tmp/bunny.ply" -o "$OUT/bunny-unpainted.png" --view front --size 270x270 -q
$V render "$tmp/bunny-painted.ply" -o "$OUT/bunny-painted.png" --view front --size 270x270 -q

# the viewer itself
python="${VSAMESH_VENV:-target/python-venv}/bin/python"
"$python" scripts/measure_viewer.py data/fandisk.obj -k 50 --clicks 0 --size 960x560 \
  --screenshot "$OUT/viewer.png" > /dev/null
du -ch "$OUT"/*.png | tail -1
