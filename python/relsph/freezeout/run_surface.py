"""A run's freeze-out surface together with what the exports need from the run's configuration.

The ``freezeout`` group (:mod:`relsph.freezeout.surface`) holds T, mu, e, P, pi, Pi but not the
charge densities or the speed of sound. Samplers that read those (CCAKE/BQSSampler, iSS with
``turn_on_rhob``) get them here from the run's own equation of state, evaluated at each
element's (T, mu_B, mu_S, mu_Q): ``eos.from_temperature_mu`` of the EoS object the run used
(:func:`relsph.eos.engine_eos` of the ``eos`` section stored in the file's ``config``
attribute). That needs the compiled engine; uncharged conformal and constant-c_s^2 runs do not
(n = 0, c_s^2 = P/e exactly).

The diffusion currents V_X^mu of runs with charge diffusion are on the surface (dataset
``diffusion_current``, interpolated to each crossing by the engine) and the exports write them
where the format has columns for them. A file of a diffusion run written before the engine
recorded them has no such dataset: exports write q^mu = 0 and :func:`load_run` says so in
:attr:`RunSurface.notes`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import yaml

from relsph.freezeout.surface import GROUP, FreezeoutError, Surface, read_surface

__all__ = ["RunSurface", "load_run", "run_surface_of"]

#: relsph EoS families that have charges; the others carry n = 0
CHARGED_FAMILIES = ("conformal", "conformal_diagonal", "tanh_conformal", "lattice")


@dataclass(eq=False)
class RunSurface:
    """The surface of a run and the run's EoS data at its elements.

    ``densities``: N×3 n_B, n_S, n_Q [1/fm^3]; ``sound_speed_squared``: N; ``family``: N names
    of the EoS family that served each element (``lattice``, ``tanh_conformal``,
    ``conformal``, ``conformal_diagonal``, ``constant_cs2``; a lattice run with the fallback
    ladder may mix them); ``eos_type``: the config's ``eos.type``; ``charges``: the evolved
    charges; ``diffusion``: whether charge diffusion was on; ``notes``: one-line remarks the
    exports pass on as warnings.
    """

    surface: Surface
    eos_type: str
    charges: tuple[str, ...]
    diffusion: bool
    densities: np.ndarray
    sound_speed_squared: np.ndarray
    family: np.ndarray
    notes: list[str] = field(default_factory=list)
    path: str | None = None

    @property
    def charged(self) -> bool:
        return bool(self.charges)

    def total_charges(self) -> np.ndarray:
        """(B, S, Q) carried through the surface: sum over elements of n_X u.dsigma (the
        equilibrium part of the charge currents; per unit eta_s in (2+1)D Milne)."""
        if len(self.surface) == 0:
            return np.zeros(3)
        return self.surface.u_dot_dsigma() @ self.densities


def _config_of(path: Path) -> dict[str, Any]:
    try:
        with h5py.File(path, "r") as f:
            text = f.attrs.get("config")
            has_group = GROUP in f
    except OSError as exc:
        raise FreezeoutError(f"cannot read {path} as HDF5: {exc}") from None
    if not has_group:
        raise FreezeoutError(f"{path}: no freeze-out surface (group '{GROUP}'): the run had no "
                             "freezeout criterion (set freezeout.criterion, docs/config.md)")
    if text is None:
        return {}
    if isinstance(text, bytes):
        text = text.decode()
    try:
        data = yaml.safe_load(str(text)) or {}
    except yaml.YAMLError as exc:
        raise FreezeoutError(f"{path}: root attribute config is not YAML: "
                             f"{str(exc).splitlines()[0]}") from None
    return data if isinstance(data, dict) else {}


def run_surface_of(surface: Surface, config: dict[str, Any] | None = None, *,
                   path: str | None = None) -> RunSurface:
    """:class:`RunSurface` of ``surface`` for a run configured by ``config`` (the resolved
    configuration as a dict; None: an uncharged conformal run)."""
    config = config or {}
    eos_cfg = dict(config.get("eos") or {})
    hydro = config.get("hydro") or {}
    eos_type = str(eos_cfg.get("type", "conformal"))
    charges = tuple(hydro.get("charges") or ())
    diff = hydro.get("diffusion") or {}
    diffusion = bool(charges) and isinstance(diff, dict) and diff.get("model", "off") != "off"
    n = len(surface)
    notes: list[str] = []
    e, P = surface.energy_density, surface.pressure
    if eos_type == "constant_cs2" or (eos_type == "conformal" and not charges):
        densities = np.zeros((n, 3))
        cs2 = np.full(n, float(eos_cfg["cs2"])) if eos_type == "constant_cs2" else P / e
        family = np.full(n, eos_type if eos_type == "constant_cs2" else "conformal", dtype=object)
    else:
        from relsph.config import EoSConfig
        from relsph.eos import RUNG_NAMES, engine_eos

        try:
            eos = engine_eos(EoSConfig(**eos_cfg), bool(charges))
        except Exception as exc:  # ConfigError / ValueError / engine errors: one line
            raise FreezeoutError(f"{path or 'run'}: cannot rebuild the run's EoS "
                                 f"(eos.type {eos_type}): {exc}") from None
        mu = surface.chemical_potential
        th = eos.from_temperature_mu(surface.temperature, mu[:, 0], mu[:, 1], mu[:, 2])
        densities = np.stack([np.asarray(th[k], dtype=float) for k in ("n_B", "n_S", "n_Q")],
                             axis=1).reshape(n, 3)
        cs2 = np.asarray(th["cs2"], dtype=float).reshape(n)
        if eos_type == "lattice" and eos_cfg.get("fallback", True) and n:
            inv = eos.from_densities(e, densities[:, 0], densities[:, 1], densities[:, 2])
            family = np.array([RUNG_NAMES[int(r)] for r in np.asarray(inv["rung"]).reshape(n)],
                              dtype=object)
        else:
            family = np.full(n, eos_type, dtype=object)
        if not charges:
            densities = np.zeros((n, 3))
    if diffusion and not surface.has_diffusion:
        notes.append("the run had charge diffusion, but its freezeout group has no "
                     "diffusion_current dataset (written by an older relsph): q^mu is written "
                     "as 0")
    return RunSurface(surface=surface, eos_type=eos_type, charges=charges, diffusion=diffusion,
                      densities=densities, sound_speed_squared=cs2, family=family, notes=notes,
                      path=path)


def load_run(path: str | Path) -> RunSurface:
    """Read the surface of the run output ``path`` and evaluate the run's EoS on it.

    Raises :class:`FreezeoutError` (one line, naming the file) for a missing file, a file that
    is not HDF5, a run without a freeze-out surface, or a surface that fails
    :func:`read_surface`'s checks.
    """
    p = Path(path).expanduser()
    if not p.is_file():
        raise FreezeoutError(f"file not found: {p}")
    config = _config_of(p)
    surface = read_surface(p)
    return run_surface_of(surface, config, path=str(p))
