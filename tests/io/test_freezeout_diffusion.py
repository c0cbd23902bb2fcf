"""The charge diffusion currents V_X^mu on the freeze-out surface (docs/freezeout.md §1):

- the engine records them in each element, interpolated to the crossing between the two
  steps that bracket it like u (compared with the particles' own currents from per-step
  snapshots), V^tau from u_mu V^mu = 0; a resumed state continues bit for bit;
- runs without diffusion have no such dataset and no memory for it;
- read_surface / write_surface (optional dataset with units, u.V check), Milne <-> Cartesian;
- the exports that have diffusion columns (iSS/MUSIC binary q^mu, CCAKE current and
  BQSSampler layouts) write them, line by line, and read them back.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
import yaml
from hydro_run import engine_settings

from relsph import _core
from relsph.eos import make_eos
from relsph.freezeout import (
    FreezeoutError,
    cartesian_to_milne,
    milne_to_cartesian,
    read_ccake,
    read_iss,
    read_surface,
    write_surface,
)
from relsph.freezeout.ccake import to_ccake_array
from relsph.freezeout.iss import to_music_array
from relsph.freezeout.smash import to_smash_array
from test_export import _bqssampler_read, _cli, _params
from test_freezeout_exports import surface_of

T_F = 0.25  # GeV


def diffusive_milne(diffusion: bool = True, charged: bool = True) -> tuple[Any, Any]:
    """(1+1)D Milne, T = 0.3 (1 - 0.03 (eta/3)^2) GeV cooling through T_F = 0.25 GeV between
    tau = 1.6 and 1.73 (the ends, where the free edge rarefies, earlier and some isolated),
    with a baryon bump mu_B/T = 0.1 exp(-eta^2/0.5) that diffuses (kappa/T^2 = 1,
    tau_V = 0.5/T): the eta gradients give u^eta != 0, so V^tau != 0 too."""
    dx = 0.04
    hydro: dict[str, Any] = {"charges": ["B"]} if charged else {}
    if diffusion:
        hydro["diffusion"] = {"model": "constant", "kappa_over_T2": [1.0, 0, 0, 0, 0, 0, 0, 0, 0], "tau_coefficient": 0.5}
    s = engine_settings(dimension=1, coordinates="milne", tau0=1.0, sph={"h": 2 * dx, "h_eta": 2 * dx},
                        time={"dt": 0.004}, hydro=hydro, freezeout={"criterion": "temperature", "value": T_F})
    sim = _core.Simulation(s, make_eos("conformal"))
    x = np.arange(-3.0, 3.0 + 1e-9, dx)
    n = x.size
    T = 0.3 * (1.0 - 0.03 * (x / 3.0) ** 2)
    kwargs: dict[str, Any] = {}
    if charged:
        mu = np.zeros((n, 3))
        mu[:, 0] = 0.1 * T * np.exp(-(x**2) / 0.5)
        kwargs = {"charge_field": "chemical_potential", "charges": mu}
    sim.initialise(x[:, None], np.zeros((n, 1)), np.full(n, dx), "temperature", T, **kwargs)
    return sim, s


def test_element_current_is_the_particle_current_at_the_crossing() -> None:
    sim, _ = diffusive_milne()
    taus, eta, T, V = [], [], [], []
    while sim.tau < 1.9 - 1e-12:  # one snapshot per step: the states the engine checks
        snap = sim.snapshot()
        taus.append(sim.tau)
        eta.append(snap["position"][:, 0])
        T.append(snap["temperature"])
        V.append(snap["diffusion_current"][:, 0])  # tau V_B^eta (tetrad)
        sim.advance(1.9, max_steps=1)
    sim.snapshot()  # the last step's crossings are found at the next check
    sim.advance(sim.tau + 0.004, max_steps=1)
    taus, eta, T, V = map(np.array, (taus, eta, T, V))
    surf = sim.freezeout_surface()
    Vs = surf["diffusion_current"]
    assert Vs.shape == (len(surf["u"]), 12) and len(Vs) == 151  # every particle, 14 isolated
    assert np.all(Vs[:, 4:] == 0.0) and np.all(Vs[:, 1:3] == 0.0)  # S, Q off; no x, y axes
    u = surf["u"]
    checked = 0
    for el in range(len(Vs)):
        tau_e = surf["position"][el, 0]
        k = int(np.searchsorted(taus, tau_e - 1e-13))  # taus[k-1] < tau_e <= taus[k]
        assert 0 < k < len(taus)
        f = (tau_e - taus[k - 1]) / (taus[k] - taus[k - 1])
        guess = eta[k - 1] + f * (eta[k] - eta[k - 1])
        a = int(np.argmin(np.abs(guess - surf["position"][el, 3])))
        assert abs(guess[a] - surf["position"][el, 3]) < 1e-6
        if T[k, a] <= T_F:  # crossed inside the step (not isolated): T interpolates to T_F
            assert (T[k - 1, a] - T_F) / (T[k - 1, a] - T[k, a]) == pytest.approx(f, abs=1e-6)
        expected = V[k - 1, a] + f * (V[k, a] - V[k - 1, a])
        scale = np.abs(V).max()
        assert abs(Vs[el, 3] - expected) < 1e-6 * scale, (el, Vs[el, 3], expected)
        # V^tau from u_mu V^mu = 0 with the element's u
        assert Vs[el, 0] == pytest.approx(u[el, 3] * Vs[el, 3] / u[el, 0], rel=1e-14, abs=1e-300)
        checked += abs(expected) > 1e-3 * scale
    assert checked > 30  # elements where the bump's current is well above round-off
    assert np.abs(Vs[:, 3]).max() > 0.05 and np.abs(Vs[:, 0]).max() > 1e-4  # measured 0.12, 5.3e-4
    udotV = u[:, 0] * Vs[:, 0] - np.einsum("ij,ij->i", u[:, 1:], Vs[:, 1:4])
    assert np.abs(udotV).max() <= 1e-15 * np.abs(Vs).max()


def test_resumed_state_gives_the_same_surface() -> None:
    a, _ = diffusive_milne()
    a.advance(1.7)  # inside the freeze-out: some elements recorded, others to come
    assert 20 < len(a.freezeout_surface()["u"]) < 130
    blob = a.state_bytes()
    b, _ = diffusive_milne()
    b.load_state_bytes(blob)
    a.advance(1.9)
    b.advance(1.9)
    sa, sb = a.freezeout_surface(), b.freezeout_surface()
    assert sorted(sa) == sorted(sb) and "diffusion_current" in sa
    for key in sa:
        assert np.asarray(sa[key]).tobytes() == np.asarray(sb[key]).tobytes(), key


@pytest.mark.parametrize("charged", [False, True], ids=["uncharged", "charged_no_diffusion"])
def test_no_diffusion_no_dataset_no_memory(charged: bool) -> None:
    sim, _ = diffusive_milne(diffusion=False, charged=charged)
    sim.advance(1.9)
    surf = sim.freezeout_surface()
    assert len(surf["u"]) > 80 and "diffusion_current" not in surf
    names = dict(sim.memory())
    assert "freezeout.previous" in names
    assert "freezeout.previous_diffusion" not in names and "freezeout.element_diffusion" not in names
    with_diff, _ = diffusive_milne()
    with_diff.advance(1.9)
    mem = dict(with_diff.memory())
    n = with_diff.n_particles
    assert mem["freezeout.previous_diffusion"] >= 3 * n * 4  # 3 D float32 per particle


# ------------------------------------------------------------------------------------------
# the Python surface


def _with_current(s: Any, seed: int = 3) -> Any:
    """``s`` with random diffusion currents orthogonal to its u (tetrad)."""
    rng = np.random.default_rng(seed)
    n = len(s)
    V = np.zeros((n, 3, 4))
    V[:, :, 1:] = rng.normal(scale=0.05, size=(n, 3, 3))
    V[:, :, 0] = np.einsum("ni,nXi->nX", s.u[:, 1:], V[:, :, 1:]) / s.u[:, :1]
    return s.replace(diffusion_current=V.reshape(n, 12))


def test_hdf5_round_trip_and_checks(tmp_path: Path) -> None:
    s = _with_current(surface_of("milne", 3))
    path = write_surface(s, tmp_path / "s.h5")
    back = read_surface(path)
    assert back.has_diffusion and back.units["diffusion_current"] == "1/fm^3"
    np.testing.assert_array_equal(back.diffusion_current, s.diffusion_current)
    with h5py.File(path) as f:
        assert f["freezeout/diffusion_current"].attrs["columns"].startswith("V_B^tau, V_B^x")
    # an older file (no dataset) reads, without diffusion
    plain = write_surface(surface_of("milne", 3), tmp_path / "plain.h5")
    old = read_surface(plain)
    assert not old.has_diffusion and np.all(old.diffusion() == 0.0)
    # wrong units, shape, u.V != 0: one-line errors naming the dataset
    with h5py.File(path, "a") as f:
        f["freezeout/diffusion_current"].attrs["units"] = "GeV/fm^3"
    with pytest.raises(FreezeoutError, match=r"freezeout/diffusion_current: units 'GeV/fm\^3'"):
        read_surface(path)
    with h5py.File(path, "a") as f:
        f["freezeout/diffusion_current"].attrs["units"] = "1/fm^3"
        del f["freezeout/diffusion_current"]
        f["freezeout"].create_dataset("diffusion_current", data=s.diffusion_current[:, :8])
        f["freezeout/diffusion_current"].attrs["units"] = "1/fm^3"
    with pytest.raises(FreezeoutError, match=r"diffusion_current: shape must be N×12"):
        read_surface(path)
    bad = s.diffusion_current.copy()
    bad[5, 4] += 0.01  # V_S^tau off the orthogonal value
    with pytest.raises(FreezeoutError, match=r"diffusion_current: u_mu V_S\^mu must be 0.*element 5"):
        s.replace(diffusion_current=bad)


def test_milne_cartesian_conversion_boosts_the_current() -> None:
    s = _with_current(surface_of("milne", 3))
    cart = milne_to_cartesian(s)
    V, Vc = s.diffusion(), cart.diffusion()
    eta = s.position[:, 3][:, None]
    np.testing.assert_allclose(Vc[:, :, 0], np.cosh(eta) * V[:, :, 0] + np.sinh(eta) * V[:, :, 3],
                               rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(Vc[:, :, 3], np.sinh(eta) * V[:, :, 0] + np.cosh(eta) * V[:, :, 3],
                               rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(Vc[:, :, 1:3], V[:, :, 1:3])
    back = cartesian_to_milne(cart)
    np.testing.assert_allclose(back.diffusion_current, s.diffusion_current, rtol=1e-12, atol=1e-14)


# ------------------------------------------------------------------------------------------
# a real run through the command line, exported


@pytest.fixture(scope="module")
def diffusion_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """(2+1)D viscous Gubser with baryon diffusion frozen out at T = 0.15 GeV (~300
    elements, ~1.5 s)."""
    d = tmp_path_factory.mktemp("diffusion")
    cfg = {"dimension": 2, "coordinates": "milne", "threads": 1,
           "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.2, "extent": 3.0,
                                  "viscous": True, "mu_over_T": [0.5, 0.0, 0.0]},
           "sph": {"h": 0.4}, "time": {"tau_end": 1.8},
           "freezeout": {"temperature": 0.15, "stop_when_frozen": True},
           "hydro": {"charges": ["B"],
                     "diffusion": {"model": "constant", "kappa_over_T2": 0.5,
                                   "tau_coefficient": 0.5},
                     "shear": {"model": "constant", "eta_over_s": 0.2,
                               "second_order": "israel-stewart"}},
           "output": {"file": "d.h5", "progress": "off"}}
    (d / "d.yaml").write_text(yaml.safe_dump(cfg), encoding="utf-8")
    proc = _cli("run", "d.yaml", "-q", cwd=d)
    assert proc.returncode == 0, proc.stderr
    return d / "d.h5"


def test_run_output_carries_the_current(diffusion_run: Path) -> None:
    s = read_surface(diffusion_run)
    assert len(s) > 200 and s.has_diffusion and s.units["diffusion_current"] == "1/fm^3"
    V = s.diffusion()
    assert np.abs(V[:, 0, 1:3]).max() > 1e-3  # measured 1.8e-3 1/fm^3
    assert np.all(V[:, 1:] == 0.0) and np.all(V[:, 0, 3] == 0.0)  # S, Q off; boost invariant
    udotV = s.u[:, 0] * V[:, 0, 0] - np.einsum("ij,ij->i", s.u[:, 1:], V[:, 0, 1:])
    assert np.abs(udotV).max() < 1e-15


def test_iss_binary_has_the_baryon_current(diffusion_run: Path, tmp_path: Path) -> None:
    proc = _cli("export", "iss", str(diffusion_run), "iss", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr  # no "q^mu = 0" warning
    s = read_surface(diffusion_run)
    raw = np.fromfile(tmp_path / "iss" / "results" / "surface.dat", dtype="<f4").reshape(-1, 34)
    assert raw.shape[0] == len(s)
    V = s.diffusion()[:, 0, :]
    for row in range(len(s)):  # line by line: q^mu = V_B^mu (tetrad, 1/fm^3), as float32
        np.testing.assert_array_equal(raw[row, 30:34], V[row].astype("<f4"))
    assert np.all(raw[:, 29] > 0)  # rho_B of the run's EoS at (T, mu_B)
    # iSS rebuilds q^tau from the others with u (regulate_surface_cells): the file agrees
    q0 = np.einsum("ij,ij->i", raw[:, 9:12].astype(float), raw[:, 31:34]) / raw[:, 8]
    np.testing.assert_allclose(q0, raw[:, 30], rtol=1e-5, atol=1e-6 * np.abs(raw[:, 30:34]).max())
    params = dict(_params(tmp_path / "iss" / "iSS_parameters.dat"))
    assert params["turn_on_diff"] == "1" and params["include_deltaf_diffusion"] == "1"
    assert params["turn_on_rhob"] == "1"
    assert "turn_on_baryon_diffusion 1" in (tmp_path / "iss" / "results" / "music_input").read_text(encoding="utf-8")
    back = read_iss(tmp_path / "iss")
    assert back.has_diffusion
    np.testing.assert_allclose(back.diffusion()[:, 0], V, rtol=1e-6, atol=1e-9)
    assert np.all(back.diffusion()[:, 1:] == 0.0)


@pytest.mark.parametrize("layout,width", [("current", 40), ("bqssampler", 39)])
def test_ccake_diffusion_columns(diffusion_run: Path, tmp_path: Path, layout: str, width: int) -> None:
    out = tmp_path / "freeze_out.dat"
    args = ["export", "ccake", str(diffusion_run), str(out)]
    if layout != "current":
        args += ["--layout", layout]
    proc = _cli(*args, cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    s = read_surface(diffusion_run)
    V = s.diffusion()
    lines = out.read_text(encoding="utf-8").splitlines()[1:]
    assert len(lines) == len(s)
    tau = s.position[:, 0]
    for row, line in enumerate(lines):  # columns 27-38: q_X^mu, coordinate q^eta = (tau V^eta)/tau
        cols = [float(x) for x in line.split()]
        assert len(cols) == width
        q = np.array(cols[27:39]).reshape(3, 4)
        expected = V[row].copy()
        expected[:, 3] /= tau[row]
        np.testing.assert_array_equal(q, expected)
    assert max(abs(float(line.split()[28])) for line in lines) > 1e-3  # q_B^x
    tokens = _bqssampler_read(out, 2)["elements"] if layout == "bqssampler" else None
    if tokens is not None:
        assert len(tokens) == len(s)
        np.testing.assert_array_equal(np.array([el["diff"] for el in tokens])[:, 1],
                                      V[:, 0, 1])
    back = read_ccake(out, value=s.value)
    np.testing.assert_allclose(back.diffusion_current, s.diffusion_current, rtol=1e-12,
                               atol=1e-18)


def test_exports_without_columns_and_without_diffusion_unchanged() -> None:
    s = surface_of("milne", 3, n=8, seed=5)
    d = _with_current(s)
    # SMASH's sampler reads no diffusion: the same 27 columns either way
    np.testing.assert_array_equal(to_smash_array(d), to_smash_array(s))
    # without diffusion the q columns are 0 and everything else as before
    a, b = to_music_array(s), to_music_array(d)
    assert np.all(a[:, 30:34] == 0.0) and np.abs(b[:, 30:34]).max() > 0
    np.testing.assert_array_equal(a[:, :30], b[:, :30])
    c, e = to_ccake_array(s), to_ccake_array(d)
    assert np.all(c[:, 32:44] == 0.0)
    np.testing.assert_array_equal(np.delete(c, np.s_[32:44], axis=1),
                                  np.delete(e, np.s_[32:44], axis=1))
    q = d.diffusion().copy()
    q[:, :, 3] /= s.tau[:, None]  # CCAKE: coordinate q^eta
    np.testing.assert_array_equal(e[:, 32:44], q.reshape(-1, 12))
