"""An ICCING-format event with conserved charges (B, S, Q), viscous, lattice EoS, run to full
freeze-out at the default settings: the targets of a realistic event (docs/physics.md §4.7,
docs/initial_conditions.md "Charges"). Measured on one thread."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from scenes import iccing_config, iccing_event


def test_iccing_event_with_charges_to_freeze_out(tmp_path: Path, run_hydro: Any) -> None:
    """ICCING-format event (tests/scenes.py iccing_event, 0.4 fm cells, 854 particles, charge
    densities of both signs), eta/s = 0.2, lattice EoS ladder, hydro.charges B, S, Q, from the
    default start to freeze-out at 0.15 GeV. Measured: 366 steps to tau = 8.45 fm/c (8 s), the
    particles' initial n_B, n_S, n_Q are the file's, each net charge unchanged (0 difference),
    energy + work 5.8e-5, 0 of 458 elements isolated, hottest element 0.1500 GeV (482 Knudsen
    cuts, 183 EoS rung changes)."""
    path = iccing_event(tmp_path)
    rows = np.loadtxt(path, skiprows=1)
    run = run_hydro(iccing_config(path), "iccing")
    r = run.result
    assert r.status == "ok" and r.charges == ["B", "S", "Q"]
    first = run.snapshots[0][1]
    assert first["charge_density"].shape == (rows.shape[0], 3)
    # the initial state: the file's rest-frame densities (u = 0 at tau0), in the file's order
    order = np.lexsort((rows[:, 1], rows[:, 0]))
    got = np.lexsort((first["position"][:, 1], first["position"][:, 0]))
    np.testing.assert_allclose(first["charge_density"][got], rows[order, 3:6], rtol=1e-9,
                               atol=1e-9 * np.abs(rows[:, 3:6]).max())
    q = run.conservation["charges"]
    scale = np.sum(np.abs(rows[:, 3:6]), axis=0) * 0.16
    assert np.all(np.abs(q[-1] - q[0]) <= 1e-12 * scale)
    assert run.energy_drift() < 1e-3
    import h5py

    with h5py.File(r.output, "r") as f:
        T = f["freezeout/temperature"][()]
    assert r.isolated <= 0.01 * T.size
    assert T.max() <= 1.03 * 0.15
