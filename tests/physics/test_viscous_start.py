"""The default viscous start on lumpy states: the Navier-Stokes start bounded where the gradients are
not resolved (hydro.navier_stokes_bound, docs/physics.md §4.6), and the deformation limit that sees
the acceleration of a fluid starting at rest. Each state is run from the default start
(hydro.initial auto -> navier_stokes, bound 0.5) with conservation checked, and from the unbounded
start (bound 0), which fails. Measured on one thread."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hydro_run import engine_at_start, run_config
from relsph.run import RunError
from scenes import grid_run, trento_event, trento_run, white_noise

V = {"shear": {"model": "constant", "eta_over_s": 0.2}}  # hydro.initial: auto -> navier_stokes


def principal_deficit(snap: dict[str, np.ndarray]) -> np.ndarray:
    """(|Pi| + sqrt(2/3) sqrt(pi:pi))/P of a snapshot (shear only here: Pi = 0)."""
    return np.sqrt(2.0 / 3.0) * snap["inverse_reynolds_shear"]


def start_of(cfg: dict[str, Any]) -> dict[str, np.ndarray]:
    """The initial snapshot of the engine for cfg (no step taken)."""
    return engine_at_start(cfg)[0].snapshot()


def test_bounded_start_is_the_first_order_one_scaled_down(tmp_path: Path) -> None:
    """TRENTo-like event (b = 10 fm, 521 particles): the bounded start is the first-order one times
    f = min(1, 0.5 / r), r = (|Pi| + sqrt(2/3) sqrt(pi:pi))/P of the first-order values, particle by
    particle, the direction of pi unchanged. At tau0 = 0.6 fm/c and eta/s = 0.2 even the core
    (T = 0.31 GeV) has r = 1.11 (Bjorken alone: pi^etaeta/P = (16/3) (eta/s)/(T tau0) = 1.07/(T tau0)):
    every particle is at the bound here, measured r = 1.11 ... 20.9 (median 2.5)."""
    event = trento_event(tmp_path)
    free = start_of(trento_run(event, 1.0, {**V, "navier_stokes_bound": 0.0}))
    bounded = start_of(trento_run(event, 1.0, dict(V)))
    r = principal_deficit(free)
    assert np.min(r) == pytest.approx(1.11, abs=0.01) and np.max(r) == pytest.approx(20.9, rel=0.01)
    f = np.minimum(1.0, 0.5 / r)
    np.testing.assert_allclose(bounded["shear_stress"], free["shear_stress"] * f[:, None], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(principal_deficit(bounded), 0.5, rtol=1e-9)
    # a bound of 1 leaves r <= 1 alone and halves nothing else
    loose = start_of(trento_run(event, 1.0, {**V, "navier_stokes_bound": 1.0}))
    np.testing.assert_allclose(principal_deficit(loose), np.minimum(r, 1.0), rtol=1e-9)


def test_trento_lumpy_events_run_from_the_default_start(tmp_path: Path, run_hydro: Any) -> None:
    """TRENTo-model Pb+Pb events of the built-in generator (relsph.ic.glauber), tau 0.6 -> 1 fm/c.
    b = 10 fm (521 particles): measured 16 steps (117 particles made ideal by the Knudsen cut, docs/physics.md
    §4.7; 178 steps before it), energy 1.3e-4, momentum 2.2e-6, entropy +6.95 % (+7.1 % before);
    unbounded (navier_stokes_bound 0): "non-positive entropy of particle 5 after step 1". b = 0 on
    |x|, |y| < 8 fm: 15 steps, energy 9.6e-5, entropy +7.2 % (216 steps, +7.3 % before)."""
    event = trento_event(tmp_path)
    run = run_hydro(trento_run(event, 1.0, dict(V)), "trento")
    assert run.result.status == "ok" and run.result.viscous_initialisation == "navier_stokes"
    assert run.result.steps == pytest.approx(16, abs=3) and run.result.knudsen_cuts == pytest.approx(117, abs=12)
    assert run.energy_drift() < 2e-4 and run.momentum_drift() < 1e-5
    s = run.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx(0.071, abs=0.01)
    with pytest.raises(RunError, match=r"non-positive entropy of particle 5 at tau = [0-9.]+ fm/c after step 1 "):
        run_config(trento_run(event, 1.0, {**V, "navier_stokes_bound": 0.0}), tmp_path / "unbounded.h5")

    from relsph.ic.glauber import GlauberParameters, event_seed, generate_event, write_events

    params = GlauberParameters(grid_max=8.0, grid_step=0.4, normalisation=20.0)
    path = write_events(tmp_path / "event_b0.h5", [generate_event(params, event_seed(2, 0), b=0.0)], params, {})
    cfg = trento_run(path, 1.0, dict(V))
    cfg["initial_conditions"]["grid_max"] = 8.0
    central = run_hydro(cfg, "central")
    assert central.result.status == "ok"
    assert central.energy_drift() < 2e-4 and central.momentum_drift() < 1e-5
    s = central.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx(0.073, abs=0.01)


def test_white_noise_runs_from_the_default_start(tmp_path: Path, run_hydro: Any) -> None:
    """(2+1)D Milne white noise (e = 5 U GeV/fm^3, 441 particles), tau 1 -> 1.5 fm/c, with the
    defaults of a state read from a file (adaptive h, the Knudsen cut of docs/physics.md §4.7: 11
    particles ideal). Measured: 24 steps, energy 6.1e-5, momentum 4.3e-6, entropy +5.0 % (to tau = 3:
    76 steps, energy 1.2e-4, entropy +15.3 %; before the cut and the viscous grad-h term 453 steps,
    3.7e-4, and to tau = 3 32032 steps, 2.3e-3); with a fixed h 24 steps, energy 7.1e-5 (before the
    cut 424 steps, 2.8e-5). Unbounded with a fixed h it runs with the cut (23 steps, 1.0e-4); without
    it (max_knudsen null): "non-positive entropy of particle 61 at tau = 1.238 fm/c after step 138"."""
    noise = white_noise(tmp_path, 1, 1.0)
    run = run_hydro(grid_run(noise, 1.5, dict(V)), "noise")
    assert run.result.status == "ok"
    assert run.energy_drift() < 5e-4 and run.momentum_drift() < 2e-5
    s = run.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx(0.052, abs=0.01)
    fixed = run_hydro(grid_run(noise, 1.5, dict(V), sph={"adaptive_h": {"enabled": False}}), "noise_fixed")
    assert fixed.energy_drift() < 2e-4
    with pytest.raises(RunError, match=r"non-positive entropy of particle 61 at tau = 1\.238\d* fm/c after step 138 "):
        run_config(grid_run(noise, 1.5, {**V, "navier_stokes_bound": 0.0, "max_knudsen": None}, sph={"adaptive_h": {"enabled": False}}),
                   tmp_path / "unbounded.h5")


def test_milne_3d_white_noise_runs_from_the_default_start(tmp_path: Path, run_hydro: Any) -> None:
    """(3+1)D Milne white noise (e = 5 U, 11^3 = 1331 particles, 0.4 fm and 0.2 in eta), tau 1 -> 1.1.
    Measured: 3 steps (12 particles ideal by the Knudsen cut; 105 before it), energy 1.7e-5, momentum
    2.9e-7, entropy +1.24 %. Unbounded: "non-positive entropy of particle 616 at tau = 1.034 fm/c
    after step 1"; without the cut (max_knudsen null) particle 1304 at tau = 1.025."""
    noise = white_noise(tmp_path, 3, 1.0, dimension=3, n=11)
    run = run_hydro(grid_run(noise, 1.1, dict(V), dimension=3), "m3")
    assert run.result.status == "ok" and run.result.particles == 1331
    assert run.energy_drift() < 5e-5 and run.momentum_drift() < 5e-6
    s = run.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx(0.0125, abs=0.003)
    with pytest.raises(RunError, match=r"non-positive entropy of particle 1304 at tau = 1\.025\d* fm/c after step 1 "):
        run_config(grid_run(noise, 1.1, {**V, "navier_stokes_bound": 0.0, "max_knudsen": None}, dimension=3),
                   tmp_path / "unbounded.h5")


