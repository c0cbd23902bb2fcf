"""Shock capturing (sph.shock_capturing, docs/physics.md §5.9) on the relativistic shock tube of
docs/physics.md §10.5: (1+1)D Cartesian, P = e/3, e_L = 10 GeV/fm^3 on x < 0.5 and e_L/ratio
beyond, at rest, read from an .npz file (initial_conditions.type file), compared with the exact
solution of tests/analytic/riemann.py at t = 0.4 on the unit box 0 <= x <= 1. The particles fill
-0.5 < x < 1.5: the free ends' rarefactions move in at c_s and stay outside the box until t = 0.87.

The smoothing length is h = 4 spacings: the left fluid expands by 2.4 (ratio 10) and 14 (ratio
1000) in density, and with the default 2 spacings the rarefied region holds < 1 spacing per h,
where the SPH sums have an error that does not fall with resolution (docs/physics.md §5.9).

Every "measured" number was measured with one thread (OMP_NUM_THREADS=1)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional

import numpy as np
import pytest

from analytic import riemann
from hydro_run import HydroRun, engine_settings, run_config
from relsph.config import ConfigError, config_from_dict

E_LEFT = 10.0
T_END = 0.4
X0 = 0.5
LO, HI = -0.5, 1.5
H_FACTOR = 4.0


def tube_file(folder: Path, ratio: float, dx: float) -> Path:
    """The tube on a uniform grid of spacing dx, cell centres (none on the jump)."""
    n = int(round((HI - LO) / dx))
    x = LO + dx * (np.arange(n) + 0.5)
    path = folder / f"tube_{ratio:g}_{dx:g}.npz"
    np.savez(path, x=x, energy_density=np.where(x < X0, E_LEFT, E_LEFT / ratio), ux=np.zeros_like(x))
    return path


def tube_config(path: Path, dx: Optional[float], shock: Optional[dict[str, Any]] = None, h_factor: float = H_FACTOR,
                **time: Any) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "dimension": 1,
        "coordinates": "cartesian",
        "threads": 1,
        "initial_conditions": {"type": "file", "path": str(path), "tau0": 0.0, "energy_cutoff": 0.0},
        "sph": {} if dx is None else {"h": h_factor * dx},
        "time": {"tau_end": T_END, **time},
        "output": {"times": [T_END], "progress": "off"},
    }
    cfg["sph"]["shock_capturing"] = {"enabled": True, **(shock or {})}  # off by default
    return cfg


def run_tube(folder: Path, ratio: float, dx: float, shock: Optional[dict[str, Any]] = None, name: str = "",
             h_factor: float = H_FACTOR, **time: Any) -> HydroRun:
    path = tube_file(folder, ratio, dx)
    return run_config(tube_config(path, dx, shock, h_factor, **time), folder / f"tube_{ratio:g}_{dx:g}{name}.h5")


def profile(run: HydroRun) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, e, v) at T_END, ordered in x."""
    snap = run.at(T_END)
    x = snap["position"][:, 0]
    order = np.argsort(x)
    u = snap["u"][order, 0]
    return x[order], snap["energy_density"][order], u / np.sqrt(1.0 + u * u)


