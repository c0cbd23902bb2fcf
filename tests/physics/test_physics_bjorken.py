"""Ideal Bjorken flow in (1+1)D Milne: e ~ tau^(-4/3) in the central region (docs/physics.md §10.3)."""

from __future__ import annotations

import numpy as np

from analytic import bjorken

TAU0 = 0.6
CONFIG = {
    "dimension": 1,
    "coordinates": "milne",
    "initial_conditions": {"type": "bjorken", "T0": 0.5, "eta_max": 4.0, "spacing_eta": 0.05, "tau0": TAU0},
    "time": {"tau_end": 10 * TAU0},
    "output": {"times": [2 * TAU0, 5 * TAU0, 10 * TAU0]},
}


def test_bjorken_cooling(run_hydro) -> None:
    run = run_hydro(CONFIG)
    tau_first, first = run.snapshots[0]
    assert tau_first == TAU0
    eta0 = first["position"][:, 0]
    central = np.abs(eta0) < 1.0  # the edges at |eta| = 4 rarefy inwards by ~c_s ln 10 ~ 1.3
    assert central.sum() == 39
    e0, T0 = first["energy_density"][central], first["temperature"][central]
    np.testing.assert_allclose(T0, 0.5, rtol=1e-12)
    for tau, snap in run.snapshots[1:]:
        e = snap["energy_density"][central]
        rel_e = np.max(np.abs(e / bjorken.energy_density(tau, e0, TAU0) - 1.0))
        rel_T = np.max(np.abs(snap["temperature"][central] / bjorken.temperature(tau, T0, TAU0) - 1.0))
        assert rel_e < 1e-4, (tau, rel_e)  # measured 1.1e-8 at tau = 10 tau0
        assert rel_T < 1e-4, (tau, rel_T)
        # boost invariance: central particles stay at rest, where they started (the engine's
        # float-rounded kernel factors leave ~1e-8 of noise)
        assert np.max(np.abs(snap["u"][central])) < 1e-6
        assert np.max(np.abs(snap["position"][central, 0] - eta0[central])) < 1e-6
    assert run.snapshots[-1][0] == 10 * TAU0


def test_bjorken_conservation(run_hydro) -> None:
    cons = run_hydro(CONFIG).conservation
    total = cons["energy"] + cons["longitudinal_work"]
    # the energy per unit rapidity falls as tau^(-1/3) but energy + pdV work is conserved
    assert cons["energy"][-1] / cons["energy"][0] < 0.5
    assert np.max(np.abs(total / total[0] - 1.0)) < 1e-3
    np.testing.assert_allclose(cons["entropy"], cons["entropy"][0], rtol=1e-12)
    np.testing.assert_allclose(cons["momentum"], 0.0, atol=1e-8 * cons["energy"][0])
