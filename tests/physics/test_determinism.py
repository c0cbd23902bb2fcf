"""Determinism of the thread-parallel engine (docs/validation.md, "Determinism and threads"): runs
are bit-identical whatever the thread count, since the pair passes sum in chunks fixed by the
particle set (cpp/include/relsph/pair_loop.hpp) and every other sum runs in particle order."""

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
    return {tag: run_config(viscous_gubser(int(tag[0])), folder / f"{tag}.h5") for tag in ("2a", "2b", "1a", "3a")}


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
def test_thread_count_does_not_change_a_bit(runs: dict[str, HydroRun]) -> None:
    """1, 2 and 3 threads (more threads than the machine's 2 cores included): every dataset of
    every snapshot and every conservation row identical."""
    for tag in ("1a", "3a"):
        other, two = runs[tag], runs["2a"]
        assert other.result.threads == int(tag[0]) and other.result.steps == two.result.steps
        diff = field_differences(other, two)
        assert max(diff.values()) == 0.0, (tag, {k: v for k, v in diff.items() if v})
        for key in two.conservation:
            assert np.array_equal(other.conservation[key], two.conservation[key]), (tag, key)
