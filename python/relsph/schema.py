"""The engine settings table: every field of ``_core.Settings`` with its configuration key, unit
and meaning, in one place.

The engine's settings (cpp/include/relsph/settings.hpp) are nested like the YAML sections and
carry the configuration's names, so ``hydro.shear.eta_over_s`` in a YAML file is
``settings.hydro.shear.eta_over_s`` in the engine. This table is the only place that says how a
configuration becomes engine settings: :func:`make_settings` is a loop over it,
docs/engine_api.md's settings table is generated from it, and tests/unit/test_schema.py checks it
against both sides — every engine field has exactly one row, every key exists in the pydantic
models (python/relsph/config.py, which own the defaults, types and ranges), every C++ default
equals the configuration's default, and docs/config.md gives every key the unit stated here.

Adding an engine setting: a field in settings.hpp (with the configuration's default), its
``def_readwrite`` in cpp/bindings/register_simulation.cpp, the key in config.py, and a row here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Optional

if TYPE_CHECKING:  # pragma: no cover
    from relsph.config import RunConfig

__all__ = ["EngineField", "ENGINE_FIELDS", "SETTINGS_CLASSES", "config_value", "field_doc", "make_settings",
           "settings_table"]


@dataclass(frozen=True)
class EngineField:
    """One engine setting.

    ``engine``: dotted attribute path in ``_core.Settings``. ``key``: the configuration key it is
    read from (dotted), or None when it is derived from several keys by ``derive``. ``unit``: at
    the engine interface ("" = dimensionless). ``null``: what a null configuration value means to
    the engine (None: the key is never null). ``default_from``: where the default comes from when
    it is not the key's own default (the initial conditions' resolution, for instance); such rows
    are not compared with the C++ default.
    """

    engine: str
    key: Optional[str]
    unit: str
    doc: str
    derive: Optional[Callable[["RunConfig"], Any]] = None
    null: Any = None
    default_from: str = ""


def _freezeout_criterion(cfg: "RunConfig") -> str:
    return cfg.freezeout.criterion


def _freezeout_value(cfg: "RunConfig") -> float:
    return cfg.freezeout.value


def _adaptive_h(cfg: "RunConfig") -> bool:
    return cfg.adaptive_h


def _isolation(cfg: "RunConfig") -> str:
    return cfg.isolation


def _kappa(cfg: "RunConfig") -> list[float]:
    return cfg.hydro.diffusion.matrix()


#: The table. Order: the C++ structs' order (settings.hpp).
ENGINE_FIELDS: tuple[EngineField, ...] = (
    EngineField("dimension", "dimension", "", "spatial dimensions: 1, 2 or 3"),
    EngineField("coordinates", "coordinates", "", "milne or cartesian"),
    EngineField("threads", "threads", "", "OpenMP threads of the loops", null=0),
    EngineField("tau0", "initial_conditions.tau0", "fm/c", "initial time",
                default_from="the initial conditions"),
    EngineField("sph.h", "sph.h", "fm", "transverse smoothing length (Cartesian: every axis; null: no such axis)",
                null="engine", default_from="2 x initial_conditions.spacing"),
    EngineField("sph.h_eta", "sph.h_eta", "", "smoothing length in eta_s (Milne with an eta axis; null: none)",
                null="engine", default_from="2 x initial_conditions.spacing_eta"),
    EngineField("sph.skin", "sph.skin", "", "neighbour-list skin, fraction of the support radius 2h"),
    EngineField("sph.gradient_correction", "sph.gradient_correction", "",
                "linear-exact velocity gradients in the relaxation equations"),
    EngineField("sph.gradient_deconvolution", "sph.gradient_deconvolution", "",
                "one van Cittert step on the corrected gradients"),
    EngineField("sph.sort_particles", "sph.sort_particles", "", "Morton order of the engine's storage"),
    EngineField("sph.shock_capturing.enabled", "sph.shock_capturing.enabled", "",
                "artificial viscosity at shocks (pair viscosity with a compression switch)"),
    EngineField("sph.shock_capturing.alpha", "sph.shock_capturing.alpha", "", "strength of the pair viscosity"),
    EngineField("sph.shock_capturing.beta", "sph.shock_capturing.beta", "",
                "signal speed v_sig = c_s,a + c_s,b + beta |dv.e_ab|"),
    EngineField("sph.shock_capturing.switch_threshold", "sph.shock_capturing.switch_threshold", "",
                "compression rate (in c_s/h) at which the switch is alpha/2; 0 = alpha wherever compressed"),
    EngineField("sph.shock_capturing.conductivity", "sph.shock_capturing.conductivity", "",
                "artificial conductivity kappa (diffusion of e/sigma, times the switch alpha_a/alpha); 0 = off"),
    EngineField("sph.adaptive_h.enabled", "sph.adaptive_h.enabled", "",
                "per-particle smoothing lengths following each particle's volume", derive=_adaptive_h,
                default_from="auto: on for Milne initial states read from files"),
    EngineField("sph.adaptive_h.h_min", "sph.adaptive_h.h_min", "", "lower bound of h_a/h"),
    EngineField("sph.adaptive_h.h_max", "sph.adaptive_h.h_max", "", "upper bound of h_a/h"),
    EngineField("sph.adaptive_h.growth_start", "sph.adaptive_h.growth_start", "",
                "volume factor beyond which h grows"),
    EngineField("time.dt", "time.dt", "fm/c", "fixed time step; 0 = adaptive", null=0.0),
    EngineField("time.cfl", "time.cfl", "", "adaptive dt = cfl min(h, tau h_eta) / max signal speed"),
    EngineField("time.dt_max", "time.dt_max", "fm/c", "cap on the adaptive step"),
    EngineField("time.integrator", "time.integrator", "", "rk2, rk3 or rk4"),
    EngineField("time.relaxation_factor", "time.relaxation_factor", "",
                "adaptive dt <= factor x the shortest relaxation time"),
    EngineField("time.deformation_factor", "time.deformation_factor", "",
                "adaptive viscous dt <= factor / max(|theta|, sqrt(sigma:sigma), sqrt(factor |du/dtau|/l)); 0 = off"),
    EngineField("eos.type", "eos.type", "",
                "EoS family; the engine builds conformal and constant_cs2 itself, the others are passed as objects"),
    EngineField("eos.c", "eos.c", "", "p = c T^4 at mu = 0"),
    EngineField("eos.cs2", "eos.cs2", "", "constant_cs2: speed of sound squared (null: 1/3, unused)",
                null="engine"),
    EngineField("eos.T_ref", "eos.T_ref", "GeV", "constant_cs2: reference temperature"),
    EngineField("hydro.charges", "hydro.charges", "", "conserved charges evolved (B, S, Q); [] = none"),
    EngineField("hydro.diffusion.model", "hydro.diffusion.model", "", "off, constant or kinetic"),
    EngineField("hydro.diffusion.kinetic_coefficient", "hydro.diffusion.kinetic_coefficient", "",
                "C of the kinetic kappa_X = (C/T) n_X [coth(mu_X/T)/3 - n_X T/(e + P)]"),
    EngineField("hydro.diffusion.kappa_over_T2", None, "",
                "kappa/T^2 as 9 numbers, row-major (B, S, Q), from hydro.diffusion.kappa_over_T2", derive=_kappa),
    EngineField("hydro.diffusion.tau_coefficient", "hydro.diffusion.tau_coefficient", "", "tau_V = C_V / T"),
    EngineField("hydro.shear.model", "hydro.shear.model", "", "off, constant or piecewise"),
    EngineField("hydro.shear.eta_over_s", "hydro.shear.eta_over_s", "", "eta/s, or its value at T_kink"),
    EngineField("hydro.shear.T_kink", "hydro.shear.T_kink", "GeV", "piecewise: kink temperature"),
    EngineField("hydro.shear.slope_low", "hydro.shear.slope_low", "1/GeV", "piecewise: d(eta/s)/dT below T_kink"),
    EngineField("hydro.shear.slope_high", "hydro.shear.slope_high", "1/GeV", "piecewise: d(eta/s)/dT above T_kink"),
    EngineField("hydro.shear.eta_definition", "hydro.shear.eta_definition", "",
                "entropy: eta = (eta/s) s; enthalpy: eta = (eta/s) (e+P)/T"),
    EngineField("hydro.shear.tau_pi_coefficient", "hydro.shear.tau_pi_coefficient", "", "tau_pi = C eta/(e+P)"),
    EngineField("hydro.shear.coefficients.delta_pipi", "hydro.shear.coefficients.delta_pipi", "τ_π",
                "delta_pipi in units of tau_pi", default_from="hydro.shear.second_order"),
    EngineField("hydro.shear.coefficients.tau_pipi", "hydro.shear.coefficients.tau_pipi", "τ_π",
                "tau_pipi in units of tau_pi", default_from="hydro.shear.second_order"),
    EngineField("hydro.shear.coefficients.lambda_piPi", "hydro.shear.coefficients.lambda_piPi", "τ_π",
                "lambda_piPi in units of tau_pi", default_from="hydro.shear.second_order"),
    EngineField("hydro.shear.coefficients.phi6", "hydro.shear.coefficients.phi6", "1/P",
                "phi6 in units of 1/P", default_from="hydro.shear.second_order"),
    EngineField("hydro.shear.coefficients.phi7", "hydro.shear.coefficients.phi7", "1/P",
                "phi7 in units of 1/P", default_from="hydro.shear.second_order"),
    EngineField("hydro.shear.coefficients.vorticity", "hydro.shear.coefficients.vorticity", "",
                "keep the vorticity term", default_from="hydro.shear.second_order"),
    EngineField("hydro.bulk.model", "hydro.bulk.model", "", "off, constant, cs2_dependent or peaked"),
    EngineField("hydro.bulk.zeta_over_s", "hydro.bulk.zeta_over_s", "", "constant value / A / peak value"),
    EngineField("hydro.bulk.power", "hydro.bulk.power", "", "cs2_dependent: zeta/s = A (1/3 - c_s^2)^power"),
    EngineField("hydro.bulk.T_peak", "hydro.bulk.T_peak", "GeV", "peaked: peak temperature"),
    EngineField("hydro.bulk.width", "hydro.bulk.width", "GeV", "peaked: width"),
    EngineField("hydro.bulk.skew", "hydro.bulk.skew", "", "peaked: skewness, in (-1, 1)"),
    EngineField("hydro.bulk.tau_Pi_coefficient", "hydro.bulk.tau_Pi_coefficient", "",
                "tau_Pi = C zeta/((1/3 - c_s^2)^2 (e+P))"),
    EngineField("hydro.bulk.tau_Pi_min", "hydro.bulk.tau_Pi_min", "fm/c", "lower bound on tau_Pi"),
    EngineField("hydro.bulk.coefficients.delta_PiPi", "hydro.bulk.coefficients.delta_PiPi", "τ_Π",
                "delta_PiPi in units of tau_Pi", default_from="hydro.bulk.second_order"),
    EngineField("hydro.bulk.coefficients.lambda_Pipi", "hydro.bulk.coefficients.lambda_Pipi", "(1/3 - c_s²) τ_Π",
                "lambda_Pipi in units of (1/3 - c_s^2) tau_Pi", default_from="hydro.bulk.second_order"),
    EngineField("hydro.bulk.coefficients.phi1", "hydro.bulk.coefficients.phi1", "1/P",
                "phi1 in units of 1/P", default_from="hydro.bulk.second_order"),
    EngineField("hydro.bulk.coefficients.phi3", "hydro.bulk.coefficients.phi3", "1/P",
                "phi3 in units of 1/P", default_from="hydro.bulk.second_order"),
    EngineField("hydro.regulator.max_inverse_reynolds", "hydro.regulator.max_inverse_reynolds", "",
                "bound on sqrt(pi:pi)/P; 0 = off", null=0.0),
    EngineField("hydro.regulator.max_bulk_inverse_reynolds", "hydro.regulator.max_bulk_inverse_reynolds", "",
                "bound on |Pi|/P; 0 = off", null=0.0),
    EngineField("hydro.navier_stokes_bound", "hydro.navier_stokes_bound", "",
                "navier_stokes start: bound on (|Pi| + sqrt(2/3) sqrt(pi:pi))/P; 0 = unbounded"),
    EngineField("hydro.max_knudsen", "hydro.max_knudsen", "",
                "Knudsen number above which a particle is evolved as ideal fluid; 0 = off", null=0.0),
    EngineField("freezeout.criterion", None, "",
                "off, temperature or energy_density: which of freezeout.temperature / energy_density is set",
                derive=_freezeout_criterion),
    EngineField("freezeout.value", None, "GeV or GeV/fm^3",
                "the threshold: freezeout.temperature [GeV] or freezeout.energy_density [GeV/fm^3]; 0 when off",
                derive=_freezeout_value),
    EngineField("freezeout.skip_dead", "freezeout.skip_dead", "",
                "stop evolving frozen-out particles with no live particle within reach"),
    EngineField("freezeout.stop_when_frozen", "freezeout.stop_when_frozen", "",
                "end the run once every particle has frozen out"),
    EngineField("freezeout.isolation", "freezeout.isolation", "",
                "isolated when the other live (or all other) particles weigh less than the particle",
                derive=_isolation, default_from="auto: all with adaptive h, else live"),
)


#: The engine's settings classes and the section (engine path prefix) each holds.
SETTINGS_CLASSES: dict[str, str] = {
    "Settings": "", "SPHSettings": "sph.", "ShockCapturingSettings": "sph.shock_capturing.",
    "AdaptiveHSettings": "sph.adaptive_h.", "TimeSettings": "time.", "EoSSettings": "eos.",
    "HydroSettings": "hydro.", "DiffusionSettings": "hydro.diffusion.", "ShearSettings": "hydro.shear.",
    "ShearCoefficientSettings": "hydro.shear.coefficients.", "BulkSettings": "hydro.bulk.",
    "BulkCoefficientSettings": "hydro.bulk.coefficients.", "RegulatorSettings": "hydro.regulator.",
    "FreezeoutSettings": "freezeout.",
}


def field_doc(class_name: str, attribute: str) -> str:
    """The meaning of attribute ``attribute`` of engine class ``class_name`` (docs/engine_api.md):
    its row of the table with unit and configuration key, or the section it holds; "" if none."""
    prefix = SETTINGS_CLASSES.get(class_name)
    if prefix is None:
        return ""
    path = prefix + attribute
    for row in ENGINE_FIELDS:
        if row.engine == path:
            unit = f" [{row.unit}]" if row.unit else ""
            source = f"`{row.key}`" if row.key else "derived"
            return f"{row.doc}{unit}; from {source}"
    if any(row.engine.startswith(path + ".") for row in ENGINE_FIELDS):
        return f"the `{path}` section"
    return ""


def _get(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def config_value(cfg: "RunConfig", row: EngineField) -> Any:
    """The value the configuration gives the engine field of ``row`` (None: keep the engine's
    default, for a null key whose ``null`` is "engine")."""
    value = row.derive(cfg) if row.derive is not None else _get(cfg, row.key or "")
    if value is None:
        if row.null is None:
            raise ValueError(f"{row.key} is null, which the engine cannot take")
        return None if row.null == "engine" else row.null
    return value


def _convert(value: Any, like: Any) -> Any:
    """``value`` as the Python type of the engine field's current value ``like``."""
    if isinstance(like, bool):
        return bool(value)
    if isinstance(like, int):
        return int(value)
    if isinstance(like, float):
        return float(value)
    if isinstance(like, str):
        return str(value)
    if isinstance(like, list):
        return list(value)
    raise TypeError(f"engine setting of unexpected type {type(like).__name__}")


