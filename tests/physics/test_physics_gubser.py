"""Ideal Gubser flow in (2+1)D Milne from tau0 = 1 fm (docs/physics.md §10.1, q = 1/fm, T_hat = 1.2).

The temperature is compared on the particles that start on the lines y = 0 and y = x, which
stay on them by symmetry, at each particle's current radius (Lagrangian), for r <= 3 fm. The
grid (|x|, |y| <= 5 fm) is wide enough that its edge rarefaction never reaches r = 3 fm.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analytic import gubser
from hydro_run import HydroRun, run_config

TIMES = (1.5, 2.0)
RESOLUTIONS = {"fine": (0.05, 0.1), "coarse": (0.1, 0.2)}  # (spacing, h) in fm


def config(spacing: float, h: float) -> dict:
    return {
        "dimension": 2,
        "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "q": 1.0, "T_hat": 1.2, "extent": 5.0, "spacing": spacing, "tau0": 1.0},
        "sph": {"h": h},
        "time": {"tau_end": TIMES[-1]},
        "output": {"times": list(TIMES)},
    }


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, HydroRun]:
    folder: Path = tmp_path_factory.mktemp("gubser")
    return {name: run_config(config(*res), folder / f"{name}.h5") for name, res in RESOLUTIONS.items()}


def on_symmetry_lines(run: HydroRun) -> np.ndarray:
    x, y = run.snapshots[0][1]["position"].T
    return (np.abs(y) < 1e-12) | (np.abs(x - y) < 1e-12)


def temperature_error(run: HydroRun, tau: float) -> float:
    """Relative L2 error of T on the symmetry-line particles with r <= 3 fm at tau."""
    lines = on_symmetry_lines(run)
    snap = run.at(tau)
    x, y = snap["position"].T
    # the particles stay on their lines (the snapshot keeps the initial particle order)
    x0, y0 = run.snapshots[0][1]["position"].T
    assert np.max(np.abs(y[lines & (np.abs(y0) < 1e-12)])) < 1e-9
    assert np.max(np.abs((x - y)[lines & (np.abs(x0 - y0) < 1e-12)])) < 1e-9
    r = np.hypot(x, y)
    m = lines & (r <= 3.0)
    T_ref = gubser.temperature(tau, r[m], 1.0, 1.2)
    return float(np.sqrt(np.sum((snap["temperature"][m] - T_ref) ** 2) / np.sum(T_ref**2)))


@pytest.mark.slow
@pytest.mark.parametrize("tau", TIMES)
def test_gubser_temperature(runs: dict[str, HydroRun], tau: float) -> None:
    # measured: 0.11 % (tau 1.5), 0.24 % (tau 2.0)
    assert temperature_error(runs["fine"], tau) < 5e-3


@pytest.mark.slow
@pytest.mark.parametrize("tau", TIMES)
def test_gubser_error_falls_with_resolution(runs: dict[str, HydroRun], tau: float) -> None:
    # halving spacing and h together: measured 0.26 % -> 0.11 % (tau 1.5), 0.47 % -> 0.24 % (tau 2)
    coarse, fine = temperature_error(runs["coarse"], tau), temperature_error(runs["fine"], tau)
    assert fine < 0.7 * coarse, (coarse, fine)


@pytest.mark.slow
def test_gubser_flow_velocity(runs: dict[str, HydroRun]) -> None:
    run = runs["fine"]
    lines = on_symmetry_lines(run)
    for tau in TIMES:
        snap = run.at(tau)
        r = np.hypot(*snap["position"].T)
        m = lines & (r <= 3.0)
        ur_ref = gubser.radial_velocity(tau, r[m], 1.0)
        ur = np.hypot(*snap["u"][m].T)
        assert np.sqrt(np.sum((ur - ur_ref) ** 2) / np.sum(ur_ref**2)) < 5e-3  # measured 0.15 %, 0.26 %