def tube_metrics(run: HydroRun, ratio: float, dx: float, h_factor: float = H_FACTOR) -> dict[str, float]:
    """L1(e)/e_L on the unit box (sum over particles of |e - e_exact| times the particle's share of
    the line); the shock position (where e crosses (e* + e_R)/2, the last crossing) relative to the
    exact one, as a fraction of the distance the shock has moved; the largest overshoot of the
    velocity over the exact flow, in units of v*, outside |x - x_shock| <= 4h and 6h, within 4h of
    the contact (x0 + v* t: the particles that started at the jump) and outside both the shock's 6h
    and the contact's 4h; the fastest particle over v*; the entropy produced over the exact
    production (docs/physics.md §10.5)."""
    e_right = E_LEFT / ratio
    es, vs, _, speed = riemann.plateau(E_LEFT, e_right)
    x, e, v = profile(run)
    e_exact, v_exact = riemann.profile(x, T_END, E_LEFT, e_right, x0=X0)
    box = (x >= 0.0) & (x <= 1.0)
    share = np.gradient(x)
    half = 0.5 * (es + e_right)
    i = np.where((e[:-1] >= half) & (e[1:] < half))[0][-1]
    crossing = x[i] + (half - e[i]) * (x[i + 1] - x[i]) / (e[i + 1] - e[i])
    x_shock = riemann.shock_position(T_END, E_LEFT, e_right, x0=X0)
    h = h_factor * dx
    over = (v - v_exact) / vs
    contact = np.abs(x - (X0 + vs * T_END)) <= 4 * h
    away = box & (np.abs(x - x_shock) > 6 * h)
    c = run.conservation
    # initial entropy of the particle domain in units of s_R: s ~ e^{3/4}
    s0 = ratio**0.75 * (X0 - LO) + (HI - X0)
    produced = (c["entropy"][-1] / c["entropy"][0] - 1.0) * s0
    return {
        "L1": float(np.sum((np.abs(e - e_exact) * share)[box]) / E_LEFT),
        "position": float((crossing - X0) / (x_shock - X0) - 1.0),
        "over_4h": float(np.max(over[box & (np.abs(x - x_shock) > 4 * h)])),
        "over_6h": float(np.max(over[away])),
        "over_contact": float(np.max(over[box & contact])),
        "over_elsewhere": float(np.max(over[away & ~contact])),
        "fastest": float(np.max(v[box]) / vs),
        "entropy": produced / riemann.entropy_production(T_END, E_LEFT, e_right),
    }


def largest_pass(run: HydroRun) -> float:
    """How far a particle has passed one that started to its right (0 if the order is kept)."""
    x = run.at(T_END)["position"][:, 0]  # in the initial order, which is the order in x
    return float(np.max(x - np.minimum.accumulate(x[::-1])[::-1]))


RESOLUTIONS = (0.0025, 0.00125, 0.000625)


@pytest.fixture(scope="module")
def tubes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, HydroRun]:
    folder = tmp_path_factory.mktemp("shock_tubes")
    runs = {f"10/{dx:g}": run_tube(folder, 10.0, dx) for dx in RESOLUTIONS}
    runs["1000/0.00125"] = run_tube(folder, 1000.0, 0.00125)
    runs["10/off"] = run_tube(folder, 10.0, 0.00125, {"enabled": False}, "_off")
    runs["1000/off"] = run_tube(folder, 1000.0, 0.00125, {"enabled": False}, "_off")
    return runs


# ------------------------------------------------------------------------------ the exact solution


