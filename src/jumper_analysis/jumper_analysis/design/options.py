"""The command-line options the design tools share (sweep, optimize, report): the design
(``--description``, ``--set``), the batch's case and gravity, and the executor of the beam
runs (``--workers``, ``--scheduler``). Written once so the tools spell and explain them
alike; argparse only (a refused command line loads nothing heavier)."""
from __future__ import annotations

import argparse


def add_design_options(parser: argparse.ArgumentParser, *, description_help: str,
                       set_help: str = 'override a description key for all designs') -> None:
    """``--description FILE`` and ``--set KEY=VALUE`` (repeatable, into ``overrides``)."""
    parser.add_argument('--description', metavar='FILE', help=description_help)
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='KEY=VALUE', help=set_help)


def add_batch_options(parser: argparse.ArgumentParser) -> None:
    """``--case`` (reset actuation) and ``--gravity`` of the PRB batch's dynamics."""
    parser.add_argument('--case', default='with', choices=('with', 'without'),
                        help='reset actuation case (default with)')
    parser.add_argument('--gravity', type=float, default=0.0,
                        help="gravity in the batch's dynamics, m/s^2 (default 0: the paper's "
                             'Eq. 4)')


def add_executor_options(parser: argparse.ArgumentParser, *, scope: str,
                         workers_default: str) -> None:
    """``--workers N`` and ``--scheduler ADDRESS`` for the runs of ``scope`` (the flag
    whose runs they spread: '--model beam', '--confirm', '--losses')."""
    parser.add_argument('--workers', type=int, default=None, metavar='N',
                        help=f'{scope}: local worker processes (default {workers_default})')
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help=f'{scope}: a Dask distributed scheduler, e.g. tcp://host:8786, '
                             'instead of local processes')
