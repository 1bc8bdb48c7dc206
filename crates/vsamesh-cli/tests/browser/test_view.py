"""End-to-end tests of `vsamesh view` in headless Chromium: what a person sees and clicks."""

import http.client
import json
import socket
import struct
import subprocess
import urllib.error
import urllib.request
import zlib

import pytest

from conftest import BINARY


def decode_png(data):
    """RGB(A) 8-bit non-interlaced PNG -> (width, height, channels, rows of bytes)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, ctype, _, _, interlace = ihdr
    assert depth == 8 and ctype in (2, 6) and interlace == 0
    ch = 3 if ctype == 2 else 4
    raw, stride, rows, prev = zlib.decompress(idat), w * ch, [], bytearray(w * ch)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - ch] if i >= ch else 0
            b, c = prev[i], prev[i - ch] if i >= ch else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, ch, rows


def face_at_center(page):
    """A canvas point near the middle that shows a face, and the face."""
    return page.evaluate("""() => {
        const c = document.querySelector('#viewport canvas');
        const w = c.clientWidth, h = c.clientHeight;
        let best = null;
        for (let i = 1; i < 12; i++) for (let j = 1; j < 12; j++) {
            const x = Math.round(w * i / 12), y = Math.round(h * j / 12);
            const f = vsa.pickAt(x, y);
            const d = Math.hypot(x - w / 2, y - h / 2);
            if (f >= 0 && (!best || d < best.d)) best = { x, y, f, d };
        }
        return best;
    }""")


def choose_tool(page, name):
    page.check(f"input[name=tool][value={name}]")


def wait_version_after(page, version):
    page.wait_for_function(f"vsa.labelsVersion > {version}", timeout=30000)


def test_page_loads_and_the_mesh_appears_coloured_by_region(page):
    png = page.locator("#viewport canvas").screenshot()
    w, h, ch, rows = decode_png(png)
    lum, colours, n = [], set(), 0
    for row in rows[::4]:
        for x in range(0, w * ch, 4 * ch):
            r, g, b = row[x], row[x + 1], row[x + 2]
            lum.append(0.299 * r + 0.587 * g + 0.114 * b)
            if max(r, g, b) - min(r, g, b) > 40:  # saturated: a region colour, not grey
                colours.add((r >> 5, g >> 5, b >> 5))
                n += 1
    mean = sum(lum) / len(lum)
    variance = sum((v - mean) ** 2 for v in lum) / len(lum)
    assert variance > 50, f"screenshot looks blank (luminance variance {variance:.1f})"
    assert n > 0.05 * len(lum), "too few coloured pixels"
    assert len(colours) >= 5, f"only {len(colours)} distinct region colours"
    assert page.evaluate("vsa.state.k") == 20


def test_a_click_inserts_a_proxy_at_the_clicked_face(page):
    k = page.evaluate("vsa.state.k")
    version = page.evaluate("vsa.labelsVersion")
    spot = face_at_center(page)
    assert spot, "no face under the canvas"
    choose_tool(page, "insert")
    page.mouse.click(spot["x"], spot["y"])
    page.wait_for_function("vsa.lastPick && vsa.lastPick.result", timeout=30000)
    wait_version_after(page, version)
    pick = page.evaluate("vsa.lastPick")
    assert pick["face"] == spot["f"]
    assert page.evaluate("vsa.state.k") == k + 1
    # the clicked face's region is the new proxy
    assert pick["result"]["label"] == k
    assert page.evaluate(f"vsa.labels[{pick['face']}]") == k
    page.wait_for_function("vsa.latencies.length > 0", timeout=10000)


def test_a_click_deletes_a_region_by_merging_it(page, server):
    k = page.evaluate("vsa.state.k")
    version = page.evaluate("vsa.labelsVersion")
    spot = face_at_center(page)
    region = page.evaluate(f"vsa.labels[{spot['f']}]")
    choose_tool(page, "delete")
    page.mouse.click(spot["x"], spot["y"])
    page.wait_for_function("vsa.lastPick && vsa.lastPick.result", timeout=30000)
    wait_version_after(page, version)
    assert page.evaluate("vsa.state.k") == k - 1
    assert region in page.evaluate("vsa.lastPick.result.merged")
    assert server.get_json("/api/state")["k"] == k - 1


def test_split_and_teleport_buttons_and_split_tool(page):
    k = page.evaluate("vsa.state.k")
    version = page.evaluate("vsa.labelsVersion")
    spot = face_at_center(page)
    choose_tool(page, "split")
    page.mouse.click(spot["x"], spot["y"])
    wait_version_after(page, version)
    page.wait_for_function(f"vsa.state.k === {k + 1}", timeout=30000)
    page.click("#merge-best")
    page.wait_for_function(f"vsa.state.k === {k}", timeout=30000)
    page.click("#teleport")
    page.wait_for_function("vsa.state.last_op.op === 'teleport'", timeout=30000)
    assert page.evaluate("vsa.state.k") == k


def test_run_five_iterations_streams_and_never_ends_above_the_best_kept(page):
    before = page.evaluate("vsa.state.error")
    start = page.evaluate("vsa.log.length")
    page.fill("#run-n", "5")
    page.click("#run")
    page.wait_for_function(
        "vsa.lastResult && vsa.lastResult.iterations === 5 && vsa.state.last_op.op === 'run'",
        timeout=60000,
    )
    page.wait_for_timeout(200)
    log = page.evaluate(f"vsa.log.slice({start})")
    streamed = [e for e in log if e["run"]]
    # each iteration arrived as its own update (a slow page may merge some, never all: the
    # server publishes the latest state, so the last iteration's update can be superseded by
    # the run's end state, which lastResult reports as 5 iterations above)
    iterations = [e["run"]["iteration"] for e in streamed]
    assert len(set(iterations)) >= 2
    assert all(a <= b for a, b in zip(iterations, iterations[1:])), iterations
    assert iterations[-1] <= 5, iterations
    errors = [before] + [e["error"] for e in streamed]
    final = page.evaluate("vsa.state.error")
    assert final <= min(errors) * (1 + 1e-9), (final, errors)
    # the plotted "best kept" line never rises during the run
    tl = page.evaluate("vsa.state.timeline")
    run_points = [p for p in tl if p[1] == "iteration"][-5:]
    assert len(run_points) == 5, tl
    bests = [p[2] for p in run_points]
    assert all(b2 <= b1 for b1, b2 in zip(bests, bests[1:])), bests
    assert tl[-1][0] <= bests[-1] * (1 + 1e-9)


def test_a_brush_stroke_changes_weights(page, server):
    spot = face_at_center(page)
    page.uncheck("#brush-run")
    choose_tool(page, "paint")
    x, y = spot["x"], spot["y"]
    page.mouse.move(x - 20, y)
    page.mouse.down()
    for dx in range(-20, 21, 5):
        page.mouse.move(x + dx, y)
    page.mouse.up()
    page.wait_for_function("vsa.weights && vsa.state.painted", timeout=30000)
    assert page.evaluate("Math.max(...vsa.weights)") > 1.0
    req = urllib.request.urlopen(server.api("/api/weights"), timeout=30)
    raw = req.read()
    weights = struct.unpack(f"<{len(raw) // 4}f", raw)
    assert max(weights) > 1.0 and min(weights) == 1.0
    # the partition reacts once iterated with the weights; then the weights are cleared
    page.fill("#run-n", "3")
    page.click("#run")
    page.wait_for_function("vsa.lastResult && vsa.lastResult.iterations === 3", timeout=60000)
    page.click("#clear-weights")
    page.wait_for_function("!vsa.state.painted", timeout=30000)


def test_meshing_shows_valid_and_export_writes_a_file_vsamesh_info_reads(page, server):
    page.click("#mesh")
    page.wait_for_function("document.querySelector('#verdict').textContent.length > 0", timeout=60000)
    assert page.inner_text("#verdict") == "valid"
    page.wait_for_function("vsa.state.output && vsa.state.output.valid", timeout=30000)
    out = server.workdir / "exported output.obj"
    page.select_option("#export-what", "output")
    page.fill("#export-path", str(out))
    page.click("#export")
    page.wait_for_function("vsa.lastResult && vsa.lastResult.written", timeout=30000)
    assert out.exists()
    info = json.loads(subprocess.run([str(BINARY), "info", "--json", str(out)],
                                     capture_output=True, text=True, check=True).stdout)
    assert info["faces"] > 0 and info["after_repair"]["closed"]
    # an existing file is not replaced unless asked
    page.click("#export")
    page.wait_for_function("vsa.lastError && vsa.lastError.includes('exists')", timeout=30000)
    labels = server.workdir / "labels.txt"
    page.select_option("#export-what", "labels")
    page.fill("#export-path", str(labels))
    page.click("#export")
    page.wait_for_function(f"vsa.lastResult && vsa.lastResult.written === {json.dumps(str(labels))}",
                           timeout=30000)
    assert len(labels.read_text().split()) == page.evaluate("vsa.state.faces")


def test_downloads_from_the_browser(page):
    page.click("#mesh")
    page.wait_for_function("vsa.state.output && vsa.state.last_op.op === 'mesh'", timeout=60000)
    with page.expect_download() as d:
        page.click("#downloads a[data-format=obj][data-what=output]")
    path = d.value.path()
    text = open(path).read()
    assert text.count("\nf ") > 10 and d.value.suggested_filename == "output.obj"


def test_restart_with_new_k_metric_and_seeding(page):
    page.fill("#k", "12")
    page.select_option("#metric", "l2")
    page.select_option("#seeding", "random")
    page.click("#restart")
    page.wait_for_function("vsa.state.k === 12 && vsa.state.metric === 'l2' && vsa.state.status === 'ready'",
                           timeout=60000)
    assert page.evaluate("new Set(vsa.labels).size") == 12
    page.fill("#k", "20")
    page.select_option("#metric", "l21")
    page.select_option("#seeding", "hierarchical")
    page.click("#restart")
    page.wait_for_function("vsa.state.k === 20 && vsa.state.metric === 'l21' && vsa.state.status === 'ready'",
                           timeout=60000)


def test_the_server_keeps_working_after_a_tab_closes_and_another_connects(server, browser_context):
    for _ in range(2):
        pg = browser_context.new_page()
        pg.goto(server.url)
        pg.wait_for_function("window.vsa && vsa.colored && vsa.connected", timeout=30000)
        pg.close()
    pg = browser_context.new_page()
    pg.goto(server.url)
    pg.wait_for_function("window.vsa && vsa.colored && vsa.connected", timeout=30000)
    k = pg.evaluate("vsa.state.k")
    pg.click("#add-worst")
    pg.wait_for_function(f"vsa.state.k === {k + 1}", timeout=30000)
    pg.click("#merge-best")
    pg.wait_for_function(f"vsa.state.k === {k}", timeout=30000)
    pg.close()


def status_of(url, headers=None, method="GET", data=None):
    req = urllib.request.Request(url, headers=headers or {}, method=method, data=data)
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status
    except urllib.error.HTTPError as e:
        return e.code


def test_requests_without_the_token_are_refused(server):
    for path in ["/", "/api/state", "/api/mesh", "/api/labels", "/api/weights", "/ws"]:
        assert status_of(server.api(path, token=False)) == 403, path
        assert status_of(server.base + path + "?token=" + "0" * 32) == 403, path
    assert status_of(server.api("/api/op", token=False), {"content-type": "application/json"},
                     "POST", b'{"op":"step"}') == 403
    # the WebSocket handshake too
    host, port = server.base.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=10) as s:
        s.sendall(f"GET /ws HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                  "Connection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
                  "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n".encode())
        assert s.recv(64).startswith(b"HTTP/1.1 403")
    assert status_of(server.api("/api/state")) == 200


def test_a_bad_origin_or_host_is_refused(server, browser_context):
    assert status_of(server.api("/api/state"), {"Origin": "http://evil.example"}) == 403
    assert status_of(server.api("/api/op"), {"Origin": "http://evil.example",
                                             "content-type": "application/json"},
                     "POST", b'{"op":"step"}') == 403
    # DNS rebinding: a foreign name for our address
    host, port = server.base.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.request("GET", f"/api/state?token={server.token}", headers={"Host": f"evil.example:{port}"})
    assert conn.getresponse().status == 403
    # a page of another origin cannot call the API, even knowing the token
    pg = browser_context.new_page()
    pg.goto(f"http://localhost:{port}/static/style.css")
    status = pg.evaluate(f"""() => fetch({json.dumps(server.api('/api/op'))}, {{
        method: 'POST', headers: {{'content-type': 'application/json'}}, body: '{{"op":"step"}}'
    }}).then(r => r.status, e => 'blocked')""")
    assert status in (403, "blocked")
    pg.close()


def test_malformed_requests_get_a_4xx_and_the_server_survives(server):
    op = server.api("/api/op")
    js = {"content-type": "application/json"}
    cases = [
        (b"not json", js), (b'{"op":"nonsense"}', js), (b'{"op":"insert"}', js),
        (b'{"op":"insert","face":-1}', js), (b'{"op":"insert","face":1e99}', js),
        (b'{"op":"insert","face":99999999}', js), (b'{"op":"delete","region":4000000000}', js),
        (b'{"op":"run","iterations":0}', js), (b'{"op":"run","iterations":99999999}', js),
        (b'{"op":"paint","face":0,"radius":-1,"strength":1}', js),
        (b'{"op":"paint","face":0,"radius":0.1,"strength":1e300}', js),
        (b'{"op":"restart","metric":"l7"}', js), (b'{"op":"restart","k":0}', js),
        (b'{"op":"restart","k":99999999}', js),
        (b'{"op":"mesh","chord_threshold":-3}', js),
        (b'{"op":"export","path":"","what":"labels"}', js),
        (b'{"op":"export","path":"/nonexistent-dir/x.txt","what":"labels"}', js),
        (b'{"op":"export","path":"x.stl","what":"partition"}', js),
        (b'{"op":"step"}', {"content-type": "text/plain"}),
        (b"[" * 100000, js), (b"x" * (3 << 20), js),
    ]
    for body, headers in cases:
        code = status_of(op, headers, "POST", body)
        assert 400 <= code < 500, (body[:60], code)
    assert status_of(server.api("/api/download") + "&what=bogus") == 400
    assert status_of(server.api("/api/nothing")) == 404
    state = server.get_json("/api/state")
    assert state["k"] >= 1 and state["status"] == "ready"
    assert server.op({"op": "step"})["error"] > 0
