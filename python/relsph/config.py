"""Run configuration: YAML file -> validated pydantic models.

Every section is a pydantic v2 model with ``extra="forbid"`` and strict typing, so unknown keys
and wrongly typed values are load errors. All errors are raised as :class:`ConfigError` whose
message is a single line ``relsph: config: <dotted.key> ...``.

The reference for every key (default, unit, meaning) is ``docs/config.md``.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Annotated, Any, Iterable, Literal, Optional, Union

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from relsph.errors import one_line

__all__ = [
    "ConfigError",
    "RunConfig",
    "SPHConfig",
    "ShockCapturingConfig",
    "TimeConfig",
    "OutputConfig",
    "EoSConfig",
    "HydroConfig",
    "ShearConfig",
    "ShearCoefficients",
    "BulkConfig",
    "BulkCoefficients",
    "RegulatorConfig",
    "SHEAR_SECOND_ORDER",
    "BULK_SECOND_ORDER",
    "BjorkenIC",
    "GubserIC",
    "LongitudinalIC",
    "SoundWaveIC",
    "BlobIC",
    "FileIC",
    "BufferConfig",
    "TrentoIC",
    "FreeStreamingConfig",
    "CcakeIC",
    "Grid3dIC",
    "InitialConditions",
    "IC_TYPES",
    "load_config",
    "config_from_dict",
    "apply_overrides",
    "axes_used",
    "yaml_load",
]

_PREFIX = "relsph: config: "


class ConfigError(ValueError):
    """A configuration problem; ``str(err)`` is one line starting with ``relsph: config:``."""

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message, _PREFIX))


class _Problem(ValueError):
    """Raised inside validators; the message already names the full dotted key."""


_STRICT = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class _Section(BaseModel):
    model_config = _STRICT


# --------------------------------------------------------------------------- initial conditions


class _ICBase(_Section):
    type: str  # each subclass narrows this to its Literal tag (kept first in the output)
    tau0: float = Field(1.0, description="fm/c; initial proper time (Cartesian: initial time t0)")
    spacing: Optional[float] = Field(None, gt=0, description="fm; particle spacing in x, y (z)")
    spacing_eta: Optional[float] = Field(None, gt=0, description="particle spacing in eta_s")

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        """(dimension, coordinates) this type requires; None = any."""
        return None, None


class BjorkenIC(_ICBase):
    """Boost-invariant Bjorken flow, (1+1)D Milne, particles along eta_s."""

    type: Literal["bjorken"]
    tau0: float = Field(0.6, gt=0)
    spacing_eta: Optional[float] = Field(0.05, gt=0)
    T0: float = Field(0.5, gt=0, description="GeV; temperature at tau0")
    eta_max: float = Field(4.0, gt=0, description="half-width of the eta_s grid")

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        return 1, "milne"


class GubserIC(_ICBase):
    """Gubser flow, (2+1)D boost-invariant Milne, square transverse grid."""

    type: Literal["gubser"]
    tau0: float = Field(1.0, gt=0)
    spacing: Optional[float] = Field(0.05, gt=0)
    q: float = Field(1.0, gt=0, description="1/fm; Gubser scale q")
    T_hat: float = Field(1.2, gt=0, description="dimensionless temperature normalisation")
    extent: float = Field(5.0, gt=0, description="fm; half-width of the square grid")
    viscous: Optional[bool] = Field(
        None,
        description="semi-analytic viscous Gubser state (T_hat and pi from the Israel-Stewart "
        "Gubser ODE); null -> true when hydro.shear.model is not off",
    )
    mu_over_T: list[float] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0],
        description="mu_B/T, mu_S/T, mu_Q/T at rho = 0 (Gubser flow with charges, VGCC: "
        "mu_hat_X = T_hat mu_X/T); nonzero entries need the charge in hydro.charges",
    )

    @field_validator("mu_over_T")
    @classmethod
    def _three(cls, v: list[float]) -> list[float]:
        return _three_values(v, "(B, S, Q)")

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        return 2, "milne"


class LongitudinalIC(_ICBase):
    """Accelerating longitudinal flow, (1+1)D Milne, particles along eta_s."""

    type: Literal["longitudinal"]
    tau0: float = Field(1.0, gt=0)
    spacing_eta: Optional[float] = Field(0.02, gt=0)
    a: float = Field(1.2, gt=0, description="flow parameter of the solution")
    t0: float = Field(1.0, gt=0, description="fm; time scale of the solution")
    eta0: float = Field(0.0, description="centre of the profile in eta_s")
    e0: float = Field(10.0, gt=0, description="GeV/fm^3; energy density scale")
    eta_max: float = Field(5.0, gt=0, description="half-width of the eta_s grid")

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        return 1, "milne"


class SoundWaveIC(_ICBase):
    """Small Gaussian pulse on a uniform background, (1+1)D Cartesian."""

    type: Literal["sound_wave"]
    tau0: float = Field(0.0)
    spacing: Optional[float] = Field(0.02, gt=0)
    background_energy_density: float = Field(1.0, gt=0, description="GeV/fm^3")
    amplitude: float = Field(1e-3, gt=-1, lt=1, description="relative pulse height")
    width: float = Field(0.5, gt=0, description="fm; Gaussian width of the pulse")
    extent: float = Field(10.0, gt=0, description="fm; half-length of the domain")

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        return 1, "cartesian"


class BlobIC(_ICBase):
    """Gaussian energy-density blob with a bulk velocity, Cartesian, any dimension."""

    type: Literal["blob"]
    tau0: float = Field(0.0)
    spacing: Optional[float] = Field(0.2, gt=0)
    energy_density: float = Field(1.0, gt=0, description="GeV/fm^3; peak energy density")
    radius: float = Field(1.0, gt=0, description="fm; Gaussian width")
    velocity: Optional[list[float]] = Field(None, description="bulk 3-velocity, one per axis")
    extent: float = Field(3.0, gt=0, description="fm; half-width of the grid")
    energy_cutoff: float = Field(1e-6, ge=0, lt=1, description="fraction of the peak")

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        return None, "cartesian"


class FileIC(_ICBase):
    """Initial profile read from a file; the grid (and so the spacing) comes from the file."""

    type: Literal["file"]
    tau0: float = Field(0.6)
    path: str = Field(..., min_length=1, description="path of the profile file")
    field: Optional[Literal["energy_density", "entropy_density"]] = None
    energy_cutoff: float = Field(1e-4, ge=0, description="cells below are dropped (field units)")
    free_streaming: Optional["FreeStreamingConfig"] = Field(
        None, description="(2+1)D Milne: free-stream the energy_density grid (dE/deta d^2x at tau = 0+) to tau_fs; null = off"
    )

    @model_validator(mode="after")
    def _free_streaming(self) -> "FileIC":
        return _match_free_streaming(self)


class BufferConfig(_Section):
    """Low-density particles in the empty cells next to the fluid's edge (docs/initial_conditions.md)."""

    enabled: bool = False
    energy_density: Optional[float] = Field(
        None, gt=0, description="value of a buffer particle in the field's units; null = energy_cutoff"
    )
    layers: int = Field(2, ge=1, le=10, description="cells beyond the kept ones that get buffer particles")


class _ExternalIC(_ICBase):
    """Grids written by other tools (relsph.ic.external); the spacing comes from the file."""

    tau0: float = Field(0.6)
    #: set when the file is inspected at load time: it carries an initial pi / Pi
    _viscous_data: Optional[bool] = PrivateAttr(default=None)


class FreeStreamingConfig(_Section):
    """Pre-equilibrium free streaming from tau = 0+ to tau_fs (docs/initial_conditions.md)."""

    tau_fs: float = Field(..., gt=0, description="fm/c; end of free streaming = start of hydro (tau0)")


