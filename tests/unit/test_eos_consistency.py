"""Thermodynamic consistency of every charged EoS family (docs/eos.md).

For each family at points (T, mu) inside its domain:
  * e + p = T s + sum_X mu_X n_X (relative 1e-12);
  * s = dp/dT and n_X = dp/dmu_X by 4-point finite differences of the returned pressure
    (relative 1e-6; n scaled by max(|n|, 1e-6 s));
  * the Hessian (used for the Jacobian and c_s^2) = finite differences of (s, n) (relative 1e-5
    of its largest element);
  * c_s^2 in [0, 1] and equal to dp/de along the adiabat (s/n_X fixed), computed by finite
    differences of inversions from (s, n) (relative 1e-5).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from relsph import _core
from relsph.eos import make_eos

POINTS_T = (0.12, 0.155, 0.2, 0.35, 0.55)
POINTS_MU = ((0.0, 0.0, 0.0), (0.1, 0.03, -0.02), (-0.25, 0.1, 0.05), (0.3, -0.08, 0.06))
FAMILIES = ("conformal", "conformal_nontrivial", "conformal_diagonal", "tanh_conformal", "tanh_matched", "lattice")



def _points(eos):
    T, mu = [], []
    for t, m in itertools.product(POINTS_T, POINTS_MU):
        T.append(t)
        mu.append(m)
    T = np.array(T)
    mu = np.array(mu)
    keep = eos.in_domain(T, mu[:, 0], mu[:, 1], mu[:, 2])
    return T[keep], mu[keep]


def _d4(f, x, h):
    return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h)


@pytest.mark.parametrize("name", FAMILIES)
def test_first_law_and_gradients(families, name):
    eos = families[name]
    T, mu = _points(eos)
    assert len(T) >= 10, f"{name}: too few points in the domain"
    th = eos.from_temperature_mu(T, mu[:, 0], mu[:, 1], mu[:, 2])
    n = np.stack([th["n_B"], th["n_S"], th["n_Q"]], axis=1)
    lhs = th["energy_density"] + th["pressure"]
    rhs = T * th["entropy_density"] + np.sum(mu * n, axis=1)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12)

    def p_of(args):
        return eos.from_temperature_mu(*args)["pressure"]

    h = 1e-4 * T
    s_fd = _d4(lambda t: p_of((t, mu[:, 0], mu[:, 1], mu[:, 2])), T, h)
    np.testing.assert_allclose(s_fd, th["entropy_density"], rtol=1e-6)
    for X in range(3):
        def p_mu(m, X=X):
            args = [T, mu[:, 0].copy(), mu[:, 1].copy(), mu[:, 2].copy()]
            args[1 + X] = m
            return p_of(args)

        n_fd = _d4(p_mu, mu[:, X], h)
        scale = np.maximum(np.abs(n[:, X]), 1e-6 * th["entropy_density"])
        assert np.max(np.abs(n_fd - n[:, X]) / scale) < 1e-6, f"{name}: n_{'BSQ'[X]} != dp/dmu"


@pytest.mark.parametrize("name", FAMILIES)
def test_hessian_matches_finite_differences(families, name):
    eos = families[name]
    T, mu = _points(eos)
    v = np.column_stack([T, mu])
    hess = eos.derivatives(*v.T)["hessian"]
    h = 1e-4 * T
    for b in range(4):
        def grad(x, b=b):
            w = v.copy()
            w[:, b] = x
            return eos.derivatives(*w.T)["gradient"]

        col = (-grad(v[:, b] + 2 * h) + 8 * grad(v[:, b] + h) - 8 * grad(v[:, b] - h) + grad(v[:, b] - 2 * h)) / (
            12 * h[:, None]
        )
        scale = np.max(np.abs(hess), axis=(1, 2))
        err = np.max(np.abs(col - hess[:, :, b]), axis=1) / scale
        assert err.max() < 1e-5, f"{name}: column {b} of the Hessian off by {err.max():.2e}"
    np.testing.assert_allclose(hess, np.swapaxes(hess, 1, 2), rtol=0, atol=1e-12 * np.abs(hess).max())


@pytest.mark.parametrize("name", FAMILIES)
def test_sound_speed(families, name):
    eos = families[name]
    T, mu = _points(eos)
    th = eos.from_temperature_mu(T, mu[:, 0], mu[:, 1], mu[:, 2])
    cs2 = th["cs2"]
    assert np.all((cs2 >= 0.0) & (cs2 <= 1.0))
    # c_s^2 = dp/de along the adiabat: scale s and n together.
    delta = 1e-5
    s, nB, nS, nQ = th["entropy_density"], th["n_B"], th["n_S"], th["n_Q"]
    guess = np.column_stack([T, mu])
    up = eos.from_entropy_densities(s * (1 + delta), nB * (1 + delta), nS * (1 + delta), nQ * (1 + delta), guess=guess)
    dn = eos.from_entropy_densities(s * (1 - delta), nB * (1 - delta), nS * (1 - delta), nQ * (1 - delta), guess=guess)
    assert np.all(up["status"] == 0) and np.all(dn["status"] == 0)
    cs2_fd = (up["pressure"] - dn["pressure"]) / (up["energy_density"] - dn["energy_density"])
    np.testing.assert_allclose(cs2, cs2_fd, rtol=1e-5)
    # and the decomposition c_s^2 = (dp/de)_n + sum n_X/(e+p) (dp/dn_X)_e
    w = th["energy_density"] + th["pressure"]
    recon = th["dp_de"] + (nB * th["dp_dn_B"] + nS * th["dp_dn_S"] + nQ * th["dp_dn_Q"]) / w
    np.testing.assert_allclose(cs2, recon, rtol=1e-12, atol=1e-15)


def test_conformal_closed_forms(families):
    """e = 3p, c_s^2 = 1/3 exactly; at mu = 0 the charged conformal EoS is ConformalEoS."""
    for name in ("conformal", "conformal_nontrivial", "conformal_diagonal"):
        eos = families[name]
        T, mu = _points(eos)
        th = eos.from_temperature_mu(T, mu[:, 0], mu[:, 1], mu[:, 2])
        np.testing.assert_allclose(th["energy_density"], 3 * th["pressure"], rtol=1e-14)
        assert np.all(th["cs2"] == 1.0 / 3.0) and np.all(th["dp_dn_B"] == 0.0)
    T = np.array([0.1, 0.3, 0.6])
    ref = _core.ConformalEoS().from_temperature(T)
    th = families["conformal"].from_temperature_mu(T)
    np.testing.assert_allclose(th["pressure"], ref["pressure"], rtol=1e-14)
    np.testing.assert_allclose(th["entropy_density"], ref["entropy_density"], rtol=1e-14)
    # docs/physics.md §6.1: e = 1 GeV/fm^3 at T = 153.334 MeV (mu = 0)
    np.testing.assert_allclose(families["conformal"].from_temperature_mu(0.153334)["energy_density"], 1.0, rtol=2e-5)


def test_tanh_conformal_reduces_to_conformal_at_high_T(families):
    tanh, conf = families["tanh_conformal"], families["conformal"]
    th = tanh.from_temperature_mu(5.0, 0.5, 0.1, 0.1)
    ref = conf.from_temperature_mu(5.0, 0.5, 0.1, 0.1)
    f = 0.5 * (1 + np.tanh((5.0 - 0.22) / 0.12))
    np.testing.assert_allclose(th["pressure"], f * ref["pressure"], rtol=1e-14)
    np.testing.assert_allclose(th["cs2"], 1 / 3, rtol=1e-10)
