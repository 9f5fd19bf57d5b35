"""The one registry of every column and JSON key flapcli writes: its unit and meaning.

Each run folder gets a ``columns.json`` sidecar (written by
:meth:`flapcli.report.io.Manifest.finish` when the manifest is closed) with the unit and
meaning of every column of its CSV files and every key of its JSON files, looked up here;
docs/reference/outputs.md is generated from the same registry (:func:`markdown`), and a test
compares both with what the writers write.

Patterns name families of columns with placeholders: ``{scheme}`` (sccpfm, bobweight, bias),
``{axis}`` (Fx ... Mz), ``{force}`` (Fx, Fy, Fz), ``{moment}`` (Mx, My, Mz), ``{i}`` (a
number), ``{path}`` (a swept or optimised dotted path, in the SI unit of its kind), ``{metric}``
(a metric column, in its own unit: see results.csv), ``{status}`` and ``*`` (any key below).
Nested JSON keys are joined with dots, the items of a list of objects with ``[]``. Units are SI
(or what the name says: ``_deg``, ``_hz``); ``1`` is a dimensionless number, ``count`` a whole
number, ``text`` and ``bool`` what they say.
"""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path

from ..study.metrics import metric_columns as declared_metric_columns

#: (pattern, unit, meaning)
Entry = tuple[str, str, str]

SIDE = "R the right wing, L the left"
MATRIX_UNIT = "N or N m per rad/s or rad"

#: The place of a file's entries that holds the metric columns of a design (results.csv): each
#: metric declares its columns once, in :mod:`flapcli.study.metrics`; :func:`entries` reads them.
METRIC_COLUMNS_HERE: Entry = ("{metric columns}", "", "")


def metric_columns() -> tuple[Entry, ...]:
    """(name, unit, meaning) of every metric column the metric registry declares."""
    return tuple((c.name, c.unit, c.meaning) for c in declared_metric_columns())


_DESIGN = (
    ("design_index", "count", "the design's place in the sweep (0 first)"),
    ("design_id", "text", "stable hash of the design's parameter values"),
    ("status", "text", "ok, invalid or failed: whether the design could be evaluated"),
    ("reason", "text", "why a design is invalid or failed"),
)

_STATS = (
    ("quantity", "text", "a swept parameter or a metric column"),
    ("kind", "text", "parameter, metric or fraction (fly_fraction_{status}: the share of the flights)"),
    ("n", "count", "designs with status ok and a finite value (a fraction: the flights)"),
    ("mean", "{quantity}", "mean (the quantity's SI unit, as in results.csv; a fraction: the share)"),
    ("std", "{quantity}", "standard deviation (n - 1)"),
    ("min", "{quantity}", "smallest value"),
    ("p5", "{quantity}", "5th percentile"),
    ("p50", "{quantity}", "median"),
    ("p95", "{quantity}", "95th percentile"),
    ("max", "{quantity}", "largest value"),
    ("corr_{path}", "1", "Pearson correlation with the parameter (empty for a constant quantity)"),
)

