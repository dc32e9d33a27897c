"""docs/description.md's table of the design batch's derived checks against the batch: each
row's override gives the default design that reason in the sweep batch (the 'with' case),
and a design of the table refused by feasibility has the same reason there."""
from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from jumper_analysis.design import sweep
from jumper_analysis.design.feasibility import reason_of
from jumper_description.design.description import load_description

DOC = Path(__file__).resolve().parents[3] / 'docs' / 'description.md'


def rows() -> list[list[str]]:
    text = DOC.read_text().split('## The derived checks of every design batch\n', 1)[1]
    text = text.split('\n## ', 1)[0]
    cells = [[c.strip() for c in line.strip().strip('|').split('|')]
             for line in text.splitlines() if line.startswith('|')]
    return cells[2:]


ROWS = rows()


def test_the_table_names_every_check_of_the_batch():
    starts = [re.findall(r'`([^`]*)`', r[1])[0] for r in ROWS]
    assert starts == ['no S1 (tape and leaf curves do not cross before the lock)',
                      'no S2 (leaf moment below M* where the tape regains stiffness)',
                      'not bistable with the cold actuators', 'no liftoff']


@pytest.mark.parametrize('row', ROWS, ids=[r[1].split('`')[1][:12] for r in ROWS])
def test_each_rows_override_fails_that_check(row):
    start = re.findall(r'`([^`]*)`', row[1])[0]
    desc = load_description(overrides=re.findall(r'`([^`]*)`', row[2]))
    out = sweep.evaluate(desc, {}, case='with')
    reason = str(out['reason'][0])
    assert reason.startswith(start), reason
    assert math.isnan(out['jump_height_eq17_m'][0])
    if start != 'no liftoff':               # the batch's snap, after feasibility
        assert reason_of(desc, 'with') == reason
    else:
        assert reason_of(desc, 'with') == ''
