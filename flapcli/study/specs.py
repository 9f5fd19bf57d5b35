"""The spec of a design study: its base vehicle, swept parameters, design and metrics (SI).

:class:`ParameterRange` is how a parameter is written in a file; :class:`ParameterSpec` what the
reader makes of it; :class:`SweepSpec` the whole study.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..spec import choice, custom, integer, text
from ..vehicle import Vehicle
from .designs import normal_ppf


@dataclass(frozen=True)
class ParameterSpec:
    """One swept parameter (SI): explicit ``values``, or a linear ``start/stop/num``, or
    bounds ``low/high`` (uniform) or ``mean/std`` (normal) for lhs, random and sobol designs.
    ``unit`` is the unit the file wrote it in (``mm``, ``deg``; None for bare SI numbers): what
    figures and tables show it in (it changes no value, nor the design ids)."""

    path: str
    values: tuple | None = None
    low: float | None = None
    high: float | None = None
    distribution: str = "uniform"
    mean: float | None = None
    std: float | None = None
    unit: str | None = None

    def grid(self) -> tuple:
        if self.values is not None:
            return self.values
        raise ValueError(f"{self.path}: a grid design needs values or start/stop/num")

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Map uniform samples on (0, 1) to this parameter (SI)."""
        if self.distribution == "normal":
            return self.mean + self.std * normal_ppf(np.clip(u, 1e-12, 1 - 1e-12))
        if self.low is not None:
            return self.low + (self.high - self.low) * u
        vals = np.asarray(self.grid(), float)
        return vals[np.minimum((u * len(vals)).astype(int), len(vals) - 1)]


_ONE = "a quantity of the parameter's kind"
_LIST = "a list of quantities of the parameter's kind"


@dataclass(frozen=True)
class ParameterRange:
    """How one parameter is written in a sweep file (its quantities of the parameter's kind)."""

    values: tuple | None = custom(
        None, doc="explicit values (grid; or sampled uniformly among them)", example=_LIST
    )
    start: float | None = custom(None, doc="first grid value (with stop and num)", example=_ONE)
    stop: float | None = custom(None, doc="last grid value", example=_ONE)
    num: int | None = integer(None, doc="number of grid values from start to stop", ge=1, le=100_000)
    low: float | None = custom(
        None, doc="lower bound of a uniform distribution (lhs, random, sobol)", example=_ONE
    )
    high: float | None = custom(None, doc="upper bound of a uniform distribution", example=_ONE)
    distribution: Literal["uniform", "normal"] = choice(
        "uniform", doc="distribution of lhs, random and sobol samples"
    )
    mean: float | None = custom(None, doc="mean of a normal distribution", example=_ONE)
    std: float | None = custom(None, doc="standard deviation of a normal distribution", example=_ONE)


@dataclass(frozen=True)
class SweepSpec:
    """A design study: base vehicle, parameters, design type, metrics (SI)."""

    name: str = text(doc="label used in reports (default: the file name)")
    base: Vehicle = custom(
        doc="the base design: a vehicle file (relative to this file) or inline",
        key="vehicle",
        example="path or mapping",
    )
    parameters: tuple[ParameterSpec, ...] = custom(
        doc="dotted paths into the vehicle, each with values, start/stop/num, low/high or mean/std",
        example="mapping: path -> range",
    )
    design: Literal["grid", "lhs", "random", "monte_carlo", "sobol"] = choice(
        "grid",
        doc="full grid, Latin hypercube, random (monte_carlo is the same), or Saltelli's design for "
        "Sobol' indices (sensitivity.csv)",
    )
    samples: int = integer(
        100,
        doc="designs of lhs and random; base sample N of sobol (N (D + 2) designs for D parameters; "
        "a power of two)",
        ge=1,
        le=10_000_000,
    )
    seed: int = integer(1, doc="seed of lhs, random and sobol designs", ge=0, le=2**32 - 1)
    metrics: tuple[str, ...] = custom(
        ("derivatives", "rank", "power"),
        doc="what to compute per design: derivatives, rank, power, {fly: MISSION.yaml}",
        example="list of metrics",
    )
    mission: object | None = custom(
        None,
        doc="a mission flown with every design (same as {fly: ...} in metrics)",
        key="fly",
        example="path",
    )
    fly_design: Literal["each", "nominal"] = choice(
        "each",
        doc="the flown mission's controller: designed for each design's vehicle, or designed once "
        "for the base vehicle (the mission's controller.design_vehicle if it names one) and flown "
        "by every design (a manufacturing-tolerance study)",
    )
    batch_size: int = integer(0, doc="designs per task; 0 chooses automatically", ge=0, le=100_000)
    plots: tuple[str, ...] | None = custom(
        None,
        doc="metric columns to draw (default: the key columns of the sweep's metrics; a metric "
        "constant over the designs is left out)",
        example="list of metric columns",
    )
    description: str = text("", doc="free text, kept in the manifest")

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(p.path for p in self.parameters)

    @property
    def sampled(self) -> bool:
        """Whether the designs are a sample of the parameters' distributions (lhs, random)."""
        return self.design in SAMPLED_DESIGNS

    @property
    def nominal_design(self) -> bool:
        """Whether the flown mission's controller is designed once for the whole sweep."""
        return self.fly_design == "nominal" and self.mission is not None and "fly" in self.metrics


#: Designs that sample the parameters' distributions (statistics.csv, histograms).
SAMPLED_DESIGNS = ("lhs", "random", "monte_carlo")
