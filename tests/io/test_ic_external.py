"""Initial conditions from other tools: TRENTo (HDF5, text), CCAKE / ICCING text, (3+1)D grids.

Every file is written here in the tool's format (docs/initial_conditions.md): round trips of
positions, velocities, viscous stresses and totals, each malformed case, the charge rejection
and the buffer particles.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional

import h5py
import numpy as np
import pytest

from relsph.config import ConfigError, config_from_dict
from relsph.ic import InitialConditionError, build_initial_conditions
from relsph.ic.ccake import CCAKE_COLUMNS, from_ccake, read_ccake
from relsph.ic.cells import BufferSpec, complete_shear_stress
from relsph.ic.grid import from_file
from relsph.ic.grid3d import from_grid3d
from relsph.ic.trento import from_trento, read_trento

# ----------------------------------------------------------------------------------------- TRENTo

N = 20
STEP = 0.5
HALF = N * STEP / 2  # 5 fm: cell centres at -HALF + (i + 1/2) STEP


def trento_profile(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Lopsided in x and y (catches a transposed or flipped grid), zero on part of the grid."""
    return np.maximum(0.0, 8.0 * np.exp(-((x - 1.2) ** 2) / 2.0 - (y + 0.4) ** 2 / 0.8) - 0.02)


def trento_grid() -> np.ndarray:
    """The profile as TRENTo stores it: grid[iy, ix]."""
    centres = -HALF + (np.arange(N) + 0.5) * STEP
    xx, yy = np.meshgrid(centres, centres, indexing="ij")
    return np.ascontiguousarray(trento_profile(xx, yy).T)


def trento_eccentricity(grid: np.ndarray, n: int) -> float:
    """TRENTo's e_n (its Event::compute_observables): grid indices about the index centre."""
    iy, ix = np.meshgrid(np.arange(grid.shape[0]), np.arange(grid.shape[1]), indexing="ij")
    t = grid
    x = ix - np.sum(t * ix) / t.sum()
    y = iy - np.sum(t * iy) / t.sum()
    z = x + 1j * y
    return float(abs(np.sum(t * z**n)) / np.sum(t * np.abs(z) ** n))


def write_trento_h5(path: Path, grids: list[np.ndarray], step: float = STEP) -> Path:
    with h5py.File(path, "w") as f:
        for k, g in enumerate(grids):
            d = f.create_dataset(f"event_{k}", data=g)
            d.attrs["b"] = 1.5 + k
            d.attrs["npart"] = np.int32(300 - k)
            d.attrs["mult"] = step * step * float(g.sum())
            for n in (2, 3, 4, 5):
                d.attrs[f"e{n}"] = trento_eccentricity(g, n)
    return path


def write_trento_text(path: Path, grid: np.ndarray, event: int = 0, step: float = STEP) -> Path:
    lines = [
        f"# event {event}",
        "# b     = 2.964077155",
        "# npart = 380",
        f"# mult  = {step * step * float(grid.sum()):.10g}",
        "# e2    = 0.01953253866",
        "# e3    = 0.08961920965",
    ]
    lines += [" ".join(repr(float(v)) for v in row) for row in grid]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def check_trento_state(state: Any, normalisation: float, cutoff: float) -> None:
    grid = trento_grid()
    x, y = state.position[:, 0], state.position[:, 1]
    # cell centres at -grid_max + (i + 1/2) step
    i = (x + HALF) / STEP - 0.5
    j = (y + HALF) / STEP - 0.5
    np.testing.assert_allclose(i, np.round(i), atol=1e-12)
    np.testing.assert_allclose(j, np.round(j), atol=1e-12)
    np.testing.assert_allclose(state.values, normalisation * trento_profile(x, y), rtol=1e-12)
    assert state.field == "entropy_density"
    np.testing.assert_allclose(state.cell_volume, STEP * STEP, rtol=1e-14)
    np.testing.assert_array_equal(state.u, 0.0)
    kept = normalisation * grid > cutoff
    assert state.n_particles == int(kept.sum())
    total = normalisation * float(grid[kept].sum()) * STEP**2
    assert abs(float(np.sum(state.values * state.cell_volume)) - total) <= 1e-12 * total
    assert abs(state.totals["kept"] - total) <= 1e-12 * total


@pytest.mark.parametrize("cutoff", [0.0, 0.01])
def test_trento_hdf5_round_trip(tmp_path: Path, cutoff: float) -> None:
    path = write_trento_h5(tmp_path / "events.hdf", [trento_grid()])
    state = from_trento(path, grid_spacing=STEP, normalisation=2.5, energy_cutoff=cutoff)
    check_trento_state(state, 2.5, cutoff)
    event = read_trento(path)
    assert event.properties["npart"] == 300 and event.properties["b"] == 1.5


def test_trento_eccentricities_match_the_file(tmp_path: Path) -> None:
    """relsph.analysis on the particles of a TRENTo event gives the event's e2..e5."""
    from relsph.analysis import eccentricities

    path = write_trento_h5(tmp_path / "e.h5", [trento_grid()])
    state = from_trento(path, grid_spacing=STEP, energy_cutoff=0.0)
    snap = {"position": state.position, "u": state.u, "entropy_density": state.values}
    ecc = eccentricities(snap, n=(2, 3, 4, 5), weight="entropy", volume=state.cell_volume)
    props = read_trento(path).properties
    for n in (2, 3, 4, 5):
        assert abs(abs(ecc[n]) - props[f"e{n}"]) < 1e-12


def test_trento_text_round_trip_matches_hdf5(tmp_path: Path) -> None:
    text = write_trento_text(tmp_path / "0.dat", trento_grid())
    h5 = write_trento_h5(tmp_path / "e.h5", [trento_grid()])
    a = from_trento(text, grid_max=HALF, normalisation=2.5, energy_cutoff=0.01)
    b = from_trento(h5, grid_spacing=STEP, grid_max=HALF, normalisation=2.5, energy_cutoff=0.01)
    check_trento_state(a, 2.5, 0.01)
    np.testing.assert_allclose(a.position, b.position, atol=1e-12)
    np.testing.assert_allclose(a.values, b.values, rtol=1e-9)
    props = read_trento(text).properties
    assert props["event"] == 0 and props["npart"] == 380 and props["e3"] == 0.08961920965


