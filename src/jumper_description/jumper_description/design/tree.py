"""The design YAML as a tree, in the YAML's units: read (bounded, by
:mod:`jumper_description.design.yaml_safe`), merged, overridden (``key.path=value``),
flattened, and validated key by key against :data:`jumper_description.design.schema.SCHEMA`.
Every refusal is a :class:`DescriptionError` naming the key path; the conversion to SI and
the checks between keys are :mod:`jumper_description.design.description`'s."""
from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from jumper_description.design import yaml_safe
from jumper_description.design.schema import SCHEMA, Field
from jumper_description.design.yaml_safe import shown, shown_key, shown_path


class DescriptionError(ValueError):
    """A design description that cannot be used; the message names the key path."""

    def __init__(self, key: str, reason: str):
        self.key = key
        self.reason = reason
        super().__init__(f'{shown_key(key)}: {reason}' if key else reason)


def read_yaml(path: Path) -> dict:
    """The YAML file at ``path`` as a tree (an empty file: {}); refusals name the file."""
    name = shown_path(path)
    try:
        data = yaml_safe.read_file(path)
    except OSError as exc:
        raise DescriptionError('', f'cannot read description file {name}: '
                                   f'{exc.strerror or exc}') from None
    except yaml_safe.YamlError as exc:
        raise DescriptionError('', f'{name}: {exc}') from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise DescriptionError('', f'{name}: top level must be a mapping of sections')
    return data


def merge(base: dict, top: Mapping, schema: Mapping, prefix: str = '') -> dict:
    """A deep copy of ``base`` with ``top`` merged in, section by section; a key that
    ``schema`` does not know is refused."""
    out = copy.deepcopy(base)
    for key, value in top.items():
        path = f'{prefix}{key}'
        if not isinstance(key, str) or key not in schema:
            raise DescriptionError(path, f'unknown key (known: {", ".join(sorted(schema))})')
        sub = schema[key]
        if isinstance(sub, dict):
            if not isinstance(value, Mapping):
                raise DescriptionError(path, 'must be a mapping of keys')
            out[key] = merge(out.get(key, {}) if isinstance(out.get(key), dict) else {},
                              value, sub, path + '.')
        else:
            out[key] = value
    return out


def _depth(schema: Mapping) -> int:
    return 1 + max((_depth(v) for v in schema.values() if isinstance(v, dict)), default=0)


_SCHEMA_DEPTH = _depth(SCHEMA)


def parse_overrides(overrides) -> dict:
    """``['a.b=1', ...]`` or ``{'a.b': 1}`` -> nested dict. Values are parsed as YAML."""
    if overrides is None:
        return {}
    if isinstance(overrides, Mapping):
        items = list(overrides.items())
    else:
        items = []
        for text in overrides:
            if not isinstance(text, str) or '=' not in text:
                raise DescriptionError(str(text), 'override must look like key.path=value')
            key, _, value = text.partition('=')
            try:
                parsed = yaml_safe.load_text(value) if value.strip() else None
            except yaml_safe.YamlError as exc:
                raise DescriptionError(key.strip(), f'value {shown(value)}: {exc}') from None
            items.append((key.strip(), parsed))
    nested: dict = {}
    for key, value in items:
        parts = str(key).split('.')
        if not all(parts):
            raise DescriptionError(str(key), 'empty key path in override')
        node = nested
        for part in parts[:-1]:
            nxt = node.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise DescriptionError(str(key), 'conflicting overrides')
            node = nxt
        node[parts[-1]] = value
        if len(parts) > _SCHEMA_DEPTH:
            raise DescriptionError(str(key), f'{len(parts)} parts: description keys have at '
                                             f'most {_SCHEMA_DEPTH} (section.key)')
    return nested


def flatten(tree: Mapping, prefix: str = '') -> Iterable[tuple[str, Any]]:
    """(key path, value) of every leaf of ``tree``."""
    for key, value in tree.items():
        if isinstance(value, Mapping):
            yield from flatten(value, f'{prefix}{key}.')
        else:
            yield f'{prefix}{key}', value


