"""Export to (and import from) the MUSIC binary surface that iSS reads.

One element = 34 float32 (native byte order of MUSIC's writer, little-endian here), in MUSIC's
internal fm-based units, as MUSIC's ``Evolve::FindFreezeOutSurface_Cornelius_XY`` writes them
and iSS's ``read_FOdata::read_FOsurfdat_MUSIC`` reads them (docs/freezeout.md cites both):

====  ==================================  =========================================
col   quantity                            units in the file
====  ==================================  =========================================
0-3   tau, x, y, eta_s                    fm, fm, fm, 1
4-7   d^3 sigma_mu / tau (covariant;      fm^3 / fm; eta: coordinate ds_eta / tau
      iSS multiplies by tau)
8-11  u^tau, u^x, u^y, tau u^eta          1
12    e                                   1/fm^4   (GeV/fm^3 = hbarc * 1/fm^4)
13    T                                   1/fm
14-16 mu_B, mu_S, mu_Q                    1/fm
17    (e + P) / T                         1/fm^3
18-27 pi^{tautau, taux, tauy, taueta,      1/fm^4   (tetrad: tau pi^{i eta}, tau^2 pi^etaeta)
      xx, xy, xeta, yy, yeta, etaeta}
28    Pi                                  1/fm^4
29    rho_B                               1/fm^3   (charged runs: the run's EoS)
30-33 q^tau, q^x, q^y, tau q^eta          1/fm^3   (baryon diffusion V_B, tetrad as u;
                                                    0 for surfaces without diffusion)
====  ==================================  =========================================

Columns 29-33 as MUSIC writes them (``MUSIC-fluid/MUSIC`` src/evolve.cpp, commit ace023d:
``rhob`` and ``Wmunu[10..13]``, the dissipative part of J_B^mu = rho_B u^mu + q^mu, both in
MUSIC's 1/fm^3 without a factor, q projected orthogonal to u) and iSS reads them
(``chunshen1987/iSS`` src/readindata.cpp, commit 017d6d5, ``read_FOsurfdat_MUSIC`` and
``..._boost_invariant``, binary branch: ``Bn = array[29]``, ``qmu = array[30..33] * hbarC``,
then ``regulate_surface_cells`` resets q^tau = (u1 q1 + u2 q2 + u3 q3)/u0, the flat contraction
of tetrad components, so q^eta enters as tau q^eta like u3 = tau u^eta).

iSS's contraction is p.dsigma = tau (p^tau a_0 + p^x a_1 + p^y a_2 + p^eta^ a_3 / tau) with
p^eta^ = m_T sinh(y - eta_s) and u.p = u^tau p^tau - u^x p^x - u^y p^y - (tau u^eta) p^eta^,
which fixes a_mu = dsigma_mu / tau with the coordinate ds_eta, and tetrad u and pi.

Directory layout written by :func:`write_iss` (iSS's defaults: it runs in a working directory
holding ``iSS_parameters.dat`` and reads ``results/surface.dat`` and ``results/music_input``):

- ``results/surface.dat``  the binary surface
- ``results/music_input``  the MUSIC parameter lines iSS parses for this surface
- ``iSS_parameters.dat``   the iSS parameters that describe the surface (see :func:`write_iss`)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from relsph.units import HBARC
from relsph.freezeout.coordinates import cartesian_to_milne
from relsph.freezeout.surface import FreezeoutError, Surface, canonical_units

__all__ = [
    "ISS_COLUMNS",
    "ISS_DEFAULT_PARAMETERS",
    "ISSWarning",
    "iss_eos_to_use",
    "ISS_FLOATS_PER_ELEMENT",
    "to_music_array",
    "from_music_array",
    "write_iss",
    "read_iss",
    "iss_parameters",
]

ISS_FLOATS_PER_ELEMENT = 34

#: name of each of the 34 columns
ISS_COLUMNS: tuple[str, ...] = (
    "tau", "x", "y", "eta",
    "da_tau", "da_x", "da_y", "da_eta",
    "u^tau", "u^x", "u^y", "tau*u^eta",
    "e", "T", "mu_B", "mu_S", "mu_Q", "(e+P)/T",
    "pi^tautau", "pi^taux", "pi^tauy", "tau*pi^taueta", "pi^xx", "pi^xy", "tau*pi^xeta",
    "pi^yy", "tau*pi^yeta", "tau^2*pi^etaeta",
    "Pi", "rho_B", "q^tau", "q^x", "q^y", "q^eta",
)

_DTYPE = np.dtype("<f4")

SURFACE_FILE = "surface.dat"
MUSIC_INPUT_FILE = "music_input"
PARAMETER_FILE = "iSS_parameters.dat"
RESULTS_DIR = "results"


def _milne(surface: Surface) -> Surface:
    if surface.coordinates == "cartesian":
        return cartesian_to_milne(surface)  # (3+1)D only; raises otherwise
    return surface


def to_music_array(surface: Surface, baryon_density: np.ndarray | None = None) -> np.ndarray:
    """N×34 float64 array of the MUSIC surface columns (file units). Cartesian (3+1)D surfaces
    are converted to Milne first. ``baryon_density``: n_B per element [1/fm^3] (column 29;
    default 0). Columns 30-33: the surface's baryon diffusion current V_B^mu (tetrad,
    1/fm^3; 0 without ``diffusion_current``)."""
    s = _milne(surface)
    n = len(s)
    tau = s.position[:, 0]
    out = np.zeros((n, ISS_FLOATS_PER_ELEMENT))
    out[:, 0:4] = s.position
    if s.boost_invariant:
        out[:, 3] = 0.0
    out[:, 4:8] = s.dsigma / tau[:, None]
    out[:, 8:12] = s.u
    T_fm = s.temperature / HBARC
    out[:, 12] = s.energy_density / HBARC
    out[:, 13] = T_fm
    out[:, 14:17] = s.chemical_potential / HBARC
    out[:, 17] = (s.energy_density + s.pressure) / HBARC / T_fm
    out[:, 18:28] = s.shear_stress / HBARC
    out[:, 28] = s.bulk_pressure / HBARC
    if baryon_density is not None:
        out[:, 29] = np.asarray(baryon_density, dtype=np.float64).reshape(n)
    if s.diffusion_current is not None:
        out[:, 30:34] = s.diffusion()[:, 0, :]  # V_B^mu, tetrad, 1/fm^3 as MUSIC writes q^mu
    return out


def from_music_array(
    data: np.ndarray,
    *,
    dimension: int,
    criterion: str,
    value: float,
    path: str | None = None,
) -> Surface:
    """Surface from an N×34 array of MUSIC columns (file units); ``dimension`` 2 for a
    boost-invariant surface (eta_s, ds_eta, u^eta dropped as iSS's hydro_mode 1 does).
    Non-zero q^mu (columns 30-33) become the surface's V_B (``diffusion_current``, V_S = V_Q
    = 0); a file with q = 0 gives a surface without diffusion."""
    data = np.asarray(data, dtype=np.float64).reshape(-1, ISS_FLOATS_PER_ELEMENT)
    tau = data[:, 0]
    position = data[:, 0:4].copy()
    dsigma = data[:, 4:8] * tau[:, None]
    u = data[:, 8:12].copy()
    if dimension == 2:
        position[:, 3] = 0.0
        dsigma[:, 3] = 0.0
    T = data[:, 13] * HBARC
    e = data[:, 12] * HBARC
    P = data[:, 17] * T - e
    diffusion = None
    if np.any(data[:, 30:34] != 0.0):
        diffusion = np.zeros((data.shape[0], 12))
        diffusion[:, 0:4] = data[:, 30:34]
    surface = Surface(
        coordinates="milne",
        dimension=dimension,
        criterion=criterion,
        value=value,
        position=position,
        dsigma=dsigma,
        u=u,
        temperature=T,
        chemical_potential=data[:, 14:17] * HBARC,
        energy_density=e,
        pressure=P,
        shear_stress=data[:, 18:28] * HBARC,
        bulk_pressure=data[:, 28] * HBARC,
        diffusion_current=diffusion,
        units=canonical_units("milne"),
    )
    surface.path = path
    return surface


#: Every key iSS's parameter reader is asked for, in the order of iSS's shipped
#: ``iSS_parameters.dat`` (chunshen1987/iSS commit 9391b88) followed by the keys newer iSS
#: reads that that file lacks (the iSS section of iEBE-MUSIC's parameter dictionary), with the
#: values relsph writes by default. ParameterReader::getVal exits on a missing key, so
#: :func:`write_iss` always writes all of them. Values that describe the surface come from
#: :func:`iss_parameters`.
ISS_DEFAULT_PARAMETERS: dict[str, Any] = {
    "hydro_mode": 2,
    "afterburner_type": 1,
    "turn_on_bulk": 0,
    "turn_on_rhob": 0,
    "turn_on_diff": 0,
    "regulateEOS": 0,
    "include_deltaf_shear": 0,
    "include_deltaf_bulk": 0,
    "include_deltaf_diffusion": 0,
    "bulk_deltaf_kind": 1,
    "restrict_deltaf": 0,
    "deltaf_max_ratio": 1.0,
    "quantum_statistics": 1,
    "calculate_polarization": 0,
    "polarizationRapType": 1,
    "output_samples_into_files": 0,
    "store_samples_in_memory": 1,
    "use_OSCAR_format": 1,
    "use_gzip_format": 0,
    "use_binary_format": 0,
    "perform_decays": 0,
    "perform_checks": 0,
    "include_spectators": 0,
    "local_charge_conservation": 0,
    "global_momentum_conservation": 0,
    "calculate_vn": 0,
    "MC_sampling": 4,
    "dN_dy_sampling_model": 30,
    "dN_dy_sampling_para1": 0.16,
    "y_LB": -5.0,
    "y_RB": 5.0,
    "eta_s_LB": -0.5,
    "eta_s_RB": 0.5,
    "use_dynamic_maximum": 0,
    "adjust_maximum_after": 100000,
    "adjust_maximum_to": 1.2,
    "grouping_particles": 1,
    "grouping_tolerance": 0.01,
    "use_historic_flow_output_format": 0,
    "calculate_vn_to_order": 9,
    "sample_upto_desired_particle_number": 0,
    "number_of_particles_needed": 100000,
    "number_of_repeated_sampling": 10,
    "maximum_sampling_events": 10000,
    "sample_pT_up_to": -1,
    "sample_y_minus_eta_s_range": 4,
    "use_pos_dN_only": 0,
    "minimum_emission_function_val": 1e-30,
    "calculate_dN_dtau": 0,
    "bin_tau0": 0.6,
    "bin_dtau": 0.2,
    "bin_tau_max": 17.0,
    "calculate_dN_dx": 0,
    "bin_x_min": -10.0,
    "bin_dx": 0.5,
    "bin_x_max": 10.0,
    "calculate_dN_dphi": 0,
    "calculate_dN_deta": 1,
    "calculate_dN_dxt": 1,
    "output_dN_dxtdy_4all": 0,
    "randomSeed": -1,
}

#: iSS ``EOS_to_use`` codes relsph writes: chemical-equilibrium HotQCD-based tables that
#: current iSS accepts (9: mu = 0, 14: NEoS-BQS, with net baryon density)
ISS_EOS_UNCHARGED = 9
ISS_EOS_CHARGED = 14
#: the codes for which iSS with ``regulateEOS = 1`` recomputes T, P and mu from e (and n_B)
#: with its own hadron-gas tables, discarding the surface's values
ISS_REGULATED_EOS = (9, 91, 12, 14)


class ISSWarning(UserWarning):
    """iSS would not use the surface's own thermodynamics as written (see docs/freezeout.md)."""