def test_trento_event_selection(tmp_path: Path) -> None:
    g = trento_grid()
    path = write_trento_h5(tmp_path / "many.h5", [g, 2.0 * g, 3.0 * g])
    with pytest.raises(InitialConditionError, match=r"holds 3 events \(event_0 \.\. event_2\); choose"):
        from_trento(path, grid_spacing=STEP)
    state = from_trento(path, event=1, grid_spacing=STEP, energy_cutoff=0.0)
    assert math.isclose(state.totals["grid"], 2.0 * float(g.sum()) * STEP**2, rel_tol=1e-12)
    with pytest.raises(InitialConditionError, match=r"many\.h5: no dataset 'event_7' \(the file holds event_0 \.\. event_2\)"):
        from_trento(path, event=7, grid_spacing=STEP)
    text = write_trento_text(tmp_path / "3.dat", g, event=3)
    with pytest.raises(InitialConditionError, match=r"3\.dat: holds event 3"):
        from_trento(text, event=4, grid_spacing=STEP)
    assert from_trento(text, event=3, grid_spacing=STEP).n_particles > 0


def test_trento_grid_geometry(tmp_path: Path) -> None:
    path = write_trento_h5(tmp_path / "e.h5", [trento_grid()])
    # TRENTo's rule: N = ceil(2 max / step): max 4.9 with step 0.5 also gives N = 20 -> half-width 5
    a = from_trento(path, grid_spacing=STEP, grid_max=4.9, energy_cutoff=0.0)
    np.testing.assert_allclose(a.position, from_trento(path, grid_spacing=STEP, energy_cutoff=0.0).position, atol=1e-13)
    b = from_trento(path, grid_max=HALF, energy_cutoff=0.0)  # step = 2 grid_max / N
    np.testing.assert_allclose(b.position, a.position, atol=1e-13)
    with pytest.raises(InitialConditionError, match=r"has 20×20 cells, but grid_max = 3 fm and grid_spacing = 0.5 fm give N = ceil\(2 grid_max / grid_spacing\) = 12"):
        from_trento(path, grid_spacing=STEP, grid_max=3.0)
    with pytest.raises(InitialConditionError, match=r"do not store the grid step: set initial_conditions.grid_spacing .*default 0.2 fm.*default 10 fm.*suggests 0.5 fm"):
        from_trento(path)
    # a wrong step disagrees with the event's mult = step^2 sum(grid)
    with pytest.raises(InitialConditionError, match=r"grid step 0.4 fm gives .* mult suggests 0.5 fm"):
        from_trento(path, grid_spacing=0.4)


def test_trento_energy_interpretation_and_total_check(tmp_path: Path) -> None:
    path = write_trento_h5(tmp_path / "e.h5", [trento_grid()])
    state = from_trento(path, grid_spacing=STEP, interpretation="energy_density", energy_cutoff=0.0)
    assert state.field == "energy_density"
    with pytest.raises(InitialConditionError, match=r"e\.h5: the particles do not reproduce the grid's total energy to 0.001: sum\(value \* cell volume\) is .* lower initial_conditions.energy_cutoff"):
        from_trento(path, grid_spacing=STEP, interpretation="energy_density", energy_cutoff=2.0)
    with pytest.raises(InitialConditionError, match=r"no cell of 'entropy_density' is above energy_cutoff = 100"):
        from_trento(path, grid_spacing=STEP, energy_cutoff=100.0)


def _text_grid(tmp_path: Path, lines: list[str]) -> Path:
    path = tmp_path / "bad.dat"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(
    "lines, message",
    [
        (["# event 0", "1 2 3", "4 5", "7 8 9"], r"bad\.dat: line 3: expected 3 columns \(as on line 2\), got 2$"),
        (["# event 0", "1 2", "4 x"], r"bad\.dat: line 3: column 2: cannot read 'x' as a number$"),
        (["# event 0", "1 2 3", "4 5 6"], r"bad\.dat: text grid is 2 rows × 3 columns; TRENTo grids are square N×N$"),
        (["# event 0", "1 2", "4 -5"], r"bad\.dat: text grid has 1 negative entries \(first -5 at row 1, column 1\)$"),
        (["# event 0", "1 2", "# late", "4 5"], r"bad\.dat: line 3: comment line inside the grid"),
        (["# event 0", "# b = two"], r"bad\.dat: line 2: header value 'two' of 'b' is not a number$"),
        (["# event 0"], r"bad\.dat: no grid rows"),
        (["# event zero", "1 2", "3 4"], r"bad\.dat: line 1: expected '# event N'"),
        (["1 nan", "3 4"], r"bad\.dat: text grid has 1 non-finite entries \(first at row 0, column 1\)$"),
    ],
)
def test_trento_text_malformed(tmp_path: Path, lines: list[str], message: str) -> None:
    path = _text_grid(tmp_path, lines)
    with pytest.raises(InitialConditionError, match=message) as err:
        from_trento(path, grid_spacing=STEP)
    assert str(err.value).startswith("relsph: initial_conditions.file: ")
    assert "\n" not in str(err.value)


