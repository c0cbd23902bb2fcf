"""Viscous hydrodynamics against semi-analytic solutions (docs/physics.md §3, §4, §10.1, §10.3).

- viscous Gubser flow (Israel-Stewart, eta/s = 0.2, C = 5) in (2+1)D Milne: T, u^x, pi^xx and
  tau^2 pi^{eta eta} on the particles that start on y = 0 and y = x, r <= 3 fm, and convergence;
- viscous Bjorken flow in (1+1)D Milne with Navier-Stokes initial stresses: Israel-Stewart and
  DNMR shear (eta/s = 0.08, 0.2), bulk with a constant-c_s^2 EoS, and shear + bulk together;
- the Navier-Stokes limit (small tau_pi: pi -> 2 eta sigma), entropy production, the regulator,
  and the engine's per-particle diagnostics (inverse Reynolds, Knudsen, theta, causality).

The references (tests/analytic/viscous_*.py) are written independently of the package.
Measured numbers are quoted next to each bound.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from analytic import HBARC
from analytic import viscous_bjorken as vb
from analytic import viscous_gubser as vg
from hydro_run import HydroRun, run_config
from relsph.config import config_from_dict
from relsph.ic import InitialConditionError, build_initial_conditions
from relsph.run import VISCOUS_DATASETS

Array = np.ndarray


def l2(value: Array, reference: Array) -> float:
    """Relative L2 error."""
    return float(np.sqrt(np.sum((value - reference) ** 2) / np.sum(reference**2)))


# ------------------------------------------------------------------------------------------
# reference self-checks (fast): the references solve what they claim to


def test_gubser_reference_conserves_energy_momentum() -> None:
    """T^{mu nu} = e u u - P Delta + pi of the viscous Gubser reference obeys the Milne
    conservation laws (docs/physics.md §2), by 4th-order finite differences; dropping pi breaks them."""
    sol = vg.Solution(0.2, 5.0)
    x = np.linspace(0.3, 2.7, 9)
    y = 0.4 * x

    def tensor(tau: float, xx: Array, yy: Array, viscous: bool = True) -> dict[str, Array]:
        f = vg.milne_fields(sol, tau, xx, yy)
        T = f["temperature"] / HBARC
        P = vg.EOS_C * T**4
        w = 4.0 * P
        ux, uy = f["ux"], f["uy"]
        ut = np.sqrt(1 + ux**2 + uy**2)
        pi = f["pi"] / HBARC if viscous else np.zeros_like(f["pi"])
        return {
            "tt": w * ut**2 - P + pi[:, 0, 0],
            "tx": w * ut * ux + pi[:, 0, 1],
            "ty": w * ut * uy + pi[:, 0, 2],
            "xx": w * ux**2 + P + pi[:, 1, 1],
            "xy": w * ux * uy + pi[:, 1, 2],
            "yy": w * uy**2 + P + pi[:, 2, 2],
            "tau_ee": (P + pi[:, 3, 3]) / tau,  # tau T^{eta eta}
        }

    def d4(f: Any, step: float) -> Array:
        return (f(-2 * step) - 8 * f(-step) + 8 * f(step) - f(2 * step)) / (12 * step)

    def residuals(tau: float, viscous: bool) -> tuple[float, float]:
        T0 = tensor(tau, x, y, viscous)
        h = 1e-3
        dt = lambda k: d4(lambda s: tensor(tau + s, x, y, viscous)[k], h)  # noqa: E731
        dx = lambda k: d4(lambda s: tensor(tau, x + s, y, viscous)[k], h)  # noqa: E731
        dy = lambda k: d4(lambda s: tensor(tau, x, y + s, viscous)[k], h)  # noqa: E731
        r_tau = dt("tt") + dx("tx") + dy("ty") + T0["tt"] / tau + T0["tau_ee"]
        r_x = dt("tx") + dx("xx") + dy("xy") + T0["tx"] / tau
        scale = T0["tt"] / tau
        return float(np.max(np.abs(r_tau) / scale)), float(np.max(np.abs(r_x) / scale))

    for tau in (1.0, 1.5, 2.0):
        assert max(residuals(tau, True)) < 1e-7
        assert max(residuals(tau, False)) > 1e-2  # negative control: pi matters


def test_gubser_navier_stokes_reference_closed_form() -> None:
    """The finite-difference 2 eta tau^2 sigma^{eta eta} equals (4/3) eta tanh(rho)/tau
    (the C -> 0 limit of the pibar equation)."""
    x = np.linspace(-3, 3, 25)
    y = -0.7 * x
    T = np.full_like(x, 0.3)
    for tau in (1.0, 1.5, 2.0):
        fd = vg.navier_stokes_pi_etaeta(tau, x, y, T, 0.2)
        s = 4 * vg.EOS_C * (T / HBARC) ** 3
        closed = (4 / 3) * 0.2 * s * np.tanh(vg.rho(tau, np.hypot(x, y))) / tau * HBARC
        np.testing.assert_allclose(fd, closed, atol=1e-7 * np.max(np.abs(closed)))


def test_bjorken_reference_limits() -> None:
    """Ideal limit e ~ tau^-(1+cs2); first-order limit (tiny tau_pi) -> the NS temperature."""
    ideal = vb.Bjorken(0.5, 0.6, 6.0, vb.Transport(), eos=vb.EoS(cs2=0.2))
    e0 = ideal(0.6)["energy_density"]
    assert ideal(6.0)["energy_density"] == pytest.approx(e0 * 0.1**1.2, rel=1e-9)
    ns = vb.Bjorken(0.5, 0.6, 6.0, vb.Transport(eta_over_s=0.2, tau_pi_coefficient=1e-4))
    assert ns(6.0)["temperature"] == pytest.approx(vb.navier_stokes_temperature(6.0, 0.5, 0.6, 0.2), rel=1e-5)
    assert ns(6.0)["pi_s"] == pytest.approx(4 * 0.2 * vb.EoS().entropy(ns(6.0)["temperature"] / HBARC) / 18 * HBARC, rel=1e-4)


# ------------------------------------------------------------------------------------------
# the package's viscous Gubser initial state


def gubser_config(spacing: float, h: float, extent: float = 5.0, **hydro: Any) -> dict[str, Any]:
    shear = {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart", **hydro.pop("shear", {})}
    return {
        "dimension": 2,
        "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "q": 1.0, "T_hat": 1.2, "extent": extent, "spacing": spacing},
        "sph": {"h": h},
        "time": {"tau_end": 2.0},
        "output": {"times": [1.5, 2.0]},
        "hydro": {"shear": shear, **hydro},
    }


def test_viscous_gubser_initial_state_matches_reference() -> None:
    cfg = config_from_dict(gubser_config(0.1, 0.2))
    assert cfg.initial_conditions.viscous is True and cfg.viscous_initialisation() == "analytic"
    state = build_initial_conditions(cfg)
    x, y = state.position.T
    ref = vg.milne_fields(vg.Solution(0.2, 5.0), 1.0, x, y)
    np.testing.assert_allclose(state.values, ref["temperature"], rtol=1e-9)
    np.testing.assert_allclose(state.u[:, 0], ref["ux"], rtol=1e-12, atol=1e-15)
    pi_ref = ref["pi"][:, [0, 0, 0, 0, 1, 1, 1, 2, 2, 3], [0, 1, 2, 3, 1, 2, 3, 2, 3, 3]]
    scale = np.max(np.abs(pi_ref))
    np.testing.assert_allclose(state.shear_stress, pi_ref, rtol=1e-8, atol=1e-10 * scale)
    # T_hat of the viscous solution, not of the ideal one (they differ away from rho = 0)
    ideal_cfg = gubser_config(0.1, 0.2, initial="zero")
    ideal_cfg["initial_conditions"]["viscous"] = False
    ideal = build_initial_conditions(config_from_dict(ideal_cfg))
    assert getattr(ideal, "shear_stress", None) is None
    assert np.max(np.abs(state.values / ideal.values - 1)) > 0.05


def test_viscous_gubser_runaway_is_a_clear_error() -> None:
    """Backwards in rho the relaxation equation is unstable: for small C eta/s the pibar(0) = 0
    solution runs away before the grid's corner; the error names the key and the way out."""
    cfg = config_from_dict(gubser_config(0.1, 0.2, extent=4.0, shear={"tau_pi_coefficient": 0.05}))
    with pytest.raises(InitialConditionError, match=r"^relsph: initial_conditions\.viscous: .*runs away"):
        build_initial_conditions(cfg)


