"""Mip chains made on the GPU (wgsl/mipgen/mipgen.wgsl) through the whole renderer: the stats show the
pass and its transient resources, and the levels a sampler reads match the CPU reference's.
(Every level of every case is compared texel for texel in renderer/gpu/src/techniques/mipgen/'s tests.)"""

from __future__ import annotations

import numpy as np
import pytest

from support.scenes_lib import texel_exact_scene


def noise_texture(w, h, **extra):
    return {"procedural": {"value_noise": {"size": [w, h], "cell": 8, "octaves": 3, "seed": 5}}, "srgb": True, **extra}


def mip_scene(w, h, **extra):
    sc = texel_exact_scene(w, h, noise_texture(w, h, **extra))
    sc["samplers"]["nearest"]["lod_max_clamp"] = 32.0
    return sc


def test_gpu_generation_is_a_compute_pass_with_its_resources(renderer):
    st = renderer.render(mip_scene(61, 37, mip_kernel="lanczos3")).stats
    names = [p["name"] for p in st["passes"]]
    assert names == ["mipgen", "main"], names
    mip = st["passes"][0]
    assert mip["kind"] == "compute" and mip["kernel"] == "lanczos3" and mip["texture"] == "tex", mip
    assert mip["levels"] == 6 and mip["dispatches"] == 5, mip
    if st["adapter"]["backend"] == "vulkan" and mip["gpu_time_ms"] is not None:
        assert mip["gpu_time_ms"] >= 0
    (tex,) = [r for r in st["resources"] if r.get("role") == "material texture"]
    assert tex["mip_levels"] == 6 and tex["mip_generation"] == "gpu" and tex["mip_kernel"] == "lanczos3", tex
    # The upload's own resources are the pass's, not the frame's.
    transient = {r["label"]: r["bytes"] for r in mip["transient_resources"]}
    # The float ping-pong levels: 30×18 and 15×9 texels of 16 bytes.
    assert transient["mipgen float A"] == 30 * 18 * 16 and transient["mipgen float B"] == 15 * 9 * 16, transient
    assert transient["mipgen texels"] > 0 and transient["mipgen taps"] > 0
    assert mip["transient_bytes"] == sum(transient.values())
    assert not any(r["label"].startswith("mipgen") for r in st["resources"])
    (gen,) = st["mip_generation"]
    assert gen["method"] == "gpu" and gen["texture"] == "tex" and gen["wall_ms"] > 0, gen


def test_a_cached_chain_is_not_made_again(renderer):
    """In the service the texture and its chain are cached: the next frame runs no mipgen pass
    (passes are the GPU work of the frame), and the texture still says how its chain was made."""
    sc = mip_scene(33, 17)
    renderer.render(sc)
    st = renderer.render(sc).stats
    (tex,) = [r for r in st["resources"] if r.get("role") == "material texture"]
    if not tex["reused"]:
        pytest.skip("one process per render: nothing is cached")
    assert [p["name"] for p in st["passes"]] == ["main"]
    assert st["mip_generation"] == []
    assert tex["mip_generation"] == "gpu" and tex["mip_kernel"] == "box" and tex["mip_levels"] == 6


def test_cpu_generation_has_no_pass(renderer):
    st = renderer.render(mip_scene(61, 37, mip_generation="cpu")).stats
    assert [p["name"] for p in st["passes"]] == ["main"]
    (gen,) = st["mip_generation"]
    assert gen["method"] == "cpu" and gen["kernel"] == "box", gen
    (tex,) = [r for r in st["resources"] if r.get("role") == "material texture"]
    assert tex["mip_generation"] == "cpu" and tex["mip_levels"] == 6


@pytest.mark.parametrize("kernel", ["box", "lanczos3"])
def test_sampled_levels_match_the_cpu_chain(renderer, kernel):
    """Each level drawn at one texel per pixel (nearest, LOD clamped to the level): the GPU
    chain's image is the CPU chain's to within one 8-bit step."""
    w, h = 255, 77

    def level_image(level, method):
        lw, lh = max(w >> level, 1), max(h >> level, 1)
        sc = texel_exact_scene(lw, lh, noise_texture(w, h, mip_kernel=kernel, mip_generation=method))
        sc["samplers"]["nearest"].update(lod_min_clamp=float(level), lod_max_clamp=float(level))
        return renderer.render(sc)

    for level in (1, 4, 7):
        gpu, cpu = level_image(level, "gpu"), level_image(level, "cpu")
        d = np.abs(gpu.srgb.astype(int) - cpu.srgb.astype(int))
        assert d.max() <= 1, f"{kernel} level {level}: GPU and CPU differ by {d.max()} levels"
    # The sampler really reads the chain: the 1×1 level is the mean of level 0 in linear light.
    base = level_image(0, "gpu").linear[..., :3].mean(axis=(0, 1))
    assert gpu.srgb.shape == (1, 1, 4)
    np.testing.assert_allclose(gpu.linear[0, 0, :3], base, atol=0.01)
