"""What a command of the commander can end in besides success, with the CLI's exit code."""
from __future__ import annotations


class CommanderError(Exception):
    """Base of the commander's errors; ``exit_code`` is what the ``jumper`` CLI returns."""

    exit_code = 1


class Refused(CommanderError):
    """The graph refused the request (``success=false``); ``reason`` is its answer."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class Faulted(Refused):
    """The sequencer went to FAULT while a command waited; ``reason`` is the sequencer's."""


class CommandTimeout(CommanderError, TimeoutError):
    """A wait ran out of time (an answer, a state, a result)."""

    exit_code = 3


class GraphNotFound(CommandTimeout):
    """No jumper graph answered within the discovery timeout."""
