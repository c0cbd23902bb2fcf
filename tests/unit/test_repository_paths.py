"""The suite runs on any clean clone: no test, C++ test or engine source names a file of one
machine (a scratch folder, a home directory, this checkout's absolute path)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hydro_run import HANG_GUARD_S

ROOT = Path(__file__).resolve().parents[2]
# A string literal that starts with a machine-specific absolute folder.
MACHINE_PATH = re.compile(r"""["'](/(?:tmp|work|root|home|scratch|mnt|Users)/[^"']*)["']""")
SCANNED = ("tests", "cpp", "python", "input", "benchmarks", "docs", ".ci")


def machine_paths(text: str) -> list[str]:
    return MACHINE_PATH.findall(text)


def test_pattern_finds_machine_paths() -> None:
    assert machine_paths('path = "/tmp/helperB/x.txt"; q = \'/home/a\'') == ["/tmp/helperB/x.txt", "/home/a"]
    assert machine_paths('"/nonexistent/x.txt" "relative/tmp/x" "/usr/include"') == []


def test_no_machine_paths_in_sources() -> None:
    found = []
    for top in SCANNED:
        for p in sorted((ROOT / top).rglob("*")):
            if p.suffix not in {".py", ".cpp", ".hpp", ".yaml", ".txt", ".sh"} or p.name == Path(__file__).name:
                continue
            for n, line in enumerate(p.read_text(errors="replace", encoding="utf-8").splitlines(), 1):
                found += [f"{p.relative_to(ROOT)}:{n}: {m}" for m in machine_paths(line)]
    assert not found, "machine-specific paths:\n" + "\n".join(found)


@pytest.mark.slow
def test_cli_needs_no_home_and_writes_only_where_told(tmp_path: Path) -> None:
    """A lattice-EoS run, a check and a plot with a home directory that does not exist: every file
    relsph writes lands in the run folder or the given cache and temporary folders."""
    import os
    import subprocess
    import sys

    import yaml

    work, tmp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir(), tmp.mkdir()
    config = {
        "dimension": 1, "coordinates": "milne", "threads": 1,
        "initial_conditions": {"type": "bjorken", "eta_max": 1.0, "spacing_eta": 0.1},
        "eos": {"type": "lattice"},
        "time": {"tau_end": 0.62, "dt": 0.01},
        "output": {"file": "tiny.h5"},
    }
    (work / "c.yaml").write_text(yaml.safe_dump(config), encoding="utf-8")
    env = {k: v for k, v in os.environ.items()
           if k not in {"RELSPH_CACHE_DIR", "XDG_CACHE_HOME", "XDG_CONFIG_HOME", "MPLCONFIGDIR"}}
    # matplotlib's own font cache is matplotlib's business: pointed at the temporary folder.
    env.update(HOME=str(tmp_path / "no-home"), TMPDIR=str(tmp), RELSPH_CACHE_DIR=str(tmp / "cache"),
               MPLCONFIGDIR=str(tmp / "matplotlib"))
    for args in (["check", "c.yaml"], ["run", "c.yaml", "--quiet"], ["plot", "tiny.h5", "--out", "p.png"]):
        proc = subprocess.run([sys.executable, "-m", "relsph", *args], cwd=work, env=env,
                              capture_output=True, text=True, timeout=HANG_GUARD_S, encoding="utf-8")
        assert proc.returncode == 0, (args, proc.stderr)
    assert not (tmp_path / "no-home").exists()
    assert {p.name for p in work.iterdir()} == {"c.yaml", "tiny.h5", "p.png"}


# An environment copied when a test module is imported misses what conftest.py sets later (the
# session's cache and temporary folders); a literal env={...} drops them too. Either sends a CLI
# subprocess's cache to the home directory of whoever runs the suite.
ENV_AT_IMPORT = re.compile(r"^\w+\s*(?::[^=]+)?=\s*(?:dict\()?\{?\s*\*\*os\.environ|^\w+\s*=\s*os\.environ\.copy\(\)")
LITERAL_ENV = re.compile(r"\benv\s*=\s*\{")


def test_pattern_finds_environments_copied_too_early() -> None:
    assert ENV_AT_IMPORT.search('ENV = {**os.environ, "OMP_NUM_THREADS": "1"}')
    assert ENV_AT_IMPORT.search("ENV = os.environ.copy()")
    assert not ENV_AT_IMPORT.search('    env = {**os.environ, "A": "1"}')  # inside a function: at call time
    assert LITERAL_ENV.search('subprocess.run(args, env={"PATH": "/usr/bin"})')
    assert not LITERAL_ENV.search("subprocess.run(args, env=cli_env())")


def test_subprocess_environments_are_read_at_call_time() -> None:
    found = []
    for p in sorted((ROOT / "tests").rglob("*.py")):
        if p.name == Path(__file__).name:
            continue
        for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            if ENV_AT_IMPORT.search(line) or LITERAL_ENV.search(line):
                found.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, "use hydro_run.cli_env() for a subprocess's environment:\n" + "\n".join(found)


def test_cli_environment_carries_the_session_folders() -> None:
    import os

    from hydro_run import cli_env

    env = cli_env(EXTRA="1")
    for var in ("RELSPH_CACHE_DIR", "TMPDIR", "MPLCONFIGDIR", "XDG_CACHE_HOME"):
        assert env[var] == os.environ[var] and Path(env[var]).is_dir()
    assert env["OMP_NUM_THREADS"] == "1" and env["EXTRA"] == "1"


def test_every_test_module_is_in_a_layer() -> None:
    """tests/LAYER/test_*.py only (conftest.LAYERS): `make check` selects layers by folder, so a
    module at tests/ itself, or in a folder of its own, would be run by neither or only by one."""
    from conftest import LAYERS

    modules = sorted((ROOT / "tests").rglob("test_*.py"))
    outside = [str(p.relative_to(ROOT)) for p in modules if p.parent.parent != ROOT / "tests" or p.parent.name not in LAYERS]
    assert modules and not outside, outside
    assert {p.parent.name for p in modules} == set(LAYERS)


def test_layers_share_scenes_only_through_the_common_modules() -> None:
    """A test module imports helpers from test modules of its own layer only; scenes that several
    layers use live in tests/scenes.py (or tests/hydro_run.py), so that a layer can be run, moved
    or trimmed without breaking another."""
    from conftest import LAYERS

    layer_of = {p.stem: p.parent.name for layer in LAYERS for p in (ROOT / "tests" / layer).glob("test_*.py")}
    crossing = []
    for p in sorted((ROOT / "tests").rglob("test_*.py")):
        for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            m = re.match(r"\s*(?:from (test_\w+) import|import (test_\w+))", line)
            name = m and (m.group(1) or m.group(2))
            if name and layer_of.get(name) != p.parent.name:
                crossing.append(f"{p.relative_to(ROOT)}:{n}: {name} ({layer_of.get(name, 'no such module')})")
    assert not crossing, "\n".join(crossing)


TEST_FILE_REFERENCE = re.compile(r"\btests/(?:[a-z]+/)*test_\w+\.py")


def test_referenced_test_files_exist() -> None:
    """Docs, comments and docstrings that name a test file name one that exists (tests move
    between layers; a stale path sends the reader nowhere)."""
    missing = []
    for top in ("docs", "python", "cpp", "tests", "benchmarks", "input"):
        for p in sorted((ROOT / top).rglob("*")):
            if p.suffix not in {".md", ".py", ".hpp", ".cpp", ".yaml", ".txt", ".pyi"} or "results" in p.parts:
                continue
            for n, line in enumerate(p.read_text(errors="replace", encoding="utf-8").splitlines(), 1):
                missing += [f"{p.relative_to(ROOT)}:{n}: {m}" for m in TEST_FILE_REFERENCE.findall(line)
                            if not (ROOT / m).is_file()]
    assert not missing, "\n".join(missing)


def test_repository_guard_sees_what_a_test_writes(tmp_path: Path) -> None:
    """conftest's session guard: a file added to a checkout, ignored or not, is seen; the tools'
    folders (virtual environment, build, caches) and edits of tracked files are not."""
    import shutil
    import subprocess

    from conftest import repository_changes

    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    repo = tmp_path / "checkout"
    repo.mkdir()
    assert repository_changes(repo) is None  # not a checkout
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-c", "init.defaultBranch=main"]
    subprocess.run([*git, "init", "-q"], cwd=repo, check=True, timeout=60)
    (repo / ".gitignore").write_text("*.h5\nbuild/\n", encoding="utf-8")
    (repo / "doc.md").write_text("a\n", encoding="utf-8")
    subprocess.run([*git, "add", "."], cwd=repo, check=True, timeout=60)
    subprocess.run([*git, "commit", "-q", "-m", "x"], cwd=repo, check=True, timeout=60)
    assert repository_changes(repo) == set()
    (repo / "build").mkdir()
    (repo / "build" / "x.o").write_text("", encoding="utf-8")
    (repo / ".pytest_cache").mkdir()
    (repo / ".pytest_cache" / "v").write_text("", encoding="utf-8")
    assert repository_changes(repo) == set()
    (repo / "doc.md").write_text("b\n", encoding="utf-8")
    assert repository_changes(repo) == set()
    (repo / "out.h5").write_text("", encoding="utf-8")  # ignored, yet written by a test
    (repo / "notes.txt").write_text("", encoding="utf-8")
    assert repository_changes(repo) == {"!! out.h5", "?? notes.txt"}
