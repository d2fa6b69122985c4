"""BC1 DDS files written by other tools load as compressed textures and are sampled as their
own blocks, not re-encoded: Pillow's and quicktex's legacy ``DXT1`` files, and ``DX10``
headers with ``BC1_UNORM`` / ``BC1_UNORM_SRGB`` (bytes built from the DDS specification around
Pillow's blocks). ``footprint bc1 encode`` writes the DX10 header; bad DDS input is refused
with the file, the pointer and the byte offset."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image
from test_bc1 import decode_with, photo, save_png

from py_harness.families.compression import bc1
from support.scenes_lib import texel_exact_scene

W, H = 32, 24


def pillow_dds(tmp_path, name="pillow.dds", img=None):
    """A DXT1 DDS file written by Pillow's own BC1 encoder."""
    path = tmp_path / name
    Image.fromarray(photo(W, H) if img is None else img, "RGBA").save(path, pixel_format="DXT1")
    return path


def texture_record(res) -> dict:
    return next(r for r in res.stats["resources"] if r.get("role") == "material texture" and r["label"] == "tex")


def render_dds(renderer, tmp_path, file, **texture):
    sc = texel_exact_scene(W, H, {"file": str(file), **texture})
    return renderer.render(sc, base_dir=tmp_path)


def test_dds_files_from_other_writers_are_sampled_as_their_blocks(renderer, tmp_path):
    """Each file's picture is the GPU's decode of that file's own blocks (`bc1 decode --gpu`),
    byte for byte: a re-encode would change the blocks. The DX10 header's format decides sRGB
    when the scene does not; the legacy header means sRGB (a photo)."""
    pytest.importorskip("quicktex")
    import quicktex.dds
    import quicktex.s3tc.bc1

    legacy = pillow_dds(tmp_path)
    blocks = bc1.read_dds(legacy).levels
    files = {
        "pillow DXT1": (legacy, "bc1rgbaunormsrgb"),
        "DX10 BC1_UNORM_SRGB": (bc1.write_dds(tmp_path / "srgb10.dds", W, H, blocks, dxgi_format=72), "bc1rgbaunormsrgb"),
        "DX10 BC1_UNORM": (bc1.write_dds(tmp_path / "unorm10.dds", W, H, blocks, dxgi_format=71), "bc1rgbaunorm"),
    }
    qt = tmp_path / "quicktex.dds"
    encoder = quicktex.s3tc.bc1.BC1Encoder(5)
    quicktex.dds.encode(Image.fromarray(photo(W, H), "RGBA"), encoder, "DXT1", mip_count=1).save(qt)
    files["quicktex DXT1"] = (qt, "bc1rgbaunormsrgb")
    for what, (file, fmt) in files.items():
        res = render_dds(renderer, tmp_path, file)
        tex = texture_record(res)
        assert (tex["format"], tex["source"], tex["bytes"]) == (fmt, "dds", bc1.level_bytes(W, H)), what
        gpu = decode_with(renderer, file, tmp_path / "gpu.png", "--gpu")
        if fmt.endswith("srgb"):
            np.testing.assert_array_equal(res.srgb[..., :3], gpu[..., :3], err_msg=what)
        else:
            np.testing.assert_array_equal(np.round(res.linear[..., :3] * 255).astype(np.uint8), gpu[..., :3], err_msg=what)
        spec = bc1.decode(bc1.read_dds(file).levels[0], W, H)
        assert np.abs(spec[..., :3].astype(int) - gpu[..., :3].astype(int)).max() <= 1, what
    # The scene's srgb overrides what the header says.
    assert texture_record(render_dds(renderer, tmp_path, files["DX10 BC1_UNORM"][0], srgb=True))["format"] == "bc1rgbaunormsrgb"


def test_a_dds_chain_is_used_when_whole_and_completed_when_not(renderer, tmp_path):
    png = save_png(tmp_path / "p.png", photo(W, H))
    full = tmp_path / "full.dds"
    assert renderer.run_raw(["bc1", "encode", png, "-o", full, "--mips"]).returncode == 0
    for file, from_file in [(full, 6), (pillow_dds(tmp_path), 1)]:
        sc = texel_exact_scene(W, H, {"file": str(file)})
        sc["samplers"]["nearest"]["lod_max_clamp"] = 32.0
        res = renderer.render(sc, base_dir=tmp_path)
        tex = texture_record(res)
        assert (tex["mip_levels"], tex["levels_from_file"]) == (6, from_file), file.name
        made = [m for m in res.stats["mip_generation"] if m["texture"] == "tex"][0]
        assert made["method"] == ("file" if from_file == 6 else "cpu"), made


def test_bc1_encode_declares_srgb_in_a_dx10_header(renderer, tmp_path):
    png = save_png(tmp_path / "p.png", photo(8, 8))
    for extra, dxgi in [([], 72), (["--linear"], 71)]:
        out = tmp_path / f"o{dxgi}.dds"
        assert renderer.run_raw(["bc1", "encode", png, "-o", out, *extra]).returncode == 0
        data = out.read_bytes()
        assert data[84:88] == b"DX10" and int.from_bytes(data[128:132], "little") == dxgi, extra
        assert len(data) == 148 + bc1.level_bytes(8, 8)
        assert bc1.read_dds(out).levels[0] == data[148:]


def test_bad_dds_input_exits_2_with_file_pointer_and_offset(renderer, tmp_path):
    good = pillow_dds(tmp_path).read_bytes()
    (tmp_path / "cut.dds").write_bytes(good[:-5])
    Image.fromarray(photo(W, H), "RGBA").save(tmp_path / "bc3.dds", pixel_format="BC3")
    Image.fromarray(photo(W, H), "RGBA").save(tmp_path / "raw.dds")
    pillow_dds(tmp_path, "odd.dds", photo(30, 20))
    cases = {
        "cut.dds": f"truncated at byte {len(good) - 5}",
        "bc3.dds": "BC3",
        "raw.dds": "not BC1",
        "odd.dds": "30×20",
    }
    for file, text in cases.items():
        path = tmp_path / f"{file}.json"
        path.write_text(json.dumps(texel_exact_scene(W, H, {"file": file})))
        cp = renderer.run_raw(["render", path, "-o", tmp_path / "o.png"])
        assert cp.returncode == 2, (file, cp.stderr)
        assert "/textures/tex/file: " in cp.stderr and file in cp.stderr and text in cp.stderr, (file, cp.stderr)
        assert "panicked" not in cp.stderr
    assert not (tmp_path / "o.png").exists()
