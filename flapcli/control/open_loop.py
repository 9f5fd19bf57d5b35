"""Open-loop controller: fixed (or per-cycle scheduled) commands, trim by default."""

from __future__ import annotations

from dataclasses import dataclass

from .base import RIGHT, CycleContext, WingCommand


def _at(values: tuple[float, ...], i: int) -> float:
    return values[min(i, len(values) - 1)]


@dataclass(frozen=True)
class OpenLoop:
    """Commands per wing; each entry a tuple applied cycle by cycle, the last one held.

    Units: omega and delta in rad/s, eta in rad.
    """

    omega_R: tuple[float, ...]
    omega_L: tuple[float, ...]
    delta_R: tuple[float, ...] = (0.0,)
    delta_L: tuple[float, ...] = (0.0,)
    eta_R: tuple[float, ...] = (0.0,)
    eta_L: tuple[float, ...] = (0.0,)

    def command(self, ctx: CycleContext) -> WingCommand:
        i = ctx.cycle_index
        if ctx.side == RIGHT:
            return WingCommand(_at(self.omega_R, i), _at(self.delta_R, i), _at(self.eta_R, i))
        return WingCommand(_at(self.omega_L, i), _at(self.delta_L, i), _at(self.eta_L, i))

    def info(self) -> dict:
        return {"type": "open_loop"}
