"""Hydrodynamics with conserved charges B, S, Q (docs/physics.md §5.4, §6, §10.2).

- viscous Gubser flow with charges (VGCC) from the shipped inputs input/gubser_charges.yaml
  (mu_B/T = 0.3) and input/gubser_charges_bsq.yaml (mu_B/T, mu_S/T, mu_Q/T = 0.3, 0.2, 0.1):
  T, mu_X, n_B, u^x, pi^xx on y = 0, |x| <= 3 fm at tau = 1.5, 2 fm against the independent
  reference tests/analytic/charged_gubser.py (spacing 0.05 fm, h = 0.1 fm);
- n_S/n_B and n_Q/n_B constant per particle, total B, S, Q conserved to round-off;
- the charged path at mu = 0 reproduces the uncharged closed-form path;
- ideal Bjorken flow on the lattice EoS (root finding, warm starts, ladder): s tau and n_B tau
  constant, the same (T, mu) as a direct inversion of the EoS;
- bad input: clear errors naming the key or particle.
Measured numbers are quoted next to each bound.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from analytic import HBARC
from analytic import charged_gubser as cg
from hydro_run import HydroRun, engine_settings, run_config
from relsph.config import ConfigError, config_from_dict, load_config
from relsph.run import RunError, format_summary

INPUT = Path(__file__).resolve().parents[2] / "input"
Array = np.ndarray


def l2(value: Array, reference: Array) -> float:
    return float(np.sqrt(np.sum((value - reference) ** 2) / np.sum(reference**2)))


def run_input(name: str, folder: Path, overrides: list[str] | None = None) -> HydroRun:
    cfg = load_config(INPUT / name, overrides or [])
    folder.mkdir(parents=True, exist_ok=True)
    return run_config(cfg.model_dump(mode="json"), folder / (Path(name).stem + ".h5"))


@pytest.fixture(scope="module")
def vgcc_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, HydroRun]:
    folder = tmp_path_factory.mktemp("vgcc")
    return {
        "B": run_input("gubser_charges.yaml", folder),
        "BSQ": run_input("gubser_charges_bsq.yaml", folder),
        "BSQ_plain": run_input(
            "gubser_charges_bsq.yaml",
            folder / "plain",
            ["sph.gradient_correction=false", "sph.gradient_deconvolution=false"],
        ),
    }


MU_OVER_T = {"B": (0.3, 0.0, 0.0), "BSQ": (0.3, 0.2, 0.1)}
SOLUTIONS: dict[str, cg.Solution] = {}


def reference(case: str) -> cg.Solution:
    if case not in SOLUTIONS:
        SOLUTIONS[case] = cg.Solution(0.2, 5.0, 1.2, MU_OVER_T[case], (1.0, 1.0, 1.0))
    return SOLUTIONS[case]


def vgcc_errors(run: HydroRun, case: str, tau: float) -> dict[str, float]:
    snap = run.at(tau)
    x, y = snap["position"].T
    m = (np.abs(y) < 1e-12) & (np.abs(x) <= 3.0)
    ref = cg.milne_fields(reference(case), tau, x[m], y[m], cg.EOS_C, (1.0, 1.0, 1.0))
    err = {
        "T": l2(snap["temperature"][m], ref["T"]),
        "ux": l2(snap["u"][m, 0], ref["ux"]),
        "pi_xx": l2(snap["shear_stress"][m, 4], ref["pi_xx"]),
    }
    for X, name in enumerate("BSQ"):
        if MU_OVER_T[case][X] != 0.0:
            err[f"mu_{name}"] = l2(snap["chemical_potential"][m, X], ref["mu"][:, X])
            err[f"n_{name}"] = l2(snap["charge_density"][m, X], ref["n"][:, X])
    return err


@pytest.mark.slow
@pytest.mark.parametrize("case", ["B", "BSQ"])
@pytest.mark.parametrize("tau", [1.5, 2.0])
def test_vgcc_against_semi_analytic(vgcc_runs: dict[str, HydroRun], case: str, tau: float) -> None:
    err = vgcc_errors(vgcc_runs[case], case, tau)
    # measured as shipped (sph.gradient_correction and gradient_deconvolution on; both cases
    # alike): tau 1.5: T 0.11 %, mu 0.11 %, n 0.38 %, u^x 0.17 %, pi^xx 1.0 % (BSQ 0.98 %)
    #         tau 2.0: T 0.25 %, mu 0.26 %, n 0.73 %, u^x 0.24 %, pi^xx 1.7 % (BSQ 1.68 %)
    for key, value in err.items():
        bound = 0.02 if key == "pi_xx" else 0.01
        assert value < bound, (key, err)


@pytest.mark.slow
def test_vgcc_gradient_options(vgcc_runs: dict[str, HydroRun]) -> None:
    """What the shipped gradient options buy: the linear-exact gradient with one deconvolution
    step in the relaxation equations cuts the pi^xx error of the plain SPH gradient by 35-40 %, leaves
    the rest as it is, keeps the charges exact and the energy conserved as without them."""
    run = vgcc_runs["BSQ"]
    # measured pi^xx with / without: 0.98 / 1.51 % (tau 1.5), 1.68 / 2.74 % (tau 2); the linear
    # correction alone 1.19 / 2.26 %; T, mu, n, u^x within 5 % of their values without
    for tau in (1.5, 2.0):
        err = vgcc_errors(run, "BSQ", tau)
        plain = vgcc_errors(vgcc_runs["BSQ_plain"], "BSQ", tau)
        assert err["pi_xx"] < 0.7 * plain["pi_xx"], (tau, err, plain)
        for key in err:
            if key != "pi_xx":
                assert err[key] < max(1.1 * plain[key], 1e-3), (key, err, plain)
    charges = run.conservation["charges"]
    np.testing.assert_allclose(charges, np.broadcast_to(charges[0], charges.shape), rtol=1e-13, atol=0)
    drift = {name: vgcc_runs[name].energy_drift() for name in ("BSQ", "BSQ_plain")}
    assert drift["BSQ"] < 5e-5 and drift["BSQ"] < 2 * drift["BSQ_plain"], drift  # measured 1.55e-5 / 1.43e-5


@pytest.mark.slow
def test_vgcc_initial_state_is_the_reference(vgcc_runs: dict[str, HydroRun]) -> None:
    err = vgcc_errors(vgcc_runs["BSQ"], "BSQ", 1.0)
    assert max(err.values()) < 1e-9, err  # measured 4e-11


@pytest.mark.slow
@pytest.mark.parametrize("case", ["B", "BSQ"])
def test_vgcc_charges_conserved(vgcc_runs: dict[str, HydroRun], case: str) -> None:
    run = vgcc_runs[case]
    charges = run.conservation["charges"]
    for X in range(3):
        if MU_OVER_T[case][X] == 0.0:
            assert np.all(charges[:, X] == 0.0)
        else:
            assert charges[0, X] != 0.0 and np.sign(charges[0, X]) == np.sign(MU_OVER_T[case][X])
            np.testing.assert_allclose(charges[:, X], charges[0, X], rtol=1e-13, atol=0)
    assert run.energy_drift() < 1e-4  # measured 1.7e-5
    text = format_summary(run.result)
    assert "charge B" in text


@pytest.mark.slow
def test_vgcc_charge_ratios_constant_per_particle(vgcc_runs: dict[str, HydroRun]) -> None:
    """Without diffusion n_S/n_B and n_Q/n_B are carried by each particle unchanged (docs/physics.md §10.2)."""
    run = vgcc_runs["BSQ"]
    first = run.snapshots[0][1]["charge_density"]
    for _, snap in run.snapshots[1:]:
        n = snap["charge_density"]
        for X in (1, 2):
            np.testing.assert_allclose(n[:, X] / n[:, 0], first[:, X] / first[:, 0], rtol=1e-12, atol=0)
    assert np.max(np.abs(run.snapshots[-1][1]["charge_density"][:, 0] / first[:, 0] - 1)) > 0.1  # n_B itself changes


def small_gubser(**over: Any) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "dimension": 2,
        "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 3.0, "viscous": True},
        "sph": {"h": 0.2},
        "time": {"tau_end": 1.2},
        "output": {"times": [1.2]},
        "hydro": {
            "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
            "initial": "analytic",
        },
    }
    for key, value in over.items():
        section, name = key.split("__")
        cfg.setdefault(section, {})[name] = value
    return cfg


def test_charged_path_at_zero_mu_matches_uncharged(run_hydro: Any) -> None:
    """hydro.charges [B] with mu = 0: the charged EoS (eos_engine) and the charged viscous
    algebra give the uncharged run's state; B stays exactly 0."""
    plain = run_hydro(small_gubser(), "plain")
    charged = run_hydro(small_gubser(hydro__charges=["B"]), "charged")
    a, b = plain.at(1.2), charged.at(1.2)
    np.testing.assert_allclose(b["temperature"], a["temperature"], rtol=1e-10)  # measured 3e-11
    scale = np.max(np.abs(a["shear_stress"]))
    np.testing.assert_allclose(b["shear_stress"], a["shear_stress"], rtol=1e-8, atol=1e-9 * scale)  # measured 5e-12 abs
    assert np.all(b["charge_density"] == 0.0) and np.all(b["chemical_potential"] == 0.0)
    assert np.all(charged.conservation["charges"] == 0.0)


