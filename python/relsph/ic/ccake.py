"""CCAKE's text initial conditions (``type: ccake``): the CCAKE format and ICCING's 2D format.

The formats are those CCAKE (https://github.com/the-nuclear-confectionery/CCAKE) reads in
``BSQHydro::read_ccake`` and ``BSQHydro::read_ICCING`` (``src/BSQHydro.cpp``):

- CCAKE: a header line ``#0 dx dy deta 0 xmin ymin etamin`` (first and fifth numbers ignored),
  then one row per cell ``x y eta e rhoB rhoS rhoQ ux uy ueta Pi pixx pixy pixeta piyy piyeta
  pietaeta`` (17 columns; 29 with the 12 diffusion currents qB0..qQ3 after them). ``e`` and
  ``Pi`` in GeV/fm^3, charges in 1/fm^3. The velocity and the shear stress are contravariant
  components in the Milne *coordinate* basis, CCAKE's convention (``include/milne.hpp``: the eta
  component carries the metric factor tau^2): ``ueta`` = u^eta [1/fm], ``pixx pixy piyy`` in
  GeV/fm^3, ``pixeta piyeta`` = pi^{x eta}, pi^{y eta} in GeV/fm^4 and ``pietaeta`` =
  pi^{eta eta} in GeV/fm^5 (the reader's comments: 1/fm^5 and 1/fm^6 after dividing by hbar c).
- ICCING: a header line (``0 dx dy 0 xmin ymin``; six numbers, a leading ``#`` allowed; CCAKE's
  eight-number header is accepted too) then rows ``x y e rhoB rhoS rhoQ`` (6 columns), (2+1)D.

Blank lines and further ``#`` lines are skipped, as CCAKE does. relsph converts to its
orthonormal tetrad: ``tau u^eta = tau0 ueta``, ``tau pi^{i eta} = tau0 pi^{i eta}``,
``tau^2 pi^{eta eta} = tau0^2 pietaeta``; the time components follow from transversality, and
the tensor must be traceless (to :data:`TRACE_TOLERANCE`). ``rhoB rhoS rhoQ`` are the rest-frame
charge densities n_B, n_S, n_Q [1/fm^3] (as ``e`` is the rest-frame energy density): the run
evolves them when ``hydro.charges`` lists them, and a non-zero density of a charge it does not
list is an error (:func:`relsph.ic.cells.check_evolved_charges`). Initial diffusion currents
(qB0..qQ3) are not read: a non-zero one is an error naming the line.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from .cells import (
    BufferSpec,
    CellData,
    ExternalInitialState,
    cells_to_particles,
    complete_shear_stress,
    charge_densities,
    file_error,
    reject_nonzero,
)
from .state import FloatArray, InitialConditionError

__all__ = [
    "CCAKE_COLUMNS",
    "DIFFUSION_COLUMNS",
    "ICCING_COLUMNS",
    "CcakeFile",
    "read_ccake",
    "ccake_cells",
    "from_ccake",
]

CCAKE_COLUMNS = (
    "x", "y", "eta", "e", "rhoB", "rhoS", "rhoQ", "ux", "uy", "ueta", "Pi",
    "pixx", "pixy", "pixeta", "piyy", "piyeta", "pietaeta",
)  # fmt: skip
DIFFUSION_COLUMNS = tuple(f"q{c}{k}" for c in "BSQ" for k in range(4))
ICCING_COLUMNS = ("x", "y", "e", "rhoB", "rhoS", "rhoQ")
_FORMATS = {
    len(CCAKE_COLUMNS): ("ccake", CCAKE_COLUMNS),
    len(CCAKE_COLUMNS) + len(DIFFUSION_COLUMNS): ("ccake", CCAKE_COLUMNS + DIFFUSION_COLUMNS),
    len(ICCING_COLUMNS): ("iccing", ICCING_COLUMNS),
}
#: Rows must sit on the header's lattice to this fraction of a step.
LATTICE_TOLERANCE = 1e-3
#: |pi^mu_mu| <= TRACE_TOLERANCE * max |pi^{ij}| per row (text files carry ~6 digits).
TRACE_TOLERANCE = 1e-4


@dataclass(frozen=True)
class CcakeFile:
    """A parsed file: ``format`` ('ccake' or 'iccing'), the header steps, one row per cell."""

    source: str
    format: str
    columns: tuple[str, ...]
    step: tuple[float, float, float]  # dx, dy, deta (deta = 0 for ICCING)
    minimum: tuple[float, float, float]  # xmin, ymin, etamin from the header
    data: FloatArray  # rows × columns
    lines: np.ndarray  # line number (1-based) of each row

    def column(self, name: str) -> FloatArray:
        return np.asarray(self.data[:, self.columns.index(name)])

    def where(self, row: int) -> str:
        return f"line {int(self.lines[row])}"


def _numbers(source: str, lineno: int, text: str) -> list[float]:
    out = []
    for k, token in enumerate(text.split(), start=1):
        try:
            out.append(float(token))
        except ValueError:
            raise file_error(
                source, f"line {lineno}: column {k}: cannot read {token!r} as a number"
            ) from None
    return out


def read_ccake(path: str | Path) -> CcakeFile:
    """Parse a CCAKE (17 or 29 columns) or ICCING (6 columns) initial-condition file."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise file_error(source, "file not found" if not path.exists() else "not a regular file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise file_error(source, f"cannot read as text: {' '.join(str(exc).split())}") from None
    lines = text.splitlines()
    header_line = next((i for i, line in enumerate(lines) if line.strip()), None)
    if header_line is None:
        raise file_error(source, "empty file (expected the header line '#0 dx dy deta 0 xmin ymin etamin')")
    header_text = lines[header_line].strip()
    body = header_text[1:] if header_text.startswith("#") else header_text
    header = _numbers(source, header_line + 1, body)
    if len(header) not in (6, 8):
        raise file_error(
            source,
            f"line {header_line + 1}: header: expected 8 numbers '#0 dx dy deta 0 xmin ymin etamin' "
            f"(CCAKE) or 6 '0 dx dy 0 xmin ymin' (ICCING), got {len(header)}",
        )

    rows: list[str] = []
    numbers: list[int] = []
    for i in range(header_line + 1, len(lines)):
        stripped = lines[i].strip()
        if stripped and not stripped.startswith("#"):
            rows.append(stripped)
            numbers.append(i + 1)
    if not rows:
        raise file_error(source, "no data rows after the header")
    width = len(rows[0].split())
    if width not in _FORMATS:
        raise file_error(
            source,
            f"line {numbers[0]}: expected {len(CCAKE_COLUMNS)} columns (CCAKE; "
            f"{len(CCAKE_COLUMNS) + len(DIFFUSION_COLUMNS)} with diffusion currents) or "
            f"{len(ICCING_COLUMNS)} (ICCING), got {width}",
        )
    kind, columns = _FORMATS[width]
    try:
        data = np.loadtxt(io.StringIO("\n".join(rows)), dtype=np.float64, ndmin=2)
        ok = data.shape == (len(rows), width)
    except ValueError:
        ok = False
    if not ok:  # find the first bad row for a precise message
        for lineno, row in zip(numbers, rows):
            count = len(row.split())
            if count != width:
                raise file_error(source, f"line {lineno}: expected {width} columns, got {count}")
            _numbers(source, lineno, row)
        raise file_error(source, "cannot read the rows as numbers")  # pragma: no cover
    line_numbers = np.asarray(numbers, dtype=np.int64)
    bad = ~np.isfinite(data)
    if np.any(bad):
        r, c = (int(i) for i in np.argwhere(bad)[0])
        raise file_error(
            source, f"line {line_numbers[r]}: {columns[c]} is not finite ({float(data[r, c])!r})"
        )

    if len(header) == 8:
        step = (header[1], header[2], header[3])
        minimum = (header[5], header[6], header[7])
    else:
        if kind == "ccake":
            raise file_error(
                source,
                f"line {header_line + 1}: a {width}-column CCAKE file needs the 8-number header "
                "'#0 dx dy deta 0 xmin ymin etamin', got 6 numbers",
            )
        step = (header[1], header[2], 0.0)
        minimum = (header[4], header[5], 0.0)
    for name, value in zip(("dx", "dy"), step[:2]):
        if not (np.isfinite(value) and value > 0.0):
            raise file_error(source, f"line {header_line + 1}: header: {name} must be > 0, got {value:g}")
    return CcakeFile(source, kind, columns, step, minimum, data, line_numbers)


