"""``relsph export`` and the consumer layouts it writes: iSS (complete parameter file, EoS code,
n_B), CCAKE/BQSSampler (three layouts, header, densities), the SMASH-vHLLE hadron sampler
(Cartesian columns, eta slices), frzout (.npz), and the one-line errors.

The layouts are checked against the consumers' readers as docs/freezeout.md describes them:
each test reads the written file the way the consumer's reader does (token order, units,
contractions) and compares with the surface.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
import yaml

from hydro_run import HANG_GUARD_S, cli_env
from relsph.freezeout import (
    ISS_DEFAULT_PARAMETERS,
    SMASH_COLUMNS,
    ISSWarning,
    ccake_columns,
    export_run,
    load_frzout,
    load_run,
    milne_to_cartesian,
    read_ccake,
    read_iss,
    read_smash,
    read_surface,
    write_ccake,
    write_iss,
    write_smash,
    write_surface,
)
from relsph.freezeout.run_surface import run_surface_of
from relsph.freezeout.smash import SAMPLER_DETA
from relsph.units import HBARC

from test_freezeout_exports import T_FO, assert_surfaces_close, surface_of

#: the keys of iSS's shipped iSS_parameters.dat (chunshen1987/iSS, commit 9391b88), in order,
#: and the ones newer iSS asks for that it lacks (iEBE-MUSIC's iSS parameter dictionary)
ISS_SHIPPED_KEYS = """hydro_mode afterburner_type turn_on_bulk turn_on_rhob turn_on_diff
include_deltaf_shear include_deltaf_bulk include_deltaf_diffusion bulk_deltaf_kind
restrict_deltaf deltaf_max_ratio quantum_statistics output_samples_into_files
store_samples_in_memory use_OSCAR_format use_gzip_format perform_decays
local_charge_conservation calculate_vn MC_sampling dN_dy_sampling_model dN_dy_sampling_para1
y_LB y_RB eta_s_LB eta_s_RB use_dynamic_maximum adjust_maximum_after adjust_maximum_to
grouping_particles grouping_tolerance use_historic_flow_output_format calculate_vn_to_order
sample_upto_desired_particle_number number_of_particles_needed number_of_repeated_sampling
sample_pT_up_to sample_y_minus_eta_s_range use_pos_dN_only minimum_emission_function_val
calculate_dN_dtau bin_tau0 bin_dtau bin_tau_max calculate_dN_dx bin_x_min bin_dx bin_x_max
calculate_dN_dphi calculate_dN_deta calculate_dN_dxt output_dN_dxtdy_4all randomSeed""".split()
ISS_NEWER_KEYS = """regulateEOS calculate_polarization polarizationRapType maximum_sampling_events
perform_checks include_spectators global_momentum_conservation use_binary_format""".split()

CHARGED_CONFIG = {"eos": {"type": "conformal", "c": 4.6332309550, "T0": 0.2,
                          "mu0": [0.3, 0.4, 0.5]},
                  "hydro": {"charges": ["B", "S", "Q"], "diffusion": {"model": "off"}}}


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "relsph", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=HANG_GUARD_S, env=cli_env(PATH="/usr/bin:/bin"), encoding="utf-8")


def _one_line_error(proc: subprocess.CompletedProcess[str], *fragments: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("relsph:"), proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def _run_file(path: Path, surface: Any, config: dict[str, Any] | None) -> Path:
    write_surface(surface, path)
    with h5py.File(path, "a") as f:
        f.attrs["config"] = yaml.safe_dump(config or {"eos": {"type": "conformal"}})
    return path


@pytest.fixture(scope="module")
def gubser_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real (2+1)D ideal Gubser run with a T = 0.15 GeV surface (about 180 elements, < 2 s)."""
    d = tmp_path_factory.mktemp("gubser")
    cfg = {"dimension": 2, "coordinates": "milne", "threads": 1,
           "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.25, "q": 1.0,
                                  "T_hat": 1.2, "extent": 4.0},
           "sph": {"h": 0.5}, "time": {"tau_end": 3.0}, "freezeout": {"temperature": 0.15},
           "output": {"file": "g.h5"}}
    (d / "g.yaml").write_text(yaml.safe_dump(cfg), encoding="utf-8")
    proc = _cli("run", "g.yaml", "-q", cwd=d)
    assert proc.returncode == 0, proc.stderr
    return d / "g.h5"


# ------------------------------------------------------------------------------------------
# the command line on a real run


