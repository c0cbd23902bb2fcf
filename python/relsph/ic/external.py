"""Initial conditions from other tools: dispatch from the configuration.

``type: trento`` (:mod:`relsph.ic.trento`), ``type: ccake`` (:mod:`relsph.ic.ccake`) and
``type: grid3d`` (:mod:`relsph.ic.grid3d`). :func:`inspect` is what the configuration loader
needs from the file (the grid steps for the default smoothing lengths, whether it carries an
initial viscous state); :func:`build` turns the section into particles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .cells import BufferSpec, CellData, ExternalInitialState, cells_to_particles
from .state import InitialConditionError

__all__ = ["EXTERNAL_TYPES", "FileFacts", "buffer_spec", "file_path", "inspect", "build"]

#: The external types and the configuration key holding their file.
EXTERNAL_TYPES: dict[str, str] = {"trento": "path", "ccake": "file", "grid3d": "path"}


@dataclass(frozen=True)
class FileFacts:
    """What the configuration needs to know about a file before the run."""

    #: grid step along x, y [fm] and along eta (None where the grid has no eta axis)
    spacing: float
    spacing_eta: Optional[float]
    #: the file carries an initial shear stress and/or bulk pressure
    viscous: bool


def file_path(ic: Any) -> str:
    """The file of an external ``initial_conditions`` section."""
    return str(getattr(ic, EXTERNAL_TYPES[str(ic.type)]))


def buffer_spec(ic: Any) -> BufferSpec:
    """The section's ``buffer`` as a :class:`BufferSpec` (its value defaults to energy_cutoff)."""
    b = getattr(ic, "buffer", None)
    if b is None or not b.enabled:
        return BufferSpec()
    value = b.energy_density if b.energy_density is not None else float(ic.energy_cutoff)
    return BufferSpec(True, float(value), int(b.layers))


def _geometry_check(kind: str, dimension: int, coordinates: str) -> None:
    allowed = {"trento": (2,), "ccake": (2, 3), "grid3d": (3,)}[kind]
    if coordinates != "milne" or dimension not in allowed:
        dims = " or ".join(str(d) for d in allowed)
        raise InitialConditionError(
            f"relsph: initial_conditions.type: '{kind}' needs dimension {dims} with coordinates "
            f"milne, the run is ({dimension}+1)D {coordinates}"
        )


def inspect(ic: Any, dimension: int, coordinates: str) -> FileFacts:
    """Read the file of an external section enough to know its steps and viscous content."""
    kind = str(ic.type)
    _geometry_check(kind, dimension, coordinates)
    path = file_path(ic)
    if kind == "trento":
        from .trento import read_trento, trento_cells

        event = read_trento(path, ic.event)
        cells = trento_cells(event, ic.grid_spacing, ic.grid_max, float(ic.normalisation), ic.interpretation)
        return FileFacts(float(cells.spacing[0]), None, getattr(ic, "free_streaming", None) is not None)
    if kind == "ccake":
        from .ccake import read_ccake

        f = read_ccake(path)
        eta = f.step[2] if dimension == 3 else None
        if dimension == 3 and not (eta is not None and eta > 0.0):
            from .cells import file_error

            raise file_error(path, f"header: deta must be > 0 for a (3+1)D run, got {f.step[2]:g}")
        streamed = getattr(ic, "free_streaming", None) is not None
        return FileFacts(max(f.step[0], f.step[1]), eta, f.format == "ccake" or streamed)
    from .grid import read_grid

    grid = read_grid(path, 3, "milne", ic.field, viscous=True)
    spacing = dict(zip(grid.geometry.axes, grid.spacing))
    viscous = grid.shear_stress is not None or grid.bulk_pressure is not None
    return FileFacts(max(spacing["x"], spacing["y"]), spacing["eta"], viscous)


def _free_streaming_arguments(cfg: Any) -> dict[str, Any]:
    """``tau_fs`` and ``pressure`` (P_eq(e) of the run's EoS) where free streaming is on."""
    fs = getattr(cfg.initial_conditions, "free_streaming", None)
    if fs is None:
        return {}
    from .free_streaming import equilibrium_pressure

    return {"tau_fs": float(fs.tau_fs), "pressure": equilibrium_pressure(cfg.eos)}


def build(cfg: Any) -> ExternalInitialState:
    """Particles of an external ``initial_conditions`` section of a run configuration."""
    ic = cfg.initial_conditions
    kind = str(ic.type)
    dimension, coordinates = int(cfg.dimension), str(cfg.coordinates)
    _geometry_check(kind, dimension, coordinates)
    buffer = buffer_spec(ic)
    cutoff = float(ic.energy_cutoff)
    if kind == "trento":
        from .trento import from_trento

        return from_trento(
            file_path(ic),
            ic.event,
            ic.grid_spacing,
            ic.grid_max,
            float(ic.normalisation),
            str(ic.interpretation),
            cutoff,
            buffer,
            **_free_streaming_arguments(cfg),
        )
    if kind == "ccake":
        from .ccake import ccake_cells, from_ccake, read_ccake

        streaming = _free_streaming_arguments(cfg)
        if not streaming:
            return from_ccake(file_path(ic), dimension, float(ic.tau0), str(ic.field), cutoff, buffer)
        f = read_ccake(file_path(ic))
        if f.format != "iccing" or dimension != 2:
            raise InitialConditionError(
                f"relsph: initial_conditions.free_streaming: {f.source}: free streaming applies to ICCING "
                "files, (2+1)D transverse grids of e at tau = 0+; a CCAKE file is a hydro state at tau0 "
                "(u, pi, Pi given): leave free_streaming out"
            )
        from .free_streaming import free_stream_lattice

        cells = ccake_cells(f, dimension, float(ic.tau0), str(ic.field))
        return cells_to_particles(free_stream_lattice(cells, **streaming), cutoff, buffer)
    from .grid3d import from_grid3d

    return from_grid3d(file_path(ic), ic.field, cutoff, buffer)


def free_streamed_grid(cfg: Any) -> ExternalInitialState:
    """``type: file`` with ``free_streaming``: the (2+1)D Milne grid's energy_density, read as
    dE/(deta d^2x) at tau = 0+ [GeV/fm^2], free-streamed to tau_fs and Landau-matched
    (:func:`relsph.ic.free_streaming.free_stream_lattice`), then one particle per cell above
    ``energy_cutoff``."""
    from .free_streaming import free_stream_lattice
    from .grid import read_grid

    ic = cfg.initial_conditions
    path = str(ic.path)
    if int(cfg.dimension) != 2 or str(cfg.coordinates) != "milne":
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming: {path}: free streaming needs a (2+1)D Milne run "
            f"(boost-invariant transverse grid), the run is dimension {cfg.dimension} {cfg.coordinates}"
        )
    grid = read_grid(path, 2, "milne", ic.field)
    nx, ny = grid.values.shape
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    cells = CellData(
        source=path,
        axes=("x", "y"),
        origin=np.array([float(grid.axes[0][0]), float(grid.axes[1][0])]),
        spacing=np.asarray(grid.spacing, dtype=np.float64),
        index=np.stack([ix.ravel(), iy.ravel()], axis=1),
        field=grid.field,
        values=np.asarray(grid.values, dtype=np.float64).ravel(),
        u=np.stack([np.asarray(v, dtype=np.float64).ravel() for v in grid.velocities], axis=1),
        charges=None if grid.charges is None else grid.charges.reshape(-1, 3),
    )
    return cells_to_particles(
        free_stream_lattice(cells, **_free_streaming_arguments(cfg)), float(ic.energy_cutoff), BufferSpec()
    )
