"""Reading what the renderer reports: the render passes of a frame's stats, and the problem
lines of a validation that must fail."""

from __future__ import annotations


def pass_names(stats):
    return [p["name"] for p in stats["passes"] if p["kind"] == "render"]


def validation_problems(renderer, scene):
    """Standard error of `footprint validate` on ``scene``, which must exit 2."""
    cp = renderer.validate(scene)
    assert cp.returncode == 2, (cp.returncode, cp.stderr)
    return cp.stderr
