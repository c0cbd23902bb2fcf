"""relsph ensemble on dask.distributed (2-worker LocalCluster, one thread each): per-event files
identical to single runs, resuming, failed events, config-hash refusal, averaging."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any, Iterator

import h5py
import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from relsph import ensemble  # noqa: E402
from relsph.cli import main  # noqa: E402
from relsph.ensemble import EnsembleError, ensemble_average, read_index, run_events  # noqa: E402
from relsph.ic.glauber import GlauberParameters, generate_events, write_events  # noqa: E402

CONFIG = """\
dimension: 2
coordinates: milne
threads: 1
initial_conditions:
  type: trento
  grid_spacing: 0.5
  normalisation: 20.0
  tau0: 0.6
  energy_cutoff: 1.0e-6
time: {dt: 0.01, tau_end: 0.64}
output: {times: [0.62, 0.64]}
hydro: {shear: {model: constant, eta_over_s: 0.2}, regulator: {max_inverse_reynolds: 1.0}}
freezeout: {temperature: 0.15}
"""
PARAMS = GlauberParameters(grid_max=5.0, grid_step=0.5, b_max=5.0)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    # the scheduler's HTTP server on a free port (relsph.ensemble does the same): 8787 may be taken
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       scheduler_kwargs={"dashboard_address": ":0"})
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture(scope="module")
def events_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    events, meta = generate_events(PARAMS, 6, seed=21)
    return write_events(tmp_path_factory.mktemp("ic") / "pbpb.h5", events, PARAMS, meta)


@pytest.fixture
def config(tmp_path: Path) -> Path:
    path = tmp_path / "ebe.yaml"
    path.write_text(CONFIG, encoding="utf-8")
    return path


def datasets(path: Path) -> dict[str, Any]:
    """Every dataset and attribute of a file, less the run's timings."""
    out: dict[str, Any] = {}
    with h5py.File(path, "r") as f:
        out.update({f"@{k}": v for k, v in f.attrs.items()})

        def visit(name: str, item: Any) -> None:
            for k, v in item.attrs.items():
                if not (name == "run" and k in ("wall_seconds", "cpu_seconds")):
                    out[f"{name}@{k}"] = v
            if isinstance(item, h5py.Dataset):
                out[name] = item[()]

        f.visititems(visit)
    return out


def test_ensemble_files_identical_to_single_runs(client: Any, config: Path, events_file: Path, tmp_path: Path) -> None:
    rows = run_events(config, str(events_file), client, tmp_path / "ens", progress=False)
    assert [r["status"] for r in rows] == ["ok"] * 6
    for k in range(6):
        single = tmp_path / f"single_{k}.h5"
        code = main(["run", str(config), "--set", f"initial_conditions.path={events_file}",
                     "--set", f"initial_conditions.event={k}", "--set", "threads=1", "--output", str(single), "-q"])  # fmt: skip
        assert code == 0
        a, b = datasets(tmp_path / "ens" / f"event_{k:04d}.h5"), datasets(single)
        assert a.keys() == b.keys() and len(a) > 20
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    index = read_index(tmp_path / "ens")
    with h5py.File(events_file, "r") as f:  # the initial state's properties, and observables
        for k, r in enumerate(index):
            assert int(r["npart"]) == int(f[f"event_{k}"].attrs["npart"])
            assert int(r["seed"]) == int(f[f"event_{k}"].attrs["seed"])
            # ε2 of the initial snapshot (SPH densities, h = 1 fm) against the generator's grid value
            assert abs(float(r["eps2_initial"]) - float(f[f"event_{k}"].attrs["e2"])) < 0.03
            assert float(r["pi_plus_yield"]) > 0 and float(r["freezeout_volume"]) > 0
            assert int(r["particles"]) > 0 and r["config_hash"] == index[0]["config_hash"]


