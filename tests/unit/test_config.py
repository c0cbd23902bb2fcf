"""Configuration loading: defaults, --set overrides, type switching, one-line errors, round trip."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from hydro_run import example_overrides

from relsph.config import (
    BULK_SECOND_ORDER,
    SHEAR_SECOND_ORDER,
    BjorkenIC,
    BlobIC,
    BulkCoefficients,
    BulkConfig,
    BufferConfig,
    FreeStreamingConfig,
    DiffusionConfig,
    DijetSource,
    FileSource,
    CcakeIC,
    Grid3dIC,
    TrentoIC,
    ConfigError,
    EoSConfig,
    FileIC,
    GubserIC,
    HydroConfig,
    LongitudinalIC,
    OutputConfig,
    RegulatorConfig,
    RunConfig,
    ShearCoefficients,
    ShearConfig,
    SoundWaveIC,
    SPHConfig,
    TimeConfig,
    apply_overrides,
    config_from_dict,
    load_config,
    yaml_load,
)

INPUT = Path(__file__).resolve().parents[2] / "input"
EXAMPLES = sorted(INPUT.glob("*.yaml"))


def gubser(**sections: Any) -> dict[str, Any]:
    """A minimal gubser config dict with the given sections merged in."""
    d: dict[str, Any] = {"initial_conditions": {"type": "gubser"}}
    for key, value in sections.items():
        if isinstance(value, dict) and isinstance(d.get(key), dict):
            d[key].update(value)
        else:
            d[key] = value
    return d


def write_yaml(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def error_of(data: dict[str, Any] | None = None, *, path: Path | None = None, overrides=()) -> str:
    with pytest.raises(ConfigError) as info:
        if path is not None:
            load_config(path, overrides)
        else:
            config_from_dict(data)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("relsph: config: ") or message.startswith("relsph: initial_conditions")
    return message


# ------------------------------------------------------------------------------ defaults


def test_gubser_defaults_resolved() -> None:
    cfg = config_from_dict(gubser())
    ic = cfg.initial_conditions
    assert isinstance(ic, GubserIC)
    assert (cfg.dimension, cfg.coordinates, cfg.threads) == (2, "milne", None)
    assert (ic.tau0, ic.spacing, ic.spacing_eta, ic.q, ic.T_hat, ic.extent) == (1.0, 0.05, None, 1.0, 1.2, 5.0)
    assert ic.viscous is False  # null -> false: shear is off
    assert cfg.sph.h == pytest.approx(0.1)  # 2 * spacing
    assert cfg.sph.h_eta is None  # no eta_s axis in (2+1)D Milne
    assert cfg.sph.skin == 0.05
    assert (cfg.time.tau_end, cfg.time.dt, cfg.time.cfl, cfg.time.dt_max, cfg.time.integrator) == (
        2.0,
        None,
        0.25,
        0.1,
        "rk2",
    )
    assert cfg.time.relaxation_factor == 0.5
    assert cfg.output.times == [2.0]  # null -> [tau_end]
    assert (cfg.output.file, cfg.output.progress) == ("relsph_output.h5", "auto")
    assert (cfg.eos.type, cfg.eos.c, cfg.eos.cs2, cfg.eos.T_ref) == ("conformal", 4.6332309550, None, 0.15)
    assert not cfg.hydro.viscous and cfg.viscous_initialisation() == "none"


@pytest.mark.parametrize(
    ("data", "cls", "tau0", "h", "h_eta"),
    [
        ({"dimension": 1, "initial_conditions": {"type": "bjorken"}}, BjorkenIC, 0.6, None, 0.1),
        ({"dimension": 1, "initial_conditions": {"type": "longitudinal"}}, LongitudinalIC, 1.0, None, 0.04),
        (
            {"dimension": 1, "coordinates": "cartesian", "initial_conditions": {"type": "sound_wave"}},
            SoundWaveIC,
            0.0,
            0.04,
            None,
        ),
        (
            {"dimension": 3, "coordinates": "cartesian", "initial_conditions": {"type": "blob"}},
            BlobIC,
            0.0,
            0.4,
            None,
        ),
    ],
)
def test_type_defaults(data: dict[str, Any], cls: type, tau0: float, h: float | None, h_eta: float | None) -> None:
    cfg = config_from_dict(data)
    assert isinstance(cfg.initial_conditions, cls)
    assert cfg.initial_conditions.tau0 == tau0
    assert cfg.sph.h == (pytest.approx(h) if h is not None else None)
    assert cfg.sph.h_eta == (pytest.approx(h_eta) if h_eta is not None else None)


def test_type_specific_defaults_values() -> None:
    b = config_from_dict({"dimension": 1, "initial_conditions": {"type": "bjorken"}}).initial_conditions
    assert (b.T0, b.eta_max, b.spacing_eta, b.spacing) == (0.5, 4.0, 0.05, None)
    lo = config_from_dict({"dimension": 1, "initial_conditions": {"type": "longitudinal"}}).initial_conditions
    assert (lo.a, lo.t0, lo.eta0, lo.e0, lo.eta_max, lo.spacing_eta) == (1.2, 1.0, 0.0, 10.0, 5.0, 0.02)
    sw = config_from_dict(
        {"dimension": 1, "coordinates": "cartesian", "initial_conditions": {"type": "sound_wave"}}
    ).initial_conditions
    assert (sw.background_energy_density, sw.amplitude, sw.width, sw.extent, sw.spacing) == (
        1.0,
        1e-3,
        0.5,
        10.0,
        0.02,
    )
    bl = config_from_dict(
        {"dimension": 2, "coordinates": "cartesian", "initial_conditions": {"type": "blob"}}
    ).initial_conditions
    assert (bl.energy_density, bl.radius, bl.extent, bl.energy_cutoff, bl.spacing) == (1.0, 1.0, 3.0, 1e-6, 0.2)
    assert bl.velocity == [0.0, 0.0]  # zeros of length `dimension`


def test_explicit_h_wins_and_h_follows_spacing() -> None:
    assert config_from_dict(gubser(sph={"h": 0.3})).sph.h == 0.3
    cfg = config_from_dict(gubser(initial_conditions={"spacing": 0.1}))
    assert cfg.sph.h == pytest.approx(0.2)


def test_output_times_sorted_and_end_appended() -> None:
    cfg = config_from_dict(gubser(output={"times": [2.0, 1.25, 1.5]}))
    assert cfg.output.times == [1.25, 1.5, 2.0]
    cfg = config_from_dict(gubser(output={"times": [1.5]}))
    assert cfg.output.times == [1.5, 2.0]  # the final state at tau_end is always written


@pytest.mark.parametrize("value", [True, "on"])
def test_progress_yaml_boolean_on(value: Any) -> None:
    assert config_from_dict(gubser(output={"progress": value})).output.progress == "on"


def test_progress_yaml_boolean_off(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("initial_conditions: {type: gubser}\noutput:\n  progress: off\n", encoding="utf-8")
    assert load_config(path).output.progress == "off"


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_load(path: Path, tmp_path: Path) -> None:
    cfg = load_config(path, example_overrides(path, tmp_path))
    assert cfg.output.times[-1] == cfg.time.tau_end
    transverse, eta = cfg.axes()
    assert (cfg.sph.h is not None) == transverse
    assert (cfg.sph.h_eta is not None) == eta


def test_example_values() -> None:
    g = load_config(INPUT / "gubser_ideal.yaml")
    assert (g.dimension, g.coordinates, g.initial_conditions.type) == (2, "milne", "gubser")
    assert (g.initial_conditions.tau0, g.initial_conditions.spacing, g.sph.h) == (1.0, 0.05, 0.1)
    assert (g.time.tau_end, g.output.times) == (2.0, [1.5, 2.0])
    b = load_config(INPUT / "bjorken_ideal.yaml")
    assert (b.initial_conditions.tau0, b.initial_conditions.T0, b.time.tau_end) == (0.6, 0.5, 6.0)
    assert b.output.times == [1.0, 3.0, 6.0]
    blob = load_config(INPUT / "blob_cartesian.yaml")
    assert (blob.dimension, blob.initial_conditions.velocity, blob.time.tau_end) == (3, [0.3, 0.0, 0.0], 1.0)


# ------------------------------------------------------------------------------ --set


def test_set_nested_scalar_and_list(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", gubser())
    cfg = load_config(
        path,
        [
            "output.times=[1.5,2.0]",
            "time.integrator=rk4",
            "sph.skin=0",
            "threads=3",
            "time.tau_end=2.0",
            "initial_conditions.q=2.5",
        ],
    )
    assert cfg.output.times == [1.5, 2.0]
    assert cfg.time.integrator == "rk4"
    assert cfg.sph.skin == 0.0
    assert cfg.threads == 3
    assert cfg.initial_conditions.q == 2.5


def test_set_creates_missing_sections(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", gubser())  # no time / eos sections at all
    cfg = load_config(path, ["time.dt=0.01", "eos.c=5.0", "output.file=x.h5"])
    assert (cfg.time.dt, cfg.eos.c, cfg.output.file) == (0.01, 5.0, "x.h5")


def test_set_null_restores_default(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", gubser(sph={"h": 0.5}))
    assert load_config(path, ["sph.h=null"]).sph.h == pytest.approx(0.1)


def test_exponent_floats_without_dot_are_numbers(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text(
        "dimension: 1\ncoordinates: cartesian\n"
        "initial_conditions: {type: sound_wave, amplitude: 1e-3, spacing: 2E-2}\n", encoding="utf-8"
    )
    cfg = load_config(path, ["time.dt=5e-3"])
    assert cfg.initial_conditions.amplitude == 1e-3
    assert cfg.initial_conditions.spacing == 0.02
    assert cfg.time.dt == 5e-3


def test_set_value_with_equals_sign_and_strings(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", gubser())
    assert load_config(path, ["output.file=a=b.h5"]).output.file == "a=b.h5"


def test_set_does_not_modify_input_dict() -> None:
    data = gubser(sph={"h": 0.5})
    out = apply_overrides(data, ["sph.h=0.7"])
    assert data["sph"]["h"] == 0.5 and out["sph"]["h"] == 0.7


def test_type_switch_via_set_uses_new_type_defaults() -> None:
    cfg = load_config(
        INPUT / "gubser_ideal.yaml",
        ["initial_conditions.T0=0.3", "initial_conditions.type=bjorken", "dimension=1"],
    )
    ic = cfg.initial_conditions
    assert isinstance(ic, BjorkenIC)
    # gubser's tau0 1.0 / spacing 0.05 from the file are dropped: bjorken's defaults apply
    assert (ic.tau0, ic.spacing_eta, ic.spacing, ic.eta_max) == (0.6, 0.05, None, 4.0)
    assert ic.T0 == 0.3  # an --set given before the switch still applies
    assert cfg.sph.h_eta == pytest.approx(0.1)


def test_type_switch_to_blob() -> None:
    cfg = load_config(
        INPUT / "gubser_ideal.yaml",
        ["initial_conditions.type=blob", "coordinates=cartesian", "initial_conditions.velocity=[0.1,0.2]"],
    )
    ic = cfg.initial_conditions
    assert isinstance(ic, BlobIC)
    assert (ic.tau0, ic.spacing, ic.velocity) == (0.0, 0.2, [0.1, 0.2])


def test_type_set_to_same_type_keeps_file_values() -> None:
    cfg = load_config(INPUT / "gubser_ideal.yaml", ["initial_conditions.type=gubser"])
    assert cfg.initial_conditions.extent == 5.0 and cfg.output.times == [1.5, 2.0]


def test_type_switch_geometry_error_names_type() -> None:
    msg = error_of(path=INPUT / "gubser_ideal.yaml", overrides=["initial_conditions.type=bjorken"])
    assert msg == (
        "relsph: config: initial_conditions.type bjorken requires dimension 1, coordinates milne, "
        "got dimension 2, coordinates milne"
    )


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("time.dtt=1", "relsph: config: unknown key time.dtt"),
        ("foo=1", "relsph: config: unknown key foo"),
        ("foo.bar.baz=1", "relsph: config: unknown key foo"),
        ("initial_conditions.T0=0.4", "relsph: config: unknown key initial_conditions.T0"),
        ("time.dt.x=1", "relsph: config: --set time.dt.x: time.dt is not a mapping"),
        ("time.integrator", "relsph: config: --set expects key=value, got 'time.integrator'"),
        ("=3", "relsph: config: --set expects key=value, got '=3'"),
        ("time..dt=3", "relsph: config: --set 'time..dt': malformed key 'time..dt'"),
        ("time.integrator=rk5", "relsph: config: time.integrator must be one of rk2, rk3, rk4, got 'rk5'"),
    ],
)
def test_set_errors(tmp_path: Path, override: str, expected: str) -> None:
    path = write_yaml(tmp_path / "c.yaml", gubser(time={"dt": 0.01}))
    assert error_of(path=path, overrides=[override]) == expected


def test_set_unparsable_yaml_value(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", gubser())
    msg = error_of(path=path, overrides=["output.times=[1.5,"])
    assert msg.startswith("relsph: config: --set output.times: cannot parse value '[1.5,' as YAML")


# ------------------------------------------------------------------------------ errors


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        (gubser(time={"dtt": 0.1}), "relsph: config: unknown key time.dtt"),
        (gubser(colour="red"), "relsph: config: unknown key colour"),
        (gubser(initial_conditions={"T0": 0.5}), "relsph: config: unknown key initial_conditions.T0"),
        (gubser(sph={"h": -0.1}), "relsph: config: sph.h must be > 0, got -0.1"),
        (gubser(sph={"h": 0}), "relsph: config: sph.h must be > 0, got 0"),
        (gubser(sph={"h": "abc"}), "relsph: config: sph.h must be a number, got 'abc'"),
        (gubser(sph={"h": "0.1"}), "relsph: config: sph.h must be a number, got '0.1'"),
        (gubser(sph={"h": float("nan")}), "relsph: config: sph.h must be a finite number, got nan"),
        (gubser(sph={"skin": -0.5}), "relsph: config: sph.skin must be >= 0, got -0.5"),
        (gubser(sph=[1, 2]), "relsph: config: sph must be a mapping, got a list"),
        (gubser(time={"integrator": "rk5"}), "relsph: config: time.integrator must be one of rk2, rk3, rk4, got 'rk5'"),
        (gubser(time={"cfl": 1.5}), "relsph: config: time.cfl must be <= 1, got 1.5"),
        (gubser(time={"dt": 0.0}), "relsph: config: time.dt must be > 0, got 0"),
        (gubser(time={"dt_max": True}), "relsph: config: time.dt_max must be a number, got true"),
        (gubser(threads=0), "relsph: config: threads must be >= 1, got 0"),
        (gubser(threads=2.5), "relsph: config: threads must be an integer, got 2.5"),
        (gubser(dimension=4), "relsph: config: dimension must be one of 1, 2, 3, got 4"),
        (gubser(coordinates="polar"), "relsph: config: coordinates must be one of milne, cartesian, got 'polar'"),
        (gubser(eos={"type": "hotqcd"}), "relsph: config: eos.type must be one of conformal, constant_cs2, conformal_diagonal, tanh_conformal, lattice, got 'hotqcd'"),
        (gubser(eos={"c": -1.0}), "relsph: config: eos.c must be > 0, got -1"),
        (gubser(output={"progress": "maybe"}), "relsph: config: output.progress must be one of auto, on, off, got 'maybe'"),
        (gubser(output={"times": 1.5}), "relsph: config: output.times must be a list, got 1.5"),
        (gubser(output={"times": []}), "relsph: config: output.times must not be empty (use null for [time.tau_end])"),
        (gubser(output={"times": [1.5, "x"]}), "relsph: config: output.times[1] must be a number, got 'x'"),
        (
            gubser(output={"times": [0.5, 1.5]}),
            "relsph: config: output.times entries must lie in (tau0, tau_end] = (1, 2], got 0.5",
        ),
        (
            gubser(output={"times": [1.0]}),
            "relsph: config: output.times entries must lie in (tau0, tau_end] = (1, 2], got 1",
        ),
        (
            gubser(output={"times": [1.5, 2.5]}),
            "relsph: config: output.times entries must lie in (tau0, tau_end] = (1, 2], got 2.5",
        ),
        (gubser(output={"times": [1.5, 1.5]}), "relsph: config: output.times has a duplicate entry 1.5"),
        (
            gubser(time={"tau_end": 0.5}),
            "relsph: config: time.tau_end must be > initial_conditions.tau0 (1), got 0.5",
        ),
        ({}, "relsph: config: missing required key initial_conditions"),
        (
            {"initial_conditions": {}},
            "relsph: config: initial_conditions.type is required "
            "(one of bjorken, gubser, longitudinal, sound_wave, blob, file, trento, ccake, grid3d)",
        ),
        (
            {"initial_conditions": {"type": "hydro"}},
            "relsph: config: initial_conditions.type must be one of bjorken, gubser, longitudinal, "
            "sound_wave, blob, file, trento, ccake, grid3d, got 'hydro'",
        ),
        (
            gubser(initial_conditions={"q": -1}),
            "relsph: config: initial_conditions.q must be > 0, got -1",
        ),
        (
            gubser(initial_conditions={"tau0": 0.0}),
            "relsph: config: initial_conditions.tau0 must be > 0, got 0",
        ),
        (
            gubser(initial_conditions={"spacing_eta": 0.1}),
            "relsph: config: initial_conditions.spacing_eta is not used by type gubser (no eta_s axis); remove it",
        ),
        (
            gubser(initial_conditions={"spacing": 6.0}),
            "relsph: config: initial_conditions.spacing must be < initial_conditions.extent (5), got 6",
        ),
        (
            gubser(initial_conditions={"spacing": None}),
            "relsph: config: initial_conditions.spacing must be a number for type gubser",
        ),
        (
            {"dimension": 1, "initial_conditions": {"type": "bjorken", "spacing": 0.1}},
            "relsph: config: initial_conditions.spacing is not used by type bjorken (no x, y axes); remove it",
        ),
        (
            {"dimension": 3, "coordinates": "milne", "initial_conditions": {"type": "gubser"}},
            "relsph: config: initial_conditions.type gubser requires dimension 2, coordinates milne, "
            "got dimension 3, coordinates milne",
        ),
        (
            {"dimension": 1, "coordinates": "milne", "initial_conditions": {"type": "sound_wave"}},
            "relsph: config: initial_conditions.type sound_wave requires dimension 1, coordinates cartesian, "
            "got dimension 1, coordinates milne",
        ),
        (
            {"dimension": 2, "coordinates": "milne", "initial_conditions": {"type": "blob"}},
            "relsph: config: initial_conditions.type blob requires coordinates cartesian, "
            "got dimension 2, coordinates milne",
        ),
        (
            {"dimension": 2, "coordinates": "cartesian", "initial_conditions": {"type": "blob", "velocity": [0.1]}},
            "relsph: config: initial_conditions.velocity must have 2 components (dimension 2), got 1",
        ),
        (
            {"dimension": 2, "coordinates": "cartesian", "initial_conditions": {"type": "blob", "velocity": [0.8, 0.6]}},
            "relsph: config: initial_conditions.velocity must have |v| < 1, got |v| = 1",
        ),
        (
            {"dimension": 1, "coordinates": "cartesian", "initial_conditions": {"type": "sound_wave", "amplitude": 1.0}},
            "relsph: config: initial_conditions.amplitude must be < 1, got 1",
        ),
        (
            {"dimension": 1, "initial_conditions": {"type": "file"}},
            "relsph: config: missing required key initial_conditions.path",
        ),
        (
            {"dimension": 1, "initial_conditions": {"type": "file", "path": "x.h5", "field": "pressure"}},
            "relsph: config: initial_conditions.field must be one of energy_density, entropy_density, "
            "got 'pressure'",
        ),
    ],
)
def test_one_line_errors(data: dict[str, Any], expected: str) -> None:
    assert error_of(data) == expected


def test_several_errors_joined_on_one_line() -> None:
    msg = error_of(gubser(sph={"h": -1, "skin": -1}))
    assert msg == "relsph: config: sph.h must be > 0, got -1; sph.skin must be >= 0, got -1"


def test_missing_config_file(tmp_path: Path) -> None:
    missing = tmp_path / "foo.yaml"
    assert error_of(path=missing) == f"relsph: config: file not found: {missing}"


def test_config_is_a_directory(tmp_path: Path) -> None:
    assert error_of(path=tmp_path) == f"relsph: config: not a file: {tmp_path}"


def test_invalid_yaml_names_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("initial_conditions:\n  type: gubser\n  q: [1, 2\n", encoding="utf-8")
    msg = error_of(path=path)
    assert msg.startswith(f"relsph: config: {path}: line ")


def test_top_level_not_a_mapping(tmp_path: Path) -> None:
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n", encoding="utf-8")
    assert error_of(path=path) == f"relsph: config: {path}: the top level must be a mapping of keys, got a list"


# ------------------------------------------------------------------------------ file type


def write_grid(path: Path, dx: float = 0.1, dy: float = 0.2) -> Path:
    x = np.arange(-5, 6) * dx
    y = np.arange(-3, 4) * dy
    X, Y = np.meshgrid(x, y, indexing="ij")
    np.savez(path, x=x, y=y, energy_density=np.exp(-(X**2 + Y**2)))
    return path


def test_file_missing_names_key_and_path(tmp_path: Path) -> None:
    cfg_path = write_yaml(
        tmp_path / "c.yaml", {"initial_conditions": {"type": "file", "path": "profiles/nope.npz"}}
    )
    msg = error_of(path=cfg_path)
    assert msg == f"relsph: config: initial_conditions.path: file not found: {tmp_path / 'profiles' / 'nope.npz'}"


@pytest.mark.parametrize("key", ["spacing", "spacing_eta"])
def test_file_rejects_spacing(tmp_path: Path, key: str) -> None:
    grid = write_grid(tmp_path / "g.npz")
    msg = error_of({"initial_conditions": {"type": "file", "path": str(grid), key: 0.1}})
    assert msg == (
        f"relsph: config: initial_conditions.{key} must be null for type file "
        "(the grid spacing comes from the file's axes)"
    )


def test_file_path_relative_to_config_and_h_from_grid(tmp_path: Path) -> None:
    (tmp_path / "profiles").mkdir()
    grid = write_grid(tmp_path / "profiles" / "g.npz", dx=0.1, dy=0.2)
    cfg_path = write_yaml(tmp_path / "c.yaml", {"initial_conditions": {"type": "file", "path": "profiles/g.npz"}})
    cfg = load_config(cfg_path)
    ic = cfg.initial_conditions
    assert isinstance(ic, FileIC)
    assert Path(ic.path) == grid.resolve()
    assert (ic.tau0, ic.field, ic.energy_cutoff) == (0.6, None, 1e-4)
    assert cfg.sph.h == pytest.approx(0.4)  # 2 * the larger transverse spacing
    assert cfg.sph.h_eta is None


def test_file_with_wrong_axes_is_a_load_error(tmp_path: Path) -> None:
    grid = write_grid(tmp_path / "g.npz")
    with pytest.raises(ConfigError) as info:
        config_from_dict({"dimension": 1, "initial_conditions": {"type": "file", "path": str(grid)}})
    msg = str(info.value)
    assert msg.startswith("relsph: initial_conditions") and str(grid) in msg and "\n" not in msg


# ------------------------------------------------------------------------------ round trip


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_resolved_yaml_round_trips(path: Path, tmp_path: Path) -> None:
    cfg = load_config(path, example_overrides(path, tmp_path))
    text = cfg.resolved_yaml()
    data = yaml.safe_load(text)
    # every key is written out, derived values as numbers
    assert set(data) == set(RunConfig.model_fields)
    assert set(data["time"]) == {"tau_end", "dt", "cfl", "dt_max", "integrator", "relaxation_factor", "deformation_factor"}
    assert set(data["hydro"]) == {"charges", "diffusion", "shear", "bulk", "initial", "navier_stokes_bound", "max_knudsen", "regulator"}
    # the second-order coefficients are written out as numbers
    assert all(v is not None for v in data["hydro"]["shear"]["coefficients"].values())
    assert all(v is not None for v in data["hydro"]["bulk"]["coefficients"].values())
    assert data["output"]["times"] == cfg.output.times
    assert config_from_dict(data) == cfg
    assert config_from_dict(data).resolved_yaml() == text


def test_resolved_yaml_has_numbers_for_h() -> None:
    data = yaml.safe_load(config_from_dict(gubser()).resolved_yaml())
    assert data["sph"]["h"] == pytest.approx(0.1)
    assert data["initial_conditions"]["type"] == "gubser"
    assert list(data["initial_conditions"])[0] == "type"


def test_resolved_yaml_round_trips_file_type(tmp_path: Path) -> None:
    grid = write_grid(tmp_path / "g.npz")
    cfg = config_from_dict({"initial_conditions": {"type": "file", "path": str(grid)}})
    back = config_from_dict(yaml.safe_load(cfg.resolved_yaml()))
    assert back == cfg and back.sph.h == pytest.approx(0.4)


@settings(max_examples=60)
@given(
    spacing=st.floats(0.01, 1.0),
    h=st.one_of(st.none(), st.floats(0.01, 2.0)),
    tau_end=st.floats(1.01, 50.0),
    fractions=st.lists(st.floats(0.01, 1.0), min_size=1, max_size=5, unique=True),
    integrator=st.sampled_from(["rk2", "rk3", "rk4"]),
    dt=st.one_of(st.none(), st.floats(1e-4, 0.5)),
)
def test_round_trip_property(
    spacing: float, h: float | None, tau_end: float, fractions: list[float], integrator: str, dt: float | None
) -> None:
    times = sorted({1.0 + f * (tau_end - 1.0) for f in fractions})
    cfg = config_from_dict(
        {
            "initial_conditions": {"type": "gubser", "spacing": spacing},
            "sph": {"h": h},
            "time": {"tau_end": tau_end, "integrator": integrator, "dt": dt},
            "output": {"times": times},
        }
    )
    assert cfg.sph.h == (h if h is not None else 2 * spacing)
    assert cfg.output.times[-1] == tau_end
    assert config_from_dict(yaml.safe_load(cfg.resolved_yaml())) == cfg


# ------------------------------------------------------------------------------ docs


DOC = (Path(__file__).resolve().parents[2] / "docs" / "config.md").read_text(encoding="utf-8")


def doc_section(heading: str) -> str:
    start = DOC.index(heading)
    ends = [i for i in (DOC.find("\n## ", start + 1), DOC.find("\n### ", start + 1)) if i != -1]
    return DOC[start : min(ends) if ends else len(DOC)]


def documented_defaults(section: str) -> dict[str, Any]:
    rows = re.findall(r"^\| `(\w+)` \| `([^`]*)` \|", section, flags=re.MULTILINE)
    # a bare `off` in the docs is the string "off" (YAML 1.1 would read false), as the loader takes it
    return {key: "off" if text == "off" else yaml_load(text) for key, text in rows}


@pytest.mark.parametrize(
    ("heading", "model"),
    [
        ("## `sph`", SPHConfig),
        ("## `time`", TimeConfig),
        ("## `output`", OutputConfig),
        ("## `eos`", EoSConfig),
        ("## `hydro`", HydroConfig),
        ("### `hydro.shear`", ShearConfig),
        ("### `hydro.shear.coefficients`", ShearCoefficients),
        ("### `hydro.bulk`", BulkConfig),
        ("### `hydro.bulk.coefficients`", BulkCoefficients),
        ("### `hydro.regulator`", RegulatorConfig),
        ("### `hydro.diffusion`", DiffusionConfig),
        ("### `type: bjorken`", BjorkenIC),
        ("### `type: gubser`", GubserIC),
        ("### `type: longitudinal`", LongitudinalIC),
        ("### `type: sound_wave`", SoundWaveIC),
        ("### `type: blob`", BlobIC),
        ("### `type: file`", FileIC),
        ("### `type: trento`", TrentoIC),
        ("### `type: ccake`", CcakeIC),
        ("### `type: grid3d`", Grid3dIC),
        ("### `buffer`", BufferConfig),
        ("### `free_streaming`", FreeStreamingConfig),
        ("### `type: dijet`", DijetSource),
        ("### `type: file` — deposits", FileSource),
    ],
)
def test_docs_list_every_key_with_its_default(heading: str, model: Any) -> None:
    section = doc_section(heading)
    documented = documented_defaults(section)
    for name, field in model.model_fields.items():
        if name == "type":
            continue
        if name in ("spacing", "spacing_eta") and field.default is None:
            continue  # unused axis for this type (or file: must be null), documented in prose
        assert f"`{name}`" in section, f"{heading}: key {name} is not documented"
        if name in documented:
            default = field.default_factory() if field.default_factory is not None else field.default
            assert documented[name] == default, f"{heading}: default of {name}"
    assert set(documented) <= set(model.model_fields), f"{heading}: documents unknown keys"


def test_docs_top_level_keys() -> None:
    section = doc_section("## Top level")
    for name in RunConfig.model_fields:
        assert f"| `{name}` |" in section
    assert documented_defaults(section) == {"dimension": 2, "coordinates": "milne", "threads": None, "sources": []}


def test_docs_coefficient_sets_match_the_tables() -> None:
    """The dnmr / israel-stewart values quoted in docs/config.md are those the loader fills in."""
    for heading, table in (
        ("### `hydro.shear.coefficients`", SHEAR_SECOND_ORDER),
        ("### `hydro.bulk.coefficients`", BULK_SECOND_ORDER),
    ):
        section = doc_section(heading)
        for name in table["dnmr"]:
            row = re.search(rf"^\| `{name}` \|.*\|[ \t]*(.*?)[ \t]*\|$", section, flags=re.MULTILINE)
            assert row is not None, name
            text = row.group(1)
            for set_name, values in table.items():
                quoted = re.search(rf"{set_name} (`?)([^,;`]+)\1", text)
                assert quoted is not None, (name, set_name, text)
                value = quoted.group(2).strip()
                expected = values[name]
                if isinstance(expected, bool):
                    assert value == ("true" if expected else "false"), (name, set_name)
                else:
                    num, _, den = value.partition("/")
                    assert float(num) / (float(den) if den else 1.0) == pytest.approx(expected, rel=1e-15, abs=0.0), (
                        name,
                        set_name,
                    )


# ------------------------------------------------------------------------------ hydro (viscosity)


def bjorken(**sections: Any) -> dict[str, Any]:
    d: dict[str, Any] = {"dimension": 1, "initial_conditions": {"type": "bjorken"}}
    d.update(sections)
    return d


SHEAR_IS = {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"}
CS2_EOS = {"type": "constant_cs2", "cs2": 0.2}


def test_hydro_defaults_resolved() -> None:
    h = config_from_dict(gubser()).hydro
    assert (h.shear.model, h.bulk.model, h.initial) == ("off", "off", "auto")
    assert (h.shear.eta_over_s, h.shear.T_kink, h.shear.slope_low, h.shear.slope_high) == (0.08, 0.154, 0.0, 0.0)
    assert (h.shear.eta_definition, h.shear.tau_pi_coefficient, h.shear.second_order) == ("entropy", 5.0, "dnmr")
    assert h.shear.coefficients.model_dump() == {
        "delta_pipi": 4 / 3, "tau_pipi": 10 / 7, "lambda_piPi": 6 / 5, "phi6": 0.0, "phi7": 9 / 70, "vorticity": True,
    }
    b = h.bulk
    assert (b.zeta_over_s, b.power, b.T_peak, b.width, b.skew, b.tau_Pi_coefficient, b.tau_Pi_min) == (
        0.0, 2.0, 0.165, 0.01, 0.0, 1 / 15, 0.0,
    )
    assert b.coefficients.model_dump() == {"delta_PiPi": 2 / 3, "lambda_Pipi": 8 / 5, "phi1": 0.0, "phi3": 0.0}
    assert (h.regulator.max_inverse_reynolds, h.regulator.max_bulk_inverse_reynolds) == (None, None)


def test_israel_stewart_and_overrides() -> None:
    h = config_from_dict(bjorken(hydro={"shear": SHEAR_IS, "bulk": {"model": "constant", "zeta_over_s": 0.1,
                                                                   "second_order": "israel-stewart"}}, eos=CS2_EOS)).hydro
    assert h.shear.coefficients.model_dump() == {
        "delta_pipi": 4 / 3, "tau_pipi": 0.0, "lambda_piPi": 0.0, "phi6": 0.0, "phi7": 0.0, "vorticity": False,
    }
    assert h.bulk.coefficients.model_dump() == {"delta_PiPi": 2 / 3, "lambda_Pipi": 0.0, "phi1": 0.0, "phi3": 0.0}
    # an explicit coefficient overrides the set's value, the others follow the set
    c = config_from_dict(bjorken(hydro={"shear": {"model": "constant", "coefficients": {"phi7": 0.0}}})).hydro.shear.coefficients
    assert (c.phi7, c.tau_pipi, c.vorticity) == (0.0, 10 / 7, True)
    custom = {"delta_pipi": 1.0, "tau_pipi": 0.5, "lambda_piPi": 0.0, "phi6": 0.1, "phi7": -0.2, "vorticity": False}
    c = config_from_dict(bjorken(hydro={"shear": {"model": "constant", "second_order": "custom", "coefficients": custom}}))
    assert c.hydro.shear.coefficients.model_dump() == custom


def test_hydro_yaml_bare_off_and_set(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("dimension: 1\ninitial_conditions: {type: bjorken}\nhydro:\n  shear: {model: off}\n  bulk: {model: off}\n", encoding="utf-8")
    cfg = load_config(path)
    assert (cfg.hydro.shear.model, cfg.hydro.bulk.model) == ("off", "off")
    cfg = load_config(path, ["hydro.shear.model=constant", "hydro.shear.eta_over_s=0.2", "time.relaxation_factor=0.25"])
    assert (cfg.hydro.shear.model, cfg.hydro.shear.eta_over_s, cfg.time.relaxation_factor) == ("constant", 0.2, 0.25)
    assert cfg.viscous_initialisation() == "navier_stokes"


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        (bjorken(hydro={"shear": {"model": "on"}}), "hydro.shear.model must be one of off, constant, piecewise, got 'on'"),
        (bjorken(hydro={"shear": {"model": True}}), "hydro.shear.model must be one of off, constant, piecewise, got true"),
        (bjorken(hydro={"shear": {"modle": "constant"}}), "unknown key hydro.shear.modle"),
        (bjorken(hydro={"viscosity": 1}), "unknown key hydro.viscosity"),
        (bjorken(hydro={"shear": {"coefficients": {"phi8": 1}}}), "unknown key hydro.shear.coefficients.phi8"),
        (bjorken(hydro={"shear": {"eta_over_s": -0.1}}), "hydro.shear.eta_over_s must be >= 0, got -0.1"),
        (
            bjorken(hydro={"shear": {"model": "constant", "eta_over_s": 0}}),
            "hydro.shear.eta_over_s must be > 0 with hydro.shear.model constant (tau_pi = C eta/(e+P) would "
            "vanish); use model off for an ideal fluid",
        ),
        (bjorken(hydro={"shear": {"tau_pi_coefficient": 0}}), "hydro.shear.tau_pi_coefficient must be > 0, got 0"),
        (bjorken(hydro={"shear": {"T_kink": -1}}), "hydro.shear.T_kink must be > 0, got -1"),
        (
            bjorken(hydro={"shear": {"eta_definition": "s"}}),
            "hydro.shear.eta_definition must be one of entropy, enthalpy, got 's'",
        ),
        (
            bjorken(hydro={"shear": {"second_order": "mis"}}),
            "hydro.shear.second_order must be one of dnmr, israel-stewart, custom, got 'mis'",
        ),
        (
            bjorken(hydro={"shear": {"second_order": "custom", "coefficients": {"delta_pipi": 1.0, "phi6": 0.0}}}),
            "hydro.shear.second_order custom needs every coefficient given; missing "
            "hydro.shear.coefficients.tau_pipi, hydro.shear.coefficients.lambda_piPi, "
            "hydro.shear.coefficients.phi7, hydro.shear.coefficients.vorticity",
        ),
        (
            bjorken(hydro={"shear": {"coefficients": {"tau_pipi": -1}}}),
            "hydro.shear.coefficients.tau_pipi must be >= 0, got -1",
        ),
        (
            bjorken(hydro={"shear": {"coefficients": {"vorticity": "yes"}}}),
            "hydro.shear.coefficients.vorticity must be true or false, got 'yes'",
        ),
        (
            bjorken(hydro={"bulk": {"model": "lorentzian"}}),
            "hydro.bulk.model must be one of off, constant, cs2_dependent, peaked, got 'lorentzian'",
        ),
        (bjorken(hydro={"bulk": {"skew": 1}}), "hydro.bulk.skew must be < 1, got 1"),
        (bjorken(hydro={"bulk": {"width": 0}}), "hydro.bulk.width must be > 0, got 0"),
        (bjorken(hydro={"bulk": {"power": -2}}), "hydro.bulk.power must be > 0, got -2"),
        (bjorken(hydro={"bulk": {"tau_Pi_min": -1}}), "hydro.bulk.tau_Pi_min must be >= 0, got -1"),
        (
            bjorken(hydro={"bulk": {"model": "constant"}}, eos=CS2_EOS),
            "hydro.bulk.zeta_over_s must be > 0 with hydro.bulk.model constant (tau_Pi would vanish); use "
            "model off for no bulk viscosity",
        ),
        (
            bjorken(hydro={"bulk": {"model": "cs2_dependent", "zeta_over_s": 1.67552}}),
            "hydro.bulk.model cs2_dependent needs eos.type constant_cs2 with eos.cs2 < 1/3, got eos.type "
            "conformal: a conformal fluid has no bulk viscosity (cs2_dependent gives zeta = 0 exactly, and "
            "tau_Pi = C zeta/((1/3 - c_s^2)^2 (e+P)) diverges)",
        ),
        (
            bjorken(hydro={"bulk": {"model": "constant", "zeta_over_s": 0.1}}, eos={"type": "constant_cs2", "cs2": 1 / 3}),
            "hydro.bulk.model constant needs eos.type constant_cs2 with eos.cs2 < 1/3, got eos.cs2 = 1/3: a "
            "conformal fluid has no bulk viscosity (cs2_dependent gives zeta = 0 exactly, and tau_Pi = C "
            "zeta/((1/3 - c_s^2)^2 (e+P)) diverges)",
        ),
        (
            bjorken(hydro={"initial": "navier_stokes"}),
            "hydro.initial navier_stokes needs viscosity: set hydro.shear.model or hydro.bulk.model (both are off)",
        ),
        (
            bjorken(hydro={"initial": "analytic", "shear": SHEAR_IS}),
            "hydro.initial analytic: initial_conditions.type bjorken provides no analytic viscous state (only "
            "gubser with initial_conditions.viscous true does); use auto, zero or navier_stokes",
        ),
        (
            bjorken(hydro={"initial": "exact"}),
            "hydro.initial must be one of auto, zero, navier_stokes, analytic, got 'exact'",
        ),
        (
            bjorken(hydro={"regulator": {"max_inverse_reynolds": 0}}),
            "hydro.regulator.max_inverse_reynolds must be > 0, got 0",
        ),
        (
            bjorken(hydro={"regulator": {"max_inverse_reynolds": 0.5}}),
            "hydro.regulator.max_inverse_reynolds bounds the shear stress: it needs hydro.shear.model constant "
            "or piecewise (shear is off); remove it",
        ),
        (
            bjorken(hydro={"shear": SHEAR_IS, "regulator": {"max_bulk_inverse_reynolds": 0.5}}),
            "hydro.regulator.max_bulk_inverse_reynolds bounds the bulk pressure: it needs a hydro.bulk.model "
            "(bulk is off); remove it",
        ),
        (gubser(time={"relaxation_factor": 0}), "time.relaxation_factor must be > 0, got 0"),
        (gubser(time={"relaxation_factor": 1.5}), "time.relaxation_factor must be <= 1, got 1.5"),
        (bjorken(eos={"type": "constant_cs2"}), "eos.cs2 must be a number for eos.type constant_cs2"),
        (bjorken(eos={"type": "constant_cs2", "cs2": 0.5}), "eos.cs2 must be in (0, 1/3], got 0.5"),
        (bjorken(eos={"type": "constant_cs2", "cs2": 0}), "eos.cs2 must be in (0, 1/3], got 0"),
        (bjorken(eos={"type": "constant_cs2", "cs2": "0.2"}), "eos.cs2 must be a number, got '0.2'"),
        (
            bjorken(eos={"cs2": 0.2}),
            "eos.cs2 is not used by eos.type conformal (c_s^2 = 1/3); remove it or use eos.type constant_cs2",
        ),
        (bjorken(eos={"type": "constant_cs2", "cs2": 0.2, "T_ref": 0}), "eos.T_ref must be > 0, got 0"),
        (
            gubser(eos=CS2_EOS),
            "initial_conditions.type gubser is a solution for eos.type conformal only, got eos.type constant_cs2",
        ),
        (
            {"dimension": 1, "initial_conditions": {"type": "longitudinal"}, "eos": CS2_EOS},
            "initial_conditions.type longitudinal is a solution for eos.type conformal only, got eos.type "
            "constant_cs2",
        ),
    ],
)
def test_hydro_one_line_errors(data: dict[str, Any], expected: str) -> None:
    assert error_of(data) == "relsph: config: " + expected


def test_viscous_gubser_resolution() -> None:
    # null -> true with shear on, written out resolved; the state then starts analytic
    cfg = config_from_dict(gubser(hydro={"shear": SHEAR_IS}))
    assert cfg.initial_conditions.viscous is True
    assert cfg.provides_viscous_initial_state() and cfg.viscous_initialisation() == "analytic"
    assert yaml.safe_load(cfg.resolved_yaml())["initial_conditions"]["viscous"] is True
    # false: the ideal profile, pi from Navier-Stokes (auto) or as asked
    cfg = config_from_dict(gubser(initial_conditions={"viscous": False}, hydro={"shear": {"model": "constant"}}))
    assert cfg.viscous_initialisation() == "navier_stokes"
    cfg = config_from_dict(gubser(initial_conditions={"viscous": False}, hydro={"shear": SHEAR_IS, "initial": "zero"}))
    assert cfg.viscous_initialisation() == "zero"
    # custom with the Israel-Stewart values is the same solution (vorticity irrelevant)
    custom = {"delta_pipi": 4 / 3, "tau_pipi": 0.0, "lambda_piPi": 0.5, "phi6": 0.0, "phi7": 0.0, "vorticity": True}
    cfg = config_from_dict(gubser(hydro={"shear": {"model": "constant", "second_order": "custom", "coefficients": custom}}))
    assert cfg.initial_conditions.viscous is True


@pytest.mark.parametrize(
    ("shear", "fragment"),
    [
        ({"model": "constant"}, "needs hydro.shear.coefficients.tau_pipi = 0 (Israel-Stewart: hydro.shear.second_order "
         "israel-stewart), got 1.4285714285714286 from second_order dnmr"),
        ({**SHEAR_IS, "coefficients": {"phi7": 0.1}}, "needs hydro.shear.coefficients.phi7 = 0"),
        ({**SHEAR_IS, "coefficients": {"delta_pipi": 1.0}}, "needs hydro.shear.coefficients.delta_pipi = 1.3333333333333333"),
        ({**SHEAR_IS, "model": "piecewise"}, "needs hydro.shear.model constant, got piecewise"),
        ({**SHEAR_IS, "eta_definition": "enthalpy"}, "needs hydro.shear.eta_definition entropy, got enthalpy"),
        ({"model": "off"}, "needs hydro.shear.model constant, got off"),
    ],
)
def test_viscous_gubser_rejects_other_settings(shear: dict[str, Any], fragment: str) -> None:
    msg = error_of(gubser(initial_conditions={"viscous": True}, hydro={"shear": shear}))
    assert msg.startswith("relsph: config: initial_conditions.viscous: the viscous Gubser solution ")
    assert fragment in msg
    assert msg.endswith("(or set initial_conditions.viscous false for the ideal Gubser profile)")


@pytest.mark.parametrize(
    ("data", "mode"),
    [
        (gubser(), "none"),
        (gubser(hydro={"initial": "zero"}), "none"),
        (gubser(hydro={"shear": SHEAR_IS}), "analytic"),
        (gubser(hydro={"shear": SHEAR_IS, "initial": "navier_stokes"}), "navier_stokes"),
        (bjorken(hydro={"shear": SHEAR_IS}), "navier_stokes"),
        (bjorken(hydro={"bulk": {"model": "constant", "zeta_over_s": 0.1}}, eos=CS2_EOS), "navier_stokes"),
        (bjorken(hydro={"shear": SHEAR_IS, "initial": "zero"}), "zero"),
    ],
)
def test_viscous_initialisation(data: dict[str, Any], mode: str) -> None:
    assert config_from_dict(data).viscous_initialisation() == mode


def test_make_settings_maps_every_hydro_key() -> None:
    from relsph import _core
    from relsph.run import make_settings

    cfg = config_from_dict(
        bjorken(
            eos={"type": "constant_cs2", "cs2": 0.2, "T_ref": 0.17, "c": 3.0},
            time={"tau_end": 2.0, "relaxation_factor": 0.3},
            hydro={
                "shear": {"model": "piecewise", "eta_over_s": 0.1, "T_kink": 0.16, "slope_low": -1.0, "slope_high": 2.0,
                          "eta_definition": "enthalpy", "tau_pi_coefficient": 4.0},
                "bulk": {"model": "peaked", "zeta_over_s": 0.05, "power": 1.5, "T_peak": 0.18, "width": 0.02,
                         "skew": 0.3, "tau_Pi_coefficient": 0.1, "tau_Pi_min": 0.2, "second_order": "israel-stewart",
                         "coefficients": {"phi3": 0.4}},
                "regulator": {"max_inverse_reynolds": 1.5},
            },
        )
    )
    s = make_settings(cfg, _core)
    expected = {
        "eos.type": "constant_cs2", "eos.c": 3.0, "eos.cs2": 0.2, "eos.T_ref": 0.17, "time.relaxation_factor": 0.3,
        "hydro.shear.model": "piecewise", "hydro.shear.eta_over_s": 0.1, "hydro.shear.T_kink": 0.16,
        "hydro.shear.slope_low": -1.0, "hydro.shear.slope_high": 2.0, "hydro.shear.eta_definition": "enthalpy",
        "hydro.shear.tau_pi_coefficient": 4.0,
        "hydro.shear.coefficients.delta_pipi": 4 / 3, "hydro.shear.coefficients.tau_pipi": 10 / 7,
        "hydro.shear.coefficients.lambda_piPi": 6 / 5, "hydro.shear.coefficients.phi6": 0.0,
        "hydro.shear.coefficients.phi7": 9 / 70, "hydro.shear.coefficients.vorticity": True,
        "hydro.bulk.model": "peaked", "hydro.bulk.zeta_over_s": 0.05, "hydro.bulk.power": 1.5,
        "hydro.bulk.T_peak": 0.18, "hydro.bulk.width": 0.02, "hydro.bulk.skew": 0.3,
        "hydro.bulk.tau_Pi_coefficient": 0.1, "hydro.bulk.tau_Pi_min": 0.2,
        "hydro.bulk.coefficients.delta_PiPi": 2 / 3, "hydro.bulk.coefficients.lambda_Pipi": 0.0,
        "hydro.bulk.coefficients.phi1": 0.0, "hydro.bulk.coefficients.phi3": 0.4,
        "hydro.regulator.max_inverse_reynolds": 1.5, "hydro.regulator.max_bulk_inverse_reynolds": 0.0,
    }
    for name, value in expected.items():
        got = s
        for part in name.split("."):
            got = getattr(got, part)
        assert got == (pytest.approx(value) if isinstance(value, float) else value), name
    ideal = make_settings(config_from_dict(gubser()), _core)
    assert (ideal.hydro.shear.model, ideal.hydro.bulk.model) == ("off", "off")
    assert ideal.hydro.regulator.max_inverse_reynolds == 0.0
    _core.Simulation(s)  # the engine accepts the mapped settings


def test_make_settings_fails_loudly_without_a_field() -> None:
    """An engine whose Settings lacks a field of the table is an error naming it."""
    from relsph import _core
    from relsph.run import RunError, make_settings

    class OldSPH:
        __slots__ = ("h", "h_eta", "skin")

        def __init__(self) -> None:
            self.h = self.h_eta = self.skin = 0.1

    class OldSettings:
        def __init__(self) -> None:
            fresh = _core.Settings()
            self.dimension, self.coordinates, self.threads, self.tau0 = 2, "milne", 0, 1.0
            self.sph = OldSPH()
            self.time, self.eos, self.hydro, self.freezeout = fresh.time, fresh.eos, fresh.hydro, fresh.freezeout

    class OldCore:
        Settings = OldSettings

    with pytest.raises(RunError, match=r"^relsph: run: the compiled engine has no setting 'sph.gradient_correction'"):
        make_settings(config_from_dict(gubser()), OldCore)


def test_initialise_arguments() -> None:
    from relsph.ic import build_initial_conditions
    from relsph.run import initialise_arguments

    cfg = config_from_dict(gubser(initial_conditions={"spacing": 0.5, "extent": 2.0}, hydro={"shear": SHEAR_IS}))
    state = build_initial_conditions(cfg)
    args = initialise_arguments(cfg, state)
    assert set(args) == {"navier_stokes", "shear_stress"} and args["navier_stokes"] is False
    assert args["shear_stress"].shape == (state.n_particles, 10)
    assert initialise_arguments(config_from_dict(bjorken(hydro={"shear": SHEAR_IS})), None) == {"navier_stokes": True}
    cfg = config_from_dict(bjorken(hydro={"shear": SHEAR_IS, "initial": "zero"}))
    assert initialise_arguments(cfg, None) == {"navier_stokes": False}
    assert initialise_arguments(config_from_dict(gubser()), None) == {}


@pytest.mark.parametrize(
    "data",
    [
        gubser(hydro={"shear": SHEAR_IS}),
        bjorken(hydro={"shear": {"model": "piecewise", "slope_high": 1.0}, "regulator": {"max_inverse_reynolds": 2.0}}),
        bjorken(hydro={"bulk": {"model": "cs2_dependent", "zeta_over_s": 1.67552}, "initial": "zero"}, eos=CS2_EOS),
        bjorken(hydro={"shear": {"model": "constant", "second_order": "custom", "coefficients": {
            "delta_pipi": 1.0, "tau_pipi": 0.5, "lambda_piPi": 0.0, "phi6": 0.1, "phi7": -0.2, "vorticity": False}}}),
    ],
)
def test_viscous_resolved_yaml_round_trips(data: dict[str, Any]) -> None:
    cfg = config_from_dict(data)
    text = cfg.resolved_yaml()
    back = config_from_dict(yaml.safe_load(text))
    assert back == cfg and back.resolved_yaml() == text
    # the 'off' strings survive a YAML 1.1 reader
    assert yaml.safe_load(config_from_dict(gubser()).resolved_yaml())["hydro"]["shear"]["model"] == "off"


def test_adaptive_h_and_isolation_auto(tmp_path: Path) -> None:
    """sph.adaptive_h.enabled auto: on for Milne states read from files (heavy-ion events), off
    for the built-in states and for Cartesian ones; freezeout.isolation auto follows it (all with
    adaptive h, live with a fixed h); explicit values win."""
    import numpy as np

    axis = np.linspace(-1.0, 1.0, 5)
    np.savez(tmp_path / "g.npz", energy_density=np.ones((5, 5)), x=axis, y=axis)
    grid = {"type": "file", "path": str(tmp_path / "g.npz"), "tau0": 1.0}
    milne = config_from_dict({"initial_conditions": grid})
    assert (milne.adaptive_h, milne.isolation) == (True, "all")
    cartesian = config_from_dict({"coordinates": "cartesian", "initial_conditions": grid})
    assert (cartesian.adaptive_h, cartesian.isolation) == (False, "live")
    gubser = config_from_dict({"initial_conditions": {"type": "gubser"}})
    assert (gubser.sph.adaptive_h.enabled, gubser.adaptive_h, gubser.isolation) == ("auto", False, "live")
    off = config_from_dict({"initial_conditions": grid, "sph": {"adaptive_h": {"enabled": False}}})
    assert (off.adaptive_h, off.isolation) == (False, "live")
    mixed = config_from_dict({"initial_conditions": {"type": "gubser"}, "sph": {"adaptive_h": {"enabled": True}},
                              "freezeout": {"isolation": "live"}})
    assert (mixed.adaptive_h, mixed.isolation) == (True, "live")
    with pytest.raises(ConfigError, match="sph.adaptive_h.enabled"):
        config_from_dict({"initial_conditions": grid, "sph": {"adaptive_h": {"enabled": "sometimes"}}})
