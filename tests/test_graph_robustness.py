"""A graph that survives faults and bad input (issue 13): clean shutdown, hardened
subscriptions, one owner of the heaters, abort, /clock while paused, liveness of a killed
or stalled node, and the recovery paths."""
from __future__ import annotations

import json
import os
import signal

import graph as G
import pytest

pytestmark = pytest.mark.integration

#: SIGINT and SIGTERM rounds per node (the issue's bar is 10 each:
#: JUMPER_SHUTDOWN_ROUNDS=10 python -m pytest tests/test_graph_robustness.py -k signal)
ROUNDS = int(os.environ.get('JUMPER_SHUTDOWN_ROUNDS', '1'))


def latched_qos(depth=10):
    import rclpy.qos as q
    return q.QoSProfile(depth=depth, reliability=q.ReliabilityPolicy.RELIABLE,
                        durability=q.DurabilityPolicy.TRANSIENT_LOCAL)


def log_has(graph, key, text):
    return text in graph.procs[key].output()


@pytest.fixture
def jumper(graph, probe, tmp_path):
    desc = G.write_description(tmp_path / 'fast.yaml')
    seen = G.watch(probe)
    G.start_jumper(graph, desc, start='s1', case='with')
    G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
    return graph, probe, seen, desc


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_every_node_exits_0_without_traceback_on_signal(ros_env, tmp_path, sig):
    """Each node, busy in a running cycle, stopped by the signal: exit 0, no traceback."""
    desc = G.write_description(tmp_path / 'fast.yaml')
    for k in range(ROUNDS):
        with G.Graph(tmp_path / f'r{k}') as graph, G.Probe(f'p{k}') as probe:
            from geometry_msgs.msg import WrenchStamped
            seen = G.watch(probe)
            forces = probe.collect('/jumper/contact_force', WrenchStamped, 10)
            G.start_jumper(graph, desc, realtime_factor=1.0)
            G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
            assert probe.trigger('/jumper/snap').success
            # every node past start-up and spinning (a signal inside a constructor is
            # run_node's business): the sim logged its start line, the drivers' heartbeats
            # made the sequencer ready, the sequencer answered, the analysis publishes
            probe.wait_for(lambda: log_has(graph, 'sim', 'model prb, start s1') and forces,
                           60.0, 'every node spinning')
            procs = list(graph.procs.values())
            for p in procs:
                os.killpg(p.pid, sig)
            for p in procs:
                rc = p.popen.wait(20.0)
                out = p.output()
                assert rc == 0, (p.key, rc, out[-2000:])
                assert 'Traceback' not in out and 'never retrieved' not in out, \
                    (p.key, out[-2000:])


