"""Refusals: every cause said once, again at the 11th, 101st and 1001st time, with the count."""
from __future__ import annotations

from jumper_description.ros.refusals import Refusals


class _Log:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(text)


def test_each_cause_logged_at_1_11_101_1001():
    log = _Log()
    refuse = Refusals(log)
    for i in range(1500):
        refuse('bad state', f'message {i}')
    refuse('bad ack', 'seq -1')
    assert log.lines == ['refused (bad state, 1x): message 0',
                         'refused (bad state, 11x): message 10',
                         'refused (bad state, 101x): message 100',
                         'refused (bad state, 1001x): message 1000',
                         'refused (bad ack, 1x): seq -1']
    assert refuse.counts == {'bad state': 1500, 'bad ack': 1}
