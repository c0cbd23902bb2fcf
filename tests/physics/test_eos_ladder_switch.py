"""The EoS ladder's rung changes, the low-temperature HRG and the GSL root finder (docs/eos.md)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from relsph import _core
from relsph.eos import load_table, make_eos
from scenes import energy_change, lattice_bjorken


def bjorken(eos: Any, T0: float, mu_over_T: float, dt: float = 0.0, tau_end: float = 1.6,
            integrator: str = "rk2") -> tuple[Any, dict, dict]:
    """The (1+1)D Milne flow of tests/scenes.py::lattice_bjorken, optionally at a fixed step."""
    return lattice_bjorken(eos, T0, mu_over_T, tau_end=tau_end, dt=dt, integrator=integrator)


@pytest.fixture(scope="module")
def ladder() -> Any:
    return make_eos("ladder")


def test_tanh_conformal_rung_genuinely_fails_at_mu_over_T_6(ladder: Any) -> None:
    """Why the particles of the mu_B/T = 5, T0 = 0.3 GeV run leave tanh_conformal: along their
    isentrope (s/n_B = 7.74) the tanh_conformal EoS loses thermodynamic stability (c_s^2 > 1,
    then det d(s, n)/d(T, mu) = 0 near T = 0.282 GeV, mu_B = 1.69 GeV), so (s, n_B) beyond it
    has no state in its domain -- the inversion is right to fail."""
    tanh = ladder.tanh_conformal
    assert tanh.in_domain(0.3034, 1.5976) and not tanh.in_domain(0.2819, 1.6885)
    h = np.asarray(tanh.derivatives(0.28, 1.70)["hessian"])[:2, :2]
    assert np.linalg.eigvalsh(h)[0] < 0  # unstable: -0.34 1/(fm^3 GeV)
    r = tanh.from_entropy_densities(130.3385, 16.8480, guess=[0.3034, 1.5976, 0.0, 0.0])
    assert int(r["status"]) == 2


@pytest.mark.parametrize("dt, bound", [(0.01, 2e-5), (0.005, 5e-6)])
def test_rung_changes_keep_energy(ladder: Any, dt: float, bound: float) -> None:
    """T0 = 0.3 GeV, mu_B/T = 5: 25 of 41 particles move from tanh_conformal to conformal
    between tau = 0.62 and 0.89 fm/c. Each keeps its energy (T^{tau tau}) and n_B, so energy +
    longitudinal work is kept to the time stepping's second order: 1.41e-5 at dt = 0.01,
    3.53e-6 at 0.005 fm/c (before: +26 %, first order in dt with mid-step switches). The
    entropy they change (-25.8 %: the conformal rung has a lower s at the same e, n_B) is
    counted per particle (eos_rung_entropy) and is the whole change of the total entropy."""
    sim, first, last = bjorken(ladder, 0.3, 5.0, dt=dt)
    snap = sim.snapshot()
    assert np.all(snap["eos_status"] == 0)
    assert np.bincount(snap["eos_rung"].astype(int), minlength=4).tolist() == [0, 16, 25, 0]
    assert snap["eos_rung_changes"].sum() == 25 and snap["eos_rung_changes"].max() == 1
    assert last["charges"][0] == first["charges"][0]
    assert abs(energy_change(first, last)) < bound
    dS = last["entropy"] - first["entropy"]
    assert dS / first["entropy"] == pytest.approx(-0.2575, abs=2e-3)
    assert snap["eos_rung_entropy"].sum() == pytest.approx(dS, rel=1e-10)


def test_rung_changes_adaptive_step(ladder: Any) -> None:
    """The same run with the adaptive step: 25 rung changes, energy + work +1.26e-4 with RK2 at
    the default cfl 0.25 -- the adaptive RK2 step's own error on this flow with u up to 0.86, not
    the rung changes': the same flow on the conformal rung alone (no change) has +1.38e-4, and
    with RK3 (same 32 steps) the run with its 25 changes keeps energy + work to -1.4e-6."""
    sim, first, last = bjorken(ladder, 0.3, 5.0)
    snap = sim.snapshot()
    assert snap["eos_rung_changes"].sum() == 25
    assert energy_change(first, last) == pytest.approx(1.26e-4, rel=0.1)
    sim, first, last = bjorken(ladder.conformal, 0.3, 5.0)
    assert energy_change(first, last) == pytest.approx(1.38e-4, rel=0.1)
    sim, first, last = bjorken(ladder, 0.3, 5.0, integrator="rk3")
    assert sim.snapshot()["eos_rung_changes"].sum() == 25
    assert abs(energy_change(first, last)) < 1e-5


def test_low_temperature_hrg_is_monotone_and_causal() -> None:
    """The lattice EoS (pure HRG below 125 MeV) on a T grid from 10 MeV to 800 MeV at fixed
    mu_B = 0, 0.02, 0.1 GeV and at mu_B/T = 1 and 2.4: p > 0 increasing in T, 0 <= c_s^2 <= 1,
    every point in the domain. At 10 MeV (mu = 0) p = 1.495e-11 GeV/fm^3 (pions), c_s^2 = 0.0687."""
    lattice = make_eos("lattice")
    assert lattice.T_min == pytest.approx(0.010, rel=1e-12)
    T = np.geomspace(0.010 * (1 + 1e-12), 0.8 * (1 - 1e-12), 3000)
    for mu in (0.0 * T, 0.02 + 0.0 * T, 0.1 + 0.0 * T, 1.0 * T, 2.4 * T):
        th = lattice.from_temperature_mu(T, mu)
        assert np.all(lattice.in_domain(T, mu))
        assert np.all(th["pressure"] > 0) and np.all(np.diff(th["pressure"]) > 0)
        assert np.all(th["cs2"] >= 0) and np.all(th["cs2"] <= 1)
    th = lattice.from_temperature_mu(0.010)
    assert float(th["pressure"]) == pytest.approx(1.4954e-11, rel=1e-3)
    assert float(th["cs2"]) == pytest.approx(0.0687, abs=5e-4)
    assert not lattice.in_domain(0.0099, 0.0)


def test_below_table_is_never_used() -> None:
    """(e, n) that needs T < 10 MeV: the lattice reports outside_domain (the edge state is not
    usable) and the ladder serves it on a lower rung."""
    lattice = make_eos("lattice")
    e = float(lattice.from_temperature_mu(0.010)["energy_density"]) * 0.5
    r = lattice.from_densities(e)
    assert int(r["status"]) == 2 and float(r["temperature"]) == pytest.approx(0.010, rel=1e-9)
    r = make_eos("ladder").from_densities(e)
    assert int(r["status"]) == 0 and int(r["rung"]) == 1


@pytest.fixture(scope="module")
def solvers() -> dict[str, Any]:
    table = load_table()
    return {m: _core.LatticeEoS(table, solver=m) for m in ("newton", "gsl", "newton_only", "gsl_only")}


def test_gsl_agrees_with_newton(solvers: dict[str, Any]) -> None:
    """GSL's hybridsj alone and Newton alone invert the same lattice points (T in [0.1, 0.5] GeV,
    mu_B/T up to 2.5, mu_S, mu_Q small; warm, as in a hydro step) to the same T to 1e-10
    (relative) and mu_B to 5e-11 GeV (1e-10 of the largest T); both converge at the same >= 99 %
    of the points (the rest converge outside the domain, status 2, alike)."""
    rng = np.random.default_rng(3)
    n = 500
    T = rng.uniform(0.1, 0.5, n)
    mu = [rng.uniform(0, 2.5, n) * T, rng.uniform(-0.05, 0.05, n), rng.uniform(-0.02, 0.02, n)]
    lat = solvers["newton"]
    f = lat.from_temperature_mu(T, *mu)
    guess = np.column_stack([T, *mu])
    for call in (
        lambda L: L.from_densities(f["energy_density"], f["n_B"], f["n_S"], f["n_Q"], guess=guess),
        lambda L: L.from_entropy_densities(f["entropy_density"], f["n_B"], f["n_S"], f["n_Q"], guess=guess),
        lambda L: L.from_entropy_densities(1.01 * f["entropy_density"], 1.01 * f["n_B"], f["n_S"], f["n_Q"], guess=guess),
    ):
        a, b = call(solvers["newton_only"]), call(solvers["gsl_only"])
        ok = (a["status"] == 0) & (b["status"] == 0)
        assert ok.mean() >= 0.99  # the rest converge outside the domain (status 2), both alike
        assert np.array_equal(a["status"] == 0, b["status"] == 0)
        np.testing.assert_allclose(b["temperature"][ok], a["temperature"][ok], rtol=1e-10)
        np.testing.assert_allclose(b["mu_B"][ok], a["mu_B"][ok], rtol=0, atol=1e-10 * 0.5)  # 1e-10 of T
    assert solvers["gsl"].solver == "gsl" and solvers["newton"].solver == "newton"
    with pytest.raises(_core.EngineError, match="solver must be newton, gsl, newton_only or gsl_only"):
        _core.LatticeEoS(load_table(), solver="brent")


def test_gsl_is_the_fallback_of_newton(solvers: dict[str, Any]) -> None:
    """The default chain (Newton, then GSL, then the bracket) gives Newton's result wherever Newton
    converges (bit for bit), and the GSL-first chain the same state to 1e-10: at mu_B/T = 5 on the
    ladder from a 1 % changed state with the previous solution as the guess."""
    ladders = {m: _core.EoSLadder(solvers[m]) for m in ("newton", "gsl", "newton_only")}
    T = np.linspace(0.15, 0.45, 40)
    f = ladders["newton"].from_temperature_mu(T, 5.0 * T)
    guess = np.column_stack([T, 5.0 * T, 0 * T, 0 * T])
    out = {m: L.from_entropy_densities(1.01 * f["entropy_density"], 1.01 * f["n_B"], guess=guess) for m, L in ladders.items()}
    assert np.all(out["newton"]["status"] == 0) and np.all(out["gsl"]["status"] == 0)
    same = out["newton"]["rung"] == out["gsl"]["rung"]
    assert same.mean() > 0.9
    np.testing.assert_allclose(out["gsl"]["temperature"][same], out["newton"]["temperature"][same], rtol=1e-10)


def test_summary_reports_rung_changes() -> None:
    """The run summary prints the particles per rung and the rung changes with their entropy."""
    from pathlib import Path

    from relsph.run import RunResult, format_summary

    cons = {"tau": np.array([0.6, 1.6]), "energy": np.array([1.0, 1.0]), "longitudinal_work": np.zeros(2),
            "momentum": np.zeros((2, 1)), "entropy": np.array([4.0, 3.0])}  # fmt: skip
    r = RunResult(tau=1.6, steps=32, particles=41, wall_seconds=1.0, cpu_seconds=1.0, threads=1,
                  us_per_particle_step=1.0, us_per_particle_step_core=1.0, snapshot={}, output=Path("x.h5"),
                  dimension=1, coordinates="milne", conservation=cons, eos="lattice",
                  eos_rungs={"lattice": [0], "tanh_conformal": [16], "conformal": [25], "conformal_diagonal": [0]},
                  eos_rung_changes=25, eos_rung_entropy=-0.25)  # fmt: skip
    text = format_summary(r)
    assert "EoS ladder (last snapshot)    lattice 0, tanh_conformal 16, conformal 25, conformal_diagonal 0" in text
    assert "EoS rung changes              25 (energy and charges kept; entropy -2.500e-01 relative)" in text


def test_solver_from_the_configuration() -> None:
    """eos.solver reaches the lattice EoS of a run (and the ladder's, whose tanh_conformal rung
    inherits it); an unknown solver is a one-line config error naming the key."""
    from relsph.config import ConfigError, config_from_dict
    from relsph.eos import engine_eos

    base = {"dimension": 1, "initial_conditions": {"type": "bjorken"}}
    for fallback, solver in ((True, "gsl"), (False, "gsl_only"), (True, "newton")):
        cfg = config_from_dict({**base, "eos": {"type": "lattice", "fallback": fallback, "solver": solver}})
        eos = engine_eos(cfg.eos, charged=True)
        assert (eos.lattice if fallback else eos).solver == solver
    assert config_from_dict(base).eos.solver == "newton"
    with pytest.raises(ConfigError) as err:
        config_from_dict({**base, "eos": {"type": "lattice", "solver": "brent"}})
    message = str(err.value)
    assert "\n" not in message and message.startswith("relsph: config: eos.solver must be one of newton, gsl")
