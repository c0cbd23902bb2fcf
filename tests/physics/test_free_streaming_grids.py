"""Free streaming of the other (2+1)D grid inputs (initial_conditions.free_streaming on ``type:
file`` npz/HDF5 grids and ICCING files; relsph.ic.free_streaming.free_stream_lattice) against the
Gaussian closed form of tests/physics/test_free_streaming.py, and the one-line errors where it cannot
apply (CCAKE hydro states, (3+1)D grids, entropy grids, grids not centred on x = y = 0)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from relsph.config import ConfigError, config_from_dict
from relsph.ic import InitialConditionError, build_initial_conditions
from test_free_streaming import AMPLITUDE, SIGMA, closed_form

STEP = 0.2


def gaussian_grid(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    X, Y = np.meshgrid(x, y, indexing="ij")  # [ix, iy], the npz layout
    return AMPLITUDE * np.exp(-(X**2 + Y**2) / (2 * SIGMA**2))


def file_run(path: Path, tau_fs: float, **ic: Any) -> dict[str, Any]:
    return {
        "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "file", "path": str(path), "energy_cutoff": 1e-8,
                               "free_streaming": {"tau_fs": tau_fs}, **ic},
        "time": {"tau_end": tau_fs + 1.0},
    }  # fmt: skip


def check_closed_form(state: Any, tau: float, r_max: float) -> int:
    """The particles' e and radial u against the closed form inside r < r_max; returns how many."""
    r = np.hypot(state.position[:, 0], state.position[:, 1])
    e, ur = closed_form(r, tau)
    inside = r < r_max
    assert np.max(np.abs(state.values - e)[inside]) < 1e-4 * e.max()
    radial = (state.u[:, 0] * state.position[:, 0] + state.u[:, 1] * state.position[:, 1]) / np.where(r > 0, r, 1)
    assert np.max(np.abs(radial - ur)[inside]) < 1e-4
    return int(inside.sum())


@pytest.mark.parametrize("tau", [0.5, 1.2])
def test_npz_grid_off_centre_matches_the_closed_form(tmp_path: Path, tau: float) -> None:
    """A Gaussian (A = 12 GeV/fm^2, sigma = 1.5 fm) on an npz grid that is neither square nor
    centred (x from -6 to 6.4 fm, y from -5.6 to 6 fm, step 0.2; the tail beyond 3.7 sigma is
    cut): the cells are embedded in a centred square grid with a margin of tau_fs, streamed, and
    the particles inside r < 3 fm (farther than tau from every cut) match the closed form. The
    particles carry the matched pi (pi^{eta eta} = -e/3, traceless) and tau0 = tau_fs."""
    x = np.round(np.arange(-30, 33) * STEP, 10)
    y = np.round(np.arange(-28, 31) * STEP, 10)
    path = tmp_path / "gauss.npz"
    np.savez(path, x=x, y=y, energy_density=gaussian_grid(x, y))
    cfg = config_from_dict(file_run(path, tau))
    assert cfg.initial_conditions.tau0 == tau and cfg.viscous_initialisation() == "none"
    state = build_initial_conditions(cfg)
    assert check_closed_form(state, tau, 3.0) > 650  # pi 3^2 / 0.2^2 = 707 cells
    pi = state.shear_stress
    np.testing.assert_allclose(pi[:, 9], -state.values / 3, rtol=0, atol=1e-10 * AMPLITUDE)
    trace = pi[:, 0] - pi[:, 4] - pi[:, 7] - pi[:, 9]
    assert np.max(np.abs(trace)) < 1e-10 * AMPLITUDE
    # energy streamed beyond the file's cells: particles outside its x range
    assert state.position[:, 0].max() > x.max() + 0.5 * tau
    # hydro.initial auto takes the matched pi (analytic), as for TRENTo events
    visc = config_from_dict({**file_run(path, tau), "hydro": {"shear": {"model": "constant", "eta_over_s": 0.1}}})
    assert visc.viscous_initialisation() == "analytic"


