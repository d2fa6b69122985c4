"""``python -m py_harness bench gltf [--quick]``: what importing a large glTF file costs
against rendering it.

A flat grid of about 10⁶ triangles (positions, normals, UVs, 32-bit indices) is written by
pygltflib as a GLB; then, each ``--repeats`` times in fresh processes: ``footprint validate``
(the import alone: container, document, buffers, the mesh built; its peak memory is the
process's) and ``footprint render --stats`` (its phases: ``parse`` + ``load`` are the import,
the rest the frame). Medians go to ``gltf_import.json``; the target is at most 1 s of import
per million triangles."""

from __future__ import annotations

import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from ..core import gltf_files
from ..core.renderer import find_binary

IMPORT_PHASES = ("parse", "load")


def _peak_rss_kib(cmd: list[str]) -> tuple[float, int]:
    """Wall seconds and the peak resident memory (KiB) of one run of ``cmd``, in a process of
    its own (``resource`` reports the largest waited-for child, so each is measured alone)."""
    t = time.perf_counter()
    p = subprocess.run(["python3", "-c", "import resource, subprocess, sys; "
                        "r = subprocess.run(sys.argv[1:]); "
                        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); sys.exit(r.returncode)", *cmd],
                       capture_output=True, text=True, check=True)
    return time.perf_counter() - t, int(p.stdout.strip().splitlines()[-1])


def run(out: Path, *, quick: bool = False, repeats: int = 3) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    binary = str(find_binary())
    triangles = 100_000 if quick else 1_000_000
    with tempfile.TemporaryDirectory() as tmp:
        glb = gltf_files.grid_mesh(Path(tmp) / "grid.glb", triangles)
        rows = []
        for _ in range(repeats):
            validate_s, validate_kib = _peak_rss_kib([binary, "validate", str(glb)])
            stats_path = Path(tmp) / "s.json"
            render_s, render_kib = _peak_rss_kib([binary, "render", str(glb), "-o", str(Path(tmp) / "a.png"),
                                                  "--stats", str(stats_path), "--width", "256", "--height", "256"])
            phases = json.loads(stats_path.read_text())["phases_ms"]
            rows.append({"validate_s": validate_s, "validate_peak_mib": validate_kib / 1024, "render_s": render_s,
                         "render_peak_mib": render_kib / 1024, "phases_ms": phases,
                         "import_ms": sum(phases.get(k, 0.0) for k in IMPORT_PHASES),
                         "frame_ms": sum(v for k, v in phases.items() if k not in IMPORT_PHASES)})
        file_bytes = glb.stat().st_size
    med = lambda k: statistics.median(r[k] for r in rows)  # noqa: E731
    n_tri = gltf_files.grid_triangles(triangles)
    result = {
        "triangles_requested": triangles, "triangles": n_tri, "file_bytes": file_bytes, "repeats": repeats,
        "median_import_ms": med("import_ms"), "median_frame_ms": med("frame_ms"),
        "median_validate_s": med("validate_s"), "median_render_s": med("render_s"),
        "median_validate_peak_mib": med("validate_peak_mib"), "median_render_peak_mib": med("render_peak_mib"),
        "import_s_per_million_triangles": med("import_ms") / 1000 / (n_tri / 1e6),
        "target_s_per_million_triangles": 1.0, "runs": rows,
        "note": "the machine may be shared: compare the import with the frame of the same run, not across runs",
    }
    (out / "gltf_import.json").write_text(json.dumps(result, indent=2))
    return result


def summary(r: dict) -> str:
    return (f"glTF import of {r['triangles']} triangles ({r['file_bytes'] / 2**20:.1f} MiB GLB), "
            f"median of {r['repeats']}: import {r['median_import_ms']:.0f} ms "
            f"({r['import_s_per_million_triangles']:.2f} s per million triangles; target ≤ 1), "
            f"rest of the frame {r['median_frame_ms']:.0f} ms; peak memory {r['median_validate_peak_mib']:.0f} MiB "
            f"validating, {r['median_render_peak_mib']:.0f} MiB rendering")