def test_charged_ideal_gubser_short(run_hydro: Any) -> None:
    """Ideal charged Gubser flow (eta/s = 0): mu_B/T is constant along rho = const lines, the
    reference closed form; conservation of B to round-off."""
    cfg = small_gubser(hydro__charges=["B"])
    cfg["hydro"] = {"charges": ["B"]}
    cfg["initial_conditions"].update(viscous=False, mu_over_T=[1.0, 0.0, 0.0])
    run = run_hydro(cfg, "ideal")
    snap = run.at(1.2)
    x, y = snap["position"].T
    m = (np.abs(y) < 1e-12) & (np.abs(x) <= 2.0)
    ref = cg.milne_fields(cg.Solution(0.0, 5.0, 1.2, (1.0, 0.0, 0.0), (1.0, 1.0, 1.0)), 1.2, x[m], y[m], cg.EOS_C, (1, 1, 1))
    assert l2(snap["temperature"][m], ref["T"]) < 5e-3  # measured 1.0e-3
    assert l2(snap["chemical_potential"][m, 0], ref["mu"][:, 0]) < 5e-3  # measured 1.0e-3
    q = run.conservation["charges"][:, 0]
    np.testing.assert_allclose(q, q[0], rtol=1e-13)


# ------------------------------------------------------------------------------------------
# the lattice EoS through the engine (root finding, warm starts)


