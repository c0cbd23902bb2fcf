"""HDF5 output: layout, units, config round trip, conservation rows, failure and interrupt paths."""

from __future__ import annotations

import io
import math
import re
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
import yaml

import relsph
from relsph import _core
from relsph.config import config_from_dict
from relsph.output import (
    CONSERVATION_DATASETS,
    ROOT_ATTRIBUTES,
    RUN_ATTRIBUTES,
    SNAPSHOT_DATASETS,
    OutputError,
    check_output_path,
    formats_tables_markdown,
    position_units,
    read_output,
)
from relsph.run import (
    VISCOUS_DATASETS,
    ProgressBar,
    RunError,
    conservation_changes,
    format_summary,
    run_simulation,
)

DOCS = Path(__file__).resolve().parents[2] / "docs"


def tiny_gubser(tmp_path: Path, **time: Any) -> Any:
    """441 particles, fixed dt 0.01 fm/c, snapshots at 1.02 and 1.04 fm/c (4 steps)."""
    return config_from_dict(
        {
            "dimension": 2,
            "coordinates": "milne",
            "threads": 1,
            "initial_conditions": {"type": "gubser", "spacing": 0.1, "extent": 1.0},
            "time": {"tau_end": 1.04, "dt": 0.01, **time},
            "output": {"times": [1.02, 1.04], "file": str(tmp_path / "out.h5"), "progress": "off"},
        }
    )


@pytest.fixture
def tiny_run(tmp_path: Path) -> tuple[Any, Any, dict[str, Any]]:
    cfg = tiny_gubser(tmp_path)
    result = run_simulation(cfg)
    return cfg, result, read_output(result.output)


def test_layout_and_units(tiny_run: tuple[Any, Any, dict[str, Any]]) -> None:
    cfg, result, _ = tiny_run
    with h5py.File(result.output, "r") as f:
        assert set(f.attrs) >= set(ROOT_ATTRIBUTES)
        assert f.attrs["relsph_version"] == relsph.__version__
        assert f.attrs["dimension"] == 2 and f.attrs["coordinates"] == "milne"
        assert set(f) == {"snapshots", "conservation", "run"}
        assert sorted(f["snapshots"]) == ["0000", "0001", "0002"]
        taus = [float(f["snapshots"][k].attrs["tau"]) for k in sorted(f["snapshots"])]
        assert taus == [1.0, 1.02, 1.04]
        for name in sorted(f["snapshots"]):
            g = f["snapshots"][name]
            # an ideal run without diffusion or a freeze-out criterion
            assert set(g) == set(SNAPSHOT_DATASETS) - set(VISCOUS_DATASETS) - {"diffusion_current", "frozen"}
            for key, ds in g.items():
                expected = "fm, fm" if key == "position" else SNAPSHOT_DATASETS[key].units
                assert ds.attrs["units"] == expected, key
                assert ds.shape[0] == 441
                columns = {"position": 2, "u": 2, "chemical_potential": 3, "charge_density": 3}
                assert ds.shape == ((441, columns[key]) if key in columns else (441,))
                assert np.all(np.isfinite(ds[()]))
            assert g["position"].attrs["columns"] == "x, y"
            assert g["u"].attrs["columns"] == "u^x, u^y"
        c = f["conservation"]
        sources_only = {"deposited_energy", "deposited_momentum", "deposited_charges", "jet_energy"}
        assert set(c) == set(CONSERVATION_DATASETS) - sources_only
        for key, ds in c.items():
            assert ds.attrs["units"] == CONSERVATION_DATASETS[key].units
            assert ds.shape[0] == 3  # one row per snapshot
            assert ds.maxshape[0] is None  # resizable
        assert c["momentum"].shape == (3, 2)
        np.testing.assert_array_equal(c["tau"][()], taus)
        run = f["run"].attrs
        assert set(run) == set(RUN_ATTRIBUTES) - {"frozen", "isolated", "frozen_out"}  # (no freeze-out criterion)
        assert run["status"] == "ok"
        assert run["particles"] == 441 and run["steps"] == 4 and run["threads"] == 1
        assert run["regulated"] == 0
        assert run["wall_seconds"] > 0 and run["cpu_seconds"] >= 0


