"""Property-based stress test: random valid configurations at tiny resolution, run for a few steps
through the command-line code path (``relsph.cli.main`` in-process), must end with exit 0 and a
readable output, or exit 1/2 with exactly one error line -- never an exception escaping ``main``
(a traceback) or a crash.

Derandomized (the same examples on every machine, no example database); max_examples sized for
~30 s on one core."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydro_run import HANG_GUARD_S, cli_env
from relsph.cli import main

# RELSPH_HYPOTHESIS_EXAMPLES overrides it for a longer local search (not derandomized away: the
# examples are a fixed function of the count)
MAX_EXAMPLES = int(os.environ.get("RELSPH_HYPOTHESIS_EXAMPLES", "150"))

EOS_TYPES = ["conformal", "constant_cs2", "conformal_diagonal", "tanh_conformal", "lattice"]
CHARGED_EOS = {"conformal", "conformal_diagonal", "tanh_conformal", "lattice"}


def axes_of(dimension: int, coordinates: str) -> list[str]:
    """Grid axes of a `type: file` grid (docs/initial_conditions.md)."""
    if coordinates == "milne":
        return {1: ["eta"], 2: ["x", "y"], 3: ["x", "y", "eta"]}[dimension]
    return ["x", "y", "z"][:dimension]


def velocity_names(dimension: int, coordinates: str) -> list[str]:
    return ["u" + a for a in axes_of(dimension, coordinates)]


@st.composite
def grid_file(draw: Any, dimension: int, coordinates: str) -> dict[str, Any]:
    """A small noisy grid: a Gaussian of random height and width times white noise, with
    random velocities; the arrays (written to a file by the test)."""
    n = draw(st.integers(*{1: (9, 31), 2: (5, 11), 3: (4, 6)}[dimension]))
    step = draw(st.sampled_from([0.1, 0.2, 0.3]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    data: dict[str, Any] = {}
    grids = []
    for name in axes_of(dimension, coordinates):
        axis = step * (np.arange(n) - (n - 1) / 2)
        data[name] = axis
        grids.append(axis)
    mesh = np.meshgrid(*grids, indexing="ij")
    r2 = sum(m**2 for m in mesh)
    peak = draw(st.floats(0.05, 50.0))
    width = draw(st.floats(0.3, 2.0))
    noise = draw(st.floats(0.0, 1.0))
    field = draw(st.sampled_from(["energy_density", "entropy_density"]))
    value = peak * np.exp(-r2 / (2 * width**2)) * (1.0 + noise * (rng.random(r2.shape) - 0.5))
    data[field] = value
    u_amp = draw(st.sampled_from([0.0, 0.0, 0.1, 0.5]))
    if u_amp:
        for name in velocity_names(dimension, coordinates):
            data[name] = u_amp * (rng.random(r2.shape) - 0.5)
    return data


@st.composite
def configs(draw: Any) -> dict[str, Any]:
    """A random run configuration (and, under the key "_grid", the arrays of its grid file)."""
    dimension = draw(st.integers(1, 3))
    coordinates = draw(st.sampled_from(["milne", "cartesian"]))
    cfg: dict[str, Any] = {"dimension": dimension, "coordinates": coordinates, "threads": 1}
    analytic = {("milne", 1): "bjorken", ("milne", 2): "gubser"}.get((coordinates, dimension))
    if coordinates == "cartesian":
        analytic = "blob"
    ic_type = draw(st.sampled_from(["file", analytic] if analytic else ["file"]))
    tau0 = 0.0 if coordinates == "cartesian" else draw(st.sampled_from([0.4, 0.6, 1.0]))
    eos_type = draw(st.sampled_from(["conformal"] if ic_type == "gubser" else EOS_TYPES))
    eos: dict[str, Any] = {"type": eos_type}
    if eos_type == "constant_cs2":
        eos["cs2"] = draw(st.sampled_from([0.15, 0.25, 1.0 / 3.0]))
    cfg["eos"] = eos
    if ic_type == "file":
        cfg["_grid"] = draw(grid_file(dimension, coordinates))
        ic: dict[str, Any] = {"type": "file", "path": "grid.npz", "tau0": tau0}
        ic["energy_cutoff"] = draw(st.sampled_from([0.0, 1e-3, 0.05]))
    elif ic_type == "bjorken":
        ic = {"type": "bjorken", "tau0": tau0, "T0": draw(st.floats(0.05, 0.6)), "eta_max": 1.0, "spacing_eta": 0.1}
    elif ic_type == "gubser":
        ic = {"type": "gubser", "tau0": tau0, "spacing": 0.25, "extent": 1.5, "viscous": False,
              "T_hat": draw(st.floats(0.3, 3.0))}  # fmt: skip
    else:
        velocity = [draw(st.floats(-0.5, 0.5)) for _ in range(dimension)]
        ic = {"type": "blob", "tau0": 0.0, "spacing": 0.3, "extent": 1.2, "radius": draw(st.floats(0.4, 1.5)),
              "energy_density": draw(st.floats(0.01, 30.0)), "velocity": velocity}  # fmt: skip
    cfg["initial_conditions"] = ic

    hydro: dict[str, Any] = {}
    if eos_type in CHARGED_EOS and draw(st.booleans()):
        hydro["charges"] = draw(st.sampled_from([["B"], ["B", "S", "Q"]]))
        if ic_type == "gubser" and draw(st.booleans()):
            ic["mu_over_T"] = [draw(st.floats(0.0, 2.0)), 0.0, 0.0]
        if draw(st.booleans()):
            hydro["diffusion"] = {"model": "constant", "kappa_over_T2": draw(st.floats(0.01, 1.0))}
    shear = draw(st.sampled_from(["off", "constant", "piecewise"]))
    if shear != "off":
        hydro["shear"] = {
            "model": shear,
            "eta_over_s": draw(st.floats(0.01, 3.0)),
            "tau_pi_coefficient": draw(st.floats(2.0, 8.0)),
            "second_order": draw(st.sampled_from(["dnmr", "israel-stewart"])),
        }
        if shear == "piecewise":
            hydro["shear"]["slope_low"] = draw(st.floats(-2.0, 0.0))
            hydro["shear"]["slope_high"] = draw(st.floats(0.0, 2.0))
    if eos_type == "constant_cs2" and eos["cs2"] < 1.0 / 3.0 and draw(st.booleans()):
        model = draw(st.sampled_from(["constant", "cs2_dependent", "peaked"]))
        hydro["bulk"] = {"model": model, "zeta_over_s": draw(st.floats(0.01, 1.0))}
    if "shear" in hydro or "bulk" in hydro:
        hydro["initial"] = draw(st.sampled_from(["zero", "navier_stokes"]))
        if draw(st.booleans()):
            hydro["regulator"] = {"max_inverse_reynolds" if "shear" in hydro else "max_bulk_inverse_reynolds": 1.0}
    if hydro:
        cfg["hydro"] = hydro

    span = 0.03
    time_: dict[str, Any] = {"tau_end": tau0 + span, "integrator": draw(st.sampled_from(["rk2", "rk3", "rk4"]))}
    if draw(st.booleans()):
        time_["dt"] = draw(st.sampled_from([0.002, 0.005, 0.01]))
    else:
        time_["dt_max"] = 0.01
    cfg["time"] = time_
    if draw(st.booleans()):
        cfg["freezeout"] = {"temperature": draw(st.floats(0.05, 0.4))}
    cfg["output"] = {"times": [tau0 + span / 2, tau0 + span], "progress": "off"}
    return cfg


def run_cli(folder: Path, cfg: dict[str, Any]) -> tuple[int, str]:
    grid = cfg.pop("_grid", None)
    if grid is not None:
        np.savez(folder / "grid.npz", **grid)
    (folder / "run.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(["run", str(folder / "run.yaml"), "-o", str(folder / "out.h5"), "--quiet"])
        except SystemExit as exc:  # argparse
            code = int(exc.code or 0)
    return code, err.getvalue()


def check_outcome(folder: Path, code: int, stderr: str) -> None:
    lines = stderr.strip().splitlines()
    assert all(line.startswith("relsph: ") for line in lines), stderr
    errors = [line for line in lines if not line.startswith("relsph: warning: ")]
    if code == 0:
        assert errors == [], stderr
        with h5py.File(folder / "out.h5", "r") as f:
            assert f["run"].attrs["status"] == "ok"
            assert len(f["snapshots"]) == 3
            for name, ds in f["snapshots"][sorted(f["snapshots"])[-1]].items():
                if ds.dtype.kind == "f":
                    assert np.all(np.isfinite(ds[()])), name
    else:
        assert code in (1, 2), (code, stderr)
        assert len(errors) == 1, stderr


@pytest.mark.slow
def test_random_configurations_end_cleanly(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Every drawn configuration ends with a result or one error line. Measured (150 examples,
    29 s on one core): 120 runs ok; 23 exit 2, each a combination of geometry, viscosity and
    charges the engine is not built for (before the fix below these were exit 1 after `relsph check`
    had passed them); 7 exit 1, charge diffusion on conformal_diagonal from mu = 0 (singular EoS
    Hessian, test_diffusion_on_conformal_diagonal_at_zero_mu). No exception escaped main."""
    outcomes: list[tuple[int, str]] = []

    @settings(
        max_examples=MAX_EXAMPLES, derandomize=True, deadline=None, database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )  # fmt: skip
    @given(cfg=configs())
    def check(cfg: dict[str, Any]) -> None:
        folder = tmp_path_factory.mktemp("random")
        code, stderr = run_cli(folder, cfg)
        check_outcome(folder, code, stderr)
        outcomes.append((code, stderr.strip().splitlines()[-1] if code else ""))

    check()
    codes = [code for code, _ in outcomes]
    assert len(codes) >= MAX_EXAMPLES
    # most drawn configurations are valid and run: the test exercises the engine, not only the loader
    assert codes.count(0) >= len(codes) // 2, outcomes


