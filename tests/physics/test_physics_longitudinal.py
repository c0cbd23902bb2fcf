"""(1+1)D accelerating longitudinal flow, a = 1.2 (docs/physics.md §10.4), compared per particle at its
current eta in the central region |eta| < 3 (the grid ends at |eta| = 5; the edge rarefaction
reaches |eta| ~ 4.3 by tau = 3)."""

from __future__ import annotations

import numpy as np

from analytic import longitudinal

A, T0, ETA0, E0, TAU0 = 1.2, 1.0, 0.0, 10.0, 1.0
CENTRAL = 3.0


def config(spacing_eta: float, h_eta: float, tau_end: float) -> dict:
    return {
        "dimension": 1,
        "coordinates": "milne",
        "initial_conditions": {
            "type": "longitudinal", "a": A, "t0": T0, "eta0": ETA0, "e0": E0, "eta_max": 5.0,
            "spacing_eta": spacing_eta, "tau0": TAU0,
        },
        "sph": {"h_eta": h_eta},
        "time": {"tau_end": tau_end},
        "output": {"times": [2.0, 3.0] if tau_end == 3.0 else [tau_end]},
    }


def errors(snap: dict, tau: float) -> tuple[float, float]:
    eta = snap["position"][:, 0]
    m = np.abs(eta) < CENTRAL
    e_ref = longitudinal.energy_density(tau, eta[m], A, T0, ETA0, E0, TAU0)
    u_ref = longitudinal.tau_u_eta(tau, eta[m], A, T0, ETA0)
    l2 = float(np.sqrt(np.sum((snap["energy_density"][m] - e_ref) ** 2) / np.sum(e_ref**2)))
    return l2, float(np.max(np.abs(snap["u"][m, 0] - u_ref)))


def test_longitudinal_flow(run_hydro) -> None:
    run = run_hydro(config(0.02, 0.04, 3.0))
    for tau in (2.0, 3.0):
        l2, du = errors(run.at(tau), tau)
        assert l2 < 1e-2, (tau, l2)  # measured 5.1e-4 (tau 2), 4.7e-4 (tau 3)
        assert du < 1e-2, (tau, du)  # measured 5.7e-4, 7.7e-4 (|tau u^eta| up to 1.7 here)


def test_longitudinal_error_falls_with_particles_per_h(run_hydro) -> None:
    # At fixed h_eta the error falls as the particle spacing shrinks (the SPH sums become
    # better quadratures): measured L2 5.7e-4 -> 4.1e-5 at tau = 1.5.
    coarse = errors(run_hydro(config(0.02, 0.04, 1.5), "coarse").at(1.5), 1.5)[0]
    fine = errors(run_hydro(config(0.01, 0.04, 1.5), "fine").at(1.5), 1.5)[0]
    assert fine < coarse / 4.0, (coarse, fine)
    assert fine < 1e-4
