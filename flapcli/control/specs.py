"""Controller specs (what a mission's ``controller:`` mapping holds), and their registry.

A controller is chosen by ``type:``. Each entry of :data:`CONTROLLER_SPECS` is the typed spec of
one controller; its ``controller`` attribute names the class (module:Class) that implements the
protocol of :class:`flapcli.control.base.Controller` (``from_spec``, ``command``, ``info``,
``summary``). Adding a controller: write its module and spec, and register the spec here.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from ..aero.models import AERO_MODELS
from ..spec import boolean, choice, custom, nested, quantity, sequence

#: What a wingbeat controller may be designed on: the model flown (identified by flying it), or
#: alone any model whose loads do not depend on body motion (no stability derivatives, no phase
#: loads to identify: :attr:`flapcli.aero.models.AeroModel.body_motion_loads`).
DESIGN_MODELS = ("flown", *(name for name, m in AERO_MODELS.items() if not m.body_motion_loads))


@dataclass(frozen=True)
class OpenLoopSpec:
    """Fixed commands per wing, or lists applied cycle by cycle (the last one held).

    ``omega``, ``delta`` and ``eta`` set both wings; ``omega_R`` ... ``eta_L`` one wing each and
    take precedence. Without ``omega`` the wings beat at the hover frequency.
    """

    controller: ClassVar[str] = "flapcli.control.open_loop:OpenLoop"
    builder: ClassVar[str] = ""  # from_spec alone
    #: the flight needs waypoints to track
    needs_waypoints: ClassVar[bool] = False
    #: the file writes the commands: they are checked against the vehicle's limits before flying
    fixed_commands: ClassVar[bool] = True
    #: designed by identification flights before the mission (their cost counts in the budget)
    designed_by_flying: ClassVar[bool] = False
    type: Literal["open_loop"] = choice("open_loop", doc="fixed or scheduled commands (default trim)")
    omega: tuple[float, ...] | None = sequence("frequency", None, doc="wingbeat frequency, both wings", ge=0)
    omega_R: tuple[float, ...] | None = sequence("frequency", None, doc="right wing frequency", ge=0)
    omega_L: tuple[float, ...] | None = sequence("frequency", None, doc="left wing frequency", ge=0)
    delta: tuple[float, ...] | None = sequence("frequency", None, doc="split-cycle parameter, both wings")
    delta_R: tuple[float, ...] | None = sequence("frequency", None, doc="right wing split cycle")
    delta_L: tuple[float, ...] | None = sequence("frequency", None, doc="left wing split cycle")
    eta: tuple[float, ...] | None = sequence("angle", None, doc="bias, both wings")
    eta_R: tuple[float, ...] | None = sequence("angle", None, doc="right wing bias")
    eta_L: tuple[float, ...] | None = sequence("angle", None, doc="left wing bias")

    def per_wing(self, name: str, side: str):
        """The sequence of ``name`` (omega, delta, eta) for wing ``side`` (R or L), or None."""
        own = getattr(self, f"{name}_{side}")
        return own if own is not None else getattr(self, name)

    def check(self) -> list[tuple[str, str]]:
        out = []
        for side in ("R", "L"):
            om = self.per_wing("omega", side)
            de = self.per_wing("delta", side)
            if om is None or de is None:
                continue
            n = max(len(om), len(de))
            for i in range(n):
                o, d = om[min(i, len(om) - 1)], de[min(i, len(de) - 1)]
                if o > 0 and not abs(d) < 0.5 * o:
                    own = getattr(self, f"delta_{side}") is not None
                    msg = f"cycle {i}: |delta| = {abs(d):g} rad/s must stay below omega/2 = {o / 2:g} rad/s"
                    out.append((f"delta_{side}" if own else "delta", msg))
                    break
        return out


@dataclass(frozen=True)
class Weights:
    """Bryson scales of the wingbeat controller's LQR (the largest acceptable error of each
    state and the largest acceptable command). Unset, each is scaled to the vehicle (its
    wingbeat period, inertia, weight and actuator authority; docs/theory/model.md, Sec. 12), so that
    the loop's dimensionless gains are the same whatever its size; set, it replaces that scale.
    Each is bounded far outside any vehicle's scale (a 1 km position error, a 1e-9 m one): a
    degenerate scale (1e30 m) squares to an LQR the Riccati solver never finishes, and is
    refused at load, naming the key."""

    position: float | None = quantity("length", None, doc="position error", gt=0, ge=1e-9, le=1e3)
    velocity: float | None = quantity("velocity", None, doc="velocity error", gt=0, ge=1e-9, le=1e3)
    heading: float | None = quantity(
        "angle", None, doc="heading error (about body x)", gt=0, ge=1e-9, le=2 * math.pi
    )
    tilt: float | None = quantity(
        "angle", None, doc="tilt error (about body y and z)", gt=0, ge=1e-9, le=2 * math.pi
    )
    rate: float | None = quantity("angular_rate", None, doc="body rate error", gt=0, ge=1e-9, le=1e5)
    integral: float | None = quantity(
        "number", None, doc="integral of the position error (m s)", gt=0, ge=1e-12, le=1e6
    )
    phase: float | None = quantity(
        "angle", None, doc="wing phase difference (rad of wingbeat phase)", gt=0, ge=1e-9, le=2 * math.pi
    )
    Fx: float | None = quantity("force", None, doc="lift increment command", gt=0, ge=1e-15, le=1e3)
    Fz: float | None = quantity(
        "force", None, doc="fore/aft force command (split cycle)", gt=0, ge=1e-15, le=1e3
    )
    Mx: float | None = quantity(
        "moment", None, doc="rolling (heading) moment command", gt=0, ge=1e-18, le=1e2
    )
    My: float | None = quantity("moment", None, doc="pitching moment command", gt=0, ge=1e-18, le=1e2)
    nu: float | None = quantity(
        "frequency", None, doc="differential frequency omega_R - omega_L command", gt=0, ge=1e-9, le=1e5
    )

    def overrides(self) -> dict[str, float]:
        """The scales set in the file (SI), by name."""
        return {k: v for k, v in ((f, getattr(self, f)) for f in self.__dataclass_fields__) if v is not None}


@dataclass(frozen=True)
class Tolerance:
    """What a mission allows before its flight is called ``degraded``."""

    position: float = quantity("length", 10e-3, doc="largest position error", gt=0, plausible=(1e-5, 1.0))
    attitude: float = quantity(
        "angle", math.radians(5.0), doc="largest attitude error", gt=0, plausible=(1e-4, math.radians(45.0))
    )
    rocking: float = quantity(
        "angle",
        math.radians(5.0),
        doc="largest attitude rocking within a wingbeat (peak to peak)",
        gt=0,
        plausible=(1e-4, math.radians(45.0)),
    )


@dataclass(frozen=True)
class Feedback:
    """Options of the feedback law."""

    integral: bool = boolean(True, doc="integrate the position errors")
    wind_trim: bool = boolean(
        True,
        doc="trim against the mission's steady wind (known before the flight; gusts and turbulence "
        "are not): the design model's loads at the velocity relative to the air",
    )
    disturbance_observer: bool | None = boolean(
        None,
        doc="estimate a steady unknown force and moment from the cycle means (on the design model) "
        "and cancel them: the moment through the inputs, the force by leaning into it in the reference "
        "(default: on for the flown design model, off for the simplified ones, which are tuned without it)",
    )


@dataclass(frozen=True)
class WingbeatSpec:
    """The per-wingbeat LQR with pseudoinverse allocation (paper Sec. VII, redesigned)."""

    controller: ClassVar[str] = "flapcli.control.wingbeat:WingbeatController"
    #: builds it (a function of spec and mission at the flight floor: it identifies the flown
    #: model by flying it on its periodic orbit)
    builder: ClassVar[str] = "flapcli.identify:design_wingbeat"
    needs_waypoints: ClassVar[bool] = True
    fixed_commands: ClassVar[bool] = False
    designed_by_flying: ClassVar[bool] = True
    type: Literal["wingbeat"] = choice("wingbeat", doc="per-wingbeat LQR and allocation (needs waypoints)")
    allocation: Literal["hover", "scheduled"] = choice(
        "hover", doc="pseudoinverse of the hover matrices, or a Newton step at the current inputs"
    )
    design_model: str = choice(
        "flown",
        options=DESIGN_MODELS,
        doc="model the gains, trim and allocation are designed on: the model flown (identified on its "
        "orbit), or the simplified model alone (the paper's robustness experiment)",
    )
    weights: Weights = nested(Weights, doc="Bryson scales of the LQR (default: scaled to the vehicle)")
    feedback: Feedback = nested(Feedback, doc="feedback options")
    tolerance: Tolerance = nested(Tolerance, doc="tracking errors beyond which the flight is degraded")
    phase_yaw: float | None = quantity(
        "moment_per_angle", None, doc="override of the identified yaw moment per rad of wing phase difference"
    )
    design_vehicle: Any = custom(
        None,
        doc="vehicle the controller is designed for (gains, trim, allocation, identification), a "
        "vehicle file (relative to the mission file) or an inline vehicle; the mission's vehicle is "
        "flown (default: the mission's vehicle)",
        example="path or mapping",
    )


CONTROLLER_SPECS: dict[str, type] = {"open_loop": OpenLoopSpec, "wingbeat": WingbeatSpec}


def _load(ref: str):
    module, _, name = ref.partition(":")
    return getattr(importlib.import_module(module), name)


def controller_class(spec) -> type:
    """The class implementing a controller spec (imported on first use)."""
    return _load(spec.controller)


def controller_builder(spec):
    """``build(spec, mission) -> controller``: the spec's builder, or its class's ``from_spec``."""
    if spec.builder:
        return _load(spec.builder)
    cls = controller_class(spec)
    return lambda spec, mission: cls.from_spec(spec, mission)
