"""Controllers for missions (the flight floor: may identify truth-model effects by flying)."""

from __future__ import annotations

from .averaging import hover_frequency
from .control.open_loop import OpenLoop


def build_controller(mission):
    """The controller a mission asks for: open-loop trim by default, or the wingbeat
    controller with the phase loads identified on the mission's own aerodynamic model."""
    spec = mission.controller
    if spec.type == "open_loop":
        w0 = hover_frequency(mission.vehicle)
        return OpenLoop(
            omega_R=spec.per_wing("omega", "R") or (w0,),
            omega_L=spec.per_wing("omega", "L") or (w0,),
            delta_R=spec.per_wing("delta", "R") or (0.0,),
            delta_L=spec.per_wing("delta", "L") or (0.0,),
            eta_R=spec.per_wing("eta", "R") or (0.0,),
            eta_L=spec.per_wing("eta", "L") or (0.0,),
        )
    from .control.wingbeat import WingbeatController
    from .identify import phase_wrench_derivative

    pw = phase_wrench_derivative(mission.vehicle, settings=mission.settings)
    return WingbeatController.from_mission(mission, phase_wrench=pw)