def test_bad_input_is_refused_and_crashes_nobody(jumper):
    """Latched garbage on /jumper/sim/info (also seen on restart), a future-stamped and a
    NaN driver state, set_heating from outside, abort, /clock while paused."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from std_srvs.srv import SetBool
    graph, probe, seen, desc = jumper
    info = probe.node.create_publisher(String, '/jumper/sim/info', latched_qos(1))
    info.publish(String(data='null'))
    for key in ('sequencer', 'analysis', 'f1'):
        probe.wait_for(lambda k=key: log_has(graph, k, 'refused (bad /jumper/sim/info'),
                       30.0, f'{key} refusing the latched garbage')
    graph.stop('analysis')                               # restart: the garbage is latched
    graph.start('analysis', {'description_file': str(desc)})
    probe.wait_for(lambda: log_has(graph, 'analysis', 'refused (bad /jumper/sim/info'),
                   30.0, 'restarted analysis refusing the latched garbage')
    info.publish(String(data=json.dumps({'start': 's1', 'case': 'with', 'model': 'prb',
                                         'publish_rate_hz': -5})))
    # a far-future state that would heat F1, and a NaN one
    st = probe.node.create_publisher(JointState, '/jumper/f1/state', latched_qos(1))
    for stamp, xi, refusal in ((10_000, 1.0, 'refused (future f1 state'),
                               (0, float('nan'), 'refused (bad f1 state')):
        js = JointState(name=['f1', 'f1_fraction', 'f1_tau_heat', 'f1_tau_cool'],
                        position=[0.0, xi, 0.2, 0.3], velocity=[0.0] * 4,
                        effort=[0.0, 1.0, 0.0, 0.0])
        js.header.frame_id = 'f1'
        js.header.stamp.sec = stamp
        st.publish(js)
        for key in ('sim', 'sequencer'):
            probe.wait_for(lambda k=key, r=refusal: log_has(graph, k, r), 30.0,
                           f'{key}: {refusal}')
    ans = probe.call(SetBool, '/jumper/f1/set_heating', SetBool.Request(data=True))
    assert not ans.success and 'owned by /jumper/sequencer' in ans.message
    assert not graph.dead(), graph.dead()
    assert G.wait_state(probe, seen, 'READY_S1', 5.0, graph)
    # nothing snapped by itself (the simulator's latched phase may reach the probe after the
    # sequencer's state: separate writers, separately discovered)
    probe.wait_for(lambda: seen['phase'] and seen['phase'][-1] == 'S1', 10.0, 'phase S1')
    assert 'SNAPPING' not in seen['phase'], seen['phase']
    # pause: /clock goes on at a low wall rate, at the paused time
    clock = probe.collect('/clock', Clock, 10, lambda m: m.clock.sec + 1e-9 * m.clock.nanosec)
    assert probe.trigger('/jumper/sim/pause').success
    n = len(clock)
    probe.wait_for(lambda: len(clock) >= n + 4, 10.0, '/clock while paused')
    assert len(set(clock[-3:])) == 1
    assert probe.trigger('/jumper/sim/unpause').success
    # abort during a snap: every heater off, then a rest state
    assert probe.trigger('/jumper/snap').success
    ans = probe.trigger('/jumper/sequencer/abort')
    assert ans.success, ans.message
    probe.wait_for(lambda: seen['state'][-1] in ('READY_S1', 'READY_S2'), 60.0,
                   'a rest state after abort')
    assert 'FAULT' not in seen['state']


def test_killed_simulator_faults_and_a_restarted_one_recovers(jumper):
    graph, probe, seen, desc = jumper
    graph.procs['sim'].popen.kill()
    graph.procs['sim'].popen.wait(5.0)
    graph.stop('sim')
    # sim_timeout_s (1.5 s wall); a generous bound for a busy machine (latency: bench/)
    G.wait_state(probe, seen, 'FAULT', 20.0)
    status = probe.wait_for(lambda: seen['status'] and seen['status'][-1][0] == 'FAULT'
                            and seen['status'][-1], 20.0, 'FAULT status')
    assert 'simulator missing' in status[1]
    G.start_jumper(graph, desc, keys=('sim',), realtime_factor=0.0)
    ans = probe.trigger('/jumper/sequencer/clear_fault')
    assert ans.success, ans.message
    G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
    n_jump = len(seen['jump'])
    assert probe.trigger('/jumper/snap').success
    probe.wait_for(lambda: len(seen['jump']) > n_jump, 60.0, 'a jump of the new simulator')
    G.wait_state(probe, seen, 'READY_S2', 60.0, graph)


def test_stalled_driver_is_a_warning_not_a_fault(graph, probe, tmp_path):
    desc = G.write_description(tmp_path / 'fast.yaml')
    seen = G.watch(probe)
    G.start_jumper(graph, desc, sequencer_extra={'driver_timeout_s': 30.0})
    G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
    f1 = graph.procs['f1']
    os.killpg(f1.pid, signal.SIGSTOP)
    try:
        probe.wait_for(lambda: log_has(graph, 'sequencer', 'f1 silent for over'), 30.0,
                       'the stall warning')
    finally:
        os.killpg(f1.pid, signal.SIGCONT)
    assert 'FAULT' not in seen['state']
    assert probe.trigger('/jumper/snap').success            # the resumed driver works
    probe.wait_for(lambda: seen['jump'], 60.0, '/jumper/jump after the stall')
    assert 'FAULT' not in seen['state']


def test_no_false_fault_under_load_with_recorder_and_a_call_storm(graph, probe, tmp_path,
                                                                  cpu_hogs):
    """4 CPU hogs, the recorder, 300 refused service calls, then 3 full cycles: no FAULT,
    with the default liveness thresholds (heartbeats at 2 Hz, FAULT after 1.5 s of silence
    at two successive sequencer ticks; the simulator's heartbeat in its own thread, so its
    stepping cannot hold it back). Detection of a killed node is tested separately."""
    desc = G.write_description(tmp_path / 'fast.yaml')
    seen = G.watch(probe)
    G.start_jumper(graph, desc)
    graph.start('recorder', {'output_dir': str(tmp_path / 'bags'), 'label': 'storm'},
                package='jumper_analysis', exe='recorder')
    G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
    for k in range(300):
        name = ('/jumper/reset', '/jumper/sequencer/clear_fault', '/jumper/sim/release')[k % 3]
        assert not probe.trigger(name, timeout=30.0).success
    for _cycle in range(3):
        G.full_cycle(probe, seen, graph, 180.0)
    assert 'FAULT' not in seen['state'], seen['status']
    assert all(p.poll() is None for p in cpu_hogs)


def test_model_that_refuses_to_step_is_published_and_faults_with_the_reason(graph, probe,
                                                                           tmp_path):
    """The NaN probe: the model fails to step once airborne (injected into the simulator
    process only, tests/faults/sitecustomize.py). The simulator says why (sync 'stopped',
    heartbeat), the sequencer FAULTs with that reason and switches the heaters off; then
    clear_fault + reset_simulation lead to a rest state without a new FAULT (F1 is still
    warm at the reset, so the reset structure may snap again by itself: READY_S2 is as
    legal as READY_S1); from there a clean full cycle with a jump (the injected fault
    fires once per process)."""
    desc = G.write_description(tmp_path / 'fast.yaml')
    seen = G.watch(probe)
    faults = str(G.HERE / 'faults')
    G.start_jumper(graph, desc, sim_env={
        'JUMPER_FAULT': 'step_airborne',
        'PYTHONPATH': os.pathsep.join([faults, os.environ.get('PYTHONPATH', '')])})
    G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
    from std_msgs.msg import String
    heating = probe.collect('/jumper/f1/heating', String, latched_qos(1), lambda m: m.data)
    assert probe.trigger('/jumper/snap').success
    G.wait_state(probe, seen, 'FAULT', 60.0, graph)
    status = probe.wait_for(lambda: seen['status'] and seen['status'][-1][0] == 'FAULT'
                            and seen['status'][-1], 10.0, 'FAULT status')
    assert 'simulator stopped' in status[1] and 'injected NaN' in status[1], status
    # the phases come from the simulator's own (latched, depth 20) writer, which a loaded
    # machine may match after the sequencer's FAULT has arrived: wait for them
    probe.wait_for(lambda: 'AIRBORNE' in seen['phase'], 30.0, 'phase AIRBORNE')
    assert 'S2' not in seen['phase'], seen['phase']
    probe.wait_for(lambda: seen['info'] and 'injected NaN' in seen['info'][-1]['stopped'],
                   10.0, '/jumper/sim/info naming the stop')
    probe.wait_for(lambda: heating and heating[-1] == 'off', 10.0, 'F1 off after the FAULT')
    n_fault = seen['state'].count('FAULT')
    assert probe.trigger('/jumper/sequencer/clear_fault').success
    assert probe.trigger('/jumper/sim/reset_simulation').success
    probe.wait_for(lambda: seen['state'][-1] in ('READY_S1', 'READY_S2'), 60.0,
                   'a rest state after clear_fault + reset_simulation')
    assert seen['state'].count('FAULT') == n_fault, seen['status']
    if seen['state'][-1] == 'READY_S2':
        assert probe.trigger('/jumper/reset').success
        G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
    n_jump = len(seen['jump'])
    assert probe.trigger('/jumper/snap').success
    G.wait_state(probe, seen, 'READY_S2', 60.0, graph)
    assert probe.trigger('/jumper/reset').success
    G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
    assert len(seen['jump']) > n_jump and seen['state'].count('FAULT') == n_fault
    assert not graph.dead(), graph.dead()


def test_direct_pause_and_unpause_are_followed_without_a_fault(jumper):
    """A direct /jumper/sim/pause around a snap (paused, then the snap accepted: its hold
    and the heating wait for sim time) and unpause: sim time stands still (no motion timeout
    runs) while the heartbeats go on (no liveness FAULT) for longer than the liveness
    timeout, then the cycle goes on and ends cleanly. (The pause comes first: at r = 0 the
    fast design's F1 buckles within ~0.2 s of wall time, and a pause sent after the snap's
    answer once arrived after it, in COOLING_F1.)"""
    from rosgraph_msgs.msg import Clock
    graph, probe, seen, _desc = jumper
    clock = probe.collect('/clock', Clock, 10, lambda m: m.clock.sec + 1e-9 * m.clock.nanosec)
    ans = probe.trigger('/jumper/sim/pause')
    assert ans.success, ans.message
    assert probe.trigger('/jumper/snap').success
    n = len(clock)
    # /clock at 5 Hz while paused: 12 messages are over 2 s wall, past sim_timeout_s (1.5 s)
    probe.wait_for(lambda: len(clock) >= n + 12, 30.0, '2 s of /clock while paused')
    assert len(set(clock[-10:])) == 1, clock[-10:]
    assert seen['state'][-1] == 'SNAPPING', seen['state']
    ans = probe.trigger('/jumper/sim/unpause')
    assert ans.success, ans.message
    G.wait_state(probe, seen, 'READY_S2', 60.0, graph)
    assert probe.trigger('/jumper/reset').success
    G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
    assert 'FAULT' not in seen['state'], seen['status']
    assert seen['jump'], 'no /jumper/jump after the paused snap'
