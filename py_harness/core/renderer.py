"""Drive the renderer.

``Renderer.render(scene)`` renders a scene (a file or a dict) and returns the sRGB image, the
linear float image and the stats as arrays and a dict. The renderer is reached through a
*backend*: in this process through the Python binding (:class:`InProcessBackend`, the default
when ``import footprint`` works), through one long-lived ``footprint serve`` process
(:class:`ServeBackend`), or one ``footprint render`` process per call (:class:`OneShotBackend`);
``FOOTPRINT_BACKEND=inprocess|serve|oneshot`` chooses.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Protocol, Sequence

import numpy as np
import subprocess_tee
from PIL import Image

from .paths import DEFAULT_BINARY, REPO_ROOT, SCENES_DIR
from .scenes import absolutize_paths, dump_scene

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3

# `FILE: /json/pointer: message`, or `FILE: message` for the whole document (pointer "").
_PROBLEM_RE = re.compile(r"^(?P<file>.*?): (?:(?P<pointer>/[^:]*): )?(?P<message>.*)$")


@dataclass(frozen=True)
class Problem:
    """One line of a bad-input report."""

    file: str
    pointer: str
    message: str


def parse_problems(lines: Sequence[str]) -> list[Problem]:
    """The ``FILE: /pointer: message`` lines among ``lines``."""
    out = []
    for line in lines:
        m = _PROBLEM_RE.match(line)
        if m:
            out.append(Problem(m["file"], m["pointer"] or "", m["message"]))
    return out


class RenderError(RuntimeError):
    """The program, or the service's answer to a request, failed (exit code 2: bad input, 3:
    device or internal failure). ``message`` is what it said: its stderr lines, or the service's
    message."""

    def __init__(self, returncode: int, stderr_lines: list[str], cmd: Sequence[str], stdout: str = "",
                 message: str | None = None):
        self.returncode = returncode
        self.stderr_lines = stderr_lines
        self.stdout = stdout
        self.cmd = list(cmd)
        self.message = "\n".join(stderr_lines) if message is None else message
        kind = {EXIT_BAD_INPUT: "bad input", EXIT_INTERNAL: "device/internal failure"}.get(
            returncode, "failure"
        )
        shown = "\n  ".join(stderr_lines[-20:]) or "(no stderr)"
        super().__init__(f"footprint exited {returncode} ({kind}): {' '.join(map(str, cmd))}\n  {shown}")

    @property
    def problems(self) -> list[Problem]:
        return parse_problems(self.stderr_lines)

    def __reduce__(self):  # pickled with its fields (a task on a worker returns it to the driver)
        return (RenderError, (self.returncode, self.stderr_lines, self.cmd, self.stdout, self.message))


class RenderResult:
    """What one render produced: ``srgb`` (uint8 H×W×4, the PNG's pixels), ``linear`` (float32
    H×W×4, linear light, when asked for), ``stats`` (the stats JSON). ``png_path``,
    ``linear_path`` and ``stats_path`` are the files: the in-process renderer writes them into a
    ``workdir`` the caller names at once, and into its own scratch folder only when first asked for."""

    def __init__(self, png_path: Path, linear_path: Path | None, stats_path: Path | None, srgb: np.ndarray,
                 linear: np.ndarray | None, stats: dict, png_mode: str, wall_s: float, stdout: str = "",
                 stderr: str = "", *, unwritten: Mapping[str, bytes | Callable[[], bytes]] | None = None):
        self._png_path, self._linear_path, self._stats_path = png_path, linear_path, stats_path
        self.srgb = srgb
        self.linear = linear
        self.stats = stats
        self.png_mode = png_mode  # PIL mode of the PNG as written ("RGBA" by contract)
        self.wall_s = wall_s  # wall time of the call, process start included
        self.stdout = stdout
        self.stderr = stderr
        # The files not yet written, by attribute: their bytes, or how to make them.
        self._unwritten = dict(unwritten or {})

    def _file(self, which: str, path: Path | None) -> Path | None:
        make = self._unwritten.pop(which, None)
        if make is not None and path is not None:
            path.write_bytes(make() if callable(make) else make)
        return path

    def write_files(self) -> None:
        """Write every file not yet written."""
        self._file("png", self._png_path)
        self._file("linear", self._linear_path)
        self._file("stats", self._stats_path)

    @property
    def png_path(self) -> Path:
        return self._file("png", self._png_path)

    @property
    def linear_path(self) -> Path | None:
        return self._file("linear", self._linear_path)

    @property
    def stats_path(self) -> Path | None:
        return self._file("stats", self._stats_path)

    @property
    def height(self) -> int:
        return int(self.srgb.shape[0])

    @property
    def width(self) -> int:
        return int(self.srgb.shape[1])


@dataclass
class Outcome:
    """What a backend reports for one command."""

    returncode: int
    stdout: str
    stderr: str
    cmd: list[str] = field(default_factory=list)

    @property
    def stderr_lines(self) -> list[str]:
        return [l for l in self.stderr.splitlines() if l.strip()]


class Backend(Protocol):
    """How the harness reaches the program. ``render`` writes the named output files."""

    def render(
        self, scene_path: Path, png: Path, linear: Path | None, stats: Path | None, adapter: str | None
    ) -> Outcome: ...

    def close(self) -> None: ...


class OneShotBackend:
    """One ``footprint render`` process per call; output streamed through subprocess_tee."""

    def __init__(self, binary: Path, *, verbose: bool = False, env: Mapping[str, str] | None = None):
        self.binary = Path(binary)
        self.verbose = verbose
        self.env = dict(os.environ if env is None else env)

    def render(self, scene_path, png, linear, stats, adapter):
        cmd = [str(self.binary), "render", str(scene_path), "-o", str(png)]
        if linear is not None:
            cmd += ["--linear", str(linear)]
        if stats is not None:
            cmd += ["--stats", str(stats)]
        if adapter:
            cmd += ["--adapter", adapter]
        return self.run(cmd)

    def run(self, cmd: list[str]) -> Outcome:
        cp = subprocess_tee.run(cmd, tee=self.verbose, env=self.env, cwd=str(REPO_ROOT))
        return Outcome(cp.returncode, cp.stdout or "", cp.stderr or "", cmd)

    def close(self) -> None:
        pass


class ServeBackend:
    """One long-lived ``footprint serve`` process: one device, warm pipelines and caches, for
    every call. A request is one JSON line; the answer is one JSON line. If the process dies
    it is started again for the next call."""

    def __init__(self, binary: Path, *, verbose: bool = False, env: Mapping[str, str] | None = None):
        self.binary = Path(binary)
        self.verbose = verbose
        self.env = dict(os.environ if env is None else env)
        self._proc: subprocess.Popen | None = None
        self._adapter: str | None = None
        self._stderr: list[str] = []
        self._lock = threading.Lock()
        self._next_id = 0

    def _start(self, adapter: str | None) -> subprocess.Popen:
        if self._proc is not None and self._proc.poll() is None and adapter == self._adapter:
            return self._proc
        self._stop()
        cmd = [str(self.binary), "serve"] + (["--adapter", adapter] if adapter else [])
        self._proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            text=True, bufsize=1, cwd=str(REPO_ROOT), env=self.env,
        )
        self._adapter = adapter
        threading.Thread(target=self._drain, args=(self._proc,), daemon=True).start()
        return self._proc

    def _drain(self, proc: subprocess.Popen) -> None:
        for line in proc.stderr:  # the service's log: kept, and shown when verbose
            self._stderr.append(line.rstrip("\n"))
            if self.verbose:
                print(line, end="", file=sys.stderr)

    def request(self, req: dict, *, adapter: str | None = None) -> dict:
        """Send one request and return the service's answer (a dict with ``ok``)."""
        with self._lock:
            for attempt in (1, 2):
                proc = self._start(adapter)
                self._next_id += 1
                req = {"id": self._next_id, **req}
                try:
                    proc.stdin.write(json.dumps(req) + "\n")
                    proc.stdin.flush()
                    line = proc.stdout.readline()
                except (BrokenPipeError, OSError):
                    line = ""
                if line:
                    return json.loads(line)
                # The service ended (a crash, a lost device): once more on a fresh process.
                self._stop()
            tail = "\n".join(self._stderr[-10:])
            raise RuntimeError(f"footprint serve ended without answering:\n{tail}")

    def render(self, scene_path, png, linear, stats, adapter):
        req = {"scene": str(scene_path), "output": str(png)}
        if linear is not None:
            req["linear"] = str(linear)
        if stats is not None:
            req["stats"] = str(stats)
        answer = self.request(req, adapter=adapter)
        cmd = [str(self.binary), "serve", json.dumps(req)]
        if answer.get("ok"):
            return Outcome(EXIT_OK, "", "", cmd)
        return Outcome(int(answer.get("exit_code", EXIT_INTERNAL)), "", answer.get("message", ""), cmd)

    def _stop(self) -> None:
        proc, self._proc = self._proc, None
        if proc is None:
            return
        try:
            proc.stdin.close()
            proc.wait(timeout=10)
        except Exception:
            proc.kill()
            proc.wait()

    def close(self) -> None:
        with self._lock:
            self._stop()


