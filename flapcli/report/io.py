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
from collections.abc import Callable
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..errors import OutputError
from ..result import jsonable
from .columns import folder_columns, sidecar

REPORTS_ENV = "FLAPCLI_REPORTS"


#: Hidden lock file of a run folder (held exclusively while a run writes into it).
LOCK_NAME = ".flapcli.lock"


def to_json(obj: Any, indent: int | None = 2) -> str:
    """JSON text of plain data, numpy arrays included; non-finite floats become null."""
    return json.dumps(jsonable(obj), indent=indent, allow_nan=False)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_mode() -> int:
    """Permissions of the files flapcli writes: 0666 less the umask (0644 usually)."""
    return 0o666 & ~_umask()


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """:func:`atomic_write_chunks` of one piece."""
    atomic_write_chunks(path, [data])


def atomic_write_chunks(path: Path, chunks) -> None:
    """Write the byte strings ``chunks`` (an iterable, written as they come) to ``path`` through
    a temporary file in the same folder, then rename
    (a reader sees the old file or the new one, never a part; a symlink at ``path`` is
    replaced, not followed).

    Raises
    ------
    OutputError
        When the file cannot be written (no space, no permission, ...), naming it.
    """
    path = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            for data in chunks:
                fh.write(data)
            fh.flush()
            os.fchmod(fh.fileno(), file_mode())
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise OutputError(f"{path}: cannot write ({exc.strerror or exc})") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, to_json(obj) + "\n")


def atomic_write_csv(path: Path, df) -> None:
    """Write a pandas DataFrame as CSV atomically (full float precision)."""
    atomic_write_text(path, df.to_csv(index=False, float_format="%.10g"))


def atomic_write_records(path: Path, rows: list[dict], columns: list[str] | None = None) -> None:
    """Write records (dicts) as CSV atomically without pandas: floats to 10 significant digits,
    as :func:`atomic_write_csv` writes them; missing values empty."""
    import csv
    import io

    columns = columns or list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)

    def cell(v):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return ""
        if isinstance(v, (float, np.floating)):
            return f"{float(v):.10g}"
        return v

    for r in rows:
        w.writerow([cell(r.get(c)) for c in columns])
    atomic_write_text(path, buf.getvalue())


#: Figure formats every command can write (``--format png,pdf,svg``).
FIGURE_FORMATS = ("png", "pdf", "svg")


def parse_formats(text: str | None) -> tuple[str, ...]:
    """``"png,pdf"`` -> ``("png", "pdf")`` (``png`` when empty).

    Raises
    ------
    ValueError
        Naming the first format that is not one of :data:`FIGURE_FORMATS`.
    """
    parts = [p.strip().lower().lstrip(".") for p in (text or "png").split(",") if p.strip()]
    for p in parts:
        if p not in FIGURE_FORMATS:
            raise ValueError(
                f"{p[:20]!r} is not a figure format; use {', '.join(FIGURE_FORMATS)} (comma-separated)"
            )
    return tuple(dict.fromkeys(parts)) or ("png",)


def atomic_savefig(
    path: Path, fig, formats: tuple[str, ...] | None = None, dpi: int = 120, tight: bool = True
) -> list[str]:
    """Save a matplotlib figure atomically, once per format (``path`` with its suffix replaced:
    ``B_A1.png`` -> ``B_A1.pdf``; default: PNG). Returns the names written. ``tight`` crops
    the page to what is drawn (one more layout pass); a figure laid out by ``tight_layout``
    already fits its page and is saved as it is."""
    import io

    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    path = Path(path)
    engine = fig.get_layout_engine()
    if engine is not None:
        # a figure with a layout engine fits its page: lay it out once, here, and drop the
        # engine, so that savefig draws it once instead of twice (and cropping adds nothing)
        if not isinstance(engine, PlaceHolderLayoutEngine):
            engine.execute(fig)
        fig.set_layout_engine(None)
        tight = False
    names = []
    for fmt in formats or ("png",):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight" if tight else None)
        target = path.with_suffix(f".{fmt}")
        atomic_write_bytes(target, buf.getvalue())
        names.append(target.name)
    return names


def reports_root() -> Path:
    """Default output root: ``$FLAPCLI_REPORTS`` or ``./reports``."""
    return Path(os.environ.get(REPORTS_ENV, "reports"))


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "-" for c in text[:60])  # a file name is <= 255 bytes
    return keep.strip("-") or "run"


def read_manifest(folder: Path) -> dict | None:
    """The manifest of a run folder, None when there is none.

    Raises
    ------
    OutputError
        When the manifest exists but is not flapcli's (unreadable, not JSON, no command).
    """
    p = Path(folder) / "manifest.json"
    if not p.exists():
        return None
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise OutputError(f"{folder}: manifest.json is not a flapcli manifest (unreadable)") from None
    if not isinstance(data, dict) or "command" not in data or "flapcli_version" not in data:
        raise OutputError(f"{folder}: manifest.json is not a flapcli manifest")
    return data


