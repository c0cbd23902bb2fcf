"""Determinism of the thread-parallel engine (docs/validation.md, "Determinism"): two runs with
the same thread count are bit-identical; 1 and 2 threads agree to round-off (the per-thread
accumulation buffers of the pair passes are reduced in a fixed order, but that order depends on
the number of threads)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hydro_run import HydroRun, run_config


def viscous_gubser(threads: int) -> dict[str, Any]:
    """Viscous Gubser flow (eta/s = 0.2, Israel-Stewart, from the semi-analytic state), 2601
    particles of 0.1 fm on |x|, |y| <= 2.5 fm, h = 0.2 fm, adaptive step, tau 1 -> 1.5. (Above the
    engine's 2048 particles below which every loop runs on one thread: with 1681 particles 1 and 2
    threads are bit-identical.)"""
    return {
        "dimension": 2,
        "coordinates": "milne",
        "threads": threads,
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 2.5, "viscous": True},
        "hydro": {"shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
                  "initial": "analytic"},  # fmt: skip
        "time": {"tau_end": 1.5},
        "output": {"times": [1.25, 1.5], "progress": "off"},
    }


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, HydroRun]:
    folder: Path = tmp_path_factory.mktemp("determinism")
    return {tag: run_config(viscous_gubser(int(tag[0])), folder / f"{tag}.h5") for tag in ("2a", "2b", "1a")}


def field_differences(a: HydroRun, b: HydroRun) -> dict[str, float]:
    """Per dataset of the last snapshot: max |a - b| / max |a| (0 where max |a| is 0)."""
    out = {}
    last_a, last_b = a.snapshots[-1][1], b.snapshots[-1][1]
    for key, x in last_a.items():
        x, y = np.asarray(x, dtype=float), np.asarray(last_b[key], dtype=float)
        scale = float(np.max(np.abs(x))) if x.size else 0.0
        out[key] = float(np.max(np.abs(x - y)) / scale) if scale > 0 else float(np.max(np.abs(y), initial=0.0))
    return out


@pytest.mark.slow
def test_same_thread_count_is_bit_identical(runs: dict[str, HydroRun]) -> None:
    """Two 2-thread runs: every dataset of every snapshot and every conservation row identical."""
    a, b = runs["2a"], runs["2b"]
    assert a.result.threads == b.result.threads == 2
    assert a.result.steps == b.result.steps
    for (ta, da), (tb, db) in zip(a.snapshots, b.snapshots, strict=True):
        assert ta == tb and set(da) == set(db)
        for key in da:
            assert np.array_equal(da[key], db[key]), key
    for key in a.conservation:
        assert np.array_equal(a.conservation[key], b.conservation[key]), key


@pytest.mark.slow
def test_one_and_two_threads_agree_to_round_off(runs: dict[str, HydroRun]) -> None:
    """1 vs 2 threads: the same steps, fields equal to round-off but not bitwise. Measured (this
    case, 10 steps): max |diff| / max |field| 3.2e-15 (shear_stress), 1.8e-15 (energy_density),
    1.0e-15 (u), 1.6e-16 (position); the totals (energy, entropy) identical."""
    one, two = runs["1a"], runs["2a"]
    assert one.result.threads == 1 and one.result.steps == two.result.steps
    diff = field_differences(one, two)
    assert max(diff.values()) < 1e-12, diff
    assert diff["shear_stress"] > 0.0 or diff["energy_density"] > 0.0  # different summation order
    e1, e2 = one.conservation["energy"], two.conservation["energy"]
    np.testing.assert_allclose(e1, e2, rtol=1e-13)
    np.testing.assert_allclose(one.conservation["entropy"], two.conservation["entropy"], rtol=1e-13)
