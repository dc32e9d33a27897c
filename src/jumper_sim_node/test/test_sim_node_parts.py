"""The simulator node's pure parts (no rclpy node): the snap it announces (SnapLog and the
SimInfo it builds), the samples' way out (Revealed), the drivers' states it takes, its
release refusals."""
from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from jumper_actuation.laws.heater import ThermalState, TimeConstants
from jumper_actuation.protocol.info import SimInfo
from jumper_description.design.description import load_description
from jumper_sim_node.node.announce import SnapLog, sim_info
from jumper_sim_node.node.drivers import Refused, take_driver_state
from jumper_sim_node.node.sim_node import PARAMS, release_refusal
from jumper_sim_node.node.stream import Revealed

P = {p.name: p.default for p in PARAMS}


def _samples(*pairs):
    return [SimpleNamespace(t=t, phase=ph) for t, ph in pairs]


# ------------------------------------------------------------------ SnapLog, SimInfo
def test_a_snap_is_announced_at_its_release_and_buckling_then_forgotten_back_in_s1():
    log, said = SnapLog(), []
    nan = math.nan
    log.see('S1', 1.0, 10.0, nan, nan, said.append)
    assert said == [] and log.release_time is None
    log.see('SNAPPING', 1.001, 10.0, 1.0005, nan, said.append)
    assert said == ['release'] and log.release_time == 11.0005 and log.count == 1
    log.see('SNAPPING', 1.002, 10.0, 1.0005, 1.003, said.append)
    assert said == ['release']                       # not buckled before 1.003
    log.see('AIRBORNE', 1.010, 10.0, 1.0005, 1.003, said.append)
    assert said == ['release', 'buckled'] and log.buckled_time == 11.003
    log.see('S2', 5.0, 10.0, 1.0005, 1.003, said.append)
    log.see('S1', 9.0, 10.0, 1.0005, 1.003, said.append)
    assert (log.release_time, log.buckled_time, log.count) == (None, None, 1)
    log.see('SNAPPING', 9.5, 10.0, 9.4, nan, said.append)    # the next snap
    assert said[-1] == 'release' and log.count == 2


def test_release_and_buckling_in_one_batch_are_two_announcements_in_order():
    log, seen = SnapLog(), []
    log.see('SNAPPING', 2.0, 0.0, 1.0, 1.5,
            lambda news: seen.append((news, log.release_time, log.buckled_time)))
    assert seen == [('release', 1.0, None), ('buckled', 1.0, 1.5)]


def test_the_info_carries_every_field_of_the_run_and_reads_back():
    desc = load_description()
    log = SnapLog(release_time=1.25, buckled_time=None, count=3)
    info = sim_info({**P, 'start': 'paper'}, desc, 0.0, log, paused=True, stopped='')
    assert info == SimInfo.from_json(info.to_json())
    assert info.version == 1 and info.start == 'paper' and info.realtime_factor == 0.0
    assert (info.total_mass_kg, info.corner_mass_kg, info.gravity_m_s2, info.eq15_factor) \
        == (desc.masses.total, desc.masses.lumped, desc.environment.gravity,
            desc.eq15_factor)
    assert info.release_time_s == 1.25 and info.snap_count == 3 and info.paused
    assert info.buckled_time == 1.25                 # a paper-mode snap starts buckled
    assert info.stream_fields[0] == 't' and info.description == desc.source


# ------------------------------------------------------------------ Revealed
def test_samples_are_revealed_up_to_the_target_and_published_by_phase_runs():
    out = Revealed(_samples((0.0, 'S1'))[0])
    out.queue += _samples((0.1, 'S1'), (0.2, 'SNAPPING'), (0.3, 'SNAPPING'), (0.4, 'AIRBORNE'))
    out.reveal(0.25, 1.0)                            # engine time + 1 s
    assert out.outbox == [] and out.t_pub == 0.0      # nothing reached yet
    out.reveal(1.3, 1.0)
    assert [s.t for s in out.outbox] == [0.0, 0.1, 0.2, 0.3] and out.t_pub == 1.3
    runs = out.take_runs()
    assert [[s.phase for s in r] for r in runs] == [['S1', 'S1'], ['SNAPPING', 'SNAPPING']]
    assert out.outbox == [] and [s.t for s in out.queue] == [0.4]
    out.restart(_samples((0.0, 'S1'))[0], 1.0)
    assert out.t_pub == 1.3 and len(out.queue) == 1   # sim time never goes back


