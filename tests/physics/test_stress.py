"""Stress suite: extreme but valid inputs at tiny resolution. Each case ends either in a finished
run whose conservation is checked (energy + longitudinal work, momentum; `HydroRun` of
tests/hydro_run.py) or in one clear engine error (`relsph: engine: ...`, naming the particle and
the time). Where the engine today gives a wrong or failing answer, the test asserts precisely
what happens now and says in a comment what a fixed engine should give.

Every number quoted as "measured" was measured on one thread (OMP_NUM_THREADS=1)."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from scipy.optimize import brentq

from hydro_run import HydroRun, run_config
from scenes import VISCOUS, energy_change, grid_run, lattice_bjorken, trento_event, trento_run, white_noise
from relsph.run import RunError, step_energy_balance

ENGINE_ERROR = r"^relsph: engine: "


def one_line(exc: BaseException) -> str:
    text = str(exc)
    assert "\n" not in text and text.startswith("relsph: engine: "), text
    return text


# ------------------------------------------------------------------------------ shock tubes

CS = 1.0 / math.sqrt(3.0)  # conformal EoS, P = e/3


def riemann_plateau(e_left: float, e_right: float) -> tuple[float, float, float, float]:
    """Exact Riemann problem of a conformal fluid (P = e/3) at rest on both sides, e_left > e_right:
    a rarefaction into the left state, a shock into the right one. Returns (e*, v*, tail speed
    of the rarefaction, shock speed). Rarefaction: the Riemann invariant atanh v + (c_s/(1+c_s^2))
    ln e is constant (c_s/(1+c_s^2) = sqrt(3)/4); shock: Taub's jump condition for the relative
    velocity, v^2 = (P*-P_R)(e*-e_R)/((e_R+P*)(e*+P_R)) (Landau & Lifshitz, Fluid Mechanics,
    §135); the shock speed from the lab-frame jump of T^{0x} over T^{00}. The pressure, hence e,
    is continuous across the contact, so one e* holds from the rarefaction tail to the shock."""

    def shock_v(es: float) -> float:
        return math.sqrt((es - e_right) ** 2 / 3.0 / ((e_right + es / 3.0) * (es + e_right / 3.0)))

    def mismatch(log_es: float) -> float:
        return math.atanh(shock_v(math.exp(log_es))) - math.sqrt(3.0) / 4.0 * (math.log(e_left) - log_es)

    es = math.exp(brentq(mismatch, math.log(e_right) + 1e-12, math.log(e_left), xtol=1e-14))
    v = math.tanh(math.sqrt(3.0) / 4.0 * math.log(e_left / es))
    g2, p = 1.0 / (1.0 - v * v), es / 3.0
    shock_speed = (es + p) * g2 * v / ((es + p) * g2 - p - e_right)
    return es, v, (v - CS) / (1.0 - v * CS), shock_speed


def test_riemann_plateau_reference() -> None:
    """The reference solver on its own: a weak tube is acoustic (v* ~ ln(eL/eR) sqrt(3)/8, e* ~
    the geometric mean); the shock is supersonic and subluminal."""
    es, v, tail, vs = riemann_plateau(1.0, 0.99)
    assert es == pytest.approx(math.sqrt(0.99), rel=1e-6)
    assert v == pytest.approx(math.sqrt(3) / 8 * math.log(1 / 0.99), rel=1e-3)
    assert tail == pytest.approx(-CS, abs=1e-2) and vs == pytest.approx(CS, abs=1e-2)
    for ratio in (10.0, 1e3, 1e6):
        es, v, tail, vs = riemann_plateau(1.0, 1.0 / ratio)
        assert 1.0 / ratio < es < 1.0 and CS < vs < 1.0 and tail < v < vs


T_TUBE = 0.8


def shock_tube(tmp_path: Path, ratio: float) -> HydroRun:
    """(1+1)D Cartesian, conformal EoS, e = 1 GeV/fm^3 on x < 0 and 1/ratio on x > 0, at rest, 301
    particles of 0.01 fm on |x| <= 1.5 fm (free ends), h = 0.02 fm, adaptive step, to t = 0.8."""
    x = np.linspace(-1.5, 1.5, 301)
    grid = tmp_path / f"tube_{ratio:g}.npz"
    np.savez(grid, x=x, energy_density=np.where(x < 0.0, 1.0, 1.0 / ratio))
    cfg = {
        "dimension": 1,
        "coordinates": "cartesian",
        "threads": 1,
        "initial_conditions": {"type": "file", "path": str(grid), "tau0": 0.0, "energy_cutoff": 0.0},
        "time": {"tau_end": T_TUBE},
        "output": {"times": [T_TUBE], "progress": "off"},
    }
    return run_config(cfg, tmp_path / f"tube_{ratio:g}.h5")


def plateau(run: HydroRun, ratio: float) -> tuple[float, float, int]:
    """(median e, median v, particles) of the SPH solution inside the exact plateau, 3 h away
    from its ends."""
    es, v, tail, vs = riemann_plateau(1.0, 1.0 / ratio)
    data = run.snapshots[-1][1]
    x, u = data["position"][:, 0], data["u"][:, 0]
    inside = (x > tail * T_TUBE + 0.06) & (x < vs * T_TUBE - 0.06)
    if not inside.any():
        return math.nan, math.nan, 0
    speed = u[inside] / np.sqrt(1.0 + u[inside] ** 2)
    return float(np.median(data["energy_density"][inside])), float(np.median(speed)), int(inside.sum())


def test_shock_tube_10(tmp_path: Path) -> None:
    """e_L/e_R = 10: conserved and accurate. Measured: energy 9.8e-5, momentum 1.4e-5 (of E);
    plateau e 0.31238 vs exact 0.31398 (-0.5 %), v 0.4554 vs 0.4634 (-1.7 %), 64 particles."""
    run = shock_tube(tmp_path, 10.0)
    assert run.result.status == "ok"
    assert run.energy_drift() < 3e-4 and run.momentum_drift() < 1e-4
    es, v, _, _ = riemann_plateau(1.0, 0.1)
    e_sph, v_sph, n = plateau(run, 10.0)
    assert n > 40
    assert abs(e_sph / es - 1) < 0.015 and abs(v_sph / v - 1) < 0.03


@pytest.mark.parametrize(
    "ratio, energy, momentum, e_plateau, v_plateau",
    # measured: energy drift, momentum drift, SPH median e and v in the exact plateau
    [(1e3, 1.57e-4, 4.78e-4, 1.18e-3, 0.9728), (1e6, 2.38e-4, 8.72e-4, None, None)],
)
def test_strong_shock_tubes_conserve_but_are_wrong(
    tmp_path: Path, ratio: float, energy: float, momentum: float, e_plateau: Any, v_plateau: Any
) -> None:
    """e_L/e_R = 1e3 and 1e6: the run ends "ok" and conserves energy and momentum to < 1e-3, but the
    solution is wrong. Ideal SPH has no shock capturing (no artificial viscosity), so the fast
    rarefied left fluid streams through the dense compressed right fluid instead of piling up
    behind a shock: particles change order. For 1e3 the exact plateau has e* = 0.02845, v* = 0.9123;
    the SPH particles there have e = 1.2e-3 (24 times too small) and v = 0.973. For 1e6 the
    exact plateau (e* = 7.1e-4, from 0.9861 t to 0.9981 t) is thinner than a kernel and holds no
    particle at this resolution.

    A fixed engine (shock capturing) keeps the particles in order and puts e within a few % of e*
    in the plateau; then this test fails and must become an accuracy test like the 10:1 tube."""
    run = shock_tube(tmp_path, ratio)
    assert run.result.status == "ok"
    assert run.energy_drift() == pytest.approx(energy, rel=0.3)
    assert run.momentum_drift() == pytest.approx(momentum, rel=0.3)
    x = run.snapshots[-1][1]["position"][:, 0]
    started_right = np.linspace(-1.5, 1.5, 301) > 0.0
    # particles that started on the left are now ahead of (to the right of) particles that
    # started on the right: interpenetration
    assert x[~started_right].max() > x[started_right].min() + 0.05
    e_sph, v_sph, n = plateau(run, ratio)
    if e_plateau is None:
        assert n == 0
    else:
        es, v, _, _ = riemann_plateau(1.0, 1.0 / ratio)
        assert e_sph == pytest.approx(e_plateau, rel=0.2) and e_sph < 0.1 * es
        assert v_sph == pytest.approx(v_plateau, abs=0.01) and v_sph > v + 0.05


# ------------------------------------------------------------------------------ near vacuum


def blob(e_peak: float) -> dict[str, Any]:
    """(2+1)D Cartesian Gaussian blob at rest, radius 1 fm, 441 particles of 0.2 fm, to t = 15."""
    return {
        "dimension": 2,
        "coordinates": "cartesian",
        "threads": 1,
        "initial_conditions": {
            "type": "blob", "energy_density": e_peak, "radius": 1.0, "extent": 2.0, "spacing": 0.2,
            "energy_cutoff": 1e-3,
        },
        "time": {"tau_end": 15.0},
        "output": {"times": [5.0, 15.0], "progress": "off"},
    }


def test_near_vacuum_blob_to_t15(run_hydro: Any) -> None:
    """A blob of peak e = 1e-6 GeV/fm^3 (T ~ 4 MeV) expanding into vacuum until t = 15 fm/c. The
    conformal EoS has no scale, so the flow must be that of e = 1 GeV/fm^3 with every density
    scaled by 1e-6. Measured: 150 steps, energy 3.9e-4 (both), momentum 1e-16, peak e falls by
    a factor 18; scaled densities agree to 1e-15."""
    dilute, dense = run_hydro(blob(1e-6), "dilute"), run_hydro(blob(1.0), "dense")
    for run in (dilute, dense):
        assert run.result.status == "ok" and run.result.tau == 15.0
        assert run.energy_drift() < 1e-3 and run.momentum_drift() < 1e-12
    assert dilute.energy_drift() == pytest.approx(dense.energy_drift(), rel=1e-6)
    a, b = dilute.snapshots[-1][1], dense.snapshots[-1][1]
    np.testing.assert_allclose(a["position"], b["position"], rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(a["energy_density"], 1e-6 * b["energy_density"], rtol=1e-9)
    assert a["energy_density"].max() < 0.1 * dilute.snapshots[0][1]["energy_density"].max()
    assert np.all(np.isfinite(a["u"]))


# ------------------------------------------------------------------------------ lumpy states

def test_white_noise_ideal(tmp_path: Path, run_hydro: Any) -> None:
    """(2+1)D Milne white noise, ideal, tau 1 -> 3 fm/c, with the defaults of a state read from a
    file (adaptive h, with the grad-h term of the pressure force). Measured: 36 steps, energy
    5.6e-4, momentum 1.4e-4 (of E) -- the adaptive step (cfl 0.25) on the steepest gradients;
    without the grad-h term 35 steps, 2.30e-3; with a fixed h 20 steps, 3.7e-3, 5.0e-4."""
    run = run_hydro(grid_run(white_noise(tmp_path, 1, 4.0), 3.0), "noise")
    assert run.result.status == "ok" and run.result.particles == 441
    assert run.energy_drift() == pytest.approx(5.58e-4, rel=0.2)
    assert run.momentum_drift() < 1e-3
    assert run.conservation["entropy"][-1] == pytest.approx(run.conservation["entropy"][0], rel=1e-12)


def test_white_noise_viscous(tmp_path: Path, run_hydro: Any) -> None:
    """The same noise (milder, power 1) with eta/s = 0.2 from pi = 0, tau 1 -> 1.3 fm/c. Measured:
    energy 2e-4, momentum 5e-7, entropy +0.7 %. The deformation limit of the adaptive step makes the
    steps small where the noise is steep."""
    run = run_hydro(grid_run(white_noise(tmp_path, 1, 1.0), 1.3, VISCOUS), "noise_visc")
    assert run.result.status == "ok"
    assert run.energy_drift() < 1e-3 and run.momentum_drift() < 1e-4
    s = run.conservation["entropy"]
    assert 0.0 < s[-1] / s[0] - 1 < 0.05


# The same viscous noise from the (default) Navier-Stokes start: tests/physics/test_viscous_start.py (it
# collapsed the step at tau = 1.15 fm/c while the start was unbounded).


def test_trento_lumpy_ideal_and_viscous(tmp_path: Path, run_hydro: Any) -> None:
    """TRENTo-like lumpy state (521 particles). Measured: ideal to tau = 3: energy 1.6e-3,
    momentum 2e-5; viscous (eta/s 0.2, pi = 0) to tau = 1: 195 steps, energy 3.8e-4, momentum 7e-6,
    entropy +2.7 %; with the regulator at 1: energy 6.3e-4 (the regulator's work)."""
    event = trento_event(tmp_path)
    ideal = run_hydro(trento_run(event, 3.0), "trento_ideal")
    assert ideal.result.particles == 521
    assert ideal.energy_drift() < 3e-3 and ideal.momentum_drift() < 1e-4
    viscous = run_hydro(trento_run(event, 1.0, VISCOUS), "trento_visc")
    assert viscous.energy_drift() < 1e-3 and viscous.momentum_drift() < 1e-4
    s = viscous.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx(0.027, abs=0.005)
    regulated = run_hydro(
        trento_run(event, 1.0, {**VISCOUS, "regulator": {"max_inverse_reynolds": 1.0}}), "trento_reg"
    )
    assert regulated.result.regulated > 0
    assert regulated.energy_drift() < 2e-3


def test_trento_lumpy_viscous_starts(tmp_path: Path, run_hydro: Any) -> None:
    """Two hard viscous lumpy starts:
    - pi from the unbounded Navier-Stokes start (navier_stokes_bound 0; the default bound runs it,
      tests/physics/test_viscous_start.py) fails with one line naming the time: "non-positive entropy
      of particle 5 at tau = 0.663971 fm/c after step 1" (the edge particle's gradients are those of
      the cutoff);
    - a 2-layer buffer at the cutoff density from pi = 0: with the Knudsen cut (docs/physics.md §4.7)
      the buffer is ideal fluid and the run ends well, measured 15 steps, 288 cuts, energy 1.6e-4,
      momentum 1.8e-4, entropy +2.5 %; without it (max_knudsen null) the adaptive step collapses or a
      buffer particle's entropy goes negative near tau = 0.61 (tests/io/test_failure_report.py)."""
    event = trento_event(tmp_path)
    with pytest.raises(RunError) as err:
        run_config(trento_run(event, 1.0, {**VISCOUS, "initial": "navier_stokes", "navier_stokes_bound": 0.0}), tmp_path / "a.h5")
    assert one_line(err.value).startswith(
        "relsph: engine: non-positive entropy of particle 5 at tau = 0.663971 fm/c after step 1 "
    )
    buffer = run_hydro(trento_run(event, 1.0, VISCOUS, buffer=True), "buffer")
    assert buffer.result.status == "ok" and buffer.result.knudsen_cuts > 100
    assert buffer.energy_drift() < 5e-4 and buffer.momentum_drift() < 5e-4
    s = buffer.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx(0.025, abs=0.005)


def test_milne_3d_lumpy(tmp_path: Path, run_hydro: Any) -> None:
    """(3+1)D Milne white noise (11^3 = 1331 particles, steps 0.4 fm and 0.2 in eta). Ideal to
    tau = 1.5: measured energy 6.9e-4, momentum 6.9e-5. Viscous (eta/s 0.2, pi = 0) to tau = 1.3
    with the Knudsen cut (docs/physics.md §4.7): 15 steps, 151 particles ideal, energy 5.0e-5,
    momentum 9.5e-6. Without the cut (max_knudsen null) the adaptive step collapses after 348 steps at tau = 1.00088 fm/c (827 steps
    and tau 1.00108 before the viscous grad-h term), set by the deformation limit (2e8 1/fm at particle 20;
    3e8 at particle 1247 before the momentum system's trial acceleration scaled with gamma, viscous.hpp;
    7e8 at particle 838 before that, e = 1e-8 of the peak: the
    noise's near-vacuum cells are crushed by their neighbours). Before the deformation limit saw the acceleration the first step (dt_max =
    0.1) ended in "non-positive entropy of particle 20 at tau = 1.1 fm/c after step 1". The default
    (bounded Navier-Stokes) start runs too, with the cut (tests/physics/test_viscous_start.py); the
    milder noise of power 1 runs from either."""
    grid = white_noise(tmp_path, 3, 2.0, dimension=3, n=11)
    ideal = run_hydro(grid_run(grid, 1.5, dimension=3), "m3")
    assert ideal.result.particles == 1331
    assert ideal.energy_drift() < 2e-3 and ideal.momentum_drift() < 5e-4
    viscous = run_hydro(grid_run(grid, 1.3, VISCOUS, dimension=3), "m3v")
    assert viscous.result.status == "ok" and viscous.result.knudsen_cuts > 100
    assert viscous.energy_drift() < 2e-4 and viscous.momentum_drift() < 5e-5
    with pytest.raises(RunError) as err:
        run_config(grid_run(grid, 1.3, {**VISCOUS, "max_knudsen": None}, dimension=3), tmp_path / "m3v.h5")
    assert re.match(
        r"relsph: engine: adaptive time step collapsed to [0-9.e+-]+ fm/c at tau = 1\.00088 fm/c, set by the "
        r"deformation limit \(deformation rate max\(\|theta\|, sqrt\(sigma:sigma\), sqrt\(f \|du/dtau\|/l\)\) "
        r"[0-9.e+-]+ 1/fm of particle 20\)",
        one_line(err.value),
    ), one_line(err.value)


# ------------------------------------------------------------------------------ viscosity


def gubser(tau_end: float, hydro: Any, viscous: bool, **over: Any) -> dict[str, Any]:
    """(2+1)D Milne Gubser flow, 1681 particles of 0.1 fm on |x|, |y| <= 2 fm, from tau = 1."""
    cfg: dict[str, Any] = {
        "dimension": 2,
        "coordinates": "milne",
        "threads": 1,
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 2.0, "viscous": viscous},
        "time": {"tau_end": tau_end},
        "hydro": hydro,
        "output": {"times": [tau_end], "progress": "off"},
    }
    cfg.update(over)
    return cfg


