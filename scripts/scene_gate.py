#!/usr/bin/env python3
"""The refactoring gate: every scene in scenes/ renders the same bytes and stats as before.

    python3 scripts/scene_gate.py record DIR [--bin PATH]   render every scene into DIR
    python3 scripts/scene_gate.py compare OLD NEW           exit 1 on any difference

`record` renders each scene with `footprint render` (PNG, linear .npy, stats) and writes
DIR/manifest.json: per scene (keyed by the scene file's name and content, so a moved scene
still matches its old self), the SHA-256 of the PNG and .npy and the stats with every
wall-clock and GPU time removed (they vary from run to run; nothing else may).
"""
from __future__ import annotations

import argparse
import difflib
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Stats keys whose values are times; everything else in the stats must stay the same.
TIME_KEYS = {"gpu_ms", "ms", "seconds", "wall_ms", "time_ms", "phases", "cpu_ms", "median_ms"}


def strip_times(v):
    if isinstance(v, dict):
        return {k: strip_times(x) for k, x in v.items() if k not in TIME_KEYS and not k.endswith("_ms")}
    if isinstance(v, list):
        return [strip_times(x) for x in v]
    return v


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def record(out: Path, binary: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    manifest = {}
    scenes = sorted(p for p in (ROOT / "scenes").rglob("*.json") if p.name != "schema.json")
    for k, scene in enumerate(scenes, 1):
        rel = scene.relative_to(ROOT / "scenes")
        stem = str(rel.with_suffix("")).replace("/", "__")
        png, npy, stats = out / f"{stem}.png", out / f"{stem}.npy", out / f"{stem}.stats.json"
        r = subprocess.run([str(binary), "render", str(scene), "-o", str(png), "--linear", str(npy), "--stats", str(stats)],
                           capture_output=True, text=True, env={**os.environ})
        print(f"[{k}/{len(scenes)}] {rel}: exit {r.returncode}", flush=True)
        entry = {"path": str(rel), "exit": r.returncode}
        if r.returncode == 0:
            st = strip_times(json.loads(stats.read_text()))
            # The scene's path names the checkout and the folder; its file name must stay.
            st["scene"] = Path(st.get("scene", "")).name
            entry.update(png=sha(png), npy=sha(npy), stats=st)
        else:
            entry["stderr"] = r.stderr
        # Moved scenes keep their name; the content hash tells same-named scenes apart. A scene
        # whose file references were rewritten by a move matches by name alone.
        manifest[str(rel)] = {**entry, "name": scene.name, "content": sha(scene)}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True))
    return 0


def compare(old_dir: Path, new_dir: Path) -> int:
    old = json.loads((old_dir / "manifest.json").read_text())
    new = json.loads((new_dir / "manifest.json").read_text())
    by_content = {e["content"]: e for e in old.values()}
    by_name: dict[str, list] = {}
    for e in old.values():
        by_name.setdefault(e["name"], []).append(e)
    bad = 0
    matched = set()
    for rel, e in sorted(new.items()):
        o = old.get(rel) or by_content.get(e["content"])
        if o is None and len(by_name.get(e["name"], [])) == 1:
            o = by_name[e["name"]][0]
        if o is None:
            print(f"NEW      {rel}: no scene before to compare with")
            bad += 1
            continue
        matched.add(o["path"])
        diffs = [k for k in ("exit", "png", "npy", "stats") if o.get(k) != e.get(k)]
        if diffs:
            bad += 1
            print(f"DIFFERS  {rel} (was {o['path']}): {', '.join(diffs)}")
            if "stats" in diffs:
                a, b = json.dumps(o.get("stats"), indent=1).splitlines(), json.dumps(e.get("stats"), indent=1).splitlines()
                for line in list(difflib.unified_diff(a, b, lineterm="", n=1))[:40]:
                    print("    " + line)
        else:
            print(f"same     {rel}" + ("" if o["path"] == rel else f" (was {o['path']})"))
    for rel in sorted(set(old) - matched):
        print(f"GONE     {rel}")
        bad += 1
    print(f"{len(new) - bad} of {len(new)} scenes render the same bytes and stats" if not bad else f"{bad} differences")
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("dir", type=Path)
    r.add_argument("--bin", type=Path, default=Path(os.environ.get("FOOTPRINT_BIN", ROOT / "target" / "release" / "footprint")))
    c = sub.add_parser("compare")
    c.add_argument("old", type=Path)
    c.add_argument("new", type=Path)
    a = ap.parse_args()
    return record(a.dir, a.bin) if a.cmd == "record" else compare(a.old, a.new)


if __name__ == "__main__":
    sys.exit(main())
