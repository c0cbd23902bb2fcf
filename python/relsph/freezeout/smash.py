"""Export to (and import from) the surface file of the SMASH-vHLLE hadron sampler.

The sampler (smash-transport/smash-hadron-sampler, ``gen::load`` in src/gen.cpp; the commits
read are in docs/freezeout.md) reads one element per line, whitespace separated, 27 numbers in
this order (it reads no more from a line, so longer lines are fine):

====  ======================================  ==============================================
col   quantity                                units
====  ======================================  ==============================================
0-3   tau, x, y, eta_s                        fm, fm, fm, 1
4-7   d sigma_mu, covariant, Cartesian         fm^3
      (t, x, y, z) components at the element
8-11  u^t, u^x, u^y, u^z (Cartesian)          1
12    T                                       GeV
13-15 mu_B, mu_Q, mu_S (note the order)       GeV
16-25 pi^{mu nu} (Cartesian, contravariant)   GeV/fm^3
      in the sampler's index44 order: tt, tx, xx, ty, xy, yy, tz, xz, yz, zz
26    Pi                                      GeV/fm^3
====  ======================================  ==============================================

The sampler contracts d sigma_mu u^mu and p^mu d sigma_mu with the flat metric, boosts
d sigma and pi to the rest frame with v = u^i/u^t, and places each particle at
(tau cosh(eta_s + d), x, y, tau sinh(eta_s + d)) with d uniform in +-deta/2, deta = 0.05
(fixed in src/params.cpp), boosting its momentum by the same d. So the file holds Cartesian
(lab) components at each element's eta_s, and a boost-invariant (2+1)D relsph surface (per unit
eta_s) is written as copies at eta_s = -eta_max + (k + 1/2) deta, k = 0..K-1, each with
d sigma times deta: the sampler then covers |eta_s| < eta_max evenly.

The sampler's configuration file (``config``: ``surface_file``, ``output_dir``,
``number_of_events``, ``shear``, ``bulk``, ``ecrit``, ``cs2``,
``ratio_pressure_energydensity``) is written next to the surface.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from relsph.freezeout.coordinates import cartesian_to_milne, milne_to_cartesian
from relsph.freezeout.surface import FreezeoutError, Surface, canonical_units, tensor_to_triangle

__all__ = ["SMASH_COLUMNS", "SAMPLER_DETA", "to_smash_array", "write_smash", "read_smash"]

#: eta_s smearing width of the sampler (src/params.cpp ``deta``)
SAMPLER_DETA = 0.05

#: (mu, nu) of the sampler's 10 pi columns (index44: j(j+1)/2 + i for i <= j)
_INDEX44 = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2), (0, 3), (1, 3), (2, 3), (3, 3)]
_AXES = "txyz"

SMASH_COLUMNS: tuple[str, ...] = (
    ("tau", "x", "y", "eta", "dsigma_t", "dsigma_x", "dsigma_y", "dsigma_z",
     "u^t", "u^x", "u^y", "u^z", "T", "mu_B", "mu_Q", "mu_S")
    + tuple(f"pi^{_AXES[a]}{_AXES[b]}" for a, b in _INDEX44)
    + ("Pi",)
)

SURFACE_FILE = "freezeout.dat"
CONFIG_FILE = "config"


def _slices(surface: Surface, eta_max: float) -> Surface:
    """A (2+1)D boost-invariant surface as K eta_s slices of width SAMPLER_DETA (a (3+1)D
    Milne surface)."""
    if not eta_max > 0:
        raise FreezeoutError(f"eta_max must be > 0, got {eta_max}")
    k = max(1, int(round(2.0 * eta_max / SAMPLER_DETA)))
    eta = -eta_max + (np.arange(k) + 0.5) * (2.0 * eta_max / k)
    width = 2.0 * eta_max / k
    n = len(surface)
    rep = np.repeat(np.arange(n), k)
    position = surface.position[rep].copy()
    position[:, 3] = np.tile(eta, n)
    dsigma = surface.dsigma[rep] * width
    return surface.replace(dimension=3, position=position, dsigma=dsigma, u=surface.u[rep],
                           temperature=surface.temperature[rep],
                           chemical_potential=surface.chemical_potential[rep],
                           energy_density=surface.energy_density[rep],
                           pressure=surface.pressure[rep],
                           shear_stress=surface.shear_stress[rep],
                           bulk_pressure=surface.bulk_pressure[rep],
                           diffusion_current=(None if surface.diffusion_current is None
                                              else surface.diffusion_current[rep]))


def to_smash_array(surface: Surface, *, eta_max: float = 0.5) -> np.ndarray:
    """N×27 array of the sampler's columns (module docstring). (3+1)D and (1+1)D Milne and
    (3+1)D Cartesian surfaces are written element by element; (2+1)D boost-invariant ones as
    eta_s slices covering |eta_s| < ``eta_max``. (1+1)D/(2+1)D Cartesian surfaces raise."""
    if surface.boost_invariant:
        surface = _slices(surface, eta_max)
    if surface.coordinates == "milne":
        milne = surface
        cart = milne_to_cartesian(surface)
    else:
        cart = surface
        milne = cartesian_to_milne(surface)  # raises for (1+1)D/(2+1)D Cartesian
    n = len(surface)
    out = np.zeros((n, len(SMASH_COLUMNS)))
    out[:, 0:4] = milne.position
    out[:, 4:8] = cart.dsigma
    out[:, 8:12] = cart.u
    out[:, 12] = cart.temperature
    mu = cart.chemical_potential
    out[:, 13], out[:, 14], out[:, 15] = mu[:, 0], mu[:, 2], mu[:, 1]
    pi = cart.shear_tensor()
    for c, (a, b) in enumerate(_INDEX44):
        out[:, 16 + c] = pi[:, a, b]
    out[:, 26] = cart.bulk_pressure
    return out


def write_smash(surface: Surface, directory: str | Path, *, eta_max: float = 0.5,
                number_of_events: int = 100, ecrit: float | None = None,
                sound_speed_squared: float | None = None) -> dict[str, Path]:
    """Write ``directory/freezeout.dat`` (the sampler's surface, full precision) and
    ``directory/config`` (its configuration: ``surface_file`` and ``output_dir`` point into
    ``directory``). ``ecrit`` [GeV/fm^3]: the switching energy density the sampler's delta f
    uses (default: the criterion value for ``energy_density`` runs, else the mean e of the
    elements); ``sound_speed_squared``: its ``cs2`` (default: mean P/e); ``shear`` and
    ``bulk`` are 1 where pi / Pi are non-zero. Returns the paths keyed ``surface``,
    ``config``."""
    arr = to_smash_array(surface, eta_max=eta_max)
    root = Path(directory).expanduser().resolve()
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FreezeoutError(f"cannot create {root}: {exc}") from None
    paths = {"surface": root / SURFACE_FILE, "config": root / CONFIG_FILE}
    n = len(surface)
    if ecrit is None:
        ecrit = (surface.value if surface.criterion == "energy_density"
                 else float(np.mean(surface.energy_density)) if n else 0.0)
    if sound_speed_squared is None:
        sound_speed_squared = float(np.mean(surface.pressure / surface.energy_density)) if n else 0.0
    ratio = float(np.mean(surface.pressure / surface.energy_density)) if n else 0.0
    with open(paths["surface"], "w", encoding="utf-8") as f:
        for row in arr:
            f.write(" ".join(f"{x:.17g}" for x in row) + "\n")
    config = {
        "surface_file": str(paths["surface"]),
        "output_dir": str(root / "output"),
        "number_of_events": int(number_of_events),
        "shear": int(bool(np.any(surface.shear_stress != 0.0))),
        "bulk": int(bool(np.any(surface.bulk_pressure != 0.0))),
        "ecrit": f"{float(ecrit):.10g}",
        "cs2": f"{float(sound_speed_squared):.10g}",
        "ratio_pressure_energydensity": f"{ratio:.10g}",
    }
    paths["config"].write_text("".join(f"{k:<30s} {v}\n" for k, v in config.items()), encoding="utf-8")
    return paths


def read_smash(path: str | Path, *, criterion: str = "temperature",
               value: float | None = None, pressure: Any = None) -> Surface:
    """Read a sampler surface file (``path`` or a directory holding ``freezeout.dat``) into a
    (3+1)D Milne :class:`Surface`. The file has no e and P: ``pressure`` (callable
    T [GeV] -> (e, P) [GeV/fm^3]) supplies them; default: relsph's default conformal EoS,
    P = c T^4 / (hbar c)^3, e = 3P."""
    p = Path(path).expanduser()
    if p.is_dir():
        p = p / SURFACE_FILE
    if not p.is_file():
        raise FreezeoutError(f"file not found: {p}")
    try:
        data = np.loadtxt(p, ndmin=2)
    except ValueError as exc:
        raise FreezeoutError(f"{p}: not a table of numbers: {exc}") from None
    if data.size == 0:
        raise FreezeoutError(f"{p}: empty file (no surface elements)")
    if data.shape[1] < len(SMASH_COLUMNS):
        raise FreezeoutError(f"{p}: {data.shape[1]} columns; the sampler reads "
                             f"{len(SMASH_COLUMNS)}")
    n = data.shape[0]
    tau, eta = data[:, 0], data[:, 3]
    position = np.stack([tau * np.cosh(eta), data[:, 1], data[:, 2], tau * np.sinh(eta)], axis=1)
    pi = np.zeros((n, 4, 4))
    for c, (a, b) in enumerate(_INDEX44):
        pi[:, a, b] = pi[:, b, a] = data[:, 16 + c]
    T = data[:, 12]
    if pressure is None:
        from relsph.config import EoSConfig
        from relsph.units import HBARC

        P = EoSConfig.model_fields["c"].default * T**4 / HBARC**3
        e = 3.0 * P
    else:
        e, P = pressure(T)
    mu = np.stack([data[:, 13], data[:, 15], data[:, 14]], axis=1)
    cart = Surface(coordinates="cartesian", dimension=3, criterion=criterion,
                   value=(float(np.median(T)) if value is None else value),
                   position=position, dsigma=data[:, 4:8], u=data[:, 8:12], temperature=T,
                   chemical_potential=mu, energy_density=np.broadcast_to(e, (n,)),
                   pressure=np.broadcast_to(P, (n,)), shear_stress=tensor_to_triangle(pi),
                   bulk_pressure=data[:, 26], units=canonical_units("cartesian"))
    out = cartesian_to_milne(cart)
    out.path = str(p)
    return out
