"""``python -m py_harness bench scale [--tasks N] [--quick]``: how the harness scales on Ray.

One fixed batch of render tasks (the foundation scene at 64², one LOD bias per task, so no two
are the same request) run four ways, in one process: in this process without Ray (the
baseline), on 1 and on 2 workers of one local cluster, alternately (each worker one CPU slot,
lavapipe's threads split between the workers as ``--workers`` does), and on Ray's simulated multi-node cluster
(``ray.cluster_utils.Cluster``: two nodes of one CPU each on this machine). Ray's overhead per
task is measured with empty tasks (a round trip through an actor) against the same in this
process. Each run of the batch also says where the CPU went, per task: the driver's, the
workers' and the whole machine's (from /proc: what the cores did, whoever was busy), which a
shared machine disturbs less than the wall times. From those, the model of docs/scale.md: the full
report and a 10⁵-variant sweep on 8 and 64 machines. Everything goes to ``scale.json``."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from ..core.cluster import Executor, LocalExecutor, RayExecutor, Task, worker_env
from ..core.paths import SCENES_DIR
from ..core.scenes import fit, load_scene, variant
from ..core.timing import render_timed


def render_task(ctx, *, scene: dict) -> float:
    """One render of ``scene`` (its files are absolute paths); its wall time in ms."""
    t = render_timed(ctx.renderer, scene, base_dir=ctx.out, workdir=ctx.out / ".work", name="r", frames=1,
                     keep_png=False)
    return float(t.median_wall_ms or 0.0)


def empty_task(ctx, *, i: int) -> None:
    """Nothing: a round trip's cost."""
    return None


def node_task(ctx, *, i: int) -> str:
    """The Ray node this task ran on."""
    import ray

    return ray.get_runtime_context().get_node_id()


def batch(n: int, side: int = 64) -> list[Task]:
    path = SCENES_DIR / "filtering" / "gravel_plane.json"
    base = fit(load_scene(path), side)
    base["textures"]["gravel"]["file"] = str((path.parent / base["textures"]["gravel"]["file"]).resolve())
    return [Task("py_harness.families.bench_scale:render_task",
                 {"scene": variant(base, {"/samplers/trilinear/lod_bias": round(-2 + 4 * i / n, 6)})}) for i in range(n)]


def _time(ex: Executor, tasks: list[Task]) -> float:
    list(ex.map(tasks[:2]))  # warm: every worker's renderer started, the pipelines compiled
    t0 = time.perf_counter()
    outs = list(ex.map(tasks))
    secs = time.perf_counter() - t0
    bad = [o.error for o in outs if not o.ok]
    if bad:
        raise RuntimeError(f"{len(bad)} task(s) failed: {bad[0]}")
    return secs


def _one_by_one(ex: Executor, tasks: list[Task]) -> float:
    """Seconds for ``tasks`` sent one at a time, each waited for: the round trip, nothing overlapped."""
    list(ex.map(tasks[:2]))
    t0 = time.perf_counter()
    for t in tasks:
        list(ex.map([t]))
    return time.perf_counter() - t0


REPEATS = 3  # each measurement's median; the runs compared alternate, so that they see the same load


