"""What a state of the beam core shows, in compiled calls (integrators.jit): the half
model's potential and kinetic energy (System.potential_energy, kinetic_energy; the stepper's
ledger asks BeamRig.energy_half twice a step), the energies by part (BeamOutputs.energies)
and the cycle model's sample row (BeamOutputs.sample_values), each one call on the state's
arrays. The equations are those of their one source, compiled from it: the elements'
strain energy (kernels.strain_energy), the springs' geometry (parts.two_point_geometry)
and laws (laws.actuator), the tape law (laws.tape) and a point's motion
(:func:`point_motion`, System.point_kinematics' own form).

Every sum adds in the order of the numpy form it replaced, so the answers keep their bits:
the kinetic energy's sum is numpy's pairwise one (:func:`pairwise_sum`), the lumped
masses' products with the state's strided rows are BLAS's dot for non-unit strides
(:func:`strided_dot`: numpy's matmul hands them to it), the contiguous dot products are
np.dot (numba calls the same BLAS).

With ``NUMBA_DISABLE_JIT=1`` these are the same functions in Python (one code path, slow)."""
from __future__ import annotations

import math

import numpy as np

from jumper_sim_node.integrators.jit import compile_source, kernel
from jumper_sim_node.laws.actuator import law_coefficients, spring_energy_scalar, spring_law_scalar
from jumper_sim_node.laws.tape import cumulative_energies, energy_scalar, moment_scalar
from jumper_sim_node.models.beam import assembly_kernel, kernels
from jumper_sim_node.models.beam.parts import BeamError, two_point_geometry
from jumper_sim_node.models.structure import SAMPLE_VALUES

#: the values of :func:`sample_row`'s row: the cycle engine's sample columns (in the order
#: of BeamOutputs.sample_values), then the calm test's inertia and the kinetic energy
SAMPLE = (*SAMPLE_VALUES, 'inertia', 'kinetic')
#: the columns of spring_arrays' data: unstretched length, member count, law_row
L0, COUNT, LAW = 8, 9, 10


def point_position(x, z, r, X, Z, dx, dz):
    """A point rigidly attached at offset (dx, dz) to a node with reference position (X, Z)
    at the node's displacement (x, z, r): its position p = X + u + w and arm w = R(r) d,
    (px, pz, wx, wz). On plain floats (System.point_state; compiled here)."""
    c, s = math.cos(r), math.sin(r)
    wx, wz = c * dx - s * dz, s * dx + c * dz
    return X + x + wx, Z + z + wz, wx, wz


def point_motion(u, v, a, i, X, Z, dx, dz):  # noqa: PLR0917  (plain floats and arrays: compiled by numba)
    """(position, velocity, acceleration) of the point (node i, offset d) at the state
    (u, v, a) (ndof,): p' = u' + r' w_perp, p'' = u'' + r'' w_perp - r'^2 w with
    w_perp = (-wz, wx) (point_position), as (px, pz, vx, vz, ax, az)."""
    j = 3 * i
    px, pz, wx, wz = point_position(u[j], u[j + 1], u[j + 2], X, Z, dx, dz)
    om, al = v[j + 2], a[j + 2]
    return (px, pz, v[j] + om * -wz, v[j + 1] + om * wx,
            a[j] + al * -wz - om * om * wx, a[j + 1] + al * wx - om * om * wz)


