"""``analyze_bag <bag> [--json] [--plots DIR] [--animate DIR]``: offline jump analysis.

No DDS: nothing on this path imports rclpy. The bag is read ONCE (``bag_io.open_bag`` on
``mcap_scan``) and validated on the way (records, indexes, summary statistics and
metadata.yaml agree, the kinematics decoded twice; else one line naming the file and exit
2); the messages of :data:`KEPT_TOPICS` (and /jumper/markers with ``--animate``) stay in
memory for the plots and the animation
(:mod:`jumper_analysis.plots.animation`). The
rows of ``/jumper/kinematics`` rebuild the run's :class:`Trajectory`, with the design from
``/jumper/sim/info`` (model, case, description source/overrides, release and buckling
times), and the SAME analysis core as the live analysis node
(``jumper_analysis.metrics.jump.snap_jump``: the jump, the snap's flight with the highest
centre-of-mass apex) gives the jump results; the paper's liftoff (Table 1's first vanishing
of the foot reaction, ``jump_metrics``) is printed beside them where it differs. The live
``/jumper/jump`` recorded in the bag, when there is one, is printed next to them with the
largest difference.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from jumper_actuation.protocol.info import SimInfo
from jumper_actuation.protocol.sync import DRIVERS
from jumper_analysis.bags import read as bag_io
from jumper_analysis.bags import series
from jumper_analysis.bags.read import BagError
from jumper_analysis.bags.series import MARKERS_TOPIC, PHASE_TOPIC, sample_series
from jumper_description.console import quiet_pipe

JUMP_KEYS = ('liftoff_time_s', 'transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m',
             'jump_height_com_m', 'peak_contact_force_n')


def description_of(info: SimInfo):
    """The Description a run used, from its /jumper/sim/info: ``description`` is the
    source string of ``load_description`` ('<default> + <file> + overrides: k=v, ...').
    A file that does not exist here falls back to the default design (noted)."""
    from jumper_description.design.description import load_description
    src = info.description
    parts = [p.strip() for p in src.split(' + ') if p.strip()]
    files = [p for p in parts if not p.startswith('overrides:')]
    overrides = [kv.strip() for p in parts if p.startswith('overrides:')
                 for kv in p[len('overrides:'):].split(', ') if kv.strip()]
    path = files[-1] if len(files) > 1 else None
    notes = []
    if path and not Path(path).is_file():
        notes.append(f'description file {path} not found here: default design used')
        path = None
    return load_description(path, overrides or None), notes


def run_info(infos: list, live: dict | None) -> SimInfo:
    """The /jumper/sim/info of the analysed snap: the one whose release time is the live
    /jumper/jump's, else the last one with a release time, else the last one (a bag without
    one: the defaults, version 0)."""
    released = [i for i in infos if i.release_time_s is not None]
    if live and isinstance(live.get('release_time_s'), float):
        for i in reversed(released):
            if i.release_time_s == live['release_time_s']:
                return i
    if released:
        return released[-1]
    return infos[-1] if infos else SimInfo(version=0)


def _or(announced: float | None, own: float) -> float:
    return own if announced is None else announced


def trajectory_of(rows, info: SimInfo, desc):
    """The run's Trajectory; masses, gravity and the Eq. 15 factor as the simulator
    announced them in /jumper/sim/info (the description's where it did not)."""
    from jumper_sim_node.models.trajectory import Trajectory
    return Trajectory.from_stream_rows(
        rows, model=info.model, case=info.case,
        total_mass=_or(info.total_mass_kg, desc.masses.total),
        corner_mass=_or(info.corner_mass_kg, desc.masses.lumped),
        gravity=_or(info.gravity_m_s2, desc.environment.gravity),
        eq15_factor=_or(info.eq15_factor, desc.eq15_factor),
        release_time=_or(info.release_time_s, 0.0), buckled_time=info.buckled_time)


JOINTS_TOPIC = '/jumper/joint_states'
SAMPLES_TOPIC = bag_io.SAMPLES_TOPIC
#: What one pass keeps: the analysis' inputs and what the plots and the animation draw.
KEPT_TOPICS = (bag_io.KINEMATICS_TOPIC, bag_io.SIM_INFO_TOPIC, bag_io.JUMP_TOPIC,
               PHASE_TOPIC, JOINTS_TOPIC, SAMPLES_TOPIC,
               *(f'/jumper/{d}/{k}' for d in DRIVERS
                 for k in ('state', 'fraction', 'extension')))


def analyze(path, progress=None, keep_markers: bool = False) -> dict:
    """Validated analysis of one bag, read ONCE: {'bag', 'counts', 'info', 'samples',
    'result', 'live', 'max_abs_diff', 'notes'} (+ '_traj', '_bag'). ``keep_markers``: keep
    /jumper/markers too (the animation of a beam bag draws them). Raises BagError."""
    from jumper_analysis.metrics.jump import G_EQ17, jump_metrics, snap_jump
    from jumper_sim_node.models.trajectory import STREAM_FIELDS
    keep = KEPT_TOPICS + ((MARKERS_TOPIC,) if keep_markers else ())
    bag = bag_io.open_bag(path, keep=keep, progress=progress)
    if bag.counts.get(bag_io.KINEMATICS_TOPIC, 0) == 0:
        raise BagError(f'{bag.path}: no {bag_io.KINEMATICS_TOPIC} messages to analyse')
    live = bag_io.diagnostic_values_of(bag)
    infos, refused = bag_io.sim_infos_of(bag)
    info = run_info(infos, live)
    try:
        desc, notes = description_of(info)
    except Exception as exc:  # noqa: BLE001 (DescriptionError, ...)
        raise BagError(f'{bag.path}: the run description does not load: '
                       f'{" ".join(str(exc).split())}') from None
    notes = refused + notes
    rows = bag_io.rows_of_messages(bag.messages[bag_io.KINEMATICS_TOPIC], STREAM_FIELDS,
                                   bag.file)
    traj = trajectory_of(rows, info, desc)
    g = traj.gravity                             # Eq. 17's g: the run's own
    res = snap_jump(traj, g=g) if g > 0.0 else None
    result = res.as_dict() if res is not None else None
    paper = jump_metrics(traj, g=g if g > 0.0 else G_EQ17)
    paper = paper.as_dict() if paper is not None else None
    if result is None and paper is not None:
        notes.append('gravity 0 in this run: a jump never lands, only the paper\'s liftoff '
                     'is defined' if g <= 0.0 else "the recording ends before the snap's "
                     "landing: the jump is not known yet, the paper's liftoff is shown")
    shown = result if result is not None else paper
    diff = None
    if shown is not None and live:
        d = [abs(shown[k] - live[k]) for k in JUMP_KEYS
             if isinstance(live.get(k), float) and math.isfinite(live[k])]
        diff = max(d) if d else None
    if result is not None and result['warning']:
        notes.append(result['warning'])
    return {'bag': str(bag.path), 'counts': bag.counts, 'info': info.to_dict(),
            'samples': len(traj),
            'result': result, 'paper_liftoff': paper, 'live': live, 'max_abs_diff': diff,
            'notes': notes,
            '_traj': traj, '_bag': bag, '_desc': desc}


# ------------------------------------------------------------------------------- plots

def _t(series_):
    return np.array([t for t, _ in series_], dtype=float) * 1e-9


def plot_window(traj) -> tuple:
    """(start, end) s of the time plots: the run, except that a rest before the release
    longer than a tenth of what follows it is cut to that tenth (a snap recorded after a
    long S1 hold would be a spike at the right edge)."""
    t = np.asarray(traj.t, dtype=float)
    lo, hi = float(t[0]), float(t[-1])
    rel = float(traj.release_time)
    if lo < rel < hi:
        lo = max(lo, rel - 0.1 * (hi - rel))
    return lo, hi


def _feet_figure(bag, plt):
    """The feet's horizontal motion from /jumper/samples (y_foot_m and its rate): they
    slide as the corners rotate, and the feet's friction acts on that motion."""
    pos = sample_series(bag, ('y_foot_m',))
    rate = sample_series(bag, ('y_foot_m',), field='velocity')
    fig, axs = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    if pos:
        t, y = pos['y_foot_m']
        axs[0].plot(t * 1e3, y * 1e3, '.-', ms=2, lw=0.8)
        axs[1].plot(t * 1e3, rate['y_foot_m'][1], '.-', ms=2, lw=0.8)
    else:
        axs[0].text(0.5, 0.5, 'no y_foot_m in /jumper/samples of this bag', ha='center',
                    transform=axs[0].transAxes)
    axs[0].set_ylabel('foot, from the axis (mm)')
    axs[1].set_ylabel('foot velocity (m/s)')
    axs[1].axhline(0.0, color='k', lw=0.5)
    axs[1].set_xlabel('t (ms)')
    axs[0].set_title("The feet's horizontal motion (/jumper/samples y_foot_m)")
    return fig


def write_plots(bag, out_dir, traj, result=None, paper=None) -> list[str]:
    """PNGs of the run (a :class:`bag_io.Bag` read with :data:`KEPT_TOPICS`) next to each
    other in ``out_dir``, all on the run's plot window (the contact force also zoomed on
    the snap; ``result``, ``paper``: the jump's and the paper's liftoff dicts); returns the
    written paths."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lo, hi = plot_window(traj)
    written = []
    for name, fig, scale in (
            ('contact_force.png', _contact_figure(traj, plt, (lo, hi), result, paper), None),
            ('corner_rotations.png', _rotations_figure(bag, plt), 1e3),
            ('actuators.png', _actuators_figure(bag, plt), 1.0),
            ('feet.png', _feet_figure(bag, plt), 1e3),
            ('energy_split.png', _energy_figure(traj, plt), 1e3)):
        for ax in fig.axes if scale else ():
            ax.set_xlim(lo * scale, hi * scale)
        path = out / name
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(str(path))
    return written


def snap_zoom(traj, result: dict | None, paper: dict | None) -> tuple:
    """(start, end) s of the contact force's zoom: from 1 ms before the snap's onset to 2 ms
    after the jump's liftoff (and the paper's first one), 20 ms when there is none."""
    rel = float(traj.release_time)
    ends = [d['liftoff_time_s'] for d in (result, paper) if d is not None]
    return rel - 1e-3, (max(ends) if ends else rel + 18e-3) + 2e-3


def _contact_figure(traj, plt, window, result=None, paper=None):
    """The contact force by both definitions: zoomed on the snap (onset to liftoff, with
    the jump's liftoff and, where it differs, the paper's first vanishing of the force),
    and over the whole run's window below."""
    from jumper_analysis.metrics.jump import contact_force_eq15, contact_force_momentum
    t_ms = np.asarray(traj.t) * 1e3
    fm, fe = contact_force_momentum(traj), contact_force_eq15(traj)
    fig, axs = plt.subplots(2, 1, figsize=(8, 6.5))
    zoom = snap_zoom(traj, result, paper)
    for ax, (lo, hi) in zip(axs, (zoom, window)):
        sel = (t_ms >= lo * 1e3) & (t_ms <= hi * 1e3)
        ax.plot(t_ms[sel], fm[sel], '.-', ms=2, lw=0.8, label='momentum balance, per foot')
        ax.plot(t_ms[sel], fe[sel], lw=0.8, label='Eq. 15 R (with its sign)')
        ax.axhline(0.0, color='k', lw=0.5)
        ax.axvline(traj.release_time * 1e3, color='0.5', ls=':', lw=1, label='snap onset')
        if result is not None:
            ax.axvline(result['liftoff_time_s'] * 1e3, color='C3', lw=1,
                       label='liftoff of the jump')
        if paper is not None and (result is None or paper['liftoff_time_s']
                                  != result['liftoff_time_s']):
            ax.axvline(paper['liftoff_time_s'] * 1e3, color='C2', ls='--', lw=1,
                       label="paper's liftoff (first zero)")
        ax.set_xlim(lo * 1e3, hi * 1e3)
        ax.set_ylabel('contact force (N)')
    axs[0].set_title('Contact force by both definitions: the snap')
    axs[1].set_title('... the whole run')
    axs[1].set_xlabel('t (ms)')
    axs[0].legend(fontsize=7)
    return fig


