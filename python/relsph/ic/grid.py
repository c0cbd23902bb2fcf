"""Initial conditions from a gridded file (.npz or HDF5), one particle per cell.

The format is documented in ``docs/initial_conditions.md``. In short: 1-D, uniformly spaced
axes (``eta``; ``x, y``; ``x, y, eta`` in Milne, ``x[, y[, z]]`` in Cartesian coordinates) and
a field ``energy_density`` [GeV/fm^3] or ``entropy_density`` [1/fm^3] of shape
``(len(axis_0), len(axis_1), ...)`` (``ij`` indexing), with optional velocity datasets
(``ux``, ``uy``, ``uz`` or ``ueta`` = tau u^eta) of the same shape. Every problem with a file
raises :class:`InitialConditionError` with a one-line message naming the file and dataset.
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .cells import CHARGES, charge_densities
from .state import FloatArray, Geometry, InitialConditionError, InitialState, geometry

#: Fields a grid file may carry, with their units (for messages and docs).
GRID_FIELDS: dict[str, str] = {"energy_density": "GeV/fm^3", "entropy_density": "1/fm^3"}
#: Every axis and velocity name known to some geometry; the ones foreign to the chosen
#: geometry are rejected rather than silently ignored.
_ALL_AXES = ("x", "y", "z", "eta")
_ALL_VELOCITIES = ("ux", "uy", "uz", "ueta")
#: Conserved-charge densities (1/fm^3): read and rejected when non-zero (none is evolved yet).
#: Initial viscous data, read by ``type: grid3d`` (``read_grid(..., viscous=True)``) only.
_VISCOUS = ("shear_stress", "bulk_pressure")
#: Relative tolerance on the uniformity of an axis (float32-written axes pass).
AXIS_TOLERANCE = 1e-5
_SUFFIXES = (".npz", ".h5", ".hdf5")


@dataclass(frozen=True)
class Grid:
    """A validated grid: axes (1-D, uniform), one field and the velocity components."""

    geometry: Geometry
    axes: tuple[FloatArray, ...]
    spacing: tuple[float, ...]
    field: str
    values: FloatArray
    velocities: tuple[FloatArray, ...]
    #: initial viscous stresses (read with ``viscous=True``): shape + (10,) and shape, GeV/fm^3
    shear_stress: Optional[FloatArray] = None
    bulk_pressure: Optional[FloatArray] = None
    #: rest-frame charge densities n_B, n_S, n_Q [1/fm^3], shape + (3,); None where the file has none
    charges: Optional[FloatArray] = None

    @property
    def cell_volume(self) -> float:
        """Coordinate volume of one cell (product of the spacings; eta counts as 1)."""
        return float(np.prod(self.spacing))


class _Reader:
    """Uniform access to the top-level datasets of an .npz or HDF5 file."""

    def __init__(self, names: set[str], load: Callable[[str], object]) -> None:
        self.names = names
        self._load = load

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def load(self, name: str) -> object:
        return self._load(name)


@contextmanager
def _open(path: Path, fail: Callable[[str], InitialConditionError]) -> Iterator[_Reader]:
    suffix = path.suffix.lower()
    if suffix not in _SUFFIXES:
        raise fail(f"unknown extension {path.suffix!r} (expected .npz, .h5 or .hdf5)")
    if not path.is_file():
        raise fail("file not found" if not path.exists() else "not a regular file")
    if suffix == ".npz":
        with open(path, "rb") as fh:
            magic = fh.read(4)
        if magic not in (b"PK\x03\x04", b"PK\x05\x06"):  # a zip archive (.npz) starts so
            raise fail("cannot read as .npz: not a zip archive of .npy arrays (numpy.savez writes one)")
        try:
            npz = np.load(path, allow_pickle=False)
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise fail(f"cannot read as .npz: {_npz_reason(exc)}") from None
        if not isinstance(npz, np.lib.npyio.NpzFile):
            raise fail("is a single .npy array, expected an .npz archive of named arrays")
        with npz:
            yield _Reader(set(npz.files), lambda name: _npz_member(npz, name, fail))
        return
    import h5py

    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise fail(f"cannot read as HDF5: {_one_line(exc)}") from None
    with h5:

        def load(name: str) -> object:
            item = h5[name]
            if not isinstance(item, h5py.Dataset):
                raise fail(f"'{name}' is an HDF5 group, expected a dataset")
            return item[()]

        yield _Reader(set(h5.keys()), load)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _npz_reason(exc: BaseException) -> str:
    """numpy's reason, without its advice to unpickle the file (relsph reads numeric arrays only)."""
    text = _one_line(exc)
    if "pickle" in text.lower():
        return "holds pickled (object) data; relsph reads numeric arrays only"
    return text


