"""`python -m py_harness bench mipgen`: GPU against CPU mip generation, in one run.

For each texture size and mip kernel, one warm service makes the same texture's full chain
with `"mip_generation": "gpu"` (wgsl/mipgen/mipgen.wgsl) and with `"cpu"` (image::mips::mip_chain, the
reference), several times each, and reports the medians and their ratio. The times are the
renderer's own (`stats.mip_generation`): for the GPU, from building the weight tables to the
GPU finishing (dispatches and level copies; `gpu_time_ms` is the compute pass alone, from
timestamp queries); for the CPU, the filtering and 8-bit encoding of every level (its upload
is not counted, which favours the CPU slightly). On lavapipe the "GPU" runs on the same CPU
cores, so the ratio says what the compute path costs there, not what a hardware GPU would do.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

from tqdm import tqdm

from ..core.renderer import Renderer, ServeBackend, shared_or_own

KERNELS = ("box", "lanczos3")
METHODS = ("gpu", "cpu")


def _scene(side: int, kernel: str, method: str, cell: int) -> dict:
    """A tiny frame that reads a side×side sRGB checker through a mip-reading sampler."""
    tex = {"procedural": {"checker": {"size": [side, side], "cell": cell}}, "srgb": True,
           "mip_kernel": kernel, "mip_generation": method}
    return {
        "output": {"width": 16, "height": 16},
        "camera": {"projection": "orthographic", "eye": [0, 0, 5], "target": [0, 0, 0], "ortho_height": 2.0},
        "textures": {"t": tex},
        "samplers": {"trilinear": {"min_filter": "linear", "mag_filter": "linear", "mipmap_filter": "linear"}},
        "materials": {"m": {"shading": "unlit", "base_color_texture": {"texture": "t", "sampler": "trilinear"}}},
        "objects": [{"mesh": {"quad": {"corners": [[-1, 1, 0], [-1, -1, 0], [1, -1, 0], [1, 1, 0]],
                                       "uvs": [[0, 0], [0, 1], [1, 1], [1, 0]]}}, "material": "m"}],
    }


def _generate(service: ServeBackend, side: int, kernel: str, method: str, cell: int) -> dict:
    answer = service.request({"scene": _scene(side, kernel, method, cell)})
    if not answer["ok"]:
        raise RuntimeError(answer["message"])
    (gen,) = answer["stats"]["mip_generation"]
    if gen["method"] != method:
        raise RuntimeError(f"asked for {method} generation, got {gen}")
    return gen


def run(out: Path, *, quick: bool = False, renderer: Renderer | None = None, sizes: list[int] | None = None) -> dict:
    """The benchmark; through ``renderer``'s service if given (the report shares one), else a fresh one."""
    out.mkdir(parents=True, exist_ok=True)
    sizes = sizes or ([256, 1024] if quick else [256, 1024, 2048, 4096])
    repeats = 2 if quick else 3
    rows = []
    bar = tqdm(total=len(sizes) * len(KERNELS), desc="bench mipgen", unit="case")
    with shared_or_own(renderer) as r, bar:
        own = not isinstance(r.backend, ServeBackend)
        service = r.backend if not own else ServeBackend(r.binary)
        # Warm up: the first dispatch of a pipeline compiles its shader on lavapipe.
        for kernel in KERNELS:
            for method in METHODS:
                _generate(service, 64, kernel, method, 3)
        for side in sizes:
            for kernel in KERNELS:
                bar.set_postfix_str(f"{side}² {kernel}")
                runs = {m: [] for m in METHODS}
                for rep in range(repeats):
                    # A new checker cell per repeat is a new texture (no cache hit), shared by
                    # both methods so that each decodes the same texels.
                    for method in METHODS:
                        runs[method].append(_generate(service, side, kernel, method, 4 + rep))
                gpu_wall = statistics.median(g["wall_ms"] for g in runs["gpu"])
                gpu_pass = [g["gpu_time_ms"] for g in runs["gpu"] if g.get("gpu_time_ms") is not None]
                cpu_wall = statistics.median(g["wall_ms"] for g in runs["cpu"])
                rows.append({
                    "side": side, "kernel": kernel, "levels": runs["gpu"][0]["levels"],
                    "gpu_wall_ms": gpu_wall, "gpu_pass_ms": statistics.median(gpu_pass) if gpu_pass else None,
                    "cpu_wall_ms": cpu_wall, "cpu_over_gpu": cpu_wall / gpu_wall,
                    "runs": runs,
                })
                bar.update()
        adapter = r.info()["adapter"]
        if own:
            service.close()
    result = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "adapter": adapter, "repeats": repeats, "rows": rows}
    (out / "mipgen.json").write_text(json.dumps(result, indent=2))
    return result