def tiny_tau_pi(**time_: Any) -> dict[str, Any]:
    """eta/s = 0.08 with tau_pi = 0.01 eta/(e+P) ~ 5e-4 fm at the centre: 100 times below a step of
    0.05 fm/c (and far below the causality bound C >= 2 of docs/config.md)."""
    shear = {"model": "constant", "eta_over_s": 0.08, "tau_pi_coefficient": 0.01}
    return gubser(time_.get("tau_end", 1.5), {"shear": shear, "initial": "zero"}, False, time=time_)


def test_tau_pi_much_below_a_fixed_dt(tmp_path: Path) -> None:
    """tau_pi << dt = 0.05: the explicit relaxation step would overshoot (before the stability
    check, pi ran away and the second step ended in "non-positive entropy"); the engine refuses
    the fixed dt before the first step, naming the relaxation limit, its value and the particle."""
    with pytest.raises(RunError) as err:
        run_config(tiny_tau_pi(tau_end=1.5, dt=0.05), tmp_path / "fixed.h5")
    assert re.match(
        r"relsph: engine: time\.dt = 0\.05 fm/c exceeds the stability bound [0-9.e+-]+ fm/c of the explicit step "
        r"at tau = 1 fm/c, set by the relaxation limit \(relaxation time [0-9.e+-]+ fm/c of particle \d+\)",
        one_line(err.value),
    ), str(err.value)


