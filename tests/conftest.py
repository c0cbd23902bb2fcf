"""Shared fixtures (helpers live in hydro_run.py, references in analytic/)."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterator

import pytest
from hypothesis import HealthCheck, settings

# Property tests draw the same examples on every machine and every run (derandomize), keep no
# example database in the working tree, and are not failed for speed: a slower machine must see
# exactly the suite this one passes.
settings.register_profile("relsph", derandomize=True, database=None, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("relsph")

# The layers: unit (seconds, no evolution beyond a few steps), physics (runs against analytic
# solutions and stress states), io (files, CLI, exports, ensembles), examples (the shipped
# inputs), cpp (the C++ unit tests through CMake/CTest). `make check` runs unit and io without
# the slow marks; `make test` runs everything. Scenes that several layers use live in
# tests/scenes.py and tests/hydro_run.py (this folder); a test module imports helpers only from
# modules of its own layer (tests/unit/test_repository_paths.py), whose folder is on the path.
LAYERS = ("unit", "physics", "io", "examples", "cpp")
for _layer in LAYERS:
    sys.path.insert(0, str(Path(__file__).resolve().parent / _layer))

from hydro_run import HydroRun, run_config  # noqa: E402


# What the tools themselves leave in a checkout (the virtual environment, the build folder,
# pytest's and Python's caches): everything else a suite adds or changes in the repository is a
# test writing where it must not.
TOOL_PATHS = (".venv/", "build/", ".pytest_cache/", ".hypothesis/")


def repository_changes(root: Path) -> set[str] | None:
    """The untracked and ignored paths of the checkout at ``root`` (``git status``) without the
    tools' own folders; None where ``root`` is no git checkout or git is missing. (Changes to
    tracked files are left out: an edit made while the suite runs is not a test's doing.)"""
    if not (root / ".git").exists():
        return None
    try:
        proc = subprocess.run(["git", "status", "--porcelain", "--ignored"], cwd=root, capture_output=True,
                              text=True, encoding="utf-8", timeout=120)
    except (OSError, subprocess.SubprocessError):
        return None
    if proc.returncode != 0:
        return None
    entries = {line for line in proc.stdout.splitlines() if len(line) > 3 and line[:2] in ("??", "!!")}
    return {e for e in entries if not e[3:].startswith(TOOL_PATHS) and "__pycache__/" not in e}


@pytest.fixture(scope="session", autouse=True)
def repository_left_as_found() -> Iterator[None]:
    """No test writes into the checkout: a file a test leaves there (an output written to the
    current folder or next to an input) would make the next run, or a clean clone, differ."""
    root = Path(__file__).resolve().parents[1]
    before = repository_changes(root)
    yield
    after = repository_changes(root)
    if before is not None and after is not None and after - before:
        pytest.fail("the suite wrote into the repository: " + ", ".join(sorted(after - before)), pytrace=False)


@pytest.fixture(scope="session", autouse=True)
def isolated_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Every cache the code writes (the lattice EoS table) goes to this session's temporary
    folder, also for the CLI subprocesses (they inherit the environment): no test reads or writes
    a file outside the repository and pytest's tmp_path."""
    cache = tmp_path_factory.mktemp("relsph-cache")
    scratch = tmp_path_factory.mktemp("scratch")
    mp = pytest.MonkeyPatch()
    mp.delenv("RELSPH_EOS_TABLE", raising=False)
    # a batch job's memory limit of the machine that runs the suite must not change what it checks
    mp.delenv("RELSPH_MEMORY_LIMIT", raising=False)
    mp.setenv("RELSPH_CACHE_DIR", str(cache))
    # Everything else that libraries write by default outside the repository: temporary files
    # (also dask's worker scratch space), matplotlib's font cache, XDG caches and configs.
    for var, sub in (("TMPDIR", "tmp"), ("MPLCONFIGDIR", "matplotlib"), ("XDG_CACHE_HOME", "xdg-cache"),
                     ("XDG_CONFIG_HOME", "xdg-config"), ("DASK_TEMPORARY_DIRECTORY", "dask")):
        (scratch / sub).mkdir()
        mp.setenv(var, str(scratch / sub))
    mp.setattr(tempfile, "tempdir", str(scratch / "tmp"))
    yield cache
    mp.undo()


@pytest.fixture
def run_hydro(tmp_path: Path) -> Callable[..., HydroRun]:
    """``run_hydro(config_dict, name="run")``: run the config into a temporary file."""

    def run(config: dict[str, Any], name: str = "run") -> HydroRun:
        return run_config(config, tmp_path / f"{name}.h5")

    return run


@pytest.fixture(scope="module")
def families() -> dict[str, Any]:
    """Every EoS family of the library, with non-default parameters where they matter, and the
    ladder (tests/unit/test_eos_*.py)."""
    from relsph import _core
    from relsph.eos import make_eos

    lattice = make_eos("lattice")
    ladder = _core.EoSLadder(lattice)
    return {
        "conformal": make_eos("conformal"),
        "conformal_nontrivial": make_eos("conformal", c=2.5, T0=0.3, mu0=(0.9, 0.6, 1.4)),
        "conformal_diagonal": make_eos("conformal_diagonal", c=3.0, T0=0.2, mu0=(0.5, 0.7, 0.4)),
        "tanh_conformal": make_eos("tanh_conformal"),
        "tanh_matched": ladder.tanh_conformal,
        "lattice": lattice,
        "ladder": ladder,
    }
