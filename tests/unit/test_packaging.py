"""Packaging: one version source, hbar c in Python, the freeze-out package without the engine."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import relsph
from relsph.units import HBARC
from hydro_run import HANG_GUARD_S

ROOT = Path(__file__).resolve().parents[2]


def test_hbarc_is_the_engines() -> None:
    core = pytest.importorskip("relsph._core")
    assert HBARC == core.HBARC == 0.1973269804


def test_freezeout_imports_and_works_without_the_engine(tmp_path: Path) -> None:
    """``relsph._core`` blocked: relsph.freezeout imports, computes a Cooper-Frye yield (static
    box, V = 1000 fm^3, pi+ at T = 0.15 GeV: 40.8055) and writes a CCAKE file."""
    code = textwrap.dedent(f"""
        import sys
        class Block:
            def find_spec(self, name, path=None, target=None):
                if name == "relsph._core":
                    raise ImportError("engine blocked for this test")
                return None
        sys.meta_path.insert(0, Block())
        import numpy as np
        import relsph.freezeout as fo
        box = fo.Surface(coordinates="cartesian", dimension=3, criterion="temperature",
                         value=0.15, position=[[1.0, 0, 0, 0]], dsigma=[[1000.0, 0, 0, 0]],
                         u=[[1.0, 0, 0, 0]], temperature=[0.15],
                         chemical_potential=np.zeros((1, 3)), energy_density=[0.3],
                         pressure=[0.1], shear_stress=np.zeros((1, 10)), bulk_pressure=[0.0])
        print(round(fo.cooper_frye_yield(box, 0.13957, 1, -1), 4))
        fo.write_iss(box, {str(tmp_path / "iss")!r})
        assert "relsph._core" not in sys.modules
        print("engine-free")
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=HANG_GUARD_S, cwd=tmp_path, encoding="utf-8")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["40.8055", "engine-free"]


def test_version_has_one_source() -> None:
    """The version is written only in pyproject.toml: relsph.__version__ is the installed
    metadata's, else the engine's (compiled from the same pyproject by scikit-build-core)."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    line = next(ln for ln in text.splitlines() if ln.startswith("version = "))
    version = line.split("=", 1)[1].strip().strip('"')
    assert relsph.__version__ == version
    for path in list((ROOT / "python" / "relsph").rglob("*.py")):
        assert f'"{version}"' not in path.read_text(encoding="utf-8"), path


def test_lattice_cache_location(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from relsph.eos.lattice_table import default_table_path

    monkeypatch.setenv("RELSPH_EOS_TABLE", str(tmp_path / "t.h5"))
    assert default_table_path() == tmp_path / "t.h5"
    monkeypatch.delenv("RELSPH_EOS_TABLE")
    monkeypatch.setenv("RELSPH_CACHE_DIR", str(tmp_path / "c"))
    assert default_table_path().parent == tmp_path / "c"
    monkeypatch.delenv("RELSPH_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    from platformdirs import user_cache_dir

    assert default_table_path().parent == Path(user_cache_dir("relsph", appauthor=False))
    if sys.platform.startswith("linux"):
        assert default_table_path().parent == tmp_path / "xdg" / "relsph"


def test_pyproject_metadata() -> None:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")
    for needle in ("License :: OSI Approved :: MIT License",
                   '"platformdirs>=3"', "[tool.cibuildwheel]", "test-command"):
        assert needle in text, needle
