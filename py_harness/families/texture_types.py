"""`python -m py_harness bench texture_types`: 1D and 3D textures measured, in one run.

- The benchmark: a 64³ volume against a 512² texture (the same 262 144 texels), each with a
  GPU box mip chain, read trilinearly by a 256² frame: the chain's wall time
  (`stats.mip_generation`, a fresh texture each render) and the main pass's GPU time,
  medians over `repeats` renders in one service, and their ratios 3D / 2D. The 3D frame also
  has texgen's part (a volume is read through object-linear planes), which is part of its cost.
- Sweep 1, 1D stripes at grazing angles: a plane y = 0 seen at falling elevations, a 1D stripe
  texture along s = the plane's x; each method's error (mean absolute difference in linear
  light over the pixels the plane covers) against the renderer's `reference` method (16²
  samples a pixel) and its main pass time.
- Sweep 2, slice spacing against footprint depth: a quad facing the camera cuts a W×W×D
  volume of stripes along r at a slant, so that one pixel's footprint spans k slices in r
  (k from ¼ to 16); the hardware's trilinear 3D chain against the `reference` method.
- Error against time: each method of each sweep at its hardest point (2° of elevation; one
  slice per pixel) with its main pass time, the reference's own time beside them.

Errors and times are for the machine it runs on (lavapipe: the "GPU" is the CPU's cores);
on a shared machine compare ratios from one run only.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import numpy as np

from ..core import charts
from ..core.renderer import Renderer, shared_or_own

SIDE = 256
ELEVATIONS_DEG = (60, 30, 15, 8, 4, 2)
LINE_METHODS = {
    "trilinear": {"method": "hardware"},
    "anisotropic_16": {"method": "hardware", "max_anisotropy": 16},
    "footprint_assembly": {"method": "footprint_assembly", "max_anisotropy": 16},
    "ewa": {"method": "ewa", "max_anisotropy": 16},
}
SLICES_PER_PIXEL = (0.25, 0.5, 0.75, 1, 1.5, 2, 3, 4, 8, 16)
# The baseline every sweep's error is measured against (its own row has error 0 and its time).
REFERENCE = {"method": "reference", "reference_samples": 16}
# The 3D chain fails at a slice-spacing point where its mean |error| against the reference is
# above 1% of full scale in linear light (about 2.5 steps of an 8-bit linear code): slices that
# show through as bands. (Where it holds it measures 0.002; where it fails, 0.026 and more.)
FAIL_ERROR = 0.01
# A 1D method fails at an elevation where its error is above isotropic trilinear's there: its
# anisotropy then costs time and buys a worse image. (An absolute line would not do: the box
# reference keeps the moiré of stripes one or two pixels apart, which is most of every error.)
ISOTROPIC = "trilinear"
HARDWARE = ("trilinear", "anisotropic_16", "trilinear_3d")


def _ortho_quad(tex: dict, use: dict, sampler: dict, n: int = SIDE) -> dict:
    return {
        "output": {"width": n, "height": n},
        "camera": {"projection": "orthographic", "eye": [0, 0, 5], "target": [0, 0, 0], "ortho_height": 2.0},
        "textures": {"t": tex},
        "samplers": {"s": sampler},
        "materials": {"m": {"shading": "unlit", "base_color_texture": dict(use, texture="t", sampler="s")}},
        "objects": [{"mesh": {"quad": {"corners": [[-1, 1, 0], [-1, -1, 0], [1, -1, 0], [1, 1, 0]],
                                       "uvs": [[0, 0], [0, 1], [1, 1], [1, 0]]}}, "material": "m"}],
    }


TRILINEAR = {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear",
             "address_mode_u": "repeat", "address_mode_v": "repeat", "address_mode_w": "repeat"}


def bench_scenes(seed: int) -> dict[str, dict]:
    plane = {"coordinates": {"type": "object_linear",
                             "planes": [[2, 0, 0, 0.5], [0, -2, 0, 0.5], [0.6, 0.2, 0, 0.5], [0, 0, 0, 1]]}}
    return {
        "2d": _ortho_quad({"procedural": {"value_noise": {"size": [512, 512], "seed": seed}}},
                          {"transform": {"scale": [4, 4]}}, TRILINEAR),
        "3d": _ortho_quad({"volume": {"noise": {"size": [64, 64, 64], "seed": seed}}}, plane, TRILINEAR),
    }


def _main_ms(stats: dict) -> float:
    return next(p["gpu_time_ms"] for p in stats["passes"] if p["name"] == "main")


def benchmark(r: Renderer, repeats: int) -> dict:
    rows = {"2d": {"mip_ms": [], "main_ms": []}, "3d": {"mip_ms": [], "main_ms": []}}
    for i in range(repeats + 1):  # the first round compiles pipelines: left out
        for kind, sc in bench_scenes(seed=1000 + i).items():
            st = r.render(sc, stats=True).stats
            if i:
                rows[kind]["mip_ms"].append(st["mip_generation"][0]["wall_ms"])
                rows[kind]["main_ms"].append(_main_ms(st))
    med = {k: {m: statistics.median(v) for m, v in row.items()} for k, row in rows.items()}
    return {"texels": 512 * 512, "medians": med,
            "ratio_3d_over_2d": {m: med["3d"][m] / med["2d"][m] for m in ("mip_ms", "main_ms")}}


def grazing_scene(elevation_deg: float, sampler: dict) -> dict:
    e = np.radians(elevation_deg)
    eye = [0.0, 3.0 * np.sin(e), 3.0 * np.cos(e)]
    return {
        "output": {"width": 192, "height": 128},
        "camera": {"eye": eye, "target": [0, 0, -1.0], "fov_y_deg": 50.0},
        "textures": {"t": {"line": {"stripes": {"size": 64, "period": 8, "width": 2}}}},
        "samplers": {"s": dict(TRILINEAR, **sampler)},
        "materials": {"m": {"shading": "unlit", "base_color_texture": {"texture": "t", "sampler": "s", "transform": {"scale": [24, 1]}}}},
        "objects": [{"mesh": {"plane": {"size": [8.0, 16.0]}}, "material": "m", "transform": {"translation": [0, 0, -4]}}],
    }


def _error(a: np.ndarray, b: np.ndarray, covered: np.ndarray | None = None) -> float:
    """Mean |a − b| over the colour channels of the covered pixels (all of them without a mask)."""
    d = np.abs(a[..., :3] - b[..., :3])
    return float(d[covered].mean() if covered is not None else d.mean())


def _plane_coverage(r: Renderer, elevation_deg: float) -> np.ndarray:
    """The pixels the grazing plane covers: the same scene drawn in flat white. The error is a
    mean over these only, so that the background (exact in every method) does not dilute it as
    the plane shrinks towards the horizon."""
    sc = grazing_scene(elevation_deg, REFERENCE)
    sc["materials"]["m"] = {"shading": "unlit", "base_color": [1.0, 1.0, 1.0, 1.0]}
    return r.render(sc).linear[..., 0] > 0.5


def grazing_sweep(r: Renderer, elevations=ELEVATIONS_DEG) -> list[dict]:
    rows = []
    for el in elevations:
        reference = grazing_scene(el, REFERENCE)
        r.render(reference)  # warm
        truth = r.render(reference, stats=True)
        rows.append({"elevation_deg": el, "method": "reference", "error": 0.0, "main_ms": _main_ms(truth.stats)})
        truth = truth.linear
        covered = _plane_coverage(r, el)
        for name, s in LINE_METHODS.items():
            r.render(grazing_scene(el, s))  # warm: the first render of a method compiles its pipeline
            res = r.render(grazing_scene(el, s), stats=True)
            rows.append({"elevation_deg": el, "method": name, "error": _error(res.linear, truth, covered),
                         "main_ms": _main_ms(res.stats)})
    return rows


def slice_scene(slices_per_pixel: float, method: str, depth: int = 32) -> dict:
    """A W×W×D volume of stripes along r (slice k light when k is even); the quad's r runs
    `slices_per_pixel`·SIDE/depth… so that one pixel spans that many slices along r."""
    per_unit = slices_per_pixel * (SIDE / 2) / depth  # r per object unit: SIDE/2 pixels a unit
    tex = {"volume": {"npy": str(_stripes_volume(depth))}, "srgb": False}
    use = {"coordinates": {"type": "object_linear",
                           "planes": [[0.5, 0, 0, 0.5], [0, -0.5, 0, 0.5], [per_unit, 0, 0, 0.5], [0, 0, 0, 1]]}}
    sampler = dict(TRILINEAR, method=method, reference_samples=16)
    return _ortho_quad(tex, use, sampler)


_VOLUMES: dict[int, Path] = {}


def _stripes_volume(depth: int) -> Path:
    if depth not in _VOLUMES:
        import tempfile

        v = np.zeros((depth, 8, 8, 1), np.uint8)
        v[::2] = 255
        path = Path(tempfile.mkdtemp(prefix="footprint-slices-")) / f"stripes{depth}.npy"
        np.save(path, v)
        _VOLUMES[depth] = path
    return _VOLUMES[depth]


def slice_sweep(r: Renderer, ratios=SLICES_PER_PIXEL) -> list[dict]:
    rows = []
    for k in ratios:
        truth = r.render(slice_scene(k, "reference"), stats=True)
        rows.append({"slices_per_pixel": k, "method": "reference", "error": 0.0, "main_ms": _main_ms(truth.stats)})
        truth = truth.linear
        r.render(slice_scene(k, "hardware"))  # warm
        res = r.render(slice_scene(k, "hardware"), stats=True)
        rows.append({"slices_per_pixel": k, "method": "trilinear_3d", "error": _error(res.linear, truth), "main_ms": _main_ms(res.stats)})
    return rows


def run(out: Path, *, quick: bool = False, renderer: Renderer | None = None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    with shared_or_own(renderer) as r:
        result = {
            "benchmark": benchmark(r, 1 if quick else 5),
            "grazing_1d": grazing_sweep(r, (30, 4) if quick else ELEVATIONS_DEG),
            "slice_spacing_3d": slice_sweep(r, (0.5, 1, 4) if quick else SLICES_PER_PIXEL),
        }
    result["fails"] = {"grazing_1d": failure_points(result["grazing_1d"], "elevation_deg", line_failures(result["grazing_1d"])),
                       "slice_spacing_3d": failure_points(result["slice_spacing_3d"], "slices_per_pixel")}
    (out / "texture_types.json").write_text(json.dumps(result, indent=1))
    chart(result, out)
    return result


def _per_method(rows: list[dict], x_key: str, value, skip=("reference",)) -> dict[str, list]:
    """Per method of a sweep (those in ``skip`` left out), ``value(row)`` at each point, in the
    order of the sweep's points."""
    out: dict[str, list] = {}
    for row in sorted(rows, key=lambda x: x[x_key]):
        if row["method"] not in skip:
            out.setdefault(row["method"], []).append(value(row))
    return out


