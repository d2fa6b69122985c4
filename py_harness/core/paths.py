"""Where things live in the repository."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent.parent
SCENES_DIR = REPO_ROOT / "scenes"
TEXTURES_DIR = SCENES_DIR / "textures"
SCHEMA_PATH = SCENES_DIR / "schema.json"
DEFAULT_BINARY = REPO_ROOT / "target" / "release" / "footprint"


def artifacts_dir() -> Path:
    """Root folder for test artifacts: $FOOTPRINT_ARTIFACTS, else <repo>/test-artifacts."""
    env = os.environ.get("FOOTPRINT_ARTIFACTS")
    return Path(env) if env else REPO_ROOT / "test-artifacts"


def file_name(label: str) -> str:
    """A method label as a file name (``fa-16/catmull_rom`` → ``fa-16+catmull_rom``)."""
    return label.replace("/", "+")