def test_trento_hdf5_malformed(tmp_path: Path) -> None:
    path = tmp_path / "x.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("grid", data=np.ones((4, 4)))
    with pytest.raises(InitialConditionError, match=r"x\.h5: no dataset 'event_N'"):
        from_trento(path, grid_spacing=STEP)
    with h5py.File(path, "w") as f:
        f.create_dataset("event_0", data=np.ones((4, 4, 3)))
    with pytest.raises(InitialConditionError, match=r"dataset 'event_0' has shape \(4, 4, 3\), expected a 2-D"):
        from_trento(path, grid_spacing=STEP)
    with h5py.File(path, "w") as f:
        f.create_dataset("event_0", data=np.ones((4, 4, 1)))  # a trailing eta axis of length 1 is fine
    assert from_trento(path, grid_spacing=STEP, energy_cutoff=0.0).n_particles == 16
    with h5py.File(path, "w") as f:
        g = np.ones((4, 4))
        g[2, 1] = np.inf
        f.create_dataset("event_0", data=g)
    with pytest.raises(InitialConditionError, match=r"dataset 'event_0' has 1 non-finite entries \(first at row 2, column 1\)"):
        from_trento(path, grid_spacing=STEP)
    path.write_bytes(b"not an hdf5 file at all")
    with pytest.raises(InitialConditionError, match=r"x\.h5: cannot read as HDF5"):
        from_trento(path, grid_spacing=STEP)
    with pytest.raises(InitialConditionError, match=r"nowhere\.h5: file not found"):
        from_trento(tmp_path / "nowhere.h5", grid_spacing=STEP)


def test_trento_config(tmp_path: Path) -> None:
    write_trento_h5(tmp_path / "e.h5", [trento_grid()])
    d = {"initial_conditions": {"type": "trento", "path": "e.h5", "grid_spacing": STEP, "normalisation": 2.5, "energy_cutoff": 0.01}}
    cfg = config_from_dict(d, base_dir=tmp_path)
    assert cfg.sph.h == 2 * STEP
    assert cfg.initial_conditions.path == str((tmp_path / "e.h5").resolve())
    check_trento_state(build_initial_conditions(cfg), 2.5, 0.01)
    from relsph.config import yaml_load

    again = config_from_dict(yaml_load(cfg.resolved_yaml()))
    assert again.to_dict() == cfg.to_dict()
    with pytest.raises(ConfigError, match=r"initial_conditions.spacing must be null for type trento"):
        config_from_dict({**d, "initial_conditions": {**d["initial_conditions"], "spacing": 0.1}}, base_dir=tmp_path)
    with pytest.raises(ConfigError, match=r"initial_conditions.type trento requires dimension 2, coordinates milne"):
        config_from_dict({**d, "dimension": 3}, base_dir=tmp_path)
    with pytest.raises(ConfigError, match=r"initial_conditions.path: file not found"):
        config_from_dict({"initial_conditions": {"type": "trento", "path": "missing.h5"}}, base_dir=tmp_path)
    with pytest.raises(ConfigError, match=r"relsph: initial_conditions.file: .*do not store the grid step"):
        config_from_dict({"initial_conditions": {"type": "trento", "path": "e.h5"}}, base_dir=tmp_path)


# ----------------------------------------------------------------------------------------- CCAKE

TAU0 = 0.6
DX, DY, DETA = 0.25, 0.3, 0.4


def traceless_pi(u: np.ndarray, spatial5: np.ndarray) -> np.ndarray:
    """tau^2 pi^{eta eta} making the tetrad tensor traceless, given xx, xy, xeta, yy, yeta."""
    zero = np.concatenate([spatial5, np.zeros((len(u), 1))], axis=1)
    one = zero.copy()
    one[:, 5] = 1.0
    t0 = complete_shear_stress(zero, u)
    t1 = complete_shear_stress(one, u)
    trace0 = t0[:, 0] - t0[:, 4] - t0[:, 7] - t0[:, 9]
    trace1 = t1[:, 0] - t1[:, 4] - t1[:, 7] - t1[:, 9]
    return -trace0 / (trace1 - trace0)


def ccake_rows(dimension: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Cells of a CCAKE file in tetrad form ('tau_ueta', 'pi' = xx xy xeta yy yeta etaeta)."""
    xs = -1.0 + DX * np.arange(9)
    ys = -1.2 + DY * np.arange(7)
    etas = -0.8 + DETA * np.arange(5) if dimension == 3 else np.array([0.0])
    xx, yy, ee = (m.ravel() for m in np.meshgrid(xs, ys, etas, indexing="ij"))
    e = np.maximum(0.0, 5.0 * np.exp(-((xx - 0.3) ** 2) - yy**2 / 0.5 - ee**2) - 0.5)
    n = e.size
    ux, uy = 0.2 * xx, -0.1 * yy + 0.05 * xx
    tau_ueta = 0.3 * ee if dimension == 3 else np.zeros(n)
    u = np.stack([ux, uy, tau_ueta], axis=1)
    spatial5 = 0.1 * rng.standard_normal((n, 5)) * e[:, None]
    if dimension == 2:
        spatial5[:, [2, 4]] = 0.0
    pi = np.concatenate([spatial5, traceless_pi(u, spatial5)[:, None]], axis=1)
    return {"x": xx, "y": yy, "eta": ee, "e": e, "u": u, "pi": pi, "Pi": -0.02 * e}


def write_ccake(path: Path, cells: dict[str, np.ndarray], extra: Optional[dict[str, Any]] = None) -> Path:
    """Write the CCAKE 17-column format: CCAKE's coordinate-basis ueta, pixeta, pietaeta."""
    n = cells["e"].size
    cols = {
        "x": cells["x"], "y": cells["y"], "eta": cells["eta"], "e": cells["e"],
        "rhoB": np.zeros(n), "rhoS": np.zeros(n), "rhoQ": np.zeros(n),
        "ux": cells["u"][:, 0], "uy": cells["u"][:, 1], "ueta": cells["u"][:, 2] / TAU0,
        "Pi": cells["Pi"],
        "pixx": cells["pi"][:, 0], "pixy": cells["pi"][:, 1], "pixeta": cells["pi"][:, 2] / TAU0,
        "piyy": cells["pi"][:, 3], "piyeta": cells["pi"][:, 4] / TAU0, "pietaeta": cells["pi"][:, 5] / TAU0**2,
    }  # fmt: skip
    for key, value in (extra or {}).items():
        cols[key] = value
    table = np.stack([cols[c] for c in CCAKE_COLUMNS], axis=1)
    lines = [f"#0 {DX} {DY} {DETA} 0 {cells['x'].min()} {cells['y'].min()} {cells['eta'].min()}"]
    lines += [" ".join(repr(float(v)) for v in row) for row in table]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("dimension", [2, 3])
def test_ccake_round_trip(tmp_path: Path, dimension: int) -> None:
    cells = ccake_rows(dimension, np.random.default_rng(1))
    path = write_ccake(tmp_path / "ic.dat", cells)
    state = from_ccake(path, dimension, TAU0, energy_cutoff=0.0)
    keep = cells["e"] > 0.0
    assert state.n_particles == int(keep.sum()) < cells["e"].size
    axes = ["x", "y", "eta"][:dimension]
    np.testing.assert_allclose(state.position, np.stack([cells[a][keep] for a in axes], axis=1), atol=1e-12)
    np.testing.assert_allclose(state.values, cells["e"][keep], rtol=1e-14)
    np.testing.assert_allclose(state.u, cells["u"][keep][:, :dimension], rtol=1e-12, atol=1e-15)
    volume = DX * DY * (DETA if dimension == 3 else 1.0)
    np.testing.assert_allclose(state.cell_volume, volume, rtol=1e-14)
    total = float(cells["e"].sum()) * volume
    assert abs(float(np.sum(state.values * state.cell_volume)) - total) <= 1e-12 * total
    assert abs(state.totals["grid"] - total) <= 1e-12 * total
    np.testing.assert_allclose(state.bulk_pressure, cells["Pi"][keep], rtol=1e-14)
    # the shear stress in the tetrad: spatial part as written (tau factors applied) ...
    pi = state.shear_stress
    np.testing.assert_allclose(pi[:, [4, 5, 6, 7, 8, 9]], cells["pi"][keep], rtol=1e-10, atol=1e-14)
    # ... transverse and traceless, metric diag(1, -1, -1, -1)
    u = np.concatenate([cells["u"][keep]], axis=0)
    u0 = np.sqrt(1.0 + np.sum(u * u, axis=1))
    full = np.zeros((len(u), 4, 4))
    pairs = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (3, 3)]
    for c, (a, b) in enumerate(pairs):
        full[:, a, b] = full[:, b, a] = pi[:, c]
    u_low = np.concatenate([u0[:, None], -u], axis=1)
    scale = np.max(np.abs(pi), axis=1) + 1e-300
    assert np.max(np.abs(np.einsum("nab,nb->na", full, u_low)).max(axis=1) / scale) < 1e-12
    trace = full[:, 0, 0] - full[:, 1, 1] - full[:, 2, 2] - full[:, 3, 3]
    assert np.max(np.abs(trace) / scale) < 1e-12


