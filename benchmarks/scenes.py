"""Initial states shared by the benchmark scripts (run by hand; see docs/performance.md)."""

from __future__ import annotations

import platform
from pathlib import Path

import numpy as np

HBARC = 0.1973269804  # GeV fm


def cpu_model() -> str:
    """The CPU model the results were measured on (/proc/cpuinfo; else the platform's word)."""
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def gubser_lattice(particles: int, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Ideal Gubser flow (q = 1/fm, T_hat = 1.2) at tau = 1 fm/c on a square lattice of about
    `particles` points with the given spacing [fm], centred on the origin: positions (N x 2, fm),
    u^x, u^y (N x 2), cell volumes (fm^2) and temperatures (GeV)."""
    half = round(np.sqrt(particles) / 2)
    g = np.arange(-half, half + 1) * spacing
    X, Y = (m.ravel() for m in np.meshgrid(g, g, indexing="ij"))
    r = np.hypot(X, Y)
    ur = np.sinh(np.arctanh(2 * r / (2 + r * r)))  # tanh kappa = 2 q tau r / (1 + q^2 tau^2 + q^2 r^2)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.c_[np.where(r > 0, ur * X / r, 0), np.where(r > 0, ur * Y / r, 0)]
    T = HBARC * 1.2 * 2 ** (2 / 3) / (1 + 2 * (1 + r * r) + (1 - r * r) ** 2) ** (1 / 3)
    return np.c_[X, Y], u, np.full(X.size, spacing**2), T


# The flat names of engines built before the nested settings (cpp/include/relsph/settings.hpp),
# so that an A/B benchmark (--baseline) can still drive an older build.
_FLAT_NAMES = {
    "sph.h": "h", "sph.h_eta": "h_eta", "sph.skin": "skin", "sph.gradient_correction": "gradient_correction",
    "sph.gradient_deconvolution": "gradient_deconvolution", "sph.sort_particles": "sort_particles",
    "hydro.shear.eta_over_s": "eta_over_s", "hydro.shear.coefficients.tau_pipi": "tau_pipi_ratio",
    "hydro.shear.coefficients.lambda_piPi": "lambda_piPi_ratio", "hydro.shear.coefficients.phi7": "phi7_ratio",
    "hydro.shear.coefficients.vorticity": "vorticity",
    "hydro.regulator.max_inverse_reynolds": "max_inverse_reynolds", "time.dt": "dt",
}


def set_setting(settings, path: str, value) -> None:
    """settings.<path> = value, for the nested engine settings or (older builds) the flat ones."""
    *parents, name = path.split(".")
    if hasattr(settings, "sph"):
        obj = settings
        for p in parents:
            obj = getattr(obj, p)
        setattr(obj, name, value)
    elif path == "hydro.shear.model":
        settings.shear = value != "off"
    else:
        setattr(settings, _FLAT_NAMES.get(path, path), value)
