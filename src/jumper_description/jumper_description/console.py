"""Manners every command line of the workspace shares (describe, report, sweep, optimize,
the bag tools): a closed pipe ends quietly, an output directory is checked before any work,
a progress bar is drawn only on a terminal.

* :func:`quiet_pipe` wraps a ``main(argv) -> int``: when the reader of stdout has gone
  (``describe | head -3``), the rest of the output is dropped and the exit status is 0, as
  ``cat`` or ``ls`` do; no BrokenPipeError traceback, not even at the interpreter's exit.
* :func:`out_dir_problem` says why an output directory could not be written ('' when it
  can), without creating anything: the CLIs check ``--out`` with the rest of the request,
  not after minutes of computing.
* :func:`on_terminal` is the test a progress bar makes before drawing: a captured or
  redirected stderr holds the errors only.
"""
from __future__ import annotations

import functools
import os
import sys
from pathlib import Path


def _drop_stdout() -> None:
    """Point stdout's file descriptor at /dev/null: the interpreter's final flush of the
    buffered rest then has nowhere to fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):    # stdout is no file (a test's capture)
        pass


def quiet_pipe(main):
    """``main`` with a closed stdout pipe ending quietly with exit status 0."""
    @functools.wraps(main)
    def run(argv=None) -> int:
        try:
            rc = main(argv)
            sys.stdout.flush()        # here, so that a closed pipe is met inside the try
            return rc
        except BrokenPipeError:
            _drop_stdout()
            return 0
    return run


def out_dir_problem(path) -> str:
    """Why the directory ``path`` (created when missing) could not be written; '' if it can.
    Nothing is created: the nearest existing ancestor must be a writable directory."""
    p = Path(path)
    probe = p
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        return (f'{probe} is not a directory' if probe == p
                else f'{probe} is a file, not a directory')
    if not os.access(probe, os.W_OK | os.X_OK):
        return f'{probe}: permission denied'
    return ''


def on_terminal(stream=None) -> bool:
    """Whether ``stream`` (default stderr) is a terminal: where a progress bar may draw."""
    out = sys.stderr if stream is None else stream
    try:
        return bool(out.isatty())
    except (AttributeError, ValueError):
        return False


__all__ = ['on_terminal', 'out_dir_problem', 'quiet_pipe']
