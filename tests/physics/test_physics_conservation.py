"""An isolated 3D Cartesian Gaussian blob moving with v = (0.3, 0.2, 0.1): the totals of
``sim.conservation()`` are conserved, and their error falls at the integrator's order.

With fixed dt the only source of non-conservation is the time discretisation (the SPH pair
forces are antisymmetric), so halving dt divides the error by 2^p."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hydro_run import HydroRun, run_config

T_END = 0.48  # a whole number of steps for dt = 0.04 and 0.02


def config(integrator: str, dt: float) -> dict:
    return {
        "dimension": 3,
        "coordinates": "cartesian",
        "initial_conditions": {
            "type": "blob", "energy_density": 1.0, "radius": 1.0, "velocity": [0.3, 0.2, 0.1],
            "extent": 2.5, "spacing": 0.25, "energy_cutoff": 1e-3,
        },
        "sph": {"h": 0.5},
        "time": {"tau_end": T_END, "dt": dt, "integrator": integrator},
        "output": {"times": [T_END]},
    }


def drift(run: HydroRun) -> tuple[float, float]:
    """(relative energy change, momentum change / |P0|) between the first and last rows."""
    c = run.conservation
    energy = float(abs(c["energy"][-1] / c["energy"][0] - 1.0))
    p0 = c["momentum"][0]
    momentum = float(np.linalg.norm(c["momentum"][-1] - p0) / np.linalg.norm(p0))
    return energy, momentum


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, float], HydroRun]:
    folder: Path = tmp_path_factory.mktemp("blob")
    return {
        (method, dt): run_config(config(method, dt), folder / f"{method}-{dt}.h5")
        for method in ("rk2", "rk4")
        for dt in (0.04, 0.02)
    }


@pytest.mark.slow
def test_blob_totals_conserved(runs: dict[tuple[str, float], HydroRun]) -> None:
    for key in [("rk2", 0.02), ("rk4", 0.04), ("rk4", 0.02)]:
        run = runs[key]
        assert run.result.steps == round(T_END / key[1])
        energy, momentum = drift(run)
        assert energy < 1e-5, (key, energy)  # measured rk2/0.02: 1.7e-6; rk4/0.04: 7.6e-10
        assert momentum < 1e-5, (key, momentum)
        s = run.conservation["entropy"]
        assert abs(s[-1] / s[0] - 1.0) < 1e-12  # ideal SPH: entropy per particle is constant
    # the blob really expanded (peak e 1 -> 0.92 by t = 0.48) and moved with v
    snap0, snap1 = runs[("rk4", 0.02)].snapshots[0][1], runs[("rk4", 0.02)].snapshots[-1][1]
    assert snap1["energy_density"].max() < 0.95 * snap0["energy_density"].max()
    shift = snap1["position"][np.argmax(snap1["energy_density"])] - snap0["position"][np.argmax(snap0["energy_density"])]
    assert shift[0] > 0.05 and shift[0] > shift[1] > shift[2] > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("method, order", [("rk2", 2), ("rk4", 4)])
def test_conservation_error_order(runs: dict[tuple[str, float], HydroRun], method: str, order: int) -> None:
    big, small = drift(runs[(method, 0.04)]), drift(runs[(method, 0.02)])
    for name, a, b in zip(("energy", "momentum"), big, small):
        observed = np.log2(a / b)
        assert abs(observed - order) < 0.3, (method, name, a, b, observed)  # measured E: rk2 2.01, rk4 4.02; P: 2.03, 4.01
