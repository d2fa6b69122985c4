"""three.js as a peer renderer: the same glTF files rendered by a renderer nobody here wrote.

``with ThreeJS() as peer: img = peer.render(Path("scenes/gltf/x.glb"), 256, 256)`` starts one
headless Chromium with WebGL 2 (SwiftShader through ANGLE, see :mod:`..core.browser`) and a
loopback HTTP server of its own, loads ``threejs_page/render.html`` once, and renders each file
with the npm package ``three`` (pinned in ``package.json``/``package-lock.json``, installed by
``npm ci`` into ``node_modules/``): the default scene through the first camera met in a
depth-first walk of its nodes, tone mapping off, sRGB output, no antialiasing. The result is the
canvas's H×W×4 uint8 sRGB pixels, top row first, as footprint's PNG.

Nothing is fetched from anywhere but the loopback server, which serves three prefixes only:
``/three/`` (``node_modules/three``), ``/page/`` (the page) and ``/content/N/`` (the folder of
the N-th file rendered, so a ``.gltf`` finds its external buffers and images). Every URL the page
requested is kept in :attr:`ThreeJS.requests`; every other host is unresolvable in this browser
(``--host-resolver-rules``), so a page that reached out would fail rather than fetch.
"""

from __future__ import annotations

import base64
import http.server
import json
import threading
from pathlib import Path
from urllib.parse import quote, unquote, urlparse

import numpy as np

from ..core.browser import Browser
from ..core.paths import REPO_ROOT

PAGE_DIR = Path(__file__).resolve().parent / "threejs_page"
NODE_MODULES = REPO_ROOT / "node_modules"
THREE_DIR = NODE_MODULES / "three"


class PeerUnavailable(RuntimeError):
    """three.js is not installed (``npm ci``), or no Chromium."""


def installed_version() -> str:
    """The version of ``three`` in ``node_modules`` (its package.json), or PeerUnavailable."""
    pkg = THREE_DIR / "package.json"
    if not pkg.is_file():
        raise PeerUnavailable(f"{pkg} is missing: run `npm ci` (bash scripts/dev.sh setup does)")
    return json.loads(pkg.read_text())["version"]


def pinned_version() -> str:
    """The version of ``three`` that ``package-lock.json`` pins."""
    lock = json.loads((REPO_ROOT / "package-lock.json").read_text())
    return lock["packages"]["node_modules/three"]["version"]


class _Handler(http.server.SimpleHTTPRequestHandler):
    """Files under the server's prefixes, nothing else (404)."""

    roots: dict[str, Path] = {}

    def translate_path(self, path: str) -> str:
        parts = unquote(urlparse(path).path).lstrip("/").split("/")
        for n in (2, 1):  # "content/N" before "three", "page"
            prefix = "/".join(parts[:n])
            if prefix in self.roots:
                base = self.roots[prefix].resolve()
                target = base.joinpath(*parts[n:]).resolve()
                if target == base or base in target.parents:
                    return str(target)
        return str(PAGE_DIR / "missing" / "missing")  # no such file: 404

    def log_message(self, *args) -> None:  # quiet
        pass


class ThreeJS:
    """One browser and one server for any number of renders (Chromium starts in about a second)."""

    def __init__(self, *, timeout: float = 60.0):
        installed = installed_version()
        if installed != pinned_version():
            raise PeerUnavailable(f"node_modules has three {installed}, package-lock.json pins {pinned_version()}: "
                                  "run `npm ci`")
        self.requests: list[str] = []
        roots = {"three": THREE_DIR, "page": PAGE_DIR}
        handler = type("Handler", (_Handler,), {"roots": roots})
        self._roots = roots
        self._server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)
        self._thread.start()
        self.origin = f"http://127.0.0.1:{self._server.server_address[1]}"
        try:
            self.browser = Browser(timeout=timeout, webgl=True,
                                   extra_flags=("--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
                                                "--force-device-scale-factor=1"))
        except Exception:
            self._server.shutdown()
            self._server.server_close()
            raise
        self._served = 0
        try:
            self.browser.call("Page.navigate", url=f"{self.origin}/page/render.html")
            self.browser.evaluate("new Promise((ok, bad) => { const t0 = Date.now(); (function wait() { "
                                  "if (window.peerReady) ok(true); else if (Date.now() - t0 > 30000) "
                                  "bad(new Error('the three.js page did not load')); else setTimeout(wait, 20); })(); })")
            self.info: dict = self.browser.evaluate("window.peerInfo")
        except Exception:
            self.close()
            raise
        self._collect_requests()

    def _collect_requests(self) -> None:
        self.requests += [e["params"]["request"]["url"] for e in self.browser.take_events()
                          if e["method"] == "Network.requestWillBeSent"]

    def render(self, path: Path, width: int, height: int, background=(0.0, 0.0, 0.0)) -> np.ndarray:
        """The file rendered at width×height over ``background`` (linear RGB): H×W×4 uint8 sRGB,
        top row first. A file three.js cannot load raises RuntimeError with its message."""
        path = Path(path).resolve()
        self._served += 1
        key = f"content/{self._served}"
        self._roots[key] = path.parent
        try:
            data = self.browser.evaluate(f"renderGltf({json.dumps(f'/{key}/{quote(path.name)}')}, {int(width)}, {int(height)}, "
                                         f"{json.dumps([float(c) for c in background[:3]])})")
        finally:
            del self._roots[key]
            self._collect_requests()
        px = np.frombuffer(base64.b64decode(data), np.uint8).reshape(height, width, 4)
        return np.ascontiguousarray(px[::-1])

    def foreign_requests(self) -> list[str]:
        """Every request the page made that did not go to this peer's own server (a ``blob:``
        URL of the page's origin and a ``data:`` URI are memory: GLTFLoader reads a GLB's
        embedded images and a .gltf's data-URI buffers so)."""
        return [u for u in self.requests if not u.startswith((self.origin + "/", f"blob:{self.origin}/", "data:"))]

    def close(self) -> None:
        self.browser.close()
        self._server.shutdown()
        self._server.server_close()

    def __enter__(self) -> "ThreeJS":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
