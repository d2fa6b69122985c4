"""The three.js peer's Python side (py_harness/oracles/threejs.py) without a browser: the version
checks, the loopback server's path rules (its prefixes, nothing outside them), what ``render``
asks the page for and how it turns the page's answer (base64 RGBA, bottom row first) into an
image, the requests it keeps and which of them are foreign, and that every way out closes the
browser and the server. A stand-in for Chromium answers the page's calls (and fetches what the
page would, from the real server); tests/gltf/test_threejs_peer.py renders with the real one.
Milliseconds each, so that mutation testing (docs/mutation-testing.md) can run them per mutant."""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import socket
import subprocess
import urllib.error
import urllib.request
from types import SimpleNamespace

import numpy as np
import pytest

from py_harness.oracles import threejs


@pytest.fixture
def versions(tmp_path, monkeypatch):
    """A repository of its own: node_modules/three at 1.2.3 and a lock that pins it."""
    three = tmp_path / "node_modules" / "three"
    (three / "build").mkdir(parents=True)
    (three / "build" / "three.module.js").write_text("export const REVISION = '1';")
    (three / "package.json").write_text(json.dumps({"name": "three", "version": "1.2.3"}))
    lock = {"packages": {"node_modules/three": {"version": "1.2.3"}, "node_modules/other": {"version": "9"}}}
    (tmp_path / "package-lock.json").write_text(json.dumps(lock))
    monkeypatch.setattr(threejs, "REPO_ROOT", tmp_path)
    monkeypatch.setattr(threejs, "THREE_DIR", three)
    return tmp_path


def test_installed_and_pinned_versions(versions):
    assert threejs.installed_version() == "1.2.3"
    assert threejs.pinned_version() == "1.2.3"
    (versions / "node_modules" / "three" / "package.json").unlink()
    with pytest.raises(threejs.PeerUnavailable, match=r"three/package.json is missing: run `npm ci`"):
        threejs.installed_version()


def test_translate_path_serves_its_prefixes_and_nothing_outside_them(tmp_path):
    outer, inner, other = tmp_path / "a", tmp_path / "a" / "b", tmp_path / "c"
    for d in (inner, other):
        d.mkdir(parents=True)
    h = SimpleNamespace(roots={"a": outer, "a/b": inner, "content/7": other})
    tp = lambda p: threejs._Handler.translate_path(h, p)  # noqa: E731
    missing = str(threejs.PAGE_DIR / "missing" / "missing")
    assert tp("/a/b/x.js") == str(inner / "x.js")  # the two-part prefix before the one-part one
    assert tp("/a/x.js?v=1#top") == str(outer / "x.js")  # query and fragment dropped
    assert tp("/content/7/a%20b.glb") == str(other / "a b.glb")  # unquoted
    assert tp("/content/7/sub/t.png") == str(other / "sub" / "t.png")
    assert tp("/a") == str(outer)  # the root itself
    assert tp("/content/7/../b/x") == missing  # out of its root
    assert tp("/a/../c/x") == missing
    assert tp("/content/8/x") == missing and tp("/content") == missing and tp("/") == missing
    assert tp("/etc/passwd") == missing and tp("/Xa/x.js") == missing


