"""The command line, as a user runs it: ``python -m relsph run ...`` in a subprocess."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from relsph.output import read_output
from hydro_run import HANG_GUARD_S, cli_env

INPUT = Path(__file__).resolve().parents[2] / "input"


def relsph(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "relsph", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
        encoding="utf-8",
    )


def write_yaml(path: Path, data: Any) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def tiny_bjorken() -> dict[str, Any]:
    return {
        "dimension": 1,
        "coordinates": "milne",
        "threads": 1,
        "initial_conditions": {"type": "bjorken", "eta_max": 1.0, "spacing_eta": 0.1},
        "time": {"tau_end": 0.62, "dt": 0.01},
        "output": {"file": "tiny.h5"},
    }


def assert_one_line_error(proc: subprocess.CompletedProcess[str], code: int, *fragments: str) -> str:
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("relsph:")
    for fragment in fragments:
        assert fragment in lines[0]
    assert proc.stdout == ""
    return lines[0]


@pytest.mark.parametrize(
    ("change", "fragments"),
    [
        ({"time": {"tau_end": 0.62, "dt": 0.01, "dtt": 1}}, ["relsph: config: unknown key time.dtt"]),
        ({"sph": {"h_eta": "wide"}}, ["relsph: config: sph.h_eta must be a number, got 'wide'"]),
        ({"sph": {"h_eta": -0.1}}, ["relsph: config: sph.h_eta must be > 0, got -0.1"]),
        (
            {"initial_conditions": {"type": "file", "path": "missing.h5"}},
            ["relsph: config: initial_conditions.path: file not found:", "missing.h5"],
        ),
    ],
)
def test_config_errors(tmp_path: Path, change: dict[str, Any], fragments: list[str]) -> None:
    cfg = tiny_bjorken()
    cfg.update(change)
    path = write_yaml(tmp_path / "c.yaml", cfg)
    assert_one_line_error(relsph("run", str(path), cwd=tmp_path), 2, *fragments)
    assert not (tmp_path / "tiny.h5").exists()


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("time.dtt=1", "relsph: config: unknown key time.dtt"),
        ("sph.h_eta=abc", "relsph: config: sph.h_eta must be a number, got 'abc'"),
        ("sph.h_eta=-0.1", "relsph: config: sph.h_eta must be > 0, got -0.1"),
        ("time.integrator=rk5", "relsph: config: time.integrator must be one of rk2, rk3, rk4, got 'rk5'"),
    ],
)
def test_bad_set_overrides(tmp_path: Path, override: str, message: str) -> None:
    path = write_yaml(tmp_path / "c.yaml", tiny_bjorken())
    line = assert_one_line_error(relsph("run", str(path), "--set", override, cwd=tmp_path), 2)
    assert line == message


def test_missing_config_file(tmp_path: Path) -> None:
    line = assert_one_line_error(relsph("run", "nope.yaml", cwd=tmp_path), 2)
    assert line == "relsph: config: file not found: nope.yaml"


def test_output_directory_missing(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", tiny_bjorken())
    proc = relsph("run", str(path), "--output", "no/such/dir/out.h5", cwd=tmp_path)
    line = assert_one_line_error(proc, 2)
    assert line == "relsph: output: directory does not exist: no/such/dir"


def test_usage_error_exit_code(tmp_path: Path) -> None:
    proc = relsph("run", cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "CONFIG.yaml" in proc.stderr


def test_successful_tiny_run(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", tiny_bjorken())
    proc = relsph("run", str(path), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # no progress bar when stderr is not a tty
    out = read_output(tmp_path / "tiny.h5")
    assert out["run"]["status"] == "ok"
    text = proc.stdout
    assert text.startswith("relsph: run ok\n")
    assert re.search(rf"particles\s+{out['run']['particles']}\n", text)
    assert out["run"]["particles"] == 21  # eta in [-1, 1] every 0.1
    assert re.search(r"steps\s+2\n", text)
    assert re.search(r"final tau\s+0\.6200 fm/c", text)
    assert re.search(r"threads\s+1\n", text)
    assert "µs/particle-step" in text
    assert re.search(r"energy \+ longitudinal work\s+[+-]\d\.\d{3}e[+-]\d\d \(relative\)", text)
    assert re.search(r"momentum eta\s+/ energy\s+[+-]\d\.\d{3}e[+-]\d\d", text)
    assert re.search(r"entropy\s+[+-]\d\.\d{3}e[+-]\d\d \(relative\)", text)
    assert "tiny.h5 (2 snapshots)" in text


def test_a_terminal_that_cannot_show_utf8_gets_escapes(tmp_path: Path) -> None:
    """A terminal in an ASCII (or Latin-1, C) locale: the summary's symbols (µs) come out as
    escapes, and the finished run exits 0 instead of ending in a UnicodeEncodeError."""
    path = write_yaml(tmp_path / "c.yaml", tiny_bjorken())
    proc = subprocess.run([sys.executable, "-m", "relsph", "run", str(path)], cwd=tmp_path, capture_output=True,
                          timeout=HANG_GUARD_S, env=cli_env(PYTHONIOENCODING="ascii"))
    assert proc.returncode == 0 and b"Traceback" not in proc.stderr, proc.stderr
    assert proc.stdout.startswith(b"relsph: run ok\n") and b"\\xb5s/particle-step" in proc.stdout


def test_output_option_set_and_quiet(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", tiny_bjorken())
    proc = relsph(
        "run", str(path), "--quiet", "--output", "other.h5", "--set", "output.times=[0.61]", cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""
    assert not (tmp_path / "tiny.h5").exists()
    out = read_output(tmp_path / "other.h5")
    assert [s["tau"] for s in out["snapshots"]] == [0.6, 0.61, 0.62]


def test_progress_on_forced(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", tiny_bjorken())
    # bytes: text mode would turn the bar's carriage returns into newlines
    proc = subprocess.run(
        [sys.executable, "-m", "relsph", "run", str(path), "--set", "output.progress=on"],
        cwd=tmp_path,
        capture_output=True,
        timeout=HANG_GUARD_S,
    )
    assert proc.returncode == 0
    err = proc.stderr.decode()
    assert err.startswith("\r[") and "\r[" + "#" * 30 + "] tau=0.620/0.620 fm/c  step 2" in err
    assert err.endswith("\n") and err.count("\n") == 1


def test_check_prints_resolved_config(tmp_path: Path) -> None:
    proc = relsph("check", str(INPUT / "gubser_ideal.yaml"), "--set", "time.tau_end=3", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = yaml.safe_load(proc.stdout)
    assert data["sph"]["h"] == 0.1 and data["time"]["tau_end"] == 3
    assert data["output"]["times"] == [1.5, 2.0, 3]


def test_version(tmp_path: Path) -> None:
    import relsph as pkg

    proc = relsph("--version", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout.strip() == f"relsph {pkg.__version__}"


def test_engine_failure_exit_code_1(tmp_path: Path) -> None:
    """An engine error mid-run: exit 1, the engine's one-line message, the partial file kept."""
    path = write_yaml(tmp_path / "c.yaml", tiny_bjorken())
    script = f"""
import sys
from relsph import _core, cli
Real = _core.Simulation
class Failing:
    def __init__(self, s): self._s = Real(s)
    def __getattr__(self, name): return getattr(self._s, name)
    def advance(self, tau, n):
        if self._s.steps >= 1:
            raise _core.EngineError("relsph: engine: non-finite position of particle 3 at tau = 0.61 fm/c")
        return self._s.advance(tau, 1)
_core.Simulation = Failing
sys.exit(cli.main(["run", {str(path)!r}]))
"""
    proc = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=HANG_GUARD_S, encoding="utf-8"
    )
    line = assert_one_line_error(proc, 1)
    engine = "relsph: engine: non-finite position of particle 3 at tau = 0.61 fm/c"
    assert line == (
        f"{engine}; the last good state (tau = 0.6 fm/c, step 0) and a failure report (group failure) "
        "are in tiny.h5"
    )
    out = read_output(tmp_path / "tiny.h5")
    assert out["run"]["status"] == f"failed: {engine}"
    assert len(out["snapshots"]) == len(out["conservation"]["tau"]) == 1
    assert out["failure"]["particle"] == 3 and out["failure"]["cause"] == "non_finite"


def test_malformed_initial_condition_file(tmp_path: Path) -> None:
    import numpy as np

    np.savez(tmp_path / "grid.npz", x=np.linspace(-1, 1, 5), energy_density=np.ones(5))  # no 'eta'
    cfg = tiny_bjorken()
    cfg["initial_conditions"] = {"type": "file", "path": "grid.npz"}
    path = write_yaml(tmp_path / "c.yaml", cfg)
    line = assert_one_line_error(relsph("run", str(path), cwd=tmp_path), 2, "grid.npz")
    assert line.startswith("relsph: initial_conditions")