# ------------------------------------------------------------------------------------------
# viscous Gubser flow through the engine

GUBSER_RESOLUTIONS = {"fine": (0.05, 0.1), "coarse": (0.1, 0.2)}  # (spacing, h) in fm
GUBSER_TIMES = (1.5, 2.0)
GUBSER_SOLUTION: dict[str, vg.Solution] = {}


def gubser_reference() -> vg.Solution:
    if "s" not in GUBSER_SOLUTION:
        GUBSER_SOLUTION["s"] = vg.Solution(0.2, 5.0)
    return GUBSER_SOLUTION["s"]


@pytest.fixture(scope="module")
def gubser_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, HydroRun]:
    folder: Path = tmp_path_factory.mktemp("viscous_gubser")
    runs = {name: run_config(gubser_config(*res), folder / f"{name}.h5") for name, res in GUBSER_RESOLUTIONS.items()}
    corrected = gubser_config(*GUBSER_RESOLUTIONS["fine"])
    corrected["sph"]["gradient_correction"] = True
    runs["fine_corrected"] = run_config(corrected, folder / "fine_corrected.h5")
    corrected["sph"]["gradient_deconvolution"] = True
    runs["fine_deconvolved"] = run_config(corrected, folder / "fine_deconvolved.h5")
    return runs


def symmetry_lines(run: HydroRun) -> Array:
    x, y = run.snapshots[0][1]["position"].T
    return (np.abs(y) < 1e-12) | (np.abs(x - y) < 1e-12)


