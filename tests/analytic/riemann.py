"""Exact Riemann problem of a conformal fluid (P = e/3) in 1+1 dimensions, both sides at rest,
e_left > e_right, the discontinuity at x0 at t = 0.

The solution is self-similar in xi = (x - x0)/t: the left state up to the head of a rarefaction
moving left at -c_s, the rarefaction fan, the plateau (e*, v*) from the fan's tail to the shock,
and the right state beyond the shock. Without a conserved charge the contact carries no jump of
e or v (pressure equilibrium is equality of e), so one plateau holds from the tail to the shock.

* Rarefaction (simple wave on the C- family): in the fan the characteristic through the origin
  gives xi = (v - c_s)/(1 - v c_s), and the Riemann invariant atanh v + (c_s/(1 + c_s^2)) ln e
  (= atanh v + (sqrt(3)/4) ln e for c_s^2 = 1/3) keeps its left-state value.
* Shock: Taub's jump condition for the velocity of the plateau relative to the right state,
  v^2 = (P* - P_R)(e* - e_R)/((e_R + P*)(e* + P_R)) (L. D. Landau and E. M. Lifshitz, Fluid
  Mechanics, 2nd ed., §135), and the shock speed from the jump of T^{0x} over that of T^{00}.
* e* solves "invariant from the left = shock velocity from the right" (one root, bracketed).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

CS = 1.0 / math.sqrt(3.0)  # c_s of P = e/3
_INVARIANT = math.sqrt(3.0) / 4.0  # c_s/(1 + c_s^2)


def _shock_velocity(e_star: float, e_right: float) -> float:
    """Velocity of the shocked fluid (e_star) relative to the right state at rest (Taub)."""
    p_star, p_right = e_star / 3.0, e_right / 3.0
    return math.sqrt((p_star - p_right) * (e_star - e_right) / ((e_right + p_star) * (e_star + p_right)))


def plateau(e_left: float, e_right: float) -> tuple[float, float, float, float]:
    """(e*, v*, tail speed of the rarefaction, shock speed) of the tube e_left | e_right."""
    if not (e_left > e_right > 0.0):
        raise ValueError(f"need e_left > e_right > 0, got {e_left}, {e_right}")

    def mismatch(log_es: float) -> float:
        return math.atanh(_shock_velocity(math.exp(log_es), e_right)) - _INVARIANT * (math.log(e_left) - log_es)

    es = math.exp(brentq(mismatch, math.log(e_right) + 1e-12, math.log(e_left), xtol=1e-15, rtol=1e-15))
    v = math.tanh(_INVARIANT * math.log(e_left / es))
    g2, p = 1.0 / (1.0 - v * v), es / 3.0
    shock_speed = (es + p) * g2 * v / ((es + p) * g2 - p - e_right)
    return es, v, (v - CS) / (1.0 - v * CS), shock_speed


def profile(x: np.ndarray, t: float, e_left: float, e_right: float, x0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(e, v) of the exact solution at positions x and time t > 0."""
    es, vs, tail, shock = plateau(e_left, e_right)
    xi = (np.asarray(x, dtype=np.float64) - x0) / t
    e = np.full(xi.shape, float(e_right))
    v = np.zeros(xi.shape)
    left = xi <= -CS
    e[left], v[left] = e_left, 0.0
    fan = (xi > -CS) & (xi < tail)
    v_fan = (xi[fan] + CS) / (1.0 + xi[fan] * CS)
    v[fan] = v_fan
    e[fan] = e_left * np.exp(-np.arctanh(v_fan) / _INVARIANT)
    star = (xi >= tail) & (xi < shock)
    e[star], v[star] = es, vs
    return e, v


def shock_position(t: float, e_left: float, e_right: float, x0: float = 0.0) -> float:
    """Position of the shock at time t."""
    return x0 + plateau(e_left, e_right)[3] * t


def entropy_jump(e_left: float, e_right: float) -> float:
    """S*/S_R: the specific entropy (per reference density) of the shocked fluid over that of the
    right state. The rest-frame density n is conserved through the shock, n* gamma* (V - v*) =
    n_R V, and s = e^{3/4} up to a constant (P = e/3, no charge)."""
    es, vs, _, shock = plateau(e_left, e_right)
    gamma = 1.0 / math.sqrt(1.0 - vs * vs)
    return (es / e_right) ** 0.75 * gamma * (shock - vs) / shock


def entropy_production(t: float, e_left: float, e_right: float) -> float:
    """Entropy the shock has produced by time t, per unit area, in units of the right state's
    entropy density: the right fluid first in (x0, x0 + V t) is now shocked, s_R V t (S*/S_R - 1)."""
    return t * plateau(e_left, e_right)[3] * (entropy_jump(e_left, e_right) - 1.0)
