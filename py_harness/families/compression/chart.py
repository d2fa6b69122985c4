"""``python -m py_harness chart compression``: BC1 encoders, quality against speed.

On real photos (scikit-image's astronaut, coffee, chelsea, rocket, brick, grass) every
encoder runs in the same process run: footprint's ``fast`` and ``hq`` (``footprint bc1
bench``, which times the encoder alone, without process start-up), etcpak's BC1, and
ISPC's BC1 (intel_tex_2, through the ``bc1-ispc`` program built beside ``footprint``), and
quicktex (a port of rgbcx) at levels 0, 5, 10 and 18. Quality is PSNR (RGB, peak 255)
against the photo of the specification's decode (``py_harness.families.compression.bc1.decode``) of each
encoder's blocks, and beside it of the GPU's own decode (``footprint bc1 decode --gpu``).

Speed is MPix/s of the best of several runs (at least 3, for at least ``--min-time``
seconds): on one thread from CPU time (which a machine shared with other work disturbs
least; the best and median wall times are in the CSV), and on all cores from wall time. footprint spreads block rows over threads; quicktex threads with OpenMP (set to one
thread for its one-thread figure); etcpak has no threads (and holds Python's lock), so its
all-cores figure encodes strips in a pool of processes, the transfer of the strips included.

Writes ``compression.png`` (PSNR against one-thread MPix/s, log scale, Pareto front marked,
every point labelled, all-cores speeds as hollow markers), ``compression.csv`` (one row per
encoder and photo), ``compression.json`` (the same with the summary and the machine), and
``compression_error_maps.png`` (|error| × 8 on a crop of one photo).

Six photos can flatter an encoder tuned on them, so each footprint mode is also set against
the rgbcx level it is claimed to match (fast against 0, hq against 18; ``--quick``: fast alone)
on every 256² tile of scikit-image's colour photos, PSNR only: the mean over the crops, the
share of crops won and the worst margin go into ``compression.json`` (``crop_set``).
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import statistics
import subprocess
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from PIL import Image

from ...core.charts import draws, pyplot
from . import bc1

PHOTOS = ["astronaut", "coffee", "chelsea", "rocket", "brick", "grass"]
QUICKTEX_LEVELS = [0, 5, 10, 18]
# Every colour photo scikit-image bundles (its other colour images are drawings or need a
# download), for the crop set: each mode against the rgbcx level it is claimed to match.
COLOUR_PHOTOS = ["astronaut", "chelsea", "coffee", "hubble_deep_field", "immunohistochemistry", "retina", "rocket"]
CROP = 256
CROP_PAIRS = [("fast", 0), ("hq", 18)]


@dataclass
class Row:
    """One encoder on one photo."""

    encoder: str
    photo: str
    width: int
    height: int
    psnr_spec_db: float
    psnr_gpu_db: float | None
    one_thread_cpu_mpix_s: float
    one_thread_wall_best_mpix_s: float
    one_thread_wall_median_mpix_s: float
    all_cores_wall_best_mpix_s: float
    all_cores_wall_median_mpix_s: float
    all_cores: str  # how: "threads", "OpenMP threads" or "processes"
    workers: int


@dataclass
class Summary:
    encoder: str
    mean_psnr_spec_db: float
    mean_psnr_gpu_db: float | None
    median_one_thread_cpu_mpix_s: float
    median_one_thread_wall_best_mpix_s: float
    median_all_cores_wall_best_mpix_s: float
    all_cores: str
    pareto: bool = field(default=False)


def load_photos(names: list[str]) -> dict[str, np.ndarray]:
    """RGBA uint8 photos from scikit-image's bundled data (grey ones as grey RGB)."""
    from skimage import data as skdata

    out = {}
    for n in names:
        img = getattr(skdata, n)()
        if img.ndim == 2:
            img = np.repeat(img[..., None], 3, -1)
        out[n] = np.ascontiguousarray(np.concatenate([img[..., :3], np.full(img.shape[:2] + (1,), 255, np.uint8)], -1))
    return out


