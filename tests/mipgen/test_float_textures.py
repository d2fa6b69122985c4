"""Textures beyond 8 bits, in files written by other tools: a 16-bit PNG (Pillow) keeps its
16 bits, Radiance HDR (bytes written here from the format's specification) and OpenEXR (the
OpenEXR project's own Python bindings) keep light above white, their mip chains average it in
linear float, and bad files are refused with the file and the pointer."""

from __future__ import annotations

import json

import numpy as np
import OpenEXR  # requirements.txt: the OpenEXR project's own bindings
import pytest
from PIL import Image

from support.scenes_lib import texel_exact_scene


def write_hdr(path, rgb: np.ndarray) -> None:
    """A Radiance RGBE file (flat scanlines, no run-length encoding), from Greg Ward's format:
    each texel a shared exponent e and mantissas m with value = (m + 0.5) · 2^(e − 136)."""
    h, w, _ = rgb.shape
    top = rgb.max(-1)
    mant, exp = np.frexp(np.maximum(top, 1e-38))
    scale = np.where(top < 1e-32, 0.0, mant * 256.0 / np.maximum(top, 1e-38))
    rgbe = np.zeros((h, w, 4), np.uint8)
    rgbe[..., :3] = np.clip(np.floor(rgb * scale[..., None]), 0, 255)
    rgbe[..., 3] = np.where(top < 1e-32, 0, exp + 128)
    head = f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n".encode()
    path.write_bytes(head + rgbe.tobytes())


def write_exr(path, rgba: np.ndarray) -> None:
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    OpenEXR.File(header, {"RGBA": rgba.astype(np.float32)}).write(str(path))


def material_texture(stats: dict, label: str = "tex") -> dict:
    return next(r for r in stats["resources"] if r.get("role") == "material texture" and r["label"] == label)


def test_a_16_bit_png_keeps_its_16_bits(renderer, tmp_path):
    """A dark ramp in 16-bit grey (Pillow's I;16 PNG), read as linear values: every pixel is
    its texel's 16-bit value to within the rgba16float target's rounding, where 8 bits would be
    up to 1/510 off; the texture is rgba16unorm, 8 bytes a texel."""
    w, h = 64, 4
    codes = (np.arange(w * h, dtype=np.uint32).reshape(h, w) * 7 + 100).astype(np.uint16)  # 100 .. 1889 of 65535
    Image.fromarray(codes).save(tmp_path / "ramp16.png")
    res = renderer.render(texel_exact_scene(w, h, {"file": "ramp16.png", "srgb": False}), base_dir=tmp_path)
    tex = material_texture(res.stats)
    assert (tex["format"], tex["bytes"]) == ("rgba16unorm", w * h * 8)
    want = codes / 65535.0
    err = np.abs(res.linear[..., 0] - want).max()
    # Measured 1.5e-5 (the half-float target's step at these values); 8 bits: 2.0e-3.
    assert err < 3e-5, err
    eight = np.round(want * 255) / 255
    assert np.abs(eight - want).max() > 30 * err, "the ramp must be one 8 bits cannot hold"


def test_hdr_and_exr_files_keep_light_above_white(renderer, tmp_path):
    """Values up to 24 (a window of light) come through an HDR and an EXR file as they are:
    the linear image holds them (to the rgba16float target's rounding and, for RGBE, one step
    of the texel's shared-exponent mantissa: 1/128 of its largest channel), the texture is
    rgba32float, and the default `srgb` of a float file is
    false (light, not sRGB codes)."""
    rng = np.random.default_rng(5)
    w, h = 32, 8
    rgb = rng.uniform(0.0, 1.0, (h, w, 3)).astype(np.float32)
    rgb[:, 20:] *= 24.0
    write_hdr(tmp_path / "light.hdr", rgb)
    write_exr(tmp_path / "light.exr", np.dstack([rgb, np.ones((h, w), np.float32)]))
    top = np.maximum(rgb.max(-1, keepdims=True), 1e-2)
    for name, tol in [("light.hdr", 1.0 / 100), ("light.exr", 1.0 / 1024)]:
        res = renderer.render(texel_exact_scene(w, h, {"file": name}), base_dir=tmp_path)
        tex = material_texture(res.stats)
        assert (tex["format"], tex["bytes"]) == ("rgba32float", w * h * 16), name
        rel = np.abs(res.linear[..., :3] - rgb) / top
        assert rel.max() < tol, (name, rel.max())
        assert res.linear[..., :3].max() > 20, name


