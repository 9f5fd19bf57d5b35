"""The key tables of ``docs/reference/configuration.md``, generated from the specs (so that a key cannot
be documented, accepted or read in one place only). Regenerate with
``python -m flapcli.config.docs > docs/reference/configuration.md``; a test checks the file is current."""

from __future__ import annotations

import math

from ..control.specs import CONTROLLER_SPECS
from ..mission import Mission
from ..spec import KINDS, spec_fields
from ..study.metrics import METRICS, smooth_columns
from ..study.optimize import OptimizeSpec, VariableRange, metric_names
from ..study.parameters import MISSION_PARAMETERS, sweepable_parameters
from ..study.specs import ParameterRange, SweepSpec
from ..vehicle import Vehicle

HEADER = """# Configuration files: every key

Generated from the input specs (`python -m flapcli.config.docs > docs/reference/configuration.md`); a
test keeps this file in step with the code. Quantities are bare numbers in SI (or in the unit
a key's name spells, such as `_deg`), or strings with a unit: `"90 mg"`, `"4 mm"`,
`"45 deg"`, `"120 Hz"` (a wingbeat frequency in Hz is converted to rad/s by 2 pi). A unit is
required in a string; an angle needs an angle unit; Hz, rpm and rev are accepted only where a
wingbeat frequency is meant. Unknown keys are errors, with a suggestion for a near miss.
"""


def _kind_text(info) -> str:
    if info.form in ("quantity", "vector", "sequence"):
        unit = info.unit or KINDS[info.kind][0]
        kind = info.kind.replace("_", " ")
        base = f"{kind} ({unit})" if unit else kind
        if info.form == "vector":
            inner = ", ".join(info.keys) if info.keys else f"{info.size} values"
            return f"{base}: {{{inner}}}" if info.keys else f"{base}: [{inner}]"
        if info.form == "sequence":
            return f"{base}, or a list (cycle by cycle)"
        return base
    if info.form == "choice":
        return " \\| ".join(f"`{c}`" for c in info.choices)
    return {
        "integer": "whole number",
        "boolean": "true / false",
        "text": "text",
        "spec": "mapping",
        "specs": "list of mappings",
        "custom": info.example or "see below",
    }.get(info.form, info.form)


def _default_text(f) -> str:
    if f.key == "name":
        return "the file name"
    if f.required:
        return "required"
    d = f.default
    if d is None or (isinstance(d, float) and math.isnan(d)):
        return "-"
    if f.info.form in ("spec", "specs"):
        return ""
    if isinstance(d, float) and f.info.kind == "angle" and not f.info.unit:
        return f"{d:g} ({math.degrees(d):g} deg)"
    if isinstance(d, float):
        return f"{d:g}"
    if isinstance(d, tuple):
        return "[" + ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in d) + "]"
    return f"`{d}`" if isinstance(d, str) and d else str(d)


def table(cls: type, prefix: str = "") -> list[str]:
    """Markdown rows (key, kind, default, bounds, meaning) of a spec, nested specs expanded."""
    rows = []
    for f in spec_fields(cls):
        key = prefix + f.key
        info = f.info
        doc = info.doc.replace("|", "\\|")
        rows.append(f"| `{key}` | {_kind_text(info)} | {_default_text(f)} | {info.bounds_text()} | {doc} |")
        if info.form == "spec" and info.item is not None:
            rows.extend(table(info.item, key + "."))
        elif info.form == "specs" and info.item is not None:
            rows.extend(table(info.item, key + "[]."))
    return rows


def _section(title: str, intro: str, cls: type, prefix: str = "") -> list[str]:
    return [
        f"## {title}",
        "",
        intro,
        "",
        "| key | kind (unit) | default | bounds | meaning |",
        "|---|---|---|---|---|",
        *table(cls, prefix),
        "",
    ]


def markdown() -> str:
    """The whole of ``docs/reference/configuration.md``."""
    out = [HEADER]
    out += _section(
        "Vehicle files",
        "A vehicle file (`flapcli derivatives`, `rank`; referenced by missions and sweeps).",
        Vehicle,
    )
    out += _section(
        "Mission files",
        "A mission file (`flapcli fly`). `vehicle:` is a path relative to the mission file or an "
        "inline vehicle mapping; `controller:` is one of the controller mappings below "
        "(default `wingbeat` with waypoints, `open_loop` without).",
        Mission,
    )
    for name, cls in CONTROLLER_SPECS.items():
        out += _section(
            f"Controller `{name}`", (cls.__doc__ or "").strip().splitlines()[0], cls, "controller."
        )
    out += _section(
        "Sweep files",
        "A sweep file (`flapcli sweep`). `vehicle:` as in missions; `parameters:` maps dotted "
        "paths (below) to ranges; `metrics:` lists metrics (below) and `{fly: MISSION.yaml}`.",
        SweepSpec,
    )
    out += _section(
        "Sweep parameter ranges",
        "Each entry of `parameters:`, in the unit kind of its path.",
        ParameterRange,
        "parameters.PATH.",
    )
    out += ["## Sweepable parameters", "", "| path | kind (unit) |", "|---|---|"]
    for path, (kind, unit) in sweepable_parameters().items():
        out.append(f"| `{path}` | {kind.replace('_', ' ')} ({unit or KINDS[kind][0] or '-'}) |")
    out += [
        "",
        "A flight sweep may also vary its flown mission (each design flies the mission with it):",
        "",
        "| path | kind (unit) | what it does |",
        "|---|---|---|",
    ]
    for path, (kind, unit, what) in MISSION_PARAMETERS.items():
        out.append(f"| `{path}` | {kind.replace('_', ' ')} ({unit or KINDS[kind][0] or '-'}) | {what} |")
    out += ["", "## Sweep metrics", "", "| metric | what it adds |", "|---|---|"]
    for name, m in METRICS.items():
        shown = "{fly: MISSION.yaml}" if name == "fly" else name
        out.append(f"| `{shown}` | {m.description} |")
    out.append("")
    out += _section(
        "Optimize files",
        "An optimisation file (`flapcli optimize`). `vehicle:` as in missions; `variables:` maps "
        "dotted paths (the sweepable parameters above) to `{low, high}`; `objective:` is "
        "`{minimize: METRIC}` or `{maximize: METRIC}` and a constraint bounds a METRIC, one of the "
        "metric columns below; `pareto.objectives` lists two such objectives.",
        OptimizeSpec,
    )
    out += _section(
        "Optimisation variables",
        "Each entry of `variables:`, in the unit kind of its path.",
        VariableRange,
        "variables.PATH.",
    )
    out += [
        "## Metric columns",
        "",
        "The numeric columns a design gets (results.csv of a sweep; what an objective or a "
        "constraint names). *smooth*: a closed form smooth in every parameter, so that `method: "
        "auto` may use the gradient method; the `fly_*` columns need `fly:` (a mission flown per "
        "design).",
        "",
        "| column | metric | smooth |",
        "|---|---|---|",
    ]
    owner: dict[str, str] = {}
    smooth = smooth_columns()
    for name in METRICS:  # a column shared by two metrics belongs to the first
        for c in metric_names((name,)):
            owner.setdefault(c, name)
    for c, name in owner.items():
        out.append(f"| `{c}` | {name} | {'yes' if c in smooth else 'no'} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":  # pragma: no cover
    print(markdown(), end="")
