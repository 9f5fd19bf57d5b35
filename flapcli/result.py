"""The one protocol every analysis result follows, and the helpers behind it.

Every result flapcli's analyses return (the control derivatives, the rank analysis, the
stability derivatives, a flight, a sweep, Sobol' indices, an optimisation) answers the same
four calls:

* ``to_dict()``: plain JSON data (SI; no numpy, no NaN: an undefined number is ``None``), with
  the keys of the command's ``--json`` output or ``summary.json`` where the command has one;
* ``to_pandas()``: a DataFrame of the result's table (for a flight its time history, the
  columns of ``timeseries.csv``);
* ``summary()``: a few lines of text for a person;
* ``repr()``: the class name and a few headline numbers, never whole arrays.

:func:`flapcli.plot` draws the figures of a result, the same ones the commands write.

Examples
--------
>>> import json
>>> from flapcli import Result, control_derivatives, paper_vehicle
>>> d = control_derivatives(paper_vehicle(), numerical=False)
>>> isinstance(d, Result)
True
>>> json.loads(json.dumps(d.to_dict()))["rank"]
6
>>> d
DerivativesResult(vehicle='paper-2011', hover_frequency_hz=120, rank=6, timing='realizable')
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Result(Protocol):
    """What every analysis result answers (see the module docstring)."""

    def to_dict(self) -> dict:
        """Plain JSON data, SI, the keys of the command's JSON output."""
        ...

    def to_pandas(self) -> Any:
        """The result's table as a pandas DataFrame."""
        ...

    def summary(self) -> str:
        """A few lines of text for a person."""
        ...


def jsonable(obj: Any) -> Any:
    """``obj`` as plain JSON data: numpy arrays and scalars become lists and numbers, tuples
    lists, paths strings, keys strings, and non-finite floats ``None`` (JSON has no NaN).

    >>> jsonable({"a": np.array([1.0, np.nan]), 2: (np.int64(3), np.bool_(True))})
    {'a': [1.0, None], '2': [3, True]}
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def headline(value: Any) -> str:
    """One headline number or name as a repr shows it: floats to 4 significant digits.

    >>> headline(753.982236862), headline(1.23456e-7), headline("bias"), headline(6)
    ('754', '1.235e-07', "'bias'", '6')
    """
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.4g}"
    return repr(value)


def short_repr(obj: object, **fields: Any) -> str:
    """``ClassName(key=value, ...)`` of a few headline fields (:func:`headline`).

    >>> class Flight: ...
    >>> short_repr(Flight(), status="ok", simulated_time_s=0.5)
    "Flight(status='ok', simulated_time_s=0.5)"
    """
    inner = ", ".join(f"{k}={headline(v)}" for k, v in fields.items())
    return f"{type(obj).__name__}({inner})"
