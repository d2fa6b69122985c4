"""The harness on Ray (``--workers N`` / ``--ray ADDRESS``, py_harness/core/cluster.py).

Without the flags nothing imports Ray. With them, a sweep, a chart and a part of the quick
report give the same files as in one process (timings aside: scripts/compare_runs.py); a worker
killed with kill -9 mid-run is restarted and every row arrives; a sweep interrupted (its driver
killed) resumes from its output folder without redoing finished tasks; a bad variant among good
ones is a row with its error. One local cluster of two workers serves the module, and no Ray
process outlives it."""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from py_harness.core.paths import REPO_ROOT

sys.path.insert(0, str(REPO_ROOT / "scripts"))
from compare_runs import differences  # noqa: E402

GRAVEL = REPO_ROOT / "scenes" / "filtering" / "gravel_plane.json"
RAY_NAMES = ("raylet", "gcs_server", "ray::", "dashboard", "plasma_store", "log_monitor")


def ray_processes() -> set[int]:
    """Process ids of Ray's daemons and workers on this machine."""
    out = set()
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if any(n in cmd for n in RAY_NAMES) and "pytest" not in cmd:
            out.add(int(d.name))
    return out


@pytest.fixture(scope="module")
def executor():
    if os.environ.get("CI"):
        import ray  # noqa: F401 - in CI its absence is a failure (requirements.txt has it)
    else:
        pytest.importorskip("ray")
    from py_harness.core.cluster import RayExecutor, worker_env

    before = ray_processes()
    env = worker_env(2)
    env["PYTHONPATH"] += os.pathsep + str(REPO_ROOT / "tests")  # support.cluster_tasks
    ex = RayExecutor(workers=2, env=env)
    try:
        yield ex
    finally:
        ex.close()
        deadline = time.monotonic() + 20
        while ray_processes() - before and time.monotonic() < deadline:
            time.sleep(0.2)
        left = ray_processes() - before
        assert not left, f"Ray processes left running: {sorted(left)}"


def table(path: Path) -> list[list[str]]:
    """A sweep's CSV rows without the header."""
    with open(path, newline="") as fh:
        return list(csv.reader(fh))[1:]


def write_spec(folder: Path, grid: dict, **kw) -> Path:
    spec = {"base": str(GRAVEL), "grid": grid, "combine": "cross",
            "methods": {"trilinear": {}, "4x aniso": {"/samplers/trilinear/max_anisotropy": 4}},
            "reference": "ground_truth", "max_side": 32, "gt_samples": 2, "frames": 1, **kw}
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / "spec.json"
    p.write_text(json.dumps(spec), encoding="utf-8")
    return p


GRID = {"/samplers/trilinear/lod_bias": [-1.0, 0.0, 1.0], "/camera/eye/1": [0.3, 0.9]}


@pytest.fixture(scope="module")
def grid_spec(tmp_path_factory) -> Path:
    """The spec of a sweep of :data:`GRID` (one file: the table's summary names it)."""
    return write_spec(tmp_path_factory.mktemp("grid-spec"), GRID)


@pytest.fixture(scope="module")
def plain_sweep(tmp_path_factory, grid_spec):
    """The sweep of :data:`GRID` in this process (no Ray)."""
    from py_harness.families import sweep

    out = tmp_path_factory.mktemp("plain-sweep")
    sweep.run(sweep.load_spec(grid_spec), out)
    return out


def test_without_flags_nothing_imports_ray(tmp_path):
    spec = write_spec(tmp_path, {"/samplers/trilinear/lod_bias": [0.0]})
    code = ("import sys; from py_harness.__main__ import main; import py_harness.report.site, "
            "py_harness.families.registry, py_harness.families.sweep, py_harness.families.bench_scale; "
            f"rc = main(['sweep', {str(spec)!r}, '--out', {str(tmp_path / 'out')!r}]); "
            "assert rc == 0, rc; assert 'ray' not in sys.modules, 'ray was imported'")
    cp = subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, capture_output=True, text=True, timeout=120)
    assert cp.returncode == 0, cp.stderr[-2000:]
    assert (tmp_path / "out" / "sweep.csv").is_file()


