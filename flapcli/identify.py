"""Truth-model quantities that only a free flight reveals (used in controller design)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .analysis import stability_for_model
from .averaging import hover_frequency
from .control.open_loop import OpenLoop
from .errors import RunError
from .sim import InitialConditions, SimulationSettings, simulate
from .vehicle import Vehicle


def phase_wrench_derivative(
    vehicle: Vehicle, theta: float = 0.05, settings=None, stability=None
) -> np.ndarray:
    """d(cycle-mean wrench)/d(theta) (6,) (N or N m per rad): the persistent loads of a phase
    difference ``theta`` (right wing ahead of the left, rad of wingbeat phase) between
    otherwise trimmed wings.

    Out of phase, the wings' drag no longer cancels: the body rolls (about x) at the
    wingbeat, and with the flapping this rectifies into mean loads the cycle averages do not
    contain (docs/model.md, Sec. 12). Measured on the body-free model of ``settings`` (truth by default) from
    the cycle-mean wrench of the second and third wingbeats after the left wing is delayed by
    ``theta`` / omega0, less the stability derivatives' share of the body motion, by central
    difference in ``theta``. Table 2, truth model: dFy/dtheta ~ +5.4e-6 N/rad, dMz/dtheta ~
    +8.6e-7 N m/rad, dMx/dtheta ~ -1.5e-8 N m/rad; the differential frequency's direct
    effect dMz/d(omega_R - omega_L) is -1.4e-8 N m s/rad, so after two wingbeats the phase, not
    the frequency, is the yaw actuator, and of the opposite sign. Zero for the quasi-steady and
    averaged models.
    """
    w0 = hover_frequency(vehicle)
    # the vehicle's own numerics, not the mission's stop rules (its ground, its speed limit)
    st = replace(
        settings or SimulationSettings(), ground_altitude=None, max_speed=math.inf, max_tilt_deg=180.0
    )
    S = (stability or stability_for_model(vehicle, st.model)).matrix
    out = []
    for th in (theta, -theta):
        wl1 = 2 * math.pi * w0 / (2 * math.pi + th)
        res = simulate(vehicle, OpenLoop((w0,), (wl1, w0)), 4 * 2 * math.pi / w0, InitialConditions(), st)
        cyc = [c for c in res.wing_cycles(1) if c.mean_wrench is not None][1:3]
        if res.status != "ok" or len(cyc) < 2 or not np.all(np.isfinite([c.mean_wrench for c in cyc])):
            raise RunError(
                f"the identification flight of the wing-phase loads failed ({res.status}"
                f"{': ' + res.reason if res.reason else ''}); the vehicle may be outside the model's range"
            )
        loads = [c.mean_wrench - S @ np.r_[c.mean_state[3:6], c.mean_state[10:13]] for c in cyc]
        out.append(np.mean(loads, axis=0))
    return (out[0] - out[1]) / (2 * theta)
