"""BC1 (DXT1): the decoders agree (NumPy, `footprint bc1 decode`, Pillow), the GPU's own
decode stays within one level of the specification's, the renderer samples what the GPU
decodes, the DDS files interoperate, and no block of any test image decodes worse than its
best single colour."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image
from skimage import data as skdata

from py_harness.core import metrics
from py_harness.core.paths import artifacts_dir
from py_harness.families.compression import bc1
from support.scenes_lib import texel_exact_scene

MODES = ["fast", "hq"]


def random_blocks(rng, n: int) -> bytes:
    """n random blocks, half with c0 > c1 (4 colours), half not; every texel's index random."""
    raw = rng.integers(0, 256, size=(n, 8), dtype=np.uint8)
    c0 = raw[:, 0].astype(np.uint16) | raw[:, 1].astype(np.uint16) << 8
    c1 = raw[:, 2].astype(np.uint16) | raw[:, 3].astype(np.uint16) << 8
    swap = (c0 > c1) != (np.arange(n) % 2 == 0)
    raw[swap, 0:2], raw[swap, 2:4] = raw[swap, 2:4].copy(), raw[swap, 0:2].copy()
    return raw.tobytes()


def photo(w: int, h: int, alpha=None) -> np.ndarray:
    """A w×h RGBA crop of scikit-image's astronaut (alpha opaque unless given)."""
    img = skdata.astronaut()[100 : 100 + h, 180 : 180 + w]
    a = np.full((h, w, 1), 255, np.uint8) if alpha is None else alpha[..., None].astype(np.uint8)
    return np.ascontiguousarray(np.concatenate([img, a], -1))


def save_png(path, rgba: np.ndarray):
    Image.fromarray(rgba, "RGBA").save(path)
    return path


def encode(renderer, png, dds, mode="fast", *extra):
    cp = renderer.run_raw(["bc1", "encode", png, "-o", dds, "--mode", mode, *extra])
    assert cp.returncode == 0, cp.stderr
    return bc1.read_dds(dds)


def decode_with(renderer, dds, out, *extra) -> np.ndarray:
    cp = renderer.run_raw(["bc1", "decode", dds, "-o", out, *extra])
    assert cp.returncode == 0, cp.stderr
    with Image.open(out) as im:
        return np.asarray(im.convert("RGBA"))


