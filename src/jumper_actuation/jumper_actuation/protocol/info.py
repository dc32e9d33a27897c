"""``/jumper/sim/info``: what the simulator runs and where its snap stands, as one typed,
versioned record (pure: no rclpy).

The simulator publishes a :class:`SimInfo` as JSON (std_msgs/String, transient local) at
start-up and whenever a field changes (a snap's release and buckling, pause, a stop, a new
realtime factor). Every reader (the analysis node, the sequencer, the SMA drivers, the bag
tools) parses it with :meth:`SimInfo.from_json`, the one place where bad input is refused
(:class:`InfoError`, one line).

Versions: ``version`` 1 is this record; every key must be there and no other. Infos recorded
before the key existed (no ``version``: the committed reference bag, older recordings,
synthetic test bags) still read: the keys they have are checked the same way, the missing
ones take the defaults below, unknown ones are ignored. A newer version is refused.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields

INFO_VERSION = 1
CASES = ('with', 'without')          # F2's cold force during the snap: Eq. 2, or none
STARTS = ('s1', 'paper')             # rest in S1 (snap by heating F1), or held for release
F2_FRACTION = 'mean of f2_left and f2_right'


class InfoError(ValueError):
    """A /jumper/sim/info that cannot be used (the reason in one line)."""


@dataclass(frozen=True)
class SimInfo:
    """One /jumper/sim/info; masses, gravity and the Eq. 15 factor in SI (None: not
    announced, an old recording: take the description's), times in sim s (None: not yet)."""

    version: int = INFO_VERSION
    model: str = 'prb'               # the structure model
    case: str = 'with'               # one of CASES
    start: str = 's1'                # one of STARTS
    description: str = ''            # load_description's source: '<default> + <file> + ...'
    description_name: str = ''
    publish_rate_hz: float = 20000.0     # sim-time rate of /jumper/kinematics in the snap
    quasistatic_rate_hz: float = 200.0
    realtime_factor: float = 1.0     # sim s per wall s (0: as fast as possible)
    total_mass_kg: float | None = None
    corner_mass_kg: float | None = None
    gravity_m_s2: float | None = None
    eq15_factor: float | None = None
    stream_fields: tuple = ()        # the /jumper/kinematics row layout
    release_time_s: float | None = None  # the snap's onset
    buckled_time_s: float | None = None  # when its tapes buckled
    snap_count: int = 0
    paused: bool = False
    stopped: str = ''                # why the simulation stopped ('' = it steps)
    f2_fraction: str = F2_FRACTION   # what the F2 fraction of the samples means

    @property
    def buckled_time(self) -> float:
        """When the snap's tapes buckled (s): ``buckled_time_s``; a paper-mode snap starts
        buckled (its release; recordings older than the key have only that); NaN while not
        known (no landing can be judged yet)."""
        if self.buckled_time_s is not None:
            return self.buckled_time_s
        if self.start == 'paper' and self.release_time_s is not None:
            return self.release_time_s
        return math.nan

    def to_dict(self) -> dict:
        """The JSON object (``version`` first, ``stream_fields`` a list)."""
        out = asdict(self)
        out['stream_fields'] = list(self.stream_fields)
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text) -> SimInfo:
        """Parse a message's text; :class:`InfoError` for anything but a valid info."""
        try:
            data = json.loads(text)
        except (TypeError, ValueError) as exc:
            raise InfoError(f'not JSON: {str(exc)[:80]}') from None
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data) -> SimInfo:
        """A decoded JSON object checked key by key (see the module doc for versions)."""
        if not isinstance(data, dict):
            raise InfoError(f'not a JSON object, got {_shown(data)}')
        legacy = 'version' not in data
        if not legacy:
            version = _CHECKS['version']('version', data['version'])
            if version != INFO_VERSION:
                raise InfoError(f'version {version}: this reader knows version '
                                f'{INFO_VERSION} (and infos without a version)')
            missing = [k for k in _CHECKS if k not in data]
            unknown = sorted(str(k) for k in data if k not in _CHECKS)
            if missing or unknown:
                raise InfoError(f'version {version}: '
                                + '; '.join(f'{what} key(s) {", ".join(keys)[:120]}'
                                            for what, keys in (('missing', missing),
                                                               ('unknown', unknown)) if keys))
        values = {k: check(k, data[k]) for k, check in _CHECKS.items() if k in data}
        if legacy:
            values['version'] = 0
        return cls(**values)


def info_of(msg, refuse) -> SimInfo | None:
    """The :class:`SimInfo` of a /jumper/sim/info message (its ``data``), or None after
    ``refuse('bad /jumper/sim/info', reason)``: how every node reads it."""
    try:
        return SimInfo.from_json(msg.data)
    except InfoError as exc:
        refuse('bad /jumper/sim/info', str(exc))
        return None


# ------------------------------------------------------------------------ the checks

def _shown(value) -> str:
    return repr(str(value)[:40])


def _number(low: float | None = None, strict: bool = False, optional: bool = False):
    def check(key, v):
        if v is None and optional:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InfoError(f'{key} must be a finite number, got {_shown(v)}')
        if low is not None and (v <= low if strict else v < low):
            raise InfoError(f'{key} must be {">" if strict else ">="} {low:g}, got {v!r}')
        return float(v)
    return check


def _text(choices: tuple = (), nonempty: bool = False):
    def check(key, v):
        if not isinstance(v, str) or (nonempty and not v) or (choices and v not in choices):
            want = f'one of {", ".join(choices)}' if choices else \
                'a non-empty string' if nonempty else 'a string'
            raise InfoError(f'{key} must be {want}, got {_shown(v)}')
        return v
    return check


def _count(key, v):
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise InfoError(f'{key} must be an integer >= 0, got {_shown(v)}')
    return v


def _flag(key, v):
    if not isinstance(v, bool):
        raise InfoError(f'{key} must be true or false, got {_shown(v)}')
    return v


def _names(key, v):
    if not isinstance(v, list) or not all(isinstance(n, str) and n for n in v):
        raise InfoError(f'{key} must be a list of names, got {_shown(v)}')
    return tuple(v)


_POSITIVE = _number(0.0, strict=True)
_CHECKS = {
    'version': _count, 'model': _text(nonempty=True), 'case': _text(CASES),
    'start': _text(STARTS), 'description': _text(), 'description_name': _text(),
    'publish_rate_hz': _POSITIVE, 'quasistatic_rate_hz': _POSITIVE,
    'realtime_factor': _number(0.0),
    'total_mass_kg': _number(0.0, strict=True, optional=True),
    'corner_mass_kg': _number(0.0, strict=True, optional=True),
    'gravity_m_s2': _number(0.0, optional=True),
    'eq15_factor': _number(0.0, strict=True, optional=True),
    'stream_fields': _names, 'release_time_s': _number(optional=True),
    'buckled_time_s': _number(optional=True), 'snap_count': _count, 'paused': _flag,
    'stopped': _text(), 'f2_fraction': _text(),
}
assert tuple(_CHECKS) == tuple(f.name for f in fields(SimInfo))   # one check per field
