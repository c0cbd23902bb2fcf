"""The engine's C++ unit tests (cpp/tests/*.cpp, one CMake project, cpp/tests/CMakeLists.txt):
configured in pytest's temporary folder, so that Eigen and OpenMP are found by CMake as the
engine's own build finds them (no include path of one machine), built once with and once
without OpenMP, and run by ctest, each with a scratch folder of its own in the build folder."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
UNITS = ROOT / "cpp" / "tests"


def _run(args: list[str], cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=900, encoding="utf-8")
    assert proc.returncode == 0, f"{' '.join(args)}:\n{proc.stdout[-4000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def cpp_build(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, str, Path]:
    cmake, ctest = shutil.which("cmake"), shutil.which("ctest")
    if cmake is None or ctest is None:
        pytest.skip("no cmake/ctest on PATH (the Makefile installs Debian's cmake)")
    build = tmp_path_factory.mktemp("cpp-units")
    # -O1: these programs check values, not speed; it halves their build time.
    _run([cmake, "-S", str(UNITS), "-B", str(build), "-DCMAKE_BUILD_TYPE=", "-DCMAKE_CXX_FLAGS=-O1"])
    return cmake, ctest, build


def unit_tests() -> list[str]:
    return sorted(p.stem for p in UNITS.glob("*.cpp"))


def test_every_unit_test_is_built() -> None:
    """A new cpp/tests/NAME.cpp runs only if the CMake project lists it."""
    listed = re.findall(r"^relsph_unit_test\((\w+)", (UNITS / "CMakeLists.txt").read_text(encoding="utf-8"), re.M)
    assert unit_tests() and sorted(listed) == unit_tests()


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["openmp", "serial"])
@pytest.mark.parametrize("name", unit_tests())
def test_cpp_unit(cpp_build: tuple[str, str, Path], name: str, variant: str) -> None:
    """test_sources: weights sum to 1 (1e-14), totals = loss (1e-12), loss rate, deposition
    directions, slab factor, switches, deposit windows, validation messages, medium_entropy (local reads
    a bump at the jet, undisturbed the medium ahead to 1e-3), the cap that spends a jet at exactly 0.
    test_pair_loop: the chunked pair sums equal a brute-force pair sum (1e-13) and are the same bits
    for 1, 2, 3, 4 and 7 threads, in a spatial and a random particle order.
    test_pair_terms: each pair function of include/relsph/pair_terms summed over every pair of a
    random set in 1, 2, 3 D equals the direct sum of its formula (1e-12); momentum and charge
    conserved to round-off (1e-14); pressure and stress work the adjoints of d sigma*/dtau and grad v,
    the current divergence that of grad(mu/T) (1e-12); d sigma*/dtau a finite difference (1e-7);
    the corrected gradient exact for a linear field (1e-12); W' = d sigma*/ds (1e-7), the smoothing
    residual and first moment = their direct sums (1e-12), the shock pair viscosity = its formula
    (1e-12), symmetric bit for bit, zero for receding pairs, its heating >= 0."""
    cmake, ctest, build = cpp_build
    target = f"{name}_{variant}"
    _run([cmake, "--build", str(build), "--target", target])
    proc = _run([ctest, "-R", f"^{target}$", "--verbose"], cwd=build)
    assert "100% tests passed" in proc.stdout and "out of 1\n" in proc.stdout, proc.stdout  # wording differs by version
    assert "OK: 0 failure(s)" in proc.stdout, proc.stdout  # the program's own summary
    assert (build / "scratch" / target).is_dir()
