"""ros_params: the declared + validated parameters every node uses.

Parsing (start-up values as rclpy parses ``--ros-args -p`` and ``--params-file``), ranges,
read-only, choices, integer literals for float parameters (``-p realtime_factor:=0``), the
run-time refusals, and the ``--ros-args`` split / ``--help`` of :func:`run_node`.

The nodes here are real rclpy nodes in a private context with DDS discovery OFF (no
participant can see another process), no parameter services and no /rosout: nothing leaves
this process.
"""
from __future__ import annotations

import itertools
import math

import pytest

from jumper_description.ros.params import (
    Param,
    ParameterError,
    coerce_value,
    declare_params,
    default_use_sim_time,
    run_node,
    split_ros_args,
    startup_value,
    usage_text,
)

SPECS = [
    Param('rate_hz', 200.0, 'a float with a range', low=1.0, high=1000.0),
    Param('factor', 1.0, 'a float, lower bound only', low=0.0),
    Param('count', 10, 'an integer with a range', low=1, high=100),
    Param('flag', True, 'a bool'),
    Param('mode', 'auto', 'a string with choices', choices=('auto', 's1', 'paper')),
    Param('model', 'prb', 'read-only choice', choices=('prb', 'beam'), read_only=True),
    Param('path', '', 'a free string'),
]

_names = (f'ros_params_test_{i}' for i in itertools.count())


@pytest.fixture
def make_node(rclpy_context):
    context = rclpy_context
    """make_node(*ros_args) -> an rclpy Node whose start-up values are ``ros_args``."""
    from rclpy.node import Node
    nodes = []

    def make(*ros_args):
        node = Node(next(_names), context=context, use_global_arguments=False,
                    cli_args=['--ros-args', *ros_args] if ros_args else None,
                    start_parameter_services=False, enable_rosout=False)
        nodes.append(node)
        return node

    yield make
    for node in nodes:
        node.destroy_node()


def _declare(node, specs=SPECS, changes=None):
    on_change = None if changes is None else (lambda n, v: changes.append((n, v)))
    return declare_params(node, specs, on_change)


def _set(node, name, value):
    from rclpy.parameter import Parameter
    return node.set_parameters([Parameter(name, value=value)])[0]


# ------------------------------------------------------------------ start-up values
def test_defaults_and_types(make_node):
    values = _declare(make_node())
    assert values == {'rate_hz': 200.0, 'factor': 1.0, 'count': 10, 'flag': True,
                      'mode': 'auto', 'model': 'prb', 'path': ''}
    assert type(values['rate_hz']) is float and type(values['count']) is int


def test_startup_values_parsed_from_ros_args(make_node):
    values = _declare(make_node('-p', 'rate_hz:=500.5', '-p', 'count:=7', '-p', 'flag:=false',
                                '-p', 'mode:=paper', '-p', 'model:=beam', '-p', 'path:=x.yaml'))
    assert values == {'rate_hz': 500.5, 'factor': 1.0, 'count': 7, 'flag': False,
                      'mode': 'paper', 'model': 'beam', 'path': 'x.yaml'}


def test_startup_values_from_a_params_file(make_node, tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters:\n    factor: 0\n    rate_hz: 300\n'
                    '    count: 3\n')
    values = _declare(make_node('--params-file', str(path)))
    assert values['factor'] == 0.0 and type(values['factor']) is float
    assert values['rate_hz'] == 300.0 and type(values['rate_hz']) is float
    assert values['count'] == 3


@pytest.mark.parametrize('literal,expected', [('0', 0.0), ('1000', 1000.0), ('2', 2.0)])
def test_integer_literal_for_a_float_at_startup(make_node, literal, expected):
    """`-p realtime_factor:=0` (the README's command): ROS parses 0 as an integer."""
    name = 'factor' if literal == '0' else 'rate_hz'
    node = make_node('-p', f'{name}:={literal}')
    values = _declare(node)
    assert values[name] == expected and type(values[name]) is float
    stored = node.get_parameter(name)
    assert stored.value == expected and type(stored.value) is float
    from rclpy.parameter import Parameter
    assert stored.type_ == Parameter.Type.DOUBLE     # the static type is kept


