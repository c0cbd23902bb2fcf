"""Cooper-Frye momentum spectra and flow coefficients of identified hadrons from a surface.

For a species of mass m, degeneracy g, statistics a (-1 Bose, +1 Fermi, 0 Boltzmann) and
chemical potential mu = B mu_B + S mu_S + Q mu_Q (its charges from the PDG list of the
``particle`` package, :func:`hadron`), the invariant spectrum is (Cooper & Frye, Phys. Rev. D 10
(1974) 186)

    E dN/d^3p = dN/(p_T dp_T dphi dy) = g/(2 pi)^3 sum_elements p^mu dsigma_mu (f0 + df),
    f0 = 1/(exp((u.p - mu)/T) + a),

with p^mu = (m_T cosh y, p_T cos phi, p_T sin phi, m_T sinh y) in Cartesian components; in
Milne components at an element's eta_s, p^tau = m_T cosh(y - eta_s) and the tetrad
p^eta = m_T sinh(y - eta_s). A (2+1)D boost-invariant surface (dsigma per unit eta_s) is
integrated over eta_s by Gauss-Legendre quadrature in y - eta_s on [-eta_range, eta_range].
Negative p.dsigma contributions are kept (as in :mod:`relsph.freezeout.cooper_frye`).

Shear delta f (``shear=True``), Grad's 14-moment form with the quantum factor (Israel & Stewart,
Ann. Phys. 118 (1979) 341; as in iSS and the SMASH-vHLLE sampler):

    df = f0 (1 - a f0) p^mu p^nu pi_{mu nu} / (2 (e + P) T^2),

pi_{mu nu} p^mu p^nu evaluated with the tetrad components and the flat metric. Units: p_T, m, T
in GeV; dsigma in fm^3 -> the spectrum in GeV^-2 after dividing by (hbar c)^3.

v_n(p_T) = |sum_phi e^{i n phi} dN| / sum_phi dN on a uniform phi grid (exact for the Fourier
modes n < number of phi points / 2), with the event-plane angle Psi_n = arg(...)/n.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from relsph.freezeout.surface import FreezeoutError, Surface
from relsph.units import HBARC

__all__ = ["Hadron", "hadron", "spectrum", "flow_coefficients", "dN_dy"]


@dataclass(frozen=True)
class Hadron:
    """One hadron state: ``name``, ``pdgid``, ``mass`` [GeV], ``degeneracy`` (2J + 1),
    ``charges`` (B, S, Q) and ``statistics`` (-1 Bose, +1 Fermi)."""

    name: str
    pdgid: int
    mass: float
    degeneracy: int
    charges: tuple[int, int, int]
    statistics: int

    def chemical_potential(self, surface: Surface) -> np.ndarray:
        """B mu_B + S mu_S + Q mu_Q of each element [GeV]."""
        return surface.chemical_potential @ np.asarray(self.charges, dtype=np.float64)


@lru_cache(maxsize=1)
def _species() -> dict[str, Hadron]:
    from relsph.eos.hrg import select_species  # the HRG's own PDG selection

    out: dict[str, Hadron] = {}
    for s in select_species():
        h = Hadron(s.name, s.pdgid, s.mass, s.degeneracy, s.charges, 1 if s.fermion else -1)
        out[str(s.pdgid)] = h
        out.setdefault(s.name, h)
    return out


def hadron(species: int | str) -> Hadron:
    """A hadron of the PDG list (the states of :func:`relsph.eos.hrg.select_species`), by PDG
    id (211, "2212") or by the ``particle`` package's name ("pi+", "p")."""
    table = _species()
    key = str(species).strip()
    if key not in table:
        raise FreezeoutError(f"unknown hadron {species!r}: give a PDG id (211, 321, 2212, ...) or "
                             "a name of the particle package ('pi+', 'K+', 'p') of an "
                             "established light-flavour hadron below 2 GeV")
    return table[key]


def _as_hadron(species: Hadron | int | str) -> Hadron:
    return species if isinstance(species, Hadron) else hadron(species)