class TrentoIC(_ExternalIC):
    """A TRENTo event: HDF5 (event_N datasets) or a text grid; (2+1)D Milne."""

    type: Literal["trento"]
    path: str = Field(..., min_length=1, description="TRENTo .h5/.hdf5/.hdf/.hd5 file or text grid")
    event: Optional[int] = Field(None, ge=0, description="N of dataset event_N; null = the only one")
    grid_spacing: Optional[float] = Field(None, gt=0, description="fm; TRENTo's --grid-step")
    grid_max: Optional[float] = Field(None, gt=0, description="fm; TRENTo's --grid-max")
    normalisation: float = Field(1.0, gt=0, description="values = normalisation * grid")
    interpretation: Literal["entropy_density", "energy_density"] = "entropy_density"
    energy_cutoff: float = Field(1e-4, ge=0, description="cells below are dropped (field units)")
    buffer: BufferConfig = Field(default_factory=BufferConfig)
    free_streaming: Optional[FreeStreamingConfig] = Field(
        None, description="free-stream the grid (dE/deta d^2x at tau = 0+) to tau_fs; null = off"
    )

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        return 2, "milne"

    @model_validator(mode="after")
    def _free_streaming(self) -> "TrentoIC":
        if self.free_streaming is not None and self.interpretation != "energy_density":
            raise _Problem(
                "initial_conditions.free_streaming needs initial_conditions.interpretation "
                "energy_density (the normalised grid is dE/deta d^2x at tau = 0+, GeV/fm^2), got "
                f"{self.interpretation}"
            )
        return _match_free_streaming(self)


def _match_free_streaming(ic: Any) -> Any:
    """Free streaming ends where hydro starts: tau0 = free_streaming.tau_fs (tau0 left out:
    set to it); a field other than energy_density cannot be free-streamed."""
    fs = ic.free_streaming
    if fs is None:
        return ic
    if getattr(ic, "field", None) == "entropy_density":
        raise _Problem(
            "initial_conditions.free_streaming needs initial_conditions.field energy_density (the grid "
            "is dE/deta d^2x at tau = 0+, GeV/fm^2), got entropy_density"
        )
    if "tau0" not in ic.model_fields_set:
        ic.tau0 = fs.tau_fs
    elif not math.isclose(ic.tau0, fs.tau_fs, rel_tol=1e-12, abs_tol=0.0):
        raise _Problem(
            f"initial_conditions.free_streaming.tau_fs ({_num(fs.tau_fs)}) must equal "
            f"initial_conditions.tau0 ({_num(ic.tau0)}): hydro starts where free streaming "
            "ends (leave tau0 out)"
        )
    return ic


class CcakeIC(_ExternalIC):
    """CCAKE's text initial conditions (17/29 columns) or ICCING's (6 columns); Milne."""

    type: Literal["ccake"]
    file: str = Field(..., min_length=1, description="the CCAKE or ICCING text file")
    field: Literal["energy_density", "entropy_density"] = "energy_density"
    energy_cutoff: float = Field(1e-4, ge=0, description="cells below are dropped (field units)")
    buffer: BufferConfig = Field(default_factory=BufferConfig)
    free_streaming: Optional[FreeStreamingConfig] = Field(
        None, description="ICCING files, (2+1)D: free-stream e (dE/deta d^2x at tau = 0+) to tau_fs; null = off"
    )

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        return None, "milne"

    @model_validator(mode="after")
    def _free_streaming(self) -> "CcakeIC":
        return _match_free_streaming(self)


class Grid3dIC(_ExternalIC):
    """A (3+1)D Milne grid (.npz/HDF5) with optional initial shear stress and bulk pressure."""

    type: Literal["grid3d"]
    path: str = Field(..., min_length=1, description="the grid file")
    field: Optional[Literal["energy_density", "entropy_density"]] = None
    energy_cutoff: float = Field(1e-4, ge=0, description="cells below are dropped (field units)")
    buffer: BufferConfig = Field(default_factory=BufferConfig)

    @classmethod
    def requirement(cls) -> tuple[Optional[int], Optional[str]]:
        return 3, "milne"


InitialConditions = Annotated[
    Union[BjorkenIC, GubserIC, LongitudinalIC, SoundWaveIC, BlobIC, FileIC, TrentoIC, CcakeIC, Grid3dIC],
    Field(discriminator="type"),
]

IC_TYPES: dict[str, type[_ICBase]] = {
    "bjorken": BjorkenIC,
    "gubser": GubserIC,
    "longitudinal": LongitudinalIC,
    "sound_wave": SoundWaveIC,
    "blob": BlobIC,
    "file": FileIC,
    "trento": TrentoIC,
    "ccake": CcakeIC,
    "grid3d": Grid3dIC,
}


# --------------------------------------------------------------------------- other sections


class ShockCapturingConfig(_Section):
    enabled: bool = Field(False, description="artificial viscosity at shocks (docs/physics.md, section 5.9)")
    alpha: float = Field(1.0, gt=0, description="strength of the pair viscosity")
    beta: float = Field(2.0, ge=0, description="signal speed c_s,a + c_s,b + beta |dv.e|")
    switch_threshold: float = Field(
        0.15, ge=0, description="compression rate, in c_s/h, at which the switch is alpha/2; 0 = alpha wherever compressed"
    )
    conductivity: float = Field(
        0.0, ge=0, description="artificial conductivity kappa (diffusion of e/sigma, times the switch alpha_a/alpha); 0 = off"
    )


class AdaptiveHConfig(_Section):
    """Per-particle smoothing lengths that follow each particle's volume (docs/physics.md §5.1)."""

    enabled: Union[bool, Literal["auto"]] = Field(
        "auto",
        description="h_a = s_a h, h_eta_a = s_a h_eta with s_a = 1 at tau0 and s_a^D following the particle's "
        "coordinate volume nu/sigma* (constant neighbour number); pairs use (h_a + h_b)/2. auto: on for "
        "Milne initial states read from files (heavy-ion events), off for the built-in smooth states and "
        "Cartesian ones",
    )
    h_min: float = Field(0.5, gt=0, le=1, description="lower bound of h_a/h")
    h_max: float = Field(4.0, ge=1, description="upper bound of h_a/h")
    growth_start: float = Field(
        2.0, ge=1, description="volume factor of a particle beyond which its h grows (1: at once)"
    )


class SPHConfig(_Section):
    h: Optional[float] = Field(None, gt=0, description="fm; null -> 2 * spacing")
    h_eta: Optional[float] = Field(None, gt=0, description="null -> 2 * spacing_eta")
    skin: float = Field(0.05, ge=0, description="fraction of the support radius 2h")
    sort_particles: bool = Field(
        False,
        description="reorder the particles in the engine along a Morton curve at the start (neighbours "
        "near in memory); outputs keep the input order",
    )
    gradient_correction: bool = Field(
        False,
        description="viscous runs: velocity gradients exact for linear flow on a distorted particle "
        "set, in the relaxation equations (more accurate pi, +19 % CPU; docs/validation.md)",
    )
    gradient_deconvolution: bool = Field(
        False,
        description="with gradient_correction: one van Cittert deconvolution step that removes the "
        "O(h^2) smoothing error of the corrected gradient (docs/validation.md)",
    )
    shock_capturing: ShockCapturingConfig = Field(default_factory=ShockCapturingConfig)
    adaptive_h: AdaptiveHConfig = Field(default_factory=AdaptiveHConfig)

    @model_validator(mode="after")
    def _deconvolution_needs_correction(self) -> "SPHConfig":
        if self.gradient_deconvolution and not self.gradient_correction:
            raise _Problem(
                "sph.gradient_deconvolution acts on the corrected gradient: it needs sph.gradient_correction: true"
            )
        return self


