"""What ``optimize`` is asked (no rclpy): the variables and their bounds, the objectives, the
constraints, each parsed from its command-line text and checked before anything is computed
(a bad request is one :class:`OptimizeError` line; the CLI exits 2 and writes nothing).

* A **variable** is a key of ``sweep --vary`` (:data:`jumper_analysis.design.sweep.KEYS`, the
  same short names or their description keys) with continuous bounds ``LO:HI`` in its YAML
  unit; ``f2_per_half`` is an integer (the description's) and its designs are rounded.
* An **objective** or a constraint's **column** is a numeric column of ``sweep.csv``: a
  varied key or one of :data:`jumper_analysis.design.sweep.NUMERIC`.
* A **constraint** is ``COLUMN<=V`` or ``COLUMN>=V``; its violation is relative to ``|V|``
  (absolute when |V| < 1e-9), so constraints in different units add up.

**Bounds.** Each bound must lie in its key's range in the description's schema, and the box
must hold valid designs only: the description is built (and so validated, with every rule
it has) at each of the box's 2^n corners. The rules that tie the sweep keys together are
linear inequalities (L1 < b/2, start angle and the tape's peak below 90 - alpha, the tapes'
mass out of the total > 0, the springs' end masses below the total), so a box whose corners
are valid designs holds only valid designs; each design written out is loaded again as the
check that this still holds.
"""
from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass

import numpy as np

from jumper_analysis.design.sweep import INTEGER_KEYS, KEYS, NUMERIC, UnknownKey, short_name
from jumper_description.design.description import Description, DescriptionError
from jumper_description.design.schema import SCHEMA

#: a constraint's violation is absolute (not relative to |V|) when |V| is below this
ABSOLUTE_BELOW = 1e-9


class OptimizeError(ValueError):
    """A bad optimize request (one line)."""


@dataclass(frozen=True)
class Variable:
    name: str          # short name (keys.KEYS)
    lo: float          # YAML unit
    hi: float

    @property
    def key(self) -> str:
        """The description key."""
        return KEYS[self.name][0]

    @property
    def integer(self) -> bool:
        return self.name in INTEGER_KEYS


@dataclass(frozen=True)
class Objective:
    column: str
    sense: int         # +1 maximise, -1 minimise

    @property
    def text(self) -> str:
        return f'{"max" if self.sense > 0 else "min"} {self.column}'

    def minimised(self, values) -> np.ndarray:
        """The objective as a quantity to minimise (pymoo's convention)."""
        return -self.sense * np.asarray(values, dtype=float)


@dataclass(frozen=True)
class Constraint:
    column: str
    op: str            # '<=' or '>='
    value: float

    @property
    def text(self) -> str:
        return f'{self.column}{self.op}{self.value:g}'

    @property
    def scale(self) -> float:
        """|V|, or 1 when |V| < ABSOLUTE_BELOW (a bound at or near 0)."""
        return abs(self.value) if abs(self.value) >= ABSOLUTE_BELOW else 1.0

    def violation(self, values) -> np.ndarray:
        """max(0, excess) / scale per design; NaN where the column is NaN."""
        v = np.asarray(values, dtype=float)
        excess = v - self.value if self.op == '<=' else self.value - v
        return np.maximum(excess, 0.0) / self.scale


_NUMBER = r'[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?'
_CONSTRAINT = re.compile(rf'^\s*([A-Za-z_][A-Za-z0-9_.]*)\s*(<=|>=)\s*({_NUMBER})\s*$')


def parse_variable(text: str) -> Variable:
    """'alpha_deg=40:70' (or 'corner.alpha_deg=40:70') -> Variable; per-key range checked."""
    key, sep, spec = text.partition('=')
    if not sep:
        raise OptimizeError(f'--vary {text!r}: expected KEY=LO:HI')
    try:
        name = short_name(key)
    except UnknownKey as exc:
        raise OptimizeError(f'--vary {exc}') from None
    parts = spec.split(':')
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise OptimizeError(f'--vary {text!r}: expected KEY=LO:HI (two numbers: the '
                            'bounds of a continuous variable)') from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise OptimizeError(f'--vary {text!r}: the bounds must be finite numbers')
    if lo >= hi:
        raise OptimizeError(f'--vary {text!r}: LO must be below HI')
    var = Variable(name, lo, hi)
    if var.integer and not (lo.is_integer() and hi.is_integer()):
        raise OptimizeError(f'--vary {text!r}: {name} is an integer key: LO and HI must be '
                            'integers')
    for bound, value in (('LO', lo), ('HI', hi)):
        problem = _outside_schema(var.key, value)
        if problem:
            raise OptimizeError(f'--vary {text!r}: {bound} {value:g} is outside the valid '
                                f'range of {var.key} ({problem})')
    return var


