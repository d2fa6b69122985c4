"""What a page of the report is (:class:`PageSpec`: its title, text, scenes, chart and measure
function) and what its measurement writes to (:class:`Page`: files under ``<out>/<slug>/`` and
HTML blocks in order), with what every page's measurement shares: the run's
:class:`Context`, the headline rows and the runs shared between pages."""

from __future__ import annotations

import html
import math
import os
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np
from PIL import Image

from ..core import sheets
from ..core.cluster import TaskRenderer
from ..core.paths import SCENES_DIR
from ..core.renderer import Renderer
from ..core.scenes import list_scenes, scene_id


@dataclass(frozen=True)
class PageSpec:
    """One page of the report: one family of techniques.

    ``scenes``: folders of ``scenes/`` (or ``folder/glob`` for some of a folder's files) whose
    scenes are rendered through the service and shown (JSON, image, ground truth and error map
    where the NumPy model covers the scene).
    ``requires``: further folders of ``scenes/`` the page needs but renders itself.
    ``chart``: the ``python -m py_harness chart`` family it needs. ``measure``: calls the
    family's chart/sweep functions and adds their outputs to the page; without one the page
    runs ``chart <chart>`` itself and shows the outputs matching ``show``.
    ``baseline``: the method every other method's cost is relative to in the headline.
    ``splits``: its measure runs its charts' renders as tasks of the run's cluster
    (``ctx.executor``, :mod:`~py_harness.core.cluster`) where there is one: on a cluster the page
    is built in the driver, beside the other pages' tasks, and its renders share the workers."""

    slug: str
    title: str
    lecture: str
    text: str
    scenes: tuple[str, ...] = ()
    requires: tuple[str, ...] = ()
    chart: str | None = None
    measure: Callable[["Page"], None] | None = None
    show: tuple[str, ...] = ("*.png", "*.gif")
    baseline: str | None = None
    splits: bool = False


def missing(spec: PageSpec, chart_commands: Sequence[str]) -> list[str]:
    """What of the page's family does not exist in this checkout (empty: the page can be built)."""
    out = []
    for entry in spec.scenes + spec.requires:
        if not scene_files(entry):
            out.append(f"scenes/{entry}" + ("" if "*" in entry or entry.endswith(".json") else "/"))
    if spec.chart is not None and spec.chart not in chart_commands:
        out.append(f"`python -m py_harness chart {spec.chart}`")
    return out


def scene_files(entry: str) -> list[Path]:
    """The scenes a ``scenes`` entry names: a folder of ``scenes/`` (every scene under it) or
    ``folder/glob`` (the matching files of that folder)."""
    d = SCENES_DIR / entry
    if d.is_dir():
        return list_scenes(d)
    folder, _, pattern = entry.rpartition("/")
    return sorted(p for p in (SCENES_DIR / folder).glob(pattern) if p.suffix == ".json") if folder else []


# --------------------------------------------------------------------------- a run


@dataclass
class Context:
    """What the pages of one report share. ``renderer``: the one every render goes through, in
    one process; for the pages built in the driver of a cluster, a
    :class:`~..core.cluster.TaskRenderer` (each render a task of ``executor``,
    ``--workers``/``--ray``: their charts hand it their tasks in batches)."""

    out: Path
    quick: bool
    renderer: Renderer | TaskRenderer | None
    info: dict
    vocab: dict
    executor: object | None = None
    chart_runs: dict = field(default_factory=dict)  # chart name -> its output folder (run once)
    shared: dict = field(default_factory=dict)  # measure name -> (its result, its folder): run once for all pages

    @property
    def frames(self) -> int:
        """Frames per timed render (median)."""
        return 3 if self.quick else 10

    @property
    def max_side(self) -> int:
        """Scenes are scaled down to this many pixels on their longer side."""
        return 128 if self.quick else 512

    @property
    def gt_samples(self) -> int:
        """Samples per pixel side of the NumPy ground truth of a page's scenes."""
        return 8 if self.quick else 16


