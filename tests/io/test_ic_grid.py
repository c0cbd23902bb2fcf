"""Grid-file initial conditions: round trips through .npz and HDF5, and every malformed file."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import h5py
import numpy as np
import pytest

from relsph.ic import InitialConditionError
from relsph.ic.grid import from_file, read_grid

Datasets = dict[str, Any]


def write_grid(path: Path, datasets: Datasets) -> Path:
    """Write ``datasets`` at the top level of an .npz or HDF5 file."""
    if path.suffix == ".npz":
        np.savez(path, **datasets)
    else:
        with h5py.File(path, "w") as f:
            for name, data in datasets.items():
                f.create_dataset(name, data=data)
    return path


def energy(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A lopsided profile that is exactly zero on part of the grid."""
    return np.maximum(0.0, 3.0 * np.exp(-((x - 0.3) ** 2) / 0.8 - (y + 0.2) ** 2 / 0.3) - 0.01)


def grid_2d() -> Datasets:
    x = np.linspace(-2.0, 2.0, 21)  # spacing 0.2
    y = np.linspace(-1.5, 1.5, 16)  # spacing 0.2, different length: catches transposition
    xx, yy = np.meshgrid(x, y, indexing="ij")
    return {
        "x": x,
        "y": y,
        "energy_density": energy(xx, yy),
        "ux": 0.1 * xx + 0.01 * yy,
        "uy": -0.05 * yy * xx,
    }


