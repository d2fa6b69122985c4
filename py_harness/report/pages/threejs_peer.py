"""The three.js page: footprint against three.js, a renderer nobody here wrote, on glTF content
(:mod:`py_harness.families.gltf_peer`, :mod:`py_harness.oracles.threejs`)."""

from __future__ import annotations

from ...families import gltf_peer as gp
from ...oracles import threejs
from ..page import Page, PageSpec

# the quick report's (the report test's): one of each kind
QUICK_CASES = ("magnify_linear", "wrap_mirror_repeat_nearest", "minify_lod1_nearest", "minify_lod2_nearest_mipmap_nearest",
               "minify_lod3_nearest_mipmap_nearest", "floor_linear_mipmap_linear")


def measure_threejs(page: Page) -> None:
    """Every case (or, quick, a few) and every committed glTF scene through both renderers."""
    out = page.dir / "compare"
    cases = [c for c in gp.CASES if c.name in QUICK_CASES] if page.quick else gp.CASES
    with threejs.ThreeJS() as peer:
        rows, study = gp.run(out, peer, page.renderer, binary=page.renderer.binary, cases=cases)
        info = peer.info
    page.para(f"three.js r{info['three']} (npm three {threejs.pinned_version()}, package-lock.json) on "
              f"{info['renderer']}, {info['webgl']}; footprint on {page.ctx.info.get('adapter', {}).get('name', 'its device')}.")
    page.heading("FLIP per file")
    page.table(["file", "made by", "should agree", "mean FLIP", "largest difference (8-bit steps)",
                "pixels differing", "FLIP limit", "difference limit", "within", "import vs twin: largest difference",
                "import's FLIP", "import's largest difference"],
               [[r.file, "pygltflib (footprint: the JSON twin)" if r.kind == "case" else "scenes/gltf",
                 r.agree, r.mean_flip, r.max_abs_8bit, r.share_pixels_differing, r.flip_limit, r.max_abs_limit, r.within,
                 r.import_vs_twin_max_abs, r.import_flip, r.import_max_abs_8bit]
                for r in rows],
               caption=f"footprint's render (of the case's JSON twin) is FLIP's reference; the limits are the measured "
                       f"values × {gp.MARGIN} (FLIP) and the measured largest difference, asserted per file by "
                       "tests/gltf/test_threejs_peer.py; the import: footprint's glTF import of the same .glb, its "
                       "largest difference from the twin and its own FLIP against three.js")
    for r in rows:
        page.heading(r.file, 3)
        ours, theirs, fmap = r.images
        page.comparison((ours, "footprint"), [(theirs, f"three.js: FLIP {r.mean_flip:.5f}, largest difference "
                                                       f"{r.max_abs_8bit}", fmap, "FLIP map (magma)")], pixelated=True)
        page.add_headline(r.file, r.mean_flip, "FLIP of three.js against footprint", None, "")
    if study:
        page.heading("Why the minified levels differ: the mip chains")
        page.table(["level", *gp.MIP_MODELS],
                   [[f"footprint, level {s['lod']}", *(s[f"footprint: {m}"] for m in gp.MIP_MODELS)] for s in study]
                   + [[f"three.js, level {s['lod']}", *(s[f"three.js: {m}"] for m in gp.MIP_MODELS)] for s in study],
                   caption="mean absolute difference (8-bit steps) of a quad minified by exactly 2^level with "
                           "NEAREST_MIPMAP_NEAREST (each pixel one texel of the level) from three models of the level")
        page.note("footprint's chain is the box filter in linear light from level 0, every level from exact sums "
                  "(rounded once); three.js calls glGenerateMipmap, which SwiftShader implements as the same linear-"
                  "light box applied to the stored 8-bit sRGB level above, so each level inherits the rounding of "
                  "the one before. Level 1 is the same in both; from level 2 on they part by the tenth of a step "
                  "per channel the table shows, which is all the minified cases' FLIP is made of. Neither averages "
                  "sRGB values (the third column).")
    page.note("Where they agree exactly: nearest filtering of level 0 at every magnification, minification and wrap "
              "mode (the texel the glTF formulas give, in both). Bilinear differs by one rounding step in about a "
              "quarter of the pixels: SwiftShader's filter weights are fixed point. On the receding floor the two "
              "GPUs' level-of-detail approximations choose neighbouring levels at some pixels. three.js sets no "
              "anisotropy of its own (Texture.anisotropy is 1 unless the application raises it, up to the "
              f"{info['maxAnisotropy']} SwiftShader offers), so both render these files isotropically.")
    off = [r for r in rows if r.import_vs_twin_max_abs]
    if off:
        page.note("Where footprint's import of a case differs from the case's JSON twin: "
                  + "; ".join(f"{r.file} by up to {r.import_vs_twin_max_abs} steps in {r.import_vs_twin_share:.2%} of "
                              f"the pixels (FLIP {r.import_flip:.5f} against three.js)" for r in off)
                  + ". A minFilter of NEAREST or LINEAR is imported as lod_max_clamp 0, under which Vulkan takes the "
                    "mag filter for minified pixels (it chooses by the clamped level of detail); the twins use a clamp "
                    "of 0.25 with the nearest mip, which is level 0 with the min filter. A perspective camera's "
                    "rotation is read from the node's quaternion, the twin's from the exact eye and target.")
    page.data([out / "threejs_peer.json"])


SPEC = PageSpec(
    "threejs-peer", "glTF content against three.js", "slides 23–36 (magnification, minification, mip-mapping)",
    """The same glTF files rendered by footprint and by three.js, the web's most used renderer, which nobody here
        wrote: three.js in Debian's headless Chromium (WebGL 2 on SwiftShader, tone mapping off, sRGB output, no
        antialiasing, the file's own camera), footprint on lavapipe. The files are written by pygltflib: textured
        quads at each glTF sampler mode and wrap mode, magnified, minified by exactly 2, 4 and 8 (so a pixel reads
        one texel of one mip level) and a receding floor; the committed scenes of scenes/gltf/ follow.

        Each file shows footprint's render, three.js's and the FLIP map between them (flip or wipe between the two
        by mouse or keyboard). Where the two differ the page measures why.""",
    measure=measure_threejs, baseline="magnify_nearest")
