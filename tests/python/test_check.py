"""``python -m py_harness check`` and the ``assert_matches_reference`` fixture: golden images
for other projects' CI."""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

pytest_plugins = ["pytester"]


def tiny_scene(colour=(0.8, 0.4, 0.1)) -> dict:
    return {
        "output": {"width": 24, "height": 16, "background": [0.1, 0.1, 0.2, 1.0]},
        "camera": {"eye": [0, 0, 2], "target": [0, 0, 0]},
        "materials": {"m": {"shading": "unlit", "base_color": [*colour, 1.0]}},
        "objects": [{"mesh": {"cube": {"size": [1, 1, 1]}}, "material": "m"}],
    }


def write_scenes(folder: Path, **scenes: dict) -> Path:
    for name, scene in scenes.items():
        path = folder / f"{name}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(scene))
    return folder


def check(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "py_harness", "check", *map(str, args)], capture_output=True,
                          text=True, cwd=ROOT)


def test_bless_then_pass_then_a_changed_scene_fails(tmp_path):
    scenes = write_scenes(tmp_path / "scenes", **{"a/quad": tiny_scene(), "b": tiny_scene((0.2, 0.9, 0.3))})
    refs = tmp_path / "refs"
    cp = check(scenes, "--refs", refs)
    assert cp.returncode == 1 and "no reference" in cp.stdout, cp.stdout + cp.stderr  # missing references fail
    assert check(scenes, "--refs", refs, "--bless").returncode == 0
    assert (refs / "a" / "quad.png").is_file() and (refs / "b.png").is_file()
    cp = check(scenes, "--refs", refs, "--junit", tmp_path / "pass.xml")
    assert cp.returncode == 0, cp.stdout + cp.stderr
    assert ET.parse(tmp_path / "pass.xml").getroot().get("failures") == "0"
    write_scenes(scenes, b=tiny_scene((0.2, 0.8, 0.3)))  # the scene changes: the image must not pass
    for metric in ("flip", "psnr", "max"):
        cp = check(scenes, "--refs", refs, "--metric", metric, "--junit", tmp_path / "fail.xml",
                   "--html", tmp_path / "html")
        assert cp.returncode == 1, (metric, cp.stdout)
        suite = ET.parse(tmp_path / "fail.xml").getroot()
        failed = [c.get("name") for c in suite.iter("testcase") if c.find("failure") is not None]
        assert failed == ["b"], metric
    for image in ("expected", "actual", "flip"):
        assert (tmp_path / "html" / "b" / f"{image}.png").is_file()
    assert "<h2>b: max " in (tmp_path / "html" / "index.html").read_text()  # the last run's metric
    # a tolerance for that scene lets the small change through, and only that scene's
    tol = tmp_path / "tolerance.toml"
    tol.write_text('[scenes.b]\nflip = 0.5\nmax = 64\n')
    assert check(scenes, "--refs", refs, "--tolerance", tol).returncode == 0
    assert check(scenes, "--refs", refs, "--tolerance", tol, "--metric", "psnr").returncode == 1


def test_bad_input_exits_2_and_writes_nothing(tmp_path):
    assert check(tmp_path / "nowhere", "--refs", tmp_path / "refs").returncode == 2
    scenes = write_scenes(tmp_path / "scenes", good=tiny_scene(), bad={"camera": 7})
    cp = check(scenes, "--refs", tmp_path / "refs", "--bless")
    assert cp.returncode == 2 and "/camera" in cp.stderr, cp.stderr
    assert not (tmp_path / "refs").exists()  # nothing blessed when a scene is bad
    write_scenes(scenes, bad=tiny_scene())
    for text in ('[scenes.good]\nflop = 1\n', '[default]\nflip = "high"\n', 'not toml ['):
        tol = tmp_path / "t.toml"
        tol.write_text(text)
        cp = check(scenes, "--refs", tmp_path / "refs", "--tolerance", tol)
        assert cp.returncode == 2 and "t.toml" in cp.stderr, (text, cp.stderr)


def test_tolerances_by_adapter_and_scene():
    from py_harness.check.tolerance import DEFAULTS, Tolerances

    t = Tolerances({"default": {"flip": 0.1}, "adapters": {"NVIDIA": {"flip": 0.2}},
                    "scenes": {"s": {"max": 3, "adapters": {"llvmpipe": {"max": 0}}}}})
    assert t.of("x", "llvmpipe (LLVM 15.0.6, 256 bits)") == {**DEFAULTS["software"], "flip": 0.1}
    assert t.of("x", "NVIDIA H100")["flip"] == 0.2
    assert t.of("s", "NVIDIA H100")["max"] == 3
    assert t.of("s", "llvmpipe")["max"] == 0
    assert Tolerances({}).of("s", "AMD Radeon") == DEFAULTS["gpu"]


def test_the_pytest_fixture(pytester):
    refs = pytester.path / "refs"
    pytester.makepyfile(test_golden="""
        import numpy as np

        def test_image(assert_matches_reference):
            image = np.zeros((8, 8, 4), np.uint8)
            image[..., 3] = 255
            image[2:6, 2:6, 0] = int(open("value.txt").read())
            assert_matches_reference("square", image)
    """)
    (pytester.path / "value.txt").write_text("200")
    # the plugin comes with the installed package (its pytest11 entry point)
    opts = ["--footprint-refs", str(refs)]
    pytester.runpytest(*opts).assert_outcomes(failed=1)  # no reference yet
    pytester.runpytest(*opts, "--footprint-bless").assert_outcomes(passed=1)
    assert (refs / "square.png").is_file()
    (pytester.path / "value.txt").write_text("120")
    result = pytester.runpytest(*opts)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*square: flip*"])
