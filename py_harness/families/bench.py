"""`python -m py_harness bench`: what footprint costs, against the bare driver, in one run.

Every figure is measured in this run on this machine and reported as a ratio to a baseline
measured beside it (absolute times on lavapipe are noisy and machine-dependent):

- cold start: `footprint render` from process start to PNG, against the bare program's device
  start-up (adapter + device) and against its whole process;
- warm frame: the median of N frames of the foundation plane in the service (encode, submit,
  wait), against the same plane drawn by the bare program (`py_harness.oracles.bare_plane`);
- a second render of the same scene in the service, against a cold one-shot render;
- in this process (the Python binding): a repeat render of the foundation plane against its
  own frame's GPU time + readback, against the service's second render and against a cold
  one-shot render; and a sweep of variants of it (a camera that moves, one render each)
  against the frames' own throughput (their GPU time + readback);
- per-phase costs of every showcase scene, cold and warm;
- frame time against resolution (128² → 2048²) and against object count (1 → 10 000).
"""

from __future__ import annotations

import csv
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tqdm import tqdm

from ..core.charts import draws, pyplot
from ..core.paths import REPO_ROOT, SCENES_DIR
from ..core.renderer import Renderer, ServeBackend
from ..core.scenes import list_scenes, load_scene, scene_id, variant

PLANE = SCENES_DIR / "gravel_plane.json"


def _bare(frames: int) -> dict:
    t = time.perf_counter()
    cp = subprocess.run([sys.executable, "-m", "py_harness.oracles.bare_plane", "--frames", str(frames)],
                        capture_output=True, text=True, cwd=str(REPO_ROOT), check=True)
    out = json.loads(cp.stdout)
    out["process_ms"] = (time.perf_counter() - t) * 1000
    return out


def _cold(binary: Path, scene: Path, tmp: Path) -> dict:
    t = time.perf_counter()
    subprocess.run([str(binary), "render", str(scene), "-o", str(tmp / "cold.png"), "--stats", str(tmp / "cold.json")],
                   capture_output=True, check=True, cwd=str(REPO_ROOT))
    wall = (time.perf_counter() - t) * 1000
    return {"process_ms": wall, "phases_ms": json.loads((tmp / "cold.json").read_text())["phases_ms"]}


def _warm(service: ServeBackend, scene, frames: int, png: Path | None = None) -> dict:
    """One request of `frames` frames (writing `png` if given); its client-side wall time too."""
    t = time.perf_counter()
    req = {"scene": scene if isinstance(scene, dict) else str(scene), "frames": frames}
    if png is not None:
        req["output"] = str(png)
    answer = service.request(req)
    wall = (time.perf_counter() - t) * 1000
    if not answer["ok"]:
        raise RuntimeError(answer["message"])
    st = answer["stats"]
    return {"request_ms": wall, "median_frame_ms": st["frames"]["median_wall_ms"],
            "median_gpu_ms": st["frames"]["median_gpu_ms"], "phases_ms": st["phases_ms"],
            "pipelines_compiled": st["pipelines_compiled"]}


def _in_process(repeats: int, variants: int) -> dict:
    """The binding's repeat render of the plane (sRGB array out, no file), median of
    ``repeats``, with each render's own frame GPU time + readback and where the rest of its
    wall time went; then ``variants`` variants of the plane, each its own scene (the camera
    moves), one render each (the variants are built before the clock starts: the sweep times
    the binding, not the harness's copying of dicts)."""
    import footprint

    fp = footprint.Renderer()
    fp.render(PLANE)  # the device, pipelines and texture, made once
    walls, own, parts = [], [], []
    for _ in range(repeats):
        t = time.perf_counter()
        st = fp.render(PLANE, stats=True).stats
        walls.append((time.perf_counter() - t) * 1000)
        own.append(st["frames"]["median_gpu_ms"] + st["phases_ms"]["readback"])
        parts.append(_where_the_time_went(walls[-1], st))
    base = load_scene(PLANE)
    base["textures"]["gravel"]["file"] = str((PLANE.parent / base["textures"]["gravel"]["file"]).resolve())
    scenes = [variant(base, {"/camera/eye": [0.4 * (k / variants - 0.5), 0.6, 2]}) for k in range(variants)]
    frames_ms = 0.0
    t = time.perf_counter()
    for sc in scenes:
        st = fp.render(sc, stats=True).stats
        frames_ms += st["frames"]["median_gpu_ms"] + st["phases_ms"]["readback"]
    sweep_ms = (time.perf_counter() - t) * 1000
    return {"repeat_ms": statistics.median(walls), "repeat_runs_ms": walls,
            "frame_gpu_plus_readback_ms": statistics.median(own),
            "repeat_parts_ms": {k: statistics.median(p[k] for p in parts) for k in parts[0]},
            "sweep_variants": variants, "sweep_wall_ms": sweep_ms, "sweep_frames_ms": frames_ms}