def spectrum(
    surface: Surface,
    species: Hadron | int | str,
    pT: np.ndarray | float,
    phi: np.ndarray | float = 0.0,
    y: float = 0.0,
    *,
    shear: bool = False,
    statistics: int | None = None,
    eta_range: float = 8.0,
    eta_points: int = 96,
    chunk: int = 256,
) -> np.ndarray:
    """dN/(p_T dp_T dphi dy) [GeV^-2] at the grid ``pT`` × ``phi`` (shape (len(pT), len(phi));
    scalars drop their axis) and rapidity ``y``. ``statistics`` overrides the species'
    (0: Boltzmann). (2+1)D boost-invariant surfaces: per unit rapidity at any y (integrated
    over eta_s); (1+1)D Milne: per unit transverse area."""
    h = _as_hadron(species)
    a = h.statistics if statistics is None else int(statistics)
    if a not in (-1, 0, 1):
        raise FreezeoutError(f"statistics must be -1, 0 or +1, got {a}")
    pT_arr, phi_arr = np.atleast_1d(np.asarray(pT, float)), np.atleast_1d(np.asarray(phi, float))
    if (pT_arr < 0).any():
        raise FreezeoutError("pT must be >= 0")
    n = len(surface)
    out = np.zeros((pT_arr.size, phi_arr.size))
    if n == 0:
        return out.reshape(np.shape(pT) + np.shape(phi))
    m = h.mass
    mT = np.sqrt(m * m + pT_arr**2)[:, None]                         # (P, 1)
    px = pT_arr[:, None] * np.cos(phi_arr)[None, :]                  # (P, F)
    py = pT_arr[:, None] * np.sin(phi_arr)[None, :]
    mu_all = h.chemical_potential(surface)
    ds_all = surface.tetrad_dsigma()
    if surface.coordinates == "cartesian":
        rap_nodes, rap_weights = np.zeros(1), np.ones(1)              # y - eta unused
    elif surface.boost_invariant:
        x, w = np.polynomial.legendre.leggauss(eta_points)
        rap_nodes, rap_weights = x * eta_range, w * eta_range          # nodes in y - eta_s
    else:
        rap_nodes, rap_weights = None, None                            # each element's eta_s
    pi_all = surface.shear_tensor() if shear else None
    metric = np.array([1.0, -1.0, -1.0, -1.0])
    for start in range(0, n, chunk):
        sl = slice(start, min(n, start + chunk))
        k = sl.stop - sl.start
        T = surface.temperature[sl][:, None, None, None]
        mu = mu_all[sl][:, None, None, None]
        u, ds = surface.u[sl], ds_all[sl]
        if surface.coordinates == "cartesian":
            dy = np.full((k, 1), y)
        elif rap_nodes is None:
            dy = (y - surface.position[sl, 3])[:, None]
        else:
            dy = np.broadcast_to(rap_nodes[None, :], (k, rap_nodes.size))
        wts = np.ones((k, 1)) if rap_weights is None else np.broadcast_to(rap_weights, (k, rap_weights.size))
        # four-momentum components (k, R, P, F): (p^0, p^x, p^y, p^3) in the element's frame
        p0 = mT[None, None] * np.cosh(dy)[:, :, None, None]
        p3 = mT[None, None] * np.sinh(dy)[:, :, None, None]
        p1 = np.broadcast_to(px[None, None], p0.shape[:2] + px.shape)
        p2 = np.broadcast_to(py[None, None], p1.shape)
        p0 = np.broadcast_to(p0, p1.shape)
        p3 = np.broadcast_to(p3, p1.shape)
        P = (p0, p1, p2, p3)
        c = lambda v, i: v[:, i][:, None, None, None]  # noqa: E731
        p_dot_ds = sum(P[i] * c(ds, i) for i in range(4))
        u_dot_p = c(u, 0) * p0 - c(u, 1) * p1 - c(u, 2) * p2 - c(u, 3) * p3
        with np.errstate(over="ignore"):  # exp overflow -> f0 = 0 exactly, as it should
            f0 = 1.0 / (np.exp((u_dot_p - mu) / T) + a)
        f = f0
        if shear:
            pi = pi_all[sl]
            pipp = sum(metric[i] * metric[j] * P[i] * P[j] * pi[:, i, j][:, None, None, None]
                       for i in range(4) for j in range(4))
            w_enth = (surface.energy_density[sl] + surface.pressure[sl])[:, None, None, None]
            f = f0 + f0 * (1.0 - a * f0) * pipp / (2.0 * w_enth * T**2)
        out += np.einsum("kr,krpf->pf", wts, p_dot_ds * f)
    out *= h.degeneracy / (2.0 * math.pi) ** 3 / HBARC**3
    return out.reshape(np.shape(pT) + np.shape(phi))


def flow_coefficients(dN: np.ndarray, n_max: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """(v_n, Psi_n) for n = 1..n_max from a spectrum on a uniform phi grid over [0, 2 pi)
    (last axis of ``dN``): v_n = |sum e^{i n phi} dN| / sum dN, Psi_n = arg(...)/n. Shapes
    ``dN.shape[:-1] + (n_max,)``."""
    dN = np.asarray(dN, float)
    nphi = dN.shape[-1]
    if n_max >= nphi / 2:
        raise FreezeoutError(f"v_{n_max} needs more than {2 * n_max} phi points, got {nphi}")
    phi = 2.0 * math.pi * np.arange(nphi) / nphi
    harm = np.exp(1j * np.arange(1, n_max + 1)[:, None] * phi[None, :])  # (n, F)
    q = np.einsum("...f,nf->...n", dN, harm)
    total = dN.sum(axis=-1)[..., None]
    return np.abs(q) / total, np.angle(q) / np.arange(1, n_max + 1)


def dN_dy(surface: Surface, species: Hadron | int | str, y: float = 0.0, *,
          shear: bool = False, pT_max: float = 10.0, pT_points: int = 64, phi_points: int = 16,
          **kwargs) -> float:
    """dN/dy at rapidity ``y``: the spectrum integrated over p_T dp_T dphi (Gauss-Legendre in
    p_T on [0, pT_max] GeV, uniform in phi). pT_max = 10 GeV: strongly flowing protons at
    T = 0.15 GeV lose 1.4 % of their yield below 4 GeV, 7e-6 below 8 GeV (docs/freezeout.md,
    the comparison with frzout)."""
    x, w = np.polynomial.legendre.leggauss(pT_points)
    pT = 0.5 * pT_max * (x + 1.0)
    phi = 2.0 * math.pi * np.arange(phi_points) / phi_points
    s = spectrum(surface, species, pT, phi, y, shear=shear, **kwargs)
    return float(0.5 * pT_max * np.sum(w * pT * s.mean(axis=1)) * 2.0 * math.pi)
