"""The /jumper/jump KeyValues of the analysis node: every key once, floats round-trip."""
from __future__ import annotations

from jumper_analysis.metrics.jump import JumpResult
from jumper_analysis.nodes.analysis_node import result_values


def test_every_key_once_and_the_extra_case_wins():
    r = JumpResult(liftoff_time_s=0.4302, transition_time_s=0.0079180478, vertical_ke_j=0.1386,
                   jump_height_eq17_m=0.2018, jump_height_com_m=0.194,
                   peak_contact_force_n=12.9, model='prb', case='unknown')
    pairs = result_values(r, {'case': 'with', 'release_time_s': 0.4223, 'snap': 1})
    keys = [k for k, _ in pairs]
    assert len(keys) == len(set(keys))
    values = dict(pairs)
    assert values['case'] == 'with' and values['snap'] == '1'
    assert float(values['transition_time_s']) == r.transition_time_s
    assert keys[:7] == ['liftoff_time_s', 'transition_time_s', 'vertical_ke_j',
                        'jump_height_eq17_m', 'jump_height_com_m', 'peak_contact_force_n',
                        'model']
