"""The sync protocol between the simulator, the sequencer and the SMA drivers (pure).

See docs/coupling.md for the design and its timing diagram. Messages are
diagnostic_msgs/DiagnosticStatus whose KeyValues this module formats and parses (floats as
``repr``: they round-trip exactly):

* ``/jumper/sim/sync`` (simulator -> sequencer): ``session`` (the simulator process),
  ``seq`` (1, 2, ...), ``t_s`` (the sim time of the sync point, on the sample grid),
  ``reason`` ('start' | 'phase' | 'hold' | 'reset' | 'stopped'), ``phases`` (the phases the
  structure entered since the previous sync, in order, comma-separated), ``phase`` (now),
  ``hold`` (the hold request served, '' if none). The simulator holds sim time at ``t_s``
  until the sequencer's ack of ``seq`` and the driver states it announces have arrived.
* ``/jumper/sequencer/ack`` (sequencer -> simulator): ``session``, ``seq`` (the sync
  answered), ``hold`` (the latest hold request: the simulator stops at its next chunk end and
  syncs), ``expect`` ('f1=on,f2_left=off': the heater states the sequencer commanded at
  ``t_s``).
* ``/jumper/<driver>/command`` (sequencer -> driver): ``heating`` ('on' | 'off'), ``t_s``
  (the sim time it takes effect), ``commander`` (the node name the driver obeys).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from jumper_actuation.protocol.phases import PHASES

#: the SMA drivers (node names under /jumper): F1 and the two F2 springs
DRIVERS = ('f1', 'f2_left', 'f2_right')
REASONS = ('start', 'phase', 'hold', 'reset', 'stopped')
SEQUENCER = '/jumper/sequencer'


def key_values(msg) -> dict:
    """The KeyValues of a DiagnosticStatus (any message with ``values`` of ``key``/``value``)
    as {key: text}: what the ``parse`` methods below read."""
    return {kv.key: kv.value for kv in msg.values}


def key_numbers(msg) -> dict:
    """:func:`key_values` with floats where they parse: the one reader of /jumper/jump's
    figures, live (the commander, the test probe) or from a bag (rosbags messages)."""
    out = {}
    for key, value in key_values(msg).items():
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    return out


class ProtocolError(ValueError):
    """A message that does not follow the protocol (the reason in one line)."""


def parsed(kind, msg, refuse, cause: str):
    """``kind.parse`` (:class:`Sync`, :class:`Ack`, :class:`HeaterCommand`) of a
    DiagnosticStatus's KeyValues, or None after ``refuse(cause, reason)``: how every node
    reads a message of this protocol."""
    try:
        return kind.parse(key_values(msg))
    except ProtocolError as exc:
        refuse(cause, str(exc))
        return None


def _value(values: dict, key: str, kind, what: str):
    try:
        return kind(values[key])
    except KeyError:
        raise ProtocolError(f'missing key {key!r}') from None
    except (TypeError, ValueError):
        raise ProtocolError(f'{key} is not {what}: {str(values[key])[:40]!r}') from None


def _float(values: dict, key: str) -> float:
    v = _value(values, key, float, 'a number')
    if not math.isfinite(v):
        raise ProtocolError(f'{key} is not finite: {v!r}')
    return v


def _int(values: dict, key: str) -> int:
    v = _value(values, key, int, 'an integer')
    if v < 0:
        raise ProtocolError(f'{key} must be >= 0, got {v}')
    return v


@dataclass(frozen=True)
class Sync:
    session: str
    seq: int
    t: float
    reason: str
    phases: tuple
    phase: str
    hold: str = ''
    detail: str = ''

    def values(self) -> list:
        return [('session', self.session), ('seq', str(self.seq)), ('t_s', repr(self.t)),
                ('reason', self.reason), ('phases', ','.join(self.phases)),
                ('phase', self.phase), ('hold', self.hold), ('detail', self.detail)]

    @classmethod
    def parse(cls, values: dict) -> Sync:
        reason = str(values.get('reason', ''))
        if reason not in REASONS:
            raise ProtocolError(f'unknown sync reason {reason[:40]!r}')
        phases = tuple(p for p in str(values.get('phases', '')).split(',') if p)
        phase = str(values.get('phase', ''))
        for p in phases + (phase,):
            if p not in PHASES:
                raise ProtocolError(f'unknown phase {p[:40]!r}')
        session = str(values.get('session', ''))
        if not session:
            raise ProtocolError('missing session')
        return cls(session, _int(values, 'seq'), _float(values, 't_s'), reason, phases, phase,
                   str(values.get('hold', '')), str(values.get('detail', ''))[:500])


@dataclass(frozen=True)
class Ack:
    session: str
    seq: int
    hold: str = ''
    expect: dict = field(default_factory=dict)      # driver -> heating (bool)

    def values(self) -> list:
        exp = ','.join(f'{d}={"on" if h else "off"}' for d, h in sorted(self.expect.items()))
        return [('session', self.session), ('seq', str(self.seq)), ('hold', self.hold),
                ('expect', exp)]

    @classmethod
    def parse(cls, values: dict) -> Ack:
        expect = {}
        for item in str(values.get('expect', '')).split(','):
            if not item:
                continue
            d, _, h = item.partition('=')
            if d not in DRIVERS or h not in ('on', 'off'):
                raise ProtocolError(f'bad expect item {item[:40]!r}')
            expect[d] = h == 'on'
        return cls(str(values.get('session', '')), _int(values, 'seq'),
                   str(values.get('hold', '')), expect)


@dataclass(frozen=True)
class HeaterCommand:
    heating: bool
    t: float
    commander: str = SEQUENCER

    def values(self) -> list:
        return [('heating', 'on' if self.heating else 'off'), ('t_s', repr(self.t)),
                ('commander', self.commander)]

    @classmethod
    def parse(cls, values: dict) -> HeaterCommand:
        h = values.get('heating')
        if h not in ('on', 'off'):
            raise ProtocolError(f'heating must be on or off, got {str(h)[:40]!r}')
        return cls(h == 'on', _float(values, 't_s'), str(values.get('commander', '')))


class SyncGate:
    """The simulator's side: whether sim time may advance past the current sync point.

    ``open(...)`` makes a sync at time t (held when ``follower`` is true: a sequencer is
    there to answer); the hold ends when the ack of its ``seq`` has arrived and every
    driver state the ack announces (heating as commanded, stamped at t) has been seen
    (:meth:`driver_state` records them in any order), or after ``timeout_s`` of wall time
    (then :attr:`timed_out` says so)."""

    def __init__(self, session: str, timeout_s: float = 5.0, tolerance: float = 1e-9):
        self.session = session
        self.timeout_s = float(timeout_s)
        self.tolerance = tolerance
        self.seq = 0
        self.held: Sync | None = None
        self.since = 0.0
        self.ack: Ack | None = None
        self.states: dict = {}                  # driver -> (t0, heating)
        self.hold_served = ''
        self.hold_wanted = ''
        self.timed_out = False

    def open(self, t: float, reason: str, phases, phase: str, wall: float, follower: bool,
             detail: str = '') -> Sync:
        self.seq += 1
        hold = ''
        if self.hold_wanted != self.hold_served:
            hold = self.hold_served = self.hold_wanted
        sync = Sync(self.session, self.seq, float(t), reason, tuple(phases), phase, hold,
                    detail)
        self.held = sync if follower else None
        self.since = wall
        self.timed_out = False
        return sync

    @property
    def hold_requested(self) -> bool:
        return self.hold_wanted != self.hold_served

    def on_ack(self, ack: Ack) -> None:
        self.hold_wanted = ack.hold       # a stale request costs one empty hold at most
        if ack.session == self.session:
            self.ack = ack

    def driver_state(self, driver: str, t0: float, heating: bool) -> None:
        self.states[driver] = (float(t0), bool(heating))

    def missing(self) -> list:
        """What the held sync still waits for (empty: released)."""
        s = self.held
        if s is None:
            return []
        if self.ack is None or self.ack.seq < s.seq:
            return [f'ack of sync {s.seq}']
        out = []
        for d, heating in self.ack.expect.items():
            got = self.states.get(d)
            if got is None or got[1] != heating or abs(got[0] - s.t) > self.tolerance:
                out.append(f'{d} {"on" if heating else "off"} at {s.t:.6f} s')
        return out

    def release(self, wall: float) -> bool:
        """True when sim time may go on (and the hold is cleared)."""
        if self.held is None:
            return True
        if not self.missing():
            self.held = None
            return True
        if wall - self.since > self.timeout_s:
            self.timed_out = True
            self.held = None
            return True
        return False