class FakeBrowser:
    """Chromium's part, as the peer uses it: navigation, evaluation, events, close."""

    instances: list["FakeBrowser"] = []
    fail_on: str | None = None  # "start", "navigate", "wait"

    def __init__(self, *, timeout, webgl, extra_flags):
        if FakeBrowser.fail_on == "start":
            raise FileNotFoundError("no chromium")
        self.args = dict(timeout=timeout, webgl=webgl, extra_flags=extra_flags)
        self.calls: list = []
        self.events: list[dict] = [{"method": "Network.requestWillBeSent", "params": {"request": {"url": "u0"}}},
                                   {"method": "Network.responseReceived", "params": {}}]
        self.closed = False
        self.origin = None
        self.fetched: list = []
        FakeBrowser.instances.append(self)

    def call(self, method, **params):
        self.calls.append((method, params))
        if method == "Page.navigate":
            self.origin = re.match(r"(http://127\.0\.0\.1:\d+)/", params["url"]).group(1)
            if FakeBrowser.fail_on == "navigate":
                raise RuntimeError("navigation failed")

    def evaluate(self, expression):
        self.calls.append(("evaluate", expression))
        if "window.peerReady" in expression:
            if FakeBrowser.fail_on == "wait":
                raise RuntimeError("the three.js page did not load")
            return True
        if expression == "window.peerInfo":
            return {"three": "170"}
        m = re.fullmatch(r"renderGltf\((\"[^\"]*\"), (\d+), (\d+), (\[.*\])\)", expression)
        assert m, expression
        url, w, h = json.loads(m.group(1)), int(m.group(2)), int(m.group(3))
        self.fetched.append((url, json.loads(m.group(4))))
        try:  # what the page's GLTFLoader would fetch
            body = urllib.request.urlopen(self.origin + url, timeout=5).read()
        except urllib.error.HTTPError as e:
            raise RuntimeError(f"GLTFLoader: {e.code}") from None
        self.events.append({"method": "Network.requestWillBeSent", "params": {"request": {"url": self.origin + url}}})
        assert body == b"glb"
        rows = np.repeat(np.arange(h, dtype=np.uint8)[:, None, None], w, 1)  # row k holds k: bottom row first
        px = np.concatenate([rows, np.repeat(np.arange(w, dtype=np.uint8)[None, :, None], h, 0),
                             np.full((h, w, 2), 255, np.uint8)], -1)
        return base64.b64encode(px.tobytes()).decode()

    def take_events(self):
        e, self.events = self.events, []
        return e

    def close(self):
        self.closed = True


@pytest.fixture
def fake_browser(monkeypatch, versions):
    FakeBrowser.instances, FakeBrowser.fail_on = [], None
    monkeypatch.setattr(threejs, "Browser", FakeBrowser)
    servers = []

    class Server(threejs.http.server.ThreadingHTTPServer):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            servers.append(self)

        def serve_forever(self, poll_interval=0.01):  # close() waits out one poll: 10 ms, not 0.5 s
            super().serve_forever(poll_interval)

    monkeypatch.setattr(threejs.http.server, "ThreadingHTTPServer", Server)
    return servers


def _closed(server) -> bool:
    s = socket.socket()
    try:
        return s.connect_ex(server.server_address) != 0
    finally:
        s.close()


def test_the_peer_starts_one_offline_browser_on_its_own_page(fake_browser):
    with threejs.ThreeJS() as default:
        assert FakeBrowser.instances[-1].args["timeout"] == 60.0
        with threejs.ThreeJS(timeout=7.5) as peer:  # two at once, each on a port of its own
            assert peer.origin != default.origin
    with threejs.ThreeJS(timeout=7.5) as peer:
        b = FakeBrowser.instances[-1]
        assert b.args["timeout"] == 7.5 and b.args["webgl"] is True
        assert b.args["extra_flags"] == ("--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
                                         "--force-device-scale-factor=1")
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+", peer.origin)
        assert peer.origin.endswith(f":{fake_browser[-1].server_address[1]}")
        assert b.calls[0] == ("Page.navigate", {"url": f"{peer.origin}/page/render.html"})
        assert "window.peerReady" in b.calls[1][1] and "30000" in b.calls[1][1]
        assert peer.info == {"three": "170"}
        assert peer.requests == ["u0"]  # only the requests, from the page's load
        # a peer that is never closed must not keep the interpreter alive at exit: its server's
        # thread serves forever, and the interpreter waits for every thread that is not a daemon
        assert peer._thread.daemon and peer._thread.is_alive()
        # the server serves three.js and the page, and 404 for anything else
        three = urllib.request.urlopen(f"{peer.origin}/three/build/three.module.js", timeout=5).read()
        assert three == b"export const REVISION = '1';"
        page = urllib.request.urlopen(f"{peer.origin}/page/render.html", timeout=5).read()
        assert page == (threejs.PAGE_DIR / "render.html").read_bytes()
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(f"{peer.origin}/three/../package-lock.json", timeout=5)
    assert b.closed and all(_closed(s) for s in fake_browser)  # __exit__ closes both


