"""Drive the jumper graph without ros2cli: the :class:`Commander` API (api.py), the
``jumper`` CLI (cli.py) and the launch-free graph starter (launch.py, run_graph.py)."""
from jumper_actuation.commander.api import Commander
from jumper_actuation.commander.errors import (
    CommanderError,
    CommandTimeout,
    Faulted,
    GraphNotFound,
    Refused,
)

__all__ = ['CommandTimeout', 'Commander', 'CommanderError', 'Faulted', 'GraphNotFound',
           'Refused']