class TimeConfig(_Section):
    tau_end: float = Field(2.0, description="fm/c; final time, > tau0")
    dt: Optional[float] = Field(None, gt=0, description="fm/c; fixed step, null = adaptive")
    cfl: float = Field(0.25, gt=0, le=1)
    dt_max: float = Field(0.1, gt=0, description="fm/c; cap on the adaptive step")
    integrator: Literal["rk2", "rk3", "rk4"] = "rk2"
    relaxation_factor: float = Field(
        0.5, gt=0, le=1, description="adaptive dt <= factor * min(tau_pi, tau_Pi)"
    )
    deformation_factor: float = Field(
        0.2,
        ge=0,
        description="viscous runs, adaptive dt: no particle deforms by more than this in one step, "
        "dt <= factor / max(|theta|, sqrt(sigma:sigma), sqrt(factor |du/dtau|/l)); 0 = off",
    )


class OutputConfig(_Section):
    times: Optional[list[float]] = Field(None, description="fm/c; snapshot times")
    file: str = Field("relsph_output.h5", min_length=1)
    progress: Literal["auto", "on", "off"] = "auto"
    history_every: Optional[int] = Field(
        None,
        ge=1,
        description="store the hydro history (history/NNNN: position, u, e, P, T, s, pi, Pi) every N-th "
        "time step, and at the first and last; null = none (docs/formats.md, docs/analysis.md)",
    )
    checkpoint_every: Optional[int] = Field(
        None,
        ge=1,
        description="write a checkpoint (OUTPUT.checkpoint.h5, atomically) every N-th time step, for "
        "'relsph run --resume'; null = none",
    )

    @field_validator("progress", mode="before")
    @classmethod
    def _yaml_booleans(cls, value: Any) -> Any:
        # YAML 1.1 reads bare on/off as booleans.
        if value is True:
            return "on"
        if value is False:
            return "off"
        return value


# --------------------------------------------------------------------------- sources (docs/sources.md)


class DijetSource(_Section):
    """Two back-to-back jets formed at one point, moving at the speed of light in the transverse
    plane and losing dE/dl = (s/s0) dE/dl|0 into the fluid (docs/physics.md §8; docs/sources.md)."""

    type: Literal["dijet"]
    tau_form: Optional[float] = Field(None, description="fm/c; formation time; null = initial_conditions.tau0")
    x: float = Field(0.0, description="fm; formation point")
    y: float = Field(0.0, description="fm")
    eta: float = Field(0.0, description="formation eta_s ((3+1)D Milne) or z [fm] ((3+1)D Cartesian)")
    phi: Union[float, Literal["random"]] = Field(
        0.0, description="rad; direction of the first jet (the second at phi + pi), or random (seed)"
    )
    seed: int = Field(0, ge=0, description="seed of phi: random")
    energy: float = Field(100.0, gt=0, description="GeV; initial energy of each jet")
    dEdl0: float = Field(30.0, ge=0, description="GeV/fm; dE/dl at s = s0")
    s0: float = Field(200.0, gt=0, description="1/fm^3")
    h_jet: float = Field(0.3, gt=0, description="fm; width of the deposition kernel")
    T_cut: float = Field(0.15, ge=0, description="GeV; no deposition where T(x_jet) <= T_cut")
    deposition: Literal["jet_velocity", "fluid_velocity"] = Field(
        "jet_velocity",
        description="jet_velocity: four-momentum along the jet (energy and momentum conserved); "
        "fluid_velocity: along the local fluid velocity (pure heating)",
    )
    slab_width: Optional[float] = Field(
        None,
        gt=0,
        description="(2+1)D: the source is spread over Delta eta (Milne) or Delta z [fm] (Cartesian); "
        "null = 0.1 (Milne) or 1 fm (Cartesian); not used in (3+1)D",
    )
    flow_factor: bool = Field(
        False,
        description="multiply dE/dl by u.n = gamma (1 - v.n_hat) of the fluid at the jet (the loss in a "
        "moving medium; fluid swept along with the jet stops absorbing)",
    )
    medium_entropy: Literal["local", "undisturbed"] = Field(
        "local",
        description="the s (and T) of dE/dl: local = at the jet, its own deposit included (the seed's model); "
        "undisturbed = ahead of the jet by 2 (h_jet + h), where its deposit cannot be",
    )


class FileSource(_Section):
    """Deposits (tau, x, y, eta, dE, dp, dn_X) read from a text file, each released at a constant
    rate over [tau, tau + duration) (docs/sources.md gives the format)."""

    type: Literal["file"]
    path: str = Field(description="text file, header 'tau x y eta dE dpx dpy dpeta dnB dnS dnQ'")
    duration: float = Field(0.1, gt=0, description="fm/c; release time of each deposit")
    h: float = Field(0.3, gt=0, description="fm; width of the deposition kernel")
    slab_width: Optional[float] = Field(None, gt=0, description="as for dijet")


Source = Annotated[Union[DijetSource, FileSource], Field(discriminator="type")]
#: The values of ``sources[i].type``.
SOURCE_TYPES = ("dijet", "file")


class FreezeoutConfig(_Section):
    temperature: Optional[float] = Field(None, gt=0, description="GeV: freeze out at constant T")
    energy_density: Optional[float] = Field(None, gt=0, description="GeV/fm^3: freeze out at constant e")
    skip_dead: bool = Field(
        False,
        description="stop evolving particles that have frozen out and have no unfrozen particle within "
        "reach (they stream freely with their last state; saves the EoS and viscous work at late times)",
    )
    stop_when_frozen: bool = Field(
        False,
        description="end the run once every particle has frozen out (before time.tau_end; the last "
        "snapshot is written then)",
    )
    isolation: Literal["live", "all", "auto"] = Field(
        "auto",
        description="a particle above the threshold freezes out isolated when the other unfrozen (live) "
        "or all other particles in its kernel weigh less than itself; auto: all with adaptive smoothing "
        "lengths, live with a fixed h",
    )

    @model_validator(mode="after")
    def _one_criterion(self) -> "FreezeoutConfig":
        if self.temperature is not None and self.energy_density is not None:
            raise _Problem("freezeout: give temperature or energy_density, not both")
        if self.stop_when_frozen and self.criterion == "off":
            raise _Problem("freezeout.stop_when_frozen needs freezeout.temperature or freezeout.energy_density")
        return self

    @property
    def criterion(self) -> str:
        if self.temperature is not None:
            return "temperature"
        return "energy_density" if self.energy_density is not None else "off"

    @property
    def value(self) -> float:
        if self.temperature is not None:
            return float(self.temperature)
        return float(self.energy_density) if self.energy_density is not None else 0.0


#: The EoS families eos.type may name (docs/eos.md).
EOS_TYPES = ("conformal", "constant_cs2", "conformal_diagonal", "tanh_conformal", "lattice")