def test_iccing_round_trip(tmp_path: Path) -> None:
    cells = ccake_rows(2, np.random.default_rng(2))
    table = np.stack([cells["x"], cells["y"], cells["e"], *([np.zeros(cells["e"].size)] * 3)], axis=1)
    path = tmp_path / "iccing.dat"
    path.write_text(f"0 {DX} {DY} 0 -1 -1.2\n" + "\n".join(" ".join(f"{v:.12g}" for v in r) for r in table) + "\n", encoding="utf-8")
    state = from_ccake(path, 2, TAU0, energy_cutoff=0.0)
    keep = cells["e"] > 0
    np.testing.assert_allclose(state.position, np.stack([cells["x"][keep], cells["y"][keep]], axis=1), atol=1e-11)
    np.testing.assert_allclose(state.values, cells["e"][keep], rtol=1e-11)
    assert state.shear_stress is None and state.bulk_pressure is None
    np.testing.assert_array_equal(state.u, 0.0)
    with pytest.raises(InitialConditionError, match=r"an ICCING file \(6 columns: x y e rhoB rhoS rhoQ\) is \(2\+1\)D"):
        from_ccake(path, 3, TAU0)


def _iccing_with_charges(tmp_path: Path, rng: np.random.Generator) -> tuple[Path, dict[str, np.ndarray]]:
    """An ICCING file (x y e rhoB rhoS rhoQ) whose charge densities have both signs."""
    cells = ccake_rows(2, rng)
    n = cells["e"].size
    rho = {name: np.where(cells["e"] > 0.0, rng.normal(0.0, 0.2, n), 0.0) for name in ("rhoB", "rhoS", "rhoQ")}
    table = np.stack([cells["x"], cells["y"], cells["e"], rho["rhoB"], rho["rhoS"], rho["rhoQ"]], axis=1)
    path = tmp_path / "iccing.dat"
    path.write_text(f"0 {DX} {DY} 0 {cells['x'].min()} {cells['y'].min()}\n"
                    + "\n".join(" ".join(repr(float(v)) for v in r) for r in table) + "\n", encoding="utf-8")
    return path, {**cells, **rho}


def test_iccing_charges_are_read(tmp_path: Path) -> None:
    """rhoB, rhoS, rhoQ become the particles' rest-frame charge densities (columns B, S, Q); the
    net charges are those of the grid."""
    path, cells = _iccing_with_charges(tmp_path, np.random.default_rng(5))
    state = from_ccake(path, 2, TAU0, energy_cutoff=0.0)
    keep = cells["e"] > 0.0
    assert state.charge_field == "charge_density"
    np.testing.assert_array_equal(state.charges, np.stack([cells[c][keep] for c in ("rhoB", "rhoS", "rhoQ")], axis=1))
    for name in "BSQ":
        grid_total = float(np.sum(cells[f"rho{name}"])) * DX * DY
        assert state.totals[f"charge_{name}_grid"] == pytest.approx(grid_total, rel=1e-12)
        assert state.totals[f"charge_{name}_particles"] == pytest.approx(grid_total, rel=1e-12)
    # the buffer carries no charge
    buffered = from_ccake(path, 2, TAU0, energy_cutoff=0.0, buffer=BufferSpec(True, 1e-3, 1))
    np.testing.assert_array_equal(buffered.charges[buffered.buffer], 0.0)
    np.testing.assert_array_equal(buffered.charges[~buffered.buffer], state.charges)
    # a file whose charges are all zero needs none
    zero = tmp_path / "zero.dat"
    zero.write_text("\n".join([path.read_text(encoding="utf-8").splitlines()[0]] + [
        " ".join(line.split()[:3] + ["0", "0", "0"]) for line in path.read_text(encoding="utf-8").splitlines()[1:]]) + "\n",
        encoding="utf-8")
    assert from_ccake(zero, 2, TAU0).charges is None


