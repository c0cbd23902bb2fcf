"""Lattice BQS susceptibilities chi^{BQS}_{ijk}(T) at mu = 0 (Taylor coefficients to 4th order).

Parametrisation and numbers: J. Noronha-Hostler, P. Parotto, C. Ratti, J. M. Stafford,
"Lattice-based equation of state at finite baryon number, electric charge and strangeness chemical
potentials", Phys. Rev. C 100, 064910 (2019), arXiv:1902.06723. The coefficients are the authors'
published fit parameters, shipped unchanged in ``data/bqs_susceptibility_parametrisation.csv``
(docs/physics.md §6.4).

The CSV uses the index order (B, Q, S); everything returned here is in the project order
(B, S, Q). Derivatives are taken with respect to x = ln(T / GeV), analytically.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Optional, Union

import numpy as np

__all__ = ["SusceptibilityTerm", "load_terms", "chi", "CSV_NAME"]

CSV_NAME = "bqs_susceptibility_parametrisation.csv"
_T_PADE = 0.154  # GeV: t = T / 154 MeV in the Pade form
_T_EXPTANH = 0.200  # GeV: t' = T / 200 MeV in the exp-tanh form (chi_200 only)


@dataclass(frozen=True)
class SusceptibilityTerm:
    """One coefficient chi_{ijk}(T) of p/T^4 = sum chi/(i! j! k!) (muB/T)^i (muS/T)^j (muQ/T)^k."""

    name: str  # as in the paper / CSV: chi_{iB jQ kS}
    order: tuple[int, int, int]  # (i_B, j_S, k_Q): powers of muB/T, muS/T, muQ/T
    form: str  # "pade" or "exptanh"
    a: tuple[float, ...]
    b: tuple[float, ...]
    c0: float
    h1: float = 0.0
    h2: float = 0.0
    f3: float = 0.0
    f4: float = 0.0
    f5: float = 0.0

    @property
    def factorial_weight(self) -> float:
        """1 / (i! j! k!)."""
        i, j, k = self.order
        return 1.0 / (math.factorial(i) * math.factorial(j) * math.factorial(k))


def _float(text: str) -> float:
    return float(text) if text.strip() else 0.0


def load_terms(path: Optional[Union[str, Path]] = None) -> list[SusceptibilityTerm]:
    """The 22 terms, in the order of the CSV file."""
    if path is None:
        text = resources.files("relsph.eos").joinpath("data", CSV_NAME).read_text(encoding="utf-8")
    else:
        text = Path(path).read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    terms = []
    for row in csv.DictReader(rows):
        i_b, j_q, k_s = int(row["iB"]), int(row["jQ"]), int(row["kS"])
        terms.append(
            SusceptibilityTerm(
                name=row["name"],
                order=(i_b, k_s, j_q),
                form=row["form"],
                a=tuple(_float(row[f"a{n}"]) for n in range(10)),
                b=tuple(_float(row[f"b{n}"]) for n in range(10)),
                c0=_float(row["c0"]),
                h1=_float(row["h1"]),
                h2=_float(row["h2"]),
                f3=_float(row["f3"]),
                f4=_float(row["f4"]),
                f5=_float(row["f5"]),
            )
        )
    if len(terms) != 22:
        raise ValueError(f"{CSV_NAME}: expected 22 terms, got {len(terms)}")
    return terms


def _poly(coeffs: tuple[float, ...], u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """sum c_n u^n and its first two derivatives in u."""
    v = np.zeros_like(u)
    d1 = np.zeros_like(u)
    d2 = np.zeros_like(u)
    for n, c in enumerate(coeffs):
        if c == 0.0:
            continue
        v += c * u**n
        if n >= 1:
            d1 += n * c * u ** (n - 1)
        if n >= 2:
            d2 += n * (n - 1) * c * u ** (n - 2)
    return v, d1, d2


def chi(term: SusceptibilityTerm, T_gev) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """chi(T), d chi/d ln T, d^2 chi/d (ln T)^2 at temperatures T [GeV]."""
    T = np.asarray(T_gev, dtype=float)
    if term.form == "pade":
        u = _T_PADE / T  # = 1/t; du/dx = -u with x = ln T
        n, n1, n2 = _poly(term.a, u)
        d, d1, d2 = _poly(term.b, u)
        r = n / d
        r_u = (n1 * d - n * d1) / d**2
        r_uu = (n2 * d - n * d2) / d**2 - 2.0 * d1 * (n1 * d - n * d1) / d**3
        return term.c0 + r, -u * r_u, u * r_u + u * u * r_uu
    if term.form == "exptanh":
        t = T / _T_EXPTANH  # dt/dx = t
        g = -term.h1 / t - term.h2 / t**2
        g_x = term.h1 / t + 2.0 * term.h2 / t**2
        g_xx = -term.h1 / t - 4.0 * term.h2 / t**2
        e = np.exp(g)
        e_x = g_x * e
        e_xx = (g_xx + g_x**2) * e
        v = term.f4 * t + term.f5
        th = np.tanh(v)
        sech2 = 1.0 - th**2
        w = 1.0 + th
        w_x = sech2 * term.f4 * t
        w_xx = sech2 * term.f4 * t - 2.0 * th * sech2 * (term.f4 * t) ** 2
        f3 = term.f3
        return term.c0 + f3 * e * w, f3 * (e_x * w + e * w_x), f3 * (e_xx * w + 2.0 * e_x * w_x + e * w_xx)
    raise ValueError(f"{CSV_NAME}: unknown form {term.form!r} for {term.name}")