_FLY_SUMMARY = (
    ("status", "text", "ok, degraded, diverged or interrupted"),
    ("reason", "text", "why the flight stopped early (empty when it did not)"),
    ("warnings", "text", "one line per cause of a degraded status"),
    ("partial", "bool", "the flight stopped before its end"),
    ("model", "text", "aerodynamic model flown"),
    ("simulated_time_s", "s", "time flown"),
    ("wall_time_s", "s", "wall time of the flight loop"),
    ("real_time_factor", "1", "simulated time / wall time"),
    ("cycles", "count", "complete right-wing cycles (wingbeats)"),
    ("cycles_left", "count", "complete left-wing cycles (not cycles remaining; see cycles_left_wing)"),
    ("cycles_right_wing", "count", "complete right-wing cycles (= cycles)"),
    ("cycles_left_wing", "count", "complete left-wing cycles (= cycles_left)"),
    ("final_position_m", "m", "inertial position X (up), Y, Z at the end"),
    ("final_attitude_deg", "deg", "inertial Z-Y-X Euler angles roll, pitch, yaw at the end"),
    ("final_heading_deg", "deg", "heading about inertial X of the last wingbeat's mean attitude"),
    ("final_tilt_deg", "deg", "tilts about body y (fore/aft), body z (sideways) of the last wingbeat's mean"),
    ("max_abs_bias_deg", "deg", "largest |bias| commanded"),
    ("rms_position_error_m", "m", "rms position error (flown - commanded)"),
    ("max_position_error_m", "m", "largest position error"),
    ("final_position_error_m", "m", "distance from the last waypoint at the end"),
    ("trim_frequency_hz", "Hz", "the trim solve's hover frequency"),
    ("mean_frequency_hz", "Hz", "mean commanded frequency over the first second"),
    ("max_attitude_error_deg", "deg", "largest attitude error of the cycle means"),
    ("allocation", "text", "hover or scheduled"),
    ("design_model", "text", "flown, quasi_steady or averaged"),
    ("closed_loop_spectral_radius", "1", "spectral radius of the loop as flown"),
    ("designed_spectral_radius", "1", "spectral radius of the loop on its design model"),
    ("tolerance.position", "m", "position error beyond which the flight is degraded"),
    ("tolerance.attitude", "rad", "attitude error beyond which the flight is degraded"),
    (
        "tolerance.rocking",
        "rad",
        "within-wingbeat attitude rocking (peak to peak) beyond which it is degraded",
    ),
    ("limit_cycle_ratio", "1", "mean |omega_i - omega_(i-1)| / mean omega over the second half"),
    (
        "limit_cycle_coherence",
        "1",
        "largest autocorrelation of the second half's wingbeat frequency at a shift of 2 to 32 wingbeats",
    ),
    ("saturated_fraction", "1", "share of the wingbeats with an input at a limit"),
    (
        "max_phase_difference_rad",
        "rad",
        "largest |cycle-mean wing phase difference right - left| (wrapped to pi; beyond pi/2 out of phase)",
    ),
    ("max_rocking_deg", "deg", "largest within-wingbeat attitude rocking, peak to peak (nan: not measured)"),
    ("mean_aero_power_W", "W", "mean power the flapping supplies (truth model, after the fact)"),
    ("aero_energy_J", "J", "work of the flapping over the flight"),
    ("mean_aero_power_into_air_W", "W", "mean power delivered to the air"),
    ("aero_power_model", "text", "model of the power figures (truth)"),
    ("aero_power_integration", "text", "how the power was integrated (in the loop, or after the flight)"),
    ("aero_power_note", "text", "when the flight flew another model"),
    ("out_dir", "text", "the report folder (flapcli fly --json only)"),
    ("environment.wind", "m/s", "steady wind, inertial X (up), Y, Z (a mission with environment:)"),
    ("environment.gusts[].start", "s", "when the gust begins"),
    ("environment.gusts[].duration", "s", "how long it lasts"),
    ("environment.gusts[].velocity", "m/s", "its peak air velocity, inertial X, Y, Z"),
    ("environment.gusts[].shape", "text", "one_minus_cosine or step"),
    ("environment.turbulence.intensity", "m/s", "standard deviation of each inertial component"),
    ("environment.turbulence.length_scale", "m", "turbulence length scale L"),
    ("environment.turbulence.seed", "count", "seed of the turbulence"),
    ("environment.turbulence.correlation_time_s", "s", "L / max(|wind|, intensity)"),
    ("environment.turbulence.grid_step_s", "s", "time step of the turbulence drawn before the flight"),
    ("sensors.position_noise", "m", "noise on each position component read (a mission with sensors:)"),
    ("sensors.velocity_noise", "m/s", "noise on each body velocity component read"),
    ("sensors.attitude_noise", "rad", "noise on the attitude read (about each body axis)"),
    ("sensors.rate_noise", "rad/s", "noise on each body rate read"),
    ("sensors.delay_cycles", "count", "wingbeats between a measurement and its use"),
    ("sensors.seed", "count", "seed of the noise"),
    ("sensors.filter", "bool", "the cycle means read were filtered (a Kalman filter per wingbeat)"),
    ("sensors.readings", "count", "cycle means the controller read (right wing)"),
)

_ATTAINABLE = (
    ("attainable[].axis", "text", "wrench axis"),
    ("attainable[].sign", "1", "+1 or -1: the direction along the axis"),
    ("attainable[].max_pinv", "N or N m (unit)", "largest increment with pseudoinverse allocation"),
    ("attainable[].max_optimal", "N or N m (unit)", "largest increment with any allocation (linear program)"),
    ("attainable[].saturates_first", "text", "input that saturates first (pseudoinverse)"),
    ("attainable[].unit", "text", "unit of max_pinv and max_optimal"),
)

_RANK_SCHEME = (
    ("inputs", "text", "the scheme's inputs"),
    ("input_units", "text", "their units"),
    ("rank", "count", "rank of the scaled matrix"),
    ("singular_values", "mixed SI", "singular values of the matrix in SI units (depend on the units)"),
    ("singular_values_scaled", "1", "singular values, inputs over their ranges, outputs over their scales"),
    ("condition_number", "1", "condition number in SI units"),
    ("condition_number_scaled", "1", "condition number of the scaled matrix (as flapcli derivatives)"),
    ("uncontrollable_directions", "text", "wrench directions the scheme cannot produce"),
    ("hover_controllability_rank", "count", "Kalman rank of the 12-state hover model"),
    ("gramian_min_eig", "1", "smallest eigenvalue of the scaled 0.5 s controllability Gramian"),
    ("uncontrollable_modes", "1/s", "[real, imaginary] of the hover modes it cannot move"),
    *_ATTAINABLE,
    ("persistent.rank", "count", "rank of the bias held cycle after cycle (B_A1 + B_A2)"),
    ("persistent.singular_values_scaled", "1", "its scaled singular values"),
    ("persistent.uncontrollable_directions", "text", "what the held bias cannot produce"),
    ("persistent.hover_controllability_rank", "count", "Kalman rank with the held bias"),
    ("persistent.gramian_min_eig", "1", "smallest scaled Gramian eigenvalue with the held bias"),
    ("five_dof.commands", "text", "the paper's 5-DOF commands (no Fy)"),
    ("five_dof.hover_controllability_rank", "count", "Kalman rank of the 5-DOF use"),
    ("five_dof.gramian_min_eig", "1", "its smallest scaled Gramian eigenvalue"),
    ("five_dof.uncontrollable_modes", "1/s", "[real, imaginary] of the modes it cannot move"),
)

