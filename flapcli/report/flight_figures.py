"""Figures of a flight: position, attitude, wing motion, instantaneous forces, controls."""

from __future__ import annotations

import math

import numpy as np

from .figures import plt


def flight_figures(res):
    """Yield (name, figure) pairs for a FlightResult (drawing only)."""
    t = res.t
    cmd = res.commanded
    fig, axs = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    for i, (ax, lab) in enumerate(zip(axs, ("X (up)", "Y", "Z"), strict=True)):
        ax.plot(t, res.position[:, i] * 1e3, label="flown")
        key = ("X_cmd", "Y_cmd", "Z_cmd")[i]
        if key in cmd:
            ax.plot(t, np.asarray(cmd[key]) * 1e3, "--", label="commanded")
        ax.set_ylabel(f"{lab} [mm]")
        ax.grid(alpha=0.3)
    axs[0].legend(loc="best")
    axs[-1].set_xlabel("time [s]")
    fig.suptitle(f"Position ({res.status})")
    yield "position", fig

    e = np.rad2deg(res.euler)
    fig, axs = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    for i, (ax, lab) in enumerate(zip(axs, ("roll (about x)", "pitch", "yaw"), strict=True)):
        ax.plot(t, e[:, i], label="flown")
        key = ("roll_cmd_deg", "pitch_cmd_deg", "yaw_cmd_deg")[i]
        if key in cmd:
            ax.plot(t, cmd[key], "--", label="commanded")
        ax.set_ylabel(f"{lab} [deg]")
        ax.grid(alpha=0.3)
    axs[0].legend(loc="best")
    axs[-1].set_xlabel("time [s]")
    fig.suptitle("Attitude (Z-Y-X Euler)")
    yield "attitude", fig

    # wing motion and instantaneous forces, zoomed on the first few cycles
    ctl = res.controls_to_pandas()
    n_zoom = 4
    if len(ctl) > n_zoom:
        t_end = float(ctl["t_start"].iloc[n_zoom])
    else:
        t_end = t[-1]
    z = t <= t_end
    fig, axs = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    axs[0].plot(t[z] * 1e3, np.rad2deg(res.wing_phi[z, 0]), label="right")
    axs[0].plot(t[z] * 1e3, np.rad2deg(res.wing_phi[z, 1]), "--", label="left")
    axs[0].set_ylabel("stroke angle [deg]")
    axs[0].legend()
    for j, lab in enumerate(("Fx", "Fy", "Fz")):
        axs[1].plot(t[z] * 1e3, res.wrench[z, j] * 1e3, label=lab)
    axs[1].set_ylabel("force [mN]")
    axs[1].legend()
    for j, lab in enumerate(("Mx", "My", "Mz")):
        axs[2].plot(t[z] * 1e3, res.wrench[z, 3 + j] * 1e6, label=lab)
    axs[2].set_ylabel("moment [uN m]")
    axs[2].legend()
    axs[2].set_xlabel("time [ms]")
    for ax in axs:
        ax.grid(alpha=0.3)
    fig.suptitle(f"Wing motion and instantaneous loads, first {n_zoom} wingbeats")
    yield "wing_forces", fig

    if len(ctl):
        fig, axs = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
        axs[0].plot(ctl["t_start"], ctl["omega_R"] / (2 * math.pi), label="right")
        axs[0].plot(ctl["t_start"], ctl["omega_L"] / (2 * math.pi), "--", label="left")
        axs[0].set_ylabel("wingbeat frequency [Hz]")
        axs[0].legend()
        axs[1].plot(ctl["t_start"], ctl["delta_R"], label="right")
        axs[1].plot(ctl["t_start"], ctl["delta_L"], "--", label="left")
        axs[1].set_ylabel("split cycle delta [rad/s]")
        axs[2].plot(ctl["t_start"], ctl["eta_R"], label="right")
        axs[2].plot(ctl["t_start"], ctl["eta_L"], "--", label="left")
        axs[2].set_ylabel("bias eta [deg]")
        axs[2].set_xlabel("time [s]")
        for ax in axs:
            ax.grid(alpha=0.3)
        fig.suptitle("Per-wingbeat controls (Figs. 9-11)")
        yield "controls", fig

    if "X_cmd" in cmd:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
        ax.plot(res.position[:, 2] * 1e3, res.position[:, 1] * 1e3, res.position[:, 0] * 1e3, label="flown")
        ax.plot(
            np.asarray(cmd["Z_cmd"]) * 1e3,
            np.asarray(cmd["Y_cmd"]) * 1e3,
            np.asarray(cmd["X_cmd"]) * 1e3,
            "--",
            label="commanded",
        )
        ax.set_xlabel("Z [mm]")
        ax.set_ylabel("Y [mm]")
        ax.set_zlabel("X (up) [mm]")
        ax.legend()
        fig.suptitle("Trajectory (Fig. 6)")
        yield "trajectory", fig
