"""Checkpoint and restart (output.checkpoint_every, relsph run --resume): a run killed with
SIGKILL after a checkpoint, or during the write of one, and resumed ends bit for bit as the
uninterrupted run; the engine's saved state restores every feature it holds."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
import yaml

from relsph import _core
from relsph.checkpoint import checkpoint_path
from hydro_run import HANG_GUARD_S, engine_settings

ONE_THREAD = {"threads": 1}


def gubser_freezeout() -> dict[str, Any]:
    """Ideal (2+1)D Gubser with a freeze-out surface: particles, clock, surface records."""
    return {
        **ONE_THREAD, "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "spacing": 0.25, "extent": 3.0},
        "time": {"tau_end": 2.0}, "freezeout": {"temperature": 0.2},
        "output": {"times": [1.3, 2.0], "progress": "off", "checkpoint_every": 5},
    }


def viscous_jet() -> dict[str, Any]:
    """Viscous (2+1)D Milne Gubser profile with a di-jet, a regulator and skip_dead: source
    records, jet energies, dead particles, regulator accumulators, viscous state."""
    return {
        **ONE_THREAD, "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "spacing": 0.25, "extent": 3.0, "viscous": False},
        "hydro": {"shear": {"model": "constant", "eta_over_s": 0.2}, "initial": "zero",
                  "regulator": {"max_inverse_reynolds": 1.0}},
        "sources": [{"type": "dijet", "energy": 50.0, "slab_width": 0.1}],
        "time": {"tau_end": 1.6}, "freezeout": {"temperature": 0.2, "skip_dead": True},
        "output": {"times": [1.3, 1.6], "progress": "off", "checkpoint_every": 4},
    }


def run_cli(config: Path, *args: str, prelude: str = "") -> subprocess.CompletedProcess[str]:
    """``relsph run CONFIG ARGS`` in a fresh interpreter; ``prelude`` runs first (to plant a kill)."""
    script = f"import sys\n{prelude}\nfrom relsph import cli\nsys.exit(cli.main(['run', {str(config)!r}, *{list(args)!r}]))\n"
    return subprocess.run([sys.executable, "-c", script], cwd=config.parent, capture_output=True, text=True,
                          timeout=HANG_GUARD_S, encoding="utf-8")


# after the N-th checkpoint is written (or while the N-th is written), the process kills itself
KILL_AFTER = """
import os, signal
import relsph.checkpoint as ck
import relsph.run as rr
_write, _calls = ck.write_checkpoint, [0]
def write(*a, **k):
    _calls[0] += 1
    _write(*a, **k)
    if _calls[0] == {n}:
        os.kill(os.getpid(), signal.SIGKILL)
rr.write_checkpoint = write
"""

KILL_DURING = """
import os, signal
import numpy
import relsph.checkpoint as ck
_frombuffer, _calls = numpy.frombuffer, [0]
def frombuffer(data, dtype=None):
    _calls[0] += 1
    if _calls[0] == 2 * {n}:  # the second dataset (the output copy) of the n-th checkpoint
        os.kill(os.getpid(), signal.SIGKILL)
    return _frombuffer(data, dtype=dtype)
ck.np = type(numpy)("numpy_shim")
ck.np.frombuffer, ck.np.uint8 = frombuffer, numpy.uint8
"""


def h5_contents(path: Path) -> dict[str, Any]:
    """Every dataset and attribute of the file, except the run's timings."""
    out: dict[str, Any] = {}

    def visit(name: str, obj: Any) -> None:
        if isinstance(obj, h5py.Dataset):
            out[name] = obj[()]
        for key, value in obj.attrs.items():
            if key not in {"wall_seconds", "cpu_seconds"}:
                out[f"{name}@{key}"] = value

    with h5py.File(path, "r") as f:
        f.visititems(visit)
        for key, value in f.attrs.items():
            out[f"@{key}"] = value
    return out


def assert_identical(a: Path, b: Path) -> None:
    ca, cb = h5_contents(a), h5_contents(b)
    assert sorted(ca) == sorted(cb)
    for key in ca:
        va, vb = np.asarray(ca[key]), np.asarray(cb[key])
        assert va.shape == vb.shape and (np.array_equal(va, vb) or va.tobytes() == vb.tobytes()), key


