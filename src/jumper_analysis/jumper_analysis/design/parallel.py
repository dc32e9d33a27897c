"""Design points in parallel through one ``concurrent.futures``-style executor (no rclpy).

One code path for every backend: :func:`executor` gives a ``concurrent.futures.Executor``
(``submit`` returning futures), and :func:`run_points` submits one call per design point and
collects the results in order, reporting progress as they complete.

* ``workers == 1`` and no scheduler: :class:`InlineExecutor` runs each call at submit (no
  process, the serial reference);
* ``workers > 1``: local processes (``ProcessPoolExecutor``, spawn start method: the workers
  import the workspace afresh, nothing is forked from a process that holds threads);
* ``scheduler='tcp://host:8786'``: a Dask distributed cluster, through
  ``distributed.Client(scheduler).get_executor()`` (the same Executor interface). Dask is
  imported only then.

The function and its arguments must be picklable (module-level functions, plain data).
"""
from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import socket
import sys

from jumper_description.console import on_terminal


class ParallelError(RuntimeError):
    """The executor cannot be had (one line: e.g. the scheduler cannot be reached)."""


class InlineExecutor(cf.Executor):
    """Runs each submitted call at once in this process (the serial reference)."""

    def submit(self, fn, /, *args, **kwargs):
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - delivered through the future, as a pool
            fut.set_exception(exc)  # (not Ctrl-C: a KeyboardInterrupt stops the run here)
        return fut


def default_workers() -> int:
    """The local worker count: the cores this process may use."""
    return max(1, len(os.sched_getaffinity(0)))


def refused_now(address: str) -> str:
    """'connection refused' when nothing listens at the TCP scheduler ``address`` now, ''
    otherwise (it may accept; not TCP; not resolvable: Dask decides, with its timeout).
    Dask retries a refused connection until its 10 s timeout; a closed port is known at
    once."""
    if not address.startswith('tcp://'):
        return ''
    host, _, port = address[len('tcp://'):].partition('/')[0].rpartition(':')
    if not port.isascii() or not port.isdigit():
        return ''
    try:
        with socket.create_connection((host.strip('[]') or 'localhost', int(port)),
                                      timeout=2.0):
            return ''
    except ConnectionRefusedError:
        return 'connection refused'
    except (OSError, ValueError, OverflowError):
        return ''


@contextlib.contextmanager
def executor(workers: int | None = None, scheduler: str | None = None):
    """The Executor for ``workers`` local processes (None: one per core) or the Dask
    cluster at ``scheduler``; shut down on exit."""
    if scheduler:
        why = refused_now(scheduler)
        if why:
            raise ParallelError(f'cannot reach the Dask scheduler {scheduler!r}: {why}')
        from distributed import Client
        try:
            client = Client(scheduler, timeout='10s')
        except (OSError, TimeoutError, ValueError) as exc:
            raise ParallelError(f'cannot reach the Dask scheduler {scheduler!r}: '
                                f'{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}'
                                ) from None
        try:
            yield client.get_executor()
        finally:
            client.close()
        return
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ValueError(f'workers must be >= 1, got {workers}')
    if n == 1:
        yield InlineExecutor()
        return
    pool = cf.ProcessPoolExecutor(max_workers=n,
                                  mp_context=multiprocessing.get_context('spawn'))
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def progress_bar(prog: str, unit: str, stream=None):
    """A ``progress(done, total)`` that draws ``prog [###...] done/total unit`` on stderr,
    only where it is a terminal: a captured or redirected stderr holds the errors only."""
    def show(done, total):
        out = sys.stderr if stream is None else stream
        if not on_terminal(out):
            return
        width = 30
        k = int(width * done / total) if total else width
        out.write(f'\r{prog} [{"#" * k}{"." * (width - k)}] {done}/{total} {unit}')
        if done >= total:
            out.write('\n')
        out.flush()
    return show


def run_points(ex: cf.Executor, fn, points, progress=None) -> list:
    """[fn(*p) for p in points] computed on ``ex``, in the order of ``points``;
    ``progress(done, total)`` after each completed point."""
    futures = {ex.submit(fn, *p): i for i, p in enumerate(points)}
    out = [None] * len(futures)
    for done, fut in enumerate(cf.as_completed(futures), start=1):
        out[futures[fut]] = fut.result()
        if progress is not None:
            progress(done, len(futures))
    return out
