"""Pre-equilibrium free streaming of a (2+1)D profile from tau = 0+ to tau_fs, then Landau matching.

Massless, boost-invariant particles that stream freely in the transverse plane from tau = 0+
carry (Broniowski, Florkowski, Chojnacki, Kisiel, PRC 80, 034902 (2009), Eq. (10); Liu, Shen,
Heinz, PRC 91, 064906 (2015), Eqs. (7)-(13))::

    T^{mu nu}(tau, x) = (1/tau) <p^mu p^nu f0(x - tau p_hat)>_phi,   p = (1, cos phi, sin phi, 0),

the angular average over the circle of radius tau around x of the initial profile
``f0 = tau e |_{tau=0+}`` = dE/(deta d^2x) [GeV/fm^2]; T^{eta eta} = 0 (no longitudinal pressure)
and T^mu_mu = 0. The `freestream` package (Duke-QCD, https://github.com/Duke-QCD/freestream)
evaluates the averages on the grid and the Landau matching T^mu_nu u^nu = e u^mu; this module
completes the tensor with pi^{eta eta} = -(e/3) (from T^{eta eta} = 0), takes the bulk pressure
Pi = e/3 - P_eq(e) with the run's equation of state (zero for a conformal EoS, non-zero for the
lattice EoS) and returns the cells (e, u^x, u^y, pi^{mu nu} in the engine's tetrad layout, Pi).
The closed form for a Gaussian profile is in docs/initial_conditions.md ("Free streaming").

Conserved charges stream with the same massless particles: a profile n0 = dN_X/(deta d^2x) at
tau = 0+ [1/fm^2] gives the current N^mu(tau, x) = (1/tau) <p^mu n0(x - tau p_hat)>_phi, the
same angular average as T^{tau tau} (:func:`streamed_density`, bilinear interpolation, which keeps
each net charge exactly). The particles carry n = N^tau/u^tau in the Landau frame of T^{mu nu}: the lab density N^tau is
kept (each net charge exactly), the diffusion current N^mu - n u^mu is not (the hydro's currents
start at zero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .cells import SHEAR_COLUMNS
from .state import FloatArray, InitialConditionError

__all__ = ["FreeStreamed", "free_stream", "free_stream_lattice", "equilibrium_pressure"]

#: Columns of the engine's N x 10 shear-stress layout, by (mu, nu) of the (tau, x, y) block.
_COLUMN = {name: i for i, name in enumerate(SHEAR_COLUMNS)}
_PAIRS = {(0, 0): "tautau", (0, 1): "taux", (0, 2): "tauy", (1, 1): "xx", (1, 2): "xy", (2, 2): "yy"}


@dataclass(frozen=True)
class FreeStreamed:
    """Landau-matched fields on the grid (``[iy, ix]`` like the input), at tau = tau_fs.

    energy_density [GeV/fm^3], u (..., 2: u^x, u^y), shear_stress (..., 10; columns
    :data:`SHEAR_COLUMNS`, GeV/fm^3), bulk_pressure [GeV/fm^3], Tuv (..., 3, 3) in (tau, x, y).
    """

    tau_fs: float
    energy_density: FloatArray
    u: FloatArray
    shear_stress: FloatArray
    bulk_pressure: FloatArray
    Tuv: FloatArray
    #: rest-frame n_B, n_S, n_Q [1/fm^3] (..., 3) carried by the particles (N^tau/u^tau), or None
    charges: FloatArray | None = None


def equilibrium_pressure(eos_cfg: Any) -> Callable[[FloatArray], FloatArray]:
    """P_eq(e) at mu = 0 [GeV/fm^3] of a run's ``eos`` section (the engine's EoS objects; the
    closed-form conformal and constant_cs2 cases follow from p = c T^4, p ∝ T^(1 + 1/cs2))."""
    kind = str(eos_cfg.type)
    if kind == "constant_cs2":
        cs2 = float(eos_cfg.cs2)
        return lambda e: cs2 * np.asarray(e, dtype=np.float64)
    from ..eos import engine_eos

    eos = engine_eos(eos_cfg, charged=False)
    if eos is None:  # the engine's closed-form conformal EoS: e = 3p
        return lambda e: np.asarray(e, dtype=np.float64) / 3.0

    def pressure(e: FloatArray) -> FloatArray:
        e = np.asarray(e, dtype=np.float64)
        out = np.zeros_like(e)
        live = e > 0.0
        if np.any(live):
            z = np.zeros(int(live.sum()))
            inv = eos.from_densities(e[live], z, z, z)
            bad = np.asarray(inv["status"]) != 0
            if np.any(bad):
                first = float(e[live][np.argmax(bad)])
                raise InitialConditionError(
                    "relsph: initial_conditions.free_streaming: the equation of state cannot invert "
                    f"e = {first:.6g} GeV/fm^3 at mu = 0 ({int(bad.sum())} cells) for the bulk pressure"
                )
            out[live] = np.asarray(inv["pressure"])
        return out

    return pressure


def free_stream(
    profile: FloatArray,
    half_width: float,
    tau_fs: float,
    pressure: Callable[[FloatArray], FloatArray],
    source: str = "grid",
    charges: FloatArray | None = None,
) -> FreeStreamed:
    """Free-stream ``profile[iy, ix]`` = dE/(deta d^2x) at tau = 0+ [GeV/fm^2] on the square
    grid of cells of side ``2 half_width / N`` centred on the origin (``half_width`` is the outer
    edge of the outermost cell, TRENTo's N step / 2) to ``tau_fs`` [fm/c]; Landau matching with
    ``pressure`` = P_eq(e) for the bulk pressure. ``charges[iy, ix, X]`` = dN_X/(deta d^2x) at
    tau = 0+ [1/fm^2] (X = B, S, Q) stream along and are matched as n = N^tau/u^tau."""
    if not (np.isfinite(tau_fs) and tau_fs > 0.0):
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming.tau_fs: must be a number > 0 fm/c, got {tau_fs!r}"
        )
    profile = np.asarray(profile, dtype=np.float64)
    if profile.ndim != 2 or profile.shape[0] != profile.shape[1] or profile.shape[0] < 4:
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming: {source}: free streaming needs a square "
            f"N x N grid (N >= 4) centred on x = y = 0, got shape {profile.shape}"
        )
    if tau_fs >= half_width:
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming.tau_fs: {tau_fs:g} fm/c is not smaller than "
            f"the grid's half-width {half_width:g} fm ({source}): the particles would stream off the grid"
        )
    import freestream

    fs = freestream.FreeStreamer(profile, float(half_width), float(tau_fs))
    e = np.asarray(fs.energy_density(), dtype=np.float64)
    umu = np.asarray(fs.flow_velocity(), dtype=np.float64)
    pi3 = np.asarray(fs.shear_tensor(), dtype=np.float64)
    e = np.where(e > 0.0, e, 0.0)  # freestream leaves empty or non-timelike cells at e = 0
    # Pi = P_total - P_eq(e) with P_total = -(1/3) Delta_{mu nu} T^{mu nu} (freestream's total
    # pressure; e/3 up to the quadrature, since T^mu_mu = 0); T^{eta eta} = 0 makes the
    # longitudinal eigenvalue of pi equal to -(P_eq + Pi) = -P_total.
    bulk = np.asarray(fs.bulk_pressure(eos=pressure), dtype=np.float64)
    p_total = bulk + pressure(e)
    shear = np.zeros(e.shape + (10,))
    for (mu, nu), name in _PAIRS.items():
        shear[..., _COLUMN[name]] = pi3[..., mu, nu]
    shear[..., _COLUMN["etaeta"]] = -p_total
    empty = e <= 0.0
    shear[empty] = 0.0
    bulk = np.where(empty, 0.0, bulk)
    u = np.where(empty[..., None], 0.0, umu[..., 1:3])
    rest_charges = None
    if charges is not None:
        u_tau = np.sqrt(1.0 + np.sum(u * u, axis=-1))
        rest_charges = np.zeros(e.shape + (3,))
        for X in range(3):
            lab = streamed_density(np.asarray(charges[..., X], dtype=np.float64), 2.0 * half_width / profile.shape[0], tau_fs)
            rest_charges[..., X] = lab / u_tau  # (where e = 0, u = 0: the cutoff's charge check sees it)
    return FreeStreamed(float(tau_fs), e, u, shear, bulk, np.asarray(fs.Tuv(), dtype=np.float64), rest_charges)


def _cubic_convolution_weights(t: float) -> tuple[float, float, float, float]:
    """Keys' cubic convolution weights (a = -1/2; Keys, IEEE Trans. ASSP 29, 1153 (1981), Eq. (15))
    of the grid points at offsets -1, 0, 1, 2 for a point at fraction t in [0, 1] between 0 and 1:
    they sum to one for every t and reproduce quadratics (third-order accurate)."""
    def w(d: float) -> float:
        d = abs(d)
        return 1.5 * d**3 - 2.5 * d**2 + 1.0 if d <= 1.0 else -0.5 * d**3 + 2.5 * d**2 - 4.0 * d + 2.0 if d < 2.0 else 0.0
    return w(1.0 + t), w(t), w(1.0 - t), w(2.0 - t)


def streamed_density(profile: FloatArray, step: float, tau: float) -> FloatArray:
    """N^tau(tau, x) = (1/tau) <n0(x - tau n_phi)>_phi of a density profile ``profile[iy, ix]`` =
    dN/(deta d^2x) at tau = 0+ [1/fm^2] on a grid of ``step`` [fm], any sign, zero outside the grid.
    Every cell is shifted by the same tau n_phi, so with a cubic convolution interpolation (weights
    that sum to one, :func:`_cubic_convolution_weights`) each shifted copy is 16 integer-shifted
    copies with fixed weights, and the sum over the grid -- the net charge tau sum N^tau = sum n0
    -- is kept exactly while the circle stays inside the grid (the freestream package's cubic
    splines, clipped at zero, are meant for energy and do not keep a signed charge). The angle
    average is the trapezoid rule on points about a quarter cell apart on the circle."""
    profile = np.asarray(profile, dtype=np.float64)
    ny, nx = profile.shape
    points = max(64, int(np.ceil(2.0 * np.pi * tau / step * 4.0)))
    out = np.zeros_like(profile)

    def shifted(a: int, b: int) -> FloatArray:
        """S[iy, ix] = profile[iy - b, ix - a], zero where that lies outside."""
        res = np.zeros_like(profile)
        if abs(a) >= nx or abs(b) >= ny:
            return res
        res[max(b, 0):ny + min(b, 0), max(a, 0):nx + min(a, 0)] = profile[max(-b, 0):ny - max(b, 0), max(-a, 0):nx - max(a, 0)]
        return res

    for phi in np.arange(points) * (2.0 * np.pi / points):
        # the source of cell (ix, iy) sits at (ix - dx, iy - dy) = (ix - fx - 1 + (1 - tx), ...)
        dx, dy = tau * np.cos(phi) / step, tau * np.sin(phi) / step
        fx, fy = int(np.floor(dx)), int(np.floor(dy))
        # source index ix - dx = (ix - fx - 1) + t, t = 1 - (dx - fx) in (0, 1]: grid points at
        # offsets -1..2 from ix - fx - 1 (an integer shift, t = 1, has the weights (0, 0, 1, 0))
        wx = _cubic_convolution_weights(1.0 - (dx - fx))
        wy = _cubic_convolution_weights(1.0 - (dy - fy))
        for i, weight_x in enumerate(wx):
            for j, weight_y in enumerate(wy):
                if weight_x * weight_y != 0.0:
                    out += weight_x * weight_y * shifted(fx + 1 - (i - 1), fy + 1 - (j - 1))
    return out / (points * tau)


def free_stream_lattice(cells: Any, tau_fs: float, pressure: Callable[[FloatArray], FloatArray]) -> Any:
    """Free-stream the cells of any (x, y) lattice file (``type: file`` grids, ICCING files), values
    = dE/(deta d^2x) at tau = 0+ [GeV/fm^2] and charge densities dN/(deta d^2x) [1/fm^2], to
    ``tau_fs`` and Landau-match them. The freestream
    package works on a square grid centred on x = y = 0, so the cells are placed on the smallest
    such grid of the file's step that holds them and every cell within tau_fs + 2 steps of them
    (no energy streams off it); the result is a :class:`relsph.ic.cells.CellData` over that whole
    grid (the energy cutoff then drops the cells the energy did not reach). A lattice with
    different x and y steps, or whose cell centres are not on such a centred grid, is a one-line
    error naming the file."""
    from .cells import CellData, file_error

    source = cells.source
    if tuple(cells.axes) != ("x", "y"):
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming: {source}: free streaming is (2+1)D (x, y "
            f"grids); this grid has axes {', '.join(cells.axes)}"
        )
    if cells.field != "energy_density":
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming: {source}: needs the energy density (dE/deta d^2x "
            f"at tau = 0+), the file gives {cells.field}"
        )
    step = float(cells.spacing[0])
    if not np.isclose(float(cells.spacing[1]), step, rtol=1e-9, atol=0.0):
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming: {source}: needs equal x and y steps (square "
            f"cells), got {step:g} and {float(cells.spacing[1]):g} fm"
        )
    if np.any(np.asarray(cells.u) != 0.0):
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming: {source}: the grid has a flow velocity; free "
            "streaming starts from a profile at rest at tau = 0+"
        )
    # cell centres in units of the step: all integers or all half-integers for a centred grid
    centres = np.asarray(cells.origin, dtype=np.float64)[None, :] / step + np.asarray(cells.index, dtype=np.float64)
    frac = np.round(2.0 * centres[0]) / 2.0 % 1.0  # 0 or 0.5
    if not (np.allclose(centres, np.round(centres - frac) + frac, rtol=0.0, atol=1e-6)):
        raise InitialConditionError(
            f"relsph: initial_conditions.free_streaming: {source}: the cell centres (first at x = "
            f"{cells.origin[0]:g}, y = {cells.origin[1]:g} fm, step {step:g} fm) are not on a square grid "
            "centred on x = y = 0, which free streaming needs"
        )
    margin = math.ceil(tau_fs / step) + 2
    reach = float(np.max(np.abs(centres))) + margin  # half-width in steps, minus half a cell
    n = int(round(2.0 * reach + 1.0))
    k = np.round(centres + reach).astype(np.int64)  # (ix, iy) on the centred grid
    profile = np.zeros((n, n))
    profile[k[:, 1], k[:, 0]] = np.asarray(cells.values, dtype=np.float64)
    charge_profile = None
    if cells.charges is not None:
        charge_profile = np.zeros((n, n, 3))
        charge_profile[k[:, 1], k[:, 0]] = np.asarray(cells.charges, dtype=np.float64)
    fs = free_stream(profile, 0.5 * n * step, tau_fs, pressure, source, charge_profile)
    rows, cols = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    iy, ix = rows.ravel(), cols.ravel()
    return CellData(
        source=source,
        axes=("x", "y"),
        origin=np.array([-reach * step, -reach * step]),
        spacing=np.array([step, step]),
        index=np.stack([ix, iy], axis=1),
        field="energy_density",
        values=fs.energy_density[iy, ix],
        u=fs.u[iy, ix],
        shear_stress=fs.shear_stress[iy, ix],
        bulk_pressure=fs.bulk_pressure[iy, ix],
        charges=None if fs.charges is None else fs.charges[iy, ix],
    )