_MANIFEST = (
    ("flapcli_version", "text", "flapcli's version"),
    ("git_revision", "text", "git revision of the source (-dirty when modified)"),
    ("command", "text", "the command"),
    ("argv", "text", "the command line"),
    ("cwd", "text", "the working folder"),
    ("inputs.*", "text", "the files and options given (paths, option values)"),
    ("config_si.*", "SI", "the resolved configuration in SI (keys as in docs/reference/configuration.md)"),
    ("config_units", "text", "what config_si's units are"),
    ("seeds.*", "count", "random seeds"),
    ("versions.*", "text", "library versions"),
    ("platform.*", "text", "operating system, machine, processor, cores"),
    ("started", "text", "start (ISO 8601, UTC)"),
    ("finished", "text", "end (ISO 8601, UTC)"),
    ("status", "text", "running, complete, failed, interrupted, or the flight's status"),
    ("partial", "bool", "the folder holds a partial run"),
    ("reason", "text", "why a run failed, stopped or was interrupted"),
    ("timings_s.*", "s", "wall time of each stage"),
    ("files", "text", "the files of the run"),
    ("notes", "text", "notes (files read from outside the folder, late stops)"),
    ("warnings", "text", "a flight's warnings"),
    ("stage", "text", "what a flight run was doing last"),
    ("sweep_hash", "text", "hash of the resolved sweep configuration (checked by --resume)"),
    ("designs_total", "count", "designs of the sweep"),
    ("designs_skipped_on_resume", "count", "designs already in results.csv"),
    ("designs_evaluated_this_run", "count", "designs evaluated by this run"),
    ("optimize_status", "text", "optimal, not_converged or infeasible"),
    ("method", "text", "the optimisation method used"),
    ("evaluations", "count", "designs evaluated"),
)

