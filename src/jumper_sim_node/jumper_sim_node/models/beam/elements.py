"""The corotational beam elements of the beam core (see
:mod:`jumper_sim_node.models.beam.system` for the formulation): their constants, energy and
forces. The element's equations are :mod:`jumper_sim_node.models.beam.corotational`'s; the
loops over the elements are compiled (:mod:`jumper_sim_node.models.beam.kernels`): the
assembly calls :func:`~jumper_sim_node.models.beam.kernels.element_pass` once per Newton
matrix."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.models.beam import kernels
from jumper_sim_node.models.beam.corotational import K36, MAP6, S36, SG6


class Elements:
    """The straight 2-node elements n1[e] -> n2[e] of the nodes X0 (n, 2) with axial and
    bending stiffness EA, EI (per element)."""

    def __init__(self, X0, n1, n2, EA, EI):
        self.n = n = len(X0)
        self.ndof = 3 * n
        self.n1, self.n2 = n1, n2
        d = X0[n2] - X0[n1]
        self.L = np.hypot(d[:, 0], d[:, 1])
        self.beta0 = np.arctan2(d[:, 1], d[:, 0])
        #: (2, ne) end nodes and (7, ne) constants of the kernels (corotational's doc)
        self.nodes = np.ascontiguousarray(np.array([n1, n2], dtype=np.int64))
        self.consts = np.ascontiguousarray(np.array(
            [d[:, 0], d[:, 1], self.beta0, 1.0 / self.L, EA * self.L, EI / self.L,
             3.0 * EI / self.L], dtype=float))
        self.edofs = np.column_stack([3 * n1, 3 * n1 + 1, 3 * n1 + 2,
                                      3 * n2, 3 * n2 + 1, 3 * n2 + 2])
        #: (6, ne): the dofs of every element, row by row (the pattern's element block)
        self.edofs6 = np.ascontiguousarray(self.edofs.T, dtype=np.int64)
        self.no_arcs = np.zeros((2, 0))

    def strain_energy(self, u):
        """Strain energy, J (u: (ndof,) -> float, or (m, ndof) -> (m,))."""
        u = np.asarray(u, dtype=float)
        if u.ndim == 1:
            return kernels.strain_energy(u, self.nodes, self.consts)
        return np.array([kernels.strain_energy(np.ascontiguousarray(x), self.nodes,
                                               self.consts) for x in u])

    def add_forces(self, u, mu, want_k, kstat, F, vals):
        """The element forces at u onto F (ndof,) and, with ``want_k``, kstat x their matrix
        entries into vals (the pattern's element block first); returns the rigid-arc rows
        (S, eps, dS4, deps4) or None (mu None: no rigid arcs)."""
        m = self.no_arcs if mu is None else mu
        ex = kernels.element_pass(u, self.nodes, self.consts, self.edofs6, m, want_k,
                                  float(kstat), F, vals)
        return None if mu is None else (ex[0], ex[1], ex[2:6], ex[6:10])

    def force_tangent(self, u, want_k=True, mu=None):
        """Element internal forces (ne, 6) and tangents (ne, 6, 6). With ``mu`` (scaled
        multipliers of the rigid-arc constraints S = 0, eps = 0, shape (2, ne)) their forces
        and Hessians are included and (f, K, S, eps, dS, deps) is returned."""
        ne = self.nodes.shape[1]
        m = self.no_arcs if mu is None else np.ascontiguousarray(mu, dtype=float)
        f4, K10, ex = kernels.element_arrays(np.asarray(u, dtype=float), self.nodes,
                                             self.consts, m, want_k)
        f = (f4[MAP6] * SG6[:, None]).T
        K = (K10[K36] * S36[:, None]).T.reshape(ne, 6, 6) if want_k else None
        if mu is not None:
            return (f, K, ex[0], ex[1], (ex[2:6][MAP6] * SG6[:, None]).T,
                    (ex[6:10][MAP6] * SG6[:, None]).T)
        return f, K