def _npz_member(npz: Any, name: str, fail: Callable[[str], InitialConditionError]) -> Any:
    try:
        return npz[name]
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise fail(f"array {name!r}: cannot read: {_npz_reason(exc)}") from None


def _index(flat: int, shape: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(int(i) for i in np.unravel_index(flat, shape))


def read_grid(
    path: str | Path,
    dimension: int,
    coordinates: str,
    field: str | None = None,
    viscous: bool = False,
) -> Grid:
    """Read and validate a grid file for the given geometry.

    Parameters
    ----------
    path
        ``.npz``, ``.h5`` or ``.hdf5`` file with the datasets at the top level.
    dimension, coordinates
        Geometry of the run; it fixes which axes and velocity datasets the file must have.
    field
        ``'energy_density'`` or ``'entropy_density'``; ``None`` picks the one present.
    viscous
        Also read the optional initial ``shear_stress`` (shape + (10,), the output layout) and
        ``bulk_pressure`` (GeV/fm^3); without it their presence is an error (never dropped).

    Charge densities ``rhoB``, ``rhoS``, ``rhoQ`` (rest frame, 1/fm^3) are read into
    ``Grid.charges`` (None where absent or zero everywhere).
    """
    path = Path(path)
    geo = geometry(dimension, coordinates)

    def fail(message: str) -> InitialConditionError:
        return InitialConditionError(f"relsph: initial_conditions.file: {path}: {message}")

    if field is not None and field not in GRID_FIELDS:
        raise fail(
            f"field {field!r} cannot be read from a grid (expected one of "
            f"{', '.join(GRID_FIELDS)})"
        )

    with _open(path, fail) as reader:
        foreign = [
            name
            for name in (*_ALL_AXES, *_ALL_VELOCITIES)
            if name in reader and name not in geo.axes + geo.velocities
        ]
        if foreign:
            raise fail(
                f"dataset '{foreign[0]}' does not belong to a {geo.label} grid "
                f"(axes {', '.join(geo.axes)}; velocities {', '.join(geo.velocities)})"
            )

        def real_array(name: str, role: str) -> FloatArray:
            if name not in reader:
                raise fail(f"dataset '{name}' ({role}) is missing")
            try:
                raw = np.asarray(reader.load(name))
            except InitialConditionError:
                raise
            except (OSError, ValueError, TypeError, zipfile.BadZipFile, EOFError) as exc:
                raise fail(f"dataset '{name}' cannot be read: {_one_line(exc)}") from None
            if raw.dtype.kind not in "fiu":
                raise fail(f"dataset '{name}' has dtype {raw.dtype}, expected real numbers")
            return np.asarray(raw, dtype=np.float64)

        axes: list[FloatArray] = []
        spacing: list[float] = []
        for name in geo.axes:
            axis = real_array(name, f"axis of a {geo.label} grid")
            if axis.ndim != 1:
                raise fail(f"dataset '{name}' has shape {axis.shape}, expected a 1-D axis")
            if axis.size < 2:
                raise fail(f"axis '{name}' has {axis.size} point(s); at least 2 define the spacing")
            if not np.all(np.isfinite(axis)):
                raise fail(f"axis '{name}' has non-finite entries")
            steps = np.diff(axis)
            if np.any(steps <= 0.0):
                raise fail(f"axis '{name}' is not strictly increasing")
            step = (axis[-1] - axis[0]) / (axis.size - 1)
            worst = float(np.max(np.abs(steps - step)))
            if worst > AXIS_TOLERANCE * step:
                raise fail(
                    f"axis '{name}' is not uniformly spaced (steps from {steps.min():.6g} "
                    f"to {steps.max():.6g})"
                )
            axes.append(axis)
            spacing.append(float(step))
        shape = tuple(a.size for a in axes)
        expected = f"expected {shape} from axes {', '.join(geo.axes)}"

        if field is None:
            present = [name for name in GRID_FIELDS if name in reader]
            if not present:
                raise fail("no dataset 'energy_density' or 'entropy_density'")
            if len(present) > 1:
                raise fail(
                    "has both 'energy_density' and 'entropy_density'; set "
                    "initial_conditions.field to choose one"
                )
            field = present[0]

        def field_array(name: str, role: str) -> FloatArray:
            array = real_array(name, role)
            if array.shape != shape:
                raise fail(f"dataset '{name}' has shape {array.shape}, {expected}")
            bad = ~np.isfinite(array)
            if np.any(bad):
                first = _index(int(np.argmax(bad)), shape)
                raise fail(
                    f"dataset '{name}' has {int(bad.sum())} non-finite entries "
                    f"(first at index {first})"
                )
            return array

        values = field_array(field, f"{GRID_FIELDS[field]}")
        negative = values < 0.0
        if np.any(negative):
            flat = int(np.argmax(negative))
            raise fail(
                f"dataset '{field}' has {int(negative.sum())} negative entries (first "
                f"{values.flat[flat]:.6g} at index {_index(flat, shape)})"
            )
        velocities = tuple(
            field_array(name, "velocity") if name in reader else np.zeros(shape)
            for name in geo.velocities
        )
        charge_columns = {name: field_array(name, "charge density, 1/fm^3") for name in CHARGES if name in reader}
        flat_charges = charge_densities(charge_columns)
        charges = None if flat_charges is None else flat_charges.reshape(shape + (3,))
        shear_stress = bulk_pressure = None
        present = [name for name in _VISCOUS if name in reader]
        if present and not viscous:
            raise fail(
                f"dataset '{present[0]}' (initial viscous data) is read by initial_conditions.type "
                "grid3d only; type file would drop it"
            )
        if viscous and "shear_stress" in reader:
            pi = real_array("shear_stress", "GeV/fm^3")
            if pi.shape != shape + (10,):
                raise fail(
                    f"dataset 'shear_stress' has shape {pi.shape}, expected {shape + (10,)} "
                    f"from axes {', '.join(geo.axes)} and 10 components"
                )
            bad = ~np.isfinite(pi)
            if np.any(bad):
                first = _index(int(np.argmax(bad)), pi.shape)
                raise fail(
                    f"dataset 'shear_stress' has {int(bad.sum())} non-finite entries "
                    f"(first at index {first})"
                )
            shear_stress = pi
        if viscous and "bulk_pressure" in reader:
            bulk_pressure = field_array("bulk_pressure", "GeV/fm^3")

    return Grid(
        geo, tuple(axes), tuple(spacing), field, values, velocities, shear_stress, bulk_pressure, charges
    )


def grid_to_particles(grid: Grid, cutoff: float = 0.0, source: str = "grid") -> InitialState:
    """One particle per cell whose value exceeds ``cutoff`` (in the units of the field).

    Cells with value ``<= cutoff`` are dropped (so empty cells always are). Particles sit at
    the cell's axis values, carry the cell's velocity and the cell volume ``prod(spacing)``.
    ``source`` names the grid in error messages.
    """
    keep = grid.values > cutoff
    n = int(np.count_nonzero(keep))
    if n == 0:
        raise InitialConditionError(
            f"relsph: initial_conditions.file: {source}: no cell of '{grid.field}' is above "
            f"energy_cutoff = {cutoff:.6g} (largest value {float(grid.values.max()):.6g})"
        )
    mesh = np.meshgrid(*grid.axes, indexing="ij")
    charges = None if grid.charges is None else grid.charges[keep]
    return InitialState(
        position=np.stack([m[keep] for m in mesh], axis=1),
        u=np.stack([v[keep] for v in grid.velocities], axis=1),
        cell_volume=np.full(n, grid.cell_volume),
        field=grid.field,
        values=grid.values[keep],
        charge_field=None if charges is None else "charge_density",
        charges=charges,
    )


def from_file(
    path: str | Path,
    dimension: int,
    coordinates: str,
    field: str | None = None,
    energy_cutoff: float = 0.0,
) -> InitialState:
    """Read a grid file and turn it into particles (see :func:`read_grid`, :func:`grid_to_particles`)."""
    if not (np.isfinite(energy_cutoff) and energy_cutoff >= 0.0):
        raise InitialConditionError(
            f"relsph: initial_conditions.energy_cutoff: must be >= 0, got {energy_cutoff!r}"
        )
    grid = read_grid(path, dimension, coordinates, field)
    return grid_to_particles(grid, energy_cutoff, source=str(path))
