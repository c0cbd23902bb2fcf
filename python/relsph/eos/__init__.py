"""Equations of state with three conserved charges (B, S, Q): construction and the lattice table.

The families are C++ classes in ``relsph._core`` (docs/eos.md); this package builds them by name
and handles the lattice + HRG table (``lattice_table``: generated on first use into a cache).

    from relsph.eos import make_eos
    eos = make_eos("lattice")                      # table from the cache (generated if needed)
    th = eos.from_temperature_mu(0.2, muB=0.1)     # GeV in, dict of arrays out
    inv = eos.from_densities(th["energy_density"], th["n_B"], th["n_S"], th["n_Q"])
    ladder = make_eos("ladder")                    # lattice -> tanh_conformal -> conformal -> diagonal

Units at this interface: T, mu [GeV]; e, p [GeV/fm^3]; s, n [1/fm^3]; charge order B, S, Q.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Union

from .lattice_table import default_table_path, ensure_table, generate_table, load_table

__all__ = [
    "EOS_TYPES",
    "RUNG_NAMES",
    "STATUS_NAMES",
    "default_table_path",
    "ensure_table",
    "generate_table",
    "load_table",
    "make_eos",
    "engine_eos",
]

EOS_TYPES = ("conformal", "conformal_diagonal", "tanh_conformal", "lattice", "ladder")
RUNG_NAMES = ("lattice", "tanh_conformal", "conformal", "conformal_diagonal")
STATUS_NAMES = ("ok", "not_converged", "outside_domain", "invalid")

_LATTICE_KEYS = ("T_switch", "dT_switch", "mu_over_T_max", "tolerance", "solver")
_LADDER_KEYS = ("T_match", "mu_over_T_match", "Tc", "Ts")


def make_eos(type: str, table: Optional[Union[str, Path]] = None, **params: Any):
    """An EoS object of the given family.

    conformal, conformal_diagonal: c, T0 [GeV], mu0 (3 values, GeV)
    tanh_conformal: c, T0, mu0, Tc, Ts [GeV]
    lattice: table (path; default: the cached table), T_switch, dT_switch [GeV], mu_over_T_max, tolerance,
    solver (newton, gsl, newton_only, gsl_only)
    ladder: the lattice parameters plus T_match [GeV], mu_over_T_match, Tc, Ts [GeV]
    """
    from .. import _core

    if type not in EOS_TYPES:
        raise ValueError(f"relsph: eos: unknown type {type!r}; one of {', '.join(EOS_TYPES)}")
    if type in ("conformal", "conformal_diagonal", "tanh_conformal"):
        if table is not None:
            raise ValueError(f"relsph: eos: 'table' is not used by type {type}")
        cls = {
            "conformal": _core.ChargedConformalEoS,
            "conformal_diagonal": _core.ConformalDiagonalEoS,
            "tanh_conformal": _core.TanhConformalEoS,
        }[type]
        return cls(**params)
    lattice_params = {k: params.pop(k) for k in _LATTICE_KEYS if k in params}
    ladder_params = {k: params.pop(k) for k in _LADDER_KEYS if k in params} if type == "ladder" else {}
    if params:
        raise ValueError(f"relsph: eos: unknown parameter(s) for type {type}: {', '.join(sorted(params))}")
    lattice = _core.LatticeEoS(load_table(table), **lattice_params)
    if type == "lattice":
        return lattice
    return _core.EoSLadder(lattice, **ladder_params)


def engine_eos(eos_cfg: Any, charged: bool):
    """The EoS object a run hands to ``_core.Simulation`` for the ``eos`` section of a config, or
    None where the engine's closed-form uncharged EoS serves (conformal or constant_cs2 without
    charges: no root finding, no charge work).

    ``eos.type lattice`` gives the fallback ladder unless ``eos.fallback`` is false.
    """
    kind = eos_cfg.type
    if kind == "constant_cs2" or (kind == "conformal" and not charged):
        return None
    conformal = {"c": float(eos_cfg.c), "T0": float(eos_cfg.T0), "mu0": [float(v) for v in eos_cfg.mu0]}
    if kind in ("conformal", "conformal_diagonal"):
        return make_eos(kind, **conformal)
    if kind == "tanh_conformal":
        return make_eos(kind, Tc=float(eos_cfg.Tc), Ts=float(eos_cfg.Ts), **conformal)
    lattice = {
        "T_switch": float(eos_cfg.T_switch),
        "dT_switch": float(eos_cfg.dT_switch),
        "mu_over_T_max": float(eos_cfg.mu_over_T_max),
        "solver": str(eos_cfg.solver),
    }
    if not eos_cfg.fallback:
        return make_eos("lattice", table=eos_cfg.table, **lattice)
    return make_eos(
        "ladder", table=eos_cfg.table, T_match=float(eos_cfg.T_match), Tc=float(eos_cfg.Tc), Ts=float(eos_cfg.Ts), **lattice
    )
