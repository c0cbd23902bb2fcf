"""Viscous (3+1)D paths: Milne (factorised kernel, tetrad connection) against the (1+1)D run,
and a Cartesian blob's momentum conservation and entropy production."""

from __future__ import annotations

import numpy as np
import pytest
from hydro_run import engine_settings

from relsph import _core


def _shear_settings(dimension: int, coordinates: str) -> "_core.Settings":
    return engine_settings(dimension=dimension, coordinates=coordinates, time={"integrator": "rk4"},
                           hydro={"shear": {"model": "constant", "eta_over_s": 0.2, "tau_pi_coefficient": 5.0}})


@pytest.mark.slow
def test_milne_3d_bjorken_centre_matches_1d() -> None:
    """A box uniform in x, y, eta (Navier-Stokes start) evolves like (1+1)D Bjorken at its centre
    until the rarefaction from the transverse edges (2 fm away, kernel support 0.8 fm) arrives."""
    tau0, tau1, T0 = 0.6, 1.0, 0.5
    deta, dx, L = 0.1, 0.2, 2.0
    eta = np.arange(-1.6, 1.6 + 1e-9, deta)

    def settings(dimension: int) -> "_core.Settings":
        s = _shear_settings(dimension, "milne")
        s.sph.h, s.sph.h_eta, s.tau0, s.time.dt, s.time.integrator = 2 * dx, 2 * deta, tau0, 0.01, "rk2"
        return s

    sim1 = _core.Simulation(settings(1))
    n1 = eta.size
    sim1.initialise(eta[:, None], np.zeros((n1, 1)), np.full(n1, deta), "temperature", np.full(n1, T0),
                    navier_stokes=True)
    sim1.advance(tau1)
    snap1 = sim1.snapshot()
    g = np.arange(-L, L + 1e-9, dx)
    X, Y, E = (m.ravel() for m in np.meshgrid(g, g, eta, indexing="ij"))
    sim3 = _core.Simulation(settings(3))
    n3 = X.size
    sim3.initialise(np.c_[X, Y, E], np.zeros((n3, 3)), np.full(n3, dx * dx * deta), "temperature",
                    np.full(n3, T0), navier_stokes=True)
    sim3.advance(tau1)
    snap3 = sim3.snapshot()
    c1 = np.argmin(np.abs(snap1["position"][:, 0]))
    c3 = np.argmin(np.sum(snap3["position"] ** 2, axis=1))
    # measured: 4e-5 (e) and 6e-5 (tau^2 pi^{eta eta}); a box of half-width 1.2 fm gives 9e-3
    assert abs(snap3["energy_density"][c3] / snap1["energy_density"][c1] - 1) < 2e-4
    np.testing.assert_allclose(snap3["shear_stress"][c3, 9], snap1["shear_stress"][c1, 9], rtol=5e-4)
    # pi^xx = pi^yy = -pi^{eta eta}/2 at rest (tracelessness)
    np.testing.assert_allclose(snap3["shear_stress"][c3, 4], -0.5 * snap3["shear_stress"][c3, 9], rtol=1e-3)
    np.testing.assert_allclose(snap3["shear_stress"][c3, 7], snap3["shear_stress"][c3, 4], rtol=1e-9)


def blob_run(gradients: str) -> tuple[list[dict], dict]:
    """A viscous (shear + bulk) Gaussian blob moving at v = (0.2, -0.1, 0.05) in (3+1)D Cartesian
    coordinates, to t = 0.6 fm/c; `gradients` picks plain / corrected / corrected + deconvolved."""
    s = _shear_settings(3, "cartesian")
    s.sph.gradient_correction = gradients != "plain"
    s.sph.gradient_deconvolution = gradients == "deconvolved"
    s.hydro.bulk.model, s.hydro.bulk.zeta_over_s = "constant", 0.05
    s.eos.type, s.eos.cs2 = "constant_cs2", 0.25
    s.sph.h, s.tau0, s.time.dt, s.time.integrator = 0.5, 0.0, 0.02, "rk2"
    sim = _core.Simulation(s)
    dx = 0.25
    g = np.arange(-2.5, 2.5 + 1e-9, dx)
    P = np.stack([m.ravel() for m in np.meshgrid(g, g, g, indexing="ij")], axis=1)
    e = 0.05 + np.exp(-np.sum(P**2, axis=1) / 2.0)
    v = np.array([0.2, -0.1, 0.05])
    u = np.tile(v / np.sqrt(1 - v @ v), (len(P), 1))
    sim.initialise(P, u, np.full(len(P), dx**3), "energy_density", e, navier_stokes=True)
    rows = [sim.conservation()]
    for t in (0.2, 0.4, 0.6):
        sim.advance(t)
        rows.append(sim.conservation())
    return rows, sim.snapshot()


@pytest.fixture(scope="module")
def blob_runs() -> dict[str, tuple[list[dict], dict]]:
    return {g: blob_run(g) for g in ("plain", "corrected", "deconvolved")}


@pytest.mark.parametrize("gradients", ["plain", "corrected", "deconvolved"])
def test_cartesian_3d_viscous_blob_conserves_momentum_and_produces_entropy(
    blob_runs: dict[str, tuple[list[dict], dict]], gradients: str
) -> None:
    """Also with sph.gradient_correction and gradient_deconvolution: they change the gradient the
    relaxation equations see, not the pair-antisymmetric forces."""
    rows, snap = blob_runs[gradients]
    p0 = rows[0]["momentum"]
    for row in rows[1:]:
        np.testing.assert_allclose(row["momentum"], p0, rtol=0, atol=2e-6 * abs(rows[0]["energy"]))
    entropy = np.array([r["entropy"] for r in rows])
    assert np.all(np.diff(entropy) > 0), entropy
    # transversality u_mu pi^{mu nu} = 0 and tracelessness, kept exactly by the reconstruction
    pi = snap["shear_stress"]
    uu = np.c_[np.sqrt(1 + np.sum(snap["u"] ** 2, axis=1)), snap["u"]]
    full = np.zeros((len(pi), 4, 4))
    for c, (a, b) in enumerate([(a, b) for a in range(4) for b in range(a, 4)]):
        full[:, a, b] = full[:, b, a] = pi[:, c]
    metric = np.array([1.0, -1.0, -1.0, -1.0])
    transverse = np.einsum("na,a,nab->nb", uu, metric, full)
    trace = np.einsum("a,naa->n", metric, full)
    scale = np.max(np.abs(pi))
    assert np.max(np.abs(transverse)) < 1e-10 * scale and np.max(np.abs(trace)) < 1e-10 * scale


def test_cartesian_3d_gradient_options_change_pi(blob_runs: dict[str, tuple[list[dict], dict]]) -> None:
    """Each option acts in (3+1)D: pi differs from the run without it, by less than the
    smoothing error of a blob resolved by two smoothing lengths per width."""
    pi = {g: run[1]["shear_stress"] for g, run in blob_runs.items()}
    scale = np.max(np.abs(pi["plain"]))
    for a, b in (("plain", "corrected"), ("corrected", "deconvolved")):
        change = np.max(np.abs(pi[a] - pi[b])) / scale
        assert 1e-4 < change < 0.3, (a, b, change)  # measured 0.108 and 0.051
