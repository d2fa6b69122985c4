"""footprint's Python harness: drives the renderer, computes references and metrics."""

from .paths import REPO_ROOT, SCENES_DIR
from .renderer import RenderError, RenderResult, Renderer
from .scenes import list_scenes, load_scene, variant

__all__ = [
    "REPO_ROOT",
    "SCENES_DIR",
    "RenderError",
    "RenderResult",
    "Renderer",
    "list_scenes",
    "load_scene",
    "variant",
]