class InProcessBackend:
    """The renderer in this process (``footprint.Renderer``, the Python binding): one device
    and the engine's caches per adapter, no process and no files between the harness and the
    frame. ``render`` writes the named files like the other backends; ``Renderer.render`` uses
    :meth:`frame` and writes files only when asked for them."""

    def __init__(self):
        import footprint

        self._footprint = footprint
        self._renderers: dict[str | None, footprint.Renderer] = {}
        self._lock = threading.Lock()

    def renderer(self, adapter: str | None = None):
        """The binding's Renderer for ``adapter``, made on first use."""
        with self._lock:
            if adapter not in self._renderers:
                self._renderers[adapter] = self._footprint.Renderer(adapter)
            return self._renderers[adapter]

    def frame(self, scene_path: Path, *, linear: bool, stats: bool, adapter: str | None = None, frames: int = 1):
        """Render the scene file; a :class:`RenderError` (exit code 2 or 3, the program's
        message lines) when it fails, as the program would."""
        fp = self._footprint
        cmd = ["footprint.Renderer().render", str(scene_path)]
        try:
            return self.renderer(adapter).render(scene_path, linear=linear, stats=stats, frames=frames)
        except fp.SceneError as e:
            lines = str(e).splitlines()
            raise RenderError(EXIT_BAD_INPUT, lines, cmd, message=str(e)) from e
        except (fp.GpuError, fp.InternalError) as e:
            message = f"error: {e}" if isinstance(e, fp.GpuError) else str(e)
            raise RenderError(EXIT_INTERNAL, message.splitlines(), cmd, message=message) from e

    def render(self, scene_path, png, linear, stats, adapter):
        cmd = ["footprint.Renderer().render", str(scene_path)]
        try:
            res = self.frame(scene_path, linear=linear is not None, stats=stats is not None, adapter=adapter)
        except RenderError as e:
            return Outcome(e.returncode, "", e.message, cmd)
        png.write_bytes(res.png())
        if linear is not None:
            linear.write_bytes(self.npy_bytes(res.linear))
        if stats is not None:
            stats.write_text(json.dumps(res.stats, indent=2), encoding="utf-8")
        return Outcome(EXIT_OK, "", "", cmd)

    def npy_bytes(self, linear: np.ndarray) -> bytes:
        """The .npy file the program writes for a linear image, byte for byte."""
        return self._footprint.npy_bytes(linear)

    def close(self) -> None:
        with self._lock:
            self._renderers.clear()