def test_partial_ensemble_resumes_only_the_rest(client: Any, config: Path, events_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "ens"
    first = run_events(config, f"{events_file}:0-1", client, out, progress=False)
    assert [r["event"] for r in first] == [0, 1]
    stamps = {k: (out / f"event_{k:04d}.h5").stat().st_mtime_ns for k in (0, 1)}
    rows = run_events(config, str(events_file), client, out, progress=False)
    assert [int(r["event"]) for r in rows] == list(range(6)) and all(r["status"] == "ok" for r in rows)
    assert {k: (out / f"event_{k:04d}.h5").stat().st_mtime_ns for k in (0, 1)} == stamps
    assert (out / "logs" / "event_0000.log").read_text(encoding="utf-8").count("# relsph ensemble event") == 1
    assert (out / "logs" / "event_0005.log").read_text(encoding="utf-8").count("# relsph ensemble event") == 1
    # another configuration is refused in that folder, unless forced
    with pytest.raises(EnsembleError, match="holds results of another configuration"):
        run_events(config, str(events_file), client, out, overrides=["time.tau_end=0.63"], progress=False)


def write_text_event(path: Path, grid: np.ndarray, step: float) -> None:
    lines = ["# event 0", f"# mult  = {step * step * float(grid.sum()):.12g}"]
    lines += [" ".join(repr(float(v)) for v in row) for row in grid]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def test_failing_event_is_recorded_and_the_rest_finish(client: Any, config: Path, events_file: Path, tmp_path: Path) -> None:
    folder = tmp_path / "text"
    folder.mkdir()
    with h5py.File(events_file, "r") as f:
        for k in range(3):
            write_text_event(folder / f"{k}.dat", f[f"event_{k}"][()], 0.5)
    (folder / "1.dat").write_text("# event 1\n1 2 x\n", encoding="utf-8")  # unreadable
    rows = run_events(config, str(folder), client, tmp_path / "ens", progress=False)
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert rows[1]["attempts"] == 2 and "1.dat" in rows[1]["error"] and "cannot read 'x'" in rows[1]["error"]
    assert read_index(tmp_path / "ens")[1]["error"] == rows[1]["error"]


def test_average_of_identical_events_is_the_event(client: Any, config: Path, events_file: Path, tmp_path: Path) -> None:
    from relsph.analysis import select_snapshot, to_grid
    from relsph.output import read_output

    folder = tmp_path / "same"
    folder.mkdir()
    with h5py.File(events_file, "r") as f:
        grid = f["event_2"][()]
    for k in range(3):
        write_text_event(folder / f"{k}.dat", grid, 0.5)
    run_events(config, str(folder), client, tmp_path / "ens", progress=False)
    for name in ("temperature", "inverse_reynolds_shear", "knudsen_shear"):
        avg = ensemble_average(tmp_path / "ens", name, 0.64, resolution=41, extent=4.0)
        single = read_output(tmp_path / "ens" / "event_0001.h5")
        snap = select_snapshot(single["snapshots"], 0.64)
        axes = [np.linspace(-4, 4, 41)] * 2
        h = float(__import__("yaml").safe_load(single["config"])["sph"]["h"])
        expect, _ = to_grid(snap["position"], snap[name], axes, h, 1.0, "milne", snap["volume"])
        np.testing.assert_allclose(avg["mean"], expect, rtol=1e-14, atol=0)  # (3 f)/3: one ulp
        assert avg["events"] == [0, 1, 2] and np.nanmax(avg["std"]) < 1e-12 * np.nanmax(np.abs(expect))
        assert np.isfinite(expect).sum() > 100
    assert main(["ensemble-average", str(tmp_path / "ens"), "--field", "temperature", "--tau", "0.64",
                 "--centrality", "0-50", "--out", str(tmp_path / "t.h5")]) == 0  # fmt: skip
    with h5py.File(tmp_path / "t.h5", "r") as f:
        assert list(f["events"][()]) == [0, 1, 2]  # equal mult: no event has a larger one, all at 0 %
    with pytest.raises(EnsembleError, match="no finished event in 50-100 %"):
        ensemble_average(tmp_path / "ens", "temperature", 0.64, centrality=(50.0, 100.0))


def test_centrality_from_the_ensemble_mult() -> None:
    rows = [{"mult": "3.0"}, {"mult": "1.0"}, {"mult": "2.0"}, {"mult": "5.0"}]
    assert ensemble._centrality_of(rows) == [25.0, 75.0, 50.0, 0.0]
    assert ensemble._centrality_of([{"centrality": "4.5", "mult": "1"}]) == [4.5]


def test_bad_ensemble_input(config: Path, events_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                            capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["ensemble", str(config), "--events", str(empty), "--out", str(tmp_path / "o")]) == 2
    assert "the folder holds no files" in capsys.readouterr().err
    assert main(["ensemble", str(config), "--events", "generate:0", "--out", str(tmp_path / "o")]) == 2
    assert "names no events" in capsys.readouterr().err
    assert main(["ensemble", str(config), "--events", f"{events_file}:7-9", "--out", str(tmp_path / "o")]) == 2
    assert "no dataset event_N in 7-9" in capsys.readouterr().err
    assert main(["ensemble", str(config), "--events", "a.dat,b.dat", "--out", str(tmp_path / "o")]) == 2
    assert "need type ccake, the configuration has trento" in capsys.readouterr().err
    monkeypatch.setattr(ensemble, "CONNECT_TIMEOUT", 1.0)
    assert main(["ensemble", str(config), "--events", str(events_file), "--out", str(tmp_path / "o"),
                 "--scheduler", "tcp://127.0.0.1:9"]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no scheduler answers" in err and "nothing started" in err
    assert not (tmp_path / "o").exists()


def test_generate_spec_writes_and_reuses_the_initial_states(client: Any, config: Path, tmp_path: Path) -> None:
    out = tmp_path / "gen"
    gen = {"grid_max": 5.0, "b_max": 5.0}
    rows = run_events(config, "generate:2", client, out, progress=False, generator=gen, seed=5)
    assert [r["status"] for r in rows] == ["ok", "ok"], rows
    with h5py.File(out / "initial_states.h5", "r") as f:
        assert float(f["event_0"].attrs["b"]) <= 5.0 and f.attrs["grid_step"] == 0.5  # from the config
        seeds = [int(f[f"event_{k}"].attrs["seed"]) for k in (0, 1)]
    assert [int(r["seed"]) for r in read_index(out)] == seeds
    stamp = (out / "initial_states.h5").stat().st_mtime_ns
    run_events(config, "generate:2", client, out, progress=False, generator=gen, seed=5)
    assert (out / "initial_states.h5").stat().st_mtime_ns == stamp
    shutil.rmtree(out / "logs")
