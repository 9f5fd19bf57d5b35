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

    @classmethod
    def from_spec(cls, spec, mission, identified: dict | None = None) -> OpenLoop:
        """From :class:`flapcli.control.specs.OpenLoopSpec`: unset commands hold trim (the
        hover frequency, no split cycle, no bias)."""
        from ..aero.quasi_steady import hover_frequency

        w0 = hover_frequency(mission.vehicle)
        return cls(
            omega_R=spec.per_wing("omega", "R") or (w0,),
            omega_L=spec.per_wing("omega", "L") or (w0,),
            delta_R=spec.per_wing("delta", "R") or (0.0,),
            delta_L=spec.per_wing("delta", "L") or (0.0,),
            eta_R=spec.per_wing("eta", "R") or (0.0,),
            eta_L=spec.per_wing("eta", "L") or (0.0,),
        )

    def command(self, ctx: CycleContext) -> WingCommand:
        i = ctx.cycle_index
        if ctx.side == RIGHT:
            return WingCommand(_at(self.omega_R, i), _at(self.delta_R, i), _at(self.eta_R, i))
        return WingCommand(_at(self.omega_L, i), _at(self.delta_L, i), _at(self.eta_L, i))

    def info(self, side: int) -> dict:
        """Nothing to add to the per-cycle record."""
        return {}

    def summary(self, result) -> dict:
        """Nothing to add to the flight summary."""
        return {}
