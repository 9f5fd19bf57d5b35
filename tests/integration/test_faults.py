"""Fault tests: a flight interrupted (SIGINT) or killed (SIGKILL) midway."""

import json
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from ..conftest import CONFIGS


def _start(tmp_path, out):
    m = tmp_path / "long.yaml"
    m.write_text(
        f"vehicle: {CONFIGS / 'paper_vehicle.yaml'}\nduration: 60 s\n"
        "waypoints:\n  - {time: 0 s, position: [0, 0, 0]}\n"
    )
    cmd = [sys.executable, "-m", "flapcli.cli", "fly", str(m), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline:  # wait until the flight loop runs (manifest written)
        if (out / "manifest.json").exists():
            break
        time.sleep(0.05)
    time.sleep(5.0)  # controller design and kernel load take ~1 s; then it flies
    return proc, m


@pytest.mark.slow
def test_sigint_during_flight_keeps_partial_history(tmp_path):
    out = tmp_path / "f"
    proc, _ = _start(tmp_path, out)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "interrupted" and man["partial"] is True
    ts = pd.read_csv(out / "timeseries.csv")
    assert 0 < ts["time"].iloc[-1] < 60
    assert not list(out.glob(".*.tmp"))  # only complete files


@pytest.mark.slow
def test_sigkill_during_flight_leaves_a_partial_manifest_and_rerun_works(tmp_path):
    out = tmp_path / "f"
    proc, m = _start(tmp_path, out)
    proc.kill()
    proc.communicate(timeout=60)
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "running" and man["partial"] is True  # never finished
    assert not list(out.glob(".*.tmp"))
    m.write_text(m.read_text().replace("60 s", "0.05 s"))
    res = subprocess.run(
        [sys.executable, "-m", "flapcli.cli", "fly", str(m), "--out", str(out), "--force"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"


def test_interrupt_during_controller_design_exits_130(tmp_path, monkeypatch):
    """Ctrl-C while the controller's identification flights run stops the design (their
    flights report 'interrupted' instead of handing a partial flight to a fit) and fly exits
    130 with the folder marked partial."""
    from types import SimpleNamespace

    from typer.testing import CliRunner

    import flapcli.identify
    from flapcli.cli import app

    monkeypatch.setattr(flapcli.identify, "simulate", lambda *a, **k: SimpleNamespace(status="interrupted"))
    out = tmp_path / "f"
    res = CliRunner().invoke(app, ["fly", str(CONFIGS / "hover_short.yaml"), "--out", str(out)])
    assert res.exit_code == 130, res.output
    assert "interrupted before the flight began" in res.stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "interrupted" and man["partial"] is True
