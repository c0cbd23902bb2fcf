"""Grid cells -> particles, shared by the external readers (TRENTo, CCAKE/ICCING, grid3d).

A reader hands over the cells it found in a file as a :class:`CellData`: integer lattice
indices (any subset of a regular lattice with the given origin and steps), one value of the
field per cell, velocities and, where the file has them, the initial viscous stresses.
:func:`cells_to_particles` then

1. keeps one particle per cell whose value is above the cutoff (``> cutoff``, field units),
2. optionally adds *buffer* particles: one in every lattice cell that is not kept but lies
   within ``layers`` cells (Chebyshev distance, every axis of the grid) of a kept cell -- also
   outside the file's grid, where the lattice is continued. They carry the buffer value, zero
   velocity and zero viscous stresses, so that the particles on the edge of the fluid have a
   full kernel's worth of neighbours;
3. checks that the particles reproduce the grid's integral ``sum(value * cell volume)`` over
   every cell of the file to :data:`TOTAL_TOLERANCE` (relative), and raises an error naming the
   file (and the numbers) if the cutoff dropped, or the buffer added, more than that.

The resulting :class:`ExternalInitialState` records the totals, so callers can report them.
Conserved charge densities (``rhoB``, ``rhoS``, ``rhoQ``: ICCING, CCAKE, grid files) travel with
the cells as rest-frame densities n_B, n_S, n_Q [1/fm^3] (:func:`charge_densities`); buffer
particles carry none, and each net charge the particles carry is checked against the grid's like
the total of the field. Which of them the run evolves is checked by :func:`check_evolved_charges`.
What relsph does not read (initial diffusion currents) is an error naming the file and the first
offending line or index (:func:`reject_nonzero`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import numpy.typing as npt

from .gubser_viscous import SHEAR_COLUMNS, ViscousInitialState
from .state import FloatArray, InitialConditionError

__all__ = [
    "CHARGES",
    "TOTAL_TOLERANCE",
    "BufferSpec",
    "CellData",
    "ExternalInitialState",
    "SHEAR_COLUMNS",
    "cells_to_particles",
    "charge_densities",
    "check_evolved_charges",
    "complete_shear_stress",
    "file_error",
    "reject_nonzero",
]

#: Relative tolerance of the check sum(particles value * volume) == sum(grid value * volume).
TOTAL_TOLERANCE = 1e-3
#: Charge densities the readers recognise (1/fm^3), columns B, S, Q of ``InitialState.charges``.
CHARGES = ("rhoB", "rhoS", "rhoQ")

IntArray = npt.NDArray[np.int64]


def file_error(source: str, message: str) -> InitialConditionError:
    """The one-line error of a reader: ``relsph: initial_conditions.file: SOURCE: MESSAGE``."""
    text = " ".join(f"relsph: initial_conditions.file: {source}: {message}".split())
    return InitialConditionError(text)


@dataclass(frozen=True)
class BufferSpec:
    """Buffer particles around the edge (``initial_conditions.buffer``)."""

    enabled: bool = False
    #: value of the field carried by a buffer particle (GeV/fm^3 or 1/fm^3, like the cutoff)
    value: Optional[float] = None
    #: how many cells deep the buffer reaches beyond the kept cells
    layers: int = 2


@dataclass(frozen=True)
class CellData:
    """Cells read from a file, on the lattice ``origin + index * spacing``.

    ``axes`` names the position columns (``x, y`` or ``x, y, eta``); ``index`` holds one row of
    integer lattice indices per cell provided by the file (missing cells count as empty).
    """

    source: str
    axes: tuple[str, ...]
    origin: FloatArray
    spacing: FloatArray
    index: IntArray
    field: str
    values: FloatArray
    u: FloatArray
    shear_stress: Optional[FloatArray] = None
    bulk_pressure: Optional[FloatArray] = None
    #: rest-frame n_B, n_S, n_Q [1/fm^3] per cell (cells x 3), None where the file has none
    charges: Optional[FloatArray] = None

    @property
    def cell_volume(self) -> float:
        """Coordinate volume of one cell (eta counts as 1)."""
        return float(np.prod(self.spacing))


@dataclass(frozen=True)
class ExternalInitialState(ViscousInitialState):
    """A grid's particles, with the bookkeeping of the conversion.

    ``buffer`` marks the buffer particles; ``totals`` holds ``grid`` (sum of value * volume over
    every cell of the file), ``kept`` and ``buffer`` (the same over the kept cells and the buffer
    particles), ``particles`` (kept + buffer), ``relative_difference`` (particles / grid - 1)
    and the counts ``cells``, ``kept_cells``, ``buffer_particles``.
    """

    buffer: Optional[npt.NDArray[np.bool_]] = field(default=None)
    totals: dict[str, float] = field(default_factory=dict)
    source: str = ""


def reject_nonzero(source: str, name: str, values: FloatArray, what: str, where: Optional[list[str]] = None) -> None:
    """Raise if column or dataset ``name`` (data relsph does not read, ``what`` says why) has a
    non-zero entry. ``where[i]`` describes entry i in the message (``line 7``, ``index (3, 4, 0)``);
    by default the flat index is shown."""
    values = np.asarray(values, dtype=np.float64).ravel()
    bad = values != 0.0
    if not np.any(bad):
        return
    first = int(np.argmax(bad))
    place = where[first] if where is not None else f"entry {first}"
    raise file_error(source, f"{place}: {name} = {values[first]:.6g} is non-zero ({int(bad.sum())} non-zero entries): {what}")


def charge_densities(columns: dict[str, FloatArray]) -> Optional[FloatArray]:
    """The N x 3 charge densities (B, S, Q) of a file's ``rhoB``, ``rhoS``, ``rhoQ`` columns (a
    missing one is zero); None where every entry is zero (the run then needs no charges)."""
    present = [np.asarray(columns[name], dtype=np.float64).ravel() for name in CHARGES if name in columns]
    if not present or not any(np.any(c != 0.0) for c in present):
        return None
    n = present[0].size
    return np.stack([np.asarray(columns[name], dtype=np.float64).ravel() if name in columns else np.zeros(n)
                     for name in CHARGES], axis=1)


def check_evolved_charges(state: object, evolved: list[str], source: str) -> None:
    """A charge density the run does not evolve must be zero: dropping it would change the
    physics (the EoS at mu = 0, charge conservation). ``evolved`` is ``hydro.charges``."""
    charges = getattr(state, "charges", None)
    if charges is None or getattr(state, "charge_field", None) != "charge_density":
        return
    for column, name in enumerate("BSQ"):
        nonzero = np.asarray(charges)[:, column] != 0.0
        if name not in evolved and np.any(nonzero):
            listed = ", ".join(evolved) if evolved else "none"
            needed = [x for i, x in enumerate("BSQ") if np.any(np.asarray(charges)[:, i] != 0.0)]
            raise InitialConditionError(
                f"relsph: hydro.charges: {source}: rho{name} is non-zero in {int(nonzero.sum())} particles "
                f"but the run evolves {listed}; set hydro.charges: [{', '.join(needed)}] (with an EoS "
                "that has charges, e.g. eos.type: lattice) to evolve them"
            )


def complete_shear_stress(spatial: FloatArray, u: FloatArray) -> FloatArray:
    """The N×10 shear stress (columns :data:`SHEAR_COLUMNS`, orthonormal tetrad) from its
    spatial components ``spatial[:, (xx, xy, xeta, yy, yeta, etaeta)]`` and the velocity ``u``
    (N×3: u^x, u^y, tau u^eta), with the time components from transversality
    ``pi^{0 mu} u_mu = 0``: ``pi^{0i} = pi^{ij} u^j / u^0``, ``pi^{00} = pi^{0i} u^i / u^0``.
    """
    spatial = np.asarray(spatial, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    n = spatial.shape[0]
    p = np.zeros((n, 3, 3))
    pairs = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
    for column, (i, j) in enumerate(pairs):
        p[:, i, j] = spatial[:, column]
        p[:, j, i] = spatial[:, column]
    u0 = np.sqrt(1.0 + np.sum(u * u, axis=1))
    p0 = np.einsum("nij,nj->ni", p, u) / u0[:, None]
    p00 = np.einsum("ni,ni->n", p0, u) / u0
    out = np.empty((n, 10))
    out[:, 0] = p00
    out[:, 1:4] = p0
    out[:, 4] = p[:, 0, 0]
    out[:, 5] = p[:, 0, 1]
    out[:, 6] = p[:, 0, 2]
    out[:, 7] = p[:, 1, 1]
    out[:, 8] = p[:, 1, 2]
    out[:, 9] = p[:, 2, 2]
    return out


def _keys(index: IntArray, low: IntArray, span: IntArray) -> IntArray:
    """One int64 per lattice cell (row-major over the shifted indices)."""
    shifted = index - low
    key = np.zeros(index.shape[0], dtype=np.int64)
    for k in range(index.shape[1]):
        key = key * span[k] + shifted[:, k]
    return key


def _buffer_cells(
    kept: IntArray, occupied_keys: IntArray, low: IntArray, span: IntArray, layers: int
) -> IntArray:
    """Lattice cells within ``layers`` (Chebyshev) of a kept cell that hold no particle."""
    d = kept.shape[1]
    offsets = np.stack(
        np.meshgrid(*([np.arange(-layers, layers + 1)] * d), indexing="ij"), axis=-1
    ).reshape(-1, d)
    offsets = offsets[np.any(offsets != 0, axis=1)]
    candidates = (kept[None, :, :] + offsets[:, None, :]).reshape(-1, d)
    keys = _keys(candidates, low, span)
    keys, first = np.unique(keys, return_index=True)
    fresh = ~np.isin(keys, occupied_keys)
    return candidates[first[fresh]]


def cells_to_particles(
    cells: CellData,
    cutoff: float,
    buffer: BufferSpec = BufferSpec(),
    tolerance: float = TOTAL_TOLERANCE,
) -> ExternalInitialState:
    """One particle per cell above ``cutoff``, plus the buffer, with the total check.

    Raises :class:`InitialConditionError` naming ``cells.source`` if no cell is above the
    cutoff, if the buffer is enabled without a positive value, or if the particles' total
    ``sum(value * volume)`` differs from the grid's by more than ``tolerance`` (relative).
    """
    source = cells.source
    if not (np.isfinite(cutoff) and cutoff >= 0.0):
        raise InitialConditionError(
            f"relsph: initial_conditions.energy_cutoff: must be >= 0, got {cutoff!r}"
        )
    values = np.asarray(cells.values, dtype=np.float64)
    index = np.asarray(cells.index, dtype=np.int64)
    volume = cells.cell_volume
    keep = values > cutoff
    n_kept = int(np.count_nonzero(keep))
    if n_kept == 0:
        largest = float(values.max()) if values.size else 0.0
        raise file_error(
            source,
            f"no cell of '{cells.field}' is above energy_cutoff = {cutoff:.6g} (largest value "
            f"{largest:.6g})",
        )
    kept_index = index[keep]

    extra = np.zeros((0, index.shape[1]), dtype=np.int64)
    buffer_value = 0.0
    if buffer.enabled:
        if buffer.value is None or not (np.isfinite(buffer.value) and buffer.value > 0.0):
            raise InitialConditionError(
                "relsph: initial_conditions.buffer.energy_density: the buffer needs a value > 0 "
                f"(in the units of '{cells.field}'); got {buffer.value!r} (it defaults to "
                "energy_cutoff, which is 0 here)"
            )
        if not int(buffer.layers) >= 1:
            raise InitialConditionError(
                f"relsph: initial_conditions.buffer.layers: must be >= 1, got {buffer.layers!r}"
            )
        layers = int(buffer.layers)
        buffer_value = float(buffer.value)
        low = kept_index.min(axis=0) - layers
        span = kept_index.max(axis=0) + layers - low + 1
        extra = _buffer_cells(kept_index, _keys(kept_index, low, span), low, span, layers)

    n_buffer = int(extra.shape[0])
    all_index = np.concatenate([kept_index, extra], axis=0)
    position = cells.origin[None, :] + all_index * cells.spacing[None, :]
    u = np.concatenate([cells.u[keep], np.zeros((n_buffer, cells.u.shape[1]))], axis=0)
    particle_values = np.concatenate([values[keep], np.full(n_buffer, buffer_value)])
    shear = None
    if cells.shear_stress is not None:
        shear = np.concatenate([cells.shear_stress[keep], np.zeros((n_buffer, 10))], axis=0)
    bulk = None
    if cells.bulk_pressure is not None:
        bulk = np.concatenate([cells.bulk_pressure[keep], np.zeros(n_buffer)])
    charges = None
    if cells.charges is not None:
        charges = np.concatenate([cells.charges[keep], np.zeros((n_buffer, 3))], axis=0)

    grid_total = float(np.sum(values) * volume)
    kept_total = float(np.sum(values[keep]) * volume)
    buffer_total = float(n_buffer * buffer_value * volume)
    particle_total = kept_total + buffer_total
    relative = particle_total / grid_total - 1.0
    if abs(relative) > tolerance:
        what = {"energy_density": "energy", "entropy_density": "entropy"}.get(cells.field, cells.field)
        raise file_error(
            source,
            f"the particles do not reproduce the grid's total {what} to {tolerance:g}: "
            f"sum(value * cell volume) is {grid_total:.6g} over the grid and {particle_total:.6g} "
            f"over the particles ({kept_total:.6g} in the {n_kept} kept cells + {buffer_total:.6g} "
            f"in {n_buffer} buffer particles), relative difference {relative:+.3e}; lower "
            "initial_conditions.energy_cutoff"
            + (" or initial_conditions.buffer.energy_density" if n_buffer else ""),
        )
    charge_totals: dict[str, float] = {}
    if cells.charges is not None:
        # Each net charge: the particles carry the kept cells' charge; what the cutoff drops is
        # measured against the grid's total |charge| (a net charge may vanish: ICCING's pairs).
        for column, name in enumerate("BSQ"):
            grid_q = cells.charges[:, column]
            scale = float(np.sum(np.abs(grid_q)) * volume)
            if scale == 0.0:
                continue
            dropped = float(np.sum(grid_q[~keep]) * volume)
            charge_totals[f"charge_{name}_grid"] = float(np.sum(grid_q) * volume)
            charge_totals[f"charge_{name}_particles"] = float(np.sum(grid_q[keep]) * volume)
            if abs(dropped) > tolerance * scale:
                raise file_error(
                    source,
                    f"the particles do not reproduce the grid's net charge {name} to {tolerance:g} of its "
                    f"sum |rho{name}| dV = {scale:.6g}: the cells below energy_cutoff = {cutoff:.6g} carry "
                    f"{dropped:.6g} of it (net {name} {charge_totals[f'charge_{name}_grid']:.6g} over the grid); "
                    "lower initial_conditions.energy_cutoff",
                )
    totals = {
        **charge_totals,
        "grid": grid_total,
        "kept": kept_total,
        "buffer": buffer_total,
        "particles": particle_total,
        "relative_difference": relative,
        "cells": float(values.size),
        "kept_cells": float(n_kept),
        "buffer_particles": float(n_buffer),
    }
    mask = np.zeros(n_kept + n_buffer, dtype=bool)
    mask[n_kept:] = True
    return ExternalInitialState(
        position=position,
        u=u,
        cell_volume=np.full(n_kept + n_buffer, volume),
        field=cells.field,
        values=particle_values,
        shear_stress=shear,
        bulk_pressure=bulk,
        charge_field=None if charges is None else "charge_density",
        charges=charges,
        buffer=mask,
        totals=totals,
        source=source,
    )
