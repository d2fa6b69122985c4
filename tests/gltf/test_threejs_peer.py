"""three.js as a peer (py_harness/oracles/threejs.py): glTF cases written by pygltflib, rendered
by three.js in headless Chromium and by footprint (the case's JSON twin), in one browser for the
whole module.

- agreement: each case within its measured FLIP × margin and its measured largest channel
  difference; nearest filtering of level 0 (magnified, minified, every wrap mode) is exact;
- why the mip levels differ: footprint's chain is the linear-light box from level 0, three.js's
  (SwiftShader's glGenerateMipmap) the box from the 8-bit level above, level by level;
- determinism: the peer renders the same bytes twice;
- offline: every request the page made went to the peer's own loopback server, and the browser
  cannot resolve any other host;
- the pinned version is the installed one.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from py_harness.core import metrics
from py_harness.core.browser import find_chromium
from py_harness.core.paths import REPO_ROOT
from py_harness.families import gltf_peer as gp
from py_harness.oracles import threejs

pytest.importorskip("pygltflib")


def _unavailable(why: str):
    # CI installs chromium and node_modules (scripts/dev.sh setup): there their absence fails
    if os.environ.get("CI"):
        pytest.fail(why)
    pytest.skip(why)


@pytest.fixture(scope="module")
def peer():
    if not find_chromium():
        _unavailable("chromium is not installed (bash scripts/dev.sh setup installs it)")
    try:
        p = threejs.ThreeJS()
    except threejs.PeerUnavailable as e:
        _unavailable(str(e))
    with p:
        yield p


@pytest.fixture(scope="module")
def compared(peer, renderer, tmp_path_factory):
    # 128² FLIPs: one OpenMP thread is faster than one per core on the shared CI machine
    metrics.flip_threads(1)
    try:
        rows, study = gp.run(tmp_path_factory.mktemp("threejs-peer"), peer, renderer, binary=renderer.binary, images=False,
                             imports=set(IMPORTED))
    finally:
        metrics.flip_threads(os.cpu_count() or 1)
    return {r.file: r for r in rows}, study


@pytest.mark.parametrize("case", [c.name for c in gp.CASES])
def test_each_case_is_within_its_measured_threshold(compared, case):
    row = compared[0][case]
    flip_limit, max_limit = gp.threshold(case)
    assert row.mean_flip <= flip_limit and row.max_abs_8bit <= max_limit, (
        f"{case}: FLIP {row.mean_flip:.5f} (limit {flip_limit:.5f}), largest difference {row.max_abs_8bit} "
        f"(limit {max_limit}); images in {row.images[0].parent}")


# the cases also rendered through footprint's glTF import (one process each): every sampler
# filter (minify_lod1_nearest: mag LINEAR, min NEAREST, where a lod_max_clamp of 0 would take the mag
# filter), every wrap mode, a perspective camera
IMPORTED = ("magnify_nearest", "magnify_linear", "wrap_repeat_nearest", "wrap_clamp_to_edge_nearest",
            "wrap_mirror_repeat_nearest", *(f"minify_lod1_{m}" for m in gp.MIN_FILTERS), "floor_linear_mipmap_linear")
@pytest.mark.parametrize("case", IMPORTED)
def test_the_import_renders_what_the_json_twin_renders(compared, case):
    """Byte for byte under the orthographic camera; under the floor's perspective camera, whose
    rotation the import reads from the node's quaternion (the twin has the exact eye and
    target), one step in 0.07 % of the pixels was measured: at most 1 step in 0.2 %."""
    row = compared[0][case]
    floor = next(c for c in gp.CASES if c.name == case).floor
    ok = row.import_vs_twin_max_abs <= 1 and row.import_vs_twin_share <= 0.002 if floor else row.import_vs_twin_max_abs == 0
    assert ok, (f"{case}: footprint's import of the .glb differs from its JSON twin by up to {row.import_vs_twin_max_abs} "
                f"in {row.import_vs_twin_share:.2%} of the pixels; against three.js FLIP {row.import_flip}, largest "
                f"difference {row.import_max_abs_8bit}")


@pytest.mark.parametrize("name", [p.name for p in gp.scene_files()])
def test_each_committed_scene_is_within_its_measured_threshold(compared, name):
    row = compared[0][name]
    assert row.kind == "scene" and row.flip_limit is not None, f"{name}: no measured threshold in gltf_peer.MEASURED"
    assert row.within, (f"{name}: FLIP {row.mean_flip:.5f} (limit {row.flip_limit:.5f}), largest difference "
                        f"{row.max_abs_8bit} (limit {row.max_abs_limit})")


def test_nearest_filtering_of_level_0_is_exact(compared):
    exact = [c.name for c in gp.CASES if c.min == gp.NEAREST]
    assert len(exact) >= 7
    for name in exact:
        r = compared[0][name]
        assert r.max_abs_8bit == 0 and r.share_pixels_differing == 0 and r.mean_flip == 0, name


def test_the_mip_chains_differ_as_the_models_say(compared):
    study = compared[1]
    assert [s["lod"] for s in study] == [1, 2, 3]
    for s in study:
        # footprint: the linear box from level 0, exactly
        assert s["footprint: linear box from level 0"] == 0.0, s
        # three.js: the linear box from the 8-bit level above (one differing channel in the
        # 12 288 of a level, at most 0.0002 on average)
        assert s["three.js: linear box from the 8-bit level above"] < 0.001, s
        # and neither averages sRGB values
        assert s["footprint: sRGB-value box"] > 10 and s["three.js: sRGB-value box"] > 10, s
    # from level 2 on, the two models (so the two renderers) part
    assert all(s["three.js: linear box from level 0"] > 0.05 for s in study if s["lod"] >= 2)


def test_the_peer_renders_the_same_bytes_twice(peer, tmp_path):
    for case in (gp.CASES[1], next(c for c in gp.CASES if c.floor)):
        glb, _ = gp.write_case(case, tmp_path)
        a = peer.render(glb, case.size, case.size, gp.BACKGROUND)
        b = peer.render(glb, case.size, case.size, gp.BACKGROUND)
        assert a.tobytes() == b.tobytes(), case.name


def test_the_peer_fetches_nothing_from_outside(peer, compared):
    assert peer.foreign_requests() == []
    assert any(u.endswith("/three/build/three.module.js") for u in peer.requests)
    # the browser resolves no host but the loopback
    outcome = peer.browser.evaluate("fetch('http://example.com/').then(() => 'fetched', e => 'failed: ' + e.message)")
    assert outcome.startswith("failed"), outcome


def test_the_pinned_three_is_the_installed_one():
    pkg = json.loads((REPO_ROOT / "package.json").read_text())
    assert pkg["dependencies"]["three"] == threejs.pinned_version() == threejs.installed_version()


def test_a_file_three_js_cannot_load_is_an_error(peer, tmp_path):
    bad = tmp_path / "truncated.glb"
    glb, _ = gp.write_case(gp.CASES[0], tmp_path)
    bad.write_bytes(Path(glb).read_bytes()[:40])
    with pytest.raises(RuntimeError):
        peer.render(bad, 16, 16)
