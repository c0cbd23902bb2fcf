"""The freeze-out hypersurface: the ``freezeout`` group of a relsph output file.

Layout of the group (written by the engine, read here with h5py; docs/freezeout.md):

- attributes ``criterion`` (``temperature`` | ``energy_density``), ``value`` (GeV or GeV/fm^3),
  ``coordinates`` (``milne`` | ``cartesian``), ``dimension`` (1, 2, 3)
- per-element datasets, each with a ``units`` attribute:

  ========================  ======  ============================================================
  dataset                   shape   meaning
  ========================  ======  ============================================================
  ``position``              N×4     tau, x, y, eta_s [fm, fm, fm, 1] (Cartesian: t, x, y, z, fm)
  ``dsigma``                N×4     covariant d^3 sigma_mu [fm^3], tau factor included; (2+1)D
                                    Milne: per unit eta_s
  ``u``                     N×4     u^tau, u^x, u^y, tau u^eta (Cartesian: u^t, u^x, u^y, u^z)
  ``temperature``           N       T [GeV]
  ``chemical_potential``    N×3     mu_B, mu_S, mu_Q [GeV]
  ``energy_density``        N       e [GeV/fm^3]
  ``pressure``              N       P [GeV/fm^3]
  ``shear_stress``          N×10    pi^{mu nu} upper triangle tautau, taux, tauy, taueta, xx,
                                    xy, xeta, yy, yeta, etaeta with the tetrad factors
                                    tau pi^{i eta}, tau^2 pi^{eta eta} [GeV/fm^3]
  ``bulk_pressure``         N       Pi [GeV/fm^3]
  ``diffusion_current``     N×12    optional (runs with charge diffusion): V_B^mu, V_S^mu, V_Q^mu,
                                    4 components each, tetrad like u (tau V^eta) [1/fm^3]
  ========================  ======  ============================================================

Milne conventions. ``u``, ``shear_stress`` and ``diffusion_current`` are components in the orthonormal tetrad
(e_tau, e_x, e_y, e_eta/tau), as everywhere in relsph. ``dsigma`` is the *coordinate* covariant
vector d sigma_mu = tau dV (d_mu X)/(d_tau X) of the engine (cpp/include/relsph/freezeout.hpp),
so its eta component is d sigma_eta in the coordinate basis and

    u^mu d sigma_mu = u^tau ds_tau + u^x ds_x + u^y ds_y + (tau u^eta / tau) ds_eta .

:meth:`Surface.tetrad_dsigma` gives the tetrad components (ds_eta / tau in the last column), in
which every contraction is the flat-metric one.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from relsph.errors import one_line

__all__ = [
    "FreezeoutError",
    "Surface",
    "DATASET_COLUMNS",
    "OPTIONAL_COLUMNS",
    "CANONICAL_UNITS",
    "read_surface",
    "write_surface",
]

GROUP = "freezeout"

#: dataset name -> number of columns (1 = a plain N-vector)
DATASET_COLUMNS: dict[str, int] = {
    "position": 4,
    "dsigma": 4,
    "u": 4,
    "temperature": 1,
    "chemical_potential": 3,
    "energy_density": 1,
    "pressure": 1,
    "shear_stress": 10,
    "bulk_pressure": 1,
}

#: optional datasets (absent in files of runs without them): name -> number of columns
OPTIONAL_COLUMNS: dict[str, int] = {
    "diffusion_current": 12,
}

#: units attribute that :func:`write_surface` writes (position: see :func:`_position_units`)
CANONICAL_UNITS: dict[str, str] = {
    "dsigma": "fm^3",
    "u": "1",
    "temperature": "GeV",
    "chemical_potential": "GeV",
    "energy_density": "GeV/fm^3",
    "pressure": "GeV/fm^3",
    "shear_stress": "GeV/fm^3",
    "bulk_pressure": "GeV/fm^3",
    "diffusion_current": "1/fm^3",
}

CRITERIA = ("temperature", "energy_density")
COORDINATES = ("milne", "cartesian")

#: |u.u - 1| allowed, relative to (u^tau)^2 (the engine interpolates u between two steps)
U_NORMALISATION_TOLERANCE = 1e-3
#: |u_mu V^mu| allowed, relative to u^tau |V| (|V| the largest component; the engine makes
#: u.V = 0 exact before the float32 of a file rounds it)
U_DOT_V_TOLERANCE = 1e-3

# upper-triangle index pairs of the 10 shear_stress columns
_TRIANGLE = [(a, b) for a in range(4) for b in range(a, 4)]


class FreezeoutError(Exception):
    """A problem with a freeze-out surface; ``str(err)`` is one line starting
    ``relsph: freezeout:`` and names the file and dataset where there is one."""

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message, "relsph: freezeout: "))


def _position_units(coordinates: str) -> str:
    return "fm, fm, fm, 1" if coordinates == "milne" else "fm, fm, fm, fm"


def _columns(name: str, coordinates: str) -> str:
    milne = coordinates == "milne"
    axes = ["tau", "x", "y", "eta"] if milne else ["t", "x", "y", "z"]
    if name == "position":
        return ", ".join(axes)
    if name == "dsigma":
        return ", ".join(f"dsigma_{a}" for a in axes)
    if name == "u":
        return ", ".join(("tau*u^eta" if a == "eta" else f"u^{a}") for a in axes)
    if name == "chemical_potential":
        return "mu_B, mu_S, mu_Q"
    if name == "diffusion_current":
        return ", ".join(("tau*" if a == "eta" and milne else "") + f"V_{X}^{a}"
                         for X in "BSQ" for a in axes)
    if name == "shear_stress":
        names = []
        for a, b in _TRIANGLE:
            n_eta = int(milne) * ((a == 3) + (b == 3))
            names.append(["", "tau*", "tau^2*"][n_eta] + f"pi^{axes[a]}{axes[b]}")
        return ", ".join(names)
    return name


def _check_units(name: str, units: str) -> str | None:
    """Why ``units`` is not acceptable for dataset ``name`` (None when it is)."""
    text = units.replace(" ", "")
    if name == "position":
        parts = [p for p in text.split(",")]
        if len(parts) not in (1, 4) or any(p not in ("fm", "fm/c", "1", "") for p in parts):
            return "expected fm (and 1 for eta_s) per column"
        return None
    if name == "dsigma":
        return None if "fm" in text and "GeV" not in text else "expected fm^3"
    if name == "u":
        return None if "fm" not in text and "GeV" not in text else "expected 1 (dimensionless)"
    if name in ("temperature", "chemical_potential"):
        return None if "GeV" in text and "fm" not in text else "expected GeV"
    if name == "diffusion_current":
        return None if text in ("1/fm^3", "fm^-3") else "expected 1/fm^3"
    # energy_density, pressure, shear_stress, bulk_pressure
    return None if "GeV" in text and "fm" in text else "expected GeV/fm^3"


@dataclass(eq=False)
class Surface:
    """A freeze-out hypersurface: N elements, the arrays of the ``freezeout`` group (float64).

    Construct it directly from arrays (it is validated on construction) or read it with
    :func:`read_surface`. See the module docstring for components and units.
    """

    coordinates: str
    dimension: int
    criterion: str
    value: float
    position: np.ndarray
    dsigma: np.ndarray
    u: np.ndarray
    temperature: np.ndarray
    chemical_potential: np.ndarray
    energy_density: np.ndarray
    pressure: np.ndarray
    shear_stress: np.ndarray
    bulk_pressure: np.ndarray
    #: N×12 V_B^mu, V_S^mu, V_Q^mu (tetrad, 1/fm^3); None for surfaces without diffusion
    diffusion_current: np.ndarray | None = None
    units: dict[str, str] = field(default_factory=dict)
    path: str | None = None

    def __post_init__(self) -> None:
        self.dimension = int(self.dimension)
        self.value = float(self.value)
        for name, ncol in DATASET_COLUMNS.items():
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if ncol > 1 and arr.size == 0:
                arr = arr.reshape(0, ncol)
            setattr(self, name, arr)
        if self.diffusion_current is not None:
            arr = np.asarray(self.diffusion_current, dtype=np.float64)
            if arr.size == 0 and arr.ndim < 2:
                arr = arr.reshape(0, 12)
            if arr.ndim == 3 and arr.shape[1:] == (3, 4):  # N×3×4 (charge, component)
                arr = arr.reshape(arr.shape[0], 12)
            self.diffusion_current = arr
        if not self.units:
            self.units = canonical_units(self.coordinates)
        self.validate()

    # -- validation -------------------------------------------------------------------------
    def _where(self, dataset: str | None = None) -> str:
        if self.path:
            return f"{self.path}: {GROUP}/{dataset}" if dataset else f"{self.path}: {GROUP}"
        return f"surface: {dataset}" if dataset else "surface"

    def validate(self) -> None:
        """Check attributes, shapes, finiteness and the basic physics (T, e > 0, tau > 0 in
        Milne, u normalised); raises :class:`FreezeoutError` naming file and dataset."""
        if self.criterion not in CRITERIA:
            raise FreezeoutError(
                f"{self._where()}: attribute criterion must be temperature or energy_density, "
                f"got {self.criterion!r}"
            )
        if self.coordinates not in COORDINATES:
            raise FreezeoutError(
                f"{self._where()}: attribute coordinates must be milne or cartesian, "
                f"got {self.coordinates!r}"
            )
        if self.dimension not in (1, 2, 3):
            raise FreezeoutError(f"{self._where()}: attribute dimension must be 1, 2 or 3, "
                                 f"got {self.dimension}")
        if not (np.isfinite(self.value) and self.value > 0):
            raise FreezeoutError(f"{self._where()}: attribute value must be > 0, got {self.value}")
        n = self.position.shape[0] if self.position.ndim >= 1 else -1
        for name, ncol in DATASET_COLUMNS.items():
            arr = getattr(self, name)
            expected = (n,) if ncol == 1 else (n, ncol)
            if arr.shape != expected:
                shape = "N" if ncol == 1 else f"N×{ncol}"
                raise FreezeoutError(
                    f"{self._where(name)}: shape must be {shape} with N = {n} (the rows of "
                    f"position), got {arr.shape}"
                )
            bad = ~np.isfinite(arr)
            if bad.any():
                row = int(np.argwhere(bad)[0][0])
                raise FreezeoutError(f"{self._where(name)}: non-finite value in element {row}")
        V = self.diffusion_current
        if V is not None:
            if V.shape != (n, 12):
                raise FreezeoutError(
                    f"{self._where('diffusion_current')}: shape must be N×12 (V_B, V_S, V_Q, 4 "
                    f"components each) with N = {n} (the rows of position), got {V.shape}")
            bad = ~np.isfinite(V)
            if bad.any():
                row = int(np.argwhere(bad)[0][0])
                raise FreezeoutError(f"{self._where('diffusion_current')}: non-finite value in "
                                     f"element {row}")
        for name in ("temperature", "energy_density"):
            arr = getattr(self, name)
            if (arr <= 0).any():
                row = int(np.argmax(arr <= 0))
                raise FreezeoutError(
                    f"{self._where(name)}: must be > 0, got {arr[row]} in element {row}"
                )
        if self.coordinates == "milne" and n > 0 and (self.position[:, 0] <= 0).any():
            row = int(np.argmax(self.position[:, 0] <= 0))
            raise FreezeoutError(f"{self._where('position')}: tau must be > 0, got "
                                 f"{self.position[row, 0]} in element {row}")
        if n > 0:
            u = self.u
            norm = u[:, 0] ** 2 - (u[:, 1:] ** 2).sum(axis=1)
            off = np.abs(norm - 1.0) > U_NORMALISATION_TOLERANCE * u[:, 0] ** 2
            if off.any() or (u[:, 0] <= 0).any():
                row = int(np.argmax(off | (u[:, 0] <= 0)))
                raise FreezeoutError(
                    f"{self._where('u')}: u^mu u_mu must be 1 with u^tau > 0 (tetrad "
                    f"components, tau u^eta in the last column), got u.u = {norm[row]:.6g} "
                    f"in element {row}"
                )
        if n > 0 and V is not None:
            # u_mu V_X^mu = 0 (flat-metric contraction of tetrad components)
            u = self.u
            Vx = V.reshape(n, 3, 4)
            udotV = u[:, None, 0] * Vx[:, :, 0] - np.einsum("ni,nXi->nX", u[:, 1:], Vx[:, :, 1:])
            size = u[:, None, 0] * np.abs(Vx).max(axis=2)
            off = np.abs(udotV) > U_DOT_V_TOLERANCE * size
            if off.any():
                row, X = (int(k) for k in np.argwhere(off)[0])
                raise FreezeoutError(
                    f"{self._where('diffusion_current')}: u_mu V_{'BSQ'[X]}^mu must be 0 "
                    f"(tetrad components, tau V^eta in the last column), got "
                    f"{udotV[row, X]:.6g} with |V| = {np.abs(Vx[row, X]).max():.6g} in element "
                    f"{row}")

    # -- derived quantities -----------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.position.shape[0])

    @property
    def boost_invariant(self) -> bool:
        """(2+1)D Milne: one element stands for a unit of eta_s (dsigma per unit eta_s)."""
        return self.coordinates == "milne" and self.dimension == 2

    @property
    def tau(self) -> np.ndarray:
        """tau (Cartesian: t) of each element [fm]."""
        return self.position[:, 0]

    def tetrad_dsigma(self) -> np.ndarray:
        """d sigma_mu in the orthonormal tetrad: Milne eta column divided by tau [fm^3]."""
        ds = self.dsigma.copy()
        if self.coordinates == "milne":
            ds[:, 3] = ds[:, 3] / self.position[:, 0]
        return ds

    def u_dot_dsigma(self) -> np.ndarray:
        """u^mu d sigma_mu of each element [fm^3] (per unit eta_s in (2+1)D Milne)."""
        return np.einsum("ij,ij->i", self.u, self.tetrad_dsigma())

    @property
    def volume(self) -> float:
        """Total sum of u^mu d sigma_mu [fm^3] (per unit eta_s in (2+1)D Milne)."""
        return float(self.u_dot_dsigma().sum())

    @property
    def has_diffusion(self) -> bool:
        """Whether the surface carries diffusion currents (``diffusion_current`` present)."""
        return self.diffusion_current is not None

    def diffusion(self) -> np.ndarray:
        """V_X^mu as N×3×4 (charge B, S, Q; tetrad component), zeros without diffusion
        [1/fm^3]."""
        if self.diffusion_current is None:
            return np.zeros((len(self), 3, 4))
        return self.diffusion_current.reshape(len(self), 3, 4)

    def shear_tensor(self) -> np.ndarray:
        """The full symmetric pi^{mu nu} (N×4×4, tetrad components, GeV/fm^3)."""
        return triangle_to_tensor(self.shear_stress)

    def replace(self, **changes: Any) -> "Surface":
        """A copy with some fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)