@dataclass
class HeadlineRow:
    page: str
    method: str
    error: float | None
    metric: str  # what `error` is, e.g. "FLIP vs NumPy ground truth"
    cost: float | None
    cost_unit: str
    baseline: str  # the family's baseline method
    note: str = ""
    relative: float | None = None  # cost / the baseline's cost, filled in by Page.finish
    group: str = ""  # a comparison of its own within the page (its own baseline); "" the page's
    slug: str = ""

    @property
    def family(self) -> str:
        return f"{self.page}: {self.group}" if self.group else self.page


def esc(s) -> str:
    return html.escape(str(s), quote=True)


class Page:
    """What a page's measurement writes to: files under ``<out>/<slug>/`` and HTML blocks in
    order. Every method takes paths inside the page's folder."""

    def __init__(self, spec: PageSpec, ctx: Context):
        self.spec = spec
        self.ctx = ctx
        self.dir = ctx.out / spec.slug
        self.dir.mkdir(parents=True, exist_ok=True)
        self.blocks: list[str] = []
        self.headline: list[HeadlineRow] = []
        self.baselines: dict[str, str] = {}  # group -> its baseline method
        self.errors: list[str] = []

    # -- paths
    @property
    def renderer(self) -> Renderer:
        return self.ctx.renderer

    @property
    def quick(self) -> bool:
        return self.ctx.quick

    def run_tasks(self, tasks: Sequence) -> list:
        """The values of ``tasks`` (:class:`~..core.cluster.Task`), their files placed under the run's
        folder: on the run's cluster (``ctx.executor``) or here, on the page's renderer."""
        from ..core import cluster

        if self.ctx.executor is not None:
            return cluster.run_placed(self.ctx.executor, list(tasks), self.ctx.out, desc=self.spec.slug)
        with cluster.LocalExecutor(self.renderer) as ex:
            return cluster.run_placed(ex, list(tasks), self.ctx.out, desc=self.spec.slug, store=False)

    def rel(self, p: Path) -> str:
        """A link to ``p`` from the page's HTML file (which sits beside the page's folder)."""
        return Path(os.path.relpath(Path(p).resolve(), self.ctx.out.resolve())).as_posix()

    # -- blocks
    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(f"<h{level}>{esc(text)}</h{level}>")

    def para(self, text: str, cls: str = "") -> None:
        c = f" class='{cls}'" if cls else ""
        self.blocks.append(f"<p{c}>{esc(text)}</p>")

    def note(self, text: str) -> None:
        self.para(text, "note")

    def figure(self, path: Path, caption: str, *, wide: bool = True, pixelated: bool = False) -> None:
        if not Path(path).is_file():  # a chart that was not drawn: say so instead of a broken image
            self.errors.append(f"{self.rel(path)} was not written")
            self.blocks.append(f"<div class='error'>{esc(self.rel(path))} was not written ({esc(caption)})</div>")
            return
        cls = "wide" if wide else ""
        px = " pixelated" if pixelated else ""
        self.blocks.append(f"<figure class='{cls}'><a href='{esc(self.rel(path))}'><img class='{px.strip()}' "
                           f"src='{esc(self.rel(path))}' alt='{esc(caption)}'></a>"
                           f"<figcaption>{esc(caption)}</figcaption></figure>")

    def gallery(self, items: Sequence[tuple[Path, str]], *, pixelated: bool = True,
                labels: Sequence[tuple[str, float, float]] = ()) -> None:
        """Images side by side (each at its own size up to a cell; nearest-neighbour when enlarged);
        ``labels`` as in :meth:`comparison`, over each image."""
        for p, c in items:
            if not Path(p).is_file():
                self.errors.append(f"{self.rel(p)} was not written")
        cells = [self._cell(p, c, pixelated, labels) for p, c in items if Path(p).is_file()]
        self.blocks.append("<div class='gallery'>" + "".join(cells) + "</div>")

    def comparison(self, reference: tuple[Path, str], methods: Sequence[tuple[Path, str, Path | None, str]], *,
                   pixelated: bool = False, labels: Sequence[tuple[str, float, float]] = ()) -> None:
        """Methods against a reference: ``reference`` (its image and caption), then per method
        its image, caption, error map (or None) and the map's caption. Without JavaScript the
        images stand side by side like :meth:`gallery`; ``report.js`` turns the block into one
        view that flips or wipes between a method and the reference (and shows the error map),
        by mouse or keyboard. ``labels``: the scene's panels (text, x and y as fractions of the
        image), drawn over every image of the block."""
        ref_path, ref_cap = reference
        if not Path(ref_path).is_file():
            self.errors.append(f"{self.rel(ref_path)} was not written")
            return
        cells = [self._cell(ref_path, ref_cap, pixelated, labels, role="reference")]
        for k, (p, cap, err, err_cap) in enumerate(methods):
            if not Path(p).is_file():
                self.errors.append(f"{self.rel(p)} was not written")
                continue
            cells.append(self._cell(p, cap, pixelated, labels, role="method", key=str(k)))
            if err is not None and Path(err).is_file():
                cells.append(self._cell(err, err_cap, pixelated, (), role="error", key=str(k)))
        self.blocks.append("<div class='gallery' data-compare>" + "".join(cells) + "</div>")

    def _cell(self, p: Path, caption: str, pixelated: bool, labels: Sequence[tuple[str, float, float]], *,
              role: str = "", key: str = "") -> str:
        """One figure: the image (a link to its file), the panels' labels over it, the caption."""
        attrs = (f" data-role='{role}'" if role else "") + (f" data-key='{key}'" if key else "")
        tags = "".join(f"<span class='panel-label' style='left:{100 * x:.1f}%;top:{100 * y:.1f}%'>{esc(t)}</span>"
                       for t, x, y in labels)
        return (f"<figure{attrs}><a class='shot' href='{esc(self.rel(p))}'><img class='{'pixelated' if pixelated else ''}' "
                f"src='{esc(self.rel(p))}' alt='{esc(caption)}'>{tags}</a><figcaption>{esc(caption)}</figcaption></figure>")

    def data(self, paths: Iterable[Path], label: str = "data behind the charts") -> None:
        links = [f"<a href='{esc(self.rel(p))}'>{esc(Path(p).name)}</a>" for p in paths if Path(p).is_file()]
        if links:
            self.blocks.append(f"<p class='data'>{esc(label)}: " + " · ".join(links) + "</p>")

    def table(self, header: Sequence[str], rows: Iterable[Sequence], *, caption: str = "") -> None:
        cap = f"<caption>{esc(caption)}</caption>" if caption else ""
        head = "".join(f"<th>{esc(h)}</th>" for h in header)
        body = "".join("<tr>" + "".join(f"<td>{esc(fmt(v))}</td>" for v in r) + "</tr>" for r in rows)
        self.blocks.append(f"<table>{cap}<tr>{head}</tr>{body}</table>")

    def scene_json(self, path: Path, text: str | None = None, *, title: str | None = None) -> None:
        """The scene file in a <pre> (select and copy it) with a link to a copy of the file."""
        text = Path(path).read_text(encoding="utf-8") if text is None else text
        copy = self.dir / "json" / (scene_id(path).replace("/", "_") + ".json")
        copy.parent.mkdir(parents=True, exist_ok=True)
        copy.write_text(text, encoding="utf-8")
        t = title or scene_id(path)
        self.blocks.append(f"<details class='json'><summary>scene JSON: {esc(t)} "
                           f"(<a href='{esc(self.rel(copy))}'>{esc(copy.name)}</a>)</summary>"
                           f"<pre>{esc(text)}</pre></details>")

    def gif(self, frames: Sequence[Path], path: Path, caption: str, *, ms: int = 700) -> None:
        """An animated GIF of ``frames`` (PNG files of one size, or padded to the first's)."""
        ims = []
        for f in frames:
            with Image.open(f) as im:
                ims.append(im.convert("RGB"))
        if not ims:
            return
        size = ims[0].size
        ims = [im if im.size == size else _pad(im, size) for im in ims]
        pal = [im.convert("P", palette=Image.Palette.ADAPTIVE, colors=255) for im in ims]
        pal[0].save(path, save_all=True, append_images=pal[1:], duration=ms, loop=0, optimize=False)
        self.figure(path, caption, pixelated=True)

    def magnifier(self, shots: Sequence[tuple[str, np.ndarray]], path: Path, *, err_maps: Sequence[np.ndarray] = (),
                  caption: str = "") -> None:
        """The same region of every image, enlarged by nearest neighbour: the window where the
        error maps are highest (else the image's centre)."""
        if not shots:
            return
        h, w = shots[0][1].shape[:2]
        size = max(8, min(48, min(h, w) // 4))
        if err_maps:
            r0, c0 = sheets.hardest_window(list(err_maps), size)
        else:
            r0, c0 = (h - size) // 2, (w - size) // 2
        sheets.side_by_side(list(shots), path, crop=(r0, c0, size), magnify=max(3, 192 // size))
        self.figure(path, caption or f"magnified {size}×{size}-pixel crop at ({c0}, {r0}), the same in every image "
                                     f"(nearest neighbour): where the error maps are highest", pixelated=True)

    def add_headline(self, method: str, error: float | None, metric: str, cost: float | None, cost_unit: str,
                     note: str = "", *, group: str = "", baseline: str | None = None) -> None:
        """One row of the index's table. ``group``: a comparison of its own on this page, whose
        costs are relative to ``baseline`` (given with any of its rows; default the spec's
        baseline for the page's own rows, else the group's first row)."""
        if baseline is not None:
            self.baselines[group] = baseline
        self.headline.append(HeadlineRow(self.spec.title, method, error, metric, cost, cost_unit,
                                         self.spec.baseline or "", note, group=group, slug=self.spec.slug))

    def error(self, what: str, exc: BaseException) -> None:
        tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        self.errors.append(f"{what}: {exc}")
        self.blocks.append(f"<div class='error'><b>{esc(what)} failed</b><pre>{esc(tb)}</pre></div>")

    def shared_run(self, key: str, fn: Callable[[Path], object]):
        """``fn(folder)`` run once per report, for every page that reads it (the multipass chart
        measures what three pages show): (its result, its folder ``<out>/shared/<key>``). A run that
        failed fails every page that needs it, with the same exception."""
        if key not in self.ctx.shared:
            folder = self.ctx.out / "shared" / key
            try:
                self.ctx.shared[key] = (fn(folder), folder)
            except Exception as e:
                self.ctx.shared[key] = e
        got = self.ctx.shared[key]
        if isinstance(got, Exception):
            raise got
        return got

    def finish(self) -> None:
        """Costs relative to each group's baseline (the first row of the group if none is named);
        a group's rows are kept together, in the order the groups first appear."""
        groups: dict[str, list[HeadlineRow]] = {}
        for r in self.headline:
            groups.setdefault(r.group, []).append(r)
        self.headline = [r for rows in groups.values() for r in rows]
        for g, rows in groups.items():
            base_name = self.baselines.get(g) or (self.spec.baseline if not g else None) or rows[0].method
            base = next((r for r in rows if r.method == base_name), None)
            for r in rows:
                r.baseline = base_name
                if base is not None and base.cost and r.cost is not None:
                    r.relative = r.cost / base.cost


def _pad(im: Image.Image, size: tuple[int, int]) -> Image.Image:
    out = Image.new("RGB", size, (28, 28, 28))
    out.paste(im.crop((0, 0, min(im.size[0], size[0]), min(im.size[1], size[1]))), (0, 0))
    return out


def fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else ""
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        a = abs(v)
        return f"{v:.4f}" if a < 1 else f"{v:.2f}" if a < 1000 else f"{v:.0f}"
    return str(v)