def test_config_attribute_parses_back(tiny_run: tuple[Any, Any, dict[str, Any]]) -> None:
    cfg, _, out = tiny_run
    assert out["config"] == cfg.resolved_yaml()
    assert config_from_dict(yaml.safe_load(out["config"])) == cfg


def test_read_output_matches_result(tiny_run: tuple[Any, Any, dict[str, Any]]) -> None:
    _, result, out = tiny_run
    assert [s["name"] for s in out["snapshots"]] == ["0000", "0001", "0002"]
    assert len(out["conservation"]["tau"]) == len(out["snapshots"]) == result.snapshots_written
    last = out["snapshots"][-1]
    assert last["tau"] == result.tau == 1.04
    for key, value in result.snapshot.items():
        np.testing.assert_array_equal(last[key], value)
    for key, value in result.conservation.items():
        np.testing.assert_array_equal(out["conservation"][key], value)
    assert out["run"]["steps"] == result.steps == 4
    assert out["units"]["snapshots"]["temperature"] == "GeV"
    assert out["units"]["conservation"]["energy"] == "GeV"
    # the initial snapshot holds the initial state: Gubser temperature is largest at r = 0
    first = out["snapshots"][0]
    centre = np.argmin(np.sum(first["position"] ** 2, axis=1))
    assert first["temperature"][centre] == pytest.approx(first["temperature"].max())
    # conformal EoS: P = e/3
    np.testing.assert_allclose(last["pressure"], last["energy_density"] / 3, rtol=1e-12)


def test_result_numbers(tiny_run: tuple[Any, Any, dict[str, Any]]) -> None:
    _, r, _ = tiny_run
    assert (r.particles, r.steps, r.threads, r.status) == (441, 4, 1, "ok")
    assert r.us_per_particle_step == pytest.approx(r.wall_seconds * 1e6 / (441 * 4))
    assert r.us_per_particle_step_core == pytest.approx(r.us_per_particle_step * r.threads)
    total = r.conservation["energy"] + r.conservation["longitudinal_work"]
    assert abs(total[-1] / total[0] - 1) < 1e-3  # energy + pdV work is conserved
    assert np.all(np.abs(r.conservation["momentum"]) < 1e-10 * total[0])  # symmetric flow


def test_summary_text(tiny_run: tuple[Any, Any, dict[str, Any]]) -> None:
    _, r, _ = tiny_run
    text = format_summary(r)
    assert re.search(r"particles\s+441\n", text)
    assert re.search(r"steps\s+4\n", text)
    assert re.search(r"final tau\s+1\.0400 fm/c", text)
    assert re.search(r"threads\s+1\n", text)
    assert "µs/particle-step" in text
    assert "energy + longitudinal work" in text
    assert "momentum x" in text and "momentum y" in text and "entropy" in text
    assert str(r.output) in text
    assert len(text.splitlines()) < 25  # one screen


def tiny_viscous_gubser(tmp_path: Path) -> Any:
    """The tiny Gubser run with Israel-Stewart shear (viscous initial state) and a regulator."""
    return config_from_dict(
        {
            "dimension": 2,
            "coordinates": "milne",
            "threads": 1,
            "initial_conditions": {"type": "gubser", "spacing": 0.1, "extent": 1.0},
            "time": {"tau_end": 1.04, "dt": 0.01},
            "output": {"times": [1.02, 1.04], "file": str(tmp_path / "visc.h5"), "progress": "off"},
            "hydro": {
                "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
                "regulator": {"max_inverse_reynolds": 0.3},
            },
        }
    )