def iss_eos_to_use(eos_type: str, charged: bool) -> int:
    """The ``EOS_to_use`` for a run of relsph EoS family ``eos_type``: relsph's lattice EoS
    (HotQCD + hadron gas) is iSS's 9 (uncharged) or 14 (with charges); iSS has no conformal
    or constant-c_s^2 table, so those get the same chemical-equilibrium codes and rely on
    ``regulateEOS = 0`` to keep the surface's T (docs/freezeout.md, table)."""
    return ISS_EOS_CHARGED if charged else ISS_EOS_UNCHARGED


def iss_parameters(surface: Surface, *, baryon_density: np.ndarray | None = None
                   ) -> dict[str, int]:
    """The iSS parameters that describe this surface (written over
    :data:`ISS_DEFAULT_PARAMETERS` by :func:`write_iss`).

    - ``hydro_mode``: 1 (MUSIC boost-invariant) for (2+1)D Milne, else 2 (MUSIC (3+1)D)
    - ``turn_on_bulk``: 1 when any Pi != 0; ``turn_on_rhob``: 1 when any n_B != 0
      (``baryon_density``); ``turn_on_diff``: 1 when the baryon diffusion current V_B is
      non-zero (``diffusion_current``)
    - ``include_deltaf_shear`` / ``include_deltaf_bulk`` / ``include_deltaf_diffusion``: 1
      when pi / Pi / V_B are non-zero
    - ``quantum_statistics`` = 1 (Bose/Fermi f_eq, as relsph's Cooper-Frye check)
    - ``regulateEOS`` = 0: iSS keeps the surface's T, P and mu
    """
    viscous_shear = int(bool(np.any(surface.shear_stress != 0.0)))
    viscous_bulk = int(bool(np.any(surface.bulk_pressure != 0.0)))
    rhob = int(baryon_density is not None and bool(np.any(np.asarray(baryon_density) != 0.0)))
    diff = int(bool(np.any(surface.diffusion()[:, 0, :] != 0.0)))
    return {
        "hydro_mode": 1 if surface.boost_invariant else 2,
        "turn_on_bulk": viscous_bulk,
        "turn_on_rhob": rhob,
        "turn_on_diff": diff,
        "regulateEOS": 0,
        "include_deltaf_shear": viscous_shear,
        "include_deltaf_bulk": viscous_bulk,
        "include_deltaf_diffusion": diff,
        "quantum_statistics": 1,
    }