def test_charge_dropped_by_the_cutoff_is_an_error(tmp_path: Path) -> None:
    """The cutoff may drop cells, not the charge they carry (beyond 1e-3 of sum |rho| dV)."""
    path, cells = _iccing_with_charges(tmp_path, np.random.default_rng(6))
    lines = path.read_text(encoding="utf-8").splitlines()
    first = lines[1].split()
    lines[1] = " ".join(first[:2] + ["1e-9", "5.0", first[4], first[5]])  # a cold cell with much baryon charge
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(InitialConditionError, match=r"iccing\.dat: the particles do not reproduce the grid's net charge B "
                       r"to 0\.001 of its sum \|rhoB\| dV = [0-9.]+: the cells below energy_cutoff = 1e-06 carry 0\.375 of it"):
        from_ccake(path, 2, TAU0, energy_cutoff=1e-6)


def test_a_charge_the_run_does_not_evolve_is_an_error(tmp_path: Path) -> None:
    """A file with charge densities runs with hydro.charges listing them; leaving one out would drop
    it (one line naming the key, the file and the charges to list)."""
    path, _ = _iccing_with_charges(tmp_path, np.random.default_rng(7))
    cfg = {"dimension": 2, "coordinates": "milne",
           "initial_conditions": {"type": "ccake", "file": str(path), "tau0": TAU0, "energy_cutoff": 0.0},
           "eos": {"type": "lattice"}, "hydro": {"charges": ["B", "Q"]}}  # fmt: skip
    with pytest.raises(InitialConditionError, match=r"^relsph: hydro\.charges: .*iccing\.dat: rhoS is non-zero in \d+ particles but "
                       r"the run evolves B, Q; set hydro\.charges: \[B, S, Q\]") as err:
        build_initial_conditions(config_from_dict(cfg))
    assert "\n" not in str(err.value)
    cfg["hydro"]["charges"] = ["B", "S", "Q"]
    state = build_initial_conditions(config_from_dict(cfg))
    assert state.charges.shape == (state.n_particles, 3)
    # without charges at all (and a charge-less EoS)
    with pytest.raises(InitialConditionError, match=r"rhoB is non-zero in \d+ particles but the run evolves none"):
        build_initial_conditions(config_from_dict({**cfg, "eos": {"type": "conformal"}, "hydro": {}}))


def test_ccake_charges_and_diffusion_columns(tmp_path: Path) -> None:
    """CCAKE's 17 columns: rhoB, rhoS, rhoQ are read; its 12 diffusion columns must be zero (not read)."""
    cells = ccake_rows(2, np.random.default_rng(3))
    n = cells["e"].size
    rho_q = np.where(cells["e"] > 0.0, 0.1 * np.arange(n) / n, 0.0)
    state = from_ccake(write_ccake(tmp_path / "ic.dat", cells, {"rhoQ": rho_q}), 2, TAU0)
    keep = cells["e"] > 0.0
    np.testing.assert_array_equal(state.charges[:, 2], rho_q[keep])
    np.testing.assert_array_equal(state.charges[:, :2], 0.0)
    path = write_ccake(tmp_path / "ic.dat", cells)
    lines = path.read_text(encoding="utf-8").splitlines()
    lines = [lines[0]] + [line + " 0" * 12 for line in lines[1:]]
    fields = lines[6].split()
    fields[len(CCAKE_COLUMNS) + 2] = "0.25"  # qB2 on line 7
    lines[6] = " ".join(fields)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(InitialConditionError, match=r"ic\.dat: line 7: qB2 = 0\.25 is non-zero \(1 non-zero entries\): initial "
                       r"diffusion currents are not read") as err:
        from_ccake(path, 2, TAU0)
    assert str(err.value).startswith("relsph: initial_conditions.file: ") and "\n" not in str(err.value)


def _ccake_lines(tmp_path: Path, dimension: int = 2) -> tuple[Path, list[str]]:
    path = write_ccake(tmp_path / "ic.dat", ccake_rows(dimension, np.random.default_rng(4)))
    return path, path.read_text(encoding="utf-8").splitlines()