def test_viscous_layout_units_and_summary(tmp_path: Path) -> None:
    result = run_simulation(tiny_viscous_gubser(tmp_path))
    with h5py.File(result.output, "r") as f:
        for name in sorted(f["snapshots"]):
            g = f["snapshots"][name]
            missing = set(SNAPSHOT_DATASETS) - set(g) - {"diffusion_current", "frozen"}
            if missing:
                pytest.fail(f"viscous snapshot {name} lacks {sorted(missing)}")
            assert set(g) == set(SNAPSHOT_DATASETS) - {"diffusion_current", "frozen"}
            for key, ds in g.items():
                expected = "fm, fm" if key == "position" else SNAPSHOT_DATASETS[key].units
                assert ds.attrs["units"] == expected, key
                assert np.all(np.isfinite(ds[()])), key
            assert g["shear_stress"].shape == (441, 10)
            assert g["shear_stress"].attrs["columns"] == (
                "pi^tautau, pi^taux, pi^tauy, tau*pi^taueta, pi^xx, pi^xy, tau*pi^xeta, pi^yy, tau*pi^yeta, "
                "tau^2*pi^etaeta"
            )
        assert f["run"].attrs["regulated"] == result.regulated > 0
    assert result.shear and not result.bulk and result.viscous_initialisation == "analytic"
    assert set(result.maxima) == {"inverse_reynolds_shear", "inverse_reynolds_bulk", "knudsen_shear", "knudsen_bulk"}
    text = format_summary(result)
    assert re.search(r"viscosity\s+shear, initial state analytic\n", text)
    assert re.search(r"\n    entropy\s+[+-]\d\.\d{3}e[+-]\d+ \(relative\)", text) and "entropy production" not in text
    assert re.search(r"max inverse Reynolds\s+shear \d\.\d{3}e[+-]\d+\n", text)
    assert re.search(r"max Knudsen\s+shear \d\.\d{3}e[+-]\d+\n", text)
    assert re.search(rf"regulator actions\s+{result.regulated}\n", text)
    assert re.search(r"causality \(last snapshot\)\s+causal \d+, undetermined \d+, acausal \d+\n", text), (
        "no causality counts: the engine's snapshot lacks causality"
    )
    assert sum(result.causality.values()) == 441
    assert len(text.splitlines()) < 25


def test_summary_viscous_numbers() -> None:
    from relsph.run import RunResult

    base = dict(tau=2.0, steps=3, particles=10, wall_seconds=1.0, cpu_seconds=1.0, threads=1,
                us_per_particle_step=1.0, us_per_particle_step_core=1.0, snapshot={}, output=Path("x.h5"),
                dimension=1, coordinates="milne")
    cons = {"tau": np.array([1.0, 2.0]), "energy": np.array([1.0, 1.0]), "longitudinal_work": np.zeros(2),
            "momentum": np.zeros((2, 1)), "entropy": np.array([4.0, 5.0])}
    r = RunResult(conservation=cons, shear=True, bulk=True, viscous_initialisation="navier_stokes", regulated=7,
                  causality={"causal": 8, "undetermined": 1, "acausal": 1},
                  maxima={"inverse_reynolds_shear": 0.5, "inverse_reynolds_bulk": 0.25, "knudsen_shear": 0.125,
                          "knudsen_bulk": 2.0}, **base)
    text = format_summary(r)
    assert "viscosity            shear + bulk, initial state navier_stokes" in text
    # the entropy change (the viscous production) is printed once, with the conserved totals
    assert text.count("+2.500e-01 (relative)") == 1 and "entropy                      +2.500e-01 (relative)" in text
    assert "max inverse Reynolds         shear 5.000e-01, bulk 2.500e-01" in text
    assert "max Knudsen                  shear 1.250e-01, bulk 2.000e+00" in text
    assert "causality (last snapshot)    causal 8, undetermined 1, acausal 1" in text
    assert "regulator actions            7" in text
    ideal = format_summary(RunResult(conservation=cons, **base))
    assert "viscosity" not in ideal and "regulator" not in ideal


