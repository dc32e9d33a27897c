"""Shared shell of the jumper nodes: declared + validated parameters and a clean main().

Every node declares its parameters from a list of :class:`Param` specs. Each becomes a
``ParameterDescriptor`` with a ``FloatingPointRange``/``IntegerRange`` (or a list of choices
in ``additional_constraints``); a value out of range is refused

* at start-up (``--ros-args -p``, ``--params-file``): :class:`ParameterError`, which
  :func:`run_node` prints as one line on stderr before exiting with code 2;
* at run time (``set_parameters``): ``SetParametersResult(successful=False, reason=...)``.

A float parameter accepts an integer literal, as ROS users write it: ``-p
realtime_factor:=0`` (ROS parses ``0`` as an integer), ``realtime_factor: 0`` in a params
file, or an integer ``set_parameters`` value are stored as the float 0.0 (a start-up value
that the declaration refuses is read back by :func:`startup_value` and declared as the same
float; run-time values are converted by a pre-set callback), so the parameter keeps its
static DOUBLE type and range. Only rclpy's public interface is used.

:func:`run_node` also gives every executable ``--help`` (usage, exit 0, ROS is not started)
and a clean exit on SIGINT/SIGTERM (``KeyboardInterrupt``/``ExternalShutdownException``
around spin; ``destroy_node`` and ``rclpy.try_shutdown`` in ``finally``).

rclpy is imported lazily: importing this module (e.g. to read the specs for the README or
to print ``--help``) does not need ROS.
"""
from __future__ import annotations

import contextlib
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any


class ParameterError(ValueError):
    """A parameter value the node cannot use (name and reason in the message)."""


@dataclass(frozen=True)
class Param:
    name: str
    default: Any                       # its type fixes the parameter type
    description: str
    low: float | None = None           # inclusive range (FloatingPointRange/IntegerRange)
    high: float | None = None
    choices: tuple = ()                # for strings
    read_only: bool = False            # cannot change after start-up
    constraints: str = ''              # extra text for additional_constraints

    def constraint_text(self) -> str:
        parts = []
        if self.low is not None or self.high is not None:
            lo = '-inf' if self.low is None else f'{self.low:g}'
            hi = 'inf' if self.high is None else f'{self.high:g}'
            parts.append(f'{lo} <= {self.name} <= {hi}')
        if self.choices:
            parts.append('one of ' + ', '.join(repr(c) for c in self.choices))
        if self.constraints:
            parts.append(self.constraints)
        if self.read_only:
            parts.append('read-only after start-up')
        return '; '.join(parts)

    def check(self, value) -> str | None:  # noqa: PLR0911  (one return per rule, in order)
        """None when ``value`` is admissible, else the reason."""
        d = self.default
        if isinstance(d, bool):
            if not isinstance(value, bool):
                return f'{self.name} must be a bool, got {value!r}'
            return None
        if isinstance(d, (int, float)):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return f'{self.name} must be a number, got {value!r}'
            if isinstance(d, int) and not isinstance(d, bool) and not isinstance(value, int):
                return f'{self.name} must be an integer, got {value!r}'
            if not math.isfinite(float(value)):
                return f'{self.name} must be finite, got {value!r}'
            if self.low is not None and value < self.low:
                return f'{self.name} must be >= {self.low:g}, got {value!r}'
            if self.high is not None and value > self.high:
                return f'{self.name} must be <= {self.high:g}, got {value!r}'
            return None
        if isinstance(d, str):
            if not isinstance(value, str):
                return f'{self.name} must be a string, got {value!r}'
            if self.choices and value not in self.choices:
                return (f'{self.name} must be one of {", ".join(self.choices)}, '
                        f'got {value!r}')
        return None


def _descriptor(spec: Param):
    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )
    d = spec.default
    kw = {'name': spec.name, 'description': spec.description,
              'additional_constraints': spec.constraint_text(), 'read_only': spec.read_only}
    if isinstance(d, bool):
        kw['type'] = ParameterType.PARAMETER_BOOL
    elif isinstance(d, int):
        kw['type'] = ParameterType.PARAMETER_INTEGER
        if spec.low is not None or spec.high is not None:
            kw['integer_range'] = [IntegerRange(
                from_value=int(spec.low if spec.low is not None else -2 ** 62),
                to_value=int(spec.high if spec.high is not None else 2 ** 62), step=0)]
    elif isinstance(d, float):
        kw['type'] = ParameterType.PARAMETER_DOUBLE
        if spec.low is not None or spec.high is not None:
            kw['floating_point_range'] = [FloatingPointRange(
                from_value=float(spec.low if spec.low is not None else -math.inf),
                to_value=float(spec.high if spec.high is not None else math.inf), step=0.0)]
    elif isinstance(d, str):
        kw['type'] = ParameterType.PARAMETER_STRING
    return ParameterDescriptor(**kw)


