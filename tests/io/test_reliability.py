"""Reliability: the output is never damaged by a refused or failed run, signals end a run cleanly,
and bad inputs that used to end in tracebacks or silent "ok" runs give one-line errors or warnings."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import h5py
import pytest
import yaml

from hydro_run import HANG_GUARD_S, cli_env
from relsph.config import config_from_dict
from relsph.output import OutputError, OutputLock, OutputWriter, read_output
from relsph.run import RunError, _cores, run_simulation

def relsph(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "relsph", *args], cwd=cwd, capture_output=True, text=True, timeout=HANG_GUARD_S, env=cli_env(), encoding="utf-8"
    )


def wait_for_tau(proc: subprocess.Popen[bytes], tau: float) -> bytes:
    """Read the progress bar of a running ``relsph run`` (output.progress: on) from its stderr
    until it shows tau >= ``tau``; the bytes read. Waits on the run itself, not on the clock, so
    that a slower or faster machine signals it at the same point of the evolution."""
    assert proc.stderr is not None
    seen = b""
    while True:
        chunk = os.read(proc.stderr.fileno(), 4096)
        assert chunk, f"the run ended before tau = {tau}: {seen.decode()}"
        seen += chunk
        shown = re.findall(rb"tau=([0-9.]+)/", seen)
        if shown and float(shown[-1]) >= tau:
            return seen


def one_line_error(proc: subprocess.CompletedProcess[str], code: int, *fragments: str) -> str:
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("relsph:")
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def tiny(file: str = "tiny.h5", **time_: Any) -> dict[str, Any]:
    """441 particles of ideal Gubser flow, 4 steps of 0.01 fm/c."""
    return {
        "dimension": 2,
        "coordinates": "milne",
        "threads": 1,
        "initial_conditions": {"type": "gubser", "spacing": 0.1, "extent": 1.0},
        "time": {"tau_end": 1.04, "dt": 0.01, **time_},
        "output": {"times": [1.02, 1.04], "file": file, "progress": "off"},
    }


def write_yaml(path: Path, data: Any) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def leftovers(folder: Path) -> list[str]:
    """Lock and temporary files of the output machinery left in a folder."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".") and (".tmp-" in p.name or p.name.endswith(".lock")))


# ------------------------------------------------------------------------- output safety


def test_output_over_the_config_file_is_refused(tmp_path: Path) -> None:
    cfg = write_yaml(tmp_path / "base.yaml", tiny())
    before = cfg.read_bytes()
    one_line_error(relsph("run", "base.yaml", "-o", "base.yaml", cwd=tmp_path), 2, "is the configuration file")
    # --force allows other names, never an input file of the run
    one_line_error(
        relsph("run", "base.yaml", "-o", "base.yaml", "--force", cwd=tmp_path), 2, "is the configuration file"
    )
    assert cfg.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["base.yaml"]