def test_position_units_per_geometry() -> None:
    assert position_units(1, "milne") == "1"
    assert position_units(2, "milne") == "fm, fm"
    assert position_units(3, "milne") == "fm, fm, 1"
    assert position_units(1, "cartesian") == "fm"
    assert position_units(3, "cartesian") == "fm, fm, fm"


def test_docs_formats_generated_from_the_table() -> None:
    text = (DOCS / "formats.md").read_text(encoding="utf-8")
    assert formats_tables_markdown() in text, (
        "docs/formats.md is stale: paste the output of "
        "python -c 'from relsph.output import formats_tables_markdown as f; print(f())'"
    )


def test_conservation_changes_numbers() -> None:
    cons = {
        "tau": np.array([1.0, 2.0]),
        "energy": np.array([100.0, 90.0]),
        "longitudinal_work": np.array([0.0, 10.5]),
        "momentum": np.array([[0.0, 1.0], [0.2, 1.0]]),
        "entropy": np.array([50.0, 50.5]),
    }
    ch = conservation_changes(cons)
    assert ch["energy"] == pytest.approx(0.005)
    assert ch["momentum"] == pytest.approx([0.002, 0.0])
    assert ch["entropy"] == pytest.approx(0.01)


def test_progress_bar_format() -> None:
    stream = io.StringIO()
    bar = ProgressBar(1.0, 2.0, stream=stream, width=10)
    bar.update(1.5, 120, 0.01)
    bar.close()
    text = stream.getvalue()
    assert text.startswith("\r[#####.....] tau=1.500/2.000 fm/c  step 120")
    assert text.endswith("\n")


def test_progress_on_stderr_only_when_enabled(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run_simulation(tiny_gubser(tmp_path), progress=True)
    err = capsys.readouterr().err
    assert "\r[" in err and "tau=1.040/1.040 fm/c" in err
    run_simulation(tiny_gubser(tmp_path), progress=False)
    assert capsys.readouterr().err == ""
    run_simulation(tiny_gubser(tmp_path))  # progress: off in the config; auto would need a tty
    assert capsys.readouterr().err == ""


def test_output_argument_overrides_config(tmp_path: Path) -> None:
    other = tmp_path / "other.h5"
    result = run_simulation(tiny_gubser(tmp_path), output=str(other))
    assert result.output == other and other.is_file()
    assert not (tmp_path / "out.h5").exists()


def test_missing_output_directory(tmp_path: Path) -> None:
    target = tmp_path / "no" / "such" / "out.h5"
    with pytest.raises(OutputError) as info:
        run_simulation(tiny_gubser(tmp_path), output=target)
    assert str(info.value) == f"relsph: output: directory does not exist: {target.parent}"
    with pytest.raises(OutputError, match="output file is a directory"):
        check_output_path(tmp_path)


_RealSimulation = _core.Simulation


class FailingSimulation:
    """Wraps the real engine; raises EngineError once tau passes ``fail_after``."""

    fail_after = 1.02
    error: type[BaseException] = _core.EngineError
    message = "relsph: engine: non-finite velocity of particle 7 at tau = 1.03 fm/c"

    def __init__(self, settings: Any) -> None:
        self._sim = _RealSimulation(settings)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._sim, name)

    def advance(self, tau: float, max_steps: int) -> int:
        if self._sim.tau >= self.fail_after:
            raise self.error(self.message)
        return self._sim.advance(tau, max_steps)


def test_engine_error_mid_run_writes_partial_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_core, "Simulation", FailingSimulation)
    with pytest.raises(RunError) as info:
        run_simulation(tiny_gubser(tmp_path))
    out = read_output(tmp_path / "out.h5")
    # the message names where the last good state is: here the 1.02 snapshot (tau_end of the
    # first output time) is the last state the loop kept before the failure
    last = out["snapshots"][-1]["tau"]
    assert str(info.value) == (
        f"{FailingSimulation.message}; the last good state (tau = {last:.6g} fm/c, step 2) and a failure "
        f"report (group failure) are in {tmp_path / 'out.h5'}"
    )
    assert out["run"]["status"] == f"failed: {FailingSimulation.message}"
    assert [s["tau"] for s in out["snapshots"]] == [1.0, 1.02]
    assert len(out["conservation"]["tau"]) == 2
    assert out["run"]["steps"] == 2 and out["run"]["particles"] == 441
    failure = out["failure"]
    assert failure["cause"] == "non_finite" and failure["particle"] == 7 and failure["tau"] == 1.03
    assert failure["tau_last_good"] == 1.02 and failure["step_last_good"] == 2
    assert failure["fields"]["temperature"] == out["snapshots"][-1]["temperature"][7]