def _rotations_figure(bag, plt):
    js = bag.decoded(JOINTS_TOPIC)
    fig, ax = plt.subplots(figsize=(7, 4))
    if js:
        names = list(js[0][1].name)
        pos = np.array([np.resize(np.asarray(m.position, dtype=float), len(names))
                        for _, m in js])
        for i, n in enumerate(names):
            if n == 'base_z':             # a height, not a rotation: its own axis (mm)
                ax2 = ax.twinx()
                ax2.plot(_t(js) * 1e3, pos[:, i] * 1e3, 'k--', lw=0.8, label=n)
                ax2.set_ylabel('base_z, foot height (mm)')
                ax2.legend(fontsize=7, loc='lower right')
            else:
                ax.plot(_t(js) * 1e3, np.degrees(pos[:, i]), label=n)
        ax.legend(fontsize=7, loc='upper left')
    else:
        ax.text(0.5, 0.5, 'no /jumper/joint_states in this bag', ha='center',
                transform=ax.transAxes)
    ax.set_xlabel('t (ms)')
    ax.set_ylabel('rotation (deg)')
    ax.set_title('Corner rotations')
    return fig


#: /jumper/samples quantities of each driver's spring: (extension, force)
SPRING_SAMPLES = {'f1': ('x1_m', 'f1_force_n'), 'f2_left': ('x2_m', 'f2_force_n'),
                  'f2_right': ('x2_m', 'f2_force_n')}