#: (command, file) -> entries. Command "*" applies to every command's folder.
FILES: dict[tuple[str, str], tuple[Entry, ...]] = {
    ("*", "manifest.json"): _MANIFEST,
    ("derivatives", "derivatives.csv"): (
        ("output", "text", "wrench component Fx ... Mz (body frame)"),
        ("input", "text", "input: delta_R/L, d_omega_R/L, eta_R/L, eta_prev_R/L"),
        ("closed_form", "(unit)", "derivative, closed form (in the row's unit column)"),
        ("numerical", "(unit)", "derivative, numerical averaging and central differences"),
        ("abs_diff", "(unit)", "|closed_form - numerical|"),
        ("rel_diff", "1", "abs_diff / |closed_form| (the row's largest for a structural zero)"),
        ("unit", "text", "unit of the row's derivatives: N or N m per rad/s or rad"),
        ("structural_zero", "bool", "the closed form is zero (below 1e-12 of its row)"),
        ("timing", "text", "bias timing: realizable (flown) or paper"),
    ),
    ("derivatives", "stability.csv"): (
        ("output", "text", "wrench component Fx ... Mz (body frame)"),
        ("{uvw}", "(unit_uvw)", "derivative by the body velocity u, v or w"),
        ("{pqr}", "(unit_pqr)", "derivative by the body rate p, q or r"),
        ("unit_uvw", "text", "unit of the row's u, v, w columns: N or N m per m/s"),
        ("unit_pqr", "text", "unit of the row's p, q, r columns: N or N m per rad/s"),
    ),
    ("derivatives", "summary.json"): (
        ("vehicle", "text", "vehicle name"),
        ("timing", "text", "bias timing of B_A1, B_A2 and rank (realizable by default)"),
        ("omega0_rad_s", "rad/s", "hover frequency"),
        ("hover_frequency_hz", "Hz", "hover frequency"),
        ("IA_m4", "m^4", "second moment of one wing's area (the right wing's)"),
        ("xcp_m", "m", "chordwise centre of pressure (the right wing's)"),
        ("ycp_m", "m", "spanwise centre of pressure (the right wing's)"),
        ("symmetric", "bool", "the left wing is the mirror image of the right about the CG"),
        ("cg_m", "m", "centre of mass x, y, z from the body box's centre"),
        ("left_wing.IA_m4", "m^4", "second moment of the left wing's area"),
        ("left_wing.xcp_m", "m", "the left wing's chordwise centre of pressure"),
        ("left_wing.ycp_m", "m", "the left wing's spanwise centre of pressure"),
        ("left_wing.kL", "N s^2/rad^2", "the left wing's lift constant"),
        ("left_wing.kD", "N s^2/rad^2", "the left wing's drag constant"),
        ("trim.delta_R", "rad/s", "closed-form hover trim: the right wing's split cycle"),
        ("trim.delta_L", "rad/s", "closed-form hover trim: the left wing's split cycle"),
        ("trim.d_omega_R", "rad/s", "closed-form hover trim: the right wing's frequency about omega0"),
        ("trim.d_omega_L", "rad/s", "closed-form hover trim: the left wing's frequency about omega0"),
        ("trim.eta_R", "rad", "closed-form hover trim: the right wing's bias"),
        ("trim.eta_L", "rad", "closed-form hover trim: the left wing's bias"),
        ("trim.frequency_R_hz", "Hz", "the right wing's trim frequency"),
        ("trim.frequency_L_hz", "Hz", "the left wing's trim frequency"),
        ("trim.eta_R_deg", "deg", "the right wing's trim bias"),
        ("trim.eta_L_deg", "deg", "the left wing's trim bias"),
        ("kL", "N s^2/rad^2", "lift constant (also kL_N_s2)"),
        ("kD", "N s^2/rad^2", "drag constant (also kD_N_s2)"),
        ("kL_N_s2", "N s^2/rad^2", "lift constant"),
        ("kD_N_s2", "N s^2/rad^2", "drag constant"),
        ("rank", "count", "rank of B_A1 in SI (singular values above rank_rtol x largest)"),
        ("rank_rtol", "1", "rank tolerance"),
        ("singular_values", "mixed SI", "singular values of B_A1 in SI units"),
        ("condition_number", "1", "condition number of B_A1 in SI units"),
        ("condition_number_scaled", "1", "condition number of B_A1 scaled (as flapcli rank)"),
        ("rows", "text", "row names of the matrices (Fx ... Mz; N, N m)"),
        ("columns", "text", "column names of B_A1 (rad/s: delta, d_omega; rad: eta)"),
        ("columns_B_A2", "text", "column names of B_A2 (rad)"),
        ("B_A1", MATRIX_UNIT, "B_A1 = dG/du, closed form, this timing (row per column)"),
        ("B_A2", "N or N m per rad", "B_A2 = dG/d(eta_prev), closed form, this timing"),
        ("B_A1_numerical", MATRIX_UNIT, "B_A1 by numerical averaging"),
        ("B_A2_numerical", "N or N m per rad", "B_A2 by numerical averaging"),
        ("B_A1_{timing}", MATRIX_UNIT, "B_A1 in the paper or realizable timing"),
        ("B_A2_{timing}", "N or N m per rad", "B_A2 in the paper or realizable timing"),
        ("rank_realizable", "count", "rank of B_A1, realizable timing"),
        ("singular_values_realizable", "mixed SI", "its singular values"),
        ("max_rel_diff", "1", "largest relative difference closed form - numerical, this timing"),
        ("max_rel_diff_realizable", "1", "the same, realizable timing"),
        ("units.*", "text", "what the units of the entries are"),
        ("hover_power_W", "W", "hover power of both wings: profile plus induced"),
        ("profile_power_W", "W", "profile power of both wings at hover"),
        ("induced_power_W", "W", "induced power at hover"),
        ("power_loading_N_per_W", "N/W", "weight / hover power"),
        ("specific_power_W_per_kg", "W/kg", "hover power / mass"),
        ("reynolds_number", "1", "mean-chord Reynolds number"),
        ("reynolds_mean_chord_m", "m", "its mean chord (area / span)"),
        ("reynolds_speed_m_s", "m/s", "its speed (ycp 2 omega0 / pi)"),
        ("stability", "N or N m per m/s or rad/s", "stability derivatives (rows Fx..Mz, columns u..r)"),
        ("stability_rows", "text", "their rows"),
        ("stability_columns", "text", "their columns (u, v, w in m/s; p, q, r in rad/s)"),
    ),
    ("rank", "rank.csv"): (
        ("scheme", "text", "actuation scheme"),
        ("index", "count", "index of the singular value (0: the largest)"),
        ("singular_value", "mixed SI", "singular value of the matrix in SI units"),
        ("singular_value_scaled", "1", "singular value of the scaled matrix"),
        ("rank", "count", "rank of the scaled matrix"),
        ("condition_number", "1", "condition number in SI units"),
        ("condition_number_scaled", "1", "condition number of the scaled matrix"),
        ("hover_controllability_rank", "count", "Kalman rank of the 12-state hover model"),
        ("gramian_min_eig", "1", "smallest eigenvalue of the scaled 0.5 s Gramian"),
        ("uncontrollable_directions", "text", "wrench directions the scheme cannot produce"),
    ),
    ("rank", "summary.json"): (
        *((f"{{scheme}}.{k}", u, m) for k, u, m in _RANK_SCHEME),
        ("hover_modes", "1/s", "[real, imaginary] of the open-loop hover modes"),
        ("unstable_modes", "1/s", "the unstable open-loop hover modes (an empty list: none)"),
        ("unstable_modes[].eigenvalue", "1/s", "[real, imaginary] of an unstable mode"),
        ("unstable_modes[].doubling_time_s", "s", "its doubling time"),
        ("rank_rtol", "1", "rank tolerance (relative to the largest scaled singular value)"),
        ("timing", "text", "bias timing of B_A1"),
        ("stability", "N or N m per m/s or rad/s", "stability derivatives used (rows Fx..Mz, columns u..r)"),
        ("explanation", "text", "the numbers in words"),
    ),
    ("fly", "timeseries.csv"): (
        ("time", "s", "time"),
        ("{XYZ}", "m", "inertial position (X up)"),
        ("V{XYZ}", "m/s", "inertial velocity"),
        ("{uvw}", "m/s", "body-frame velocity"),
        ("roll_deg", "deg", "inertial Z-Y-X Euler roll: about body x; the heading when level"),
        ("pitch_deg", "deg", "inertial Z-Y-X Euler pitch: tilt about inertial Y (body y at zero heading)"),
        ("yaw_deg", "deg", "inertial Z-Y-X Euler yaw: tilt about inertial Z (body z at zero heading)"),
        ("{pqr}", "rad/s", "body rates"),
        ("phi_{side}_deg", "deg", f"stroke angle ({SIDE})"),
        ("{force}", "N", "aerodynamic force, body frame"),
        ("{moment}", "N m", "aerodynamic moment about the CG, body frame"),
        ("{XYZ}_cmd", "m", "commanded position"),
        ("{euler}_cmd_deg", "deg", "commanded Z-Y-X Euler angle"),
        ("{XYZ}_meas", "m", "position the controller read (cycle mean, with the sensors' noise and delay)"),
        ("{uvw}_meas", "m/s", "body velocity the controller read"),
        ("{euler}_meas_deg", "deg", "Z-Y-X Euler angle of the attitude the controller read"),
        ("{pqr}_meas", "rad/s", "body rates the controller read"),
    ),
    ("fly", "controls.csv"): (
        ("cycle", "count", "wingbeat (the right wing's cycle index, paired with the left's)"),
        ("t_start", "s", "start of the right wing's cycle"),
        ("t_start_L", "s", "start of the left wing's cycle"),
        ("omega_{side}", "rad/s", f"commanded wingbeat frequency ({SIDE})"),
        ("frequency_{side}_hz", "Hz", "commanded wingbeat frequency"),
        ("delta_{side}", "rad/s", "commanded split-cycle parameter"),
        ("eta_{side}", "deg", "commanded bias (degrees, although the name does not say it)"),
        ("complete", "bool", "the right wing's cycle ran to its end"),
        ("aero_power_W", "W", "both wings' flapping power, mean over the cycle (truth model; else empty)"),
        ("{force}_des", "N", "desired cycle-mean force the controller allocated (Fy: not commanded, 0)"),
        ("{moment}_des", "N m", "desired cycle-mean moment (Mz: that of the frequency and the phase)"),
        ("Mz_frequency", "N m", "yawing moment of the commanded differential frequency"),
        ("nu_des", "rad/s", "commanded differential frequency omega_R - omega_L"),
        ("saturation_primary", "1", "scale of the altitude and attitude commands (1: not scaled)"),
        ("saturation_secondary", "1", "scale of the force commands (1: not scaled)"),
        ("saturated", "1", "1 when an input was at a limit in this wingbeat"),
        ("phase_difference_rad", "rad", "wing phase difference right - left at the computation"),
    ),
    ("fly", "summary.json"): _FLY_SUMMARY,
    ("sweep", "results.csv"): (
        *_DESIGN[:2],
        ("{path}", "{path}", "swept parameter"),
        *_DESIGN[2:],
        METRIC_COLUMNS_HERE,
    ),
    ("sweep", "statistics.csv"): _STATS,
    ("sweep", "sensitivity.csv"): (
        ("metric", "text", "metric column"),
        ("parameter", "text", "swept parameter"),
        ("S1", "1", "first-order Sobol' index"),
        ("S1_conf", "1", "its 95 % half-width: Student t (jackknife) over independent scrambled replicates"),
        ("ST", "1", "total Sobol' index"),
        ("ST_conf", "1", "its 95 % half-width: Student t (jackknife) over independent scrambled replicates"),
    ),
    ("sweep", "summary.json"): (
        ("designs", "count", "designs in results.csv"),
        ("status_counts.{status}", "count", "designs of each status"),
        ("elapsed_s", "s", "evaluation time of this run"),
        ("designs_per_second", "1/s", "designs evaluated per second"),
        ("workers", "count", "local worker processes"),
        ("dask", "text", "the Dask scheduler, if any"),
        ("results", "text", "path of results.csv"),
        ("best_worst[].metric", "text", "metric column (smallest and largest, not best and worst)"),
        ("best_worst[].min", "{metric}", "its smallest value (the metric's unit)"),
        ("best_worst[].max", "{metric}", "its largest value"),
        ("best_worst[].min_design", "text", "design_id of the smallest"),
        ("best_worst[].max_design", "text", "design_id of the largest"),
        (
            "best_worst[].min_ties",
            "count",
            "designs sharing the smallest (the lowest parameter values named)",
        ),
        ("best_worst[].max_ties", "count", "designs sharing the largest (the lowest parameter values named)"),
        ("best_worst[].min_parameters.{path}", "{path}", "parameter values of the smallest"),
        ("best_worst[].max_parameters.{path}", "{path}", "parameter values of the largest"),
        ("plotted_metrics", "text", "the metrics drawn"),
        ("subsample.designs", "count", "designs of a large sweep's random subsample (figures, statistics)"),
        ("subsample.seed", "count", "the seed of that subsample"),
        ("subsample.used_for", "text", "what is drawn from the subsample"),
        ("constant_metrics", "text", "metrics constant over the designs (not drawn)"),
        *((f"statistics[].{k}", u, m) for k, u, m in _STATS),
        ("fly_design", "text", "each (a controller designed per design) or nominal (one, for the base)"),
        ("flights", "count", "flights with a fly_status"),
        ("flights_per_second", "1/s", "flights of this run per second of its evaluation (design included)"),
        ("seconds_per_flight", "s", "seconds of evaluation per flight of this run"),
        ("nominal_design_s", "s", "seconds of the nominal controller design (fly_design: nominal)"),
        ("fly_status_counts.*", "count", "flights of each fly_status"),
        (
            "fly_status_fractions.*",
            "1",
            "share of the flights of each fly_status (ok, degraded, diverged ...)",
        ),
        (
            "tracking_percentiles.{metric}.p{i}",
            "{metric}",
            "percentile of a tracking error over finished flights",
        ),
        ("tolerance.position_m", "m", "the flown mission's position tolerance"),
        ("tolerance.attitude_deg", "deg", "the flown mission's attitude tolerance"),
        ("sensitivity.samples", "count", "Sobol' base sample N"),
        ("sensitivity.evaluations", "count", "designs of the Saltelli design"),
        ("sensitivity.parameters", "text", "parameters"),
        ("sensitivity.files", "text", "files written"),
        ("sensitivity.constant_metrics", "text", "metrics with no variance (indices 0)"),
        ("sensitivity.undefined_metrics", "text", "metrics not finite for some design (NaN)"),
        ("sensitivity.total_indices.{metric}.{path}", "1", "total Sobol' index ST"),
        ("sensitivity.replicates", "count", "independent scrambled replicates the intervals come from"),
        ("sensitivity.intervals", "text", "how the confidence intervals are computed"),
    ),
    ("optimize", "history.csv"): (
        ("evaluation", "count", "evaluation number"),
        ("phase", "text", "start, anchor 1, level ... (what was being optimised)"),
        ("purpose", "text", "start, point, gradient, global, landscape"),
        ("{path}", "{path}", "variable"),
        *_DESIGN[2:],
        ("max_violation", "1", "largest constraint violation, relative to its bound"),
        ("feasible", "bool", "no constraint violated beyond the tolerance"),
        ("{metric}", "{metric}", "the problem's metric columns (units: results.csv)"),
    ),
    ("optimize", "convergence.csv"): (
        ("phase", "text", "what was being optimised"),
        ("start", "count", "start (gradient method) or 0"),
        ("iteration", "count", "iteration (gradient) or generation (global method)"),
        ("objective", "unit of the objective", "objective at the iterate (the objective metric's unit)"),
        ("max_violation", "1", "largest constraint violation, relative to its bound"),
        ("{path}", "{path}", "variable at the iterate"),
    ),
    ("optimize", "pareto.csv"): (
        ("point", "count", "level of the front"),
        ("epsilon", "unit of the second objective", "the level the second objective is held at"),
        ("status", "text", "optimal, not_converged, infeasible"),
        ("message", "text", "the optimiser's message"),
        ("dominated", "bool", "another point is better in both objectives"),
        ("{path}", "{path}", "variable"),
        ("{metric}", "{metric}", "the objectives' and every constraint's values (units: results.csv)"),
        ("{metric}_active", "bool", "the constraint on that metric binds at the point (within 1e-6)"),
    ),
    ("optimize", "summary.json"): (
        ("status", "text", "optimal, not_converged or infeasible"),
        ("objective.metric", "text", "the objective"),
        ("objective.value", "unit of the objective", "its value (the metric's unit)"),
        ("variables.{path}", "{path}", "the design"),
        ("constraints.{metric}.value", "{metric}", "constraint value"),
        ("constraints.{metric}.min", "{metric}", "its lower bound"),
        ("constraints.{metric}.max", "{metric}", "its upper bound"),
        ("constraints.{metric}.active", "bool", "active within 1e-6 of its bound"),
        ("active_bounds.{path}", "text", "low or high: the variable is on a bound"),
        ("evaluations", "count", "designs evaluated"),
        ("name", "text", "the optimisation's name"),
        ("method", "text", "slsqp or differential_evolution"),
        ("message", "text", "the optimiser's message"),
        ("sense", "text", "minimize or maximize"),
        ("seed", "count", "random seed"),
        ("bounds.{path}", "{path}", "[low, high] of the variable"),
        ("tolerances.feasibility", "1", "relative constraint tolerance"),
        ("tolerances.active", "1", "relative tolerance of an active bound or constraint"),
        ("tolerances.fd_step", "1", "finite-difference step (scaled variables)"),
        ("metrics.{path}", "{path}", "the design's variables"),
        ("metrics.{metric}", "{metric}", "the design's metric row (see results.csv)"),
        *((f"metrics.{k}", u, m) for k, u, m in _DESIGN),
        ("starts[].start", "count", "start number"),
        ("starts[].phase", "text", "phase"),
        ("starts[].method", "text", "method"),
        ("starts[].success", "bool", "the optimiser reported success"),
        ("starts[].feasible", "bool", "its end is feasible"),
        ("starts[].accepted", "bool", "the polished design was kept"),
        ("starts[].iterations", "count", "iterations"),
        ("starts[].objective", "unit of the objective", "objective at its end"),
        ("starts[].max_violation", "1", "largest relative violation at its end"),
        ("starts[].message", "text", "the optimiser's message"),
        ("starts[].optimum", "count", "which distinct optimum it reached (1: the best)"),
        ("starts[].{path}", "{path}", "the design at its end"),
        ("iterations", "count", "iterations recorded (convergence.csv rows)"),
        ("influence.{path}", "1", "relative influence of the variable on the objective"),
        ("pareto[].point", "count", "level of the front"),
        ("pareto[].epsilon", "unit of the second objective", "level of the second objective"),
        ("pareto[].status", "text", "optimal, not_converged, infeasible"),
        ("pareto[].message", "text", "the optimiser's message"),
        ("pareto[].dominated", "bool", "another point is better in both"),
        ("pareto[].{path}", "{path}", "the design"),
        ("pareto[].{metric}", "{metric}", "the objectives' and every constraint's values"),
        ("pareto[].{metric}_active", "bool", "the constraint on that metric binds at the point"),
        ("no_effect", "text", "variables moving neither objective nor active constraints"),
        ("minimised", "text", "infeasible: what the reported design minimises"),
    ),
}

