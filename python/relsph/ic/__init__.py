"""Initial conditions: from the ``initial_conditions`` config section to engine particles.

``build_initial_conditions(cfg)`` returns an :class:`InitialState` whose arrays go straight to
``relsph._core.Simulation.initialise``. Analytic states live in :mod:`relsph.ic.analytic`,
gridded files (.npz / HDF5) in :mod:`relsph.ic.grid`, files of other tools (TRENTo, CCAKE /
ICCING, (3+1)D grids with initial viscous data) in :mod:`relsph.ic.external`; the formats are
documented in ``docs/initial_conditions.md``.
"""

from __future__ import annotations

from typing import Any

from . import analytic, grid
from .state import Geometry, InitialConditionError, InitialState, geometry

__all__ = [
    "Geometry",
    "InitialConditionError",
    "InitialState",
    "build_initial_conditions",
    "geometry",
]

#: Geometry each analytic type is defined in: (dimension or None for any, coordinates).
_REQUIRED_GEOMETRY: dict[str, tuple[int | None, str]] = {
    "bjorken": (1, "milne"),
    "gubser": (2, "milne"),
    "longitudinal": (1, "milne"),
    "sound_wave": (1, "cartesian"),
    "blob": (None, "cartesian"),
}


def build_initial_conditions(cfg: Any) -> InitialState:
    """Particles for the run described by ``cfg`` (a :class:`relsph.config.RunConfig`).

    Reads ``cfg.dimension``, ``cfg.coordinates`` and ``cfg.initial_conditions``; raises
    :class:`InitialConditionError` with a one-line message when the section cannot be built.
    """
    ic = cfg.initial_conditions
    kind = str(ic.type)
    dimension = int(cfg.dimension)
    coordinates = str(cfg.coordinates)
    geo = geometry(dimension, coordinates)

    if kind in ("file", "trento", "ccake", "grid3d"):
        from .cells import check_evolved_charges
        from .external import build, file_path, free_streamed_grid

        if kind == "file" and getattr(ic, "free_streaming", None) is not None:
            state: InitialState = free_streamed_grid(cfg)
        elif kind == "file":
            state = grid.from_file(ic.path, dimension, coordinates, field=ic.field, energy_cutoff=float(ic.energy_cutoff))
        else:
            state = build(cfg)
        check_evolved_charges(state, list(cfg.hydro.charges), str(ic.path) if kind == "file" else file_path(ic))
        return state
    if kind not in _REQUIRED_GEOMETRY:
        raise InitialConditionError(
            f"relsph: initial_conditions.type: unknown type {kind!r} (expected file, trento, ccake, "
            "grid3d, "
            f"{', '.join(_REQUIRED_GEOMETRY)})"
        )
    need_dim, need_coords = _REQUIRED_GEOMETRY[kind]
    if coordinates != need_coords or (need_dim is not None and dimension != need_dim):
        wanted = f"({need_dim}+1)D {need_coords}" if need_dim else f"{need_coords} coordinates"
        raise InitialConditionError(
            f"relsph: initial_conditions.type: '{kind}' needs {wanted}, the run is {geo.label}"
        )

    if kind == "bjorken":
        return analytic.bjorken(float(ic.T0), float(ic.eta_max), float(ic.spacing_eta))
    if kind == "gubser":
        if cfg.hydro.charges:  # Gubser flow with charges (VGCC): T_hat, mu_hat, pibar from its ODE
            from .gubser_charged import charged_gubser

            shear = cfg.hydro.shear
            viscous = bool(shear.on and getattr(ic, "viscous", True) is not False)
            return charged_gubser(
                float(ic.q),
                float(ic.T_hat),
                [float(v) for v in ic.mu_over_T],
                float(ic.tau0),
                float(ic.extent),
                float(ic.spacing),
                float(shear.eta_over_s) if viscous else 0.0,
                float(shear.tau_pi_coefficient),
                float(cfg.eos.c),
                float(cfg.eos.T0),
                [float(v) for v in cfg.eos.mu0],
            )
        if getattr(ic, "viscous", False):  # viscous Gubser flow: T_hat and pi from the IS ODE
            from .gubser_viscous import viscous_gubser_from_config

            return viscous_gubser_from_config(cfg)
        return analytic.gubser(
            float(ic.q), float(ic.T_hat), float(ic.tau0), float(ic.extent), float(ic.spacing)
        )
    if kind == "longitudinal":
        return analytic.longitudinal(
            float(ic.a),
            float(ic.t0),
            float(ic.eta0),
            float(ic.e0),
            float(ic.eta_max),
            float(ic.tau0),
            float(ic.spacing_eta),
        )
    if kind == "sound_wave":
        return analytic.sound_wave(
            float(ic.background_energy_density),
            float(ic.amplitude),
            float(ic.width),
            float(ic.extent),
            float(ic.spacing),
        )
    return analytic.blob(
        dimension,
        float(ic.energy_density),
        float(ic.radius),
        [float(v) for v in ic.velocity],
        float(ic.extent),
        float(ic.energy_cutoff),
        float(ic.spacing),
    )
