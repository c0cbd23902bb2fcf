"""Inversion (e, n_B, n_S, n_Q) -> (T, mu) and (s, n) -> (T, mu) for every family, and the ladder.

Round trips over a grid and random points (hypothesis) of T in [0.1, 0.6] GeV, |mu_B| <= 0.4 GeV,
|mu_S| <= 0.2 GeV, |mu_Q| <= 0.1 GeV: for every forward point inside the family's domain the
inversion must return status Ok and (T, mu) to relative 1e-12 (closed forms) / 1e-10 (numerical;
mu relative to max(T, |mu|)), and the densities to the same accuracy. Failure cases return a
status and finite numbers, never NaN.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relsph import _core
from relsph.eos import make_eos

OK, NOT_CONVERGED, OUTSIDE, INVALID = 0, 1, 2, 3
CLOSED = ("conformal", "conformal_nontrivial", "conformal_diagonal")
NUMERICAL = ("tanh_conformal", "tanh_matched", "lattice")
TOL = {name: 1e-12 for name in CLOSED} | {name: 1e-10 for name in NUMERICAL}
FIELDS = ("temperature", "mu_B", "mu_S", "mu_Q", "pressure", "energy_density", "entropy_density", "n_B", "n_S",
          "n_Q", "cs2", "dp_de", "dp_dn_B", "dp_dn_S", "dp_dn_Q")



def _grid():
    axes = (np.linspace(0.1, 0.6, 11), np.linspace(-0.4, 0.4, 9), (-0.2, -0.1, 0.0, 0.15), (-0.1, 0.0, 0.08))
    return [a.ravel() for a in np.meshgrid(*axes, indexing="ij")]


def _check_round_trip(eos, name, T, mB, mS, mQ, entropy=False):
    fwd = eos.from_temperature_mu(T, mB, mS, mQ)
    dom = eos.in_domain(T, mB, mS, mQ)
    if entropy:
        inv = eos.from_entropy_densities(fwd["entropy_density"], fwd["n_B"], fwd["n_S"], fwd["n_Q"])
    else:
        inv = eos.from_densities(fwd["energy_density"], fwd["n_B"], fwd["n_S"], fwd["n_Q"])
    for k in FIELDS:
        assert np.all(np.isfinite(inv[k])), f"{name}: NaN/inf in {k}"
    assert np.all(inv["status"][dom] == OK), f"{name}: in-domain point not inverted"
    # Out of the domain: a status (or another, in-domain preimage found with Ok).
    assert np.all(np.isin(inv["status"][~dom], (OK, OUTSIDE)))
    tol = TOL[name]
    errT = np.abs(inv["temperature"] / T - 1)
    errmu = np.maximum.reduce([np.abs(inv[k] - m) / np.maximum(T, np.abs(m)) for k, m in (("mu_B", mB), ("mu_S", mS), ("mu_Q", mQ))])
    assert errT[dom].max(initial=0) < tol and errmu[dom].max(initial=0) < tol, (
        f"{name}: T err {errT[dom].max(initial=0):.2e}, mu err {errmu[dom].max(initial=0):.2e}"
    )
    key = "entropy_density" if entropy else "energy_density"
    ref = fwd[key]
    assert (np.abs(inv[key] / ref - 1)[dom]).max(initial=0) < tol
    nscale = np.maximum.reduce([np.abs(fwd["n_B"]), np.abs(fwd["n_S"]), np.abs(fwd["n_Q"]), 1e-3 * fwd["entropy_density"]])
    for k in ("n_B", "n_S", "n_Q"):
        assert (np.abs(inv[k] - fwd[k]) / nscale)[dom].max(initial=0) < tol
    return dom, inv


@pytest.mark.parametrize("name", CLOSED + NUMERICAL)
@pytest.mark.parametrize("entropy", [False, True], ids=["from_e", "from_s"])
def test_round_trip_grid(families, name, entropy):
    T, mB, mS, mQ = _grid()
    dom, inv = _check_round_trip(families[name], name, T, mB, mS, mQ, entropy)
    assert dom.mean() > 0.75, f"{name}: only {dom.mean():.0%} of the grid in the domain"
    if name in CLOSED:
        assert np.all(inv["iterations"] == 0)


@pytest.mark.parametrize("name", CLOSED + NUMERICAL)
@settings(max_examples=60)
@given(
    T=st.floats(0.1, 0.6),
    mB=st.floats(-0.4, 0.4),
    mS=st.floats(-0.2, 0.2),
    mQ=st.floats(-0.1, 0.1),
)
def test_round_trip_random(families, name, T, mB, mS, mQ):
    a = np.array([T])
    _check_round_trip(families[name], name, a, np.array([mB]), np.array([mS]), np.array([mQ]))


@pytest.mark.parametrize("name", NUMERICAL)
def test_warm_start(families, name):
    """Warm start from the previous solution after a 1% change of the densities."""
    eos = families[name]
    T, mB, mS, mQ = _grid()
    dom = eos.in_domain(T, mB, mS, mQ)
    T, mB, mS, mQ = T[dom], mB[dom], mS[dom], mQ[dom]
    fwd = eos.from_temperature_mu(T, mB, mS, mQ)
    e, nB, nS, nQ = (fwd[k] * 1.01 for k in ("energy_density", "n_B", "n_S", "n_Q"))
    cold = eos.from_densities(e, nB, nS, nQ)
    warm = eos.from_densities(e, nB, nS, nQ, guess=np.column_stack([T, mB, mS, mQ]))
    both = (cold["status"] == OK) & (warm["status"] == OK)
    assert both.mean() > 0.95
    np.testing.assert_allclose(warm["temperature"][both], cold["temperature"][both], rtol=1e-10)
    np.testing.assert_allclose(warm["mu_B"][both], cold["mu_B"][both], rtol=1e-9, atol=1e-12)
    if name == "lattice":  # (tanh_conformal's own seed is already within 3 evaluations)
        assert warm["iterations"][both].mean() < cold["iterations"][both].mean()
    # a useless guess (far away) still converges
    bad = eos.from_densities(e[:20], nB[:20], nS[:20], nQ[:20], guess=np.array([0.7, -0.3, 0.2, 0.1]))
    np.testing.assert_array_equal(bad["status"], cold["status"][:20])


@pytest.mark.parametrize("name", CLOSED + NUMERICAL + ("ladder",))
def test_failure_cases_give_status_never_nan(families, name):
    eos = families[name]
    nan, inf = float("nan"), float("inf")
    e = np.array([-1.0, 0.0, nan, inf, 1.0, 1.0, 1e7, 1e-10, 1.0, 1e-3])
    nB = np.array([0.0, 0.0, 0.0, 0.0, nan, 0.0, 0.0, 0.0, 100.0, 5.0])
    nS = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -inf, 0.0, 0.0, 0.0, 0.0])
    r = eos.from_densities(e, nB, nS, 0.0)
    for k in FIELDS:
        assert np.all(np.isfinite(r[k])), f"{name}: {k} not finite: {r[k]}"
    np.testing.assert_array_equal(r["status"][:6], INVALID)
    if name == "lattice":
        # beyond the table (T > 0.8 GeV, T < 30 MeV) and far too much charge
        np.testing.assert_array_equal(r["status"][6:], OUTSIDE)
    if name in ("conformal", "conformal_nontrivial"):
        assert r["status"][8] == OUTSIDE  # X - sum (mu/mu0)^2 < 0: no real T
    s = eos.from_entropy_densities(e, nB, nS, 0.0)
    for k in FIELDS:
        assert np.all(np.isfinite(s[k]))
    np.testing.assert_array_equal(s["status"][:6], INVALID)


def test_ladder_rungs(families):
    ladder, lattice = families["ladder"], families["lattice"]
    T = np.array([0.2, 0.2, 0.3])
    mB = np.array([0.1, 0.6, 0.2])  # mu_B/T = 3 at T = 0.2 is outside the lattice domain
    fwd = lattice.from_temperature_mu(T, mB)
    r = ladder.from_densities(fwd["energy_density"], fwd["n_B"], fwd["n_S"], fwd["n_Q"])
    assert list(r["rung"]) == [0, 1, 0]
    assert np.all(r["status"] == OK)
    np.testing.assert_allclose(r["temperature"][[0, 2]], T[[0, 2]], rtol=1e-10)
    # stateless: the same good point after a failing one is served by the lattice again
    idx = [1, 0, 1, 0]
    again = ladder.from_densities(fwd["energy_density"][idx], fwd["n_B"][idx], fwd["n_S"][idx], fwd["n_Q"][idx])
    assert list(again["rung"]) == [1, 0, 1, 0]
    # every rung is reachable: above the table; then more and more charge at fixed energy
    hot = ladder.from_densities(1e5, 0.0)
    assert hot["rung"] == 1 and hot["status"] == OK and hot["temperature"] > lattice.T_max
    scan = ladder.from_densities(1.0, np.geomspace(0.01, 100, 41))
    assert set(scan["rung"]) == {0, 1, 2, 3}
    assert np.all(np.diff(scan["rung"]) >= 0)  # monotonic in n_B here
    assert np.all(scan["status"][scan["rung"] < 3] == OK)
    assert np.any((scan["rung"] == 3) & (scan["status"] == OK))
    # Invalid input: at once, rung 0
    bad = ladder.from_densities(-1.0, 0.0)
    assert bad["status"] == INVALID and bad["rung"] == 0
    assert list(_core.EoSLadder.rung_names) == ["lattice", "tanh_conformal", "conformal", "conformal_diagonal"]


def test_ladder_matching(families):
    """Each rung reproduces the previous one's pressure at the matching points (docs/eos.md)."""
    ladder, lattice = families["ladder"], families["lattice"]
    Tm = ladder.T_match
    mum = lattice.mu_over_T_max * Tm
    rungs = (lattice, ladder.tanh_conformal, ladder.conformal, ladder.conformal_diagonal)
    points = [(0.0, 0.0, 0.0), (mum, 0.0, 0.0), (0.0, mum, 0.0), (0.0, 0.0, mum)]
    for upper, lower in zip(rungs[:-1], rungs[1:]):
        for mu in points:
            pu = upper.from_temperature_mu(Tm, *mu)["pressure"]
            pl = lower.from_temperature_mu(Tm, *mu)["pressure"]
            assert pl == pytest.approx(pu, rel=1e-12)
    # conformal and tanh_conformal agree on the whole line T = T_match
    mu = (0.13, -0.2, 0.3)
    assert ladder.conformal.from_temperature_mu(Tm, *mu)["pressure"] == pytest.approx(
        ladder.tanh_conformal.from_temperature_mu(Tm, *mu)["pressure"], rel=1e-12
    )
    assert ladder.conformal.T0 == pytest.approx(Tm)


def test_in_domain_edges(families):
    lattice = families["lattice"]
    T = 0.2
    lim = lattice.mu_over_T_max * T
    assert lattice.in_domain(T, 0.99 * lim) and not lattice.in_domain(T, 1.01 * lim)
    assert lattice.in_domain(0.029, 0.0)  # the HRG part of the table reaches down to 10 MeV
    assert not lattice.in_domain(0.0099, 0.0) and not lattice.in_domain(0.81, 0.0)
    # below the switching window: the Bose series needs |mu_Q| < m_pi
    assert lattice.in_domain(0.1, 0.0, 0.0, 0.13) and not lattice.in_domain(0.1, 0.0, 0.0, 0.15)