#: Files whose columns are documented here, per command (docs/reference/outputs.md follows this order).
COMMAND_FILES = {
    "derivatives": ("derivatives.csv", "stability.csv", "summary.json"),
    "rank": ("rank.csv", "summary.json"),
    "fly": ("timeseries.csv", "controls.csv", "summary.json"),
    "sweep": ("results.csv", "statistics.csv", "sensitivity.csv", "summary.json"),
    "optimize": ("history.csv", "convergence.csv", "pareto.csv", "summary.json"),
    "*": ("manifest.json",),
}

UNDOCUMENTED = "(not documented in flapcli.report.columns)"

_FIG = r"\.(?:png|pdf|svg)"
#: The names of every file each command writes into its folder (tables, figures in every figure
#: format, sidecars), as regular expressions: what ``--force`` may remove (see
#: :func:`flapcli.report.io.clear_run`). A new output file must be added here.
COMMAND_OUTPUTS: dict[str, str] = {
    "derivatives": rf"(?:derivatives|stability)\.csv|summary\.json|B_A1{_FIG}",
    "rank": rf"rank\.csv|summary\.json|singular_values{_FIG}",
    "fly": (
        r"(?:timeseries|controls)\.(?:csv|parquet)(?:\.partial)?|summary\.json"
        rf"|(?:trajectory|position|attitude|controls|wing_forces){_FIG}"
    ),
    "sweep": (
        r"(?:results|statistics|sensitivity)\.csv|summary\.json|(?:histograms|correlations|scatter"
        rf"|main_effects|sensitivity_bars|sensitivity_total|tracking_errors|metrics_vs_\w+|heatmap_\w+){_FIG}"
    ),
    "optimize": (
        rf"(?:history|convergence|pareto)\.csv|optimum\.yaml|summary\.json|(?:convergence|landscape|pareto){_FIG}"
    ),
    "*": r"manifest\.json|columns\.json",
}


