"""Timed renders: a scene through the in-process renderer or the service with N frames, its linear image, stats and median
frame times (GPU from timestamp queries where the adapter has them, else wall)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from .cluster import Task, TaskRenderer, repo_path
from .paths import REPO_ROOT
from .renderer import EXIT_INTERNAL, InProcessBackend, Renderer, RenderError, ServeBackend


@dataclass
class Timed:
    linear: np.ndarray  # H×W×4 float32
    stats: dict
    median_wall_ms: float | None
    median_gpu_ms: float | None
    png: Path | None = None

    @property
    def time_ms(self) -> float:
        return float(self.median_gpu_ms if self.median_gpu_ms is not None else self.median_wall_ms)


def render_timed(renderer: Renderer, scene: Mapping, *, base_dir: Path, workdir: Path, name: str,
                 frames: int = 1, keep_png: bool = True, image: bool = True) -> Timed:
    """Render ``scene`` through the service with ``frames`` frames; the linear image (unless
    ``image`` is false: a timing-only request), the stats and the median frame times. Raises
    :class:`~.renderer.RenderError` on a failed render. A :class:`~.cluster.TaskRenderer` renders it
    as one task of its cluster (``workdir`` inside its output folder)."""
    if isinstance(renderer, TaskRenderer):
        t = renderer.run(timed_task(scene, base_dir=base_dir, workdir=Path(workdir).resolve().relative_to(renderer.out.resolve()).as_posix(),
                                    name=name, frames=frames, keep_png=keep_png, image=image))
        if isinstance(t, RenderError):
            raise t
        return t
    workdir.mkdir(parents=True, exist_ok=True)
    # a fresh folder per render (in the Renderer's temporary folder): a scene file is never
    # rewritten in place while the service might read it
    path = renderer.scene_file(scene, base_dir=base_dir)
    png, npy, stj = workdir / f"{name}.png", workdir / f".{name}.npy", workdir / f".{name}.stats.json"
    backend = renderer.backend
    lin = None
    if isinstance(backend, InProcessBackend):
        res = backend.frame(path, linear=image, stats=True, frames=int(max(1, frames)))
        st, lin = res.stats, res.linear
        if image and keep_png:
            png.write_bytes(res.png())
    elif isinstance(backend, ServeBackend):
        req = {"scene": str(path), "frames": int(max(1, frames))}
        if image:
            req.update(linear=str(npy), stats=str(stj))
        if image and keep_png:
            req["output"] = str(png)
        ans = backend.request(req)
        if not ans.get("ok"):
            message = ans.get("message", "") or ans.get("error", "")
            raise RenderError(int(ans.get("exit_code", EXIT_INTERNAL)), [l for l in message.splitlines() if l.strip()],
                              [str(backend.binary), "serve", json.dumps(req)], message=message)
        st = ans["stats"]
    else:  # one process per render: no frame loop, the main pass's GPU time
        res = renderer.render(path, workdir=workdir, name=name)
        st = res.stats
        npy = res.linear_path
    if image and lin is None:
        lin = np.load(npy)
        npy.unlink(missing_ok=True)
    fr = st.get("frames") or {}
    gpu = fr.get("median_gpu_ms")
    wall = fr.get("median_wall_ms")
    if gpu is None and wall is None:
        passes = [p.get("gpu_time_ms") for p in st.get("passes", []) if p.get("gpu_time_ms") is not None]
        gpu = sum(passes) if passes else None
        wall = st.get("phases_ms", {}).get("render")
    return Timed(lin, st, wall, gpu, png if (keep_png and image) else None)


def render_task(ctx, *, scene: Mapping, base_dir: str, workdir: str, name: str, frames: int = 1,
                keep_png: bool = True, image: bool = True) -> Timed | RenderError:
    """:func:`render_timed` as a task of the cluster (:func:`timed_task` makes one): ``base_dir``
    relative to the repository (the worker's copy of it), ``workdir`` relative to the task's
    folder. A failed render is returned, not raised: the caller reports it as it would in one
    process."""
    try:
        return render_timed(ctx.renderer, ctx.local(scene), base_dir=REPO_ROOT / base_dir, workdir=ctx.out / workdir,
                            name=name, frames=frames, keep_png=keep_png, image=image)
    except RenderError as e:
        return e


def timed_task(scene: Mapping, *, base_dir: Path, workdir: str, name: str, frames: int = 1, keep_png: bool = True,
               image: bool = True, label: str = ""):
    """The task of one :func:`render_timed` (its value a :class:`Timed` or the :class:`RenderError`)."""
    return Task("py_harness.core.timing:render_task",
                {"scene": scene, "base_dir": repo_path(base_dir), "workdir": workdir, "name": name, "frames": frames,
                 "keep_png": keep_png, "image": image}, label=label or f"render {workdir}/{name}")


def add_timing_runs(rows: list[dict], timings: list, labels: list[str], pass_times=None) -> None:
    """Each timing pass's medians appended to its method's row (pass ``i`` timed method
    ``labels[i % len(labels)]``): ``median_gpu_ms_runs`` and ``median_wall_ms_runs``, and
    ``pass_gpu_ms_runs`` through ``pass_times(stats)`` when given. A method whose image failed
    has no row, and its timings are dropped; a pass that failed is kept as ``timing_errors``."""
    by_row = {r["label"]: r for r in rows}
    for i, t in enumerate(timings):
        r = by_row.get(labels[i % len(labels)])
        if r is None:
            continue
        if isinstance(t, RenderError):
            r.setdefault("timing_errors", []).append(t.message)
            continue
        r["median_gpu_ms_runs"].append(t.median_gpu_ms)
        r["median_wall_ms_runs"].append(t.median_wall_ms)
        if pass_times is not None:
            r["pass_gpu_ms_runs"].append(pass_times(t.stats))
