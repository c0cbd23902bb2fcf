"""The realistic example's TRENTo normalisation is the documented calibrated value
(docs/initial_conditions.md, "Calibration"; relsph.analysis.calibration.energy_normalisation)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hydro_run import example_overrides
from relsph.analysis.calibration import ALICE_PBPB_5020_0_5, ENTROPY_PER_CHARGED, energy_normalisation
from relsph.config import load_config

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "input" / "trento_event.yaml"
DOC = (ROOT / "docs" / "initial_conditions.md").read_text(encoding="utf-8")


def documented() -> tuple[float, float]:
    """(normalisation, delta) of the doc's energy-normalisation paragraph."""
    delta = re.search(r"For the example with δ = ([0-9.]+):", DOC)
    value = re.search(r"\*\*normalisation = ([0-9.]+)\*\* GeV/fm²", DOC)
    assert delta and value, "docs/initial_conditions.md lost the calibrated example normalisation"
    return float(value.group(1)), float(delta.group(1))


def test_example_uses_the_documented_normalisation(tmp_path: Path) -> None:
    value, _ = documented()
    cfg = load_config(EXAMPLE, example_overrides(EXAMPLE, tmp_path))
    assert cfg.initial_conditions.normalisation == value
    assert f"normalisation: {value:g} " in EXAMPLE.read_text(encoding="utf-8")


def test_documented_normalisation_reproduces_the_target(tmp_path: Path) -> None:
    """The function on the example's event (made with the header's relsph generate command): the
    normalisation for dN_ch/deta = 1943 at the documented delta is the documented one to its last
    digit (measured 24.3576), and the initial dS/deta it gives is 1943 x 7.83 / (1 + delta)."""
    value, delta = documented()
    cfg = load_config(EXAMPLE, example_overrides(EXAMPLE, tmp_path))
    found, entropy = energy_normalisation(cfg, entropy_increase=delta)
    assert found == pytest.approx(value, abs=0.005)
    assert entropy == pytest.approx(ALICE_PBPB_5020_0_5 * ENTROPY_PER_CHARGED / (1 + delta), rel=1e-4)
