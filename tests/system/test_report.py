"""``python -m py_harness report --quick``: the site is built from every family that exists, and
every page opens in headless Chromium with no broken image, no broken local link, no console
error and no failed request; a screenshot of the index goes to test-artifacts/report/.

The checker itself is tested on deliberately broken pages: a missing image, an image that is
not an image, a link to a missing file and a script error each fail it."""

from __future__ import annotations

import os
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from py_harness.core.browser import Browser, find_chromium
from py_harness.core.paths import artifacts_dir
from py_harness.families.registry import chart_commands
from py_harness.report import pages as report_pages
from py_harness.report import site as report


@pytest.fixture(scope="module")
def browser():
    if not find_chromium():
        # CI installs it (scripts/dev.sh setup); there its absence is a failure, not a skip
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (bash scripts/dev.sh setup installs it)")
        pytest.skip("chromium is not installed (bash scripts/dev.sh setup installs it)")
    with Browser() as b:
        yield b


@pytest.fixture(scope="module")
def site(tmp_path_factory, renderer):
    out = tmp_path_factory.mktemp("report")
    summary = report.build(out, quick=True, renderer=renderer)
    return out, summary


def problems(browser: Browser, page: Path, root: Path) -> list[str]:
    """Everything wrong with one page of a site under ``root``."""
    res = browser.check(page)
    out = [f"broken image {src}" for src in res.broken_images]
    out += [f"console: {e}" for e in res.console_errors]
    out += [f"failed request: {e}" for e in res.failed_requests]
    for href in res.links:
        u = urlparse(href)
        if u.scheme != "file":
            out.append(f"non-local link {href}")  # the site must work with no network
            continue
        target = Path(unquote(u.path))
        if not target.is_file():
            out.append(f"broken link {href}")
        elif root.resolve() not in target.resolve().parents:
            out.append(f"link out of the site {href}")
    return out


def test_every_page_opens_cleanly_in_chromium(site, browser):
    out, summary = site
    pages = sorted(out.glob("*.html"))
    built = [k for k, v in summary["pages"].items() if v["status"] == "built"]
    assert {p.stem for p in pages} == set(built) | {"index"}
    bad = {}
    for p in pages:
        probs = problems(browser, p, out)
        if probs:
            bad[p.name] = probs
    assert not bad, bad
    browser.check(out / "index.html")
    shot = browser.screenshot(artifacts_dir() / "report" / "index.png")
    assert shot.stat().st_size > 10_000


