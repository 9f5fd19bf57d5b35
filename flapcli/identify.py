"""Truth-model quantities that only a free flight reveals (used in controller design)."""

from __future__ import annotations

import math

from .averaging import hover_frequency
from .control.open_loop import OpenLoop
from .sim import InitialConditions, SimulationSettings, simulate
from .vehicle import Vehicle


def phase_yaw_derivative(vehicle: Vehicle, theta: float = 0.05, settings=None) -> float:
    """dMz/d(theta) (N m per rad): the persistent yaw moment of a phase difference ``theta``
    (right wing ahead of the left, rad of wingbeat phase) between otherwise trimmed wings.

    Out of phase, the wings' drag no longer cancels: the body rolls (about x) at the
    wingbeat, and with the flapping this rectifies into a mean moment about z (MODEL.md). It
    is measured on the truth model, body free, from the cycle-mean Mz of the second wingbeat
    after the left wing is delayed by ``theta`` / omega0 (before the body rates build up), by
    central difference in ``theta``. Table 2: about +8.6e-7 N m/rad, against the direct effect
    of the differential frequency dMz/d(omega_R - omega_L) = -1.4e-8 N m s/rad: the phase term
    dominates after two wingbeats.
    """
    w0 = hover_frequency(vehicle)
    st = settings or SimulationSettings()
    out = []
    for th in (theta, -theta):
        wl1 = 2 * math.pi * w0 / (2 * math.pi + th)
        res = simulate(vehicle, OpenLoop((w0,), (wl1, w0)), 3 * 2 * math.pi / w0, InitialConditions(), st)
        cyc = [c for c in res.cycles if c["side"] == 1 and "mean_wrench" in c]
        out.append(cyc[1]["mean_wrench"][5])
    return (out[0] - out[1]) / (2 * theta)
