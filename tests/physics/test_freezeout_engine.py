"""The engine's freeze-out surface: ideal Gubser flow against the analytic surface, and the
energy balance of a closed Cartesian run (docs/physics.md §9)."""

from __future__ import annotations

import numpy as np
import pytest
from hydro_run import engine_settings
from scipy.optimize import brentq

from relsph import _core

from analytic.gubser import temperature as gubser_temperature

HBARC = 0.1973269804


def _gubser(spacing: float, T_f: float, tau_end: float) -> tuple[dict[str, np.ndarray], float]:
    sim = _core.Simulation(engine_settings(dimension=2, coordinates="milne", tau0=1.0, sph={"h": 2 * spacing},
                                           freezeout={"criterion": "temperature", "value": T_f}))
    g = np.arange(-round(5.0 / spacing), round(5.0 / spacing) + 1) * spacing
    X, Y = (m.ravel() for m in np.meshgrid(g, g, indexing="ij"))
    r = np.hypot(X, Y)
    kappa = np.arctanh(2 * 1.0 * r / (1 + 1.0 + r * r))
    ur = np.sinh(kappa)
    with np.errstate(invalid="ignore", divide="ignore"):
        ux, uy = np.where(r > 0, ur * X / r, 0), np.where(r > 0, ur * Y / r, 0)
    T0 = gubser_temperature(1.0, r, 1.0, 1.2)
    sim.initialise(np.c_[X, Y], np.c_[ux, uy], np.full(X.size, spacing**2), "temperature", T0)
    sim.advance(tau_end)
    sim.snapshot()  # the last step's crossings are collected when the final state is evaluated
    return sim.freezeout_surface(), spacing


@pytest.mark.slow
def test_gubser_surface_matches_analytic() -> None:
    T_f = 0.15
    surface, _ = _gubser(0.05, T_f, 3.0)
    x = surface["position"]
    r = np.hypot(x[:, 1], x[:, 2])
    inner = (r < 2.0) & (r > 0.2)
    assert inner.sum() > 1000

    def tau_f(radius: float) -> float:
        return brentq(lambda t: gubser_temperature(t, radius, 1.0, 1.2) - T_f, 0.5, 10.0)

    exact = np.array([tau_f(ri) for ri in r[inner]])
    rel = np.abs(x[inner, 0] - exact) / exact
    assert rel.max() < 5e-3, rel.max()
    # normal direction: (dsigma_tau, dsigma_r) parallel to (1, -d tau_f/dr)
    eps = 1e-5
    slope = np.array([(tau_f(ri + eps) - tau_f(ri - eps)) / (2 * eps) for ri in r[inner]])
    ds = surface["dsigma"][inner]
    ds_r = (ds[:, 1] * x[inner, 1] + ds[:, 2] * x[inner, 2]) / r[inner]
    a = np.c_[ds[:, 0], ds_r] / np.hypot(ds[:, 0], ds_r)[:, None]
    b = np.c_[np.ones_like(slope), -slope] / np.hypot(1.0, slope)[:, None]
    angle = np.arccos(np.clip(np.sum(a * b, axis=1), -1.0, 1.0))
    assert angle.mean() < 0.02 and angle.max() < 0.05, (angle.mean(), angle.max())
    # every element is at the threshold; u is normalised; (2+1)D: no eta components
    np.testing.assert_allclose(surface["temperature"], T_f, rtol=2e-2)
    u = surface["u"]
    np.testing.assert_allclose(u[:, 0] ** 2 - np.sum(u[:, 1:] ** 2, axis=1), 1.0, rtol=1e-9)
    assert np.all(surface["dsigma"][:, 3] == 0.0) and np.all(x[:, 3] == 0.0)


def _blob_balance(spacing: float) -> float:
    e_f = 0.05
    sim = _core.Simulation(engine_settings(dimension=2, coordinates="cartesian", tau0=0.0, sph={"h": 2 * spacing},
                                           freezeout={"criterion": "energy_density", "value": e_f}))
    g = np.arange(-round(4 / spacing), round(4 / spacing) + 1) * spacing
    P = np.stack([m.ravel() for m in np.meshgrid(g, g, indexing="ij")], axis=1)
    e = np.exp(-np.sum(P**2, axis=1) / 2.0)
    keep = e > 1e-5
    sim.initialise(P[keep], np.zeros((keep.sum(), 2)), np.full(keep.sum(), spacing**2), "energy_density", e[keep])

    def energies() -> tuple[np.ndarray, np.ndarray]:
        snap = sim.snapshot()
        gamma = sim.view("gamma")
        t00 = (snap["energy_density"] + snap["pressure"]) * gamma**2 - snap["pressure"]
        return sim.view("weight") / sim.view("sigma_star") * t00, snap["energy_density"]

    E0, e0 = energies()
    hot = e0 > e_f
    sim.advance(2.0)
    E1, e1 = energies()
    surface = sim.freezeout_surface()
    u, ds = surface["u"], surface["dsigma"]
    w, p = surface["energy_density"] + surface["pressure"], surface["pressure"]
    # T^{mu 0} dsigma_mu for the ideal fluid, mostly-minus metric
    flux = w * u[:, 0] * np.sum(u * ds, axis=1) - p * ds[:, 0]
    inside = E1[hot & (e1 > e_f)].sum()
    return float((inside + flux.sum()) / E0[hot].sum() - 1.0)


def test_closed_cartesian_energy_balance() -> None:
    """Surface flux + fluid still above the threshold = initial energy above it, to 1e-2."""
    assert abs(_blob_balance(0.1)) < 1e-2


