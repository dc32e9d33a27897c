"""Launch-free start of the node graph (no rclpy, no imports of the node packages).

Each node runs as its own process from its installed executable (``<prefix>/lib/<pkg>/<exe>``:
what ``ros2 run`` runs, found on ``AMENT_PREFIX_PATH`` or under a given install folder), in
its own process group, its output in a log file. :meth:`Graph.stop_all` stops them in two
waves (whoever watches first, then the simulator and the drivers they watch), each wave by
SIGINT, then SIGTERM, then SIGKILL after timeouts.

Domain ids are guarded by lock files in :data:`DOMAIN_LOCK_DIR`, shared by every process on
the host and dropped by the kernel when their holder exits (also on SIGKILL):
``<id>.lock`` reserves an id for a session (:func:`session_domain_id`, the tests' and
``make demo``'s allocator) and ``<id>.graph.lock`` says that a graph runs there
(:func:`claim_graph_domain`). Node processes inherit the locks held, so an id stays taken
while a node of its graph lives, also one orphaned by a killed starter.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import subprocess
import tempfile
from pathlib import Path

#: Node executables of the graph: key -> (package, executable, extra ros args).
NODES = {
    'sim': ('jumper_sim_node', 'sim_node', ()),
    'f1': ('jumper_actuation', 'sma_driver', ('-r', '__node:=f1')),
    'f2_left': ('jumper_actuation', 'sma_driver', ('-r', '__node:=f2_left')),
    'f2_right': ('jumper_actuation', 'sma_driver', ('-r', '__node:=f2_right')),
    'sequencer': ('jumper_actuation', 'sequencer', ()),
    'analysis': ('jumper_analysis', 'analysis_node', ()),
}
RECORDER = ('jumper_analysis', 'recorder')
#: The nodes the others watch: stopped last (the sequencer FAULTs on a silent simulator).
SOURCES = ('sim', 'f1', 'f2_left', 'f2_right')

DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / 'jumper-ros-domain-ids'
DOMAIN_ID_MAX = 232            # the largest ROS_DOMAIN_ID rmw accepts (Fast DDS ports)
#: Open lock files of this process: an id stays ours until we exit (children inherit them).
HELD_LOCKS: list = []


class LaunchError(RuntimeError):
    """A graph that cannot start: one line saying why."""


# ------------------------------------------------------------------------------------------
# Domain ids
# ------------------------------------------------------------------------------------------
def ros_domain_id(env=None) -> int:
    """The ROS_DOMAIN_ID every ROS tool would use (0 when unset); ValueError if malformed."""
    text = (os.environ if env is None else env).get('ROS_DOMAIN_ID', '').strip()
    if not text:
        return 0
    # ASCII digits only, as rcl's strtoul reads them: '²'.isdigit() is True and int('٣') is 3
    if not (text.isascii() and text.isdigit()) or int(text) > DOMAIN_ID_MAX:
        raise ValueError(f'ROS_DOMAIN_ID {text!r} is not an integer in 0-{DOMAIN_ID_MAX}')
    return int(text)


def _lock_dir() -> Path:
    DOMAIN_LOCK_DIR.mkdir(parents=True, exist_ok=True)
    with contextlib.suppress(OSError):
        DOMAIN_LOCK_DIR.chmod(0o1777)      # other users' sessions share the directory
    return DOMAIN_LOCK_DIR


def _try_lock(path: Path):
    """The open file, locked exclusively, or None when another process holds it."""
    f = open(path, 'a+')  # noqa: SIM115  (held open: the lock lives as long as the file)
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.close()
        return None
    return f


def graph_running(domain_id: int) -> bool:
    """Whether a graph started by :func:`claim_graph_domain` holds ``domain_id``."""
    f = _try_lock(_lock_dir() / f'{domain_id}.graph.lock')
    if f is None:
        return True
    f.close()                               # closing drops the lock at once
    return False


def session_domain_id(low: int = 10, high: int = 59) -> int:
    """A ROS_DOMAIN_ID in [low, high] that no other live process on this host holds, and
    where no graph runs. The first id whose ``<id>.lock`` this process can lock
    exclusively (non-blocking) is ours for the life of the process. Starting from a
    pid-derived id spreads concurrent sessions over the range; each call takes a fresh id.
    AssertionError when all are held."""
    n = high - low + 1
    for k in range(n):
        domain_id = low + (os.getpid() + k) % n
        f = _try_lock(_lock_dir() / f'{domain_id}.lock')
        if f is None:
            continue
        if graph_running(domain_id):       # a user's `jumper graph` there
            f.close()
            continue
        HELD_LOCKS.append(f)
        return domain_id
    raise AssertionError(f'every ROS_DOMAIN_ID in {low}-{high} is held by another process '
                         f'(lock files in {DOMAIN_LOCK_DIR})')


def claim_graph_domain(domain_id: int) -> None:
    """Mark ``domain_id`` as running this process's graph, or LaunchError naming the
    process whose graph runs there. Also reserves the id from the session allocator when
    nobody else has (a session that reserved it may start its graph there)."""
    path = _lock_dir() / f'{domain_id}.graph.lock'
    f = _try_lock(path)
    if f is None:
        try:
            holder = path.read_text().strip() or 'unknown'
        except OSError:
            holder = 'unknown'
        raise LaunchError(f'a jumper graph already runs on ROS_DOMAIN_ID {domain_id} '
                          f'(pid {holder}): stop it, or export another ROS_DOMAIN_ID')
    f.truncate(0)
    f.write(f'{os.getpid()}\n')
    f.flush()
    HELD_LOCKS.append(f)
    reserve = _try_lock(_lock_dir() / f'{domain_id}.lock')
    if reserve is not None:
        HELD_LOCKS.append(reserve)


def choose_domain(env=None, low: int = 10, high: int = 59) -> tuple:
    """The domain of a graph a script starts (``make demo``): (id, True) for an exported
    ROS_DOMAIN_ID, else (a free id of :func:`session_domain_id`, False); either way claimed
    for this process's graph (LaunchError when one runs there already, ValueError for a
    malformed ROS_DOMAIN_ID)."""
    env = os.environ if env is None else env
    exported = bool(env.get('ROS_DOMAIN_ID', '').strip())
    domain_id = ros_domain_id(env) if exported else session_domain_id(low, high)
    claim_graph_domain(domain_id)
    return domain_id, exported


# ------------------------------------------------------------------------------------------
# Executables and parameters
# ------------------------------------------------------------------------------------------
def executable(package: str, name: str, install: Path | str | None = None) -> Path:
    """The installed executable: ``install/<pkg>/lib/<pkg>/<exe>`` when ``install`` is
    given, else the first ``<prefix>/lib/<pkg>/<exe>`` of AMENT_PREFIX_PATH (what
    ``ros2 run`` finds). LaunchError when there is none."""
    if install is not None:
        return Path(install) / package / 'lib' / package / name
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes:
        path = Path(prefix) / 'lib' / package / name
        if path.is_file() and os.access(path, os.X_OK):
            return path
    raise LaunchError(f'executable {name} of package {package} not found on '
                      'AMENT_PREFIX_PATH: run `make build` and `source install/setup.bash`')


def param_text(v) -> str:
    """A parameter value as ``-p name:=value`` writes it."""
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return v if v else "''"
    return repr(v)


def jumper_params(description_file='', *, start='s1', case='with', model='prb',
                  realtime_factor=0.0, marker_rate_hz=None, sim_extra=None,
                  sequencer_extra=None, analysis_extra=None) -> dict:
    """{key: parameters} of the six nodes (:data:`NODES`) for one design and start."""
    desc = {'description_file': str(description_file)}
    sim = dict(desc, model=model, start=start, case=case, realtime_factor=realtime_factor)
    if marker_rate_hz is not None:
        sim['marker_rate_hz'] = marker_rate_hz
    return {'sim': dict(sim, **(sim_extra or {})),
            'f1': dict(desc), 'f2_left': dict(desc), 'f2_right': dict(desc),
            'sequencer': dict(sequencer_extra or {}),
            'analysis': dict(desc, **(analysis_extra or {}))}


# ------------------------------------------------------------------------------------------
# Processes
# ------------------------------------------------------------------------------------------
class Proc:
    """One process in its own process group (a terminal's Ctrl-C reaches only its
    starter, which stops it in order); its output goes to a log file."""

    def __init__(self, key: str, argv: list, log_path: Path, env: dict | None = None):
        self.key = key
        self.argv = [str(a) for a in argv]
        self.log_path = Path(log_path)
        self._log = open(self.log_path, 'wb')  # noqa: SIM115  (the process's life: close_log)
        # the process inherits the domain-id locks: one orphaned by a killed starter (its
        # own session survives it) keeps its domain id held, so no later run joins its
        # graph (a demo once met an orphaned simulator's latched phase)
        self.popen = subprocess.Popen(self.argv, stdout=self._log, stderr=subprocess.STDOUT,
                                      stdin=subprocess.DEVNULL, start_new_session=True,
                                      pass_fds=tuple(f.fileno() for f in HELD_LOCKS),
                                      env=None if env is None else {**os.environ, **env})

    @property
    def pid(self) -> int:
        return self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        try:
            return self.log_path.read_text(errors='replace')
        except OSError:
            return ''

    def close_log(self) -> None:
        """Close the log file (the process has ended: stop_together)."""
        self._log.close()

    def signal(self, sig) -> None:
        if self.popen.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.popen.pid, sig)

    def stop(self, timeout: float = 5.0) -> int | None:
        """SIGINT to the process group, then SIGTERM, then SIGKILL. Returns the exit code."""
        return stop_together([self], timeout)[self.key]


def stop_together(procs, timeout: float = 5.0) -> dict:
    """SIGINT to every process at once, SIGTERM to those still running after ``timeout``,
    then SIGKILL; {key: exit code}. The log files are closed."""
    import time
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        running = [p for p in procs if p.popen.poll() is None]
        if not running:
            break
        for p in running:
            p.signal(sig)
        deadline = time.monotonic() + timeout
        for p in running:
            try:
                p.popen.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                continue
    for p in procs:
        p.close_log()
    return {p.key: p.popen.poll() for p in procs}


class Graph:
    """Starts node processes and stops every one of them (also on error)."""

    def __init__(self, log_dir: Path | str | None = None, install: Path | str | None = None,
                 env: dict | None = None):
        self.log_dir = Path(log_dir or tempfile.mkdtemp(prefix='jumper-graph-'))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.install = install
        self.env = dict(env or {})
        self.procs: dict[str, Proc] = {}

    def start(self, key: str, params: dict | None = None, params_file: str | None = None,
              package: str | None = None, exe: str | None = None, extra=(),
              env: dict | None = None) -> Proc:
        """Start one node process (``env``: extra environment variables)."""
        pkg, name, base = NODES.get(key, (package, exe, ()))
        pkg, name = package or pkg, exe or name
        argv = [executable(pkg, name, self.install), '--ros-args', *base]
        for k, v in (params or {}).items():
            argv += ['-p', f'{k}:={param_text(v)}']
        if params_file:
            argv += ['--params-file', str(params_file)]
        argv += list(extra)
        proc = Proc(key, argv, self.log_dir / f'{key}.log', {**self.env, **(env or {})})
        self.procs[key] = proc
        return proc

    def start_jumper(self, params: dict, sim_env: dict | None = None) -> None:
        """Start the nodes of ``params`` ({key: parameters}, :func:`jumper_params`), in the
        order of :data:`NODES`; ``sim_env``: extra environment of the simulator."""
        for key in NODES:
            if key in params:
                self.start(key, params[key], env=sim_env if key == 'sim' else None)

    def stop(self, key: str, timeout: float = 5.0):
        proc = self.procs.pop(key, None)
        return None if proc is None else proc.stop(timeout)

    def stop_all(self, timeout: float = 5.0) -> dict:
        """Stop every process: first all but the simulator and the drivers (the sequencer,
        the analysis, a recorder), together, then those they watch, together (stopped the
        other way round, the sequencer saw the simulator go silent and logged a FAULT at
        every shutdown). {key: exit code} in reverse start order."""
        keys = list(reversed(list(self.procs)))
        codes = {}
        for wave in ([k for k in keys if k not in SOURCES], [k for k in keys if k in SOURCES]):
            codes.update(stop_together([self.procs.pop(k) for k in wave], timeout))
        return {k: codes[k] for k in keys}

    def dead(self) -> dict:
        """{key: output tail} of processes that have exited."""
        return {k: p.output()[-2000:] for k, p in self.procs.items() if not p.alive()}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop_all()