def test_integer_literal_for_a_float_still_range_checked(make_node):
    with pytest.raises(ParameterError, match='rate_hz') as exc:
        _declare(make_node('-p', 'rate_hz:=0'))
    assert '>= 1' in str(exc.value) and '\n' not in str(exc.value)
    with pytest.raises(ParameterError, match='factor'):
        _declare(make_node('-p', 'factor:=-1'))


@pytest.mark.parametrize('arg,word', [
    ('rate_hz:=0.5', 'rate_hz'),            # below the range
    ('rate_hz:=1000.5', 'rate_hz'),         # above it
    ('count:=0', 'count'),                  # integer range
    ('count:=2.5', 'count'),                # a float for an integer parameter
    ('flag:=1', 'flag'),                    # an integer for a bool
    ('mode:=fast', 'mode'),                 # not one of the choices
    ('model:=fem', 'model'),
    ('rate_hz:=fast', 'rate_hz'),           # a string for a float
    ('factor:=.nan', 'factor'),             # not finite
])
def test_bad_startup_values_one_line_naming_the_parameter(make_node, arg, word):
    with pytest.raises(ParameterError) as exc:
        _declare(make_node('-p', arg))
    msg = str(exc.value)
    assert word in msg and '\n' not in msg, msg


def test_range_edges_are_admissible(make_node):
    values = _declare(make_node('-p', 'rate_hz:=1.0', '-p', 'count:=100'))
    assert values['rate_hz'] == 1.0 and values['count'] == 100


@pytest.mark.parametrize('args,expected', [
    ((), 'auto'), (('-p', 'mode:=paper'), 'paper'), (('-p', 'mode:=7'), 7)])
def test_startup_value_reads_what_was_given_and_leaves_nothing_declared(make_node, args,
                                                                        expected):
    node = make_node(*args)
    assert startup_value(node, 'mode', 'auto') == expected
    assert not node.has_parameter('mode')             # the real declaration comes next


def test_bad_startup_value_is_refused_with_what_was_given(make_node):
    with pytest.raises(ParameterError, match="mode must be a string, got 7"):
        _declare(make_node('-p', 'mode:=7'))


@pytest.mark.parametrize('args,default,expected', [
    ((), True, True), ((), False, False),
    (('-p', 'use_sim_time:=false'), True, False),    # given at start-up: kept
    (('-p', 'use_sim_time:=true'), False, True),
])
def test_default_use_sim_time(make_node, args, default, expected):
    node = make_node(*args)
    assert default_use_sim_time(node, default) is expected
    assert node.get_parameter('use_sim_time').value is expected
    assert node.get_clock().ros_time_is_active is expected   # the time source follows


# ------------------------------------------------------------------ run time
def test_runtime_changes_checked_and_passed_on(make_node):
    node = make_node()
    changes = []
    _declare(node, changes=changes)
    assert _set(node, 'rate_hz', 250.0).successful
    assert _set(node, 'mode', 's1').successful
    assert changes == [('rate_hz', 250.0), ('mode', 's1')]
    assert node.get_parameter('rate_hz').value == 250.0


@pytest.mark.parametrize('name,value,word', [
    ('rate_hz', 0.5, 'rate_hz'),         # rclpy's range check names it
    ('rate_hz', 5000.0, 'rate_hz'),
    ('count', 101, 'count'),
    ('mode', 'fast', 'mode'),
    ('rate_hz', 'fast', 'DOUBLE'),       # rclpy's type check: expected type named
    ('flag', 3, 'BOOL'),
])
def test_runtime_refusal_keeps_the_value(make_node, name, value, word):
    node = make_node()
    changes = []
    before = _declare(node, changes=changes)[name]
    result = _set(node, name, value)
    assert not result.successful and word in result.reason, result.reason
    assert node.get_parameter(name).value == before
    assert changes == []


def test_runtime_integer_literal_for_a_float(make_node):
    node = make_node()
    changes = []
    _declare(node, changes=changes)
    result = _set(node, 'factor', 0)
    assert result.successful, result.reason
    stored = node.get_parameter('factor').value
    assert stored == 0.0 and type(stored) is float
    assert changes == [('factor', 0.0)] and type(changes[0][1]) is float
    result = _set(node, 'rate_hz', 0)                # converted, then range-checked
    assert not result.successful and 'rate_hz' in result.reason
    assert node.get_parameter('rate_hz').value == 200.0


