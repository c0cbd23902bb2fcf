"""Observed order of accuracy of the engine's Runge-Kutta steppers (``_core.integrate_ode``)."""

from __future__ import annotations

import numpy as np
import pytest

from relsph import _core

ORDER = {"rk2": 2, "rk3": 3, "rk4": 4}


def forced_decay(t: float, y: np.ndarray) -> np.ndarray:
    return -y + np.sin(t)


def forced_decay_exact(t: float) -> np.ndarray:
    # y' = -y + sin t, y(0) = 1  ->  y = 3/2 e^{-t} + (sin t - cos t)/2
    return np.array([1.5 * np.exp(-t) + 0.5 * (np.sin(t) - np.cos(t))])


def oscillator(t: float, y: np.ndarray) -> np.ndarray:
    # non-autonomous, 2 components: x'' = -(1 + t/4) x written as (x, v); the exact solution is
    # not needed, a reference with tiny steps is used instead
    return np.array([y[1], -(1.0 + 0.25 * t) * y[0]])


def observed_orders(method: str, rhs, y0: np.ndarray, t1: float, exact: np.ndarray, steps: list[int]) -> np.ndarray:
    errors = np.array(
        [np.max(np.abs(_core.integrate_ode(method, rhs, y0, 0.0, t1, n) - exact)) for n in steps]
    )
    assert np.all(errors > 0)
    return np.log2(errors[:-1] / errors[1:])


@pytest.mark.parametrize("method", list(ORDER))
def test_order_forced_decay(method: str) -> None:
    orders = observed_orders(method, forced_decay, np.array([1.0]), 3.0, forced_decay_exact(3.0), [8, 16, 32, 64])
    assert np.all(np.abs(orders - ORDER[method]) < 0.3), orders


@pytest.mark.parametrize("method", list(ORDER))
def test_order_oscillator(method: str) -> None:
    y0 = np.array([1.0, 0.0])
    reference = _core.integrate_ode("rk4", oscillator, y0, 0.0, 4.0, 20000)
    orders = observed_orders(method, oscillator, y0, 4.0, reference, [16, 32, 64, 128])
    assert np.all(np.abs(orders - ORDER[method]) < 0.3), orders


def test_exact_for_polynomials_of_the_order() -> None:
    # an order-p method integrates y' = p t^(p-1) (y = t^p) exactly in any number of steps
    for method, p in ORDER.items():
        y = _core.integrate_ode(method, lambda t, y, p=p: np.array([p * t ** (p - 1)]), np.zeros(1), 0.0, 2.0, 3)
        assert y[0] == pytest.approx(2.0**p, rel=1e-13), method


def test_bad_method_and_steps() -> None:
    with pytest.raises(_core.EngineError):
        _core.integrate_ode("euler", forced_decay, np.array([1.0]), 0.0, 1.0, 10)
    with pytest.raises(_core.EngineError, match="n_steps must be > 0"):
        _core.integrate_ode("rk2", forced_decay, np.array([1.0]), 0.0, 1.0, 0)
