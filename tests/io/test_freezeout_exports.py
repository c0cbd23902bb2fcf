"""Freeze-out surface: reading the HDF5 group, the frzout / iSS / CCAKE exports and their round
trips, and the Cooper-Frye particle number (closed form and direct momentum integration).

Surfaces are synthetic: built here and written with h5py in the layout of docs/freezeout.md, so
none of this needs the engine's freeze-out finder.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import kv

from relsph._core import HBARC
from relsph.freezeout import (
    ISS_COLUMNS,
    FreezeoutError,
    Surface,
    bessel_k,
    cartesian_to_milne,
    ccake_columns,
    cooper_frye_yield,
    cooper_frye_yield_direct,
    equilibrium_density,
    milne_to_cartesian,
    read_ccake,
    read_iss,
    read_surface,
    to_frzout,
    write_ccake,
    write_iss,
    write_surface,
)
from relsph.freezeout.surface import CANONICAL_UNITS, tensor_to_triangle, triangle_to_tensor

M_PION = 0.13957  # GeV, charged pion
T_FO = 0.15  # GeV

# the units write_surface writes, for the datasets these surfaces have (no diffusion)
UNITS = {k: v for k, v in CANONICAL_UNITS.items() if k != "diffusion_current"}


# ------------------------------------------------------------------------------------------
# synthetic surfaces


def _boost(u: np.ndarray) -> np.ndarray:
    """Pure boosts (N×4×4) taking (1, 0, 0, 0) to u (tetrad components)."""
    n = u.shape[0]
    L = np.zeros((n, 4, 4))
    L[:, 0, 0] = u[:, 0]
    L[:, 0, 1:] = u[:, 1:]
    L[:, 1:, 0] = u[:, 1:]
    L[:, 1:, 1:] = np.eye(3) + u[:, 1:, None] * u[:, None, 1:] / (1 + u[:, 0])[:, None, None]
    return L


def _shear(u: np.ndarray, active: list[int], rng: np.random.Generator, scale: float) -> np.ndarray:
    """Traceless, transverse pi^{mu nu} (N×10 triangle): a random traceless spatial tensor in
    the rest frame, non-zero only between the ``active`` spatial axes, boosted by u."""
    n = u.shape[0]
    rest = np.zeros((n, 4, 4))
    for i in active:
        for j in active:
            if i <= j:
                v = rng.normal(0, scale, n)
                rest[:, i, j] = rest[:, j, i] = v
    trace = rest[:, 1, 1] + rest[:, 2, 2] + rest[:, 3, 3]
    for i in (1, 2, 3):
        rest[:, i, i] -= trace / 3.0
    L = _boost(u)
    return tensor_to_triangle(np.einsum("nac,ncd,nbd->nab", L, rest, L))


def make_arrays(coordinates: str, dimension: int, n: int = 40, seed: int = 1,
                viscous: bool = True) -> dict[str, Any]:
    """Arrays and attributes of a random, physically sensible surface of the given geometry."""
    rng = np.random.default_rng(seed)
    milne = coordinates == "milne"
    # active spatial axes: Milne (1+1)D has eta only; Cartesian (1+1)D has x only
    if milne:
        axes = {1: [3], 2: [1, 2], 3: [1, 2, 3]}[dimension]
    else:
        axes = [1, 2, 3][:dimension]
    position = np.zeros((n, 4))
    position[:, 0] = rng.uniform(0.6, 8.0, n)  # tau (t)
    for a in axes:
        position[:, a] = rng.uniform(-2.0, 2.0, n) if (milne and a == 3) else rng.uniform(-5, 5, n)
    if not milne and dimension == 3:
        position[:, 0] = 10.0 + rng.uniform(0, 2.0, n)  # inside the light cone for Milne
    u = np.zeros((n, 4))
    for a in axes:
        u[:, a] = rng.normal(0, 0.7, n)
    u[:, 0] = np.sqrt(1 + (u[:, 1:] ** 2).sum(axis=1))
    J = position[:, 0] if milne else np.ones(n)
    dsigma = np.zeros((n, 4))
    dsigma[:, 0] = J * rng.uniform(0.05, 0.3, n)
    for a in axes:
        dsigma[:, a] = J * rng.uniform(-0.2, 0.2, n)
        if milne and a == 3:
            dsigma[:, a] *= position[:, 0]  # coordinate ds_eta carries one more tau
    T = rng.uniform(0.145, 0.155, n)
    e = 13.0 * T**4 / HBARC**3
    out = {
        "attrs": {"criterion": "temperature", "value": T_FO, "coordinates": coordinates,
                  "dimension": dimension},
        "position": position,
        "dsigma": dsigma,
        "u": u,
        "temperature": T,
        "chemical_potential": np.zeros((n, 3)),
        "energy_density": e,
        "pressure": e / 3.0,
        "shear_stress": _shear(u, axes, rng, 0.02) if viscous else np.zeros((n, 10)),
        "bulk_pressure": rng.normal(0, 0.005, n) if viscous else np.zeros(n),
    }
    return out


def write_layout(path: Path, arrays: dict[str, Any], *, units: dict[str, str] | None = None,
                 skip: tuple[str, ...] = (), skip_units: tuple[str, ...] = ()) -> Path:
    """Write ``arrays`` as the engine's ``freezeout`` group, with h5py directly."""
    units = dict(UNITS, **(units or {}))
    coords = arrays["attrs"]["coordinates"]
    units.setdefault("position", "fm, fm, fm, 1" if coords == "milne" else "fm, fm, fm, fm")
    with h5py.File(path, "w") as f:
        f.attrs["coordinates"] = coords
        f.attrs["dimension"] = arrays["attrs"]["dimension"]
        g = f.create_group("freezeout")
        for k, v in arrays["attrs"].items():
            g.attrs[k] = v
        for name, data in arrays.items():
            if name == "attrs" or name in skip:
                continue
            ds = g.create_dataset(name, data=data)
            if name not in skip_units:
                ds.attrs["units"] = units[name]
    return path


