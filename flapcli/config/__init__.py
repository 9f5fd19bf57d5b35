"""Configuration files become typed specs: safe YAML with line numbers, units, one generic
reader driven by the specs' field metadata, and the file-level checks.

Every physical quantity in a file is a bare number in SI (or in the unit a key's name spells,
such as ``max_tilt_deg``) or a string with a unit ("90 mg", "4 mm", "45 deg", "120 Hz"); it is
converted once, here. Unknown keys are errors. All problems of a file are collected, each with
the file, the key path and the line, before anything runs.

Modules: :mod:`.yamlio` (safe YAML), :mod:`.units` (bounded unit parser), :mod:`.reader`
(spec reader and exporter), :mod:`.files` (vehicle, mission, sweep and optimisation files), :mod:`.docs`
(the key tables of ``docs/reference/configuration.md``).
"""

from ..mission import Mission, Waypoint
from .files import (
    FILE_KINDS,
    detect_kind,
    load_file,
    load_mission,
    load_optimize,
    load_sweep,
    load_vehicle,
    make_mission,
    make_vehicle,
    mission_to_dict,
    optimize_to_dict,
    path_escapes,
    read_mission,
    read_optimize,
    read_sweep,
    read_vehicle,
    resolve_relative,
    spec_keys,
    sweep_to_dict,
    validate_file,
    vehicle_to_dict,
)
from .reader import Reader, spec_to_dict
from .units import parse_quantity
from .yamlio import ConfigError, Document, Problem, load_yaml, parse_yaml_text

__all__ = [
    "ConfigError",
    "Document",
    "Mission",
    "Problem",
    "Reader",
    "Waypoint",
    "FILE_KINDS",
    "detect_kind",
    "load_file",
    "load_mission",
    "load_optimize",
    "load_sweep",
    "load_vehicle",
    "load_yaml",
    "make_mission",
    "make_vehicle",
    "mission_to_dict",
    "optimize_to_dict",
    "parse_quantity",
    "parse_yaml_text",
    "path_escapes",
    "read_mission",
    "read_optimize",
    "read_sweep",
    "read_vehicle",
    "resolve_relative",
    "spec_keys",
    "spec_to_dict",
    "sweep_to_dict",
    "validate_file",
    "vehicle_to_dict",
]