def gubser_errors(run: HydroRun, tau: float) -> dict[str, float]:
    snap = run.at(tau)
    x, y = snap["position"].T
    m = symmetry_lines(run) & (np.hypot(x, y) <= 3.0)
    ref = vg.milne_fields(gubser_reference(), tau, x[m], y[m])
    pi = snap["shear_stress"][m]
    return {
        "T": l2(snap["temperature"][m], ref["temperature"]),
        "ux": l2(snap["u"][m, 0], ref["ux"]),
        "pi_xx": l2(pi[:, 4], ref["pi_xx"]),
        "pi_etaeta": l2(pi[:, 9], ref["pi_etaeta"]),
    }


@pytest.mark.slow
@pytest.mark.parametrize("tau", GUBSER_TIMES)
def test_viscous_gubser_against_semi_analytic(gubser_runs: dict[str, HydroRun], tau: float) -> None:
    err = gubser_errors(gubser_runs["fine"], tau)
    # measured (spacing 0.05, h 0.1): tau 1.5: T 0.11 %, u^x 0.17 %, pi^xx 1.5 %, tau^2 pi^etaeta 0.78 %
    #                                  tau 2.0: T 0.24 %, u^x 0.25 %, pi^xx 2.6 %, tau^2 pi^etaeta 1.2 %
    # (viscous gradients of u_hat/gamma with the chain rule; of u_hat before: pi^xx 1.7 / 3.1 %,
    # pi^etaeta 0.84 / 1.0 %)
    assert err["T"] < 0.01, err
    assert err["ux"] < 0.01, err
    assert err["pi_xx"] < 0.05, err
    assert err["pi_etaeta"] < 0.05, err


@pytest.mark.slow
@pytest.mark.parametrize("tau", GUBSER_TIMES)
def test_viscous_gubser_converges(gubser_runs: dict[str, HydroRun], tau: float) -> None:
    coarse, fine = gubser_errors(gubser_runs["coarse"], tau), gubser_errors(gubser_runs["fine"], tau)
    # measured coarse -> fine, tau 1.5: T 0.28 -> 0.11 %, u^x 0.50 -> 0.17 %, pi^xx 3.4 -> 1.5 %,
    # pi^etaeta 1.9 -> 0.78 %; tau 2.0: 0.49 -> 0.24, 0.70 -> 0.25, 6.6 -> 2.6, 2.5 -> 1.2 %
    for key in coarse:
        assert fine[key] < 0.7 * coarse[key], (key, coarse, fine)


def assert_gradients_improve(base: HydroRun, better: HydroRun, bounds: tuple[float, float], unchanged: float) -> None:
    """pi^xx of `better` within bounds[0] / bounds[1] at tau = 1.5 / 2 and below 0.9 x that of
    `base`, tau^2 pi^etaeta below 0.8 x, T and u^x below `unchanged` x those of `base`."""
    for tau, bound in zip((1.5, 2.0), bounds):
        p, c = gubser_errors(base, tau), gubser_errors(better, tau)
        assert c["pi_xx"] < bound and c["pi_xx"] < 0.9 * p["pi_xx"], (tau, p, c)
        assert c["pi_etaeta"] < 0.8 * p["pi_etaeta"], (tau, p, c)
        assert c["T"] < unchanged * p["T"] and c["ux"] < unchanged * p["ux"], (tau, p, c)


@pytest.mark.slow
def test_viscous_gubser_gradient_correction(gubser_runs: dict[str, HydroRun]) -> None:
    """sph.gradient_correction: the linear-exact velocity gradient in the relaxation equations
    brings pi closer to the reference on the stretched particle set, while the entropy
    production keeps the plain gradient that pairs with the stress divergence, so the total
    energy is conserved as well as without the correction."""
    plain, corrected = gubser_runs["fine"], gubser_runs["fine_corrected"]
    # measured pi^xx: 1.48 -> 1.21 % (tau 1.5), 2.61 -> 2.20 % (tau 2); tau^2 pi^etaeta
    # 0.78 -> 0.54 %, 1.20 -> 0.75 %; T and u^x nearly unchanged (tau 1.5: 0.112 -> 0.117 %,
    # 0.165 -> 0.174 %; tau 2: 0.244 -> 0.255 %, 0.254 -> 0.259 %)
    assert_gradients_improve(plain, corrected, (0.014, 0.025), 1.1)
    drift = {"plain": plain.energy_drift(), "corrected": corrected.energy_drift()}
    assert drift["corrected"] < 1.2 * drift["plain"] and drift["corrected"] < 3e-5, drift  # measured 1.51e-5 / 1.53e-5