def block_sum(x, lo, n):
    """x[lo:lo + n].sum() for n <= 128 in numpy's order: eight accumulators over the
    multiples of 8, then the rest in turn (sequential below 8)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += x[i]
        return res
    r = np.empty(8)
    for k in range(8):
        r[k] = x[lo + k]
    i, m = 8, n - n % 8
    while i < m:
        for k in range(8):
            r[k] += x[lo + i + k]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += x[lo + i]
        i += 1
    return res


def pairwise_sum(x, lo, n):
    """x[lo:lo + n].sum() in numpy's order (its pairwise summation): blocks of up to 128
    (block_sum), above that the sum of the halves (the first a multiple of 8), walked here
    with a stack (compiled code does not recurse)."""
    los, ns, stage, left = (np.empty(64, dtype=np.int64), np.empty(64, dtype=np.int64),
                            np.zeros(64, dtype=np.int64), np.empty(64))
    top, ret = 0, 0.0
    los[0], ns[0] = lo, n
    while top >= 0:
        m = ns[top]
        if m <= 128:
            ret = block_sum(x, los[top], m)
            top -= 1
            continue
        h = m // 2 - (m // 2) % 8
        if stage[top] == 0:                          # the first half
            stage[top] = 1
            los[top + 1], ns[top + 1], stage[top + 1] = los[top], h, 0
            top += 1
        elif stage[top] == 1:                        # its sum is in; the second half
            left[top], stage[top] = ret, 2
            los[top + 1], ns[top + 1], stage[top + 1] = los[top] + h, m - h, 0
            top += 1
        else:
            ret = left[top] + ret
            top -= 1
    return ret


def strided_dot(x, y):
    """sum x_i y_i in the order of BLAS's dot of strided vectors (OpenBLAS's ddot for
    non-unit strides, what numpy's matmul of a strided row calls: two accumulators over
    groups of four, the rest into the first)."""
    n = x.size
    t1 = t2 = 0.0
    i, n4 = 0, n - n % 4
    while i < n4:
        t1 += x[i] * y[i] + x[i + 2] * y[i + 2]
        t2 += x[i + 1] * y[i + 1] + x[i + 3] * y[i + 3]
        i += 4
    while i < n:
        t1 += x[i] * y[i]
        i += 1
    return t1 + t2


FILES = tuple(sorted(set(compile_source(point_position, point_motion, block_sum,
                                        pairwise_sum, strided_dot, two_point_geometry,
                                        law_coefficients, spring_law_scalar,
                                        spring_energy_scalar, energy_scalar, moment_scalar))
                     | set(kernels.FILES) | set(assembly_kernel.FILES) | {__file__}))
_compiled = kernel(FILES)


@_compiled
def spring_geometry(u, springs, s):
    """parts.two_point_geometry of spring s of ``springs`` (spring_arrays)."""
    ends, g = springs
    i, j = 3 * ends[s, 0], 3 * ends[s, 1]
    return two_point_geometry(u[i], u[i + 1], u[i + 2], u[j], u[j + 1], u[j + 2],
                              g[s, 0], g[s, 1], g[s, 2], g[s, 3], g[s, 4], g[s, 5], g[s, 6],
                              g[s, 7])


@_compiled
def spring_energy(u, springs, kind, xi, s):
    """The elastic energy of all members of spring s at u (laws' kind[s], xi[s]), J."""
    g = springs[1]
    x = spring_geometry(u, springs, s)[0] - g[s, L0]
    return g[s, COUNT] * spring_energy_scalar(law_coefficients(g[s, LAW:]), kind[s], x, xi[s])


@_compiled
def tape_energy(u, rotary, table, j):
    """The energy of rotary spring j (rotary: dof (nr,), (sign, theta0) (nr, 2)), the tape
    law's (table: r, mo, k, cum (4, nt)) at theta = theta0 + sign u[dof], J."""
    dof, g = rotary
    return energy_scalar(table[0], table[1], table[2], table[3],
                         g[j, 1] + g[j, 0] * u[dof[j]])


@_compiled
def potential_energy(u, elements, f_ext, springs, kind, xi, rotary, table, attached,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
                     gravity):
    """Strain + springs + constant loads + gravity of the attached masses + tape ends at u
    (ndof,), J (System.potential_energy; its parts' arrays: :class:`ObservedParts`)."""
    v = kernels.strain_energy(u, elements[0], elements[1]) - np.dot(u, f_ext)
    for s in range(kind.size):
        v += spring_energy(u, springs, kind, xi, s)
    node, g = attached
    for j in range(node.size):
        i = 3 * node[j]
        z = point_position(u[i], u[i + 1], u[i + 2], g[j, 0], g[j, 1], g[j, 2], g[j, 3])[1]
        v += g[j, 4] * gravity * z
    for j in range(rotary[0].size):
        v += tape_energy(u, rotary, table, j)
    return v


@_compiled
def kinetic_energy(u, v, mass, attached):
    """Kinetic energy at (u, v) (ndof,), J (System.kinetic_energy): the lumped masses
    ``mass`` (ndof,) and the attached ones (:class:`ObservedParts`), a point mass's
    velocity p' = u' + r' w_perp (point_motion) and its rotary inertia."""
    n = v.size
    t = np.empty(n)
    for i in range(n):
        t[i] = mass[i] * v[i] * v[i]
    e = 0.5 * pairwise_sum(t, 0, n)
    node, g = attached
    for j in range(node.size):
        _, _, pvx, pvz, _, _ = point_motion(u, v, v, node[j], g[j, 0], g[j, 1], g[j, 2],
                                            g[j, 3])
        om = v[3 * node[j] + 2]
        e = e + 0.5 * g[j, 4] * (pvx * pvx + pvz * pvz) + 0.5 * g[j, 5] * om * om
    return e


@_compiled
def half_energy(u, v, elements, f_ext, springs, kind, xi, rotary, table, attached, gravity,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
                mass):
    """potential_energy + kinetic_energy at (u, v), J (BeamRig.energy_half)."""
    return (potential_energy(u, elements, f_ext, springs, kind, xi, rotary, table, attached,
                             gravity) + kinetic_energy(u, v, mass, attached))


@_compiled
def step_books(new, old, light, u_p, h_p, h, rates, massive, massive_rot, arm, c,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
               energy):
    """The end of an accepted-or-rejected HHT step from ``old`` to ``new`` (each (u, v, a);
    stepper.BeamStepper.try_step) in one call: with ``rates`` the massless dofs' rates
    (kernels.light_rates, into new's v and a), then the step error's acceleration change
    (kernels.acceleration_change), the damping's power sums v0 c v0 + v1 c v1 (c: the
    damping diagonal, size 0: none, 0) and the half model's energy at the end
    (:func:`half_energy`; ``energy``: its arguments after (u, v)). (da, power sum, energy)."""
    u1, v1, a1 = new
    u0, v0, a0 = old
    if rates:
        kernels.light_rates(u1, v1, a1, u0, light, u_p, h_p, h)
    da = kernels.acceleration_change(a1, a0, massive, massive_rot, arm)
    power = np.dot(v0, c * v0) + np.dot(v1, c * v1) if c.size else 0.0
    elements, f_ext, springs, kind, xi, rotary, table, attached, gravity, mass = energy
    return da, power, half_energy(u1, v1, elements, f_ext, springs, kind, xi, rotary, table,
                                  attached, gravity, mass)


@_compiled
def lumped_vertical(u, v, a, X0, mz, bottom, top, m_half, out):  # noqa: PLR0917  (plain floats and arrays: compiled by numba)
    """beam.structure.vertical_state of one state of lumped masses (no attached ones; mz
    (n,) the nodes' vertical masses, m_half their sum) into out[:10]: z, v, a of the bottom
    and the top corner and of the centre of mass, and sum mz vz^2 (twice the half's
    vertical kinetic energy)."""
    n = mz.size
    Z, VZ, AZ, V2 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        Z[i] = X0[i, 1] + u[3 * i + 1]
        VZ[i], AZ[i] = v[3 * i + 1], a[3 * i + 1]
        V2[i] = VZ[i] * VZ[i]
    out[0], out[1], out[2] = Z[bottom], VZ[bottom], AZ[bottom]
    out[3], out[4], out[5] = Z[top], VZ[top], AZ[top]
    out[6] = strided_dot(Z, mz) / m_half
    out[7] = strided_dot(VZ, mz) / m_half
    out[8] = strided_dot(AZ, mz) / m_half
    out[9] = strided_dot(mz, V2)


@_compiled
def energy_parts(u, v, elements, springs, kind, xi, rotary, table, mass, attached,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
                 vertical):
    """(strain of the elements and the tape ends, the springs' elastic energy, kinetic
    energy, height of the centre of mass) at (u, v), J and m (BeamOutputs.energies; the
    height with lumped masses only: ``vertical`` (X0, mz, m_half) of lumped_vertical, or
    nan)."""
    rot = 0.0
    for j in range(rotary[0].size):
        rot += tape_energy(u, rotary, table, j)
    act = 0.0
    for s in range(kind.size):
        act += spring_energy(u, springs, kind, xi, s)
    X0, mz, m_half = vertical
    z_com = math.nan
    if attached[0].size == 0:
        out = np.empty(10)
        lumped_vertical(u, v, v, X0, mz, 0, 0, m_half, out)
        z_com = out[6]
    return (kernels.strain_energy(u, elements[0], elements[1]) + rot, act,
            kinetic_energy(u, v, mass, attached), z_com)


@_compiled
def sample_row(u, v, a, lam, fi, rig, vertical, springs, kind, xi, table, calm, mass,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
               attached):
    """The cycle model's sample of the state (u, v, a) with ground force lam per foot
    (BeamOutputs.sample_values), its values in the order of SAMPLE; the vertical ones
    (z_bottom to ke_vertical but a_com) with lumped masses only (nan with attached ones).

    rig: (idx, cst) with idx = (rb, rt, foot node, bottom, top, the middle element's
    nodes), cst = (theta0, foot offset dx, dz, m_half, copies, gravity, the middle
    element's EI and L); vertical: (X0, mz, m_half) of lumped_vertical; springs, kind, xi:
    F1 and F2 (kind SLACK where one exerts nothing); table: the tape law's (r, mo, k)
    (3, nt); calm: (theta (nm,), shape (nm, ndof)) the calm test's mode shapes, fi the
    inertia forces on which they are projected (hht.inertia_force; size 0: none, inertia
    0). At rest v and a are zeros."""
    idx, cst = rig
    out = np.empty(29)
    rb, rt = idx[0], idx[1]
    th_b, th_t = cst[0] - u[rb], cst[0] + u[rt]
    th = th_t if th_t < th_b else th_b                # min(th_b, th_t): BeamRig.theta
    dof, sign = (rt, 1.0) if th_t <= th_b else (rb, -1.0)      # BeamRig.lead
    out[0], out[1], out[2] = th, sign * v[dof], sign * a[dof]
    foot = idx[2]
    X0 = vertical[0]
    px, pz, vx, vz, _, az = point_motion(u, v, a, foot, X0[foot, 0], X0[foot, 1], cst[1],
                                          cst[2])
    out[3], out[4], out[5] = pz, vz, az
    vert = np.full(10, math.nan)
    if attached[0].size == 0:
        lumped_vertical(u, v, a, X0, vertical[1], idx[3], idx[4], vertical[2], vert)
    out[6:14] = vert[:8]
    # the centre of mass's acceleration by the momentum balance of the half (gravity and the
    # foot's force are its only external forces): exact, where the nodal sum of HHT's
    # accelerations (alpha-shifted balance, a light leaf) scatters by ~0.5 % of g in flight
    # and would blur the liftoff the analysis locates on it
    out[14] = lam / cst[3] - cst[5]
    out[15] = cst[4] * 0.5 * vert[9]
    out[16] = lam
    for s in range(2):
        ln, nx, nz, wax, waz, wbx, wbz = spring_geometry(u, springs, s)
        ends, g = springs
        ia, ib = 3 * ends[s, 0], 3 * ends[s, 1]
        vxa, vza, oa = v[ia], v[ia + 1], v[ia + 2]
        vxb, vzb, ob = v[ib], v[ib + 1], v[ib + 2]
        x = ln - g[s, L0]
        out[17 + 3 * s] = x
        out[18 + 3 * s] = (nx * (vxb - ob * wbz - vxa + oa * waz)      # p' = u' + r' w_perp
                           + nz * (vzb + ob * wbx - vza - oa * wax))
        out[19 + 3 * s] = spring_law_scalar(law_coefficients(g[s, LAW:]), kind[s], x, xi[s],
                                            False)[0]
    out[23] = moment_scalar(table[0], table[1], table[2], th)
    out[24] = -cst[6] * (u[3 * idx[6] + 2] - u[3 * idx[5] + 2]) / cst[7]
    out[25], out[26] = px, vx
    out[27] = 0.0
    if fi.size:                  # the nearer calm shape (the first on a tie) on fi
        best = 0
        for j in range(1, calm[0].size):
            if abs(calm[0][j] - th) < abs(calm[0][best] - th):
                best = j
        out[27] = np.dot(calm[1][best], fi)
    out[28] = cst[4] * kinetic_energy(u, v, mass, attached)
    return out


@_compiled
def dense_sample_row(s, h, y0, y1, inert, foot, scale, att, rig, vertical, springs, kind,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
                     xi, table, calm, mass, attached):
    """sample_row of the dense output at the fraction s of an HHT step of size h (y0, y1:
    its ends' (u, v, a, lam), inert: kernels.dense_state's mask) without building the
    state (BeamOutputs.samples_in): the ground force per foot minus the interpolated
    multiplier ``foot`` times ``scale`` (foot < 0: in flight, 0), the calm test's inertia
    forces (assembly_kernel.inertia, att its attached masses' plan) where there are calm
    shapes. The same calls as stepper.BeamStep's dense output and BeamOutputs.sample_values
    make on the state: the same bits."""
    u, v, a, lam = kernels.dense_state(s, h, y0, y1, inert)
    n = -lam[foot] * scale if foot >= 0 else 0.0
    fi = assembly_kernel.inertia(u, v, a, mass, att) if calm[0].size else np.zeros(0)
    return sample_row(u, v, a, n, fi, rig, vertical, springs, kind, xi, table, calm, mass,
                      attached)


@_compiled
def dense_sample_rows(fractions, h, y0, y1, inert, foot, scale, att, rig, vertical,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
                      springs, kind, xi, table, calm, mass, attached):
    """:func:`dense_sample_row` at each of the step's ``fractions`` (k,): rows (k, 29)."""
    out = np.empty((fractions.size, len(SAMPLE)))
    for k in range(fractions.size):
        out[k] = dense_sample_row(fractions[k], h, y0, y1, inert, foot, scale, att, rig,
                                  vertical, springs, kind, xi, table, calm, mass, attached)
    return out


@_compiled
def event_geometry(u, rig, X0, springs):
    """The geometric event functions' values at u (BeamModel.event_values): the corner
    rotations (theta_b, theta_t), the extensions x = l - l0 of springs 0 and 1 (F1, F2) and
    the foot's height; rig as :func:`sample_row`'s."""
    idx, cst = rig
    foot = idx[2]
    g = springs[1]
    x1 = spring_geometry(u, springs, 0)[0] - g[0, L0]
    x2 = spring_geometry(u, springs, 1)[0] - g[1, L0]
    i = 3 * foot
    z = point_position(u[i], u[i + 1], u[i + 2], X0[foot, 0], X0[foot, 1], cst[1],
                       cst[2])[1]
    return cst[0] - u[idx[0]], cst[0] + u[idx[1]], x1, x2, z


def spring_arrays(springs, x0_list) -> tuple:
    """Two-point springs as the kernels read them: (ends (ns, 2), their data (ns, 14): the
    ends' nodes' reference positions (Xa, Za, Xb, Zb), the arms (da, db), then at L0, COUNT
    and LAW the unstretched length, the member count and the laws' law_row (4))."""
    n = len(springs)
    data = np.zeros((n, LAW + 4))
    for s, sp in enumerate(springs):
        data[s, :4] = tuple(x0_list[sp.a.node]) + tuple(x0_list[sp.b.node])
        data[s, 4:8] = tuple(sp.a.d) + tuple(sp.b.d)
        data[s, L0], data[s, COUNT], data[s, LAW:] = sp.l0, sp.count, sp.coefficients
    return (np.array([(sp.a.node, sp.b.node) for sp in springs], dtype=np.int64).reshape(n, 2),
            data)


class ObservedParts:
    """The parts of a System (``sys``: its springs, tape ends and attached masses) as the
    kernels read them, with the springs' law states (:meth:`laws`). ``key``: the parts'
    lists as they were (System rebuilds these when its lists change)."""

    def __init__(self, sys, key):
        self.key = key
        self.elements = (sys.elements.nodes, sys.elements.consts)
        self.springs = spring_arrays(sys.springs, sys.x0_list)
        self.kind = np.zeros(len(sys.springs), dtype=np.int64)
        self.xi = np.zeros(len(sys.springs))
        rs = sys.rotary
        self.rotary = (np.array([r.dof for r in rs], dtype=np.int64),
                       np.array([(r.sign, r.theta0) for r in rs], dtype=float).reshape(-1, 2))
        table = rs[0].table if rs else ((), (), ())
        if any(tuple(map(tuple, r.table)) != tuple(map(tuple, table)) for r in rs):
            raise BeamError('the rotary springs must share one tape law')
        r, mo, k = (np.array(t, dtype=float) for t in table)
        self.table = np.array([r, mo, k, np.array(cumulative_energies(r, mo))[:r.size]])
        am = sys.attached
        #: (node (na,), (X, Z, dx, dz, m, J) (na, 6)): the point's node, its reference
        #: position and offset, the mass and its rotary inertia
        self.attached = (np.array([a.point.node for a in am], dtype=np.int64),
                         np.array([(*sys.x0_list[a.point.node], *a.point.d, a.m, a.J)
                                   for a in am], dtype=float).reshape(-1, 6))

    def laws(self, springs) -> tuple:
        """(kind, xi) of the springs' laws as they are now (their ``state``)."""
        for s, sp in enumerate(springs):
            self.kind[s], self.xi[s] = sp.state()
        return self.kind, self.xi
