"""The files of an ``optimize`` run (no rclpy): ``front.csv``, ``front.json`` and one partial
description per front design, ``designs/NN.yaml``.

A design's YAML holds every key in which its description differs from the default one
(``config/santer2010.yaml``): the varied keys and whatever ``--description`` and ``--set``
changed, so it is complete on its own: ``describe FILE``, ``report --description FILE`` and
a node's ``-p description_file:=FILE`` apply it on top of the default as they apply any
partial description. Numbers are written at full precision (``repr``), so the design
rebuilt from the file is the one the batch evaluated, bit for bit.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from jumper_description.design.description import load_description


def _cell(v) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return 'true' if v else 'false'
    if v is None:
        return ''
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return 'nan' if not math.isfinite(v) else f'{float(v):.10g}'


def write_csv(path, columns, rows) -> str:
    """``rows`` (dicts) under ``columns``; missing cells empty, NaN as 'nan'."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for row in rows:
            w.writerow([_cell(row.get(c)) for c in columns])
    return str(path)


def plain(v):
    """JSON-safe: NaN and inf -> None, numpy scalars and arrays -> Python ones."""
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [plain(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


def write_json(path, doc: dict) -> str:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(plain(doc), indent=1, allow_nan=False) + '\n')
    return str(path)


def _difference(tree: dict, default: dict) -> dict:
    out = {}
    for key, value in tree.items():
        ref = default.get(key)
        if isinstance(value, dict):
            sub = _difference(value, ref if isinstance(ref, dict) else {})
            if sub:
                out[key] = sub
        elif value != ref:
            out[key] = value
    return out


def design_tree(description_file, overrides, name: str) -> dict:
    """The partial description of a design: its keys that differ from the default
    description's, and its ``name``."""
    desc = load_description(description_file, list(overrides) or None)
    diff = _difference(desc.as_dict(), load_description().as_dict())
    diff['name'] = name
    return diff


def write_design(path, tree: dict, header: str) -> str:
    """The YAML of ``tree`` under a comment ``header``; loaded again by the description
    (the check that the file is a valid design)."""
    import yaml
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = ''.join(f'# {line}\n' for line in header.splitlines())
    path.write_text(text + yaml.safe_dump(tree, sort_keys=True, default_flow_style=False))
    load_description(str(path))
    return str(path)


__all__ = ['design_tree', 'plain', 'write_csv', 'write_design', 'write_json']