def written_by(command: str, name: str) -> bool:
    """Whether ``name`` (a bare file name) is one ``flapcli command`` writes, or the temporary
    file of one (``.<name>.<random>.tmp``, left by a run killed while it renamed a file)."""
    pattern = f"(?:{COMMAND_OUTPUTS.get(command, '(?!)')}|{COMMAND_OUTPUTS['*']})"
    return bool(re.fullmatch(pattern, name) or re.fullmatch(rf"\.{pattern}\.\w+\.tmp", name))


# --------------------------------------------------------------------------- matching
@functools.cache
def _placeholders() -> dict[str, str]:
    from ..aero.quasi_steady import WRENCH_NAMES
    from ..schemes import SCHEMES
    from ..study.parameters import MISSION_PARAMETERS, sweepable_parameters

    paths = sorted([*sweepable_parameters(), *MISSION_PARAMETERS], key=len, reverse=True)
    return {
        "scheme": "|".join(SCHEMES),
        "axis": "|".join(WRENCH_NAMES),
        "force": "Fx|Fy|Fz",
        "moment": "Mx|My|Mz",
        "i": r"\d+",
        "path": "|".join(re.escape(p) for p in paths),
        "metric": r"[A-Za-z][A-Za-z0-9_]*",
        "status": "ok|invalid|failed",
        "timing": "paper|realizable",
        "uvw": "u|v|w",
        "pqr": "p|q|r",
        "XYZ": "X|Y|Z",
        "side": "R|L",
        "euler": "roll|pitch|yaw",
    }