def bound_text(spec: Field) -> tuple:
    """('must be > 0', 'must be < 90') of a numeric field's ends (None where it has none)."""
    low = None if spec.low is None else f'must be {">" if spec.low_open else ">="} {spec.low:g}'
    high = (None if spec.high is None
            else f'must be {"<" if spec.high_open else "<="} {spec.high:g}')
    return low, high


def out_of_domain(spec: Field, value) -> tuple:
    """(below, above) of a number or an array of numbers against the field's range: bool
    masks (NaN and inf are neither: :func:`check_value` refuses them as not finite)."""
    x = np.asarray(value, dtype=float)
    with np.errstate(invalid='ignore'):
        below = (np.zeros(x.shape, bool) if spec.low is None
                 else (x <= spec.low) if spec.low_open else (x < spec.low))
        above = (np.zeros(x.shape, bool) if spec.high is None
                 else (x >= spec.high) if spec.high_open else (x > spec.high))
    return below, above


def _check_number(path: str, value, spec: Field):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DescriptionError(path, f'must be a number, got {type(value).__name__} {shown(value)}')
    if not math.isfinite(value):
        raise DescriptionError(path, f'must be finite, got {shown(value)}')
    below, above = out_of_domain(spec, value)
    low, high = bound_text(spec)
    if below:
        raise DescriptionError(path, f'{low}, got {value!r}')
    if above:
        raise DescriptionError(path, f'{high}, got {value!r}')
    return float(value)


def _check_field(path: str, value, spec: Field):
    if spec.kind == 'str':
        if not isinstance(value, str) or not value:
            raise DescriptionError(path, f'must be a non-empty string, got {shown(value)}')
        if spec.choices and value not in spec.choices:
            raise DescriptionError(path, f'must be one of {", ".join(spec.choices)}, '
                                         f'got {shown(value)}')
        return value
    if spec.kind == 'int':
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise DescriptionError(path, f'must be an integer, got {shown(value)}')
        _check_number(path, value, spec)
        return int(value)
    if spec.kind == 'float':
        return _check_number(path, value, spec)
    if spec.kind == 'floats':
        if not isinstance(value, (list, tuple)) or len(value) < 2:
            raise DescriptionError(path, 'must be a list of at least two numbers')
        return tuple(_check_number(f'{path}[{i}]', v, spec) for i, v in enumerate(value))
    raise AssertionError(spec.kind)


def field_of(path: str) -> Field:
    """The schema's field of a key path ``section.key``; a DescriptionError if unknown."""
    node = SCHEMA
    for part in path.split('.'):
        if not isinstance(node, Mapping) or part not in node:
            raise DescriptionError(path, 'unknown key')
        node = node[part]
    if not isinstance(node, Field):
        raise DescriptionError(path, 'is a section, not a key')
    return node


def check_value(path: str, value):
    """``value`` checked against the domain of the key ``path`` (as a description file's
    value is): the value as the description holds it, or a DescriptionError naming the key."""
    return _check_field(path, value, field_of(path))


def validated_tree(tree: Mapping, schema: Mapping, prefix: str = '') -> dict:
    """``tree`` checked key by key against ``schema``: every key present, none unknown,
    every value of its kind and in its range (ints as int, floats as float)."""
    out = {}
    for key, sub in schema.items():
        path = f'{prefix}{key}'
        if key not in tree:
            raise DescriptionError(path, 'missing key')
        if isinstance(sub, dict):
            if not isinstance(tree[key], Mapping):
                raise DescriptionError(path, 'must be a mapping of keys')
            out[key] = validated_tree(tree[key], sub, path + '.')
        else:
            out[key] = _check_field(path, tree[key], sub)
    for key in tree:
        if key not in schema:
            raise DescriptionError(f'{prefix}{key}',
                                   f'unknown key (known: {", ".join(sorted(schema))})')
    return out


def si(tree: Mapping, section: str, key: str):
    """The value of ``section.key`` of a validated tree in SI units (the schema's factor)."""
    spec = SCHEMA[section][key]
    value = tree[section][key]
    if isinstance(value, tuple):
        return tuple(v * spec.factor for v in value)
    return value * spec.factor