@pytest.mark.parametrize("suffix", [".npz", ".h5", ".hdf5"])
@pytest.mark.parametrize("cutoff", [0.0, 0.05])
def test_round_trip_2d_milne(tmp_path: Path, suffix: str, cutoff: float) -> None:
    data = grid_2d()
    path = write_grid(tmp_path / f"grid{suffix}", data)
    state = from_file(path, 2, "milne", energy_cutoff=cutoff)

    e = data["energy_density"]
    kept = e > cutoff
    assert state.field == "energy_density"
    assert state.n_particles == int(kept.sum())
    assert state.n_particles < e.size  # the zero (and sub-cutoff) cells were dropped
    np.testing.assert_allclose(state.cell_volume, 0.2 * 0.2, rtol=1e-12)
    total = float(np.sum(e[kept]) * 0.2 * 0.2)
    assert abs(np.sum(state.values * state.cell_volume) - total) <= 1e-12 * total
    # Each particle sits on its own cell and carries that cell's data (ij indexing).
    x, y = state.position[:, 0], state.position[:, 1]
    np.testing.assert_allclose(state.values, energy(x, y), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(state.u[:, 0], 0.1 * x + 0.01 * y, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(state.u[:, 1], -0.05 * y * x, rtol=1e-12, atol=1e-14)
    assert np.all(np.isin(np.round(x / 0.2), np.arange(-10, 11)))
    assert np.all(state.values > cutoff)


def test_round_trip_3d_milne_eta_axis_and_entropy(tmp_path: Path) -> None:
    x = np.linspace(-1.0, 1.0, 5)  # 0.5
    y = np.linspace(-0.9, 0.9, 7)  # 0.3
    eta = np.linspace(-2.0, 2.0, 9)  # 0.5 (dimensionless)
    xx, yy, ee = np.meshgrid(x, y, eta, indexing="ij")
    s = 10.0 + xx + 2.0 * yy + 3.0 * ee**2
    ueta = 0.2 * ee
    path = write_grid(tmp_path / "g.h5", {"x": x, "y": y, "eta": eta, "entropy_density": s, "ueta": ueta})
    state = from_file(path, 3, "milne")
    assert state.field == "entropy_density"
    assert state.n_particles == s.size
    np.testing.assert_allclose(state.cell_volume, 0.5 * 0.3 * 0.5, rtol=1e-12)
    px, py, peta = state.position.T
    np.testing.assert_allclose(state.values, 10.0 + px + 2.0 * py + 3.0 * peta**2, rtol=1e-12)
    np.testing.assert_allclose(state.u[:, 2], 0.2 * peta, rtol=1e-12, atol=1e-15)
    assert np.all(state.u[:, :2] == 0.0)


def test_round_trip_1d_milne_and_3d_cartesian(tmp_path: Path) -> None:
    eta = np.linspace(-3.0, 3.0, 61)
    e = 1.0 + np.cos(eta) ** 2
    path = write_grid(tmp_path / "eta.npz", {"eta": eta, "energy_density": e, "ueta": np.tanh(eta)})
    state = from_file(path, 1, "milne")
    assert state.position.shape == (61, 1)
    np.testing.assert_allclose(state.position[:, 0], eta)
    np.testing.assert_allclose(state.u[:, 0], np.tanh(eta))
    np.testing.assert_allclose(state.cell_volume, 0.1, rtol=1e-12)

    axis = np.linspace(0.0, 0.6, 4)
    xx, yy, zz = np.meshgrid(axis, axis + 1.0, axis - 1.0, indexing="ij")
    path = write_grid(
        tmp_path / "cart.hdf5",
        {"x": axis, "y": axis + 1.0, "z": axis - 1.0, "energy_density": 1.0 + zz, "uz": 0.1 * xx},
    )
    state = from_file(path, 3, "cartesian")
    np.testing.assert_allclose(state.values, 1.0 + state.position[:, 2], rtol=1e-12)
    np.testing.assert_allclose(state.u[:, 2], 0.1 * state.position[:, 0], rtol=1e-12)
    np.testing.assert_allclose(state.cell_volume, 0.2**3, rtol=1e-12)
    assert yy.min() == pytest.approx(state.position[:, 1].min())


def test_field_choice_when_both_present(tmp_path: Path) -> None:
    data = grid_2d()
    data["entropy_density"] = 2.0 * data["energy_density"]
    path = write_grid(tmp_path / "both.npz", data)
    s = from_file(path, 2, "milne", field="entropy_density")
    e = from_file(path, 2, "milne", field="energy_density")
    assert s.field == "entropy_density" and e.field == "energy_density"
    np.testing.assert_allclose(s.values, 2.0 * e.values)
    with pytest.raises(InitialConditionError, match="set initial_conditions.field"):
        from_file(path, 2, "milne")


def test_float32_axes_are_uniform_enough(tmp_path: Path) -> None:
    data = grid_2d()
    data["x"] = np.linspace(-2.0, 2.0, 21, dtype=np.float32)
    grid = read_grid(write_grid(tmp_path / "f32.npz", data), 2, "milne")
    assert grid.spacing[0] == pytest.approx(0.2, rel=1e-6)


def _mutate(**changes: Any) -> Callable[[Datasets], Datasets]:
    def apply(data: Datasets) -> Datasets:
        for key, value in changes.items():
            if value is None:
                del data[key]
            else:
                data[key] = value(data) if callable(value) else value
        return data

    return apply


def _with_nan(data: Datasets) -> np.ndarray:
    e = data["energy_density"].copy()
    e[3, 4] = np.nan
    return e


def _with_negative(data: Datasets) -> np.ndarray:
    e = data["energy_density"].copy()
    e[2, 5] = -0.5
    return e


MALFORMED: list[tuple[str, Callable[[Datasets], Datasets], str]] = [
    ("missing-axis", _mutate(y=None), "dataset 'y' (axis of a (2+1)D milne grid) is missing"),
    (
        "missing-field",
        _mutate(energy_density=None),
        "no dataset 'energy_density' or 'entropy_density'",
    ),
    (
        "wrong-shape",
        _mutate(energy_density=np.ones((21, 17))),
        "dataset 'energy_density' has shape (21, 17), expected (21, 16) from axes x, y",
    ),
    (
        "transposed",
        _mutate(energy_density=lambda d: d["energy_density"].T),
        "dataset 'energy_density' has shape (16, 21), expected (21, 16) from axes x, y",
    ),
    (
        "velocity-shape",
        _mutate(ux=np.zeros((21,))),
        "dataset 'ux' has shape (21,), expected (21, 16) from axes x, y",
    ),
    (
        "non-uniform-axis",
        _mutate(x=np.concatenate([np.linspace(-2.0, 0.0, 11), np.linspace(0.25, 2.0, 10)])),
        "axis 'x' is not uniformly spaced",
    ),
    ("decreasing-axis", _mutate(y=lambda d: d["y"][::-1]), "axis 'y' is not strictly increasing"),
    ("2d-axis", _mutate(x=np.zeros((21, 2))), "dataset 'x' has shape (21, 2), expected a 1-D axis"),
    ("one-point-axis", _mutate(y=np.array([0.0]), energy_density=np.ones((21, 1)), ux=None, uy=None),
     "axis 'y' has 1 point(s)"),
    ("nan-axis", _mutate(x=lambda d: np.where(d["x"] > 1.5, np.nan, d["x"])), "axis 'x' has non-finite entries"),
    ("nan-field", _mutate(energy_density=_with_nan), "dataset 'energy_density' has 1 non-finite entries (first at index (3, 4))"),
    (
        "negative-field",
        _mutate(energy_density=_with_negative),
        "dataset 'energy_density' has 1 negative entries (first -0.5 at index (2, 5))",
    ),
    (
        "nan-velocity",
        _mutate(uy=lambda d: np.full_like(d["uy"], np.inf)),
        "dataset 'uy' has 336 non-finite entries",
    ),
    (
        "foreign-velocity",
        _mutate(ueta=lambda d: np.zeros_like(d["ux"])),
        "dataset 'ueta' does not belong to a (2+1)D milne grid",
    ),
    ("foreign-axis", _mutate(z=np.linspace(0, 1, 3)), "dataset 'z' does not belong to a (2+1)D milne grid"),
    (
        "string-dtype",
        _mutate(x=np.array([b"a"] * 21)),
        "dataset 'x' has dtype |S1, expected real numbers",
    ),
    (
        "complex-dtype",
        _mutate(energy_density=lambda d: d["energy_density"] + 0j),
        "dataset 'energy_density' has dtype complex128, expected real numbers",
    ),
]


@pytest.mark.parametrize("suffix", [".npz", ".h5"])
@pytest.mark.parametrize("case, mutate, message", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_grid(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    suffix: str,
    case: str,
    mutate: Callable[[Datasets], Datasets],
    message: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    name = f"grid{suffix}"
    write_grid(tmp_path / name, mutate(grid_2d()))
    with pytest.raises(InitialConditionError) as info:
        from_file(name, 2, "milne")
    text = str(info.value)
    assert text.startswith(f"relsph: initial_conditions.file: {name}: "), text
    assert message in text
    assert "\n" not in text


def test_error_message_is_exactly_the_documented_one(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    x, y = np.linspace(0, 1, 10), np.linspace(0, 1, 11)
    np.savez("grid.npz", x=x, y=y, energy_density=np.ones((10, 12)))
    with pytest.raises(InitialConditionError) as info:
        from_file("grid.npz", 2, "milne")
    assert str(info.value) == (
        "relsph: initial_conditions.file: grid.npz: dataset 'energy_density' has shape "
        "(10, 12), expected (10, 11) from axes x, y"
    )


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("grid.txt", b"1 2 3", "unknown extension '.txt' (expected .npz, .h5 or .hdf5)"),
        ("grid.npz", b"not a zip archive", "cannot read as .npz"),
        ("grid.h5", b"not an hdf5 file", "cannot read as HDF5"),
        ("missing.h5", None, "file not found"),
    ],
)
def test_unreadable_files(tmp_path: Path, name: str, content: bytes | None, message: str) -> None:
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(InitialConditionError) as info:
        from_file(path, 2, "milne")
    text = str(info.value)
    assert text.startswith(f"relsph: initial_conditions.file: {path}: {message}"), text
    assert "\n" not in text


def test_h5_group_instead_of_dataset(tmp_path: Path) -> None:
    path = tmp_path / "group.h5"
    data = grid_2d()
    with h5py.File(path, "w") as f:
        for name, value in data.items():
            if name != "energy_density":
                f.create_dataset(name, data=value)
        f.create_group("energy_density")
    with pytest.raises(InitialConditionError, match="'energy_density' is an HDF5 group, expected a dataset"):
        from_file(path, 2, "milne")


def test_every_cell_below_cutoff(tmp_path: Path) -> None:
    path = write_grid(tmp_path / "low.npz", grid_2d())
    with pytest.raises(InitialConditionError) as info:
        from_file(path, 2, "milne", energy_cutoff=10.0)
    assert str(info.value) == (
        f"relsph: initial_conditions.file: {path}: no cell of 'energy_density' is above "
        "energy_cutoff = 10 (largest value 2.8556)"
    )


def test_field_not_in_file_and_bad_field_name(tmp_path: Path) -> None:
    path = write_grid(tmp_path / "e.npz", grid_2d())
    with pytest.raises(InitialConditionError, match="dataset 'entropy_density' .* is missing"):
        from_file(path, 2, "milne", field="entropy_density")
    with pytest.raises(InitialConditionError, match="field 'temperature' cannot be read from a grid"):
        from_file(path, 2, "milne", field="temperature")