def _replace(line: str, column: str, value: str) -> str:
    fields = line.split()
    fields[CCAKE_COLUMNS.index(column)] = value
    return " ".join(fields)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda L: L[:6] + [" ".join(L[6].split()[:12])] + L[7:], r"foo\.dat: line 7: expected 17 columns, got 12$"),
        (lambda L: L[:1] + [" ".join(L[1].split()[:12])] + L[2:], r"foo\.dat: line 2: expected 17 columns \(CCAKE; 29 with diffusion currents\) or 6 \(ICCING\), got 12$"),
        (lambda L: L[:6] + [_replace(L[6], "uy", "abc")] + L[7:], r"foo\.dat: line 7: column 9: cannot read 'abc' as a number$"),
        (lambda L: L[:6] + [_replace(L[6], "e", "nan")] + L[7:], r"foo\.dat: line 7: e is not finite \(nan\)$"),
        (lambda L: L[:6] + [_replace(L[6], "e", "-1.5")] + L[7:], r"foo\.dat: line 7: e = -1\.5 is negative \(1 negative rows\)$"),
        (lambda L: L[:6] + [_replace(L[6], "x", "0.1")] + L[7:], r"foo\.dat: line 7: x = 0\.1 is not on the header's lattice"),
        (lambda L: L[:6] + [L[3]] + L[7:], r"foo\.dat: line 7: the same cell as line 4 \(x, y equal\)$"),
        (lambda L: L[:6] + [_replace(L[6], "eta", "0.4")] + L[7:], r"foo\.dat: line 7: eta = 0\.4 differs from the first row's 0: a \(2\+1\)D run reads one eta slice"),
        (lambda L: L[:6] + [_replace(L[6], "ueta", "0.1")] + L[7:], r"foo\.dat: line 7: ueta = 0\.1 is non-zero: a \(2\+1\)D boost-invariant run"),
        (lambda L: L[:6] + [_replace(L[6], "pietaeta", "3.0")] + L[7:], r"foo\.dat: line 7: the shear stress is not traceless"),
        (lambda L: ["#0 0.25 0.3"] + L[1:], r"foo\.dat: line 1: header: expected 8 numbers '#0 dx dy deta 0 xmin ymin etamin' \(CCAKE\) or 6"),
        (lambda L: ["#0 -0.25 0.3 0.4 0 -1 -1.2 0"] + L[1:], r"foo\.dat: line 1: header: dx must be > 0, got -0\.25$"),
        (lambda L: ["0 0.25 0.3 0 -1 -1.2"] + L[1:], r"foo\.dat: line 1: a 17-column CCAKE file needs the 8-number header"),
        (lambda L: L[:1], r"foo\.dat: no data rows after the header$"),
        (lambda L: [], r"foo\.dat: empty file"),
    ],
)
def test_ccake_malformed(tmp_path: Path, edit: Any, message: str) -> None:
    _, lines = _ccake_lines(tmp_path)
    path = tmp_path / "foo.dat"
    path.write_text("\n".join(edit(lines)) + "\n", encoding="utf-8")
    with pytest.raises(InitialConditionError, match=message) as err:
        from_ccake(path, 2, TAU0)
    assert str(err.value).startswith(f"relsph: initial_conditions.file: {path}: ") and "\n" not in str(err.value)


def test_ccake_blank_and_comment_lines_are_skipped(tmp_path: Path) -> None:
    path, lines = _ccake_lines(tmp_path)
    reference = from_ccake(path, 2, TAU0)
    path.write_text("\n".join(lines[:3] + ["", "# a comment", "   "] + lines[3:]) + "\n", encoding="utf-8")
    again = from_ccake(path, 2, TAU0)
    np.testing.assert_array_equal(again.position, reference.position)
    # a malformed row is named by its line number in the file, comments included
    path.write_text("\n".join(lines[:3] + ["", "# a comment"] + [" ".join(lines[3].split()[:5])] + lines[4:]) + "\n", encoding="utf-8")
    with pytest.raises(InitialConditionError, match=r"line 6: expected 17 columns, got 5$"):
        from_ccake(path, 2, TAU0)
    assert read_ccake(write_ccake(tmp_path / "ok.dat", ccake_rows(3, np.random.default_rng(4)))).format == "ccake"


def test_ccake_config_and_viscous_wiring(tmp_path: Path) -> None:
    write_ccake(tmp_path / "ic.dat", ccake_rows(3, np.random.default_rng(5)))
    base = {"dimension": 3, "initial_conditions": {"type": "ccake", "file": "ic.dat", "tau0": TAU0, "energy_cutoff": 0.0}}
    cfg = config_from_dict(base, base_dir=tmp_path)
    assert math.isclose(cfg.sph.h, 2 * 0.3) and math.isclose(cfg.sph.h_eta, 2 * DETA)
    assert cfg.viscous_initialisation() == "none"
    state = build_initial_conditions(cfg)
    assert state.shear_stress is not None and state.n_particles > 0
    viscous = {**base, "hydro": {"shear": {"model": "constant", "eta_over_s": 0.1}}}
    cfg = config_from_dict(viscous, base_dir=tmp_path)
    assert cfg.provides_viscous_initial_state()
    assert cfg.viscous_initialisation() == "analytic"  # hydro.initial auto: the file's pi
    from relsph.run import initialise_arguments

    args = initialise_arguments(cfg, build_initial_conditions(cfg))
    assert args["shear_stress"].shape == (state.n_particles, 10)
    # ICCING files carry no viscous state
    cells = ccake_rows(2, np.random.default_rng(6))
    table = np.stack([cells["x"], cells["y"], cells["e"], *([np.zeros(cells["e"].size)] * 3)], axis=1)
    (tmp_path / "iccing.dat").write_text(f"0 {DX} {DY} 0 -1 -1.2\n" + "\n".join(" ".join(map(repr, r)) for r in table.tolist()), encoding="utf-8")
    iccing = {"initial_conditions": {"type": "ccake", "file": "iccing.dat", "energy_cutoff": 0.0}, "hydro": {"shear": {"model": "constant"}}}
    assert config_from_dict(iccing, base_dir=tmp_path).viscous_initialisation() == "navier_stokes"
    with pytest.raises(ConfigError, match=r"hydro.initial analytic: initial_conditions.file iccing.dat carries no initial shear stress"):
        config_from_dict({**iccing, "hydro": {"shear": {"model": "constant"}, "initial": "analytic"}}, base_dir=tmp_path)
    with pytest.raises(ConfigError, match=r"'ccake' needs dimension 2 or 3 with coordinates milne"):
        config_from_dict({**iccing, "dimension": 1}, base_dir=tmp_path)


# ----------------------------------------------------------------------------------------- buffer


def block_file(tmp_path: Path, k: int = 4) -> tuple[Path, float]:
    """A CCAKE (2+1)D file on a 12×12 lattice whose only non-empty cells are a k×k block."""
    xs = DX * np.arange(12)
    ys = DY * np.arange(12)
    xx, yy = (m.ravel() for m in np.meshgrid(xs, ys, indexing="ij"))
    i, j = np.rint(xx / DX), np.rint(yy / DY)
    e = np.where((i >= 4) & (i < 4 + k) & (j >= 5) & (j < 5 + k), 3.0, 0.0)
    n = e.size
    z = np.zeros(n)
    cells = {"x": xx, "y": yy, "eta": z, "e": e, "u": np.zeros((n, 3)), "pi": np.zeros((n, 6)), "Pi": z}
    return write_ccake(tmp_path / "block.dat", cells), float(e.sum()) * DX * DY