def failures(rows: list[dict], x_key: str) -> dict[str, list[bool]]:
    """Per method of a sweep (the reference left out), whether it fails at each point: its mean
    |error| against the reference above FAIL_ERROR."""
    return _per_method(rows, x_key, lambda r: r["error"] > FAIL_ERROR)


def line_failures(rows: list[dict]) -> dict[str, list[bool]]:
    """Per method of the 1D sweep (the reference and trilinear left out), whether it fails at
    each elevation: its error above trilinear's there."""
    iso = {x["elevation_deg"]: x["error"] for x in rows if x["method"] == ISOTROPIC}
    return _per_method(rows, "elevation_deg", lambda r: r["error"] > iso[r["elevation_deg"]], skip=("reference", ISOTROPIC))


def failure_points(rows: list[dict], x_key: str, fails: dict[str, list[bool]] | None = None) -> dict[str, list[float]]:
    """Per method, the sweep's points where it fails (its failure region): ``fails`` if given,
    else :func:`failures`."""
    xs = sorted({x[x_key] for x in rows})
    return {m: [x for x, f in zip(xs, fs) if f] for m, fs in (fails or failures(rows, x_key)).items()}


def _curves(rows: list[dict], x_key: str) -> tuple[list[float], dict[str, list[float]]]:
    return sorted({x[x_key] for x in rows}), _per_method(rows, x_key, lambda r: r["error"])