def surface_of(coordinates: str, dimension: int, **kw: Any) -> Surface:
    a = make_arrays(coordinates, dimension, **kw)
    attrs = a.pop("attrs")
    return Surface(**attrs, **a)


def assert_surfaces_close(a: Surface, b: Surface, rtol: float, atol_scale: float = 0.0) -> None:
    assert (a.coordinates, a.dimension, a.criterion) == (b.coordinates, b.dimension, b.criterion)
    assert a.value == pytest.approx(b.value, rel=rtol)
    for name in ("position", "dsigma", "u", "temperature", "chemical_potential",
                 "energy_density", "pressure", "shear_stress", "bulk_pressure"):
        x, y = getattr(a, name), getattr(b, name)
        atol = atol_scale * max(1e-300, float(np.abs(x).max(initial=0.0)))
        np.testing.assert_allclose(y, x, rtol=rtol, atol=atol, err_msg=name)


GEOMETRIES = [("milne", 1), ("milne", 2), ("milne", 3), ("cartesian", 1), ("cartesian", 2),
              ("cartesian", 3)]


# ------------------------------------------------------------------------------------------
# reading the HDF5 group


@pytest.mark.parametrize("coordinates,dimension", GEOMETRIES)
def test_read_surface_returns_the_layout(tmp_path: Path, coordinates: str, dimension: int) -> None:
    arrays = make_arrays(coordinates, dimension)
    path = write_layout(tmp_path / "run.h5", arrays)
    s = read_surface(path)
    assert len(s) == 40 and s.path == str(path)
    assert (s.coordinates, s.dimension, s.criterion, s.value) == (coordinates, dimension,
                                                                  "temperature", T_FO)
    for name, data in arrays.items():
        if name != "attrs":
            np.testing.assert_array_equal(getattr(s, name), data)
    assert s.units["temperature"] == "GeV" and s.units["dsigma"] == "fm^3"
    assert s.boost_invariant == (coordinates == "milne" and dimension == 2)


def test_write_surface_round_trip(tmp_path: Path) -> None:
    s = surface_of("milne", 3)
    path = write_surface(s, tmp_path / "out.h5")
    back = read_surface(path)
    assert_surfaces_close(s, back, rtol=0)
    with pytest.raises(FreezeoutError, match="exists"):
        write_surface(s, path)
    write_surface(s, path, overwrite=True)


def test_empty_surface(tmp_path: Path) -> None:
    a = make_arrays("milne", 2, n=0)
    s = read_surface(write_layout(tmp_path / "e.h5", a))
    assert len(s) == 0 and s.volume == 0.0
    assert cooper_frye_yield(s, M_PION, 1) == 0.0
    assert cooper_frye_yield_direct(s, M_PION, 1) == 0.0


def _broken(kind: str, arrays: dict[str, Any]) -> dict[str, Any]:
    if kind == "nan":
        arrays["pressure"][3] = np.nan
    elif kind == "shape":
        arrays["shear_stress"] = arrays["shear_stress"][:, :6]
    elif kind == "rows":
        arrays["temperature"] = arrays["temperature"][:-1]
    elif kind == "criterion":
        arrays["attrs"]["criterion"] = "entropy"
    elif kind == "u_eta":  # u^eta instead of tau u^eta
        arrays["u"][:, 3] /= arrays["position"][:, 0] * 3.0
    elif kind == "temperature":
        arrays["temperature"][5] = -0.1
    return arrays


@pytest.mark.parametrize("kind,needle", [
    ("nan", "freezeout/pressure: non-finite value in element 3"),
    ("shape", "freezeout/shear_stress: shape must be N×10"),
    ("rows", "freezeout/temperature: shape"),
    ("criterion", "criterion must be temperature or energy_density"),
    ("u_eta", "freezeout/u: u^mu u_mu must be 1"),
    ("temperature", "freezeout/temperature: must be > 0"),
])
def test_read_surface_rejects_bad_values(tmp_path: Path, kind: str, needle: str) -> None:
    path = write_layout(tmp_path / "bad.h5", _broken(kind, make_arrays("milne", 3)))
    with pytest.raises(FreezeoutError) as err:
        read_surface(path)
    msg = str(err.value)
    assert msg.startswith("relsph: freezeout:") and str(path) in msg and needle in msg
    assert "\n" not in msg


