"""Launch-free node-graph harness for the integration tests, the demo and the bench.

The processes are started and stopped by the commander's graph starter
(:mod:`jumper_actuation.commander.launch`, what ``jumper graph`` runs): each node from the
colcon-installed executable of this checkout (``install/<pkg>/lib/<pkg>/<exe>``: what
``ros2 run`` runs), in its own process group, stopped by SIGINT, then SIGTERM, then SIGKILL
after timeouts. This module adds a DDS environment isolated per session (a domain id of
the lock-file allocator, localhost discovery, ROS_LOG_DIR in a temp dir, the fast-discovery
Fast DDS profile next to this file).

:class:`Probe` is a test-side rclpy node spun in a background thread (the commander's
:class:`~jumper_actuation.commander.session.Session`): it calls services, collects topics
and waits on conditions with timeouts (no sleeps as synchronisation); snap, reset and their
waits go through the :class:`~jumper_actuation.commander.Commander` on the same node
(:meth:`Probe.commander`, :func:`full_cycle`): one code path with ``jumper`` and the demo.
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from jumper_actuation.commander import launch
from jumper_actuation.commander.api import Commander
from jumper_actuation.commander.errors import CommanderError, CommandTimeout
from jumper_actuation.commander.launch import (  # noqa: F401  (the harness's API)
    DOMAIN_LOCK_DIR,
    HELD_LOCKS,
    NODES,
    Proc,
    session_domain_id,
)
from jumper_actuation.commander.session import Session
from jumper_actuation.protocol.sync import key_numbers

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
INSTALL = REPO / 'install'
PROFILE = HERE / 'fastdds_profile.xml'


def dds_environment(domain_id: int, log_dir: str) -> dict:
    """The variables that isolate one session's DDS traffic."""
    return {
        'ROS_DOMAIN_ID': str(domain_id),
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'ROS_LOG_DIR': log_dir,
        'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE),
        'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp',
        'PYTHONUNBUFFERED': '1',
    }


def setup_environment(domain_id: int | None = None, log_dir: str | None = None) -> dict:
    """Apply the isolated DDS environment to this process (before rclpy.init) and return it."""
    if domain_id is None:
        domain_id = session_domain_id()
    if log_dir is None:
        log_dir = tempfile.mkdtemp(prefix='jumper-ros-log-')
    env = dds_environment(domain_id, log_dir)
    os.environ.update(env)
    os.environ.pop('FASTDDS_BUILTIN_TRANSPORTS', None)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _interrupt)
    return env


def _interrupt(signum, _frame):
    """SIGTERM as an interrupt: Python's default exits at once, without the ``finally``
    blocks that stop the graph (a `timeout` around a bench left its six nodes running)."""
    raise KeyboardInterrupt(f'signal {signum}')


def executable(package: str, name: str) -> Path:
    return launch.executable(package, name, INSTALL)


@contextlib.contextmanager
def cpu_hogs(n: int = 4):
    """n busy CPU processes (each its own process group, SIGKILLed on exit) for the
    duration of the block: the load of the determinism and robustness tests and of
    ``bench_graph.py --hogs``."""
    procs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'],
                              start_new_session=True) for _ in range(n)]
    try:
        yield procs
    finally:
        for proc in procs:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5.0)


class Graph(launch.Graph):
    """The commander's graph starter on this checkout's install/ (what the tests test)."""

    def __init__(self, log_dir: Path | str | None = None):
        super().__init__(log_dir, install=INSTALL)


