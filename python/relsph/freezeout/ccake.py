"""Export to (and import from) CCAKE's ``freeze_out.dat``.

CCAKE (``Output<D>::print_freeze_out`` in src/output.cpp, quantities from
``FreezeOut<D>::bsqsvinterpolate`` in include/freeze_out.h) writes one line per frozen-out SPH
particle, space separated. Three layouts exist (docs/freezeout.md gives the commits read):

- ``current`` (default): a first line ``# B S Q`` (the run's total net charges), then 40
  ((2+1)D) or 45 ((3+1)D) columns: the 24/29 below, then rho_B, rho_S, rho_Q, the diffusion
  currents q_B^mu, q_S^mu, q_Q^mu (4 components each, also in (2+1)D) and eos_type;
- ``bqssampler``: the same header and columns without the last one (39/44): what
  BQSSampler's ``Surface::read_data`` reads, token by token, at the commit checked;
- ``2025``: no header, 24/29 columns.

The first 29 columns for D = 3:

====  ================  ====================================================================
col   CCAKE name        quantity (units in the file)
====  ================  ====================================================================
0     divEener          n_tau: unit normal covector n_mu = -(d_mu e)/|d e|, time component
1-3   divE              n_x, n_y, n_eta (covariant, coordinate basis)
4     gsub              u^tau
5-7   uout              u^x, u^y, u^eta (contravariant, coordinate basis: u^eta in 1/fm)
8     swsub             u^mu d sigma_mu = nu/sigma, the element's rest-frame volume (fm^3)
9     bulksub           Pi (1/fm^4)
10-16 shearsub ...      pi^tautau, pi^xx, pi^yy, pi^etaeta, pi^xy, pi^xeta, pi^yeta
                        (coordinate basis, 1/fm^4 times the fm^-1 / fm^-2 of the eta indices)
17    tlist             tau (fm)
18-20 rsub              x, y (fm), eta_s
21    sFO               s T^3 with T in GeV (CCAKE multiplies s by (T hbarc)^3)
22    Efluc             e (1/fm^4)
23    Tfluc             T (GeV)
24-26 mu{B,S,Q}fluc     mu_B, mu_S, mu_Q (1/fm)
27    wfzfluc           w = e + P (1/fm^4)
28    cs2fzfluc         c_s^2
====  ================  ====================================================================

For D = 2 (24 columns) the eta entries are dropped: n_tau, n_x, n_y, u^tau, u^x, u^y, swsub,
Pi, pi^tautau, pi^xx, pi^yy, pi^etaeta, pi^xy, tau, x, y, sFO, e, T, mu_B, mu_S, mu_Q, w, c_s^2.
Cartesian runs use the same columns with (t, x, y, z). The ``current`` columns after c_s^2:
rho{B,S,Q}fluc (1/fm^3), diffout(X, mu) for X = B, S, Q and mu = tau, x, y, eta (contravariant,
coordinate basis: q^eta = tetrad component / tau; 1/fm^3), eos_type (CCAKE's codes: 0 table,
1 tanh_conformal, 2 conformal, 3 conformal_diagonal).

A reader rebuilds d sigma_mu = n_mu swsub / (u^nu n_nu) (BQSSampler ``Surface::read_data``),
so relsph writes n_mu = d sigma_mu / |d sigma| and swsub = u.d sigma; this gives back
d sigma_mu exactly. pi^{tau i} are not in the file; :func:`read_ccake` rebuilds them from
u_mu pi^{mu nu} = 0 (exact for a transverse pi).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from relsph.units import HBARC
from relsph.freezeout.surface import (
    FreezeoutError,
    Surface,
    canonical_units,
    tensor_to_triangle,
)

__all__ = [
    "CCAKE_LAYOUTS",
    "CCAKE_EOS_CODES",
    "CcakeExtras",
    "ccake_columns",
    "to_ccake_array",
    "from_ccake_array",
    "write_ccake",
    "read_ccake",
]

#: the layouts :func:`write_ccake` writes (module docstring); the first is the default
CCAKE_LAYOUTS = ("current", "bqssampler", "2025")

#: CCAKE's eos_type codes (``Output::print_system_state_to_HDF``'s map) for relsph's families;
#: constant_cs2 has no CCAKE counterpart and is written as -1
CCAKE_EOS_CODES = {"lattice": 0, "tanh_conformal": 1, "conformal": 2, "conformal_diagonal": 3,
                   "constant_cs2": -1}

_CHARGES = ("B", "S", "Q")
_DIFF_AXES = ("tau", "x", "y", "eta")


@dataclass
class CcakeExtras:
    """What a ``freeze_out.dat`` holds beyond the :class:`Surface`: the layout, the header's
    total charges (B, S, Q; None without a header), densities N×3 [1/fm^3], diffusion N×3×4
    (tetrad components, 1/fm^3) and eos_type codes (None where the layout has no such column)."""

    layout: str
    totals: np.ndarray | None
    densities: np.ndarray | None
    diffusion: np.ndarray | None
    eos_type: np.ndarray | None


def _check_layout(layout: str) -> str:
    if layout not in CCAKE_LAYOUTS:
        raise FreezeoutError(f"unknown CCAKE layout {layout!r}; one of {', '.join(CCAKE_LAYOUTS)}")
    return layout


def ccake_columns(dimension: int, layout: str = "current") -> list[str]:
    """Names of the columns of a D = ``dimension`` (2 or 3) freeze_out.dat in ``layout``."""
    if dimension not in (2, 3):
        raise FreezeoutError(f"CCAKE freeze_out.dat is (2+1)D or (3+1)D, not ({dimension}+1)D")
    _check_layout(layout)
    sp = ["x", "y", "eta"][:dimension]
    cols = ["n_tau"] + [f"n_{a}" for a in sp] + ["u^tau"] + [f"u^{a}" for a in sp]
    cols += ["u.dsigma", "Pi", "pi^tautau", "pi^xx", "pi^yy", "pi^etaeta", "pi^xy"]
    if dimension == 3:
        cols += ["pi^xeta", "pi^yeta"]
    cols += ["tau"] + sp + ["s*T^3", "e", "T", "mu_B", "mu_S", "mu_Q", "w", "cs2"]
    if layout != "2025":
        cols += [f"rho_{X}" for X in _CHARGES]
        cols += [f"q_{X}^{a}" for X in _CHARGES for a in _DIFF_AXES]
    if layout == "current":
        cols += ["eos_type"]
    return cols


#: number of columns -> (dimension, layout)
_WIDTHS = {len(ccake_columns(d, lay)): (d, lay) for d in (2, 3) for lay in CCAKE_LAYOUTS}


def _check(surface: Surface) -> None:
    if surface.dimension not in (2, 3):
        raise FreezeoutError(
            f"CCAKE freeze_out.dat is (2+1)D or (3+1)D, not ({surface.dimension}+1)D"
        )


def to_ccake_array(
    surface: Surface,
    *,
    sound_speed_squared: float | np.ndarray | None = None,
    layout: str = "current",
    densities: np.ndarray | None = None,
    diffusion: np.ndarray | None = None,
    eos_type: int | np.ndarray | str | None = None,
) -> np.ndarray:
    """The freeze_out.dat columns (file units) of ``surface`` in ``layout`` (N×40/45,
    N×39/44 or N×24/29).

    ``sound_speed_squared``: c_s^2 column; default P/e, exact for relsph's uncharged conformal
    and constant-c_s^2 EoS (pass the run's values otherwise: :func:`relsph.freezeout.load_run`).
    ``densities``: N×3 n_B, n_S, n_Q [1/fm^3] (default 0); the sFO column is
    s T^3 = (e + P - mu.n) T^2. ``diffusion``: N×3×4 q_X^mu, tetrad components [1/fm^3]
    (default: the surface's ``diffusion_current``, 0 without one). ``eos_type``: a family name, a code or one per element (default: conformal).
    """
    _check(surface)
    _check_layout(layout)
    d = surface.dimension
    n = len(surface)
    milne = surface.coordinates == "milne"
    tau = surface.position[:, 0]
    coord = np.ones(n) if not milne else tau  # coordinate eta component = tetrad / tau
    dens = np.zeros((n, 3)) if densities is None else np.asarray(densities, float).reshape(n, 3)
    ds_t = surface.tetrad_dsigma()
    norm2 = ds_t[:, 0] ** 2 - (ds_t[:, 1:] ** 2).sum(axis=1)
    scale = np.sqrt(np.abs(norm2))
    biggest = np.abs(ds_t).max(axis=1) if n else np.zeros(0)
    if n and (biggest == 0).any():
        row = int(np.argmax(biggest == 0))
        raise FreezeoutError(f"element {row} has d sigma = 0")
    scale = np.where(scale > 1e-12 * biggest, scale, biggest)
    ds = surface.dsigma  # coordinate components (eta: coordinate ds_eta)
    n_cov = ds / scale[:, None]
    udsigma = surface.u_dot_dsigma()
    if n and (udsigma == 0).any():
        row = int(np.argmax(udsigma == 0))
        raise FreezeoutError(f"element {row} has u.d sigma = 0: CCAKE's normal-plus-volume form "
                             "cannot represent it")
    u_coord = surface.u.copy()
    u_coord[:, 3] = surface.u[:, 3] / coord
    pi = surface.shear_stress / HBARC  # tetrad, 1/fm^4
    # tetrad -> coordinate basis: one 1/tau per eta index
    pi_etaeta = pi[:, 9] / coord**2
    pi_xeta = pi[:, 6] / coord
    pi_yeta = pi[:, 8] / coord

    e_fm = surface.energy_density / HBARC
    w_fm = (surface.energy_density + surface.pressure) / HBARC
    T = surface.temperature
    mu_n = np.einsum("ij,ij->i", surface.chemical_potential, dens)  # GeV/fm^3
    sT3 = (surface.energy_density + surface.pressure - mu_n) * T**2
    if sound_speed_squared is None:
        cs2 = surface.pressure / surface.energy_density
    else:
        cs2 = np.broadcast_to(np.asarray(sound_speed_squared, dtype=np.float64), (n,))

    idx = [0, 1, 2, 3][: d + 1]
    bulk = surface.bulk_pressure / HBARC
    cols = [n_cov[:, idx], u_coord[:, idx], udsigma[:, None], bulk[:, None],
            pi[:, [0, 4, 7]], pi_etaeta[:, None], pi[:, [5]]]
    if d == 3:
        cols += [pi_xeta[:, None], pi_yeta[:, None]]
    cols += [surface.position[:, idx], sT3[:, None], e_fm[:, None], T[:, None],
             surface.chemical_potential / HBARC, w_fm[:, None], cs2[:, None]]
    if layout != "2025":
        q = (surface.diffusion().copy() if diffusion is None
             else np.array(diffusion, float).reshape(n, 3, 4))
        q[:, :, 3] = q[:, :, 3] / coord[:, None]  # tetrad -> coordinate q^eta
        cols += [dens, q.reshape(n, 12)]
    if layout == "current":
        cols += [_eos_codes(eos_type, n)[:, None]]
    out = np.concatenate(cols, axis=1) if n else np.zeros((0, len(ccake_columns(d, layout))))
    return out


def _eos_codes(eos_type: int | np.ndarray | str | None, n: int) -> np.ndarray:
    if eos_type is None:
        eos_type = "conformal"
    arr = np.asarray(eos_type, dtype=object).reshape(-1)
    out = np.empty(arr.size)
    for k, v in enumerate(arr):
        if isinstance(v, str):
            if v not in CCAKE_EOS_CODES:
                raise FreezeoutError(f"eos_type {v!r} has no CCAKE code; one of "
                                     f"{', '.join(CCAKE_EOS_CODES)}")
            out[k] = CCAKE_EOS_CODES[v]
        else:
            out[k] = float(v)
    return np.broadcast_to(out, (n,)).astype(np.float64) if out.size == 1 else out.reshape(n)


def from_ccake_array(
    data: np.ndarray,
    *,
    coordinates: str = "milne",
    criterion: str = "temperature",
    value: float | None = None,
) -> Surface:
    """Surface from a freeze_out.dat array in any layout (its width says which: 24/29,
    39/44 or 40/45 columns for (2+1)D/(3+1)D; the columns after c_s^2 are not part of the
    surface, see :func:`read_ccake`).

    CCAKE files carry no freeze-out criterion: ``criterion`` names it and ``value`` defaults
    to the median T (``temperature``) or e (``energy_density``) of the elements. Non-zero
    diffusion columns (layouts ``current``, ``bqssampler``) become the surface's
    ``diffusion_current`` (tetrad: q^eta times tau); all-zero ones give a surface without.
    """
    data = np.asarray(data, dtype=np.float64)
    ncol = data.shape[1] if data.ndim == 2 else -1
    if ncol not in _WIDTHS:
        widths = ", ".join(str(w) for w in sorted(_WIDTHS))
        raise FreezeoutError(f"a CCAKE freeze_out.dat has {widths} columns ((2+1)D / (3+1)D "
                             f"in the layouts {', '.join(CCAKE_LAYOUTS)}), got {ncol}")
    d = _WIDTHS[ncol][0]
    n = data.shape[0]
    milne = coordinates == "milne"
    c = 0
    n_cov = np.zeros((n, 4))
    n_cov[:, : d + 1] = data[:, c: c + d + 1]
    c += d + 1
    u_coord = np.zeros((n, 4))
    u_coord[:, : d + 1] = data[:, c: c + d + 1]
    c += d + 1
    udsigma = data[:, c]
    bulk = data[:, c + 1] * HBARC
    pitt, pixx, piyy, pietaeta, pixy = (data[:, c + 2 + k] for k in range(5))
    c += 7
    pixeta = piyeta = np.zeros(n)
    if d == 3:
        pixeta, piyeta = data[:, c], data[:, c + 1]
        c += 2
    position = np.zeros((n, 4))
    position[:, : d + 1] = data[:, c: c + d + 1]
    c += d + 1
    c += 1  # s T^3: not part of the surface (recomputable)
    e = data[:, c] * HBARC
    T = data[:, c + 1]
    mu = data[:, c + 2: c + 5] * HBARC
    w = data[:, c + 5] * HBARC

    tau = position[:, 0]
    coord = tau if milne else np.ones(n)
    u = u_coord.copy()
    u[:, 3] = u_coord[:, 3] * coord
    u_dot_n = np.einsum("ij,ij->i", u_coord, n_cov)
    with np.errstate(divide="ignore", invalid="ignore"):
        dsigma = n_cov * (udsigma / u_dot_n)[:, None]

    tensor = np.zeros((n, 4, 4))
    spatial = {(1, 1): pixx, (2, 2): piyy, (3, 3): pietaeta * coord**2, (1, 2): pixy,
               (1, 3): pixeta * coord, (2, 3): piyeta * coord}
    for (a, b), val in spatial.items():
        tensor[:, a, b] = tensor[:, b, a] = val
    tensor[:, 0, 0] = pitt
    # u_mu pi^{mu i} = 0 in the tetrad: pi^{tau i} = pi^{ij} u^j / u^tau
    pti = np.einsum("nij,nj->ni", tensor[:, 1:, 1:], u[:, 1:]) / u[:, :1]
    tensor[:, 0, 1:] = pti
    tensor[:, 1:, 0] = pti
    diffusion = None
    if _WIDTHS[ncol][1] != "2025":
        base = len(ccake_columns(d, "2025")) + 3
        q = data[:, base: base + 12].reshape(n, 3, 4).copy()
        if q.any():
            q[:, :, 3] *= coord[:, None]  # coordinate -> tetrad q^eta
            diffusion = q.reshape(n, 12)
    surf = Surface(
        coordinates=coordinates,
        dimension=d,
        criterion=criterion,
        value=(float(np.median(T if criterion == "temperature" else e)) if value is None and n
               else (1.0 if value is None else value)),
        position=position,
        dsigma=dsigma,
        u=u,
        temperature=T,
        chemical_potential=mu,
        energy_density=e,
        pressure=w - e,
        shear_stress=tensor_to_triangle(tensor * HBARC),
        bulk_pressure=bulk,
        diffusion_current=diffusion,
        units=canonical_units(coordinates),
    )
    return surf


def _extras(data: np.ndarray, layout: str, d: int, totals: np.ndarray | None,
            surface: Surface) -> CcakeExtras:
    if layout == "2025":
        return CcakeExtras(layout, totals, None, None, None)
    base = len(ccake_columns(d, "2025"))
    n = data.shape[0]
    dens = data[:, base: base + 3].copy()
    q = data[:, base + 3: base + 15].reshape(n, 3, 4).copy()
    if surface.coordinates == "milne":
        q[:, :, 3] *= surface.position[:, 0][:, None]  # coordinate -> tetrad q^eta
    codes = data[:, base + 15].copy() if layout == "current" else None
    return CcakeExtras(layout, totals, dens, q, codes)


def write_ccake(
    surface: Surface,
    path: str | Path,
    *,
    layout: str = "current",
    sound_speed_squared: float | np.ndarray | None = None,
    densities: np.ndarray | None = None,
    diffusion: np.ndarray | None = None,
    eos_type: int | np.ndarray | str | None = None,
    totals: np.ndarray | tuple[float, float, float] | None = None,
) -> Path:
    """Write ``surface`` as a CCAKE ``freeze_out.dat`` text file in ``layout`` (module
    docstring; full double precision). ``current`` and ``bqssampler`` start with the header
    ``# B S Q``: ``totals`` (default: sum of n_X u.dsigma over the elements, 0 without
    ``densities``). The other keywords: :func:`to_ccake_array`."""
    arr = to_ccake_array(surface, sound_speed_squared=sound_speed_squared, layout=layout,
                         densities=densities, diffusion=diffusion, eos_type=eos_type)
    if totals is None:
        totals = (surface.u_dot_dsigma() @ np.asarray(densities, float).reshape(-1, 3)
                  if densities is not None and len(surface) else np.zeros(3))
    p = Path(path).expanduser()
    last_is_code = layout == "current"
    try:
        with open(p, "w", encoding="utf-8") as f:
            if layout != "2025":
                f.write("# " + " ".join(f"{float(x):.17g}" for x in totals) + "\n")
            for row in arr:
                text = [f"{x:.17g}" for x in row]
                if last_is_code:
                    text[-1] = str(int(row[-1]))
                f.write(" ".join(text) + "\n")
    except OSError as exc:
        raise FreezeoutError(f"cannot write {p}: {exc}") from None
    return p


def read_ccake(
    path: str | Path,
    *,
    coordinates: str = "milne",
    criterion: str = "temperature",
    value: float | None = None,
    extras: bool = False,
) -> Surface | tuple[Surface, CcakeExtras]:
    """Read a CCAKE ``freeze_out.dat`` in any of the three layouts into a :class:`Surface`
    (see :func:`from_ccake_array`); with ``extras=True`` also a :class:`CcakeExtras` (layout,
    header totals, densities, diffusion, eos_type).

    Lines starting with ``#`` are comments; the first one with three numbers is the
    ``# B S Q`` header. ``coordinates``: ``milne`` (CCAKE's ``hyperbolic``) or ``cartesian``
    — the file does not say which.
    """
    p = Path(path).expanduser()
    if not p.is_file():
        raise FreezeoutError(f"file not found: {p}")
    rows: list[list[float]] = []
    width = None
    totals: np.ndarray | None = None
    with open(p, encoding="utf-8") as f:
        for lineno, line in enumerate(f, start=1):
            if line.lstrip().startswith("#"):
                if totals is None and not rows:
                    try:
                        vals = [float(x) for x in line.lstrip()[1:].split()]
                    except ValueError:
                        vals = []
                    if len(vals) == 3:
                        totals = np.array(vals)
                continue
            fields = line.split()
            if not fields:
                continue
            try:
                row = [float(x) for x in fields]
            except ValueError:
                raise FreezeoutError(f"{p}: line {lineno}: not a number in {line.strip()[:60]!r}"
                                     ) from None
            if width is None:
                width = len(row)
            elif len(row) != width:
                raise FreezeoutError(f"{p}: line {lineno}: {len(row)} columns, the first line "
                                     f"has {width}")
            rows.append(row)
    if not rows:
        raise FreezeoutError(f"{p}: empty file (no surface elements)")
    data = np.array(rows)
    try:
        surf = from_ccake_array(data, coordinates=coordinates, criterion=criterion,
                                value=value)
    except FreezeoutError as exc:
        raise FreezeoutError(f"{p}: {str(exc).removeprefix('relsph: freezeout: ')}") from None
    surf.path = str(p)
    if not extras:
        return surf
    d, layout = _WIDTHS[data.shape[1]]
    if layout != "2025" and totals is None:
        raise FreezeoutError(f"{p}: {data.shape[1]} columns ({layout} layout) but no '# B S Q' "
                             "header line")
    return surf, _extras(data, layout, d, totals, surf)
