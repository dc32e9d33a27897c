"""report --cycle: the opt-in rows of the cycle engine reach the report (the twin rows' main
flights, the beam's twin row, the full-cycle figure) and leave the 'skipped' note out; the
cache gives the same bytes as the computation.

The beam's paper-mode snap to its landing takes about 25 s; its row is the beam model's
(beam_report.twin_row) and is replaced here by a stand-in of the same format, so that this
test checks the report's wiring in a second: the PRB main flights are the real ones."""
from __future__ import annotations

import json

import pytest

from jumper_analysis.design import beam_report, report


@pytest.fixture
def quick_beam_twin(monkeypatch):
    calls = []

    def twin_row(desc, sample_rate_hz=None):
        calls.append(sample_rate_hz)
        vals = {'vertical_ke_j': 0.2, 'jump_height_eq17_m': 0.29, 'jump_height_com_m': 0.23,
                'transition_time_s': 0.0065}
        return {'row': beam_report.TWIN_ROW, 'source': 'stand-in',
                'cases': {c: dict(vals) for c in report.CASES}}
    monkeypatch.setattr(beam_report, 'twin_row', twin_row)
    return calls


def test_cycle_adds_the_cycle_engines_rows(capsys, tmp_path, quick_beam_twin, monkeypatch):
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path / 'cache'))   # the stand-in's own
    argv = ['--json', '--cycle', '--no-plots', '--out', str(tmp_path)]
    assert report.main(argv) == 0
    first = capsys.readouterr().out
    rep = json.loads(first)
    rows = {r['row']: r for r in rep['rows']}
    assert quick_beam_twin == [report.DEFAULT_SAMPLE_RATE_HZ]
    assert beam_report.TWIN_ROW in rows
    twin = rows['analytic model + gravity (the twin)']['cases']
    assert all(twin[c]['main_flight']['precursor_flights'] == 0 for c in report.CASES)
    skipped = [n for n in rep['notes'] if n.startswith('skipped:')]
    assert len(skipped) == 1 and '--losses' in skipped[0]
    # read back from the cache: the same bytes, nothing computed
    assert report.main(argv) == 0
    assert capsys.readouterr().out == first
    assert len(quick_beam_twin) == 1
