"""The tests' helper hydro_run.engine_settings: engine Settings from nested dicts, a misspelt
field an error naming it."""

from __future__ import annotations

from typing import Any

import pytest
from hydro_run import engine_settings

from relsph import _core


def test_sets_top_level_and_nested_fields_and_keeps_the_defaults() -> None:
    s = engine_settings(dimension=2, coordinates="cartesian", tau0=0.0, threads=1,
                        sph={"h": 0.2, "shock_capturing": {"alpha": 0.5}}, time={"dt": 0.01},
                        hydro={"charges": ["B"], "shear": {"model": "constant", "eta_over_s": 0.25},
                               "diffusion": {"kappa_over_T2": [1.5] + [0.0] * 8}})
    assert (s.dimension, s.coordinates, s.tau0, s.threads) == (2, "cartesian", 0.0, 1)
    assert (s.sph.h, s.sph.shock_capturing.alpha, s.time.dt) == (0.2, 0.5, 0.01)
    assert (s.hydro.shear.model, s.hydro.shear.eta_over_s, s.hydro.charges) == ("constant", 0.25, ["B"])
    assert list(s.hydro.diffusion.kappa_over_T2) == [1.5] + [0.0] * 8
    fresh = _core.Settings()
    assert s.sph.h_eta == fresh.sph.h_eta and s.sph.shock_capturing.beta == fresh.sph.shock_capturing.beta
    assert s.hydro.shear.tau_pi_coefficient == fresh.hydro.shear.tau_pi_coefficient
    assert s.time.integrator == fresh.time.integrator
    assert engine_settings().dimension == fresh.dimension


@pytest.mark.parametrize(("fields", "message"), [
    ({"dimenson": 2}, "the engine has no setting 'dimenson'"),
    ({"sph": {"hh": 0.2}}, "the engine has no setting 'sph.hh'"),
    ({"hydro": {"shear": {"eta_over_S": 0.2}}}, "the engine has no setting 'hydro.shear.eta_over_S'"),
    ({"sph": {"__class__": 1}}, "the engine has no setting 'sph.__class__'"),
    ({"sph": 0.2}, "'sph' is a section: give a dict of its fields"),
    ({"dimension": {"x": 1}}, "'dimension' is a field, not a section"),
    ({"time": {"dt": "small"}}, "'time.dt' cannot be 'small'"),
])
def test_a_bad_field_is_an_error_naming_it(fields: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=f"^engine_settings: {message}"):
        engine_settings(**fields)


def test_a_misspelt_field_is_an_error_even_where_the_object_takes_new_attributes(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The binding refuses new attributes today; the helper must not rely on it (a class built
    with pybind11's dynamic_attr would keep the misspelt name and run with the default)."""

    class Loose:  # a plain Python object takes any attribute
        def __init__(self) -> None:
            self.dimension = 1

    monkeypatch.setattr(_core, "Settings", Loose)
    assert engine_settings(dimension=3).dimension == 3
    with pytest.raises(ValueError, match="^engine_settings: the engine has no setting 'dimenson'$"):
        engine_settings(dimenson=3)