def test_read_surface_rejects_bad_files(tmp_path: Path) -> None:
    with pytest.raises(FreezeoutError, match="file not found"):
        read_surface(tmp_path / "missing.h5")
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5", encoding="utf-8")
    with pytest.raises(FreezeoutError, match="cannot read .*junk.h5 as HDF5"):
        read_surface(junk)
    nogroup = tmp_path / "nogroup.h5"
    with h5py.File(nogroup, "w") as f:
        f.create_group("snapshots")
    with pytest.raises(FreezeoutError, match="no group 'freezeout'"):
        read_surface(nogroup)
    a = make_arrays("milne", 2)
    p = write_layout(tmp_path / "nods.h5", a, skip=("bulk_pressure",))
    with pytest.raises(FreezeoutError, match=r"nods.h5: freezeout/bulk_pressure: missing dataset"):
        read_surface(p)
    p = write_layout(tmp_path / "nounits.h5", make_arrays("milne", 2), skip_units=("dsigma",))
    with pytest.raises(FreezeoutError, match=r"freezeout/dsigma: missing attribute 'units'"):
        read_surface(p)
    p = write_layout(tmp_path / "fmunits.h5", make_arrays("milne", 2),
                     units={"temperature": "1/fm"})
    with pytest.raises(FreezeoutError, match=r"freezeout/temperature: units '1/fm': expected GeV"):
        read_surface(p)
    p = write_layout(tmp_path / "e4.h5", make_arrays("milne", 2),
                     units={"energy_density": "1/fm^4"})
    with pytest.raises(FreezeoutError, match=r"energy_density: units '1/fm\^4'"):
        read_surface(p)
    a = make_arrays("milne", 2)
    del a["attrs"]["value"]
    with pytest.raises(FreezeoutError, match="missing attribute 'value'"):
        read_surface(write_layout(tmp_path / "noval.h5", a))


# ------------------------------------------------------------------------------------------
# coordinates


def test_milne_cartesian_conversion_is_exact_and_invertible() -> None:
    s = surface_of("milne", 3, n=60, seed=4)
    c = milne_to_cartesian(s)
    assert c.coordinates == "cartesian" and c.dimension == 3
    np.testing.assert_allclose(c.u_dot_dsigma(), s.u_dot_dsigma(), rtol=1e-12)
    t, z = c.position[:, 0], c.position[:, 3]
    np.testing.assert_allclose(np.sqrt(t**2 - z**2), s.position[:, 0], rtol=1e-12)
    back = cartesian_to_milne(c)
    assert_surfaces_close(s, back, rtol=1e-10, atol_scale=1e-12)
    # pi stays traceless and transverse: pi^{mu nu} u_nu = 0 in Cartesian components
    g = np.diag([1.0, -1.0, -1.0, -1.0])
    pi = triangle_to_tensor(c.shear_stress)
    np.testing.assert_allclose(np.einsum("nab,bc,nc->na", pi, g, c.u), 0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("naa->n", pi @ g), 0, atol=1e-12)
    with pytest.raises(FreezeoutError, match="boost-invariant"):
        milne_to_cartesian(surface_of("milne", 2))
    with pytest.raises(FreezeoutError, match="no z axis"):
        cartesian_to_milne(surface_of("cartesian", 2))


# ------------------------------------------------------------------------------------------
# frzout


