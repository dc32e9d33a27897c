"""Launch-free node-graph harness for the integration tests, the demo and the bench.

Each node runs as its own process from the colcon-installed executable
(``install/<pkg>/lib/<pkg>/<exe>``: what ``ros2 run`` runs), in its own process group,
with a DDS environment isolated per session (unique ROS_DOMAIN_ID, localhost discovery,
ROS_LOG_DIR in a temp dir, the fast-discovery Fast DDS profile next to this file). It is
stopped by SIGINT to its process group, then SIGTERM, then SIGKILL after timeouts.

:class:`Probe` is a test-side rclpy node spun in a background thread: it calls services
(``call_async`` + wait with a timeout), collects topics and waits on conditions with
timeouts (a condition variable notified by every callback: no sleeps as synchronisation).
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from jumper_analysis.bags.read import key_values

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
INSTALL = REPO / 'install'
PROFILE = HERE / 'fastdds_profile.xml'

#: Node executables of the graph: key -> (package, executable, extra ros args).
NODES = {
    'sim': ('jumper_sim_node', 'sim_node', ()),
    'f1': ('jumper_actuation', 'sma_driver', ('-r', '__node:=f1')),
    'f2_left': ('jumper_actuation', 'sma_driver', ('-r', '__node:=f2_left')),
    'f2_right': ('jumper_actuation', 'sma_driver', ('-r', '__node:=f2_right')),
    'sequencer': ('jumper_actuation', 'sequencer', ()),
    'analysis': ('jumper_analysis', 'analysis_node', ()),
}


#: Lock files of the domain-id allocator, one per id, shared by every process on the host.
DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / 'jumper-ros-domain-ids'
_held_domain_locks: list = []          # open lock files: an id stays ours until we exit


def session_domain_id(low: int = 10, high: int = 59) -> int:
    """A ROS_DOMAIN_ID in [low, high] that no other live process on this host holds.

    Each id has a lock file in :data:`DOMAIN_LOCK_DIR`; the first id whose file this process
    can lock exclusively (``fcntl.flock``, non-blocking) is ours, and the open file is kept
    for the life of the process, so concurrent test runs, demos and benches never share a
    domain. The kernel drops the lock when the process exits (also on SIGKILL), so a crashed
    run frees its id. Node processes started by :class:`Proc` inherit the locks, so an id
    stays held while a node of its graph lives, also one orphaned by a killed harness.
    Starting from a pid-derived id spreads concurrent sessions over the range. Each call
    takes a fresh id (one session may need more than one); AssertionError when all are held.
    """
    import fcntl
    DOMAIN_LOCK_DIR.mkdir(parents=True, exist_ok=True)
    try:
        DOMAIN_LOCK_DIR.chmod(0o1777)      # other users' sessions share the directory
    except OSError:
        pass
    n = high - low + 1
    for k in range(n):
        domain_id = low + (os.getpid() + k) % n
        f = open(DOMAIN_LOCK_DIR / f'{domain_id}.lock', 'a')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _held_domain_locks.append(f)
        return domain_id
    raise AssertionError(f'every ROS_DOMAIN_ID in {low}-{high} is held by another process '
                         f'(lock files in {DOMAIN_LOCK_DIR})')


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
    return INSTALL / package / 'lib' / package / name


class Proc:
    """One node process in its own process group; output goes to a log file."""

    def __init__(self, key: str, argv: list, log_path: Path, env: dict | None = None):
        self.key = key
        self.argv = argv
        self.log_path = log_path
        self._log = open(log_path, 'wb')
        # the node inherits the domain-id locks: a node orphaned by a killed harness (its
        # own session survives the harness) keeps its domain id held, so no later run
        # joins its graph (a demo once met an orphaned simulator's latched phase)
        self.popen = subprocess.Popen(argv, stdout=self._log, stderr=subprocess.STDOUT,
                                      stdin=subprocess.DEVNULL, start_new_session=True,
                                      pass_fds=tuple(f.fileno() for f in _held_domain_locks),
                                      env=None if env is None else {**os.environ, **env})

    @property
    def pid(self) -> int:
        return self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def output(self) -> str:
        self._log.flush()
        try:
            return self.log_path.read_text(errors='replace')
        except OSError:
            return ''

    def stop(self, timeout: float = 5.0) -> int | None:
        """SIGINT to the process group, then SIGTERM, then SIGKILL. Returns the exit code."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.popen.poll() is not None:
                break
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.popen.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                continue
        rc = self.popen.poll()
        self._log.close()
        return rc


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


