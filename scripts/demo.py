#!/usr/bin/env python3
"""`make demo`: the main job. Prints the design description summary (the node graph demo
replaces this as it lands)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def run(pkg: str, exe: str, *args: str) -> int:
    path = REPO / 'install' / pkg / 'lib' / pkg / exe
    print(f'$ ros2 run {pkg} {exe} {" ".join(args)}'.rstrip(), flush=True)
    return subprocess.call([str(path), *args])


def main() -> int:
    return run('jumper_description', 'describe')


if __name__ == '__main__':
    sys.exit(main())
