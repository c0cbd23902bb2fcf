"""The engine's pair sums against their definitions summed by brute force over every pair.

The density pass (docs/physics.md §5.2, §5.3) gives sigma*_a = sum_b nu_b W_ab (self term
included) and, in viscous runs, the velocity gradient
grad_j v^i_a = (1/sigma*_a) sum_b nu_b (v_b - v_a)^i d_j W_ab of v = u_hat/gamma. The engine
finds the pairs with a cell list plus skin, sums the half list in chunks (pair_loop.hpp) and
evaluates the kernel in vectorised blocks; here numpy sums every pair of a scattered particle set
with the kernel of ``_core.kernel_value/gradient`` (itself checked against the published formula
in test_kernel.py). More particles than the engine's parallel threshold (2048), so the chunked
path runs."""

from __future__ import annotations

import numpy as np
import pytest
from hydro_run import engine_settings

from relsph import _core

H, H_ETA = 0.3, 0.17
CASES = [("cartesian", 1), ("cartesian", 2), ("cartesian", 3), ("milne", 1), ("milne", 2), ("milne", 3)]
IDS = [f"{c}-{d}d" for c, d in CASES]


def scattered(coordinates: str, dimension: int, seed: int) -> np.ndarray:
    """A jittered lattice of about 3000 particles, shuffled: spacing ~ h/2 per axis (h_eta/2 along
    eta), each point moved by up to 0.45 of a spacing, so pairs at every separation occur."""
    rng = np.random.default_rng(seed)
    steps = [H / 2] * dimension
    if coordinates == "milne" and dimension in (1, 3):
        steps[-1] = H_ETA / 2
    per_axis = int(round(3000 ** (1.0 / dimension)))
    axes = [np.arange(per_axis) * s for s in steps]
    grid = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)
    grid += (rng.random(grid.shape) - 0.5) * 0.9 * np.asarray(steps)
    return grid[rng.permutation(len(grid))]


def engine(coordinates: str, dimension: int, viscous: bool, seed: int = 1) -> tuple[object, np.ndarray, np.ndarray, np.ndarray]:
    s = engine_settings(dimension=dimension, coordinates=coordinates, threads=2, sph={"h": H, "h_eta": H_ETA},
                        hydro={"shear": {"model": "constant", "eta_over_s": 0.2}} if viscous else {})
    if coordinates == "milne":
        s.tau0 = 1.0
    sim = _core.Simulation(s)
    x = scattered(coordinates, dimension, seed)
    n = len(x)
    rng = np.random.default_rng(seed + 100)
    u = 0.3 * (rng.random((n, dimension)) - 0.5)
    volume = 0.5 + rng.random(n)  # unequal weights: a sum that drops or doubles a pair shows
    T = 0.3 + 0.05 * rng.random(n)
    sim.initialise(x, u, volume, "temperature", T)
    # the weight is nu_a = J gamma_a dV_a (J = tau in Milne): the rest-frame density sigma ~ 1
    weight = np.asarray(sim.view("weight")).ravel()
    J = 1.0 if coordinates == "cartesian" else s.tau0
    np.testing.assert_allclose(weight, J * np.sqrt(1.0 + np.sum(u * u, axis=1)) * volume, rtol=1e-15)
    return sim, x, u, weight


def pair_kernel(x: np.ndarray, a: slice, coordinates: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """dx = x_a - x_b for rows a against every b, W_ab and grad_a W_ab (rows x n (x D))."""
    dx = x[a, None, :] - x[None, :, :]
    flat = dx.reshape(-1, x.shape[1])
    W = np.asarray(_core.kernel_value(flat, H, H_ETA, coordinates)).reshape(dx.shape[:2])
    G = np.asarray(_core.kernel_gradient(flat, H, H_ETA, coordinates)).reshape(dx.shape)
    return dx, W, G


@pytest.mark.parametrize("coordinates, dimension", CASES, ids=IDS)
def test_density_is_the_sum_over_every_pair(coordinates: str, dimension: int) -> None:
    sim, x, _, nu = engine(coordinates, dimension, viscous=False)
    sigma = np.asarray(sim.view("sigma_star")).ravel()
    expected, partners = np.empty_like(sigma), 0
    for lo in range(0, len(x), 500):
        rows = slice(lo, min(lo + 500, len(x)))
        _, W, _ = pair_kernel(x, rows, coordinates)
        expected[rows] = W @ nu
        partners += np.count_nonzero(W) - W.shape[0]
    np.testing.assert_allclose(sigma, expected, rtol=1e-12, atol=0.0)
    assert partners / len(x) > 6  # a real neighbourhood (1D: ~7, 2D: ~45, 3D: ~250 partners)


@pytest.mark.parametrize("coordinates, dimension", [c for c in CASES if c[1] > 1], ids=[i for c, i in zip(CASES, IDS) if c[1] > 1])
def test_velocity_gradient_is_the_sum_over_every_pair(coordinates: str, dimension: int) -> None:
    sim, x, u, nu = engine(coordinates, dimension, viscous=True)
    sim.snapshot()  # evaluates the state (viscous runs: the full right-hand side)
    grad = np.asarray(sim.view("velocity_gradient")).reshape(len(x), dimension, dimension)
    sigma = np.asarray(sim.view("sigma_star")).ravel()
    gamma = np.sqrt(1.0 + np.sum(u * u, axis=1))
    v = u / gamma[:, None]
    expected = np.empty_like(grad)
    for lo in range(0, len(x), 400):
        rows = slice(lo, min(lo + 400, len(x)))
        _, _, G = pair_kernel(x, rows, coordinates)
        dv = v[None, :, :] - v[rows, None, :]  # v_b - v_a
        expected[rows] = np.einsum("b,abi,abj->aij", nu, dv, G) / sigma[rows, None, None]
    scale = np.max(np.abs(expected))
    np.testing.assert_allclose(grad, expected, rtol=0.0, atol=1e-12 * scale)
