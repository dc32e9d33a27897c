"""flights: the one definition of the jump (flights, turnover, apex, landing, the jump flight)
against closed forms, hand-made snaps and random flight sequences."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jumper_sim_node.cycle.flights import LANDING, LATER, PRECURSOR, Flight, FlightLog

G = 9.81


def test_apex_is_ballistic_for_a_flight_that_turns_over():
    f = Flight(1.0, 0.05, 2.0, 0.1, True, touchdown=1.5)
    assert f.turned_over(G)
    assert f.apex(G) == pytest.approx(0.05 + 2.0 ** 2 / (2 * G), rel=1e-15)
    assert f.rise(G) == pytest.approx(2.0 ** 2 / (2 * G), rel=1e-14)


def test_apex_of_a_flight_that_lands_while_rising_is_its_height_there():
    tau = 0.01
    f = Flight(0.0, 0.05, 1.0, 0.1, True, touchdown=tau)
    assert not f.turned_over(G)
    assert f.apex(G) == pytest.approx(0.05 + tau - 0.5 * G * tau * tau, rel=1e-14)


def test_a_falling_flight_peaks_at_its_liftoff_and_one_in_the_air_at_its_prediction():
    assert Flight(0.0, 0.05, -0.5, 0.0, True, touchdown=0.01).apex(G) == 0.05
    airborne = Flight(0.0, 0.05, 2.0, 0.1, True)
    assert airborne.air_time == math.inf and not math.isfinite(airborne.touchdown)
    assert airborne.apex(G) == pytest.approx(0.05 + 4.0 / (2 * G), rel=1e-15)


def _beam_like_snap():
    """The beam's default snap as measured (times ms after the onset, COM m and m/s): a
    sub-micrometre hop that turns over before the tapes buckle, a hop that lands while
    rising, two grazes, the jump, a bout after the landing."""
    log = FlightLog(0.0, G)
    seq = [(0.18e-3, 0.0577, 0.0008, False, 1.13e-3),
           (3.55e-3, 0.0591, 1.19, False, 4.33e-3),
           (7.2266e-3, 0.0651, 2.079, True, 7.22659e-3),
           (7.2728e-3, 0.0652, 2.078, True, 7.42e-3),
           (8.21e-3, 0.0672, 2.185, True, 0.454),
           (0.4607, 0.0659, 1.31, True, 0.4613)]
    kinds = []
    for t, z, v, buckled, td in seq:
        log.liftoff(t, z, v, 0.5 * 0.07 * v * v, buckled=buckled)
        kinds.append(log.touchdown(td))
    return log, kinds


def test_the_jump_is_the_highest_flight_of_the_window_not_the_first():
    log, kinds = _beam_like_snap()
    assert kinds == [PRECURSOR] * 4 + [LANDING, LATER]
    assert log.landing == 0.454
    assert log.jump.liftoff == 8.21e-3
    s = log.summary()
    assert s['precursor_flights'] == 4 and s['later_flights'] == 1
    assert s['precursor_largest_rise_m'] == pytest.approx(
        1.19 * 0.78e-3 - 0.5 * G * 0.78e-3 ** 2, rel=1e-12)
    assert s['precursor_air_time_s'] == pytest.approx(
        (1.13 - 0.18 + 4.33 - 3.55 + 7.22659 - 7.2266 + 7.42 - 7.2728) * 1e-3, rel=1e-9)
    assert s['later_largest_rise_m'] == pytest.approx(1.31 * 0.6e-3 - 0.5 * G * 0.36e-6,
                                                      rel=1e-9)


def test_a_turnover_before_the_buckling_does_not_land_and_equal_apexes_keep_the_first():
    log = FlightLog(0.0, G)
    log.liftoff(0.001, 0.05, 0.01, 0.0, buckled=False)
    assert log.touchdown(0.01) == PRECURSOR          # it turned over, but before buckling
    log.liftoff(0.02, 0.05, 0.01, 0.0, buckled=True)
    assert log.touchdown(0.03) == LANDING
    assert log.jump.liftoff == 0.001                 # the same apex: the earlier one
    assert log.window == log.flights and log.later == []


def test_misuse_is_refused():
    with pytest.raises(ValueError, match='gravity'):
        FlightLog(0.0, 0.0)
    log = FlightLog(0.0, G)
    with pytest.raises(ValueError, match='without a flight'):
        log.touchdown(1.0)
    log.liftoff(0.0, 0.05, 1.0, 0.0, buckled=True)
    with pytest.raises(ValueError, match='in the air'):
        log.liftoff(0.1, 0.05, 1.0, 0.0, buckled=True)
    assert log.jump.liftoff == 0.0 and log.airborne and not log.landed


flight = st.tuples(st.floats(1e-6, 0.05), st.floats(0.03, 0.2), st.floats(-3.0, 3.0),
                   st.booleans(), st.floats(0.0, 0.6))


@settings(max_examples=300, deadline=None)
@given(st.lists(flight, min_size=1, max_size=12))
def test_random_snaps_keep_the_definition(seq):
    """Invariants over random flight sequences: the landing is the first buckled flight
    that turned over; the jump lies in the window and no window flight rises higher; the
    precursors and later bouts partition the other flights."""
    log, t = FlightLog(0.0, G), 0.0
    kinds = []
    for gap, z, v, buckled, air in seq:
        t += gap
        log.liftoff(t, z, v, 0.0, buckled=buckled)
        t += air
        kinds.append(log.touchdown(t))
    fl = log.flights
    lands = [i for i, f in enumerate(fl) if f.buckled and f.turned_over(G)]
    if lands:
        assert kinds.index(LANDING) == lands[0] and kinds.count(LANDING) == 1
        assert log.landing == fl[lands[0]].touchdown
        assert all(k == LATER for k in kinds[lands[0] + 1:])
    else:
        assert LANDING not in kinds and not log.landed
    window = log.window
    assert log.jump in window
    assert all(f.apex(G) <= log.jump.apex(G) for f in window)
    s = log.summary()
    assert s['precursor_flights'] + 1 + s['later_flights'] == len(fl)