class EoSConfig(_Section):
    type: Literal["conformal", "constant_cs2", "conformal_diagonal", "tanh_conformal", "lattice"] = "conformal"
    c: float = Field(
        4.6332309550,
        gt=0,
        description="p = c T^4 at mu = 0 (dimensionless; conformal families, constant_cs2)",
    )
    T0: float = Field(1.0, gt=0, description="GeV; charged conformal families: T0 of X = (T/T0)^2 + ...")
    mu0: list[float] = Field(
        default_factory=lambda: [1.0, 1.0, 1.0],
        description="GeV; charged conformal families: mu_B0, mu_S0, mu_Q0 (only T0/mu_X0 matters)",
    )
    Tc: float = Field(0.22, gt=0, description="GeV; tanh_conformal: f = (1 + tanh((T - Tc)/Ts))/2")
    Ts: float = Field(0.12, gt=0, description="GeV; tanh_conformal width")
    table: Optional[str] = Field(
        None,
        description="lattice: path of the HDF5 table; null = the cached default table, generated on "
        "first use (docs/eos.md)",
    )
    fallback: bool = Field(
        True,
        description="lattice: fall back along lattice -> tanh_conformal -> conformal -> "
        "conformal_diagonal where the lattice EoS fails (false: such a particle stops the run)",
    )
    T_switch: float = Field(0.145, gt=0, description="GeV; lattice: centre of the HRG -> lattice switch")
    dT_switch: float = Field(0.02, gt=0, description="GeV; lattice: half-width of the switch")
    mu_over_T_max: float = Field(2.5, gt=0, description="lattice: domain of the Taylor series, per charge")
    T_match: float = Field(0.2, gt=0, description="GeV; lattice fallback: matching temperature of the ladder")
    solver: Literal["newton", "gsl", "newton_only", "gsl_only"] = Field(
        "newton",
        description="lattice: order of the root finders of the inversion (newton: Newton, then GSL hybridsj, then "
        "the bracket; gsl: GSL first; newton_only, gsl_only: that solver alone)",
    )
    cs2: Optional[float] = Field(
        None, description="constant_cs2 only: speed of sound squared, 0 < cs2 <= 1/3"
    )
    T_ref: float = Field(
        0.15, gt=0, description="GeV; constant_cs2 only: P = c T_ref^4 (T/T_ref)^(1 + 1/cs2)"
    )

    @field_validator("mu0")
    @classmethod
    def _mu0(cls, v: list[float]) -> list[float]:
        return _three_values(v, "(mu_B0, mu_S0, mu_Q0)", positive=True)

    @model_validator(mode="after")
    def _cs2(self) -> "EoSConfig":
        if self.type == "constant_cs2":
            if self.cs2 is None:
                raise _Problem("eos.cs2 must be a number for eos.type constant_cs2")
            if not 0.0 < self.cs2 <= 1.0 / 3.0:
                raise _Problem(f"eos.cs2 must be in (0, 1/3], got {_num(self.cs2)}")
        elif self.cs2 is not None:
            raise _Problem(
                f"eos.cs2 is not used by eos.type {self.type} (c_s^2 = 1/3); remove it or use "
                "eos.type constant_cs2"
            )
        return self


# --------------------------------------------------------------------------- viscosity

#: Second-order shear coefficients of each named set, as ratios: delta_pipi, tau_pipi and
#: lambda_piPi in units of tau_pi, phi6 and phi7 in units of 1/P (docs/physics.md §4).
SHEAR_SECOND_ORDER: dict[str, dict[str, Any]] = {
    "dnmr": {
        "delta_pipi": 4.0 / 3.0,
        "tau_pipi": 10.0 / 7.0,
        "lambda_piPi": 6.0 / 5.0,
        "phi6": 0.0,
        "phi7": 9.0 / 70.0,
        "vorticity": True,
    },
    "israel-stewart": {
        "delta_pipi": 4.0 / 3.0,
        "tau_pipi": 0.0,
        "lambda_piPi": 0.0,
        "phi6": 0.0,
        "phi7": 0.0,
        "vorticity": False,
    },
}

#: Second-order bulk coefficients: delta_PiPi in units of tau_Pi, lambda_Pipi in units of
#: (1/3 - c_s^2) tau_Pi, phi1 and phi3 in units of 1/P.
BULK_SECOND_ORDER: dict[str, dict[str, Any]] = {
    "dnmr": {"delta_PiPi": 2.0 / 3.0, "lambda_Pipi": 8.0 / 5.0, "phi1": 0.0, "phi3": 0.0},
    "israel-stewart": {"delta_PiPi": 2.0 / 3.0, "lambda_Pipi": 0.0, "phi1": 0.0, "phi3": 0.0},
}


def _yaml_off(value: Any) -> Any:
    """YAML 1.1 reads a bare ``off`` as false: take it as the string."""
    return "off" if value is False else value


def _resolve_coefficients(
    section: str, second_order: str, coefficients: BaseModel, table: dict[str, dict[str, Any]]
) -> None:
    """Fill the null coefficients from the named set; ``custom`` needs every one given."""
    names = list(type(coefficients).model_fields)
    if second_order == "custom":
        missing = [n for n in names if getattr(coefficients, n) is None]
        if missing:
            keys = ", ".join(f"{section}.coefficients.{n}" for n in missing)
            raise _Problem(
                f"{section}.second_order custom needs every coefficient given; missing {keys}"
            )
        return
    for name in names:
        if getattr(coefficients, name) is None:
            setattr(coefficients, name, table[second_order][name])


class ShearCoefficients(_Section):
    delta_pipi: Optional[float] = Field(None, ge=0, description="x tau_pi")
    tau_pipi: Optional[float] = Field(None, ge=0, description="x tau_pi")
    lambda_piPi: Optional[float] = Field(None, ge=0, description="x tau_pi")
    phi6: Optional[float] = Field(None, description="x 1/P")
    phi7: Optional[float] = Field(None, description="x 1/P")
    vorticity: Optional[bool] = Field(None, description="keep the vorticity term")


class ShearConfig(_Section):
    model: Literal["off", "constant", "piecewise"] = "off"
    eta_over_s: float = Field(0.08, ge=0, description="constant eta/s, or its value at T_kink")
    T_kink: float = Field(0.154, gt=0, description="GeV; piecewise only")
    slope_low: float = Field(0.0, description="1/GeV; d(eta/s)/dT below T_kink (piecewise)")
    slope_high: float = Field(0.0, description="1/GeV; d(eta/s)/dT above T_kink (piecewise)")
    eta_definition: Literal["entropy", "enthalpy"] = "entropy"
    tau_pi_coefficient: float = Field(5.0, gt=0, description="tau_pi = C eta/(e+P)")
    second_order: Literal["dnmr", "israel-stewart", "custom"] = "dnmr"
    coefficients: ShearCoefficients = Field(default_factory=ShearCoefficients)

    @field_validator("model", mode="before")
    @classmethod
    def _yaml_off(cls, value: Any) -> Any:
        return _yaml_off(value)

    @property
    def on(self) -> bool:
        return self.model != "off"

    @model_validator(mode="after")
    def _resolve(self) -> "ShearConfig":
        if self.on and self.eta_over_s <= 0:
            raise _Problem(
                f"hydro.shear.eta_over_s must be > 0 with hydro.shear.model {self.model} "
                "(tau_pi = C eta/(e+P) would vanish); use model off for an ideal fluid"
            )
        _resolve_coefficients("hydro.shear", self.second_order, self.coefficients, SHEAR_SECOND_ORDER)
        return self


class BulkCoefficients(_Section):
    delta_PiPi: Optional[float] = Field(None, ge=0, description="x tau_Pi")
    lambda_Pipi: Optional[float] = Field(None, ge=0, description="x (1/3 - c_s^2) tau_Pi")
    phi1: Optional[float] = Field(None, description="x 1/P")
    phi3: Optional[float] = Field(None, description="x 1/P")