def test_render_asks_the_page_for_the_file_and_flips_its_rows(fake_browser, tmp_path):
    (tmp_path / "my scene.glb").write_bytes(b"glb")
    peer = threejs.ThreeJS()
    try:
        b = FakeBrowser.instances[-1]
        img = peer.render(tmp_path / "my scene.glb", 5, 3, background=(0.25, 1, 0.5, 0.9))
        assert img.shape == (3, 5, 4) and img.dtype == np.uint8 and img.flags.c_contiguous
        np.testing.assert_array_equal(img[:, 0, 0], [2, 1, 0])  # top row first
        np.testing.assert_array_equal(img[0, :, 1], range(5))
        assert b.fetched == [("/content/1/my%20scene.glb", [0.25, 1.0, 0.5])]
        img2 = peer.render(tmp_path / "my scene.glb", 2, 2)
        assert img2.shape == (2, 2, 4)
        assert b.fetched[1] == ("/content/2/my%20scene.glb", [0.0, 0.0, 0.0])  # a folder a file, black by default
        assert peer.requests == ["u0", f"{peer.origin}/content/1/my%20scene.glb", f"{peer.origin}/content/2/my%20scene.glb"]
        assert peer.foreign_requests() == ["u0"]
        # the file's folder is served only while it renders, also when the page fails
        (tmp_path / "x.glb").write_bytes(b"not glb")
        with pytest.raises(AssertionError):
            peer.render(tmp_path / "x.glb", 2, 2)
        with pytest.raises(RuntimeError, match="404"):
            peer.render(tmp_path / "absent.glb", 2, 2)
        assert set(peer._roots) == {"three", "page"}
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(f"{peer.origin}/content/1/my%20scene.glb", timeout=5)
        # a relative path is resolved: the page gets the file's name in its own folder
        (tmp_path / "sub").mkdir()
        (tmp_path / "sub" / "r.glb").write_bytes(b"glb")
        peer.render(tmp_path / "sub" / ".." / "sub" / "r.glb", 1, 1)
        assert b.fetched[-1][0] == "/content/5/r.glb"
    finally:
        peer.close()


def test_the_wait_for_the_page_resolves_once_the_page_is_ready(fake_browser):
    """The peer's wait for ``window.peerReady``, run by Node against a page that gets ready
    after 50 ms."""
    node = shutil.which("node")
    if not node:
        if os.environ.get("CI"):  # CI installs node (scripts/dev.sh setup)
            pytest.fail("no node")
        pytest.skip("no node")
    threejs.ThreeJS().close()
    wait = next(e for m, e in FakeBrowser.instances[-1].calls if m == "evaluate" and "peerReady" in e)
    script = ("globalThis.window = {}; setTimeout(() => { window.peerReady = true; }, 50);\n"
              f"Promise.resolve({wait}).then((v) => console.log(JSON.stringify(v)), (e) => console.log('failed: ' + e));")
    out = subprocess.run([node, "-e", script], capture_output=True, text=True, timeout=20)
    assert (out.stdout.strip(), out.stderr) == ("true", "")


def test_foreign_requests_are_those_off_the_peers_own_server():
    origin = "http://127.0.0.1:4000"
    peer = SimpleNamespace(origin=origin, requests=[
        f"{origin}/page/render.html", f"blob:{origin}/0f3a", "data:application/octet-stream;base64,AA",
        "http://127.0.0.1:4001/x", f"{origin}.evil/x", "https://cdn.example/three.js", "blob:http://other/1",
        origin])
    assert threejs.ThreeJS.foreign_requests(peer) == peer.requests[3:]


@pytest.mark.parametrize("fail_on", ["start", "navigate", "wait"])
def test_a_failed_start_closes_what_it_opened(fake_browser, fail_on):
    FakeBrowser.fail_on = fail_on
    with pytest.raises((FileNotFoundError, RuntimeError)):
        threejs.ThreeJS()
    assert len(fake_browser) == 1 and _closed(fake_browser[0])
    if fail_on != "start":
        assert FakeBrowser.instances[-1].closed


def test_a_version_mismatch_starts_nothing(fake_browser, versions):
    (versions / "node_modules" / "three" / "package.json").write_text(json.dumps({"version": "1.2.4"}))
    with pytest.raises(threejs.PeerUnavailable, match=r"node_modules has three 1\.2\.4, package-lock\.json pins 1\.2\.3: run `npm ci`"):
        threejs.ThreeJS()
    assert fake_browser == [] and FakeBrowser.instances == []
