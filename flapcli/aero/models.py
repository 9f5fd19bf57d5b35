"""The registry of aerodynamic models a flight can use (a light table: names, kernel codes).

Each model is one entry here plus its branch in the flight kernel
(:func:`flapcli.dynamics.wrench_at`, dispatched on ``code``). Everything else is generic: the
stability derivatives of any model are central differences of its cycle-averaged wrench with
the body moving (:mod:`flapcli.stability`), zero without computation for models whose loads do
not depend on body motion.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AeroModel:
    """One aerodynamic model.

    Attributes
    ----------
    name : str
        Key in mission files (``simulation.model``) and design models.
    code : int
        Dispatch code of the flight kernel.
    description : str
        One line for the documentation.
    body_motion_loads : bool
        Whether the loads depend on the body's velocity and rates (nonzero stability
        derivatives, and the wing-phase loads a free body shows).
    within_wingbeat : bool
        Whether the loads vary within a wingbeat (False: each cycle's average is held).
    reference : bool
        The full model: what a flight's aerodynamic power is computed on, whichever model
        flew (:func:`flapcli.report.flight.flight_power_summary`).
    """

    name: str
    code: int
    description: str
    body_motion_loads: bool
    within_wingbeat: bool
    reference: bool = False


AERO_MODELS: dict[str, AeroModel] = {
    m.name: m
    for m in (
        AeroModel(
            "truth",
            0,
            "blade elements with flapping plus body translation and rotation (paper Sec. III.B)",
            body_motion_loads=True,
            within_wingbeat=True,
            reference=True,
        ),
        AeroModel(
            "quasi_steady",
            1,
            "the simplified instantaneous model: lift and drag per phidot^2 at the centre of pressure",
            body_motion_loads=False,
            within_wingbeat=True,
        ),
        AeroModel(
            "averaged",
            2,
            "each wing cycle's closed-form average, held over the cycle",
            body_motion_loads=False,
            within_wingbeat=False,
        ),
    )
}
