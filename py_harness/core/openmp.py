"""The OpenMP threads of a wheel's own OpenMP runtime: a wheel built with OpenMP (quicktex,
flip_evaluator) carries its own ``libgomp`` in ``<package>.libs/``, which starts one thread per
core unless told otherwise, and ``OMP_NUM_THREADS`` is read only when that runtime starts."""

from __future__ import annotations

import ctypes
import glob
from pathlib import Path
from types import ModuleType


def set_threads(package: ModuleType, n: int) -> bool:
    """Set the OpenMP threads of ``package``'s own libgomp (for work started from this thread);
    False if the package carries none."""
    libs = glob.glob(str(Path(package.__file__).resolve().parent.parent / f"{package.__name__}.libs" / "libgomp*.so*"))
    if not libs:
        return False
    ctypes.CDLL(libs[0]).omp_set_num_threads(ctypes.c_int(n))
    return True
