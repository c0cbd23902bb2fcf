"""Gubser flow with conserved charges (docs/physics.md §6.1, §10.2): the package's ODE and
initial state (relsph.ic.gubser_charged) against the independent reference
(tests/analytic/charged_gubser.py), the uncharged solutions (docs/physics.md §10.1), the ideal closed form and
the conservation laws the rate equations encode. Fast (no hydro run).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from analytic import HBARC
from analytic import charged_gubser as cg
from analytic import gubser
from analytic import viscous_gubser as vg
from relsph import _core
from relsph.ic import InitialConditionError
from relsph.ic.gubser_charged import (
    ChargedViscousGubser,
    charge_weights,
    charged_gubser,
    charged_gubser_from_config,
)
from relsph.ic.gubser_viscous import ViscousGubser

Array = np.ndarray

ETA_OVER_S, C = 0.2, 5.0  # the standard viscous Gubser test (docs/physics.md §10.1)
T_HAT0 = 1.2
MU_OVER_T = (1.6, 0.5, -0.3)  # (mu/T)_B, S, Q at rho = 0
EOS_C, T0, MU0 = 4.6332309550, 0.3, (0.6, 0.5, 0.9)  # GeV; a = (0.25, 0.36, 1/9)
A = charge_weights(T0, MU0)
RHO_MIN, RHO_MAX = -6.0, 3.0
RHO = np.linspace(RHO_MIN, RHO_MAX, 181)


@pytest.fixture(scope="module")
def package() -> ChargedViscousGubser:
    return ChargedViscousGubser(ETA_OVER_S, C, T_HAT0, MU_OVER_T, A, RHO_MIN, RHO_MAX)


@pytest.fixture(scope="module")
def reference() -> cg.Solution:
    return cg.Solution(ETA_OVER_S, C, T_HAT0, MU_OVER_T, A, RHO_MIN, RHO_MAX)


def engine_hatted(T_hat: Array, mu_hat: Array) -> dict[str, Array]:
    """e_hat, p_hat, n_hat (N x 3) from the engine's EoS: at tau = 1 fm the Milne fields in
    1/fm units are the hatted ones."""
    eos = _core.ChargedConformalEoS(c=EOS_C, T0=T0, mu0=list(MU0))
    th = eos.from_temperature_mu(T_hat * HBARC, *(mu_hat[:, k] * HBARC for k in range(3)))

    def column(key: str) -> Array:  # a one-point input comes back as a 0-d array
        return np.broadcast_to(np.asarray(th[key], dtype=np.float64), T_hat.shape)

    return {
        "e": column("energy_density") / HBARC,
        "p": column("pressure") / HBARC,
        "n": np.stack([column(f"n_{X}") for X in "BSQ"], axis=1),
    }


def reference_hatted(T_hat: Array, mu_hat: Array) -> dict[str, Array]:
    return cg.thermodynamics(T_hat, mu_hat, EOS_C, A)


# ------------------------------------------------------------------------------------------
# (a) mu = 0: both ODEs are the uncharged viscous Gubser solution (docs/physics.md §10.1)


def test_package_at_zero_mu_is_viscous_gubser() -> None:
    charged = ChargedViscousGubser(ETA_OVER_S, C, T_HAT0, (0.0, 0.0, 0.0), A, RHO_MIN, RHO_MAX)
    uncharged = ViscousGubser(ETA_OVER_S, C, T_HAT0, RHO_MIN, RHO_MAX)
    T_hat, mu_hat, pibar = charged(RHO)
    T_ref, pibar_ref = uncharged(RHO)
    np.testing.assert_allclose(T_hat, T_ref, rtol=1e-8, atol=0)
    np.testing.assert_allclose(pibar, pibar_ref, rtol=1e-8, atol=1e-10)
    assert np.all(mu_hat == 0.0)
    assert np.max(np.abs(pibar_ref)) > 0.5  # a genuinely viscous solution


def test_reference_at_zero_mu_is_viscous_gubser() -> None:
    charged = cg.Solution(ETA_OVER_S, C, T_HAT0, (0.0, 0.0, 0.0), A, RHO_MIN, RHO_MAX)
    uncharged = vg.Solution(ETA_OVER_S, C, T_HAT0, RHO_MIN, RHO_MAX)
    T_hat, mu_hat, pibar = charged(RHO)
    T_ref, pibar_ref = uncharged(RHO)
    np.testing.assert_allclose(T_hat, T_ref, rtol=1e-8, atol=0)
    np.testing.assert_allclose(pibar, pibar_ref, rtol=1e-8, atol=1e-10)
    assert np.all(mu_hat == 0.0)


def test_package_ode_matches_reference(package: ChargedViscousGubser, reference: cg.Solution) -> None:
    T_hat, mu_hat, pibar = package(RHO)
    T_ref, mu_ref, pibar_ref = reference(RHO)
    np.testing.assert_allclose(T_hat, T_ref, rtol=1e-8, atol=0)
    np.testing.assert_allclose(mu_hat, mu_ref, rtol=1e-8, atol=0)
    np.testing.assert_allclose(pibar, pibar_ref, rtol=1e-8, atol=1e-10)
    # the charges change the solution: T_hat differs from the uncharged one
    T_uncharged, _ = vg.Solution(ETA_OVER_S, C, T_HAT0, RHO_MIN, RHO_MAX)(RHO)
    assert np.max(np.abs(T_hat / T_uncharged - 1.0)) > 1e-2


# ------------------------------------------------------------------------------------------
# (b) eta/s = 0: the ideal closed form


@pytest.mark.parametrize("which", ["package", "reference"])
def test_ideal_closed_form(which: str) -> None:
    """pibar = 0: dmu_hat/drho = -(2/3) mu_hat tanh rho and dT_hat/drho = -(2/3) T_hat tanh rho,
    so T_hat, mu_hat_X ∝ cosh(rho)^(-2/3); then Y_hat ∝ cosh^(-4/3), e_hat ∝ Y_hat^2 ∝ cosh^(-8/3)
    and n_hat_X ∝ Y_hat mu_hat_X ∝ cosh^(-2)."""
    if which == "package":
        sol: Any = ChargedViscousGubser(0.0, C, T_HAT0, MU_OVER_T, A, RHO_MIN, RHO_MAX)
        thermo = engine_hatted
    else:
        sol = cg.Solution(0.0, C, T_HAT0, MU_OVER_T, A, RHO_MIN, RHO_MAX)
        thermo = reference_hatted
    T_hat, mu_hat, pibar = sol(RHO)
    ch = np.cosh(RHO)
    assert np.all(pibar == 0.0)
    np.testing.assert_allclose(T_hat, T_HAT0 * ch ** (-2.0 / 3.0), rtol=1e-8, atol=0)
    mu_closed = T_HAT0 * np.asarray(MU_OVER_T)[None, :] * ch[:, None] ** (-2.0 / 3.0)
    np.testing.assert_allclose(mu_hat, mu_closed, rtol=1e-8, atol=0)
    th = thermo(T_hat, mu_hat)
    at0 = thermo(np.array([T_HAT0]), T_HAT0 * np.asarray(MU_OVER_T)[None, :])
    np.testing.assert_allclose(th["e"] * ch ** (8.0 / 3.0), at0["e"][0], rtol=1e-8, atol=0)
    n0 = np.broadcast_to(at0["n"], th["n"].shape)
    np.testing.assert_allclose(th["n"] * ch[:, None] ** 2, n0, rtol=1e-8, atol=0)


# ------------------------------------------------------------------------------------------
# (c) the charge ratios are constants of the motion


@pytest.mark.parametrize("which", ["package", "reference"])
def test_charge_ratios_are_constant(
    which: str, package: ChargedViscousGubser, reference: cg.Solution
) -> None:
    """n_S/n_B, n_Q/n_B and mu_S/mu_B stay at their rho = 0 values along the viscous solution."""
    sol: Any = package if which == "package" else reference
    thermo = engine_hatted if which == "package" else reference_hatted
    T_hat, mu_hat, pibar = sol(RHO)
    n = thermo(T_hat, mu_hat)["n"]
    i0 = int(np.argmin(np.abs(RHO)))
    assert RHO[i0] == 0.0
    ratios = (n[:, 1] / n[:, 0], n[:, 2] / n[:, 0], mu_hat[:, 1] / mu_hat[:, 0], mu_hat[:, 2] / mu_hat[:, 0])
    for ratio in ratios:
        np.testing.assert_allclose(ratio, ratio[i0], rtol=1e-10, atol=0)
    # ... while mu/T itself is not constant in viscous flow
    assert np.ptp(mu_hat[:, 0] / T_hat) > 1e-2 * abs(MU_OVER_T[0])


# ------------------------------------------------------------------------------------------
# (e) the rate equations are energy and charge conservation


def d4(f: Any, x: Array, h: float) -> Array:
    """Fourth-order central difference of f at x."""
    return (f(x - 2 * h) - 8 * f(x - h) + 8 * f(x + h) - f(x + 2 * h)) / (12 * h)


@pytest.mark.parametrize("which", ["package", "reference"])
def test_rate_equations_conserve_energy_and_charge(
    which: str, package: ChargedViscousGubser, reference: cg.Solution
) -> None:
    """d e_hat/drho = (e_hat + p_hat) tanh(rho) (pibar - 2), d n_hat_X/drho = -2 n_hat_X tanh rho,
    by finite differences along the solution (e, p, n from the engine's EoS for the package)."""
    sol: Any = package if which == "package" else reference
    thermo = engine_hatted if which == "package" else reference_hatted

    def field(name: str) -> Any:
        return lambda x: thermo(*sol(x)[:2])[name]

    rho = np.linspace(RHO_MIN + 0.5, RHO_MAX - 0.5, 41)
    h = 1e-2
    T_hat, mu_hat, pibar = sol(rho)
    th = thermo(T_hat, mu_hat)
    t = np.tanh(rho)
    w = th["e"] + th["p"]
    de = d4(field("e"), rho, h)
    assert np.max(np.abs(de - w * t * (pibar - 2.0)) / w) < 1e-6
    dn = d4(field("n"), rho, h)
    scale = np.abs(th["n"])
    assert np.max(np.abs(dn + 2.0 * th["n"] * t[:, None]) / scale) < 1e-6
    # negative control: dropping the viscous heating breaks the energy equation
    assert np.max(np.abs(de + 2.0 * w * t) / w) > 1e-2


# ------------------------------------------------------------------------------------------
# (d) the package's initial state against the reference


@pytest.mark.parametrize("q, tau0", [(1.0, 1.0), (0.8, 1.5)])
def test_initial_state_matches_reference(q: float, tau0: float, reference: cg.Solution) -> None:
    state = charged_gubser(q, T_HAT0, MU_OVER_T, tau0, 3.0, 0.1, ETA_OVER_S, C, EOS_C, T0, MU0)
    x, y = state.position.T
    ref = cg.milne_fields(reference, tau0, x, y, EOS_C, A, q)
    n = state.n_particles
    assert state.field == "temperature" and state.charge_field == "chemical_potential"
    assert state.charges is not None and state.charges.shape == (n, 3)
    assert state.shear_stress is not None and state.shear_stress.shape == (n, 10)
    np.testing.assert_array_equal(np.sign(state.charges), np.broadcast_to(np.sign(MU_OVER_T), (n, 3)))
    np.testing.assert_allclose(state.values, ref["T"], rtol=1e-8, atol=0)
    np.testing.assert_allclose(state.charges, ref["mu"], rtol=1e-8, atol=0)
    np.testing.assert_allclose(state.u[:, 0], ref["ux"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(state.u[:, 1], ref["uy"], rtol=1e-12, atol=1e-15)
    scale = np.max(np.abs(ref["pi_xx"]))
    np.testing.assert_allclose(state.shear_stress[:, 4], ref["pi_xx"], rtol=1e-8, atol=1e-10 * scale)
    pi_ref = ref["pi"][:, [0, 0, 0, 0, 1, 1, 1, 2, 2, 3], [0, 1, 2, 3, 1, 2, 3, 2, 3, 3]]
    np.testing.assert_allclose(state.shear_stress, pi_ref, rtol=1e-8, atol=1e-10 * scale)
    # the reference's e and n = dp/dmu agree with the engine's EoS at the state's (T, mu)
    eos = _core.ChargedConformalEoS(c=EOS_C, T0=T0, mu0=list(MU0))
    th = eos.from_temperature_mu(state.values, *state.charges.T)
    np.testing.assert_allclose(th["energy_density"], ref["e"], rtol=1e-8, atol=0)
    n_engine = np.stack([th[f"n_{X}"] for X in "BSQ"], axis=1)
    np.testing.assert_allclose(n_engine, ref["n"], rtol=1e-8, atol=0)
    # rest-frame densities of all three charges are non-zero with the signs of mu
    np.testing.assert_array_equal(np.sign(n_engine), np.sign(state.charges))


def test_ideal_initial_state() -> None:
    """eta/s = 0: no shear stress, T of ideal Gubser flow, mu/T = mu_over_T everywhere."""
    q, tau0 = 1.0, 1.0
    state = charged_gubser(q, T_HAT0, MU_OVER_T, tau0, 3.0, 0.1, 0.0, C, EOS_C, T0, MU0)
    assert state.shear_stress is None
    r = np.hypot(*state.position.T)
    np.testing.assert_allclose(state.values, gubser.temperature(tau0, r, q, T_HAT0), rtol=1e-8, atol=0)
    assert state.charges is not None
    mu_over_T = np.broadcast_to(MU_OVER_T, state.charges.shape)
    np.testing.assert_allclose(state.charges / state.values[:, None], mu_over_T, rtol=1e-8, atol=0)


def run_config(shear_on: bool) -> SimpleNamespace:
    """A stand-in for relsph.config.RunConfig with the attributes the charged Gubser IC reads."""
    return SimpleNamespace(
        initial_conditions=SimpleNamespace(
            q=1.0, T_hat=T_HAT0, tau0=1.0, extent=2.0, spacing=0.2, mu_over_T=list(MU_OVER_T)
        ),
        hydro=SimpleNamespace(
            shear=SimpleNamespace(on=shear_on, eta_over_s=ETA_OVER_S, tau_pi_coefficient=C)
        ),
        eos=SimpleNamespace(c=EOS_C, T0=T0, mu0=list(MU0)),
    )


@pytest.mark.parametrize("shear_on", [True, False])
def test_from_config(shear_on: bool) -> None:
    state = charged_gubser_from_config(run_config(shear_on))
    direct = charged_gubser(
        1.0, T_HAT0, MU_OVER_T, 1.0, 2.0, 0.2, ETA_OVER_S if shear_on else 0.0, C, EOS_C, T0, MU0
    )
    np.testing.assert_array_equal(state.values, direct.values)
    np.testing.assert_array_equal(state.charges, direct.charges)
    if shear_on:
        assert state.shear_stress is not None
        np.testing.assert_array_equal(state.shear_stress, direct.shear_stress)
    else:
        assert state.shear_stress is None


def test_from_config_missing_key() -> None:
    cfg = run_config(True)
    del cfg.initial_conditions.mu_over_T
    with pytest.raises(InitialConditionError, match=r"^relsph: initial_conditions\.mu_over_T: missing"):
        charged_gubser_from_config(cfg)


# ------------------------------------------------------------------------------------------
# errors


def test_runaway_is_a_clear_error() -> None:
    with pytest.raises(InitialConditionError, match=r"^relsph: initial_conditions\.viscous: .*runs away"):
        charged_gubser(1.0, T_HAT0, MU_OVER_T, 1.0, 4.0, 0.1, ETA_OVER_S, 0.05, EOS_C, T0, MU0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mu_over_T": (0.1, 0.2)}, r"initial_conditions\.mu_over_T: expected 3 numbers"),
        ({"mu_over_T": (0.1, float("nan"), 0.0)}, r"initial_conditions\.mu_over_T: must be finite"),
        ({"T_hat": 0.0}, r"initial_conditions\.T_hat: must be > 0"),
        ({"eta_over_s": -0.1}, r"initial_conditions\.viscous: needs eta/s >= 0"),
        ({"tau_pi_coefficient": 0.0}, r"initial_conditions\.viscous: needs tau_pi_coefficient > 0"),
        ({"mu0": (0.5, 0.0, 0.5)}, r"eos\.mu0: must be > 0"),
        ({"mu0": (0.5, 0.5)}, r"eos\.mu0: expected 3 numbers"),
        ({"T0": 0.0}, r"eos\.T0: must be > 0"),
        ({"eos_c": 0.0}, r"eos\.c: must be > 0"),
        ({"q": -1.0}, r"initial_conditions\.q: must be > 0"),
    ],
)
def test_bad_parameters(kwargs: dict[str, Any], match: str) -> None:
    args: dict[str, Any] = dict(
        q=1.0, T_hat=T_HAT0, mu_over_T=MU_OVER_T, tau0=1.0, extent=1.0, spacing=0.5,
        eta_over_s=ETA_OVER_S, tau_pi_coefficient=C, eos_c=EOS_C, T0=T0, mu0=MU0,
    )
    args.update(kwargs)
    with pytest.raises(InitialConditionError, match="^relsph: " + match):
        charged_gubser(**args)