def test_runtime_integer_parameter_refuses_a_float(make_node):
    node = make_node()
    _declare(node)
    assert not _set(node, 'count', 5.0).successful
    assert node.get_parameter('count').value == 10


def test_read_only_refused_at_run_time(make_node):
    node = make_node('-p', 'model:=beam')
    changes = []
    assert _declare(node, changes=changes)['model'] == 'beam'
    result = _set(node, 'model', 'prb')              # even a valid choice
    assert not result.successful and 'read-only' in result.reason
    assert node.get_parameter('model').value == 'beam' and changes == []


def test_on_change_refusal_is_the_reason(make_node):
    node = make_node()

    def on_change(name, value):
        raise ParameterError(f'{name} cannot change now')

    declare_params(node, SPECS, on_change)
    result = _set(node, 'rate_hz', 300.0)
    assert not result.successful and result.reason == 'rate_hz cannot change now'


# ------------------------------------------------------------------ pure parts
def test_check_and_coerce_without_ros():
    rate = SPECS[0]
    assert rate.check(200.0) is None and rate.check(1) is None
    assert 'number' in rate.check('x') and 'number' in rate.check(True)
    assert 'finite' in rate.check(math.inf)
    assert coerce_value(rate, 3) == 3.0 and type(coerce_value(rate, 3)) is float
    assert coerce_value(rate, True) is True          # a bool is not an integer literal
    assert coerce_value(SPECS[2], 3) == 3 and type(coerce_value(SPECS[2], 3)) is int
    assert 'integer' in SPECS[2].check(3.0)
    assert SPECS[5].constraint_text() == "one of 'prb', 'beam'; read-only after start-up"
    assert SPECS[0].constraint_text() == '1 <= rate_hz <= 1000'
    assert SPECS[1].constraint_text() == '0 <= factor <= inf'


def test_descriptors_carry_ranges_and_read_only(make_node):
    from rcl_interfaces.msg import ParameterType
    node = make_node()
    _declare(node)
    rate, count, model = node.describe_parameters(['rate_hz', 'count', 'model'])
    assert rate.type == ParameterType.PARAMETER_DOUBLE and not rate.dynamic_typing
    assert (rate.floating_point_range[0].from_value,
            rate.floating_point_range[0].to_value) == (1.0, 1000.0)
    assert (count.integer_range[0].from_value, count.integer_range[0].to_value) == (1, 100)
    assert model.read_only and 'prb' in model.additional_constraints


@pytest.mark.parametrize('argv,user,ros', [
    (['prog'], ['prog'], []),
    (['prog', '--ros-args', '-p', 'a:=1'], ['prog'], ['--ros-args', '-p', 'a:=1']),
    (['prog', 'BAG', '--rate', '2', '--ros-args', '-r', '__node:=f1'],
     ['prog', 'BAG', '--rate', '2'], ['--ros-args', '-r', '__node:=f1']),
    (['prog', '--ros-args'], ['prog'], ['--ros-args']),
])
def test_split_ros_args(argv, user, ros):
    assert split_ros_args(argv) == (user, ros)
    assert split_ros_args(tuple(argv)) == (user, ros)


def _never(*_a):
    raise AssertionError('make_node must not run')


def test_run_node_help_without_ros(capsys):
    rc = run_node('demo_node', 'a summary', SPECS, _never, argv=['demo_node', '--help'])
    out = capsys.readouterr().out
    assert rc == 0
    assert out.strip() == usage_text('demo_node', 'a summary', SPECS).strip()
    assert 'rate_hz (default 200.0)' in out and '1 <= rate_hz <= 1000' in out


def test_run_node_refuses_unexpected_arguments(capsys):
    rc = run_node('demo_node', 'a summary', SPECS, _never, argv=['demo_node', 'stray'])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and 'stray' in err
    # --help after --ros-args belongs to ROS, not to the node's own arguments
    rc = run_node('demo_node', 'a summary', SPECS, _never,
                  argv=['demo_node', 'stray', '--ros-args', '--help'])
    assert rc == 2