def lattice_bjorken(core: Any, eos: Any, T0: float, muB0: float, tau0: float = 0.6) -> Any:
    s = core.Settings()
    s.dimension = 1
    s.coordinates = "milne"
    s.sph.h_eta = 0.1
    s.tau0 = tau0
    s.time.dt = 0.02
    s.hydro.charges = ["B"]
    sim = core.Simulation(s, eos)
    eta = np.arange(-2.0, 2.0 + 1e-9, 0.05)
    n = eta.size
    sim.initialise(
        eta[:, None], np.zeros((n, 1)), np.full(n, 0.05), "temperature", np.full(n, T0),
        charge_field="chemical_potential", charges=np.column_stack([np.full(n, muB0), np.zeros(n), np.zeros(n)]),
    )
    return sim, np.abs(eta) < 0.5


@pytest.mark.slow
def test_lattice_bjorken_entropy_and_baryon_per_rapidity(families: dict[str, Any]) -> None:
    """Ideal Bjorken flow on the lattice EoS ladder: s tau and n_B tau stay constant at the centre
    (exact for any EoS), and the engine's (T, mu_B) equal a direct inversion of (s, n_B)."""
    from relsph import _core

    ladder = families["ladder"]
    sim, centre = lattice_bjorken(_core, ladder, 0.30, 0.15)
    first = sim.snapshot()
    s0 = first["entropy_density"][centre] * 0.6
    n0 = first["charge_density"][centre, 0] * 0.6
    sim.advance(3.0)
    snap = sim.snapshot()
    np.testing.assert_allclose(snap["entropy_density"][centre] * 3.0, s0, rtol=1e-6)  # measured 2e-9
    np.testing.assert_allclose(snap["charge_density"][centre, 0] * 3.0, n0, rtol=1e-6)
    inv = ladder.from_entropy_densities(snap["entropy_density"][centre], snap["charge_density"][centre, 0], 0.0, 0.0)
    np.testing.assert_allclose(snap["temperature"][centre], inv["temperature"], rtol=1e-9)
    np.testing.assert_allclose(snap["chemical_potential"][centre, 0], inv["mu_B"], rtol=1e-8)
    assert np.all(snap["temperature"][centre] < 0.2)  # cooled through the crossover region
    assert np.all(snap["eos_rung"] == 0) and np.all(snap["eos_status"] == 0)
    c = sim.conservation()
    assert c["charges"][0] > 0


