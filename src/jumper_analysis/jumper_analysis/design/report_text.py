"""The report as text: Table 1's rows beside the paper's (relative differences for the
paper's design only), the reset margins, the equilibria, the one-tape-bent check, the upper
bound's countings, the calibrations, the figures and the notes."""
from __future__ import annotations


def _fmt(v, scale=1.0, digits=4):
    return '-' if v is None else f'{v * scale:.{digits}g}'


def _pct(v):
    return '' if v is None else f'({100 * v:+.1f}%)'


def _main_flight_line(v: dict) -> str | None:
    """The main flight beside a Table 1 row, when it is not the paper's first liftoff."""
    mf = v.get('main_flight')
    if not mf or not mf['differs']:
        return None
    return (f'{"":<41} {"":<8}   main flight (the jump): KE {_fmt(mf["vertical_ke_j"])} J, '
            f's Eq.17 {_fmt(mf["jump_height_eq17_m"])} m, COM rise '
            f'{_fmt(mf["com_rise_m"])} m, t {_fmt(mf["transition_time_s"], 1e3)} ms, after '
            f'{mf["precursor_flights"]} precursor flight(s)')


def format_report(rep: dict, cases: tuple, keys: tuple) -> str:
    """The text of a report (``build_report``'s dict); ``cases``, ``keys``: the order of the
    cases and the quantities of a row."""
    if rep['paper_design']:
        lines = ['design: the paper\'s (santer2010.yaml)', '',
                 'Table 1 (model vs paper, relative difference):', '']
    else:
        lines = [f'design: {rep["description"]}',
                 f'  differs from the paper\'s in: {", ".join(rep["overrides"]) or "-"}', '',
                 'Table 1 rows for this design (the paper\'s figures are for its own '
                 'design: no comparison):', '']
    head = f'{"row":<41} {"case":<8} {"KE (J)":>18} {"s Eq.17 (m)":>18} {"s com (m)":>10} ' \
           f'{"t (ms)":>16}'
    lines += [head, '-' * len(head)]
    for row in rep['rows']:
        for case in cases:
            v = row['cases'].get(case)
            if v is None:
                continue
            rd = v.get('rel_diff') or {}
            cells = [_fmt(v[k], 1e3 if k == 'transition_time_s' else 1.0) + ' '
                     + _pct(rd.get(k)) for k in keys]
            lines.append(f'{row["row"]:<41} {case:<8} {cells[0]:>18} {cells[1]:>18} '
                         f'{_fmt(v["jump_height_com_m"]):>10} {cells[3]:>16}')
            extra = _main_flight_line(v)
            if extra:
                lines.append(extra)
    lines.append('')
    for reading, r in rep['reset'].items():
        lines.append(f'reset ({reading}: {r["f2_springs_per_half"]:g} F2 per half, F1 share '
                     f'{r["f1_share_per_half"]:g}): min margin {r["min_margin_n"]:.3f} N at '
                     f'{r["theta_min_margin_deg"]:.3f} deg, max required '
                     f'{r["max_required_n"]:.3f} N -> '
                     f'{"possible" if r["possible"] else "NOT possible"}')
    eq = rep['equilibria']
    lines.append(f'equilibria: S1 {eq["S1"]["theta_deg"]:.3f} deg, U {eq["U"]["theta_deg"]:.3f} '
                 f'deg, S2 {eq["S2"]["theta_deg"]:.3f} deg')
    ob = rep['one_tape_bent']
    lines.append(f'one tape bent (Sec. 2.2): leaf moment on the straight tape '
                 f'{ob["moment_on_straight_nmm"]:.1f} N mm vs M_lock {ob["lock_moment_nmm"]:.0f}'
                 f' N mm -> {"no stable one-bent state" if ob["passes"] else "FAILS"}')
    for c in rep['upper_bound_countings']:
        lines.append(f'upper bound "with", counting {c["counting"]:<10}: {c["s_en_m"]:.3f} m '
                     f'({100 * c["rel_diff"]:+.1f}% vs 0.319 m)')
    for c in rep['calibration']:
        if c['value'] is None:
            lines.append(f'calibration ({c["model"]} model), {c["loss"]} alone: '
                         f'{c["plausibility"]}')
            continue
        lines.append(f'calibration ({c["model"]} model), {c["loss"]} alone: '
                     f'{c["key"]} = {c["value"]:.4g} '
                     f'{c["unit"]} fits {c["fitted_case"]} {c["fitted_height_m"]:.3f} m; '
                     f'predicts {c["predicted_case"]} {c["predicted_height_m"]:.3f} m '
                     f'({1e3 * c["predicted_error_m"]:+.1f} mm, '
                     f'{100 * c["predicted_rel_error"]:+.1f}% vs 0.145 m); '
                     f'{c["plausibility"]}')
    for f in rep['figures']:
        lines.append(f'figure: {f}')
    for n in rep['notes']:
        lines.append(f'note: {n}')
    return '\n'.join(lines)
