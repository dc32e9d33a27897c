"""``describe [FILE] [--set key=value ...]``: print the design with derived quantities.

Bad input prints one line on stderr naming the key and exits 2; a closed pipe
(``describe | head -3``) ends quietly with exit 0.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

from jumper_description.console import quiet_pipe
from jumper_description.design.description import Description, DescriptionError, load_description


def summary_rows(d: Description) -> list[tuple[str, str, str]]:
    """(quantity, value, unit) rows of the description and its derived quantities."""
    deg = math.degrees
    theta1 = 0.0
    return [
        ('name', d.name, ''),
        ('E (steel)', f'{d.material.youngs_modulus / 1e9:.1f}', 'GPa'),
        ('density', f'{d.material.density:.0f}', 'kg/m^3'),
        ('leaf length a', f'{d.leaf.length * 1e3:.2f}', 'mm'),
        ('leaf thickness x depth', f'{d.leaf.thickness * 1e3:.3f} x {d.leaf.depth * 1e3:.2f}',
         'mm'),
        ('EI printed', f'{d.leaf.bending_stiffness_printed * 1e6:.0f}', 'N mm^2'),
        ('EI derived (E d t^3/12)', f'{d.leaf.bending_stiffness_derived * 1e6:.0f}', 'N mm^2'),
        ('EI difference derived vs printed',
         f'{100 * d.leaf.bending_stiffness_difference:+.2f}', '%'),
        ('EI in use', f'{d.leaf.bending_stiffness * 1e6:.0f} ({d.leaf.bending_stiffness_source})',
         'N mm^2'),
        ('tape length b', f'{d.tape.length * 1e3:.2f}', 'mm'),
        ('corner angle alpha', f'{deg(d.corner.alpha):.3f}', 'deg'),
        ('F2 offset L1 / foot L2', f'{d.corner.l1 * 1e3:.2f} / {d.corner.l2 * 1e3:.2f}', 'mm'),
        ('straight-leaf angle 90 - alpha', f'{deg(d.straight_leaf_angle):.3f}', 'deg'),
        ('leaf turning angle at theta = 0', f'{deg(d.leaf_turning_angle(theta1)):.3f}', 'deg'),
        ('chord at theta = 0 (tapes straight)', f'{d.chord(theta1) * 1e3:.3f}', 'mm'),
        ('chord at snap start', f'{d.chord(d.snap.start_angle) * 1e3:.3f}', 'mm'),
        ('total mass', f'{d.masses.total * 1e3:.2f}', 'g'),
        ('lumped corner mass m (total/4)', f'{d.masses.lumped * 1e3:.3f}', 'g'),
        ('corner piece (detailed model)', f'{d.masses.corner_piece * 1e3:.3f}', 'g'),
        ('leaf mass each (rho a t d)', f'{d.masses.leaf_each * 1e3:.3f}', 'g'),
        ('tape mass each (remainder)', f'{d.masses.tape_each * 1e3:.3f}', 'g'),
        ('tape M_lock / M*', f'{d.tape_law.lock_moment * 1e3:.1f} / '
                             f'{d.tape_law.post_buckled_moment * 1e3:.1f}', 'N mm'),
        ('tape peak rotation', f'{deg(d.tape_law.lock_rotation):.3f}', 'deg'),
        ('tape regains stiffness at', f'{deg(d.tape_law.regain_stiffness_rotation):.3f}', 'deg'),
        ('NiTi L0 / stroke', f'{d.actuation.niti.unstretched_length * 1e3:.1f} / '
                             f'{d.actuation.niti.free_stroke * 1e3:.1f}', 'mm'),
        ('NiTi hot stiffness (Eq. 1)', f'{d.actuation.niti.hot_stiffness / 1e3:.4f}', 'N/mm'),
        ('NiTi cold law (Eq. 2)',
         f'{d.actuation.niti.cold_plateau:.3f}(1-exp(-{d.actuation.niti.cold_decay / 1e3:.4f}x))'
         f' + {d.actuation.niti.cold_stiffness / 1e3:.4f}x', 'N, x in mm'),
        ('F2 springs per half model', f'{d.actuation.f2_springs_per_half}', ''),
        ('F1 share per half model', f'{d.actuation.f1_share_per_half:g}', ''),
        ('heating / cooling time constant (assumed)',
         f'{d.actuation.niti.heating_time_constant:g} / '
         f'{d.actuation.niti.cooling_time_constant:g}', 's'),
        ('snap start angle', f'{deg(d.snap.start_angle):.3f}', 'deg'),
        ('HHT alpha / leaf elements', f'{d.beam.hht_alpha:g} / {d.beam.leaf_elements}', ''),
        ('gravity', f'{d.environment.gravity:g}', 'm/s^2'),
        ('structural damping ratio (assumed)', f'{d.full_cycle.structural_damping_ratio:g}', ''),
        ('touchdown restitution (assumed)', f'{d.full_cycle.touchdown_restitution:g}', ''),
    ]


def format_table(rows) -> str:
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    return '\n'.join(f'{q:<{w0}}  {v:<{w1}}  {u}'.rstrip() for q, v, u in rows)


@quiet_pipe
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog='describe',
        description='Print the jumper design description with derived quantities.')
    parser.add_argument('file', nargs='?', help='partial or full description YAML applied on '
                                               'top of the default santer2010.yaml')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='KEY=VALUE', help='override one value, e.g. corner.alpha_deg=50')
    parser.add_argument('--json', action='store_true', help='print the merged YAML as JSON')
    args = parser.parse_args(argv)
    try:
        d = load_description(args.file, args.overrides)
    except DescriptionError as exc:
        print(f'describe: error: {exc}', file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(d.as_dict(), indent=2, sort_keys=True))
    else:
        print(f'description: {d.source}')
        print(format_table(summary_rows(d)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