def plan_output(
    out: Path | None, command: str, config_name: str, force: bool = False, resume: bool = False
) -> Path:
    """Choose the output folder without creating it.

    Without ``out``: a new folder ``reports/<command>-<config>-<time>``. flapcli writes only
    into a folder it creates, or one that holds its own manifest of the same command: an
    explicit ``out`` holding that run is refused unless ``force`` (start again: the run's own
    files are removed first, see :func:`clear_run`) or ``resume`` (a sweep); a folder holding
    anything else, a symlink, or another command's run is always refused.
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
    if out.is_symlink():
        raise OutputError(f"{out}: --out is a symlink; give the folder itself")
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: --out exists and is not a folder")
    if out.is_dir():
        try:
            entries = [p.name for p in out.iterdir() if p.name != LOCK_NAME]
        except OSError as exc:
            raise OutputError(f"{out}: cannot read the folder ({exc.strerror or exc})") from None
        man = read_manifest(out)
        if man is None:
            if entries:
                raise OutputError(
                    f"{out}: holds files that are not a flapcli run; flapcli writes only into "
                    "folders it made (give a new or empty folder)"
                )
        elif man.get("command") != command:
            raise OutputError(f"{out}: holds a 'flapcli {man.get('command')}' run; give another folder")
        elif not (force or resume):
            raise OutputError(
                f"{out}: holds another run's results (manifest.json); use --force to overwrite"
                + (" or --resume to continue it" if command == "sweep" else "")
            )
        elif resume and command != "sweep":
            raise OutputError(f"{out}: --resume continues sweeps only")
    else:
        parent = out.parent if str(out.parent) else Path(".")
        probe = parent
        while not probe.exists() and probe != probe.parent:
            probe = probe.parent
        if not os.access(probe, os.W_OK | os.X_OK):
            raise OutputError(f"{out}: cannot create the folder ({probe} is not writable)")
    return out


def clear_run(folder: Path) -> list[str]:
    """Remove the files of the flapcli run in ``folder`` before ``--force`` writes a new run
    there: those its manifest lists, and its temporary files, each only if it is a plain file
    directly in the folder whose name is one the run's command writes
    (:func:`flapcli.report.columns.written_by`). Returns their names.

    Raises
    ------
    OutputError
        When the manifest lists anything else (another file, a path, a symlink, a folder):
        nothing is removed then.
    """
    import stat

    from .columns import written_by

    folder = Path(folder)
    man = read_manifest(folder) or {}
    command = str(man.get("command", ""))
    listed = man.get("files", [])
    if not isinstance(listed, list):
        raise OutputError(f"{folder}: manifest.json's files is not a list of names; refusing --force")
    names = {"manifest.json"}
    for name in listed:
        ok_name = isinstance(name, str) and name not in ("", ".", "..") and os.path.basename(name) == name
        if not (ok_name and "\\" not in name and "\x00" not in name and written_by(command, name)):
            raise OutputError(
                f"{folder}: manifest.json lists {str(name)[:80]!r}, which is not a file flapcli "
                f"{command} writes; refusing --force (remove what you do not want by hand)"
            )
        names.add(name)
    try:
        names |= {e.name for e in os.scandir(folder) if e.name.endswith((".tmp", ".partial"))}
    except OSError as exc:
        raise OutputError(f"{folder}: cannot read the folder ({exc.strerror or exc})") from None
    doomed = []
    for name in sorted(names):
        if not written_by(command, name):
            continue  # a temporary-looking file flapcli did not write: leave it
        try:
            st = os.lstat(folder / name)
        except FileNotFoundError:
            continue
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(
                f"{folder / name}: not a plain file (a symlink or folder), so not flapcli's; "
                "refusing --force (remove it by hand)"
            )
        doomed.append(name)
    for name in doomed:
        (folder / name).unlink()
    return doomed


@contextmanager
def run_folder(
    folder: Path,
    command: str,
    config: dict,
    *,
    force: bool = False,
    seeds: dict | None = None,
    inputs: dict | None = None,
    notes: list[str] | None = None,
):
    """A run's folder for the duration of a ``with``: locked, the previous run's own files
    removed under ``force``, the manifest written at the start (status ``running``) and
    closed as ``failed`` or ``interrupted`` if the block raises; the block finishes it when
    the run completes.

    Yields
    ------
    Manifest
    """
    with RunLock(folder):
        if force and read_manifest(folder) is not None:
            clear_run(folder)
        man = Manifest(folder, command, config, seeds=seeds, inputs=inputs)
        man.data["notes"].extend(notes or [])
        man.start()
        try:
            yield man
        except BaseException as exc:
            interrupted = isinstance(exc, KeyboardInterrupt)
            reason = (
                "interrupted (Ctrl-C or SIGTERM)" if interrupted else f"{type(exc).__name__}: {exc}"[:300]
            )
            status = "interrupted" if interrupted else "failed"
            if not man.close_quietly(status, reason):  # a full disk: the outputs must go instead
                man.remove_outputs()
                man.close_quietly(status, reason)  # with the space they freed
            raise


class RunLock:
    """An exclusive lock on a run folder for the duration of a run (``fcntl.flock`` on a hidden
    file), so that two runs cannot write into one folder.

    Raises
    ------
    OutputError
        When another run holds the folder, or it cannot be created.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.fd: int | None = None

    def __enter__(self) -> RunLock:
        import fcntl

        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            self.fd = os.open(
                self.folder / LOCK_NAME, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), file_mode()
            )
        except OSError as exc:
            raise OutputError(f"{self.folder}: cannot use the folder ({exc.strerror or exc})") from None
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self.fd)
            self.fd = None
            raise OutputError(f"{self.folder}: another flapcli run is writing into this folder") from None
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing releases the lock
            self.fd = None