def test_non_hdf5_name_needs_force(tmp_path: Path) -> None:
    write_yaml(tmp_path / "base.yaml", tiny())
    one_line_error(relsph("run", "base.yaml", "-q", "-o", "result.dat", cwd=tmp_path), 2, "'result.dat'", "--force")
    assert not (tmp_path / "result.dat").exists()
    proc = relsph("run", "base.yaml", "-q", "-o", "result.dat", "--force", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert len(read_output(tmp_path / "result.dat")["snapshots"]) == 3
    # the suffix check is case-blind and takes .hdf5
    assert run_simulation(config_from_dict(tiny(str(tmp_path / "R.HDF5")))).output.is_file()
    assert leftovers(tmp_path) == []


def test_output_over_an_input_file_is_refused(tmp_path: Path) -> None:
    """An initial-conditions file is an input even when its name ends in .h5 (and with --force)."""
    import numpy as np

    eta = np.linspace(-1.0, 1.0, 21)
    with h5py.File(tmp_path / "ic.h5", "w") as f:
        f["eta"] = eta
        f["energy_density"] = 1.0 + np.cos(eta) ** 2
    before = (tmp_path / "ic.h5").read_bytes()
    data = {
        "dimension": 1, "coordinates": "milne", "threads": 1,
        "initial_conditions": {"type": "file", "path": "ic.h5"},
        "time": {"tau_end": 0.62, "dt": 0.01}, "output": {"file": "ic.h5", "progress": "off"},
    }  # fmt: skip
    write_yaml(tmp_path / "c.yaml", data)
    for extra in ([], ["--force"]):
        one_line_error(
            relsph("run", "c.yaml", *extra, cwd=tmp_path), 2,
            "is the initial-conditions file (initial_conditions.path) of this run",
        )  # fmt: skip
    assert (tmp_path / "ic.h5").read_bytes() == before
    proc = relsph("run", "c.yaml", "-q", "-o", "run.h5", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "ic.h5").read_bytes() == before


def test_second_run_on_a_locked_name_is_refused_and_touches_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out.h5"
    first = run_simulation(config_from_dict(tiny(str(target))))
    before = target.read_bytes()
    with OutputLock(target):  # a run that is still writing this name
        proc = relsph("run", str(write_yaml(tmp_path / "c.yaml", tiny(str(target)))), cwd=tmp_path)
        one_line_error(proc, 2, f"another run is writing {target}")
        with pytest.raises(OutputError, match="another run is writing"):
            run_simulation(config_from_dict(tiny(str(target))))
    assert target.read_bytes() == before
    assert read_output(target)["run"]["steps"] == first.steps == 4
    assert leftovers(tmp_path) == []
    # once the lock is gone a run replaces the file with a complete one
    run_simulation(config_from_dict(tiny(str(target), tau_end=1.05)))
    assert read_output(target)["run"]["steps"] == 5
    assert leftovers(tmp_path) == []


def test_two_concurrent_cli_runs(tmp_path: Path) -> None:
    """Two real processes on one name: the second is refused at once and writes nothing; the
    first (stopped by SIGTERM once the second is done) leaves a readable file."""
    # tau_end far beyond what any machine reaches before the SIGTERM: still running when the
    # second comes, however fast the machine
    data = tiny("same.h5", tau_end=100.0, dt=0.0001)
    data["initial_conditions"]["extent"] = 2.0
    data["output"]["progress"] = "on"
    write_yaml(tmp_path / "c.yaml", data)
    first = subprocess.Popen(
        [sys.executable, "-m", "relsph", "run", "c.yaml"], cwd=tmp_path, env=cli_env(),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        wait_for_tau(first, 1.0)  # the first run holds the lock and is evolving
        second = relsph("run", "c.yaml", "-q", cwd=tmp_path)
        assert first.poll() is None  # the first was running all along
        assert not (tmp_path / "same.h5").exists()
    finally:
        first.send_signal(signal.SIGTERM)
        out, err = first.communicate(timeout=HANG_GUARD_S)
    one_line_error(second, 2, "another run is writing same.h5")
    assert first.returncode == 143, err.decode()
    result = read_output(tmp_path / "same.h5")
    assert result["run"]["status"] == "interrupted" and result["run"]["steps"] > 0
    assert leftovers(tmp_path) == []


def test_failed_write_leaves_existing_file_untouched(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "out.h5"
    run_simulation(config_from_dict(tiny(str(target))))
    before = target.read_bytes()
    real = OutputWriter.write_snapshot
    calls = {"n": 0}

    def failing(self: OutputWriter, tau: float, data: Any) -> str:
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(28, "No space left on device")
        return real(self, tau, data)

    monkeypatch.setattr(OutputWriter, "write_snapshot", failing)
    with pytest.raises(RunError, match=r"^relsph: output: cannot write .*No space left on device"):
        run_simulation(config_from_dict(tiny(str(target), tau_end=1.05)))
    assert target.read_bytes() == before
    assert leftovers(tmp_path) == []


def test_stale_temporary_file_of_a_killed_run_is_removed(tmp_path: Path) -> None:
    target = tmp_path / "out.h5"
    stale = tmp_path / ".out.h5.tmp-999999"
    stale.write_bytes(b"half written")
    (tmp_path / ".out.h5.lock").write_text("999999\n", encoding="utf-8")  # its lock file (the lock died with it)
    run_simulation(config_from_dict(tiny(str(target))))
    assert not stale.exists()
    assert read_output(target)["run"]["status"] == "ok"
    assert leftovers(tmp_path) == []


def test_plot_out_existing_file(tmp_path: Path) -> None:
    run_simulation(config_from_dict(tiny(str(tmp_path / "run.h5"))))
    (tmp_path / "notes.txt").write_text("keep me", encoding="utf-8")
    one_line_error(relsph("plot", "run.h5", "--out", "notes.txt", cwd=tmp_path), 2, "--out notes.txt exists and is not a directory")
    assert (tmp_path / "notes.txt").read_text(encoding="utf-8") == "keep me"


# ------------------------------------------------------------------------------ signals


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signals_end_the_run_the_same_way(tmp_path: Path, signum: int, code: int) -> None:
    """SIGTERM (batch schedulers) and SIGINT (Ctrl-C): status interrupted, the snapshots and the
    freeze-out surface so far in the file, rc = 128 + signal."""
    data = tiny("sig.h5", tau_end=100.0, dt=0.0005)  # far beyond where the signal comes
    data["initial_conditions"]["extent"] = 2.0
    data["freezeout"] = {"temperature": 0.15}
    data["output"]["times"] = [1.01, 1.02, 100.0]
    data["output"]["progress"] = "on"
    write_yaml(tmp_path / "c.yaml", data)
    proc = subprocess.Popen(
        [sys.executable, "-m", "relsph", "run", "c.yaml"], cwd=tmp_path, env=cli_env(),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    shown = wait_for_tau(proc, 1.03)  # past the snapshots at 1.01 and 1.02
    os.kill(proc.pid, signum)
    out, rest = proc.communicate(timeout=HANG_GUARD_S)
    err = (shown + rest).decode()
    assert proc.returncode == code, err
    assert err.strip().splitlines()[-1] == f"relsph: interrupted by {signal.Signals(signum).name}"
    assert "Traceback" not in err and out == b""
    result = read_output(tmp_path / "sig.h5")
    assert result["run"]["status"] == "interrupted"
    taus = [s["tau"] for s in result["snapshots"]]
    assert taus[:3] == [1.0, 1.01, 1.02] and len(taus) == 3
    assert 1.02 < 1.0 + result["run"]["steps"] * 0.0005 < 100.0
    with h5py.File(tmp_path / "sig.h5") as f:
        assert f["freezeout"]["temperature"].shape[0] > 0
        assert abs(f["freezeout"]["temperature"][()] - 0.15).max() < 1e-3
    assert leftovers(tmp_path) == []


# ------------------------------------------------------------- defects and warnings


def test_deposit_file_sources_only(tmp_path: Path) -> None:
    """sources with only type: file deposits: no jets, so no jet_energy column (was an h5py
    traceback at the first conservation write); the deposited energy is in the table."""
    (tmp_path / "dep.txt").write_text("tau x y eta dE dpx dpy dpeta dnB dnS dnQ\n1.01 0 0 0 0.5 0 0 0 0 0 0\n", encoding="utf-8")
    data = tiny(str(tmp_path / "dep.h5"))
    data["sources"] = [{"type": "file", "path": str(tmp_path / "dep.txt"), "duration": 0.01}]
    result = run_simulation(config_from_dict(data))
    out = read_output(result.output)
    assert "jet_energy" not in out["conservation"]
    deposited = out["conservation"]["deposited_energy"]
    # 0.5 GeV spread over the default slab Delta eta = 0.1: 5 GeV per unit eta_s (docs/sources.md)
    assert deposited[0] == 0.0 and deposited[-1] == pytest.approx(0.5 / 0.1, rel=1e-9)
    assert out["run"]["status"] == "ok"


def test_freezeout_threshold_above_every_temperature(tmp_path: Path) -> None:
    from relsph.run import format_summary

    data = tiny(str(tmp_path / "fo.h5"))
    data["freezeout"] = {"temperature": 0.5}  # the initial state is 0.09-0.24 GeV
    seen: list[str] = []
    result = run_simulation(config_from_dict(data), warn=seen.append)
    assert result.warnings == seen and len(seen) == 1
    assert seen[0].startswith("relsph: warning: freezeout.temperature = 0.5 GeV is above the initial temperature")
    assert "(largest 0.2368 GeV)" in seen[0]
    assert result.frozen == result.frozen_at_start == result.particles == 441 and result.surface_elements == 0
    summary = format_summary(result)
    assert "441 of 441 particles (441 already in the initial state, 0 isolated above the threshold); surface 0 elements" in summary
    assert read_output(result.output)["run"]["warnings"] == seen[0]


def test_freezeout_threshold_nobody_crosses(tmp_path: Path) -> None:
    data = tiny(str(tmp_path / "fo.h5"))
    data["freezeout"] = {"temperature": 0.01}  # below every temperature of the run
    seen: list[str] = []
    result = run_simulation(config_from_dict(data), warn=seen.append)
    assert result.frozen_at_start == 0 and result.surface_elements == 0
    assert seen == ["relsph: warning: no particle crossed freezeout.temperature = 0.01 by tau = 1.04 fm/c: the freeze-out surface is empty"]
    data["freezeout"] = {"temperature": 0.2}  # crossed: a surface and no warning
    seen.clear()
    result = run_simulation(config_from_dict(data), warn=seen.append)
    assert seen == [] and result.surface_elements > 0
    assert 0 < result.frozen_at_start < result.frozen < 441


def test_threads_above_cores_warns(tmp_path: Path) -> None:
    cores = _cores()  # what the warning counts (also where sched_getaffinity is missing)
    data = tiny(str(tmp_path / "t.h5"))
    data["threads"] = cores + 1
    seen: list[str] = []
    run_simulation(config_from_dict(data), warn=seen.append)
    assert seen == [
        f"relsph: warning: threads = {cores + 1} is more than the {cores} CPU cores this process may use: the "
        "threads share cores and the run is slower than with threads = null"
    ]


def test_output_times_not_reached_after_freezeout_stop(tmp_path: Path) -> None:
    data = tiny(str(tmp_path / "stop.h5"), tau_end=3.0, dt=0.02)
    data["freezeout"] = {"temperature": 0.2, "stop_when_frozen": True}
    data["output"]["times"] = [1.02, 2.9, 3.0]
    seen: list[str] = []
    result = run_simulation(config_from_dict(data), warn=seen.append)
    assert result.frozen_out and result.tau < 2.9
    assert seen == [
        f"relsph: warning: output.times 2.9, 3 not reached: every particle had frozen out at tau = "
        f"{result.tau:.4g} fm/c (freezeout.stop_when_frozen)"
    ]


def test_huge_particle_count_is_refused_before_allocating(tmp_path: Path) -> None:
    data = tiny()
    data["initial_conditions"]["spacing"] = 1e-4  # 20001^2 = 4e8 particles
    write_yaml(tmp_path / "c.yaml", data)
    # the memory of a large workstation, set explicitly: the refusal must not depend on the
    # memory of the machine that runs the test
    env = cli_env(RELSPH_MEMORY_LIMIT=str(64 * 2**30))
    for command in ("run", "check"):
        proc = subprocess.run([sys.executable, "-m", "relsph", command, "c.yaml"], cwd=tmp_path,
                              capture_output=True, text=True, env=env, timeout=HANG_GUARD_S, encoding="utf-8")  # fmt: skip
        line = one_line_error(proc, 2, "initial_conditions.spacing: 400040001 particles need about")
        assert "bytes per particle, docs/performance.md), more than the 68.7 GB of memory" in line
    assert list(tmp_path.iterdir()) == [tmp_path / "c.yaml"]
    # an explicit limit (a batch job's) counts too
    env = cli_env(RELSPH_MEMORY_LIMIT="100000")
    proc = subprocess.run([sys.executable, "-m", "relsph", "check", "c.yaml", "--set", "initial_conditions.spacing=0.01"],
                          cwd=tmp_path, capture_output=True, text=True, env=env, timeout=HANG_GUARD_S, encoding="utf-8")  # fmt: skip
    assert proc.returncode == 2 and "40401 particles need about" in proc.stderr and "100 kB" in proc.stderr
    # a size with a unit; a malformed one is a one-line error naming the variable
    env = cli_env(RELSPH_MEMORY_LIMIT="0.1M")
    proc = subprocess.run([sys.executable, "-m", "relsph", "check", "c.yaml", "--set", "initial_conditions.spacing=0.01"],
                          cwd=tmp_path, capture_output=True, text=True, env=env, timeout=HANG_GUARD_S, encoding="utf-8")  # fmt: skip
    assert proc.returncode == 2 and "more than the 100 kB of memory" in proc.stderr
    env = cli_env(RELSPH_MEMORY_LIMIT="8 gigs")
    proc = subprocess.run([sys.executable, "-m", "relsph", "check", "c.yaml"], cwd=tmp_path, capture_output=True,
                          text=True, env=env, timeout=HANG_GUARD_S, encoding="utf-8")  # fmt: skip
    one_line_error(proc, 2, "relsph: config: RELSPH_MEMORY_LIMIT: '8 gigs' is not a memory size")


def test_check_prints_particles_and_memory(tmp_path: Path) -> None:
    from relsph.resources import bytes_per_particle

    write_yaml(tmp_path / "c.yaml", tiny())
    proc = relsph("check", "c.yaml", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert yaml.safe_load(proc.stdout)["initial_conditions"]["spacing"] == 0.1  # still YAML
    per = bytes_per_particle(config_from_dict(tiny()))
    assert f"# particles: 441 (lattice points before any energy cutoff)\n" in proc.stdout
    assert f"# memory estimate: {441 * per / 1e3:.3g} kB ({per:.0f} bytes per particle" in proc.stdout


@pytest.mark.parametrize(
    ("dimension", "viscous", "freezeout"),
    [(1, False, False), (2, False, True), (2, True, False), (3, False, False), (3, True, True)],
)
def test_memory_estimate_covers_the_engine(dimension: int, viscous: bool, freezeout: bool) -> None:
    """The estimate per particle against what the engine holds (Simulation.memory()) plus one
    snapshot copy, for a blob at h = 2 x spacing: at least that, at most 1.6 times it."""
    import numpy as np

    from relsph.ic import build_initial_conditions
    from relsph.resources import bytes_per_particle
    from relsph.run import initialise_arguments, make_engine

    spacing = {1: 0.05, 2: 0.1, 3: 0.25}[dimension]
    data: dict[str, Any] = {
        "dimension": dimension, "coordinates": "cartesian", "threads": 1,
        "initial_conditions": {"type": "blob", "spacing": spacing, "extent": 2.0},
        "time": {"tau_end": 0.1},
    }  # fmt: skip
    if viscous:
        data["hydro"] = {"shear": {"model": "constant", "eta_over_s": 0.2}}
    if freezeout:
        data["freezeout"] = {"temperature": 0.1}
    cfg = config_from_dict(data)
    state = build_initial_conditions(cfg)
    sim = make_engine(cfg)
    sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values, **initialise_arguments(cfg, state))
    sim.advance(0.02, 2)
    n = sim.n_particles
    held = sum(b for _, b in sim.memory()) + sum(np.asarray(v).nbytes for v in sim.snapshot().values())
    ratio = bytes_per_particle(cfg) * n / held
    assert 1.0 <= ratio <= 1.6, ratio


def test_wrong_messages_fixed(tmp_path: Path) -> None:
    write_yaml(tmp_path / "c.yaml", tiny())
    one_line_error(relsph("check", "c.yaml", "--set", "sources=[{type: laser}]", cwd=tmp_path), 2,
                   "sources[0].type must be one of dijet, file, got 'laser'")  # fmt: skip
    blob = {"dimension": 2, "coordinates": "cartesian", "threads": 1,
            "initial_conditions": {"type": "blob", "spacing": 0.2, "extent": 2.0},
            "time": {"tau_end": 0.04, "dt": 0.01}, "output": {"file": "b.h5"},
            "eos": {"type": "lattice", "table": "bad.h5"}}  # fmt: skip
    write_yaml(tmp_path / "b.yaml", blob)
    (tmp_path / "bad.h5").write_text("not a table", encoding="utf-8")
    one_line_error(relsph("run", "b.yaml", cwd=tmp_path), 2, "relsph: config: eos.table: cannot use bad.h5 as the lattice EoS table")
    line = one_line_error(relsph("run", "b.yaml", "--set", "eos.table=none.h5", cwd=tmp_path), 2, "eos.table", "does not exist")
    assert "relsph: relsph:" not in line and line.count("relsph:") == 1


def test_corrupt_npz_messages(tmp_path: Path) -> None:
    import numpy as np

    write_yaml(tmp_path / "c.yaml", tiny())
    (tmp_path / "bad.npz").write_text("garbage", encoding="utf-8")
    line = one_line_error(relsph("run", "c.yaml", "--set", "initial_conditions={type: file, path: bad.npz}", cwd=tmp_path), 2,
                          "bad.npz: cannot read as .npz: not a zip archive")  # fmt: skip
    assert "pickle" not in line
    np.savez(tmp_path / "obj.npz", x=np.array([{"a": 1}], dtype=object), y=np.zeros(3), energy_density=np.ones((3, 3)))
    line = one_line_error(relsph("run", "c.yaml", "--set", "initial_conditions={type: file, path: obj.npz}", cwd=tmp_path), 2,
                          "holds pickled (object) data; relsph reads numeric arrays only")  # fmt: skip
    assert "allow_pickle" not in line
