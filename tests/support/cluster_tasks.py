"""Task functions for the tests of py_harness/core/cluster.py (the workers import them: the
test cluster's workers have tests/ on their path)."""

from __future__ import annotations


def write_where(ctx, *, name: str) -> str:
    """A file that names the task's output folder; its path."""
    p = ctx.out / "sub" / name
    p.parent.mkdir(parents=True)
    p.write_text(f"written in {ctx.out}", encoding="utf-8")
    return str(p)


def fail(ctx, *, message: str) -> None:
    raise ValueError(message)


def nap(ctx, *, i: int, seconds: float) -> int:
    """``i`` after ``seconds`` asleep: a task that holds its worker."""
    import time

    time.sleep(seconds)
    return i