@pytest.mark.slow
def test_viscous_gubser_gradient_deconvolution(gubser_runs: dict[str, HydroRun]) -> None:
    """sph.gradient_deconvolution: one van Cittert step on the corrected gradient removes its
    O(h^2) smoothing error (G - sum_b V_b W_ab (G_b - G_a)); pi^xx then meets 2 % at tau = 2 fm
    at spacing 0.05 / h 0.1, T and u^x stay as they are and energy is conserved as before."""
    corrected, deconvolved = gubser_runs["fine_corrected"], gubser_runs["fine_deconvolved"]
    # measured pi^xx: 1.21 -> 1.01 % (tau 1.5), 2.20 -> 1.68 % (tau 2); tau^2 pi^etaeta
    # 0.54 -> 0.35 %, 0.75 -> 0.52 %; T 0.25 %, u^x 0.26 % at tau 2 (unchanged)
    assert_gradients_improve(corrected, deconvolved, (0.012, 0.02), 1.05)
    assert deconvolved.energy_drift() < 3e-5  # measured 1.51e-5 (as plain and corrected)


@pytest.mark.slow
def test_viscous_gubser_stress_structure(gubser_runs: dict[str, HydroRun]) -> None:
    """The snapshot's pi is symmetric-transverse-traceless in the tetrad (the engine rebuilds
    the time components), boost invariant (no eta components) and has the Gubser form
    pi^xy = -(1/2) u^x u^y tau^2 pi^etaeta on the diagonal."""
    run = gubser_runs["fine"]
    for tau, snap in run.snapshots:
        pi = snap["shear_stress"]
        ux, uy = snap["u"].T
        ut = np.sqrt(1 + ux**2 + uy**2)
        scale = np.max(np.abs(pi))
        full = np.zeros((len(pi), 4, 4))
        for c, (a, b) in enumerate([(0, 0), (0, 1), (0, 2), (0, 3), (1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (3, 3)]):
            full[:, a, b] = full[:, b, a] = pi[:, c]
        u_low = np.stack([ut, -ux, -uy, np.zeros_like(ut)], axis=1)  # u_mu in the tetrad
        assert np.max(np.abs(np.einsum("nm,nmk->nk", u_low, full))) < 1e-9 * scale, tau
        trace = full[:, 0, 0] - full[:, 1, 1] - full[:, 2, 2] - full[:, 3, 3]
        assert np.max(np.abs(trace)) < 1e-9 * scale, tau
        assert np.max(np.abs(pi[:, [3, 6, 8]])) < 1e-9 * scale, tau
    snap = run.at(2.0)
    x, y = snap["position"].T
    diag = (np.abs(x - y) < 1e-6) & (np.hypot(x, y) < 3) & (np.hypot(x, y) > 0.5)
    pi = snap["shear_stress"][diag]
    expected = -0.5 * snap["u"][diag, 0] * snap["u"][diag, 1] * pi[:, 9]
    assert l2(pi[:, 5], expected) < 0.05  # measured 3.3 %


@pytest.mark.slow
def test_viscous_gubser_conserves_energy(gubser_runs: dict[str, HydroRun]) -> None:
    c = gubser_runs["fine"].conservation
    total = c["energy"] + c["longitudinal_work"]
    assert np.max(np.abs(total / total[0] - 1)) < 1e-4  # measured 1.2e-5
    assert np.max(np.abs(c["momentum"])) < 1e-10 * total[0]


# ------------------------------------------------------------------------------------------
# viscous Bjorken flow

BJORKEN_TIMES = [1.0, 2.0, 5.0, 10.0]


def bjorken_config(hydro: dict[str, Any], eos: dict[str, Any] | None = None, times: list[float] | None = None) -> dict[str, Any]:
    times = times or BJORKEN_TIMES
    return {
        "dimension": 1,
        "coordinates": "milne",
        "initial_conditions": {"type": "bjorken", "tau0": 0.6, "T0": 0.5, "eta_max": 4.0, "spacing_eta": 0.05},
        "time": {"tau_end": times[-1]},
        "output": {"times": times},
        "eos": eos or {"type": "conformal"},
        # the reference ODE starts from the first-order values: the unbounded start (at eta/s = 0.2
        # pi^etaeta/P = 0.70 there would be bounded to 0.5, docs/physics.md §4.6)
        "hydro": {"initial": "navier_stokes", "navier_stokes_bound": 0.0, **hydro},
    }


def central(run: HydroRun) -> Array:
    """Particles with |eta_s| < 1: the edge rarefaction (|eta| = 4) does not reach them by tau = 10."""
    return np.abs(run.snapshots[0][1]["position"][:, 0]) < 1.0


SHEAR_CASES = {
    (name, eta_over_s): (name, eta_over_s)
    for name in ("israel-stewart", "dnmr")
    for eta_over_s in (0.08, 0.2)
}
COEFFICIENTS = {"israel-stewart": vb.ISRAEL_STEWART, "dnmr": vb.DNMR}


@pytest.fixture(scope="module")
def bjorken_shear_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, float], HydroRun]:
    folder: Path = tmp_path_factory.mktemp("viscous_bjorken")
    runs = {}
    for name, es in SHEAR_CASES:
        hydro = {"shear": {"model": "constant", "eta_over_s": es, "second_order": name}}
        runs[(name, es)] = run_config(bjorken_config(hydro), folder / f"{name}_{es}.h5")
    return runs