def _where_the_time_went(wall_ms: float, st: dict) -> dict:
    """One render's wall time in parts: the engine's phases (`render` split into recording the
    frame's commands, `queue.submit`, the frame's GPU time from its timestamps and the rest of
    the wait), and what the call spent outside the phases (the binding's conversions, the
    stats dict, the GIL)."""
    ph, fr = st["phases_ms"], st["frames"]
    gpu = fr["gpu_ms"][-1]
    parts = {k: v for k, v in ph.items() if k != "render"}
    parts.update({"record": fr["record_ms"][-1], "submit": fr["submit_ms"][-1], "frame_gpu": gpu,
                  "frame_wait_beyond_gpu": fr["wall_ms"][-1] - fr["record_ms"][-1] - fr["submit_ms"][-1] - gpu,
                  "render_beyond_frame": ph["render"] - sum(fr["wall_ms"]), "outside_phases": wall_ms - sum(ph.values())})
    return parts


def _objects_scene(n: int) -> dict:
    """n small lit cubes on a grid filling the same view."""
    side = max(1, round(n ** 0.5))
    step = 4.0 / side
    objs = [{"mesh": {"cube": {"size": [step * 0.6] * 3}}, "material": "m",
             "transform": {"translation": [-2 + step * (k % side + 0.5), -2 + step * (k // side + 0.5), 0]}}
            for k in range(n)]
    return {"output": {"width": 384, "height": 384}, "camera": {"projection": "orthographic", "eye": [0, 0, 5],
            "target": [0, 0, 0], "ortho_height": 4.2}, "materials": {"m": {"shading": "gouraud"}},
            "lights": [{"type": "directional", "direction": [-0.3, -0.4, -1]}], "objects": objs}


def run(out: Path, *, frames: int = 30, quick: bool = False) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    repeats = 2 if quick else 3
    resolutions = [128, 256, 512] if quick else [128, 256, 512, 1024, 2048]
    counts = [1, 10, 100] if quick else [1, 10, 100, 1000, 10000]
    scenes = [PLANE] if quick else list_scenes()
    steps = 2 + repeats + 3 + len(scenes) + len(resolutions) + len(counts)
    result: dict = {"machine": {"platform": platform.platform(), "python": platform.python_version()},
                    "date": time.strftime("%Y-%m-%d %H:%M:%S"), "frames": frames}
    with tempfile.TemporaryDirectory() as tmpdir, Renderer(backend=None) as r, tqdm(total=steps, desc="bench", unit="step") as bar:
        tmp = Path(tmpdir)
        service = r.backend if isinstance(r.backend, ServeBackend) else ServeBackend(r.binary)

        bar.set_postfix_str("bare driver")
        result["bare"] = _bare(frames)
        bar.update()
        bar.set_postfix_str("footprint cold")
        cold = [_cold(r.binary, PLANE, tmp) for _ in range(repeats)]
        bar.update(repeats)
        result["cold"] = {"process_ms": statistics.median(c["process_ms"] for c in cold), "runs": cold}
        bar.set_postfix_str("service")
        service.close()  # a fresh service: its first request pays for the device
        # Both write the PNG, as the cold one-shot render does.
        first = _warm(service, PLANE, 1, tmp / "first.png")
        second = _warm(service, PLANE, 1, tmp / "second.png")
        bar.update()
        warm = _warm(service, PLANE, frames)
        bar.update()
        result["service"] = {"first_request": first, "second_request": second, "warm": warm}
        info = json.loads(subprocess.run([str(r.binary), "info", "--json"], capture_output=True, text=True, check=True).stdout)
        result["adapter"] = info["adapter"]
        bare = result["bare"]
        result["ratios"] = {
            "warm_frame_vs_bare": warm["median_frame_ms"] / bare["median_frame_ms"],
            "cold_start_vs_bare_device_startup": result["cold"]["process_ms"] / bare["device_startup_ms"],
            "cold_start_vs_bare_process": result["cold"]["process_ms"] / bare["process_ms"],
            "cold_one_shot_vs_second_service_render": result["cold"]["process_ms"] / second["request_ms"],
        }

        bar.set_postfix_str("in process")
        inproc = _in_process(10 if quick else 30, 100 if quick else 1000)
        bar.update()
        result["in_process"] = inproc
        result["ratios"].update({
            "in_process_repeat_vs_frame_gpu_plus_readback": inproc["repeat_ms"] / inproc["frame_gpu_plus_readback_ms"],
            "service_second_render_vs_in_process_repeat": second["request_ms"] / inproc["repeat_ms"],
            "cold_one_shot_vs_in_process_repeat": result["cold"]["process_ms"] / inproc["repeat_ms"],
            "sweep_throughput_vs_frames": inproc["sweep_frames_ms"] / inproc["sweep_wall_ms"],
        })

        per_scene = []
        for path in scenes:
            bar.set_postfix_str(scene_id(path))
            c = _cold(r.binary, path, tmp)
            w = _warm(service, path, max(5, frames // 3))
            per_scene.append({"scene": scene_id(path), "cold_process_ms": c["process_ms"], "cold_phases_ms": c["phases_ms"],
                              "warm_median_frame_ms": w["median_frame_ms"], "warm_median_gpu_ms": w["median_gpu_ms"],
                              "warm_phases_ms": w["phases_ms"]})
            bar.update()
        result["scenes"] = per_scene

        base = load_scene(PLANE)
        res_rows = []
        for side in resolutions:
            bar.set_postfix_str(f"{side}²")
            sc = variant(base, {"/output/width": side, "/output/height": side,
                                "/textures/gravel/file": str(SCENES_DIR / "textures" / "gravel.png")})
            w = _warm(service, sc, max(5, frames // 3))
            res_rows.append({"pixels": side * side, "side": side, "median_frame_ms": w["median_frame_ms"], "median_gpu_ms": w["median_gpu_ms"]})
            bar.update()
        obj_rows = []
        for n in counts:
            bar.set_postfix_str(f"{n} objects")
            w = _warm(service, _objects_scene(n), max(3, frames // 6))
            obj_rows.append({"objects": n, "median_frame_ms": w["median_frame_ms"], "median_gpu_ms": w["median_gpu_ms"]})
            bar.update()
        result["scaling"] = {"resolution": res_rows, "objects": obj_rows}
        service.close()

    (out / "bench.json").write_text(json.dumps(result, indent=2))
    with open(out / "scaling.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sweep", "x", "median_frame_ms", "median_gpu_ms"])
        for row in res_rows:
            w.writerow(["resolution_pixels", row["pixels"], row["median_frame_ms"], row["median_gpu_ms"]])
        for row in obj_rows:
            w.writerow(["objects", row["objects"], row["median_frame_ms"], row["median_gpu_ms"]])
    _chart(result, out / "bench.png")
    return result


@draws
def _chart(result: dict, path: Path) -> None:
    plt = pyplot()

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    bare, svc = result["bare"], result["service"]
    labels = ["bare: device\nstart-up", "bare: whole\nprocess", "footprint:\ncold one-shot", "footprint: 2nd\nrender in service"]
    values = [bare["device_startup_ms"], bare["process_ms"], result["cold"]["process_ms"], svc["second_request"]["request_ms"]]
    ax[0].bar(labels, values, color=["#888", "#bbb", "#c44", "#4a4"])
    ax[0].set_ylabel("ms")
    ax[0].set_title("start-up: process to PNG")
    ax[0].tick_params(axis="x", labelsize=8)
    r = result["ratios"]
    ax[0].text(0.02, 0.95, f"cold / bare device start-up = {r['cold_start_vs_bare_device_startup']:.2f}×\n"
               f"cold / 2nd service render = {r['cold_one_shot_vs_second_service_render']:.0f}×",
               transform=ax[0].transAxes, va="top", fontsize=9)
    ax[0].set_yscale("log")

    for key, axis, xlabel in [("resolution", ax[1], "pixels"), ("objects", ax[2], "objects")]:
        rows = result["scaling"][key]
        xs = [row["pixels" if key == "resolution" else "objects"] for row in rows]
        axis.loglog(xs, [row["median_frame_ms"] for row in rows], "o-", label="frame (wall)")
        if all(row["median_gpu_ms"] is not None for row in rows):
            axis.loglog(xs, [row["median_gpu_ms"] for row in rows], "s--", label="main pass (GPU)")
        # A line of slope 1 through the last point: "linear in the work".
        axis.loglog(xs, [rows[-1]["median_frame_ms"] * x / xs[-1] for x in xs], ":", color="#999", label="∝ work")
        axis.set_xlabel(xlabel)
        axis.set_ylabel("ms (median)")
        axis.legend(fontsize=8)
    ax[1].set_title(f"foundation plane: frame vs resolution\nwarm frame {svc['warm']['median_frame_ms']:.2f} ms = "
                    f"{r['warm_frame_vs_bare']:.2f}× bare {bare['median_frame_ms']:.2f} ms", fontsize=10)
    ax[2].set_title("lit cubes: frame vs object count", fontsize=10)
    fig.suptitle(f"footprint bench on {result['adapter']['name']} ({result['adapter']['driver_info']}), {result['date']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def summary(result: dict) -> str:
    r, bare, svc = result["ratios"], result["bare"], result["service"]
    lines = [
        f"adapter: {result['adapter']['name']} ({result['adapter']['driver_info']})",
        f"warm frame (foundation plane, median of {result['frames']}): footprint {svc['warm']['median_frame_ms']:.2f} ms, "
        f"bare {bare['median_frame_ms']:.2f} ms -> {r['warm_frame_vs_bare']:.2f}x (target <= 1.2x)",
        f"cold start: footprint one-shot {result['cold']['process_ms']:.0f} ms, bare device start-up "
        f"{bare['device_startup_ms']:.0f} ms -> {r['cold_start_vs_bare_device_startup']:.2f}x (target <= 1.5x); "
        f"bare whole process {bare['process_ms']:.0f} ms -> {r['cold_start_vs_bare_process']:.2f}x",
        f"second render in the service: {svc['second_request']['request_ms']:.1f} ms -> cold one-shot is "
        f"{r['cold_one_shot_vs_second_service_render']:.0f}x slower (target >= 20x)",
        f"in process (the binding), repeat render {result['in_process']['repeat_ms']:.2f} ms: "
        f"{r['in_process_repeat_vs_frame_gpu_plus_readback']:.2f}x its frame's GPU time + readback (target <= 1.3x); "
        f"the service's second render is {r['service_second_render_vs_in_process_repeat']:.1f}x it; "
        f"the cold one-shot {r['cold_one_shot_vs_in_process_repeat']:.0f}x (target >= 30x)",
        "  where its time went (medians, ms): " + ", ".join(f"{k} {v:.3f}" for k, v in result["in_process"]["repeat_parts_ms"].items()),
        f"sweep of {result['in_process']['sweep_variants']} variants through the binding: "
        f"{result['in_process']['sweep_wall_ms'] / 1000:.1f} s, {r['sweep_throughput_vs_frames']:.0%} of the frames' "
        f"own throughput (target >= 80%)",
        "per scene: cold process ms / warm frame ms (GPU ms)",
    ]
    for s in result["scenes"]:
        gpu = f"{s['warm_median_gpu_ms']:.2f}" if s["warm_median_gpu_ms"] is not None else "-"
        lines.append(f"  {s['scene']:<36} {s['cold_process_ms']:8.0f} {s['warm_median_frame_ms']:8.2f} ({gpu})")
    return "\n".join(lines)