def _merge_parameters(template: str | None, values: Mapping[str, Any]) -> str:
    """iSS parameter text: ``template``'s lines with our keys' values replaced (comments kept),
    our keys not in it appended; without a template just our keys."""
    lines: list[str] = []
    seen: set[str] = set()
    if template is not None:
        for line in template.splitlines():
            body, sep, comment = line.partition("#")
            key, eq, _ = body.partition("=")
            key = key.strip()
            if eq and key in values:
                lines.append(f"{key} = {values[key]}" + (f"    #{comment}" if sep else ""))
                seen.add(key)
            else:
                lines.append(line)
    missing = [k for k in values if k not in seen]
    if missing:
        if template is not None:
            lines.append("")
        lines.append("# written by relsph.freezeout.write_iss: how to read this surface")
        lines.extend(f"{k} = {values[k]}" for k in missing)
    return "\n".join(lines) + "\n"


def write_iss(
    surface: Surface,
    directory: str | Path,
    *,
    eos_to_use: int | None = None,
    eos_type: str = "conformal",
    baryon_density: np.ndarray | None = None,
    template: str | Path | None = None,
    parameters: Mapping[str, Any] | None = None,
) -> dict[str, Path]:
    """Write ``surface`` for iSS into ``directory`` (created): ``results/surface.dat`` (34
    float32 per element), ``results/music_input`` and ``iSS_parameters.dat``.

    ``music_input`` carries the lines iSS parses from it: ``freeze_surface_in_binary 1``,
    ``Include_Bulk_Visc_Yes_1_No_0``, ``Include_Rhob_Yes_1_No_0``,
    ``turn_on_baryon_diffusion`` (1 with a non-zero V_B) and ``EOS_to_use`` (default :func:`iss_eos_to_use` of
    ``eos_type``, the run's ``eos.type``), plus ``relsph_*`` lines with the criterion, value
    and dimension for :func:`read_iss` (iSS ignores unknown lines).

    ``iSS_parameters.dat`` is complete: every key of :data:`ISS_DEFAULT_PARAMETERS`, the
    surface's keys from :func:`iss_parameters`, then ``parameters``. With ``template`` (an
    ``iSS_parameters.dat`` of your own) its lines, values and comments are kept, the surface's
    keys and ``parameters`` replace theirs, and keys it lacks are appended with relsph's
    defaults. ``baryon_density``: n_B per element [1/fm^3] for charged runs (column 29,
    ``turn_on_rhob``).

    An :class:`ISSWarning` says when iSS would replace the surface's temperature: with
    ``regulateEOS = 1`` and a regulated ``EOS_to_use`` (9, 91, 12, 14) iSS recomputes T, P,
    mu from e with its hadron-gas table, which is not relsph's EoS unless ``eos_type`` is
    ``lattice`` (docs/freezeout.md, table).

    Returns the paths written, keyed ``surface``, ``music_input``, ``parameters``.
    """
    s = _milne(surface)
    root = Path(directory).expanduser()
    results = root / RESULTS_DIR
    try:
        results.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FreezeoutError(f"cannot create {results}: {exc}") from None
    paths = {
        "surface": results / SURFACE_FILE,
        "music_input": results / MUSIC_INPUT_FILE,
        "parameters": root / PARAMETER_FILE,
    }
    template_text = None
    if template is not None:
        try:
            template_text = Path(template).expanduser().read_text(encoding="utf-8")
        except OSError as exc:
            raise FreezeoutError(f"cannot read iSS parameter template {template}: {exc}") from None
    charged = baryon_density is not None and bool(np.any(np.asarray(baryon_density) != 0.0))
    if eos_to_use is None:
        eos_to_use = iss_eos_to_use(eos_type, charged)
    to_music_array(s, baryon_density).astype(_DTYPE).tofile(paths["surface"])

    in_template = set(_parse_parameters(template_text)) if template_text is not None else set()
    values: dict[str, Any] = {k: v for k, v in ISS_DEFAULT_PARAMETERS.items()
                              if k not in in_template}
    values.update(iss_parameters(s, baryon_density=baryon_density))
    if parameters:
        values.update(parameters)
    if (int(values["regulateEOS"]) == 1 and int(eos_to_use) in ISS_REGULATED_EOS
            and eos_type != "lattice"):
        import warnings

        warnings.warn(
            f"relsph: export iss: regulateEOS = 1 with EOS_to_use {int(eos_to_use)}: iSS will "
            f"recompute T, P and mu from e with its hadron-gas table, not relsph's {eos_type} "
            "EoS, so the sampled T is not the surface's (docs/freezeout.md)", ISSWarning,
            stacklevel=2)
    music_input = [
        "# MUSIC-style parameters for iSS, written by relsph.freezeout.write_iss",
        f"EOS_to_use {int(eos_to_use)}",
        f"Include_Bulk_Visc_Yes_1_No_0 {int(values['turn_on_bulk'])}",
        f"Include_Rhob_Yes_1_No_0 {int(values['turn_on_rhob'])}",
        f"turn_on_baryon_diffusion {int(values['turn_on_diff'])}",
        "freeze_surface_in_binary 1",
        f"boost_invariant {1 if s.boost_invariant else 0}",
        f"relsph_criterion {s.criterion}",
        f"relsph_value {s.value!r}",
        f"relsph_dimension {s.dimension}",
        f"relsph_source_coordinates {surface.coordinates}",
        f"relsph_eos_type {eos_type}",
        "EndOfData",
    ]
    paths["music_input"].write_text("\n".join(music_input) + "\n", encoding="utf-8")
    paths["parameters"].write_text(_merge_parameters(template_text, values), encoding="utf-8")
    return paths