def default_backend(binary: Path | None = None, *, verbose: bool = False) -> Backend:
    """``FOOTPRINT_BACKEND``: ``inprocess`` (the default: the Python binding, when it is
    installed), ``serve`` (the service, when the program has one: it answers a trivial request)
    or ``oneshot`` (one process per render, the last resort of the other two). ``binary``:
    the program, found (and built if missing) only when a process backend is chosen."""
    choice = os.environ.get("FOOTPRINT_BACKEND", "inprocess")
    if choice == "inprocess":
        try:
            return InProcessBackend()
        except ImportError:
            choice = "serve"
    binary = binary or find_binary()
    if choice != "oneshot":
        serve = ServeBackend(binary, verbose=verbose)
        try:
            if serve.request({"command": "validate", "scene": {"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}}}).get("ok"):
                return serve
        except (OSError, RuntimeError, ValueError):
            pass
        serve.close()
    return OneShotBackend(binary, verbose=verbose)


_build_lock = threading.Lock()
_build_tried = False


def find_binary(*, build: bool = True, verbose: bool = True) -> Path:
    """$FOOTPRINT_BIN, else <repo>/target/release/footprint; builds it once if missing."""
    global _build_tried
    env = os.environ.get("FOOTPRINT_BIN")
    if env:
        p = Path(env)
        if not p.is_file():
            raise FileNotFoundError(f"FOOTPRINT_BIN={env} does not exist")
        return p
    p = DEFAULT_BINARY
    if p.is_file():
        return p
    with _build_lock:
        if not p.is_file() and build and not _build_tried:
            _build_tried = True
            cargo = shutil.which("cargo") or str(Path.home() / ".cargo" / "bin" / "cargo")
            subprocess_tee.run([cargo, "build", "--release"], tee=verbose, cwd=str(REPO_ROOT))
    if not p.is_file():
        raise FileNotFoundError(f"{p} is missing and `cargo build --release` did not make it")
    return p


class Renderer:
    """Renders scenes with the ``footprint`` program.

    ``with Renderer() as r: res = r.render("scenes/x/y.json")``. Outputs of calls without a
    ``workdir`` go to a temporary folder that lives as long as the Renderer.
    """

    def __init__(
        self,
        binary: Path | str | None = None,
        *,
        verbose: bool = False,
        build: bool = True,
        base_dir: Path | str = SCENES_DIR,
        backend: Backend | None = None,
    ):
        self._binary = Path(binary) if binary else None
        self._build = build
        self.verbose = verbose
        self.base_dir = Path(base_dir)
        self.backend: Backend = backend or default_backend(self._binary, verbose=verbose)
        self._tmp = tempfile.TemporaryDirectory(prefix="footprint-")
        self._count = 0
        self._lock = threading.Lock()

    @property
    def binary(self) -> Path:
        """The ``footprint`` program (found, and built if missing, on first use: the
        in-process backend needs it only for ``run_raw``, ``info`` and ``schema``)."""
        if self._binary is None:
            self._binary = find_binary(build=self._build, verbose=True)
        return self._binary

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        self.backend.close()
        self._tmp.cleanup()

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _fresh_dir(self, prefix: str) -> Path:
        with self._lock:
            self._count += 1
            n = self._count
        d = Path(self._tmp.name) / f"{n:05d}-{prefix}"
        d.mkdir(parents=True)
        return d

    # ------------------------------------------------------------------ scenes

    def scene_file(self, scene: Path | str | Mapping, *, base_dir: Path | str | None = None, workdir: Path | None = None) -> Path:
        """A scene file for ``scene``: the path itself, or a dict written to a file (relative
        texture/OBJ paths made absolute against ``base_dir``, default the scenes/ folder)."""
        if isinstance(scene, Mapping):
            d = workdir or self._fresh_dir("scene")
            d.mkdir(parents=True, exist_ok=True)
            fixed = absolutize_paths(scene, base_dir or self.base_dir)
            return dump_scene(fixed, Path(d) / "scene.json")
        return Path(scene) if str(scene) == "-" else Path(scene).resolve()

    # ------------------------------------------------------------------ commands

    def render(
        self,
        scene: Path | str | Mapping,
        *,
        adapter: str | None = None,
        workdir: Path | str | None = None,
        base_dir: Path | str | None = None,
        name: str | None = None,
        linear: bool = True,
        stats: bool = True,
    ) -> RenderResult:
        """Render ``scene`` (a path, or a scene dict); raise :class:`RenderError` on failure.

        Files go to ``workdir`` (made if needed) as ``NAME.png``, ``NAME.npy`` and
        ``NAME.stats.json``; ``NAME`` defaults to the scene file's stem (``scene`` for dicts).
        """
        if workdir is None:
            stem = name or (Path(scene).stem if not isinstance(scene, Mapping) else "scene")
            wd = self._fresh_dir(stem)
        else:
            wd = Path(workdir)
            wd.mkdir(parents=True, exist_ok=True)
        scene_path = self.scene_file(scene, base_dir=base_dir, workdir=self._fresh_dir("scene") if workdir else wd)
        stem = name or (scene_path.stem if not isinstance(scene, Mapping) else "scene")
        png = wd / f"{stem}.png"
        npy = wd / f"{stem}.npy" if linear else None
        stj = wd / f"{stem}.stats.json" if stats else None
        t0 = time.perf_counter()
        if isinstance(self.backend, InProcessBackend):
            res = self.backend.frame(scene_path, linear=linear, stats=stats, adapter=adapter)
            wall = time.perf_counter() - t0
            unwritten = {"png": res.png}
            if npy is not None:
                unwritten["linear"] = lambda: self.backend.npy_bytes(res.linear)
            if stj is not None:
                unwritten["stats"] = lambda: json.dumps(res.stats, indent=2).encode()
            result = RenderResult(png, npy, stj, res.srgb, res.linear, res.stats or {}, "RGBA", wall,
                                  unwritten=unwritten)
            if workdir is not None:
                # A caller that names the folder expects the files in it, as every backend writes
                # them; only renders into a scratch folder leave them unwritten until asked for.
                result.write_files()
            return result
        out = self.backend.render(scene_path, png, npy, stj, adapter)
        wall = time.perf_counter() - t0
        if out.returncode != 0:
            raise RenderError(out.returncode, out.stderr_lines, out.cmd, out.stdout)
        with Image.open(png) as im:
            mode = im.mode
            srgb = np.asarray(im if mode == "RGBA" else im.convert("RGBA")).copy()
        lin = np.load(npy) if npy is not None else None
        st = json.loads(stj.read_text(encoding="utf-8")) if stj is not None else {}
        return RenderResult(png, npy, stj, srgb, lin, st, mode, wall, out.stdout, out.stderr)

    def run_raw(
        self, args: Sequence[str | os.PathLike], *, input: str | bytes | None = None, timeout: float | None = 300
    ) -> subprocess.CompletedProcess:
        """Run ``footprint ARGS...`` and return the CompletedProcess (text mode, output
        captured), whatever its exit code. For tests of the command line itself."""
        cmd = [str(self.binary), *map(str, args)]
        return subprocess.run(
            cmd,
            input=input,
            capture_output=True,
            text=not isinstance(input, bytes),
            timeout=timeout,
            cwd=str(REPO_ROOT),
        )

    def validate(self, scene: Path | str | Mapping, *, base_dir: Path | str | None = None) -> subprocess.CompletedProcess:
        return self.run_raw(["validate", self.scene_file(scene, base_dir=base_dir)])

    def schema(self) -> dict:
        cp = self.run_raw(["schema"])
        if cp.returncode != 0:
            raise RenderError(cp.returncode, cp.stderr.splitlines(), cp.args, cp.stdout)
        return json.loads(cp.stdout)

    def info(self) -> dict:
        cp = self.run_raw(["info", "--json"])
        if cp.returncode != 0:
            raise RenderError(cp.returncode, cp.stderr.splitlines(), cp.args, cp.stdout)
        return json.loads(cp.stdout)


def shared_or_own(renderer: Renderer | None):
    """A context for ``with``: ``renderer`` left open after the block (its owner closes it), or
    a fresh Renderer closed after it. Lets a chart run on a caller's service (the report's)."""
    import contextlib

    return contextlib.nullcontext(renderer) if renderer is not None else Renderer()


def renderer_name(renderer: Renderer) -> str:
    """The adapter's name (for the notes under the charts)."""
    try:
        return renderer.info()["adapter"]["name"]
    except Exception:
        return "unknown adapter"