# ------------------------------------------------------------------------------------------
# bad input


def test_charges_need_a_charged_eos() -> None:
    with pytest.raises(ConfigError, match=r"hydro\.charges needs an EoS with charges; eos\.type constant_cs2"):
        config_from_dict(
            {
                "initial_conditions": {"type": "blob"},
                "coordinates": "cartesian",
                "eos": {"type": "constant_cs2", "cs2": 0.2},
                "hydro": {"charges": ["B"]},
            }
        )


def test_initial_mu_needs_its_charge() -> None:
    cfg = small_gubser(hydro__charges=["B"])
    cfg["initial_conditions"]["mu_over_T"] = [0.3, 0.2, 0.0]
    with pytest.raises(ConfigError, match=r"initial_conditions\.mu_over_T gives mu_S/T = 0\.2, but charge S"):
        config_from_dict(cfg)


def test_duplicate_and_unknown_charges() -> None:
    with pytest.raises(ConfigError, match=r"hydro\.charges"):
        config_from_dict(small_gubser(hydro__charges=["B", "B"]))
    with pytest.raises(ConfigError, match=r"hydro\.charges"):
        config_from_dict(small_gubser(hydro__charges=["C"]))


def test_engine_rejects_charges_it_does_not_evolve() -> None:
    from relsph import _core
    from relsph.eos import make_eos

    s = engine_settings(dimension=1, coordinates="milne", hydro={"charges": ["B"]})
    sim = _core.Simulation(s, make_eos("conformal"))
    n = 5
    mu = np.zeros((n, 3))
    mu[3, 1] = 0.1
    with pytest.raises(_core.EngineError, match=r"particle 3 has chemical_potential S = 0\.1 but charge S is not evolved"):
        sim.initialise(np.linspace(-1, 1, n)[:, None], np.zeros((n, 1)), np.full(n, 0.5), "temperature",
                       np.full(n, 0.3), charge_field="chemical_potential", charges=mu)
    with pytest.raises(_core.EngineError, match=r"hydro\.charges needs an EoS with charges"):
        _core.Simulation(s)
    s.hydro.charges = ["B", "X"]
    with pytest.raises(_core.EngineError, match=r"hydro\.charges\[1\] must be B, S or Q"):
        _core.Simulation(s, make_eos("conformal"))


def test_engine_reports_a_failed_inversion() -> None:
    """The diagonal conformal EoS has no state with e below sum (mu/mu0)^4 terms: the initial
    state names the particle (no NaN)."""
    from relsph import _core
    from relsph.eos import make_eos

    s = engine_settings(dimension=1, coordinates="milne", hydro={"charges": ["B"]})
    sim = _core.Simulation(s, make_eos("conformal_diagonal"))
    n = 5
    dens = np.zeros((n, 3))
    dens[2, 0] = 50.0  # n_B [1/fm^3] far beyond what e = 0.1 GeV/fm^3 allows
    with pytest.raises(_core.EngineError, match=r"initial state: particle 2: the conformal_diagonal EoS has no state"):
        sim.initialise(np.linspace(-1, 1, n)[:, None], np.zeros((n, 1)), np.full(n, 0.5), "energy_density",
                       np.full(n, 0.1), charge_field="charge_density", charges=dens)