# ------------------------------------------------------------------ driver states
class _Runner:
    rate = 20000.0
    tc = TimeConstants(0.2, 0.3)
    t = 1.0

    def __init__(self):
        self.thermal = {'f1': ThermalState(0.5, 0.0, False)}

    def set_thermal(self, driver, state):
        if state.t0 > self.t:
            raise ValueError('in the future')
        self.thermal[driver] = state


def _state(t0_ns, xi=0.1, heating=1.0, tc=(0.2, 0.3), frame='f1'):
    return SimpleNamespace(
        header=SimpleNamespace(frame_id=frame, stamp=SimpleNamespace(
            sec=t0_ns // 10**9, nanosec=t0_ns % 10**9)),
        name=['f1', 'f1_fraction', 'f1_tau_heat', 'f1_tau_cool'],
        position=[0.0, xi, *tc], effort=[0.0, heating, 0.0, 0.0])


def test_a_driver_state_on_the_grid_is_taken_exactly():
    r = _Runner()
    state = take_driver_state(r, 'f1', _state(750_000_001))    # 1 ns off the 20 kHz grid
    assert state == ThermalState(0.75, 0.1, True) and r.thermal['f1'] is state


@pytest.mark.parametrize('msg,cause', [
    (_state(750_000_000, frame='f2_left'), 'bad f1 state'),
    (_state(750_000_000, heating=0.5), 'bad f1 state'),
    (_state(750_000_000, tc=(0.2, 0.4)), 'f1 time constants'),
    (_state(250_000_000), 'stale f1 state'),
    (_state(2_000_000_000), 'future f1 state'),
])
def test_refused_driver_states_name_their_cause_and_change_nothing(msg, cause):
    r = _Runner()
    before = dict(r.thermal)
    with pytest.raises(Refused) as exc:
        take_driver_state(r, 'f1', msg)
    assert exc.value.cause == cause and exc.value.detail and r.thermal == before


# ------------------------------------------------------------------ release
@pytest.mark.parametrize('start,phase,onset,stopped,words', [
    ('paper', 'S1', math.nan, '', ''),
    ('s1', 'S1', math.nan, '', 'only in paper mode'),
    ('paper', 'SNAPPING', 1.0, '', 'already released (phase SNAPPING)'),
    ('paper', 'S1', 1.0, '', 'already released (phase S1)'),
    ('paper', 'S1', math.nan, 'model step failed', 'simulation stopped (model step failed)'),
])
def test_release_refusals(start, phase, onset, stopped, words):
    cyc = SimpleNamespace(phase=phase, snap_onset_time=onset)
    refusal = release_refusal(start, cyc, stopped)
    assert (words in refusal) if words else refusal == ''


# ------------------------------------------------------------------ /jumper/contact
def test_a_contact_event_carries_its_node_time_phase_and_known_keys():
    from jumper_sim_node.node.outputs import contact_msg
    st = contact_msg({'name': 'touchdown', 'phase': 'AIRBORNE', 't': 0.25, 'z_dot': -1.5,
                      'landing': True, 'other': 3.0}, 6.0)
    assert (st.name, st.message, st.hardware_id) == ('touchdown', 'AIRBORNE', 'sim')
    assert [(kv.key, kv.value) for kv in st.values] == [
        ('t_s', '6.25'), ('phase', 'AIRBORNE'), ('z_dot', '-1.5'), ('landing', 'true')]
