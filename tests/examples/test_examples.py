"""Every example in input/ runs: two fixed steps, and at full length (seconds each)."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from relsph.config import load_config
from relsph.output import read_output
from relsph.run import run_simulation

from hydro_run import example_overrides

INPUT = Path(__file__).resolve().parents[2] / "input"
EXAMPLES = sorted(INPUT.glob("*.yaml"))
EXPECTED = {
    "bjorken_ideal.yaml",
    "bjorken_viscous.yaml",
    "gubser_viscous.yaml",
    "gubser_charges.yaml",
    "gubser_charges_bsq.yaml",
    "dijet_gubser.yaml",
    "blob_cartesian.yaml",
    "gubser_ideal.yaml",
    "longitudinal_ideal.yaml",
    "sound_wave_cartesian.yaml",
    "trento_event.yaml",
}
DT = 0.004
#: examples that run for minutes at full length (the realistic event runs to freeze-out)
LONG = {"trento_event"}
def examples(long_marked: bool) -> list:
    return [
        pytest.param(p, id=p.stem, marks=pytest.mark.slow) if long_marked and p.stem in LONG else p
        for p in EXAMPLES
    ]


def test_all_examples_present() -> None:
    assert {p.name for p in EXAMPLES} == EXPECTED


def check_finite_output(path: Path, n_snapshots: int) -> dict:
    out = read_output(path)
    assert out["run"]["status"] == "ok"
    assert len(out["snapshots"]) == n_snapshots == len(out["conservation"]["tau"])
    n = out["run"]["particles"]
    assert n > 0
    for snap in out["snapshots"]:
        for key in ("position", "u", "energy_density", "pressure", "entropy_density", "temperature"):
            assert snap[key].shape[0] == n
            assert np.all(np.isfinite(snap[key])), (snap["name"], key)
        for key in ("energy_density", "pressure", "entropy_density", "temperature"):
            assert np.all(snap[key] > 0), (snap["name"], key)
        for key, value in snap.items():  # the viscous datasets too, where the run has them
            if isinstance(value, np.ndarray):
                assert np.all(np.isfinite(value)), (snap["name"], key)
    for key, values in out["conservation"].items():
        assert np.all(np.isfinite(values)), key
    return out


@pytest.mark.parametrize("path", examples(False), ids=lambda p: p.stem)
def test_example_two_steps(path: Path, tmp_path: Path) -> None:
    extra = example_overrides(path, tmp_path)
    tau0 = load_config(path, extra).initial_conditions.tau0
    tau_end = tau0 + 2 * DT
    cfg = load_config(path, [*extra, f"time.dt={DT}", f"time.tau_end={tau_end!r}", "output.times=null"])
    result = run_simulation(cfg, output=tmp_path / "out.h5", progress=False)
    assert result.steps == 2
    assert result.tau == tau_end
    out = check_finite_output(tmp_path / "out.h5", 2)
    c = out["conservation"]
    total = c["energy"] + c["longitudinal_work"] - c.get("deposited_energy", 0.0)  # what sources gave
    # dijet_gubser's regulator (sqrt(pi:pi) <= P) scales pi back at the corners from the first step
    assert abs(total[-1] / total[0] - 1) < (2e-2 if path.stem == "dijet_gubser" else 1e-3)


@pytest.mark.parametrize("path", examples(True), ids=lambda p: p.stem)
def test_example_full_length(path: Path, tmp_path: Path) -> None:
    cfg = load_config(path, example_overrides(path, tmp_path))
    result = run_simulation(cfg, output=tmp_path / "out.h5", progress=False)
    times = list(cfg.output.times)
    if cfg.freezeout.stop_when_frozen:  # ends once every particle froze out, before tau_end
        assert result.tau < cfg.time.tau_end
        times = [t for t in times if t < result.tau] + [result.tau]
    else:
        assert result.tau == cfg.time.tau_end
    out = check_finite_output(tmp_path / "out.h5", 1 + len(times))
    assert [s["tau"] for s in out["snapshots"]] == pytest.approx([cfg.initial_conditions.tau0, *times], abs=1e-12)
    c = out["conservation"]
    total = c["energy"] + c["longitudinal_work"] - c.get("deposited_energy", 0.0)
    # (the regulator of dijet_gubser acts on ~3e5 particle-steps and moves energy by ~5 %:
    # measured 5.2e-2; 4.9e-2 when the jets also heat frozen-out fluid, as before they coupled
    # only to the unfrozen medium)
    assert abs(total[-1] / total[0] - 1) < (7e-2 if path.stem == "dijet_gubser" else 1e-2)
    if path.stem == "trento_event":
        # the surface of the realistic event with sph.adaptive_h and freezeout.isolation all
        # (docs/performance.md, "Adaptive smoothing lengths"): measured none of 2109 elements
        # isolated (60 % with fixed h and isolation live), the hottest at 0.1500 GeV (0.207 with
        # fixed h), energy + work +5.6e-4
        with h5py.File(tmp_path / "out.h5", "r") as f:
            T = f["freezeout/temperature"][()]
        assert result.isolated / T.size <= 0.01
        assert T.max() < 1.03 * cfg.freezeout.temperature
        assert abs(total[-1] / total[0] - 1) < 1e-3