@pytest.mark.parametrize(
    "dimension, power, ideal, message",
    [
        (2, 4.0, 161, r"adaptive time step collapsed to [0-9.e+-]+ fm/c at tau = 1\.00001 fm/c, set by the deformation limit"),
        (3, 2.0, 153, r"non-positive entropy of particle 838 at tau = 1\.00106 fm/c after step 1 "),
    ],
)
def test_near_vacuum_noise_runs_viscous_with_the_knudsen_cut(
    tmp_path: Path, run_hydro: Any, dimension: int, power: float, ideal: int, message: str
) -> None:
    """Noise with near-vacuum cells (e = 5 U^4 in (2+1)D: a quarter below 5e-3 of the peak; 5 U^2 in
    (3+1)D), tau 1 -> 1.3, from the default start: a light particle between heavy ones is
    accelerated by their pressure at ~1e8/fm, its Knudsen number reaches ~1e7, and the particles
    beyond hydro.max_knudsen = 30 are evolved as ideal fluid (docs/physics.md §4.7). Measured
    (adaptive h): (2+1)D 15 steps, 161 of 441 particles ideal at the end (166 cuts), energy + work
    3.1e-5, momentum 4.6e-5, entropy +3.0 %; (3+1)D 14 steps, 153 of 1331 ideal, 4.6e-5, 1.0e-5. (The
    ideal runs of the same states: 4.0e-4 and 6.0e-4 in 3-4 steps.) Without the cut (max_knudsen
    null) they fail as before: the step collapses, or the entropy turns negative in the first step."""
    n = 21 if dimension == 2 else 11
    noise = white_noise(tmp_path, 1 if dimension == 2 else 3, power, dimension=dimension, n=n)
    run = run_hydro(grid_run(noise, 1.3, dict(V), dimension=dimension), "noise")
    assert run.result.status == "ok"
    flags = run.snapshots[-1][1]["knudsen_ideal"]
    assert int(flags.sum()) == pytest.approx(ideal, abs=ideal // 10) and run.result.knudsen_cuts >= int(flags.sum())
    assert run.energy_drift() < 2e-4 and run.momentum_drift() < 2e-4
    ideal_particles = flags == 1
    assert np.all(run.snapshots[-1][1]["shear_stress"][ideal_particles] == 0.0)
    with pytest.raises(RunError) as err:
        run_config(grid_run(noise, 1.3, {**V, "max_knudsen": None}, dimension=dimension), tmp_path / "no_cut.h5")
    assert re.search(message, str(err.value)), str(err.value)


@pytest.mark.parametrize("n, eos, steps", [(41, "conformal", 31), (21, "lattice", 30)])
def test_vacuum_cells_between_fluid(tmp_path: Path, run_hydro: Any, n: int, eos: str, steps: int) -> None:
    """White noise e = 5 U^4 with no energy cutoff (cells down to ~1e-11 GeV/fm^3 next to cells of
    GeV/fm^3), tau 1 -> 1.5, default start. A near-vacuum particle is pushed by its neighbours'
    pressure to gamma ~ 1e15 in one step and ~1e19 later (as in the ideal runs): the momentum
    system of viscous.hpp stays solvable there (its trial acceleration scales with gamma; before,
    at 41 x 41 cells: "non-finite position of particle 1636 at tau = 1.04082 fm/c after step 2"),
    and with the lattice EoS a particle whose entropy density falls by orders of magnitude below
    the table's 10 MeV edge leaves its rung at a positive energy (before, at 21 x 21: "EoS
    inversion failed for particle 20 ... invalid on rung conformal_diagonal"). Measured: conformal
    31 steps, energy + work 3.1e-4, momentum 8.4e-5, 612 of 1681 particles ideal; lattice 30
    steps, 8.2e-5, 1.6e-4, 116 of 441 ideal."""
    noise = white_noise(tmp_path, 3, 4.0, n=n)
    assert np.load(noise)["energy_density"].min() < 1e-10
    run = run_hydro(grid_run(noise, 1.5, dict(V), eos={"type": eos}), "vacuum")
    assert run.result.status == "ok" and run.result.particles == n * n
    assert run.result.steps == pytest.approx(steps, abs=3)
    assert run.energy_drift() < 5e-4 and run.momentum_drift() < 3e-4
    last = run.snapshots[-1][1]
    assert np.all(np.isfinite(last["u"])) and np.abs(last["u"]).max() > 1e10  # the vacuum particles' gamma
    assert np.all(last["entropy_density"] > 0)


@pytest.mark.parametrize("eos, bound", [("conformal", 1e-14), ("lattice", 1e-12)])
def test_knudsen_cut_keeps_energy_and_momentum(tmp_path: Path, eos: str, bound: float) -> None:
    """The cut at fixed T^{tau mu} (docs/physics.md §4.7): white noise (e = 5 U, 441 particles) with
    random velocities |u^i| <= 0.25 and the Navier-Stokes start (sqrt(pi:pi)/P up to 0.61), every
    particle cut (max_knudsen 1e-3), one step of 1e-6 fm/c: pi = 0 after it, u changed by up to
    3.4e-2 (2.1e-2 lattice; the step alone changes it by 2.4e-5), and energy + work and momentum
    kept as by the step without the cut (measured dE/E 1.3e-15 conformal, 2.2e-13 lattice: its
    inversion tolerance; without the cut 1.3e-15 and -1.2e-13)."""
    cfg = grid_run(white_noise(tmp_path, 1, 1.0), 1.3, {**V, "max_knudsen": 1e-3}, time={"tau_end": 1.3, "dt": 1e-6},
                   eos={"type": eos}, sph={"adaptive_h": {"enabled": False}})
    sim, state = engine_at_start(cfg, u=lambda st: 0.5 * (np.random.default_rng(3).random(st.u.shape) - 0.5))
    before, start = sim.conservation(), sim.snapshot()
    sim.advance(1.0 + 1e-6, 1)
    after, end = sim.conservation(), sim.snapshot()
    assert sim.knudsen_cuts == 441 and np.all(end["knudsen_ideal"] == 1)
    assert start["inverse_reynolds_shear"].max() == pytest.approx(0.612, abs=1e-3)
    assert np.all(end["shear_stress"] == 0.0)
    assert np.abs(end["u"] - start["u"]).max() > 1e-2
    energy = [t["energy"] + t["longitudinal_work"] for t in (before, after)]
    assert abs(energy[1] / energy[0] - 1) < bound
    assert np.linalg.norm(np.asarray(after["momentum"]) - np.asarray(before["momentum"])) / energy[0] < 1e-14


@pytest.mark.parametrize("eta_over_s", [1.0, 5.0])
def test_bjorken_at_large_eta_over_s(tmp_path: Path, run_hydro: Any, eta_over_s: float) -> None:
    """(1+1)D Bjorken flow (T0 = 0.5 GeV, tau0 = 0.6 fm/c) at eta/s = 1 and 5 from the default
    start, to tau = 3: first-order pi^etaeta/P would be 3.5 and 17.5 (a negative longitudinal
    pressure); bounded to 0.5. Measured: energy + work 1.1e-4 / 1.5e-4, entropy +36 % / +40 % (at
    eta/s = 5 the Knudsen number is 13: the 4 edge particles beyond hydro.max_knudsen = 30 become
    ideal; +42 % before the cut). Unbounded, without the cut: non-positive entropy after 39 and 18
    steps (with it, eta/s = 1 runs with energy 2.3e-2 and entropy +76 %: not a sensible start)."""
    cfg = {
        "dimension": 1, "coordinates": "milne", "threads": 1,
        "initial_conditions": {"type": "bjorken", "tau0": 0.6, "T0": 0.5, "eta_max": 4.0, "spacing_eta": 0.05},
        "time": {"tau_end": 3.0}, "output": {"times": [3.0], "progress": "off"},
        "hydro": {"shear": {"model": "constant", "eta_over_s": eta_over_s}},
    }  # fmt: skip
    run = run_hydro(cfg, f"bjorken_{eta_over_s:g}")
    assert run.result.status == "ok"
    assert run.energy_drift() < 1e-3
    centre = np.abs(run.snapshots[0][1]["position"][:, 0]) < 1.0
    np.testing.assert_allclose(principal_deficit(run.snapshots[0][1])[centre], 0.5, rtol=1e-6)
    s = run.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx({1.0: 0.361, 5.0: 0.401}[eta_over_s], abs=0.02)
    with pytest.raises(RunError, match=r"non-positive entropy"):
        run_config({**cfg, "hydro": {**cfg["hydro"], "navier_stokes_bound": 0.0, "max_knudsen": None}},
                   tmp_path / "unbounded.h5")