def test_interrupt_marks_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    class Interrupted(FailingSimulation):
        error = KeyboardInterrupt
        fail_after = 1.0

    monkeypatch.setattr(_core, "Simulation", Interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_simulation(tiny_gubser(tmp_path))
    out = read_output(tmp_path / "out.h5")
    assert out["run"]["status"] == "interrupted"
    assert len(out["snapshots"]) == len(out["conservation"]["tau"]) == 1


def test_read_output_rejects_foreign_files(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match=r"^relsph: output: file not found: "):
        read_output(tmp_path / "none.h5")
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.create_group("snapshots")
    with pytest.raises(OutputError) as info:
        read_output(other)
    assert str(info.value) == f"relsph: output: {other} is not a relsph output file (no group 'conservation')"
    text = tmp_path / "text.h5"
    text.write_text("not hdf5", encoding="utf-8")
    with pytest.raises(OutputError, match=r"^relsph: output: cannot read .* as HDF5"):
        read_output(text)


def test_milne_3d_units_through_writer(tmp_path: Path) -> None:
    from relsph.output import OutputWriter

    with OutputWriter(tmp_path / "w.h5", config_yaml="x: 1\n", version="t", dimension=3, coordinates="milne") as w:
        w.write_snapshot(1.0, {"position": np.zeros((4, 3)), "u": np.zeros((4, 3)), "temperature": np.ones(4)})
        w.append_conservation({"tau": 1.0, "energy": 2.0, "momentum": np.zeros(3)})
        w.append_conservation({"tau": 1.5, "energy": 2.5, "momentum": np.ones(3)})
    out = read_output(tmp_path / "w.h5")
    assert out["units"]["snapshots"]["position"] == "fm, fm, 1"
    with h5py.File(tmp_path / "w.h5", "r") as f:
        assert f["snapshots/0000/u"].attrs["columns"] == "u^x, u^y, tau*u^eta"
    np.testing.assert_array_equal(out["conservation"]["energy"], [2.0, 2.5])
    assert out["conservation"]["momentum"].shape == (2, 3)
    assert out["run"]["status"] == "running"  # never finished
    assert not math.isnan(out["snapshots"][0]["tau"])


def test_file_initial_conditions_end_to_end(tmp_path: Path) -> None:
    x = np.linspace(-1.0, 1.0, 11)  # spacing 0.2 fm
    X, Y = np.meshgrid(x, x, indexing="ij")
    e = 5.0 * np.exp(-(X**2 + Y**2) / 0.5)
    e[np.hypot(X, Y) > 0.9] = 0.0  # dropped cells
    np.savez(tmp_path / "profile.npz", x=x, y=x, energy_density=e)
    cfg = config_from_dict(
        {
            "initial_conditions": {"type": "file", "path": str(tmp_path / "profile.npz")},
            "time": {"tau_end": 0.62, "dt": 0.01},
            "output": {"file": str(tmp_path / "out.h5")},
        }
    )
    assert cfg.sph.h == pytest.approx(0.4)
    result = run_simulation(cfg, progress=False)
    assert result.particles == int(np.count_nonzero(e > 1e-4))
    out = read_output(result.output)
    assert yaml.safe_load(out["config"])["sph"]["h"] == pytest.approx(0.4)
    first = out["snapshots"][0]
    np.testing.assert_allclose(np.sort(first["energy_density"]), np.sort(e[e > 1e-4]), rtol=1e-12)
