"""What bounds the time step (Simulation.step_limits), the stability check of a fixed time.dt
and the message of a collapsed adaptive step: each names the limit, its value and the particle."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from hydro_run import engine_at_start
from relsph import _core


def gubser(**sections: Any) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "dimension": 2,
        "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 2.0, "q": 1.0, "T_hat": 1.2,
                               "viscous": False},
        "time": {"tau_end": 1.2},
    }
    for key, value in sections.items():
        cfg.setdefault(key, {}).update(value)
    return cfg


def engine(cfg: dict[str, Any]) -> Any:
    return engine_at_start(cfg)[0]


def test_ideal_limits_are_the_cfl_step() -> None:
    sim = engine(gubser())
    lim = sim.step_limits()
    assert lim["limiter"] == "cfl" and lim["length"] == pytest.approx(0.2)
    assert lim["adaptive_dt"] == pytest.approx(0.25 * lim["length"] / lim["signal_speed"], rel=1e-15)
    assert np.isinf(lim["relaxation_time"]) and lim["relaxation_particle"] == -1
    # the fastest particle: its signal speed (|v| + cs)/(1 + |v| cs) from the snapshot, cs^2 = 1/3
    snap = sim.snapshot()
    u = snap["u"]
    v = np.sqrt((u**2).sum(axis=1)) / np.sqrt(1 + (u**2).sum(axis=1))
    cs = np.sqrt(1 / 3)
    speed = (v + cs) / (1 + v * cs)
    assert lim["signal_speed"] == pytest.approx(speed.max(), rel=1e-12)
    assert speed[lim["signal_particle"]] == pytest.approx(speed.max(), rel=1e-12)
    # the next adaptive step is the one step_limits reported
    sim.advance(1.2, 1)
    assert sim.last_dt == lim["adaptive_dt"]


def test_viscous_limits_name_relaxation_and_deformation() -> None:
    shear = {"shear": {"model": "constant", "eta_over_s": 0.2, "tau_pi_coefficient": 0.05}, "initial": "zero"}
    sim = engine(gubser(hydro=shear))
    lim = sim.step_limits()
    # tau_pi = C eta/(e+P) = C (eta/s)/T at mu = 0; the shortest at the hottest particle
    T = sim.snapshot()["temperature"] / 0.1973269804  # 1/fm
    assert lim["relaxation_time"] == pytest.approx(0.05 * 0.2 / T.max(), rel=1e-10)
    assert lim["relaxation_particle"] == int(np.argmax(T))
    assert lim["limiter"] == "relaxation"
    assert lim["adaptive_dt"] == pytest.approx(0.5 * lim["relaxation_time"], rel=1e-15)
    assert lim["deformation_rate"] > 0 and lim["deformation_particle"] >= 0


def test_fixed_dt_beyond_the_cfl_bound_is_an_error() -> None:
    sim = engine(gubser(time={"dt": 0.5}))
    lim = sim.step_limits()
    bound = lim["length"] / lim["signal_speed"]
    with pytest.raises(_core.EngineError) as err:
        sim.advance(1.2, 10)
    text = str(err.value)
    assert "\n" not in text and sim.steps == 0
    assert f"time.dt = 0.5 fm/c exceeds the stability bound {bound:.6g} fm/c" in text
    assert f"CFL limit (signal speed {lim['signal_speed']:.6g} of particle {lim['signal_particle']}" in text


def test_fixed_dt_inside_the_bounds_runs() -> None:
    sim = engine(gubser(time={"dt": 0.02}))
    assert sim.advance(1.2, 100) == 10 and sim.tau == pytest.approx(1.2)


def test_fixed_dt_beyond_twice_the_relaxation_time_is_an_error() -> None:
    shear = {"shear": {"model": "constant", "eta_over_s": 0.2, "tau_pi_coefficient": 0.05}, "initial": "zero"}
    sim = engine(gubser(hydro=shear, time={"dt": 0.03}))
    tau_pi = sim.step_limits()["relaxation_time"]
    assert 0.03 > 2 * tau_pi
    with pytest.raises(_core.EngineError, match=r"stability bound .* set by the relaxation limit \(relaxation time "):
        sim.advance(1.2, 10)


def test_collapsed_adaptive_step_names_its_limit() -> None:
    sim = engine(gubser(time={"dt_max": 1e-12}))
    with pytest.raises(_core.EngineError, match=r"adaptive time step collapsed to 1e-12 fm/c at tau = 1 fm/c, set by the time.dt_max"):
        sim.advance(1.2, 10)
