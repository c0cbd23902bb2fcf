"""The medium a jet's loss reads (sources[i].medium_entropy) and the cap that spends a jet within
one step without overshooting zero (cpp/include/relsph/sources.hpp, MEDIUM ENTROPY and JET
EXHAUSTION; docs/sources.md).

- local (default, the seed's model): s at x_jet includes the jet's own deposit, so a jet heating
  its own path loses more than the unperturbed medium would take;
- undisturbed: s is read ahead of the jet, d = 2 (h_jet + h), where no deposit can be: in a
  Bjorken medium the loss is the closed form of the unperturbed one.

Measured on one thread."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hydro_run import engine_settings

from relsph import _core

HBARC = 0.1973269804
C_CONFORMAL = 4.6332309550  # P = c T^4 (eos.c)


def temperature_of(s: float) -> float:
    """Conformal T [GeV] of entropy density s [1/fm^3] (s = 4 c T^3)."""
    return (s / (4.0 * C_CONFORMAL)) ** (1.0 / 3.0) * HBARC


def bjorken_box(jet: dict[str, Any], dt: float = 0.01, spacing: float = 0.1, extent: float = 2.5) -> Any:
    """(2+1)D Milne Bjorken medium (uniform in x, y) with s(tau0 = 0.6) = 200 fm^-3, h = 2 spacing,
    ideal, fixed dt."""
    sim = _core.Simulation(engine_settings(dimension=2, coordinates="milne", tau0=0.6, threads=1,
                                           sph={"h": 2 * spacing}, time={"dt": dt}))
    sim.set_sources([jet], [])
    x = np.arange(-extent, extent + 1e-9, spacing)
    X, Y = np.meshgrid(x, x, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel()])
    n = len(pos)
    sim.initialise(pos, np.zeros((n, 2)), np.full(n, spacing**2), "temperature", np.full(n, temperature_of(200.0)))
    return sim


def jet(**over: Any) -> dict[str, Any]:
    d = {"key": "sources[0]", "tau_form": 0.6, "origin": [-1.0, 0.0, 0.0], "direction": [1.0, 0.0], "energy": 100.0,
         "dEdl0": 30.0, "s0": 200.0, "h_jet": 0.3, "T_cut": 0.1, "slab_width": 0.1}
    d.update(over)
    return d


def test_undisturbed_medium_gives_the_unperturbed_loss() -> None:
    """A 100 GeV jet from tau = 0.6 to 2.0 fm/c in the Bjorken medium: the unperturbed loss is
    dE/dl|0 (s/s0) = 30 GeV/fm (0.6/tau), 18 ln(2/0.6) = 21.67 GeV. undisturbed: measured
    21.68 GeV (+3.4e-4; the s it reads is the medium's to 6e-3 at every record); local: 52.3 GeV
    (x 2.4: the jet reads its own deposit, which with a slab of 0.1 in eta more than doubles s at
    the jet). Jet + deposited stays exact in both."""
    expected = 30.0 * 0.6 * math.log(2.0 / 0.6)
    lost = {}
    for medium in ("local", "undisturbed"):
        sim = bjorken_box(jet(medium_entropy=medium))
        sim.advance(2.0)
        c = sim.conservation()
        lost[medium] = 100.0 - c["jet_energy"][0]
        assert c["jet_energy"][0] + 0.1 * c["deposited_energy"] == pytest.approx(100.0, rel=1e-12)
        h = sim.source_history()
        if medium == "undisturbed":
            # the entropy it reads is the medium's, s(tau) = 200 (0.6/tau), at every record
            np.testing.assert_allclose(h["entropy_density"], 200.0 * 0.6 / h["tau"], rtol=1e-2)
    assert lost["undisturbed"] == pytest.approx(expected, rel=1e-3)
    assert lost["local"] == pytest.approx(52.26, rel=0.01)


def long_box(j: dict[str, Any]) -> Any:
    """bjorken_box on x in [-5.5, 5.5], y in [-3, 3] fm (6771 particles): the rarefaction from the
    edges (at c_s) has not reached the jet's path (y = 0, x in [-2, 3]) by tau = 4.6 fm/c."""
    sim = _core.Simulation(engine_settings(dimension=2, coordinates="milne", tau0=0.6, threads=1,
                                           sph={"h": 0.2}, time={"dt": 0.01}))
    sim.set_sources([j], [])
    x, y = np.arange(-5.5, 5.5 + 1e-9, 0.1), np.arange(-3.0, 3.0 + 1e-9, 0.1)
    X, Y = np.meshgrid(x, y, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel()])
    n = len(pos)
    sim.initialise(pos, np.zeros((n, 2)), np.full(n, 0.01), "temperature", np.full(n, temperature_of(200.0)))
    return sim


