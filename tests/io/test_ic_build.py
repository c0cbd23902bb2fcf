"""``build_initial_conditions`` from validated configs, for every type, and a file IC run."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from analytic import HBARC, bjorken, gubser, longitudinal
from relsph.config import config_from_dict
from relsph.ic import InitialConditionError, build_initial_conditions


def build(config: dict, base_dir: Path | None = None):
    return build_initial_conditions(config_from_dict(config, base_dir=base_dir))


def test_bjorken_from_config() -> None:
    state = build({"dimension": 1, "coordinates": "milne",
                   "initial_conditions": {"type": "bjorken", "T0": 0.4, "eta_max": 2.0, "spacing_eta": 0.1}})
    assert state.position.shape == (41, 1) and state.field == "temperature"
    np.testing.assert_allclose(state.values, 0.4)
    np.testing.assert_allclose(state.cell_volume, 0.1)
    # the reference's own scaling is consistent with the field handed over
    assert bjorken.temperature(0.6 * 8, 0.4, 0.6) == pytest.approx(0.2)


def test_gubser_from_config() -> None:
    state = build({"dimension": 2, "coordinates": "milne",
                   "initial_conditions": {"type": "gubser", "q": 1.3, "T_hat": 1.1, "extent": 1.0,
                                          "spacing": 0.1, "tau0": 1.2}})
    assert state.position.shape == (21 * 21, 2)
    r = np.hypot(*state.position.T)
    np.testing.assert_allclose(state.values, gubser.temperature(1.2, r, 1.3, 1.1), rtol=1e-13)
    np.testing.assert_allclose(np.hypot(*state.u.T), gubser.radial_velocity(1.2, r, 1.3), rtol=1e-12, atol=1e-15)
    assert state.values.max() < 1.1 * HBARC * 2  # GeV, not 1/fm


def test_longitudinal_from_config() -> None:
    state = build({"dimension": 1, "coordinates": "milne",
                   "initial_conditions": {"type": "longitudinal", "a": 0.8, "t0": 0.5, "eta0": 0.2,
                                          "e0": 3.0, "eta_max": 2.0, "spacing_eta": 0.05, "tau0": 0.7}})
    eta = state.position[:, 0]
    np.testing.assert_allclose(state.values, longitudinal.energy_density(0.7, eta, 0.8, 0.5, 0.2, 3.0, 0.7), rtol=1e-13)
    np.testing.assert_allclose(state.u[:, 0], longitudinal.tau_u_eta(0.7, eta, 0.8, 0.5, 0.2), rtol=1e-12, atol=1e-15)


def test_sound_wave_and_blob_from_config() -> None:
    state = build({"dimension": 1, "coordinates": "cartesian",
                   "initial_conditions": {"type": "sound_wave", "extent": 2.0, "spacing": 0.05}})
    assert state.n_particles == 81 and state.field == "energy_density"
    assert state.values.max() == pytest.approx(1.001, rel=1e-14)  # defaults e_bg = 1, A = 1e-3
    state = build({"dimension": 2, "coordinates": "cartesian",
                   "initial_conditions": {"type": "blob", "velocity": [0.5, 0.0], "extent": 2.0,
                                          "spacing": 0.1, "energy_cutoff": 0.01}})
    np.testing.assert_allclose(state.u, [[0.5 / np.sqrt(0.75), 0.0]] * state.n_particles)
    assert np.all(state.values > 0.01)
    assert state.n_particles == np.count_nonzero(np.exp(-0.5 * np.sum(
        np.stack(np.meshgrid(*[np.arange(-20, 21) * 0.1] * 2)) ** 2, axis=0)) > 0.01)


def test_file_from_config_relative_path(tmp_path: Path) -> None:
    x, y = np.linspace(-1.0, 1.0, 11), np.linspace(-0.5, 0.5, 6)
    e = np.exp(-np.add.outer(x**2, 2 * y**2))
    np.savez(tmp_path / "grid.npz", x=x, y=y, energy_density=e)
    cfg = config_from_dict({"dimension": 2, "coordinates": "milne",
                            "initial_conditions": {"type": "file", "path": "grid.npz", "energy_cutoff": 0.3}},
                           base_dir=tmp_path)
    assert cfg.sph.h == pytest.approx(0.4)  # 2 x the file's spacing
    state = build_initial_conditions(cfg)
    keep = e > 0.3
    assert state.n_particles == keep.sum()
    assert np.sum(state.values * state.cell_volume) == pytest.approx(np.sum(e[keep]) * 0.2 * 0.2, rel=1e-12)


def test_geometry_mismatch_is_reported() -> None:
    # (the config layer rejects this too; the IC layer does not rely on it)
    cfg = SimpleNamespace(dimension=1, coordinates="milne",
                          initial_conditions=SimpleNamespace(type="gubser", tau0=1.0, spacing=0.1))
    with pytest.raises(InitialConditionError, match=r"'gubser' needs \(2\+1\)D milne, the run is \(1\+1\)D milne"):
        build_initial_conditions(cfg)
    cfg.initial_conditions.type = "tsunami"
    with pytest.raises(InitialConditionError, match="unknown type 'tsunami'"):
        build_initial_conditions(cfg)


def test_file_initial_condition_runs(tmp_path: Path, run_hydro) -> None:
    # a (3+1)D Milne entropy grid through the whole chain: file -> particles -> engine -> output
    x = np.linspace(-1.5, 1.5, 11)
    eta = np.linspace(-1.0, 1.0, 9)
    xx, yy, ee = np.meshgrid(x, x, eta, indexing="ij")
    s = 20.0 * np.exp(-(xx**2 + yy**2) - ee**2)
    np.savez(tmp_path / "s.npz", x=x, y=x, eta=eta, entropy_density=s, ueta=0.1 * ee)
    run = run_hydro({"dimension": 3, "coordinates": "milne",
                     "initial_conditions": {"type": "file", "path": str(tmp_path / "s.npz"),
                                            "energy_cutoff": 0.5, "tau0": 0.6},
                     "time": {"tau_end": 0.7}})
    first = run.snapshots[0][1]
    keep = s > 0.5
    assert first["position"].shape == (keep.sum(), 3)
    np.testing.assert_allclose(first["entropy_density"], s[keep], rtol=1e-12)
    np.testing.assert_allclose(first["u"][:, 2], 0.1 * ee[keep], rtol=1e-12, atol=1e-15)
    assert run.snapshots[-1][0] == pytest.approx(0.7)
    assert np.all(np.isfinite(run.snapshots[-1][1]["temperature"]))