def triangle_to_tensor(tri: np.ndarray) -> np.ndarray:
    """N×10 upper triangle (tautau, taux, ..., etaeta) -> N×4×4 symmetric tensor."""
    tri = np.asarray(tri, dtype=np.float64)
    out = np.zeros((tri.shape[0], 4, 4))
    for k, (a, b) in enumerate(_TRIANGLE):
        out[:, a, b] = tri[:, k]
        out[:, b, a] = tri[:, k]
    return out


def tensor_to_triangle(t: np.ndarray) -> np.ndarray:
    """N×4×4 symmetric tensor -> N×10 upper triangle."""
    t = np.asarray(t, dtype=np.float64)
    return np.stack([t[:, a, b] for a, b in _TRIANGLE], axis=1)


def canonical_units(coordinates: str) -> dict[str, str]:
    """The units attribute of every dataset as :func:`write_surface` writes it."""
    units = {"position": _position_units(coordinates)}
    units.update(CANONICAL_UNITS)
    return units


def _attr(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_surface(path: str | Path) -> Surface:
    """Read the ``freezeout`` group of a relsph output file.

    Checks that every dataset is there with its ``units`` attribute, the shapes agree, the
    values are finite and the group attributes are valid; a problem raises
    :class:`FreezeoutError` with a one-line message naming the file and the dataset.
    """
    p = Path(path).expanduser()
    if not p.is_file():
        raise FreezeoutError(f"file not found: {p}")
    try:
        f = h5py.File(p, "r")
    except OSError as exc:
        raise FreezeoutError(f"cannot read {p} as HDF5: {exc}") from None
    with f:
        if GROUP not in f or not isinstance(f[GROUP], h5py.Group):
            raise FreezeoutError(f"{p}: no group '{GROUP}' (run with freezeout.temperature or "
                                 "freezeout.energy_density set)")
        g = f[GROUP]
        attrs: dict[str, Any] = {}
        for key in ("criterion", "value", "coordinates", "dimension"):
            if key in g.attrs:
                attrs[key] = _attr(g.attrs[key])
            elif key in ("coordinates", "dimension") and key in f.attrs:
                attrs[key] = _attr(f.attrs[key])  # the run's own geometry
            else:
                raise FreezeoutError(f"{p}: {GROUP}: missing attribute '{key}'")
        for key in ("criterion", "coordinates"):
            if not isinstance(attrs[key], str):
                raise FreezeoutError(f"{p}: {GROUP}: attribute {key} must be a string, "
                                     f"got {attrs[key]!r}")
        try:
            value = float(attrs["value"])
            dimension = int(attrs["dimension"])
        except (TypeError, ValueError):
            raise FreezeoutError(
                f"{p}: {GROUP}: attributes value and dimension must be numbers, got "
                f"{attrs['value']!r}, {attrs['dimension']!r}"
            ) from None
        arrays: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for name, ncol in DATASET_COLUMNS.items():
            if name not in g or not isinstance(g[name], h5py.Dataset):
                raise FreezeoutError(f"{p}: {GROUP}/{name}: missing dataset")
            arrays[name], units[name] = _read_dataset(g, name, ncol, f"{p}: {GROUP}/{name}")
        for name, ncol in OPTIONAL_COLUMNS.items():
            if name in g:  # absent: no diffusion, or a surface written before it existed
                arrays[name], units[name] = _read_dataset(g, name, ncol, f"{p}: {GROUP}/{name}")
    try:
        return Surface(coordinates=attrs["coordinates"], dimension=dimension,
                       criterion=attrs["criterion"], value=value, units=units,
                       path=str(p), **arrays)
    except FreezeoutError:
        raise
    except (TypeError, ValueError) as exc:  # pragma: no cover - defensive
        raise FreezeoutError(f"{p}: {GROUP}: {exc}") from None


def _read_dataset(group: Any, name: str, ncol: int, where: str) -> tuple[np.ndarray, str]:
    """One dataset of the freezeout group, checked: a numeric dataset with a units attribute of the
    right kind; an empty one gets its columns. Returns (values as float64, units)."""
    ds = group[name]
    if not isinstance(ds, h5py.Dataset):
        raise FreezeoutError(f"{where}: not a dataset")
    if "units" not in ds.attrs:
        raise FreezeoutError(f"{where}: missing attribute 'units'")
    unit = _attr(ds.attrs["units"])
    if not isinstance(unit, str):
        raise FreezeoutError(f"{where}: attribute units must be a string, got {unit!r}")
    why = _check_units(name, unit)
    if why is not None:
        raise FreezeoutError(f"{where}: units '{unit}': {why}")
    if ds.dtype.kind not in "fiu":
        raise FreezeoutError(f"{where}: must be numeric, got dtype {ds.dtype}")
    arr = np.asarray(ds[()], dtype=np.float64)
    if ncol > 1 and arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, ncol)
    return arr, unit


def write_surface(surface: Surface, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write ``surface`` as the ``freezeout`` group of ``path`` (created if missing, otherwise
    the group is added; an existing group is replaced only with ``overwrite=True``)."""
    p = Path(path).expanduser()
    with h5py.File(p, "a") as f:
        if GROUP in f:
            if not overwrite:
                raise FreezeoutError(f"{p}: group '{GROUP}' exists (pass overwrite=True)")
            del f[GROUP]
        g = f.create_group(GROUP)
        g.attrs["criterion"] = surface.criterion
        g.attrs["value"] = float(surface.value)
        g.attrs["coordinates"] = surface.coordinates
        g.attrs["dimension"] = int(surface.dimension)
        units = canonical_units(surface.coordinates)
        for name in (*DATASET_COLUMNS, *OPTIONAL_COLUMNS):
            data = getattr(surface, name)
            if data is None:
                continue
            ds = g.create_dataset(name, data=data)
            ds.attrs["units"] = units[name]
            ds.attrs["columns"] = _columns(name, surface.coordinates)
    return p
