"""Charge diffusion (docs/physics.md §4.4, §5.4; docs/config.md hydro.diffusion).

- a small baryon Gaussian in a static medium spreads as the telegraph equation says:
  tau_V d^2n/dt^2 + dn/dt = D d^2n/dx^2 with D = kappa/(chi T), chi = dn/dmu = 4 c T^2 (conformal
  EoS with charges, T0 = mu_B0), so its variance grows by 2 D (t - tau_V (1 - exp(-t/tau_V)));
- total B conserved to round-off (pair-antisymmetric divergence), entropy produced;
- the same Gaussian in a medium moving at v = 0.3 and 0.6: the lab-frame profile against the
  Fourier solution of the covariant linear equations (tests/analytic/moving_diffusion.py), which
  the form that drops V^t and u D(mu/T) misses by 2-5 %;
- Milne (1+1)D: the same bookkeeping along eta_s; through the configuration; bad input.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from analytic import moving_diffusion
from hydro_run import engine_settings
from relsph import _core
from relsph.config import ConfigError, config_from_dict
from relsph.eos import make_eos

ROOT = Path(__file__).resolve().parents[2]
HBARC = 0.1973269804
C_EOS = 4.6332309550


def gaussian_medium(kappa: float, C_tau: float, dx: float = 0.02, dt: float = 0.002, milne: bool = False,
                    velocity: float = 0.0, extent: tuple[float, float] = (-4.0, 4.0),
                    kinetic: float | None = None) -> tuple[Any, Any]:
    """A 1D uniform medium at T = 0.3 GeV (moving at `velocity`) with a small baryon Gaussian,
    mu_B/T = 0.01 exp(-x^2 / 2 w^2), w = 0.5 fm, and diffusion kappa/T^2 (or the kinetic model
    with C = `kinetic`), tau_V = C_tau/T."""
    diffusion = {"model": "constant", "kappa_over_T2": [kappa, 0, 0, 0, 0, 0, 0, 0, 0], "tau_coefficient": C_tau}
    if kinetic is not None:
        diffusion.update(model="kinetic", kinetic_coefficient=kinetic)
    s = engine_settings(dimension=1, coordinates="milne" if milne else "cartesian", tau0=1.0 if milne else 0.0,
                        sph={"h": 2 * dx, "h_eta": 2 * dx}, time={"dt": dt},
                        hydro={"charges": ["B"], "diffusion": diffusion})
    sim = _core.Simulation(s, make_eos("conformal"))
    x = np.arange(extent[0], extent[1] + 1e-9, dx)
    n = x.size
    T, w = 0.3, 0.5
    mu = np.zeros((n, 3))
    mu[:, 0] = 0.01 * T * np.exp(-(x**2) / (2 * w**2))
    sim.initialise(x[:, None], np.full((n, 1), velocity / math.sqrt(1 - velocity**2)), np.full(n, dx), "temperature",
                   np.full(n, T), charge_field="chemical_potential", charges=mu)
    return sim, s


def gaussian_run(kappa: float, C_tau: float, dx: float = 0.02, dt: float = 0.002, t_end: float = 2.0,
                 milne: bool = False, kinetic: float | None = None) -> tuple[Any, dict, dict, float, float]:
    sim, s = gaussian_medium(kappa, C_tau, dx, dt, milne, kinetic=kinetic)

    def second_moment() -> float:
        snap = sim.snapshot()
        xx = snap["position"][:, 0]
        m = np.abs(xx) < 3.0
        q = (snap["volume"] * snap["charge_density"][:, 0])[m]
        return float(np.sum(q * xx[m] ** 2) / np.sum(q))

    c0 = sim.conservation()
    m0 = second_moment()
    sim.advance(s.tau0 + t_end)
    c1 = sim.conservation()
    m1 = second_moment()
    return sim, c0, c1, m0, m1


@pytest.mark.parametrize("C_tau", [0.1, 0.5])
def test_gaussian_spreads_as_the_telegraph_equation(C_tau: float) -> None:
    kappa, t = 1.0, 2.0
    sim, c0, c1, m0, m1 = gaussian_run(kappa, C_tau)
    T = 0.3 / HBARC
    D = kappa / (4 * C_EOS * T)  # kappa T^2 / (chi T), chi = 4 c T^2 at mu = 0 [fm]
    tau_V = C_tau / T
    growth = 2 * D * (t - tau_V * (1 - math.exp(-t / tau_V)))
    assert (m1 - m0) / growth - 1 == pytest.approx(0.0, abs=3e-3)  # measured 2.1e-4 / 3.1e-4
    assert c1["charges"][0] == pytest.approx(c0["charges"][0], rel=1e-13)  # measured 4e-16
    assert c1["entropy"] > c0["entropy"]  # diffusion produces entropy
    snap = sim.snapshot()
    V = snap["diffusion_current"]
    assert V.shape == (snap["position"].shape[0], 3)
    x = snap["position"][:, 0]
    # Fick: the current flows down the gradient, outwards on both sides of the bump
    assert np.all(V[(x > 0.3) & (x < 1.5), 0] > 0) and np.all(V[(x < -0.3) & (x > -1.5), 0] < 0)
    assert np.all(V[:, 1:] == 0.0)  # S and Q are not evolved


@pytest.mark.parametrize("v", [0.3, 0.6])
def test_gaussian_in_a_moving_medium(v: float) -> None:
    """Diffusion is covariant: in a uniform flow the lab-frame profile follows the boosted
    equations (V^t = v V^x in the charge flux, the u D(mu/T) part of nabla^mu(mu/T), the
    projector term), not just an advected telegraph equation."""
    kappa, C_tau, t_end, T, w = 1.0, 0.5, 2.0, 0.3, 0.5
    sim, _ = gaussian_medium(kappa, C_tau, velocity=v, extent=(-7.0, 9.0))
    amplitude = float(sim.snapshot()["charge_density"][:, 0].max())
    c0 = sim.conservation()
    sim.advance(t_end)
    snap = sim.snapshot()
    Ti = T / HBARC
    D, tau_V = kappa / (4 * C_EOS * Ti), C_tau / Ti
    grid = (np.arange(4096) - 2048) * (60.0 / 4096)
    initial = amplitude * np.exp(-(grid**2) / (2 * w**2))
    xx = snap["position"][:, 0]
    near = np.abs(xx - v * t_end) < 3.0  # the bump, away from the fluid's free ends
    nB = snap["charge_density"][near, 0]
    full = moving_diffusion.density(xx[near], t_end, v, D, tau_V, initial, grid)
    first = moving_diffusion.density(xx[near], t_end, v, D, tau_V, initial, grid, first_order=True)
    err = float(np.sqrt(np.sum((nB - full) ** 2) / np.sum(full**2)))
    err_first = float(np.sqrt(np.sum((nB - first) ** 2) / np.sum(first**2)))
    # measured: 7.8e-4 (v 0.3), 1.1e-3 (v 0.6; 8.2e-4 at dx 0.01); against the first-order form
    # 1.7e-2, 5.1e-2; at rest 6.6e-4
    assert err < 2e-3, err
    assert err_first > 10 * err, (err, err_first)
    assert sim.conservation()["charges"][0] == pytest.approx(c0["charges"][0], rel=1e-13)
    # the conserved total is the lab-frame charge sum vol (gamma n + V^t): without the V^t part
    # the sum is off by far more than round-off (measured 5.2e-7 at v = 0.6)
    gamma = np.sqrt(1 + snap["u"][:, 0] ** 2)
    V_t = snap["u"][:, 0] * snap["diffusion_current"][:, 0] / gamma  # u_mu V^mu = 0
    lab = float(np.sum(snap["volume"] * (gamma * snap["charge_density"][:, 0] + V_t)))
    no_Vt = float(np.sum(snap["volume"] * gamma * snap["charge_density"][:, 0]))
    assert lab == pytest.approx(c0["charges"][0], rel=1e-12)
    assert abs(no_Vt / c0["charges"][0] - 1) > 1e-7


def test_no_diffusion_without_kappa() -> None:
    _, c0, c1, m0, m1 = gaussian_run(0.0, 0.5, t_end=0.5)
    assert abs(m1 - m0) < 1e-4 * m0  # measured 1.8e-5: the fluid itself (its free ends) only
    assert c1["charges"][0] == c0["charges"][0]


def test_milne_eta_diffusion_conserves_baryon_number() -> None:
    sim, c0, c1, m0, m1 = gaussian_run(1.0, 0.5, milne=True, t_end=1.0)
    assert c1["charges"][0] == pytest.approx(c0["charges"][0], rel=1e-13)
    assert m1 > m0 * 1.01  # spreads in eta_s (and the Bjorken expansion keeps eta_s fixed)


def diffusion_config(**diffusion: Any) -> dict[str, Any]:
    return {
        "dimension": 2,
        "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 3.0, "viscous": True,
                               "mu_over_T": [0.5, 0.0, 0.0]},
        "sph": {"h": 0.2},
        "time": {"tau_end": 1.3},
        "output": {"times": [1.3]},
        "hydro": {
            "charges": ["B"],
            "diffusion": {"model": "constant", **diffusion},
            "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
        },
    }


def test_gubser_with_diffusion_through_the_config(run_hydro: Any) -> None:
    run = run_hydro(diffusion_config(kappa_over_T2=0.5, tau_coefficient=0.5), "diffusive")
    plain_cfg = diffusion_config()
    del plain_cfg["hydro"]["diffusion"]
    plain = run_hydro(plain_cfg, "plain")
    q = run.conservation["charges"][:, 0]
    np.testing.assert_allclose(q, q[0], rtol=1e-12)  # 1e-8 is the requirement with diffusion
    a, b = run.at(1.3), plain.at(1.3)
    # viscous Gubser flow with charges has mu/T varying in rho (ideal flow would not): the
    # currents move baryons; the same run without diffusion keeps N_B per particle
    change = np.max(np.abs(a["charge_density"][:, 0] / b["charge_density"][:, 0] - 1))
    assert change > 1e-4, change
    assert "diffusion_current" in a and "diffusion_current" not in b
    text = yaml_text(run)
    assert "kappa_over_T2: 0.5" in text


def yaml_text(run: Any) -> str:
    import h5py

    with h5py.File(run.result.output, "r") as f:
        return str(f.attrs["config"])


def test_config_errors() -> None:
    with pytest.raises(ConfigError, match=r"hydro\.diffusion needs conserved charges"):
        cfg = diffusion_config(kappa_over_T2=0.5)
        cfg["hydro"]["charges"] = []
        cfg["initial_conditions"]["mu_over_T"] = [0.0, 0.0, 0.0]
        config_from_dict(cfg)
    with pytest.raises(ConfigError, match=r"hydro\.diffusion\.kappa_over_T2.*positive semi-definite"):
        config_from_dict(diffusion_config(kappa_over_T2=[[1, 2, 0], [2, 1, 0], [0, 0, 1]]))
    with pytest.raises(ConfigError, match=r"hydro\.diffusion\.kappa_over_T2.*symmetric"):
        config_from_dict(diffusion_config(kappa_over_T2=[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]))
    with pytest.raises(ConfigError, match=r"hydro\.diffusion\.kappa_over_T2: must be >= 0"):
        config_from_dict(diffusion_config(kappa_over_T2=-1.0))
    with pytest.raises(ConfigError, match=r"hydro\.diffusion\.kinetic_coefficient"):
        config_from_dict(diffusion_config(model="kinetic", kinetic_coefficient=0.0))
    with pytest.raises(ConfigError, match=r"hydro\.diffusion\.model"):
        config_from_dict(diffusion_config(model="linear"))
    assert config_from_dict(diffusion_config(model="kinetic")).hydro.diffusion.kinetic_coefficient == 0.4
    s = engine_settings(hydro={"diffusion": {"model": "constant"}})
    with pytest.raises(_core.EngineError, match=r"hydro\.diffusion needs conserved charges"):
        _core.Simulation(s)


def test_knudsen_cut_with_diffusion_keeps_charge_energy_and_momentum(tmp_path: Any) -> None:
    """The Knudsen cut (docs/physics.md §4.7) with diffusion currents: every particle of the
    ICCING-format event (tests/scenes.py, B, S, Q of both signs) with random velocities cut
    (max_knudsen 1e-3) at the first stage of one 1e-6 fm/c step from its Navier-Stokes start:
    V = pi = 0 after it, each net charge unchanged, energy + work and momentum as by the step
    without the cut (the cut of particles carrying currents: the Gubser test below). Measured: 851
    of 854 ideal (3 edge particles at T ~ 30 MeV whose T^{tau mu} and charges have no ideal state on
    their rung stay viscous)."""
    from hydro_run import engine_at_start
    from scenes import iccing_event

    cfg = {
        "dimension": 2, "coordinates": "milne", "threads": 1,
        "initial_conditions": {"type": "ccake", "file": str(iccing_event(tmp_path)), "tau0": 0.6, "energy_cutoff": 1e-7},
        "eos": {"type": "lattice"}, "time": {"tau_end": 1.0, "dt": 1e-6}, "sph": {"adaptive_h": {"enabled": False}},
        "hydro": {"charges": ["B", "S", "Q"], "shear": {"model": "constant", "eta_over_s": 0.2}, "max_knudsen": 1e-3,
                  "diffusion": {"model": "constant", "kappa_over_T2": 0.3}},
    }  # fmt: skip
    sim, state = engine_at_start(cfg, u=lambda st: 0.3 * (np.random.default_rng(3).random(st.u.shape) - 0.5))
    before, start = sim.conservation(), sim.snapshot()
    sim.advance(0.6 + 1e-6, 1)
    after, end = sim.conservation(), sim.snapshot()
    n = state.n_particles
    ideal = end["knudsen_ideal"] == 1
    assert sim.knudsen_cuts == n and ideal.sum() >= 0.99 * n
    assert np.all(end["diffusion_current"][ideal] == 0.0) and np.all(end["shear_stress"][ideal] == 0.0)
    q0, q1 = np.asarray(before["charges"]), np.asarray(after["charges"])
    assert np.all(np.abs(q1 - q0) <= 1e-13 * np.abs(state.charges).sum(axis=0) * 0.16)
    energy = [t["energy"] + t["longitudinal_work"] for t in (before, after)]
    assert abs(energy[1] / energy[0] - 1) < 1e-12
    assert np.linalg.norm(np.asarray(after["momentum"]) - np.asarray(before["momentum"])) / energy[0] < 1e-13


def test_fine_charged_gubser_with_diffusion_runs_with_the_knudsen_cut(run_hydro: Any, tmp_path: Any) -> None:
    """input/gubser_charges.yaml at spacing 0.035 (h 0.07) with diffusion (kappa/T^2 0.3): the
    corner particles of the square grid, beyond the gradient expansion, are ideal fluid by the
    Knudsen cut, now also with diffusion (their currents zero). Measured: 55 steps, energy + work
    7.7e-6, B 1.4e-14, 196 cuts, 100 particles ideal at tau = 2; without the cut (max_knudsen null)
    "non-positive entropy of particle 1 at tau = 1.898 fm/c", a corner particle (it was not applied
    with diffusion before)."""
    import yaml

    from hydro_run import run_config
    from relsph.run import RunError

    cfg = yaml.safe_load((ROOT / "input" / "gubser_charges.yaml").read_text(encoding="utf-8"))
    cfg["initial_conditions"]["spacing"], cfg["sph"]["h"] = 0.035, 0.07
    cfg["hydro"]["diffusion"] = {"model": "constant", "kappa_over_T2": 0.3}
    cfg["threads"] = 1
    cfg["output"] = {"times": [2.0], "progress": "off"}
    run = run_hydro(cfg, "fine")
    assert run.result.status == "ok" and run.result.knudsen_cuts > 0
    assert run.energy_drift() < 1e-4
    q = run.conservation["charges"]
    assert abs(q[-1][0] - q[0][0]) <= 1e-12 * abs(q[0][0])
    last = run.snapshots[-1][1]
    ideal = last["knudsen_ideal"] == 1
    assert ideal.any() and np.all(last["diffusion_current"][ideal] == 0.0)
    cfg["hydro"]["max_knudsen"] = None
    with pytest.raises(RunError, match=r"non-positive entropy of particle 1 at tau = 1\.898\d* fm/c"):
        run_config(cfg, tmp_path / "no_cut.h5")


def test_kinetic_model_spreads_with_D_C_over_3T() -> None:
    """hydro.diffusion.model kinetic (transport.hpp kinetic_kappa): kappa = (C/T) n [coth(mu/T)/3 -
    n T/(e + P)] -> C chi/3 at small mu/T, so D = kappa/(chi T) = C/(3T) whatever the EoS: the
    Gaussian of the telegraph test above (mu_B/T <= 0.01) with C = 0.25, tau_V = 0.5/T spreads as
    the telegraph equation with that D (the n T/(e+P) and mu^2 terms are ~1e-4 here)."""
    s = _core.Settings()
    assert s.hydro.diffusion.kinetic_coefficient == 0.4
    T, t, C, C_tau = 0.3 / HBARC, 2.0, 0.25, 0.5
    _, c0, c1, m0, m1 = gaussian_run(0.0, C_tau, t_end=t, kinetic=C)
    D, tau_V = C / (3 * T), C_tau / T
    growth = 2 * D * (t - tau_V * (1 - math.exp(-t / tau_V)))
    assert (m1 - m0) / growth - 1 == pytest.approx(0.0, abs=3e-3)  # measured 1.3e-4
    assert c1["charges"][0] == pytest.approx(c0["charges"][0], rel=1e-13)