def test_the_report_measures_every_family_that_exists(site):
    out, summary = site
    commands = chart_commands()
    for spec in report_pages.PAGES:
        res = summary["pages"][spec.slug]
        assert (res["status"] == "missing") == bool(report.missing(spec, commands)), spec.slug
        if res["status"] == "built":
            assert not res["errors"], (spec.slug, res["errors"])
    # all 14 families and the three.js page are built, each with headline rows where it compares methods
    assert [s.slug for s in report_pages.PAGES] == [
        "shading", "texture-spaces", "wrap-modes", "filtering", "mip-generation", "antialiasing", "multitexturing",
        "ambient-occlusion", "texture-coordinates", "projective-texturing", "compression", "multipass", "blending",
        "texture-types", "threejs-peer"]
    for spec in report_pages.PAGES:
        assert summary["pages"][spec.slug]["status"] == "built", spec.slug
    heads = summary["headline"]
    for slug, baseline in (("shading", "flat"), ("wrap-modes", "repeat"), ("filtering", "trilinear"),
                           ("mip-generation", "cpu box"), ("antialiasing", "none"), ("compression", "etcpak"),
                           ("multitexturing", "multitexture (1 pass)"), ("texture-coordinates", "perspective-correct"),
                           ("texture-spaces", "natural"),
                           ("blending", "opaque (no blending)")):
        rows = [r for r in summary["pages"][slug]["headline"] if not r["group"]]
        assert len(rows) >= 2, slug
        base = [r for r in rows if r["method"] == baseline]
        assert len(base) == 1 and base[0]["relative"] == pytest.approx(1.0), (slug, rows)
    for slug in ("texture-spaces", "multitexturing", "ambient-occlusion", "texture-coordinates", "projective-texturing",
                 "multipass", "blending"):
        rows = summary["pages"][slug]["headline"]
        assert all(r["error"] is not None and r["relative"] is not None and r["relative"] > 0 for r in rows), rows
        for g in {r["group"] for r in rows}:  # every comparison has its baseline at 1.00×
            base = [r for r in rows if r["group"] == g and r["method"] == r["baseline"]]
            assert len(base) == 1 and base[0]["relative"] == pytest.approx(1.0), (slug, g)
    assert all(r["error"] is not None and r["relative"] is not None and r["relative"] > 0 for r in heads
               if r["slug"] in ("shading", "wrap-modes", "filtering", "mip-generation", "antialiasing")), heads

    def group(slug, name):
        return {r["method"]: r["error"] for r in summary["pages"][slug]["headline"] if r["group"].startswith(name)}

    # more samples per texel, less noise in the bake; a finer atlas, a light map nearer the exact light
    for slug in ("multitexturing", "ambient-occlusion"):
        errs = list(group(slug, "bake noise").values())
        assert len(errs) >= 2 and errs == sorted(errs, reverse=True), (slug, errs)
    for slug, name in (("multitexturing", "exact direct light"), ("ambient-occlusion", "exact occlusion")):
        errs = list(group(slug, name).values())
        assert len(errs) >= 3 and errs == sorted(errs, reverse=True), (slug, errs)
    # one pass and its two-pass emulation give the product of the two textures (f16 rounding: FLIP
    # measured 0.0004 in --quick); affine interpolation is further from the ground truth
    mt = {r["method"]: r for r in summary["pages"]["multitexturing"]["headline"] if not r["group"]}
    assert all(r["error"] < 0.01 for r in mt.values()), mt
    tc = {r["method"]: r["error"] for r in summary["pages"]["texture-coordinates"]["headline"]}
    assert tc["affine (screen space)"] > 2 * tc["perspective-correct"], tc
    # every reverse-projection remedy removes the light behind the projector; without one it is there
    rp = group("projective-texturing", "reverse projection")
    assert rp["none"] > 0.005 and all(v < 1e-3 for k, v in rp.items() if k != "none"), rp
    # the lecture's light-map comparison, drawn: a finer light map is nearer the reference (FLIP measured
    # 0.035 at 16², 0.010 at 64² in --quick)
    drawn = group("multitexturing", "drawn")
    assert drawn["tiled × light map, 64²"] < drawn["tiled × light map, 16²"], drawn
    assert any(k.startswith("premultiplied") for k in drawn), drawn
    # every source of a sphere's coordinates within 2 texels of its exact formula at 32 segments (measured
    # 0.8–1.5, the 8-bit gradient's floor about 0.4), each timed
    ts = group("texture-spaces", "")
    assert set(ts) == {"natural", "planar", "cylindrical", "spherical", "box"} and max(ts.values()) < 2.0, ts
    # every blend equation within the f16 target's rounding of NumPy's (2^-10 near 1)
    assert all(e <= 2 ** -10 + 1e-9 for e in group("blending", "").values())
    # the reference is the most accurate and the most expensive filtering method of the table
    filt = {r["method"]: r for r in summary["pages"]["filtering"]["headline"]}
    if "reference" in filt:
        assert filt["reference"]["error"] == min(r["error"] for r in filt.values())
        assert filt["reference"]["relative"] > filt["trilinear"]["relative"]
    index = (out / "index.html").read_text()
    vers = summary["versions"]
    version_rows = len(vers) - 1 + len(vers["packages"])
    assert len(heads) == index.count("<tr>") - 1 - len(summary["machine"]) - version_rows  # one row per headline entry
    for k in ("adapter", "driver_info", "date"):
        assert str(summary["machine"][k]) in index
    # every chart ships the data behind it
    for slug, files in (("filtering", ["chart/filtering.csv", "chart/filtering.json", "sweeps/sweeps.csv"]),
                        ("compression", ["chart/compression.csv", "chart/compression.json", "sweep/colours.csv",
                                         "sweep/noise.csv", "sweep/third_colour.csv"]),
                        ("mip-generation", ["bench/mipgen.csv", "bench/mipgen.json", "sweep/mipgen_sweep.csv"]),
                        ("antialiasing", ["chart/antialiasing.csv", "chart/antialiasing.json"]),
                        ("projective-texturing", ["chart/projection.csv", "chart/projection.json"])):
        for f in files:
            assert (out / slug / f).is_file(), f
    assert list((out / "filtering" / "sweeps").glob("*.gif")), "the sweeps' animations"
    assert list((out / "texture-coordinates" / "texgen").glob("*.gif")), "the texture animations"
    assert (out / "shared" / "multipass" / "multipass.csv").is_file()  # one chart run for three pages
    for slug in ("multitexturing", "multipass", "blending"):
        assert "shared/multipass/multipass.csv" in (out / f"{slug}.html").read_text(), slug