def test_cli_export_every_format(gubser_run: Path, tmp_path: Path) -> None:
    s = read_surface(gubser_run)
    assert len(s) > 100 and s.boost_invariant
    for fmt, out in (("iss", "iss"), ("frzout", "s.npz"), ("ccake", "freeze_out.dat"),
                     ("smash", "smash")):
        proc = _cli("export", fmt, str(gubser_run), out, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        assert proc.stderr == "" and proc.stdout.strip()
    assert_surfaces_close(s, read_iss(tmp_path / "iss"), rtol=2e-6, atol_scale=1e-7)
    back = read_ccake(tmp_path / "freeze_out.dat", value=s.value)
    assert_surfaces_close(s, back, rtol=1e-9, atol_scale=1e-11)
    lines = (tmp_path / "freeze_out.dat").read_text(encoding="utf-8").splitlines()
    assert lines[0] == "# 0 0 0" and len(lines) == len(s) + 1
    assert {len(line.split()) for line in lines[1:]} == {40}
    assert {line.split()[-1] for line in lines[1:]} == {"2"}  # CCAKE's code of conformal
    kwargs = load_frzout(tmp_path / "s.npz")
    np.testing.assert_allclose(kwargs["sigma"], s.dsigma[:, :3] / s.tau[:, None], rtol=1e-15)
    assert kwargs["ymax"] == 0.5 and set(kwargs["pi"]) == {"xx", "yy", "xy"}
    # SMASH: 20 slices of 0.05 cover |eta_s| < 0.5; sum of u.dsigma = V per unit eta_s x 1
    data = np.loadtxt(tmp_path / "smash" / "freezeout.dat")
    assert data.shape == (20 * len(s), 27)
    u_dot = np.einsum("ij,ij->i", data[:, 8:12], data[:, 4:8])
    assert u_dot.sum() == pytest.approx(s.volume * 1.0, rel=1e-12)
    config = dict(line.split(None, 1) for line in
                  (tmp_path / "smash" / "config").read_text(encoding="utf-8").splitlines())
    assert Path(config["surface_file"].strip()) == (tmp_path / "smash" / "freezeout.dat").resolve()
    assert float(config["cs2"]) == pytest.approx(1 / 3, rel=1e-6) and config["shear"].strip() == "0"


def test_cli_export_errors(gubser_run: Path, tmp_path: Path) -> None:
    _one_line_error(_cli("export", "music", str(gubser_run), "x", cwd=tmp_path),
                    "unknown format 'music'", "iss, frzout, ccake, smash")
    _one_line_error(_cli("export", "iss", "missing.h5", "x", cwd=tmp_path), "file not found",
                    "missing.h5")
    bare = tmp_path / "bare.h5"
    with h5py.File(bare, "w") as f:
        f.attrs["config"] = "eos: {type: conformal}\n"
        f.create_group("snapshots")
    _one_line_error(_cli("export", "ccake", str(bare), "x.dat", cwd=tmp_path),
                    "no freeze-out surface", "bare.h5")
    _one_line_error(_cli("export", "frzout", str(gubser_run), "x.txt", cwd=tmp_path), ".npz")
    _one_line_error(_cli("export", "iss", str(gubser_run), "x", "--param", "seed", cwd=tmp_path),
                    "--param must be KEY=VALUE")


# ------------------------------------------------------------------------------------------
# iSS


def _params(path: Path) -> list[tuple[str, str]]:
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        key, eq, value = line.split("#", 1)[0].partition("=")
        if eq:
            out.append((key.strip(), value.strip()))
    return out


def test_iss_parameter_file_is_complete(tmp_path: Path) -> None:
    """Every key iSS's reader asks for is there once (ParameterReader::getVal exits on a missing
    key: 'parameter with name afterburner_type not found' before)."""
    s = surface_of("milne", 2)
    write_iss(s, tmp_path / "a")
    pairs = _params(tmp_path / "a" / "iSS_parameters.dat")
    keys = [k for k, _ in pairs]
    assert len(keys) == len(set(keys))
    assert set(ISS_SHIPPED_KEYS + ISS_NEWER_KEYS) <= set(keys)
    assert keys[: len(ISS_SHIPPED_KEYS)] != []  # the shipped keys keep their order
    shipped_order = [k for k in keys if k in ISS_SHIPPED_KEYS]
    assert shipped_order == ISS_SHIPPED_KEYS
    values = dict(pairs)
    assert values["hydro_mode"] == "1" and values["regulateEOS"] == "0"
    assert values["include_deltaf_shear"] == "1" and values["turn_on_rhob"] == "0"
    assert set(keys) == set(ISS_DEFAULT_PARAMETERS)
    # a template keeps its own values for keys that do not describe the surface
    template = tmp_path / "t.dat"
    template.write_text("MC_sampling = 2   # mine\nhydro_mode = 0\n", encoding="utf-8")
    write_iss(s, tmp_path / "b", template=template)
    values = dict(_params(tmp_path / "b" / "iSS_parameters.dat"))
    assert values["MC_sampling"] == "2" and values["hydro_mode"] == "1"
    assert set(values) == set(ISS_DEFAULT_PARAMETERS)


def test_iss_charged_run_writes_baryon_density(tmp_path: Path) -> None:
    s = surface_of("milne", 3, n=20, seed=4)
    mu = np.column_stack([np.linspace(0.0, 0.2, 20), np.full(20, 0.01), np.full(20, -0.02)])
    s = s.replace(chemical_potential=mu)
    run = run_surface_of(s, CHARGED_CONFIG)
    from relsph.eos import make_eos

    eos = make_eos("conformal", c=4.6332309550, T0=0.2, mu0=[0.3, 0.4, 0.5])
    th = eos.from_temperature_mu(s.temperature, mu[:, 0], mu[:, 1], mu[:, 2])
    np.testing.assert_allclose(run.densities[:, 0], th["n_B"], rtol=1e-14)
    assert np.all(run.densities[1:, 0] > 0)
    path = _run_file(tmp_path / "run.h5", s, CHARGED_CONFIG)
    paths, messages = export_run("iss", path, tmp_path / "iss")
    assert messages == []
    data = np.fromfile(paths["surface"], dtype="<f4").reshape(-1, 34)
    np.testing.assert_allclose(data[:, 29], th["n_B"], rtol=1e-6)
    music = paths["music_input"].read_text(encoding="utf-8").splitlines()
    assert "EOS_to_use 14" in music and "Include_Rhob_Yes_1_No_0 1" in music
    assert dict(_params(paths["parameters"]))["turn_on_rhob"] == "1"


def test_iss_warns_when_it_would_replace_the_temperature(tmp_path: Path) -> None:
    s = surface_of("milne", 2, n=5)
    with pytest.warns(ISSWarning, match="recompute T, P and mu from e"):
        write_iss(s, tmp_path / "a", eos_type="conformal", parameters={"regulateEOS": 1})
    write_iss(s, tmp_path / "b", eos_type="lattice", parameters={"regulateEOS": 1})
    write_iss(s, tmp_path / "c", eos_type="conformal")  # regulateEOS 0: T kept, no warning
    path = _run_file(tmp_path / "run.h5", s, {"eos": {"type": "conformal"}})
    _, messages = export_run("iss", path, tmp_path / "d", parameters={"regulateEOS": 1})
    assert len(messages) == 1 and "not relsph's conformal EoS" in messages[0]


# ------------------------------------------------------------------------------------------
# CCAKE / BQSSampler


def _bqssampler_read(path: Path, dimension: int, hyperbolic: bool = True) -> dict[str, Any]:
    """The token order of BQSSampler's Surface::read_data (commit 9d9ab5b): header lines
    starting with '#' skipped, then per element, as a stream of tokens: dsigma (D+1),
    u (D+1), m/sigma, Pi, pi^tt, pi^xx, pi^yy, pi^etaeta, pi^xy, [pi^xeta, pi^yeta], tau, x, y,
    [eta], s, E, T, muB, muS, muQ, w, cs2, nB, nS, nQ, 12 diffusion components."""
    tokens = []
    header = None
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            header = header or [float(x) for x in line[1:].split()]
            continue
        tokens += [float(x) for x in line.split()]
    it = iter(tokens)
    nxt = lambda k=1: [next(it) for _ in range(k)]  # noqa: E731
    d = dimension
    elements = []
    try:
        while True:
            el: dict[str, Any] = {}
            el["n"] = nxt(d + 1)
            el["u"] = nxt(d + 1)
            el["m_over_sigma"] = nxt()[0]
            el["Pi"] = nxt()[0] * HBARC
            el["pi"] = [x * HBARC for x in nxt(5 + (2 if d == 3 else 0))]
            el["x"] = nxt(d + 1)
            el["s"], el["E"], el["T"] = nxt(3)
            el["E"] *= HBARC
            el["mu"] = [x * HBARC for x in nxt(3)]
            el["w"], el["cs2"] = nxt(2)
            el["rho"] = nxt(3)
            el["diff"] = nxt(12)
            elements.append(el)
    except StopIteration:
        pass
    return {"header": header, "elements": elements}


def test_ccake_bqssampler_layout_read_as_bqssampler_does(tmp_path: Path) -> None:
    for d in (2, 3):
        s = surface_of("milne", d, n=12, seed=40 + d)
        dens = np.random.default_rng(d).uniform(0, 0.05, (12, 3))
        path = write_ccake(s, tmp_path / f"fo{d}.dat", layout="bqssampler", densities=dens)
        got = _bqssampler_read(path, d)
        assert len(got["elements"]) == len(s)
        np.testing.assert_allclose(got["header"], s.u_dot_dsigma() @ dens, rtol=1e-14)
        for i, el in enumerate(got["elements"]):
            n, u = np.array(el["n"]), np.array(el["u"])
            ds = n * el["m_over_sigma"] / (u @ n)  # BQSSampler's d sigma reconstruction
            np.testing.assert_allclose(ds, s.dsigma[i, : d + 1], rtol=1e-12)
            assert el["T"] == pytest.approx(s.temperature[i], rel=1e-15)
            assert el["E"] == pytest.approx(s.energy_density[i], rel=1e-15)
            assert el["w"] * HBARC - el["E"] == pytest.approx(s.pressure[i], rel=1e-12)
            np.testing.assert_allclose(el["rho"], dens[i], rtol=1e-15)
            assert el["diff"] == [0.0] * 12
            assert el["x"][0] == pytest.approx(s.tau[i], rel=1e-15)
    # the current layout has one more column (eos_type), which this reader does not take: from
    # the second element on, every token is shifted (docs/freezeout.md)
    s = surface_of("milne", 2, n=12, seed=42)
    wrong = _bqssampler_read(write_ccake(s, tmp_path / "cur.dat"), 2)["elements"]
    assert wrong[0]["T"] == pytest.approx(s.temperature[0], rel=1e-15)
    assert wrong[1]["T"] != pytest.approx(s.temperature[1], rel=1e-3)


@pytest.mark.parametrize("layout,widths", [("current", (40, 45)), ("bqssampler", (39, 44)),
                                           ("2025", (24, 29))])
def test_ccake_layouts_round_trip(tmp_path: Path, layout: str, widths: tuple[int, int]) -> None:
    for d, width in zip((2, 3), widths):
        s = surface_of("milne", d, n=10, seed=50 + d)
        dens = np.random.default_rng(7).uniform(-0.01, 0.05, (10, 3))
        q = np.random.default_rng(8).normal(0, 0.01, (10, 3, 4))
        # u_mu q^mu = 0 (read_ccake gives them to the surface, which checks it)
        q[:, :, 0] = np.einsum("ni,nXi->nX", s.u[:, 1:], q[:, :, 1:]) / s.u[:, :1]
        codes = np.array(["lattice", "tanh_conformal"] * 5, dtype=object)
        path = write_ccake(s, tmp_path / f"{layout}{d}.dat", layout=layout, densities=dens,
                           diffusion=q, eos_type=codes)
        assert len(ccake_columns(d, layout)) == width
        back, extras = read_ccake(path, value=T_FO, extras=True)
        assert_surfaces_close(s, back, rtol=1e-11, atol_scale=1e-13)
        assert extras.layout == layout
        if layout == "2025":
            assert extras.densities is None and extras.totals is None
            continue
        np.testing.assert_allclose(extras.densities, dens, rtol=1e-15)
        np.testing.assert_allclose(extras.diffusion, q, rtol=1e-14)
        np.testing.assert_allclose(extras.totals, s.u_dot_dsigma() @ dens, rtol=1e-14)
        data = np.loadtxt(path)
        col = {name: data[:, k] for k, name in enumerate(ccake_columns(d, layout))}
        np.testing.assert_allclose(col["q_B^eta"], q[:, 0, 3] / s.tau, rtol=1e-14)
        mu_n = np.einsum("ij,ij->i", s.chemical_potential, dens)
        np.testing.assert_allclose(col["s*T^3"], (s.energy_density + s.pressure - mu_n)
                                   * s.temperature**2, rtol=1e-13)
        if layout == "current":
            np.testing.assert_array_equal(extras.eos_type, [0, 1] * 5)


def test_ccake_header_missing_is_an_error(tmp_path: Path) -> None:
    s = surface_of("milne", 2, n=3)
    path = write_ccake(s, tmp_path / "a.dat")
    path.write_text("\n".join(path.read_text(encoding="utf-8").splitlines()[1:]) + "\n", encoding="utf-8")
    read_ccake(path)  # the surface is readable
    with pytest.raises(Exception, match="no '# B S Q' header"):
        read_ccake(path, extras=True)


# ------------------------------------------------------------------------------------------
# SMASH-vHLLE hadron sampler


def test_smash_columns_hand_computed(tmp_path: Path) -> None:
    s = surface_of("milne", 3, n=4, seed=11)
    mu = np.array([[0.1, 0.02, -0.03]] * 4)
    s = s.replace(chemical_potential=mu)
    paths = write_smash(s, tmp_path)
    data = np.loadtxt(paths["surface"])
    assert data.shape == (4, len(SMASH_COLUMNS)) and len(SMASH_COLUMNS) == 27
    cart = milne_to_cartesian(s)
    i = 2
    eta = s.position[i, 3]
    ch, sh = np.cosh(eta), np.sinh(eta)
    np.testing.assert_allclose(data[i, 0:4], s.position[i], rtol=1e-15)
    u = s.u[i]
    np.testing.assert_allclose(data[i, 8:12], [ch * u[0] + sh * u[3], u[1], u[2],
                                               sh * u[0] + ch * u[3]], rtol=1e-14)
    ds = s.tetrad_dsigma()[i]
    np.testing.assert_allclose(data[i, 4:8], [ch * ds[0] - sh * ds[3], ds[1], ds[2],
                                              -sh * ds[0] + ch * ds[3]], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(data[i, 12:16], [s.temperature[i], 0.1, -0.03, 0.02], rtol=1e-15)
    pi = cart.shear_tensor()[i]
    index44 = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2), (0, 3), (1, 3), (2, 3), (3, 3)]
    np.testing.assert_allclose(data[i, 16:26], [pi[a, b] for a, b in index44], rtol=1e-14)
    assert data[i, 26] == pytest.approx(s.bulk_pressure[i], rel=1e-15)
    # the sampler's "old way" volume: flat-metric dsigma_mu u^mu = u.dsigma of the element
    np.testing.assert_allclose(np.einsum("ij,ij->i", data[:, 4:8], data[:, 8:12]),
                               s.u_dot_dsigma(), rtol=1e-12)
    back = read_smash(tmp_path, value=T_FO)
    for name in ("position", "dsigma", "u", "temperature", "chemical_potential",
                 "shear_stress", "bulk_pressure"):
        np.testing.assert_allclose(getattr(back, name), getattr(s, name), rtol=1e-10,
                                   atol=1e-12, err_msg=name)