def git_revision() -> str | None:
    """The git revision of the flapcli source tree, when it is a checkout."""
    return git_revision_later()()


def git_revision_later() -> Callable[[], str | None]:
    """:func:`git_revision`, its two ``git`` commands started now, side by side (20-40 ms):
    the function it returns waits for them and gives the revision."""
    here = Path(__file__).resolve().parent
    procs: list[subprocess.Popen] = []
    try:
        for args in (["git", "rev-parse", "HEAD"], ["git", "status", "--porcelain"]):
            procs.append(
                subprocess.Popen(args, cwd=here, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            )
    except OSError:
        for p in procs:
            p.kill()
            p.wait()
        return lambda: None

    def result() -> str | None:
        try:
            (rev, _), (dirty, _) = (p.communicate(timeout=5) for p in procs)
        except (OSError, subprocess.SubprocessError):
            for p in procs:
                p.kill()
                p.wait()
            return None
        if procs[0].returncode != 0:
            return None
        return rev.strip() + ("-dirty" if procs[1].returncode == 0 and dirty.strip() else "")

    return result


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
        revision = git_revision_later()  # git runs while the versions are looked up
        self.data = {
            "flapcli_version": __version__,
            "git_revision": None,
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
        self.data["git_revision"] = revision()
        # (the git revision and the library versions: a command's start-up)
        self.data["timings_s"]["manifest_setup"] = time.time() - self.t0

    def start(self) -> Manifest:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"{self.folder}: cannot create the folder ({exc.strerror or exc})") from None
        self.write()
        return self

    def write(self) -> None:
        atomic_write_json(self.folder / "manifest.json", self.data)

    def finish(self, status: str = "complete", partial: bool = False, **extra) -> None:
        self.data["status"] = status
        self.data["partial"] = partial
        if status == "complete" and "stage" in self.data:
            self.data["stage"] = "done"  # not "writing" forever
        self.data["finished"] = datetime.now(timezone.utc).isoformat()
        self.data["timings_s"]["total"] = time.time() - self.t0
        self.data.update(extra)
        # the unit and meaning of every column and key of the folder's files (this one's too)
        columns = sidecar(self.data["command"], folder_columns(self.folder, self.data))
        atomic_write_json(self.folder / "columns.json", columns)
        self.data["files"] = sorted(
            p.name for p in self.folder.iterdir() if p.is_file() and not p.name.startswith(".")
        )
        self.write()

    def close_quietly(self, status: str, reason: str) -> bool:
        """Finish as failed or interrupted without raising (the run is already failing);
        False when the manifest could not be written either (a full disk)."""
        try:
            self.finish(status, partial=True, reason=reason)
            return True
        except (OSError, OutputError):
            return False

    def remove_outputs(self) -> list[str]:
        """Remove the outputs this run wrote (files flapcli writes for its command, changed
        since the run started; never a ``.partial`` history): when the manifest cannot say the
        folder is partial, no output may look complete. Returns their names."""
        from .columns import written_by

        gone = []
        try:
            entries = list(os.scandir(self.folder))
        except OSError:
            return gone
        for e in entries:
            name = e.name
            if name == "manifest.json" or name.endswith(".partial"):
                continue
            if not written_by(self.data["command"], name):
                continue
            try:
                if e.is_file(follow_symlinks=False) and e.stat(follow_symlinks=False).st_mtime >= self.t0 - 1:
                    os.unlink(e.path)
                    gone.append(name)
            except OSError:
                pass
        return gone