def test_a_bad_sweep_spec_exits_2_with_each_problem_and_writes_nothing(tmp_path, capsys):
    from py_harness.__main__ import main

    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"base": "missing.json", "grid": {"samplers": [1], "/camera/fov_y_deg": []},
                                "combine": "both", "frames": 0, "colour": 1}))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    for pointer in ("/base", "/grid/samplers", "/grid/~1camera~1fov_y_deg", "/combine", "/frames", "/colour"):
        assert f"{spec}: {pointer}: " in err, err
    assert not (tmp_path / "out").exists()


def test_tasks_files_and_errors_come_back_placed_in_order(executor, tmp_path):
    from py_harness.core.cluster import Task

    tasks = [Task("support.cluster_tasks:write_where", {"name": "a.txt"}),
             Task("support.cluster_tasks:fail", {"message": "a bad input"}),
             Task("support.cluster_tasks:write_where", {"name": "b.txt"})]
    got = list(executor.map(tasks))
    assert [o.task for o in got] == tasks
    assert got[1].error == "ValueError: a bad input" and "Traceback" in got[1].traceback
    for o, name in ((got[0], "a.txt"), (got[2], "b.txt")):
        assert o.ok, o.error
        # the worker's folder, named in the value and in the file, is the driver's folder once placed
        assert o.place(tmp_path) == str(tmp_path / "sub" / name)
        assert (tmp_path / "sub" / name).read_text() == f"written in {tmp_path}"


def test_sweep_on_two_workers_is_the_plain_sweep(executor, grid_spec, plain_sweep, tmp_path):
    from py_harness.families import sweep

    summary = sweep.run(sweep.load_spec(grid_spec), tmp_path / "out", executor=executor)
    assert summary["rows"] == 12 and not summary["errors"]
    assert differences(plain_sweep, tmp_path / "out") == []
    workers = {r[-2] for r in table(tmp_path / "out" / "sweep.csv")}
    assert len(workers) == 2, f"both workers should have run tasks: {workers}"


def _registry_chart(*argv):
    """`python -m py_harness chart ARGV --out OUT` run in this process, which must exit 0."""
    def chart(out, ex=None):
        from py_harness.families import registry

        assert registry.run(registry.add_arguments(argparse.ArgumentParser()).parse_args([*argv, "--out", str(out)]),
                            executor=ex) == 0
    return chart


def _compression_chart(out, ex=None):
    """scikit-image's small checkerboard (200²) as the one photo, no crop set (half a minute of
    the quick chart): every encoder on it."""
    from py_harness.families.compression import chart as compression

    compression.run(out, ["checkerboard"], 0.0, [0], gpu=False, crop_pairs=[], executor=ex)


# the antialiasing chart split into renders is the report test's split page (one scene, two
# methods), the filtering chart has a test of its own below; here a part of each chart that
# splits into measurements (tasks of a few renders each)
@pytest.mark.parametrize("chart", [
    pytest.param(_registry_chart("multipass", "--quick", "--part", "tessellation", "--part", "cube seams", "--part", "blend"),
                 id="multipass"),
    pytest.param(_registry_chart("projection", "--quick", "--family", "bias"), id="projection"),
    pytest.param(_compression_chart, id="compression"),
])
def test_chart_on_two_workers_is_the_plain_chart(executor, tmp_path, chart):
    out = tmp_path / "out"  # one folder for both runs: the summary names it
    before = executor.counts["ran"]
    chart(out)
    out.rename(tmp_path / "plain")
    chart(out, executor)
    assert executor.counts["ran"] - before > 2, "the chart should have been split into tasks"
    assert differences(tmp_path / "plain", out) == []