def declare_params(node, specs: Sequence[Param],
                   on_change: Callable[[str, Any], None] | None = None) -> dict:
    """Declare ``specs`` on ``node`` and return {name: value}.

    Raises :class:`ParameterError` (one line, naming the parameter) when a start-up value
    is out of range or of the wrong type. Later ``set_parameters`` calls are checked by the
    same rules and refused with a reason; accepted changes are passed to ``on_change``.
    """
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    by_name = {s.name: s for s in specs}
    values = {}
    for spec in specs:
        try:
            param = node.declare_parameter(spec.name, spec.default, _descriptor(spec))
        except (InvalidParameterTypeException, InvalidParameterValueException):
            # a start-up value rclpy refuses: an integer literal for a float parameter
            # (``-p realtime_factor:=0``) is declared as the same float, so the static
            # DOUBLE type and its range hold; anything else is refused in one line
            value = coerce_value(spec, startup_value(node, spec.name, spec.default))
            reason = spec.check(value)
            if reason:
                raise ParameterError(reason) from None
            try:
                param = node.declare_parameter(spec.name, value, _descriptor(spec),
                                               ignore_override=True)
            except Exception as exc:  # noqa: BLE001 - one clear line for any refusal
                raise ParameterError(f'{spec.name}: value {value!r}: {exc}') from None
        except Exception as exc:  # noqa: BLE001 - one clear line for any other refusal
            raise ParameterError(f'{spec.name}: {exc}') from None
        value = coerce_value(spec, param.value)
        reason = spec.check(value)
        if reason:
            raise ParameterError(reason)
        values[spec.name] = value

    def _pre_set(params):
        # integer literals for float parameters become floats before the type check
        from rclpy.parameter import Parameter
        out = []
        for p in params:
            spec = by_name.get(p.name)
            if spec is not None and p.type_ == Parameter.Type.INTEGER \
                    and isinstance(spec.default, float):
                out.append(Parameter(p.name, Parameter.Type.DOUBLE, float(p.value)))
            else:
                out.append(p)
        return out

    def _on_set(params):
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue
            reason = spec.check(coerce_value(spec, p.value))
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        if on_change is not None:
            for p in params:
                spec = by_name.get(p.name)
                if spec is not None:
                    try:
                        on_change(p.name, coerce_value(spec, p.value))
                    except ParameterError as exc:
                        return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_pre_set_parameters_callback(_pre_set)
    node.add_on_set_parameters_callback(_on_set)
    return values


def coerce_value(spec: Param, value):
    """``value`` as the parameter's type where that loses nothing: an integer (not a bool)
    for a float parameter becomes a float; everything else is returned unchanged."""
    if isinstance(spec.default, float) and isinstance(value, int) \
            and not isinstance(value, bool):
        return float(value)
    return value


def startup_value(node, name: str, default):
    """The value given for ``name`` at start-up (``-p name:=value``, a params file), else
    ``default``. rclpy's public interface has no reader of the start-up values, but a
    declaration takes them (``declare_parameter``'s documented override rule): ``name`` is
    declared untyped (any value is accepted), read and undeclared again, before its real
    declaration."""
    from rcl_interfaces.msg import ParameterDescriptor
    value = node.declare_parameter(name, default,
                                   ParameterDescriptor(dynamic_typing=True)).value
    node.undeclare_parameter(name)
    return value


def usage_text(prog: str, summary: str, specs: Sequence[Param], extra: str = '') -> str:
    lines = [f'usage: {prog} [--help] [--ros-args -p NAME:=VALUE ... '
             f'[--params-file FILE] [-r __node:=NAME]]', '', summary, '', 'parameters:']
    lines.extend(f'  {s.name} (default {s.default!r}): {s.description}'
                 + (f' [{s.constraint_text()}]' if s.constraint_text() else '') for s in specs)
    if extra:
        lines += ['', extra]
    return '\n'.join(lines)


