"""Controllers for missions (the flight floor: may identify truth-model effects by flying)."""

from __future__ import annotations

from dataclasses import replace

from .averaging import hover_frequency
from .control.open_loop import OpenLoop


def build_controller(mission):
    """The controller a mission asks for: open-loop trim by default, or the wingbeat
    controller designed on ``controller.design_model``: ``flown`` (default) uses the flown
    model's stability derivatives, phase loads and effectiveness identified by flying it on its
    periodic orbit, and the trim on that orbit refined in a short closed-loop hover;
    ``quasi_steady`` and ``averaged`` the simplified model alone (no stability derivatives, no
    phase loads), while the flown model is still identified to report the spectral radius of
    the loop as it flies."""
    spec = mission.controller
    if spec["type"] == "open_loop":
        w0 = hover_frequency(mission.vehicle)
        return OpenLoop(
            omega_R=spec.get("omega_R", (w0,)),
            omega_L=spec.get("omega_L", (w0,)),
            delta_R=spec.get("delta_R", (0.0,)),
            delta_L=spec.get("delta_L", (0.0,)),
            eta_R=spec.get("eta_R", (0.0,)),
            eta_L=spec.get("eta_L", (0.0,)),
        )
    from .control.wingbeat import AeroModel, WingbeatController, hover_trim
    from .identify import aero_model, closed_loop_trim

    choice = spec.get("design_model", "flown")
    hp = hover_trim(mission.vehicle)
    trim = (hp.u, hp.P, hp.lower, hp.upper) if choice == "flown" else None
    flown = aero_model(mission.vehicle, mission.settings, trim=trim)
    design = flown if choice == "flown" else AeroModel.simplified(choice)
    ctl = WingbeatController.from_mission(mission, design_model=design, plant=flown)
    if trim is not None and mission.settings.model != "averaged":
        u = closed_loop_trim(ctl, mission.settings)
        if u is not None:
            flown = replace(flown, trim=u)
            ctl = WingbeatController.from_mission(mission, design_model=flown, plant=flown)
    return ctl