def test_tau_pi_much_below_the_adaptive_step(run_hydro: Any) -> None:
    """The same fluid with the adaptive step, which obeys dt <= 0.5 tau_pi: measured 284 steps to
    tau = 1.1, energy 1.5e-7, momentum 9e-11, entropy +1.8 %."""
    run = run_hydro(tiny_tau_pi(tau_end=1.1), "adaptive")
    assert run.result.status == "ok" and run.result.steps > 200
    assert run.energy_drift() < 1e-6 and run.momentum_drift() < 1e-9
    s = run.conservation["entropy"]
    assert 0.0 < s[-1] / s[0] - 1 < 0.05


@pytest.mark.parametrize("eta_over_s, entropy", [(1.0, -7.10e-3), (5.0, -6.59e-3)])
def test_large_eta_over_s(run_hydro: Any, eta_over_s: float, entropy: float) -> None:
    """eta/s = 1 and 5 on the semi-analytic viscous Gubser state (Israel-Stewart), tau 1 -> 1.2.
    Measured: energy 3.2e-5 / 3.4e-5, momentum 1e-16, entropy -0.71 % / -0.66 % (the initial
    pibar > 0 of this state lowers the entropy at first, docs/config.md `viscous`)."""
    shear = {"model": "constant", "eta_over_s": eta_over_s, "second_order": "israel-stewart"}
    # max_knudsen null: the stresses of every particle are evolved (the default cut makes the cold
    # outer particles of eta/s = 5 ideal fluid: entropy -0.08 % instead)
    hydro = {"shear": shear, "initial": "analytic", "max_knudsen": None}
    run = run_hydro(gubser(1.2, hydro, True), f"eta{eta_over_s:g}")
    assert run.result.status == "ok"
    assert run.energy_drift() < 1e-4 and run.momentum_drift() < 1e-12
    s = run.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx(entropy, rel=0.05)
    assert np.all(np.isfinite(run.snapshots[-1][1]["shear_stress"]))


