"""The compiler of the hot loops (numba), on the project's one source of each equation.

A compiled kernel does not rewrite an equation: :func:`compile_source` marks the plain-float
functions where the equations are written (prb.kinematics, prb.dynamics, the laws, the
RK4 step) as callable from compiled code, and the Python paths keep calling the very same
functions. Only the kernels' loops are compiled (:func:`kernel`).

The compiled machine code is cached on disk, outside the source and the installed trees:
under ``$NUMBA_CACHE_DIR`` when the user sets it, else ``$XDG_CACHE_HOME/jumper/numba``
(default ``~/.cache/jumper/numba``), in one folder per version of the compiled sources
(numba's own cache checks only the file of the compiled function: an edit of an equation in
another module must not reuse a stale kernel). ``make build`` fills it (``python -m
jumper_sim_node.models.prb.batch_kernel`` compiles it), so neither a user run nor a test pays
the cold compile. Where no cache folder can be written the kernels compile in memory: the
trees are never written into.

Import this module only where a kernel is needed (numba's import and its first call cost
~0.5-1 s): a refused command line must not pay it.
"""
from __future__ import annotations

import hashlib
import inspect
import os
import types
from pathlib import Path

#: the cache's root (the default is set for numba before it is imported, so nothing of
#: numba's falls back to a __pycache__ beside the sources)
ROOT = Path(os.environ.get('NUMBA_CACHE_DIR')
            or Path(os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache')
            / 'jumper' / 'numba')
os.environ.setdefault('NUMBA_CACHE_DIR', str(ROOT))

import numba  # noqa: E402  (after the cache's root is set)
from numba.extending import register_jitable  # noqa: E402

_registered: set = set()


def _ours(fn) -> bool:
    return isinstance(fn, types.FunctionType) and fn.__module__.startswith('jumper_')


def compile_source(*functions) -> tuple:
    """Make the plain functions callable from compiled code, with every function of ours
    that they call (found in their globals; private helpers included, none named here).
    Idempotent. Returns the source files they come from (for :func:`cache_dir`)."""
    files, todo = set(), list(functions)
    while todo:
        fn = todo.pop()
        files.add(inspect.getsourcefile(fn))
        if fn in _registered:
            continue
        _registered.add(fn)
        register_jitable(fn)
        names = fn.__code__.co_names
        found = [fn.__globals__.get(n) for n in names]
        for mod in [g for g in found if isinstance(g, types.ModuleType)
                    and g.__name__.startswith('jumper_')]:      # niti.cold_force_scalar
            found += [getattr(mod, n, None) for n in names]
        todo.extend(g for g in found if _ours(g))
    return tuple(sorted(files))


def cache_dir(files) -> Path | None:
    """ROOT/<digest of the sources' bytes and numba's version>, created; None where it
    cannot be written (then nothing is cached)."""
    h = hashlib.sha256(numba.__version__.encode())
    for f in sorted(files):
        h.update(Path(f).read_bytes())
    path = ROOT / h.hexdigest()[:16]
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return path if os.access(path, os.W_OK) else None


def kernel(files):
    """A decorator compiling a kernel (numba.njit, nopython, no fast-math: IEEE arithmetic
    as in Python), cached in :func:`cache_dir` of ``files`` (its own source and those of
    :func:`compile_source`)."""
    path = cache_dir(files)

    def wrap(fn):
        if path is None:
            return numba.njit(fn)
        old, numba.config.CACHE_DIR = numba.config.CACHE_DIR, str(path)
        try:
            return numba.njit(cache=True)(fn)      # numba reads the folder here
        finally:
            numba.config.CACHE_DIR = old
    return wrap

