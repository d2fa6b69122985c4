"""footprint in Python: the renderer in this process, NumPy arrays in and out.

    import footprint
    r = footprint.Renderer()
    img = r.render("scenes/filtering/gravel_plane.json")   # or a dict, or JSON text
    img.srgb            # H×W×4 uint8, the PNG's pixels
    r.render(scene, linear=True, stats=True).linear       # H×W×4 float32, linear light
    r.texture("photo", array)                              # scenes name it {"array": "photo"}

A :class:`Renderer` holds one device and all of the engine's caches, as ``footprint serve``
does; nothing is written to disk. The GIL is released while a frame renders, and Ctrl-C
stops a render after the frame in progress.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from typing import Any, Mapping, Union

import numpy as np

# Mesa's Vulkan window-system code probes for a Wayland display and prints an error line when
# XDG_RUNTIME_DIR is unset (as on CI machines); an offscreen renderer needs none, so point it at
# the temporary folder before the driver is loaded, as the program does.
os.environ.setdefault("XDG_RUNTIME_DIR", tempfile.gettempdir())

from ._footprint import Engine as _Engine  # noqa: E402
from ._footprint import GpuError, InternalError, SceneError, __version__, npy_bytes, png_bytes  # noqa: E402

__all__ = [
    "Renderer",
    "RenderResult",
    "Comparison",
    "compare",
    "SceneError",
    "GpuError",
    "InternalError",
    "png_bytes",
    "npy_bytes",
    "__version__",
]

Scene = Union[Mapping[str, Any], str, os.PathLike]


@dataclass(frozen=True)
class RenderResult:
    """One render: ``srgb`` (H×W×4 uint8, what the PNG holds), ``linear`` (H×W×4 float32 in
    linear light, when asked for) and ``stats`` (the stats JSON as a dict, when asked for)."""

    srgb: np.ndarray
    linear: np.ndarray | None = None
    stats: dict | None = None

    @property
    def height(self) -> int:
        return int(self.srgb.shape[0])

    @property
    def width(self) -> int:
        return int(self.srgb.shape[1])

    def png(self) -> bytes:
        """The PNG file ``footprint render`` writes for this image, byte for byte."""
        return png_bytes(self.srgb)

    def _repr_png_(self) -> bytes:
        return self.png()


class Renderer:
    """One device and the engine's caches (pipelines, uploaded textures, targets, decoded
    images), and the scenes it prepared (see :attr:`scenes_prepared`). ``adapter``: use the adapter whose name contains it (default: as the program
    chooses, honouring ``WGPU_ADAPTER_NAME``). Calls from several threads take turns; a
    thread that wants its own device makes its own Renderer."""

    def __init__(self, adapter: str | None = None):
        self.adapter = adapter
        self._engine = _Engine(adapter)

    def texture(self, name: str, array: np.ndarray, srgb: bool = True) -> None:
        """Register ``array`` (H×W or H×W×C, C = 1 grey, 2 grey+alpha, 3 RGB, 4 RGBA; uint8,
        uint16 or float32 in [0, 1]) as the texture ``name``: a scene's texture entry
        ``{"array": name}`` reads it. ``srgb``: the values are sRGB-encoded (a texture entry's
        own ``srgb`` overrides it). Registering the same contents again uploads nothing; the
        engine's textures are 8-bit, so uint16 and float32 are rounded to 8 bits."""
        self._engine.texture(name, np.asarray(array), bool(srgb))

    def render(
        self,
        scene: Scene,
        *,
        base_dir: str | os.PathLike | None = None,
        frames: int = 1,
        linear: bool = False,
        stats: bool = False,
    ) -> RenderResult:
        """Render ``scene``: a dict, JSON text, or the path of a scene file. A dict's textures
        may be arrays: ``{"textures": {"t": array}}`` or ``{"t": {"array": array, "srgb":
        False, ...}}`` (as for :meth:`texture`). Relative file names resolve from ``base_dir``
        (default: the scene file's folder, else the working directory). ``frames``: draw the
        frame that many times (the stats give their median GPU times).

        Raises :class:`SceneError` for bad input (``.problems``: (JSON pointer, message)
        pairs), :class:`GpuError` for device failures (the next call gets a fresh device),
        :class:`InternalError` for a bug; ``KeyboardInterrupt`` when Ctrl-C came during the
        call, once the frame in progress is done (its ``frames_drawn``: the call's frames
        drawn by then)."""
        return self._render(scene, base_dir=base_dir, frames=frames, linear=linear, stats=stats)

    @property
    def frames_drawn(self) -> int:
        """Frames this renderer has drawn over all its calls, each counted once it is done;
        another thread may read it while a call renders (a progress count)."""
        return self._engine.frames_drawn

    @property
    def scenes_prepared(self) -> int:
        """Scenes this renderer has read, checked and loaded. A call that repeats a scene, or
        a variant of it that changes only the camera, takes the scene prepared before (while
        its texture files are unchanged on disk) and adds none."""
        return self._engine.scenes_prepared

    def _panic_for_tests(self, scene: Scene, *, after_frame: int = 1, frames: int = 2) -> None:
        """For tests only: render ``scene`` with a Rust panic inside the engine's frame loop
        after frame ``after_frame``, to check that a panic is an :class:`InternalError`, the
        device is dropped and the next call renders on a fresh one."""
        self._render(scene, base_dir=None, frames=frames, linear=False, stats=False, panic_after_frame=after_frame)

    def _render(self, scene: Scene, *, base_dir, frames, linear, stats, panic_after_frame=None) -> RenderResult:
        arrays: dict[str, tuple[np.ndarray, bool]] = {}
        kwargs: dict[str, Any]
        if isinstance(scene, Mapping):
            kwargs = {"text": json.dumps(_take_arrays(scene, arrays)), "name": "<scene>"}
        elif isinstance(scene, str) and scene.lstrip().startswith("{"):
            kwargs = {"text": scene, "name": "<scene>"}
        elif isinstance(scene, (str, os.PathLike)):
            kwargs = {"path": os.fspath(scene), "name": os.fspath(scene)}
        else:
            raise TypeError(f"a scene is a dict, JSON text or a path, not {type(scene).__name__}")
        srgb, lin, st = self._engine.render(
            **kwargs,
            base_dir=os.fspath(base_dir) if base_dir is not None else None,
            arrays=arrays,
            frames=int(frames),
            linear=bool(linear),
            stats=bool(stats),
            panic_after_frame=panic_after_frame,
        )
        return RenderResult(srgb, lin, st)