def test_peaked_bulk_viscosity_of_one(run_hydro: Any) -> None:
    """zeta/s peaked at T_peak = 165 MeV with height 1 (width 10 MeV), constant c_s^2 = 0.2, a
    (2+1)D Cartesian blob of peak e = 10 GeV/fm^3 (T from 205 to 100 MeV: across the peak) from
    Pi = 0, to t = 1 (12 steps). Measured:
    energy 4.1e-5, momentum 1e-17, entropy +0.69 %, Pi from -0.185 to -0.005 GeV/fm^3 (all < 0)."""
    cfg = blob(10.0)
    cfg.update(
        eos={"type": "constant_cs2", "cs2": 0.2},
        hydro={"bulk": {"model": "peaked", "zeta_over_s": 1.0}, "initial": "zero"},
        time={"tau_end": 1.0},
        output={"times": [1.0], "progress": "off"},
    )
    run = run_hydro(cfg, "bulk")
    assert run.result.status == "ok"
    T0, T1 = run.snapshots[0][1]["temperature"], run.snapshots[-1][1]["temperature"]
    assert T0.max() > 0.165 and T1.min() < 0.165  # the fluid spans the peak
    assert run.energy_drift() < 1e-4 and run.momentum_drift() < 1e-12
    s = run.conservation["entropy"]
    assert s[-1] / s[0] - 1 == pytest.approx(6.9e-3, rel=0.1)
    assert np.all(run.snapshots[-1][1]["bulk_pressure"] < 0)  # expansion: Pi = -zeta theta < 0


