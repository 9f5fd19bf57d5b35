"""Number formatting for people: engineering notation, units, Greek input names."""

from __future__ import annotations

import math

_PREFIXES = {-18: "a", -15: "f", -12: "p", -9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}

#: Input names as a reader of the paper knows them (Unicode).
INPUT_LABELS = {
    "delta_R": "δ_R",
    "delta_L": "δ_L",
    "d_omega_R": "Δω_R",
    "d_omega_L": "Δω_L",
    "eta_R": "η_R",
    "eta_L": "η_L",
    "eta_prev_R": "η_prev,R",
    "eta_prev_L": "η_prev,L",
    "z_cg": "z_cg",
}
#: The same names in mathtext, for figures (subscripts, not underscores).
INPUT_TEX = {
    "delta_R": r"$\delta_R$",
    "delta_L": r"$\delta_L$",
    "d_omega_R": r"$\Delta\omega_R$",
    "d_omega_L": r"$\Delta\omega_L$",
    "eta_R": r"$\eta_R$",
    "eta_L": r"$\eta_L$",
    "eta_prev_R": r"$\eta_{\mathrm{prev},R}$",
    "eta_prev_L": r"$\eta_{\mathrm{prev},L}$",
    "z_cg": r"$z_{cg}$",
}


def wrench_tex(name: str) -> str:
    """A wrench component in mathtext: ``Fx`` -> ``$F_x$``."""
    return f"${name[0]}_{{{name[1:]}}}$" if len(name) > 1 else name


def si_scale(peak: float) -> tuple[float, str]:
    """(factor from SI, prefix) that shows values up to ``peak`` (SI) with 1 to 3 digits before
    the point: ``4e-9`` -> ``(1e9, "n")``; 0 or not finite -> ``(1, "")``."""
    if not (math.isfinite(peak) and peak > 0):
        return 1.0, ""
    _, e = _mantissa(peak, 3)
    return 10.0 ** (-e), _PREFIXES[e]


def eng(x: float, digits: int = 4, unit: str = "") -> str:
    """``x`` in engineering notation: ``eng(1.1705e-6, 4, "N")`` -> ``'1.171 µN'`` (the prefix
    goes on the first unit symbol: ``'1.171 µN s/rad'``); without a unit, ``'1.171e-6'``."""
    if x == 0:
        return "0" + (f" {unit}" if unit else "")
    if not math.isfinite(x):
        return str(x)
    s, e = _mantissa(x, digits)
    if unit:
        return f"{s} {_PREFIXES[e]}{unit}".rstrip()
    return f"{s}e{e}" if e else s


def eng_prefix(x: float, digits: int = 5) -> str:
    """``x`` with ``digits`` significant digits and an SI prefix, for a table whose headers
    carry the unit: ``1.1705e-6`` -> ``'1.1705 µ'``, ``-4.8631e-7`` -> ``'-486.31 n'``,
    ``0`` -> ``'0'``, ``12.5`` -> ``'12.5'``."""
    if x == 0:
        return "0"
    if not math.isfinite(x):
        return str(x)
    s, e = _mantissa(x, digits)
    return f"{s} {_PREFIXES[e]}".rstrip()


def _mantissa(x: float, digits: int) -> tuple[str, int]:
    """``x`` (finite, nonzero) as a mantissa of ``digits`` significant digits and the
    engineering exponent (a multiple of 3, -18 to 9) it goes with."""
    e = max(-18, min(9, 3 * math.floor(math.log10(abs(x)) / 3)))
    s = f"{x / 10.0**e:.{digits}g}"
    if abs(float(s)) >= 1000 and e < 9:  # rounding carried into the next prefix
        e += 3
        s = f"{x / 10.0**e:.{digits}g}"
    return s, e


#: What the SI prefixes of :func:`eng_prefix` mean (a table's legend).
PREFIX_LEGEND = "SI prefixes: k 1e3, m 1e-3, µ 1e-6, n 1e-9, p 1e-12, f 1e-15"
