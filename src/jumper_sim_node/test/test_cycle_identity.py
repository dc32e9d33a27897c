"""run_full_cycle against figures stored before the restructuring of issue 22 (data/
cycle_identity.json, written by the code of commit c18f004): both models, both cases, the
default design and an altered one (alpha 57 deg, fast actuators); the PRB's whole cycle,
the beam's to its landing (its bouts after it are ill-conditioned: docs/models.md).

The stored digest of every history array held bit for bit across the move (measured on the
development machine): ``sha256`` is hashlib.sha256 over the history's arrays in sorted key
order, each array's raw bytes (``np.asarray(h[k]).tobytes()``), the object array 'phase'
left out (the phase sequence is compared as ``phases``). The kept test compares the figures
(sample count, phase times, the jump, the ledger residual, sums of the main series) to 1e-9
relative, not the digest: another CPU may vectorise a reduction differently in the last
bit. A behaviour change of the models
shows here; a deliberate one regenerates the file (and says so in its commit)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.cycle.runner import run_full_cycle

DATA = json.loads((Path(__file__).parent / 'data' / 'cycle_identity.json').read_text())
REL = 1e-9


def _close(a, b) -> bool:
    return math.isclose(a, b, rel_tol=REL, abs_tol=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize('key', sorted(DATA['runs']))
def test_run_full_cycle_equals_the_figures_stored_before_the_move(key, prb_default_cycle):
    model, design, case = key.split('/')
    ref = DATA['runs'][key]
    if (model, design) == ('prb', 'default'):      # this very call, shared with two modules
        r = prb_default_cycle(case)
    else:
        d = load_description(overrides=DATA['altered'] if design == 'altered' else None)
        r = run_full_cycle(d, model=model, case=case,
                           stop_at_phase='LANDED' if model == 'beam' else None)
    h = r.history
    assert len(h['t']) == ref['samples']
    assert [p for p, _ in r.phases] == [p for p, _ in ref['phases']]
    for (_, t), (_, t_ref) in zip(r.phases, ref['phases']):
        assert _close(t, t_ref), (t, t_ref)
    for k, v in ref['jump'].items():
        assert _close(float(r.jump[k]), float(v)), (k, r.jump[k], v)
    assert abs(r.ledger['residual'] - ref['residual']) <= 1e-12
    for k, v in ref['sums'].items():
        assert _close(float(np.sum(h[k])), v), k
    assert r.completed == ref['completed']
