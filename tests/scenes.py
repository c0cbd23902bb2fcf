"""Scenes shared by the test layers (tests/conftest.py puts this folder on sys.path): lumpy
initial states made by the tests themselves (white noise, a TRENTo-model event in TRENTo's HDF5
layout) with the configurations that run them, and a charged (1+1)D Bjorken run on a given EoS.
The tests that use them say what they measure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

VISCOUS = {"shear": {"model": "constant", "eta_over_s": 0.2}, "initial": "zero"}


def white_noise(tmp_path: Path, seed: int, power: float, dimension: int = 2, n: int = 21) -> Path:
    """e = 5 U^power GeV/fm^3 with U uniform on [0, 1) independently per cell (white noise; power
    4 puts a quarter of the cells below 5e-3 of the peak), n cells of 0.2 fm per transverse axis
    (and 0.2 in eta in (3+1)D)."""
    rng = np.random.default_rng(seed)
    axis = np.linspace(-2.0, 2.0, n)
    axes = {"x": axis, "y": axis} if dimension == 2 else {"x": axis, "y": axis, "eta": np.linspace(-1.0, 1.0, n)}
    path = tmp_path / f"noise_{seed}_{dimension}d.npz"
    np.savez(path, energy_density=5.0 * rng.random((n,) * dimension) ** power, **axes)
    return path


def grid_run(path: Path, tau_end: float, hydro: Any = None, dimension: int = 2, **over: Any) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "dimension": dimension,
        "coordinates": "milne",
        "threads": 1,
        "initial_conditions": {"type": "file", "path": str(path), "tau0": 1.0, "energy_cutoff": 0.0},
        "time": {"tau_end": tau_end},
        "output": {"times": [tau_end], "progress": "off"},
    }
    if hydro is not None:
        cfg["hydro"] = hydro
    cfg.update(over)
    return cfg


def trento_event(tmp_path: Path, seed: int = 1) -> Path:
    """A Pb+Pb event at b = 10 fm from the built-in TRENTo-model generator, on TRENTo's grid of
    0.4 fm steps on |x|, |y| < 5 fm, normalisation 20 (s in 1/fm^3), in TRENTo's HDF5 layout."""
    from relsph.ic.glauber import GlauberParameters, event_seed, generate_event, write_events

    params = GlauberParameters(grid_max=5.0, grid_step=0.4, normalisation=20.0)
    event = generate_event(params, event_seed(seed, 0), b=10.0)
    return write_events(tmp_path / f"trento_{seed}.h5", [event], params, {})


def trento_run(path: Path, tau_end: float, hydro: Any = None, buffer: bool = False) -> dict[str, Any]:
    cfg = grid_run(path, tau_end, hydro)
    cfg["initial_conditions"] = {
        "type": "trento", "path": str(path), "grid_spacing": 0.4, "grid_max": 5.0, "tau0": 0.6,
        "energy_cutoff": 0.01, "buffer": {"enabled": buffer},
    }
    return cfg


def lattice_bjorken(eos: Any, T0: float, mu_over_T: float, tau_end: float = 1.6, dt: float | None = None,
                    integrator: str | None = None) -> tuple[Any, dict, dict]:
    """(1+1)D Milne with baryon charge on the given EoS: 41 particles of 0.05 in |eta| <= 1,
    T = T0 (1 + 0.3 cos(pi eta)) (so there is longitudinal flow), mu_B = mu_over_T T, from
    tau = 0.6 fm/c, adaptive step unless ``dt`` is given (``integrator``: the engine's default
    unless given). Returns (sim, conservation at the start, at the end)."""
    from hydro_run import engine_settings
    from relsph import _core

    time = {key: value for key, value in (("dt", dt), ("integrator", integrator)) if value is not None}
    s = engine_settings(dimension=1, coordinates="milne", tau0=0.6, threads=1, sph={"h_eta": 0.1}, time=time,
                        hydro={"charges": ["B"]})
    sim = _core.Simulation(s, eos)
    eta = np.arange(-1.0, 1.0 + 1e-9, 0.05)
    n = eta.size
    T = T0 * (1.0 + 0.3 * np.cos(np.pi * eta))
    charges = np.column_stack([mu_over_T * T, np.zeros(n), np.zeros(n)])
    sim.initialise(eta[:, None], np.zeros((n, 1)), np.full(n, 0.05), "temperature", T,
                   charge_field="chemical_potential", charges=charges)  # fmt: skip
    first = sim.conservation()
    sim.advance(tau_end)
    return sim, first, sim.conservation()


