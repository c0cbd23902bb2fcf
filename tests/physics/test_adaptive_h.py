"""sph.adaptive_h: per-particle smoothing lengths h_a = s_a h that follow each particle's volume
(docs/physics.md §5.1, "Adaptive smoothing lengths"; docs/config.md, `sph.adaptive_h`)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

from hydro_run import HydroRun, engine_settings, run_config
from scenes import trento_event, trento_run


def adaptive(cfg: dict[str, Any], **bounds: float) -> dict[str, Any]:
    out = copy.deepcopy(cfg)
    # growth_start 1 (h follows the volume from the start) unless given: the full effect
    out.setdefault("sph", {})["adaptive_h"] = {"enabled": True, "growth_start": 1.0, **bounds}
    return out


def fixed_h(cfg: dict[str, Any]) -> dict[str, Any]:
    """The configuration with a fixed h (the default auto turns adaptive h on for TRENTo-format
    states: sph.adaptive_h.enabled auto)."""
    out = copy.deepcopy(cfg)
    out.setdefault("sph", {})["adaptive_h"] = {"enabled": False}
    return out


def engine(cfg: dict[str, Any], initialise: bool = True) -> Any:
    """An (initialised) engine for a configuration dict (what run_simulation builds)."""
    from relsph.config import config_from_dict
    from relsph.ic import build_initial_conditions
    from relsph.run import initialise_arguments, make_engine

    c = config_from_dict(cfg)
    state = build_initial_conditions(c)
    sim = make_engine(c)
    if initialise:
        sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values, **initialise_arguments(c, state))
    return sim


def field(sim: Any, name: str) -> np.ndarray:
    """An engine view as (particles, columns)."""
    return np.array(sim.view(name)).reshape(sim.n_particles, -1)


def same_bits(a: HydroRun, b: HydroRun) -> None:
    assert [t for t, _ in a.snapshots] == [t for t, _ in b.snapshots]
    for (_, x), (_, y) in zip(a.snapshots, b.snapshots):
        assert x.keys() == y.keys()
        for key in x:
            assert np.array_equal(x[key], y[key]), key
    for key in a.conservation:
        assert np.array_equal(a.conservation[key], b.conservation[key]), key
    assert a.result.steps == b.result.steps


def test_pinned_factor_reproduces_fixed_h_bit_for_bit(tmp_path: Path) -> None:
    """h_min = h_max = 1 pins s_a = 1: the whole adaptive path (the per-pair kernel at
    (s_a + s_b)/2, the variable-support neighbour list, W(0; h_a), the step length) then gives the
    fixed-h run bit for bit, on a lumpy (2+1)D Milne event, ideal and viscous."""
    event = trento_event(tmp_path)
    for hydro, tau_end in ((None, 1.5), ({"shear": {"model": "constant", "eta_over_s": 0.2}}, 0.8)):
        cfg = trento_run(event, tau_end, hydro)
        cfg["output"]["times"] = [0.7, tau_end]
        fixed = run_config(fixed_h(cfg), tmp_path / "fixed.h5")
        pinned = run_config(adaptive(cfg, h_min=1.0, h_max=1.0), tmp_path / "pinned.h5")
        same_bits(fixed, pinned)


def test_bjorken_keeps_h_and_the_solution() -> None:
    """(1+1)D Milne Bjorken flow: the central particles (|eta| < 1, which the edge rarefaction
    does not reach) stay at rest, so dsigma*/dtau = 0 there and s_a stays 1 (to the 1e-8 of the
    boost-invariant state's round-off motion); their e equals the fixed-h run's."""
    cfg = {
        "dimension": 1, "coordinates": "milne",
        "initial_conditions": {"type": "bjorken", "T0": 0.5, "eta_max": 4.0, "spacing_eta": 0.05, "tau0": 0.6},
        "time": {"tau_end": 6.0}, "output": {"times": [6.0]},
    }
    fixed, adapt = engine(cfg), engine(adaptive(cfg))
    eta = field(adapt, "position")[:, 0]
    central = np.abs(eta) < 1.0
    for sim in (fixed, adapt):
        sim.advance(6.0)
    s = field(adapt, "smoothing_factor")[:, 0]
    assert np.all(s[~central] > 0.5) and np.max(np.abs(s[~central] - 1)) > 1e-3  # the edges do adapt
    assert np.max(np.abs(s[central] - 1.0)) < 1e-7
    e_f, e_a = (field(sim, "energy_density")[central] for sim in (fixed, adapt))
    assert np.max(np.abs(e_a / e_f - 1)) < 1e-7
    assert "smoothing_factor" not in fixed.view_names()


def blob(adapt: bool) -> dict[str, Any]:
    cfg = {
        "dimension": 2, "coordinates": "cartesian",
        "initial_conditions": {"type": "blob", "energy_density": 10.0, "radius": 1.0, "extent": 3.0,
                               "spacing": 0.2, "energy_cutoff": 1e-3, "tau0": 0.0},
        "sph": {"h": 0.4},
        "time": {"tau_end": 3.0}, "output": {"times": [3.0]}, "threads": 1,
    }
    return adaptive(cfg) if adapt else cfg


def neighbour_counts(sim: Any, h: float, s: np.ndarray) -> np.ndarray:
    """Particles within the support 2 h_ab of each particle (itself excluded)."""
    x = field(sim, "position")
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    hab = 0.5 * h * (s[:, None] + s[None, :])
    return np.count_nonzero(d < 2 * hab, axis=1) - 1


@pytest.mark.slow
def test_expanding_blob_keeps_its_neighbours() -> None:
    """A 2D Cartesian blob (e = 10 GeV/fm^3 peak, cutoff 1e-3 of it) expanding into vacuum to
    t = 3 fm: the inner half of the particles keeps its neighbour number with adaptive h while
    fixed h loses most; momentum stays at round-off (the pair kernel is symmetric); energy
    changes by the missing grad-h terms (measured below)."""
    results = {}
    for adapt in (False, True):
        sim = engine(blob(adapt))
        n = sim.n_particles
        first = sim.conservation()
        ones = np.ones(n)
        start = neighbour_counts(sim, 0.4, ones)
        inner = np.argsort(np.linalg.norm(field(sim, "position"), axis=1))[: n // 2]
        sim.advance(3.0)
        s = field(sim, "smoothing_factor")[:, 0] if adapt else ones
        end = neighbour_counts(sim, 0.4, np.clip(s, 0.5, 4.0))
        last = sim.conservation()
        results[adapt] = (np.median(end[inner]) / np.median(start[inner]), first, last, s)
    fixed_ratio, adapt_ratio = results[False][0], results[True][0]
    # measured: fixed 0.26, adaptive 1.0
    assert fixed_ratio < 0.5
    assert 0.8 < adapt_ratio < 1.25
    for adapt in (False, True):
        _, first, last, s = results[adapt]
        scale = first["energy"]
        assert np.max(np.abs(np.array(last["momentum"]) - np.array(first["momentum"]))) < 1e-12 * scale
    energy = {a: abs(results[a][2]["energy"] / results[a][1]["energy"] - 1) for a in (False, True)}
    # measured: fixed 1.5e-4, adaptive 1.4e-3 (the grad-h terms are not in the equations)
    assert energy[False] < 5e-4 and energy[True] < 3e-3, energy
    assert np.max(results[True][3]) > 1.5  # the outer particles' h grew


def gubser_errors(tmp_path: Path, viscous: bool, adapt: bool, **bounds: float) -> dict[str, float]:
    import test_physics_gubser as ideal_gubser
    import test_physics_viscous as visc_gubser

    if viscous:
        cfg = visc_gubser.gubser_config(0.1, 0.2)
        run = run_config(adaptive(cfg, **bounds) if adapt else cfg, tmp_path / f"v{adapt}{bounds}.h5")
        return visc_gubser.gubser_errors(run, 2.0)
    cfg = ideal_gubser.config(0.1, 0.2)
    run = run_config(adaptive(cfg, **bounds) if adapt else cfg, tmp_path / f"i{adapt}{bounds}.h5")
    return {"T": ideal_gubser.temperature_error(run, 2.0)}


@pytest.mark.slow
@pytest.mark.parametrize("viscous", [False, True], ids=["ideal", "viscous"])
def test_gubser_errors_with_adaptive_h(tmp_path: Path, viscous: bool) -> None:
    """Gubser flow (coarse: spacing 0.1, h 0.2) at tau = 2 fm/c: L2 errors on the symmetry lines.
    The flow expands, so h_a grows with the particles' volume (constant neighbour number) and the
    smoothing error grows with it: measured fixed -> adaptive, ideal T 0.47 % -> 0.93 %; viscous
    T 0.49 % -> 0.93 %, u^x 0.70 % -> 0.97 %, pi^xx 6.6 % -> 8.9 %, pi^etaeta 2.5 % -> 3.7 %. Bound:
    adaptive within 2.2x the fixed-h error (smooth flow gains nothing from adaptive h)."""
    fixed, adapt = (gubser_errors(tmp_path, viscous, a) for a in (False, True))
    for key in fixed:
        assert adapt[key] < 2.2 * fixed[key], (key, fixed, adapt)
        assert adapt[key] > fixed[key], (key, fixed, adapt)  # the longer kernel smooths more


@pytest.mark.slow
def test_growth_start_keeps_the_smooth_flow_errors(tmp_path: Path) -> None:
    """sph.adaptive_h.growth_start 2: h grows only once a particle's volume has doubled, so the
    Gubser flow to tau = 2 (coarse: spacing 0.1, h 0.2) keeps its fixed-h accuracy. Measured,
    fixed -> growth_start 2 (-> growth_start 1): ideal, with the grad-h term of the pressure force
    (grad_h_pass), T 0.469 % -> 0.513 % (0.494 % without the term; growth_start 1 without it
    0.935 %); viscous, with the grad-h term of the stress divergence, T 0.494 % -> 0.540 % (0.520 % without
    the term; growth_start 1 without it 0.934 %), u^x 0.698 % -> 0.700 % (0.974 %), pi^xx
    6.59 % -> 6.74 % (8.86 %), pi^etaeta 2.55 % -> 2.03 % (3.67 %)."""
    for viscous in (False, True):
        fixed = gubser_errors(tmp_path, viscous, False)
        late = gubser_errors(tmp_path, viscous, True, growth_start=2.0)
        for key in fixed:
            assert late[key] < 1.1 * fixed[key], (key, fixed, late)
        assert late["T"] == pytest.approx(1.092 * fixed["T"], rel=0.02)


@pytest.mark.parametrize("viscous", [False, True], ids=["ideal", "viscous"])
def test_adaptive_h_conserves_energy_semi_discretely(tmp_path: Path, viscous: bool) -> None:
    """The grad-h term of the pressure force and of the stress divergence (grad_h_pass,
    docs/physics.md §5.1) makes the semi-discrete equations conserve energy with adaptive h: at a
    fixed rk4 step the drift is the time integration's alone, falling with dt. The expanding 2D
    blob (growth_start 1: h follows from the start) to tau = 2: ideal, measured 5.98e-9 at dt
    0.01, 1.49e-9 at 0.005 (without the term 6.12e-4 at both: the work of the changing kernel);
    viscous (eta/s = 0.2, with the Knudsen cut of §4.7 at its default) 5.99e-9 and 1.49e-9 (without the
    term 1.3e-4); momentum 1e-16."""
    drifts = []
    for dt in (0.01, 0.005):
        cfg = blob(True)
        if viscous:
            cfg["hydro"] = {"shear": {"model": "constant", "eta_over_s": 0.2}}
        cfg["time"].update(dt=dt, integrator="rk4", tau_end=2.0)
        cfg["output"]["times"] = [2.0]
        run = run_config(cfg, tmp_path / f"blob_{dt}.h5")
        assert run.momentum_drift() < 1e-14
        drifts.append(abs(run.energy_drift()))
    assert drifts[0] < 2e-8 and drifts[1] < 0.5 * drifts[0], drifts


def test_growth_start_holds_h_until_the_volume_has_grown() -> None:
    """The factor used is 1 while the volume-following one r (r^D = V/V0) stays below
    growth_start^(1/D), r/growth_start^(1/D) beyond: an expanding blob run with growth_start 2 and
    with growth_start 1 evolve the same r until the first particle passes the threshold."""
    cfg = blob(True)
    cfg["sph"]["adaptive_h"]["growth_start"] = 2.0
    sim = engine(cfg)
    sim.advance(0.3, 10**6)
    r = field(sim, "smoothing_factor")
    assert r.max() > 1.0 and r.max() < 2.0 ** 0.5  # expanded, not yet past the threshold
    assert sim.view_names().count("smoothing_factor") == 1
    fixed = engine(blob(False))
    fixed.advance(0.3, 10**6)
    np.testing.assert_array_equal(field(sim, "energy_density"), field(fixed, "energy_density"))
    sim.advance(3.0, 10**6)
    r = field(sim, "smoothing_factor")
    assert r.max() > 2.0 ** 0.5  # now the fast edge has doubled its volume and grows its h


def surface_numbers(run: HydroRun) -> dict[str, float]:
    with h5py.File(run.result.output, "r") as f:
        T = f["freezeout/temperature"][()]
    c = run.conservation
    total = c["energy"] + c["longitudinal_work"]
    return {
        "elements": T.size, "isolated": run.result.isolated / T.size, "hottest": float(T.max()),
        "energy": float(total[-1] / total[0] - 1), "steps": run.result.steps,
    }


def central_event(tmp_path: Path) -> tuple[Path, float, float]:
    """A central (b = 3 fm) Pb+Pb event of the built-in TRENTo-model generator, normalisation 60,
    grid step 0.5 fm on |x|, |y| < 8 fm (798 particles), in TRENTo's HDF5 layout."""
    from relsph.ic.glauber import GlauberParameters, event_seed, generate_event, write_events

    params = GlauberParameters(grid_max=8.0, grid_step=0.5, normalisation=60.0)
    event = write_events(tmp_path / "central.h5", [generate_event(params, event_seed(3, 0), b=3.0)], params, {})
    return event, 0.5, 8.0


@pytest.mark.slow
def test_lumpy_event_freezes_out_resolved(tmp_path: Path) -> None:
    """A lumpy TRENTo-format (2+1)D Milne event (central_event), ideal, run to full freeze-out at
    T = 0.15 GeV with fixed and adaptive h (freezeout.isolation live in both). Measured: fixed 519
    elements, 5.0 % isolated, hottest 0.1695 GeV, energy + work +1.3e-3, 59 steps; adaptive (with the
    grad-h term) 3.5 % isolated, hottest 0.1583 GeV, +1.4e-3, 57 steps (before the term 0.1684 GeV,
    +2.0e-3); momentum 1.3e-5 and 1.5e-5 of E."""
    event, step, extent = central_event(tmp_path)
    numbers = {}
    for adapt in (False, True):
        cfg = trento_run(event, 30.0)
        cfg["initial_conditions"].update(grid_spacing=step, grid_max=extent)
        cfg["freezeout"] = {"temperature": 0.15, "stop_when_frozen": True, "isolation": "live"}
        cfg["output"]["times"] = [1.0]
        run = run_config(adaptive(cfg) if adapt else fixed_h(cfg), tmp_path / f"event_{adapt}.h5")
        assert run.result.status == "ok" and run.result.frozen_out and run.result.particles == 798
        assert run.momentum_drift() < 5e-5
        numbers[adapt] = surface_numbers(run)
    fixed, adapt = numbers[False], numbers[True]
    assert fixed["elements"] == adapt["elements"] == 519
    assert fixed["isolated"] == pytest.approx(0.050, abs=0.005)
    assert adapt["isolated"] < 0.8 * fixed["isolated"]
    assert adapt["hottest"] < fixed["hottest"]
    assert abs(fixed["energy"]) < 2e-3 and abs(adapt["energy"]) < 3e-3


@pytest.mark.slow
def test_isolation_all_lets_hot_particles_cross(tmp_path: Path) -> None:
    """freezeout.isolation all: a particle above the threshold freezes out isolated only when every
    other particle in its kernel, frozen ones included (they are still evolved), weighs less than
    itself; with live only the unfrozen ones count. The central event with adaptive h
    (growth_start 2), ideal, to full freeze-out. Measured: live 5.6 % isolated, hottest 0.1654 GeV;
    all 0 isolated, hottest 0.1500 GeV (every element a crossing of the threshold); energy + work
    +2.6e-3 and +2.7e-3 (ideal, no grad-h terms)."""
    event, step, extent = central_event(tmp_path)
    numbers = {}
    for isolation in ("live", "all"):
        cfg = trento_run(event, 30.0)
        cfg["initial_conditions"].update(grid_spacing=step, grid_max=extent)
        cfg["freezeout"] = {"temperature": 0.15, "stop_when_frozen": True, "isolation": isolation}
        cfg["output"]["times"] = [1.0]
        run = run_config(adaptive(cfg, growth_start=2.0), tmp_path / f"event_{isolation}.h5")
        assert run.result.status == "ok" and run.result.frozen_out
        numbers[isolation] = surface_numbers(run)
    live, every = numbers["live"], numbers["all"]
    assert live["isolated"] > 0.005
    assert every["isolated"] == 0.0
    assert every["hottest"] < 1.001 * 0.15 < live["hottest"]
    assert abs(every["energy"]) < 3e-3


def test_defaults_of_a_trento_event_are_adaptive_h_and_isolation_all(tmp_path: Path) -> None:
    """sph.adaptive_h.enabled auto and freezeout.isolation auto: a TRENTo-format (Milne, from a
    file) event runs with adaptive h (growth_start 2) and isolation all, bit for bit as with both
    set; the built-in Gubser state keeps the fixed h and live."""
    from relsph import _core
    from relsph.config import config_from_dict
    from relsph.schema import make_settings

    event = trento_event(tmp_path)
    cfg = trento_run(event, 1.2)
    cfg["freezeout"] = {"temperature": 0.15}
    s = make_settings(config_from_dict(cfg), _core)
    assert s.sph.adaptive_h.enabled and s.sph.adaptive_h.growth_start == 2.0 and s.freezeout.isolation == "all"
    gubser = make_settings(config_from_dict({"initial_conditions": {"type": "gubser"}, "freezeout": {"temperature": 0.15}}), _core)
    assert not gubser.sph.adaptive_h.enabled and gubser.freezeout.isolation == "live"
    explicit = copy.deepcopy(cfg)
    explicit["sph"] = {"adaptive_h": {"enabled": True}}
    explicit["freezeout"]["isolation"] = "all"
    default_run, explicit_run = run_config(cfg, tmp_path / "d.h5"), run_config(explicit, tmp_path / "e.h5")
    same_bits(default_run, explicit_run)
    fixed = run_config(fixed_h(cfg), tmp_path / "f.h5")
    assert not np.array_equal(fixed.snapshots[-1][1]["energy_density"], default_run.snapshots[-1][1]["energy_density"])


def test_isolation_is_validated() -> None:
    from relsph import _core
    from relsph.config import ConfigError, config_from_dict

    cfg = blob(False)
    cfg["freezeout"] = {"temperature": 0.15, "isolation": "some"}
    with pytest.raises(ConfigError, match="freezeout.isolation"):
        config_from_dict(cfg)
    s = engine_settings(dimension=2, coordinates="cartesian", freezeout={"isolation": "some"})
    with pytest.raises(_core.EngineError, match=r"^relsph: engine: freezeout.isolation must be live or all, got 'some'$"):
        _core.Simulation(s)


def test_adaptive_runs_are_thread_independent(tmp_path: Path) -> None:
    """1 and 2 threads give the same bits with adaptive h (the variable-support list and pair
    passes keep the chunked, thread-count-free sums)."""
    event = trento_event(tmp_path)
    runs = []
    for threads in (1, 2):
        cfg = adaptive(trento_run(event, 1.2))
        cfg["threads"] = threads
        runs.append(run_config(cfg, tmp_path / f"t{threads}.h5"))
    same_bits(*runs)


def test_checkpoint_keeps_the_smoothing_factors() -> None:
    """state_bytes/load_state_bytes carry s_a: a run resumed from a checkpoint continues bit for
    bit; a checkpoint of an adaptive run does not load into a fixed-h one."""
    from relsph import _core

    cfg = blob(True)
    cfg["initial_conditions"]["spacing"] = 0.3
    a, b = engine(cfg), engine(cfg, initialise=False)
    a.advance(0.5)
    saved = a.state_bytes()
    b.load_state_bytes(saved)
    a.advance(1.0)
    b.advance(1.0)
    assert np.array_equal(field(a, "smoothing_factor"), field(b, "smoothing_factor"))
    assert np.array_equal(field(a, "position"), field(b, "position"))
    assert np.max(field(a, "smoothing_factor")) > 1.05
    fixed = engine(blob(False) | {"initial_conditions": cfg["initial_conditions"]}, initialise=False)
    with pytest.raises(_core.EngineError, match="adaptive_h"):
        fixed.load_state_bytes(saved)


def test_bounds_are_checked() -> None:
    from relsph.config import ConfigError, config_from_dict

    with pytest.raises(ConfigError, match="h_min"):
        config_from_dict(adaptive(blob(False), h_min=1.5))
    with pytest.raises(ConfigError, match="h_max"):
        config_from_dict(adaptive(blob(False), h_max=0.5))
    with pytest.raises(ConfigError, match="sph.adaptive_h.growth_start"):
        config_from_dict(adaptive(blob(False), growth_start=0.5))
    from relsph import _core

    s = engine_settings(dimension=2, coordinates="cartesian", sph={"adaptive_h": {"enabled": True, "growth_start": 0.9}})
    with pytest.raises(_core.EngineError, match=r"^relsph: engine: sph.adaptive_h.growth_start must be finite and >= 1, got 0.9"):
        _core.Simulation(s)