def test_freezeout_off_by_default_and_rejects_bad_criterion() -> None:
    s = engine_settings(dimension=1, coordinates="milne")
    sim = _core.Simulation(s)
    eta = np.linspace(-1, 1, 41)[:, None]
    sim.initialise(eta, np.zeros_like(eta), np.full(41, 0.05), "temperature", np.full(41, 0.3))
    sim.advance(2.0)
    assert sim.freezeout_surface()["position"].shape == (0, 4)
    s.freezeout.criterion = "entropy"
    with pytest.raises(_core.EngineError, match="freezeout"):
        _core.Simulation(s)
    s.freezeout.criterion, s.freezeout.value = "temperature", -0.1
    with pytest.raises(_core.EngineError, match="freezeout.temperature must be > 0"):
        _core.Simulation(s)


def test_run_writes_a_surface_the_exporters_read(tmp_path) -> None:
    """config -> run -> `freezeout` group -> relsph.freezeout reader and exports."""
    from relsph.config import config_from_dict
    from relsph.freezeout import read_iss, read_surface, write_iss
    from relsph.run import run_simulation

    cfg = config_from_dict({
        "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "spacing": 0.1, "extent": 4.0},
        "time": {"tau_end": 2.2}, "output": {"progress": "off"},
        "freezeout": {"temperature": 0.15},
    })
    out = tmp_path / "run.h5"
    run_simulation(cfg, output=str(out), progress=False)
    surface = read_surface(out)
    assert surface.criterion == "temperature" and surface.value == 0.15
    n = surface.position.shape[0]
    assert n > 200
    np.testing.assert_allclose(surface.temperature, 0.15, rtol=2e-2)
    # each element carries its particle's rest-frame volume: u.dsigma > 0 everywhere
    assert np.all(surface.u_dot_dsigma() > 0)
    write_iss(surface, tmp_path / "iss")
    back = read_iss(tmp_path / "iss")
    np.testing.assert_allclose(back.position, surface.position, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(back.dsigma, surface.dsigma, rtol=1e-5, atol=1e-7)


def test_isolated_particle_freezes_out_where_it_is() -> None:
    """A hot particle with no unfrozen neighbour in its kernel (here: none at all) is not resolved
    fluid; it freezes out at the first check with its own state: T above the threshold, and
    dsigma_mu = (J gamma nu/sigma*) u_mu, so u.dsigma = nu/sigma (its rest-frame volume)."""
    sim = _core.Simulation(engine_settings(dimension=2, coordinates="cartesian", tau0=0.0, sph={"h": 0.2},
                                           time={"dt": 0.01}, freezeout={"criterion": "temperature", "value": 0.15}))
    g = np.arange(-1.0, 1.0 + 1e-9, 0.1)
    X, Y = (m.ravel() for m in np.meshgrid(g, g, indexing="ij"))
    pos = np.r_[np.c_[X, Y], [[3.0, 0.0]]]  # the lone particle, 2 fm from the cold block
    n = len(pos)
    T = np.r_[np.full(n - 1, 0.1), 0.3]
    u = np.zeros((n, 2))
    u[-1] = [0.5, 0.0]
    sim.initialise(pos, u, np.full(n, 0.01), "temperature", T)
    sim.advance(0.03)
    sim.snapshot()
    assert sim.frozen == n and sim.isolated == 1
    el = sim.freezeout_surface()
    assert el["temperature"].shape == (1,) and el["temperature"][0] == pytest.approx(0.3, rel=1e-2)
    ue, ds = el["u"][0], el["dsigma"][0]
    volume = sim.view("weight")[-1] / sim.view("sigma_star")[-1]  # nu/sigma*, fm^2
    gamma = np.sqrt(1.0 + 0.25)
    np.testing.assert_allclose(ue, [gamma, 0.5, 0.0, 0.0], rtol=1e-12)
    np.testing.assert_allclose(ds, gamma * volume * np.array([gamma, -0.5, 0.0, 0.0]), rtol=1e-12)
    u_dot = ue[0] * ds[0] + ue[1] * ds[1] + ue[2] * ds[2]
    assert u_dot == pytest.approx(gamma * volume, rel=1e-12)  # nu/sigma = J gamma nu/sigma*


def test_run_stops_when_every_particle_has_frozen_out(tmp_path) -> None:
    """freezeout.stop_when_frozen: the run ends as soon as the last particle froze out (ideal
    Gubser flow, T_fo = 0.15 GeV: before tau = 2.5 fm/c), with its last snapshot then."""
    from relsph.config import ConfigError, config_from_dict
    from relsph.output import read_output
    from relsph.run import format_summary, run_simulation

    base = {
        "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "spacing": 0.1, "extent": 4.0},
        "time": {"tau_end": 10.0}, "output": {"times": [1.5, 10.0]},
        "freezeout": {"temperature": 0.15, "stop_when_frozen": True},
    }
    r = run_simulation(config_from_dict(base), output=tmp_path / "stop.h5", progress=False)
    out = read_output(tmp_path / "stop.h5")
    assert r.status == "ok" and r.frozen_out and 1.5 < r.tau < 2.5
    assert [snap["tau"] for snap in out["snapshots"]] == [1.0, 1.5, r.tau]
    assert out["run"]["frozen_out"] == 1 and out["run"]["frozen"] == r.particles == r.frozen
    assert np.all(out["snapshots"][-1]["frozen"] == 1)
    assert np.all(out["snapshots"][-1]["temperature"] < 0.15)
    assert "every particle had frozen out" in format_summary(r)
    with pytest.raises(ConfigError, match=r"freezeout\.stop_when_frozen needs freezeout\.temperature"):
        config_from_dict({**base, "freezeout": {"stop_when_frozen": True}})
