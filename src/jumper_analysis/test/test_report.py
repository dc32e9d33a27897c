"""report CLI: Table 1 rows, JSON keys, figures, one-line errors with exit 2."""
import json

import pytest

from jumper_analysis import report

KEYS = ('vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m', 'transition_time_s')


@pytest.fixture(scope='module')
def rep_json(tmp_path_factory):
    out = tmp_path_factory.mktemp('report')
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = report.main(['--json', '--no-cycle', '--out', str(out)])
    assert rc == 0
    return json.loads(buf.getvalue()), out


def test_json_rows_and_keys(rep_json):
    rep, _ = rep_json
    rows = {r['row']: r for r in rep['rows']}
    for name in ('perfect transfer', 'analytic model', 'analytic model + gravity (the twin)'):
        for case in ('without', 'with'):
            vals = rows[name]['cases'][case]
            for key in KEYS:
                assert key in vals and key in vals['paper'] and key in vals['rel_diff']
    pt = rows['perfect transfer']['cases']
    assert pt['without']['jump_height_eq17_m'] == pytest.approx(0.556, rel=0.02)
    assert pt['with']['jump_height_eq17_m'] == pytest.approx(0.319, rel=0.02)
    assert pt['without']['transition_time_s'] is None
    an = rows['analytic model']['cases']
    # the paper's analytic model: 6.1 ms / 7.2 ms, 0.254 m / 0.146 m (stated tolerances:
    # 5 % on times, 15 % on heights; the README discusses the differences)
    assert an['without']['transition_time_s'] == pytest.approx(0.0061, rel=0.05)
    assert an['with']['transition_time_s'] == pytest.approx(0.0072, rel=0.05)
    assert an['without']['jump_height_eq17_m'] == pytest.approx(0.254, rel=0.15)
    assert an['with']['jump_height_eq17_m'] == pytest.approx(0.146, rel=0.15)
    # reset actuation makes the jump lower and the snap slower
    assert an['with']['jump_height_eq17_m'] < an['without']['jump_height_eq17_m']
    assert an['with']['transition_time_s'] > an['without']['transition_time_s']
    tw = rows['analytic model + gravity (the twin)']['cases']
    for case in ('without', 'with'):
        # sampled at 20 kHz vs event-located: within 0.1 %
        for k, err in tw[case]['sampled_vs_event'].items():
            assert abs(err) < 1e-3, (case, k, err)
        assert tw[case]['jump_height_com_m'] < tw[case]['jump_height_eq17_m']
    assert rep['reset']['consistent']['possible']
    assert rep['reset']['consistent']['min_margin_n'] > 0
    assert rep['one_tape_bent']['passes']


def test_beam_rows_in_the_report(rep_json):
    """The beam model's Table 1 rows reach the report through its hook (a format mismatch
    there once turned them into a 'beam rows failed' note)."""
    rep, _ = rep_json
    assert not [n for n in rep['notes'] if n.startswith('beam')], rep['notes']
    rows = {r['row']: r for r in rep['rows']}
    for name in ('simplified FEA', 'distributed mass'):
        for case in ('without', 'with'):
            vals = rows[name]['cases'][case]
            for key in KEYS:
                assert vals[key] is not None and key in vals['paper']
    # the simplified FEA transition times: within 3 % of the paper's 6.4 and 7.4 ms
    sf = rows['simplified FEA']['cases']
    assert sf['without']['transition_time_s'] == pytest.approx(0.0064, rel=0.03)
    assert sf['with']['transition_time_s'] == pytest.approx(0.0074, rel=0.03)
    assert sf['without']['rel_diff']['transition_time_s'] == pytest.approx(
        sf['without']['transition_time_s'] / 0.0064 - 1.0)


def test_figures_written(rep_json):
    rep, _out = rep_json
    names = {p.split('/')[-1] for p in rep['figures']}
    assert {'fig1a_moment_rotation.png', 'fig5a_contact_force.png', 'fig8_reset.png',
            'beam_fig5b_contact_force.png', 'beam_fig6_liftoff_shapes.png'} <= names
    for p in rep['figures']:
        with open(p, 'rb') as fh:
            assert fh.read(8) == b'\x89PNG\r\n\x1a\n'


def test_text_table(capsys, tmp_path):
    assert report.main(['--no-plots', '--out', str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert 'perfect transfer' in text and 'reset (consistent' in text


@pytest.mark.parametrize('argv, needle', [
    (['--set', 'corner.alpha_deg=120'], 'corner.alpha_deg'),
    (['--description', '/nonexistent/x.yaml'], 'cannot read'),
    (['--set', 'leaf_spring.bending_stiffness_Nmm2=3000'], 'no S2'),
    (['--sample-rate', '-5'], 'sample-rate'),
    # NiTi cold force so strong that the snap never starts: no liftoff
    (['--set', 'actuators.cold_plateau_N=400'], 'with reset actuation'),
])
def test_errors_exit_2_with_one_line(capsys, tmp_path, argv, needle):
    assert report.main(argv + ['--no-plots', '--out', str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and 'Traceback' not in err


def test_full_cycle_plot_from_a_trajectory(tmp_path):
    from jumper_analysis import plots
    from jumper_description.description import load_description
    from jumper_sim_node import prb_snap
    traj = prb_snap.simulate_snap(load_description(), 'with', gravity=9.81,
                                  sample_rate_hz=5000.0).trajectory
    path = plots.full_cycle(tmp_path / 'cycle.png', traj)
    assert open(path, 'rb').read(4) == b'\x89PNG'
