"""Fault injection for the graph tests, loaded by the simulator process only (this directory
is put on its PYTHONPATH by tests/test_graph_robustness.py; Python imports
``sitecustomize`` at start-up): the structure model refuses to step the first time the
structure is airborne, as a model that meets a NaN does (once per process: after a reset
the model steps again). Nothing in the installed nodes knows about it.
"""
import os

if os.environ.get('JUMPER_FAULT') == 'step_airborne':
    from jumper_sim_node.cycle.runner import CycleRunner

    _step = CycleRunner.step
    _failed = []

    def _failing_step(self, *args, **kwargs):
        if self.cycle.phase == 'AIRBORNE' and not _failed:
            _failed.append(True)
            raise FloatingPointError('non-finite state (injected NaN)')
        return _step(self, *args, **kwargs)

    CycleRunner.step = _failing_step
