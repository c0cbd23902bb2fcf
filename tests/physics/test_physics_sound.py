"""Sound pulse in (1+1)D Cartesian coordinates: the halves of a small Gaussian pulse travel at
c_s = 1/sqrt(3) (conformal EoS). The speed is taken from the right-moving peak at two times, so
the start-up of the split cancels; the free edges at |x| = 10 send a rarefaction inwards at
c_s, which stays beyond x = 6 until t = 5, so the peak is searched in 0.2 < x < 6."""

from __future__ import annotations

import numpy as np

CS = 1.0 / np.sqrt(3.0)
TIMES = [2.0, 5.0]
CONFIG = {
    "dimension": 1,
    "coordinates": "cartesian",
    "initial_conditions": {
        "type": "sound_wave", "background_energy_density": 1.0, "amplitude": 1e-3, "width": 0.5,
        "extent": 10.0, "spacing": 0.02,
    },
    "sph": {"h": 0.04},
    "time": {"tau_end": TIMES[-1]},
    "output": {"times": TIMES},
}


def peak(x: np.ndarray, excess: np.ndarray, lo: float, hi: float) -> float:
    """Sub-grid location of the maximum of ``excess`` in lo < x < hi: least-squares parabola
    through the 7 particles around the largest value."""
    m = (x > lo) & (x < hi)
    order = np.argsort(x[m])
    xs, ys = x[m][order], excess[m][order]
    i = int(np.argmax(ys))
    assert 3 <= i < len(xs) - 3, "peak at the edge of the search window"
    a, b, _ = np.polyfit(xs[i - 3 : i + 4] - xs[i], ys[i - 3 : i + 4], 2)
    assert a < 0.0
    return float(xs[i] - b / (2.0 * a))


def test_sound_speed(run_hydro) -> None:
    run = run_hydro(CONFIG)
    right, left = [], []
    for t in TIMES:
        snap = run.at(t)
        x, excess = snap["position"][:, 0], snap["energy_density"] - 1.0
        right.append(peak(x, excess, 0.2, 6.0))
        left.append(peak(x, excess, -6.0, -0.2))
        # each half carries half the pulse: height A/2 = 5e-4 once separated (linear acoustics)
        height = float(np.max(excess[(x > 0.2) & (x < 6.0)]))
        assert abs(height / 5e-4 - 1.0) < 0.02, (t, height)
    speed = (right[1] - right[0]) / (TIMES[1] - TIMES[0])
    assert abs(speed / CS - 1.0) < 1e-2, speed  # measured -1.6e-4
    # the problem is mirror symmetric (float-rounded kernel factors in the engine limit this to
    # ~1e-7 in e; in double precision it held to 3e-13)
    np.testing.assert_allclose(left, -np.array(right), atol=1e-3)
    snap = run.at(TIMES[-1])
    order = np.argsort(snap["position"][:, 0])
    x, e = snap["position"][order, 0], snap["energy_density"][order]
    assert np.max(np.abs(x + x[::-1])) < 1e-6
    assert np.max(np.abs(e - e[::-1])) < 1e-6
