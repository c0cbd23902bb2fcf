"""Lattice (BQS Taylor, arXiv:1902.06723) + HRG EoS: published numbers, the table, the HRG sum.

* chi values of docs/physics.md §6.4 (from the authors' tabulation) at 155 and 300 MeV to 1e-5;
* p/T^4 against the HotQCD 2014 parametrisation (arXiv:1407.6387, ref. 6.5) within a +-5% band;
* the HRG side against a direct sum over the `particle` states (momentum integrals with the full
  Bose/Fermi distributions, selection re-implemented here) to relative 1e-7 (n_Q: 1e-6);
* the table interpolation against the direct parametrisation at finite mu (all 22 terms);
* exact charge-conjugation symmetry; the switch; table generation.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from relsph import _core
from relsph.eos import bqs, ensure_table, hrg, make_eos
from relsph.eos.lattice_table import generate_table, read_table_arrays

HBARC = _core.HBARC


@pytest.fixture(scope="module")
def lattice():
    return make_eos("lattice")


def _over_T4(p_gev_fm3, T):
    return p_gev_fm3 * HBARC**3 / T**4


# docs/physics.md §6.4: T [MeV] -> chi_000, chi_200 (B), chi_020 (Q), chi_002 (S)
CHI_REFERENCE = {155: (0.718938, 0.107605, 0.400037, 0.260637), 300: (2.980773, 0.296680, 0.596496, 0.863112)}


@pytest.mark.parametrize("T_mev", sorted(CHI_REFERENCE))
def test_published_susceptibilities(lattice, T_mev):
    T = T_mev / 1000.0
    d = lattice.lattice_derivatives(T)
    chi000 = _over_T4(d["pressure"], T)
    # d^2 p/dmu^2 [1/(fm^3 GeV)] -> chi_2 = T^-2 d^2p/dmu^2 in GeV units
    hess = d["hessian"] * HBARC**3 / T**2
    chi_B, chi_S, chi_Q = hess[1, 1], hess[2, 2], hess[3, 3]
    ref = CHI_REFERENCE[T_mev]
    for got, want, name in zip((chi000, chi_B, chi_Q, chi_S), ref, ("chi_000", "chi_200", "chi_020", "chi_002")):
        assert abs(got - want) < 1e-5, f"{name}({T_mev} MeV) = {got:.7f}, published {want}"
    if T_mev == 300:  # above the switching window the EoS is the lattice side alone
        full = lattice.derivatives(T)
        assert full["pressure"] == d["pressure"]


def _hotqcd_p_over_T4(T):
    """HotQCD 2014 parametrisation (arXiv:1407.6387, docs/physics.md §6.5)."""
    t = T / 0.154
    pid = 95 * math.pi**2 / 180
    num = pid - 8.7704 / t + 3.9200 / t**2 + 0.0 / t**3 + 0.3419 / t**4
    den = 1 - 1.2600 / t + 0.8425 / t**2 + 0.0 / t**3 - 0.0475 / t**4
    return 0.5 * (1 + np.tanh(3.8706 * (t - 0.9761))) * num / den


def test_hotqcd_band(lattice):
    # the reference implementation reproduces the sanity values of docs/physics.md §6.5
    for T, v in ((0.155, 0.7307), (0.200, 1.6224), (0.300, 3.0819), (0.400, 3.7901)):
        assert abs(_hotqcd_p_over_T4(T) - v) < 1e-4  # quoted to 4 decimals
    # Band: +-5% around the HotQCD parametrisation over its range 130-400 MeV (the total
    # uncertainty of the continuum-extrapolated HotQCD pressure, docs/eos.md).
    T = np.linspace(0.130, 0.400, 28)
    p = _over_T4(lattice.from_temperature_mu(T)["pressure"], T)
    rel = p / _hotqcd_p_over_T4(T) - 1
    assert np.all(np.abs(rel) < 0.05), f"max deviation {np.abs(rel).max():.3f}"


def test_table_matches_parametrisation(lattice):
    """Interpolated p_lat at finite mu (all 22 terms) = the parametrisation evaluated directly."""
    rng = np.random.default_rng(1)
    T = rng.uniform(0.031, 0.79, 200)
    mu = rng.uniform(-1, 1, (200, 3)) * T[:, None] * np.array([2.0, 1.0, 0.5])
    terms = bqs.load_terms()
    ref = np.zeros_like(T)
    for term in terms:
        chi, _, _ = bqs.chi(term, T)
        i, j, k = term.order
        ref += term.factorial_weight * chi * (mu[:, 0] / T) ** i * (mu[:, 1] / T) ** j * (mu[:, 2] / T) ** k
    got = _over_T4(lattice.lattice_derivatives(T, mu[:, 0], mu[:, 1], mu[:, 2])["pressure"], T)
    np.testing.assert_allclose(got, ref, rtol=1e-9)


def _direct_species():
    """The HRG selection, re-implemented from the `particle` package (docs/eos.md)."""
    from particle import Particle

    out = []
    for p in Particle.all():
        pid = int(p.pdgid)
        if not p.pdgid.is_hadron or abs(pid) >= 10**9 or pid in (130, 310) or p.mass is None or p.J is None:
            continue
        if int(p.status) not in (0, 1) or p.mass >= 2000.0:
            continue
        if p.pdgid.has_charm or p.pdgid.has_bottom or p.pdgid.has_top:
            continue
        q = Fraction(p.charge)
        out.append((p.mass / 1000.0, int(2 * Fraction(p.J) + 1), int(p.baryon_number), int(p.strangeness), int(q)))
    return out


def _direct_hrg(species, T, mu):
    """p [GeV/fm^3], s, n_B, n_S, n_Q [1/fm^3] by momentum integrals (full quantum statistics)."""
    from scipy.integrate import quad

    p = e = 0.0
    n = np.zeros(3)
    for m, g, B, S, Q in species:
        mu_i = B * mu[0] + S * mu[1] + Q * mu[2]
        eta = 1.0 if B != 0 else -1.0  # +1 Fermi-Dirac, -1 Bose-Einstein
        def f(k):
            E = math.sqrt(k * k + m * m)
            return 1.0 / (math.exp((E - mu_i) / T) + eta)
        kmax = 60 * T + 10 * m
        pref = g / (2 * math.pi**2)
        pi = pref / 3 * quad(lambda k: k**4 / math.sqrt(k * k + m * m) * f(k), 0, kmax, epsabs=0, epsrel=1e-12, limit=200)[0]
        ni = pref * quad(lambda k: k**2 * f(k), 0, kmax, epsabs=0, epsrel=1e-12, limit=200)[0]
        ei = pref * quad(lambda k: k**2 * math.sqrt(k * k + m * m) * f(k), 0, kmax, epsabs=0, epsrel=1e-12, limit=200)[0]
        p += pi
        e += ei
        n += ni * np.array([B, S, Q])
    s = (e + p - float(np.dot(mu, n))) / T
    conv = HBARC**3  # GeV^3 -> 1/fm^3
    return p / conv, s / conv, n / conv


def test_hrg_species_selection(lattice):
    table = read_table_arrays(ensure_table())
    species = _direct_species()
    assert len(species) == len(table["hrg/species/name"]) == len(hrg.select_species())
    assert sorted((round(m, 9), g, B, S, Q) for m, g, B, S, Q in species) == sorted(
        (round(m, 9), g, B, S, Q)
        for m, g, B, S, Q in zip(
            table["hrg/species/mass"], table["hrg/species/degeneracy"], table["hrg/species/B"],
            table["hrg/species/S"], table["hrg/species/Q"],
        )
    )
    assert 300 < len(species) < 400  # 328 states with particle 1.1.0


@pytest.mark.parametrize("T", [0.07, 0.10, 0.13, 0.16])
@pytest.mark.parametrize("mu", [(0.0, 0.0, 0.0), (0.2, 0.05, 0.03), (-0.3, -0.1, 0.06)])
def test_hrg_matches_direct_sum(lattice, T, mu):
    species = _direct_species()
    p, s, n = _direct_hrg(species, T, np.array(mu))
    d = lattice.hrg_derivatives(T, *mu)
    assert d["pressure"] == pytest.approx(p, rel=1e-7)
    assert d["gradient"][0] == pytest.approx(s, rel=1e-7)
    # n_Q is pion dominated: the truncated Bose series (hrg.py) is accurate to ~1e-6 at
    # mu_Q = 0.06 GeV, T = 0.16 GeV (measured 6.6e-7), better elsewhere.
    for X in range(3):
        assert d["gradient"][1 + X] == pytest.approx(n[X], rel=1e-6 if X == 2 else 1e-7, abs=1e-9 * s)


def test_switch(lattice):
    """p = (1 - f) p_HRG + f p_lat with a C^2 switch of compact support."""
    Tsw, w = lattice.T_switch, lattice.dT_switch
    assert (Tsw, w) == (0.145, 0.020)
    T = np.array([Tsw - w - 1e-3, Tsw - 0.5 * w, Tsw, Tsw + 0.7 * w, Tsw + w + 1e-3])
    f = lattice.switch_weight(T)
    assert f[0] == 0.0 and f[-1] == 1.0 and f[2] == 0.5
    mu = (0.1, 0.02, -0.01)
    full = lattice.derivatives(T, *mu)["pressure"]
    mix = (1 - f) * lattice.hrg_derivatives(T, *mu)["pressure"] + f * lattice.lattice_derivatives(T, *mu)["pressure"]
    np.testing.assert_allclose(full, mix, rtol=1e-14)
    # c_s^2 continuous across the window edges
    for edge in (Tsw - w, Tsw + w):
        c = lattice.from_temperature_mu(np.array([edge - 1e-7, edge + 1e-7]), *mu)["cs2"]
        assert abs(c[1] - c[0]) < 1e-5


def test_charge_conjugation_symmetry(lattice):
    rng = np.random.default_rng(7)
    T = rng.uniform(0.08, 0.6, 100)
    mu = rng.uniform(-1, 1, (100, 3)) * T[:, None] * np.array([2.0, 1.0, 0.5])
    a = lattice.from_temperature_mu(T, *mu.T)
    b = lattice.from_temperature_mu(T, *(-mu).T)
    np.testing.assert_allclose(a["pressure"], b["pressure"], rtol=1e-13)
    np.testing.assert_allclose(a["entropy_density"], b["entropy_density"], rtol=1e-12)
    for k in ("n_B", "n_S", "n_Q"):
        np.testing.assert_allclose(a[k], -b[k], rtol=1e-12, atol=1e-15)
    inv = lattice.from_densities(b["energy_density"], b["n_B"], b["n_S"], b["n_Q"])
    ok = inv["status"] == 0
    assert ok.sum() > 80
    np.testing.assert_allclose(inv["mu_B"][ok], -mu[ok, 0], rtol=1e-9, atol=1e-12)


def test_table_generation(tmp_path, lattice):
    path = generate_table(tmp_path / "table.h5")
    assert path.stat().st_size < 10e6
    d = read_table_arrays(path)
    assert d["attrs"]["format"] == "relsph-lattice-eos" and d["attrs"]["T_max_GeV"] == pytest.approx(0.8)
    assert d["lattice/chi"].shape[1] == 22 and d["hrg/a"].shape[1] == len(d["hrg/charges"])
    other = make_eos("lattice", table=path)
    T = np.array([0.05, 0.14, 0.3])
    np.testing.assert_array_equal(
        other.from_temperature_mu(T, 0.1)["pressure"], lattice.from_temperature_mu(T, 0.1)["pressure"]
    )
