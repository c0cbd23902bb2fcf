"""freezeout.skip_dead conserves energy: a particle is dead only when its whole cluster (the
particles it is joined to through neighbour lists, directly or through others) has frozen out, so
no pair joins a dead and an evolved particle (docs/physics.md §9.3). Before, every frozen particle
without an unfrozen neighbour was dead, frozen evolved particles kept feeling the pressure of dead
ones that felt nothing back, and an expanding viscous blob lost 6 % of its energy.

Measured on one thread (OMP_NUM_THREADS=1)."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
from hydro_run import engine_settings

from relsph import _core

BLOB: dict[str, Any] = {
    "dimension": 2,
    "coordinates": "cartesian",
    "threads": 1,
    "initial_conditions": {"type": "blob", "tau0": 0.0, "spacing": 0.2, "extent": 5.0, "energy_density": 10.0,
                           "radius": 1.5},
    "time": {"tau_end": 6.0},
    "output": {"times": [3.0, 6.0], "progress": "off"},
    "hydro": {"shear": {"model": "constant", "eta_over_s": 0.2}},
    "freezeout": {"temperature": 0.15, "stop_when_frozen": True},
}  # fmt: skip


@pytest.mark.filterwarnings("ignore")
def test_expanding_viscous_blob_conserves_energy_with_skip_dead(run_hydro: Any) -> None:
    """(2+1)D Cartesian Gaussian blob (2601 particles, peak 10 GeV/fm^3), eta/s = 0.2 from the
    Navier-Stokes start, to full freeze-out (t = 4.6 fm/c). Measured: 47 steps and an energy
    drift of 1.0e-4 with and without skip_dead (before: 166 steps and -6.0e-2 with it); the
    particles that froze out isolated (177) are dead, and their energy is kept exactly."""
    runs = {}
    for skip in (False, True):
        cfg = copy.deepcopy(BLOB)
        cfg["freezeout"]["skip_dead"] = skip
        runs[skip] = run_hydro(cfg, f"blob_{skip}")
    for run in runs.values():
        assert run.result.status == "ok" and run.result.particles == 2601
        assert run.energy_drift() < 1e-3
        assert run.energy_drift() == pytest.approx(1.0e-4, rel=0.2)
    assert runs[True].result.steps == runs[False].result.steps == 47
    assert runs[True].conservation["revival_energy"][-1] == 0.0


def viscous_cartesian(dt: float, skip_dead: bool) -> Any:
    """Settings of the square tests: (2+1)D Cartesian, h = 0.2 fm, eta/s = 0.2, fixed dt [fm/c],
    freeze-out at T = 0.15 GeV."""
    return engine_settings(dimension=2, coordinates="cartesian", tau0=0.0, threads=1, sph={"h": 0.2}, time={"dt": dt},
                           hydro={"shear": {"model": "constant", "eta_over_s": 0.2}},
                           freezeout={"criterion": "temperature", "value": 0.15, "skip_dead": skip_dead})


def initialise_squares(sim: Any, u_cold: float) -> int:
    """The hot square (T = 0.3 GeV, |x|, |y| <= 1 fm) and the cold one (T = 0.1 GeV, x in
    [3, 4] fm) moving at u^x = u_cold, 0.1 fm apart; returns the number of hot particles."""
    hot = np.arange(-1.0, 1.0 + 1e-9, 0.1)
    cold = np.arange(3.0, 4.0 + 1e-9, 0.1)
    parts = [np.column_stack([a.ravel(), b.ravel()]) for a, b in
             (np.meshgrid(hot, hot, indexing="ij"), np.meshgrid(cold, hot, indexing="ij"))]  # fmt: skip
    pos = np.vstack(parts)
    n_hot = len(parts[0])
    vel = np.zeros_like(pos)
    vel[n_hot:, 0] = u_cold
    T = np.where(np.arange(len(pos)) < n_hot, 0.3, 0.1)
    sim.initialise(pos, vel, np.full(len(pos), 0.01), "temperature", T)
    return n_hot


def cluster_simulation(skip_dead: bool, u_cold: float = 0.3) -> Any:
    """(2+1)D Cartesian, h = 0.2 fm: a hot square (T = 0.3 GeV, |x|, |y| <= 1 fm) and, 2 fm away,
    a cold one (T = 0.1 GeV, below T_fo = 0.15 GeV; x in [3, 4] fm) moving away at u^x = u_cold;
    eta/s = 0.2 from pi = 0, fixed dt = 0.02 fm/c."""
    sim = _core.Simulation(viscous_cartesian(0.02, skip_dead))
    n_hot = initialise_squares(sim, u_cold)
    return sim, n_hot


def test_a_detached_frozen_cluster_is_dead_and_streams_freely() -> None:
    """The cold cluster (231 particles) is frozen from the start and joined to no live particle:
    dead from the first step on, it streams freely (u unchanged, x moves by v t) while the hot
    fluid is evolved, and the totals carry it with its initial energy. Energy: measured 3.99e-5
    (skip_dead) against 4.02e-5 without (the fixed step on the hot square's edges); the hot fluid
    is the same in both runs (to round-off)."""
    runs = {}
    for skip in (False, True):
        sim, n_hot = cluster_simulation(skip)
        e0 = sim.conservation()["energy"]
        sim.advance(0.1)  # dead from step 2 on (step 1 finds it frozen)
        early = sim.snapshot()
        sim.advance(0.4)
        runs[skip] = (sim, e0, sim.snapshot(), early)
    sim, e0, snap, early = runs[True]
    n = sim.n_particles
    assert sim.dead == n - n_hot == 231 and sim.revivals == 0
    assert sim.conservation()["revival_energy"] == 0.0
    drift = sim.conservation()["energy"] / e0 - 1
    assert drift == pytest.approx(3.99e-5, rel=0.02)
    u = early["u"][n_hot:]
    np.testing.assert_array_equal(snap["u"][n_hot:], u)
    v = u / np.sqrt(1 + np.sum(u * u, axis=1))[:, None]
    np.testing.assert_allclose(snap["position"][n_hot:], early["position"][n_hot:] + v * 0.3, rtol=0, atol=1e-12)
    assert np.all(v[:, 0] > 0.25)  # it does move (u^x = 0.3 and its own expansion)
    # the hot fluid is the same to round-off (not bit for bit: the neighbour list is rebuilt
    # when the fastest particle has moved far enough, and the cold square moves differently in
    # the two runs, so the lists are rebuilt at other times and sum in another order)
    live = runs[False][2]
    for key in ("temperature", "position", "u"):
        np.testing.assert_allclose(snap[key][:n_hot], live[key][:n_hot], rtol=1e-13, atol=1e-14)
    off, e_off = runs[False][0], runs[False][1]
    assert off.dead == 0
    assert off.conservation()["energy"] / e_off - 1 == pytest.approx(4.02e-5, rel=0.02)


def test_a_frozen_cluster_joined_to_live_fluid_is_evolved() -> None:
    """The same cold square placed next to the hot one (x in [1.1, 2.1] fm: within reach): it is
    frozen but joined to live fluid, so it is evolved, not dead -- even its far side, which no
    unfrozen particle reaches (the old rule killed those). dt = 0.005 fm/c: the hot/cold interface
    deforms at 148/fm (the fixed step's stability bound is 0.0068 fm/c). Energy: measured 1.03e-5 (the
    interface particles beyond hydro.max_knudsen are ideal fluid; below 1e-5 before the cut)."""
    sim = _core.Simulation(viscous_cartesian(0.005, True))
    x = np.arange(-1.0, 2.1 + 1e-9, 0.1)
    y = np.arange(-1.0, 1.0 + 1e-9, 0.1)
    X, Y = np.meshgrid(x, y, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel()])
    T = np.where(pos[:, 0] <= 1.0 + 1e-9, 0.3, 0.1)
    sim.initialise(pos, np.zeros_like(pos), np.full(len(pos), 0.01), "temperature", T)
    e0 = sim.conservation()["energy"]
    sim.advance(0.2)
    assert sim.dead == 0
    assert abs(sim.conservation()["energy"] / e0 - 1) < 2e-5


def approaching_clusters(eos: Any) -> tuple[Any, int]:
    """cluster_simulation's squares, the cold one moving towards the hot one (u^x = -0.6), with
    the closed-form conformal EoS (eos None) or an iteratively inverted one; dt = 0.005 fm/c (the
    clusters collide)."""
    s = viscous_cartesian(0.005, True)
    sim = _core.Simulation(s, eos) if eos is not None else _core.Simulation(s)
    n_hot = initialise_squares(sim, -0.6)
    return sim, n_hot


@pytest.mark.parametrize("family", ["conformal", "tanh_conformal"])
def test_snapshots_do_not_change_the_evolution(family: str) -> None:
    """A snapshot refreshes every particle, dead ones included (it shows their current
    thermodynamics): the evolution after it must be the one without it, bit for bit. The cold
    square is dead until the hot fluid reaches it, then all of its 231 particles revive. With an
    iteratively inverted EoS (tanh_conformal) a revived particle restarts its inversion from the
    solution it died with; before, it restarted from whatever the last snapshot had computed for
    it, and a snapshot every 0.05 fm/c moved u by 2.8e-12 at t = 1.95 fm/c."""
    from relsph.eos import make_eos

    eos = make_eos("tanh_conformal") if family == "tanh_conformal" else None
    runs = []
    for extra in (False, True):
        sim, n_hot = approaching_clusters(eos)
        saw_dead = False
        for t in np.arange(0.05, 1.96, 0.05):
            sim.advance(float(t))
            saw_dead |= sim.dead == 231
            if extra:
                sim.snapshot()
        assert saw_dead and sim.dead == 0 and sim.revivals == 231
        runs.append((sim.snapshot(), sim.conservation()["revival_energy"], sim.steps))
    (a, ra, na), (b, rb, nb) = runs
    assert na == nb and ra == rb != 0.0
    for key in ("position", "u", "temperature", "shear_stress"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
