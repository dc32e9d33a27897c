"""The banded solve of the beam's Newton systems, callable from compiled code: LAPACK's
``dgbsv`` (LU with partial pivoting, then the triangular solves) of the LAPACK that scipy
carries, reached through ``scipy.linalg.cython_lapack``, the public interface scipy gives
for this. The same routine scipy.linalg.lapack.dgbsv calls: the same bits.

Why from compiled code: HHT's Newton iteration runs as one compiled loop
(:mod:`jumper_sim_node.models.beam.hht_kernel`), and Python's ~5 us a call between the
assembly, the solve and the update cost as much as the solve's arithmetic saves.

The routine is declared as an external symbol that the process's symbol table resolves
(llvmlite's ``add_symbol``, done at this module's import), so the compiled callers are cached
on disk like every other kernel: the address is looked up afresh in each process, never
stored in the cache. With ``NUMBA_DISABLE_JIT=1`` (the kernels run as Python, for
debugging) the same routine is called through scipy's Python wrapper, since Python cannot
call the declared symbol."""
from __future__ import annotations

import llvmlite.binding
import numba
import numpy as np
import scipy.linalg
from numba import types
from numba.extending import get_cython_function_address

from jumper_sim_node.integrators.jit import kernel

#: the symbol of LAPACK's dgbsv in this process (the name is ours: no clash with a
#: dgbsv_ another library may export)
SYMBOL = 'jumper_lapack_dgbsv'
llvmlite.binding.add_symbol(SYMBOL, get_cython_function_address('scipy.linalg.cython_lapack',
                                                                 'dgbsv'))
_ptr = types.voidptr
#: dgbsv(n, kl, ku, nrhs, ab, ldab, ipiv, b, ldb, info): Fortran, every argument by pointer
_dgbsv = types.ExternalFunction(SYMBOL, types.void(*([_ptr] * 10)))
FILES = (__file__,)


@kernel(FILES)
def gbsv(lower, upper, nrow, ab, b):
    """Solve the band system in place: ab (flat, column-major: LAPACK's layout, nrow rows
    of which ``lower`` rows for the fill-in, overwritten by its LU) and the right-hand side
    b (overwritten by the solution). Returns LAPACK's info (0: solved; i > 0: U(i, i) is
    exactly zero, the matrix is singular)."""
    n = b.size
    ints = np.empty(7, dtype=np.int32)
    ints[0], ints[1], ints[2], ints[3], ints[4], ints[5] = n, lower, upper, 1, nrow, n
    ints[6] = 0
    ipiv = np.empty(n, dtype=np.int32)
    _dgbsv(ints[0:].ctypes, ints[1:].ctypes, ints[2:].ctypes, ints[3:].ctypes, ab.ctypes,
           ints[4:].ctypes, ipiv.ctypes, b.ctypes, ints[5:].ctypes, ints[6:].ctypes)
    return ints[6]


if numba.config.DISABLE_JIT:
    def gbsv(lower, upper, nrow, ab, b):
        """:func:`gbsv` through scipy.linalg.lapack.dgbsv (the same LAPACK routine)."""
        _, _, x, info = scipy.linalg.lapack.dgbsv(lower, upper, ab.reshape(b.size, nrow).T, b,
                                                  overwrite_ab=1, overwrite_b=1)
        b[:] = x
        return info
