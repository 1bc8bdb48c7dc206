#!/usr/bin/env python3
"""Measures `vsamesh view` on a mesh in headless Chromium (the README's viewer figures):
time from starting `vsamesh view` to the first picture of the mesh and to the first picture in
region colours, orbit frame time (the camera turned and the frame drawn, the GPU waited for),
and click latency (a click with the insert tool to the frame showing the new colours).

    python3 scripts/measure_viewer.py /work/shared/meshes/stanford-dragon.ply [-k 200]

Needs the release binary, Debian's chromium and Playwright (as scripts/test.sh installs)."""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]

ap = argparse.ArgumentParser()
ap.add_argument("mesh")
ap.add_argument("-k", default="50")
ap.add_argument("--clicks", type=int, default=3)
ap.add_argument("--size", default="1280x800")
ap.add_argument("--screenshot", help="save a screenshot of the page (proxies shown) here")
a = ap.parse_args()
w, h = map(int, a.size.split("x"))

with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
    ctx = p.chromium.launch_persistent_context(profile, executable_path="/usr/bin/chromium",
                                               headless=True, args=ARGS,
                                               viewport={"width": w, "height": h})
    page = ctx.new_page()
    page.goto("about:blank")
    t0 = time.time()
    proc = subprocess.Popen([str(ROOT / "target/release/vsamesh"), "view", a.mesh, "-k", a.k,
                             "--no-browser", "--port", "0", "-q"], stdout=subprocess.PIPE, text=True)
    url = proc.stdout.readline().strip()
    t_url = time.time() - t0
    page.goto(url)
    page.wait_for_function("window.vsa && vsa.ready", timeout=600000, polling=20)
    t_picture = time.time() - t0
    page.wait_for_function("vsa.colored", timeout=600000, polling=20)
    t_colours = time.time() - t0
    page.wait_for_function("vsa.state && vsa.state.status === 'ready'", timeout=600000)
    if a.screenshot:
        page.check("#show-proxies")
        page.evaluate("document.querySelector('#run-n').blur()")
        page.wait_for_timeout(500)
        page.screenshot(path=a.screenshot)
    orbit = page.evaluate("vsa.benchOrbit(30)")
    page.check("input[name=tool][value=insert]")
    lat = []
    for i in range(a.clicks):
        n = page.evaluate("vsa.latencies.length")
        page.mouse.click(w * (0.3 + 0.1 * i) - 300 * 0.3, h * 0.5)
        try:
            page.wait_for_function(f"vsa.latencies.length > {n}", timeout=120000)
            lat.append(page.evaluate("vsa.latencies[vsa.latencies.length - 1]"))
        except Exception:
            pass
    ops = page.evaluate("vsa.state.last_op")
    faces = page.evaluate("vsa.state.faces")
    timing = page.evaluate("vsa.timing")
    proc.terminate()
    proc.wait()
    ctx.close()

print(json.dumps({
    "mesh": a.mesh, "faces": faces, "k": int(a.k),
    "url_printed_s": round(t_url, 2),
    "first_picture_s": round(t_picture, 2),
    "first_colours_s": round(t_colours, 2),
    "mesh_fetch_ms": round(timing["meshFetch"]),
    "orbit_frame_ms": {k: round(v, 1) for k, v in orbit.items()},
    "click_to_colours_ms": [round(x) for x in lat],
    "last_insert_engine_ms": round(1000 * ops["seconds"]) if ops else None,
}, indent=1))