def measure_small_antialiasing(page):
    """A page's measure that splits its chart into tasks (the antialiasing chart on one scene)
    and renders through the page's renderer (on a cluster each render a task of its own)."""
    from py_harness.core.paths import SCENES_DIR
    from py_harness.core.timing import render_timed
    from py_harness.families import antialiasing
    from py_harness.families.blending import stack_scene

    opts = antialiasing.Options.make(page.dir / "chart", True, scenes=["thin_lines"], methods=["none", "fxaa"])
    summary = antialiasing.run(opts, renderer=page.renderer, executor=page.ctx.executor)
    page.table(["method", "FLIP"], [[m["label"], m["flip"]] for m in summary["scenes"][0]["methods"]])
    page.add_headline("fxaa", summary["scenes"][0]["methods"][1]["flip"], "FLIP", 1.0, "ms")
    t = render_timed(page.renderer, stack_scene(4, 0.1), base_dir=SCENES_DIR, workdir=page.dir / "own", name="stack")
    res = page.renderer.render(stack_scene(2, 0.5), stats=False)
    page.gallery([(t.png, f"a stack of layers, pixel {t.linear[4, 4, :3].tolist()}, "
                          f"two layers {res.linear[4, 4, :3].tolist()} {res.srgb[4, 4].tolist()}")])


def test_report_pages_on_two_workers_are_the_plain_pages(executor, renderer, tmp_path, monkeypatch):
    # a cheap page of the quick report (one task) and a page that splits its chart into render
    # tasks and renders its scene in the driver, beside the first page's task, with the ground
    # truth in tiles of 2¹⁴ samples (in one piece in one process); not all of the report: see
    # docs/scale.md for the whole quick report compared the same way
    from py_harness.oracles import ground_truth
    from py_harness.report import site
    from py_harness.report.page import PageSpec
    from py_harness.report.pages import PAGES

    split = PageSpec("split", "A page that splits", "-", "Its chart's renders are tasks.",
                     scenes=("filtering/gravel_plane.json",), chart="antialiasing", measure=measure_small_antialiasing,
                     splits=True)
    specs = [next(s for s in PAGES if s.slug == "texture-spaces"), split]
    out = tmp_path / "out"  # one folder for both runs: the charts' summaries name it
    plain = site.build(out, quick=True, specs=specs, renderer=renderer)
    out.rename(tmp_path / "plain")
    monkeypatch.setattr(ground_truth, "TILE_SAMPLES", 1 << 14)
    ray_run = site.build(out, quick=True, specs=specs, executor=executor)
    assert not any(v.get("errors") for v in plain["pages"].values())
    assert [h["method"] for h in plain["headline"]] == [h["method"] for h in ray_run["headline"]]
    assert differences(tmp_path / "plain", out) == []


def test_a_worker_killed_mid_run_is_restarted_and_every_row_arrives(executor, grid_spec, plain_sweep):
    from py_harness.core.cluster import Blobs
    from py_harness.families import sweep

    spec = sweep.load_spec(grid_spec)
    pids = executor.pids()
    blobs = Blobs()
    rows, killed = [], None
    for got in executor.map(sweep.tasks(spec, blobs), blobs):
        assert got.ok, got.error
        rows += got.value
        if killed is None and got.worker:  # after the first task: kill the other worker, busy with its own
            killed = next(p for p in pids if not got.worker.endswith(f":{p}"))
            os.kill(killed, signal.SIGKILL)
    assert killed is not None
    after = executor.pids()
    assert killed not in after and len(after) == 2, f"the killed worker was not replaced: {pids} -> {after}"
    plain = table(plain_sweep / "sweep.csv")
    assert [(r["index"], r["method"], r["flip"]) for r in rows] == [(int(c[0]), c[3], float(c[4])) for c in plain]


