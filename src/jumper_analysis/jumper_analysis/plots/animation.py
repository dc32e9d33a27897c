"""The snap drawn from a bag: an animated GIF and a figure of the shapes at key instants.

No viewer needed (matplotlib, Agg; the GIF through Pillow). The shape comes from what the
bag holds: the pseudo-rigid configuration (corner rotation theta, foot height z) is
recovered from every /jumper/kinematics row, because the rows are the model's own
kinematics (``prb_kinematics``): z_top - z_bottom = c(theta), the leaf chord (two roots,
one each side of the straight leaf; the one that continues the motion is taken, and in
contact z = 0 makes z_bottom = L2 sin(theta) decisive), then z = z_bottom - L2 sin(theta).
/jumper/joint_states, where the bag has them, carry the same theta and base_z at their
stamps (tested). The lines are the simulator's /jumper/markers
(``jumper_sim_node.models.outline.structure_lines``): tapes, feet, circular leaves, F1 and the
two F2 springs, the springs coloured by their thermal fraction (teal cold, red hot) from
/jumper/samples (the simulator's own, at its sample stamps; else /jumper/<driver>/fraction).
For a beam model the drawing is the beam's own deformed outline, the recorded
/jumper/markers frames (``markers.beam_lines``, stamped in sim time, every 0.25 ms of the
snap): the frame at or before each time; without markers in the bag, its pseudo-rigid
equivalent (the same corner heights).

Phase on each frame: /jumper/phase as recorded, except that the snap's own transitions
(SNAPPING at the release, AIRBORNE at the located liftoff, LANDED at the first touchdown)
come from the rows, exact in sim time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jumper_actuation.protocol.phases import SNAP_PHASES
from jumper_sim_node.models.outline import heat_colour, structure_lines
from jumper_sim_node.models.prb import kinematics as prb_kinematics

SNAP_FRAMES = 40          # frames from the release to the liftoff (>= 20 asked)
LEAD_FRAMES = 4           # at rest before the release
FLIGHT_FRAMES = 30        # after the liftoff, up to the apex (or the end of the bag)
FRAME_MS = 90             # GIF frame duration (wall)
DERIVED = SNAP_PHASES     # the snap's own transitions: from the rows, exact in sim time


# ----------------------------------------------------------------------- configuration

def configuration(traj, g: prb_kinematics.Geometry, i0=0, i1=None):
    """theta (rad) and z (m) for rows i0:i1 of a Trajectory (see the module doc)."""
    i1 = len(traj) if i1 is None else i1
    zb = np.asarray(traj.z_bottom[i0:i1], dtype=float)
    zt = np.asarray(traj.z_top[i0:i1], dtype=float)
    contact = np.asarray(traj.contact[i0:i1], dtype=bool)
    t = np.asarray(traj.t[i0:i1], dtype=float)
    # a sinc(u) = chord, u = |phi| / 2 in [0, pi): sinc is decreasing there
    u_grid = np.linspace(0.0, math.pi - 1e-6, 20001)
    sinc = np.sinc(u_grid / math.pi)
    u = np.interp(-np.clip((zt - zb) / g.a, 0.0, 1.0), -sinc, u_grid)
    base = 0.5 * math.pi - g.alpha                 # theta of the straight leaf
    lo, hi = base - u, base + u                    # phi = +2u (bent) or -2u (bent back)
    theta = np.empty_like(zb)
    for k in range(len(zb)):
        if contact[k] or k < 2:
            guess = math.asin(min(1.0, max(-1.0, zb[k] / g.l2)))
        else:
            dt0, dt1 = t[k - 1] - t[k - 2], t[k] - t[k - 1]
            slope = (theta[k - 1] - theta[k - 2]) / dt0 if dt0 > 0 else 0.0
            guess = theta[k - 1] + slope * dt1
        theta[k] = lo[k] if abs(lo[k] - guess) <= abs(hi[k] - guess) else hi[k]
    for _ in range(3):          # Newton on the exact chord (the table is good to ~1e-7)
        kin = prb_kinematics.kinematics(g, theta)
        ok = np.abs(kin.c_d) > 1e-3 * g.a
        theta = np.where(ok, theta - (kin.c - (zt - zb)) / np.where(ok, kin.c_d, 1.0),
                         theta)
    z = zb - g.l2 * np.sin(theta)
    return theta, z


def structure_parts(g: prb_kinematics.Geometry, theta: float, z: float):
    """The simulator's marker lines (``markers.structure_lines``) at (theta, z) as
    [(part, [(y, z), ...])], part in 'tape', 'leaf', 'feet', 'f1' (the actuator on the
    axis, between the tape midpoints) and 'f2' (the two beside the leaves)."""
    return [(part, pts) for part, pts, _rgb, _width in structure_lines(g, theta, z)]


# ---------------------------------------------------------------------------- timeline

@dataclass(frozen=True)
class Timeline:
    """Key instants of the snap (s, on the bag's time axis; None where not covered)."""
    start: float
    end: float
    onset: float
    liftoff: float
    touchdown: float | None
    apex: float | None
    s2: float | None
    events: tuple            # ((t, phase), ...) sorted

    def phase_at(self, t: float) -> str:
        name = '-'
        for te, p in self.events:
            if te <= t + 1e-12:
                name = p
            else:
                break
        return name

    def key_instants(self) -> list:
        """[(label, t)] of S1, onset, mid-snap, liftoff, apex, S2 that the bag covers."""
        out = []
        if self.onset > self.start:          # the rest before the snap (first S1 seen)
            s1 = [te for te, p in self.events if p == 'S1' and self.start <= te < self.onset]
            out.append(('S1', s1[0] if s1 else self.start))
        out += [('onset', self.onset), ('mid-snap', 0.5 * (self.onset + self.liftoff)),
                ('liftoff', self.liftoff)]
        if self.apex is not None:
            out.append(('apex', self.apex))
        if self.s2 is not None:
            out.append(('S2', self.s2))
        return out


def timeline(traj, liftoff: float, phases) -> Timeline:
    """From the rows, the located liftoff and the recorded /jumper/phase [(t s, name)]."""
    t = np.asarray(traj.t, dtype=float)
    contact = np.asarray(traj.contact, dtype=bool)
    onset = float(traj.release_time)
    after = np.nonzero((t > liftoff) & contact)[0]
    touchdown = float(t[after[0]]) if after.size else None
    flight = (t >= liftoff) & (t <= (touchdown if touchdown is not None else t[-1]))
    vc = np.asarray(traj.v_com, dtype=float)
    down = np.nonzero(flight & (vc <= 0.0))[0]
    apex = float(t[down[0]]) if down.size else None
    derived = [(onset, 'SNAPPING'), (liftoff, 'AIRBORNE')]
    if touchdown is not None:
        derived.append((touchdown, 'LANDED'))
    events = [(float(te), p) for te, p in phases if p not in DERIVED] + derived
    events.sort(key=lambda e: e[0])
    s2 = next((te for te, p in events if p == 'S2' and te > liftoff), None)
    return Timeline(float(t[0]), float(t[-1]), onset, float(liftoff), touchdown, apex,
                    s2, tuple(events))


def frame_times(tl: Timeline) -> np.ndarray:
    """Frame instants: a few at rest, SNAP_FRAMES + 1 from onset to liftoff, then the
    flight to the apex (or to the end of the bag / the touchdown)."""
    snap = np.linspace(tl.onset, tl.liftoff, SNAP_FRAMES + 1)
    lead = tl.onset - (tl.liftoff - tl.onset) / SNAP_FRAMES * np.arange(LEAD_FRAMES, 0, -1)
    stop = tl.apex if tl.apex is not None else (tl.touchdown or tl.end)
    flight = np.linspace(tl.liftoff, stop, FLIGHT_FRAMES + 1)[1:]
    times = np.concatenate([lead[lead >= tl.start], snap, flight])
    return times[(times >= tl.start) & (times <= tl.end)]


# ---------------------------------------------------------------------------- drawing

COLOURS = {'tape': (0.15, 0.15, 0.45), 'leaf': (0.9, 0.5, 0.1), 'feet': (0.3, 0.3, 0.3)}
WIDTHS = {'tape': 1.6, 'leaf': 2.2, 'feet': 3.0, 'f1': 1.4, 'f2': 1.4}


class Drawer:
    """The structure of one run drawn into matplotlib axes: :meth:`setup` creates the
    artists once, :meth:`update` moves them to the recorded row of a time. ``outlines``
    (``jumper_analysis.bags.series.outlines_of``): the model's own recorded shapes, drawn
    instead of the pseudo-rigid lines of theta."""

    def __init__(self, traj, g, tl: Timeline, fractions: dict, outlines=None):
        self.traj, self.g, self.tl, self.fr = traj, g, tl, fractions
        self.t = np.asarray(traj.t, dtype=float)
        self.theta, self.z = configuration(traj, g)
        self.outlines = outlines
        self.outline_t = (np.array([t for t, _ in outlines]) if outlines else None)

    def row(self, t: float) -> int:
        """The recorded row at or just before t (no interpolation: what the bag holds)."""
        return max(0, int(np.searchsorted(self.t, t + 1e-12, side='right')) - 1)

    def xi(self, driver: str, t: float) -> float:
        ts, xs = self.fr.get(driver, ((), ()))
        if len(ts) == 0:
            return float('nan')
        return float(xs[max(0, int(np.searchsorted(ts, t, side='right')) - 1)])

    def limits(self, times):
        top = max(self.z[self.row(t)] for t in times) + self.g.l2 + self.g.a + 0.01
        half = 0.5 * self.g.b + self.g.l2 + 0.01
        return (-half * 1e3, half * 1e3), (-10.0, max(top, 0.08) * 1e3)

    def parts_at(self, t: float, i: int) -> list:
        """[(part, (n, 2) points, NaN rows between segments)] at time t (row i)."""
        if self.outlines:
            k = max(0, int(np.searchsorted(self.outline_t, t + 1e-12, side='right')) - 1)
            return self.outlines[k][1]
        return [(part, np.asarray(pts)) for part, pts in
                structure_parts(self.g, float(self.theta[i]), float(self.z[i]))]

    def setup(self, ax, lims):
        ax.axhline(0.0, color='k', lw=1.0)
        parts = (self.outlines[0][1] if self.outlines else structure_parts(self.g, 0.1, 0.0))
        lines = [ax.plot([], [], color=COLOURS.get(p, 'k'), lw=WIDTHS[p],
                         solid_capstyle='round')[0] for p, _ in parts]
        com = ax.plot([], [], 'k+', ms=8)[0]
        ax.set_xlim(*lims[0])
        ax.set_ylim(*lims[1])
        ax.set_aspect('equal')
        ax.tick_params(labelsize=7)
        text = ax.text(0.03, 0.97, '', transform=ax.transAxes, va='top', fontsize=8)
        return lines, com, text

    def update(self, artists, t: float, title=None) -> int:
        lines, com, text = artists
        i = self.row(t)
        heat = {'f1': heat_colour(self.xi('f1', t)),
                'f2': heat_colour(float(np.nanmean([self.xi('f2_left', t),
                                                    self.xi('f2_right', t)])))}
        for line, (part, pts) in zip(lines, self.parts_at(t, i), strict=True):
            arr = np.asarray(pts) * 1e3
            line.set_data(arr[:, 0], arr[:, 1])
            if part in heat:
                line.set_color(heat[part])
        com.set_data([0.0], [float(self.traj.z_com[i]) * 1e3])
        text.set_text(title or f't = {self.t[i] * 1e3:.2f} ms   {self.tl.phase_at(t)}')
        return i


def write_animation(out_dir, traj, desc, liftoff: float, phases, fractions: dict,
                    outlines=None) -> list[str]:
    """``snap.gif`` (the snap, sim time and phase on every frame) and ``shapes.png``
    (the shapes at the key instants the run covers) in ``out_dir``; the paths. What the
    recording holds besides the rows (``jumper_analysis.bags.series``): ``phases`` [(t s,
    phase)] as recorded, ``fractions`` {driver: (times s, fractions)}, and for a beam run
    its ``outlines`` [(t s, parts)] (None: the pseudo-rigid lines of theta)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from PIL import Image
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    g = prb_kinematics.Geometry.from_description(desc)
    tl = timeline(traj, liftoff, phases)
    dr = Drawer(traj, g, tl, fractions, outlines or None)
    label = f'{traj.model}, case {traj.case}'
    times = frame_times(tl)
    fig, ax = plt.subplots(figsize=(4.4, 4.4), dpi=80)
    artists = dr.setup(ax, dr.limits(times))
    ax.set_xlabel(f'y (mm)  [{label}; F1/F2 teal cold, red hot]', fontsize=7)
    ax.set_ylabel('height (mm)', fontsize=8)
    fig.tight_layout()
    fig.canvas.draw()                       # the static parts once, then blit the moving
    background = fig.canvas.copy_from_bbox(fig.bbox)
    moving = [*artists[0], artists[1], artists[2]]
    frames = []
    for t in times:
        fig.canvas.restore_region(background)
        dr.update(artists, t)
        for a in moving:
            ax.draw_artist(a)
        frames.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3])
                      .quantize(colors=64))
    plt.close(fig)
    gif = out / 'snap.gif'
    frames[0].save(gif, save_all=True, append_images=frames[1:], duration=FRAME_MS, loop=0)
    keys = tl.key_instants()
    fig, axs = plt.subplots(1, len(keys), figsize=(2.6 * len(keys), 3.4), squeeze=False)
    lims = dr.limits([t for _, t in keys])
    for ax, (name, t) in zip(axs[0], keys, strict=True):
        i = dr.row(t)
        dr.update(dr.setup(ax, lims), t,
                  title=f'{name}\nt = {dr.t[i] * 1e3:.2f} ms\n{tl.phase_at(t)}')
    axs[0][0].set_ylabel('height (mm)')
    fig.suptitle(f'Shapes at key instants ({label}); F1/F2 teal cold, red hot',
                 fontsize=9)
    fig.tight_layout()
    png = out / 'shapes.png'
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return [str(gif), str(png)]