def test_iccing_file_matches_the_closed_form(tmp_path: Path) -> None:
    """The same Gaussian as an ICCING file (x y e rhoB rhoS rhoQ; only the cells above 1e-6 of
    the peak listed, on a grid with half-integer centres): closed form inside r < 3 fm at tau = 0.8."""
    axis = (np.arange(-30, 30) + 0.5) * STEP
    X, Y = np.meshgrid(axis, axis, indexing="ij")
    e = AMPLITUDE * np.exp(-(X**2 + Y**2) / (2 * SIGMA**2))
    keep = e > 1e-6 * AMPLITUDE
    rows = [f"{float(a)!r} {float(b)!r} {float(c)!r} 0 0 0" for a, b, c in zip(X[keep], Y[keep], e[keep])]
    path = tmp_path / "ic.dat"
    path.write_text(f"0 {STEP} {STEP} 0 {axis[0]} {axis[0]}\n" + "\n".join(rows) + "\n", encoding="utf-8")
    cfg = config_from_dict({
        "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "ccake", "file": str(path), "energy_cutoff": 1e-8,
                               "free_streaming": {"tau_fs": 0.8}},
        "time": {"tau_end": 2.0},
        "hydro": {"shear": {"model": "constant", "eta_over_s": 0.1}},
    })  # fmt: skip
    assert cfg.viscous_initialisation() == "analytic"
    state = build_initial_conditions(cfg)
    assert check_closed_form(state, 0.8, 3.0) > 650


def test_where_free_streaming_cannot_apply(tmp_path: Path) -> None:
    x = np.round(np.arange(-10, 11) * STEP, 10)
    path = tmp_path / "g.npz"
    np.savez(path, x=x, y=x, energy_density=gaussian_grid(x, x))
    # a grid whose cell centres are off the centred lattice by a quarter step
    shifted = tmp_path / "shifted.npz"
    np.savez(shifted, x=x + 0.05, y=x, energy_density=gaussian_grid(x, x))
    with pytest.raises(InitialConditionError, match=r"shifted\.npz: the cell centres .* are not on a square grid centred on x = y = 0"):
        build_initial_conditions(config_from_dict(file_run(shifted, 0.5)))
    # different x and y steps
    coarse = tmp_path / "coarse.npz"
    np.savez(coarse, x=x, y=2 * x, energy_density=gaussian_grid(x, 2 * x))
    with pytest.raises(InitialConditionError, match=r"coarse\.npz: needs equal x and y steps"):
        build_initial_conditions(config_from_dict(file_run(coarse, 0.5)))
    # entropy grids
    with pytest.raises(ConfigError, match=r"free_streaming needs initial_conditions.field energy_density"):
        config_from_dict(file_run(path, 0.5, field="entropy_density"))
    # a (3+1)D run of a file
    cfg = file_run(path, 0.5)
    cfg["dimension"] = 1
    with pytest.raises((ConfigError, InitialConditionError), match=r"free_streaming"):
        build_initial_conditions(config_from_dict(cfg))
    # grid3d has no such key
    with pytest.raises(ConfigError, match=r"initial_conditions.*free_streaming"):
        config_from_dict({"dimension": 3, "coordinates": "milne",
                          "initial_conditions": {"type": "grid3d", "path": str(path), "free_streaming": {"tau_fs": 0.5}},
                          "time": {"tau_end": 2.0}})  # fmt: skip
    # a CCAKE file is a hydro state at tau0
    ccake = tmp_path / "c.dat"
    ccake.write_text("#0 0.2 0.2 0.1 0 -0.2 -0.2 0\n" + "".join(
        f"{a} {b} 0 1.0 0 0 0 0 0 0 0 0 0 0 0 0 0\n" for a in (-0.2, 0.0, 0.2) for b in (-0.2, 0.0, 0.2)
    ), encoding="utf-8")
    with pytest.raises((ConfigError, InitialConditionError), match=r"c\.dat: free streaming applies to ICCING files"):
        build_initial_conditions(config_from_dict({
            "dimension": 2, "coordinates": "milne",
            "initial_conditions": {"type": "ccake", "file": str(ccake), "free_streaming": {"tau_fs": 0.1}},
            "time": {"tau_end": 2.0},
        }))  # fmt: skip