# -------------------------------------------------------------------- found by the random search


def relsph_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "relsph", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=HANG_GUARD_S, env=cli_env(), encoding="utf-8")  # fmt: skip


def test_combination_not_built_is_a_config_error(tmp_path: Path) -> None:
    """(2+1)D Cartesian viscous hydro with charges is not built into the engine (tests/unit/test_factory.py).
    It used to pass `relsph check` and fail only in `relsph run` with exit 1 ("failure during the
    run"); now both refuse it with exit 2 and one line naming the keys, before any output."""
    cfg = {
        "dimension": 2, "coordinates": "cartesian", "threads": 1,
        "initial_conditions": {"type": "blob", "spacing": 0.3, "extent": 1.2},
        "hydro": {"charges": ["B"], "shear": {"model": "constant", "eta_over_s": 0.1}, "initial": "zero"},
        "time": {"tau_end": 0.03}, "output": {"progress": "off"},
    }  # fmt: skip
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg), encoding="utf-8")
    for args in (["check", "c.yaml"], ["run", "c.yaml", "-o", "c.h5"]):
        proc = relsph_cli(*args, cwd=tmp_path)
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in proc.stderr
        assert lines[0].startswith(
            "relsph: config: dimension, coordinates, hydro.shear / hydro.bulk and hydro.charges: "
            "(2+1)D cartesian viscous with charges is not built into this engine; built: (1+1)D milne"
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


def test_diffusion_on_conformal_diagonal_at_zero_mu(tmp_path: Path) -> None:
    """Charge diffusion on the conformal_diagonal EoS (docs/physics.md §6.2: n_X ∝ mu_X^3, so the
    susceptibility dn/dmu vanishes at mu = 0 and D = kappa/chi is infinite) from mu = 0: one line
    from the engine at the first right-hand side, exit 1. It is a configuration that cannot run
    rather than a failure during the run; an engine (or loader) that knows the EoS' susceptibility
    could refuse it before the output is written (exit 2)."""
    cfg = {
        "dimension": 1, "coordinates": "milne", "threads": 1, "eos": {"type": "conformal_diagonal"},
        "initial_conditions": {"type": "bjorken", "tau0": 0.4, "T0": 0.19, "eta_max": 1.0, "spacing_eta": 0.1},
        "hydro": {"charges": ["B"], "diffusion": {"model": "constant", "kappa_over_T2": 0.3}},
        "time": {"tau_end": 0.43}, "output": {"progress": "off"},
    }  # fmt: skip
    code, stderr = run_cli(tmp_path, cfg)
    assert code == 1
    assert stderr.strip() == (
        "relsph: engine: charge diffusion: singular EoS Hessian d(s, n)/d(T, mu) for particle 0 at "
        "tau = 0.4 fm/c (T = 0.19 GeV); the last good state (tau = 0.4 fm/c, step 0) and a failure "
        f"report (group failure) are in {tmp_path / 'out.h5'}"
    )
