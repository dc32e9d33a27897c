"""Drive a running jumper graph from Python, without ROS plumbing (in the spirit of
nav2_simple_commander)::

    from jumper_actuation.commander import Commander
    with Commander() as jumper:
        jumper.wait_for('READY_S1')
        result = jumper.snap()            # waits for this snap's jump and READY_S2
        print(result['jump_height_eq17_m'])
        jumper.reset()                    # waits for READY_S1

A refusal raises :class:`Refused` with the sequencer's reason, a FAULT while waiting
:class:`Faulted`, a wait that runs out :class:`CommandTimeout` (:class:`GraphNotFound`
when no graph answered within ``discovery_timeout``). The view of the graph comes from its
latched topics (:mod:`jumper_actuation.commander.view`): the current state, not the
replayed history; a snap's result, never an older one.
"""
from __future__ import annotations

import os
from pathlib import Path

from jumper_actuation.commander import launch
from jumper_actuation.commander.errors import (
    CommandTimeout,
    Faulted,
    GraphNotFound,
    Refused,
)
from jumper_actuation.commander.session import Session
from jumper_actuation.commander.view import GraphView, Mark
from jumper_actuation.protocol.sync import key_numbers
from jumper_actuation.sequencing.sequencer import (
    FAULT,
    READY_S1,
    READY_S2,
    RESETTING,
    SNAPPING,
    STATES,
    WAITING,
)
from jumper_description.ros.params import qos_latched

DISCOVERY_S = 5.0              # wall s to find the graph (its latched state)
CALL_S = 10.0                  # wall s for a service's answer
RESEND_S = 1.0                 # wall s before a request is sent again (Session.call)
SNAP_S = 120.0                 # default wall s a snap or reset waits for its end state
HISTORY_DEPTH = 50             # the sequencer's history depth
RECORDER_SEEN_S = 2.0          # wall s to look for a recorder already on the graph
JUMP_TOPIC = '/jumper/jump'    # the analysis node's latched jump result

SERVICES = {'snap': '/jumper/snap', 'reset': '/jumper/reset',
            'abort': '/jumper/sequencer/abort', 'clear_fault': '/jumper/sequencer/clear_fault',
            'stop_recording': '/jumper/recorder/stop'}


