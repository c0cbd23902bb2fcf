"""The engine settings table (python/relsph/schema.py) against both of its sides: the compiled
engine's nested Settings (cpp/include/relsph/settings.hpp) and the configuration models
(python/relsph/config.py), plus docs/config.md's unit column."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from pydantic import BaseModel

from relsph import _core, schema
from relsph.config import RunConfig, config_from_dict

DOC = (Path(__file__).resolve().parents[2] / "docs" / "config.md").read_text(encoding="utf-8")


def engine_leaves(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Every data attribute of a Settings object, by dotted path (sections descended into)."""
    out: dict[str, Any] = {}
    for name in dir(obj):
        if name.startswith("_"):
            continue
        value = getattr(obj, name)
        if callable(value):
            continue
        if type(value).__name__ in schema.SETTINGS_CLASSES:
            out.update(engine_leaves(value, f"{prefix}{name}."))
        else:
            out[prefix + name] = value
    return out


def get(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def test_every_engine_field_has_exactly_one_row() -> None:
    rows = [r.engine for r in schema.ENGINE_FIELDS]
    assert len(rows) == len(set(rows))
    assert sorted(rows) == sorted(engine_leaves(_core.Settings()))


def test_every_section_class_is_known() -> None:
    sections = {type(get(_core.Settings(), p.rstrip("."))).__name__ for p in schema.SETTINGS_CLASSES.values() if p}
    assert sections | {"Settings"} == set(schema.SETTINGS_CLASSES)


def model_field(model: type[BaseModel], dotted: str) -> Any:
    *path, name = dotted.split(".")
    for part in path:
        annotation = model.model_fields[part].annotation
        model = annotation if isinstance(annotation, type) and issubclass(annotation, BaseModel) else None
        assert model is not None, f"{dotted}: {part} is not a section"
    assert name in model.model_fields, dotted
    return model.model_fields[name]


@pytest.mark.parametrize("row", [r for r in schema.ENGINE_FIELDS if r.key], ids=lambda r: r.engine)
def test_key_exists_in_the_configuration(row: schema.EngineField) -> None:
    if row.key.startswith("initial_conditions."):
        from relsph.config import GubserIC, TrentoIC

        for model in (GubserIC, TrentoIC):
            assert row.key.split(".", 1)[1] in model.model_fields
        return
    field = model_field(RunConfig, row.key)
    # a null configuration value must have a meaning for the engine
    assert (field.default is None) <= (row.null is not None or bool(row.default_from)), row.key


def default_config() -> RunConfig:
    return config_from_dict({"initial_conditions": {"type": "gubser"}})


@pytest.mark.parametrize("row", [r for r in schema.ENGINE_FIELDS if not r.default_from], ids=lambda r: r.engine)
def test_engine_default_is_the_configuration_default(row: schema.EngineField) -> None:
    """No second default: a fresh engine Settings holds what the default configuration gives."""
    engine = get(_core.Settings(), row.engine)
    value = schema.config_value(default_config(), row)
    if value is None:  # null key, the engine's value is its documented 'unused' value
        assert row.null == "engine"
        return
    if isinstance(engine, float):
        assert engine == pytest.approx(float(value), rel=1e-12), row.engine
    else:
        assert engine == value, row.engine


def test_derived_defaults_follow_the_initial_conditions() -> None:
    cfg = config_from_dict({"initial_conditions": {"type": "gubser", "spacing": 0.07, "tau0": 1.3}})
    s = schema.make_settings(cfg, _core)
    assert (s.sph.h, s.tau0) == (pytest.approx(0.14), 1.3)
    cfg = config_from_dict({"dimension": 1, "coordinates": "milne",
                            "initial_conditions": {"type": "bjorken", "eta_max": 1.0, "spacing_eta": 0.1}})
    s = schema.make_settings(cfg, _core)
    assert s.sph.h_eta == pytest.approx(0.2) and s.sph.h == _core.Settings().sph.h  # no transverse axis: unused


def test_make_settings_writes_every_row() -> None:
    """A configuration with every mapped key away from its default reaches the engine unchanged."""
    cfg = config_from_dict({
        "dimension": 3, "coordinates": "cartesian", "threads": 2,
        "initial_conditions": {"type": "blob", "spacing": 0.5, "extent": 1.0, "tau0": 1.1},
        "sph": {"h": 0.9, "skin": 0.1, "gradient_correction": True, "gradient_deconvolution": True,
                "sort_particles": True},
        "time": {"dt": 0.01, "cfl": 0.3, "dt_max": 0.05, "integrator": "rk3", "relaxation_factor": 0.4,
                 "deformation_factor": 0.3, "tau_end": 1.2},
        "eos": {"type": "constant_cs2", "c": 3.0, "cs2": 0.2, "T_ref": 0.17},
        "hydro": {"shear": {"model": "constant", "eta_over_s": 0.2}, "bulk": {"model": "constant", "zeta_over_s": 0.1},
                  "regulator": {"max_inverse_reynolds": 2.0, "max_bulk_inverse_reynolds": 1.5}},
        "freezeout": {"energy_density": 0.3, "skip_dead": True, "stop_when_frozen": True},
    })
    s = schema.make_settings(cfg, _core)
    expected = {"dimension": 3, "threads": 2, "tau0": 1.1, "coordinates": "cartesian", "sph.h": 0.9, "sph.skin": 0.1,
                "sph.gradient_correction": True, "sph.gradient_deconvolution": True, "sph.sort_particles": True,
                "time.dt": 0.01, "time.cfl": 0.3, "time.dt_max": 0.05, "time.integrator": "rk3",
                "time.relaxation_factor": 0.4, "time.deformation_factor": 0.3, "eos.type": "constant_cs2",
                "eos.c": 3.0, "eos.cs2": 0.2, "eos.T_ref": 0.17, "hydro.shear.model": "constant",
                "hydro.shear.eta_over_s": 0.2, "hydro.bulk.model": "constant", "hydro.bulk.zeta_over_s": 0.1,
                "hydro.regulator.max_inverse_reynolds": 2.0,
                "hydro.regulator.max_bulk_inverse_reynolds": 1.5, "freezeout.criterion": "energy_density",
                "freezeout.value": 0.3, "freezeout.skip_dead": True, "freezeout.stop_when_frozen": True}
    for path, value in expected.items():
        assert get(s, path) == (pytest.approx(value) if isinstance(value, float) else value), path


def test_diffusion_matrix_and_charges() -> None:
    cfg = config_from_dict({
        "dimension": 1, "coordinates": "milne",
        "initial_conditions": {"type": "bjorken", "eta_max": 1.0, "spacing_eta": 0.1},
        "eos": {"type": "conformal_diagonal"},
        "hydro": {"charges": ["B", "Q"], "diffusion": {"model": "constant", "kappa_over_T2": 0.3,
                                                         "tau_coefficient": 2.0}},
    })
    s = schema.make_settings(cfg, _core)
    assert s.hydro.charges == ["B", "Q"] and s.hydro.diffusion.model == "constant"
    assert s.hydro.diffusion.kappa_over_T2 == [0.3, 0, 0, 0, 0.3, 0, 0, 0, 0.3]
    assert s.hydro.diffusion.tau_coefficient == 2.0


def documented_units() -> dict[str, str]:
    """The unit column of docs/config.md's key tables, by dotted key."""
    units: dict[str, str] = {}
    section = ""
    for line in DOC.splitlines():
        heading = re.match(r"^#{2,3} `([\w.]+)`", line)
        if heading:
            section = heading.group(1) + "."
        elif line.startswith("## Top level"):
            section = ""
        row = re.match(r"^\| `(\w+)` \| [^|]* \| ([^|]*) \|", line)
        if row and section is not None:
            units.setdefault(section + row.group(1), row.group(2).strip())
    return units


def normalised(unit: str) -> str:
    return "" if unit == "—" else unit


@pytest.mark.parametrize("row", [r for r in schema.ENGINE_FIELDS
                                 if r.key and not r.key.startswith("initial_conditions.")], ids=lambda r: r.engine)
def test_config_doc_gives_the_table_unit(row: schema.EngineField) -> None:
    units = documented_units()
    assert row.key in units, f"docs/config.md has no row for {row.key}"
    assert normalised(units[row.key]) == row.unit, row.key


def test_engine_api_lists_the_table() -> None:
    doc = (Path(__file__).resolve().parents[2] / "docs" / "engine_api.md").read_text(encoding="utf-8")
    assert schema.settings_table() in doc
