"""SimInfo, the one schema of /jumper/sim/info: every field round-trips through JSON, bad
input is refused in one line (InfoError, nothing else), infos without a version (the
committed reference bag's, synthetic ones) still read, other versions do not."""
from __future__ import annotations

import json
import math
from dataclasses import fields

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jumper_actuation.protocol.info import INFO_VERSION, InfoError, SimInfo

#: the info the committed reference bag holds at its buckling (no version key)
REFERENCE = {
    'model': 'prb', 'case': 'with', 'start': 'paper',
    'description': '/work/main/install/jumper_description/share/jumper_description/config/'
                   'santer2010.yaml',
    'description_name': 'santer2010', 'publish_rate_hz': 20000.0, 'quasistatic_rate_hz': 200.0,
    'realtime_factor': 0.0, 'total_mass_kg': 0.07, 'corner_mass_kg': 0.0175,
    'gravity_m_s2': 9.81, 'eq15_factor': 0.7058823529411765,
    'stream_fields': ['t', 'contact', 'z_bottom', 'v_bottom', 'a_bottom', 'z_top', 'v_top',
                      'a_top', 'z_com', 'v_com', 'a_com', 'ke_vertical'],
    'release_time_s': 6.25, 'buckled_time_s': 6.25, 'snap_count': 1, 'paused': False,
    'stopped': '', 'f2_fraction': 'mean of f2_left and f2_right'}


def test_the_reference_bags_info_reads_as_version_0_with_every_value():
    info = SimInfo.from_json(json.dumps(REFERENCE))
    assert info.version == 0
    assert {k: v for k, v in info.to_dict().items() if k != 'version'} == REFERENCE
    assert info.buckled_time == 6.25 and info.stream_fields[0] == 't'


def test_a_current_info_round_trips_and_names_its_version():
    info = SimInfo(**{**REFERENCE, 'stream_fields': tuple(REFERENCE['stream_fields'])})
    text = info.to_json()
    assert json.loads(text)['version'] == INFO_VERSION == 1
    assert next(iter(json.loads(text))) == 'version'
    assert SimInfo.from_json(text) == info
    assert [f.name for f in fields(SimInfo)][1:] == list(REFERENCE)   # every key of today


def test_partial_infos_without_a_version_take_the_defaults():
    info = SimInfo.from_json('{"model": "beam", "case": "without"}')
    assert (info.model, info.case, info.start, info.publish_rate_hz) == \
        ('beam', 'without', 's1', 20000.0)
    assert info.total_mass_kg is None and math.isnan(info.buckled_time)
    assert SimInfo.from_json('{"start": "paper", "release_time_s": 2}').buckled_time == 2.0
    assert SimInfo.from_json('{"x": 1}') == SimInfo(version=0)        # unknown: ignored


@pytest.mark.parametrize('text,words', [
    ('null', 'not a JSON object'),
    ('[1, 2]', 'not a JSON object'),
    ('{"model": ', 'not JSON'),
    ('{"case": "sometimes"}', 'case must be one of with, without'),
    ('{"start": "s3"}', 'start must be one of s1, paper'),
    ('{"model": ""}', 'model must be a non-empty string'),
    ('{"publish_rate_hz": -5}', 'publish_rate_hz must be > 0'),
    ('{"publish_rate_hz": "fast"}', 'publish_rate_hz must be a finite number'),
    ('{"realtime_factor": NaN}', 'realtime_factor must be a finite number'),
    ('{"total_mass_kg": 0}', 'total_mass_kg must be > 0'),
    ('{"gravity_m_s2": -9.81}', 'gravity_m_s2 must be >= 0'),
    ('{"release_time_s": true}', 'release_time_s must be a finite number'),
    ('{"snap_count": 1.5}', 'snap_count must be an integer >= 0'),
    ('{"snap_count": -1}', 'snap_count must be an integer >= 0'),
    ('{"paused": 0}', 'paused must be true or false'),
    ('{"stream_fields": "t,z"}', 'stream_fields must be a list of names'),
    ('{"version": 2}', 'version 2: this reader knows version 1'),
    ('{"version": 0}', 'version 0'),
    ('{"version": 1, "model": "prb"}', 'missing key(s) case'),
])
def test_bad_infos_refused_in_one_line(text, words):
    with pytest.raises(InfoError) as exc:
        SimInfo.from_json(text)
    assert words in str(exc.value) and '\n' not in str(exc.value), str(exc.value)


def test_a_current_info_with_an_unknown_key_is_refused():
    data = {**SimInfo().to_dict(), 'colour': 'red'}
    with pytest.raises(InfoError, match='unknown key'):
        SimInfo.from_dict(data)


_json = st.recursive(st.none() | st.booleans() | st.integers() | st.floats()
                     | st.text(max_size=8), lambda c: st.lists(c, max_size=3)
                     | st.dictionaries(st.text(max_size=8), c, max_size=3), max_leaves=8)


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.sampled_from([f.name for f in fields(SimInfo)] + ['other']),
                       _json, max_size=8))
def test_any_json_object_is_an_info_or_one_line_of_refusal(data):
    try:
        info = SimInfo.from_dict(data)
    except InfoError as exc:
        assert '\n' not in str(exc)
        return
    again = SimInfo.from_dict({k: v for k, v in info.to_dict().items() if k != 'version'}
                              if info.version == 0 else info.to_dict())
    assert again == info


@settings(max_examples=200, deadline=None)
@given(rate=st.floats(1.0, 1e6), mass=st.floats(1e-4, 10.0), g=st.floats(0.0, 20.0),
       release=st.none() | st.floats(0.0, 1e4), snaps=st.integers(0, 10**6),
       paused=st.booleans(), stopped=st.text(max_size=20))
def test_what_the_simulator_publishes_reads_back_equal(rate, mass, g, release, snaps, paused,
                                                       stopped):
    info = SimInfo(publish_rate_hz=rate, total_mass_kg=mass, corner_mass_kg=mass / 4,
                   gravity_m_s2=g, eq15_factor=0.7, stream_fields=('t', 'z_com'),
                   release_time_s=release, snap_count=snaps, paused=paused, stopped=stopped)
    assert SimInfo.from_json(info.to_json()) == info


def test_nodes_read_an_info_or_refuse_it_with_the_reason():
    from types import SimpleNamespace as Ns

    from jumper_actuation.protocol.info import info_of
    said = []

    def refuse(cause, detail):
        said.append((cause, detail))
    assert info_of(Ns(data=SimInfo(case='without').to_json()), refuse).case == 'without'
    assert info_of(Ns(data='null'), refuse) is None
    assert said == [('bad /jumper/sim/info', "not a JSON object, got 'None'")]


def test_nodes_read_a_protocol_message_or_refuse_it_with_the_reason():
    from types import SimpleNamespace as Ns

    from jumper_actuation.protocol.sync import HeaterCommand, parsed
    said = []

    def refuse(cause, detail):
        said.append((cause, detail))

    def msg(values):
        return Ns(values=[Ns(key=k, value=v) for k, v in values])
    cmd = HeaterCommand(True, 1.5, '/jumper/sequencer')
    assert parsed(HeaterCommand, msg(cmd.values()), refuse, 'bad command') == cmd
    assert parsed(HeaterCommand, msg([('heating', 'maybe')]), refuse, 'bad command') is None
    assert len(said) == 1 and said[0][0] == 'bad command' and said[0][1]
