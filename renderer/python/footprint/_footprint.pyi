"""Types of the native half of ``footprint`` (renderer/python/src/lib.rs)."""

from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str

class SceneError(ValueError):
    problems: list[tuple[str, str]]  # (JSON pointer, message)
    file: str

class GpuError(RuntimeError): ...
class InternalError(RuntimeError): ...

class Engine:
    def __init__(self, adapter: str | None = None) -> None: ...
    @property
    def frames_drawn(self) -> int: ...
    @property
    def scenes_prepared(self) -> int: ...
    def texture(self, name: str, array: npt.NDArray[Any], srgb: bool) -> None: ...
    def render(
        self,
        *,
        path: str | None = None,
        text: str | None = None,
        name: str,
        base_dir: str | None,
        arrays: dict[str, tuple[npt.NDArray[Any], bool]],
        frames: int,
        linear: bool,
        stats: bool,
        panic_after_frame: int | None = None,
    ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32] | None, dict[str, Any] | None]: ...

def png_bytes(srgb: npt.NDArray[np.uint8]) -> bytes: ...
def npy_bytes(linear: npt.NDArray[np.float32]) -> bytes: ...
def cli_main(args: list[str]) -> int: ...