@pytest.mark.slow
@pytest.mark.parametrize("make", [gubser_freezeout, viscous_jet], ids=["gubser_freezeout", "viscous_jet"])
def test_resume_after_kill_is_bit_identical(tmp_path: Path, make: Any) -> None:
    config = make()
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    for d in (whole, killed):
        d.mkdir()
        (d / "c.yaml").write_text(yaml.safe_dump({**config, "output": {**config["output"], "file": "run.h5"}}), encoding="utf-8")
    proc = run_cli(whole / "c.yaml", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert not checkpoint_path(whole / "run.h5").exists()  # removed once the run has ended

    proc = run_cli(killed / "c.yaml", "--quiet", prelude=KILL_AFTER.format(n=2))
    assert proc.returncode == -9
    ckpt = checkpoint_path(killed / "run.h5")
    with h5py.File(ckpt, "r") as f:
        assert int(f.attrs["step"]) == 2 * config["output"]["checkpoint_every"]
    assert not (killed / "run.h5").exists()  # the output was still a temporary file
    proc = run_cli(killed / "c.yaml", "--quiet", "--resume")
    assert proc.returncode == 0, proc.stderr
    assert not ckpt.exists() and [p.name for p in killed.iterdir() if p.name.startswith(".")] == []
    assert_identical(whole / "run.h5", killed / "run.h5")


@pytest.mark.slow
def test_kill_during_a_checkpoint_write_keeps_the_previous_one(tmp_path: Path) -> None:
    config = gubser_freezeout()
    (tmp_path / "c.yaml").write_text(yaml.safe_dump({**config, "output": {**config["output"], "file": "run.h5"}}), encoding="utf-8")
    whole = tmp_path / "whole.h5"
    assert run_cli(tmp_path / "c.yaml", "--quiet", "--output", str(whole)).returncode == 0

    proc = run_cli(tmp_path / "c.yaml", "--quiet", prelude=KILL_DURING.format(n=2))
    assert proc.returncode == -9
    ckpt = checkpoint_path(tmp_path / "run.h5")
    with h5py.File(ckpt, "r") as f:  # the first checkpoint, intact
        assert int(f.attrs["step"]) == config["output"]["checkpoint_every"]
    assert any(p.name.startswith(f".{ckpt.name}.tmp-") for p in tmp_path.iterdir())  # the torn write
    proc = run_cli(tmp_path / "c.yaml", "--quiet", "--resume")
    assert proc.returncode == 0, proc.stderr
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # stale temporaries removed
    assert_identical(whole, tmp_path / "run.h5")


@pytest.mark.slow
def test_resume_errors(tmp_path: Path) -> None:
    config = gubser_freezeout()
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({**config, "output": {**config["output"], "file": "run.h5"}}), encoding="utf-8")
    proc = run_cli(path, "--quiet", "--resume")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines() == [
        "relsph: run: --resume: no checkpoint run.checkpoint.h5 (output.checkpoint_every "
        "writes one)"]
    assert run_cli(path, "--quiet", prelude=KILL_AFTER.format(n=1)).returncode == -9
    other = tmp_path / "other.yaml"
    other.write_text(yaml.safe_dump({**config, "time": {"tau_end": 2.5},
                                     "output": {**config["output"], "file": "run.h5"}}), encoding="utf-8")
    proc = run_cli(other, "--quiet", "--resume")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "was written by another configuration" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    checkpoint_path(tmp_path / "run.h5").write_bytes(b"not hdf5")
    proc = run_cli(path, "--quiet", "--resume")
    assert proc.returncode == 1 and proc.stderr.startswith("relsph: run: --resume: cannot read checkpoint ")


def engine(viscous: bool) -> Any:
    return engine_settings(dimension=2, coordinates="milne", tau0=1.0, threads=1, sph={"h": 0.5},
                           hydro={"shear": {"model": "constant", "eta_over_s": 0.2}} if viscous else {})


def gubser_state(spacing: float = 0.25) -> tuple[np.ndarray, ...]:
    g = np.arange(-12, 13) * spacing
    X, Y = (m.ravel() for m in np.meshgrid(g, g, indexing="ij"))
    T = 0.3 * np.exp(-(X**2 + Y**2) / 4.0)
    return np.c_[X, Y], np.zeros((X.size, 2)), np.full(X.size, spacing**2), T