class Probe:
    """Test-side rclpy node in a background thread (a commander Session)."""

    def __init__(self, name: str = 'probe'):
        self.session = Session(name, namespace='jumper_test')
        self.node = self.session.node
        self.context = self.session.context
        self.cond = self.session.cond
        self.topics: dict[str, list] = {}
        self._commander = None

    def notify(self):
        self.session.notify()

    def commander(self) -> Commander:
        """The Commander on this probe's node (snap, reset and their waits)."""
        if self._commander is None:
            self._commander = Commander(session=self.session)
        return self._commander

    # ------------------------------------------------------------------ waiting
    def wait_for(self, predicate, timeout: float, what: str = 'condition'):
        """Block until ``predicate()`` is truthy (re-checked on every callback and at
        least every 50 ms); AssertionError naming ``what`` after ``timeout`` s."""
        try:
            return self.session.wait_for(predicate, timeout, what)
        except CommandTimeout as exc:
            raise AssertionError(str(exc)) from None

    # ------------------------------------------------------------------ topics
    def collect(self, topic: str, msg_type, qos=10, transform=None) -> list:
        """Append every message (or ``transform(msg)``) of ``topic`` to a list of its own
        (one subscription a call: two views of one topic do not share a list)."""
        store: list = []
        self.topics.setdefault(topic, store)
        self.session.subscribe(msg_type, topic, lambda msg: store.append(
            msg if transform is None else transform(msg)), qos)
        return store

    def latest(self, topic: str):
        store = self.topics.get(topic) or []
        return store[-1] if store else None

    # ------------------------------------------------------------------ services
    def call(self, srv_type, name: str, request=None, timeout: float = 5.0,
             resend_after: float | None = None):
        """Call a service and return its response (AssertionError on timeout);
        ``resend_after``: for idempotent services only (Session.call)."""
        try:
            return self.session.call(srv_type, name, request, timeout, resend_after)
        except CommandTimeout as exc:
            raise AssertionError(str(exc)) from None

    def trigger(self, name: str, timeout: float = 5.0, resend_after: float | None = None):
        from std_srvs.srv import Trigger
        return self.call(Trigger, name, Trigger.Request(), timeout, resend_after)

    def set_parameters(self, node_name: str, params: dict, timeout: float = 5.0,
                       resend_after: float | None = None):
        """SetParameters on ``node_name`` (fully qualified); list of SetParametersResult
        (``resend_after``: as for :meth:`call`; setting the same values again is the same)."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        req = SetParameters.Request()
        req.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in params.items()]
        return self.call(SetParameters, f'{node_name}/set_parameters', req, timeout,
                         resend_after).results

    def close(self):
        self.session.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# ------------------------------------------------------------------------------------------
# The jumper graph: start, watch, read results
# ------------------------------------------------------------------------------------------
#: Test/demo/bench design: short thermal time constants (sim s) and a stronger structural
#: damping after landing, so a full cycle takes a few simulated seconds. The snap itself is
#: undamped (F1 slack) and the paper's structure is unchanged: jump metrics do not move.
FAST_CYCLE = {'actuators': {'heating_time_constant_s': 0.2,
                            'cooling_time_constant_s': 0.3},
              'full_cycle': {'structural_damping_ratio': 0.2}}


#: the sequencer's states over one full s1 cycle, from rest to rest
CYCLE_STATES = ['READY_S1', 'SNAPPING', 'COOLING_F1', 'READY_S2', 'RESETTING', 'COOLING_F2',
                'READY_S1']
#: the simulator's phases of one full cycle, in order (hops repeat LANDED)
CYCLE_PHASES = ['S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2', 'RESETTING', 'S1']


def in_order(seq, wanted) -> bool:
    """True if ``wanted`` occurs in ``seq`` as a subsequence (in order)."""
    it = iter(seq)
    return all(any(x == w for x in it) for w in wanted)


def full_cycle(probe, seen: dict, graph, timeout: float) -> dict:
    """From READY_S1: the Commander's snap (waits for this snap's /jumper/jump and
    READY_S2) and reset (waits for READY_S1), each wait up to ``timeout`` s; asserts the
    sequencer's states and the simulator's phases of one whole cycle, in order. Returns the
    new jump."""
    n_state, n_phase = len(seen['state']), len(seen['phase'])
    jumper = probe.commander()
    jumper.watchdog = lambda: _alive(graph)
    try:
        jump = jumper.snap(wait=True, timeout=timeout)
        jumper.reset(wait=True, timeout=timeout)
    except CommanderError as exc:
        raise AssertionError(f'{type(exc).__name__}: {exc}; states {seen["state"]}, '
                             f'phases {seen["phase"]}') from None
    finally:
        jumper.watchdog = None
    # the probe's own view of the history may trail the commander's by a callback
    wait_state(probe, seen, 'READY_S1', 10.0, graph)
    assert seen['state'][n_state - 1:] == CYCLE_STATES, seen['state'][n_state - 1:]
    # the simulator's phases come from another writer than the sequencer's states: the last
    # one may reach the probe after READY_S1
    try:
        probe.wait_for(lambda: in_order(seen['phase'][max(n_phase - 1, 0):], CYCLE_PHASES),
                       10.0, 'the phases of one cycle in order')
    except AssertionError as exc:
        raise AssertionError(f'{exc}: {seen["phase"]}') from None
    return jump


def _alive(graph) -> None:
    if graph is not None and graph.dead():
        raise AssertionError(f'node(s) died: {graph.dead()}')


def write_description(path, tree: dict = FAST_CYCLE) -> Path:
    """A partial description YAML (applied on top of the default) for every node."""
    import yaml
    path = Path(path)
    path.write_text(yaml.safe_dump(tree, sort_keys=True))
    return path


def start_jumper(graph: Graph, description_file='', *, start='s1', case='with', model='prb',
                 realtime_factor=0.0, sim_extra=None, sequencer_extra=None,
                 analysis_extra=None, keys=tuple(NODES), sim_env=None) -> None:
    """Start the six nodes (sim, three drivers, sequencer, analysis) with the parameters
    ``jumper graph`` gives them (launch.jumper_params; markers at 10 Hz of sim time);
    ``sim_env``: extra environment of the simulator process."""
    params = launch.jumper_params(description_file, start=start, case=case, model=model,
                                  realtime_factor=realtime_factor, marker_rate_hz=10.0,
                                  sim_extra=sim_extra, sequencer_extra=sequencer_extra,
                                  analysis_extra=analysis_extra)
    graph.start_jumper({k: v for k, v in params.items() if k in keys}, sim_env)


def watch(probe: Probe) -> dict:
    """Collect the graph's state topics; returns {name: list} of their values. The
    transitions come from the history topics (every one, in order; the state topics keep
    only the current value)."""
    import rclpy.qos as q
    from diagnostic_msgs.msg import DiagnosticStatus
    from std_msgs.msg import String
    latched = q.QoSProfile(depth=100, reliability=q.ReliabilityPolicy.RELIABLE,
                           durability=q.DurabilityPolicy.TRANSIENT_LOCAL)
    return {
        'state': probe.collect('/jumper/sequencer/history', DiagnosticStatus, latched,
                               lambda m: m.name),
        'status': probe.collect('/jumper/sequencer/history', DiagnosticStatus, latched,
                                lambda m: (m.name, m.message)),
        'phase': probe.collect('/jumper/phase/history', String, latched, lambda m: m.data),
        'jump': probe.collect('/jumper/jump', DiagnosticStatus, latched, jump_values),
        'info': probe.collect('/jumper/sim/info', String, latched,
                              lambda m: __import__('json').loads(m.data)),
    }


def jump_values(msg) -> dict:
    """KeyValues of a /jumper/jump DiagnosticStatus: floats where they parse."""
    return key_numbers(msg)


def wait_state(probe: Probe, seen: dict, state: str, timeout: float, graph: Graph = None):
    """Wait until the sequencer's latest transition (in the probe's own view of the
    history) is ``state``."""
    def ok():
        _alive(graph)
        return seen['state'] and seen['state'][-1] == state
    try:
        return probe.wait_for(ok, timeout, f'sequencer state {state}')
    except AssertionError as exc:
        raise AssertionError(f'{exc}; states {seen["state"]}, status '
                             f'{seen["status"][-1:] }, phases {seen["phase"]}') from None


def wait_recording(probe: Probe, recorder, topics, timeout: float = 30.0):
    """Wait until the recorder process ``recorder`` (a Graph process named 'recorder')
    subscribes every topic of ``topics``. Its discovery backs off to 2 s while no topic is
    new, and the simulator's topics appear late (the beam's warm-up): a snap triggered at
    READY_S1 without this wait once came 0.85 s before the recorder saw /jumper/kinematics,
    and the bag began after the liftoff (no jump in it)."""
    def recorded(topic):
        return any(i.node_name == 'recorder'
                   for i in probe.node.get_subscriptions_info_by_topic(topic))
    probe.wait_for(lambda: all(recorded(t) for t in topics) or not recorder.alive(), timeout,
                   'the recorder to subscribe ' + ', '.join(topics))
    assert recorder.alive(), recorder.output()


def reference_jump(description_file='', case='with', rate=20000.0) -> dict:
    """The "analytic model + gravity (the twin)" row for ``case`` as the installed
    ``report --json`` prints it (what `ros2 run jumper_analysis report --json` runs)."""
    import json
    cmd = [str(INSTALL / 'jumper_analysis' / 'lib' / 'jumper_analysis' / 'report'), '--json',
           '--no-cycle', '--no-plots', '--sample-rate', repr(rate)]
    if str(description_file):
        cmd += ['--description', str(description_file)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise AssertionError(f'report --json failed ({proc.returncode}): {proc.stderr[-500:]}')
    rows = {r['row']: r for r in json.loads(proc.stdout)['rows']}
    return rows['analytic model + gravity (the twin)']['cases'][case]