def test_an_interrupted_sweep_resumes_without_redoing_finished_tasks(executor, grid_spec, plain_sweep, tmp_path):
    from py_harness.families import sweep

    spec_path = grid_spec
    out = tmp_path / "out"
    # the driver (in this process, no Ray) killed once a few tasks are stored
    proc = subprocess.Popen([sys.executable, "-m", "py_harness", "sweep", str(spec_path), "--out", str(out)],
                            cwd=REPO_ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while len(list((out / ".tasks").rglob("*.pkl"))) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    stored = len(list((out / ".tasks").rglob("*.pkl")))
    assert 2 <= stored < 6, f"{stored} tasks were stored before the kill"
    assert not (out / "sweep.csv").exists(), "an interrupted sweep must not leave a table that looks complete"
    before = dict(executor.counts)
    summary = sweep.run(sweep.load_spec(spec_path), out, executor=executor)
    ran = executor.counts["ran"] - before.get("ran", 0)
    cached = executor.counts["cached"] - before.get("cached", 0)
    assert (cached, ran) == (stored, 6 - stored)
    assert summary["rows"] == 12
    assert differences(plain_sweep, out) == []


def test_a_bad_variant_is_reported_and_the_rest_run(executor, tmp_path):
    from py_harness.core.scenes import load_scene
    from py_harness.families import sweep

    quad = load_scene(GRAVEL)["objects"][0]["mesh"]
    sphere = {"sphere": {"radius": 0.5, "segments": 8, "rings": 4}}
    # variant 1: a value the renderer refuses (its rows say where); variant 3: a mesh the NumPy
    # ground truth does not model (the whole task fails: its rows carry the task's error)
    grid = {"/samplers/trilinear/lod_bias": [0.0, "bogus", 1.0, 0.5], "/objects/0/mesh": [quad, quad, quad, sphere]}
    summary = sweep.run(sweep.load_spec(write_spec(tmp_path, grid, combine="zip")), tmp_path / "out", executor=executor)
    rows = table(tmp_path / "out" / "sweep.csv")
    assert [r[0] for r in rows] == ["0", "0", "1", "1", "2", "2", "3", "3"]
    bad = {(e["index"], e["method"]): e["error"] for e in summary["errors"]}
    assert sorted(bad) == [(1, "4x aniso"), (1, "trilinear"), (3, "4x aniso"), (3, "trilinear")]
    assert all(bad[1, m].startswith("/samplers/trilinear/lod_bias: ") for m in ("trilinear", "4x aniso")), bad
    assert all(bad[3, m].startswith("Unsupported: ") for m in ("trilinear", "4x aniso")), bad
    assert all(float(r[4]) > 0 for r in rows if r[0] in ("0", "2")), "the good variants are scored"


def test_a_sweep_of_1e5_variants_is_pulled_a_window_at_a_time(executor, tmp_path):
    # constant memory: the variants are made as the workers take them, never listed
    from py_harness.core.cluster import Blobs
    from py_harness.families import sweep

    grid = {"/samplers/trilinear/lod_bias": [i / 1000 for i in range(1000)], "/camera/eye/1": [0.2 + i / 100 for i in range(100)]}
    spec = sweep.load_spec(write_spec(tmp_path, grid, max_side=16, gt_samples=1, methods={"trilinear": {}}))
    assert spec.variants == 100_000
    pulled = 0

    def counted(tasks):
        nonlocal pulled
        for t in tasks:
            pulled += 1
            yield t

    blobs = Blobs()
    outcomes = executor.map(counted(sweep.tasks(spec, blobs)), blobs)
    first = [next(outcomes) for _ in range(3)]
    assert [o.task.args["index"] for o in first] == [0, 1, 2] and all(o.ok for o in first)
    assert pulled <= 3 + executor.window, f"{pulled} variants made for 3 outcomes"
    outcomes.close()


def test_ground_truth_tiles_on_two_workers_are_the_whole_image(executor):
    from py_harness.core.scenes import fit, load_scene
    from py_harness.oracles import ground_truth

    scene = fit(load_scene(GRAVEL), 40)
    whole = ground_truth.render(scene, base_dir=GRAVEL.parent, k=3)
    tiles = ground_truth.tile_tasks(scene, base_dir=GRAVEL.parent, k=3, tile_samples=40 * 9 * 3)  # 3 rows a tile
    assert len(tiles) == 14, len(tiles)  # 40 rows: 13 tiles of 3 and one of 1
    got = list(executor.map(tiles))
    assert all(o.ok for o in got), [o.error for o in got if not o.ok]
    assert len({o.worker for o in got}) == 2, "both workers should have computed tiles"
    img = ground_truth.assemble([o.value for o in got])
    assert img.dtype == whole.dtype and img.tobytes() == whole.tobytes()


def test_a_sweep_with_its_ground_truth_in_tiles_is_the_plain_sweep(executor, grid_spec, plain_sweep, tmp_path):
    # the plain sweep computes each variant's ground truth inside its task; here every one is
    # 32 × 16 pixels × 2² samples, cut into tiles of 2 rows, put together and scored in the driver
    from py_harness.families import sweep

    summary = sweep.run(sweep.load_spec(grid_spec), tmp_path / "out", executor=executor, tile_samples=32 * 4 * 2)
    assert summary["rows"] == 12 and not summary["errors"]
    assert executor.counts["ran"] >= 6 * 9, "the ground truths should have been tiles of their own"
    assert differences(plain_sweep, tmp_path / "out") == []


def test_the_filtering_chart_split_into_renders_and_tiles_is_the_plain_chart(executor, tmp_path):
    # one scene with the NumPy ground truth (in tiles of 2¹⁶ samples: 5 of them at k=8) and one
    # with the renderer's reference, two methods (the tiles against the whole image: the two
    # tests above)
    from py_harness.families.filtering import chart

    def opts(out):
        return chart.Options.make(out, True, scenes=["gravel_plane", "cylinder_brick"],
                                  methods=["trilinear", "nearest"], tile_samples=1 << 16)

    out = tmp_path / "out"  # one folder for both runs: the summary names it
    chart.run(opts(out))
    out.rename(tmp_path / "plain")
    summary = chart.run(opts(out), executor=executor)
    assert [s["ground_truth"]["kind"] for s in summary["scenes"]] == ["renderer_reference", "numpy"]
    assert differences(tmp_path / "plain", out) == []


def test_short_tasks_go_in_bundles_and_come_back_in_order(executor):
    # 400 tasks of no time: after the first (one a call, until a task's time is known) they go
    # in bundles, so far fewer calls than tasks; each outcome is its own task's, in order. How
    # many calls depends on how long the queue is when a worker frees, so on the machine's load
    # (43 measured beside the rest of the suite on two busy cores); one task a call is 400.
    from py_harness.core.cluster import Task

    tasks = [Task("support.cluster_tasks:nap", {"i": i, "seconds": 0.0}) for i in range(400)]
    calls = executor.counts["calls"]
    got = list(executor.map(tasks))
    assert [o.value for o in got] == list(range(400)) and [o.task for o in got] == tasks
    assert executor.counts["calls"] - calls < 100, f"{executor.counts['calls'] - calls} calls for 400 tasks"


def test_maps_run_at_once_all_complete_in_order(executor):
    # the report maps its long page tasks (priority -1, one at a time per worker) beside the
    # short renders of the pages that split their charts, from threads of the driver
    import threading

    from py_harness.core.cluster import Task

    short = [Task("support.cluster_tasks:nap", {"i": i, "seconds": 0.02}) for i in range(30)]
    long = [Task("support.cluster_tasks:nap", {"i": 100 + i, "seconds": 0.1}) for i in range(3)]
    short_done: list[int] = []
    started = threading.Event()

    def shorts():
        for o in executor.map(short, depth=2):
            short_done.append(o.value)
            started.set()

    t = threading.Thread(target=shorts)
    t.start()
    started.wait(60)
    got = [o.value for o in executor.map(long, depth=1, priority=-1)]
    t.join(60)
    assert got == [100, 101, 102] and short_done == list(range(30))
    assert executor._load == [0, 0] and not executor._maps, "the finished maps still count as load"


def test_a_free_place_goes_to_the_map_of_the_lowest_priority():
    # RayExecutor's rule, on its own (no cluster): actor 0 runs one short task; a long-task map
    # (priority -1, depth 1) and a short-task map (priority 0, depth 2) both have tasks waiting
    from types import SimpleNamespace

    from py_harness.core.cluster import RayExecutor

    long, short = object(), object()
    ex = SimpleNamespace(QUEUED=2, _load=[1, 2], _maps={long: (-1, 1, [0, 0], ["waiting"]),
                                                      short: (0, 2, [1, 2], ["waiting"])})
    may = RayExecutor._may_take
    assert may(ex, long, 0) and not may(ex, short, 0), "the place on actor 0 is the long map's"
    assert not may(ex, long, 1) and not may(ex, short, 1), "actor 1 is full"
    ex._maps[long] = (-1, 1, [1, 0], ["waiting"])  # the long map has its one task on actor 0 already
    assert not may(ex, long, 0) and may(ex, short, 0), "a place the long map cannot use is the short map's"
    ex._maps[long] = (-1, 1, [0, 0], [])  # nothing waiting: it wants no place
    assert may(ex, short, 0)
