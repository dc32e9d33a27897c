"""A mixin for rclpy nodes: SIGINT and SIGTERM stop ``spin`` cleanly (exit 0, no traceback).

rclpy's own handlers shut the context down from inside the signal handler, which races with
the executor: a callback that is publishing at that moment raises ``RCLError: ... context
is invalid``, and an executor between two waits raises ``failed to initialize wait set``;
either escapes ``spin`` and the process exits 1 with a traceback (5 of 16 processes did on
Ctrl-C). Raising ``KeyboardInterrupt`` from the Python handler is no better: it can land
inside a pybind11 argument conversion and come out as a RuntimeError. With this mixin the
two signals only set a flag; the next callback of the node (every timer, subscription and
service callback checks the flag first), or at the latest a steady-clock backstop timer
(``WAKE_PERIOD_S``, which also brings a node that receives nothing back from its C-level
wait), raises ``KeyboardInterrupt`` from plain Python, which ``run_node`` catches around
``spin`` (destroy_node, try_shutdown, exit 0); a second signal raises at once. The flag is
checked where the node wakes anyway, so stopping costs no wakeups of its own at rest. A
callback that still meets a context already shut down ends quietly; any other exception
propagates.

A callback that computes for long (the simulator's model step: seconds for a beam chunk
full of contact events) runs its computation inside :func:`interruptible`: there the first
signal raises ``KeyboardInterrupt`` at once, in plain Python between the computation's own
bytecodes (no rclpy call is inside), so the node stops within the 2 s its users expect.

:meth:`QuietShutdown.create_beat` runs a periodic callback (a liveness
heartbeat) in a thread of its own on the steady clock: the executor serves one callback at a
time, so a long one (the simulator's stepping on a loaded machine) would hold a heartbeat
timer back and make a live node look dead. A beat only reads the node's state and publishes;
``destroy_node`` stops and joins the beats first.

A thread of its own still needs the GIL, and CPython hands it over on request only after a
switch interval (5 ms) in which the holder never let it go: a main thread that lets it go
for a moment every few ms (short model chunks between bursts of publishes, each releasing
the GIL) takes it straight back before a beat thread woken on a busy CPU can run. The
simulator's beam graph at realtime_factor 0 starved its beat that way for 1.3-1.8 s in
every run (the sequencer's FAULT after 1.5 s came in one bench run of four).
:meth:`QuietShutdown.let_beats_run`, called by such a loop, sleeps in short slices while a
beat is overdue until it has run.
"""
from __future__ import annotations

import contextlib
import signal
import threading
import time
from dataclasses import dataclass, field

WAKE_PERIOD_S = 2.0                # the backstop: a node that receives nothing at all
#: a beat this much later than its period is overdue (QuietShutdown.let_beats_run)
BEAT_LATE_FRACTION = 0.2
BEAT_YIELD_SLICE_S = 1e-3          # let_beats_run sleeps in slices this long ...
BEAT_YIELD_MAX_S = 0.05            # ... at most this long a call


_STOP = []            # the signals received
_COMPUTING = []       # open interruptible() sections


def _note(signum, _frame):
    _STOP.append(signum)
    if len(_STOP) > 1 or _COMPUTING:   # a second signal, or a pure computation: stop now
        raise KeyboardInterrupt(signal.Signals(signum).name)


def stop_requested() -> bool:
    """Whether SIGINT or SIGTERM has been received."""
    return bool(_STOP)


@contextlib.contextmanager
def interruptible():
    """A pure computation (no rclpy call inside) that the first signal interrupts at once
    (KeyboardInterrupt); one received before it starts stops it before it begins."""
    _wake()
    _COMPUTING.append(True)
    try:
        yield
    finally:
        _COMPUTING.pop()


def interrupt_on_signals() -> None:
    """SIGINT and SIGTERM only note the request (main thread only)."""
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, _note)


def _wake() -> None:
    if _STOP:
        raise KeyboardInterrupt(signal.Signals(_STOP[0]).name)


@dataclass
class Beat:
    """A periodic callback of :meth:`QuietShutdown.create_beat`: its thread, its stop and
    when it last ran (monotonic s; ``runs`` counts them)."""

    period_s: float
    stop: threading.Event = field(default_factory=threading.Event)
    thread: threading.Thread | None = None
    last: float = field(default_factory=time.monotonic)
    runs: int = 0

    def overdue(self, now: float) -> bool:
        return now - self.last > (1.0 + BEAT_LATE_FRACTION) * self.period_s


class QuietShutdown:
    def __init__(self, *args, **kwargs):
        from rclpy.clock import Clock, ClockType
        self._beats: list[Beat] = []        # of create_beat
        super().__init__(*args, **kwargs)
        interrupt_on_signals()
        self._wake_timer = self.create_timer(WAKE_PERIOD_S, _wake,
                                             clock=Clock(clock_type=ClockType.STEADY_TIME))

    def create_beat(self, period_s: float, callback, name: str = 'beat'):
        """Call ``callback`` every ``period_s`` s (steady) from its own daemon thread."""
        beat = Beat(period_s)

        def loop():
            failed = False
            while not beat.stop.wait(period_s):
                try:
                    callback()
                except Exception as exc:  # noqa: BLE001 - a beat must not die silently
                    if not self.context.ok():
                        return
                    if not failed:
                        self.get_logger().error(f'{name} failed: {type(exc).__name__}: {exc}')
                    failed = True
                beat.last, beat.runs = time.monotonic(), beat.runs + 1
        beat.thread = threading.Thread(target=loop, name=name, daemon=True)
        self._beats.append(beat)
        beat.thread.start()
        return beat.thread

    def let_beats_run(self) -> None:
        """Sleep in short slices while a beat is overdue, until it has run (at most
        BEAT_YIELD_MAX_S): for a busy main thread that lets the GIL go only for moments
        (module doc). Costs one clock read when no beat is overdue."""
        now = time.monotonic()
        for beat in self._beats:
            if beat.overdue(now) and beat.thread.is_alive():
                runs, deadline = beat.runs, now + BEAT_YIELD_MAX_S
                while beat.runs == runs and time.monotonic() < deadline:
                    time.sleep(BEAT_YIELD_SLICE_S)

    def destroy_node(self):
        for beat in self._beats:
            beat.stop.set()
        for beat in self._beats:
            beat.thread.join(timeout=2.0)
        return super().destroy_node()

    def _quiet(self, callback):
        def run(*args, **kwargs):
            if _STOP:
                _wake()
            try:
                return callback(*args, **kwargs)
            except Exception:
                if self.context.ok():
                    raise
                return None
        return run

    def create_timer(self, timer_period_sec, callback, *args, **kwargs):
        return super().create_timer(timer_period_sec, self._quiet(callback), *args, **kwargs)

    def create_subscription(self, msg_type, topic, callback, *args, **kwargs):
        return super().create_subscription(msg_type, topic, self._quiet(callback), *args,
                                           **kwargs)

    def create_service(self, srv_type, srv_name, callback, *args, **kwargs):
        return super().create_service(srv_type, srv_name, self._quiet(callback), *args,
                                      **kwargs)