def test_to_frzout_boost_invariant_hand_computed_element() -> None:
    """One (2+1)D element: tau = 2 fm, d sigma_mu = tau (0.5, -0.1, 0.05, 0) fm^3 per unit
    eta_s, v = (0.3, -0.4). frzout wants sigma = (0.5, -0.1, 0.05) (no tau) and v itself;
    it scales sigma by 2 ymax tau, so its volume sum u.sigma is 2 ymax u.d sigma."""
    tau, vx, vy = 2.0, 0.3, -0.4
    gamma = 1 / math.sqrt(1 - vx**2 - vy**2)
    u = np.array([[gamma, gamma * vx, gamma * vy, 0.0]])
    pi = _shear(u, [1, 2], np.random.default_rng(0), 0.01)
    s = Surface(coordinates="milne", dimension=2, criterion="temperature", value=T_FO,
                position=[[tau, 1.0, -2.0, 0.0]], dsigma=[[tau * 0.5, -tau * 0.1, tau * 0.05, 0.0]],
                u=u, temperature=[T_FO], chemical_potential=np.zeros((1, 3)),
                energy_density=[0.3], pressure=[0.1], shear_stress=pi, bulk_pressure=[-0.004])
    out = to_frzout(s, ymax=1.0)
    assert set(out) == {"x", "sigma", "v", "pi", "Pi", "ymax"} and out["ymax"] == 1.0
    np.testing.assert_allclose(out["x"], [[2.0, 1.0, -2.0]])
    np.testing.assert_allclose(out["sigma"], [[0.5, -0.1, 0.05]], rtol=1e-15)
    np.testing.assert_allclose(out["v"], [[0.3, -0.4]], rtol=1e-14)
    assert set(out["pi"]) == {"xx", "yy", "xy"}
    np.testing.assert_array_equal(out["pi"]["xy"], pi[:, 5])
    np.testing.assert_array_equal(out["Pi"], [-0.004])
    # frzout's own construction (its Surface.__cinit__): sigma^mu = (s_t, -s_x, -s_y) * 2 ymax
    # tau, u = gamma (1, v), volume = sigma^mu u_mu (Minkowski metric)
    sig = np.array([0.5, 0.1, -0.05]) * 2 * 1.0 * tau
    volume = gamma * (sig[0] - sig[1] * vx - sig[2] * vy)
    assert volume == pytest.approx(2 * 1.0 * s.volume, rel=1e-14)
    assert volume == pytest.approx(2 * tau * gamma * (0.5 - 0.1 * vx + 0.05 * vy), rel=1e-14)
    assert "pi" not in to_frzout(s, viscous=False)


@pytest.mark.parametrize("coordinates,dimension", [("milne", 3), ("milne", 1), ("cartesian", 3)])
def test_to_frzout_3d_is_cartesian(coordinates: str, dimension: int) -> None:
    s = surface_of(coordinates, dimension, seed=7)
    out = to_frzout(s)
    assert out["x"].shape == (40, 4) and out["sigma"].shape == (40, 4) and out["v"].shape == (40, 3)
    assert "ymax" not in out and set(out["pi"]) == {"xx", "yy", "xy", "xz", "yz"}
    v2 = (out["v"] ** 2).sum(axis=1)
    assert (v2 < 1).all()
    gamma = 1 / np.sqrt(1 - v2)
    # frzout's volume: sigma^mu u_mu with sigma^mu = (s_t, -s_i)
    vol = gamma * (out["sigma"][:, 0] + (out["sigma"][:, 1:] * out["v"]).sum(axis=1))
    np.testing.assert_allclose(vol, s.u_dot_dsigma(), rtol=1e-12)
    c = milne_to_cartesian(s)
    np.testing.assert_allclose(out["pi"]["xz"], c.shear_stress[:, 6])
    np.testing.assert_allclose(out["x"][:, 0] ** 2 - out["x"][:, 3] ** 2,
                               (s.position[:, 0] ** 2 if coordinates == "milne"
                                else s.position[:, 0] ** 2 - s.position[:, 3] ** 2), rtol=1e-12)


def test_to_frzout_rejects_cartesian_slabs() -> None:
    for d in (1, 2):
        with pytest.raises(FreezeoutError, match="frzout takes"):
            to_frzout(surface_of("cartesian", d))


def test_frzout_volume_times_density_is_the_cooper_frye_yield() -> None:
    """With frzout installed (a source build; skipped otherwise): frzout documents the mean
    number of sampled particles as surface.volume * hrg.density()."""
    frzout = pytest.importorskip("frzout")
    s = surface_of("milne", 2, viscous=False)
    s = s.replace(temperature=np.full(len(s), T_FO))
    ymax = 0.5
    fs = frzout.Surface(**to_frzout(s, ymax=ymax, viscous=False))
    hrg = frzout.HRG(T_FO, species=[211], res_width=False)  # pi+ and pi-
    ours = 2 * ymax * cooper_frye_yield(s, M_PION, 2, -1)
    assert fs.volume * hrg.density() == pytest.approx(ours, rel=1e-3)


def test_frzout_samples_the_cooper_frye_yield() -> None:
    """With frzout installed: a time-like (2+1)D surface (d sigma_mu = V tau u_mu, so p.d sigma
    > 0 everywhere and frzout drops nothing) sampled 4000 times gives relsph's pi+ + pi-
    number in |y| < 0.5 within 5 standard errors."""
    frzout = pytest.importorskip("frzout")
    rng = np.random.default_rng(5)
    n = 150
    tau = rng.uniform(1, 6, n)
    v = rng.uniform(-0.5, 0.5, (n, 2))
    gamma = 1 / np.sqrt(1 - (v**2).sum(axis=1))
    u = np.stack([gamma, gamma * v[:, 0], gamma * v[:, 1], 0 * gamma], axis=1)
    V = rng.uniform(0.1, 0.5, n)
    lower = u * np.array([1.0, -1.0, -1.0, -1.0])
    s = Surface(coordinates="milne", dimension=2, criterion="temperature", value=T_FO,
                position=np.stack([tau, rng.normal(0, 3, n), rng.normal(0, 3, n), 0 * tau], 1),
                dsigma=(V * tau)[:, None] * lower, u=u, temperature=np.full(n, T_FO),
                chemical_potential=np.zeros((n, 3)), energy_density=np.full(n, 0.3),
                pressure=np.full(n, 0.1), shear_stress=np.zeros((n, 10)), bulk_pressure=np.zeros(n))
    fs = frzout.Surface(**to_frzout(s, ymax=0.5, viscous=False))
    hrg = frzout.HRG(T_FO, species=[211], res_width=False)
    counts = np.array([frzout.sample(fs, hrg).size for _ in range(4000)])
    expected = cooper_frye_yield(s, M_PION, 2, -1)  # per unit eta_s = |y| < 0.5
    assert abs(counts.mean() - expected) < 5 * math.sqrt(expected / counts.size)