def energy_change(first: dict, last: dict) -> float:
    return float((last["energy"] + last["longitudinal_work"]) / (first["energy"] + first["longitudinal_work"]) - 1)


def iccing_event(tmp_path: Path, seed: int = 1, step: float = 0.4, half_width: float = 6.0) -> Path:
    """An ICCING-format file (x y e rhoB rhoS rhoQ, (2+1)D, at tau0): 40 Gaussian hot spots of
    width 0.5 fm, gamma-distributed weights (peak e ~ 30 GeV/fm^3), and 150 q-qbar-like pairs of
    opposite charge densities (B = 1/3, Q = 2/3 of the quark's, S = -1 for half of them; width
    0.3 fm, pair separation ~0.4 fm, ~0.3/fm^3), damped by e/(e + 1 GeV/fm^3) so that cold
    cells carry little charge, as ICCING's charges sit where the gluons split; net B, S, Q near
    zero. Cells with e > 1e-6 GeV/fm^3 are written."""
    rng = np.random.default_rng(seed)
    axis = np.arange(-half_width, half_width + 1e-9, step)
    X, Y = np.meshgrid(axis, axis, indexing="ij")
    e = np.zeros_like(X)
    for _ in range(40):
        cx, cy = rng.normal(0.0, 2.5, 2)
        e += rng.gamma(1.0, 8.0) * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * 0.5**2))
    rho = np.zeros((3,) + X.shape)
    for _ in range(150):
        cx, cy = rng.normal(0.0, 2.5, 2)
        d = rng.normal(0.0, 0.2, 2)
        amplitude, strange = 0.3 * rng.choice([-1.0, 1.0]), rng.choice([0.0, 1.0])
        for sign in (1.0, -1.0):
            g = sign * amplitude * np.exp(-((X - cx - sign * d[0]) ** 2 + (Y - cy - sign * d[1]) ** 2) / (2 * 0.3**2))
            rho += np.stack([g / 3.0, -strange * g, 2.0 * g / 3.0])
    rho *= e / (e + 1.0)
    keep = e > 1e-6
    path = tmp_path / f"iccing_{seed}.dat"
    rows = np.stack([X[keep], Y[keep], e[keep], rho[0][keep], rho[1][keep], rho[2][keep]], axis=1)
    text = [f"0 {step} {step} 0 {axis[0]} {axis[0]}"] + [" ".join(f"{v:.10e}" for v in r) for r in rows]
    path.write_text("\n".join(text) + "\n", encoding="utf-8")
    return path


def iccing_config(path: Path) -> dict[str, Any]:
    """An ICCING-format file run as a user would: viscous (eta/s 0.2), lattice EoS, hydro.charges
    B, S, Q, to freeze-out at 0.15 GeV, every other key at its default (one thread)."""
    return {
        "dimension": 2, "coordinates": "milne", "threads": 1,
        "initial_conditions": {"type": "ccake", "file": str(path), "tau0": 0.6, "energy_cutoff": 1e-7},
        "eos": {"type": "lattice"},
        "hydro": {"charges": ["B", "S", "Q"], "shear": {"model": "constant", "eta_over_s": 0.2}},
        "freezeout": {"temperature": 0.15, "stop_when_frozen": True},
        "time": {"tau_end": 30.0},
        "output": {"times": [2.0], "progress": "off"},
    }  # fmt: skip
