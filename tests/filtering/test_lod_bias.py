"""`lod_bias` shifts the level of detail before mip selection (applied in the shader with
textureSampleBias, since WebGPU samplers have none), and only bias-using pipelines pay for it.

One texel per pixel gives LOD 0. A one-texel checker's level 1 is uniform grey (the linear
mean of black and white), so with nearest-mip selection a bias below 0.5 must still show the
checker and a bias above 0.5 must show level 1.
"""

from __future__ import annotations

import numpy as np
import pytest

from support.scenes_lib import texel_exact_scene

W = H = 32
CHECKER = {"procedural": {"checker": {"size": [W, H], "cell": 1}}}


def render(renderer, bias: float):
    sc = texel_exact_scene(W, H, CHECKER)
    sc["samplers"]["nearest"].update({"lod_max_clamp": 32.0, "lod_bias": bias})
    return renderer.render(sc)


@pytest.mark.parametrize("bias", [0.0, 0.4])
def test_small_bias_keeps_level_0(renderer, bias):
    lin = render(renderer, bias).linear[..., 0]
    ys, xs = np.mgrid[0:H, 0:W]
    assert np.array_equal(lin, ((xs + ys) % 2 == 0).astype(np.float32)), "not the level-0 checker"


@pytest.mark.parametrize("bias", [0.6, 1.0])
def test_bias_past_one_half_selects_level_1(renderer, bias):
    lin = render(renderer, bias).linear[..., 0]
    # The mip chain averages in the stored (non-sRGB) values: 0.5 as 8 bits is 128/255.
    assert np.allclose(lin, 128 / 255, atol=1e-3), (lin.min(), lin.max())


def test_only_a_biased_sampler_gets_the_bias_variant(renderer):
    assert render(renderer, 0.0).stats["shader_variants"] == ["unlit+texture"]
    assert render(renderer, 1.0).stats["shader_variants"] == ["unlit+texture+lod_bias"]