def test_uniform_medium_to_4_6_fm() -> None:
    """The 100 GeV jet (30 GeV/fm at s0 = 200) from tau = 0.6 to 4.6 fm/c through a Bjorken medium
    uniform in x, y at s(0.6) = 200 fm^-3: the unperturbed loss is 18 ln(4.6/0.6) = 36.66 GeV.
    Measured: undisturbed 36.663 GeV (-3.6e-5), s read = the medium's to 1.2e-4 until tau = 4 (then to
    1.0e-2 at 4.6: the edges' rarefaction reaches the point it reads, 1 fm ahead of the jet);
    local: the jet's own deposit raises s at the jet to 2.3 times the medium's by tau = 1 and 5
    times by 4.5, and the jet is spent (all 100 GeV) at tau = 3.88 fm/c, never below zero (the
    cap). The seed's model (docs/physics.md §8.2) is local."""
    expected = 30.0 * 0.6 * math.log(4.6 / 0.6)
    undisturbed = long_box(jet(origin=[-2.0, 0.0, 0.0], medium_entropy="undisturbed"))
    undisturbed.advance(4.6)
    c = undisturbed.conservation()
    assert 100.0 - c["jet_energy"][0] == pytest.approx(expected, rel=2e-4)
    h = undisturbed.source_history()
    early = h["tau"] <= 4.0
    np.testing.assert_allclose(h["entropy_density"][early], 200.0 * 0.6 / h["tau"][early], rtol=2e-4)
    np.testing.assert_allclose(h["entropy_density"], 200.0 * 0.6 / h["tau"], rtol=1.5e-2)
    local = long_box(jet(origin=[-2.0, 0.0, 0.0]))
    local.advance(4.6)
    c = local.conservation()
    assert c["jet_energy"][0] == 0.0 and c["deposited_energy"] == pytest.approx(1000.0, rel=1e-12)
    h = local.source_history()
    active = h["active"] == 1
    assert h["tau"][active].max() == pytest.approx(3.88, abs=0.02) and np.all(h["energy"] >= 0.0)
    ratio = h["entropy_density"][active] / (200.0 * 0.6 / h["tau"][active])
    assert ratio[-1] > 4.0


def test_a_spent_jet_ends_at_zero() -> None:
    """dE/dl|0 = 3000 GeV/fm: the 100 GeV jet is spent within the first steps. The cap spends it
    exactly: the jet ends at 0 (never below), the fluid got 100 GeV / 0.1 per unit eta, and the jet
    is inactive afterwards."""
    for medium in ("local", "undisturbed"):
        sim = bjorken_box(jet(dEdl0=3000.0, medium_entropy=medium), dt=0.01)
        sim.advance(0.7)
        c = sim.conservation()
        assert 0.0 <= c["jet_energy"][0] < 1e-12
        assert c["deposited_energy"] == pytest.approx(1000.0, rel=1e-12)
        h = sim.source_history()
        assert np.all(h["energy"] >= 0.0)
        assert h["active"][-1] == 0


def test_config_key_and_errors() -> None:
    from relsph.config import ConfigError, config_from_dict

    base = {
        "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 2.0},
        "time": {"tau_end": 1.1},
        "sources": [{"type": "dijet", "medium_entropy": "undisturbed"}],
    }  # fmt: skip
    assert config_from_dict(base).sources[0].medium_entropy == "undisturbed"
    base["sources"][0]["medium_entropy"] = "ahead"
    with pytest.raises(ConfigError, match=r"sources\.0\.dijet\.medium_entropy|sources\[0\]\.medium_entropy"):
        config_from_dict(base)
    with pytest.raises(_core.EngineError, match=r"sources\[0\]\.medium_entropy must be local or undisturbed, got 'x'"):
        bjorken_box(jet(medium_entropy="x"))
