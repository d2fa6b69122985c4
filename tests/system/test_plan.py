"""Model no more than a scene needs: the stats list exactly the passes and resources a simple
scene calls for (DESIGN.md, "Data flow")."""

from __future__ import annotations

import math

from support.scenes_lib import texel_exact_scene


def textures(stats, role=None):
    return [r for r in stats["resources"] if r["kind"] == "texture" and (role is None or r.get("role") == role)]


def checker(w, h):
    return {"procedural": {"checker": {"size": [w, h], "cell": 4}}}


def test_no_mips_without_a_sampler_that_reads_them(renderer):
    w, h = 64, 48
    res = renderer.render(texel_exact_scene(w, h, checker(w, h)))  # nearest, lod_max_clamp 0
    st = res.stats
    assert [p["name"] for p in st["passes"]] == ["main"], st["passes"]
    mats = textures(st, "material texture")
    assert len(mats) == 1, mats
    assert mats[0]["mip_levels"] == 1 and mats[0]["bytes"] == w * h * 4, mats[0]
    assert all(t.get("sample_count", 1) == 1 for t in textures(st)), "MSAA target without MSAA"
    assert st["shader_variants"] == ["unlit+texture"], st["shader_variants"]


def test_full_mip_chain_when_a_sampler_reads_mips(renderer):
    w, h = 64, 48
    sc = texel_exact_scene(w, h, checker(w, h))
    sc["samplers"]["nearest"]["lod_max_clamp"] = 32.0
    mats = textures(renderer.render(sc).stats, "material texture")
    assert len(mats) == 1, mats
    levels = int(math.floor(math.log2(max(w, h)))) + 1
    assert mats[0]["mip_levels"] == levels, mats[0]
    expected = sum(max(w >> k, 1) * max(h >> k, 1) * 4 for k in range(levels))
    assert mats[0]["bytes"] == expected, (mats[0], expected)


def test_unused_texture_is_not_uploaded(renderer):
    w, h = 16, 16
    sc = texel_exact_scene(w, h, checker(w, h))
    sc["textures"]["unused"] = checker(256, 256)
    mats = textures(renderer.render(sc).stats, "material texture")
    assert [t["label"] for t in mats] == ["tex"], mats
