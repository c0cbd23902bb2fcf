"""TRENTo normalisation from a target dN_ch/deta (relsph.analysis.calibration;
docs/initial_conditions.md, "Calibration")."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from relsph.analysis.calibration import (
    ALICE_PBPB_5020_0_5,
    ENTROPY_PER_CHARGED,
    CalibrationError,
    event_entropy,
    trento_normalisation,
)
from relsph.ic.glauber import GlauberParameters, generate_events, write_events
from relsph.ic.trento import from_trento

TAU0 = 0.6
#: docs/initial_conditions.md, "Calibration": default generator, 0-5 %, tau0 = 0.6 fm/c, delta = 0
DOCUMENTED = 153.4


def test_the_documented_ratio() -> None:
    # 11335 / ((1601 + 1294) / 2): Hanus et al. dS/dy over ALICE's 0-10 % dN_ch/deta at 2.76 TeV
    assert ENTROPY_PER_CHARGED == pytest.approx(7.831, abs=5e-4)
    doc = (Path(__file__).resolve().parents[2] / "docs" / "initial_conditions.md").read_text(encoding="utf-8")
    assert "S/N_ch = 7.83" in doc and "1943" in doc and f"normalisation = {DOCUMENTED}" in doc


@pytest.mark.slow
def test_calibrated_events_hit_the_target_on_an_independent_sample(tmp_path: Path) -> None:
    """The normalisation from sample A makes an independent sample B, read back through the
    TRENTo reader as particles, give the target initial dS/deta within the statistical error."""
    params = GlauberParameters()
    events, meta = generate_events(params, 16, seed=11, centrality=(0, 5), calibration=120)
    a, b = events[:8], events[8:]  # independent trials
    delta = 0.05
    result = trento_normalisation(a, ALICE_PBPB_5020_0_5, tau0=TAU0, entropy_increase=delta)
    target = ALICE_PBPB_5020_0_5 * ENTROPY_PER_CHARGED / (1 + delta)
    assert result.target_entropy == pytest.approx(target, rel=1e-12)
    # the documented normalisation (100 events, delta = 0) agrees within sample A's error
    ideal = trento_normalisation(a, ALICE_PBPB_5020_0_5, tau0=TAU0)
    assert ideal.normalisation == pytest.approx(DOCUMENTED, rel=3 * ideal.relative_error)
    assert result.normalisation == pytest.approx(ideal.normalisation / (1 + delta), rel=1e-12)
    path = write_events(tmp_path / "b.h5", b, params, meta)
    entropy = []
    for k in range(len(b)):
        state = from_trento(path, k, grid_spacing=params.grid_step, normalisation=result.normalisation)
        assert state.field == "entropy_density"
        entropy.append(TAU0 * float(np.sum(state.values * state.cell_volume)))  # dS/deta = tau0 ∫ s
        assert entropy[-1] == pytest.approx(event_entropy(b[k], result.normalisation, TAU0), rel=1e-3)
    entropy = np.asarray(entropy)
    error = math.hypot(entropy.std(ddof=1) / math.sqrt(len(entropy)), result.relative_error * target)
    assert abs(entropy.mean() - target) < 3 * error
    # the sample's spread is that of 0-5 % events: a few per cent, so the check has teeth
    assert 0.005 < result.relative_error < 0.05
    # dN_ch/deta of the final state: (1 + delta) dS/deta / (S/N_ch)
    assert (1 + delta) * entropy.mean() / ENTROPY_PER_CHARGED == pytest.approx(ALICE_PBPB_5020_0_5, rel=3 * error / target)


def test_grids_and_errors() -> None:
    grids = [np.full((4, 4), 1.0), np.full((4, 4), 3.0)]
    r = trento_normalisation(grids, 100.0, tau0=0.5, entropy_per_charged=8.0, grid_step=0.5)
    # <mult> = 0.25 * 16 * 2 = 8, target S = 800: n = 800 / (0.5 * 8)
    assert r.normalisation == pytest.approx(200.0, rel=1e-14)
    assert r.relative_error == pytest.approx(4 * math.sqrt(2) / math.sqrt(2) / 8, rel=1e-12)
    for kwargs, message in (
        ({"grid_step": None}, "give grid_step"),
        ({"tau0": 0.0}, "tau0 must be a number > 0"),
        ({"entropy_increase": -1.0}, "entropy_increase must be > -1"),
        ({"grid_step": -1.0}, "grid_step must be > 0"),
    ):
        with pytest.raises(CalibrationError, match=message) as err:
            trento_normalisation(grids, 100.0, **{"grid_step": 0.5, **kwargs})
        assert str(err.value).startswith("relsph: calibration: ") and "\n" not in str(err.value)
    with pytest.raises(CalibrationError, match="at least 2 events"):
        trento_normalisation(grids[:1], grid_step=0.5)
    with pytest.raises(CalibrationError, match="event 1 is empty"):
        trento_normalisation([grids[0], 0 * grids[0]], grid_step=0.5)
