"""Work split into tasks, run in this process or on a Ray cluster (``--workers N`` / ``--ray ADDRESS``).

A :class:`Task` names a function (``"module:function"``, imported where it runs, so this module
imports nothing above ``core``) and carries its inputs: JSON arguments, and the digests of the
files it needs, whose bytes travel through Ray's object store (:class:`Blobs`), not a shared
file system. The function gets a :class:`TaskContext`: a warm :class:`~.renderer.Renderer`
(one per worker, kept across tasks), an empty output folder (the worker's, emptied after each task) and the files by digest. What it
returns and the files it wrote under ``ctx.out`` come back as an :class:`Outcome`, which the
driver places under its own output folder.

An executor's ``map`` yields outcomes in the order of the tasks, whatever order they finish in,
holding at most a window of them: a sweep of 10⁵ tasks runs in constant memory. With a store
folder each outcome is written atomically under a hash of its task's inputs (and of the code
that runs it), and a task whose outcome is there is not run again: a run interrupted and started
again resumes. A task that raises is an outcome with its error; the others go on.

Ray is imported only by :class:`RayExecutor`: without ``--workers``/``--ray`` nothing imports it.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import hashlib
import importlib
import json
import os
import pickle
import shutil
import tempfile
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

from .paths import REPO_ROOT, SCENES_DIR
from .renderer import Renderer, RenderError, RenderResult

# how many times a task is tried again when its worker dies under it (kill -9, out of memory)
WORKER_RETRIES = 3
# short tasks go to a worker in bundles of about this many seconds (at most MAX_BUNDLE tasks)
BUNDLE_S = 0.05
MAX_BUNDLE = 32
QUEUED_PER_ACTOR = 2  # calls given to an actor at once, of all maps (one runs, one waits)


@dataclass(frozen=True)
class Task:
    """A function and its inputs. ``fn``: ``"module:function"``, called as
    ``fn(ctx, **args)``; ``args``: JSON data; ``blobs``: digests (:class:`Blobs`) of the
    files it reads through ``ctx.blob``; ``label``: what progress bars and errors call it."""

    fn: str
    args: Mapping[str, Any]
    blobs: tuple[str, ...] = ()
    label: str = ""

    def key(self, salt: str = "") -> str:
        blob = json.dumps({"fn": self.fn, "args": self.args, "blobs": sorted(self.blobs), "salt": salt},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:32]


@dataclass
class Outcome:
    """What a task produced: its value, the files it wrote (path relative to its output
    folder → bytes), or its error (the exception's last line and traceback)."""

    task: Task
    value: Any = None
    files: dict[str, bytes] = field(default_factory=dict)
    error: str | None = None
    traceback: str = ""
    seconds: float = 0.0
    worker: str = ""
    cached: bool = False

    @property
    def ok(self) -> bool:
        return self.error is None

    def place(self, out: Path) -> Any:
        """Write the task's files under ``out``; its value with the worker's output folder in
        every string replaced by ``out``."""
        out = Path(out)
        for rel, data in self.files.items():
            p = out / rel
            if rel.endswith("/"):
                p.mkdir(parents=True, exist_ok=True)
                continue
            p.parent.mkdir(parents=True, exist_ok=True)
            _write_atomic(p, data.replace(_OUT_TOKEN.encode(), str(out).encode()))
        return relocate(self.value, _OUT_TOKEN, str(out))


_OUT_TOKEN = "\x00task-out\x00"  # what the worker's output folder is called in a value in transit


def relocate(value: Any, old: str, new: str) -> Any:
    """``value`` with ``old`` replaced by ``new`` in every string and path it holds."""
    if isinstance(value, str):
        return value.replace(old, new)
    if isinstance(value, Path):
        return Path(str(value).replace(old, new))
    if isinstance(value, dict):
        return {relocate(k, old, new): relocate(v, old, new) for k, v in value.items()}
    if isinstance(value, list):
        return [relocate(v, old, new) for v in value]
    if isinstance(value, tuple) and not hasattr(value, "_fields"):
        return tuple(relocate(v, old, new) for v in value)
    if hasattr(value, "__dataclass_fields__") and not isinstance(value, type):
        import dataclasses

        return dataclasses.replace(value, **{f.name: relocate(getattr(value, f.name), old, new)
                                             for f in dataclasses.fields(value) if f.init})
    return value


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class Blobs:
    """The files tasks read, by the SHA-256 of their bytes (the driver's side)."""

    def __init__(self):
        self.data: dict[str, bytes] = {}
        self.names: dict[str, str] = {}

    def add_file(self, path: Path | str) -> str:
        data = Path(path).read_bytes()
        digest = hashlib.sha256(data).hexdigest()
        self.data.setdefault(digest, data)
        self.names.setdefault(digest, Path(path).name)
        return digest


class TaskContext:
    """What a task function gets: ``renderer`` (the worker's, warm), ``out`` (an empty folder
    whose files go back with the outcome) and ``blob(digest)`` (a local copy of a file)."""

    def __init__(self, renderer_factory: Callable[[], Renderer], out: Path, blob_dir: Path,
                 fetch: Callable[[str], bytes], names: Mapping[str, str]):
        self._renderer_factory = renderer_factory
        self.out = out
        self._blob_dir = blob_dir
        self._fetch = fetch
        self._names = names

    @property
    def renderer(self) -> Renderer:
        return self._renderer_factory()

    def blob(self, digest: str) -> Path:
        """The file with this digest on this worker (fetched once, then kept)."""
        suffix = Path(self._names.get(digest, "")).suffix
        p = self._blob_dir / f"{digest}{suffix}"
        if not p.is_file():
            self._blob_dir.mkdir(parents=True, exist_ok=True)
            _write_atomic(p, self._fetch(digest))
        return p

    def local(self, value: Any) -> Any:
        """``value`` (a scene, say) with every ``"blob:<digest>"`` string in it replaced by the
        path of that file on this worker (:func:`blob_ref` makes them)."""
        if isinstance(value, str) and value.startswith(BLOB_PREFIX):
            return str(self.blob(value[len(BLOB_PREFIX):]))
        if isinstance(value, dict):
            return {k: self.local(v) for k, v in value.items()}
        if isinstance(value, list):
            return [self.local(v) for v in value]
        return value


BLOB_PREFIX = "blob:"  # a file in a task's arguments, named by the digest of its bytes (TaskContext.local)


def blob_ref(digest: str) -> str:
    """How a task's arguments name the file with this digest (see :meth:`TaskContext.local`)."""
    return BLOB_PREFIX + digest


def resolve(fn: str) -> Callable:
    module, _, name = fn.partition(":")
    return getattr(importlib.import_module(module), name)


def execute(task: Task, renderer_factory: Callable[[], Renderer], blob_dir: Path, fetch: Callable[[str], bytes],
            names: Mapping[str, str], worker: str, out: Path) -> Outcome:
    """Run one task with ``out`` as its output folder (empty: one folder per worker, emptied after
    each task, as a fresh temporary folder per task cost more than a short task); its outcome (an
    exception becomes its error)."""
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    try:
        ctx = TaskContext(renderer_factory, out, blob_dir, fetch, names)
        value = resolve(task.fn)(ctx, **task.args)
        # hidden files are the task's scratch (as they are a chart's): they stay behind; a folder
        # goes as "name/" (empty ones too); the folder's own name in a file (a chart's summary
        # names its output folder) travels as a token that the driver replaces by its folder
        files = {p.relative_to(out).as_posix() + ("/" if p.is_dir() else ""):
                 b"" if p.is_dir() else p.read_bytes().replace(str(out).encode(), _OUT_TOKEN.encode())
                 for p in sorted(out.rglob("*"))
                 if not any(q.startswith(".") for q in p.relative_to(out).parts)} if _any(out) else {}
        return Outcome(task, relocate(value, str(out), _OUT_TOKEN), files, seconds=time.perf_counter() - t0,
                       worker=worker)
    except Exception as e:  # the task failed for its input: reported, the run goes on
        msg = e.message if isinstance(e, RenderError) else str(e)
        return Outcome(task, error=relocate(f"{type(e).__name__}: {msg}".strip(), str(out), "<task out>"),
                       traceback=traceback.format_exc(), seconds=time.perf_counter() - t0, worker=worker)
    finally:
        _empty(out)


def _any(folder: Path) -> bool:
    with os.scandir(folder) as it:
        return next(it, None) is not None


def _empty(folder: Path) -> None:
    """Remove what is in ``folder`` (the folder stays)."""
    folder.mkdir(parents=True, exist_ok=True)
    with os.scandir(folder) as it:
        for e in it:
            if e.is_dir(follow_symlinks=False):
                shutil.rmtree(e.path, ignore_errors=True)
            else:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(e.path)


def code_fingerprint() -> str:
    """A hash of the harness's sources, the files under scenes/ (their size and time: the chart
    and report tasks read them there) and the renderer binary (size and time): part of every
    task's key, so a store is not reused by a changed program or scene."""
    h = hashlib.sha256()
    for p in sorted((REPO_ROOT / "py_harness").rglob("*.py")):
        h.update(p.relative_to(REPO_ROOT).as_posix().encode())
        h.update(p.read_bytes())
    for p in sorted(SCENES_DIR.rglob("*")):
        if p.is_file():
            st = p.stat()
            h.update(f"{p.relative_to(SCENES_DIR).as_posix()}:{st.st_size}:{st.st_mtime_ns}".encode())
    try:
        from .renderer import find_binary

        st = find_binary(build=False).stat()
        h.update(f"{st.st_size}:{st.st_mtime_ns}".encode())
    except FileNotFoundError:
        pass
    return h.hexdigest()[:16]


class Store:
    """Finished outcomes, one file per task under ``<folder>/<key[:2]>/<key>.pkl``, each
    written atomically (a run killed mid-write leaves no half file)."""

    def __init__(self, folder: Path, salt: str):
        self.folder = Path(folder)
        self.salt = salt

    def path(self, task: Task) -> Path:
        k = task.key(self.salt)
        return self.folder / k[:2] / f"{k}.pkl"

    def get(self, task: Task) -> Outcome | None:
        p = self.path(task)
        if not p.is_file():
            return None
        with open(p, "rb") as fh:
            got = pickle.load(fh)
        got.cached = True
        return got

    def put(self, outcome: Outcome) -> None:
        p = self.path(outcome.task)
        p.parent.mkdir(parents=True, exist_ok=True)
        _write_atomic(p, pickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL))


