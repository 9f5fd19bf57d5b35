"""The controller interface: one call per wing cycle, at the start of that wing's upstroke."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

RIGHT, LEFT = 1, -1

_new, _set = object.__new__, object.__setattr__


class PlainInfo(dict):
    """What a controller reports of a cycle (:meth:`Controller.info`) when its values are plain
    Python numbers already and the dict is the caller's own: the flight loop keeps it as the
    cycle's record as it is (any other dict is copied, its numpy scalars made Python numbers)."""


@dataclass(frozen=True)
class WingCommand:
    """Commands one wing holds for its whole next cycle (zero-order hold).

    omega (rad/s), delta (rad/s), eta (rad): the bias command eta_i. In the realizable timing
    the wing flies this cycle with offset eta_(i-1) and dA = eta_i - eta_(i-1).
    """

    omega: float
    delta: float = 0.0
    eta: float = 0.0

    @classmethod
    def of(cls, omega: float, delta: float, eta: float) -> WingCommand:
        """``WingCommand(omega, delta, eta)``, the same object built without the frozen class's
        per-field assignment (a controller builds one for every wing cycle it commands)."""
        cmd = _new(cls)
        _set(cmd, "__dict__", {"omega": omega, "delta": delta, "eta": eta})
        return cmd


@dataclass(frozen=True)
class CycleContext:
    """What a controller sees when a wing starts a cycle.

    Attributes
    ----------
    t : float
        Time (s).
    side : int
        +1 right wing, -1 left wing.
    cycle_index : int
        Index of the cycle about to start for this wing (0 first).
    state : ndarray (13,)
        Instantaneous state (see :class:`flapcli.dynamics.StateIndex`).
    mean_state : ndarray (13,) or None
        State averaged over this wing's previous cycle (None on the first).
    mean_wrench : ndarray (6,) or None
        Aerodynamic wrench averaged over the previous cycle (N, N m).
    """

    t: float
    side: int
    cycle_index: int
    state: np.ndarray
    mean_state: np.ndarray | None = None
    mean_wrench: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    @classmethod
    def of(cls, t, side, cycle_index, state, mean_state=None, mean_wrench=None) -> CycleContext:
        """``CycleContext(t, side, cycle_index, state, mean_state, mean_wrench)``, the same object
        built without the frozen class's per-field assignment (the flight loop builds one for
        every wing cycle)."""
        ctx = _new(cls)
        _set(ctx, "__dict__", {
            "t": t, "side": side, "cycle_index": cycle_index, "state": state,
            "mean_state": mean_state, "mean_wrench": mean_wrench, "info": {},
        })  # fmt: skip
        return ctx


class Controller(Protocol):
    """The controller protocol: built from its spec, asked once per wing cycle.

    Implementations are registered by their spec in :data:`flapcli.control.specs.CONTROLLER_SPECS`.
    """

    @classmethod
    def from_spec(cls, spec, mission, identified: dict | None = None) -> Controller:
        """Build from its spec and the mission; ``identified`` holds truth-model quantities
        measured by flying (:mod:`flapcli.identify`) when the spec asks for them."""
        ...

    def command(self, ctx: CycleContext) -> WingCommand:
        """The command the asking wing holds for its next cycle."""
        ...

    def info(self, side: int) -> dict:
        """Numbers to add to the record of the cycle just commanded (plain floats)."""
        ...

    def summary(self, result) -> dict:
        """Controller-specific summary of a finished flight (tracking errors...)."""
        ...
