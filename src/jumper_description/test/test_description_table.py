"""docs/description.md's tables against the validator: every key's domain (the same keys,
kinds, bounds and units as the schema, and the validator accepting and refusing at the
ends the table states) and the checks between keys (the same rules in the same order, and
each row's override breaking its rule)."""
from __future__ import annotations

import math
import re
from fractions import Fraction
from pathlib import Path

import pytest

from jumper_description.design.description import DescriptionError, load_description
from jumper_description.design.rules import RULES
from jumper_description.design.schema import SCHEMA
from jumper_description.design.tree import check_value, flatten

DOC = Path(__file__).resolve().parents[3] / 'docs' / 'description.md'

#: a unit of the table -> (its SI factor, the key suffix that names it)
UNITS = {'-': (1.0, ''), 'GPa': (1e9, '_GPa'), 'kg/m^3': (1.0, '_kg_m3'),
         'mm': (1e-3, '_mm'), 'deg': (math.pi / 180.0, '_deg'), 'N mm^2': (1e-6, '_Nmm2'),
         'N mm': (1e-3, '_Nmm'), 'g': (1e-3, '_g'), 'N': (1.0, '_N'),
         'N/mm': (1e3, '_N_per_mm'), '1/mm': (1e3, '_per_mm'), 's': (1.0, '_s'),
         'm/s^2': (1.0, '_m_s2'), 'N mm s/rad': (1e-3, '_Nmm_s_per_rad')}
KINDS = {'number': 'float', 'integer': 'int', 'string': 'str', 'list': 'floats'}


def table(heading: str) -> list[list[str]]:
    """The cells of the first table after ``## heading`` (header rows dropped)."""
    text = DOC.read_text().split(f'## {heading}\n', 1)[1].split('\n## ', 1)[0]
    rows = [[c.strip() for c in line.strip().strip('|').split('|')]
            for line in text.splitlines() if line.startswith('|')]
    return rows[2:]


def code(cell: str) -> list[str]:
    return re.findall(r'`([^`]*)`', cell)


def number(text: str):
    if text in ('inf', '-inf'):
        return None
    return float(Fraction(text)) if '/' in text else float(text)


KEY_ROWS = {code(r[0])[0]: r for r in table('Every key and its domain')}


def test_the_table_has_every_key_of_the_schema_in_its_order():
    assert list(KEY_ROWS) == [k for k, _ in flatten(SCHEMA)]


@pytest.mark.parametrize('key', list(KEY_ROWS))
def test_a_keys_row_states_its_kind_domain_and_unit(key):
    _, kind, domain, unit = KEY_ROWS[key]
    spec = dict(flatten(SCHEMA))[key]
    assert KINDS[kind] == spec.kind
    factor, suffix = UNITS[unit]
    assert spec.factor == pytest.approx(factor, rel=1e-12)
    assert key.endswith(suffix) if suffix else not any(
        key.endswith(s) for _, s in UNITS.values() if s)
    dom = code(domain)[0]
    if spec.kind == 'str':
        assert dom == ('one of ' + ', '.join(spec.choices) if spec.choices
                       else 'a non-empty string')
        return
    m = re.fullmatch(r'(?:a list of >= 2 numbers, each in )?([\[(])(\S+), (\S+)([\])])', dom)
    assert m, dom
    assert (spec.kind == 'floats') == dom.startswith('a list')
    lo, hi = number(m.group(2)), number(m.group(3))
    assert (m.group(1) == '(', m.group(4) == ')') == (spec.low_open, spec.high_open)
    assert (lo is None) == (spec.low is None) and (hi is None) == (spec.high is None)
    if lo is not None:
        assert lo == pytest.approx(spec.low, rel=1e-12, abs=0.0)
    if hi is not None:
        assert hi == pytest.approx(spec.high, rel=1e-12, abs=0.0)


def _value(spec, x: float):
    return [x, x] if spec.kind == 'floats' else (int(x) if spec.kind == 'int' else x)


@pytest.mark.parametrize('key', [k for k, s in flatten(SCHEMA) if s.kind != 'str'])
def test_the_validator_accepts_and_refuses_at_the_tables_ends(key):
    """A closed end is taken, an open end and a step beyond either end refused, naming
    the key (the domain check alone: check_value, as a file's value gets it)."""
    spec = dict(flatten(SCHEMA))[key]
    m = re.search(r'([\[(])(\S+), (\S+)([\])])', code(KEY_ROWS[key][2])[0])
    for end, text, sign in ((m.group(1), m.group(2), -1.0), (m.group(4), m.group(3), 1.0)):
        x = number(text)
        if x is None:
            continue
        step = 1.0 if spec.kind == 'int' else max(abs(x) * 1e-6, 1e-9)
        outside = _value(spec, x + sign * step)
        with pytest.raises(DescriptionError) as info:
            check_value(key, outside)
        assert info.value.key.startswith(key)
        if end in '[]':
            check_value(key, _value(spec, x))
        else:
            with pytest.raises(DescriptionError):
                check_value(key, _value(spec, x))


RULE_ROWS = table('The checks between keys')


def test_the_rules_table_is_the_validators_rules_in_order():
    assert [(code(r[0])[0], r[1]) for r in RULE_ROWS] == [(r.key, r.text) for r in RULES]


@pytest.mark.parametrize('row', RULE_ROWS, ids=[f'{i}' for i in range(len(RULE_ROWS))])
def test_each_rules_override_breaks_that_rule(row):
    key, text, overrides = code(row[0])[0], row[1], code(row[2])
    with pytest.raises(DescriptionError) as info:
        load_description(overrides=overrides)
    assert info.value.key.startswith(key) and info.value.reason.startswith(text), \
        str(info.value)