class BulkConfig(_Section):
    model: Literal["off", "constant", "cs2_dependent", "peaked"] = "off"
    zeta_over_s: float = Field(0.0, ge=0, description="constant value / A / peak value")
    power: float = Field(2.0, gt=0, description="cs2_dependent: zeta/s = A (1/3 - c_s^2)^power")
    T_peak: float = Field(0.165, gt=0, description="GeV; peaked only")
    width: float = Field(0.01, gt=0, description="GeV; peaked only")
    skew: float = Field(0.0, gt=-1, lt=1, description="peaked only")
    tau_Pi_coefficient: float = Field(
        1.0 / 15.0, gt=0, description="tau_Pi = C zeta/((1/3 - c_s^2)^2 (e+P))"
    )
    tau_Pi_min: float = Field(0.0, ge=0, description="fm/c; lower bound on tau_Pi")
    second_order: Literal["dnmr", "israel-stewart", "custom"] = "dnmr"
    coefficients: BulkCoefficients = Field(default_factory=BulkCoefficients)

    @field_validator("model", mode="before")
    @classmethod
    def _yaml_off(cls, value: Any) -> Any:
        return _yaml_off(value)

    @property
    def on(self) -> bool:
        return self.model != "off"

    @model_validator(mode="after")
    def _resolve(self) -> "BulkConfig":
        if self.on and self.zeta_over_s <= 0:
            raise _Problem(
                f"hydro.bulk.zeta_over_s must be > 0 with hydro.bulk.model {self.model} "
                "(tau_Pi would vanish); use model off for no bulk viscosity"
            )
        _resolve_coefficients("hydro.bulk", self.second_order, self.coefficients, BULK_SECOND_ORDER)
        return self


class RegulatorConfig(_Section):
    max_inverse_reynolds: Optional[float] = Field(
        None, gt=0, description="bound on sqrt(pi:pi)/P; null = off"
    )
    max_bulk_inverse_reynolds: Optional[float] = Field(
        None, gt=0, description="bound on |Pi|/P; null = off"
    )


class DiffusionConfig(_Section):
    """Charge diffusion: tau_V D V_X + V_X = sum_Y kappa_XY nabla^mu(mu_Y/T), kappa = (kappa/T^2) T^2
    (constant) or the kinetic ansatz (kinetic), tau_V = tau_coefficient / T (covariant, first order in
    gradients; docs/config.md)."""

    model: Literal["off", "constant", "kinetic"] = "off"
    kappa_over_T2: Union[float, list[list[float]]] = Field(
        0.0, description="constant: kappa/T^2, one number (the same for every charge, no cross terms) or a 3 x 3 matrix (B, S, Q)"
    )
    kinetic_coefficient: float = Field(
        0.4, gt=0, description="kinetic: C of kappa_X = (C/T) n_X [coth(mu_X/T)/3 - n_X T/(e + P)]"
    )
    tau_coefficient: float = Field(1.0, gt=0, description="tau_V = tau_coefficient / T")

    @field_validator("kappa_over_T2")
    @classmethod
    def _matrix(cls, v: Any) -> Any:
        if isinstance(v, list):
            if len(v) != 3 or any(not isinstance(r, list) or len(r) != 3 for r in v):
                raise ValueError("must be a number or a 3 x 3 matrix (rows B, S, Q)")
            m = [[float(x) for x in r] for r in v]
            for i in range(3):
                for j in range(3):
                    if not math.isfinite(m[i][j]) or m[i][j] != m[j][i]:
                        raise ValueError("must be a finite symmetric matrix (Onsager)")
            # positive semi-definite: the entropy production V.nabla(mu/T) must not be negative
            import numpy as np

            if float(np.linalg.eigvalsh(np.asarray(m)).min()) < -1e-12:
                raise ValueError("must be positive semi-definite (non-negative entropy production)")
            return m
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"must be >= 0, got {_num(v)}")
        return float(v)

    @property
    def on(self) -> bool:
        return self.model != "off"

    def matrix(self) -> list[float]:
        """kappa/T^2 as 9 numbers, row-major."""
        k = self.kappa_over_T2
        if isinstance(k, list):
            return [float(x) for row in k for x in row]
        return [float(k) if i == j else 0.0 for i in range(3) for j in range(3)]


class HydroConfig(_Section):
    charges: list[Literal["B", "S", "Q"]] = Field(
        default_factory=list,
        description="conserved charges evolved (any of B, S, Q); [] = none, no charge work at all",
    )
    diffusion: DiffusionConfig = Field(default_factory=DiffusionConfig)
    shear: ShearConfig = Field(default_factory=ShearConfig)
    bulk: BulkConfig = Field(default_factory=BulkConfig)
    initial: Literal["auto", "zero", "navier_stokes", "analytic"] = "auto"
    navier_stokes_bound: float = Field(
        0.5,
        ge=0,
        le=1,
        description="navier_stokes start: pi and Pi scaled down where (|Pi| + sqrt(2/3) sqrt(pi:pi))/P "
        "exceeds this bound; 0 = unbounded",
    )
    max_knudsen: Optional[float] = Field(
        30.0,
        gt=0,
        description="particles with max(tau_pi, tau_Pi) x deformation rate above this are evolved as ideal fluid "
        "at their T^{tau mu}, until it falls below half of it; null = off",
    )
    regulator: RegulatorConfig = Field(default_factory=RegulatorConfig)

    @field_validator("charges")
    @classmethod
    def _unique_charges(cls, v: list[str]) -> list[str]:
        for c in set(v):
            if v.count(c) > 1:
                raise ValueError(f"lists {c} twice")
        return list(v)

    @property
    def viscous(self) -> bool:
        """Shear or bulk viscosity is on."""
        return self.shear.on or self.bulk.on


# --------------------------------------------------------------------------- the whole run


def axes_used(dimension: int, coordinates: str) -> tuple[bool, bool]:
    """(transverse axes x, y, z present, eta_s axis present) for a geometry."""
    if coordinates == "milne":
        return dimension != 1, dimension in (1, 3)
    return True, False


#: Initial-condition types read from files made by other tools or by hand (event-by-event
#: states): sph.adaptive_h.enabled auto turns adaptive smoothing lengths on for them in Milne
#: coordinates.
FILE_STATES = ("trento", "ccake", "grid3d", "file")