@pytest.mark.parametrize("layers", [1, 2, 3])
def test_buffer_particles(tmp_path: Path, layers: int) -> None:
    k = 4
    path, total = block_file(tmp_path, k)
    plain = from_ccake(path, 2, TAU0, energy_cutoff=0.0)
    assert plain.n_particles == k * k and plain.totals["buffer_particles"] == 0
    value = 1e-6
    state = from_ccake(path, 2, TAU0, energy_cutoff=0.0, buffer=BufferSpec(True, value, layers))
    n_buffer = (k + 2 * layers) ** 2 - k * k  # every cell within `layers` (Chebyshev) of the block
    assert state.n_particles == k * k + n_buffer
    assert int(state.buffer.sum()) == n_buffer and not state.buffer[: k * k].any()
    buf = state.position[state.buffer]
    i = np.rint(buf[:, 0] / DX).astype(int)
    j = np.rint(buf[:, 1] / DY).astype(int)
    np.testing.assert_allclose(buf[:, 0], i * DX, atol=1e-12)  # on the lattice
    np.testing.assert_allclose(buf[:, 1], j * DY, atol=1e-12)
    inside = (i >= 4) & (i < 4 + k) & (j >= 5) & (j < 5 + k)
    assert not inside.any()  # never on a kept cell
    chebyshev = np.maximum(np.maximum(4 - i, i - (3 + k)), np.maximum(5 - j, j - (4 + k)))
    assert chebyshev.min() == 1 and chebyshev.max() == layers
    assert len({(a, b) for a, b in zip(i, j)}) == n_buffer  # no duplicates
    np.testing.assert_array_equal(state.values[state.buffer], value)
    np.testing.assert_array_equal(state.u[state.buffer], 0.0)
    np.testing.assert_array_equal(state.shear_stress[state.buffer], 0.0)
    np.testing.assert_array_equal(state.bulk_pressure[state.buffer], 0.0)
    assert math.isclose(state.totals["buffer"], n_buffer * value * DX * DY, rel_tol=1e-12)
    assert math.isclose(state.totals["particles"], total + n_buffer * value * DX * DY, rel_tol=1e-12)
    # a buffer that carries too much energy fails the total check, naming the numbers
    with pytest.raises(InitialConditionError, match=rf"block\.dat: the particles do not reproduce .* in {n_buffer} buffer particles\), relative difference \+.*buffer\.energy_density"):
        from_ccake(path, 2, TAU0, energy_cutoff=0.0, buffer=BufferSpec(True, 0.1, layers))


def test_buffer_config(tmp_path: Path) -> None:
    path, _ = block_file(tmp_path)
    d = {"initial_conditions": {"type": "ccake", "file": str(path), "energy_cutoff": 1e-5, "buffer": {"enabled": True}}}
    state = build_initial_conditions(config_from_dict(d))
    assert state.n_particles == 16 + (4 + 4) ** 2 - 16
    np.testing.assert_array_equal(state.values[state.buffer], 1e-5)  # defaults to the cutoff
    d["initial_conditions"]["energy_cutoff"] = 0.0
    with pytest.raises(InitialConditionError, match=r"buffer.energy_density: the buffer needs a value > 0"):
        build_initial_conditions(config_from_dict(d))
    with pytest.raises(ConfigError, match=r"initial_conditions.buffer.layers must be >= 1, got 0"):
        config_from_dict({"initial_conditions": {**d["initial_conditions"], "buffer": {"layers": 0}}})
    with pytest.raises(ConfigError, match=r"unknown key initial_conditions.buffer.depth"):
        config_from_dict({"initial_conditions": {**d["initial_conditions"], "buffer": {"depth": 2}}})


# ----------------------------------------------------------------------------------------- grid3d


def grid3d_data() -> dict[str, np.ndarray]:
    x = np.linspace(-1.0, 1.0, 9)  # 0.25
    y = np.linspace(-0.9, 0.9, 7)  # 0.3
    eta = np.linspace(-1.0, 1.0, 5)  # 0.5
    xx, yy, ee = np.meshgrid(x, y, eta, indexing="ij")
    e = np.maximum(0.0, 4.0 * np.exp(-(xx**2) - 2 * yy**2 - ee**2) - 0.1)
    rng = np.random.default_rng(7)
    pi = rng.standard_normal(e.shape + (10,)) * 0.01
    return {
        "x": x, "y": y, "eta": eta, "energy_density": e,
        "ux": 0.1 * xx, "uy": 0.2 * yy, "ueta": 0.3 * ee,
        "shear_stress": pi, "bulk_pressure": -0.01 * e, "rhoB": np.zeros_like(e),
    }  # fmt: skip


def write_grid(path: Path, data: dict[str, np.ndarray]) -> Path:
    if path.suffix == ".npz":
        np.savez(path, **data)
    else:
        with h5py.File(path, "w") as f:
            for k, v in data.items():
                f.create_dataset(k, data=v)
    return path


@pytest.mark.parametrize("suffix", [".npz", ".h5"])
def test_grid3d_round_trip(tmp_path: Path, suffix: str) -> None:
    data = grid3d_data()
    path = write_grid(tmp_path / f"g{suffix}", data)
    state = from_grid3d(path, energy_cutoff=0.0)
    keep = data["energy_density"] > 0.0
    xx, yy, ee = np.meshgrid(data["x"], data["y"], data["eta"], indexing="ij")
    np.testing.assert_allclose(state.position, np.stack([xx[keep], yy[keep], ee[keep]], axis=1), atol=1e-12)
    np.testing.assert_allclose(state.u, np.stack([data[k][keep] for k in ("ux", "uy", "ueta")], axis=1), rtol=1e-14)
    np.testing.assert_allclose(state.shear_stress, data["shear_stress"][keep], rtol=1e-14)
    np.testing.assert_allclose(state.bulk_pressure, data["bulk_pressure"][keep], rtol=1e-14)
    volume = 0.25 * 0.3 * 0.5
    total = float(data["energy_density"].sum()) * volume
    assert abs(float(np.sum(state.values * state.cell_volume)) - total) <= 1e-12 * total
    # the energy/velocity part is exactly what type: file reads
    plain = from_file(write_grid(tmp_path / f"plain{suffix}", {k: v for k, v in data.items() if k not in ("shear_stress", "bulk_pressure")}), 3, "milne")
    np.testing.assert_allclose(plain.position, state.position, atol=1e-12)
    np.testing.assert_array_equal(plain.values, state.values)


