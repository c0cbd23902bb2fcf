"""Warnings and summaries that help (docs/config.md, "Warnings" and the run summary): the viscous
summary's meaning / where / regulator lines checked against the output file, the thread count from
OMP_NUM_THREADS, and ``relsph check`` on a file-based initial state."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from relsph.config import config_from_dict
from relsph.output import read_output
from relsph.run import _cores, format_summary, run_simulation
from hydro_run import HANG_GUARD_S, cli_env
from test_reliability import tiny
from scenes import VISCOUS, trento_event, trento_run


def test_viscous_summary_says_what_the_counts_mean_and_where(tmp_path: Path) -> None:
    """TRENTo-like event (521 particles), eta/s = 0.2 from pi = 0, regulator cap 0.3, to tau = 0.8:
    the summary has one line on what acausal and Knudsen > 1 mean, one line with the count and
    temperature range of the Knudsen > 1 particles and of those at the cap in the last snapshot
    (recomputed here from the file), and the energy the regulator added (the conservation table's
    regulator_energy)."""
    cfg = trento_run(trento_event(tmp_path), 0.8, {**VISCOUS, "regulator": {"max_inverse_reynolds": 0.3}})
    result = run_simulation(config_from_dict(cfg), output=tmp_path / "reg.h5", progress=False)
    lines = format_summary(result).splitlines()
    meaning = [line for line in lines if line.strip().startswith("meaning:")]
    assert len(meaning) == 1
    assert "acausal = a necessary causality condition of the second-order equations fails" in meaning[0]
    assert "Knudsen > 1 = the gradients are too steep for viscous hydrodynamics" in meaning[0]
    out = read_output(tmp_path / "reg.h5")
    last = out["snapshots"][-1]
    T = last["temperature"]
    knudsen = last["knudsen_shear"] > 1.0
    capped = last["inverse_reynolds_shear"] >= 0.3 * (1 - 1e-6)
    acausal = last["causality"] == 2
    assert 100 < knudsen.sum() < 521 and 0 < capped.sum() < 521  # measured 417 and 292
    where = [line for line in lines if line.strip().startswith("where (last snapshot)")]
    assert where == [
        "    where (last snapshot)        acausal "
        + (f"{acausal.sum()} at T {T[acausal].min():.3g}-{T[acausal].max():.3g} GeV" if acausal.any() else "none")
        + f"; Knudsen > 1 {knudsen.sum()} at T {T[knudsen].min():.3g}-{T[knudsen].max():.3g} GeV"
        f"; at the regulator cap {capped.sum()} at T {T[capped].min():.3g}-{T[capped].max():.3g} GeV"
    ]
    added = out["conservation"]["regulator_energy"][-1] - out["conservation"]["regulator_energy"][0]
    assert added > 0 and result.regulated > 0
    assert f"    regulator                    added {added:+.4g} GeV by scaling pi, Pi back" in lines[-2]


def test_omp_num_threads_above_the_cores_warns(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cores = _cores()  # what the warning counts (also where sched_getaffinity is missing)
    data = tiny(str(tmp_path / "t.h5"))
    data["threads"] = None
    monkeypatch.setenv("OMP_NUM_THREADS", str(cores + 2))
    seen: list[str] = []
    result = run_simulation(config_from_dict(data), warn=seen.append)
    assert seen == [
        f"relsph: warning: OMP_NUM_THREADS = {cores + 2} (threads = null) is more than the {cores} CPU cores "
        f"this process may use: the threads share cores and the run is slower than with OMP_NUM_THREADS "
        f"unset or at most {cores}"
    ]
    assert result.threads == cores + 2
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    seen.clear()
    run_simulation(config_from_dict(data), warn=seen.append)
    assert seen == []


def test_check_counts_the_particles_of_a_file(tmp_path: Path) -> None:
    """A grid file (e = 0 outside a disc, energy_cutoff 1e-3): ``relsph check`` prints the
    particles the run would have (the cells above the cutoff) and N times the bytes per particle."""
    from relsph.resources import bytes_per_particle, format_bytes

    axis = np.linspace(-2.0, 2.0, 21)
    x, y = np.meshgrid(axis, axis, indexing="ij")
    e = np.where(x**2 + y**2 < 1.5**2, 2.0, 0.0)
    np.savez(tmp_path / "disc.npz", x=axis, y=axis, energy_density=e)
    data = {
        "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "file", "path": "disc.npz", "tau0": 0.6, "energy_cutoff": 1e-3},
        "time": {"tau_end": 1.0},
    }  # fmt: skip
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(data), encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "relsph", "check", "c.yaml"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=HANG_GUARD_S, env=cli_env(), encoding="utf-8")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    n = int(np.count_nonzero(e > 1e-3))
    assert n == 177  # cells inside the disc of radius 1.5 fm (pi 1.5^2 / 0.2^2 = 177)
    cfg = config_from_dict({**data, "initial_conditions": {**data["initial_conditions"], "path": str(tmp_path / "disc.npz")}})
    per = bytes_per_particle(cfg)
    assert f"# particles: {n} (read from the initial-conditions file)\n" in proc.stdout
    assert f"# memory estimate: {format_bytes(n * per)} ({per:.0f} bytes per particle" in proc.stdout