# ------------------------------------------------------------------------------------------
# iSS (MUSIC binary surface)


@pytest.mark.parametrize("dimension", [1, 2, 3])
def test_iss_round_trip(tmp_path: Path, dimension: int) -> None:
    s = surface_of("milne", dimension, seed=10 + dimension)
    mu = np.random.default_rng(3).uniform(-0.02, 0.02, (len(s), 3))
    s = s.replace(chemical_potential=mu)
    paths = write_iss(s, tmp_path / "iss")
    assert paths["surface"].stat().st_size == 34 * 4 * len(s)
    back = read_iss(tmp_path / "iss")
    assert back.path == str(paths["surface"])
    assert_surfaces_close(s, back, rtol=2e-6, atol_scale=1e-7)
    assert read_iss(tmp_path / "iss" / "results").dimension == dimension


def test_iss_binary_columns_hand_computed(tmp_path: Path) -> None:
    s = surface_of("milne", 3, n=3, seed=2)
    write_iss(s, tmp_path)
    data = np.fromfile(tmp_path / "results" / "surface.dat", dtype="<f4").reshape(-1, 34)
    assert len(ISS_COLUMNS) == 34 and data.shape == (3, 34)
    i = 1
    tau = s.position[i, 0]
    expect = np.zeros(34)
    expect[0:4] = s.position[i]
    expect[4:8] = s.dsigma[i] / tau
    expect[8:12] = s.u[i]
    expect[12] = s.energy_density[i] / HBARC
    expect[13] = s.temperature[i] / HBARC
    expect[17] = (s.energy_density[i] + s.pressure[i]) / s.temperature[i]
    expect[18:28] = s.shear_stress[i] / HBARC
    expect[28] = s.bulk_pressure[i] / HBARC
    np.testing.assert_allclose(data[i], expect.astype(np.float32), rtol=1e-6, atol=1e-7)
    # iSS's contractions (emissionfunction.cpp): u.dsigma = tau (da0 u0 + u1 da1 + u2 da2 +
    # u3 da3 / tau), u3 = tau u^eta; p.dsigma = tau (pt da0 + px da1 + py da2 + pz da3 / tau)
    d = data.astype(np.float64)
    t = d[:, 0]
    u_dot = t * (d[:, 4] * d[:, 8] + d[:, 9] * d[:, 5] + d[:, 10] * d[:, 6]
                 + d[:, 11] * d[:, 7] / t)
    np.testing.assert_allclose(u_dot, s.u_dot_dsigma(), rtol=1e-5)
    mT, y, px, py = 0.5, 0.3, 0.2, -0.1
    eta = d[:, 3]
    pt, pz = mT * np.cosh(y - eta), mT * np.sinh(y - eta)
    p_dot_iss = t * (pt * d[:, 4] + px * d[:, 5] + py * d[:, 6] + pz * d[:, 7] / t)
    # the same in relsph's coordinate components: p^tau, p^x, p^y, p^eta = pz / tau
    p_dot = (pt * s.dsigma[:, 0] + px * s.dsigma[:, 1] + py * s.dsigma[:, 2]
             + pz / s.position[:, 0] * s.dsigma[:, 3])
    np.testing.assert_allclose(p_dot_iss, p_dot, rtol=1e-5)


def test_iss_parameter_files(tmp_path: Path) -> None:
    s2 = surface_of("milne", 2)
    paths = write_iss(s2, tmp_path / "a")
    music = paths["music_input"].read_text(encoding="utf-8").splitlines()
    for line in ("freeze_surface_in_binary 1", "Include_Bulk_Visc_Yes_1_No_0 1",
                 "Include_Rhob_Yes_1_No_0 0", "turn_on_baryon_diffusion 0", "EOS_to_use 9",
                 "relsph_criterion temperature", "relsph_dimension 2"):
        assert line in music
    params = paths["parameters"].read_text(encoding="utf-8")
    for line in ("hydro_mode = 1", "turn_on_bulk = 1", "turn_on_rhob = 0",
                 "include_deltaf_shear = 1", "include_deltaf_bulk = 1"):
        assert line in params.splitlines()
    ideal = surface_of("milne", 3, viscous=False)
    params = write_iss(ideal, tmp_path / "b")["parameters"].read_text(encoding="utf-8").splitlines()
    assert "hydro_mode = 2" in params and "include_deltaf_shear = 0" in params
    assert "turn_on_bulk = 0" in params
    # a template keeps its other lines and comments; our keys are replaced or appended
    template = tmp_path / "template.dat"
    template.write_text("hydro_mode = 0     # mode\nMC_sampling = 2\nturn_on_bulk = 1  # b\n", encoding="utf-8")
    text = write_iss(ideal, tmp_path / "c", template=template,
                     parameters={"randomSeed": 5})["parameters"].read_text(encoding="utf-8").splitlines()
    assert text[0].startswith("hydro_mode = 2") and "# mode" in text[0]
    assert text[1] == "MC_sampling = 2" and text[2].startswith("turn_on_bulk = 0")
    assert "randomSeed = 5" in text and "quantum_statistics = 1" in text


