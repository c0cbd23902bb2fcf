"""Cooper-Frye spectra and v_n of identified hadrons (relsph.freezeout.spectra) against closed
forms: static box, Bjorken flow, and the shear delta f of a static box."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import trapezoid
from scipy.special import kv

from relsph.freezeout import FreezeoutError, Surface, cooper_frye_yield, milne_to_cartesian
from relsph.freezeout.spectra import dN_dy, flow_coefficients, hadron, spectrum
from relsph.units import HBARC

T_FO = 0.15


def _box(V: float = 1000.0, pi_xx: float = 0.0, mu_B: float = 0.0) -> Surface:
    pi = np.zeros((1, 10))
    pi[0, 4], pi[0, 7] = pi_xx, -pi_xx  # pi^xx = -pi^yy: traceless, transverse to u = (1,0,0,0)
    return Surface(coordinates="cartesian", dimension=3, criterion="temperature", value=T_FO,
                   position=[[1.0, 0, 0, 0]], dsigma=[[V, 0, 0, 0]], u=[[1.0, 0, 0, 0]],
                   temperature=[T_FO], chemical_potential=[[mu_B, 0, 0]], energy_density=[0.3],
                   pressure=[0.1], shear_stress=pi, bulk_pressure=[0.0])


def _bjorken_2d(tau0: float = 2.5, area: float = 30.0) -> Surface:
    return Surface(coordinates="milne", dimension=2, criterion="temperature", value=T_FO,
                   position=[[tau0, 0, 0, 0]], dsigma=[[tau0 * area, 0, 0, 0]],
                   u=[[1.0, 0, 0, 0]], temperature=[T_FO], chemical_potential=np.zeros((1, 3)),
                   energy_density=[0.3], pressure=[0.1], shear_stress=np.zeros((1, 10)),
                   bulk_pressure=[0.0])


def test_hadrons_from_the_pdg_list() -> None:
    pi, p, k = hadron(211), hadron("p"), hadron("K+")
    assert (pi.degeneracy, pi.statistics, pi.charges) == (1, -1, (0, 0, 1))
    assert pi.mass == pytest.approx(0.13957, rel=1e-4)
    assert (p.pdgid, p.degeneracy, p.statistics, p.charges) == (2212, 2, 1, (1, 0, 1))
    assert k.charges == (0, 1, 1)
    with pytest.raises(FreezeoutError, match="unknown hadron 'pion'"):
        hadron("pion")


def test_static_box_spectrum_is_E_f() -> None:
    """E dN/d^3p = g V E f(E) / (2 pi)^3 for any direction and rapidity; the proton with
    mu_B = 0.1 GeV (Fermi) and pi+ (Bose)."""
    pT = np.array([0.0, 0.3, 1.0, 2.5])
    for species, mu in ((211, 0.0), (2212, 0.1)):
        h = hadron(species)
        box = _box(mu_B=mu)
        for y in (0.0, 0.7):
            s = spectrum(box, h, pT, np.array([0.0, 1.0]), y)
            E = np.sqrt(h.mass**2 + pT**2) * math.cosh(y)
            f = 1.0 / (np.exp((E - mu * h.charges[0]) / T_FO) + h.statistics)
            expect = h.degeneracy * 1000.0 * E * f / (2 * math.pi) ** 3 / HBARC**3
            np.testing.assert_allclose(s, np.repeat(expect[:, None], 2, axis=1), rtol=1e-13)
    # dN/dy integrated over y is the particle number (closed form of cooper_frye)
    ys = np.linspace(-6, 6, 241)
    total = trapezoid([dN_dy(_box(), 211, y, pT_max=3.0) for y in ys], ys)
    assert total == pytest.approx(cooper_frye_yield(_box(), hadron(211).mass, 1, -1), rel=2e-3)


def test_bjorken_spectrum_closed_form() -> None:
    """Boost-invariant Bjorken surface at tau0 (u = (1, 0, 0, 0), dsigma = tau0 A per unit
    eta_s): dN/(pT dpT dphi dy) = g tau0 A mT/(2 pi)^3 2 sum_k (-a)^(k+1) K_1(k mT/T) at every
    y; its pT integral is the Cooper-Frye number per unit eta_s."""
    h = hadron(211)
    s2 = _bjorken_2d()
    pT = np.array([0.1, 0.5, 1.5, 3.0])
    mT = np.sqrt(h.mass**2 + pT**2)
    k = np.arange(1, 40)[:, None]
    series = (kv(1, k * mT[None, :] / T_FO)).sum(axis=0)  # Bose: all + signs
    expect = 2.5 * 30.0 * mT * 2.0 * series / (2 * math.pi) ** 3 / HBARC**3
    for y in (0.0, 1.3):  # 96 Gauss-Legendre points in y - eta_s on [-8, 8]
        np.testing.assert_allclose(spectrum(s2, h, pT, 0.0, y), expect, rtol=1e-7)
    boltz = 2.5 * 30.0 * mT * 2.0 * kv(1, mT / T_FO) / (2 * math.pi) ** 3 / HBARC**3
    np.testing.assert_allclose(spectrum(s2, h, pT, 0.0, statistics=0), boltz, rtol=1e-7)
    assert dN_dy(s2, h, pT_max=3.0) == pytest.approx(cooper_frye_yield(s2, h.mass, 1, -1),
                                                     rel=1e-4)
    # the same surface as (3+1)D slices in eta_s, and in Cartesian components: at y = 0 the
    # sum over slices approximates the eta_s integral
    eta = np.linspace(-6, 6, 481)
    deta = eta[1] - eta[0]
    n = eta.size
    s3 = Surface(coordinates="milne", dimension=3, criterion="temperature", value=T_FO,
                 position=np.stack([np.full(n, 2.5), np.zeros(n), np.zeros(n), eta], axis=1),
                 dsigma=np.tile([2.5 * 30.0 * deta, 0, 0, 0], (n, 1)), u=np.tile([1.0, 0, 0, 0], (n, 1)),
                 temperature=np.full(n, T_FO), chemical_potential=np.zeros((n, 3)),
                 energy_density=np.full(n, 0.3), pressure=np.full(n, 0.1),
                 shear_stress=np.zeros((n, 10)), bulk_pressure=np.zeros(n))
    np.testing.assert_allclose(spectrum(s3, h, pT), expect, rtol=1e-6)
    np.testing.assert_allclose(spectrum(milne_to_cartesian(s3), h, pT), expect, rtol=1e-6)


def test_shear_delta_f_v2_of_a_static_box() -> None:
    """pi^xx = -pi^yy = pi0: p^mu p^nu pi_mu nu = pT^2 pi0 cos 2phi, so (Boltzmann)
    dN = f0 (1 + pT^2 pi0 cos 2phi / (2 (e+P) T^2)) and v_2 = pT^2 pi0 / (4 (e+P) T^2),
    Psi_2 = 0; v_1 = v_3 = 0; the phi-averaged spectrum is the ideal one."""
    pi0 = 0.01
    box = _box(pi_xx=pi0)
    pT = np.array([0.2, 0.8, 1.6])
    phi = 2 * math.pi * np.arange(32) / 32
    sv = spectrum(box, 211, pT, phi, shear=True, statistics=0)
    v, psi = flow_coefficients(sv, n_max=4)
    np.testing.assert_allclose(v[:, 1], pT**2 * pi0 / (4 * 0.4 * T_FO**2), rtol=1e-12)
    np.testing.assert_allclose(psi[:, 1], 0.0, atol=1e-12)
    assert np.abs(v[:, [0, 2, 3]]).max() < 1e-13
    ideal = spectrum(box, 211, pT, phi, statistics=0)
    np.testing.assert_allclose(sv.mean(axis=1), ideal.mean(axis=1), rtol=1e-13)
    # Bose: the factor (1 + f0) multiplies the delta f
    sb = spectrum(box, 211, pT, phi, shear=True)
    E = np.sqrt(hadron(211).mass ** 2 + pT**2)
    f0 = 1 / (np.exp(E / T_FO) - 1)
    vb, _ = flow_coefficients(sb, n_max=2)
    np.testing.assert_allclose(vb[:, 1], (1 + f0) * pT**2 * pi0 / (4 * 0.4 * T_FO**2), rtol=1e-12)
    with pytest.raises(FreezeoutError, match="needs more than"):
        flow_coefficients(sv[:, :6], n_max=3)
