"""The particle set handed to the engine, and the geometry conventions it follows.

An :class:`InitialState` is exactly what ``relsph._core.Simulation.initialise`` takes (see
``docs/engine_api.md``): positions, the spatial velocity components, the coordinate volume of
each particle and one thermodynamic field in physical units. The engine converts that field to
the others with its equation of state; nothing in this package re-implements the EoS.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NoReturn, Optional

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
FieldName = Literal["temperature", "energy_density", "entropy_density"]
FIELDS: tuple[str, ...] = ("temperature", "energy_density", "entropy_density")
#: What ``InitialState.charges`` holds (columns B, S, Q): chemical potentials [GeV] or rest-frame
#: charge densities [1/fm^3].
CHARGE_FIELDS: tuple[str, ...] = ("chemical_potential", "charge_density")


class InitialConditionError(ValueError):
    """A malformed initial condition: the message is one line naming the source at fault."""


@dataclass(frozen=True)
class Geometry:
    """Coordinate axes of a (dimension, coordinates) pair, in the order the engine uses.

    ``axes`` are the position columns (``x, y[, eta]`` in Milne, ``x[, y[, z]]`` in Cartesian,
    ``eta`` alone in (1+1)D Milne); ``velocities`` the matching columns of ``u``
    (``ux, uy[, ueta]`` where ``ueta`` is tau u^eta, or ``ux[, uy[, uz]]``).
    """

    dimension: int
    coordinates: str
    axes: tuple[str, ...]
    velocities: tuple[str, ...]

    @property
    def label(self) -> str:
        """Human-readable name, e.g. '(2+1)D milne'."""
        return f"({self.dimension}+1)D {self.coordinates}"


_AXES: dict[tuple[int, str], tuple[tuple[str, ...], tuple[str, ...]]] = {
    (1, "milne"): (("eta",), ("ueta",)),
    (2, "milne"): (("x", "y"), ("ux", "uy")),
    (3, "milne"): (("x", "y", "eta"), ("ux", "uy", "ueta")),
    (1, "cartesian"): (("x",), ("ux",)),
    (2, "cartesian"): (("x", "y"), ("ux", "uy")),
    (3, "cartesian"): (("x", "y", "z"), ("ux", "uy", "uz")),
}


def geometry(dimension: int, coordinates: str) -> Geometry:
    """The :class:`Geometry` of a dimension (1, 2, 3) and coordinates ('milne', 'cartesian')."""
    try:
        axes, velocities = _AXES[(int(dimension), str(coordinates))]
    except KeyError:
        raise InitialConditionError(
            f"relsph: initial_conditions: unsupported geometry dimension={dimension!r}, "
            f"coordinates={coordinates!r} (expected dimension 1, 2 or 3 and 'milne' or 'cartesian')"
        ) from None
    return Geometry(int(dimension), str(coordinates), axes, velocities)


@dataclass(frozen=True)
class InitialState:
    """Particles at the initial time, in the units of ``docs/engine_api.md``.

    Attributes
    ----------
    position : ndarray[N, D]
        x, y [fm] and eta (Milne (3+1)D); x, y, z [fm] (Cartesian); eta alone in (1+1)D Milne.
    u : ndarray[N, D]
        Spatial velocity components u^x, u^y, tau u^eta (Milne) or u^x, u^y, u^z (Cartesian).
    cell_volume : ndarray[N]
        Coordinate volume per particle: d eta in (1+1)D Milne, dx dy (per unit eta) in (2+1)D
        Milne, dx dy d eta in (3+1)D Milne, dx^D in Cartesian coordinates.
    field : str
        Which quantity ``values`` holds: 'temperature', 'energy_density' or 'entropy_density'.
    values : ndarray[N]
        Rest-frame value of ``field`` in GeV, GeV/fm^3 or 1/fm^3.
    charge_field : str or None
        What ``charges`` holds: 'chemical_potential' (mu_B, mu_S, mu_Q in GeV) or
        'charge_density' (n_B, n_S, n_Q in 1/fm^3, rest frame). None: no charges (mu = 0).
    charges : ndarray[N, 3] or None
        Columns B, S, Q; the engine completes the thermodynamics with its EoS.
    """

    position: FloatArray
    u: FloatArray
    cell_volume: FloatArray
    field: str
    values: FloatArray
    charge_field: Optional[str] = None
    charges: Optional[FloatArray] = None

    def __post_init__(self) -> None:
        def fail(message: str) -> NoReturn:
            raise InitialConditionError(f"relsph: initial_conditions: {message}")

        position = np.ascontiguousarray(self.position, dtype=np.float64)
        u = np.ascontiguousarray(self.u, dtype=np.float64)
        cell_volume = np.ascontiguousarray(self.cell_volume, dtype=np.float64)
        values = np.ascontiguousarray(self.values, dtype=np.float64)
        if self.field not in FIELDS:
            fail(f"field {self.field!r} is not one of {', '.join(FIELDS)}")
        if position.ndim != 2 or not 1 <= position.shape[1] <= 3:
            fail(f"position has shape {position.shape}, expected (N, D) with D = 1, 2 or 3")
        n = position.shape[0]
        if n == 0:
            fail("no particles (every cell was dropped or the grid is empty)")
        if u.shape != position.shape:
            fail(f"u has shape {u.shape}, expected {position.shape} like position")
        for name, array in (("cell_volume", cell_volume), ("values", values)):
            if array.shape != (n,):
                fail(f"{name} has shape {array.shape}, expected ({n},)")
        for name, array in (
            ("position", position),
            ("u", u),
            ("cell_volume", cell_volume),
            ("values", values),
        ):
            if not np.all(np.isfinite(array)):
                fail(f"{name} has non-finite entries")
        if np.any(cell_volume <= 0.0):
            fail("cell_volume has entries <= 0")
        if np.any(values <= 0.0):
            fail(f"{self.field} has entries <= 0")
        if (self.charges is None) != (self.charge_field is None):
            fail("charges and charge_field must be given together")
        if self.charges is not None:
            if self.charge_field not in CHARGE_FIELDS:
                fail(f"charge_field {self.charge_field!r} is not one of {', '.join(CHARGE_FIELDS)}")
            charges = np.ascontiguousarray(self.charges, dtype=np.float64)
            if charges.shape != (n, 3):
                fail(f"charges has shape {charges.shape}, expected ({n}, 3) (columns B, S, Q)")
            if not np.all(np.isfinite(charges)):
                fail(f"{self.charge_field} has non-finite entries")
            object.__setattr__(self, "charges", charges)
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "cell_volume", cell_volume)
        object.__setattr__(self, "values", values)

    @property
    def n_particles(self) -> int:
        """Number of particles."""
        return int(self.position.shape[0])

    @property
    def dimension(self) -> int:
        """Number of spatial coordinates D."""
        return int(self.position.shape[1])