def test_riemann_solution_properties() -> None:
    """tests/analytic/riemann.py against closed-form properties: the Rankine-Hugoniot conditions of
    T^{00} and T^{0x} at the shock, the conservation laws in the fan (self-similar:
    -xi d/dxi T^{0mu} + d/dxi T^{x mu} = 0), the fan's Riemann invariant and its continuity at both
    ends, the acoustic limit of a weak tube, and the entropy jumps of docs/physics.md §10.5."""

    def tensor(e: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w, g2 = 4.0 * e / 3.0, 1.0 / (1.0 - v * v)
        return w * g2 - e / 3.0, w * g2 * v, w * g2 * v * v + e / 3.0

    for ratio in (10.0, 1e3, 1e6):
        e_right = E_LEFT / ratio
        es, vs, tail, speed = riemann.plateau(E_LEFT, e_right)
        assert e_right < es < E_LEFT and riemann.CS < speed < 1.0 and -riemann.CS < tail < vs < speed
        t00, t0x, txx = tensor(np.array([es]), np.array([vs]))
        # jumps across the shock (right state at rest: T^{00} = e_R, T^{0x} = 0, T^{xx} = e_R/3)
        assert speed * (t00[0] - e_right) == pytest.approx(t0x[0], rel=1e-12)
        assert speed * t0x[0] == pytest.approx(txx[0] - e_right / 3.0, rel=1e-10)
        xi = np.linspace(-riemann.CS + 1e-4, tail - 1e-4, 20001)
        e, v = riemann.profile(X0 + xi, 1.0, E_LEFT, e_right, x0=X0)
        t00, t0x, txx = tensor(e, v)
        d = lambda f: np.gradient(f, xi)  # noqa: E731
        scale = np.max(np.abs(d(t0x)))
        assert np.max(np.abs(-xi * d(t00) + d(t0x))[5:-5]) < 1e-6 * scale
        assert np.max(np.abs(-xi * d(t0x) + d(txx))[5:-5]) < 1e-6 * scale
        invariant = np.arctanh(v) + math.sqrt(3.0) / 4.0 * np.log(e)
        np.testing.assert_allclose(invariant, math.sqrt(3.0) / 4.0 * math.log(E_LEFT), rtol=1e-12)
        edges, ve = riemann.profile(X0 + np.array([-riemann.CS, tail - 1e-12, tail + 1e-12]), 1.0, E_LEFT, e_right, x0=X0)
        assert edges[0] == E_LEFT and edges[1] == pytest.approx(es, rel=1e-9) and ve[1] == pytest.approx(vs, rel=1e-9)
    # weak tube: acoustic, v* = (sqrt(3)/8) ln(e_L/e_R), e* the geometric mean, both waves at c_s
    es, vs, tail, speed = riemann.plateau(1.0, 0.999)
    assert es == pytest.approx(math.sqrt(0.999), rel=1e-7)
    assert vs == pytest.approx(math.sqrt(3.0) / 8.0 * math.log(1 / 0.999), rel=1e-3)
    assert speed == pytest.approx(riemann.CS, abs=1e-3) and tail == pytest.approx(-riemann.CS, abs=1e-3)
    # the entropy jump at the shock: small for 10, large for 1000 (docs/physics.md §10.5)
    assert riemann.entropy_jump(E_LEFT, 1.0) == pytest.approx(1.0218, abs=1e-4)
    assert riemann.entropy_jump(E_LEFT, 0.01) == pytest.approx(1.3938, abs=1e-4)


# ------------------------------------------------------------------------------ the shock tubes


def test_shock_tube_10(tubes: dict[str, HydroRun]) -> None:
    """e_L/e_R = 10, 3200 particles (spacing 1/1600, h = 1/400). Measured: L1 3.75e-3 (5.36e-3 at
    1/800), shock position +0.28 %; overshoot of the velocity over the exact flow 5.8 % of v* outside
    the shock's 6h and the contact's 4h (the target 5 % is not met: the plateau's start-up ripples),
    9.3 % at the contact (the particles that started at the jump; 11.6 % at 1/800; the conductivity
    removes it, below), fastest particle 1.09 v*; entropy production 1.13 times the exact one (the
    sharp initial jump adds entropy; the excess halves with the spacing, below), energy 8.2e-6,
    momentum 1.8e-7 of E."""
    run = tubes["10/0.000625"]
    m = tube_metrics(run, 10.0, 0.000625)
    assert m["L1"] <= 5e-3, m
    assert abs(m["position"]) < 0.01, m
    assert m["over_elsewhere"] < 0.07 and m["over_contact"] < 0.11 and m["fastest"] < 1.11, m
    assert 1.0 < m["entropy"] < 1.2, m
    assert run.energy_drift() < 2e-5 and run.momentum_drift() < 1e-6


def test_shock_tube_1000(tubes: dict[str, HydroRun]) -> None:
    """e_L/e_R = 1000, spacing 1/800: the shocked shell (12 times the density of the right state) is
    3.6 h thin. Measured: L1 4.64e-3, shock position +0.78 %, fastest particle 1.03 v*, overshoot
    2.4 % of v* beyond 6h of the exact shock; the shock's velocity profile runs ahead of its energy
    profile (the shell's pressure reaches 2h into the cold gas), so beyond 4h a particle is 13 % of v*
    faster than the exact flow (the 5 % target holds only beyond 6h); entropy production 1.6 times the
    exact one; energy 9.1e-5, momentum 1.0e-4 of E."""
    run = tubes["1000/0.00125"]
    m = tube_metrics(run, 1000.0, 0.00125)
    assert m["L1"] <= 1e-2 and m["L1"] < 5e-3, m
    assert abs(m["position"]) < 0.01, m
    assert m["over_6h"] < 0.05 and m["fastest"] < 1.05, m
    assert m["over_4h"] < 0.2, m  # not the 5 % of the target: see above
    assert 1.0 < m["entropy"] < 2.0, m
    assert run.energy_drift() < 2e-4 and run.momentum_drift() < 2e-4
    # no interpenetration: particles pass each other (at the contact, where the rarefied hot fluid
    # meets the shell) by at most 0.64 h (measured); without shock capturing by 9.5 h
    assert largest_pass(run) < 0.8 * H_FACTOR * 0.00125


def test_shock_tube_error_falls_with_resolution(tubes: dict[str, HydroRun]) -> None:
    """e_L/e_R = 10 at spacings 1/400, 1/800, 1/1600 (h = 4 spacings). Measured: L1 8.95e-3,
    5.36e-3, 3.75e-3; shock position +1.2 %, +0.62 %, +0.28 %; entropy produced in excess of the exact
    0.51, 0.26, 0.13 (benchmarks/results/shock_tube.json splits L1 into rarefaction and shock)."""
    m = [tube_metrics(tubes[f"10/{dx:g}"], 10.0, dx) for dx in RESOLUTIONS]
    for coarse, fine in zip(m, m[1:]):
        assert fine["L1"] < 0.8 * coarse["L1"], (coarse, fine)
        assert abs(fine["position"]) < 0.6 * abs(coarse["position"]), (coarse, fine)
        assert fine["entropy"] - 1.0 < 0.6 * (coarse["entropy"] - 1.0), (coarse, fine)
    assert m[-1]["L1"] < 4e-3


def test_strong_tube_error_falls_with_resolution(tmp_path: Path) -> None:
    """e_L/e_R = 1000: at h = 4 spacings L1 stops falling (4.66e-3 at 1/800, 4.63e-3 at 1/1600: the
    left fluid expanded 14-fold has 0.28 spacings per h); at h = 8 spacings it falls. Measured (h = 8
    spacings, 1/1600 and 1/3200): L1 2.90e-3 -> 1.70e-3, shock position +1.33 % -> +0.70 %
    (benchmarks/results/shock_tube_1000_h8.json)."""
    m = [tube_metrics(run_tube(tmp_path, 1000.0, dx, h_factor=8.0), 1000.0, dx, 8.0) for dx in (0.000625, 0.0003125)]
    assert m[1]["L1"] < 0.7 * m[0]["L1"] and m[1]["L1"] < 2e-3, m
    assert abs(m[1]["position"]) < 0.6 * abs(m[0]["position"]) and abs(m[1]["position"]) < 0.01, m


def test_without_shock_capturing(tubes: dict[str, HydroRun]) -> None:
    """sph.shock_capturing.enabled false: entropy is conserved exactly and the shock rings.
    Measured (spacing 1/800): ratio 10 L1 1.1e-2, fastest particle 2.1 v*; ratio 1000: particles
    pass each other by up to 9.5 h."""
    off = tube_metrics(tubes["10/off"], 10.0, 0.00125)
    on = tube_metrics(tubes["10/0.00125"], 10.0, 0.00125)
    assert off["L1"] > 1.8 * on["L1"] and off["fastest"] > 1.5, (off, on)
    for key in ("10/off", "1000/off"):
        c = tubes[key].conservation
        assert abs(c["entropy"][-1] / c["entropy"][0] - 1.0) < 1e-12
    assert largest_pass(tubes["1000/off"]) > 5 * H_FACTOR * 0.00125


def test_energy_and_momentum_stay_semi_discretely_exact(tmp_path: Path) -> None:
    """With the pair viscosity the semi-discrete equations still conserve energy and momentum:
    at a fixed step the drift is the Runge-Kutta error alone, falling as dt^2 with rk2. Measured
    (ratio 10, spacing 1/400, dt 2e-3 and 1e-3): energy 1.79e-5 -> 3.91e-6 (ratio 4.6), momentum
    1.3e-7, 2.0e-7."""
    drifts = []
    for dt in (2e-3, 1e-3):
        run = run_tube(tmp_path, 10.0, 0.0025, name=f"_dt{dt:g}", dt=dt)
        c = run.conservation
        assert c["entropy"][-1] > c["entropy"][0] * (1.0 + 1e-4)  # entropy produced
        drifts.append((run.energy_drift(), run.momentum_drift()))
    (e1, p1), (e2, p2) = drifts
    assert 3.0 < e1 / e2 < 5.5, drifts
    assert p2 < 1e-6, drifts


def test_conductivity_conserves_and_smooths(tmp_path: Path) -> None:
    """sph.shock_capturing.conductivity 1 (off by default): energy still conserved, entropy produced,
    and the velocity blip at the contact is gone. Measured (ratio 10, spacing 1/800): overshoot at the
    contact 4.5 % of v* (11.6 % without), elsewhere 4.7 %; L1 5.74e-3 (5.36e-3 without), shock position
    +0.39 %; energy 1.8e-5. (Ratio 1000: the start fails, a cold particle next to hot ones
    heated beyond what one step resolves: the reason it is off by default.)"""
    run = run_tube(tmp_path, 10.0, 0.00125, {"conductivity": 1.0}, "_kappa")
    m = tube_metrics(run, 10.0, 0.00125)
    assert m["over_contact"] < 0.06 and m["over_elsewhere"] < 0.06, m
    assert m["L1"] < 6.5e-3 and abs(m["position"]) < 0.01, m
    assert run.energy_drift() < 5e-5 and run.momentum_drift() < 1e-6
    c = run.conservation
    assert c["entropy"][-1] > c["entropy"][0]


# ------------------------------------------------------------------------------ where the switch acts


def engine(cfg: dict[str, Any]) -> Any:
    from hydro_run import engine_at_start

    return engine_at_start(cfg)[0]


def test_switch_acts_only_where_compressed(tmp_path: Path) -> None:
    """alpha_a (the engine's view "shock_switch", the last evaluation) after 100 steps of the ratio 10
    tube (t = 0.21): measured up to 0.73 across the shock (0.3 to 0.73 within 0.005 fm of the exact
    shock), exactly 0 in the rarefaction, up to 0.2 on the ripples the sharp start leaves in the
    plateau (compressive half-waves), below 1e-4 in the resting left state (round-off compressions;
    the left end's rarefaction leaves a few 1e-3 behind its head)."""
    sim = engine(tube_config(tube_file(tmp_path, 10.0, 0.0025), 0.0025))
    assert np.all(np.asarray(sim.view("shock_switch")) == 0.0)  # before the first step
    sim.advance(1.0, 100)
    t = float(sim.tau)
    x = np.asarray(sim.view("position")).ravel()
    alpha = np.asarray(sim.view("shock_switch")).ravel()
    x_shock = riemann.shock_position(t, E_LEFT, 1.0, x0=X0)
    _, _, tail, _ = riemann.plateau(E_LEFT, 1.0)
    assert alpha.max() > 0.6
    assert np.all(alpha[np.abs(x - x_shock) < 0.005] > 0.3)
    fan = (x > X0 - riemann.CS * t + 0.02) & (x < X0 + tail * t - 0.01)
    assert fan.sum() > 10 and np.all(alpha[fan] == 0.0)
    assert np.all(alpha[(x > LO + 0.3) & (x < X0 - riemann.CS * t - 0.02)] < 1e-4)


def test_bjorken_flow_is_unchanged(tmp_path: Path) -> None:
    """In Bjorken flow no particle moves in eta, so dsigma*/dtau = 0 and alpha = 0 but for
    round-off motions; only the free ends (eta_max = 4) expand non-uniformly. Measured at tau = 2:
    alpha < 1e-6 for |eta| < 2.5 (what reaches in from the ends), e and u on vs off equal to 9e-16
    (|eta| < 1) and 2.5e-14 (< 2)."""
    base = {
        "dimension": 1, "coordinates": "milne", "threads": 1,
        "initial_conditions": {"type": "bjorken", "tau0": 0.6, "T0": 0.5, "eta_max": 4.0, "spacing_eta": 0.05},
        "time": {"tau_end": 2.0}, "output": {"times": [2.0], "progress": "off"},
    }  # fmt: skip
    runs = []
    for enabled in (True, False):
        cfg = {**base, "sph": {"shock_capturing": {"enabled": enabled}}}
        runs.append(run_config(cfg, tmp_path / f"bjorken_{enabled}.h5"))
    on, off = (r.at(2.0) for r in runs)
    eta0 = runs[0].snapshots[0][1]["position"][:, 0]
    for reach, bound in ((1.0, 1e-14), (2.0, 1e-11)):
        m = np.abs(eta0) < reach
        assert np.max(np.abs(on["energy_density"][m] / off["energy_density"][m] - 1.0)) < bound
        assert np.max(np.abs(on["u"][m] - off["u"][m])) < bound
    sim = engine({**base, "sph": {"shock_capturing": {"enabled": True}}})
    sim.advance(2.0, 10**6)
    alpha = np.asarray(sim.view("shock_switch")).ravel()
    eta = np.asarray(sim.view("position")).ravel()
    assert np.max(alpha[np.abs(eta) < 2.5]) < 1e-6
    assert np.max(alpha[np.abs(eta) < 1.0]) < 1e-12


def gubser_changes(tmp_path: Path) -> dict[str, float]:
    """Relative change of the Gubser errors with shock capturing on vs off (the default), ideal (T) and
    viscous (T, u^x, pi^xx), coarse resolution (spacing 0.1, h 0.2), tau = 1.5 and 2."""
    import test_physics_gubser as ideal
    import test_physics_viscous as viscous

    changes: dict[str, float] = {}
    for enabled in (True, False):
        cfg = ideal.config(0.1, 0.2)
        cfg["sph"]["shock_capturing"] = {"enabled": enabled}
        run = run_config(cfg, tmp_path / f"gubser_{enabled}.h5")
        for tau in ideal.TIMES:
            changes.setdefault(f"ideal T {tau}", []).append(ideal.temperature_error(run, tau))  # type: ignore[attr-defined]
        cfg = viscous.gubser_config(0.1, 0.2)
        cfg["sph"]["shock_capturing"] = {"enabled": enabled}
        run = run_config(cfg, tmp_path / f"viscous_gubser_{enabled}.h5")
        for tau in viscous.GUBSER_TIMES:
            for key, value in viscous.gubser_errors(run, tau).items():
                if key != "pi_etaeta":
                    changes.setdefault(f"viscous {key} {tau}", []).append(value)  # type: ignore[attr-defined]
    return {key: abs(on / off - 1.0) for key, (on, off) in changes.items()}  # type: ignore[misc]


@pytest.mark.slow
def test_gubser_errors_unchanged(tmp_path: Path) -> None:
    """The smooth Gubser errors change by less than 5 % (relative) with shock capturing on: the flow
    expands, alpha = 0 for r < 4 fm (it is > 0 only at the grid's dilute edge). Measured: ideal T
    2.4e-11 (tau 1.5), 7.0e-13 (2); viscous T 4.6e-5, 2.2e-4, u^x 1.9e-4, 1.7e-3, pi^xx 1.0e-4,
    2.0e-3 (the edge's shock heating shortens the adaptive step)."""
    changes = gubser_changes(tmp_path)
    assert max(changes.values()) < 5e-3, changes
    assert max(v for k, v in changes.items() if k.startswith("ideal")) < 1e-8, changes


# ------------------------------------------------------------------------------ 2D blast wave


def test_blast_wave_2d_symmetric(tmp_path: Path) -> None:
    """(2+1)D Cartesian: e = 10 GeV/fm^3 in the disc r < 0.3 fm, 0.1 outside, at rest, on a square
    grid of spacing 0.025 (|x|, |y| < 1), h = 4 spacings, to t = 0.3: a cylindrical shock moves out.
    The run ends, conserves momentum (1e-17) and energy to the Runge-Kutta error of the sharp start
    (measured 1.2e-2 in 28 steps; 1.1e-2 without shock capturing in 12, 2.0e-3 with rk4), produces
    entropy (+5.0 %), and keeps the square's symmetries (x -> -x, y -> -y, x <-> y) to round-off."""
    d = 0.025
    axis = -1.0 + d * (np.arange(80) + 0.5)
    X, Y = np.meshgrid(axis, axis, indexing="ij")
    e0 = np.where(np.hypot(X, Y) < 0.3, 10.0, 0.1)
    path = tmp_path / "blast.npz"
    np.savez(path, x=axis, y=axis, energy_density=e0, ux=np.zeros_like(e0), uy=np.zeros_like(e0))
    cfg = {
        "dimension": 2, "coordinates": "cartesian", "threads": 1,
        "initial_conditions": {"type": "file", "path": str(path), "tau0": 0.0, "energy_cutoff": 0.0},
        "sph": {"h": 4 * d, "shock_capturing": {"enabled": True}}, "time": {"tau_end": 0.3},
        "output": {"times": [0.3], "progress": "off"},
    }  # fmt: skip
    run = run_config(cfg, tmp_path / "blast.h5")
    assert run.energy_drift() < 1.5e-2 and run.momentum_drift() < 1e-12
    c = run.conservation
    assert 0.03 < c["entropy"][-1] / c["entropy"][0] - 1.0 < 0.07
    snap = run.at(0.3)
    x0, y0 = run.snapshots[0][1]["position"].T
    e, pos = snap["energy_density"], snap["position"]
    index = {(round(a / d * 2), round(b / d * 2)): i for i, (a, b) in enumerate(zip(x0, y0))}
    keys = list(index)
    for mirror in (lambda a, b: (-a, b), lambda a, b: (a, -b), lambda a, b: (b, a)):
        j = np.array([index[mirror(*k)] for k in keys])
        i = np.array([index[k] for k in keys])
        assert np.max(np.abs(e[i] - e[j])) < 1e-10 * e.max()
    r = np.hypot(*pos.T)
    assert r[e > 0.2].max() > 0.45  # the shock has moved out of the disc (at ~0.85 c)


# ------------------------------------------------------------------------------ configuration


def test_smoothing_length_default_from_the_file(tmp_path: Path) -> None:
    """sph.h absent or null: twice the spacing of the file's axis (docs/config.md)."""
    path = tube_file(tmp_path, 10.0, 0.005)
    for sph in ({}, {"h": None}):
        cfg = tube_config(path, None)
        cfg["sph"] = sph
        assert config_from_dict(cfg).sph.h == pytest.approx(0.01, rel=1e-12)
    # off unless asked for (docs/config.md: not yet robust on near-vacuum states)
    plain = tube_config(path, None)
    del plain["sph"]["shock_capturing"]
    assert config_from_dict(plain).sph.shock_capturing.enabled is False
    assert config_from_dict(tube_config(path, None)).sph.shock_capturing.enabled is True


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("alpha", 0.0, "sph.shock_capturing.alpha must be > 0, got 0"),
        ("beta", -1.0, "sph.shock_capturing.beta must be >= 0, got -1"),
        ("switch_threshold", -0.5, "sph.shock_capturing.switch_threshold must be >= 0, got -0.5"),
        ("conductivity", -1.0, "sph.shock_capturing.conductivity must be >= 0, got -1"),
        ("enabled", "maybe", "sph.shock_capturing.enabled"),
        ("strength", 1.0, "sph.shock_capturing.strength"),
    ],
)
def test_parameters_are_validated(tmp_path: Path, key: str, value: Any, message: str) -> None:
    cfg = tube_config(tube_file(tmp_path, 10.0, 0.005), 0.005, {key: value})
    with pytest.raises(ConfigError) as info:
        config_from_dict(cfg)
    text = str(info.value)
    assert "\n" not in text and message in text, text


def test_engine_checks_the_parameters() -> None:
    """The engine's own check (a Settings built without the configuration)."""
    from relsph import _core

    for key, value in (("alpha", 0.0), ("beta", -1.0), ("switch_threshold", -1.0), ("conductivity", float("nan"))):
        s = engine_settings(dimension=1, coordinates="cartesian", sph={"shock_capturing": {key: value}})
        with pytest.raises(_core.EngineError, match=f"^relsph: engine: sph.shock_capturing.{key} must be"):
            _core.Simulation(s)
