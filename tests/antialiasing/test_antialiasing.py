"""Full-scene antialiasing (`output.antialiasing`): each method against the 8×8 supersampled
reference, what must stay exactly as it is, the targets and passes each method adds, bad
values, and the quick chart.

Thresholds come from measurements on lavapipe (llvmpipe, LLVM 15) at the sizes used here,
stated beside each with the margin taken."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from py_harness.core import metrics
from py_harness.core.paths import SCENES_DIR
from py_harness.core.scenes import load_scene, variant
from py_harness.families import antialiasing

AA_DIR = SCENES_DIR / "antialiasing"
REFERENCE = antialiasing.reference_setting()


def small(name: str, w: int = 96, h: int = 72) -> dict:
    return variant(load_scene(AA_DIR / f"{name}.json"), {"/output/width": w, "/output/height": h})


def render(renderer, scene: dict, setting: dict, **kw):
    return renderer.render(antialiasing.with_aa(scene, setting), base_dir=AA_DIR, **kw)


@pytest.fixture(scope="module")
def msaa_counts(renderer):
    counts = renderer.info()["render_target"]["msaa_sample_counts"]
    assert counts, "the adapter offers no multisampling"
    return counts


def flip_against_reference(renderer, scene, settings: dict) -> dict:
    ref = render(renderer, scene, REFERENCE).linear
    return {k: metrics.flip(ref, render(renderer, scene, s).linear, linear=True)[1] for k, s in settings.items()}


def test_msaa_and_supersampling_reduce_the_error_of_an_edge_scene(renderer, msaa_counts):
    f = flip_against_reference(renderer, small("rotated_checker"), {
        "none": {"method": "none"},
        "msaa": {"method": "msaa", "samples": 4 if 4 in msaa_counts else msaa_counts[0]},
        "ssaa-2": {"method": "ssaa", "factor": 2},
        "ssaa-2-rot": {"method": "ssaa", "factor": 2, "grid": "rotated"},
        "ssaa-4": {"method": "ssaa", "factor": 4},
    })
    # Measured: none 0.0980, msaa-4 0.0363, ssaa-2 0.0331, ssaa-2-rot 0.0349, ssaa-4 0.0133.
    # Each antialiased image at most half the error of none (measured 0.34..0.37 of it), and
    # 4×4 samples at most 60% of 2×2's (measured 40%).
    for k in ("msaa", "ssaa-2", "ssaa-2-rot", "ssaa-4"):
        assert f[k] < 0.5 * f["none"], f
    assert f["ssaa-4"] < 0.6 * f["ssaa-2"], f


def test_the_rotated_grid_resolves_thin_near_axis_lines_better(renderer):
    f = flip_against_reference(renderer, small("thin_lines"), {
        "ordered": {"method": "ssaa", "factor": 2}, "rotated": {"method": "ssaa", "factor": 2, "grid": "rotated"}})
    # Measured: ordered 0.1315, rotated 0.1108 (84%): four distinct sample rows and columns
    # instead of two. Asserted below 95%.
    assert f["rotated"] < 0.95 * f["ordered"], f


def test_a_rotated_grid_fails_where_edges_run_along_its_lattice(renderer):
    # The edge-angle sweep's finding: the rotated 4×4 grid (lattice at atan(1/4) = 14°) beats the
    # ordered one on a near-horizontal edge and loses to it on an edge at 13.5°. Measured:
    # 1.5°: rotated 0.0050, ordered 0.0125 (0.40×); 13.5°: rotated 0.0165, ordered 0.0040 (4.1×).
    f = {}
    for angle in (1.5, 13.5):
        sc = antialiasing.edge_scene(angle)
        f[angle] = flip_against_reference(renderer, sc, {g: {"method": "ssaa", "factor": 4, "grid": g} for g in ("ordered", "rotated")})
    assert f[1.5]["rotated"] < 0.6 * f[1.5]["ordered"], f
    assert f[13.5]["rotated"] > 2.0 * f[13.5]["ordered"], f


def test_alpha_to_coverage_antialiases_an_alpha_tested_fence(renderer, msaa_counts):
    sc = small("fence")
    msaa = {"method": "msaa", "samples": msaa_counts[0]}
    ref = render(renderer, sc, REFERENCE).linear
    with_a2c = metrics.flip(ref, render(renderer, sc, msaa).linear, linear=True)[1]
    plain = metrics.flip(ref, render(renderer, variant(sc, {"/materials/fence/alpha_to_coverage": False}), msaa).linear,
                         linear=True)[1]
    # Measured with 4 samples: alpha-to-coverage 0.0386, the plain alpha test 0.0549 (MSAA
    # cannot smooth a cut-out edge inside a triangle), 70%. Asserted below 85%.
    assert with_a2c < 0.85 * plain, (with_a2c, plain)


def test_alpha_to_coverage_covers_the_nearest_number_of_samples(renderer, msaa_counts):
    # A flat quad whose alpha-to-coverage share is c everywhere: with the measured offset the
    # device covers round(c × samples) samples (lavapipe alone would cover ⌈c × samples⌉: 0.5,
    # 0.75, 1.0 for these with 4 samples, 0.2 too many), so the resolved mean is within half a
    # sample of c (measured with 4 samples: 0.25, 0.5, 0.75, each 0.05 from c).
    n = msaa_counts[0]
    for c in (0.3, 0.55, 0.8):
        sc = flat_scene([1, 1, 1, 0.5 + (c - 0.5) * 1e-4], [0, 0, 0, 1])
        sc["materials"]["flat"].update(alpha_cutoff=0.5, alpha_to_coverage=True)
        res = render(renderer, sc, {"method": "msaa", "samples": n})
        assert abs(float(res.linear[..., 0].mean()) - c) <= 0.5 / n, (c, res.linear[..., 0].mean())
        assert res.stats["alpha_to_coverage"]["coverage_offset"] == pytest.approx(-0.5 / n, abs=0.5 / n)


def test_the_post_processes_smooth_a_long_straight_edge(renderer):
    # Their home ground: a square rotated by 5°, its edges long shallow staircases. Measured:
    # none 0.0437, fxaa 0.0255 (0.58×), mlaa 0.0166 (0.38×), smaa 0.0160 (0.37×). Asserted
    # below 0.75×, 0.5× and 0.5×.
    f = flip_against_reference(renderer, antialiasing.edge_scene(5.0), {m: {"method": m} for m in ("none", "fxaa", "mlaa", "smaa")})
    assert f["fxaa"] < 0.75 * f["none"] and f["mlaa"] < 0.5 * f["none"] and f["smaa"] < 0.5 * f["none"], f


def flat_scene(colour, background) -> dict:
    """A quad of one colour over the whole view, on a background that does not show."""
    return {"output": {"width": 40, "height": 30, "background": background},
            "camera": {"projection": "orthographic", "eye": [0, 0, 5], "target": [0, 0, 0], "ortho_height": 2.0},
            "materials": {"flat": {"shading": "unlit", "base_color": colour}},
            "objects": [{"mesh": {"quad": {"corners": [[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]],
                                           "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]]}}, "material": "flat"}]}


@pytest.mark.parametrize("post", ["fxaa", "mlaa", "smaa"])
def test_post_processes_never_change_a_pixel_of_a_flat_image(renderer, post):
    for colour in ([0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0], [0.2, 0.5, 0.9, 1.0], [0.0031, 0.7, 0.04, 0.5]):
        sc = flat_scene(colour, [1.0, 0.0, 1.0, 1.0])
        plain = render(renderer, sc, {"method": "none"}).linear
        assert np.all(plain == plain[0, 0]), "the scene is not flat"
        out = render(renderer, sc, {"method": post}).linear
        assert np.array_equal(out, plain), (post, colour, np.abs(out - plain).max())
    # A scene with nothing in it is a flat image of the background.
    empty = {**flat_scene([1, 1, 1, 1], [0.3, 0.6, 0.1, 1.0]), "objects": []}
    assert np.array_equal(render(renderer, empty, {"method": post}).linear, render(renderer, empty, {"method": "none"}).linear)


def test_resolved_msaa_of_an_axis_aligned_quad_equals_the_plain_image_away_from_its_edges(renderer, msaa_counts):
    # A textured (trilinear, mipmapped photo) quad whose edges cut pixels 0.3 of the way in:
    # MSAA evaluates the fragment shader once per pixel at its centre, as the plain render does,
    # so every pixel not touched by an edge is the same to within the rasteriser's rounding of
    # the interpolated uv (lavapipe's multisampled rasteriser interpolates from other fixed-
    # point origins): measured, 2 of the 1159 quad pixels away from its edges differ, by one f16
    # step (0.00024 at 0.27), every other pixel is equal bit for bit. The quad's diagonal is an
    # edge too: there both triangles shade the pixel, each interpolating uv in its own plane.
    w = h = 64
    px = 2.0 / h  # world units per pixel (orthographic, height 2)
    x0, x1, y0, y1 = -20.7 * px, 17.3 * px, -15.7 * px, 19.3 * px
    sc = {"output": {"width": w, "height": h, "background": [0.1, 0.1, 0.1, 1]},
          "camera": {"projection": "orthographic", "eye": [0, 0, 5], "target": [0, 0, 0], "ortho_height": 2.0},
          "textures": {"photo": {"file": str(SCENES_DIR / "textures" / "coffee.png")}},
          "samplers": {"tri": {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear"}},
          "materials": {"m": {"shading": "unlit", "base_color_texture": {"texture": "photo", "sampler": "tri"}}},
          "objects": [{"mesh": {"quad": {"corners": [[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]],
                                         "uvs": [[0, 1], [1, 1], [1, 0], [0, 0]]}}, "material": "m"}]}
    plain = render(renderer, sc, {"method": "none"}).linear
    for n in msaa_counts:
        msaa = render(renderer, sc, {"method": "msaa", "samples": n}).linear
        # Pixel columns and rows (from the top-left) that an edge crosses.
        cols = {int(np.floor(w / 2 + x0 / px)), int(np.floor(w / 2 + x1 / px))}
        rows = {int(np.floor(h / 2 - y1 / px)), int(np.floor(h / 2 - y0 / px))}
        away = np.ones((h, w), bool)
        for c in cols:
            away[:, c] = False
        for r in rows:
            away[r, :] = False
        # ...and those within a pixel of the diagonal from corner 0 to corner 2.
        yy, xx = np.mgrid[0:h, 0:w] + 0.5
        (ax, ay), (bx, by) = (w / 2 + x0 / px, h / 2 - y0 / px), (w / 2 + x1 / px, h / 2 - y1 / px)
        away &= np.abs((bx - ax) * (yy - ay) - (by - ay) * (xx - ax)) / np.hypot(bx - ax, by - ay) >= 1.0
        diff = np.abs(msaa - plain)[away].max(-1)
        # At most one f16 step (2^-11 below 1) and in at most 1% of the pixels.
        assert diff.max() <= 2.0 ** -11 and np.count_nonzero(diff) <= 0.01 * diff.size, (diff.max(), np.count_nonzero(diff))
        # ...and the edge pixels are antialiased: partly covered, between quad and background.
        assert np.abs(msaa[~away] - plain[~away]).max() > 0.05


def test_bad_antialiasing_values_exit_2_with_the_json_pointer(renderer, tmp_path, msaa_counts):
    base = flat_scene([1, 1, 1, 1], [0, 0, 0, 1])
    unoffered = next(n for n in (2, 8, 16) if n not in msaa_counts)
    cases = [
        ({"/output/antialiasing": {"method": "msaa", "samples": 3}}, "/output/antialiasing/samples"),
        ({"/output/antialiasing": {"method": "msaa", "samples": unoffered}}, "/output/antialiasing/samples"),
        ({"/output/antialiasing": {"method": "ssaa", "factor": 1}}, "/output/antialiasing/factor"),
        ({"/output/antialiasing": {"method": "ssaa", "factor": 9}}, "/output/antialiasing/factor"),
        ({"/output/antialiasing": {"method": "ssaa", "factor": 2, "grid": "hexagonal"}}, "/output/antialiasing"),
        ({"/output/antialiasing": {"method": "taa"}}, "/output/antialiasing"),
        ({"/output/antialiasing": "fxaa"}, "/output/antialiasing"),
        ({"/output/antialiasing": {"method": "fxaa", "samples": 4}}, "/output/antialiasing"),
        ({"/materials/flat/alpha_to_coverage": True}, "/materials/flat/alpha_to_coverage"),
        ({"/materials/flat/alpha_cutoff": 1.5}, "/materials/flat/alpha_cutoff"),
    ]
    for pointers, want in cases:
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(variant(base, pointers)))
        cp = renderer.run_raw(["render", path, "-o", tmp_path / "o.png"])
        assert cp.returncode == 2, (pointers, cp.stderr)
        assert f"{path}: {want}" in cp.stderr, (pointers, cp.stderr)
        assert "panicked" not in cp.stderr
    path.write_text(json.dumps(variant(base, {"/output/antialiasing": {"method": "msaa", "samples": unoffered}})))
    cp = renderer.run_raw(["render", path, "-o", tmp_path / "o.png"])
    assert "offers" in cp.stderr and str(msaa_counts[0]) in cp.stderr, cp.stderr
    assert not (tmp_path / "o.png").exists()


def settings(msaa_counts) -> dict:
    return {"msaa": {"method": "msaa", "samples": msaa_counts[0]}, "ssaa": {"method": "ssaa", "factor": 3, "grid": "rotated"},
            "fxaa": {"method": "fxaa"}, "mlaa": {"method": "mlaa"}, "smaa": {"method": "smaa"}}


def test_each_method_gives_the_same_bytes_twice(renderer, msaa_counts):
    sc = small("fence", 48, 36)
    for name, s in settings(msaa_counts).items():
        a, b = render(renderer, sc, s), render(renderer, sc, s)
        assert a.png_path.read_bytes() == b.png_path.read_bytes(), name
        assert np.array_equal(a.linear, b.linear), name


def test_targets_and_passes_exist_only_where_antialiasing_asks(renderer, msaa_counts):
    sc = small("rotated_checker", 48, 36)
    del sc["output"]["antialiasing"]
    plain = renderer.render(sc, base_dir=AA_DIR).stats
    none = render(renderer, sc, {"method": "none"}).stats
    shape = lambda st: ([p["name"] for p in st["passes"]], [(r["label"], r["bytes"]) for r in st["resources"]], st["total_bytes"])
    assert shape(none) == shape(plain)
    assert [p["name"] for p in plain["passes"]] == ["main"] and "antialiasing" not in plain
    labels = {r["label"] for r in plain["resources"]}
    assert labels.isdisjoint({"msaa colour target", "sample layers", "aa input", "mlaa edges", "mlaa weights", "smaa edges",
                              "smaa weights", "smaa area texture", "smaa search texture"})
    pixels = 48 * 36
    for name, s in settings(msaa_counts).items():
        st = render(renderer, sc, s).stats
        res = {r["label"]: r for r in st["resources"]}
        names = [p["name"] for p in st["passes"]]
        assert st["antialiasing"] == {**s}
        if name == "msaa":
            n = s["samples"]
            assert names == ["main"] and st["passes"][0]["samples"] == n and st["passes"][0]["resolve_target"] == "colour target"
            assert res["msaa colour target"]["bytes"] == pixels * 8 * n and res["msaa depth target"]["bytes"] == pixels * 4 * n
            assert "depth target" not in res  # the multisampled depth replaces it
        if name == "ssaa":
            assert names == ["main", "downsample"] and st["passes"][0]["renders"] == 9
            assert res["sample layers"]["bytes"] == pixels * 8 * 9
        if name == "fxaa":
            assert names == ["main", "fxaa"] and res["aa input"]["bytes"] == pixels * 8
        if name == "mlaa":
            assert names == ["main", "mlaa_edges", "mlaa_weights", "mlaa_blend"]
            assert res["mlaa edges"]["bytes"] == pixels * 2 and res["mlaa weights"]["bytes"] == pixels * 8
        if name == "smaa":
            # The crate's three passes in its own submission, timed as one.
            assert names == ["main", "smaa"] and st["passes"][1]["reads"] == ["aa input", "smaa area texture", "smaa search texture"]
            assert res["aa input"]["bytes"] == pixels * 8 and res["smaa edges"]["bytes"] == pixels * 2
            assert res["smaa weights"]["bytes"] == pixels * 4 and res["smaa area texture"]["bytes"] == 160 * 560 * 2
        if st["frames"]["gpu_ms"] is not None:
            assert all(p["gpu_time_ms"] is not None and p["gpu_time_ms"] >= 0 for p in st["passes"]), st["passes"]
            # A frame's GPU time is all its passes'.
            assert st["frames"]["gpu_ms"][-1] == pytest.approx(sum(p["gpu_time_ms"] for p in st["passes"]))
            if len(names) > 1:
                assert list(st["frames"]["median_pass_gpu_ms"]) == names
    assert "median_pass_gpu_ms" not in plain["frames"]


def test_the_chart_lists_every_method_the_adapter_offers(renderer, msaa_counts):
    labels = [m.label for m in antialiasing.methods(renderer.info())]
    assert labels[0] == "none" and labels[-6:] == ["fxaa", "mlaa", "smaa-low", "smaa-medium", "smaa", "smaa-ultra"]
    # each SMAA label is its preset's setting, high (the default) with the plain {"method": "smaa"}
    by = {m.label: m.setting for m in antialiasing.methods(renderer.info())}
    assert by["smaa"] == {"method": "smaa"} and by["smaa-low"] == {"method": "smaa", "preset": "low"}
    assert [f"msaa-{n}" for n in msaa_counts] == [l for l in labels if l.startswith("msaa")]
    assert {f"ssaa-{k}x{k}{g}" for k in (2, 3, 4) for g in ("", "-rot")} <= set(labels)


def test_quick_chart_writes_its_outputs(tmp_path):
    opts = antialiasing.Options.make(tmp_path, True, scenes=["thin_lines"], methods=["none", "msaa-4", "ssaa-2x2", "fxaa", "smaa"],
                                     scale=0.25)
    summary = antialiasing.run(opts)
    res = summary["scenes"][0]
    rows = {m["label"]: m for m in res["methods"]}
    assert set(rows) <= {"none", "msaa-4", "ssaa-2x2", "fxaa", "smaa"} and "none" in rows and not res["failed"]
    # The morphological table: SMAA's FLIP beside none's and whether it is below; no MLAA row.
    [morph] = summary["morphological"]
    assert morph["scene"] == "thin_lines" and morph["smaa"] == rows["smaa"]["flip"] and "mlaa" not in morph
    assert morph["smaa_improves"] == (rows["smaa"]["flip"] < rows["none"]["flip"])
    # the front depends on timings (a loaded machine can time msaa-4 under none at this size);
    # the most accurate method is on it whatever the times
    best = min(rows.values(), key=lambda m: m["flip"])["label"]
    assert rows["none"]["time_vs_none"] == 1.0 and best in res["pareto_front"]
    for m in rows.values():
        assert m["nan"] == 0 and m["inf"] == 0 and (tmp_path / m["png"]).is_file() and (tmp_path / m["error_map"]).is_file()
    assert (tmp_path / "thin_lines.png").is_file() and (tmp_path / "thin_lines_methods.png").is_file()
    assert len(list(csv.DictReader(open(tmp_path / "antialiasing.csv")))) == len(rows)
    assert json.loads((tmp_path / "antialiasing.json").read_text())["scenes"][0]["reference"]["method"] == REFERENCE