def _spring_series(bag, name) -> list | None:
    """[(times, extension m), (times, force N)] of one driver's spring: from /jumper/samples
    (the simulator's whole visualisation grid) where the bag has it, else from
    /jumper/<name>/extension (thinned to extension_rate_hz) or the driver's state (one
    message per heater switch); None without any."""
    keys = SPRING_SAMPLES[name]
    got = sample_series(bag, keys)
    if len(got) == 2:
        return [got[k] for k in keys]
    st = bag.decoded(f'/jumper/{name}/extension') or bag.decoded(f'/jumper/{name}/state')
    if not st:
        return None
    t = _t(st)
    out = []
    for field in ('position', 'effort'):
        arrs = [np.asarray(getattr(m, field), dtype=float) for _, m in st]
        out.append((t, np.array([a[0] if a.size else np.nan for a in arrs])))
    return out


def _actuators_figure(bag, plt):
    fig, axs = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    any_act = False
    for name in DRIVERS:
        spring = _spring_series(bag, name)
        if spring is not None:
            any_act = True
            labels = ('extension (mm)', 'force (N)')
            for ax, (t, vals), label, scale in zip(axs[:2], spring, labels, (1e3, 1.0)):
                ax.plot(t, vals * scale, label=name)
                ax.set_ylabel(label)
        fr = bag.decoded(f'/jumper/{name}/fraction')
        if fr:
            any_act = True
            axs[2].plot(_t(fr), [m.data for _, m in fr], label=name)
    # the fractions the simulator used, on its sim-time grid
    sim_xi = sample_series(bag, ('xi_f1', 'xi_f2'))
    for key, label in (('xi_f1', 'f1 (simulator)'), ('xi_f2', 'f2 (simulator)')):
        if key in sim_xi:
            axs[2].plot(*sim_xi[key], '--', lw=0.9, label=label)
    axs[2].set_ylabel('thermal fraction (hot share)')
    axs[2].set_xlabel('t (s)')
    for ax in axs:
        if ax.lines:
            ax.legend(fontsize=7)
    if not any_act:
        axs[0].text(0.5, 0.5, 'no actuator topics in this bag', ha='center',
                    transform=axs[0].transAxes)
    axs[0].set_title('Actuators: extension, force, fraction')
    return fig