def _parse_parameters(text: str) -> dict[str, str]:
    """``key = value`` lines of an iSS parameter text (comments after ``#`` ignored)."""
    out: dict[str, str] = {}
    for line in text.splitlines():
        key, eq, val = line.split("#", 1)[0].partition("=")
        if eq and key.strip():
            out[key.strip()] = val.strip()
    return out


def _read_key_values(path: Path, sep: str | None) -> dict[str, str]:
    out: dict[str, str] = {}
    if not path.is_file():
        return out
    for line in path.read_text(encoding="utf-8").splitlines():
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        if sep == "=":
            key, eq, val = body.partition("=")
            if eq:
                out[key.strip()] = val.strip()
        else:
            parts = body.split(None, 1)
            if len(parts) == 2:
                out[parts[0]] = parts[1].strip()
    return out


def read_iss(directory: str | Path) -> Surface:
    """Read a surface written by :func:`write_iss` (or by MUSIC into an iSS ``results/``
    folder) back into a Milne :class:`Surface` (float32 precision).

    ``directory`` is the iSS working directory (with ``results/``) or the ``results`` folder
    itself. Boost invariance comes from ``hydro_mode`` in ``iSS_parameters.dat`` (else from
    ``boost_invariant`` in ``music_input``); criterion and value from the ``relsph_*`` lines
    of ``music_input`` (a MUSIC surface without them: ``energy_density`` at the median e).
    """
    root = Path(directory).expanduser()
    results = root / RESULTS_DIR if (root / RESULTS_DIR / SURFACE_FILE).is_file() else root
    surface_path = results / SURFACE_FILE
    if not surface_path.is_file():
        raise FreezeoutError(f"no {SURFACE_FILE} in {root} or {root / RESULTS_DIR}")
    raw = np.fromfile(surface_path, dtype=_DTYPE)
    if raw.size % ISS_FLOATS_PER_ELEMENT:
        raise FreezeoutError(f"{surface_path}: {raw.size} floats is not a multiple of "
                             f"{ISS_FLOATS_PER_ELEMENT} (not a MUSIC binary surface)")
    data = raw.reshape(-1, ISS_FLOATS_PER_ELEMENT).astype(np.float64)
    music = _read_key_values(results / MUSIC_INPUT_FILE, None)
    params = _read_key_values(results.parent / PARAMETER_FILE, "=")
    if not params:
        params = _read_key_values(results / PARAMETER_FILE, "=")
    if music.get("freeze_surface_in_binary", "1").strip() not in ("1",):
        raise FreezeoutError(f"{results / MUSIC_INPUT_FILE}: freeze_surface_in_binary is not 1 "
                             "(only the binary format is read)")
    try:
        if "hydro_mode" in params:
            mode = int(params["hydro_mode"])
            boost_invariant = mode == 1
            if mode not in (1, 2):
                raise FreezeoutError(f"{results.parent / PARAMETER_FILE}: hydro_mode {mode} is "
                                     "not a MUSIC surface (1 or 2)")
        else:
            boost_invariant = int(music.get("boost_invariant", "0")) == 1
        dimension = 2 if boost_invariant else int(music.get("relsph_dimension", "3"))
        if boost_invariant is False and dimension == 2:
            dimension = 3
        criterion = music.get("relsph_criterion", "energy_density")
        if "relsph_value" in music:
            value = float(music["relsph_value"])
        else:
            e = data[:, 12] * HBARC
            value = float(np.median(e)) if e.size else 1.0
    except ValueError as exc:
        raise FreezeoutError(f"{results}: bad parameter value: {exc}") from None
    try:
        return from_music_array(data, dimension=dimension, criterion=criterion, value=value,
                                path=str(surface_path))
    except FreezeoutError as exc:
        raise FreezeoutError(f"{surface_path}: {exc}") from None
