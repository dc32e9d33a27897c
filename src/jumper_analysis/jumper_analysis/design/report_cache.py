"""The report's cache: a report computed once is read back, figures included, for the same
description, the same options and the same code (no rclpy).

An entry lives in ``$XDG_CACHE_HOME/jumper/report/<key>/`` (``~/.cache/jumper`` without
XDG_CACHE_HOME): ``report.json`` (the report's dict, figure paths relative to the output
directory) and the PNG files. The key is a SHA-256 of the description (its source and every
key's value), the options that change the content (sample rate, plots, --cycle, --losses),
the workspace's code (the bytes of every module of the four packages) and the versions of
numpy, scipy and matplotlib: any change of these computes afresh. JSON keeps every float
exactly, so a report read from the cache prints the same bytes as the one computed.
An entry is written whole (a temporary directory renamed into place); the oldest entries
beyond :data:`MAX_ENTRIES` are removed. ``report --no-cache`` neither reads nor writes.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

MAX_ENTRIES = 32
PACKAGES = ('jumper_description', 'jumper_actuation', 'jumper_sim_node', 'jumper_analysis')


def cache_root() -> Path:
    """The user's cache directory for reports."""
    base = os.environ.get('XDG_CACHE_HOME') or str(Path.home() / '.cache')
    return Path(base) / 'jumper' / 'report'


def _code_digest() -> str:
    """SHA-256 of the workspace's modules (the packages as imported) and the numeric
    stack's versions."""
    import importlib
    from importlib.metadata import version
    h = hashlib.sha256()
    for name in PACKAGES:
        root = Path(importlib.import_module(name).__file__).parent
        for f in sorted(root.rglob('*.py')):
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    # versions from the installed metadata: importing scipy would cost a cached report 1 s
    h.update(' '.join(version(d) for d in ('numpy', 'scipy', 'matplotlib')).encode())
    return h.hexdigest()


def key_of(desc, options: dict) -> str:
    """The cache key of a report of ``desc`` with ``options`` (JSON-able)."""
    h = hashlib.sha256()
    h.update(json.dumps({'source': desc.source, 'raw': [list(map(repr, kv)) for kv in desc.raw],
                         'options': options}, sort_keys=True).encode())
    h.update(_code_digest().encode())
    return h.hexdigest()[:32]


def _relative(rep: dict, out_dir) -> dict:
    out = dict(rep)
    out['figures'] = [os.path.relpath(p, out_dir) for p in rep['figures']]
    return out


def load(key: str, out_dir) -> dict | None:
    """The cached report (figures copied into ``out_dir``), or None."""
    entry = cache_root() / key
    try:
        rep = json.loads((entry / 'report.json').read_text())
        figures = []
        for rel in rep['figures']:
            dest = Path(out_dir) / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(entry / Path(rel).name, dest)
            figures.append(str(dest))
    except (OSError, ValueError, KeyError, TypeError):
        return None                     # no entry, or a damaged one: compute afresh
    rep['figures'] = figures
    os.utime(entry)                     # recently used: pruned last
    return rep


def store(key: str, rep: dict, out_dir) -> None:
    """Write the entry of ``rep`` (best effort: a cache that cannot be written is no
    error of the report)."""
    root = cache_root()
    tmp = None
    try:
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=root, prefix='.tmp-'))
        for p in rep['figures']:
            shutil.copyfile(p, tmp / Path(p).name)
        (tmp / 'report.json').write_text(json.dumps(_relative(rep, out_dir)))
        final = root / key
        if final.exists():
            shutil.rmtree(final, ignore_errors=True)
        tmp.rename(final)
        _prune(root)
    except OSError:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _prune(root: Path) -> None:
    entries = sorted((p for p in root.iterdir() if p.is_dir() and not p.name.startswith('.')),
                     key=lambda p: p.stat().st_mtime, reverse=True)
    for old in entries[MAX_ENTRIES:]:
        shutil.rmtree(old, ignore_errors=True)


__all__ = ['MAX_ENTRIES', 'cache_root', 'key_of', 'load', 'store']
