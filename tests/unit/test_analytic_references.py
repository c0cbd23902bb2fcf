"""The analytic references themselves: they solve ideal conformal hydro, and the package's
initial conditions sample them exactly at tau0.

The residual checks use 4th-order central differences of T^{mu nu} built from the reference
e and u, in Milne coordinates (docs/physics.md §1, §2); a deliberately wrong variant must fail
them, so they can tell a right formula from a wrong one.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pytest

from analytic import HBARC, bjorken, gubser, longitudinal

Array = np.ndarray


def d4(f: Callable[[float], Array], x: float, step: float) -> Array:
    """4th-order central difference df/dx."""
    return (f(x - 2 * step) - 8 * f(x - step) + 8 * f(x + step) - f(x + 2 * step)) / (12 * step)


def longitudinal_residual(energy: Callable[[float, Array], Array], tau: float, eta: Array) -> float:
    """Largest relative residual of nabla_mu T^{mu nu} = 0 (nu = tau, eta), conformal, (1+1)D Milne."""
    a, t0, eta0 = 1.2, 0.6, 0.3

    def tensor(t: float, h: Array) -> tuple[Array, Array, Array]:
        e = energy(t, h)
        p = e / 3.0
        rapidity = longitudinal.fluid_rapidity(t, h, a, t0, eta0)
        u_tau, u_eta = np.cosh(rapidity - h), np.sinh(rapidity - h) / t
        w = e + p
        return w * u_tau**2 - p, w * u_tau * u_eta, w * u_eta**2 + p / t**2

    step_tau, step_eta = 1e-3 * tau, 1e-3
    ttt, tte, tee = tensor(tau, eta)
    dtau = [d4(lambda t, k=k: tensor(t, eta)[k], tau, step_tau) for k in range(2)]
    deta = [d4(lambda h, k=k: tensor(tau, eta + h)[k], 0.0, step_eta) for k in range(1, 3)]
    res_tau = dtau[0] + deta[0] + ttt / tau + tau * tee
    res_eta = dtau[1] + deta[1] + 3.0 * tte / tau
    scale = energy(tau, eta) / tau
    return float(max(np.max(np.abs(res_tau) / scale), np.max(np.abs(res_eta * tau) / scale)))


@pytest.mark.parametrize("tau", [0.8, 1.0, 2.5])
def test_longitudinal_solves_milne_hydro(tau: float) -> None:
    eta = np.linspace(-3.0, 3.0, 13)
    exact = lambda t, h: longitudinal.energy_density(t, h, 1.2, 0.6, 0.3, 7.0, 1.0)  # noqa: E731
    assert longitudinal_residual(exact, tau, eta) < 1e-8

    # Negative control: the "E1 twice" misprint the reference warns about fails by far.
    e1, _ = longitudinal.exponents(1.2)

    def misprint(t: float, h: Array) -> Array:
        return 7.0 * ((0.6 + 1.2 * t * np.exp(h - 0.3)) * (0.6 + t / 1.2 * np.exp(0.3 - h))) ** e1

    assert longitudinal_residual(misprint, tau, eta) > 1e-2


def test_longitudinal_a_equal_one_is_shifted_bjorken() -> None:
    # a = 1, t0 -> 0: plain Bjorken, e = e0 (tau/tau0)^(E1 + E2) with E1 + E2 = -4/3, u^eta = 0.
    e1, e2 = longitudinal.exponents(1.0)
    assert e1 + e2 == pytest.approx(-4.0 / 3.0, rel=1e-14)
    eta = np.linspace(-2, 2, 5)
    np.testing.assert_allclose(
        longitudinal.energy_density(3.0, eta, 1.0, 0.0, 0.0, 2.0, 1.5),
        bjorken.energy_density(3.0, 2.0, 1.5),
        rtol=1e-13,
    )
    np.testing.assert_allclose(longitudinal.tau_u_eta(3.0, eta, 1.0, 0.0, 0.0), 0.0, atol=1e-15)


def gubser_residual(temperature: Callable[[float, Array], Array], tau: float, r: Array) -> float:
    """Largest relative residual of the ideal conformal equations in (tau, r, phi, eta)."""
    q = 1.0

    def tensor(t: float, rr: Array) -> tuple[Array, Array, Array, Array]:
        e = temperature(t, rr) ** 4  # any constant times T^4
        p = e / 3.0
        ur = gubser.radial_velocity(t, rr, q)
        ut = np.sqrt(1.0 + ur**2)
        w = e + p
        return w * ut**2 - p, w * ut * ur, w * ur**2 + p, p

    step = 1e-3
    ttt, ttr, trr, p = tensor(tau, r)
    d_tau_ttt = d4(lambda t: t * tensor(t, r)[0], tau, step) / tau
    d_tau_ttr = d4(lambda t: t * tensor(t, r)[1], tau, step) / tau
    d_r_ttr = d4(lambda x: (r + x) * tensor(tau, r + x)[1], 0.0, step) / r
    d_r_trr = d4(lambda x: (r + x) * tensor(tau, r + x)[2], 0.0, step) / r
    res_tau = d_tau_ttt + d_r_ttr + p / tau
    res_r = d_tau_ttr + d_r_trr - p / r
    scale = ttt / tau
    return float(max(np.max(np.abs(res_tau) / scale), np.max(np.abs(res_r) / scale)))


@pytest.mark.parametrize("tau", [1.0, 1.5, 2.0])
def test_gubser_solves_ideal_hydro(tau: float) -> None:
    r = np.linspace(0.1, 4.0, 15)
    exact = lambda t, rr: gubser.temperature(t, rr, 1.0, 1.2)  # noqa: E731
    assert gubser_residual(exact, tau, r) < 1e-8
    # Negative control: a Bjorken-like T ~ tau^(-1/3) with the Gubser flow is not a solution.
    wrong = lambda t, rr: 1.2 * HBARC * t ** (-1.0 / 3.0) / (1.0 + rr**2) ** (1.0 / 3.0)  # noqa: E731
    assert gubser_residual(wrong, tau, r) > 1e-2


def test_gubser_closed_form_matches_rho_form() -> None:
    # The reference is written through rho; the package uses the closed form of docs/physics.md §10.1.
    from relsph.ic.analytic import gubser_radial_velocity, gubser_temperature

    r = np.linspace(0.0, 6.0, 61)
    for tau in (0.5, 1.0, 2.0, 3.7):
        np.testing.assert_allclose(
            gubser_temperature(tau, r, 1.3, 1.2), gubser.temperature(tau, r, 1.3, 1.2), rtol=1e-13
        )
        np.testing.assert_allclose(
            gubser_radial_velocity(tau, r, 1.3), gubser.radial_velocity(tau, r, 1.3), rtol=1e-12, atol=1e-15
        )


def test_package_gubser_initial_state() -> None:
    from relsph.ic import analytic

    state = analytic.gubser(q=1.0, T_hat=1.2, tau0=1.0, extent=2.0, spacing=0.25)
    assert state.n_particles == 17 * 17
    assert state.field == "temperature"
    x, y = state.position.T
    r = np.hypot(x, y)
    np.testing.assert_allclose(state.values, gubser.temperature(1.0, r, 1.0, 1.2), rtol=1e-13)
    ur = gubser.radial_velocity(1.0, r, 1.0)
    np.testing.assert_allclose(np.hypot(*state.u.T), ur, rtol=1e-12, atol=1e-15)
    # radial: u parallel to the position, and the lines y = 0, y = x are sampled
    np.testing.assert_allclose(state.u[:, 0] * y - state.u[:, 1] * x, 0.0, atol=1e-15)
    assert np.count_nonzero(y == 0.0) == 17 and np.count_nonzero(np.isclose(x, y)) == 17
    np.testing.assert_allclose(state.cell_volume, 0.0625, rtol=1e-15)
    # T(tau0 = 1, r = 0) = T_hat (2q)^(2/3) / 2^(2/3) hbar c = T_hat hbar c for q = 1
    assert state.values[np.argmin(r)] == pytest.approx(1.2 * HBARC, rel=1e-14)


def test_package_longitudinal_bjorken_sound_blob() -> None:
    from relsph.ic import analytic

    state = analytic.longitudinal(a=1.2, t0=0.6, eta0=0.3, e0=7.0, eta_max=3.0, tau0=1.0, spacing_eta=0.1)
    eta = state.position[:, 0]
    assert state.n_particles == 61 and eta[0] == pytest.approx(-3.0) and eta[-1] == pytest.approx(3.0)
    np.testing.assert_allclose(
        state.values, longitudinal.energy_density(1.0, eta, 1.2, 0.6, 0.3, 7.0, 1.0), rtol=1e-13
    )
    np.testing.assert_allclose(state.u[:, 0], longitudinal.tau_u_eta(1.0, eta, 1.2, 0.6, 0.3), rtol=1e-12, atol=1e-15)
    assert state.field == "energy_density"

    state = analytic.bjorken(T0=0.5, eta_max=4.0, spacing_eta=0.05)
    assert state.n_particles == 161 and state.field == "temperature"
    assert np.all(state.values == 0.5) and np.all(state.u == 0.0)
    np.testing.assert_allclose(state.cell_volume, 0.05, rtol=1e-15)

    state = analytic.sound_wave(background_energy_density=2.0, amplitude=0.01, width=0.5, extent=4.0, spacing=0.1)
    x = state.position[:, 0]
    np.testing.assert_allclose(state.values, 2.0 * (1.0 + 0.01 * np.exp(-x**2 / 0.5)), rtol=1e-14)
    assert state.values.max() == pytest.approx(2.02, rel=1e-14)

    state = analytic.blob(3, energy_density=5.0, radius=1.0, velocity=[0.3, -0.2, 0.1], extent=3.0,
                          energy_cutoff=1e-3, spacing=0.25)
    gamma = 1.0 / np.sqrt(1.0 - 0.14)
    np.testing.assert_allclose(state.u, np.tile([0.3 * gamma, -0.2 * gamma, 0.1 * gamma], (state.n_particles, 1)))
    r2 = np.sum(state.position**2, axis=1)
    assert r2.max() <= 2.0 * np.log(1e3) + 1e-12  # dropped below 1e-3 of the peak
    assert state.n_particles == np.count_nonzero(
        np.sum(np.stack(np.meshgrid(*[np.arange(-12, 13) * 0.25] * 3, indexing="ij")) ** 2, axis=0) < 2.0 * np.log(1e3)
    )
    # the Gaussian integrates to e_peak (2 pi R^2)^(3/2) (tail below the cut is ~1e-3 of it)
    total = float(np.sum(state.values * state.cell_volume))
    assert total == pytest.approx(5.0 * (2 * np.pi) ** 1.5, rel=2e-2)


def test_analytic_argument_errors() -> None:
    from relsph.ic import InitialConditionError, analytic

    with pytest.raises(InitialConditionError, match=r"initial_conditions.velocity: \|v\| = 1 is not below"):
        analytic.blob(2, 1.0, 1.0, [0.6, 0.8], 2.0, 0.01, 0.1)
    with pytest.raises(InitialConditionError, match="velocity: has 2 components, expected 3"):
        analytic.blob(3, 1.0, 1.0, [0.1, 0.1], 2.0, 0.01, 0.1)
    with pytest.raises(InitialConditionError, match="spacing of axis 0 is 0.0, must be > 0"):
        analytic.sound_wave(1.0, 0.1, 0.5, 2.0, 0.0)
    with pytest.raises(InitialConditionError, match="amplitude: must be > -1"):
        analytic.sound_wave(1.0, -1.0, 0.5, 2.0, 0.1)


def test_lattice_is_symmetric_and_contains_origin() -> None:
    from relsph.ic.analytic import lattice

    points, volume = lattice([1.0, 0.35], [0.1, 0.1])
    assert volume == pytest.approx(0.01)
    assert points.shape == (21 * 7, 2)
    assert np.any(np.all(points == 0.0, axis=1))
    np.testing.assert_allclose(np.sort(points[:, 0]), np.sort(-points[:, 0]), atol=1e-15)