@functools.cache
def _regex(pattern: str) -> re.Pattern:
    ph = _placeholders()
    out, pos, n = [], 0, 0
    for m in re.finditer(r"\{(\w+)\}|\*", pattern):
        out.append(re.escape(pattern[pos : m.start()]))
        if m.group() == "*":
            out.append(".*")
        else:
            n += 1
            out.append(f"(?P<{m.group(1)}_{n}>{ph[m.group(1)]})")
        pos = m.end()
    out.append(re.escape(pattern[pos:]))
    return re.compile("".join(out) + r"\Z")


def _kind_unit(path: str) -> str:
    from ..spec import KINDS
    from ..study.parameters import MISSION_PARAMETERS, sweepable_parameters

    kinds = {**sweepable_parameters(), **{k: v[:2] for k, v in MISSION_PARAMETERS.items()}}
    kind, unit = kinds.get(path, ("number", ""))
    return unit or KINDS[kind][0] or "1"


def entries(command: str, file: str) -> tuple[Entry, ...]:
    """(pattern, unit, meaning) of every column or key of ``file`` written by ``command``, the
    metric registry's columns where :data:`FILES` holds :data:`METRIC_COLUMNS_HERE`."""
    out: list[Entry] = []
    for entry in FILES.get((command, file), ()):
        out += metric_columns() if entry == METRIC_COLUMNS_HERE else [entry]
    return tuple(out)


def metric_column(name: str):
    """The metric registry's :class:`~flapcli.study.metrics.Column` of a metric column and the
    values of its pattern's placeholders (``sv_bias_6``: ``{"scheme": "bias", "i": "6"}``),
    None when ``name`` is not one."""
    for column in declared_metric_columns():
        m = _regex(column.name).match(name)
        if m:
            return column, {k.rsplit("_", 1)[0]: v for k, v in m.groupdict().items()}
    return None


def metric_unit(name: str) -> tuple[str, str] | None:
    """(unit, meaning) of a metric column, None when it is not one."""
    found = metric_column(name)
    return None if found is None else (found[0].unit, found[0].meaning)