def _lattice_index(f: CcakeFile, values: FloatArray, step: float, name: str) -> np.ndarray:
    """Integer lattice index of each row along one axis (origin: the smallest value)."""
    low = float(values.min())
    k = np.rint((values - low) / step)
    off = np.abs(values - (low + k * step))
    worst = int(np.argmax(off))
    if off[worst] > LATTICE_TOLERANCE * step:
        raise file_error(
            f.source,
            f"{f.where(worst)}: {name} = {values[worst]:.8g} is not on the header's lattice "
            f"({name}min + k d{name}, d{name} = {step:g}; off by {off[worst] / step:.3g} steps)",
        )
    return k.astype(np.int64)


def ccake_cells(
    f: CcakeFile, dimension: int, tau0: float, field: str = "energy_density"
) -> CellData:
    """The cells of a parsed file for a (2+1)D or (3+1)D Milne run at ``tau0``."""
    source = f.source
    if dimension not in (2, 3):
        raise InitialConditionError(
            f"relsph: initial_conditions.type: ccake needs dimension 2 or 3 (Milne), got {dimension}"
        )
    if f.format == "iccing" and dimension != 2:
        raise file_error(
            source, "an ICCING file (6 columns: x y e rhoB rhoS rhoQ) is (2+1)D; set dimension: 2"
        )
    if field not in ("energy_density", "entropy_density"):
        raise InitialConditionError(
            f"relsph: initial_conditions.field: must be energy_density or entropy_density, got {field!r}"
        )
    if not (np.isfinite(tau0) and tau0 > 0.0):
        raise InitialConditionError(f"relsph: initial_conditions.tau0: must be > 0, got {tau0!r}")
    where = [f.where(i) for i in range(f.data.shape[0])]
    for name in [c for c in DIFFUSION_COLUMNS if c in f.columns]:
        reject_nonzero(source, name, f.column(name), "initial diffusion currents are not read (relsph starts "
                       "them at zero); write the file without them or with zeros", where)
    charges = charge_densities({name: f.column(name) for name in ("rhoB", "rhoS", "rhoQ")})

    e = f.column("e")
    negative = e < 0.0
    if np.any(negative):
        r = int(np.argmax(negative))
        raise file_error(
            source, f"{f.where(r)}: e = {e[r]:.6g} is negative ({int(negative.sum())} negative rows)"
        )

    x, y = f.column("x"), f.column("y")
    axes_values = [x, y]
    steps = [f.step[0], f.step[1]]
    names = ["x", "y"]
    n = e.size
    zeros = np.zeros(n)
    if f.format == "ccake":
        eta, ueta = f.column("eta"), f.column("ueta")
        if dimension == 2:
            if np.ptp(eta) != 0.0:
                r = int(np.argmax(eta != eta[0]))
                raise file_error(
                    source,
                    f"{f.where(r)}: eta = {eta[r]:.6g} differs from the first row's {eta[0]:.6g}: a "
                    "(2+1)D run reads one eta slice (boost invariance); use dimension: 3",
                )
            for name in ("ueta", "pixeta", "piyeta"):
                col = f.column(name)
                if np.any(col != 0.0):
                    r = int(np.argmax(col != 0.0))
                    raise file_error(
                        source,
                        f"{f.where(r)}: {name} = {col[r]:.6g} is non-zero: a (2+1)D boost-invariant "
                        "run needs ueta = pixeta = piyeta = 0; use dimension: 3",
                    )
        else:
            if not (np.isfinite(f.step[2]) and f.step[2] > 0.0):
                raise file_error(source, f"header: deta must be > 0 for a (3+1)D run, got {f.step[2]:g}")
            axes_values.append(eta)
            steps.append(f.step[2])
            names.append("eta")
        u = np.stack([f.column("ux"), f.column("uy"), tau0 * ueta], axis=1)
        spatial = np.stack(
            [
                f.column("pixx"),
                f.column("pixy"),
                tau0 * f.column("pixeta"),
                f.column("piyy"),
                tau0 * f.column("piyeta"),
                tau0 * tau0 * f.column("pietaeta"),
            ],
            axis=1,
        )
        shear = complete_shear_stress(spatial, u)
        trace = shear[:, 0] - shear[:, 4] - shear[:, 7] - shear[:, 9]
        scale = np.max(np.abs(spatial), axis=1)
        broken = np.abs(trace) > TRACE_TOLERANCE * scale + 1e-300
        if np.any(broken):
            r = int(np.argmax(broken))
            raise file_error(
                source,
                f"{f.where(r)}: the shear stress is not traceless: pi^mu_mu = {trace[r]:.6g} GeV/fm^3 "
                f"with max |pi^ij| = {scale[r]:.6g} (tolerance {TRACE_TOLERANCE:g}; tetrad components "
                "tau pi^{i eta} = tau0 pixeta, tau^2 pi^{eta eta} = tau0^2 pietaeta, pi^{tau mu} from "
                "pi^{mu nu} u_nu = 0)",
            )
        bulk: Optional[FloatArray] = f.column("Pi").copy()
        u = u[:, :dimension] if dimension == 3 else u[:, :2]
    else:
        u = np.stack([zeros, zeros], axis=1)
        shear = None
        bulk = None

    index = np.stack(
        [_lattice_index(f, v, s, name) for v, s, name in zip(axes_values, steps, names)], axis=1
    )
    origin = np.array([float(v.min()) for v in axes_values])
    # Two rows on one cell would double-count it.
    low = index.min(axis=0)
    span = index.max(axis=0) - low + 1
    key = np.zeros(n, dtype=np.int64)
    for k in range(index.shape[1]):
        key = key * span[k] + (index[:, k] - low[k])
    order = np.argsort(key, kind="stable")
    dup = np.nonzero(np.diff(key[order]) == 0)[0]
    if dup.size:
        a, b = sorted((int(order[dup[0]]), int(order[dup[0] + 1])))
        raise file_error(source, f"{f.where(b)}: the same cell as {f.where(a)} ({', '.join(names)} equal)")
    return CellData(
        source=source,
        axes=tuple(names),
        origin=origin,
        spacing=np.asarray(steps, dtype=np.float64),
        index=index,
        field=field,
        values=e.copy(),
        u=u,
        shear_stress=shear,
        bulk_pressure=bulk,
        charges=charges,
    )


def from_ccake(
    path: str | Path,
    dimension: int,
    tau0: float,
    field: str = "energy_density",
    energy_cutoff: float = 0.0,
    buffer: BufferSpec = BufferSpec(),
) -> ExternalInitialState:
    """Particles of a CCAKE or ICCING file for a (2+1)D / (3+1)D Milne run at ``tau0``."""
    return cells_to_particles(ccake_cells(read_ccake(path), dimension, tau0, field), energy_cutoff, buffer)
