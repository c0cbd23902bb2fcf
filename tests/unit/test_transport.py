"""Temperature-dependent transport coefficients (docs/physics.md §4, docs/config.md hydro.shear /
hydro.bulk): relsph.transport evaluates the engine's own models against their formulas, and a
lumpy event with (eta/s)(T) piecewise and (zeta/s)(T) peaked relaxes with tau_pi = C (eta/s)(T)/T."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hydro_run import engine_settings

from relsph import _core
from relsph.config import config_from_dict
from relsph.ic import build_initial_conditions
from relsph.run import initialise_arguments, make_engine
from relsph.transport import eta_over_s, zeta_over_s

HBARC = 0.1973269804
PIECEWISE = {"model": "piecewise", "eta_over_s": 0.08, "T_kink": 0.154, "slope_low": -1.5, "slope_high": 0.9}
PEAKED = {"model": "peaked", "zeta_over_s": 0.05, "T_peak": 0.165, "width": 0.02, "skew": 0.3}


def config(shear: dict[str, Any] | None = None, bulk: dict[str, Any] | None = None) -> Any:
    hydro: dict[str, Any] = {"initial": "zero"}
    if shear:
        hydro["shear"] = shear
    if bulk:
        hydro["bulk"] = bulk
    # Bjorken flow: any EoS (bulk viscosity needs c_s^2 < 1/3); only the settings matter here
    initial = {"type": "bjorken", "tau0": 0.6, "spacing_eta": 0.1, "T0": 0.3, "eta_max": 1.0}
    eos = {"type": "constant_cs2", "cs2": 0.3} if bulk else {"type": "conformal"}
    return config_from_dict({"dimension": 1, "coordinates": "milne", "initial_conditions": initial,
                             "hydro": hydro, "eos": eos, "time": {"tau_end": 1.1}})


def test_piecewise_shear_viscosity_is_the_jetscape_form() -> None:
    T = np.linspace(0.05, 0.5, 91)
    expected = np.maximum(0.0, 0.08 + np.where(T < 0.154, -1.5, 0.9) * (T - 0.154))
    got = eta_over_s(config(PIECEWISE), T)
    assert np.allclose(got, expected, rtol=1e-14, atol=1e-16)
    assert got[0] == pytest.approx(0.08 + 1.5 * 0.104) and eta_over_s(config(PIECEWISE), 0.154) == pytest.approx(0.08)
    # clipped at 0 where the line goes negative
    steep = {**PIECEWISE, "slope_high": -1.0}
    assert eta_over_s(config(steep), 0.3) == 0.0
    assert eta_over_s(config({"model": "constant", "eta_over_s": 0.2}), T) == pytest.approx(np.full_like(T, 0.2))
    assert np.all(eta_over_s(config(), T) == 0.0)


def test_peaked_bulk_viscosity_is_the_skewed_lorentzian() -> None:
    T = np.linspace(0.08, 0.4, 65)
    w = 0.02 * (1 + 0.3 * np.sign(T - 0.165))
    expected = 0.05 / (1 + ((T - 0.165) / w) ** 2)
    got = zeta_over_s(config(bulk=PEAKED), T, 0.2)
    assert np.allclose(got, expected, rtol=1e-13, atol=1e-17)
    assert zeta_over_s(config(bulk=PEAKED), 0.165, 0.1) == pytest.approx(0.05)
    # the skew widens the high-T side: zeta/s at T_peak + d exceeds that at T_peak - d
    assert zeta_over_s(config(bulk=PEAKED), 0.185, 0.2) > zeta_over_s(config(bulk=PEAKED), 0.145, 0.2)


def test_sound_speed_dependent_bulk_viscosity() -> None:
    bulk = {"model": "cs2_dependent", "zeta_over_s": 8 * np.pi / 15, "power": 2.0}
    cs2 = np.linspace(0.0, 1 / 3, 34)
    got = zeta_over_s(config(bulk=bulk), 0.2, cs2)
    assert np.allclose(got, 8 * np.pi / 15 * (1 / 3 - cs2) ** 2, rtol=1e-13, atol=1e-17)
    assert got[-1] == pytest.approx(0.0, abs=1e-16)


def test_bad_model_values_are_named() -> None:
    s = engine_settings(hydro={"bulk": {"model": "peaked", "width": -0.01}})
    with pytest.raises(_core.EngineError, match="hydro.bulk.width must be > 0, got -0.01"):
        _core.zeta_over_s(s, np.array([0.2]), np.array([0.2]))


def test_lumpy_event_relaxes_with_the_temperature_dependent_tau_pi(tmp_path: Path) -> None:
    """A TRENTo-model event (built-in generator) with piecewise eta/s and peaked zeta/s: the
    engine's shortest tau_pi is C (eta/s)(T)/T minimised over the particles, and the run of
    0.2 fm/c ends ok with energy + work conserved to 1e-3."""
    from relsph.ic.glauber import GlauberParameters, event_seed, generate_event, write_events
    from hydro_run import run_config

    params = GlauberParameters(grid_max=6.0, grid_step=0.4, normalisation=20.0)
    path = write_events(tmp_path / "ev.h5", [generate_event(params, event_seed(3, 0), b=6.0)], params, {})
    d = {"dimension": 2, "coordinates": "milne",
         "initial_conditions": {"type": "trento", "path": str(path), "grid_spacing": 0.4, "normalisation": 20.0,
                                "tau0": 0.6, "energy_cutoff": 0.05},
         "hydro": {"shear": PIECEWISE, "bulk": PEAKED, "initial": "zero"},
         "eos": {"type": "constant_cs2", "cs2": 0.3},
         "freezeout": {"temperature": 0.15},
         "time": {"tau_end": 0.8}, "output": {"times": [0.8], "progress": "off"}}
    cfg = config_from_dict(d)
    state = build_initial_conditions(cfg)
    sim = make_engine(cfg)
    sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values,
                   **initialise_arguments(cfg, state))
    T = sim.snapshot()["temperature"]
    tau_pi = 5.0 * eta_over_s(cfg, T) / (T / HBARC)  # fm, tau_pi = C eta/(e+P) = C (eta/s)/T at mu = 0
    lim = sim.step_limits()
    assert lim["relaxation_time"] <= tau_pi.min() * (1 + 1e-12)
    if lim["relaxation_time"] < tau_pi.min() * (1 - 1e-12):  # tau_Pi of the bulk model is shorter
        assert zeta_over_s(cfg, T, 0.3).max() > 0
    else:
        assert lim["relaxation_particle"] == int(np.argmin(tau_pi))
    run = run_config(d, tmp_path / "run.h5")
    assert run.result.status == "ok"
    assert run.energy_drift() < 1e-3
