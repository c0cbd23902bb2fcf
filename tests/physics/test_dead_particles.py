"""freezeout.skip_dead: particles whose whole cluster has frozen out stop being evolved as fluid
and stream freely (docs/physics.md §9.3). The live fluid and the freeze-out surface do not change
(a dead particle that a live one reaches again comes back with the state it had when it died,
where free streaming has taken it)."""

from __future__ import annotations

import copy
from typing import Any

import h5py
import numpy as np

BASE: dict[str, Any] = {
    "dimension": 2,
    "coordinates": "milne",
    "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 5.0, "viscous": True},
    "sph": {"h": 0.2},
    "time": {"tau_end": 3.0, "dt": 0.02},
    "output": {"times": [1.2, 3.0]},
    "hydro": {
        "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
        "initial": "analytic",
        "regulator": {"max_inverse_reynolds": 5.0},
    },
    "freezeout": {"temperature": 0.15},
}


def test_skip_dead_keeps_the_surface(run_hydro: Any) -> None:
    runs = {}
    for skip in (False, True):
        cfg = copy.deepcopy(BASE)
        cfg["freezeout"]["skip_dead"] = skip
        runs[skip] = run_hydro(cfg, f"skip_{skip}")
    surfaces = {}
    for skip, run in runs.items():
        with h5py.File(run.result.output, "r") as f:
            surfaces[skip] = f["freezeout/position"][()]
    a, b = surfaces[False], surfaces[True]
    assert a.shape == b.shape and a.shape[0] > 1000  # every particle crossed once
    # crossing times (sorted) agree: measured 2.4e-5 fm/c at most (6.9e-4 while dead particles
    # stood still instead of streaming freely)
    assert np.max(np.abs(np.sort(a[:, 0]) - np.sort(b[:, 0]))) < 3e-3
    # while some fluid was still hot, the ones at rest were counted as dead
    mid = {skip: run.at(1.2) for skip, run in runs.items()}
    hot = mid[False]["temperature"] > 0.15
    assert 0 < hot.sum() < hot.size
    np.testing.assert_allclose(mid[True]["temperature"][hot], mid[False]["temperature"][hot], rtol=2e-3)
    # every snapshot value is current, also for dead particles (refreshed for the output)
    assert np.all(runs[True].at(3.0)["temperature"] < 0.15)
    # a smooth flow: no particle is isolated from the live fluid before it crosses
    assert runs[False].result.isolated == runs[True].result.isolated == 0
    assert np.all(runs[True].at(3.0)["frozen"] == 1)


# Free streaming of dead particles and the dead count: tests/physics/test_skip_dead.py (a Gubser grid
# is one cluster, so none of its particles dies while any of it is unfrozen).