def _take_arrays(scene: Mapping[str, Any], arrays: dict[str, tuple[np.ndarray, bool]]) -> dict:
    """The scene with each array texture replaced by ``{"array": NAME}``, its array in
    ``arrays`` under NAME (the texture's name)."""
    textures = scene.get("textures")
    if not isinstance(textures, Mapping):
        return dict(scene)
    out = {}
    for name, t in textures.items():
        if isinstance(t, np.ndarray):
            t = {"array": t}
        if isinstance(t, Mapping) and isinstance(t.get("array"), np.ndarray):
            arrays[name] = (t["array"], bool(t.get("srgb", True)))
            t = {**t, "array": name}
        out[name] = t
    return {**scene, "textures": out}


@dataclass(frozen=True)
class Comparison:
    """Two images and their FLIP map (LDR-FLIP on the sRGB images); shows itself in a
    notebook as the three side by side."""

    a: np.ndarray
    b: np.ndarray
    flip_map: np.ndarray  # H×W float32 in [0, 1]
    mean_flip: float

    def image(self) -> np.ndarray:
        """a | b | the FLIP map in magma, as one H×3W×4 uint8 image."""
        from py_harness.core import metrics

        magma = metrics.flip_magma(self.a, self.b)
        alpha = np.full(magma.shape[:2] + (1,), 255, np.uint8)
        return np.concatenate([self.a, self.b, np.concatenate([magma, alpha], axis=2)], axis=1)

    def _repr_png_(self) -> bytes:
        return png_bytes(np.ascontiguousarray(self.image()))

    def __repr__(self) -> str:
        return f"Comparison(mean FLIP {self.mean_flip:.4f}, {self.a.shape[1]}×{self.a.shape[0]})"


def compare(a: RenderResult | np.ndarray, b: RenderResult | np.ndarray) -> Comparison:
    """Compare two sRGB images (results or H×W×4 uint8 arrays) with FLIP."""
    from py_harness.core import metrics

    a_img, b_img = (np.asarray(x.srgb if isinstance(x, RenderResult) else x) for x in (a, b))
    if a_img.shape != b_img.shape:
        raise ValueError(f"the images differ in size: {a_img.shape} and {b_img.shape}")
    flip_map, mean = metrics.flip(a_img, b_img)
    return Comparison(a_img, b_img, flip_map, mean)