def _energy_figure(traj, plt):
    t_ms = np.asarray(traj.t) * 1e3
    fig, ax = plt.subplots(figsize=(7, 4))
    ke = np.asarray(traj.ke_vertical)
    ke_com = 0.5 * traj.total_mass * np.asarray(traj.v_com) ** 2
    ax.plot(t_ms, ke * 1e3, label='vertical KE, all masses (Eq. 16)')
    ax.plot(t_ms, ke_com * 1e3, label='centre-of-mass KE')
    ax.plot(t_ms, (ke - ke_com) * 1e3, label='internal (vibration) part')
    ax.set_xlabel('t (ms)')
    ax.set_ylabel('energy (mJ)')
    ax.legend()
    ax.set_title('Energy split')
    return fig


# --------------------------------------------------------------------------------- CLI

class Progress:
    """A progress line on stderr while a bag is read, only where someone watches it
    (stderr is a terminal) and the file is large enough to take a few seconds."""

    MIN_BYTES = 50_000_000

    def __init__(self, prog: str, stream=None):
        self.prog, self.stream = prog, stream or sys.stderr
        self.shown = False

    def __call__(self, done: int, total: int):
        if total < self.MIN_BYTES or not self.stream.isatty():
            return
        self.shown = True
        self.stream.write(f'\r{self.prog}: reading {100 * done // total:3d} % '
                          f'({done / 1e6:.0f} / {total / 1e6:.0f} MB)')
        self.stream.flush()

    def done(self):
        if self.shown:
            self.stream.write('\n')
            self.stream.flush()
            self.shown = False