class Commander:
    """A client of one jumper graph (module doc); ``session``: share an existing one."""

    def __init__(self, discovery_timeout: float = DISCOVERY_S, session: Session | None = None):
        from diagnostic_msgs.msg import DiagnosticStatus
        from std_msgs.msg import String
        self.discovery_timeout = float(discovery_timeout)
        self.session = session if session is not None else Session()
        self.view = GraphView()
        self.recorder: launch.Proc | None = None
        #: called in every wait (raise to end it: a dead node of the caller's graph)
        self.watchdog = None
        s, v = self.session, self.view
        s.subscribe(DiagnosticStatus, '/jumper/sequencer/status',
                    lambda m: v.on_status(m.name, m.message), qos_latched())
        # the live transitions only (view.py: a replay arrives in pieces)
        self._history = s.subscribe(DiagnosticStatus, '/jumper/sequencer/history',
                                    lambda m: v.on_transition(m.name, m.message, key_numbers(m)),
                                    qos_live(HISTORY_DEPTH))
        s.subscribe(DiagnosticStatus, JUMP_TOPIC, lambda m: v.on_jump(key_numbers(m)),
                    qos_latched())
        s.subscribe(String, '/jumper/sim/info', lambda m: v.on_info(m.data), qos_latched())

    # ------------------------------------------------------------------ the graph
    def connect(self, timeout: float | None = None) -> tuple:
        """Wait until the sequencer's current state is known; (state, reason).
        GraphNotFound after ``timeout`` (default ``discovery_timeout``) s."""
        timeout = self.discovery_timeout if timeout is None else timeout
        try:
            return self.session.wait_for(lambda: self._watch() or self.view.status, timeout,
                                         'the sequencer state')
        except CommandTimeout:
            raise GraphNotFound(
                f'no jumper graph found on ROS_DOMAIN_ID {os.environ.get("ROS_DOMAIN_ID", "0")} '
                f'within {timeout:g} s (start one with `jumper graph`; a graph on another '
                'host needs the same ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE)') from None

    def status(self) -> tuple:
        """(state, reason) of the sequencer now."""
        return self.connect()

    def state(self) -> str:
        """The sequencer's state now (not a replayed transition)."""
        return self.connect()[0]

    def jump(self, timeout: float | None = None) -> dict | None:
        """The latest jump result ({key: value}), or None when the graph has none yet:
        None when no analysis node's /jumper/jump is discovered within
        ``discovery_timeout`` s, or when ``timeout`` s (default 1 s) after its discovery its
        latched result has not come (a 1 s wait from the sequencer's answer alone missed a
        latched result that came later, on a loaded machine)."""
        self.connect()
        node = self.session.node
        try:
            self.session.wait_for(lambda: self.view.jump or node.count_publishers(JUMP_TOPIC),
                                  self.discovery_timeout, 'the analysis node')
            return self.session.wait_for(lambda: self.view.jump, 1.0 if timeout is None
                                         else timeout, JUMP_TOPIC)
        except CommandTimeout:
            return None

    def wait_for(self, state: str, timeout: float = 60.0, since: Mark | None = None):
        """Wait until the sequencer is in ``state`` (since=None: its state now is; else:
        it entered ``state`` after the mark ``since`` of :meth:`mark`, even if it has left
        it again); (state, reason). Faulted on a FAULT instead (unless that is what is
        waited for), CommandTimeout after ``timeout`` s."""
        if state not in STATES:
            raise ValueError(f'unknown state {state!r} (one of {", ".join(STATES)})')
        self.connect()

        def there():
            self._watch()
            if since is not None:
                got = self.view.entered(state, since)
                if got is None and state != FAULT:
                    self._fault_since(since)
                return got and (got.state, got.reason)
            now = self.view.status
            if now[0] == FAULT and state != FAULT:
                raise Faulted(f'FAULT: {now[1]}')
            return now if now[0] == state else None
        return self.session.wait_for(there, timeout, f'sequencer state {state} (now '
                                     f'{self.view.state()})')

    def mark(self) -> Mark:
        """A mark of the sequencer's transitions now, for ``wait_for(state, since=mark)``:
        taken once this client reads the sequencer's history (its writer matched, at most
        the discovery timeout)."""
        self.connect()
        try:
            self.session.wait_for(lambda: self._history.get_publisher_count() > 0,
                                  self.discovery_timeout, 'the sequencer history')
        except CommandTimeout:
            raise GraphNotFound('the sequencer state is there but not its history '
                                f'(/jumper/sequencer/history) after {self.discovery_timeout:g}'
                                ' s') from None
        return self.view.mark()

    def snap_count(self) -> int:
        """Snaps the simulator has started: a later jump belongs to a later snap."""
        return self.view.snap_count()

    def wait_jump(self, after: int, timeout: float = SNAP_S, since: Mark | None = None):
        """The jump result of a snap after the first ``after`` ones ({key: value});
        Faulted on a FAULT entered after the mark ``since``."""
        def got():
            self._watch()
            if since is not None:
                self._fault_since(since)
            return self.view.jump_after(after)
        return self.session.wait_for(got, timeout, f'the jump of snap {after + 1}')

    # ------------------------------------------------------------------ requests
    def snap(self, wait: bool = True, timeout: float = SNAP_S):
        """Ask for the snap. wait=False: the sequencer's answer (str). wait=True: this
        snap's jump result ({key: value}, the jump whose ``snap`` count is new) once the
        sequencer is READY_S2."""
        mark, before = self.mark(), self.snap_count()
        answer = self._request('snap', lambda: self.view.entered(SNAPPING, mark, READY_S1))
        if not wait:
            return answer
        self.wait_for(READY_S2, timeout, since=mark)
        return self.wait_jump(before, timeout, since=mark)

    def reset(self, wait: bool = True, timeout: float = SNAP_S) -> str:
        """Ask for the reset; with ``wait``, return once the sequencer is READY_S1 again."""
        mark = self.mark()
        answer = self._request('reset', lambda: self.view.entered(RESETTING, mark, READY_S2))
        if wait:
            self.wait_for(READY_S1, timeout, since=mark)
        return answer

    def abort(self) -> str:
        """Every heater off at once; the sequencer waits for a rest state (WAITING)."""
        mark = self.mark()
        return self._request('abort', lambda: self.view.entered(WAITING, mark))

    def clear_fault(self) -> str:
        """Leave FAULT (every heater off, WAITING until a rest state)."""
        mark = self.mark()
        return self._request('clear_fault', lambda: self.view.entered(WAITING, mark, FAULT))

    def _request(self, what: str, served) -> str:
        """Trigger ``what``; the answer's message, or Refused with it. ``served()``: the
        history entry that shows the request was accepted (its response may be lost)."""
        from std_srvs.srv import Trigger
        got = self.session.call(Trigger, SERVICES[what], timeout=CALL_S,
                                resend_after=RESEND_S, answered=served)
        if isinstance(got, Trigger.Response):
            if not got.success:
                raise Refused(got.message)
            return got.message
        return f'{what} accepted ({got.state}: {got.reason})'

    def _fault_since(self, mark: Mark) -> None:
        fault = self.view.fault(mark)
        if fault is not None:
            raise Faulted(f'FAULT: {fault.reason}')

    def _watch(self) -> None:
        if self.watchdog is not None:
            self.watchdog()

    # ------------------------------------------------------------------ recording
    def start_recording(self, label: str = 'run', output_dir: str | Path = 'bags',
                        log_dir: str | Path | None = None, timeout: float = 30.0) -> Path:
        """Start the recorder (its own process; it outlives this commander) into
        ``<output_dir>/<UTC time>_<label>/``; return the bag's path once it has matched
        every topic. Refused when a recorder already runs on the graph."""
        from std_srvs.srv import Trigger
        self.connect()
        if self.session.service_ready(Trigger, SERVICES['stop_recording'], RECORDER_SEEN_S):
            raise Refused('a recorder already runs on this graph: `jumper record stop` first')
        out = Path(output_dir).resolve()
        out.mkdir(parents=True, exist_ok=True)
        logs = Path(log_dir) if log_dir is not None else out
        argv = [launch.executable(*launch.RECORDER), '--ros-args', '-p', f'output_dir:={out}',
                '-p', f'label:={launch.param_text(label)}']
        rec = launch.Proc('recorder', argv, logs / f'recorder-{label}-{os.getpid()}.log',
                          {'PYTHONUNBUFFERED': '1'})
        self.recorder = rec
        return recorder_ready(rec, self.session, timeout)

    def stop_recording(self, timeout: float = 30.0) -> str:
        """Stop the graph's recorder (``/jumper/recorder/stop``) and wait until it has
        closed its bag (its service left the graph); the bag's path."""
        from std_srvs.srv import Trigger
        self.connect()
        if not self.session.service_ready(Trigger, SERVICES['stop_recording'],
                                          self.discovery_timeout):
            raise Refused('no recorder runs on this graph (`jumper record start`)')
        got = self.session.call(Trigger, SERVICES['stop_recording'], timeout=timeout,
                                resend_after=RESEND_S)
        path = got.message.rsplit('bag ', 1)[-1]
        if self.recorder is not None:
            self.recorder.popen.wait(timeout)
        else:        # its node (and service) goes once the bag is closed
            stop = self.session.client(Trigger, SERVICES['stop_recording'])
            self.session.wait_for(lambda: not stop.service_is_ready(), timeout,
                                  'the recorder to close its bag')
        return path

    def close(self):
        self.session.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def qos_live(depth: int):
    """Reliable, volatile: what is published from now on (of a transient-local writer)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def recorder_ready(rec: launch.Proc, session: Session, timeout: float) -> Path:
    """Wait until a started recorder says where it records and that it matched every
    topic; its bag path. Refused with its output when it exits first."""
    def ready():
        text = rec.output()
        if not rec.alive():
            raise Refused(f'the recorder exited ({rec.popen.returncode}): '
                          f'{text.strip().splitlines()[-1:] or ""}')
        paths = [ln[len('recording to '):].strip() for ln in text.splitlines()
                 if ln.startswith('recording to ')]
        return Path(paths[-1]) if paths and '\nready: ' in text else None
    return session.wait_for(ready, timeout, 'the recorder to match the topics')