class SettingsError(RuntimeError):
    """The compiled engine lacks a setting of the table (an engine older than the package)."""


def make_settings(cfg: "RunConfig", core: Any) -> Any:
    """``core.Settings`` for a configuration: every row of :data:`ENGINE_FIELDS`, in order."""
    s = core.Settings()
    for row in ENGINE_FIELDS:
        value = config_value(cfg, row)
        if value is None:
            continue
        *path, name = row.engine.split(".")
        try:
            parent = _get(s, ".".join(path)) if path else s
            setattr(parent, name, _convert(value, getattr(parent, name)))
        except AttributeError:
            raise SettingsError(
                f"relsph: run: the compiled engine has no setting {row.engine!r} (relsph._core is older than "
                "the Python package); rebuild it with 'pip install --no-build-isolation .'"
            ) from None
    return s


def settings_table() -> str:
    """The Markdown table of docs/engine_api.md's settings section."""
    lines = ["| engine field | configuration key | unit | meaning |", "|---|---|---|---|"]
    for row in ENGINE_FIELDS:
        key = f"`{row.key}`" if row.key else "derived"
        doc = row.doc + (f" (default: {row.default_from})" if row.default_from else "")
        lines.append(f"| `{row.engine}` | {key} | {row.unit or '—'} | {doc} |")
    return "\n".join(lines) + "\n"