def test_iss_cartesian_surface_goes_through_milne(tmp_path: Path) -> None:
    c = surface_of("cartesian", 3, seed=5)
    write_iss(c, tmp_path)
    back = read_iss(tmp_path)
    assert back.coordinates == "milne" and back.dimension == 3
    assert_surfaces_close(cartesian_to_milne(c), back, rtol=2e-6, atol_scale=1e-7)
    with pytest.raises(FreezeoutError, match="no z axis"):
        write_iss(surface_of("cartesian", 2), tmp_path / "x")


def test_read_iss_rejects_bad_files(tmp_path: Path) -> None:
    with pytest.raises(FreezeoutError, match="no surface.dat"):
        read_iss(tmp_path)
    (tmp_path / "surface.dat").write_bytes(np.zeros(35, dtype="<f4").tobytes())
    with pytest.raises(FreezeoutError, match="not a multiple of 34"):
        read_iss(tmp_path)


# ------------------------------------------------------------------------------------------
# CCAKE freeze_out.dat


@pytest.mark.parametrize("coordinates,dimension", [("milne", 2), ("milne", 3), ("cartesian", 2),
                                                   ("cartesian", 3)])
def test_ccake_round_trip(tmp_path: Path, coordinates: str, dimension: int) -> None:
    s = surface_of(coordinates, dimension, seed=20 + dimension)
    mu = np.random.default_rng(3).uniform(-0.02, 0.02, (len(s), 3))
    s = s.replace(chemical_potential=mu)
    path = write_ccake(s, tmp_path / "freeze_out.dat", layout="2025")
    rows = path.read_text(encoding="utf-8").splitlines()
    assert len(rows) == len(s)
    assert all(len(r.split()) == len(ccake_columns(dimension, "2025")) for r in rows)
    back = read_ccake(path, coordinates=coordinates, value=T_FO)
    assert back.path == str(path)
    assert_surfaces_close(s, back, rtol=1e-11, atol_scale=1e-13)


def test_ccake_columns_hand_computed(tmp_path: Path) -> None:
    s = surface_of("milne", 3, n=4, seed=9)
    path = write_ccake(s, tmp_path / "fo.dat", layout="2025")
    data = np.loadtxt(path)
    assert data.shape == (4, 29)
    cols = ccake_columns(3, "2025")
    col = {name: data[:, k] for k, name in enumerate(cols)}
    tau = s.position[:, 0]
    # unit normal: n_mu n^mu = +-1 with the Milne metric diag(1, -1, -1, -tau^2) (inverse)
    nn = col["n_tau"] ** 2 - col["n_x"] ** 2 - col["n_y"] ** 2 - col["n_eta"] ** 2 / tau**2
    np.testing.assert_allclose(np.abs(nn), 1.0, rtol=1e-12)
    np.testing.assert_allclose(col["u.dsigma"], s.u_dot_dsigma(), rtol=1e-14)
    np.testing.assert_allclose(col["u^eta"], s.u[:, 3] / tau, rtol=1e-14)
    np.testing.assert_allclose(col["T"], s.temperature, rtol=1e-15)
    np.testing.assert_allclose(col["e"], s.energy_density / HBARC, rtol=1e-15)
    np.testing.assert_allclose(col["w"], (s.energy_density + s.pressure) / HBARC, rtol=1e-15)
    np.testing.assert_allclose(col["pi^etaeta"], s.shear_stress[:, 9] / HBARC / tau**2, rtol=1e-14)
    np.testing.assert_allclose(col["cs2"], 1 / 3, rtol=1e-14)
    np.testing.assert_allclose(col["s*T^3"], (s.energy_density + s.pressure) * s.temperature**2,
                               rtol=1e-14)
    # BQSSampler's reconstruction: dsigma_mu = n_mu swsub / (u^mu n_mu) (coordinate basis)
    u_coord = np.stack([col["u^tau"], col["u^x"], col["u^y"], col["u^eta"]], axis=1)
    n = np.stack([col["n_tau"], col["n_x"], col["n_y"], col["n_eta"]], axis=1)
    ds = n * (col["u.dsigma"] / (u_coord * n).sum(axis=1))[:, None]
    np.testing.assert_allclose(ds, s.dsigma, rtol=1e-12)