class Executor:
    """Runs tasks; ``map`` yields their outcomes in the tasks' order."""

    workers = 1
    counts: collections.Counter
    _info: dict | None = None

    def info(self) -> dict:
        """The ``info`` of the renderer the tasks run on (adapter, vocabulary), asked once (the
        charts ask it of an executor as of a renderer)."""
        if self._info is None:
            got, = self.map([Task("py_harness.core.cluster:info_task", {}, label="renderer info")])
            if not got.ok:
                raise TaskFailed(got)
            self._info = got.value
        return self._info

    def map(self, tasks: Iterable[Task], blobs: Blobs | None = None, *, store: Path | None = None,
            depth: int = 2, priority: int = 0) -> Iterator[Outcome]:
        """The outcomes of ``tasks`` in their order. ``store``: the folder of finished outcomes
        (read first, written as they come); ``depth``: tasks queued per worker (2 keeps a worker
        busy between short tasks; 1 balances few long ones); ``priority``: among maps run at once
        (from threads), a lower one's tasks go first."""
        blobs = blobs or Blobs()
        st = Store(store, code_fingerprint()) if store is not None else None
        for task, got in self._run(self._cached(tasks, st), blobs, depth, priority):
            if st is not None and not got.cached and (got.ok or not got.traceback.startswith("worker died")):
                st.put(got)
            self.counts["cached" if got.cached else "ran"] += 1
            yield got

    @staticmethod
    def _cached(tasks: Iterable[Task], st: Store | None) -> Iterator[tuple[Task, Outcome | None]]:
        for t in tasks:
            yield t, (st.get(t) if st is not None else None)

    def _run(self, items: Iterator[tuple[Task, Outcome | None]], blobs: Blobs, depth: int,
             priority: int = 0) -> Iterator[tuple[Task, Outcome]]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class LocalExecutor(Executor):
    """Every task in this process, one after the other, on one renderer."""

    def __init__(self, renderer: Renderer | None = None):
        self._renderer = renderer
        self._own = renderer is None
        self._scratch = Path(tempfile.mkdtemp(prefix="footprint-local-"))
        self.counts = collections.Counter()

    def renderer(self) -> Renderer:
        if self._renderer is None:
            self._renderer = Renderer()
        return self._renderer

    def _run(self, items, blobs, depth, priority=0):
        for task, got in items:
            if got is None:
                got = execute(task, self.renderer, self._scratch / "blobs", blobs.data.__getitem__, blobs.names,
                              "local", self._scratch / "out")
            yield task, got

    def close(self) -> None:
        if self._own and self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        shutil.rmtree(self._scratch, ignore_errors=True)