def _outside_schema(key: str, value: float) -> str:
    """'' when ``value`` is in the schema's range of ``key``, else the range in words."""
    section, name = key.split('.')
    spec = SCHEMA[section][name]
    low_ok = spec.low is None or (value > spec.low if spec.low_open else value >= spec.low)
    high_ok = spec.high is None or (value < spec.high if spec.high_open else value <= spec.high)
    if low_ok and high_ok:
        return ''
    words = []
    if spec.low is not None:
        words.append(f'{">" if spec.low_open else ">="} {spec.low:g}')
    if spec.high is not None:
        words.append(f'{"<" if spec.high_open else "<="} {spec.high:g}')
    return 'must be ' + ' and '.join(words)


def columns_of(variables) -> tuple:
    """The columns objectives and constraints may name: the varied keys, sweep's outputs."""
    return tuple(v.name for v in variables) + NUMERIC


def _column(text: str, variables, what: str) -> str:
    known = columns_of(variables)
    name = text.strip()
    if name in known:
        return name
    try:       # a varied key named by its description key
        short = short_name(name)
    except UnknownKey:
        short = None
    if short in known:
        return short
    raise OptimizeError(f'{what} {text!r}: unknown column (known: {", ".join(known)})')


def parse_objective(text: str, sense: int, variables) -> Objective:
    flag = '--maximize' if sense > 0 else '--minimize'
    return Objective(_column(text, variables, flag), sense)


def parse_constraint(text: str, variables) -> Constraint:
    m = _CONSTRAINT.match(text)
    if not m:
        raise OptimizeError(f'--constraint {text!r}: expected COLUMN<=V or COLUMN>=V '
                            '(V a number)')
    value = float(m.group(3))
    if not math.isfinite(value):
        raise OptimizeError(f'--constraint {text!r}: V must be a finite number')
    return Constraint(_column(m.group(1), variables, '--constraint'), m.group(2), value)


def check_request(variables, objectives, constraints) -> None:
    if not variables:
        raise OptimizeError('give at least one --vary KEY=LO:HI')
    names = [v.name for v in variables]
    if len(set(names)) != len(names):
        raise OptimizeError('each --vary key may appear once')
    if not objectives:
        raise OptimizeError('give at least one --maximize COLUMN or --minimize COLUMN')
    cols = [o.column for o in objectives]
    if len(set(cols)) != len(cols):
        raise OptimizeError('each objective column may appear once')


def check_box(base: Description, variables) -> None:
    """Every corner of the bounds' box is a valid design of the description (see the
    module's docstring: then every design inside is one)."""
    for corner in itertools.product(*[(v.lo, v.hi) for v in variables]):
        overrides = {v.key: (int(x) if v.integer else x) for v, x in zip(variables, corner)}
        try:
            base.with_overrides(overrides)
        except DescriptionError as exc:
            at = ', '.join(f'{v.name}={x:g}' for v, x in zip(variables, corner))
            raise OptimizeError(f'--vary bounds: the corner {at} is not a valid design '
                                f'({exc}); narrow the bounds') from None


def base_values(base: Description, variables) -> dict:
    """The base description's own value of each varied key (YAML unit): the design the
    user started from (by default the paper's)."""
    tree = base.as_dict()
    out = {}
    for v in variables:
        section, name = v.key.split('.')
        out[v.name] = float(tree[section][name])
    if 'ei_nmm2' in out:          # the EI in use (the printed or the derived one)
        out['ei_nmm2'] = base.leaf.bending_stiffness / KEYS['ei_nmm2'][2]
    return out


__all__ = ['ABSOLUTE_BELOW', 'Constraint', 'Objective', 'OptimizeError', 'Variable',
           'base_values', 'check_box', 'check_request', 'columns_of', 'parse_constraint',
           'parse_objective', 'parse_variable']
