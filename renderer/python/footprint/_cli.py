"""The ``footprint`` command of the Python package: the program itself, run in this process."""

from __future__ import annotations

import sys

from ._footprint import cli_main


def main() -> None:
    sys.exit(cli_main(["footprint", *sys.argv[1:]]))
