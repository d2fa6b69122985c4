"""Image error metrics and colour-space conversions.

Conventions: images are H×W×C arrays. ``uint8`` arrays are 8-bit sRGB; float arrays are
whatever the function says (sRGB in [0,1] for the metrics, linear light for the
conversions). Alpha (a 4th channel) is dropped by the metrics.
"""

from __future__ import annotations

import math

import numpy as np

# --------------------------------------------------------------------------- sRGB (IEC 61966-2-1)


def srgb_to_linear(c):
    """sRGB-encoded values in [0,1] to linear light, the exact piecewise formula."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    """Linear light to sRGB-encoded values (inputs clipped to [0,1]), the exact formula."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def srgb8_to_linear(img: np.ndarray) -> np.ndarray:
    """uint8 sRGB image to linear float64; a 4th (alpha) channel stays linear (/255)."""
    img = np.asarray(img)
    f = img.astype(np.float64) / 255.0
    out = srgb_to_linear(f)
    if out.ndim == 3 and out.shape[-1] == 4:
        out[..., 3] = f[..., 3]
    return out


def linear_to_srgb8(img: np.ndarray) -> np.ndarray:
    """Linear float image to uint8 sRGB (round to nearest); a 4th channel is alpha (×255)."""
    img = np.asarray(img, dtype=np.float64)
    enc = linear_to_srgb(img)
    if enc.ndim == 3 and enc.shape[-1] == 4:
        enc[..., 3] = np.clip(img[..., 3], 0.0, 1.0)
    return np.floor(enc * 255.0 + 0.5).astype(np.uint8)


# --------------------------------------------------------------------------- helpers


def as_srgb_float(img: np.ndarray, *, linear: bool = False) -> np.ndarray:
    """RGB sRGB-encoded float32 in [0,1] from a uint8 sRGB image, a float sRGB image, or
    (``linear=True``) a float linear image."""
    img = np.asarray(img)
    if img.ndim == 2:
        img = img[..., None].repeat(3, axis=-1)
    rgb = img[..., :3]
    if rgb.dtype == np.uint8:
        return (rgb.astype(np.float32) / 255.0)
    rgb = rgb.astype(np.float64)
    if linear:
        rgb = linear_to_srgb(rgb)
    return np.clip(rgb, 0.0, 1.0).astype(np.float32)


# --------------------------------------------------------------------------- metrics


def flip_threads(n: int) -> bool:
    """Run FLIP on ``n`` OpenMP threads (flip_evaluator's default is one per core). On small
    images on a busy machine one thread is the faster: the threads' start and wait outweigh
    the work they share (``tests/gltf/test_threejs_peer.py`` computes its FLIPs so)."""
    import flip_evaluator

    from . import openmp

    return openmp.set_threads(flip_evaluator, n)


def flip(reference: np.ndarray, test: np.ndarray, *, linear: bool = False) -> tuple[np.ndarray, float]:
    """LDR-FLIP of ``test`` against ``reference`` on the sRGB images.

    Returns (error map H×W float32 in [0,1], mean error). Inputs as for
    :func:`as_srgb_float`.
    """
    import flip_evaluator

    ref = np.ascontiguousarray(as_srgb_float(reference, linear=linear))
    tst = np.ascontiguousarray(as_srgb_float(test, linear=linear))
    if ref.shape != tst.shape:
        raise ValueError(f"shape mismatch {ref.shape} vs {tst.shape}")
    err, mean, _params = flip_evaluator.evaluate(ref, tst, "LDR", applyMagma=False)
    err = np.asarray(err, dtype=np.float32)
    if err.ndim == 3:
        err = err[..., 0]
    return err, float(mean)


def flip_magma(reference: np.ndarray, test: np.ndarray, *, linear: bool = False) -> np.ndarray:
    """The FLIP error map coloured with magma, as uint8 RGB (for artifacts)."""
    import flip_evaluator

    ref = np.ascontiguousarray(as_srgb_float(reference, linear=linear))
    tst = np.ascontiguousarray(as_srgb_float(test, linear=linear))
    err, _mean, _p = flip_evaluator.evaluate(ref, tst, "LDR", applyMagma=True)
    return np.clip(np.asarray(err) * 255.0 + 0.5, 0, 255).astype(np.uint8)


def mse(reference: np.ndarray, test: np.ndarray, *, linear: bool = False) -> float:
    ref = as_srgb_float(reference, linear=linear).astype(np.float64)
    tst = as_srgb_float(test, linear=linear).astype(np.float64)
    return float(np.mean((ref - tst) ** 2))


def psnr(reference: np.ndarray, test: np.ndarray, *, linear: bool = False) -> float:
    """PSNR in dB of the sRGB images (peak 1.0); +inf for identical images."""
    m = mse(reference, test, linear=linear)
    return float("inf") if m == 0.0 else float(10.0 * np.log10(1.0 / m))


def ssim(reference: np.ndarray, test: np.ndarray, *, linear: bool = False) -> float:
    """Mean SSIM of the sRGB images (skimage, channel_axis=-1, data_range=1)."""
    from skimage.metrics import structural_similarity

    ref = as_srgb_float(reference, linear=linear).astype(np.float64)
    tst = as_srgb_float(test, linear=linear).astype(np.float64)
    win = min(7, ref.shape[0], ref.shape[1])
    if win % 2 == 0:
        win -= 1
    return float(structural_similarity(ref, tst, channel_axis=-1, data_range=1.0, win_size=win))


def all_metrics(reference: np.ndarray, test: np.ndarray, *, linear: bool = False) -> dict:
    """FLIP mean, PSNR, SSIM and max abs difference of the sRGB images, in one dict."""
    _, f = flip(reference, test, linear=linear)
    ref = as_srgb_float(reference, linear=linear)
    tst = as_srgb_float(test, linear=linear)
    return {
        "flip": f,
        "psnr": psnr(reference, test, linear=linear),
        "ssim": ssim(reference, test, linear=linear),
        "max_abs": float(np.max(np.abs(ref.astype(np.float64) - tst))),
    }


# Where FLIP and PSNR must agree: an image PSNR puts under this many dB from the reference
# differs visibly (an 8-bit step everywhere is 48 dB), so FLIP cannot be ~0 on it; measured
# FLIP on the sweeps' images at PSNR < 45 dB is ≥ 1e-3.
AGREE_PSNR_DB = 45.0
AGREE_FLIP_MIN = 1e-4


def disagreement(flip_mean: float, psnr_db: float) -> str:
    """Why the two metrics of one image contradict each other ('' when they agree): a FLIP of
    ~0 on an image PSNR finds different, or FLIP > 0 on an identical one. Accuracy tests call
    it so that one broken metric cannot pass them."""
    if flip_mean is None or psnr_db is None or math.isnan(flip_mean) or math.isnan(psnr_db):
        return ""
    if psnr_db < AGREE_PSNR_DB and flip_mean < AGREE_FLIP_MIN:
        return f"FLIP {flip_mean:.2e} says identical but PSNR is {psnr_db:.1f} dB: the metrics disagree"
    if math.isinf(psnr_db) and flip_mean > 0:
        return f"FLIP {flip_mean:.2e} on an image identical to the reference (PSNR +inf): the metrics disagree"
    return ""


def finite_report(img: np.ndarray) -> dict:
    """How many NaN and Inf values an image has."""
    return {"nan": int(np.isnan(img).sum()), "inf": int(np.isinf(img).sum())}