def test_smash_boost_invariant_slices(tmp_path: Path) -> None:
    s = surface_of("milne", 2, n=6, seed=12)
    data = np.loadtxt(write_smash(s, tmp_path, eta_max=1.0)["surface"])
    k = round(2.0 / SAMPLER_DETA)
    assert data.shape[0] == 6 * k
    etas = np.unique(np.round(data[:, 3], 12))
    np.testing.assert_allclose(etas, -1.0 + (np.arange(k) + 0.5) * SAMPLER_DETA, atol=1e-12)
    u_dot = np.einsum("ij,ij->i", data[:, 4:8], data[:, 8:12])
    assert u_dot.sum() == pytest.approx(2.0 * s.volume, rel=1e-12)
    with pytest.raises(Exception, match="no z axis"):
        write_smash(surface_of("cartesian", 2), tmp_path / "x")


def test_load_run_uncharged_conformal(tmp_path: Path) -> None:
    s = surface_of("milne", 2, n=5)
    run = load_run(_run_file(tmp_path / "r.h5", s, None))
    assert not run.charged and np.all(run.densities == 0)
    np.testing.assert_allclose(run.sound_speed_squared, 1 / 3, rtol=1e-14)
    assert list(run.family) == ["conformal"] * 5
    diff = dict(CHARGED_CONFIG, hydro={"charges": ["B"], "diffusion": {"model": "constant"}})
    run = run_surface_of(s, diff)
    assert run.diffusion and "q^mu is written as 0" in run.notes[0]
