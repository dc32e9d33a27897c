"""The SMA drivers' stamped states as the simulator takes them: validated, and never used
when refused (the heaters' fractions follow the exact law from the last state taken)."""
from __future__ import annotations

from jumper_actuation.laws.heater import ThermalState, thermal_of


class Refused(ValueError):
    """A driver state the simulator does not use: ``cause`` (what a log counts) and why."""

    def __init__(self, cause: str, detail: str):
        super().__init__(f'{cause}: {detail}')
        self.cause, self.detail = cause, detail


def take_driver_state(runner, driver: str, msg) -> ThermalState:
    """Validate ``msg`` (a ``/jumper/<driver>/state``) and hand it to ``runner`` (the
    :class:`CycleRunner`); the state taken. :class:`Refused`: a malformed message (frame,
    fields, range), time constants other than the simulator's description's, a stamp
    before the state in use, or one in the future of the simulation."""
    try:
        state, tc = thermal_of(msg, driver)
    except ValueError as exc:
        raise Refused(f'bad {driver} state', str(exc)) from None
    if tc != runner.tc:
        raise Refused(f'{driver} time constants', f'{tc} differ from this simulator\'s '
                      f'{runner.tc}: check description_file')
    j = round(state.t0 * runner.rate)
    if abs(state.t0 * runner.rate - j) < 1e-3:          # on the grid (the stamp is in ns)
        state = ThermalState(j / runner.rate, state.xi0, state.heating)
    if state.t0 < runner.thermal[driver].t0:
        raise Refused(f'stale {driver} state', f'stamp {state.t0:.9f} s before the state '
                      f'in use ({runner.thermal[driver].t0:.9f} s)')
    try:
        runner.set_thermal(driver, state)
    except ValueError as exc:
        raise Refused(f'future {driver} state', str(exc)) from None
    return state