def test_ccake_rejects(tmp_path: Path) -> None:
    with pytest.raises(FreezeoutError, match=r"\(2\+1\)D or \(3\+1\)D"):
        write_ccake(surface_of("milne", 1), tmp_path / "x.dat")
    bad = tmp_path / "bad.dat"
    bad.write_text("1 2 3\n", encoding="utf-8")
    with pytest.raises(FreezeoutError, match="24, 29, 39, 40, 44, 45 columns .*, got 3"):
        read_ccake(bad)
    bad.write_text(" ".join(["1"] * 24) + "\n" + " ".join(["1"] * 23) + "\n", encoding="utf-8")
    with pytest.raises(FreezeoutError, match="line 2: 23 columns"):
        read_ccake(bad)
    bad.write_text(" ".join(["1"] * 23) + " x\n", encoding="utf-8")
    with pytest.raises(FreezeoutError, match="line 1: not a number"):
        read_ccake(bad)
    bad.write_text("\n", encoding="utf-8")
    with pytest.raises(FreezeoutError, match="empty file"):
        read_ccake(bad)


# ------------------------------------------------------------------------------------------
# Cooper-Frye


def _density_by_quad(T: float, m: float, g: float, a: int, mu: float = 0.0) -> float:
    """n_eq = g/(2 pi^2) int p^2 dp / (exp((E - mu)/T) + a), by scipy quad [1/fm^3]."""
    def f(p: float) -> float:
        return p * p / (math.exp((math.sqrt(m * m + p * p) - mu) / T) + a)
    val = quad(f, 0, m + 80 * T, epsabs=0, epsrel=1e-13, limit=200)[0]
    return g * val / (2 * math.pi**2) / HBARC**3


def test_bessel_k_matches_scipy() -> None:
    z = np.logspace(-4, np.log10(600), 300)
    for nu in (0, 1, 2):
        np.testing.assert_allclose(bessel_k(nu, z), kv(nu, z), rtol=1e-13)


@pytest.mark.parametrize("a", [-1, 0, 1])
@pytest.mark.parametrize("m,mu", [(M_PION, 0.0), (0.938, 0.3), (0.938, -0.2), (0.5, 0.7),
                                  (0.0, 0.0), (0.0, -0.05)])
def test_equilibrium_density_matches_integral(a: int, m: float, mu: float) -> None:
    if a == -1 and mu >= m and not (m == 0 and mu == 0):
        with pytest.raises(FreezeoutError, match="Bose gas needs mu < m"):
            equilibrium_density(T_FO, m, 1, a, mu)
        return
    if m == 0.0 and a == -1 and mu == 0.0:
        expect = 1.2020569031595942 * T_FO**3 / math.pi**2 / HBARC**3
    else:
        expect = _density_by_quad(T_FO, m, 1.0, a, mu)
    assert equilibrium_density(T_FO, m, 1.0, a, mu) == pytest.approx(expect, rel=1e-10)


def test_static_box_pion_number() -> None:
    """One element, d sigma_mu = (V, 0, 0, 0), u = (1, 0, 0, 0), T = 0.15 GeV: N = V n_eq.

    n_eq for one charged-pion state (g = 1, m = 0.13957 GeV, Bose) is 0.0408055 fm^-3
    (g = 3: all three pions with the charged mass, three times that)."""
    V = 1000.0  # fm^3
    box = Surface(coordinates="cartesian", dimension=3, criterion="temperature", value=T_FO,
                  position=[[1.0, 0, 0, 0]], dsigma=[[V, 0, 0, 0]], u=[[1.0, 0, 0, 0]],
                  temperature=[T_FO], chemical_potential=np.zeros((1, 3)),
                  energy_density=[0.3], pressure=[0.1], shear_stress=np.zeros((1, 10)),
                  bulk_pressure=[0.0])
    analytic = V * _density_by_quad(T_FO, M_PION, 1.0, -1)
    assert analytic == pytest.approx(40.8055, rel=1e-5)
    for g in (1, 3):
        closed = cooper_frye_yield(box, M_PION, g, -1)
        direct = cooper_frye_yield_direct(box, M_PION, g, -1)
        assert closed == pytest.approx(g * analytic, rel=1e-3)
        assert direct == pytest.approx(g * analytic, rel=1e-3)
        assert closed == pytest.approx(g * analytic, rel=1e-10)
        assert direct == pytest.approx(g * analytic, rel=1e-8)
    boltz = V * _density_by_quad(T_FO, M_PION, 1.0, 0)
    assert cooper_frye_yield_direct(box, M_PION, 1, 0) == pytest.approx(boltz, rel=1e-8)