def given_or_local(executor: Executor | None, renderer: Renderer | None = None):
    """A context for ``with``: ``executor`` left open after the block (its owner closes it), or a
    LocalExecutor on ``renderer`` closed after it (as ``renderer.shared_or_own`` is for renderers)."""
    return contextlib.nullcontext(executor) if executor is not None else LocalExecutor(renderer)


def worker_env(workers: int, cores: int | None = None) -> dict[str, str]:
    """The environment of a local cluster's workers: lavapipe's rasterizer threads split between
    them (``LP_NUM_THREADS``, unless set), so that two workers do not fight over the cores."""
    cores = cores or os.cpu_count() or 1
    env = {"PYTHONPATH": str(REPO_ROOT)}
    for k in ("FOOTPRINT_BIN", "FOOTPRINT_BACKEND", "VK_ICD_FILENAMES"):
        if os.environ.get(k):
            env[k] = os.environ[k]
    env["LP_NUM_THREADS"] = os.environ.get("LP_NUM_THREADS") or str(max(1, cores // max(1, workers)))
    return env


class RayExecutor(Executor):
    """Tasks on Ray actors, each holding one renderer across tasks. ``workers``: start a
    local cluster with that many (``--workers N``); ``address``: join a cluster (``--ray``),
    one actor per CPU slot (or GPU where the cluster has GPUs) unless ``workers`` says how many.

    An actor killed under a task is restarted by Ray and the task run again (up to
    :data:`WORKER_RETRIES` times, then it is an error outcome); the other tasks go on."""

    def __init__(self, workers: int | None = None, address: str | None = None, *, window: int | None = None,
                 env: Mapping[str, str] | None = None, init: bool = True, actor_env: Mapping[str, str] | None = None):
        import ray

        self.ray = ray
        self._started = False
        if init and not ray.is_initialized():
            if address:
                # the code (and scenes/) travel with the job; each machine has its own renderer binary
                runtime = {"working_dir": str(REPO_ROOT),
                           "excludes": [".git", "target", "out", "test-artifacts", ".venv", "fuzz", "*.npy"]}
                if env:
                    runtime["env_vars"] = dict(env)
                ray.init(address=address, runtime_env=runtime, log_to_driver=False)
            else:
                n = int(workers or 1)
                ray.init(num_cpus=n, include_dashboard=False, log_to_driver=False,
                         runtime_env={"env_vars": dict(env or worker_env(n))})
            self._started = True
        res = ray.cluster_resources()
        gpus = int(res.get("GPU", 0))
        self.workers = int(workers or (gpus or int(res.get("CPU", 1))))
        opts = {"num_gpus": 1, "num_cpus": 0} if gpus else {"num_cpus": 1}
        actor = ray.remote(max_restarts=-1, max_task_retries=WORKER_RETRIES, **opts)(_Worker)
        if actor_env:  # these actors' own environment (bench scale: 1 and 2 workers on one cluster)
            actor = actor.options(runtime_env={"env_vars": dict(actor_env)})
        self.actors = [actor.remote() for _ in range(self.workers)]
        self.window = window or 8 * self.workers
        self.counts = collections.Counter()
        self._refs: dict[str, Any] = {}
        self._lock = threading.RLock()  # the actors' load and the blobs' refs, shared by concurrent maps
        self._freed = threading.Condition(self._lock)
        self._load = [0] * len(self.actors)
        self._maps: dict = {}  # the maps running now: id -> (priority, depth, their load per actor, their queue)

    def pids(self) -> list[int]:
        """The workers' process ids (the fault tests kill one)."""
        return self.ray.get([a.pid.remote() for a in self.actors])

    def _blob_refs(self, task: Task, blobs: Blobs) -> dict:
        for d in task.blobs:
            if d not in self._refs:
                self._refs[d] = self.ray.put(blobs.data[d])
        # nested in a list: not fetched by Ray before the call, only by a worker that lacks the file
        return {d: [self._refs[d]] for d in task.blobs}

    def _run(self, items, blobs, depth, priority=0):
        # Several maps may run at once, from threads of the driver (the report builds the pages
        # that split their charts into tasks beside the other pages' tasks). An actor has at most
        # QUEUED tasks of all maps, at most ``depth`` of this one's; a free place goes to the map
        # of the lowest ``priority`` that wants it (the report's long page tasks before the short
        # renders, which then fill the rest).
        #
        # Short tasks go to an actor in bundles (one call, several tasks run one after the
        # other): Ray's cost per call, most of it the driver's, would otherwise be a large share
        # of a task of a few milliseconds, and the driver shares the cores with the workers. A
        # bundle is as many tasks as make about BUNDLE_S seconds by this map's mean task time so
        # far (one task until one is back); a bundle whose worker died is run again one task a
        # call, so that a task that kills its worker fails alone.
        ray = self.ray
        inflight: dict[Any, tuple[list[int], int]] = {}  # ref -> (the bundle's sequence numbers, actor index)
        done: dict[int, tuple[Task, Outcome]] = {}
        tasks: dict[int, Task] = {}
        queue: collections.deque = collections.deque()  # (seq, task, may bundle) waiting for a free actor
        mean_s: float | None = None  # this map's mean task time so far
        me = object()
        own = [0] * len(self.actors)
        with self._lock:
            self._maps[me] = (priority, depth, own, queue)
        nxt = 0  # the next sequence number to yield
        seq = 0
        items = iter(items)
        exhausted = False
        try:
            while True:
                bundle = 1 if not mean_s else max(1, min(MAX_BUNDLE, int(BUNDLE_S / mean_s)))
                while not exhausted and seq - nxt < self.window * bundle:
                    try:
                        task, got = next(items)
                    except StopIteration:
                        exhausted = True
                        break
                    tasks[seq] = task
                    if got is not None:
                        done[seq] = (task, got)
                    else:
                        queue.append((seq, task, True))
                    seq += 1
                with self._lock:
                    while queue:
                        free = [i for i in range(len(self.actors)) if self._may_take(me, i)]
                        if not free:
                            break
                        i = min(free, key=lambda j: self._load[j])
                        # a bundle leaves the queue's rest to the other places, so that the last
                        # tasks of a map are not all on one worker
                        n = max(1, min(bundle, len(queue) // (QUEUED_PER_ACTOR * len(self.actors)) or 1))
                        group = [queue.popleft()]
                        while len(group) < n and queue and queue[0][2] and group[0][2]:
                            group.append(queue.popleft())
                        refs = {}
                        for _, task, _ in group:
                            refs.update(self._blob_refs(task, blobs))
                        if len(group) == 1:
                            ref = self.actors[i].run.remote(group[0][1], refs, blobs.names)
                        else:
                            ref = self.actors[i].run_many.remote([t for _, t, _ in group], refs, blobs.names)
                        self.counts["calls"] += 1
                        inflight[ref] = ([s for s, _, _ in group], i)
                        self._load[i] += 1
                        own[i] += 1
                while nxt in done:
                    yield done.pop(nxt)
                    tasks.pop(nxt, None)
                    nxt += 1
                if exhausted and not inflight and not queue and nxt == seq:
                    return
                if not inflight:  # every place taken by other maps' tasks: wait for one to finish
                    with self._freed:
                        self._freed.wait(timeout=0.5)
                    continue
                # with tasks still queued, look again for a free place now and then (one freed
                # by another map does not end this wait)
                ready, _ = ray.wait(list(inflight), num_returns=1, timeout=0.05 if queue else None)
                for ref in ready:
                    seqs, i = inflight.pop(ref)
                    self._release(i, own)
                    try:
                        got = ray.get(ref)
                    except (ray.exceptions.RayActorError, ray.exceptions.WorkerCrashedError) as e:
                        if len(seqs) > 1:  # again, one task a call
                            queue.extendleft((s, tasks[s], False) for s in reversed(seqs))
                            continue
                        got = Outcome(tasks[seqs[0]], error=f"worker died {WORKER_RETRIES + 1} times running this task: "
                                                            f"{type(e).__name__}", traceback="worker died")
                    for s, o in zip(seqs, got if len(seqs) > 1 else [got]):
                        o.task = tasks[s]  # the worker does not send the task back
                        if o.ok:
                            mean_s = o.seconds if mean_s is None else 0.9 * mean_s + 0.1 * o.seconds
                        done[s] = (tasks[s], o)
        finally:  # also when the map is closed early (its consumer stopped): its tasks no longer count
            for _, i in inflight.values():
                self._release(i, own)
            with self._lock:
                del self._maps[me]

    QUEUED = QUEUED_PER_ACTOR

    def _may_take(self, me, i: int) -> bool:
        """Whether map ``me`` may give actor ``i`` a task now (under the lock)."""
        pri, depth, own, _ = self._maps[me]
        if self._load[i] >= max(self.QUEUED, depth) or own[i] >= depth:
            return False
        return not any(p < pri and q and o[i] < d and self._load[i] < max(self.QUEUED, d)
                       for m, (p, d, o, q) in self._maps.items() if m is not me)

    def _release(self, i: int, own: list[int]) -> None:
        with self._freed:
            self._load[i] -= 1
            own[i] -= 1
            self._freed.notify_all()

    def close(self) -> None:
        for a in getattr(self, "actors", []):
            try:
                self.ray.kill(a)
            except Exception:
                pass
        self.actors = []
        if self._started:
            self.ray.shutdown()
            self._started = False


class _Worker:
    """A Ray actor: one renderer and one folder of fetched files, kept across its tasks."""

    def __init__(self):
        import socket

        self._renderer: Renderer | None = None
        self._scratch = Path(tempfile.mkdtemp(prefix="footprint-worker-"))
        self.name = f"{socket.gethostname()}:{os.getpid()}"

    def renderer(self) -> Renderer:
        if self._renderer is None:
            # never a build on a worker (each would compile the renderer): a missing binary is
            # every task's error, which says where it looked
            self._renderer = Renderer(build=False)
        return self._renderer

    def pid(self) -> int:
        return os.getpid()

    def run(self, task: Task, refs: Mapping[str, list], names: Mapping[str, str]) -> Outcome:
        import ray

        got = execute(task, self.renderer, self._scratch / "blobs", lambda d: ray.get(refs[d][0]), names, self.name,
                      self._scratch / "out")
        got.task = None  # the driver has it
        return got

    def run_many(self, tasks: list[Task], refs: Mapping[str, list], names: Mapping[str, str]) -> list[Outcome]:
        """A bundle of tasks, one after the other (:meth:`RayExecutor._run`)."""
        return [self.run(t, refs, names) for t in tasks]


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """``--workers N`` and ``--ray ADDRESS`` on a command."""
    g = p.add_argument_group("scale-out (Ray)")
    g.add_argument("--workers", type=int, default=None, metavar="N",
                   help="run the work on a local Ray cluster of N workers started for this run")
    g.add_argument("--ray", default=None, metavar="ADDRESS",
                   help="run the work on an existing Ray cluster (ray start --head; 'auto' or HOST:6379); "
                        "with --workers, that many workers, else one per CPU slot (GPU where there are GPUs)")
    return p


def open_executor(args) -> Executor | None:
    """The executor ``--workers``/``--ray`` ask for, or None (the command runs as before)."""
    workers, address = getattr(args, "workers", None), getattr(args, "ray", None)
    if workers is None and address is None:
        return None
    if workers is not None and workers < 1:
        raise SystemExit("--workers must be at least 1")
    return RayExecutor(workers=workers, address=address)


class TaskFailed(RuntimeError):
    """A task of a chart or the report failed: its label, error and the worker's traceback."""

    def __init__(self, outcome: Outcome):
        self.outcome = outcome
        super().__init__(f"{outcome.task.label or outcome.task.fn}: {outcome.error}\n{outcome.traceback}")


def iter_placed(executor: Executor, tasks: Iterable[Task], out: Path, *, desc: str, store: bool = True,
                depth: int = 1, priority: int = 0) -> Iterator[tuple[Any, Outcome]]:
    """Run ``tasks``, place their files under ``out`` and yield each one's (value, outcome) in
    order (with ``store``, resuming from ``out/.tasks``); the first failed task raises
    :class:`TaskFailed`."""
    from tqdm import tqdm

    tasks = list(tasks)
    with tqdm(total=len(tasks), desc=desc, unit="task") as bar:
        for got in executor.map(tasks, store=Path(out) / ".tasks" if store else None, depth=depth, priority=priority):
            if not got.ok:
                raise TaskFailed(got)
            yield got.place(out), got
            bar.update(1)


def run_placed(executor: Executor, tasks: list[Task], out: Path, *, desc: str, store: bool = True,
               priority: int = 0) -> list:
    """:func:`iter_placed`'s values as a list."""
    return [v for v, _ in iter_placed(executor, tasks, out, desc=desc, store=store, priority=priority)]


def repo_path(path: Path) -> str:
    """A folder as tasks name it: relative to the repository where it is in it (the worker's copy;
    ``REPO_ROOT / it`` on the worker), else absolute (a folder of this machine, for a local cluster)."""
    p = Path(path).resolve()
    return p.relative_to(REPO_ROOT).as_posix() if p.is_relative_to(REPO_ROOT) else str(p)


def info_task(ctx) -> dict:
    """The worker's renderer's ``info`` (adapter, vocabulary)."""
    return ctx.renderer.info()


def render_task(ctx, *, scene: Mapping, base_dir: str, linear: bool = True, stats: bool = True) -> RenderResult:
    """``Renderer.render`` as a task: the image (sRGB, and linear light if asked) and the stats,
    without its files (they stay on the worker); ``base_dir`` as :func:`repo_path` names it."""
    res = ctx.renderer.render(ctx.local(scene), base_dir=REPO_ROOT / base_dir, linear=linear, stats=stats)
    return RenderResult(None, None, None, res.srgb, res.linear, res.stats, res.png_mode, res.wall_s)


class TaskRenderer:
    """A renderer for code written against :class:`~.renderer.Renderer` (a page of the report built
    in the driver of a cluster): each render is one task of ``executor``, run on a worker's warm
    renderer and waited for; its files are placed under ``out`` (the run's output folder, which the
    render's ``workdir`` must be in). :func:`~.timing.render_timed` and :meth:`render` are what it
    offers, with ``info`` (the workers') and ``binary`` (this machine's, for the commands that run
    here)."""

    def __init__(self, executor: Executor, out: Path):
        self.executor = executor
        self.out = Path(out)

    def info(self) -> dict:
        return self.executor.info()

    @property
    def binary(self) -> Path:
        from .renderer import find_binary

        return find_binary(build=False)

    def run(self, task: Task) -> Any:
        """One task's value (its files placed under ``out``); a failed task raises :class:`TaskFailed`."""
        value, = run_placed(self.executor, [task], self.out, desc=task.label or task.fn)
        return value

    def render(self, scene: Mapping, *, base_dir: Path | str | None = None, linear: bool = True, stats: bool = True,
               **_unused) -> RenderResult:
        """:meth:`Renderer.render` of a scene dict on a worker: its images and stats (no files)."""
        return self.run(Task("py_harness.core.cluster:render_task",
                             {"scene": scene, "base_dir": repo_path(Path(base_dir or SCENES_DIR)), "linear": linear,
                              "stats": stats}, label="render"))