class Graph:
    """Starts node processes and stops every one of them (also on error)."""

    def __init__(self, log_dir: Path | str | None = None):
        self.log_dir = Path(log_dir or tempfile.mkdtemp(prefix='jumper-graph-'))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.procs: dict[str, Proc] = {}

    def start(self, key: str, params: dict | None = None, params_file: str | None = None,
              package: str | None = None, exe: str | None = None, extra=(),
              env: dict | None = None) -> Proc:
        """Start one node process (``env``: extra environment variables)."""
        pkg, name, base = NODES.get(key, (package, exe, ()))
        if package:
            pkg = package
        if exe:
            name = exe
        argv = [str(executable(pkg, name)), '--ros-args', *base]
        for k, v in (params or {}).items():
            argv += ['-p', f'{k}:={_param_text(v)}']
        if params_file:
            argv += ['--params-file', str(params_file)]
        argv += list(extra)
        proc = Proc(key, argv, self.log_dir / f'{key}.log', env)
        self.procs[key] = proc
        return proc

    def start_graph(self, sim_params=None, driver_params=None, sequencer_params=None,
                    analysis_params=None, keys=tuple(NODES)) -> None:
        per_key = {'sim': sim_params, 'sequencer': sequencer_params,
                   'analysis': analysis_params}
        for key in keys:
            params = per_key.get(key, driver_params) if key in per_key else driver_params
            self.start(key, params)

    def stop(self, key: str, timeout: float = 5.0):
        proc = self.procs.pop(key, None)
        return None if proc is None else proc.stop(timeout)

    def stop_all(self, timeout: float = 5.0) -> dict:
        """Stop every process, the last started first: the sequencer and the analysis
        before the drivers and the simulator they watch (stopped the other way round, the
        sequencer saw the simulator go silent and logged a FAULT at every shutdown)."""
        codes = {}
        for key in reversed(list(self.procs)):
            codes[key] = self.stop(key, timeout)
        return codes

    def dead(self) -> dict:
        """{key: output tail} of processes that have exited."""
        return {k: p.output()[-2000:] for k, p in self.procs.items() if not p.alive()}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop_all()


def _param_text(v) -> str:
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return v if v else "''"
    return repr(v)