FLIGHT_KEYS = ('landing_time_s', 'flight_time_s', 'com_rise_m', 'precursor_flights',
               'precursor_air_time_s', 'precursor_largest_rise_m')


def _fmt_paper(paper: dict, live: dict | None) -> str:
    head = "the paper's liftoff"
    lines = [f'{head:24s} {"from bag rows":>16s} {"live /jumper/jump":>18s}']
    for k in JUMP_KEYS:
        lv = live.get(k) if live else None
        lvs = f'{float(lv):18.9g}' if isinstance(lv, (int, float)) else f'{"-":>18s}'
        lines.append(f'{k:24s} {paper[k]:16.9g} {lvs}')
    return '\n'.join(lines)


def _fmt(result: dict, live: dict | None, paper: dict | None) -> str:
    lines = [f'{"the jump":24s} {"from bag rows":>16s} {"live /jumper/jump":>18s}']
    for k in JUMP_KEYS + FLIGHT_KEYS:
        lv = live.get(k) if live else None
        lvs = f'{float(lv):18.9g}' if isinstance(lv, (int, float)) else f'{"-":>18s}'
        lines.append(f'{k:24s} {float(result[k]):16.9g} {lvs}')
    if paper is not None and paper['liftoff_time_s'] != result['liftoff_time_s']:
        lines.append("the paper's liftoff (Table 1: the first zero of the foot reaction) "
                     'is not the jump here:')
        lines += [f'{k:24s} {paper[k]:16.9g}' for k in JUMP_KEYS]
    return '\n'.join(lines)


@quiet_pipe
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog='analyze_bag',
        description='Offline jump analysis of a recorded bag (no DDS): validates the bag, '
                    'rebuilds the trajectory from /jumper/kinematics and runs the analysis '
                    'core; prints the results next to the recorded /jumper/jump.')
    ap.add_argument('bag', help='bag directory (or its .mcap file)')
    ap.add_argument('--json', action='store_true', help='print one JSON object')
    ap.add_argument('--plots', metavar='DIR', help='write PNG plots into DIR')
    ap.add_argument('--animate', metavar='DIR',
                    help='write the snap as DIR/snap.gif and the shapes at key instants '
                         'as DIR/shapes.png')
    args = ap.parse_args(argv)
    progress = Progress('analyze_bag')
    try:
        out = analyze(args.bag, progress=progress, keep_markers=bool(args.animate))
        progress.done()
        traj, bag, desc = out.pop('_traj'), out.pop('_bag'), out.pop('_desc')
        if args.plots:
            out['plots'] = write_plots(bag, args.plots, traj, out['result'],
                                       out['paper_liftoff'])
        if args.animate:
            shown = out['result'] or out['paper_liftoff']
            if shown is None:
                raise BagError(f'{bag.path}: no liftoff in this run: no snap to animate')
            from jumper_analysis.plots.animation import write_animation
            out['animation'] = write_animation(
                args.animate, traj, desc, shown['liftoff_time_s'], series.phases_of(bag),
                series.fractions_of(bag),
                series.outlines_of(bag) if traj.model == 'beam' else None)
    except (BagError, OSError) as exc:
        progress.done()
        return bag_io.refused('analyze_bag', exc, args.bag)
    if args.json:
        print(json.dumps(out, indent=2, sort_keys=True, default=str))
    else:
        print(f'bag: {out["bag"]}  ({out["samples"]} samples; model {traj.model}, '
              f'case {traj.case})')
        for n in out['notes']:
            print(f'note: {n}')
        if out['result'] is None and out['paper_liftoff'] is None:
            print('no liftoff in this run')
        elif out['result'] is None:
            print(_fmt_paper(out['paper_liftoff'], out['live']))
        else:
            print(_fmt(out['result'], out['live'], out['paper_liftoff']))
            if out['max_abs_diff'] is not None:
                print(f'largest |bag - live| difference: {out["max_abs_diff"]:.3g}')
        for p in out.get('plots', []) + out.get('animation', []):
            print(f'plot: {p}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
