"""Pre-equilibrium free streaming (initial_conditions.free_streaming; docs/initial_conditions.md,
"Free streaming"): the Gaussian closed form, the conformal conditions, Landau matching with the
lattice EoS, the hand-over to the engine, and the errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.special import i0e, i1e, ive

from relsph.config import ConfigError, config_from_dict
from relsph.ic import InitialConditionError, build_initial_conditions
from relsph.ic.free_streaming import equilibrium_pressure, free_stream

N, STEP = 80, 0.2
HALF = N * STEP / 2
AMPLITUDE, SIGMA = 12.0, 1.5  # dE/deta d^2x at the centre [GeV/fm^2], Gaussian width [fm]


def centres() -> np.ndarray:
    return -HALF + (np.arange(N) + 0.5) * STEP


def gaussian(shift: float = 0.0) -> np.ndarray:
    X, Y = np.meshgrid(centres(), centres())  # [iy, ix]
    return AMPLITUDE * np.exp(-((X - shift) ** 2 + Y**2) / (2 * SIGMA**2))


def closed_form(r: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """e(tau, r) and u^r of a Gaussian f0 = A exp(-r^2/2 sigma^2) streamed to tau (the angular
    averages of docs/initial_conditions.md: T^{tau tau} = (A/tau) exp(-(r^2+tau^2)/2 sigma^2) I0(z),
    T^{tau r} = .. I1(z), T^{rr} = .. (I0 + I2)/2, z = r tau / sigma^2; Landau matching in (tau, r))."""
    z = r * tau / SIGMA**2
    a = AMPLITUDE / tau * np.exp(-((r - tau) ** 2) / (2 * SIGMA**2))  # the scaled Bessels carry e^-z
    t00, t0r, trr = a * i0e(z), a * i1e(z), a * (i0e(z) + ive(2, z)) / 2
    e = (t00 - trr) / 2 + np.sqrt(((t00 + trr) / 2) ** 2 - t0r**2)
    v = np.divide(t00 - e, t0r, out=np.zeros_like(e), where=t0r > 0)
    return e, v / np.sqrt(1 - v**2)


def conformal(e: Any) -> np.ndarray:
    return np.asarray(e) / 3.0


@pytest.mark.parametrize("tau", [0.4, 1.0, 2.0])
def test_gaussian_closed_form(tau: float) -> None:
    fs = free_stream(gaussian(), HALF, tau, conformal)
    X, Y = np.meshgrid(centres(), centres())
    r = np.hypot(X, Y)
    e, ur = closed_form(r, tau)
    inside = r < HALF - tau - 3 * STEP
    assert np.max(np.abs(fs.energy_density - e)[inside]) < 1e-4 * e.max()
    # the centre: e(tau, 0) = (A/tau) exp(-tau^2 / 2 sigma^2)
    centre = AMPLITUDE / tau * np.exp(-(tau**2 + 2 * (STEP / 2) ** 2) / (2 * SIGMA**2))
    assert fs.energy_density[N // 2, N // 2] == pytest.approx(closed_form(np.array([STEP / np.sqrt(2)]), tau)[0][0], rel=1e-4)
    assert fs.energy_density[N // 2, N // 2] == pytest.approx(centre, rel=2e-3)  # z ~ 0.1: I0 ~ 1
    radial = (fs.u[..., 0] * X + fs.u[..., 1] * Y) / np.where(r > 0, r, 1)
    assert np.max(np.abs(radial - ur)[inside]) < 1e-4
    azimuthal = (fs.u[..., 1] * X - fs.u[..., 0] * Y) / np.where(r > 0, r, 1)
    assert np.max(np.abs(azimuthal)[inside]) < 1e-4  # none but the quadrature's
    # dE/deta = tau * integral of T^{tau tau} is conserved from tau = 0+ (no longitudinal work)
    # (to 1e-4 at tau = 2: the tail beyond the grid edge streams in from outside, where it is 0)
    assert tau * fs.Tuv[..., 0, 0].sum() == pytest.approx(gaussian().sum(), rel=1e-4 if tau > 1 else 1e-6)


def test_conformal_conditions_and_transversality() -> None:
    fs = free_stream(gaussian(0.7), HALF, 1.0, conformal)
    e, pi, Pi = fs.energy_density, fs.shear_stress, fs.bulk_pressure
    live = e > 1e-6 * e.max()
    # T^mu_mu = 0 <=> P + Pi = e/3: Pi = 0 for P = e/3 (to the quadrature)
    assert np.max(np.abs(Pi[live]) / e[live]) < 1e-10
    trace = pi[..., 0] - pi[..., 4] - pi[..., 7] - pi[..., 9]
    assert np.max(np.abs(trace[live])) < 1e-10 * e.max()
    assert np.allclose(pi[..., 9], -e / 3, rtol=0, atol=1e-10 * e.max())  # T^{eta eta} = 0
    assert np.all(pi[..., [3, 6, 8]] == 0.0)  # no eta components off the diagonal
    u0 = np.sqrt(1 + np.sum(fs.u**2, axis=-1))
    ux, uy = fs.u[..., 0], fs.u[..., 1]
    for row in ((0, 1, 2), (1, 4, 5), (2, 5, 7)):  # u_mu pi^{mu nu} = 0 for nu = tau, x, y
        t = u0 * pi[..., row[0]] - ux * pi[..., row[1]] - uy * pi[..., row[2]]
        assert np.max(np.abs(t[live])) < 1e-8 * e.max()
    # the shear stress is large: free streaming is far from equilibrium (P_L = 0)
    assert np.max(np.abs(pi[..., 9][live]) / (4 * e[live] / 3)) == pytest.approx(0.25, rel=1e-9)


def test_lattice_bulk_pressure_from_landau_matching(tmp_path: Path) -> None:
    cfg = config_from_dict({"eos": {"type": "lattice"}, "initial_conditions": {"type": "bjorken"},
                            "dimension": 1})  # fmt: skip
    pressure = equilibrium_pressure(cfg.eos)
    fs = free_stream(gaussian(), HALF, 0.8, pressure)
    e, Pi = fs.energy_density, fs.bulk_pressure
    live = e > 1e-3
    from relsph.eos import engine_eos

    eos = engine_eos(cfg.eos, charged=False)
    z = np.zeros(int(live.sum()))
    p_lattice = eos.from_densities(e[live], z, z, z)["pressure"]
    assert np.allclose(Pi[live], e[live] / 3 - p_lattice, rtol=1e-9, atol=1e-12)
    # the lattice EoS is softer than e/3: Pi > 0 and of order of the conformal breaking
    assert np.all(Pi[live] > 0)
    centre = int(np.argmax(e[live]))
    assert 0.02 < Pi[live][centre] / p_lattice[centre] < 0.5
    assert np.allclose(fs.shear_stress[..., 9], -(pressure(e) + Pi), atol=1e-12)


def write_text_grid(path: Path, grid: np.ndarray) -> Path:
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(f"# event 0\n# mult = {STEP**2 * grid.sum():.10g}\n")
        np.savetxt(fh, grid, fmt="%.10e")
    return path


def trento_config(tmp_path: Path, **ic: Any) -> dict[str, Any]:
    write_text_grid(tmp_path / "g.dat", gaussian(0.5) / AMPLITUDE)
    section = {"type": "trento", "path": "g.dat", "grid_spacing": STEP, "normalisation": AMPLITUDE,
               "interpretation": "energy_density", "energy_cutoff": 1e-3,
               "free_streaming": {"tau_fs": 0.5}, **ic}  # fmt: skip
    return {
        "initial_conditions": section,
        "hydro": {"shear": {"model": "constant", "eta_over_s": 0.2}},
        "time": {"tau_end": 0.52, "dt": 0.005},
        "output": {"times": None},
    }


def test_trento_free_streaming_hands_the_state_to_the_engine(tmp_path: Path, run_hydro: Any) -> None:
    d = trento_config(tmp_path)
    cfg = config_from_dict(d, base_dir=tmp_path)
    assert cfg.initial_conditions.tau0 == 0.5
    assert cfg.viscous_initialisation() == "analytic"
    state = build_initial_conditions(cfg)
    fs = free_stream(gaussian(0.5), HALF, 0.5, conformal)
    total = 0.5 * STEP**2 * fs.Tuv[..., 0, 0].sum()  # dE/deta, = sum of the initial profile
    assert total == pytest.approx(STEP**2 * gaussian(0.5).sum(), rel=1e-6)
    assert state.shear_stress is not None and state.bulk_pressure is not None
    assert np.max(np.abs(state.bulk_pressure)) < 1e-10 * state.values.max()
    d["initial_conditions"]["path"] = str(tmp_path / "g.dat")
    run = run_hydro(d)
    first = run.snapshots[0][1]
    # the engine starts from the matched state: pi^{eta eta} = -e/3, and the energy per unit
    # rapidity tau * sum T^{tau tau} dx dy is dE/deta of the profile (cells above the cutoff)
    kept = state.values > 1e-3
    assert np.allclose(first["shear_stress"][:, 9], -first["energy_density"] / 3, rtol=1e-6, atol=1e-9)
    assert run.conservation["energy"][0] == pytest.approx(total, rel=2e-3)
    assert kept.all()
    assert run.result.status == "ok"


@pytest.mark.parametrize(
    ("ic", "message"),
    [
        ({"free_streaming": {"tau_fs": 0.0}}, r"initial_conditions.free_streaming.tau_fs"),
        ({"free_streaming": {"tau_fs": -1.0}}, r"initial_conditions.free_streaming.tau_fs"),
        ({"free_streaming": {}}, r"initial_conditions.free_streaming.tau_fs"),
        ({"free_streaming": {"tau_fs": 0.5, "tau": 1}}, r"initial_conditions.free_streaming.tau"),
        ({"interpretation": "entropy_density"}, r"free_streaming needs initial_conditions.interpretation energy_density"),
        ({"tau0": 0.6}, r"tau_fs \(0.5\) must equal initial_conditions.tau0 \(0.6\)"),
        ({"free_streaming": {"tau_fs": 9.0}}, r"tau_fs: 9 fm/c is not smaller than the grid's half-width 8 fm"),
    ],
)
def test_bad_free_streaming_is_one_line(tmp_path: Path, ic: dict[str, Any], message: str) -> None:
    d = trento_config(tmp_path, **ic)
    d["time"]["tau_end"] = 10.0
    with pytest.raises((ConfigError, InitialConditionError), match=message) as err:
        cfg = config_from_dict(d, base_dir=tmp_path)
        build_initial_conditions(cfg)
    text = str(err.value)
    assert "\n" not in text and text.startswith("relsph: ")


@pytest.mark.parametrize("tau", [0.5, 1.0])
def test_charges_stream_with_the_gaussian_closed_form(tau: float) -> None:
    """Charge profiles dN/deta d^2x at tau = 0+ stream with the same massless particles: N^tau =
    (n0 amplitude/tau) exp(-(r^2+tau^2)/2 sigma^2) I0(r tau/sigma^2) for a Gaussian (the T^{tau tau}
    average), and the particles carry n = N^tau/u^tau (u of the energy's Landau frame). B: 0.1 x
    the energy's Gaussian; S: a negative Gaussian at x = 0.7 fm; Q: none. Bilinear interpolation
    (streamed_density): n within 2e-4 of the peak of the closed form (cubic splines: 1e-4 for e), each
    net charge kept: tau sum N^tau = sum n0 (exactly on a grid that holds the circle; here to the
    2e-7 (tau 0.5) and 1.3e-6 (tau 1) of the tail that streams off the grid)."""
    X, Y = np.meshgrid(centres(), centres())
    charges = np.stack([0.1 * gaussian(), -0.05 * gaussian(0.7), np.zeros((N, N))], axis=-1)
    fs = free_stream(gaussian(), HALF, tau, conformal, charges=charges)
    u_tau = np.sqrt(1.0 + np.sum(fs.u**2, axis=-1))

    def lab(r: np.ndarray, amplitude: float) -> np.ndarray:
        z = r * tau / SIGMA**2
        return amplitude / AMPLITUDE * AMPLITUDE / tau * np.exp(-((r - tau) ** 2) / (2 * SIGMA**2)) * i0e(z)

    r, r_s = np.hypot(X, Y), np.hypot(X - 0.7, Y)
    inside = r < HALF - tau - 3 * STEP
    nB = lab(r, 0.1 * AMPLITUDE) / u_tau
    nS = -lab(r_s, 0.05 * AMPLITUDE) / u_tau
    assert np.max(np.abs(fs.charges[..., 0] - nB)[inside]) < 2e-4 * nB.max()
    assert np.max(np.abs(fs.charges[..., 1] - nS)[inside]) < 2e-4 * np.abs(nS).max()
    assert np.all(fs.charges[..., 2] == 0.0)
    for X_, n0 in ((0, charges[..., 0]), (1, charges[..., 1])):
        N_tau = fs.charges[..., X_] * u_tau
        # (the tail beyond the grid edge, as for the energy above)
        assert tau * N_tau.sum() == pytest.approx(n0.sum(), rel=5e-6)


def test_iccing_file_with_charges_free_streams(tmp_path: Path) -> None:
    """An ICCING file with B, S, Q densities of both signs (tests/scenes.py iccing_event, read as
    dE/deta d^2x and dN/deta d^2x at tau = 0+) free-streamed to 0.5 fm/c: the particles' lab
    charges tau0 n u^tau V reproduce each net charge of the file to the 1e-3 of its sum |rho| dV
    that the cutoff may drop (measured: at most 1.8e-5, the charge in cells whose e fell below
    energy_cutoff)."""
    from scenes import iccing_event

    path = iccing_event(tmp_path)
    rows = np.loadtxt(path, skiprows=1)
    cfg = {"dimension": 2, "coordinates": "milne", "eos": {"type": "lattice"}, "hydro": {"charges": ["B", "S", "Q"]},
           "initial_conditions": {"type": "ccake", "file": str(path), "energy_cutoff": 1e-6, "free_streaming": {"tau_fs": 0.5}}}
    state = build_initial_conditions(config_from_dict(cfg))
    assert state.charge_field == "charge_density" and state.shear_stress is not None
    u_tau = np.sqrt(1.0 + np.sum(state.u**2, axis=1))
    for X in range(3):
        total = 0.5 * np.sum(state.charges[:, X] * u_tau * state.cell_volume)
        scale = np.sum(np.abs(rows[:, 3 + X])) * 0.16
        assert abs(total - np.sum(rows[:, 3 + X]) * 0.16) < 1e-4 * scale
