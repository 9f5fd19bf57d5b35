"""Exporters for :class:`flapcli.averaging.DerivativesResult`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..averaging import DEFAULT_TIMING, INPUT_UNITS, INPUTS, PREV_INPUTS, DerivativesResult, Timing
from .io import atomic_savefig, atomic_write_json, atomic_write_records


def condition_numbers_of(res: DerivativesResult, timing: str, scales) -> tuple[float, float]:
    """(scaled, SI) condition numbers of B_A1 in ``timing`` (:func:`flapcli.analysis.condition_numbers`,
    the definition ``flapcli rank`` uses); ``scales`` is :func:`flapcli.analysis.input_output_scales`."""
    from ..analysis import condition_numbers

    ranges, out_scales = scales
    rng = np.array([ranges[i] for i in INPUTS])
    return condition_numbers(res.B_A1[timing]["closed_form"], rng, out_scales)


def derivatives_summary(
    res: DerivativesResult,
    timing: Timing = DEFAULT_TIMING,
    stability=None,
    power=None,
    scales=None,
    vehicle=None,
    trim=None,
) -> dict:
    """The JSON object of ``flapcli derivatives --json``; ``power`` (a
    :class:`flapcli.power.HoverPower`) adds the hover power, power loading, specific power and
    Reynolds number; ``scales`` (:func:`flapcli.analysis.input_output_scales`) the scaled
    condition number; ``vehicle`` the left wing's constants and the cg; ``trim`` (a
    :class:`flapcli.control.wingbeat.HoverTrim`) the closed-form hover trim, per wing."""
    out = res.to_dict(timing)
    if scales is not None:
        out["condition_number_scaled"] = condition_numbers_of(res, timing, scales)[0]
    if vehicle is not None:
        from ..aero.quasi_steady import QuasiSteadyConstants

        kl = QuasiSteadyConstants.of_wing(vehicle, -1)
        out["symmetric"] = vehicle.symmetric
        out["cg_m"] = list(vehicle.cg) if vehicle.cg is not None else [0.0, 0.0, 0.0]
        out["left_wing"] = {"IA_m4": kl.IA, "xcp_m": kl.xcp, "ycp_m": kl.ycp, "kL": kl.kL, "kD": kl.kD}
    if trim is not None:
        u = trim.u
        t = {name: float(x) for name, x in zip(INPUTS, u, strict=True)}
        t.update(
            frequency_R_hz=(trim.omega0 + u[2]) / (2 * np.pi),
            frequency_L_hz=(trim.omega0 + u[3]) / (2 * np.pi),
            eta_R_deg=float(np.rad2deg(u[4])),
            eta_L_deg=float(np.rad2deg(u[5])),
        )
        out["trim"] = t
        out["units"]["trim"] = "closed-form hover trim: delta, d_omega in rad/s about omega0, eta in rad"
    if power is not None:
        out.update(
            hover_power_W=power.hover_power_W,
            profile_power_W=power.profile_power_W,
            induced_power_W=power.induced_power_W,
            power_loading_N_per_W=power.power_loading_N_per_W,
            specific_power_W_per_kg=power.specific_power_W_per_kg,
            reynolds_number=power.reynolds_number,
            reynolds_mean_chord_m=power.mean_chord_m,
            reynolds_speed_m_s=power.reference_speed_m_s,
        )
        out["units"].update(
            hover_power_W="W: hover power of both wings, profile plus induced (closed forms)",
            profile_power_W="W: profile power of both wings at hover (drag of the wings), closed form",
            induced_power_W="W: induced power at hover, k m g sqrt(m g / (2 rho Phi R^2)), Phi = 2 rad",
            power_loading_N_per_W="N/W: weight / hover power",
            specific_power_W_per_kg="W/kg: hover power / mass",
            reynolds_number="1: mean chord (area / span) at the centre of pressure, at ycp 2 omega0 / pi",
        )
    if stability is not None:
        out.update(stability.to_dict())
    return out


def stability_records(stability) -> list[dict]:
    """stability.csv: one row per output, the derivatives by u, v, w, p, q, r, and the units of
    the row's entries (``unit_uvw`` per m/s, ``unit_pqr`` per rad/s)."""
    rows = stability.records()
    for r in rows:
        u = "N" if r["output"].startswith("F") else "N m"
        r["unit_uvw"], r["unit_pqr"] = f"{u}/(m/s)", f"{u}/(rad/s)"
    return rows


def derivatives_figure(res: DerivativesResult, timing: Timing, scales):
    """The B_A1 and B_A2 heat maps of ``timing`` (``B_A1.png``): each entry coloured by the
    share of its output's scale that the input's range produces; ``scales`` is
    :func:`flapcli.analysis.input_output_scales` of the vehicle."""
    from .figures import control_matrix_heatmap, user_text

    ranges, out_scales = scales
    panels = [
        (f"$B_{{A1}}$ ({timing} timing)", res.B_A1[timing]["closed_form"], INPUTS),
        (
            r"$B_{A2} = \partial G / \partial \eta_{\mathrm{prev}}$",
            res.B_A2[timing]["closed_form"],
            PREV_INPUTS,
        ),
    ]
    return control_matrix_heatmap(
        [
            (n, B, ins, np.array([ranges[i] for i in ins]), tuple(INPUT_UNITS[i] for i in ins))
            for n, B, ins in panels
        ],
        out_scales,
        f"{user_text(res.vehicle_name)}: control derivatives at hover "
        rf"($\omega_0$ = {res.omega0:.2f} rad/s = {res.hover_frequency_hz:.2f} Hz)",
    )


def write_derivatives(
    folder: Path,
    res: DerivativesResult,
    timing: str,
    stability=None,
    scales=None,
    power=None,
    formats: tuple[str, ...] = ("png",),
    vehicle=None,
    trim=None,
) -> dict:
    """Write derivatives.csv, summary.json, the B_A1/B_A2 figure (and stability.csv).

    ``scales`` is :func:`flapcli.analysis.input_output_scales` of the vehicle (the figure
    colours entries by the share of their output's scale that the input's range produces);
    ``power`` (:class:`flapcli.power.HoverPower`) adds its numbers to summary.json; ``formats``
    the figure's formats."""
    from .figures import close

    other = "realizable" if timing == "paper" else "paper"
    atomic_write_records(folder / "derivatives.csv", res.records(timing) + res.records(other))
    summary = derivatives_summary(res, timing, stability, power, scales, vehicle, trim)
    atomic_write_json(folder / "summary.json", summary)
    if scales is not None:
        fig = derivatives_figure(res, timing, scales)
        atomic_savefig(folder / "B_A1.png", fig, formats)
        close(fig)
    if stability is not None:
        atomic_write_records(folder / "stability.csv", stability_records(stability))
    return summary


def format_matrix(B: np.ndarray, rows, cols, digits: int = 5, round_off: float = 0.0) -> list[list[str]]:
    """Rows of a matrix for the terminal: the row name, then each entry in engineering notation
    (an SI prefix on the entry, ``1.1705 µ``; the unit is in the table's headers). Entries
    below ``round_off`` times their row's largest are shown as ``~0``."""
    from .fmt import eng_prefix

    out = []
    for i, r in enumerate(rows):
        big = float(np.max(np.abs(B[i]))) if B.shape[1] else 0.0
        cells = ["~0" if v != 0 and abs(v) < round_off * big else eng_prefix(float(v), digits) for v in B[i]]
        out.append([r, *cells])
    return out