def split_ros_args(argv):
    """(user args, ROS args): everything from ``--ros-args`` on belongs to rclpy."""
    argv = list(argv)
    i = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    return argv[:i], argv[i:]


def run_node(prog: str, summary: str, specs: Sequence[Param], make_node: Callable,
             argv=None, *, multithreaded: bool = False, extra_help: str = '') -> int:
    """main() of a node executable: ``--help``, start-up errors as one line + exit 2,
    spin until SIGINT/SIGTERM, clean shutdown. ``make_node()`` builds the node after
    ``rclpy.init`` and may raise :class:`ParameterError` (or ``ValueError``)."""
    argv = list(sys.argv if argv is None else argv)
    user_args = split_ros_args(argv)[0][1:]
    if '-h' in user_args or '--help' in user_args:
        print(usage_text(prog, summary, specs, extra_help))
        return 0
    if user_args:
        print(f'{prog}: error: unexpected arguments {" ".join(user_args)} '
              f'(parameters go after --ros-args, see --help)', file=sys.stderr)
        return 2

    import rclpy
    from rclpy.executors import (
        ExternalShutdownException,
        MultiThreadedExecutor,
        SingleThreadedExecutor,
    )

    try:
        rclpy.init(args=argv)
    except Exception as exc:  # noqa: BLE001 - bad --ros-args
        print(f'{prog}: error: {exc}'.splitlines()[0], file=sys.stderr)
        return 2
    node = None
    try:
        try:
            node = make_node()
        except (ParameterError, ValueError) as exc:
            print(f'{prog}: error: {exc}'.splitlines()[0], file=sys.stderr)
            return 2
        except (KeyboardInterrupt, ExternalShutdownException):
            return 0                    # stopped while starting: a clean stop, no traceback
        executor = MultiThreadedExecutor(num_threads=3) if multithreaded \
            else SingleThreadedExecutor()
        executor.add_node(node)
        with contextlib.suppress(KeyboardInterrupt, ExternalShutdownException):
            executor.spin()
        return 0
    finally:
        if node is not None:
            with contextlib.suppress(Exception):  # shutting down anyway
                node.destroy_node()
        rclpy.try_shutdown()


def default_use_sim_time(node, default: bool = True) -> bool:
    """Give ``use_sim_time`` the default ``default`` unless it was set at start-up
    (``-p use_sim_time:=...`` or a params file). Returns the value in use. rclpy declared it
    at construction with the default False; declared again with ``default`` it takes the
    start-up value once more where there is one (its time source follows the declaration)."""
    node.undeclare_parameter('use_sim_time')
    return bool(node.declare_parameter('use_sim_time', default).value)


#: the parameter of every node that reads the design (the same file for all of them)
DESCRIPTION_FILE = Param('description_file', '', "partial or full description YAML ('' = "
                         "default)", read_only=True)


def load_node_description(path: str):
    """The description from a ``description_file`` parameter ('' = default), with a
    :class:`ParameterError` (one line) instead of a DescriptionError."""
    from jumper_description.design.description import DescriptionError, load_description
    try:
        return load_description(path or None)
    except DescriptionError as exc:
        raise ParameterError(f'description_file {path!r}: {exc}') from None


QOS_DEPTH_STREAM = 1000


def set_timer_period(timer, period_s: float, *, restart: bool) -> bool:
    """Give an rclpy timer a new period (``Timer.timer_period_ns``) if it differs; True if
    it changed. ``restart``: the new period counts from now (else from the last call)."""
    ns = int(period_s * 1e9)
    if timer.timer_period_ns == ns:
        return False
    timer.timer_period_ns = ns
    if restart:
        timer.reset()
    return True


def qos_latched(depth: int = 1):
    """Transient local, reliable (depth 1 by default): state that late joiners must see.
    A deeper history keeps every transition of a fast sequence for a slow reader."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def qos_liveness():
    """Best effort, the latest few, volatile: heartbeats. A reliable heartbeat that missed its
    first delivery (the simulator's transport busy with the sample stream on a loaded
    machine) was repaired by the writer's next DDS heartbeat, up to 3 s later, and read as a
    dead node; a lost beat is simply replaced by the next one."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=5, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def qos_stream(depth: int = QOS_DEPTH_STREAM):
    """Reliable, deep history, volatile: no sample may be lost."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