def chart(result: dict, out: Path) -> list[Path]:
    """The two sweeps as error curves, each failing point marked: 1D methods against elevation
    (`texture_types_1d.png`), the 3D chain against slices per pixel (`texture_types_3d.png`)."""
    paths = [out / "texture_types_1d.png", out / "texture_types_3d.png"]
    xs, curves = _curves(result["grazing_1d"], "elevation_deg")
    charts.error_curves(xs, curves, paths[0], title="1D stripes at grazing angles", xlabel="elevation (degrees)",
                        ylabel="mean |error| over the plane against the reference (linear)",
                        fail=line_failures(result["grazing_1d"]),
                        families={m: ("hardware" if m in HARDWARE else "shader") for m in curves},
                        note=f"× marks a method whose error is above {ISOTROPIC}'s at that elevation")
    xs, curves = _curves(result["slice_spacing_3d"], "slices_per_pixel")
    charts.error_curves(xs, curves, paths[1], title="3D slice spacing against footprint depth",
                        xlabel="slices per pixel of footprint depth (log scale)", xlog=True,
                        ylabel="mean |error| against the reference (linear)", threshold=FAIL_ERROR,
                        fail=failures(result["slice_spacing_3d"], "slices_per_pixel"),
                        note=f"× marks a point where the chain's mean error is above {FAIL_ERROR} (the dashed line)")
    return paths


