"""Fixtures of the end-to-end tests of `vsamesh view`: the release binary serving a small mesh
on a free port, and Debian's Chromium driven by Playwright (never a browser Playwright
downloads itself)."""

import json
import os
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[4]
BINARY = Path(os.environ.get("VSAMESH_BIN", ROOT / "target" / "release" / "vsamesh"))
MESH = ROOT / "data" / "fandisk.obj"
CHROMIUM = os.environ.get("VSAMESH_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # WebGL without a GPU: SwiftShader, which recent Chromium only uses when asked
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
]


class Server:
    """A running `vsamesh view --no-browser`."""

    def __init__(self, url, proc, workdir):
        self.url = url
        self.base = url.split("/?")[0]
        self.token = url.split("token=")[1]
        self.proc = proc
        self.workdir = workdir

    def api(self, path, token=True):
        return f"{self.base}{path}" + (f"?token={self.token}" if token else "")

    def get_json(self, path):
        with urllib.request.urlopen(self.api(path), timeout=30) as r:
            return json.load(r)

    def op(self, body):
        req = urllib.request.Request(
            self.api("/api/op"),
            data=json.dumps(body).encode(),
            headers={"content-type": "application/json"},
            method="POST",
        )
        with urllib.request.urlopen(req, timeout=60) as r:
            return json.load(r)


@pytest.fixture(scope="session")
def server():
    if not BINARY.exists():
        pytest.fail(f"{BINARY} is missing: run `cargo build --release -p vsamesh-cli` first")
    workdir = Path(tempfile.mkdtemp(prefix="vsamesh-view-"))
    err = open(workdir / "stderr.txt", "w")
    proc = subprocess.Popen(
        [str(BINARY), "view", str(MESH), "--no-browser", "-k", "20", "--iterations", "3",
         "--port", "0", "--threads", "2"],
        stdout=subprocess.PIPE, stderr=err, text=True, cwd=workdir,
    )
    url = proc.stdout.readline().strip()
    if not url.startswith("http://127.0.0.1:"):
        proc.kill()
        pytest.fail(f"vsamesh view printed {url!r}; stderr: {(workdir / 'stderr.txt').read_text()}")
    s = Server(url, proc, workdir)
    deadline = time.time() + 60
    while s.get_json("/api/state").get("status") != "ready":
        if time.time() > deadline:
            pytest.fail("vsamesh view did not get ready in 60 s")
        time.sleep(0.1)
    yield s
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
    err.close()
    shutil.rmtree(workdir, ignore_errors=True)


@pytest.fixture(scope="session")
def browser_context():
    if not Path(CHROMIUM).exists():
        pytest.fail(
            f"Chromium is missing ({CHROMIUM}): the viewer's end-to-end tests need it "
            "(scripts/test.sh installs Debian's `chromium` with apt-get)"
        )
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("Playwright for Python is missing: pip install playwright")
    profile = tempfile.mkdtemp(prefix="vsamesh-chromium-")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
            viewport={"width": 1000, "height": 640},
        )
        yield ctx
        ctx.close()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture
def page(server, browser_context):
    """A fresh tab on the session, once the mesh is drawn in region colours."""
    pg = browser_context.new_page()
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(server.url)
    pg.wait_for_function("window.vsa && window.vsa.colored && window.vsa.connected", timeout=30000)
    pg.errors = errors
    yield pg
    assert not errors, errors
    pg.close()