def _cpu_s(pid: int) -> float:
    """CPU seconds (user + system) a process has used, from /proc (0 where there is none)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _busy_s() -> float:
    """CPU seconds the whole machine has been busy (every process, this one's neighbours too)."""
    try:
        with open("/proc/stat") as fh:
            v = [int(x) for x in fh.readline().split()[1:]]
    except OSError:
        return 0.0
    return (sum(v) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")


def _where_cpu_goes(run, pids: Sequence[int], tasks: int) -> tuple[float, dict]:
    """``run()``'s seconds and its CPU per task in ms: the driver (this process), the workers,
    and the machine as a whole (the rest: Ray's daemons, and anything else running)."""
    before = (_cpu_s(os.getpid()), [_cpu_s(p) for p in pids], _busy_s())
    secs = run()
    driver = _cpu_s(os.getpid()) - before[0]
    workers = sum(_cpu_s(p) for p in pids) - sum(before[1])
    busy = _busy_s() - before[2]
    return secs, {"driver_ms_per_task": 1000 * driver / tasks, "workers_ms_per_task": 1000 * workers / tasks,
                  "machine_ms_per_task": 1000 * busy / tasks, "machine_busy_cores": busy / secs if secs else 0.0}


def _alternating(cores: int, tasks: list[Task], empty: list[Task], local: LocalExecutor) -> tuple[dict, dict, dict]:
    """One local cluster with room for a 1-worker and a 2-worker executor (three CPU slots, one
    per actor; only one executor works at a time): the batch on 1 worker, on 2 and in this
    process, alternately, REPEATS times, and the empty tasks' round trips; (the 1-worker run, the
    2-worker run, the pairs' ratios)."""
    import ray

    one: dict = {"what": "local Ray cluster", "workers": 1, "LP_NUM_THREADS": worker_env(1, cores)["LP_NUM_THREADS"]}
    two: dict = {"what": "local Ray cluster", "workers": 2, "LP_NUM_THREADS": worker_env(2, cores)["LP_NUM_THREADS"]}
    ray.init(num_cpus=3, include_dashboard=False, log_to_driver=False, runtime_env={"env_vars": worker_env(2, cores)})
    try:
        t0 = time.perf_counter()
        with RayExecutor(workers=1, init=False, actor_env=worker_env(1, cores)) as ex1, \
                RayExecutor(workers=2, init=False, actor_env=worker_env(2, cores)) as ex2:
            pids = {"one": ex1.pids(), "two": ex2.pids(), "local": []}  # once they answer, the actors are up
            one["actors_start_s"] = two["actors_start_s"] = time.perf_counter() - t0
            got: dict[str, list[float]] = {}
            cpu: dict[str, list[dict]] = {}
            for _ in range(REPEATS):
                for name, ex_, fn, batch_ in (("one", ex1, _time, tasks), ("two", ex2, _time, tasks),
                                              ("local", local, _time, tasks),
                                              ("empty_one_by_one", ex1, _one_by_one, empty),
                                              ("local_empty_one_by_one", local, _one_by_one, empty),
                                              ("empty", ex1, _time, empty), ("local_empty", local, _time, empty)):
                    if name in pids:
                        secs, c = _where_cpu_goes(lambda: fn(ex_, batch_), pids[name], len(batch_))
                        cpu.setdefault(name, []).append(c)
                    else:
                        secs = fn(ex_, batch_)
                    got.setdefault(name, []).append(secs)
    finally:
        ray.shutdown()
    med = {k: float(np.median(v)) for k, v in got.items()}
    cpu_med = {k: {m: float(np.median([c[m] for c in v])) for m in v[0]} for k, v in cpu.items()}
    one.update(seconds=med["one"], seconds_runs=got["one"], tasks_per_s=len(tasks) / med["one"], cpu=cpu_med["one"])
    two.update(seconds=med["two"], seconds_runs=got["two"], tasks_per_s=len(tasks) / med["two"], cpu=cpu_med["two"])
    extra = {"local_seconds": med["local"], "local_seconds_runs": got["local"], "local_cpu": cpu_med["local"],
             "speedup_2_vs_1_pairs": [a / b for a, b in zip(got["one"], got["two"])],
             **{f"{k}_seconds": v for k, v in med.items() if "empty" in k}}
    return one, two, extra


def run(out: Path, *, tasks: int = 200, side: int = 64, quick: bool = False, report_json: Path | None = None,
        report_groups: list[list[str]] | None = None, split_pages: Sequence[str] = ()) -> dict:
    """The measurements and the model; ``report_json`` (a report's page times),
    ``report_groups`` (its pages as the cluster's tasks) and ``split_pages`` (those whose renders
    are tasks of their own) for the model of the report."""
    import ray
    from ray.cluster_utils import Cluster

    out.mkdir(parents=True, exist_ok=True)
    n = max(20, tasks // 4) if quick else tasks
    todo = batch(n, side)
    empty = [Task("py_harness.families.bench_scale:empty_task", {"i": i}) for i in range(2 * n)]
    cores = os.cpu_count() or 1
    load_before = os.getloadavg()
    with LocalExecutor() as local:
        one, two, ext = _alternating(cores, todo, empty, local)
    runs = [{"workers": 0, "what": "this process, no Ray", "seconds": ext["local_seconds"],
             "seconds_runs": ext["local_seconds_runs"], "tasks_per_s": n / ext["local_seconds"], "cpu": ext["local_cpu"]},
            one, two]
    # Ray's own multi-node test cluster: a head and a second node, one CPU each, on this machine
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    cluster.add_node(num_cpus=1)
    try:
        ray.init(address=cluster.address, log_to_driver=False, runtime_env={"env_vars": worker_env(2, cores)})
        with RayExecutor(workers=2, init=False) as ex:
            nodes = {o.value for o in ex.map(Task("py_harness.families.bench_scale:node_task", {"i": i}) for i in range(8))}
            secs = float(np.median([_time(ex, todo) for _ in range(REPEATS)]))
        runs.append({"what": "simulated 2-node cluster (ray.cluster_utils)", "workers": 2, "nodes": len(ray.nodes()),
                     "seconds": secs, "tasks_per_s": n / secs, "nodes_that_ran_tasks": len(nodes)})
    finally:
        ray.shutdown()
        cluster.shutdown()
    # what Ray adds to a task: its round trip (submit, run on the actor, result back) over the
    # same empty task in this process, one at a time; and, pipelined, its cost to throughput
    overhead_ms = 1000 * (ext["empty_one_by_one_seconds"] - ext["local_empty_one_by_one_seconds"]) / len(empty)
    pipelined_ms = 1000 * (ext["empty_seconds"] - ext["local_empty_seconds"]) / len(empty)
    render_overhead_ms = 1000 * (one["seconds"] - ext["local_seconds"]) / n
    result = {
        "tasks": n, "side": side, "cores": cores, "platform": platform.platform(), "load_average_before": load_before,
        "load_average": os.getloadavg(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "runs": runs,
        "repeats": REPEATS, "overhead_ms_per_task": overhead_ms, "overhead_ms_per_task_pipelined": pipelined_ms,
        "round_trip_ms": {"ray": 1000 * ext["empty_one_by_one_seconds"] / len(empty),
                          "this_process": 1000 * ext["local_empty_one_by_one_seconds"] / len(empty)},
        "overhead_ms_per_render_task": render_overhead_ms,
        "speedup_2_vs_1": two["tasks_per_s"] / one["tasks_per_s"],
        "speedup_2_vs_1_pairs": ext["speedup_2_vs_1_pairs"],
        "ms_per_render_task_1_worker": 1000 * one["seconds"] / n,
    }
    result["model"] = predictions(result, report_json, report_groups or [], split_pages)
    (out / "scale.json").write_text(json.dumps(result, indent=2), encoding="utf-8")
    return result


MACHINES = (8, 64)


def predictions(r: dict, report_json: Path | None, report_groups: list[list[str]], split_pages: Sequence[str] = ()) -> dict:
    """The model's times on 8 and 64 machines like this one, from this run's measurements and
    (for the report) the page times of a report run (its report.json)."""
    one = next(x for x in r["runs"] if x.get("workers") == 1)
    two = next(x for x in r["runs"] if x.get("workers") == 2 and x["what"] == "local Ray cluster")
    multi = next(x for x in r["runs"] if "simulated" in x["what"])
    per_machine = two["tasks_per_s"] / one["tasks_per_s"] / 2  # how well the cores of one machine add up
    across = multi["tasks_per_s"] / two["tasks_per_s"]  # what crossing nodes costs, relative to one node
    eff = per_machine * min(1.0, across)
    per_task = 1000 / one["tasks_per_s"]  # ms per render task on one worker, Ray included
    out = {"efficiency_per_machine": per_machine, "efficiency_across_nodes": across, "ms_per_render_task": per_task,
           "sweep_1e5_render_tasks_s": {m: model(per_task, eff, 0.0, m, r["cores"], 100_000) for m in MACHINES}}
    if report_json is not None and Path(report_json).is_file():
        rep = json.loads(Path(report_json).read_text(encoding="utf-8"))
        secs = {k: v.get("seconds", 0.0) for k, v in rep["pages"].items()}
        groups = [[s for s in g if s in secs] for g in report_groups if not set(g) & set(split_pages)]
        groups = [g for g in groups if g]
        spread = sum(secs.get(s, 0.0) for s in split_pages)
        out["report"] = {"from": str(report_json), "quick": rep.get("quick"), "seconds_one_process": sum(secs.values()),
                         "split_pages_s": spread,
                         "longest_task_s": max((sum(secs[x] for x in g) for g in groups), default=0.0),
                         "seconds_on": {str(w): report_model(secs, groups, w, spread) / eff
                                        for w in (2, *(m * r["cores"] for m in MACHINES))}}
    return out


def model(per_task_ms: float, efficiency: float, overhead_ms: float, machines: int, cores: int, tasks: int) -> float:
    """Seconds for ``tasks`` independent tasks on ``machines`` × ``cores`` workers, each machine
    ``efficiency`` × its cores as fast as one worker, with Ray's overhead per task."""
    return tasks * (per_task_ms + overhead_ms) / 1000 / (machines * cores * efficiency)


def report_model(page_seconds: dict[str, float], groups: list[list[str]], workers: int, spread: float = 0.0) -> float:
    """The report's wall time on ``workers`` workers: its page groups (one task each) longest
    first, each on the worker that is free first, and ``spread`` seconds of the pages that split
    into small tasks filling the workers' idle time (their tasks are short next to a page)."""
    loads = [0.0] * workers
    for g in sorted(groups, key=lambda g: -sum(page_seconds.get(s, 0) for s in g)):
        i = int(np.argmin(loads))
        loads[i] += sum(page_seconds.get(s, 0) for s in g)
    return max(max(loads), (sum(loads) + spread) / workers)


def summary(r: dict) -> str:
    lines = [f"{r['tasks']} render tasks (foundation scene, {r.get('side', 64)}²) on {r['cores']} cores, load average "
             f"{', '.join(f'{x:.1f}' for x in r['load_average_before'])} before, "
             f"{', '.join(f'{x:.1f}' for x in r['load_average'])} after:"]
    for x in r["runs"]:
        extra = f", LP_NUM_THREADS={x['LP_NUM_THREADS']}" if "LP_NUM_THREADS" in x else ""
        lines.append(f"  {x['what']}, {x['workers']} worker(s){extra}: {x['seconds']:.2f} s, "
                     f"{x['tasks_per_s']:.1f} tasks/s")
        if "cpu" in x:
            c = x["cpu"]
            lines.append(f"    CPU per task: driver {c['driver_ms_per_task']:.2f} ms, workers {c['workers_ms_per_task']:.2f} ms, "
                         f"the machine {c['machine_ms_per_task']:.2f} ms ({c['machine_busy_cores']:.2f} cores busy)")
    lines.append(f"2 workers against 1: {r['speedup_2_vs_1']:.2f}× (medians); alternating pairs: "
                 + ", ".join(f"{v:.2f}×" for v in r["speedup_2_vs_1_pairs"]))
    lines.append(f"Ray's overhead per task (1 worker against this process): {r['overhead_ms_per_task']:.2f} ms "
                 f"round trip of an empty task ({r['round_trip_ms']['ray']:.2f} ms against "
                 f"{r['round_trip_ms']['this_process']:.2f} ms); pipelined {r['overhead_ms_per_task_pipelined']:.2f} ms per empty task, "
                 f"{r['overhead_ms_per_render_task']:.2f} ms per render task (below zero where the driver's work overlaps "
                 f"the worker's)")
    m = r["model"]
    lines.append(f"model: per-machine efficiency {m['efficiency_per_machine']:.2f}, across nodes "
                 f"{m['efficiency_across_nodes']:.2f}; 10⁵ render tasks: " +
                 ", ".join(f"{k} machines {v:.0f} s" for k, v in m["sweep_1e5_render_tasks_s"].items()))
    if "report" in m:
        rep = m["report"]
        lines.append(f"report ({'quick' if rep['quick'] else 'full'}, {rep['seconds_one_process']:.0f} s of pages in one "
                     f"process; longest task {rep['longest_task_s']:.0f} s): " +
                     ", ".join(f"{w} workers {v:.0f} s" for w, v in rep["seconds_on"].items()))
    return "\n".join(lines)