class RunConfig(_Section):
    dimension: Literal[1, 2, 3] = 2
    coordinates: Literal["milne", "cartesian"] = "milne"
    threads: Optional[int] = Field(None, ge=1, description="OpenMP threads, null = all")
    initial_conditions: InitialConditions
    sph: SPHConfig = Field(default_factory=SPHConfig)
    time: TimeConfig = Field(default_factory=TimeConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    eos: EoSConfig = Field(default_factory=EoSConfig)
    hydro: HydroConfig = Field(default_factory=HydroConfig)
    freezeout: FreezeoutConfig = Field(default_factory=FreezeoutConfig)
    sources: list[Source] = Field(default_factory=list, description="source terms (jets, deposit files)")

    @field_validator("dimension", mode="after")
    @classmethod
    def _int_dimension(cls, value: Any) -> int:
        return int(value)

    @property
    def adaptive_h(self) -> bool:
        """sph.adaptive_h.enabled with auto resolved: on for the events of heavy-ion collisions,
        the Milne initial states read from files (:data:`FILE_STATES`: TRENTo, CCAKE, 3D grids,
        grid files -- lumpy, with dilute edges, whose expanding fluid thins out inside a fixed
        kernel); off for the built-in smooth states and for Cartesian states (shock tubes and other
        test set-ups), whose fixed-h results conserve energy exactly and converge as measured
        (docs/physics.md §5.1, docs/config.md)."""
        enabled = self.sph.adaptive_h.enabled
        if enabled == "auto":
            return self.initial_conditions.type in FILE_STATES and self.coordinates == "milne"
        return bool(enabled)

    @property
    def isolation(self) -> str:
        """freezeout.isolation with auto resolved: all with adaptive smoothing lengths, live with a
        fixed h (where the thinned-out edge is truly alone)."""
        mode = self.freezeout.isolation
        return ("all" if self.adaptive_h else "live") if mode == "auto" else mode

    @model_validator(mode="after")
    def _cross_checks(self) -> "RunConfig":
        ic = self.initial_conditions
        dim, coords = ic.requirement()
        if (dim is not None and dim != self.dimension) or (
            coords is not None and coords != self.coordinates
        ):
            need = ", ".join(
                part
                for part in (
                    f"dimension {dim}" if dim is not None else "",
                    f"coordinates {coords}" if coords is not None else "",
                )
                if part
            )
            raise _Problem(
                f"initial_conditions.type {ic.type} requires {need}, got dimension "
                f"{self.dimension}, coordinates {self.coordinates}"
            )
        if self.coordinates == "milne" and ic.tau0 <= 0:
            raise _Problem(f"initial_conditions.tau0 must be > 0 in Milne coordinates, got {_num(ic.tau0)}")

        transverse, eta = axes_used(self.dimension, self.coordinates)
        if isinstance(ic, (FileIC, _ExternalIC)):
            for key in ("spacing", "spacing_eta"):
                if getattr(ic, key) is not None:
                    raise _Problem(
                        f"initial_conditions.{key} must be null for type {ic.type} "
                        "(the grid spacing comes from the file's axes)"
                    )
        else:
            if not transverse and ic.spacing is not None:
                raise _Problem(
                    f"initial_conditions.spacing is not used by type {ic.type} "
                    "(no x, y axes); remove it"
                )
            if not eta and ic.spacing_eta is not None:
                raise _Problem(
                    f"initial_conditions.spacing_eta is not used by type {ic.type} "
                    "(no eta_s axis); remove it"
                )
            if transverse and ic.spacing is None:
                raise _Problem(f"initial_conditions.spacing must be a number for type {ic.type}")
            if eta and ic.spacing_eta is None:
                raise _Problem(f"initial_conditions.spacing_eta must be a number for type {ic.type}")
            half = getattr(ic, "extent", None)
            if transverse and half is not None and ic.spacing >= half:
                raise _Problem(
                    f"initial_conditions.spacing must be < initial_conditions.extent "
                    f"({_num(half)}), got {_num(ic.spacing)}"
                )
            half_eta = getattr(ic, "eta_max", None)
            if eta and half_eta is not None and ic.spacing_eta >= half_eta:
                raise _Problem(
                    f"initial_conditions.spacing_eta must be < initial_conditions.eta_max "
                    f"({_num(half_eta)}), got {_num(ic.spacing_eta)}"
                )

        if isinstance(ic, BlobIC):
            if ic.velocity is None:
                ic.velocity = [0.0] * self.dimension
            if len(ic.velocity) != self.dimension:
                raise _Problem(
                    f"initial_conditions.velocity must have {self.dimension} components "
                    f"(dimension {self.dimension}), got {len(ic.velocity)}"
                )
            speed = math.sqrt(sum(v * v for v in ic.velocity))
            if speed >= 1:
                raise _Problem(f"initial_conditions.velocity must have |v| < 1, got |v| = {speed:.6g}")

        # Smoothing lengths: resolved from the spacing of the axes that exist. For `file`
        # the spacing comes from the file's axes (see _resolve_file(), run after validation).
        if self.sph.h is None and transverse and ic.spacing is not None:
            self.sph.h = 2.0 * ic.spacing
        if self.sph.h_eta is None and eta and ic.spacing_eta is not None:
            self.sph.h_eta = 2.0 * ic.spacing_eta

        if self.time.tau_end <= ic.tau0:
            raise _Problem(
                f"time.tau_end must be > initial_conditions.tau0 ({_num(ic.tau0)}), "
                f"got {_num(self.time.tau_end)}"
            )
        if self.output.times is None:
            self.output.times = [self.time.tau_end]
        else:
            if not self.output.times:
                raise _Problem("output.times must not be empty (use null for [time.tau_end])")
            times = sorted(self.output.times)
            for t in times:
                if not ic.tau0 < t <= self.time.tau_end:
                    raise _Problem(
                        f"output.times entries must lie in (tau0, tau_end] = "
                        f"({_num(ic.tau0)}, {_num(self.time.tau_end)}], got {_num(t)}"
                    )
            for a, b in zip(times, times[1:]):
                if a == b:
                    raise _Problem(f"output.times has a duplicate entry {_num(a)}")
            # The run always ends at tau_end with a snapshot of the final state.
            if times[-1] != self.time.tau_end:
                times.append(self.time.tau_end)
            self.output.times = times
        self._viscous_checks()
        self._charge_checks()
        self._source_checks()
        return self

    def _source_checks(self) -> None:
        """Sources need a transverse plane; defaults resolved (written out in the output)."""
        if not self.sources:
            return
        if self.dimension == 1:
            raise _Problem("sources need (2+1)D or (3+1)D (the jets move in the transverse plane), got dimension 1")
        tau0 = self.initial_conditions.tau0
        for i, src in enumerate(self.sources):
            if src.slab_width is None:
                src.slab_width = 0.1 if self.coordinates == "milne" else 1.0
            if isinstance(src, DijetSource):
                if src.tau_form is None:
                    src.tau_form = float(tau0)
                if not src.tau_form >= tau0:
                    raise _Problem(
                        f"sources[{i}].tau_form must be >= initial_conditions.tau0 = {_num(tau0)}, got {_num(src.tau_form)}"
                    )

    def _charge_checks(self) -> None:
        """Charges need an EoS that has them; initial chemical potentials need their charge."""
        charges = self.hydro.charges
        if self.hydro.diffusion.on and not charges:
            raise _Problem("hydro.diffusion needs conserved charges: list them in hydro.charges")
        if charges and self.eos.type == "constant_cs2":
            raise _Problem(
                "hydro.charges needs an EoS with charges; eos.type constant_cs2 has none "
                "(use conformal, conformal_diagonal, tanh_conformal or lattice)"
            )
        ic = self.initial_conditions
        mu_over_T = getattr(ic, "mu_over_T", None)
        if mu_over_T is not None:
            for name, value in zip(("B", "S", "Q"), mu_over_T):
                if value != 0.0 and name not in charges:
                    raise _Problem(
                        f"initial_conditions.mu_over_T gives mu_{name}/T = {_num(value)}, but charge "
                        f"{name} is not in hydro.charges {list(charges)}"
                    )

    def _viscous_checks(self) -> None:
        """Cross-checks of hydro, eos and initial_conditions: every mode named either works or
        is rejected here (none is a silent no-op)."""
        ic = self.initial_conditions
        hydro, eos = self.hydro, self.eos
        shear, bulk = hydro.shear, hydro.bulk

        if ic.type in ("gubser", "longitudinal") and eos.type != "conformal":
            raise _Problem(
                f"initial_conditions.type {ic.type} is a solution for eos.type conformal only, "
                f"got eos.type {eos.type}"
            )
        if bulk.on:
            conformal = eos.type == "conformal" or (eos.cs2 is not None and eos.cs2 >= 1.0 / 3.0)
            if conformal:
                what = "eos.type conformal" if eos.type == "conformal" else "eos.cs2 = 1/3"
                raise _Problem(
                    f"hydro.bulk.model {bulk.model} needs eos.type constant_cs2 with eos.cs2 < 1/3, "
                    f"got {what}: a conformal fluid has no bulk viscosity (cs2_dependent gives "
                    "zeta = 0 exactly, and tau_Pi = C zeta/((1/3 - c_s^2)^2 (e+P)) diverges)"
                )

        if isinstance(ic, GubserIC):
            if ic.viscous is None:
                ic.viscous = shear.on
            if ic.viscous:
                _check_viscous_gubser(self)

        regulator = hydro.regulator
        if regulator.max_inverse_reynolds is not None and not shear.on:
            raise _Problem(
                "hydro.regulator.max_inverse_reynolds bounds the shear stress: it needs "
                "hydro.shear.model constant or piecewise (shear is off); remove it"
            )
        if regulator.max_bulk_inverse_reynolds is not None and not bulk.on:
            raise _Problem(
                "hydro.regulator.max_bulk_inverse_reynolds bounds the bulk pressure: it needs a "
                "hydro.bulk.model (bulk is off); remove it"
            )

        provides = self.provides_viscous_initial_state()
        if hydro.initial in ("navier_stokes", "analytic") and not hydro.viscous:
            raise _Problem(
                f"hydro.initial {hydro.initial} needs viscosity: set hydro.shear.model or "
                "hydro.bulk.model (both are off)"
            )
        if hydro.initial == "analytic" and not provides:
            raise _Problem(
                f"hydro.initial analytic: initial_conditions.type {ic.type} provides no analytic "
                "viscous state (only gubser with initial_conditions.viscous true does); use "
                "auto, zero or navier_stokes"
            )

    def provides_viscous_initial_state(self) -> bool:
        """The initial conditions carry their own shear stress (viscous Gubser flow)."""
        ic = self.initial_conditions
        if getattr(ic, "free_streaming", None) is not None:  # Landau matching gives pi and Pi
            return True
        if isinstance(ic, _ExternalIC):  # known once the file is inspected (_resolve_external)
            return ic._viscous_data is not False
        return isinstance(ic, GubserIC) and bool(ic.viscous)

    def viscous_initialisation(self) -> str:
        """How the engine's pi and Pi start: ``none`` (ideal run), ``zero``, ``navier_stokes``
        (the engine sets pi = 2 eta sigma, Pi = -zeta theta) or ``analytic`` (from the initial
        conditions). ``hydro.initial: auto`` is analytic where the initial conditions provide a
        viscous state, else navier_stokes."""
        if not self.hydro.viscous:
            return "none"
        if self.hydro.initial == "auto":
            return "analytic" if self.provides_viscous_initial_state() else "navier_stokes"
        return self.hydro.initial

    # ---------------------------------------------------------------- helpers

    def axes(self) -> tuple[bool, bool]:
        """(transverse axes present, eta_s axis present) for this run's geometry."""
        return axes_used(self.dimension, self.coordinates)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of every key (defaults included), in the documented key order."""
        return self.model_dump(mode="python")

    def resolved_yaml(self) -> str:
        """The complete configuration as YAML: every default written out, derived values
        (sph.h, sph.h_eta, output.times, blob velocity) resolved. Loading it back gives an
        equal RunConfig."""
        header = "# relsph resolved configuration (every default written out)\n"
        return header + yaml.dump(
            self.to_dict(), Dumper=_Dumper, sort_keys=False, default_flow_style=False
        )


#: The Israel-Stewart coefficients of the viscous Gubser solution (docs/physics.md §10.1).
_GUBSER_COEFFICIENTS = {"delta_pipi": 4.0 / 3.0, "tau_pipi": 0.0, "phi7": 0.0}


def _check_viscous_gubser(cfg: RunConfig) -> None:
    """The semi-analytic viscous Gubser state exists for constant eta/s (eta = (eta/s) s) and
    Israel-Stewart coefficients delta_pipi = 4/3 tau_pi, tau_pipi = phi7 = 0, no bulk."""
    shear = cfg.hydro.shear
    why = "initial_conditions.viscous: the viscous Gubser solution needs"
    hint = "(or set initial_conditions.viscous false for the ideal Gubser profile)"
    if not shear.on:
        raise _Problem(f"{why} hydro.shear.model constant, got off {hint}")
    if shear.model != "constant":
        raise _Problem(f"{why} hydro.shear.model constant, got {shear.model} {hint}")
    if shear.eta_definition != "entropy":
        raise _Problem(f"{why} hydro.shear.eta_definition entropy, got {shear.eta_definition} {hint}")
    if cfg.hydro.bulk.on:
        raise _Problem(f"{why} hydro.bulk.model off, got {cfg.hydro.bulk.model} {hint}")
    for name, want in _GUBSER_COEFFICIENTS.items():
        got = getattr(shear.coefficients, name)
        if abs(got - want) > 1e-12 * max(1.0, abs(want)):
            raise _Problem(
                f"{why} hydro.shear.coefficients.{name} = {_num(want)} (Israel-Stewart: "
                f"hydro.shear.second_order israel-stewart), got {_num(got)} from second_order "
                f"{shear.second_order} {hint}"
            )


class _Dumper(yaml.SafeDumper):
    """Block-style mappings, flow-style lists of scalars ([1.5, 2.0])."""


def _represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.Node:
    flow = all(not isinstance(x, (list, dict)) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _represent_list)


# --------------------------------------------------------------------------- error conversion


def _num(value: Any) -> str:
    """Format a number for a message: 0.0 -> '0', 0.1 -> '0.1'."""
    if isinstance(value, bool):
        return repr(value)
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e16:
            return str(int(value))
        return repr(value)
    return str(value)


def _three_values(v: list[float], names: str, positive: bool = False) -> list[float]:
    """One value per charge, in the order B, S, Q: three finite numbers (> 0 when ``positive``)."""
    if len(v) != 3:
        raise ValueError(f"must have 3 values {names}, got {len(v)}")
    for x in v:
        if not math.isfinite(x):
            raise ValueError(f"values must be finite, got {_num(x)}")
        if positive and not x > 0:
            raise ValueError(f"every value must be > 0, got {_num(x)}")
    return [float(x) for x in v]


def _got(value: Any) -> str:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return _num(value)
    if isinstance(value, str):
        return repr(value)
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    return repr(value)


def _expected_list(text: str) -> str:
    """Pydantic's "'rk2', 'rk3' or 'rk4'" -> "rk2, rk3, rk4"."""
    return text.replace(" or ", ", ").replace("'", "")


def _dotted(loc: Iterable[Any]) -> str:
    parts = list(loc)
    # A discriminated union puts the tag in the location: initial_conditions.gubser.q
    if len(parts) >= 2 and parts[0] == "initial_conditions" and parts[1] in IC_TYPES:
        del parts[1]
    if len(parts) >= 3 and parts[0] == "sources" and parts[2] in SOURCE_TYPES:
        del parts[2]
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out


_TYPE_WORDS = {
    "float_type": "a number",
    "float_parsing": "a number",
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "string_type": "a string",
    "bool_type": "true or false",
    "list_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
}


def _one_error(err: dict[str, Any]) -> str:
    kind = err["type"]
    key = _dotted(err["loc"])
    ctx = err.get("ctx") or {}
    value = err.get("input")
    if kind == "extra_forbidden":
        return f"unknown key {key}"
    if kind == "missing":
        return f"missing required key {key}"
    if kind in ("union_tag_not_found", "union_tag_invalid"):
        # the two tagged unions: sources[i] and initial_conditions
        tags = ", ".join(SOURCE_TYPES if key.startswith("sources") else IC_TYPES)
        if kind == "union_tag_not_found":
            return f"{key}.type is required (one of {tags})"
        return f"{key}.type must be one of {tags}, got {_got(ctx.get('tag'))}"
    if kind == "literal_error":
        return f"{key} must be one of {_expected_list(str(ctx.get('expected', '')))}, got {_got(value)}"
    if kind in _TYPE_WORDS:
        return f"{key} must be {_TYPE_WORDS[kind]}, got {_got(value)}"
    if kind == "finite_number":
        return f"{key} must be a finite number, got {_got(value)}"
    bounds = {
        "greater_than": (">", "gt"),
        "greater_than_equal": (">=", "ge"),
        "less_than": ("<", "lt"),
        "less_than_equal": ("<=", "le"),
    }
    if kind in bounds:
        op, name = bounds[kind]
        return f"{key} must be {op} {_num(ctx.get(name))}, got {_got(value)}"
    if kind == "string_too_short":
        return f"{key} must not be empty"
    if kind == "value_error":
        error = ctx.get("error")
        if isinstance(error, _Problem):
            return str(error)
        msg = str(error) if error is not None else err["msg"]
        return f"{key}: {msg}" if key else msg
    msg = err["msg"]
    return f"{key}: {msg[:1].lower()}{msg[1:]}" if key else msg


def _convert(exc: ValidationError) -> ConfigError:
    messages: list[str] = []
    for err in exc.errors():
        text = _one_error(err)
        if text not in messages:
            messages.append(text)
    return ConfigError("; ".join(messages))


# --------------------------------------------------------------------------- loading


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads exponent floats without a dot (``1e-3``) as numbers, as
    YAML 1.2 does; PyYAML's YAML 1.1 resolver would read them as strings."""


_Loader.yaml_implicit_resolvers = {
    key: list(value) for key, value in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def yaml_load(text: str) -> Any:
    """Parse YAML as relsph does (safe loading; ``1e-3`` is a number)."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader


def _set_path(data: dict[str, Any], dotted: str, value: Any, raw: str) -> None:
    keys = dotted.split(".")
    if any(not k for k in keys):
        raise ConfigError(f"--set {raw!r}: malformed key {dotted!r}")
    node: Any = data
    for depth, k in enumerate(keys[:-1]):
        child = node.get(k)
        if child is None:
            child = node[k] = {}
        elif not isinstance(child, dict):
            where = ".".join(keys[: depth + 1])
            raise ConfigError(f"--set {dotted}: {where} is not a mapping")
        node = child
    node[keys[-1]] = value


def _parse_override(item: str) -> tuple[str, Any]:
    if "=" not in item:
        raise ConfigError(f"--set expects key=value, got {item!r}")
    key, _, text = item.partition("=")
    key = key.strip()
    if not key:
        raise ConfigError(f"--set expects key=value, got {item!r}")
    try:
        value = yaml_load(text) if text.strip() else None
    except yaml.YAMLError as exc:
        reason = str(getattr(exc, "problem", None) or "invalid YAML")
        raise ConfigError(f"--set {key}: cannot parse value {text!r} as YAML ({reason})") from None
    return key, value


def apply_overrides(data: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Apply ``dotted.key=value`` overrides (value parsed as YAML) to a copy of ``data``.

    Setting ``initial_conditions.type`` to a different type replaces the whole
    ``initial_conditions`` section by that type's defaults first; the other
    ``initial_conditions.*`` overrides are applied on top, whatever their order.
    """
    data = copy.deepcopy(data)
    parsed = [_parse_override(item) for item in overrides]
    for key, value in parsed:
        if key == "initial_conditions.type":
            section = data.get("initial_conditions")
            old = section.get("type") if isinstance(section, dict) else None
            if value != old:
                data["initial_conditions"] = {"type": value}
    for key, value in parsed:
        if key == "initial_conditions.type":
            continue
        _set_path(data, key, value, key)
    # ensure the type is set last so that it is not clobbered by e.g. --set initial_conditions={}
    for key, value in parsed:
        if key == "initial_conditions.type":
            _set_path(data, key, value, key)
    return data


def _resolve_file(cfg: RunConfig, base_dir: Path) -> RunConfig:
    """For ``type: file``: check the path, store it absolute, and resolve sph.h / sph.h_eta
    from the spacing of the file's axes (read with relsph.ic.grid.read_grid)."""
    ic = cfg.initial_conditions
    if not isinstance(ic, FileIC):
        return cfg
    p = Path(ic.path).expanduser()
    if not p.is_absolute():
        p = base_dir / p
    if not p.is_file():
        raise ConfigError(f"initial_conditions.path: file not found: {p}")
    ic.path = str(p.resolve())
    transverse, eta = cfg.axes()
    if (transverse and cfg.sph.h is None) or (eta and cfg.sph.h_eta is None):
        from relsph.ic import InitialConditionError
        from relsph.ic.grid import read_grid

        try:
            grid = read_grid(ic.path, cfg.dimension, cfg.coordinates, ic.field)
        except InitialConditionError as exc:
            raise ConfigError(str(exc)) from None
        spacing = dict(zip(grid.geometry.axes, grid.spacing))
        if transverse and cfg.sph.h is None:
            cfg.sph.h = 2.0 * max(v for k, v in spacing.items() if k != "eta")
        if eta and cfg.sph.h_eta is None:
            cfg.sph.h_eta = 2.0 * spacing["eta"]
    return cfg


def _resolve_external(cfg: RunConfig, base_dir: Path) -> RunConfig:
    """For ``type: trento``, ``ccake``, ``grid3d``: store the file path absolute, inspect the file
    (relsph.ic.external.inspect) for sph.h / sph.h_eta (twice the grid steps) and for whether it
    carries an initial viscous state (hydro.initial auto / analytic)."""
    ic = cfg.initial_conditions
    if not isinstance(ic, _ExternalIC):
        return cfg
    from relsph.ic import InitialConditionError
    from relsph.ic.external import EXTERNAL_TYPES, inspect

    key = EXTERNAL_TYPES[ic.type]
    p = Path(getattr(ic, key)).expanduser()
    if not p.is_absolute():
        p = base_dir / p
    if not p.is_file():
        raise ConfigError(f"initial_conditions.{key}: file not found: {p}")
    setattr(ic, key, str(p.resolve()))
    try:
        facts = inspect(ic, cfg.dimension, cfg.coordinates)
    except InitialConditionError as exc:
        raise ConfigError(str(exc)) from None
    ic._viscous_data = facts.viscous
    transverse, eta = cfg.axes()
    if transverse and cfg.sph.h is None:
        cfg.sph.h = 2.0 * facts.spacing
    if eta and cfg.sph.h_eta is None and facts.spacing_eta is not None:
        cfg.sph.h_eta = 2.0 * facts.spacing_eta
    if cfg.hydro.initial == "analytic" and not facts.viscous:
        raise ConfigError(
            f"hydro.initial analytic: initial_conditions.{key} {p.name} carries no initial shear "
            "stress or bulk pressure; use auto, zero or navier_stokes"
        )
    return cfg


def config_from_dict(d: dict[str, Any], base_dir: str | Path | None = None) -> RunConfig:
    """Validate a configuration mapping. Relative ``initial_conditions.path`` values are taken
    relative to ``base_dir`` (default: the current directory) and stored absolute."""
    if not isinstance(d, dict):
        raise ConfigError(f"the configuration must be a mapping of keys, got {_got(d)}")
    try:
        cfg = RunConfig.model_validate(d)
    except ValidationError as exc:
        raise _convert(exc) from None
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    return _resolve_sources(_resolve_external(_resolve_file(cfg, base), base), base)


def _resolve_sources(cfg: RunConfig, base_dir: Path) -> RunConfig:
    """Deposit files of ``sources``: relative paths are taken relative to the config's folder,
    checked and stored absolute."""
    for i, src in enumerate(cfg.sources):
        if isinstance(src, FileSource):
            p = Path(src.path).expanduser()
            if not p.is_absolute():
                p = base_dir / p
            if not p.is_file():
                raise ConfigError(f"sources[{i}].path: file not found: {p}")
            src.path = str(p.resolve())
    return cfg


def load_config(path: str | Path, overrides: Iterable[str] = ()) -> RunConfig:
    """Read a YAML configuration file, apply ``--set`` style overrides, validate."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"file not found: {path}") from None
    except IsADirectoryError:
        raise ConfigError(f"not a file: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise ConfigError(f"cannot read {path}: {reason}") from None
    try:
        data = yaml_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        reason = getattr(exc, "problem", None) or "invalid YAML"
        raise ConfigError(f"{path}:{where}: {reason}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of keys, got {_got(data)}")
    data = apply_overrides(data, overrides)
    return config_from_dict(data, base_dir=path.parent)
