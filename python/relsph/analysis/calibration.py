"""Calibration of the TRENTo normalisation to a measured charged-particle multiplicity.

With ``interpretation: entropy_density`` relsph takes s(tau0, x) = normalisation * grid(x), so the
initial entropy per unit space-time rapidity is

    dS/deta|_0 = tau0 * integral s d^2x = tau0 * normalisation * mult,   mult = step^2 * sum(grid)

(TRENTo's ``mult``). Ideal hydrodynamics conserves it; viscous hydrodynamics produces entropy,
dS/deta|_final = (1 + delta) dS/deta|_0 with a measurable fraction delta (the run's conservation
table, column ``entropy``). The final entropy per charged particle fixes the multiplicity:

    dN_ch/deta ~= dS/deta|_final / (S/N_ch).

:data:`ENTROPY_PER_CHARGED` is the measured ratio at the LHC: dS/dy = 11335 +- 1188 in 0-10 %
Pb+Pb at sqrt(s_NN) = 2.76 TeV (P. Hanus, A. Mazeliauskas, K. Reygers, PRC 100, 064904 (2019),
abstract and Sec. III, from identified spectra and HBT radii) over ALICE's dN_ch/deta = 1447.5
in 0-10 % (the mean of 1601 +- 60 in 0-5 % and 1294 +- 49 in 5-10 %; ALICE, PRL 106, 032301
(2011)), i.e. 7.83 +- 0.85 per charged particle per unit of (pseudo)rapidity at mid-rapidity.
:func:`trento_normalisation` returns the normalisation that makes a sample of events hit a
target dN_ch/deta on average, e.g. :data:`ALICE_PBPB_5020_0_5` = 1943 (0-5 % Pb+Pb at 5.02 TeV;
ALICE, PRL 116, 222302 (2016)). docs/initial_conditions.md ("Calibration") has the recipe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np

from relsph.errors import one_line

__all__ = [
    "ALICE_PBPB_5020_0_5",
    "ENTROPY_PER_CHARGED",
    "ENTROPY_PER_CHARGED_ERROR",
    "CalibrationError",
    "Normalisation",
    "event_entropy",
    "initial_entropy",
    "energy_normalisation",
    "trento_normalisation",
]

#: dN_ch/deta in 0-5 % Pb+Pb at sqrt(s_NN) = 5.02 TeV, |eta| < 0.5 (ALICE, PRL 116, 222302 (2016)).
ALICE_PBPB_5020_0_5 = 1943.0
#: (dS/dy)/(dN_ch/deta) at mid-rapidity: 11335 / ((1601 + 1294)/2) (see the module docstring).
ENTROPY_PER_CHARGED = 11335.0 / (0.5 * (1601.0 + 1294.0))
#: its uncertainty, from the 10.5 % of dS/dy and the 3.8 % of dN_ch/deta in quadrature.
ENTROPY_PER_CHARGED_ERROR = ENTROPY_PER_CHARGED * math.hypot(1188.0 / 11335.0, 0.038)


class CalibrationError(ValueError):
    """Bad calibration input; one line ``relsph: calibration: ...``."""

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message, "relsph: calibration: "))


@dataclass(frozen=True)
class Normalisation:
    """The result of :func:`trento_normalisation`.

    ``normalisation`` [1/fm^3 per grid unit] and its relative statistical error (the standard
    error of the sample's mean mult); ``target_entropy`` = the initial dS/deta the normalisation
    aims at; ``mean_mult`` / ``std_mult`` of the sample (grid units x fm^2); ``events``.
    """

    normalisation: float
    relative_error: float
    target_entropy: float
    mean_mult: float
    std_mult: float
    events: int
    tau0: float
    entropy_per_charged: float
    entropy_increase: float


def _mult(event: Any, grid_step: Optional[float]) -> float:
    """step^2 sum(grid) of a GlauberEvent, TrentoEvent or a bare 2-D grid."""
    grid = getattr(event, "grid", event)
    grid = np.asarray(grid, dtype=np.float64)
    if grid.ndim != 2 or not np.all(np.isfinite(grid)) or np.any(grid < 0):
        raise CalibrationError("an event's grid is not a finite, non-negative 2-D array")
    if grid_step is None:
        mult = getattr(event, "mult", None)
        if mult is None:
            mult = getattr(event, "properties", {}).get("mult")
        if mult is None:
            raise CalibrationError("give grid_step [fm]: the event carries no mult = step^2 sum(grid)")
        return float(mult)
    return float(grid_step) ** 2 * float(grid.sum())


def event_entropy(event: Any, normalisation: float, tau0: float, grid_step: Optional[float] = None) -> float:
    """Initial dS/deta = tau0 * normalisation * mult of one event (entropy_density interpretation)."""
    return float(tau0) * float(normalisation) * _mult(event, grid_step)


def trento_normalisation(
    events: Sequence[Any],
    target_dNch_deta: float = ALICE_PBPB_5020_0_5,
    tau0: float = 0.6,
    entropy_per_charged: float = ENTROPY_PER_CHARGED,
    entropy_increase: float = 0.0,
    grid_step: Optional[float] = None,
) -> Normalisation:
    """``initial_conditions.normalisation`` (interpretation entropy_density) for which the events
    give, on average, ``target_dNch_deta``.

    ``events``: GlauberEvent (``relsph.ic.glauber``), TrentoEvent (``relsph.ic.trento``) or 2-D
    grids (then ``grid_step`` [fm] is needed); ``tau0`` [fm/c] is the run's initial time;
    ``entropy_increase`` = delta, the fraction of entropy viscous hydrodynamics adds
    (dS_final = (1 + delta) dS_initial; 0 for ideal hydro). The target initial entropy is
    ``target * entropy_per_charged / (1 + delta)`` and the normalisation that / (tau0 <mult>).
    """
    for name, value in (("target_dNch_deta", target_dNch_deta), ("tau0", tau0),
                        ("entropy_per_charged", entropy_per_charged)):  # fmt: skip
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise CalibrationError(f"{name} must be a number > 0, got {value!r}")
    if not (math.isfinite(entropy_increase) and entropy_increase > -1.0):
        raise CalibrationError(f"entropy_increase must be > -1, got {entropy_increase!r}")
    if grid_step is not None and not (math.isfinite(grid_step) and grid_step > 0):
        raise CalibrationError(f"grid_step must be > 0 fm, got {grid_step!r}")
    mults = np.array([_mult(ev, grid_step) for ev in events], dtype=np.float64)
    if mults.size < 2:
        raise CalibrationError(f"need at least 2 events for the mean and its error, got {mults.size}")
    if np.any(mults <= 0):
        raise CalibrationError(f"event {int(np.argmax(mults <= 0))} is empty (mult = 0)")
    mean = float(mults.mean())
    std = float(mults.std(ddof=1))
    target = float(target_dNch_deta) * float(entropy_per_charged) / (1.0 + float(entropy_increase))
    return Normalisation(
        normalisation=target / (float(tau0) * mean),
        relative_error=std / math.sqrt(mults.size) / mean,
        target_entropy=target,
        mean_mult=mean,
        std_mult=std,
        events=int(mults.size),
        tau0=float(tau0),
        entropy_per_charged=float(entropy_per_charged),
        entropy_increase=float(entropy_increase),
    )


def initial_entropy(cfg: Any) -> float:
    """dS/deta at tau0 of a run configuration (a :class:`relsph.config.RunConfig`): the total
    entropy of the engine's initial state (``Simulation.conservation()['entropy']``, per unit eta_s
    in (2+1)D Milne), after the initial conditions are built -- free streaming and Landau
    matching included -- and the EoS is applied. No time step is taken."""
    from relsph.ic import build_initial_conditions
    from relsph.run import initialise_arguments, make_engine

    state = build_initial_conditions(cfg)
    sim = make_engine(cfg)
    sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values,
                   **initialise_arguments(cfg, state))  # fmt: skip
    return float(np.asarray(sim.conservation()["entropy"]))


def energy_normalisation(
    cfg: Any,
    target_dNch_deta: float = ALICE_PBPB_5020_0_5,
    entropy_per_charged: float = ENTROPY_PER_CHARGED,
    entropy_increase: float = 0.0,
    rtol: float = 1e-5,
) -> tuple[float, float]:
    """``initial_conditions.normalisation`` of a TRENTo run with ``interpretation:
    energy_density`` (e.g. free-streamed) for which its event's initial dS/deta is
    ``target * entropy_per_charged / (1 + entropy_increase)``. dS/deta is not linear in an energy
    normalisation (s ~ e^(3/4) for a conformal fluid, the lattice EoS differs), so the initial
    entropy is evaluated by :func:`initial_entropy` and the secant method on log S(log N) finds it
    (starting from the configuration's own normalisation). Returns (normalisation, dS/deta there)."""
    if str(getattr(cfg.initial_conditions, "type", "")) != "trento":
        raise CalibrationError("energy_normalisation needs a run with initial_conditions.type trento")
    if not (math.isfinite(entropy_increase) and entropy_increase > -1.0):
        raise CalibrationError(f"entropy_increase must be > -1, got {entropy_increase!r}")
    target = float(target_dNch_deta) * float(entropy_per_charged) / (1.0 + float(entropy_increase))

    def log_s(log_n: float) -> float:
        trial = cfg.model_copy(deep=True)
        trial.initial_conditions.normalisation = math.exp(log_n)
        return math.log(initial_entropy(trial))

    x0 = math.log(float(cfg.initial_conditions.normalisation))
    y0 = log_s(x0)
    x1 = x0 + (math.log(target) - y0) / 0.75  # the conformal slope d log S / d log N = 3/4
    for _ in range(20):
        y1 = log_s(x1)
        if abs(y1 - math.log(target)) < rtol:
            return math.exp(x1), math.exp(y1)
        slope = (y1 - y0) / (x1 - x0) if x1 != x0 else 0.75
        x0, y0, x1 = x1, y1, x1 + (math.log(target) - y1) / slope
    raise CalibrationError("energy_normalisation: the secant search did not converge in 20 steps")
