"""Was a flight healthy? A pure function of a :class:`~flapcli.sim.FlightResult` and the
controller's summary: no flying, no files.

A flight that finished (simulator status ``ok``) is ``degraded`` when any of these holds, each
with one warning line:

* a wingbeat-to-wingbeat limit cycle: ``limit_cycle_ratio`` (the mean of |omega_i -
  omega_(i-1)| over the second half of each wing's cycles, divided by the mean omega there, the
  larger of the two wings) above :data:`LIMIT_CYCLE_RATIO_MAX`. A smooth manoeuvre changes the
  frequency by far less per wingbeat (the fast mission: 2e-4); an alternating loop by percents;
* inputs at a limit (the allocation scaled a command down or an input sits on its bound) in
  more than :data:`SATURATED_FRACTION_MAX` of the wingbeats (``saturated_fraction``);
* a tracking error beyond what the mission allows: the largest position error or attitude
  error above ``controller.tolerance`` (``position``, ``attitude``; defaults
  :data:`DEFAULT_TOLERANCE`).

``diverged`` and ``interrupted`` flights keep their status; their warnings are still reported.
"""

from __future__ import annotations

import math

import numpy as np

from .specs import Tolerance

LIMIT_CYCLE_RATIO_MAX = 2e-3
SATURATED_FRACTION_MAX = 0.05
DEFAULT_TOLERANCE = {"position": Tolerance().position, "attitude": Tolerance().attitude}  # m, rad


def limit_cycle_ratio(cycles: list) -> float:
    """mean |omega_i - omega_(i-1)| / mean omega over the second half of each wing's
    complete cycles, the larger of the two wings (0 with fewer than three complete cycles)."""
    out = 0.0
    for side in (1, -1):
        om = np.array([c.omega for c in cycles if c.side == side and c.complete])
        om = om[len(om) // 2 :]
        if len(om) < 2 or not np.all(np.isfinite(om)) or np.mean(om) <= 0:
            continue
        out = max(out, float(np.mean(np.abs(np.diff(om))) / np.mean(om)))
    return out


def saturated_fraction(cycles: list) -> float:
    """Share of the controller's computations (wingbeats) with an input at a limit, from
    the ``saturated`` flag it reports per cycle (0 for a controller that reports none)."""
    flags = [c.controller["saturated"] for c in cycles if "saturated" in c.controller]
    return float(np.mean(flags)) if flags else 0.0


def assess(res, summary: dict | None = None) -> dict:
    """``status`` (``ok``, ``degraded``, ``diverged``, ``interrupted``), ``warnings`` (one
    line per cause), ``limit_cycle_ratio`` and ``saturated_fraction`` of a flight."""
    summary = summary or {}
    lcr = limit_cycle_ratio(res.cycles)
    sat = saturated_fraction(res.cycles)
    warnings = []
    if lcr > LIMIT_CYCLE_RATIO_MAX:
        warnings.append(
            f"wingbeat-to-wingbeat limit cycle: the frequency changes by {100 * lcr:.2g} % of omega "
            f"per wingbeat over the second half (limit_cycle_ratio {lcr:.3g} > {LIMIT_CYCLE_RATIO_MAX:g})"
        )
    if sat > SATURATED_FRACTION_MAX:
        warnings.append(
            f"inputs at a limit in {100 * sat:.3g} % of the wingbeats (more than "
            f"{100 * SATURATED_FRACTION_MAX:g} %)"
        )
    tol = dict(DEFAULT_TOLERANCE)
    tol.update(summary.get("tolerance") or {})
    err = summary.get("max_position_error_m")
    if err is not None and math.isfinite(err) and err > tol["position"]:
        warnings.append(
            f"tracking: position error up to {1e3 * err:.3g} mm, beyond the {1e3 * tol['position']:.3g} mm "
            "the mission allows (controller.tolerance.position)"
        )
    att = summary.get("max_attitude_error_deg")
    att_tol = math.degrees(tol["attitude"])
    if att is not None and math.isfinite(att) and att > att_tol:
        warnings.append(
            f"tracking: attitude error up to {att:.3g} deg, beyond the {att_tol:.3g} deg the mission "
            "allows (controller.tolerance.attitude)"
        )
    status = res.status
    if status == "ok" and warnings:
        status = "degraded"
    return {"status": status, "warnings": warnings, "limit_cycle_ratio": lcr, "saturated_fraction": sat}
