"""`footprint serve`: one process answers many requests, one JSON line each, and no bad request
ends it or changes the next answer."""

from __future__ import annotations

import json
import subprocess

import numpy as np
from PIL import Image

from py_harness.core.paths import REPO_ROOT, SCENES_DIR

GRAVEL = SCENES_DIR / "gravel_plane.json"


def tiny(width=16, height=8) -> dict:
    return {
        "output": {"width": width, "height": height, "background": [0.5, 0.25, 0.125, 1.0]},
        "camera": {"eye": [0, 0, 2], "target": [0, 0, 0]},
    }


def serve(renderer, lines: list[str], timeout=120) -> tuple[list[dict], subprocess.CompletedProcess]:
    cp = subprocess.run(
        [str(renderer.binary), "serve"], input="".join(lines), capture_output=True, text=True,
        timeout=timeout, cwd=str(REPO_ROOT),
    )
    return [json.loads(line) for line in cp.stdout.splitlines()], cp


def test_many_requests_and_every_kind_of_bad_one(renderer, tmp_path):
    good = lambda i: json.dumps({"id": i, "scene": str(GRAVEL), "output": str(tmp_path / f"g{i}.png")}) + "\n"
    lines = [
        good(1),
        "this is not json\n",
        json.dumps({"id": "typo", "scene": {**tiny(), "output": {"width": "wide"}}}) + "\n",
        json.dumps({"id": "missing", "scene": str(tmp_path / "no_such_scene.json")}) + "\n",
        json.dumps({"id": "no_texture", "scene": {**tiny(), "textures": {"t": {"file": "gone.png"}}},
                    "base_dir": str(tmp_path)}) + "\n",
        json.dumps({"id": "unknown_field", "scene": str(GRAVEL), "colour": "blue"}) + "\n",
        good(2),
        json.dumps({"id": "inline", "scene": tiny(), "output": str(tmp_path / "tiny.png"), "frames": 3}) + "\n",
        good(3),
    ]
    answers, cp = serve(renderer, lines)
    assert cp.returncode == 0, cp.stderr
    assert len(answers) == len(lines), "one answer per request, in order"
    ids = [a["id"] for a in answers]
    assert ids == [1, None, "typo", "missing", "no_texture", None, 2, "inline", 3]

    ok = {a["id"]: a for a in answers if a["ok"]}
    assert set(ok) == {1, 2, 3, "inline"}
    bad = [a for a in answers if not a["ok"]]
    assert all(a["exit_code"] == 2 for a in bad), bad
    by_id = {a["id"]: a for a in bad if a["id"] is not None}
    assert "/output/width" in by_id["typo"]["message"]
    assert "no_such_scene.json" in by_id["missing"]["message"]
    assert "/textures/t/file" in by_id["no_texture"]["message"]
    assert "malformed request" in bad[0]["message"]

    # The requests around the bad ones are unaffected: the same bytes every time.
    pngs = [(tmp_path / f"g{i}.png").read_bytes() for i in (1, 2, 3)]
    assert pngs[0] == pngs[1] == pngs[2]
    # ...and warm: the later ones reuse the texture, sampler and pipeline of the first.
    assert ok[1]["stats"]["pipelines_compiled"] == 1
    for i in (2, 3):
        st = ok[i]["stats"]
        assert st["pipelines_compiled"] == 0
        reused = {r["label"] for r in st["resources"] if r["reused"]}
        assert {"gravel", "trilinear", "colour target"} <= reused, reused
    # An inline scene renders the background it asks for, and times each of its frames.
    img = np.asarray(Image.open(tmp_path / "tiny.png"))
    assert img.shape == (8, 16, 4) and (img[..., :3] == [188, 137, 99]).all(), img[0, 0]
    assert ok["inline"]["stats"]["frames"]["count"] == 3
    assert len(ok["inline"]["stats"]["frames"]["wall_ms"]) == 3


def test_an_edited_texture_file_is_read_again(renderer, tmp_path):
    """The service caches decoded files by path, size and modification time, never stale."""
    photo = tmp_path / "photo.png"
    scene = {**tiny(4, 4), "textures": {"p": {"file": str(photo), "srgb": False}},
             "samplers": {"s": {"lod_max_clamp": 0}},
             "materials": {"m": {"shading": "unlit", "base_color_texture": {"texture": "p", "sampler": "s"}}},
             "camera": {"projection": "orthographic", "eye": [0, 0, 1], "target": [0, 0, 0], "ortho_height": 2},
             "objects": [{"mesh": {"quad": {"corners": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                                            "uvs": [[0, 1], [1, 1], [1, 0], [0, 0]]}}, "material": "m"}]}
    proc = subprocess.Popen([str(renderer.binary), "serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=str(REPO_ROOT))
    try:
        seen = []
        for value in (40, 200):
            Image.fromarray(np.full((4, 4, 3), value, np.uint8)).save(photo)
            proc.stdin.write(json.dumps({"scene": scene, "output": str(tmp_path / "o.png")}) + "\n")
            proc.stdin.flush()
            assert json.loads(proc.stdout.readline())["ok"]
            seen.append(int(np.asarray(Image.open(tmp_path / "o.png"))[0, 0, 0]))
    finally:
        proc.stdin.close()
        proc.wait(timeout=30)
    assert seen[0] != seen[1], f"the second render used the stale texture: {seen}"


def test_an_interrupted_client_ends_the_service_cleanly(renderer, tmp_path):
    """A client that dies mid-line: the good request is answered, the cut-off line gets an
    error, and the service exits 0 at end of input, leaving no partial output."""
    out = tmp_path / "cut.png"
    lines = [json.dumps({"id": 1, "scene": tiny(), "output": str(tmp_path / "ok.png")}) + "\n",
             json.dumps({"id": 2, "scene": tiny(), "output": str(out)})[:25]]
    answers, cp = serve(renderer, lines)
    assert cp.returncode == 0 and "panicked" not in cp.stderr, cp.stderr
    assert [a["ok"] for a in answers] == [True, False]
    assert (tmp_path / "ok.png").exists() and not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.png"], "a temporary file was left"


def test_a_client_that_stops_reading_does_not_crash_the_service(renderer):
    proc = subprocess.Popen([str(renderer.binary), "serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=str(REPO_ROOT))
    proc.stdout.close()  # nobody reads the answers any more
    try:
        proc.stdin.write(json.dumps({"scene": tiny()}) + "\n")
        proc.stdin.flush()
        proc.stdin.close()
    except BrokenPipeError:
        pass
    assert proc.wait(timeout=60) == 0
    assert "panicked" not in proc.stderr.read()


def test_the_harness_can_use_the_service(service_renderer):
    from py_harness.core.renderer import ServeBackend

    assert isinstance(service_renderer.backend, ServeBackend)
    a = service_renderer.render(GRAVEL, linear=False)
    b = service_renderer.render(GRAVEL, linear=False)
    # One engine for both: its frame counter runs on, and the second compiles nothing.
    assert b.stats["engine"]["frames"] > a.stats["engine"]["frames"]
    assert b.stats["pipelines_compiled"] == 0