def summary(result: dict) -> str:
    lines = [f"mip generation on {result['adapter']['name']} (median of {result['repeats']}; ratio > 1: the GPU path is faster)",
             f"  {'size':>10} {'kernel':<9} {'gpu wall ms':>12} {'gpu pass ms':>12} {'cpu ms':>9} {'cpu/gpu':>8}"]
    for row in result["rows"]:
        p = row["gpu_pass_ms"]
        lines.append(f"  {str(row['side']) + '²':>10} {row['kernel']:<9} {row['gpu_wall_ms']:>12.1f} "
                     f"{(f'{p:.1f}' if p is not None else '-'):>12} {row['cpu_wall_ms']:>9.1f} {row['cpu_over_gpu']:>8.2f}")
    return "\n".join(lines)


# --------------------------------------------------------------------------- failure sweep

# The sweep's texture: a one-texel grid every 3 texels on a 203² texture, so that no level
# halves evenly (203 → 101 → 50 …: odd sides, and a period that 2 does not divide) and level 0
# holds detail at two thirds of the Nyquist frequency, which every kernel must remove or alias.
SWEEP_SIDE = 203
SWEEP_TEXTURE = {"grid": {"size": [SWEEP_SIDE, SWEEP_SIDE], "cell": 3, "line_width": 1}}
# Texels per pixel along each axis (the minification ratio; the trilinear sampler then reads
# levels log2(ratio) and the one below).
SWEEP_RATIOS = (1.5, 2, 3, 4, 6, 8, 12, 16, 25, 50)
QUICK_SWEEP_RATIOS = (1.5, 2, 3, 4, 8, 16)
# Failing: a linear RMSE against the exact box filter above 0.05 (about the step between two
# sRGB grey levels 13 apart at mid grey, where the grid's lines visibly beat or vanish).
SWEEP_FAIL_RMSE = 0.05


def sweep_scene(kernel: str, ratio: float, method: str = "gpu") -> dict:
    """The sweep's texture filling an orthographic square of SWEEP_SIDE / ratio pixels, read
    through a trilinear sampler from the chain ``kernel`` made (``method``)."""
    px = max(1, round(SWEEP_SIDE / ratio))
    tex = {"procedural": SWEEP_TEXTURE, "mip_kernel": kernel, "mip_generation": method}
    scene = _scene(SWEEP_SIDE, kernel, method, 1)
    scene["output"] = {"width": px, "height": px}
    scene["textures"] = {"t": tex}
    return scene


def sweep(renderer: Renderer, *, quick: bool, kernels=KERNELS, methods=("gpu",)) -> list[dict]:
    """Each kernel's chain over the minification ratio: the linear RMSE of the trilinear read
    against :func:`~py_harness.oracles.ground_truth.exact_box` (the box filter of each pixel's
    footprint over the bilinear reconstruction of level 0), and whether it fails."""
    import tempfile

    import numpy as np

    from ..oracles import ground_truth

    rows = []
    with tempfile.TemporaryDirectory() as work:
        for method in methods:
            for kernel in kernels:
                for ratio in QUICK_SWEEP_RATIOS if quick else SWEEP_RATIOS:
                    sc = sweep_scene(kernel, ratio, method)
                    img = renderer.render(sc, workdir=Path(work), name="sweep", stats=False).linear[..., :3]
                    gt = ground_truth.exact_box(sc)[..., :3]
                    rmse = float(np.sqrt(np.mean((img.astype(np.float64) - gt) ** 2)))
                    rows.append({"method": method, "kernel": kernel, "ratio": ratio, "rmse": rmse,
                                 "fails": rmse > SWEEP_FAIL_RMSE})
    return rows