@pytest.mark.parametrize("case", list(SHEAR_CASES), ids=lambda c: f"{c[0]}-{c[1]}")
def test_bjorken_shear_against_ode(bjorken_shear_runs: dict, case: tuple[str, float]) -> None:
    name, es = case
    run = bjorken_shear_runs[case]
    ref = vb.Bjorken(0.5, 0.6, 10.0, vb.Transport(eta_over_s=es, **COEFFICIENTS[name]))
    m = central(run)
    snap = run.at(10.0)
    R = ref(10.0)
    rel_e = np.max(np.abs(snap["energy_density"][m] / R["energy_density"] - 1))
    rel_pi = np.max(np.abs(snap["shear_stress"][m, 9] / R["pi_etaeta"] - 1))
    # measured at tau = 10: e 2.8e-5 / 5.0e-5 (IS, eta/s 0.08 / 0.2), 2.5e-5 / 4.0e-5 (DNMR);
    # tau^2 pi^etaeta 2.2e-4 / 2.7e-4 (IS), 2.2e-4 / 2.5e-4 (DNMR)
    assert rel_e < 1e-3, (case, rel_e)
    assert rel_pi < 1e-3, (case, rel_pi)
    # the initial state is the Navier-Stokes one, pi_s = 4 eta / (3 tau0), from the engine's gradients
    first = run.snapshots[0][1]
    np.testing.assert_allclose(first["shear_stress"][m, 9], ref(0.6)["pi_etaeta"], rtol=1e-9)


def test_bjorken_references_tell_the_coefficient_sets_apart() -> None:
    """The 1e-3 test above can tell IS from DNMR, and the sign of the phi7 term: at tau = 10 the
    references differ by far more than the tolerance."""
    for es in (0.08, 0.2):
        dnmr = vb.Bjorken(0.5, 0.6, 10.0, vb.Transport(eta_over_s=es, **vb.DNMR))(10.0)["pi_etaeta"]
        israel = vb.Bjorken(0.5, 0.6, 10.0, vb.Transport(eta_over_s=es, **vb.ISRAEL_STEWART))(10.0)["pi_etaeta"]
        flipped = vb.Bjorken(0.5, 0.6, 10.0, vb.Transport(eta_over_s=es, **{**vb.DNMR, "phi7": -9 / 70}))(10.0)["pi_etaeta"]
        assert abs(israel / dnmr - 1) > 0.02  # 2.2 %, 6.8 %
        assert abs(flipped / dnmr - 1) > 0.005  # 0.7 %, 2.1 %


@pytest.mark.parametrize("case", [("israel-stewart", 0.2), ("dnmr", 0.08)], ids=lambda c: f"{c[0]}-{c[1]}")
def test_bjorken_diagnostics(bjorken_shear_runs: dict, case: tuple[str, float]) -> None:
    """Layout and diagnostics in (1+1)D: only pi^xx = pi^yy = -pi_L/2 and pi_L = tau^2 pi^etaeta
    are non-zero (pi^tautau = 0 at rest); theta = 1/tau; sqrt(pi:pi)/P = sqrt(3/2)|pi_L|/P;
    tau_pi sqrt(sigma:sigma) = tau_pi sqrt(2/3)/tau with tau_pi = C (eta/s)/T."""
    name, es = case
    run = bjorken_shear_runs[case]
    m = central(run)
    for tau, snap in run.snapshots:
        pi = snap["shear_stress"][m]
        pi_L = pi[:, 9]
        np.testing.assert_allclose(pi[:, 4], -0.5 * pi_L, rtol=1e-10)
        np.testing.assert_allclose(pi[:, 7], -0.5 * pi_L, rtol=1e-10)
        assert np.max(np.abs(pi[:, [0, 1, 2, 3, 5, 6, 8]])) < 1e-8 * np.max(np.abs(pi_L))
        np.testing.assert_allclose(snap["expansion_rate"][m], 1.0 / tau, rtol=1e-6)
        P = snap["pressure"][m]
        np.testing.assert_allclose(snap["inverse_reynolds_shear"][m], np.sqrt(1.5) * np.abs(pi_L) / P, rtol=1e-9)
        tau_pi = 5.0 * es / (snap["temperature"][m] / HBARC)
        np.testing.assert_allclose(snap["knudsen_shear"][m], tau_pi * np.sqrt(2.0 / 3.0) / tau, rtol=1e-6)
        np.testing.assert_allclose(snap["bulk_pressure"][m], 0.0, atol=0.0)
        np.testing.assert_allclose(snap["inverse_reynolds_bulk"][m], 0.0, atol=0.0)
        np.testing.assert_allclose(snap["knudsen_bulk"][m], 0.0, atol=0.0)


def test_bjorken_viscous_conservation_and_entropy(bjorken_shear_runs: dict) -> None:
    """energy + longitudinal work (with P_L = P + Pi + tau^2 pi^etaeta) is conserved; the entropy
    grows (Navier-Stokes start: pi:sigma > 0); the central particles stay at rest."""
    for case, run in bjorken_shear_runs.items():
        c = run.conservation
        total = c["energy"] + c["longitudinal_work"]
        assert np.max(np.abs(total / total[0] - 1)) < 5e-4, case  # measured <= 1.2e-4 (at tau = 1)
        assert np.all(np.diff(c["entropy"]) > 0), case
        m = central(run)
        assert np.max(np.abs(run.at(10.0)["u"][m])) < 1e-6, case