def crop_set(names: list[str] = COLOUR_PHOTOS, size: int = CROP) -> dict[str, np.ndarray]:
    """Every whole size×size tile of the photos (row-major from the top left), RGBA, named
    ``photo@row,column``."""
    out = {}
    for n, img in load_photos(names).items():
        for r in range(0, img.shape[0] - size + 1, size):
            for c in range(0, img.shape[1] - size + 1, size):
                out[f"{n}@{r},{c}"] = np.ascontiguousarray(img[r : r + size, c : c + size])
    return out


@dataclass
class CropComparison:
    """One footprint mode against one rgbcx level on every crop of the crop set."""

    mode: str
    level: int
    crops: int
    mean_footprint_db: float
    mean_rgbcx_db: float
    share_won: float  # crops where footprint's PSNR ≥ rgbcx's
    worst_margin_db: float  # the least footprint − rgbcx
    worst_crop: str
    footprint_db: list[float]
    rgbcx_db: list[float]


def compare_on_crops(binary: Path, pairs: list[tuple[str, int]] = CROP_PAIRS,
                     crops: dict[str, np.ndarray] | None = None) -> list[CropComparison]:
    """PSNR of each (footprint mode, rgbcx level) pair on every crop (no timing)."""
    crops = crop_set() if crops is None else crops
    names = list(crops)
    out = []
    with tempfile.TemporaryDirectory(prefix="footprint-crops-") as tmp_name:
        pngs = []
        for k, (n, img) in enumerate(crops.items()):
            pngs.append(Path(tmp_name) / f"crop{k}.png")
            Image.fromarray(img, "RGBA").save(pngs[-1])
        for mode, level in pairs:
            ours = [r["psnr_db"] for r in bc1.bench(binary, pngs, mode, min_time=0.0, threads=1)["images"]]
            theirs = []
            for img in crops.values():
                h, w = img.shape[:2]
                theirs.append(bc1.psnr_rgb(img, bc1.decode(_quicktex(bc1.pad_to_blocks(img), level), w, h)))
            margin = np.array(ours) - np.array(theirs)
            worst = int(np.argmin(margin))
            out.append(CropComparison(mode, level, len(names), float(np.mean(ours)), float(np.mean(theirs)),
                                      float(np.mean(margin >= 0)), float(margin[worst]), names[worst], ours, theirs))
    return out


def timed(f: Callable[[], object], min_time: float) -> tuple[list[float], list[float]]:
    """Run f at least 3 times and for min_time seconds: sorted wall and process CPU times."""
    walls, cpus = [], []
    start = time.perf_counter()
    while len(walls) < 3 or time.perf_counter() - start < min_time:
        t, c = time.perf_counter(), time.process_time()
        f()
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return sorted(walls), sorted(cpus)


# --------------------------------------------------------------------------- peers


def _etcpak(rgba: np.ndarray) -> bytes:
    import etcpak

    return etcpak.compress_bc1(rgba.tobytes(), rgba.shape[1], rgba.shape[0])


_ENCODERS: dict[int, object] = {}


def _quicktex_encoder(level: int):
    """An encoder is made once per level and process: making one builds rgbcx's tables
    (10 ms), which is no part of encoding an image."""
    from quicktex.s3tc.bc1 import BC1Encoder

    return _ENCODERS.get(level) or _ENCODERS.setdefault(level, BC1Encoder(level))


def _quicktex(rgba: np.ndarray, level: int) -> bytes:
    from quicktex import RawTexture

    raw = RawTexture.frombytes(rgba.tobytes(), rgba.shape[1], rgba.shape[0])
    return _quicktex_encoder(level).encode(raw).tobytes()


def _strip_worker(args) -> bytes:
    """A process-pool task: one strip (whole block rows) with one peer."""
    name, level, strip = args
    return _etcpak(strip) if name == "etcpak" else _quicktex(strip, level)


def peer_encoder(name: str, level: int, padded: np.ndarray) -> Callable[[], bytes]:
    """The peer's encode call on the photo, with its input already in the peer's form (so
    that only the encoding is timed)."""
    h, w = padded.shape[:2]
    if name == "etcpak":
        import etcpak

        data = padded.tobytes()
        return lambda: etcpak.compress_bc1(data, w, h)
    from quicktex import RawTexture

    raw, encoder = RawTexture.frombytes(padded.tobytes(), w, h), _quicktex_encoder(level)
    return lambda: encoder.encode(raw).tobytes()


