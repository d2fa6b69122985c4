"""Image assertions that leave evidence behind when they fail."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
from PIL import Image

from . import metrics
from .paths import artifacts_dir


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "unnamed"


def artifact_folder(name: str) -> Path:
    """``<artifacts>/<name>/``, emptied and made."""
    d = artifacts_dir() / _safe_name(name)
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    return d


def _to_png_array(img: np.ndarray, linear: bool) -> np.ndarray:
    img = np.asarray(img)
    if img.dtype == np.uint8:
        return img
    if linear:
        return metrics.linear_to_srgb8(img)
    return np.floor(np.clip(img.astype(np.float64), 0, 1) * 255 + 0.5).astype(np.uint8)


def save_png(img: np.ndarray, path: Path | str, *, linear: bool = False) -> Path:
    """Save an image (uint8 sRGB, float sRGB, or float linear with ``linear=True``)."""
    arr = _to_png_array(img, linear)
    if arr.ndim == 3 and arr.shape[-1] == 1:
        arr = arr[..., 0]
    Image.fromarray(arr).save(path)
    return Path(path)


def write_artifacts(actual: np.ndarray, expected: np.ndarray, *, name: str, linear: bool = False,
                    note: str = "") -> Path:
    """Write actual.png, expected.png, diff.png (|a−e| amplified to fill 0..255, per image)
    and flip.png (FLIP error map, magma) into ``<artifacts>/<name>/``; return the folder."""
    d = artifact_folder(name)
    save_png(actual, d / "actual.png", linear=linear)
    save_png(expected, d / "expected.png", linear=linear)
    a = np.asarray(actual)
    e = np.asarray(expected)
    if a.dtype == np.uint8:
        a = a.astype(np.float64) / 255.0
    if e.dtype == np.uint8:
        e = e.astype(np.float64) / 255.0
    if a.shape == e.shape:
        diff = np.abs(a.astype(np.float64) - e.astype(np.float64))
        if diff.ndim == 3:
            diff = diff[..., : min(3, diff.shape[-1])]
        peak = float(diff.max())
        amp = diff / peak if peak > 0 else diff
        save_png(amp, d / "diff.png")
        try:
            save_png(metrics.flip_magma(expected, actual, linear=linear), d / "flip.png")
        except Exception as exc:  # the evidence must not hide the failure
            (d / "flip-error.txt").write_text(f"{exc!r}\n")
        np.save(d / "actual.npy", np.asarray(actual))
        np.save(d / "expected.npy", np.asarray(expected))
        note = f"{note}\nmax |diff| = {peak:.6g} (diff.png is scaled by 1/{peak:.6g})\n"
    (d / "README.txt").write_text(note.strip() + "\n")
    return d


def assert_images_close(
    actual: np.ndarray,
    expected: np.ndarray,
    *,
    name: str,
    max_flip: float | None = None,
    min_psnr: float | None = None,
    max_abs: float | None = None,
    linear: bool = False,
    mask: np.ndarray | None = None,
) -> dict:
    """Assert that ``actual`` matches ``expected``; return the measured metrics.

    Images are uint8 sRGB, float sRGB in [0,1], or float linear light (``linear=True``).
    ``max_flip`` bounds the mean LDR-FLIP and ``min_psnr`` the PSNR (dB), both on the sRGB
    images; ``max_abs`` bounds the largest absolute difference in the inputs' own units
    (levels for uint8, values for floats), over ``mask`` (H×W bool) if given. On failure the
    evidence goes to ``<artifacts>/<name>/`` (see :func:`write_artifacts`) and the
    AssertionError names it.
    """
    a = np.asarray(actual)
    e = np.asarray(expected)
    failures = []
    measured: dict = {}
    if a.shape != e.shape:
        failures.append(f"shape {a.shape} != expected {e.shape}")
    else:
        if max_abs is not None:
            diff = np.abs(a.astype(np.float64) - e.astype(np.float64))
            if mask is not None:
                diff = diff[np.asarray(mask, bool)]
            worst = float(np.max(diff)) if diff.size else 0.0
            if not np.isfinite(worst) and diff.size:
                worst = float("inf")
            measured["max_abs"] = worst
            if not worst <= max_abs:
                failures.append(f"max |actual - expected| = {worst:.6g} > {max_abs:.6g}")
        if max_flip is not None:
            _, f = metrics.flip(e, a, linear=linear)
            measured["flip"] = f
            if not f <= max_flip:
                failures.append(f"mean FLIP = {f:.6g} > {max_flip:.6g}")
        if min_psnr is not None:
            p = metrics.psnr(e, a, linear=linear)
            measured["psnr"] = p
            if not p >= min_psnr:
                failures.append(f"PSNR = {p:.4g} dB < {min_psnr:.4g} dB")
    if failures:
        msg = f"{name}: " + "; ".join(failures)
        d = write_artifacts(a, e, name=name, linear=linear, note=msg)
        raise AssertionError(
            f"{msg}\n  artifacts: {d}/actual.png, {d}/expected.png, {d}/diff.png, {d}/flip.png"
        )
    return measured
