"""HDF5 output of a run: writer, reader and the one table of datasets and units.

Layout (documented in ``docs/formats.md``, which is generated from the tables below):

- root attributes: ``relsph_version``, ``config`` (resolved YAML), ``dimension``, ``coordinates``
- ``snapshots/NNNN``: attribute ``tau``; per-particle datasets, each with a ``units`` attribute
- ``conservation``: one row per snapshot (resizable, appended as the run goes); with sources
  also ``conservation/steps``, one row per time step
- ``run``: attributes ``particles``, ``steps``, ``wall_seconds``, ``cpu_seconds``, ``threads``,
  ``status``
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np
import yaml

from relsph.errors import one_line

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock (the temporary file still protects)
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "OutputError",
    "Entry",
    "ROOT_ATTRIBUTES",
    "SNAPSHOT_DATASETS",
    "CONSERVATION_DATASETS",
    "CONSERVATION_STEPS_DATASETS",
    "RUN_ATTRIBUTES",
    "FAILURE_ATTRIBUTES",
    "FAILURE_DATASETS",
    "HISTORY_FIELDS",
    "HISTORY_ATTRIBUTES",
    "position_units",
    "position_columns",
    "velocity_columns",
    "shear_stress_columns",
    "units_for",
    "check_output_path",
    "OUTPUT_SUFFIXES",
    "OutputLock",
    "replace_atomically",
    "OutputWriter",
    "read_output",
    "formats_tables_markdown",
]


class OutputError(Exception):
    """A problem with the output file; ``str(err)`` is one line starting ``relsph: output:``."""

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message, "relsph: output: "))


@dataclass(frozen=True)
class Entry:
    """One dataset or attribute of the file: its shape, units and meaning."""

    shape: str
    units: str
    description: str


# ----------------------------------------------------------------------------------------------
# THE table of names and units. The tables in docs/formats.md are generated from it:
#   python -c "from relsph.output import formats_tables_markdown as f; print(f(), end='')"
# and tests/io/test_output.py checks that the file matches.

#: Per-column units of ``position`` are geometry dependent, see :func:`position_units`.
POSITION_UNITS_NOTE = "per column: fm for x, y, z; 1 for eta_s (e.g. `fm, fm, 1`)"

ROOT_ATTRIBUTES: dict[str, Entry] = {
    "relsph_version": Entry("str", "", "version of relsph that wrote the file"),
    "config": Entry("str", "", "the resolved configuration as YAML (every default written out)"),
    "dimension": Entry("int", "", "number of spatial dimensions D (1, 2, 3)"),
    "coordinates": Entry("str", "", "`milne` or `cartesian`"),
}

SNAPSHOT_DATASETS: dict[str, Entry] = {
    "position": Entry(
        "N×D",
        POSITION_UNITS_NOTE,
        "particle coordinates: eta_s ((1+1)D Milne); x, y ((2+1)D Milne); x, y, eta_s "
        "((3+1)D Milne); x[, y[, z]] (Cartesian). Column names in the attribute `columns`",
    ),
    "u": Entry(
        "N×D",
        "1",
        "spatial components of the fluid four-velocity: u^x, u^y, tau u^eta (Milne); "
        "u^x, u^y, u^z (Cartesian). Column names in the attribute `columns`",
    ),
    "energy_density": Entry("N", "GeV/fm^3", "rest-frame energy density e"),
    "pressure": Entry("N", "GeV/fm^3", "pressure P"),
    "entropy_density": Entry("N", "1/fm^3", "rest-frame entropy density s"),
    "temperature": Entry("N", "GeV", "temperature T"),
    "volume": Entry(
        "N",
        "fm^k",
        "coordinate volume nu/sigma* the particle represents (dx dy per unit eta_s in (2+1)D Milne; "
        "eta_s counts as 1; k = number of x, y, z axes); sum V f is the SPH integral of a density f",
    ),
    "chemical_potential": Entry(
        "N×3",
        "GeV",
        "chemical potentials mu_B, mu_S, mu_Q (zero in runs without charges)",
    ),
    "charge_density": Entry(
        "N×3",
        "1/fm^3",
        "rest-frame charge densities n_B, n_S, n_Q (zero for charges not evolved)",
    ),
    "diffusion_current": Entry(
        "N×3D",
        "1/fm^3",
        "runs with charge diffusion: V_B, V_S, V_Q, D tetrad spatial components each (V^x, V^y, tau V^eta), "
        "charge after charge",
    ),
    "eos_rung": Entry(
        "N",
        "1",
        "rung of the EoS fallback ladder that served the particle: 0 main EoS (lattice), "
        "1 tanh_conformal, 2 conformal, 3 conformal_diagonal (0 for a single EoS family)",
    ),
    "eos_status": Entry(
        "N",
        "1",
        "status of the particle's last EoS inversion: 0 ok, 1 not converged, 2 outside the "
        "trusted domain (a physical solution, used), 3 invalid (0 for closed-form uncharged EoS)",
    ),
    "eos_rung_changes": Entry(
        "N",
        "1",
        "how often the particle moved down a rung of the EoS ladder so far (eos.type lattice with fallback; "
        "each change keeps its energy and charges; 0 for every other EoS)",
    ),
    "eos_rung_entropy": Entry(
        "N",
        "1",
        "entropy nu Delta S the particle's EoS ladder rung changes added so far (units of the "
        "conservation table's entropy; negative where the lower rung has less entropy at the same e, n; 0 "
        "for every other EoS)",
    ),
    "frozen": Entry(
        "N",
        "1",
        "runs with a freeze-out criterion: 1 once the particle has frozen out (crossed the threshold, "
        "started below it, or was frozen out isolated), else 0",
    ),
    "shear_stress": Entry(
        "N×10",
        "GeV/fm^3",
        "shear-stress tensor pi^{mu nu}, upper triangle in the orthonormal Milne tetrad: "
        "pi^tautau, pi^taux, pi^tauy, tau pi^taueta, pi^xx, pi^xy, tau pi^xeta, pi^yy, "
        "tau pi^yeta, tau^2 pi^etaeta (Cartesian: tt, tx, ty, tz, xx, xy, xz, yy, yz, zz). "
        "Column names in the attribute `columns`",
    ),
    "bulk_pressure": Entry("N", "GeV/fm^3", "bulk viscous pressure Pi"),
    "inverse_reynolds_shear": Entry("N", "1", "shear inverse Reynolds number sqrt(pi:pi)/P"),
    "inverse_reynolds_bulk": Entry("N", "1", "bulk inverse Reynolds number \\|Pi\\|/P"),
    "knudsen_shear": Entry("N", "1", "shear Knudsen number tau_pi sqrt(sigma:sigma)"),
    "knudsen_bulk": Entry("N", "1", "bulk Knudsen number tau_Pi \\|theta\\|"),
    "knudsen_ideal": Entry(
        "N",
        "1",
        "1 where the particle was evolved as ideal fluid in the last step (hydro.max_knudsen: its "
        "Knudsen number max(tau_pi, tau_Pi) x deformation rate above it; docs/physics.md §4.7), else 0",
    ),
    "causality": Entry(
        "N",
        "1",
        "causality class of the viscous state (docs/physics.md §7): 0 causal (the "
        "sufficient conditions hold), 1 undetermined, 2 acausal (a necessary condition fails)",
    ),
    "expansion_rate": Entry("N", "c/fm", "expansion rate theta = nabla_mu u^mu"),
}

#: The snapshot datasets the hydro history keeps (``output.history_every``): what jet-quenching and
#: photon codes read (relsph.analysis.Medium, ``relsph export music-history``).
HISTORY_FIELDS = (
    "position", "u", "energy_density", "pressure", "temperature", "entropy_density", "volume",
    "chemical_potential", "shear_stress", "bulk_pressure",
)  # fmt: skip

HISTORY_ATTRIBUTES: dict[str, Entry] = {
    "tau": Entry("float", "fm/c", "time of the stored step (proper time tau; Cartesian: t)"),
    "step": Entry("int", "", "time-step number (0 = the initial state)"),
}

SNAPSHOT_ATTRIBUTES: dict[str, Entry] = {
    "tau": Entry("float", "fm/c", "time of the snapshot (proper time tau; Cartesian: t)"),
    "last_good": Entry(
        "int", "", "only on the snapshot a failed run wrote after the engine failed: 1, the last good "
        "state the run kept (group `failure`)"
    ),
}

CONSERVATION_DATASETS: dict[str, Entry] = {
    "tau": Entry("rows", "fm/c", "time of the row (one row per snapshot, same order)"),
    "energy": Entry(
        "rows",
        "GeV",
        "total energy in the computational frame (per unit eta_s in (2+1)D Milne)",
    ),
    "longitudinal_work": Entry(
        "rows",
        "GeV",
        "work done by the longitudinal (Milne) expansion, ∫ P dV; energy + longitudinal_work "
        "is conserved (0 in Cartesian coordinates)",
    ),
    "regulator_energy": Entry(
        "rows",
        "GeV",
        "energy the viscous regulator added so far by scaling pi and Pi back (cumulative, part of "
        "energy; 0 without the regulator)",
    ),
    "revival_energy": Entry(
        "rows",
        "GeV",
        "freezeout.skip_dead: energy change of dead particles that came back to life, from the "
        "energy they were counted with while dead to their current one (cumulative, part of energy)",
    ),
    "momentum": Entry(
        "rows×D", "GeV", "total momentum, one column per axis (per unit eta_s in (2+1)D Milne)"
    ),
    "entropy": Entry("rows", "1", "total entropy (per unit eta_s in (2+1)D Milne)"),
    "charges": Entry(
        "rows×3",
        "1",
        "total baryon number, strangeness and electric charge B, S, Q (per unit eta_s in (2+1)D "
        "Milne; zero without charges)",
    ),
    "deposited_energy": Entry(
        "rows",
        "GeV",
        "runs with sources: energy the sources have given the fluid so far (cumulative, same "
        "normalisation as energy); energy + longitudinal_work - deposited_energy is conserved",
    ),
    "deposited_momentum": Entry(
        "rows×D", "GeV", "runs with sources: momentum given to the fluid so far, like momentum"
    ),
    "deposited_charges": Entry("rows×3", "1", "runs with sources: B, S, Q given to the fluid so far"),
    "jet_energy": Entry("rows×jets", "GeV", "runs with jets: the energy each jet has left"),
}

CONSERVATION_STEPS_DATASETS: dict[str, Entry] = {
    "tau": Entry("steps", "fm/c", "time of the row: the start of every time step and every snapshot (one row per time)"),
    "energy": Entry("steps", "GeV", "total fluid energy, as conservation/energy"),
    "longitudinal_work": Entry("steps", "GeV", "work of the longitudinal expansion so far, as conservation/longitudinal_work"),
    "momentum": Entry("steps×D", "GeV", "total fluid momentum, as conservation/momentum"),
    "deposited_energy": Entry(
        "steps", "GeV", "energy the sources have given the fluid so far (cumulative): energy + "
        "longitudinal_work - deposited_energy is conserved step by step"
    ),
    "deposited_momentum": Entry("steps×D", "GeV", "momentum the sources have given the fluid so far, like momentum"),
    "jet_energy": Entry("steps×jets", "GeV", "runs with jets: the energy each jet has left"),
    "regulator_energy": Entry("steps", "GeV", "as conservation/regulator_energy"),
    "revival_energy": Entry("steps", "GeV", "as conservation/revival_energy"),
}

SOURCES_DATASETS: dict[str, Entry] = {
    "jet": Entry("M", "1", "jet index (two per di-jet, in the order of the config's sources)"),
    "tau": Entry("M", "fm/c", "time of the record (the start of every step, and every snapshot)"),
    "position": Entry("M×3", "fm, fm, 1 (Cartesian: fm, fm, fm)", "jet position x, y, eta_s (z)"),
    "energy": Entry("M", "GeV", "energy the jet has left"),
    "entropy_density": Entry("M", "1/fm^3", "SPH-interpolated entropy density at the jet"),
    "temperature": Entry("M", "GeV", "SPH-interpolated temperature at the jet"),
    "energy_loss_rate": Entry("M", "GeV/fm", "dE/dl = (s/s0) dE/dl|0 while active, else 0"),
    "active": Entry("M", "1", "1 while the jet deposits (formed, energy left, T above T_cut)"),
    "deposited_energy": Entry(
        "M", "GeV", "energy all sources have given the fluid up to tau (cumulative; per unit eta_s in (2+1)D Milne): "
        "the per-step totals"
    ),
    "deposited_momentum": Entry(
        "M×3", "GeV", "momentum given so far, tetrad components (the eta one is tau T^{tau eta}, not scaled by tau)"
    ),
}

FREEZEOUT_ATTRIBUTES: dict[str, Entry] = {
    "criterion": Entry("str", "", "`temperature` or `energy_density` (freezeout section of the config)"),
    "value": Entry("float", "GeV or GeV/fm^3", "the threshold"),
    "coordinates": Entry("str", "", "`milne` or `cartesian`"),
    "dimension": Entry("int", "", "number of spatial dimensions D"),
}

FREEZEOUT_DATASETS: dict[str, Entry] = {
    "position": Entry("N×4", "fm, fm, fm, 1 (Cartesian: fm, fm, fm, fm)",
                      "x^mu of the element: tau, x, y, eta_s (Cartesian: t, x, y, z), at the crossing time "
                      "interpolated between the two steps that bracket it"),
    "dsigma": Entry("N×4", "fm^3 (the coordinate eta component carries one more fm)",
                    "covariant surface element dsigma_mu, tau factor included, outward from the hot region "
                    "(u.dsigma = the particle's rest-frame volume); per unit eta_s in (2+1)D Milne"),
    "u": Entry("N×4", "1", "contravariant u^mu with tau u^eta in place of u^eta"),
    "temperature": Entry("N", "GeV", "temperature"),
    "chemical_potential": Entry("N×3", "GeV", "mu_B, mu_S, mu_Q (zero without charges)"),
    "energy_density": Entry("N", "GeV/fm^3", "energy density"),
    "pressure": Entry("N", "GeV/fm^3", "pressure"),
    "shear_stress": Entry("N×10", "GeV/fm^3", "pi^{mu nu}, layout as in the snapshots (zero for ideal runs)"),
    "bulk_pressure": Entry("N", "GeV/fm^3", "bulk pressure Pi (zero for ideal runs)"),
    "diffusion_current": Entry(
        "N×12", "1/fm^3", "runs with charge diffusion only (absent otherwise): V_B^mu, V_S^mu, V_Q^mu, 4 "
        "contravariant components each with tau V^eta in place of V^eta (as `u`); spatial components "
        "interpolated between the two steps that bracket the crossing (isolated elements: the particle's "
        "own), V^tau from u_mu V^mu = 0 with the element's u; zero for a charge that is not evolved"),
}

FAILURE_ATTRIBUTES: dict[str, Entry] = {
    "message": Entry("str", "", "the engine's one-line message (`relsph: engine: ...`)"),
    "cause": Entry(
        "str", "", "what failed: `non_positive_entropy`, `non_finite` (a NaN or infinite value), "
        "`eos_inversion` (the EoS root finder), `time_step_collapsed` (adaptive step), `time_step_refused` "
        "(a fixed time.dt beyond the stability bound) or `engine_error`"
    ),
    "particle": Entry(
        "int", "", "input index of the particle the message names (for a time step: the one that sets the "
        "limit; else the first with a non-finite field; -1: none)"
    ),
    "tau": Entry("float", "fm/c", "time of the failure (as the message names it)"),
    "step": Entry("int", "", "the time step that failed (its number after it was taken)"),
    "tau_last_good": Entry(
        "float", "fm/c", "time of the last good state (the snapshot with attribute `last_good`, or an earlier "
        "snapshot when no state was kept after it)"
    ),
    "step_last_good": Entry("int", "", "time-step number of the last good state"),
    "limiter": Entry(
        "str", "", "time-step failures: the limit the message names (`cfl`, `relaxation`, `deformation`, "
        "`dt_max`); else the limiter of the adaptive step in the last good state"
    ),
    "largest_term": Entry(
        "str", "", "the largest of inverse_reynolds_shear, inverse_reynolds_bulk, knudsen_shear, "
        "knudsen_bulk at the particle (after the failure where finite, else in the last good state; empty "
        "for ideal runs)"
    ),
    "largest_term_value": Entry("float", "1", "its value"),
}

FAILURE_DATASETS: dict[str, Entry] = {
    "fields/<field>": Entry(
        "as one snapshot row", "as the snapshot", "every snapshot field of the particle in the last good state"
    ),
    "failed_fields/<field>": Entry(
        "as one snapshot row", "as the snapshot",
        "the particle's fields in the engine's state after the failed step (may be non-finite or unphysical)",
    ),
    "neighbours/index": Entry(
        "M", "1", "input indices of the particles inside the particle's kernel support (2h; h_eta on eta_s) "
        "in the last good state, nearest first"
    ),
    "neighbours/q": Entry("M", "1", "their scaled distance \\|dx/h\\| (h_eta on eta_s), < 2"),
    "neighbours/kernel": Entry("M", "fm^-k", "the kernel W(dx) of each"),
    "neighbours/<field>": Entry("M×…", "as the snapshot", "every snapshot field of the neighbours, last good state"),
    "step_limits": Entry(
        "group", "attributes", "`Simulation.step_limits()` of the last good state: length [fm], signal_speed, "
        "relaxation_time [fm/c], deformation_rate [1/fm], the particle of each, adaptive_dt [fm/c], limiter"
    ),
}

RUN_ATTRIBUTES: dict[str, Entry] = {
    "particles": Entry("int", "", "number of particles"),
    "steps": Entry("int", "", "time steps taken"),
    "wall_seconds": Entry("float", "s", "wall-clock time of the time evolution"),
    "cpu_seconds": Entry("float", "s", "CPU time of the process (all threads) in the evolution"),
    "threads": Entry("int", "", "OpenMP threads"),
    "regulated": Entry(
        "int",
        "",
        "number of regulator actions on pi / Pi over the run (hydro.regulator; 0 when off)",
    ),
    "knudsen_cuts": Entry(
        "int",
        "",
        "viscous runs: times a particle was made ideal fluid over the run (hydro.max_knudsen; docs/physics.md §4.7)",
    ),
    "status": Entry(
        "str",
        "",
        "`running` while the run goes on (only seen in the temporary file), `ok` on success, "
        "`failed: <message>` after an engine error, `interrupted` after SIGINT (Ctrl-C) or SIGTERM",
    ),
    "warnings": Entry("str", "", "the run's warnings, one `relsph: warning: ...` line each (empty: none)"),
    "frozen": Entry("int", "", "runs with a freeze-out criterion: particles frozen out at the end"),
    "isolated": Entry(
        "int", "", "runs with a freeze-out criterion: of those, the ones frozen out above the threshold "
        "because they were isolated from the live fluid (the other unfrozen particles weighed less in their "
        "kernel than they do; docs/config.md, freezeout)"
    ),
    "frozen_out": Entry(
        "int", "", "runs with a freeze-out criterion: 1 if the run ended before time.tau_end because every "
        "particle had frozen out (freezeout.stop_when_frozen)"
    ),
}
# ----------------------------------------------------------------------------------------------


def position_columns(dimension: int, coordinates: str) -> list[str]:
    """Names of the position columns for a geometry."""
    if coordinates == "milne":
        return {1: ["eta"], 2: ["x", "y"], 3: ["x", "y", "eta"]}[dimension]
    return ["x", "y", "z"][:dimension]


def velocity_columns(dimension: int, coordinates: str) -> list[str]:
    """Names of the u columns for a geometry (``tau*u^eta`` for the Milne eta_s axis)."""
    return ["tau*u^eta" if c == "eta" else f"u^{c}" for c in position_columns(dimension, coordinates)]


def shear_stress_columns(coordinates: str) -> list[str]:
    """Names of the 10 shear-stress columns: the upper triangle of pi^{mu nu} with the tau
    factors of the orthonormal Milne tetrad (``tau*pi^taueta``, ``tau^2*pi^etaeta``)."""
    if coordinates == "milne":
        axes = ["tau", "x", "y", "eta"]
        factor = {0: "", 1: "tau*", 2: "tau^2*"}
        names = []
        for a in range(4):
            for b in range(a, 4):
                n_eta = (axes[a] == "eta") + (axes[b] == "eta")
                names.append(f"{factor[n_eta]}pi^{axes[a]}{axes[b]}")
        return names
    axes = ["t", "x", "y", "z"]
    return [f"pi^{axes[a]}{axes[b]}" for a in range(4) for b in range(a, 4)]


def position_units(dimension: int, coordinates: str) -> str:
    """Units of the position columns, e.g. ``"fm, fm, 1"`` for (3+1)D Milne."""
    return ", ".join("1" if c == "eta" else "fm" for c in position_columns(dimension, coordinates))


def units_for(name: str, dimension: int, coordinates: str) -> str:
    """Units attribute written for snapshot dataset ``name`` ("unknown" if not in the table)."""
    if name == "position":
        return position_units(dimension, coordinates)
    entry = SNAPSHOT_DATASETS.get(name)
    return entry.units if entry is not None else "unknown"


#: Name endings of an output file (anything else needs ``force``: ``relsph run --force``).
OUTPUT_SUFFIXES = (".h5", ".hdf5")


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()


def check_output_path(
    path: str | Path, force: bool = False, inputs: Mapping[str, str | Path] | None = None
) -> Path:
    """Check that ``path`` can be created as the output file; returns it as a Path.

    The name must end in .h5 or .hdf5 unless ``force``; ``inputs`` (a description -> path
    mapping: the config file, initial-condition, source and EoS files) are never a valid output,
    not even with ``force``.
    """
    p = Path(path).expanduser()
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.exists():
        raise OutputError(f"directory does not exist: {parent}")
    if not parent.is_dir():
        raise OutputError(f"not a directory: {parent}")
    if p.is_dir():
        raise OutputError(f"output file is a directory: {p}")
    for what, other in (inputs or {}).items():
        if other and _same_file(p, Path(other).expanduser()):
            raise OutputError(f"output file {p} is the {what} of this run; choose another output name")
    if not force and p.suffix.lower() not in OUTPUT_SUFFIXES:
        raise OutputError(
            f"output file name must end in .h5 or .hdf5, got {p.name!r} (relsph run --force, or "
            "force=True, writes it anyway)"
        )
    return p


class OutputLock:
    """An exclusive lock on one output name: the lock file ``.NAME.lock`` next to it, held with
    ``flock`` (released by the kernel when the process dies, so a killed run leaves no stale
    lock). A second run on the same name is refused with an :class:`OutputError` before it writes
    anything. Once held, temporary files of dead runs on the name (``.NAME.tmp-PID``) are removed."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.lock_path = self.path.with_name(f".{self.path.name}.lock")
        self._fd: int | None = None
        while True:
            try:
                fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise OutputError(f"cannot create {self.lock_path}: {_one_line(exc)}") from None
            if fcntl is not None:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    os.close(fd)
                    raise OutputError(
                        f"another run is writing {self.path} (lock {self.lock_path} is held); "
                        "wait for it or choose another output name"
                    ) from None
            try:  # the holder before us may have removed the lock file after we opened it
                same = os.fstat(fd).st_ino == os.stat(self.lock_path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        self._fd = fd
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        for stale in self.path.parent.glob(f".{self.path.name}.tmp-*"):
            try:
                stale.unlink()
            except OSError:
                pass

    @property
    def held(self) -> bool:
        return self._fd is not None

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            self.lock_path.unlink()
        except OSError:
            pass
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> "OutputLock":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.release()


def replace_atomically(source: Path, target: Path) -> None:
    """Rename ``source`` over ``target`` (same directory) after syncing it to disk, so that a
    crash leaves either the old or the new file, never a truncated one."""
    with open(source, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(source, target)
    try:
        dir_fd = os.open(target.parent if str(target.parent) else ".", os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dir_fd)
    except OSError:
        pass
    finally:
        os.close(dir_fd)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


class OutputWriter:
    """Writes one run's HDF5 file incrementally (flushed after every snapshot).

    The file is written as ``.NAME.tmp-PID`` next to ``path`` and renamed to ``path`` by
    :meth:`close` (``publish=False``: removed instead), so that an existing file of that name is
    replaced only by a complete one and never damaged by a refused or failed run. The name is
    locked for the writer's lifetime (:class:`OutputLock`; pass ``lock`` to reuse one taken
    earlier). Use as a context manager, or call :meth:`close`.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        config_yaml: str,
        version: str,
        dimension: int,
        coordinates: str,
        force: bool = False,
        lock: OutputLock | None = None,
        resume_from: bytes | None = None,
    ) -> None:
        self.path = check_output_path(path, force=force)
        self.dimension = int(dimension)
        self.coordinates = str(coordinates)
        self._lock = lock if lock is not None else OutputLock(self.path)
        self.tmp_path = self.path.with_name(f".{self.path.name}.tmp-{os.getpid()}")
        try:
            if resume_from is not None:  # a checkpoint's copy of the file so far (relsph.checkpoint)
                self.tmp_path.write_bytes(resume_from)
                self._file = h5py.File(self.tmp_path, "r+")
            else:
                self._file = h5py.File(self.tmp_path, "w")
        except OSError as exc:
            self._lock.release()
            raise OutputError(f"cannot create {self.tmp_path}: {_one_line(exc)}") from None
        if resume_from is not None:
            self._resume()
            return
        f = self._file
        f.attrs["relsph_version"] = str(version)
        f.attrs["config"] = str(config_yaml)
        f.attrs["dimension"] = self.dimension
        f.attrs["coordinates"] = self.coordinates
        self._snapshots = f.create_group("snapshots")
        self._conservation = f.create_group("conservation")
        self._run = f.create_group("run")
        self.n_snapshots = 0
        self.n_history = 0
        self.n_conservation = 0
        self.set_run(status="running", particles=0, steps=0, wall_seconds=0.0, cpu_seconds=0.0, threads=0)
        f.flush()

    def _resume(self) -> None:
        f = self._file
        self._snapshots, self._conservation, self._run = f["snapshots"], f["conservation"], f["run"]
        self.n_snapshots = len(self._snapshots)
        self.n_history = len(f["history"]) if "history" in f else 0
        self.n_conservation = max((ds.shape[0] for ds in self._conservation.values()), default=0)

    def contents(self) -> bytes:
        """The file as written so far (flushed), e.g. for a checkpoint."""
        self._file.flush()
        return self.tmp_path.read_bytes()

    # ---------------------------------------------------------------- writing

    def write_snapshot(self, tau: float, data: Mapping[str, Any], last_good: bool = False) -> str:
        """Write ``snapshots/NNNN`` (next index) with every array of ``data``; returns its name.
        ``last_good``: the last good state of a failed run (attribute ``last_good`` = 1)."""
        name = f"{self.n_snapshots:04d}"
        group = self._snapshots.create_group(name)
        self._write_particles(group, tau, data)
        if last_good:
            group.attrs["last_good"] = 1
        self.n_snapshots += 1
        self._file.flush()
        return name

    def write_history(self, tau: float, step: int, data: Mapping[str, Any]) -> str:
        """Write ``history/NNNN`` (next index): the :data:`HISTORY_FIELDS` of ``data`` (a snapshot
        dict), with attributes ``tau`` and ``step``; returns its name."""
        if "history" not in self._file:
            self._file.create_group("history")
        name = f"{self.n_history:04d}"
        group = self._file["history"].create_group(name)
        group.attrs["step"] = int(step)
        self._write_particles(group, tau, {k: data[k] for k in HISTORY_FIELDS if k in data})
        self.n_history += 1
        self._file.flush()
        return name

    def _write_particles(self, group: h5py.Group, tau: float, data: Mapping[str, Any]) -> None:
        """Per-particle datasets with their ``units`` and ``columns`` attributes (snapshots and history)."""
        group.attrs["tau"] = float(tau)
        for key, value in data.items():
            ds = group.create_dataset(key, data=np.asarray(value))
            ds.attrs["units"] = units_for(key, self.dimension, self.coordinates)
            if key == "position":
                ds.attrs["columns"] = ", ".join(position_columns(self.dimension, self.coordinates))
            elif key == "u":
                ds.attrs["columns"] = ", ".join(velocity_columns(self.dimension, self.coordinates))
            elif key == "shear_stress":
                ds.attrs["columns"] = ", ".join(shear_stress_columns(self.coordinates))
            elif key in ("chemical_potential", "charge_density"):
                ds.attrs["columns"] = "B, S, Q"

    def append_conservation(self, row: Mapping[str, Any]) -> None:
        """Append one row (the dict of ``Simulation.conservation()``) to ``conservation/*``."""
        g = self._conservation
        for key, value in row.items():
            arr = np.asarray(value, dtype=np.float64)
            if arr.size == 0 and arr.ndim > 0:
                continue  # e.g. jet_energy of a run whose sources are deposit files only: no column
            if key not in g:
                ds = g.create_dataset(
                    key,
                    shape=(0,) + arr.shape,
                    maxshape=(None,) + arr.shape,
                    dtype=np.float64,
                    chunks=(64,) + arr.shape,
                )
                entry = CONSERVATION_DATASETS.get(key)
                ds.attrs["units"] = entry.units if entry is not None else "unknown"
            ds = g[key]
            if ds.shape[1:] != arr.shape:
                raise OutputError(
                    f"conservation/{key}: row of shape {arr.shape}, dataset rows are {ds.shape[1:]}"
                )
            ds.resize(self.n_conservation + 1, axis=0)
            ds[self.n_conservation] = arr
        self.n_conservation += 1
        self._file.flush()

    def write_freezeout(self, surface: Mapping[str, Any], criterion: str, value: float) -> None:
        """Write (or replace) the ``freezeout`` group from ``Simulation.freezeout_surface()``."""
        if "freezeout" in self._file:
            del self._file["freezeout"]
        g = self._file.create_group("freezeout")
        g.attrs["criterion"] = criterion
        g.attrs["value"] = float(value)
        g.attrs["coordinates"] = self.coordinates
        g.attrs["dimension"] = int(self.dimension)
        # units and column names as the surface reader (relsph.freezeout) defines them
        from relsph.freezeout.surface import _columns, canonical_units

        units = canonical_units(self.coordinates)
        for key, arr in surface.items():
            ds = g.create_dataset(key, data=np.asarray(arr))
            ds.attrs["units"] = units.get(key, "unknown")
            ds.attrs["columns"] = _columns(key, self.coordinates)
        self._file.flush()

    def write_conservation_steps(self, steps: Mapping[str, Any]) -> None:
        """Write (or replace) ``conservation/steps``: the engine's per-step totals
        (``Simulation.conservation_steps()``; runs with sources). Nothing for an empty table."""
        if "steps" in self._conservation:
            del self._conservation["steps"]
        if not steps:
            return
        g = self._conservation.create_group("steps")
        for key, arr in steps.items():
            ds = g.create_dataset(key, data=np.asarray(arr, dtype=np.float64))
            entry = CONSERVATION_STEPS_DATASETS.get(key)
            ds.attrs["units"] = entry.units if entry is not None else "unknown"
        self._file.flush()

    def write_sources(self, history: Mapping[str, Any], entries: Any) -> None:
        """Write (or replace) the ``sources`` group: the jets' records (``Simulation.source_history()``)
        and, as attributes, each source entry of the config (YAML)."""
        if "sources" in self._file:
            del self._file["sources"]
        g = self._file.create_group("sources")
        g.attrs["config"] = yaml.safe_dump(entries, sort_keys=False)
        for key, arr in history.items():
            ds = g.create_dataset(key, data=np.asarray(arr))
            entry = SOURCES_DATASETS.get(key)
            ds.attrs["units"] = entry.units if entry is not None else "unknown"
        self._file.flush()

    def write_failure(self, report: Any) -> None:
        """Write (or replace) the ``failure`` group from a :class:`relsph.failure.FailureReport`."""
        if "failure" in self._file:
            del self._file["failure"]
        g = self._file.create_group("failure")
        for key, value in report.attributes().items():
            g.attrs[key] = value
        for name, rows in (("fields", report.fields), ("failed_fields", report.failed_fields),
                           ("neighbours", report.neighbours)):  # fmt: skip
            sub = g.create_group(name)
            for key, value in rows.items():
                ds = sub.create_dataset(key, data=np.asarray(value))
                if key in SNAPSHOT_DATASETS:
                    ds.attrs["units"] = units_for(key, self.dimension, self.coordinates)
        limits = g.create_group("step_limits")
        for key, value in report.limits.items():
            limits.attrs[key] = value
        self._file.flush()

    def set_run(self, **attrs: Any) -> None:
        """Set attributes of the ``run`` group (particles, steps, ..., status)."""
        for key, value in attrs.items():
            if isinstance(value, (bool, np.bool_)):
                value = int(value)
            self._run.attrs[key] = value
        self._file.flush()

    # ---------------------------------------------------------------- closing

    @property
    def closed(self) -> bool:
        return not bool(self._file.id.valid)

    def close(self, publish: bool = True) -> None:
        """Close the file and rename it to :attr:`path` (``publish=False``: remove it, leaving
        whatever was at :attr:`path` untouched); then release the lock."""
        try:
            if not self.closed:
                self._file.close()
            if self.tmp_path.exists():
                if publish:
                    try:
                        replace_atomically(self.tmp_path, self.path)
                    except OSError as exc:
                        raise OutputError(f"cannot rename {self.tmp_path} to {self.path}: {_one_line(exc)}") from None
                else:
                    self.tmp_path.unlink()
        finally:
            self._lock.release()

    def __enter__(self) -> "OutputWriter":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


# ---------------------------------------------------------------------------------- reading


def _attr(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_output(path: str | Path) -> dict[str, Any]:
    """Read a relsph output file into plain Python/numpy objects.

    Returns a dict with the root attributes (``relsph_version``, ``config``, ``dimension``,
    ``coordinates``), ``snapshots`` (list in index order of dicts with ``name``, ``tau`` and
    every dataset as an array), ``conservation`` (dict of arrays), ``conservation_steps`` (the
    per-step table of runs with sources, dict of arrays; empty otherwise), ``run`` (dict of the run
    attributes) and ``units`` (``{"snapshots": {...}, "conservation": {...}}`` as written).
    """
    p = Path(path)
    if not p.is_file():
        raise OutputError(f"file not found: {p}")
    try:
        f = h5py.File(p, "r")
    except OSError as exc:
        raise OutputError(f"cannot read {p} as HDF5: {_one_line(exc)}") from None
    with f:
        for group in ("snapshots", "conservation", "run"):
            if group not in f:
                raise OutputError(f"{p} is not a relsph output file (no group '{group}')")
        missing = [k for k in ROOT_ATTRIBUTES if k not in f.attrs]
        if missing:
            raise OutputError(f"{p} is not a relsph output file (no attribute '{missing[0]}')")
        out: dict[str, Any] = {k: _attr(f.attrs[k]) for k in ROOT_ATTRIBUTES}
        out["path"] = str(p)
        snap_units: dict[str, str] = {}
        snapshots = []
        for name in sorted(f["snapshots"]):
            g = f["snapshots"][name]
            snap: dict[str, Any] = {"name": name, "tau": float(g.attrs["tau"])}
            if "last_good" in g.attrs:
                snap["last_good"] = int(g.attrs["last_good"])
            for key, ds in g.items():
                snap[key] = ds[()]
                snap_units[key] = str(_attr(ds.attrs.get("units", "")))
            snapshots.append(snap)
        out["snapshots"] = snapshots
        cons_units: dict[str, str] = {}
        conservation: dict[str, np.ndarray] = {}
        for key, ds in f["conservation"].items():
            if isinstance(ds, h5py.Group):  # conservation/steps
                continue
            conservation[key] = ds[()]
            cons_units[key] = str(_attr(ds.attrs.get("units", "")))
        out["conservation"] = conservation
        steps = f["conservation"].get("steps")
        out["conservation_steps"] = {key: ds[()] for key, ds in steps.items()} if steps is not None else {}
        out["run"] = {k: _attr(v) for k, v in f["run"].attrs.items()}
        if "failure" in f:
            g = f["failure"]
            failure: dict[str, Any] = {k: _attr(v) for k, v in g.attrs.items()}
            for name in ("fields", "failed_fields", "neighbours"):
                failure[name] = {k: ds[()] for k, ds in g[name].items()} if name in g else {}
            failure["step_limits"] = {k: _attr(v) for k, v in g["step_limits"].attrs.items()} if "step_limits" in g else {}
            out["failure"] = failure
        out["units"] = {"snapshots": snap_units, "conservation": cons_units}
    return out


# ---------------------------------------------------------------------------------- docs


def _table(title: str, entries: Mapping[str, Entry], kind: str) -> str:
    lines = [f"#### {title}", "", f"| {kind} | shape | units | meaning |", "|---|---|---|---|"]
    for name, e in entries.items():
        units = e.units if e.units else "—"
        lines.append(f"| `{name}` | {e.shape} | {units} | {e.description} |")
    return "\n".join(lines)


def formats_tables_markdown() -> str:
    """The dataset/attribute tables of docs/formats.md, generated from the tables above."""
    parts = [
        _table("Root attributes", ROOT_ATTRIBUTES, "attribute"),
        _table("`snapshots/NNNN` attributes", SNAPSHOT_ATTRIBUTES, "attribute"),
        _table("`snapshots/NNNN` datasets (attribute `units` on each)", SNAPSHOT_DATASETS, "dataset"),
        _table("`conservation` datasets (attribute `units` on each)", CONSERVATION_DATASETS, "dataset"),
        _table("`conservation/steps` datasets (runs with sources; attribute `units` on each; one row per "
               "time step)", CONSERVATION_STEPS_DATASETS, "dataset"),
        _table("`history/NNNN` attributes (runs with `output.history_every`; one group per stored step)",
               HISTORY_ATTRIBUTES, "attribute"),
        _table("`history/NNNN` datasets: those of the snapshots named in `HISTORY_FIELDS` that the run has "
               "(" + ", ".join(f"`{k}`" for k in HISTORY_FIELDS) + "), same shapes, units and `columns`",
               {k: SNAPSHOT_DATASETS[k] for k in HISTORY_FIELDS}, "dataset"),
        _table("`run` attributes", RUN_ATTRIBUTES, "attribute"),
        _table("`freezeout` attributes (present when the config has a freezeout criterion)",
               FREEZEOUT_ATTRIBUTES, "attribute"),
        _table("`freezeout` datasets (attribute `units` on each)", FREEZEOUT_DATASETS, "dataset"),
        _table("`sources` datasets (runs with jets; attribute `units` on each; one row per jet and record)",
               SOURCES_DATASETS, "dataset"),
        _table("`failure` attributes (runs the engine stopped with an error; relsph.failure)",
               FAILURE_ATTRIBUTES, "attribute"),
        _table("`failure` datasets and groups", FAILURE_DATASETS, "dataset"),
    ]
    return "\n\n".join(parts) + "\n"