# ---------------------------------------------------------------- bulk (constant c_s^2 = 0.2)

BULK_EOS = {"type": "constant_cs2", "cs2": 0.2, "T_ref": 0.15}


@pytest.mark.parametrize("second_order", ["dnmr", "israel-stewart"])
def test_bjorken_bulk_against_ode(run_hydro, second_order: str) -> None:
    hydro = {"bulk": {"model": "constant", "zeta_over_s": 0.05, "second_order": second_order}}
    run = run_hydro(bjorken_config(hydro, BULK_EOS))
    ref = vb.Bjorken(0.5, 0.6, 10.0, vb.Transport(zeta_over_s=0.05, delta_PiPi=2 / 3), eos=vb.EoS(cs2=0.2))
    m = central(run)
    first = run.snapshots[0][1]
    np.testing.assert_allclose(first["bulk_pressure"][m], ref(0.6)["bulk_pressure"], rtol=1e-9)  # -zeta/tau0
    np.testing.assert_allclose(first["pressure"][m], ref(0.6)["pressure"], rtol=1e-12)  # the EoS
    for tau in (5.0, 10.0):
        snap, R = run.at(tau), ref(tau)
        rel_e = np.max(np.abs(snap["energy_density"][m] / R["energy_density"] - 1))
        rel_Pi = np.max(np.abs(snap["bulk_pressure"][m] / R["bulk_pressure"] - 1))
        # measured: e 1.7e-5, 1.7e-5; Pi 2.7e-4, 8.4e-5 (tau 5, 10)
        assert rel_e < 1e-3 and rel_Pi < 1e-3, (tau, rel_e, rel_Pi)
        P = snap["pressure"][m]
        np.testing.assert_allclose(snap["inverse_reynolds_bulk"][m], np.abs(snap["bulk_pressure"][m]) / P, rtol=1e-9)
        # tau_Pi = C zeta/((1/3 - cs2)^2 (e + P)) = C (zeta/s)/((1/3 - cs2)^2 T)
        tau_Pi = (1 / 15) * 0.05 / ((1 / 3 - 0.2) ** 2 * snap["temperature"][m] / HBARC)
        np.testing.assert_allclose(snap["knudsen_bulk"][m], tau_Pi / tau, rtol=1e-6)
    c = run.conservation
    assert np.all(np.diff(c["entropy"]) > 0)
    total = c["energy"] + c["longitudinal_work"]
    assert np.max(np.abs(total / total[0] - 1)) < 1e-4


def test_bjorken_shear_and_bulk_against_ode(run_hydro) -> None:
    """DNMR shear + bulk: the couplings lambda_piPi Pi sigma and lambda_Pipi pi:sigma enter
    (switching either off in the reference moves Pi or pi_L by 0.6-1.7 %)."""
    hydro = {
        "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "dnmr"},
        "bulk": {"model": "constant", "zeta_over_s": 0.05, "second_order": "dnmr"},
    }
    run = run_hydro(bjorken_config(hydro, BULK_EOS))
    transport = vb.Transport(eta_over_s=0.2, zeta_over_s=0.05, **vb.DNMR, **vb.BULK_DNMR)
    ref = vb.Bjorken(0.5, 0.6, 10.0, transport, eos=vb.EoS(cs2=0.2))(10.0)
    snap = run.at(10.0)
    m = central(run)
    # measured: e 4.2e-5, Pi 1.0e-4, pi_L 1.0e-4
    assert np.max(np.abs(snap["energy_density"][m] / ref["energy_density"] - 1)) < 1e-3
    assert np.max(np.abs(snap["bulk_pressure"][m] / ref["bulk_pressure"] - 1)) < 1e-3
    assert np.max(np.abs(snap["shear_stress"][m, 9] / ref["pi_etaeta"] - 1)) < 1e-3
    for off in ({"lambda_piPi": 0.0}, {"lambda_Pipi": 0.0}):
        other = vb.Bjorken(0.5, 0.6, 10.0, vb.Transport(**{**transport.__dict__, **off}), eos=vb.EoS(cs2=0.2))(10.0)
        moved = max(abs(other["bulk_pressure"] / ref["bulk_pressure"] - 1), abs(other["pi_etaeta"] / ref["pi_etaeta"] - 1))
        assert moved > 5e-3, off


# ------------------------------------------------------------------------------------------
# the Navier-Stokes limit