def test_engine_state_round_trip_and_checks() -> None:
    """state_bytes -> load_state_bytes continues bit for bit; the in-memory save_state too; a state of
    another kind of run, a truncated one and one of another size are one-line errors."""
    pos, u, vol, T = gubser_state()
    a = _core.Simulation(engine(viscous=True))
    a.initialise(pos, u, vol, "temperature", T, navier_stokes=False)
    a.advance(1.2)
    blob, saved = a.state_bytes(), a.save_state()
    a.advance(1.5)
    b = _core.Simulation(engine(viscous=True))
    b.initialise(pos, u, vol, "temperature", T, navier_stokes=False)
    b.load_state_bytes(blob)
    b.advance(1.5)
    a2 = _core.Simulation(engine(viscous=True))
    a2.initialise(pos, u, vol, "temperature", T, navier_stokes=False)
    a2.restore_state(saved)
    a2.advance(1.5)
    assert a.steps == b.steps == a2.steps and a.tau == b.tau == a2.tau
    for key, value in a.snapshot().items():
        assert np.array_equal(value, b.snapshot()[key]) and np.array_equal(value, a2.snapshot()[key]), key
    ideal = _core.Simulation(engine(viscous=False))
    ideal.initialise(pos, u, vol, "temperature", T)
    with pytest.raises(_core.EngineError, match="another kind of run"):
        ideal.load_state_bytes(blob)
    with pytest.raises(_core.EngineError, match="truncated or corrupt"):
        b.load_state_bytes(blob[: len(blob) // 2])
    small = _core.Simulation(engine(viscous=True))
    p2, u2, v2, T2 = (x[:100] for x in gubser_state())
    small.initialise(p2, u2, v2, "temperature", T2, navier_stokes=False)
    with pytest.raises(_core.EngineError, match=r"has 625 particles, this run 100"):
        small.load_state_bytes(blob)


def test_ladder_rung_changes_resume_bit_identical() -> None:
    """The EoS ladder's per-particle state (rung, rung changes and the entropy they added, the
    warm start of the next inversion) is in the saved state: the mu_B/T = 5 Bjorken run of
    tests/physics/test_eos_ladder_switch.py saved at tau = 0.75 fm/c, in the middle of its rung changes
    (0.62 to 0.89 fm/c), and resumed in a fresh engine ends bit for bit as the uninterrupted run."""
    from relsph.eos import make_eos

    ladder = make_eos("ladder")

    def start() -> Any:
        s = engine_settings(dimension=1, coordinates="milne", tau0=0.6, threads=1, sph={"h_eta": 0.1},
                            time={"dt": 0.01}, hydro={"charges": ["B"]})
        sim = _core.Simulation(s, ladder)
        eta = np.arange(-1.0, 1.0 + 1e-9, 0.05)
        n = eta.size
        T = 0.3 * (1.0 + 0.3 * np.cos(np.pi * eta))
        sim.initialise(eta[:, None], np.zeros((n, 1)), np.full(n, 0.05), "temperature", T,
                       charge_field="chemical_potential", charges=np.column_stack([5.0 * T, np.zeros(n), np.zeros(n)]))  # fmt: skip
        return sim

    a = start()
    a.advance(0.75)
    changed = int(a.snapshot()["eos_rung_changes"].sum())
    assert 0 < changed < 25  # some particles have moved down, others will
    blob = a.state_bytes()
    a.advance(1.6)
    b = start()
    b.load_state_bytes(blob)
    b.advance(1.6)
    assert a.steps == b.steps and a.tau == b.tau
    sa, sb = a.snapshot(), b.snapshot()
    assert int(sa["eos_rung_changes"].sum()) == 25
    for key, value in sa.items():
        assert np.array_equal(value, sb[key]), key
    ca, cb = a.conservation(), b.conservation()
    for key, value in ca.items():
        assert np.array_equal(np.asarray(value), np.asarray(cb[key])), key


def test_knudsen_cut_resumes_bit_identical(tmp_path: Path) -> None:
    """The Knudsen cut's per-particle state (which particles are ideal fluid, the cut count) is in
    the saved state: near-vacuum white noise (e = 5 U^4, 441 particles, docs/physics.md §4.7) saved at
    tau = 1.1 fm/c with ~160 particles ideal and resumed in a fresh engine ends bit for bit as the
    uninterrupted run at tau = 1.3."""
    from scenes import grid_run, white_noise
    from relsph.config import config_from_dict
    from relsph.ic import build_initial_conditions
    from relsph.run import initialise_arguments, make_engine

    cfg = config_from_dict(grid_run(white_noise(tmp_path, 1, 4.0), 1.3, {"shear": {"model": "constant", "eta_over_s": 0.2}}))
    state = build_initial_conditions(cfg)

    def start() -> Any:
        sim = make_engine(cfg)
        sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values,
                       **initialise_arguments(cfg, state))
        return sim

    a = start()
    a.advance(1.1)
    assert a.snapshot()["knudsen_ideal"].sum() > 100
    blob = a.state_bytes()
    a.advance(1.3)
    b = start()
    b.load_state_bytes(blob)
    b.advance(1.3)
    assert a.steps == b.steps and a.tau == b.tau and a.knudsen_cuts == b.knudsen_cuts > 100
    sa, sb = a.snapshot(), b.snapshot()
    for key, value in sa.items():
        assert np.array_equal(value, sb[key]), key
