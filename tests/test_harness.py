"""The launch-free harness itself (tests/graph.py, no ROS): a domain id stays held while a
node process of its graph lives, also after the harness has let go of it (an orphaned
graph), and SIGTERM to a harness stops its graph instead of orphaning it."""
from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import graph as G
import pytest

SLEEPER = [sys.executable, '-c', 'import time; time.sleep(120)']


def _lock_free(domain: int) -> bool:
    with open(G.DOMAIN_LOCK_DIR / f'{domain}.lock', 'a') as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False
        fcntl.flock(f, fcntl.LOCK_UN)
        return True


def test_a_node_process_keeps_its_domain_id_held(tmp_path):
    domain = G.session_domain_id(90, 99)
    mine = G.HELD_LOCKS[-1]
    proc = G.Proc('sleeper', SLEEPER, tmp_path / 'sleeper.log')
    G.HELD_LOCKS.remove(mine)
    mine.close()                                  # the harness is gone, its node is not
    try:
        assert not _lock_free(domain)
    finally:
        proc.popen.kill()
        proc.popen.wait(10.0)
    assert _lock_free(domain)                     # the last holder exited: free again


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_sigterm_to_a_harness_stops_its_graph(tmp_path):
    script = tmp_path / 'harness.py'
    script.write_text(
        'import sys, time\n'
        f'sys.path.insert(0, {str(Path(__file__).parent)!r})\n'
        'import graph as G\n'
        'G.setup_environment()\n'
        f'with G.Graph({str(tmp_path / "nodes")!r}) as g:\n'
        f'    g.procs["sleeper"] = G.Proc("sleeper", {SLEEPER!r}, g.log_dir / "s.log")\n'
        '    print(g.procs["sleeper"].pid, flush=True)\n'
        '    time.sleep(120)\n')
    harness = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                               text=True)
    try:
        child = int(harness.stdout.readline())
        assert _alive(child)
        harness.send_signal(signal.SIGTERM)
        harness.wait(30.0)
        deadline = time.monotonic() + 10.0
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)                      # polling an exit, not a sync
        assert not _alive(child), 'the harness left its node running'
    finally:
        if harness.poll() is None:
            harness.kill()
        with contextlib.suppress(ProcessLookupError, UnboundLocalError):
            os.killpg(child, signal.SIGKILL)


@pytest.fixture(autouse=True)
def _keep_sigterm():
    """setup_environment installs the SIGTERM handler in this process too: put it back."""
    before = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, before)
