"""Controllers for missions (the flight floor: may identify truth-model effects by flying)."""

from __future__ import annotations

from .averaging import hover_frequency
from .control.open_loop import OpenLoop


def build_controller(mission):
    """The controller a mission asks for: open-loop trim by default, or the wingbeat
    controller designed on ``controller.design_model``: ``flown`` (default) uses the flown
    model's stability derivatives, the phase loads identified by flying it and the trim on its
    periodic orbit;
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
    from .identify import aero_model

    choice = spec.get("design_model", "flown")
    hp = hover_trim(mission.vehicle)
    trim = (hp.u, hp.P, hp.lower, hp.upper) if choice == "flown" else None
    flown = aero_model(mission.vehicle, mission.settings, trim=trim)
    design = flown if choice == "flown" else AeroModel.simplified(choice)
    return WingbeatController.from_mission(mission, design_model=design, plant=flown)