def test_navier_stokes_limit_bjorken(run_hydro) -> None:
    """Small tau_pi (C = 0.05, started from pi = 0): pi relaxes onto 2 eta sigma, i.e.
    tau^2 pi^etaeta = -4 eta/(3 tau), and T follows the first-order solution (docs/physics.md §10.3); the
    deviation is first order in tau_pi (C = 0.2 gives about four times more)."""
    deviation = {}
    for C in (0.05, 0.2):
        hydro = {"shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart", "tau_pi_coefficient": C},
                 "initial": "zero"}
        run = run_hydro(bjorken_config(hydro), name=f"ns_{C}")
        m = central(run)
        worst = 0.0
        for tau, snap in run.snapshots[1:]:
            ns = -4.0 * 0.2 * snap["entropy_density"][m] / (3.0 * tau) * HBARC
            worst = max(worst, float(np.max(np.abs(snap["shear_stress"][m, 9] / ns - 1))))
            T_ns = vb.navier_stokes_temperature(tau, 0.5, 0.6, 0.2)
            assert np.max(np.abs(snap["temperature"][m] / T_ns - 1)) < 2e-3  # measured 3.0e-4 (C 0.05)
        deviation[C] = worst
    assert deviation[0.05] < 5e-3  # measured 2.5e-3 (at tau = 1, decreasing to 7.7e-4 at tau = 10)
    assert 2.5 < deviation[0.2] / deviation[0.05] < 6.0  # measured 4.1


def gubser_ns_config(spacing: float, eta_over_s: float, initial: str, C: float = 3.0) -> dict[str, Any]:
    cfg = gubser_config(spacing, 2 * spacing, extent=3.0, initial=initial,
                        shear={"eta_over_s": eta_over_s, "tau_pi_coefficient": C})
    cfg["initial_conditions"]["viscous"] = False  # ideal Gubser profile; pi from the engine
    cfg["time"]["tau_end"] = 1.2
    cfg["output"]["times"] = [1.2]
    return cfg


def gubser_ns_error(run: HydroRun, tau: float, eta_over_s: float) -> dict[str, float]:
    snap = run.at(tau)
    x, y = snap["position"].T
    m = symmetry_lines(run) & (np.hypot(x, y) <= 2.0)
    ns = vg.navier_stokes_pi_etaeta(tau, x[m], y[m], snap["temperature"][m], eta_over_s)
    ux = snap["u"][m, 0]
    pi = snap["shear_stress"][m]
    return {"pi_etaeta": l2(pi[:, 9], ns), "pi_xx": l2(pi[:, 4], -0.5 * (1 + ux**2) * ns)}


def test_navier_stokes_initialisation_gubser(run_hydro) -> None:
    """navier_stokes: the engine sets pi = 2 eta sigma from its own gradients. For small eta/s
    (so that the viscous correction of the acceleration inside sigma is negligible) it matches
    the analytic Gubser shear, 2 eta tau^2 sigma^etaeta = (4/3) eta tanh(rho)/tau, and the SPH
    error falls with resolution."""
    errors = {}
    for spacing in (0.1, 0.05):
        cfg = gubser_ns_config(spacing, 0.001, "navier_stokes")
        cfg["time"]["tau_end"] = 1.001
        cfg["output"]["times"] = [1.001]
        errors[spacing] = gubser_ns_error(run_hydro(cfg, name=f"nsinit_{spacing}"), 1.0, 0.001)
    # measured: pi_etaeta 3.0 % -> 0.84 %, pi_xx 6.2 % -> 1.6 %
    assert errors[0.05]["pi_etaeta"] < 0.02 and errors[0.05]["pi_xx"] < 0.04, errors
    assert errors[0.05]["pi_etaeta"] < 0.5 * errors[0.1]["pi_etaeta"], errors


@pytest.mark.slow
def test_navier_stokes_limit_gubser(run_hydro) -> None:
    """Started from pi = 0 with tau_pi = C eta/(e+P) short against the expansion (eta/s = 0.001,
    C = 3; C >= 2 keeps the shear sector causal, smaller C is unstable in (2+1)D), pi relaxes
    onto 2 eta sigma of the Gubser flow."""
    run = run_hydro(gubser_ns_config(0.05, 0.001, "zero"))
    err = gubser_ns_error(run, 1.2, 0.001)
    # measured: pi_etaeta 4.1 %, pi_xx 4.7 % (spacing 0.05; 5.5 % at spacing 0.1)
    assert err["pi_etaeta"] < 0.06 and err["pi_xx"] < 0.08, err
    assert run.result.regulated == 0


# ------------------------------------------------------------------------------------------
# entropy, regulator, diagnostics


def test_entropy_never_decreases_gubser(run_hydro) -> None:
    """Gubser (ideal profile, pi = 0 at tau0, eta/s = 0.2, C = 5): the total entropy grows at
    every one of 10 snapshots. (The analytic viscous Gubser start has pi of the opposite sign to
    2 eta sigma everywhere at tau0 = 1 fm, so there the entropy falls at first - not tested.)"""
    cfg = gubser_config(0.1, 0.2, extent=4.0, initial="zero")
    cfg["initial_conditions"]["viscous"] = False
    cfg["output"]["times"] = [round(1.0 + 0.1 * k, 10) for k in range(1, 11)]
    run = run_hydro(cfg)
    S = run.conservation["entropy"]
    assert len(S) == 11
    assert np.all(np.diff(S) >= -1e-12 * S[0]), np.diff(S) / S[0]
    assert S[-1] > S[0] * (1 + 1e-3)


