"""Velocity gradients of the viscous engine on a sine flow, in every kernel geometry.

An SPH gradient is the gradient of the kernel-smoothed field: for u = A sin(k x) the linear-
corrected gradient (sph.gradient_correction) is W_hat(k h) A k cos(k x), with W_hat the kernel's
Fourier transform along x, so its relative error is W_hat - 1 = -(1/2) mu2 (k h)^2 + O(h^4). One
van Cittert step (sph.gradient_deconvolution) turns the factor into (2 - W_hat) W_hat, an error of
-(1 - W_hat)^2. Both are checked against W_hat computed here from the kernel formula
(docs/physics.md §5.1), on the interior particles of a lattice (at least 4 h from every edge), at
initialisation (u given, T uniform)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hydro_run import engine_settings
from scipy import integrate, special

from relsph import _core

AMPLITUDE = 0.01


def cubic_spline(q: np.ndarray, dimension: int) -> np.ndarray:
    """M4 kernel W(q) for h = 1 in 1, 2, 3 dimensions (normalised to 1)."""
    a, b = np.clip(2.0 - q, 0.0, None), np.clip(1.0 - q, 0.0, None)
    norm = {1: 1.0 / 6.0, 2: 5.0 / (14.0 * np.pi), 3: 1.0 / (4.0 * np.pi)}[dimension]
    return norm * (a**3 - 4.0 * b**3)


def kernel_transform(kh: float, dimension: int) -> float:
    """Fourier transform of the isotropic kernel along one axis at wavenumber k (h = 1)."""
    radial = {
        1: lambda q: 2.0 * np.cos(kh * q),
        2: lambda q: 2.0 * np.pi * q * special.j0(kh * q),
        3: lambda q: 4.0 * np.pi * q * q * np.sinc(kh * q / np.pi),
    }[dimension]
    value = sum(integrate.quad(lambda q: cubic_spline(np.array(q), dimension) * radial(q), lo, hi)[0]
                for lo, hi in ((0.0, 1.0), (1.0, 2.0)))
    return float(value)


# geometry: dimension, coordinates, axis the flow varies along (engine axis index), the u
# components set to A sin(k x_axis), the kernel dimension seen along that axis
CASES: dict[str, dict[str, Any]] = {
    "cartesian_2d": {"dimension": 2, "coordinates": "cartesian", "axis": 1, "components": (0, 1), "kernel": 2},
    "cartesian_3d": {"dimension": 3, "coordinates": "cartesian", "axis": 2, "components": (0, 2), "kernel": 3},
    "milne_2d": {"dimension": 2, "coordinates": "milne", "axis": 0, "components": (0, 1), "kernel": 2},
    "milne_3d_eta": {"dimension": 3, "coordinates": "milne", "axis": 2, "components": (0, 2), "kernel": 1},
    "milne_1d": {"dimension": 1, "coordinates": "milne", "axis": 0, "components": (0,), "kernel": 1},
}


def gradients(case: dict[str, Any], correction: bool, deconvolution: bool, wavelength: float = 1.0) -> dict[str, np.ndarray]:
    D, axis = case["dimension"], case["axis"]
    tau0, spacing = 1.2, 0.05
    h = 2.0 * spacing
    eta_axis = case["coordinates"] == "milne" and axis == D - 1 and D != 2
    s = engine_settings(dimension=D, coordinates=case["coordinates"], tau0=tau0,
                        sph={"h": h, "h_eta": h, "gradient_correction": correction,
                             "gradient_deconvolution": deconvolution},
                        hydro={"shear": {"model": "constant", "eta_over_s": 0.2}})
    # a lattice two wavelengths long along the axis, 4 h + 2 spacings of margin across it
    margin = 4.0 * h + 2.0 * spacing
    axes = []
    for k in range(D):
        half = wavelength + margin if k == axis else margin + spacing
        axes.append(np.arange(-half, half + 1e-9, spacing))
    grid = np.meshgrid(*axes, indexing="ij")
    pos = np.stack([g.ravel() for g in grid], axis=1)
    n = len(pos)
    k_wave = 2.0 * np.pi / wavelength
    u = np.zeros((n, D))
    for c in case["components"]:
        u[:, c] = AMPLITUDE * np.sin(k_wave * pos[:, axis])
    sim = _core.Simulation(s)
    sim.initialise(pos, u, np.full(n, spacing**D), "temperature", np.full(n, 0.3))
    interior = np.ones(n, dtype=bool)
    for k in range(D):
        edge = axes[k][-1]
        interior &= np.abs(pos[:, k]) <= edge - margin + 1e-9
    # exact d_axis u^c (the eta column of the engine's gradient is divided by tau)
    exact = AMPLITUDE * k_wave * np.cos(k_wave * pos[:, axis]) / (tau0 if eta_axis else 1.0)
    plain = np.array(sim.view("velocity_gradient"), copy=True).reshape(n, D * D)
    relax = np.array(sim.view("relaxation_velocity_gradient"), copy=True).reshape(n, D * D) if correction else None
    edge = np.zeros(n, dtype=bool)  # the four outermost layers of the lattice
    for k in range(D):
        edge |= np.abs(pos[:, k]) >= axes[k][-1] - 3.5 * spacing
    return {"plain": plain, "relaxation": relax, "exact": exact, "interior": interior, "edge": edge, "kh": k_wave * h}


def relative_error(G: np.ndarray, case: dict[str, Any], data: dict[str, np.ndarray]) -> float:
    D, axis, m = case["dimension"], case["axis"], data["interior"]
    worst = 0.0
    for c in case["components"]:
        got = G[m, c * D + axis]
        ref = data["exact"][m]
        worst = max(worst, float(np.sqrt(np.sum((got - ref) ** 2) / np.sum(ref**2))))
    return worst


@pytest.mark.parametrize("name", list(CASES))
def test_corrected_and_deconvolved_gradients_match_the_kernel_transform(name: str) -> None:
    case = CASES[name]
    corrected = gradients(case, True, False)
    deconvolved = gradients(case, True, True)
    w_hat = kernel_transform(corrected["kh"], case["kernel"])
    smoothing = 1.0 - w_hat  # k h = 0.63: 6.39 % (1D kernel), 6.07 % (2D), 5.77 % (3D)
    err_c = relative_error(corrected["relaxation"], case, corrected)
    err_d = relative_error(deconvolved["relaxation"], case, deconvolved)
    # the linear-corrected gradient carries the kernel's smoothing, the deconvolved one its square
    # (measured: corrected 6.39 / 6.11 / 5.81 %, deconvolved 0.414 / 0.414 / 0.380 % against
    # (1 - W_hat)^2 = 0.408 / 0.369 / 0.333 % for the 1D / 2D / 3D kernels; the rest is the lattice)
    assert err_c == pytest.approx(smoothing, rel=0.02), (name, err_c, smoothing)
    assert err_d == pytest.approx(smoothing**2, rel=0.2), (name, err_d, smoothing**2)
    assert err_d < 0.1 * err_c
    # the plain gradient (entropy production) is left as it is by both options
    np.testing.assert_array_equal(deconvolved["plain"], corrected["plain"])
    # other components stay zero
    D = case["dimension"]
    for c in range(D):
        for j in range(D):
            if c in case["components"] and j == case["axis"]:
                continue
            assert np.max(np.abs(deconvolved["relaxation"][deconvolved["interior"], c * D + j])) < 1e-12


def test_relaxation_gradient_only_with_the_correction() -> None:
    data = gradients(CASES["cartesian_2d"], False, False)
    assert data["relaxation"] is None
    sim = _core.Simulation(engine_settings(dimension=2, coordinates="cartesian",
                                           hydro={"shear": {"model": "constant", "eta_over_s": 0.2}}))
    pos = np.stack(np.meshgrid(np.arange(5) * 0.05, np.arange(5) * 0.05, indexing="ij"), -1).reshape(-1, 2)
    sim.initialise(pos, np.zeros_like(pos), np.full(len(pos), 0.0025), "temperature", np.full(len(pos), 0.3))
    assert "relaxation_velocity_gradient" not in sim.view_names()
    with pytest.raises(_core.EngineError, match="relaxation_velocity_gradient"):
        sim.view("relaxation_velocity_gradient")


@pytest.mark.parametrize("name", ["cartesian_2d", "milne_3d_eta"])
def test_deconvolution_only_where_it_is_a_small_correction(name: str) -> None:
    """The deconvolution step is skipped near a free edge (the particle or a neighbour in its
    kernel without the linear correction) and where the flow is not resolved (|R| > |G|/4)."""
    case = CASES[name]
    corrected, deconvolved = gradients(case, True, False), gradients(case, True, True)
    edge, interior = corrected["edge"], corrected["interior"]
    np.testing.assert_array_equal(deconvolved["relaxation"][edge], corrected["relaxation"][edge])
    assert np.all(np.any(deconvolved["relaxation"][interior] != corrected["relaxation"][interior], axis=1))
    # a wavelength of two smoothing lengths: k h = 3.1, W_hat = 0.09, |R|/|G| = 0.91
    coarse_c, coarse_d = gradients(case, True, False, wavelength=0.2), gradients(case, True, True, wavelength=0.2)
    assert 1.0 - kernel_transform(coarse_c["kh"], case["kernel"]) > 0.5
    np.testing.assert_array_equal(coarse_d["relaxation"], coarse_c["relaxation"])