ISPC = "intel_tex_2 (ISPC)"


def measure_ispc(binary: Path, rgba: np.ndarray, min_time: float, tmp: Path) -> tuple[bytes, int, int, list[float]]:
    """ISPC's BC1 (Intel's ISPC Texture Compressor, the intel_tex_2 crate) through
    ``bc1-ispc``, the peer program built beside ``footprint`` (the renderer does not link it):
    the blocks of the photo padded to whole blocks, and the sorted wall times of its runs,
    timed inside the program. It has no threads."""
    padded = bc1.pad_to_blocks(rgba)
    ph, pw = padded.shape[:2]
    src, dst = tmp / "ispc.rgba", tmp / "ispc.bc1"
    src.write_bytes(padded.tobytes())
    cp = subprocess.run([str(binary.parent / "bc1-ispc"), str(pw), str(ph), str(src), str(dst), str(min_time)],
                        capture_output=True, text=True, check=True)
    return dst.read_bytes(), pw, ph, json.loads(cp.stdout)["walls_s"]


def openmp_threads(n: int) -> bool:
    """Set the OpenMP threads of quicktex's own libgomp (it encodes with OpenMP, on every core
    by default); False if its libgomp cannot be found."""
    import quicktex

    from ...core import openmp

    return openmp.set_threads(quicktex, n)