def test_a_page_whose_family_is_missing_is_listed_as_not_built_yet(tmp_path, renderer):
    spec = report.PageSpec("future", "A future family", "slide 0", "text", scenes=("no_such_family",),
                           chart="no_such_chart")
    assert report.missing(spec, chart_commands()) == ["scenes/no_such_family/", "`python -m py_harness chart no_such_chart`"]
    present = report.PageSpec("here", "Present", "slide 0", "text", scenes=("shading",))
    assert report.missing(present, chart_commands()) == []
    summary = report.build(tmp_path, quick=True, specs=[spec], renderer=renderer)
    assert summary["pages"]["future"]["status"] == "missing"
    assert not (tmp_path / "future.html").exists()
    index = (tmp_path / "index.html").read_text()
    assert "not built yet" in index and "scenes/no_such_family/" in index


BROKEN = {
    "missing_image.html": "<img src='nothing_here.png'>",
    "not_an_image.html": "<img src='not_an_image.png'>",
    "broken_link.html": "<a href='no_such_page.html'>x</a>",
    "script_error.html": "<script>undefined_function()</script>",
    "console_error.html": "<script>console.error('deliberate')</script>",
}


def test_the_checker_fails_broken_pages(tmp_path, browser):
    (tmp_path / "not_an_image.png").write_text("this is text")
    from PIL import Image

    Image.new("RGB", (4, 4), (200, 0, 0)).save(tmp_path / "ok.png")
    (tmp_path / "good.html").write_text("<!doctype html><html><head><meta charset='utf-8'><link rel='icon' "
                                        "href='data:,'></head><body><img src='ok.png'><a href='good.html'>me</a>"
                                        "</body></html>")
    assert problems(browser, tmp_path / "good.html", tmp_path) == []
    for name, body in BROKEN.items():
        (tmp_path / name).write_text(f"<!doctype html><html><head><meta charset='utf-8'><link rel='icon' "
                                     f"href='data:,'></head><body>{body}</body></html>")
        probs = problems(browser, tmp_path / name, tmp_path)
        assert probs, f"{name} passed the check"
        if "image" in name:
            assert any(p.startswith("broken image") for p in probs), probs
        if name == "broken_link.html":
            assert any(p.startswith("broken link") for p in probs), probs


def test_a_family_with_only_a_chart_command_gets_its_outputs_shown(tmp_path, renderer, monkeypatch):
    """A spec without a measure function shows what its chart command wrote and takes headline
    rows from its CSV (here a chart folder prepared by hand, instead of a real run)."""
    from PIL import Image

    chart = tmp_path / "site" / "generic" / "chart"  # where chart_outputs runs the command
    chart.mkdir(parents=True)
    Image.new("RGB", (64, 32), (0, 90, 200)).save(chart / "errors.png")
    (chart / "family.csv").write_text("label,flip,time_ms\nbase,0.2,2.0\nbase,0.4,8.0\nbetter,0.1,16.0\n")
    monkeypatch.setattr(report, "chart_outputs", lambda page: chart)
    spec = report.PageSpec("generic", "Generic family", "slide 0", "text", chart="filtering", baseline="base")
    summary = report.build(tmp_path / "site", quick=True, specs=[spec], renderer=renderer)
    rows = {r["method"]: r for r in summary["pages"]["generic"]["headline"]}
    assert rows["base"]["error"] == pytest.approx(0.3) and rows["base"]["cost"] == pytest.approx(4.0)  # geometric mean
    assert rows["better"]["relative"] == pytest.approx(4.0) and rows["base"]["relative"] == pytest.approx(1.0)
    html = (tmp_path / "site" / "generic.html").read_text()
    assert "errors.png" in html and "family.csv" in html


def key(browser: Browser, name: str, code: str, vk: int) -> None:
    """A real key press (down, up) sent to the focused element."""
    text = {"text": name} if len(name) == 1 else {}
    browser.call("Input.dispatchKeyEvent", type="keyDown", key=name, code=code, windowsVirtualKeyCode=vk, **text)
    browser.call("Input.dispatchKeyEvent", type="keyUp", key=name, code=code, windowsVirtualKeyCode=vk)


def viewer_state(browser: Browser) -> dict:
    return browser.evaluate("(() => { const v = document.querySelector('.viewer'), o = v.querySelector('img.over'); "
                            "return {...v.dataset, over: o.getAttribute('src'), under: v.querySelector('img.under')"
                            ".getAttribute('src'), visible: getComputedStyle(o).visibility, clip: o.style.clipPath}; })()")


