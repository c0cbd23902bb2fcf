"""(3+1)D Milne grids with initial viscous data (``type: grid3d``).

The file is a ``type: file`` grid (``.npz`` or HDF5, read by :func:`relsph.ic.grid.read_grid`:
axes ``x``, ``y``, ``eta``, ``energy_density`` or ``entropy_density``, optional ``ux``, ``uy``,
``ueta`` = tau u^eta) that may also carry

- ``shear_stress`` (nx, ny, neta, 10), GeV/fm^3, in the output layout (orthonormal Milne
  tetrad: tautau, taux, tauy, taueta, xx, xy, xeta, yy, yeta, etaeta with the tau factors),
- ``bulk_pressure`` (nx, ny, neta), GeV/fm^3,
- ``rhoB``, ``rhoS``, ``rhoQ`` (nx, ny, neta), 1/fm^3: rest-frame charge densities, evolved where
  ``hydro.charges`` lists them (a non-zero one it does not list is an error).

Cells become particles with the cutoff, the optional buffer and the total check of
:mod:`relsph.ic.cells`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from .cells import BufferSpec, CellData, ExternalInitialState, cells_to_particles
from .grid import Grid, read_grid

__all__ = ["grid_cells", "from_grid3d"]


def grid_cells(grid: Grid, source: str) -> CellData:
    """Every cell of a validated grid as :class:`CellData` (index = position on the axes)."""
    shape = grid.values.shape
    mesh = np.meshgrid(*[np.arange(n) for n in shape], indexing="ij")
    index = np.stack([m.ravel() for m in mesh], axis=1).astype(np.int64)
    shear = None if grid.shear_stress is None else grid.shear_stress.reshape(-1, 10)
    bulk = None if grid.bulk_pressure is None else grid.bulk_pressure.ravel()
    charges = None if grid.charges is None else grid.charges.reshape(-1, 3)
    return CellData(
        source=source,
        axes=grid.geometry.axes,
        origin=np.array([float(a[0]) for a in grid.axes]),
        spacing=np.asarray(grid.spacing, dtype=np.float64),
        index=index,
        field=grid.field,
        values=grid.values.ravel(),
        u=np.stack([v.ravel() for v in grid.velocities], axis=1),
        shear_stress=shear,
        bulk_pressure=bulk,
        charges=charges,
    )


def from_grid3d(
    path: str | Path,
    field: Optional[str] = None,
    energy_cutoff: float = 0.0,
    buffer: BufferSpec = BufferSpec(),
) -> ExternalInitialState:
    """Particles of a (3+1)D Milne grid file with optional initial shear stress and bulk."""
    grid = read_grid(path, 3, "milne", field, viscous=True)
    return cells_to_particles(grid_cells(grid, str(path)), energy_cutoff, buffer)