def mips_scene(texture: dict) -> dict:
    """The texture on a quad seen straight on in a 1×1 image: the pixel reads the texture's
    1×1 level (trilinear)."""
    sc = texel_exact_scene(1, 1, texture)
    sc["samplers"]["nearest"] = {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear"}
    sc["objects"][0]["mesh"]["quad"]["uvs"] = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]
    return sc


@pytest.mark.parametrize("generation", ["gpu", "cpu"])
def test_float_mip_chains_average_light_not_clipped_values(renderer, tmp_path, generation):
    """A 64×64 EXR of black with one 8×8 square at 64: its 1×1 level is the mean, 1.0, on the
    GPU and on the CPU alike; a chain clamped to [0, 1] (as 8-bit chains are) would give 1/64."""
    img = np.zeros((64, 64, 4), np.float32)
    img[..., 3] = 1.0
    img[8:16, 40:48, :3] = 64.0
    write_exr(tmp_path / "spot.exr", img)
    res = renderer.render(mips_scene({"file": "spot.exr", "mip_generation": generation}), base_dir=tmp_path)
    tex = material_texture(res.stats)
    assert tex["mip_levels"] == 7 and tex["mip_generation"] == generation
    assert abs(float(res.linear[0, 0, 0]) - 1.0) < 2e-3, res.linear[0, 0]


def test_bad_float_and_16_bit_files_exit_2_with_the_file_and_pointer(renderer, tmp_path):
    rgb = np.ones((8, 8, 3), np.float32)
    write_hdr(tmp_path / "ok.hdr", rgb)
    write_exr(tmp_path / "ok.exr", np.ones((8, 8, 4), np.float32))
    (tmp_path / "cut.hdr").write_bytes((tmp_path / "ok.hdr").read_bytes()[:-40])
    (tmp_path / "cut.exr").write_bytes((tmp_path / "ok.exr").read_bytes()[:-30])
    Image.fromarray(np.full((8, 8), 300, np.uint16)).save(tmp_path / "ok16.png")
    cases = {
        "cut.hdr": ("/textures/tex/file", "cut.hdr"),
        "cut.exr": ("/textures/tex/file", "cut.exr"),
    }
    for file, (pointer, text) in cases.items():
        path = tmp_path / f"{file}.json"
        path.write_text(json.dumps(texel_exact_scene(8, 8, {"file": file})))
        cp = renderer.run_raw(["render", path, "-o", tmp_path / "o.png"])
        assert cp.returncode == 2, (file, cp.stderr)
        assert f"{pointer}: " in cp.stderr and text in cp.stderr, cp.stderr
        assert "panicked" not in cp.stderr
    # Settings built on 8-bit texels are refused for a 16-bit file, with their pointers; srgb
    # true is refused for a float file.
    sc = texel_exact_scene(8, 8, {"file": "ok16.png", "compression": "bc1", "mip_tint": True})
    sc["textures"]["hdr"] = {"file": "ok.hdr", "srgb": True}
    (tmp_path / "refused.json").write_text(json.dumps(sc))
    cp = renderer.run_raw(["validate", tmp_path / "refused.json"])
    assert cp.returncode == 2, cp.stderr
    for pointer in ["/textures/tex/compression", "/textures/tex/mip_tint", "/textures/hdr/srgb"]:
        assert f"{pointer}: " in cp.stderr, (pointer, cp.stderr)
    assert not (tmp_path / "o.png").exists()
