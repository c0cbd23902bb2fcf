"""Logging (``relsph run --log-level/--log-file``), no printing in library code, and the
progress bar's ETA from the measured step rate."""

from __future__ import annotations

import ast
import io
from pathlib import Path

import pytest

from relsph.run import RATE_WINDOW, ProgressBar
from test_cli import assert_one_line_error, relsph, tiny_bjorken, write_yaml

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "relsph"


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_eta_uses_recent_step_rate_and_current_dt() -> None:
    clock = Clock()
    bar = ProgressBar(1.0, 2.0, stream=io.StringIO(), clock=clock)
    # 100 steps of dt = 0.004 in 10 s (10 steps/s), then the adaptive step grows to 0.02
    assert bar.eta(1.0, 0, 0.004, clock.now) is None  # no rate yet
    clock.now = 10.0
    assert bar.eta(1.4, 100, 0.004, clock.now) == pytest.approx(0.6 / (10 * 0.004))  # 15 s
    clock.now = 11.0
    # still 10 steps/s over the window, now dt = 0.02: 0.58 fm/c left at 0.2 fm/c per second
    assert bar.eta(1.42, 110, 0.02, clock.now) == pytest.approx(0.58 / (10 * 0.02))  # 2.9 s, not 15.7 s
    # the rate is measured over the last RATE_WINDOW seconds: 40 s later, 5 steps/s
    clock.now = 11.0 + 2 * RATE_WINDOW
    steps = 110 + int(5 * 2 * RATE_WINDOW)
    clock.now += 1.0
    bar.eta(1.9, steps, 0.001, clock.now - 1.0)
    assert bar.eta(1.9, steps + 5, 0.001, clock.now) == pytest.approx(0.1 / (5 * 0.001), rel=0.02)


def test_progress_line_shows_rate_eta() -> None:
    clock = Clock()
    stream = io.StringIO()
    bar = ProgressBar(1.0, 2.0, stream=stream, width=10, clock=clock)
    bar.update(1.0, 0, 0.01)
    clock.now = 2.0
    bar.update(1.2, 20, 0.01)  # 10 steps/s x 0.01 fm/c: 0.8 fm/c take 8 s
    assert stream.getvalue().rstrip().endswith("2.0 s  ETA 8 s")


def test_log_file_and_levels(tmp_path: Path) -> None:
    data = tiny_bjorken()
    data["freezeout"] = {"temperature": 1.0}  # above T0 = 0.5 GeV: a warning
    path = write_yaml(tmp_path / "c.yaml", data)
    log = tmp_path / "run.log"
    proc = relsph("run", str(path), "--quiet", "--log-file", str(log), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    warning = [line for line in proc.stderr.splitlines() if line.startswith("relsph: warning: freezeout.temperature")]
    assert len(warning) == 1 and proc.stderr.count("\n") == 1  # console: warnings only (default)
    text = log.read_text(encoding="utf-8").splitlines()
    assert any(" INFO relsph.run: run: 21 particles, dimension 1 milne" in line for line in text)
    assert sum(" INFO relsph.run: snapshot " in line for line in text) == 2  # tau0 and tau_end
    assert any(" INFO relsph.run: run ok: 2 steps, final tau = 0.62 fm/c" in line for line in text)
    assert any(" WARNING relsph.run: relsph: warning: freezeout.temperature" in line for line in text)
    assert not any(" DEBUG " in line for line in text)

    proc = relsph("run", str(path), "--quiet", "--log-level", "error", "--log-file", str(log), cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == ""
    assert log.read_text(encoding="utf-8") == ""  # replaced, and nothing at error level

    proc = relsph("run", str(path), "--quiet", "--log-level", "debug", cwd=tmp_path)
    assert proc.returncode == 0
    assert "tau = 0.62 fm/c, step 2, dt = 1.000e-02 fm/c" in proc.stderr
    assert "run: 21 particles" in proc.stderr


def test_bad_log_options(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", tiny_bjorken())
    proc = relsph("run", str(path), "--log-file", str(tmp_path / "no" / "dir" / "x.log"), cwd=tmp_path)
    assert_one_line_error(proc, 2, "relsph: --log-file: cannot write", "x.log")
    proc = relsph("run", str(path), "--log-level", "loud", cwd=tmp_path)
    assert proc.returncode == 2 and "invalid choice: 'loud'" in proc.stderr


def _prints(tree: ast.AST) -> list[int]:
    """Lines of print() calls outside functions named main."""
    found: list[int] = []

    def visit(node: ast.AST, in_main: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inside = in_main or (isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) and child.name == "main")
            if isinstance(child, ast.Call) and isinstance(child.func, ast.Name) and child.func.id == "print" and not inside:
                found.append(child.lineno)
            visit(child, inside)

    visit(tree, False)
    return found


def test_library_code_does_not_print() -> None:
    offenders = {}
    for path in PACKAGE.rglob("*.py"):
        if path.name in ("cli.py", "__main__.py"):
            continue
        lines = _prints(ast.parse(path.read_text(encoding="utf-8")))
        if lines:
            offenders[str(path.relative_to(PACKAGE))] = lines
    assert offenders == {}