def describe(command: str, file: str, key: str) -> dict | None:
    """{"unit", "meaning"} of a column or flattened JSON key of ``file`` written by
    ``command``, None when the registry does not know it. A Parquet table has the columns of
    its CSV twin (``timeseries.parquet`` those of ``timeseries.csv``)."""
    if file.endswith(".parquet"):
        file = file[: -len(".parquet")] + ".csv"
    for cmd in (command, "*"):
        for pattern, unit, meaning in entries(cmd, file):
            m = _regex(pattern).match(key)
            if not m:
                continue
            groups = {k.rsplit("_", 1)[0]: v for k, v in m.groupdict().items()}
            found = metric_unit(groups["metric"]) if "metric" in groups else None
            if "metric" in groups and found is None:
                continue  # {metric} matches any name: only a metric column is one
            if unit == "{path}":
                unit = _kind_unit(groups["path"])
            elif unit == "{metric}" and found is not None:
                unit = found[0]
            elif unit == "{quantity}":
                unit = "the quantity's SI unit (results.csv)"
            return {"unit": unit, "meaning": meaning}
    return None


# --------------------------------------------------------------------------- files
def json_keys(obj, prefix: str = "") -> list[str]:
    """The flattened keys of a JSON value: nested keys joined with dots, the items of a list of
    objects with ``[]`` (each key once, in order)."""
    out: list[str] = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += json_keys(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, list) and obj and all(isinstance(x, dict) for x in obj):
        for x in obj:
            out += json_keys(x, prefix + "[]")
    elif prefix:
        out.append(prefix)
    return list(dict.fromkeys(out))


def csv_columns(path: Path) -> list[str]:
    """The header of a CSV file."""
    import csv

    with open(path, newline="", encoding="utf-8") as fh:
        return next(csv.reader(fh), [])


def parquet_columns(path: Path) -> list[str]:
    """The columns of a Parquet table (its schema; pyarrow, the ``parquet`` extra)."""
    import pyarrow.parquet as pq

    return list(pq.read_schema(path).names)


def folder_columns(folder: Path, manifest: dict | None = None) -> dict[str, list[str]]:
    """Every table's columns (CSV, Parquet) and every JSON file's flattened keys in a run folder
    (``manifest``: the manifest's data, when it is being written)."""
    folder = Path(folder)
    out: dict[str, list[str]] = {}
    for p in sorted(folder.iterdir()):
        if p.name.startswith(".") or not p.is_file() or p.name == "columns.json":
            continue
        if p.suffix == ".csv":
            out[p.name] = csv_columns(p)
        elif p.suffix == ".parquet":
            try:
                out[p.name] = parquet_columns(p)
            except (ImportError, OSError, ValueError):
                continue
        elif p.suffix == ".json" and p.name != "manifest.json":
            try:
                out[p.name] = json_keys(json.loads(p.read_text(encoding="utf-8")))
            except (OSError, ValueError):
                continue
    if manifest is not None:
        out["manifest.json"] = json_keys(manifest)
    return out


def sidecar(command: str, columns: dict[str, list[str]]) -> dict:
    """The content of ``columns.json``: per file, per column or key, its unit and meaning."""
    files = {}
    for name, keys in columns.items():
        files[name] = {k: describe(command, name, k) or {"unit": None, "meaning": UNDOCUMENTED} for k in keys}
    return {
        "about": "unit and meaning of every column and JSON key of this folder's files; nested JSON "
        "keys joined with '.', list items with '[]'; units SI unless the name says otherwise; "
        "'1' dimensionless, 'count' a whole number (docs/reference/outputs.md)",
        "command": command,
        "files": files,
    }


# --------------------------------------------------------------------------- docs
def markdown() -> str:
    """The tables of output files: per command and file, each column (pattern), its unit and
    meaning."""
    lines = [
        "Every run folder also holds `columns.json`: the unit and meaning of each column and JSON "
        "key of its files, from the same registry (`flapcli/report/columns.py`) as this list. "
        "Placeholders: `{scheme}` sccpfm, bobweight, bias; `{axis}` Fx ... Mz (`{force}`, `{moment}`); "
        "`{path}` a swept or optimised dotted path, in the SI unit of its kind; `{metric}` a metric "
        "column, in its unit (results.csv); `{side}` R, L; `{i}` a number; `*` any key below. "
        "Nested JSON keys are joined with `.`, list items with `[]`; `1` is dimensionless.",
        "",
    ]
    for cmd, files in COMMAND_FILES.items():
        for f in files:
            title = f"every folder: `{f}`" if cmd == "*" else f"`flapcli {cmd}`: `{f}`"
            lines += [f"**{title}**", "", "| column | unit | meaning |", "|---|---|---|"]
            for pattern, unit, meaning in entries(cmd, f):
                shown = {
                    "{path}": "of the path",
                    "{metric}": "of the metric",
                    "{quantity}": "of the quantity",
                }
                lines.append(f"| `{pattern}` | {shown.get(unit, unit)} | {meaning} |")
            lines.append("")
    return "\n".join(lines)


OUTPUTS_HEADER = """# Output files: every column

Generated from the column registry (`python -m flapcli.report.columns > docs/reference/outputs.md`);
a test keeps this file in step with the code.

"""


def page() -> str:
    """The whole of ``docs/reference/outputs.md``: :data:`OUTPUTS_HEADER`, then :func:`markdown`."""
    return OUTPUTS_HEADER + markdown().strip() + "\n"


if __name__ == "__main__":  # pragma: no cover
    print(page(), end="")  # python -m flapcli.report.columns > docs/reference/outputs.md