def error_time_points(result: dict) -> dict[str, list[dict]]:
    """Each sweep's methods at its hardest point (the lowest elevation; the most slices per
    pixel of the failure region, 1), as points of an error-against-time chart: label, family,
    error and main pass time."""
    low = min(x["elevation_deg"] for x in result["grazing_1d"])
    one = min((x["slices_per_pixel"] for x in result["slice_spacing_3d"]), key=lambda k: abs(k - 1))
    pick = {"1d": [x for x in result["grazing_1d"] if x["elevation_deg"] == low],
            "3d": [x for x in result["slice_spacing_3d"] if x["slices_per_pixel"] == one]}
    return {kind: [{"label": x["method"], "family": "reference" if x["method"] == "reference" else "hardware"
                    if x["method"] in HARDWARE else "shader",
                    "error": x["error"], "time_ms": x["main_ms"]} for x in rows] for kind, rows in pick.items()}


def summary(result: dict) -> str:
    b = result["benchmark"]
    lines = [f"3D (64³) against 2D (512²), {b['texels']} texels each, medians:"]
    for kind in ("2d", "3d"):
        m = b["medians"][kind]
        lines.append(f"  {kind}: mip generation {m['mip_ms']:.1f} ms, main pass {m['main_ms']:.2f} ms")
    q = b["ratio_3d_over_2d"]
    lines.append(f"  3d / 2d: mip generation {q['mip_ms']:.2f}×, main pass {q['main_ms']:.2f}×")
    lines.append("1D stripes at grazing angles (mean |error| against the reference):")
    for row in result["grazing_1d"]:
        lines.append(f"  {row['elevation_deg']:>3}° {row['method']:<19} {row['error']:.4f}  main {row['main_ms']:.2f} ms")
    lines.append("3D slices per pixel of footprint depth (trilinear 3D chain against the reference):")
    for row in result["slice_spacing_3d"]:
        lines.append(f"  {row['slices_per_pixel']:>5} {row['method']:<13} {row['error']:.4f}  main {row['main_ms']:.2f} ms")
    lines.append(f"failure regions (1D: error above {ISOTROPIC}'s; 3D: mean |error| above {FAIL_ERROR}):")
    for sweep, per in result["fails"].items():
        for method, xs in per.items():
            lines.append(f"  {sweep} {method}: {', '.join(f'{x:g}' for x in xs) or 'none'}")
    return "\n".join(lines)