def test_numpy_and_footprint_decoders_agree(renderer, tmp_path, rng):
    """The two implementations of the specification's decoder, bit for bit, on random
    blocks of both modes in a level with partial blocks."""
    w, h = 37, 22
    blocks = random_blocks(rng, bc1.level_bytes(w, h) // 8)
    dds = bc1.write_dds(tmp_path / "r.dds", w, h, [blocks])
    ours = decode_with(renderer, dds, tmp_path / "r.png")
    np.testing.assert_array_equal(ours, bc1.decode(blocks, w, h))


def test_pillow_reads_our_dds_files(renderer, tmp_path):
    """Pillow, an independent reader, opens what `bc1 encode --mips --linear` writes (the DX10
    header with BC1_UNORM: Pillow 13 reads no BC1_UNORM_SRGB, the default for sRGB texels), as
    the right size, within one level of our decode (Pillow rounds the interpolations down where
    the specification's exact values round to nearest)."""
    img = photo(64, 40)
    dds = tmp_path / "p.dds"
    t = encode(renderer, save_png(tmp_path / "p.png", img), dds, "fast", "--mips", "--linear")
    assert len(t.levels) == 7  # 64×40, 32×20, 16×10, 8×5, 4×2, 2×1, 1×1
    assert [len(l) for l in t.levels] == [bc1.level_bytes(*bc1.level_size(64, 40, l)) for l in range(7)]
    with Image.open(dds) as im:
        assert im.format == "DDS" and im.size == (64, 40)
        theirs = np.asarray(im.convert("RGBA"))
    ours = bc1.decode(t.levels[0], 64, 40)
    diff = np.abs(theirs.astype(int) - ours.astype(int))
    assert diff.max() <= 1, diff.max()
    assert 0 < np.count_nonzero(diff) < diff.size // 4  # they do differ, a little


def test_we_read_pillows_dds_files(renderer, tmp_path):
    """A DXT1 file Pillow writes (its own encoder) decodes with `footprint bc1 decode` exactly
    as the NumPy decoder decodes its blocks, and close to the image Pillow encoded."""
    img = photo(40, 24)
    path = tmp_path / "pillow.dds"
    Image.fromarray(img, "RGBA").save(path, pixel_format="DXT1")
    t = bc1.read_dds(path)
    ours = decode_with(renderer, path, tmp_path / "pillow.png")
    np.testing.assert_array_equal(ours, bc1.decode(t.levels[0], 40, 24))
    assert bc1.psnr_rgb(img, ours) > 28  # measured 33.6 dB: a real encoding of the photo


def test_gpu_decode_is_the_specification_within_one_level(renderer, tmp_path, rng):
    """The GPU's own BC1 decode (a Bc1RgbaUnorm texture read with textureLoad) against the
    specification's, on 4096 random blocks: endpoints, alpha and the 3-colour midpoint exact,
    the 4-colour interpolations within one level (the D3D tolerance). On lavapipe the 4-colour
    interpolations are a + ⌊85(b−a)/256⌋ and a + ⌊170(b−a)/256⌋ exactly. The counts go to
    test-artifacts/bc1_gpu_decode/report.json."""
    w = h = 256
    blocks = random_blocks(rng, (w // 4) * (h // 4))
    dds = bc1.write_dds(tmp_path / "g.dds", w, h, [blocks])
    gpu = decode_with(renderer, dds, tmp_path / "g.png", "--gpu")
    spec = bc1.decode(blocks, w, h)
    c0, c1, idx = bc1.split_blocks(blocks)
    texel_index = (idx[:, None] >> (2 * np.arange(16, dtype=np.uint32))) & 3
    per_block = lambda img: img.reshape(h // 4, 4, w // 4, 4, 4).swapaxes(1, 2).reshape(-1, 16, 4).astype(int)
    g, s = per_block(gpu), per_block(spec)
    four = np.broadcast_to((c0 > c1)[:, None], texel_index.shape)
    diff = g - s
    report = {"blocks": len(c0), "texels": int(texel_index.size), "channel_values_differing": int(np.count_nonzero(diff))}
    for name, sel in {
        "endpoints": texel_index < 2,
        "four_colour_index_2": four & (texel_index == 2),
        "four_colour_index_3": four & (texel_index == 3),
        "three_colour_midpoint": ~four & (texel_index == 2),
        "three_colour_transparent": ~four & (texel_index == 3),
    }.items():
        d = diff[sel][:, :3]
        report[name] = {"values": int(d.size), "differing": int(np.count_nonzero(d)), "max_abs": int(np.abs(d).max(initial=0))}
    a, b = bc1.expand565(c0).astype(int), bc1.expand565(c1).astype(int)
    lavapipe = {2: a + (85 * (b - a)) // 256, 3: a + (170 * (b - a)) // 256}
    model_misses = sum(int(np.count_nonzero((g[:, :, :3] != lavapipe[e][:, None, :])[four & (texel_index == e)])) for e in (2, 3))
    report["four_colour_values_not_a_plus_floor_85_or_170_times_b_minus_a_over_256"] = model_misses
    info = renderer.info()
    report["adapter"] = info["adapter"]["name"]
    out = artifacts_dir() / "bc1_gpu_decode"
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(json.dumps(report, indent=2))
    print(json.dumps(report, indent=2))
    assert np.abs(diff).max() <= 1, report
    assert np.array_equal(g[..., 3], s[..., 3]), "alpha differs"
    for exact in ["endpoints", "three_colour_midpoint", "three_colour_transparent"]:
        assert report[exact]["differing"] == 0, report
    # measured on lavapipe: 20378 of 49329 4-colour interpolated channel values (41%) one
    # level off, every one of them as the formula above says
    assert report["four_colour_index_2"]["differing"] > 0 or "llvmpipe" not in report["adapter"]
    if "llvmpipe" in report["adapter"]:
        assert model_misses == 0, report


@pytest.mark.parametrize("srgb", [False, True])
def test_renderer_samples_what_the_gpu_decodes(renderer, tmp_path, srgb):
    """A texel-exact scene of a BC1 texture shows the GPU's decode of the very blocks `bc1
    encode` makes (same encoder, same mode): exactly for linear data, and through the sRGB
    decode (after the block decode) for sRGB textures."""
    w, h = 64, 48
    png = save_png(tmp_path / "t.png", photo(w, h))
    t = encode(renderer, png, tmp_path / "t.dds", "hq")
    gpu = decode_with(renderer, tmp_path / "t.dds", tmp_path / "g.png", "--gpu")
    res = renderer.render(texel_exact_scene(w, h, {"file": str(png), "srgb": srgb, "compression": "bc1", "bc1_mode": "hq"}))
    if srgb:
        expected = metrics.srgb8_to_linear(gpu[..., :3])
        # the tolerances of tests/wrap_modes/test_texel_exact.py's sRGB decode
        assert np.abs(res.linear[..., :3] - expected).max() <= 3.3e-3
        np.testing.assert_array_equal(res.srgb[..., :3], gpu[..., :3])
    else:
        np.testing.assert_array_equal(np.round(res.linear[..., :3] * 255).astype(np.uint8), gpu[..., :3])
    # and the spec decode of those blocks is within a level of it
    assert np.abs(bc1.decode(t.levels[0], w, h)[..., :3].astype(int) - gpu[..., :3].astype(int)).max() <= 1
    tex = [r for r in res.stats["resources"] if r.get("label") == "tex"][0]
    assert tex["format"] == ("bc1rgbaunormsrgb" if srgb else "bc1rgbaunorm")


def test_stats_count_compressed_bytes_and_the_savings(renderer, tmp_path):
    """With mips: every level in 8-byte blocks (a 2×2 or 1×1 level still takes a block)."""
    png = save_png(tmp_path / "t.png", photo(64, 32))
    sc = texel_exact_scene(64, 32, {"file": str(png), "compression": "bc1"})
    sc["samplers"]["nearest"]["lod_max_clamp"] = 32.0
    res = renderer.render(sc)
    tex = [r for r in res.stats["resources"] if r.get("label") == "tex"][0]
    sizes = [bc1.level_size(64, 32, l) for l in range(7)]
    assert tex["mip_levels"] == 7
    assert tex["bytes"] == sum(bc1.level_bytes(*s) for s in sizes) == 8 * (128 + 32 + 8 + 2 + 1 + 1 + 1)
    assert tex["rgba8_bytes"] == sum(4 * a * b for a, b in sizes)
    assert tex["bytes_saved"] == tex["rgba8_bytes"] - tex["bytes"]
    assert (tex["compression"], tex["bc1_mode"]) == ("bc1", "fast")


def test_bad_compression_input_is_reported_with_its_pointer(renderer, tmp_path):
    odd = save_png(tmp_path / "odd.png", photo(30, 20))
    sc = texel_exact_scene(30, 20, {"file": str(odd), "compression": "bc1"})
    sc["textures"]["grid"] = {"procedural": {"grid": {"size": [18, 16]}}, "compression": "bc1"}
    sc["textures"]["plain"] = {"procedural": {"grid": {}}, "bc1_mode": "hq"}
    sc["textures"]["zip"] = {"procedural": {"grid": {}}, "compression": "zip"}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(sc))
    cp = renderer.run_raw(["validate", path])
    assert cp.returncode == 2 and "zip" in cp.stderr and "/textures/zip/compression" in cp.stderr, cp.stderr
    del sc["textures"]["zip"]
    path.write_text(json.dumps(sc))
    cp = renderer.run_raw(["validate", path])
    assert cp.returncode == 2, cp.stderr
    lines = cp.stderr.strip().splitlines()
    assert any("/textures/plain/bc1_mode" in l for l in lines), lines
    del sc["textures"]["plain"]
    path.write_text(json.dumps(sc))
    cp = renderer.run_raw(["validate", path])
    lines = cp.stderr.strip().splitlines()
    assert cp.returncode == 2 and len(lines) == 2, lines
    assert "/textures/tex/compression: bc1 needs" in lines[1] and "30×20" in lines[1], lines
    assert "/textures/grid/compression" in lines[0] and "18×16" in lines[0], lines


def test_cli_bad_input_exits_2_and_leaves_no_file(renderer, tmp_path):
    png = save_png(tmp_path / "p.png", photo(8, 8))
    out = tmp_path / "o.dds"
    for args, text in [
        (["bc1", "encode", tmp_path / "missing.png", "-o", out], "cannot read"),
        (["bc1", "encode", tmp_path / "p.png", "-o", tmp_path / "no" / "o.dds"], "does not exist"),
        (["bc1", "encode", png, "-o", out, "--mode", "slow"], "slow"),
        (["bc1", "decode", png, "-o", tmp_path / "o.png"], "not a DDS"),
    ]:
        cp = renderer.run_raw(args)
        assert cp.returncode == 2, (args, cp.stderr)
        assert text in cp.stderr, cp.stderr
        assert "panicked" not in cp.stderr
    assert not out.exists() and not (tmp_path / "o.png").exists()
    truncated = tmp_path / "t.dds"
    encode(renderer, png, truncated)
    truncated.write_bytes(truncated.read_bytes()[:-3])
    cp = renderer.run_raw(["bc1", "decode", truncated, "-o", tmp_path / "o.png"])
    assert cp.returncode == 2 and "truncated" in cp.stderr and len(cp.stderr.strip().splitlines()) == 1, cp.stderr


def stability_images() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(11)
    y, x = np.mgrid[0:32, 0:48]
    grad = np.stack([x * 255 // 47, y * 255 // 31, (x + y) * 255 // 78, np.full_like(x, 255)], -1)
    cut = photo(32, 32, alpha=np.where((np.add.outer(np.arange(32), np.arange(32)) // 5) % 3 == 0, 0, 255))
    soft = photo(16, 16, alpha=rng.integers(0, 256, (16, 16)))
    return {
        "gradient": grad.astype(np.uint8),
        "noise": np.concatenate([rng.integers(0, 256, (20, 28, 3)), np.full((20, 28, 1), 255)], -1).astype(np.uint8),
        "grey_noise": np.concatenate([np.repeat(rng.integers(100, 140, (16, 16, 1)), 3, -1), np.full((16, 16, 1), 255)], -1).astype(np.uint8),
        "single_colour": np.tile(np.array([37, 201, 118, 255], np.uint8), (12, 8, 1)),
        "black": np.tile(np.array([0, 0, 0, 255], np.uint8), (8, 8, 1)),
        "white": np.tile(np.array([255, 255, 255, 255], np.uint8), (8, 8, 1)),
        "alpha_cutout": cut,
        "alpha_noise": soft,
        "one_texel": np.array([[[200, 13, 77, 255]]], np.uint8),
        "five_by_three": photo(5, 3),
        "seven_by_nine": photo(7, 9),
    }


@pytest.mark.parametrize("mode", MODES)
def test_stability_no_block_worse_than_its_best_single_colour(renderer, tmp_path, mode):
    """Gradients, noise, one colour, black, white, alpha cutouts, 1×1 and sizes that are not
    multiples of 4: the right size, one bit of alpha exactly where alpha ≥ 128, and no block
    worse than the best single colour of its texels (computed here by brute force)."""
    for name, img in stability_images().items():
        t = encode(renderer, save_png(tmp_path / f"{name}.png", img), tmp_path / f"{name}.dds", mode)
        h, w = img.shape[:2]
        assert (t.width, t.height) == (w, h)
        dec = bc1.decode(t.levels[0], w, h)
        np.testing.assert_array_equal(dec[..., 3], np.where(img[..., 3] >= 128, 255, 0), err_msg=name)
        err = bc1.block_errors(img, dec)
        best = bc1.best_single_colour_errors(img)
        worst = np.argmax(err - best)
        assert np.all(err <= best), f"{name}: block {worst} error {err[worst]} > single colour {best[worst]}"
        if name in ("black", "white", "single_colour"):
            assert err.max() == best.max() <= 16 * 3  # one level per channel at most


def test_bench_reports_speed_and_the_psnr_of_its_output(renderer, tmp_path):
    png = save_png(tmp_path / "b.png", photo(64, 64))
    cp = renderer.run_raw(["bc1", "bench", "--mode", "fast", "--min-time", "0", "--threads", "2", "--dds-dir", tmp_path, png])
    assert cp.returncode == 0, cp.stderr
    r = json.loads(cp.stdout)
    (im,) = r["images"]
    assert (r["mode"], r["threads"], im["width"], im["height"]) == ("fast", 2, 64, 64)
    for k in ["one_thread", "all_threads"]:
        assert im[k]["runs"] >= 3 and im[k]["mpix_per_s"] > 0 and im[k]["best_s"] <= im[k]["median_s"]
    t = bc1.read_dds(im["dds"])
    assert im["psnr_db"] == pytest.approx(bc1.psnr_rgb(photo(64, 64), bc1.decode(t.levels[0], 64, 64)), abs=1e-9)


def test_pareto_front():
    from py_harness.families.compression.chart import pareto_front

    pts = [(1.0, 36.0), (10.0, 35.0), (5.0, 34.0), (100.0, 33.0), (10.0, 35.0 - 1e-9)]
    assert pareto_front(pts) == [0, 1, 3]


def test_compression_chart_runs(tmp_path):
    """The chart command end to end on one photo, one quicktex level, no timing repeats."""
    import subprocess
    import sys

    from py_harness.core.paths import REPO_ROOT

    cp = subprocess.run(
        [sys.executable, "-m", "py_harness", "chart", "compression", "--photos", "coffee", "--levels", "0",
         "--min-time", "0", "--no-gpu", "--quick", "--out", str(tmp_path)],
        capture_output=True, text=True, cwd=REPO_ROOT, timeout=120,
    )
    assert cp.returncode == 0, cp.stderr[-2000:]
    for name in ["compression.png", "compression.csv", "compression.json", "compression_error_maps.png"]:
        assert (tmp_path / name).stat().st_size > 0, name
    report = json.loads((tmp_path / "compression.json").read_text())
    encoders = [s["encoder"] for s in report["summary"]]
    assert encoders == ["footprint fast", "footprint hq", "etcpak", "intel_tex_2 (ISPC)", "rgbcx 0 (quicktex)"]
    assert len(report["runs"]) == 5 and any(s["pareto"] for s in report["summary"])
    # --quick compares fast alone on the crop set (hq against rgbcx 18 takes half a minute)
    assert [(c["mode"], c["level"], c["crops"]) for c in report["crop_set"]["comparisons"]] == [("fast", 0, 47)]
    psnr = {s["encoder"]: s["mean_psnr_spec_db"] for s in report["summary"]}
    # measured on coffee: hq 35.74, fast 35.45, ISPC 35.05, rgbcx 0 34.82, etcpak 32.91 dB
    assert (psnr["footprint hq"] > psnr["footprint fast"] > psnr["intel_tex_2 (ISPC)"] > psnr["rgbcx 0 (quicktex)"]
            > psnr["etcpak"])


def test_fast_beats_rgbcx_level_0_on_every_photo_and_crop(renderer):
    """The claim "fast is at or above rgbcx level 0" on each of the chart's six photos and on
    every 256² crop of scikit-image's colour photos (rgbcx through quicktex, both decoded by
    the specification's decoder). Measured margins: at least 0.099 dB on the photos (brick),
    0.122 dB on the crops."""
    from py_harness.families.compression import chart

    images = {f"{n} (whole)": img for n, img in chart.load_photos(chart.PHOTOS).items()} | chart.crop_set()
    (c,) = chart.compare_on_crops(renderer.binary, [("fast", 0)], images)
    assert c.crops == len(images) == 6 + 47
    assert c.share_won == 1.0 and c.mean_footprint_db > c.mean_rgbcx_db, (c.share_won, c.mean_footprint_db, c.mean_rgbcx_db)
    lost = [(n, round(m, 3)) for n, m in zip(images, np.subtract(c.footprint_db, c.rgbcx_db)) if m < 0]
    assert not lost, f"fast loses to rgbcx 0 on {lost}"


def test_hq_beats_rgbcx_level_18_on_every_photo(renderer):
    """The claim "hq is at or above rgbcx level 18" on the 128² centre of each of the chart's six
    photos (rgbcx 18 runs at 0.16 MPix/s: the whole photos take a minute, the chart measures
    them), with the mean and the share won. Measured margins: +0.011 dB (chelsea) to +0.069 dB
    (rocket); on the whole photos +0.011 (brick) to +0.065 dB (rocket)."""
    from py_harness.families.compression import chart

    def centre(img, n=128):
        h, w = img.shape[:2]
        y, x = (h - n) // 2, (w - n) // 2
        return np.ascontiguousarray(img[y:y + n, x:x + n])

    images = {f"{n} (centre 128²)": centre(img) for n, img in chart.load_photos(chart.PHOTOS).items()}
    (c,) = chart.compare_on_crops(renderer.binary, [("hq", 18)], images)
    assert c.crops == len(images) == 6
    margins = np.subtract(c.footprint_db, c.rgbcx_db)
    assert c.share_won == 1.0 and c.mean_footprint_db > c.mean_rgbcx_db, (c.share_won, c.mean_footprint_db, c.mean_rgbcx_db)
    lost = [(n, round(m, 3)) for n, m in zip(images, margins) if m < 0]
    assert not lost, f"hq loses to rgbcx 18 on {lost}"
