"""The binary wheel (.ci/build_wheel.sh, docs/architecture.md "Packaging"): built, made a
manylinux wheel by auditwheel, installed into a fresh virtual environment and tested there with
the source tree out of reach, once more with the system's libgomp and GSL hidden. Needs auditwheel
and patchelf (the [test] extra) and PyPI (the wheel's build and runtime dependencies)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from hydro_run import cli_env

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / ".ci" / "build_wheel.sh"
# what a manylinux system provides (the policy's libraries); everything else must be in the wheel
SYSTEM = re.compile(r"^(libc|libm|libstdc\+\+|libgcc_s|ld-linux.*|libpthread|libdl|librt)\.so")


def _tool(name: str) -> str | None:
    here = Path(sys.executable).parent / name
    return str(here) if here.exists() else shutil.which(name)


def _needed(library: Path) -> list[str]:
    """The DT_NEEDED entries of a shared library (readelf from binutils, as auditwheel reads)."""
    out = subprocess.run(["readelf", "-d", str(library)], capture_output=True, text=True,
                         check=True, encoding="utf-8").stdout
    return re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", out)


@pytest.mark.slow
def test_manylinux_wheel_installs_and_passes_tests_without_the_source_tree(tmp_path: Path) -> None:
    if _tool("auditwheel") is None or _tool("patchelf") is None:
        pytest.skip("auditwheel / patchelf not installed (pip install auditwheel patchelf)")
    if shutil.which("readelf") is None:
        pytest.skip("no readelf (binutils)")
    proc = subprocess.run(["bash", str(SCRIPT), str(tmp_path)], capture_output=True, text=True,
                          timeout=1800, env=cli_env(PYTHON=sys.executable), encoding="utf-8")
    assert proc.returncode == 0, f"{proc.stdout[-6000:]}\n{proc.stderr[-3000:]}"
    summary = dict(line.split("=", 1) for line in (tmp_path / "summary.txt").read_text(encoding="utf-8").splitlines())

    tag = summary["tag"]
    assert re.fullmatch(r"manylinux_2_\d+_(x86_64|aarch64)", tag), tag
    wheel = tmp_path / "wheelhouse" / summary["wheel"]
    assert wheel.name.endswith(f"-{tag}.whl") and wheel.stat().st_size == int(summary["size_bytes"])
    # the wheel is the engine and the Python package, not a build folder (a few MB)
    assert 0.5e6 < wheel.stat().st_size < 20e6

    # every library the engine needs beyond the policy's is in relsph.libs, and the engine is
    # patched to load those copies (its NEEDED names are the hashed ones)
    names = zipfile.ZipFile(wheel).namelist()
    core = next(n for n in names if re.fullmatch(r"relsph/_core\..*\.so", n))
    vendored = [n.split("/", 1)[1] for n in names if n.startswith("relsph.libs/") and n != "relsph.libs/"]
    assert ",".join(sorted(vendored)) == summary["vendored"]
    installed = tmp_path / "venv" / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "site-packages"
    needed = _needed(installed / core)
    assert needed, "the engine needs no library at all?"
    for lib in needed:
        assert SYSTEM.match(lib) or lib in vendored, (lib, vendored)
    # the OpenMP runtime is one of them (an OpenMP build, as the Makefile's is)
    assert any(n.startswith("libgomp") and n in vendored for n in needed), (needed, vendored)

    # the tests ran against the installed wheel, and again with the system libraries hidden
    assert summary["tests_rc"] == "0"
    passed = re.findall(r"(\d+) passed", proc.stdout)
    assert passed and int(passed[0]) >= 50, proc.stdout[-3000:]  # the default files: ~95
    assert summary["hidden_rc"] in ("0", "skipped (needs root and unshare --mount)")
    if summary["hidden_rc"] == "0":
        assert "libgomp" in summary["hidden"]
        assert "relsph.libs/libgomp" in proc.stdout  # the runtime the engine loaded