def _bjorken_surface(tau0: float, area: float, eta_max: float, n_eta: int) -> Surface:
    """tau = tau0 slices in eta_s of Bjorken flow (tetrad u = (1, 0, 0, 0)), transverse area
    ``area``: d sigma_mu = (tau0 area d eta, 0, 0, 0)."""
    eta = np.linspace(-eta_max, eta_max, n_eta)
    deta = eta[1] - eta[0]
    n = n_eta
    return Surface(coordinates="milne", dimension=3, criterion="temperature", value=T_FO,
                   position=np.stack([np.full(n, tau0), np.zeros(n), np.zeros(n), eta], axis=1),
                   dsigma=np.tile([tau0 * area * deta, 0, 0, 0], (n, 1)),
                   u=np.tile([1.0, 0, 0, 0], (n, 1)), temperature=np.full(n, T_FO),
                   chemical_potential=np.zeros((n, 3)), energy_density=np.full(n, 0.3),
                   pressure=np.full(n, 0.1), shear_stress=np.zeros((n, 10)),
                   bulk_pressure=np.zeros(n))


def test_bjorken_constant_tau_yield_per_unit_eta_is_the_static_box() -> None:
    """Bjorken flow frozen out at tau0: in Cartesian components u = (cosh eta, 0, 0, sinh eta)
    depends on eta_s, yet the yield per unit eta_s equals a static box of volume tau0 * area.
    Checked in Milne (3+1)D, its Cartesian form, and (2+1)D boost-invariant; closed form and
    direct integration agree to 1e-3 (in fact ~1e-9)."""
    tau0, area, eta_max, n_eta = 2.5, 30.0, 2.0, 41
    box = tau0 * area * equilibrium_density(T_FO, M_PION, 1, -1)
    width = 2 * eta_max + (2 * eta_max) / (n_eta - 1)  # n_eta cells of d eta
    milne3 = _bjorken_surface(tau0, area, eta_max, n_eta)
    cart = milne_to_cartesian(milne3)
    assert np.ptp(cart.u[:, 3]) > 7  # u^z = sinh(eta_s): eta dependent
    bi = Surface(coordinates="milne", dimension=2, criterion="temperature", value=T_FO,
                 position=[[tau0, 0, 0, 0]], dsigma=[[tau0 * area, 0, 0, 0]], u=[[1.0, 0, 0, 0]],
                 temperature=[T_FO], chemical_potential=np.zeros((1, 3)), energy_density=[0.3],
                 pressure=[0.1], shear_stress=np.zeros((1, 10)), bulk_pressure=[0.0])
    for s, per in ((milne3, width), (cart, width), (bi, 1.0)):
        closed = cooper_frye_yield(s, M_PION, 1, -1) / per
        direct = cooper_frye_yield_direct(s, M_PION, 1, -1) / per
        assert closed == pytest.approx(box, rel=1e-3)
        assert direct == pytest.approx(box, rel=1e-3)
        assert direct == pytest.approx(closed, rel=1e-8)


@pytest.mark.parametrize("coordinates,dimension", [("milne", 3), ("milne", 2), ("milne", 1),
                                                   ("cartesian", 3)])
@pytest.mark.parametrize("a", [-1, 0, 1])
def test_flowing_surface_closed_form_equals_direct_integration(coordinates: str, dimension: int,
                                                               a: int) -> None:
    s = surface_of(coordinates, dimension, n=12, seed=30 + dimension)
    mu = 0.05 if a == 1 else 0.0
    closed = cooper_frye_yield(s, M_PION, 1, a, mu)
    direct = cooper_frye_yield_direct(s, M_PION, 1, a, mu)
    assert direct == pytest.approx(closed, rel=1e-8)
    # invariant under the change of coordinates
    if coordinates == "milne" and dimension == 3:
        assert cooper_frye_yield_direct(milne_to_cartesian(s), M_PION, 1, a, mu) == pytest.approx(
            closed, rel=1e-8)


def test_chemical_potential_per_element() -> None:
    s = surface_of("milne", 3, n=10, seed=3)
    mu = np.linspace(-0.1, 0.1, len(s))
    n_el = np.array([equilibrium_density(T, 0.938, 2, 1, m) for T, m in zip(s.temperature, mu)])
    np.testing.assert_allclose(equilibrium_density(s.temperature, 0.938, 2, 1, mu), n_el,
                               rtol=1e-14)
    closed = cooper_frye_yield(s, 0.938, 2, 1, mu)
    assert closed == pytest.approx(float(np.dot(s.u_dot_dsigma(), n_el)), rel=1e-14)
    assert cooper_frye_yield_direct(s, 0.938, 2, 1, mu) == pytest.approx(closed, rel=1e-8)
    assert isinstance(equilibrium_density(T_FO, M_PION, 1), float)


def test_cooper_frye_rejects_bad_statistics() -> None:
    s = surface_of("milne", 2, n=2)
    with pytest.raises(FreezeoutError, match="statistics must be"):
        cooper_frye_yield(s, M_PION, 1, statistics=2)
    with pytest.raises(FreezeoutError, match="statistics must be"):
        cooper_frye_yield_direct(s, M_PION, 1, statistics=-2)
