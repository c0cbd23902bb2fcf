"""The engine's SPH kernel (docs/physics.md §5.1) through ``_core.kernel_value/gradient``.

Integrals are midpoint sums on fine grids shifted off the kernel's symmetry centre, so that
no cancellation is exact by construction; W is C^2, so the sums converge fast.
"""

from __future__ import annotations

import numpy as np
import pytest

from relsph import _core

H, H_ETA = 0.3, 0.17  # distinct on purpose: a swapped h / h_eta shows up everywhere
CASES = [  # (coordinates, D, per-axis smoothing lengths)
    ("cartesian", 1, (H,)),
    ("cartesian", 2, (H, H)),
    ("cartesian", 3, (H, H, H)),
    ("milne", 1, (H_ETA,)),
    ("milne", 2, (H, H)),
    ("milne", 3, (H, H, H_ETA)),
]
IDS = [f"{c}-{d}d" for c, d, _ in CASES]
SIGMA = {1: 2.0 / 3.0, 2: 10.0 / (7.0 * np.pi), 3: 1.0 / np.pi}  # sigma_D = 4 C_D (times h^D)


def reference_w(q: np.ndarray, dimension: int, h: float) -> np.ndarray:
    """docs/physics.md §5.1 in its sigma_D form: sigma_D/h^D (1 - 3q^2/2 + 3q^3/4) | sigma_D/(4h^D) (2-q)^3 | 0."""
    q = np.asarray(q)
    inner = 1.0 - 1.5 * q**2 + 0.75 * q**3
    outer = 0.25 * np.clip(2.0 - q, 0.0, None) ** 3
    return SIGMA[dimension] / h**dimension * np.where(q < 1.0, inner, outer)


def reference(dx: np.ndarray, coordinates: str, dimension: int) -> np.ndarray:
    """W from the reference formula for the engine's geometry (factorised in Milne (3+1)D)."""
    if coordinates == "milne" and dimension == 3:
        q_perp = np.hypot(dx[:, 0], dx[:, 1]) / H
        return reference_w(q_perp, 2, H) * reference_w(np.abs(dx[:, 2]) / H_ETA, 1, H_ETA)
    h = H_ETA if (coordinates == "milne" and dimension == 1) else H
    return reference_w(np.linalg.norm(dx, axis=1) / h, dimension, h)


def shifted_grid(scales: tuple[float, ...], points_per_h: int) -> tuple[np.ndarray, float]:
    """Midpoints covering [-2.05 h_k, 2.05 h_k] per axis, offset by an irrational fraction."""
    axes, volume = [], 1.0
    for k, h in enumerate(scales):
        step = h / points_per_h
        offset = (np.sqrt(2.0) - 1.0 + 0.1 * k) * step
        axes.append(np.arange(-2.05 * h, 2.05 * h, step) + offset)
        volume *= step
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1), volume