def measure_peer(name: str, level: int, rgba: np.ndarray, min_time: float, pool: ProcessPoolExecutor, workers: int):
    """The blocks a peer makes of a photo (padded to whole blocks by repeating the edge) and
    its speeds on one thread and on all cores. quicktex threads with OpenMP: one OpenMP thread,
    then one per core. etcpak has no threads: strips in a pool of processes, the transfer of
    the strips included."""
    padded = bc1.pad_to_blocks(rgba)
    encode = peer_encoder(name, level, padded)
    if name == "quicktex":
        assert openmp_threads(1), "quicktex's libgomp not found"
    blocks = encode()
    walls, cpus = timed(encode, min_time)
    if name == "quicktex":
        openmp_threads(workers)
        assert encode() == blocks, "quicktex encodes differently on several threads"
        all_walls, _ = timed(encode, min_time)
        return blocks, padded.shape[1], padded.shape[0], walls, cpus, all_walls, "OpenMP threads"
    rows = padded.shape[0] // 4
    cuts = np.linspace(0, rows, workers + 1).round().astype(int) * 4
    strips = [(name, level, np.ascontiguousarray(padded[a:b])) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
    joined = b"".join(pool.map(_strip_worker, strips))
    assert joined == blocks, f"{name}: strips encode differently from the whole image"
    all_walls, _ = timed(lambda: list(pool.map(_strip_worker, strips)), min_time)
    return blocks, padded.shape[1], padded.shape[0], walls, cpus, all_walls, "processes"


# --------------------------------------------------------------------------- the GPU's decode


def gpu_psnr(binary: Path, blocks: bytes, w: int, h: int, original: np.ndarray, tmp: Path) -> float | None:
    """PSNR of the GPU's own decode (``footprint bc1 decode --gpu``) of a w×h level, cropped
    to the photo; None when no GPU decode could be made."""
    dds = bc1.write_dds(tmp / "gpu.dds", w, h, [blocks])
    png = tmp / "gpu.png"
    cp = subprocess.run([str(binary), "bc1", "decode", "--gpu", str(dds), "-o", str(png)], capture_output=True, text=True)
    if cp.returncode != 0:
        return None
    with Image.open(png) as im:
        dec = np.asarray(im.convert("RGBA"))
    oh, ow = original.shape[:2]
    return bc1.psnr_rgb(original, dec[:oh, :ow])


# --------------------------------------------------------------------------- the chart


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats in both speed (x) and quality (y)."""
    front = []
    for i, (x, y) in enumerate(points):
        if not any((x2 >= x and y2 >= y) and (x2 > x or y2 > y) for j, (x2, y2) in enumerate(points) if j != i):
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


@draws
def draw_chart(summaries: list[Summary], path: Path, title: str) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 6.2), dpi=120)
    colours = {"footprint": "#d1495b", "etcpak": "#00798c", "intel_tex_2": "#30638e", "rgbcx": "#edae49"}
    front = [s for s in summaries if s.pareto]
    front.sort(key=lambda s: s.median_one_thread_cpu_mpix_s)
    if front:
        xs = [s.median_one_thread_cpu_mpix_s for s in front]
        ys = [s.mean_psnr_spec_db for s in front]
        ax.step(xs, ys, where="post", color="#888888", linestyle="--", linewidth=1, zorder=1, label="Pareto front (one thread)")
    for s in summaries:
        family = next((k for k in colours if s.encoder.startswith(k)), "rgbcx")
        c = colours[family]
        x, y = s.median_one_thread_cpu_mpix_s, s.mean_psnr_spec_db
        ax.scatter([x], [y], s=70 if s.pareto else 45, color=c, edgecolor="black" if s.pareto else c, zorder=3)
        # Labels of the front above their points, the others below, so neighbours do not collide.
        ax.annotate(f"{s.encoder}\n{y:.2f} dB, {x:.3g} MPix/s", (x, y), textcoords="offset points",
                    xytext=(6, 6) if s.pareto else (6, -24), fontsize=8)
        xa = s.median_all_cores_wall_best_mpix_s
        ax.scatter([xa], [y], s=45, facecolor="none", edgecolor=c, zorder=2)
        ax.plot([x, xa], [y, y], color=c, linewidth=0.8, alpha=0.6, zorder=1)
    ax.scatter([], [], s=45, color="grey", label="one thread (CPU time)")
    ax.scatter([], [], s=45, facecolor="none", edgecolor="grey", label="all cores (wall time; footprint: threads, quicktex: OpenMP, etcpak: processes; ISPC: one thread)")
    ax.set_xscale("log")
    ax.margins(x=0.12, y=0.12)
    ax.set_xlabel("encode speed, MPix/s (median over the photos; log scale)")
    ax.set_ylabel("PSNR, dB (mean over the photos; the specification's decode)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


@draws
def draw_error_maps(original: np.ndarray, decodes: dict[str, np.ndarray], path: Path, crop=(slice(40, 168), slice(176, 304))) -> None:
    """The photo's crop and, per encoder, |decoded − original| (RGB mean) × 8 with its PSNR."""
    plt = pyplot()
    n = len(decodes) + 1
    cols = 4
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3 * cols, 3.2 * rows), dpi=110)
    axes = np.atleast_1d(axes).ravel()
    axes[0].imshow(original[crop][..., :3])
    axes[0].set_title("original (crop)", fontsize=9)
    for ax, (label, dec) in zip(axes[1:], decodes.items()):
        err = np.abs(dec[crop][..., :3].astype(int) - original[crop][..., :3].astype(int)).mean(-1)
        ax.imshow(np.clip(err * 8, 0, 255), cmap="magma", vmin=0, vmax=255)
        ax.set_title(f"{label}: {bc1.psnr_rgb(original, dec):.2f} dB", fontsize=9)
    for ax in axes:
        ax.axis("off")
    fig.suptitle("|error| × 8 (whole-photo PSNR in the titles)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# --------------------------------------------------------------------------- the run


def encoder_names(levels: list[int] = QUICKTEX_LEVELS) -> list[str]:
    """The chart's encoders in its order."""
    return ["footprint fast", "footprint hq", "etcpak", ISPC] + [f"rgbcx {l} (quicktex)" for l in levels]


def encoder_task(ctx, *, encoder: str, photo: str, min_time: float, gpu: bool, keep_decode: bool) -> tuple[Row, np.ndarray | None]:
    """One encoder on one photo as a task: its row (quality, speeds) and, with ``keep_decode``, its
    decoded photo (for the error maps). The footprint encoders and ISPC run as programs beside the
    renderer's binary (the worker's); etcpak's all-cores figure encodes strips in a pool of
    processes made for this task."""
    binary = ctx.renderer.binary
    img = load_photos([photo])[photo]
    workers = os.cpu_count() or 1
    h, w = img.shape[:2]
    with tempfile.TemporaryDirectory(prefix="footprint-chart-") as tmp_name:
        tmp = Path(tmp_name)
        if encoder.startswith("footprint"):
            mode = encoder.split()[1]
            png = tmp / f"{photo}.png"
            Image.fromarray(img, "RGBA").save(png)
            r, = bc1.bench(binary, [png], mode, min_time=min_time, dds_dir=tmp)["images"]
            t = bc1.read_dds(Path(r["dds"]))
            dec = bc1.decode(t.levels[0], t.width, t.height)
            psnr = bc1.psnr_rgb(img, dec)
            assert abs(psnr - r["psnr_db"]) < 1e-6, (encoder, photo, psnr, r["psnr_db"])
            one, allc = r["one_thread"], r["all_threads"]
            row = Row(encoder, photo, t.width, t.height, psnr, gpu_psnr(binary, t.levels[0], t.width, t.height, img, tmp) if gpu else None,
                      one.get("cpu_best_mpix_per_s", one["best_mpix_per_s"]), one["best_mpix_per_s"], one["mpix_per_s"],
                      allc["best_mpix_per_s"], allc["mpix_per_s"], "threads", allc["threads"])
        elif encoder == ISPC:
            blocks, pw, ph, walls = measure_ispc(binary, img, min_time, tmp)
            dec = bc1.decode(blocks, pw, ph)[:h, :w]
            mpix = w * h / 1e6
            one_best, one_median = mpix / walls[0], mpix / statistics.median(walls)
            # One thread of wall time stands for CPU time too; no threads, so no all-cores run.
            row = Row(encoder, photo, w, h, bc1.psnr_rgb(img, dec), gpu_psnr(binary, blocks, pw, ph, img, tmp) if gpu else None,
                      one_best, one_best, one_median, one_best, one_median, "one thread (no threads)", 1)
        else:
            name, level = ("etcpak", 0) if encoder == "etcpak" else ("quicktex", int(encoder.split()[1]))
            with ProcessPoolExecutor(workers) if name == "etcpak" else contextlib.nullcontext() as pool:
                blocks, pw, ph, walls, cpus, all_walls, how = measure_peer(name, level, img, min_time, pool, workers)
            dec = bc1.decode(blocks, pw, ph)[:h, :w]
            mpix = w * h / 1e6
            row = Row(encoder, photo, w, h, bc1.psnr_rgb(img, dec), gpu_psnr(binary, blocks, pw, ph, img, tmp) if gpu else None,
                      mpix / cpus[0], mpix / walls[0], mpix / statistics.median(walls),
                      mpix / all_walls[0], mpix / statistics.median(all_walls), how, workers)
    return row, (dec if keep_decode else None)


def crops_task(ctx, *, mode: str, level: int) -> CropComparison:
    """One (footprint mode, rgbcx level) pair on every crop of the crop set, as a task."""
    got, = compare_on_crops(ctx.renderer.binary, [(mode, level)])
    return got


def run(out: Path, names: list[str] = PHOTOS, min_time: float = 0.3, levels: list[int] = QUICKTEX_LEVELS,
        gpu: bool = True, maps_photo: str | None = "astronaut", crop_pairs: list[tuple[str, int]] = CROP_PAIRS,
        executor=None, renderer=None) -> tuple[list[Summary], list[CropComparison]]:
    """The chart; each encoder on each photo, and each pair on the crop set, one task: on
    ``executor``'s workers if given, else in this process (``renderer``: whose binary runs the
    programs). The crop pairs go first: each is longer than any encoder on one photo."""
    from ...core import cluster

    out.mkdir(parents=True, exist_ok=True)
    if maps_photo not in names:
        maps_photo = names[0]
    workers = os.cpu_count() or 1
    load_before = os.getloadavg()
    encoders = encoder_names(levels)
    runs = [(enc, n) for enc in encoders for n in names]
    tasks = [cluster.Task("py_harness.families.compression.chart:crops_task", {"mode": mode, "level": level},
                          label=f"compression crop set {mode} vs rgbcx {level}") for mode, level in crop_pairs]
    tasks += [cluster.Task("py_harness.families.compression.chart:encoder_task",
                           {"encoder": enc, "photo": n, "min_time": min_time, "gpu": gpu, "keep_decode": n == maps_photo},
                           label=f"compression {enc} {n}") for enc, n in runs]
    with cluster.given_or_local(executor, renderer) as ex:
        values = cluster.run_placed(ex, tasks, out, desc="compression chart", store=executor is not None)
    crops, got = values[:len(crop_pairs)], values[len(crop_pairs):]
    rows: list[Row] = [row for row, _ in got]
    decodes_for_maps = {enc: dec for (enc, _), (_, dec) in zip(runs, got) if dec is not None}

    summaries = []
    for enc in encoders:
        rs = [r for r in rows if r.encoder == enc]
        gpus = [r.psnr_gpu_db for r in rs if r.psnr_gpu_db is not None]
        summaries.append(Summary(
            enc,
            float(np.mean([r.psnr_spec_db for r in rs])),
            float(np.mean(gpus)) if len(gpus) == len(rs) else None,
            float(np.median([r.one_thread_cpu_mpix_s for r in rs])),
            float(np.median([r.one_thread_wall_best_mpix_s for r in rs])),
            float(np.median([r.all_cores_wall_best_mpix_s for r in rs])),
            rs[0].all_cores,
        ))
    for i in pareto_front([(s.median_one_thread_cpu_mpix_s, s.mean_psnr_spec_db) for s in summaries]):
        summaries[i].pareto = True

    with open(out / "compression.csv", "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(asdict(rows[0]).keys()))
        wr.writeheader()
        for r in rows:
            wr.writerow(asdict(r))
    machine = {"cpus": workers, "load_average_before": load_before, "load_average_after": os.getloadavg()}
    (out / "compression.json").write_text(json.dumps(
        {"photos": names, "machine": machine, "summary": [asdict(s) for s in summaries], "runs": [asdict(r) for r in rows],
         "crop_set": {"photos": COLOUR_PHOTOS, "size": CROP, "comparisons": [asdict(c) for c in crops]}}, indent=2))
    draw_chart(summaries, out / "compression.png",
               f"BC1 encoders on {len(names)} photos ({', '.join(names)}): quality against speed, {workers} cores")
    if decodes_for_maps:
        draw_error_maps(load_photos([maps_photo])[maps_photo], decodes_for_maps, out / "compression_error_maps.png")
    return summaries, crops


def print_summary(summaries: list[Summary], crops: list[CropComparison], out: Path) -> None:
    print(f"\n{'encoder':<22} {'PSNR spec':>9} {'PSNR GPU':>9} {'1 thread':>10} {'(wall)':>9} {'all cores':>10}  front")
    for s in summaries:
        gpu = f"{s.mean_psnr_gpu_db:9.3f}" if s.mean_psnr_gpu_db is not None else f"{'-':>9}"
        print(f"{s.encoder:<22} {s.mean_psnr_spec_db:9.3f} {gpu} {s.median_one_thread_cpu_mpix_s:10.2f} "
              f"{s.median_one_thread_wall_best_mpix_s:9.2f} {s.median_all_cores_wall_best_mpix_s:10.2f}  {'*' if s.pareto else ''}")
    print("(dB: mean over the photos; MPix/s: median over the photos of the best run: one thread from CPU time,"
          " from wall time, all cores from wall time)")
    for c in crops:
        print(f"crop set ({c.crops} crops of {CROP}² of {len(COLOUR_PHOTOS)} colour photos): {c.mode} {c.mean_footprint_db:.3f} dB"
              f" vs rgbcx {c.level} {c.mean_rgbcx_db:.3f} dB, won {c.share_won:.0%}, worst {c.worst_margin_db:+.3f} dB ({c.worst_crop})")
    for name in ["compression.png", "compression.csv", "compression.json", "compression_error_maps.png"]:
        print(f"  {out / name}")
