"""The compiled loops of the beam core (integrators.jit): over the elements (the element
equations of :mod:`jumper_sim_node.models.beam.corotational`, compiled from their one
source), the scatter of their forces and matrices, and the packing of the Newton matrix's
values into its LAPACK band. Every loop adds in the order the numpy form it replaced did
(``np.bincount`` over the pattern's values): the same sums, the same bits.

With ``NUMBA_DISABLE_JIT=1`` these are the same loops in Python (one code path, slow)."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.integrators.jit import compile_source, kernel
from jumper_sim_node.models.beam.corotational import (K36, MAP6, S36, SG6, element_energy,
                                                      element_terms)

#: the sources the kernels are compiled from (their cache folder's digest)
FILES = tuple(sorted(set(compile_source(element_terms, element_energy)) | {__file__}))
_compiled = kernel(FILES)


@_compiled
def element_arrays(u, nodes, consts, mu, want_k):
    """f4 (4, ne), K10 (10, ne) and the rigid-arc rows ex (10, ne: S, eps, dS, deps) of
    every element (mu: (2, ne) scaled multipliers of S = 0, eps = 0, or (2, 0) without
    rigid arcs)."""
    ne = nodes.shape[1]
    f4, K10, ex = np.empty((4, ne)), np.empty((10, ne)), np.empty((10, ne))
    arcs = mu.shape[1] == ne
    for e in range(ne):
        element_terms(u, nodes, consts, e, mu[0, e] if arcs else 0.0,
                      mu[1, e] if arcs else 0.0, want_k, f4, K10, ex)
    return f4, K10, ex


@_compiled
def element_pass(u, nodes, consts, edofs6, mu, want_k, kstat, F, vals):
    """The elements' forces added to F (ndof,) and, with ``want_k``, kstat x their 36
    matrix entries into vals[:36 ne] (the pattern's element block: entry k of element e at
    k ne + e); returns the rigid-arc rows ex (element_arrays)."""
    f4, K10, ex = element_arrays(u, nodes, consts, mu, want_k)
    ne = nodes.shape[1]
    for k in range(6):                     # bincount's order: dof slot k, then elements
        q, sg = MAP6[k], SG6[k]
        for e in range(ne):
            F[edofs6[k, e]] += f4[q, e] * sg
    if want_k:
        for k in range(36):
            q, sg = K36[k], kstat * S36[k]
            for e in range(ne):
                vals[k * ne + e] = K10[q, e] * sg
    return ex


@_compiled
def strain_energy(u, nodes, consts):
    """Strain energy of the elements at the displacements u (ndof,), J."""
    out = 0.0
    for e in range(nodes.shape[1]):
        out += element_energy(u, nodes, consts, e)
    return out


@_compiled
def band_pack(flat, vals, size):
    """The band (flat, column-major: LAPACK's layout) holding the sum of vals[k] at
    flat[k] (np.bincount's order)."""
    ab = np.zeros(size)
    for k in range(flat.size):
        ab[flat[k]] += vals[k]
    return ab