@pytest.mark.parametrize("coordinates, dimension, scales", CASES, ids=IDS)
def test_value_matches_published_formula(coordinates: str, dimension: int, scales: tuple[float, ...]) -> None:
    rng = np.random.default_rng(11 + dimension)
    dx = rng.uniform(-2.2, 2.2, size=(2000, dimension)) * np.array(scales)
    W = _core.kernel_value(dx, H, H_ETA, coordinates)
    np.testing.assert_allclose(W, reference(dx, coordinates, dimension), rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("coordinates, dimension, scales", CASES, ids=IDS)
def test_value_at_zero_is_four_c_d(coordinates: str, dimension: int, scales: tuple[float, ...]) -> None:
    c_d = {1: 1.0 / 6.0, 2: 5.0 / (14.0 * np.pi), 3: 1.0 / (4.0 * np.pi)}
    if coordinates == "milne" and dimension == 3:
        expected = 4.0 * c_d[2] / H**2 * 4.0 * c_d[1] / H_ETA
    else:
        expected = 4.0 * c_d[dimension] / scales[0] ** dimension
    W0 = _core.kernel_value(np.zeros((1, dimension)), H, H_ETA, coordinates)[0]
    assert W0 == pytest.approx(expected, rel=1e-14)
    grad0 = _core.kernel_gradient(np.zeros((1, dimension)), H, H_ETA, coordinates)[0]
    assert np.all(grad0 == 0.0)


@pytest.mark.parametrize("coordinates, dimension, scales", CASES, ids=IDS)
def test_integrals(coordinates: str, dimension: int, scales: tuple[float, ...]) -> None:
    points, volume = shifted_grid(scales, {1: 400, 2: 60, 3: 18}[dimension])
    W = _core.kernel_value(points, H, H_ETA, coordinates)
    grad = _core.kernel_gradient(points, H, H_ETA, coordinates)
    assert np.sum(W) * volume == pytest.approx(1.0, abs=2e-5)
    # int grad W = 0, relative to the size of the integrand
    scale = np.sum(np.abs(grad), axis=0) * volume
    np.testing.assert_array_less(np.abs(np.sum(grad, axis=0) * volume), 1e-5 * scale)
    # int x_k dW/dx_k = -int W = -1 per axis (integration by parts): normalisation and sign of grad W
    moments = np.sum(points * grad, axis=0) * volume
    np.testing.assert_allclose(moments, -1.0, atol=2e-5)


@pytest.mark.parametrize("coordinates, dimension, scales", CASES, ids=IDS)
def test_gradient_is_derivative_of_value(coordinates: str, dimension: int, scales: tuple[float, ...]) -> None:
    rng = np.random.default_rng(5 + dimension)
    dx = rng.uniform(-2.1, 2.1, size=(500, dimension)) * np.array(scales)
    grad = _core.kernel_gradient(dx, H, H_ETA, coordinates)
    W0 = _core.kernel_value(np.zeros((1, dimension)), H, H_ETA, coordinates)[0]
    for k in range(dimension):
        step = np.zeros(dimension)
        step[k] = 1e-6 * scales[k]
        numeric = (
            _core.kernel_value(dx + step, H, H_ETA, coordinates)
            - _core.kernel_value(dx - step, H, H_ETA, coordinates)
        ) / (2.0 * step[k])
        np.testing.assert_allclose(grad[:, k], numeric, rtol=0, atol=1e-6 * W0 / min(scales))
    # odd in dx, W even
    np.testing.assert_allclose(_core.kernel_gradient(-dx, H, H_ETA, coordinates), -grad, rtol=1e-14, atol=0)
    np.testing.assert_allclose(
        _core.kernel_value(-dx, H, H_ETA, coordinates), _core.kernel_value(dx, H, H_ETA, coordinates), rtol=1e-14
    )


@pytest.mark.parametrize("coordinates, dimension, scales", CASES, ids=IDS)
def test_compact_support(coordinates: str, dimension: int, scales: tuple[float, ...]) -> None:
    rng = np.random.default_rng(3)
    direction = rng.normal(size=(200, dimension))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    just_outside = np.zeros((dimension, dimension))
    for k in range(dimension):
        just_outside[k, k] = 2.0 * scales[k] * (1.0 + 1e-12)
    W = _core.kernel_value(just_outside, H, H_ETA, coordinates)
    assert np.all(W == 0.0)
    assert np.all(_core.kernel_gradient(just_outside, H, H_ETA, coordinates) == 0.0)
    if coordinates == "milne" and dimension == 3:
        # factorised: the support is the cylinder |dx_perp| < 2h, |deta| < 2h_eta, corners included
        angle = rng.uniform(0.0, 2.0 * np.pi, 200)
        sign = np.where(rng.uniform(size=200) < 0.5, -1.0, 1.0)
        inside = np.stack([1.99 * H * np.cos(angle), 1.99 * H * np.sin(angle), 1.99 * H_ETA * sign], axis=1)
    else:
        inside = direction * 1.99 * scales[0]
    assert np.all(_core.kernel_value(inside, H, H_ETA, coordinates) > 0.0)


def test_bad_arguments_raise_engine_error() -> None:
    with pytest.raises(_core.EngineError, match="h and h_eta must be > 0"):
        _core.kernel_value(np.zeros((2, 2)), 0.0, 0.1, "cartesian")
    with pytest.raises(_core.EngineError, match="coordinates must be 'milne' or 'cartesian'"):
        _core.kernel_value(np.zeros((2, 2)), 0.1, 0.1, "polar")
    with pytest.raises(_core.EngineError, match="dimension must be 1, 2 or 3"):
        _core.kernel_value(np.zeros((2, 4)), 0.1, 0.1, "cartesian")
