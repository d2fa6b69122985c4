"""A headless Chromium driven over the DevTools protocol through a pipe
(``--remote-debugging-pipe``: JSON messages, NUL-terminated, on file descriptors 3 and 4), so
no Python package and no browser download is needed, only Debian's ``chromium``.

``with Browser() as b: res = b.check(Path("site/index.html"))`` loads a page and reports its
images (with ``naturalWidth``), its links, the console errors and uncaught exceptions, and the
failed requests; ``b.screenshot(path)`` saves a PNG of the loaded page. The report's browser test
and the three.js peer (``py_harness/oracles/threejs.py``) drive it.

``Browser(webgl=True)`` gives pages WebGL 2 on SwiftShader, the software Vulkan device that
Chromium ships, through ANGLE (``--use-angle=swiftshader --enable-unsafe-swiftshader``): headless
Chromium falls back to it by itself without a GPU, but warns that the silent fallback is
deprecated, so the flags ask for it. Without ``webgl`` the GPU is off (``--disable-gpu``).
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path


def find_chromium() -> str | None:
    """$CHROMIUM, else ``chromium`` (Debian) or ``chromium-browser`` on PATH."""
    env = os.environ.get("CHROMIUM")
    if env:
        return env
    return shutil.which("chromium") or shutil.which("chromium-browser")


@dataclass
class PageCheck:
    url: str
    images: list[dict] = field(default_factory=list)  # src, naturalWidth, complete
    links: list[str] = field(default_factory=list)  # every <a href> as the page resolved it
    console_errors: list[str] = field(default_factory=list)
    failed_requests: list[str] = field(default_factory=list)

    @property
    def broken_images(self) -> list[str]:
        return [i["src"] for i in self.images if not i["naturalWidth"]]


class Browser:
    def __init__(self, binary: str | None = None, *, timeout: float = 60.0, width: int = 1280, height: int = 900,
                 webgl: bool = False, extra_flags: tuple[str, ...] = ()):
        self.binary = binary or find_chromium()
        if not self.binary:
            raise FileNotFoundError("no chromium: install Debian's `chromium` (bash scripts/dev.sh setup does)")
        self.timeout = timeout
        self._profile = tempfile.TemporaryDirectory(prefix="footprint-chromium-")
        to_child_r, self._to_child = os.pipe()  # we write commands, Chromium reads fd 3
        self._from_child, from_child_w = os.pipe()  # Chromium writes fd 4, we read
        # copies above 10, so that moving them onto 3 and 4 in the child cannot overwrite each other
        high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_child_r, from_child_w)]
        for fd in (to_child_r, from_child_w):
            os.close(fd)

        def fds():  # in the child, before exec; dup2 leaves 3 and 4 inheritable
            os.dup2(high[0], 3)
            os.dup2(high[1], 4)

        gpu = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"] if webgl else ["--disable-gpu"]
        cmd = [self.binary, "--headless=new", "--remote-debugging-pipe", "--no-sandbox", *gpu, *extra_flags,
               "--no-first-run", "--no-default-browser-check", "--disable-extensions", "--mute-audio",
               "--disable-background-networking", "--disable-sync", "--disable-component-update",
               f"--user-data-dir={self._profile.name}", f"--window-size={width},{height}", "about:blank"]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, preexec_fn=fds, close_fds=False)
        for fd in high:
            os.close(fd)
        self._stderr: list[str] = []
        threading.Thread(target=self._drain, daemon=True).start()
        self._buf = b""
        self._next = 0
        self._events: list[dict] = []
        self.session = None
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable")

    def _drain(self) -> None:
        for line in self.proc.stderr:
            self._stderr.append(line.decode(errors="replace").rstrip())

    # -- the protocol
    def _read_message(self, deadline: float) -> dict:
        while b"\0" not in self._buf:
            if time.monotonic() > deadline:
                raise TimeoutError("chromium did not answer; its stderr:\n" + "\n".join(self._stderr[-20:]))
            ready, _, _ = select.select([self._from_child], [], [], 0.5)
            if ready:
                chunk = os.read(self._from_child, 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium closed the pipe; its stderr:\n" + "\n".join(self._stderr[-20:]))
                self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method: str, **params) -> dict:
        self._next += 1
        mid = self._next
        msg = {"id": mid, "method": method, "params": params}
        if self.session is not None and not method.startswith("Target."):
            msg["sessionId"] = self.session
        os.write(self._to_child, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            m = self._read_message(deadline)
            if m.get("id") == mid:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            if "method" in m:
                self._events.append(m)

    def _wait_event(self, method: str) -> dict:
        deadline = time.monotonic() + self.timeout
        while True:
            for i, e in enumerate(self._events):
                if e["method"] == method:
                    return self._events.pop(i)
            self._events.append(self._read_message(deadline))

    def evaluate(self, expression: str):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def take_events(self) -> list[dict]:
        """The protocol events received so far (``Network.requestWillBeSent`` and the like), and
        forget them."""
        self.call("Runtime.evaluate", expression="0")  # what arrived meanwhile
        events, self._events = self._events, []
        return events

    # -- what the tests use
    def check(self, page: Path) -> PageCheck:
        """Load ``page`` (a file) and wait for it and its images; what the page did."""
        url = Path(page).resolve().as_uri()
        self._events.clear()
        self.call("Page.navigate", url=url)
        self._wait_event("Page.loadEventFired")
        # every <img> decoded (or failed): loading finished for each
        self.evaluate("Promise.all([...document.images].map(i => i.complete ? 0 : "
                      "new Promise(r => { i.onload = i.onerror = r; })))")
        res = PageCheck(url)
        res.images = self.evaluate("[...document.images].map(i => ({src: i.currentSrc || i.src, "
                                   "naturalWidth: i.naturalWidth, complete: i.complete}))")
        res.links = self.evaluate("[...document.querySelectorAll('a[href]')].map(a => a.href)")
        # drain what arrived meanwhile
        self.call("Runtime.evaluate", expression="0")
        for e in self._events:
            m, p = e["method"], e.get("params", {})
            if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                res.console_errors.append(" ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
            elif m == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                res.console_errors.append(d.get("exception", {}).get("description") or d.get("text", "exception"))
            elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                en = p["entry"]
                res.console_errors.append(f"{en.get('text')} {en.get('url', '')}".strip())
            elif m == "Network.loadingFailed":
                res.failed_requests.append(f"{p.get('errorText')} (request {p.get('requestId')})")
        self._events.clear()
        return res

    def screenshot(self, path: Path, *, full_page: bool = True) -> Path:
        params = {"format": "png"}
        if full_page:
            params["captureBeyondViewport"] = True
            m = self.call("Page.getLayoutMetrics")
            size = m.get("cssContentSize") or m.get("contentSize")
            params["clip"] = {"x": 0, "y": 0, "width": size["width"], "height": min(size["height"], 8000), "scale": 1}
        data = self.call("Page.captureScreenshot", **params)["data"]
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_bytes(base64.b64decode(data))
        return Path(path)

    def close(self) -> None:
        try:
            self.session = None
            self.call("Browser.close")
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        self._profile.cleanup()

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