def test_entropy_never_decreases_bjorken(run_hydro) -> None:
    times = [round(0.6 + 0.3 * k, 10) for k in range(1, 21)]
    for name in ("israel-stewart", "dnmr"):
        hydro = {"shear": {"model": "constant", "eta_over_s": 0.2, "second_order": name}}
        S = run_hydro(bjorken_config(hydro, times=times), name=name).conservation["entropy"]
        assert len(S) == 21
        assert np.all(np.diff(S) >= -1e-12 * S[0]), name
        assert S[-1] > 1.1 * S[0], name  # measured +21 % by tau = 6.6 fm (IS)


@pytest.mark.parametrize("sector", ["shear", "bulk"])
def test_regulator_bounds_inverse_reynolds(run_hydro, sector: str) -> None:
    times = [0.7, 1.0, 2.0, 3.0]
    if sector == "shear":
        hydro = {"shear": {"model": "constant", "eta_over_s": 0.2}, "regulator": {"max_inverse_reynolds": 0.1}}
        cfg, key, bound = bjorken_config(hydro, times=times), "inverse_reynolds_shear", 0.1
    else:
        hydro = {"bulk": {"model": "constant", "zeta_over_s": 0.05}, "regulator": {"max_bulk_inverse_reynolds": 0.02}}
        cfg, key, bound = bjorken_config(hydro, BULK_EOS, times=times), "inverse_reynolds_bulk", 0.02
    run = run_hydro(cfg)
    assert run.result.regulated > 0
    assert run.snapshots[0][1][key].max() > bound  # the Navier-Stokes start is above the bound
    for tau, snap in run.snapshots[1:]:
        # measured overshoot <= 0.19 % (the regulator uses P of the last right-hand-side evaluation)
        assert snap[key].max() <= bound * (1 + 5e-3), (tau, snap[key].max())
    with_bound = run.result.regulated
    # off by default: no action, and the run differs
    del cfg["hydro"]["regulator"]
    free = run_hydro(cfg, name="free")
    assert free.result.regulated == 0 and with_bound > 0
    assert free.at(3.0)[key].max() > 2 * bound


def test_snapshot_has_every_viscous_dataset(bjorken_shear_runs: dict) -> None:
    """The contract of docs/engine_api.md: a viscous snapshot carries every viscous dataset
    (relsph.run.VISCOUS_DATASETS), with the documented shapes."""
    run = bjorken_shear_runs[("dnmr", 0.2)]
    n = run.result.particles
    for tau, snap in run.snapshots:
        missing = [k for k in VISCOUS_DATASETS if k not in snap]
        if missing:
            pytest.fail(f"the engine's viscous snapshot lacks {missing} (tau = {tau})")
        assert snap["shear_stress"].shape == (n, 10)
        for key in VISCOUS_DATASETS[1:]:
            assert snap[key].shape == (n,), key


def test_causality_near_equilibrium(bjorken_shear_runs: dict) -> None:
    """Late Bjorken flow is close to equilibrium (sqrt(pi:pi)/P ~ 0.1-0.2): every particle is
    causal (class 0); the classes are 0, 1, 2 only."""
    for case, run in bjorken_shear_runs.items():
        snap = run.at(10.0)
        if "causality" not in snap:
            pytest.fail("the engine's viscous snapshot lacks causality")
        codes = snap["causality"]
        assert set(np.unique(codes)) <= {0, 1, 2}, case
        assert np.all(codes[central(run)] == 0), case


def test_unphysical_state_is_an_engine_error() -> None:
    """A Navier-Stokes start of Gubser flow on the ideal profile puts pi/P ~ 1e3 on the free edge
    of the grid (SPH gradients there give |theta| ~ 4e3/fm). Within a few steps edge particles
    reach s < 0, T < 0. The engine must stop with an EngineError naming particle and quantity
    rather than go on with a non-physical state (or keep the state physical)."""
    from relsph import _core
    from relsph.run import initialise_arguments, make_settings

    cfg = config_from_dict(gubser_ns_config(0.1, 0.2, "navier_stokes", C=5.0) | {"initial_conditions": {
        "type": "gubser", "spacing": 0.1, "extent": 4.0, "viscous": False}})
    state = build_initial_conditions(cfg)
    sim = _core.Simulation(make_settings(cfg))
    sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values,
                   **initialise_arguments(cfg, state))
    try:
        for _ in range(20):
            sim.advance(1.2, 5)
            snap = sim.snapshot()
            if not (np.all(snap["entropy_density"] > 0) and np.all(snap["temperature"] > 0)):
                pytest.fail(f"non-physical state at tau = {sim.tau:.5f} without an EngineError "
                            f"(min s = {snap['entropy_density'].min():.3g}, dt = {sim.last_dt:.1e})")
    except _core.EngineError as err:
        assert "particle" in str(err) and "tau =" in str(err), str(err)
        return  # stopped with a message naming particle and time: fine
