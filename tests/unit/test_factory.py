"""The engine factory (cpp/src/factory.cpp): every built combination of dimension, coordinates,
viscosity and charges constructs and reports itself; the others are refused with one line that
names the combination and lists the built ones."""

from __future__ import annotations

import itertools
from typing import Any

import pytest
from hydro_run import engine_settings

from relsph import _core
from relsph.eos import make_eos

# (dimension, milne, viscous, charged) that the engine is built for (docs/architecture.md).
BUILT = {
    (d, True, v, c) for d in (1, 2, 3) for v in (False, True) for c in (False, True)
} | {
    (1, False, False, False), (2, False, False, False), (3, False, False, False),
    (1, False, False, True), (2, False, False, True),
    (1, False, True, False), (2, False, True, False), (3, False, True, False),
}
ALL = list(itertools.product((1, 2, 3), (True, False), (False, True), (False, True)))


def settings(dimension: int, milne: bool, viscous: bool, charged: bool) -> _core.Settings:
    hydro: dict[str, Any] = {"charges": ["B"]} if charged else {}
    if viscous:
        hydro["shear"] = {"model": "constant", "eta_over_s": 0.1}
    return engine_settings(dimension=dimension, coordinates="milne" if milne else "cartesian",
                           tau0=0.6 if milne else 0.0, hydro=hydro)


def make(s: _core.Settings, charged: bool) -> _core.Simulation:
    return _core.Simulation(s, make_eos("conformal")) if charged else _core.Simulation(s)


@pytest.mark.parametrize("dimension, milne, viscous, charged", ALL)
def test_combination_is_built_or_refused(dimension: int, milne: bool, viscous: bool, charged: bool) -> None:
    s = settings(dimension, milne, viscous, charged)
    if (dimension, milne, viscous, charged) in BUILT:
        sim = make(s, charged)
        assert (sim.dimension, sim.coordinates) == (dimension, s.coordinates)
    else:
        with pytest.raises(_core.EngineError) as err:
            make(s, charged)
        text = str(err.value)
        assert "\n" not in text
        what = f"({dimension}+1)D {s.coordinates} {'viscous' if viscous else 'ideal'} with"
        assert what in text and "is not built into this engine; built: " in text
        assert text.count("D ") == 1 + len(BUILT)


def test_bad_dimension_is_named() -> None:
    with pytest.raises(_core.EngineError, match="dimension must be 1, 2 or 3, got 4"):
        make(settings(4, True, False, False), False)
