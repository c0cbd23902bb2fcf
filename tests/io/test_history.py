"""The hydro history (output.history_every), relsph.analysis.Medium and ``relsph export
music-history``, against ideal Gubser flow (docs/physics.md §10.1; tests/analytic/gubser.py).

The run: (2+1)D Milne, q = 1/fm, T_hat = 1.2, spacing 0.1 fm, h = 0.2 fm, tau 1 -> 1.5 fm/c,
history every 4th (adaptive) step. Measured at 200 random points per time, |x|, |y| <= 2.5 fm,
any eta_s: |T/T_Gubser - 1| <= 0.49 % at tau0 (the SPH interpolation alone), <= 0.85 % between
stored steps (tau = 1.1: linear time interpolation over a 0.22 fm/c gap adds ~0.4 %);
|u^x - u^x_Gubser| <= 0.020, |u^tau - u^tau_Gubser| <= 0.017. The particles' own T error at the
stored steps is the run's discretisation error they are compared with: <= 0.41 % here."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from analytic import gubser
from relsph.analysis import HistoryError, Medium, read_music_history, write_music_history
from relsph.config import config_from_dict
from relsph.output import HISTORY_FIELDS
from relsph.run import run_simulation

Q, T_HAT = 1.0, 1.2


def gubser_config(history_every: int | None = 4) -> dict:
    return {
        "dimension": 2,
        "coordinates": "milne",
        "threads": 1,
        "initial_conditions": {"type": "gubser", "q": Q, "T_hat": T_HAT, "extent": 4.0, "spacing": 0.1, "tau0": 1.0},
        "sph": {"h": 0.2},
        "time": {"tau_end": 1.5},
        "output": {"history_every": history_every, "progress": "off"},
    }


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("history") / "gubser.h5"
    run_simulation(config_from_dict(gubser_config()), output=path, progress=False)
    return path


def analytic(tau: float, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r = np.hypot(x, y)
    ur = gubser.radial_velocity(tau, r, Q)
    return gubser.temperature(tau, r, Q, T_HAT), ur * x / np.where(r > 0, r, 1.0), np.sqrt(1 + ur**2)


def test_history_steps_are_stored(run: Path) -> None:
    with h5py.File(run) as f:
        groups = [f["history"][k] for k in sorted(f["history"])]
        steps = [int(g.attrs["step"]) for g in groups]
        total = int(f["run"].attrs["steps"])
        assert steps[0] == 0 and steps[-1] == total
        assert all(s % 4 == 0 for s in steps[:-1]) and steps[:-1] == list(range(0, total, 4))
        assert float(groups[-1].attrs["tau"]) == pytest.approx(1.5)
        assert set(groups[1]) == {k for k in HISTORY_FIELDS if k in f["snapshots/0000"]}
        # the history's last step is the final snapshot, value for value
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        np.testing.assert_array_equal(groups[-1]["temperature"][()], last["temperature"][()])
        assert groups[-1]["position"].attrs["columns"] == "x, y"
        # the run's own discretisation error at the stored steps
        for g in groups:
            x, y = g["position"][()].T
            m = np.hypot(x, y) <= 2.5
            T_ref, _, _ = analytic(float(g.attrs["tau"]), x[m], y[m])
            assert np.max(np.abs(g["temperature"][()][m] / T_ref - 1)) < 5e-3  # measured 0.41 %


@pytest.mark.parametrize(("tau", "t_tol"), [(1.0, 6e-3), (1.1, 1e-2), (1.237, 1e-2), (1.5, 6e-3)])
def test_medium_matches_gubser_at_arbitrary_points(run: Path, tau: float, t_tol: float) -> None:
    medium = Medium(run)
    rng = np.random.default_rng(int(tau * 1000))
    x, y, eta = rng.uniform(-2.5, 2.5, 200), rng.uniform(-2.5, 2.5, 200), rng.uniform(-1, 1, 200)
    state = medium.at(tau, x, y, eta)
    T_ref, ux_ref, ut_ref = analytic(tau, x, y)
    assert np.max(np.abs(state.temperature / T_ref - 1)) < t_tol
    assert np.max(np.abs(state.u[:, 1] - ux_ref)) < 0.025
    assert np.max(np.abs(state.u[:, 0] - ut_ref)) < 0.022
    assert np.all(state.u[:, 3] == 0.0)  # boost invariant: no u^eta
    # conformal EoS: e = 3P, and the state is a 2-D array of the points' shape
    np.testing.assert_allclose(state.energy_density, 3 * state.pressure, rtol=1e-12)
    grid = medium.at(tau, x.reshape(20, 10), y.reshape(20, 10))
    assert grid.temperature.shape == (20, 10) and grid.u.shape == (20, 10, 4)


def test_time_interpolation_is_linear_between_stored_steps(run: Path) -> None:
    medium = Medium(run)
    t0, t1 = medium.taus[1], medium.taus[2]
    x, y = np.array([0.3, -1.2]), np.array([0.7, 0.1])
    a, b = medium.at(t0, x, y), medium.at(t1, x, y)
    mid = medium.at(0.25 * t0 + 0.75 * t1, x, y)
    np.testing.assert_allclose(mid.temperature, 0.25 * a.temperature + 0.75 * b.temperature, rtol=1e-12)
    np.testing.assert_allclose(mid.u[:, 1:3], 0.25 * a.u[:, 1:3] + 0.75 * b.u[:, 1:3], rtol=1e-12)


def test_one_line_errors(run: Path, tmp_path: Path) -> None:
    medium = Medium(run)
    with pytest.raises(HistoryError, match=r"^relsph: history: point \(x, y, eta\) = \(20, 0, 0\) at tau = 1.2 fm/c is outside the fluid"):
        medium.at(1.2, [0.0, 20.0], [0.0, 0.0])
    assert np.isnan(medium.at(1.2, [0.0, 20.0], 0.0, outside="nan").temperature[1])
    with pytest.raises(HistoryError, match=r"tau = 2 fm/c is outside the stored history \[1, 1.5\] fm/c"):
        medium.at(2.0, 0.0, 0.0)
    plain = tmp_path / "plain.h5"
    run_simulation(config_from_dict(gubser_config(None) | {"time": {"tau_end": 1.05}}), output=plain, progress=False)
    with pytest.raises(HistoryError, match=r"has no stored history steps \(run with output.history_every: N\)"):
        Medium(plain)
    proc = subprocess.run(
        [sys.executable, "-m", "relsph", "export", "music-history", str(plain), str(tmp_path / "e.dat"), "--dx", "0.5", "--dtau", "0.1"],
        capture_output=True, text=True, encoding="utf-8"
    )  # fmt: skip
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert proc.stderr.startswith("relsph: history:") and "no stored history steps" in proc.stderr


def _music_reader_value(header: dict, cells: np.ndarray, tau: float, x: float, y: float, col: int) -> float:
    """Trilinear (x, y, tau) interpolation as MUSIC's Hydroinfo_MUSIC::getHydroValues does for a
    boost-invariant file: cells indexed by (itau, ieta, iy, ix), missing cells zero."""
    nx, ny = int(header["nx"]), int(header["ny"])
    table = {(int(c[0]), int(c[2]), int(c[1])): c for c in cells}
    itau = int((tau - header["tau0"]) / header["dtau"] + 1e-4)
    ix = int((abs(header["xmin"]) + x) / header["dx"] + 1e-4)
    iy = int((abs(header["ymin"]) + y) / header["dy"] + 1e-4)
    ft = (tau - header["tau0"]) / header["dtau"] - itau
    fx = (x - (ix * header["dx"] - abs(header["xmin"]))) / header["dx"]
    fy = (y - (iy * header["dy"] - abs(header["ymin"]))) / header["dy"]
    value = 0.0
    for a, wt in ((0, 1 - ft), (1, ft)):
        for b, wy in ((0, 1 - fy), (1, fy)):
            for c, wx in ((0, 1 - fx), (1, fx)):
                cell = table.get((itau + a, min(iy + b, ny - 1), min(ix + c, nx - 1)))
                value += wt * wy * wx * (cell[col] if cell is not None else 0.0)
    return value


def test_music_history_layout_and_values(run: Path, tmp_path: Path) -> None:
    out = tmp_path / "evolution_all_xyeta.dat"
    proc = subprocess.run(
        [sys.executable, "-m", "relsph", "export", "music-history", str(run), str(out), "--dx", "0.25", "--dtau", "0.1",
         "--x-max", "3"],
        capture_output=True, text=True, encoding="utf-8"
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    header, cells = read_music_history(out)
    assert [header[k] for k in ("tau0", "nx", "dx", "xmin", "ny", "dy", "ymin", "neta", "etamin")] == [
        1.0, 25, 0.25, -3.0, 25, 0.25, -3.0, 1, 0.0]
    assert header["dtau"] == pytest.approx(0.1)
    assert [header[k] for k in ("turn_on_rhob", "turn_on_shear", "turn_on_bulk", "turn_on_diff", "nVar_per_cell")] == [
        0, 0, 0, 0, 11]
    assert out.stat().st_size == 4 * (16 + 11 * cells.shape[0])
    assert cells.shape[0] == 6 * 25 * 25  # every cell of the 6 times is inside the fluid
    assert set(np.unique(cells[:, 0])) == set(range(6))
    np.testing.assert_array_equal(cells[:, 7], np.float32(1 / 3))  # c_s^2 of the conformal EoS
    np.testing.assert_array_equal(cells[:, 10], 0.0)  # u^z at eta_s = 0
    # a cell holds Medium's value at its grid point (float32)
    medium = Medium(run)
    row = cells[(cells[:, 0] == 3) & (cells[:, 1] == 14) & (cells[:, 2] == 9)][0]
    state = medium.at(1.3, -3.0 + 14 * 0.25, -3.0 + 9 * 0.25)
    assert row[6] == pytest.approx(float(state.temperature), rel=1e-6)
    assert row[8] == pytest.approx(float(state.u[1]), rel=1e-6, abs=1e-7)
    # read as MUSIC's reader interpolates: Gubser's T at off-grid points and times
    for tau, x, y in ((1.13, 0.41, -0.77), (1.38, -1.9, 1.26), (1.05, 2.2, 0.3)):
        T_ref, ux_ref, _ = analytic(tau, np.array([x]), np.array([y]))
        assert _music_reader_value(header, cells, tau, x, y, 6) == pytest.approx(float(T_ref[0]), rel=1.5e-2)
        assert abs(_music_reader_value(header, cells, tau, x, y, 8) - float(ux_ref[0])) < 0.03


def test_music_history_rejects_bad_steps(run: Path, tmp_path: Path) -> None:
    with pytest.raises(HistoryError, match=r"--dx must be > 0, got -1"):
        write_music_history(run, tmp_path / "x.dat", dx=-1.0, dtau=0.1)


def test_lrf_shear_inverts_a_boost() -> None:
    from relsph.analysis.history import _lrf_shear

    rng = np.random.default_rng(3)
    n = 5
    u = np.zeros((n, 4))
    u[:, 1:] = rng.normal(0, 0.8, (n, 3))
    u[:, 0] = np.sqrt(1 + np.sum(u[:, 1:] ** 2, axis=1))
    rest = np.zeros((n, 4, 4))
    a = rng.normal(size=(n, 3, 3))
    rest[:, 1:, 1:] = a + a.transpose(0, 2, 1)  # symmetric, spatial in the rest frame
    # rest frame -> Milne tetrad: the boost by +v
    boost = np.zeros((n, 4, 4))
    boost[:, 0, 0] = u[:, 0]
    boost[:, 0, 1:] = u[:, 1:]
    boost[:, 1:, 0] = u[:, 1:]
    boost[:, 1:, 1:] = np.eye(3) + u[:, 1:, None] * u[:, None, 1:] / (1 + u[:, 0])[:, None, None]
    lab = np.einsum("nab,nbc,ndc->nad", boost, rest, boost)
    np.testing.assert_allclose(np.einsum("nab,nb->na", lab, u * [1, -1, -1, -1]), 0.0, atol=1e-12)  # u_mu pi^{mu nu} = 0
    iu = np.triu_indices(4)
    got = _lrf_shear(lab[:, iu[0], iu[1]], u)
    want = np.stack([rest[:, 1, 1], rest[:, 1, 2], rest[:, 1, 3], rest[:, 2, 2], rest[:, 2, 3]], axis=1)
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_music_history_viscous_columns(tmp_path: Path) -> None:
    cfg = gubser_config(2)
    cfg["time"] = {"tau_end": 1.1}
    cfg["hydro"] = {"shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"}}
    path = tmp_path / "visc.h5"
    run_simulation(config_from_dict(cfg), output=path, progress=False)
    header = write_music_history(path, tmp_path / "e.dat", dx=0.5, dtau=0.05, x_max=2.0)
    h, cells = read_music_history(tmp_path / "e.dat")
    assert (h["turn_on_shear"], h["turn_on_bulk"], h["nVar_per_cell"]) == (1, 0, 16)
    assert cells.shape == (header["cells"], 16) and header["ntau"] == 3
    w = cells[:, 11:16]
    assert np.all(np.isfinite(w)) and np.max(np.abs(w)) > 1e-3  # a viscous Gubser flow has shear
    medium = Medium(path)
    row = cells[(cells[:, 0] == 2) & (cells[:, 1] == 6) & (cells[:, 2] == 3)][0]
    state = medium.at(1.1, -2.0 + 6 * 0.5, -2.0 + 3 * 0.5)
    from relsph.analysis.history import _lrf_shear

    want = _lrf_shear(state.shear_stress[None], state.u[None])[0] / (state.energy_density + state.pressure)
    np.testing.assert_allclose(row[11:16], want, rtol=1e-5, atol=1e-7)
    # the ideal columns only with ideal=True
    write_music_history(path, tmp_path / "i.dat", dx=0.5, dtau=0.05, x_max=2.0, viscous=False)
    h2, cells2 = read_music_history(tmp_path / "i.dat")
    assert h2["nVar_per_cell"] == 11 and h2["turn_on_shear"] == 0
    np.testing.assert_array_equal(cells2, cells[:, :11])