def test_every_comparison_flips_and_wipes_in_place(site, browser):
    """Each method-against-reference block becomes one view: a click flips between the method
    and the ground truth, W wipes and the arrow keys move the wipe, E shows the FLIP map; the
    script is a file of the site and nothing else is fetched."""
    out, _ = site
    assert (out / "report.js").is_file()
    for p in sorted(out.glob("*.html")):
        html = p.read_text()
        assert "<meta name='viewport' content='width=device-width, initial-scale=1'>" in html, p.name
        blocks = html.count("data-compare")
        browser.check(p)
        assert browser.evaluate("document.querySelectorAll('.viewer').length") == blocks, p.name
    assert "data-compare" in (out / "wrap-modes.html").read_text()
    assert not problems(browser, out / "wrap-modes.html", out)
    s = viewer_state(browser)
    assert s["showing"] == "method" and s["visible"] == "visible" and s["under"].endswith(".ground_truth.png")
    method_src = s["over"]
    browser.evaluate("document.querySelector('.viewer .stage').click()")
    s = viewer_state(browser)
    assert s["showing"] == "reference" and s["visible"] == "hidden", s  # the ground truth, underneath, shows
    browser.evaluate("document.querySelector('.viewer .stage').click()")
    assert viewer_state(browser)["showing"] == "method"
    browser.evaluate("document.querySelector('.viewer').focus()")
    key(browser, "f", "KeyF", 70)
    assert viewer_state(browser)["showing"] == "reference"
    key(browser, "w", "KeyW", 87)
    s = viewer_state(browser)
    assert s["mode"] == "wipe" and s["visible"] == "visible" and s["clip"].startswith("inset(") and s["wipe"] == "50", s
    key(browser, "ArrowRight", "ArrowRight", 39)
    key(browser, "ArrowRight", "ArrowRight", 39)
    s = viewer_state(browser)
    assert s["wipe"] == "60" and "40%" in s["clip"], s  # the method left of the line, the reference right
    key(browser, "e", "KeyE", 69)
    s = viewer_state(browser)
    assert s["error"] == "true" and s["over"].endswith(".flip.png") and s["over"] != method_src, s


def test_the_report_works_without_javascript(site, browser):
    """With scripts off every comparison is its images side by side, each loaded."""
    out, _ = site
    browser.call("Emulation.setScriptExecutionDisabled", value=True)
    try:
        res = browser.check(out / "wrap-modes.html")
        assert not res.broken_images and not res.console_errors
        assert browser.evaluate("document.querySelectorAll('.viewer').length") == 0
        n = browser.evaluate("document.querySelectorAll('[data-compare] figure img').length")
        assert n >= 3 * browser.evaluate("document.querySelectorAll('[data-compare]').length") > 0
    finally:
        browser.call("Emulation.setScriptExecutionDisabled", value=False)


def test_multi_panel_scenes_are_labelled(site):
    out, _ = site
    html = (out / "wrap-modes.html").read_text()
    for mode in ("repeat", "mirror_repeat", "clamp_to_edge", "clamp_to_border"):
        assert "class='panel-label'" in html and f">{mode}</span>" in html, mode
    assert ">gouraud</span>" in (out / "shading.html").read_text()


def test_report_json_records_the_versions_it_read(site, renderer):
    """footprint's, wgpu's, Mesa's, Python's and every requirement's version, as their sources
    say them."""
    import importlib.metadata
    import json
    import platform

    import tomllib

    from py_harness.core.paths import REPO_ROOT

    out, summary = site
    vers = json.loads((out / "report.json").read_text())["versions"]
    assert vers == summary["versions"]
    cp = renderer.run_raw(["--version"])
    assert vers["footprint"] and vers["footprint"] in cp.stdout
    lock = tomllib.loads((REPO_ROOT / "Cargo.lock").read_text())
    assert vers["wgpu"] == next(p["version"] for p in lock["package"] if p["name"] == "wgpu")
    driver = summary["machine"]["driver_info"] or ""
    assert ("Mesa" not in driver) or (vers["mesa"] and f"Mesa {vers['mesa']}" in driver), (driver, vers)
    assert vers["python"] == platform.python_version()
    assert vers["packages"]["numpy"] == importlib.metadata.version("numpy")
    assert {"pillow", "scikit-image", "flip-evaluator", "matplotlib"} <= set(vers["packages"])
