"""Charts (matplotlib, drawn off-screen): error against time with the Pareto front, and error
curves with the failure regions marked."""

from __future__ import annotations

import functools
import threading
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

FAMILY_COLOURS = {"hardware": "#1f77b4", "shader": "#d62728", "reference": "#2ca02c", "ground truth": "#000000"}


def figure_note(fig, note: str | None, width: int = 165) -> float:
    """Write ``note`` wrapped at the bottom of the figure; the fraction of the height it takes."""
    if not note:
        return 0.0
    import textwrap

    text = textwrap.fill(note, width)
    lines = text.count("\n") + 1
    fig.text(0.01, 0.01, text, fontsize=7, va="bottom")
    return min(0.3, 0.012 + 0.022 * lines)


_FIGURES = threading.RLock()


def draws(fn):
    """A function that draws with matplotlib, one such call at a time in a process: matplotlib is
    not thread-safe (pyplot's state and its text parser are shared), and the report on a cluster
    builds pages in threads of the driver (two figures drawn at once failed in its tick labels)."""

    @functools.wraps(fn)
    def drawing(*args, **kwargs):
        with _FIGURES:
            return fn(*args, **kwargs)

    return drawing


def pyplot():
    """matplotlib's pyplot on the Agg (file-only) backend (a function that uses it is :func:`draws`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both coordinates (both minimised), in
    order of increasing x. Ties in x keep the lower y."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best_y = [], float("inf")
    for i in order:
        x, y = points[i]
        if not (np.isfinite(x) and np.isfinite(y)):
            continue
        if y < best_y:
            front.append(i)
            best_y = y
    return front


def _label_points(ax, fig, items, *, xlog: bool) -> None:
    """Label each (x, y, text) point, moving a label down in steps while it would overlap one
    already placed (in display coordinates), so points at one place stay readable."""
    if xlog:
        ax.set_xscale("log")
    fig.canvas.draw()
    placed: list[tuple[float, float, float, float]] = []
    fs = 7.5
    for x, y, text in sorted(items, key=lambda t: (-t[1], t[0])):
        if not (np.isfinite(x) and np.isfinite(y)):
            continue
        px, py = ax.transData.transform((x, y))
        w, h = 0.62 * fs * len(text), 1.25 * fs
        dy = 4.0
        for _ in range(40):
            box = (px + 6, py + dy, px + 6 + w, py + dy + h)
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in placed):
                break
            dy -= h
        placed.append(box)
        ax.annotate(text, (x, y), xytext=(6, dy), textcoords="offset points", fontsize=fs,
                    arrowprops=dict(arrowstyle="-", lw=0.4, color="#888") if dy < -8 else None)


@draws
def error_vs_time(rows: Sequence[Mapping], path: Path, *, title: str, time_key: str = "time_ms",
                  time_label: str = "time per frame (ms, log scale)", err_key: str = "flip",
                  note: str | None = None, families: Mapping[str, str] | None = None) -> list[str]:
    """Scatter of ``err_key`` (y) against ``time_key`` (x, log) for rows with ``label`` and
    ``family`` (coloured by ``families``, default the filtering families); the Pareto front
    drawn as a step line and its points ringed. Returns the labels on the front."""
    plt = pyplot()
    pts = [(float(r[time_key]), float(r[err_key])) for r in rows]
    front = pareto_front(pts)
    fig, ax = plt.subplots(figsize=(9, 6), dpi=110)
    colours = families or FAMILY_COLOURS
    for fam in colours:
        sel = [i for i, r in enumerate(rows) if r.get("family") == fam]
        if sel:
            ax.scatter([pts[i][0] for i in sel], [pts[i][1] for i in sel], s=36, c=colours[fam],
                       label=fam, zorder=3)
    if front:
        fx = [pts[i][0] for i in front]
        fy = [pts[i][1] for i in front]
        ax.step(fx, fy, where="post", color="#ff7f0e", lw=1.5, zorder=2, label="Pareto front")
        ax.scatter(fx, fy, s=140, facecolors="none", edgecolors="#ff7f0e", lw=1.5, zorder=4)
    _label_points(ax, fig, [(pts[i][0], pts[i][1], r["label"]) for i, r in enumerate(rows)], xlog=True)
    ax.set_xscale("log")
    ax.set_xlabel(time_label)
    ax.set_ylabel(f"{err_key.upper() if err_key == 'flip' else err_key} against the ground truth (lower is better)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout(rect=(0, figure_note(fig, note), 1, 1))
    fig.savefig(path)
    plt.close(fig)
    return [rows[i]["label"] for i in front]


@draws
def error_curves(x: Sequence[float], curves: Mapping[str, Sequence[float]], path: Path, *, title: str,
                 xlabel: str, ylabel: str, threshold: float | None = None, fail: Mapping[str, Sequence[bool]] | None = None,
                 xlog: bool = False, ylog: bool = False, note: str | None = None, families: Mapping[str, str] | None = None) -> None:
    """One curve per method; points where ``fail[method]`` is true are marked with a red ×
    and shaded, and ``threshold`` (the stated failure level) is drawn as a dashed line."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 5.5), dpi=110)
    xs = np.asarray(x, float)
    cmap = plt.get_cmap("tab20")
    for k, (name, ys) in enumerate(curves.items()):
        ys = np.asarray(ys, float)
        style = "-" if (families or {}).get(name, "hardware") == "hardware" else "--"
        ax.plot(xs, ys, style, marker="o", ms=3, lw=1.2, color=cmap(k % 20), label=name)
        if fail and name in fail:
            f = np.asarray(fail[name], bool)
            if np.any(f):
                ax.scatter(xs[f], np.where(np.isfinite(ys[f]), ys[f], np.nanmax(ys[np.isfinite(ys)]) if np.any(np.isfinite(ys)) else 1),
                           marker="x", s=50, c="red", zorder=5)
    if fail:
        anyfail = np.zeros(len(xs), bool)
        for f in fail.values():
            anyfail |= np.asarray(f, bool)
        for i in np.nonzero(anyfail)[0]:
            lo = xs[i - 1] if i > 0 else xs[i]
            hi = xs[i + 1] if i + 1 < len(xs) else xs[i]
            if xlog:
                lo, hi = (np.sqrt(lo * xs[i]) if lo > 0 else xs[i]), np.sqrt(hi * xs[i])
            else:
                lo, hi = (lo + xs[i]) / 2, (hi + xs[i]) / 2
            ax.axvspan(lo, hi, color="red", alpha=0.07, lw=0)
    if threshold is not None:
        ax.axhline(threshold, color="red", ls=":", lw=1, label=f"failure threshold {threshold:g}")
    if xlog:
        ax.set_xscale("symlog" if np.any(xs <= 0) else "log")
    if ylog:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="best")
    fig.tight_layout(rect=(0, figure_note(fig, note), 1, 1))
    fig.savefig(path)
    plt.close(fig)