class Probe:
    """Test-side rclpy node in a background thread."""

    def __init__(self, name: str = 'probe'):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(name, namespace='jumper_test', context=self.context)
        # one thread: every callback runs in _spin, so once it has returned none is left
        # to fail on the destroyed node (a thread pool's leftover handlers printed 'The
        # following exception was never retrieved: cannot use Destroyable' at exit)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.cond = threading.Condition()
        self.topics: dict[str, list] = {}
        self._clients = {}
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - shutting down
            pass

    def notify(self):
        with self.cond:
            self.cond.notify_all()

    # ------------------------------------------------------------------ waiting
    def wait_for(self, predicate, timeout: float, what: str = 'condition'):
        """Block until ``predicate()`` is truthy (re-checked on every callback and at
        least every 50 ms); AssertionError naming ``what`` after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        with self.cond:
            while True:
                value = predicate()
                if value:
                    return value
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')
                self.cond.wait(min(left, 0.05))

    # ------------------------------------------------------------------ topics
    def collect(self, topic: str, msg_type, qos=10, transform=None) -> list:
        """Append every message (or ``transform(msg)``) of ``topic`` to a list of its own
        (one subscription a call: two views of one topic do not share a list)."""
        store: list = []
        self.topics.setdefault(topic, store)

        def cb(msg):
            store.append(msg if transform is None else transform(msg))
            self.notify()

        self.node.create_subscription(msg_type, topic, cb, qos)
        return store

    def latest(self, topic: str):
        store = self.topics.get(topic) or []
        return store[-1] if store else None

    # ------------------------------------------------------------------ services
    def call(self, srv_type, name: str, request=None, timeout: float = 5.0,
             resend_after: float | None = None):
        """Call a service and return its response (AssertionError on timeout).

        ``resend_after`` (s), for idempotent services only: send the request again when no
        response has come by then. A loaded machine can match the service's response
        writer to this client's reader after the request arrived; the server then drops
        the response ("failed to send response (timeout): client will not receive
        response", rmw_fastrtps) and the call would wait forever."""
        client = self._clients.get(name)
        if client is None:
            client = self.node.create_client(srv_type, name)
            self._clients[name] = client
        if not client.wait_for_service(timeout_sec=timeout):
            raise AssertionError(f'service {name} not available after {timeout:g} s')
        req = request if request is not None else srv_type.Request()
        deadline = time.monotonic() + timeout
        futures = []
        while True:
            futures.append(client.call_async(req))
            futures[-1].add_done_callback(lambda _f: self.notify())
            left = deadline - time.monotonic()
            wait = left if resend_after is None else min(left, resend_after)
            try:
                done = self.wait_for(lambda: next((f for f in futures if f.done()), None),
                                     max(wait, 0.0), f'response of {name}')
                return done.result()
            except AssertionError:
                if time.monotonic() >= deadline:
                    raise AssertionError(f'timed out after {timeout:g} s waiting for the '
                                         f'response of {name} ({len(futures)} sent)') from None

    def trigger(self, name: str, timeout: float = 5.0, resend_after: float | None = None):
        from std_srvs.srv import Trigger
        return self.call(Trigger, name, Trigger.Request(), timeout, resend_after)

    def set_parameters(self, node_name: str, params: dict, timeout: float = 5.0):
        """SetParameters on ``node_name`` (fully qualified); list of SetParametersResult."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        req = SetParameters.Request()
        req.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in params.items()]
        return self.call(SetParameters, f'{node_name}/set_parameters', req, timeout).results

    def close(self):
        """Stop spinning first, then destroy: a node destroyed under a spinning executor
        leaves tasks that fail with 'destruction was requested' (printed at exit as
        'exception was never retrieved')."""
        try:
            self.executor.shutdown(timeout_sec=2.0)
        except Exception:  # noqa: BLE001
            pass
        self._thread.join(timeout=5.0)
        try:
            self.node.destroy_node()
        except Exception:  # noqa: BLE001
            pass
        self._rclpy.try_shutdown(context=self.context)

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
    """From READY_S1: /jumper/snap, a new /jumper/jump, READY_S2, /jumper/reset, READY_S1
    (each wait up to ``timeout`` s); asserts the sequencer's states and the simulator's
    phases of one whole cycle, in order. Returns the new jump."""
    n_state, n_phase, n_jump = len(seen['state']), len(seen['phase']), len(seen['jump'])
    ans = probe.trigger('/jumper/snap', timeout=30.0)
    assert ans.success, ans.message
    probe.wait_for(lambda: len(seen['jump']) > n_jump, timeout, '/jumper/jump')
    wait_state(probe, seen, 'READY_S2', timeout, graph)
    ans = probe.trigger('/jumper/reset', timeout=30.0)
    assert ans.success, ans.message
    wait_state(probe, seen, 'READY_S1', timeout, graph)
    assert seen['state'][n_state - 1:] == CYCLE_STATES, seen['state'][n_state - 1:]
    # the simulator's phases come from another writer than the sequencer's states: the last
    # one may reach the probe after READY_S1
    try:
        probe.wait_for(lambda: in_order(seen['phase'][max(n_phase - 1, 0):], CYCLE_PHASES),
                       10.0, 'the phases of one cycle in order')
    except AssertionError as exc:
        raise AssertionError(f'{exc}: {seen["phase"]}') from None
    return seen['jump'][-1]


def write_description(path, tree: dict = FAST_CYCLE) -> Path:
    """A partial description YAML (applied on top of the default) for every node."""
    import yaml
    path = Path(path)
    path.write_text(yaml.safe_dump(tree, sort_keys=True))
    return path


def start_jumper(graph: Graph, description_file='', *, start='s1', case='with', model='prb',
                 realtime_factor=0.0, sim_extra=None, sequencer_extra=None,
                 analysis_extra=None, keys=tuple(NODES), sim_env=None) -> None:
    """Start the six nodes (sim, three drivers, sequencer, analysis); ``sim_env``: extra
    environment of the simulator process."""
    desc = {'description_file': str(description_file)}
    sim = dict(desc, model=model, start=start, case=case, realtime_factor=realtime_factor,
               marker_rate_hz=10.0, **(sim_extra or {}))
    for key in keys:
        if key == 'sim':
            graph.start('sim', sim, env=sim_env)
        elif key == 'sequencer':
            graph.start('sequencer', dict(sequencer_extra or {}))
        elif key == 'analysis':
            graph.start(key, dict(desc, **(analysis_extra or {})))
        else:
            graph.start(key, dict(desc))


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
    return key_values(msg)


def wait_state(probe: Probe, seen: dict, state: str, timeout: float, graph: Graph = None):
    """Wait until the sequencer's latest state is ``state``."""
    def ok():
        if graph is not None and graph.dead():
            raise AssertionError(f'node(s) died: {graph.dead()}')
        return seen['state'] and seen['state'][-1] == state
    try:
        return probe.wait_for(ok, timeout, f'sequencer state {state}')
    except AssertionError as exc:
        raise AssertionError(f'{exc}; states {seen["state"]}, status '
                             f'{seen["status"][-1:] }, phases {seen["phase"]}') from None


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