# ------------------------------------------------------------------------------ jets

JET_HYDRO = {
    "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
    "initial": "analytic",
    "regulator": {"max_inverse_reynolds": 1.0},
}


def jet_run(energy: float, tau_end: float, **source: Any) -> dict[str, Any]:
    """A di-jet at the centre of viscous Gubser flow (3721 particles of 0.1 fm, h = 0.2 fm; as
    input/dijet_gubser.yaml, coarser), slab 0.1 in eta."""
    return gubser(
        tau_end, JET_HYDRO, True,
        initial_conditions={"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 3.0, "viscous": True},
        sph={"h": 0.2},
        sources=[{"type": "dijet", "energy": energy, **source}],
    )  # fmt: skip


def test_500_GeV_and_2_TeV_jets(run_hydro: Any) -> None:
    """500 GeV and 2 TeV di-jets (dE/dl = 30 GeV/fm s/s0) to tau = 1.6. The loss rate depends on
    the medium only, so until a jet is spent the two runs must be bit-identical but for the jets'
    energies. Measured (both): 35 steps, each jet lost 21.16 GeV; deposited 423.2 GeV per unit eta
    (= 2 x 21.16 / 0.1); per-step energy balance +3.5e-2 after the first step (dt = 0.055 fm/c on
    the jets' start; 3.0e-2 without the regulator's work), +8.3e-3 at the end (6.9e-3 without
    the regulator's 0.70 GeV); momentum 2e-14."""
    runs = {e: run_hydro(jet_run(e, 1.6), f"jet{e:g}") for e in (500.0, 2000.0)}
    a, b = runs[500.0], runs[2000.0]
    for (ta, da), (tb, db) in zip(a.snapshots, b.snapshots):
        assert ta == tb
        for key in da:
            assert np.array_equal(da[key], db[key]), key
    for energy, run in runs.items():
        r, c = run.result, run.conservation
        assert r.status == "ok" and r.steps == 35
        lost = energy - c["jet_energy"][-1]
        np.testing.assert_allclose(lost, 21.16, rtol=2e-3)
        assert c["deposited_energy"][-1] == pytest.approx(lost.sum() / 0.1, rel=1e-12)
        balance = step_energy_balance(r.conservation_steps)
        assert balance[-1] == pytest.approx(8.3e-3, rel=0.1)
        assert np.max(np.abs(balance)) == pytest.approx(3.65e-2, rel=0.1)
        assert run.momentum_drift() < 1e-12


@pytest.mark.slow
def test_spent_jet_ends_at_zero(run_hydro: Any) -> None:
    """A 500 GeV di-jet with dE/dl = 3000 GeV/fm s/s0 is spent within 0.007 fm/c of its start: the
    deposit heats the fluid, s at the jet grows, so does the loss. Each step's loss is capped at the
    energy the jet had at the step's start (cpp/include/relsph/sources.hpp, JET EXHAUSTION): each jet
    ends at exactly 0 (before the cap: -58.25 GeV, 2 x 558.25 GeV deposited), 2 x 500 / 0.1 = 10000
    GeV per unit eta are deposited, and no record has a negative energy. Measured: 41 steps, 88
    dilute particles made ideal by the Knudsen cut away from the deposits (docs/physics.md §4.7;
    361 steps before it), last active record at tau < 1.01. The per-step energy balance stays off by 0.70 at the end (at
    worst 1.12), as before the cap: that is the viscous fluid's response to 10 TeV per unit eta in
    77 GeV of fluid (the regulator acts 3124 times; 25796 before the cut), not the jets' bookkeeping, which is
    exact."""
    run = run_hydro(jet_run(500.0, 1.15, dEdl0=3000.0), "spent")
    c = run.conservation
    assert run.result.status == "ok"
    np.testing.assert_array_equal(c["jet_energy"][-1], 0.0)
    assert c["deposited_energy"][-1] == pytest.approx(10000.0, rel=1e-12)
    with h5py.File(run.result.output, "r") as f:
        energy, active, tau = f["sources/energy"][()], f["sources/active"][()], f["sources/tau"][()]
    assert np.all(energy >= 0.0) and tau[active == 1].max() < 1.01
    assert step_energy_balance(run.result.conservation_steps)[-1] == pytest.approx(0.70, abs=0.03)


# ------------------------------------------------------------------------------ lattice EoS


@pytest.fixture(scope="module")
def lattice_eos() -> dict[str, Any]:
    from relsph import _core
    from relsph.eos import make_eos

    lattice = make_eos("lattice")
    return {"lattice": lattice, "ladder": _core.EoSLadder(lattice)}


@pytest.mark.parametrize("mu_over_T", [3.0, 5.0])
def test_lattice_at_large_mu_B(lattice_eos: dict[str, Any], mu_over_T: float) -> None:
    """mu_B/T = 3 and 5 (beyond the Taylor series' trusted 2.5) at T0 = 200 MeV with the fallback
    ladder (eos.fallback: true): the run ends, baryon number is exact, every particle starts and
    stays on the tanh_conformal rung (rungs are sticky: before, 12 climbed back to the lattice as
    they cooled, each changing its e at fixed (s, n_B), and energy + work changed by 3.8e-3 /
    2.4e-3). Now 8.9e-5 / 9.1e-5, the time stepping's error of the same flow at mu_B = 0 on the
    lattice alone (1.0e-4)."""
    sim, first, last = lattice_bjorken(lattice_eos["ladder"], 0.2, mu_over_T)
    snap = sim.snapshot()
    assert sim.tau == 1.6
    assert last["charges"][0] == first["charges"][0]
    assert np.bincount(snap["eos_rung"].astype(int), minlength=2).tolist()[:2] == [0, 41]
    assert np.all(snap["eos_status"] == 0) and np.all(snap["eos_rung_changes"] == 0)
    assert abs(energy_change(first, last)) < 1e-4  # measured 8.9e-5 (3), 9.1e-5 (5)
    _, first0, last0 = lattice_bjorken(lattice_eos["lattice"], 0.2, 0.0)
    assert abs(energy_change(first0, last0)) < 2e-4  # measured 1.0e-4


def test_lattice_alone_at_large_mu_B_is_an_error(lattice_eos: dict[str, Any]) -> None:
    """eos.fallback: false at mu_B/T = 3: the initial state cannot be inverted, one line naming
    the particle."""
    from relsph import _core

    with pytest.raises(_core.EngineError) as err:
        lattice_bjorken(lattice_eos["lattice"], 0.2, 3.0)
    assert one_line(err.value).startswith(
        "relsph: engine: EoS inversion failed for particle 17 at tau = 0.6 fm/c after step 0 (s = 34.28"
    )
    assert "; lattice EoS: not_converged; last state T = 0.25346 GeV, mu_B = 0.760381 GeV" in one_line(err.value)


def test_lattice_below_30_MeV(lattice_eos: dict[str, Any]) -> None:
    """T0 = 25 MeV (T from 17.5 to 32.5 MeV, cooling to 14.8 MeV), below the old table edge of
    30 MeV. The HRG part of the table now reaches 10 MeV (docs/eos.md): the lattice alone and the
    ladder evolve every particle on the lattice (HRG) with status ok, and energy + work is kept to
    the time stepping's 9.5e-5 (before: the lattice alone clamped every particle at T = 30 MeV
    with status 2, +243 %; the ladder moved them to tanh_conformal, -30.5 %)."""
    for eos in ("lattice", "ladder"):
        for mu_over_T in (0.0, 3.0):
            sim, first, last = lattice_bjorken(lattice_eos[eos], 0.025, mu_over_T)
            snap = sim.snapshot()
            assert np.all(snap["eos_status"] == 0) and np.all(snap["eos_rung"] == 0)
            assert snap["temperature"].min() == pytest.approx(0.014804, rel=1e-4)
            assert last["charges"][0] == first["charges"][0]
            assert abs(energy_change(first, last)) < 1e-4  # measured 9.53e-5


def test_lattice_below_10_MeV_is_an_error(lattice_eos: dict[str, Any]) -> None:
    """The lattice alone at T0 = 14.5 MeV: particle 0 cools below the table's 10 MeV at step 2;
    the run stops with one line naming the particle, its densities and the reason -- never a
    state clamped at the table edge and reported ok."""
    from relsph import _core

    with pytest.raises(_core.EngineError) as err:
        lattice_bjorken(lattice_eos["lattice"], 0.0145, 0.0)
    msg = one_line(err.value)
    assert msg.startswith("relsph: engine: EoS inversion failed for particle 0 at tau = 0.727016 fm/c after step 2")
    assert "lattice EoS: outside_domain: needs T below the table's T_min = 0.01 GeV; last state T = 0.0100242 GeV" in msg
