from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from flapcli.vehicle import Body, Vehicle, Wing, paper_vehicle

# The suite is deterministic by default (the same examples on every run and machine, so that a
# red CI run means a change, not a lucky draw); `--hypothesis-profile=explore` draws new ones.
settings.register_profile("default", derandomize=True, deadline=None, database=None)
settings.register_profile("explore", deadline=None)
settings.load_profile("default")

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


@pytest.fixture
def paper():
    return paper_vehicle()


@pytest.fixture(autouse=True)
def _reports_in_tmp(tmp_path, monkeypatch):
    """Runs without --out write under a temporary reports root, never the repo's."""
    monkeypatch.setenv("FLAPCLI_REPORTS", str(tmp_path / "reports"))
    # flights draw their figures in the test's process (pytest has matplotlib loaded; a child
    # per CPU would load it again for every flight); the tests of the children unset this
    monkeypatch.setenv("FLAPCLI_FIGURE_PROCESSES", "0")


def make_vehicle(chord, taper_frac, length, alpha_deg, dx=2e-3, hw=4e-3, dz=0.0, mass=90e-6):
    return Vehicle(
        name="random",
        mass=mass,
        body=Body(14e-3, 2 * hw, 3e-3),
        wing=Wing(
            chord=chord,
            taper_start=taper_frac * length,
            length=length,
            alpha=float(np.deg2rad(alpha_deg)),
        ),
        wing_root=(dx, hw, dz),
    )
