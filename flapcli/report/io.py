"""Atomic file writes, run folders and manifests."""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__

REPORTS_ENV = "FLAPCLI_REPORTS"


class OutputError(Exception):
    """An output folder cannot be used (exit status 2)."""


def _jsonable(obj: Any):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def to_json(obj: Any, indent: int | None = 2) -> str:
    """JSON text of plain data, numpy arrays included; non-finite floats become null."""
    return json.dumps(_jsonable(obj), indent=indent, allow_nan=False)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, to_json(obj) + "\n")


def atomic_write_csv(path: Path, df) -> None:
    """Write a pandas DataFrame as CSV atomically (full float precision)."""
    atomic_write_text(path, df.to_csv(index=False, float_format="%.10g"))


def atomic_savefig(path: Path, fig) -> None:
    """Save a matplotlib figure atomically (PNG)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    atomic_write_bytes(path, buf.getvalue())


def reports_root() -> Path:
    """Default output root: ``$FLAPCLI_REPORTS`` or ``./reports``."""
    return Path(os.environ.get(REPORTS_ENV, "reports"))


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "-" for c in text)
    return keep.strip("-") or "run"


def plan_output(
    out: Path | None, command: str, config_name: str, force: bool = False, resume: bool = False
) -> Path:
    """Choose the output folder without creating it.

    Without ``out``: a new folder ``reports/<command>-<config>-<time>``. An explicit ``out``
    that holds another run's results (a manifest) is refused unless ``force`` or ``resume``.
    """
    if out is None:
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        base = reports_root() / f"{command}-{_slug(config_name)}-{stamp}"
        cand, n = base, 1
        while cand.exists():
            n += 1
            cand = Path(f"{base}-{n}")
        return cand
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: --out exists and is not a folder")
    if out.is_dir() and (out / "manifest.json").exists() and not (force or resume):
        raise OutputError(
            f"{out}: holds another run's results (manifest.json); use --force to overwrite"
            + (" or --resume to continue it" if command == "sweep" else "")
        )
    return out


def git_revision() -> str | None:
    """The git revision of the flapcli source tree, when it is a checkout."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        )
        if rev.returncode == 0:
            dirty = subprocess.run(
                ["git", "status", "--porcelain"],
                cwd=here,
                capture_output=True,
                text=True,
                timeout=5,
            )
            return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return None


def library_versions() -> dict[str, str | None]:
    from importlib import metadata

    out = {"python": sys.version.split()[0]}
    for name in (
        "numpy",
        "scipy",
        "numba",
        "pandas",
        "matplotlib",
        "pyyaml",
        "typer",
        "dask",
        "distributed",
    ):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


class Manifest:
    """``manifest.json`` of a report folder, written at the start (status "running",
    partial) and rewritten at the end with the final status and timings."""

    def __init__(
        self,
        folder: Path,
        command: str,
        config: dict,
        seeds: dict | None = None,
        inputs: dict | None = None,
    ):
        self.folder = Path(folder)
        self.t0 = time.time()
        self.data = {
            "flapcli_version": __version__,
            "git_revision": git_revision(),
            "command": command,
            "argv": sys.argv,
            "cwd": os.getcwd(),
            "inputs": inputs or {},
            "config_si": config,
            "config_units": "SI: m, kg, s, rad, N; keys ending _deg in degrees",
            "seeds": seeds or {},
            "versions": library_versions(),
            "platform": {
                "system": platform.platform(),
                "machine": platform.machine(),
                "processor": platform.processor(),
                "cpu_count": os.cpu_count(),
            },
            "started": datetime.now(timezone.utc).isoformat(),
            "finished": None,
            "status": "running",
            "partial": True,
            "timings_s": {},
            "files": [],
            "notes": [],
        }

    def start(self) -> Manifest:
        self.folder.mkdir(parents=True, exist_ok=True)
        self.write()
        return self

    def write(self) -> None:
        atomic_write_json(self.folder / "manifest.json", self.data)

    def finish(self, status: str = "complete", partial: bool = False, **extra) -> None:
        self.data["status"] = status
        self.data["partial"] = partial
        self.data["finished"] = datetime.now(timezone.utc).isoformat()
        self.data["timings_s"]["total"] = time.time() - self.t0
        self.data["files"] = sorted(
            p.name for p in self.folder.iterdir() if p.is_file() and not p.name.startswith(".")
        )
        self.data.update(extra)
        self.write()