def test_grid3d_malformed_and_charges(tmp_path: Path) -> None:
    data = grid3d_data()
    charged = dict(data, rhoS=np.where(data["energy_density"] > 3.8, 0.5, 0.0))
    state = from_grid3d(write_grid(tmp_path / "g.npz", charged))
    keep = data["energy_density"] > 0.0
    np.testing.assert_array_equal(state.charges[:, 1], charged["rhoS"][keep])
    np.testing.assert_array_equal(state.charges[:, [0, 2]], 0.0)
    plain = from_file(write_grid(tmp_path / "plain.npz", {k: v for k, v in charged.items() if k not in ("shear_stress", "bulk_pressure")}), 3, "milne")
    np.testing.assert_array_equal(plain.charges, state.charges)
    assert plain.charge_field == "charge_density"
    nan_rho = dict(charged, rhoB=np.where(data["energy_density"] > 3.8, np.nan, 0.0))
    with pytest.raises(InitialConditionError, match=r"g\.npz: dataset 'rhoB' has 1 non-finite entries \(first at index \(4, 3, 2\)\)"):
        from_grid3d(write_grid(tmp_path / "g.npz", nan_rho))
    with pytest.raises(InitialConditionError, match=r"dataset 'shear_stress' has shape \(9, 7, 5, 6\), expected \(9, 7, 5, 10\)"):
        from_grid3d(write_grid(tmp_path / "g.npz", dict(data, shear_stress=np.zeros((9, 7, 5, 6)))))
    nan_pi = data["shear_stress"].copy()
    nan_pi[1, 2, 3, 4] = np.nan
    with pytest.raises(InitialConditionError, match=r"dataset 'shear_stress' has 1 non-finite entries \(first at index \(1, 2, 3, 4\)\)"):
        from_grid3d(write_grid(tmp_path / "g.npz", dict(data, shear_stress=nan_pi)))
    with pytest.raises(InitialConditionError, match=r"dataset 'bulk_pressure' has shape \(9, 7\), expected \(9, 7, 5\)"):
        from_grid3d(write_grid(tmp_path / "g.npz", dict(data, bulk_pressure=np.zeros((9, 7)))))
    # type: file never drops initial viscous data silently (its charges: test above)
    with pytest.raises(InitialConditionError, match=r"dataset 'shear_stress' \(initial viscous data\) is read by initial_conditions.type grid3d only"):
        from_file(write_grid(tmp_path / "g.npz", data), 3, "milne")


def test_grid3d_config(tmp_path: Path) -> None:
    write_grid(tmp_path / "g.h5", grid3d_data())
    d = {"dimension": 3, "initial_conditions": {"type": "grid3d", "path": "g.h5", "energy_cutoff": 0.0}, "hydro": {"shear": {"model": "constant"}}}
    cfg = config_from_dict(d, base_dir=tmp_path)
    assert math.isclose(cfg.sph.h, 0.6) and math.isclose(cfg.sph.h_eta, 1.0)
    assert cfg.viscous_initialisation() == "analytic"
    assert build_initial_conditions(cfg).shear_stress is not None
    with pytest.raises(ConfigError, match=r"initial_conditions.type grid3d requires dimension 3, coordinates milne, got dimension 2"):
        config_from_dict({**d, "dimension": 2}, base_dir=tmp_path)


# ----------------------------------------------------------------------------------------- runs


def test_trento_event_runs(tmp_path: Path) -> None:
    """A TRENTo event through the engine: the particles are accepted and conserve energy."""
    from relsph.run import run_simulation

    write_trento_h5(tmp_path / "e.h5", [trento_grid()])
    cfg = config_from_dict(
        {
            "initial_conditions": {"type": "trento", "path": "e.h5", "grid_spacing": STEP, "energy_cutoff": 0.01, "buffer": {"enabled": True, "energy_density": 1e-4, "layers": 1}},
            "time": {"tau_end": 0.8},
            "output": {"file": str(tmp_path / "out.h5")},
        },
        base_dir=tmp_path,
    )
    result = run_simulation(cfg, progress=False)
    assert result.particles == build_initial_conditions(cfg).n_particles


@pytest.mark.parametrize("dimension", [2, 3])
def test_ccake_viscous_state_reaches_the_engine(tmp_path: Path, dimension: int) -> None:
    """The engine keeps five components of pi and rebuilds the rest: its state at tau0 must
    equal the converted CCAKE tensor, which checks the tetrad, transversality and trace."""
    from relsph import _core
    from relsph.run import initialise_arguments, make_settings

    cells = ccake_rows(dimension, np.random.default_rng(8))
    cells["pi"] *= 0.01
    path = write_ccake(tmp_path / "v.dat", cells)
    cfg = config_from_dict(
        {
            "dimension": dimension,
            "initial_conditions": {"type": "ccake", "file": str(path), "tau0": TAU0, "energy_cutoff": 0.0},
            "hydro": {"shear": {"model": "constant", "eta_over_s": 0.1}},
        }
    )
    assert cfg.viscous_initialisation() == "analytic"
    state = build_initial_conditions(cfg)
    sim = _core.Simulation(make_settings(cfg))
    extra = initialise_arguments(cfg, state)
    assert set(extra) == {"navier_stokes", "shear_stress"} and extra["navier_stokes"] is False
    sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values, **extra)
    first = sim.snapshot()
    scale = float(np.abs(state.shear_stress).max())
    assert np.max(np.abs(np.asarray(first["shear_stress"]) - state.shear_stress)) < 1e-12 * scale
    np.testing.assert_allclose(np.asarray(first["energy_density"]), state.values, rtol=1e-12)
