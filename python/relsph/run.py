"""Run one event: initial conditions -> engine -> HDF5 output, with timing and a summary."""

from __future__ import annotations

import logging
import math
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, TextIO

import numpy as np

from relsph.checkpoint import (
    CheckpointError, checkpoint_path, config_hash, read_checkpoint, remove_checkpoint, remove_stale_temporaries,
    write_checkpoint,
)
from relsph.config import RunConfig
from relsph.errors import one_line
from relsph.failure import BEFORE_THE_STEP, FailureReport, LastGood, first_non_finite, classify, failure_report
from relsph.output import OutputError, OutputLock, OutputWriter, check_output_path, position_columns

log = logging.getLogger(__name__)

__all__ = [
    "RunError",
    "RunInterrupted",
    "input_files",
    "preflight",
    "RunResult",
    "run_simulation",
    "make_settings",
    "make_engine",
    "initialise_arguments",
    "format_summary",
    "ProgressBar",
    "conservation_changes",
    "step_energy_balance",
    "SCHEME_ENERGY_TERMS",
]

#: Target interval between progress-bar updates (and between returns from the engine).
PROGRESS_INTERVAL = 0.2
#: Largest number of steps asked of the engine in one advance() call.
MAX_CHUNK = 100_000
#: Snapshot datasets every viscous run must have (docs/engine_api.md).
VISCOUS_DATASETS = (
    "shear_stress",
    "bulk_pressure",
    "inverse_reynolds_shear",
    "inverse_reynolds_bulk",
    "knudsen_shear",
    "knudsen_bulk",
    "causality",
    "expansion_rate",
    "knudsen_ideal",
)
#: Rungs of the EoS fallback ladder, in the engine's order (snapshot field eos_rung).
EOS_RUNGS = ("lattice", "tanh_conformal", "conformal", "conformal_diagonal")
#: The per-particle numbers whose run maxima the summary reports.
MAXIMA = ("inverse_reynolds_shear", "inverse_reynolds_bulk", "knudsen_shear", "knudsen_bulk")
CAUSALITY_CLASSES = ("causal", "undetermined", "acausal")


class RunError(RuntimeError):
    """The run failed; ``str(err)`` is one line starting ``relsph:`` (the engine's message for an
    engine failure)."""

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message, "relsph: run: "))


@dataclass
class RunResult:
    """What :func:`run_simulation` returns.

    ``us_per_particle_step`` is ``wall_seconds * 1e6 / (particles * steps)``;
    ``us_per_particle_step_core`` is that times ``threads`` (cost per core).
    """

    tau: float
    steps: int
    particles: int
    wall_seconds: float
    cpu_seconds: float
    threads: int
    us_per_particle_step: float
    us_per_particle_step_core: float
    conservation: dict[str, np.ndarray]
    snapshot: dict[str, np.ndarray]
    output: Path
    snapshots_written: int = 0
    neighbour_rebuilds: int = 0
    status: str = "ok"
    tau0: float = 0.0
    dimension: int = 0
    coordinates: str = ""
    #: viscous runs only (else ``shear``/``bulk`` False and the rest empty):
    shear: bool = False
    bulk: bool = False
    #: how pi and Pi started: none (ideal), zero, navier_stokes or analytic
    viscous_initialisation: str = "none"
    #: regulator actions over the run (``sim.regulated``)
    regulated: int = 0
    #: times a particle was made ideal fluid (hydro.max_knudsen; ``sim.knudsen_cuts``)
    knudsen_cuts: int = 0
    #: causality classes of the last snapshot: {"causal": n0, "undetermined": n1, "acausal": n2}
    causality: dict[str, int] = field(default_factory=dict)
    #: largest value over all snapshots, per quantity: inverse_reynolds_shear, ..., knudsen_bulk
    maxima: dict[str, float] = field(default_factory=dict)
    #: conserved charges evolved (``hydro.charges``)
    charges: list[str] = field(default_factory=list)
    #: EoS family the engine used (``eos.type``; ``lattice`` with fallback is the ladder)
    eos: str = ""
    #: particles per EoS ladder rung, per snapshot: {rung name: [count at each snapshot]}
    eos_rungs: dict[str, list[int]] = field(default_factory=dict)
    #: ladder runs: particles' rung changes over the run (each keeps its energy and charges) and
    #: the entropy they changed (relative to the initial entropy); snapshot fields
    #: eos_rung_changes, eos_rung_entropy
    eos_rung_changes: int = 0
    eos_rung_entropy: float = 0.0
    #: freeze-out runs: particles frozen out at the end, and of those the ones frozen out because
    #: they were isolated from the live fluid above the threshold (``sim.frozen``, ``sim.isolated``)
    frozen: int = 0
    isolated: int = 0
    #: True when the run ended before time.tau_end because every particle froze out
    #: (``freezeout.stop_when_frozen``)
    frozen_out: bool = False
    #: runs with sources: the engine's per-step totals (``sim.conservation_steps()``), one row
    #: per time step (and snapshot), cumulative; empty otherwise
    conservation_steps: dict[str, np.ndarray] = field(default_factory=dict)
    #: freeze-out runs: particles frozen out already in the initial state, and surface elements
    frozen_at_start: int = 0
    surface_elements: int = 0
    #: the warnings of the run (one line each, ``relsph: warning: ...``)
    warnings: list[str] = field(default_factory=list)
    #: viscous runs, last snapshot: where the acausal particles, the Knudsen > 1 particles and the
    #: particles at the regulator cap are: {"acausal" | "knudsen" | "capped": (count, T_min, T_max)}
    viscous_where: dict[str, tuple[int, float, float]] = field(default_factory=dict)


def _core_module() -> Any:
    try:
        from relsph import _core
    except ImportError as exc:
        raise RunError(
            f"relsph: the compiled engine relsph._core cannot be imported ({exc}); "
            "build it with 'pip install --no-build-isolation .'"
        ) from None
    return _core


def make_settings(cfg: RunConfig, core: Any = None) -> Any:
    """The ``_core.Settings`` for a configuration: one loop over the table of
    :mod:`relsph.schema` (docs/engine_api.md). An engine that lacks a setting is a
    :class:`RunError` naming it."""
    from relsph import schema

    try:
        return schema.make_settings(cfg, core if core is not None else _core_module())
    except schema.SettingsError as exc:
        raise RunError(str(exc)) from None


def initialise_arguments(cfg: RunConfig, state: Any) -> dict[str, Any]:
    """Keyword arguments of ``Simulation.initialise`` beyond the ideal five, from
    ``hydro.initial`` (see :meth:`RunConfig.viscous_initialisation`): ``navier_stokes=True``,
    or the initial conditions' ``shear_stress`` / ``bulk_pressure``. Empty for an ideal run."""
    mode = cfg.viscous_initialisation()
    args = _charge_arguments(state)
    if mode == "none":
        return args
    if mode == "zero":
        return {**args, "navier_stokes": False}
    if mode == "navier_stokes":
        return {**args, "navier_stokes": True}
    # analytic: the initial conditions carry the stresses (the config guarantees they exist)
    shear = getattr(state, "shear_stress", None)
    bulk = getattr(state, "bulk_pressure", None)
    if shear is None and bulk is None:
        raise RunError(
            "relsph: run: hydro.initial analytic, but the initial conditions carry no viscous state"
        )
    args["navier_stokes"] = False
    if shear is not None and cfg.hydro.shear.on:
        args["shear_stress"] = np.ascontiguousarray(shear, dtype=np.float64)
    if bulk is not None and cfg.hydro.bulk.on:
        args["bulk_pressure"] = np.ascontiguousarray(bulk, dtype=np.float64)
    return args


def _charge_arguments(state: Any) -> dict[str, Any]:
    """``charge_field`` / ``charges`` of ``Simulation.initialise`` when the state carries charges."""
    charges = getattr(state, "charges", None)
    if charges is None:
        return {}
    return {"charge_field": state.charge_field, "charges": np.ascontiguousarray(charges, dtype=np.float64)}


def make_engine(cfg: RunConfig, core: Any = None) -> Any:
    """A ``_core.Simulation`` for the configuration (settings, where needed the EoS object, and
    the source terms of ``sources``)."""
    core = core if core is not None else _core_module()
    from relsph.eos import engine_eos

    settings = make_settings(cfg, core)
    try:
        eos = engine_eos(cfg.eos, bool(cfg.hydro.charges))
    except (OSError, ValueError) as exc:
        # a missing or corrupt table: name the key (h5py's reason alone names neither)
        from relsph.config import ConfigError

        reason = " ".join(str(exc).split()).removeprefix("relsph: eos: ")
        if cfg.eos.table:
            raise ConfigError(f"eos.table: cannot use {cfg.eos.table} as the lattice EoS table: {reason}") from None
        raise ConfigError(f"eos: cannot build the {cfg.eos.type} EoS: {reason}") from None
    sim = core.Simulation(settings) if eos is None else core.Simulation(settings, eos)
    if cfg.sources:
        jets, deposits = source_terms(cfg, core)
        sim.set_sources(jets, deposits)
    return sim


def source_terms(cfg: RunConfig, core: Any = None) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The engine's jets and deposits (``Simulation.set_sources``) for ``cfg.sources``: two
    back-to-back jets per dijet entry (exactly opposite directions), the deposits of each file."""
    core = core if core is not None else _core_module()
    jets: list[dict[str, Any]] = []
    deposits: list[dict[str, Any]] = []
    for i, src in enumerate(cfg.sources):
        key = f"sources[{i}]"
        if src.type == "dijet":
            phi = float(core.sample_transverse_angles(int(src.seed), 1)[0]) if src.phi == "random" else float(src.phi)
            c, s = math.cos(phi), math.sin(phi)
            for direction in ((c, s), (-c, -s)):
                jets.append(
                    {
                        "key": key,
                        "tau_form": float(src.tau_form),
                        "origin": [float(src.x), float(src.y), float(src.eta)],
                        "direction": list(direction),
                        "energy": float(src.energy),
                        "dEdl0": float(src.dEdl0),
                        "s0": float(src.s0),
                        "h_jet": float(src.h_jet),
                        "T_cut": float(src.T_cut),
                        "slab_width": float(src.slab_width),
                        "deposition": src.deposition,
                        "flow_factor": bool(src.flow_factor),
                        "medium_entropy": src.medium_entropy,
                    }
                )
        else:
            deposits.extend(
                core.read_deposit_file(
                    src.path, int(cfg.dimension), cfg.coordinates, list(cfg.hydro.charges),
                    float(src.duration), float(src.h), float(src.slab_width), key,
                )
            )
    return jets, deposits


def _thread_count(cfg: RunConfig) -> int:
    """Threads the engine runs with: the configured number, else what OpenMP picks by default
    (OMP_NUM_THREADS, else the CPUs this process may run on)."""
    if cfg.threads is not None:
        return int(cfg.threads)
    env = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    if env.isdigit() and int(env) > 0:
        return int(env)
    return _cores() or 1


def _version(core: Any) -> str:
    from relsph import __version__

    return str(__version__)


#: seconds of recent history from which the progress bar measures the step rate
RATE_WINDOW = 30.0


class ProgressBar:
    """A one-line progress bar on a stream: ``\\r[#####.....] tau=1.234/2.000 fm/c  step 120 ...``.

    The ETA is the remaining time span over the present speed, (tau_end - tau) / (r dt), with r
    the steps per second measured over the last :data:`RATE_WINDOW` seconds and dt the current
    step: an adaptive run whose step shrinks or grows is not extrapolated linearly in tau."""

    def __init__(
        self, tau0: float, tau_end: float, stream: TextIO | None = None, width: int = 30,
        clock: Callable[[], float] = time.perf_counter,
    ):  # fmt: skip
        self.tau0 = float(tau0)
        self.tau_end = float(tau_end)
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.clock = clock
        self.start = clock()
        self._shown = False
        self._last_len = 0
        self._samples: list[tuple[float, int]] = []  # (wall time, steps) of recent updates

    def step_rate(self, now: float, steps: int) -> Optional[float]:
        """Steps per second over the recent updates (None before two distinct samples)."""
        self._samples.append((now, int(steps)))
        while len(self._samples) > 2 and now - self._samples[1][0] >= RATE_WINDOW:
            self._samples.pop(0)
        t_old, s_old = self._samples[0]
        if now <= t_old or steps <= s_old:
            return None
        return (steps - s_old) / (now - t_old)

    def eta(self, tau: float, steps: int, dt: float, now: float) -> Optional[float]:
        """Seconds left at the measured step rate and the current dt (None: not known yet)."""
        rate = self.step_rate(now, steps)
        if rate is None or not dt > 0 or tau >= self.tau_end:
            return None
        return (self.tau_end - tau) / (rate * dt)

    def update(self, tau: float, steps: int, dt: float) -> None:
        span = self.tau_end - self.tau0
        frac = min(max((tau - self.tau0) / span, 0.0), 1.0) if span > 0 else 1.0
        filled = int(round(frac * self.width))
        now = self.clock()
        elapsed = now - self.start
        left = self.eta(tau, steps, dt, now)
        eta = f"  ETA {left:.0f} s" if left is not None and frac < 1.0 else ""
        line = (
            f"[{'#' * filled}{'.' * (self.width - filled)}] tau={tau:.3f}/{self.tau_end:.3f} fm/c"
            f"  step {steps}  dt={dt:.2e}  {elapsed:.1f} s{eta}"
        )
        pad = " " * max(0, self._last_len - len(line))
        self.stream.write("\r" + line + pad)
        self.stream.flush()
        self._last_len = len(line)
        self._shown = True

    def close(self) -> None:
        if self._shown:
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False


def _progress_enabled(cfg: RunConfig, progress: Optional[bool]) -> bool:
    if progress is not None:
        return bool(progress)
    mode = cfg.output.progress
    if mode == "on":
        return True
    if mode == "off":
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def _conservation_row(sim: Any) -> dict[str, Any]:
    row = sim.conservation()
    return {k: np.asarray(v, dtype=np.float64) for k, v in row.items()}


def _stack(rows: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    if not rows:
        return {}
    return {k: np.stack([np.asarray(r[k], dtype=np.float64) for r in rows]) for k in rows[0]}


def input_files(cfg: RunConfig, config_path: str | Path | None = None) -> dict[str, str]:
    """The files a run reads (description -> path): the config file, the initial-condition file,
    the deposit files of ``sources`` and the lattice EoS table. None of them may be the output."""
    files: dict[str, str] = {}
    if config_path is not None:
        files["configuration file"] = str(config_path)
    ic_path = getattr(cfg.initial_conditions, "path", None)
    if ic_path:
        files["initial-conditions file (initial_conditions.path)"] = str(ic_path)
    for i, src in enumerate(cfg.sources):
        path = getattr(src, "path", None)
        if path:
            files[f"deposit file (sources[{i}].path)"] = str(path)
    if getattr(cfg.eos, "table", None):
        files["EoS table (eos.table)"] = str(cfg.eos.table)
    return files


class RunInterrupted(KeyboardInterrupt):
    """The run was stopped by SIGINT (Ctrl-C) or SIGTERM (what batch schedulers send); the output
    holds the snapshots and the freeze-out surface so far, with ``run.status`` = ``interrupted``.
    ``exit_code`` is 128 + the signal number."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        self.signal_name = signal.Signals(signum).name
        self.exit_code = 128 + self.signum
        super().__init__(f"relsph: interrupted by {self.signal_name}")


class _StopSignals:
    """While active (main thread only): SIGINT and SIGTERM set :attr:`received` instead of
    interrupting whatever is running (e.g. an HDF5 write); the run loop checks it between engine
    calls and stops cleanly. A second signal raises at once."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.received: int | None = None
        self._old: dict[int, Any] = {}

    def _handle(self, signum: int, frame: Any) -> None:
        if self.received is not None:
            raise RunInterrupted(signum)
        self.received = signum

    def check(self) -> None:
        if self.received is not None:
            raise RunInterrupted(self.received)

    def __enter__(self) -> "_StopSignals":
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: Any) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()


def run_simulation(
    cfg: RunConfig,
    output: str | Path | None = None,
    progress: bool | None = None,
    *,
    force: bool = False,
    config_path: str | Path | None = None,
    warn: Callable[[str], None] | None = None,
    resume: bool = False,
) -> RunResult:
    """Run the event described by ``cfg``, writing the HDF5 file ``output`` (default
    ``cfg.output.file``). ``progress`` forces the progress bar on/off (None: ``output.progress``).
    The output name must end in .h5/.hdf5 unless ``force``; it may never be one of the run's
    input files (:func:`input_files`; ``config_path`` is the configuration file).

    The file is written under a temporary name next to the target and renamed at the end (also
    after an engine failure or an interruption, with ``run.status`` saying so); a second run on the
    same name is refused before it writes anything, and a run that cannot write its output leaves
    an existing file untouched.

    Raises :class:`relsph.output.OutputError` when the output file cannot be created,
    :class:`relsph.ic.InitialConditionError` for bad initial conditions, :class:`RunError`
    when the engine fails (after writing what the run has so far, with ``run.status`` =
    ``failed: <message>``) and :class:`RunInterrupted` on SIGINT or SIGTERM.

    Warnings (one line each, ``relsph: warning: ...``; :func:`preflight` and the checks at the end)
    go to ``warn`` (default: stderr) and into ``RunResult.warnings`` and ``run.warnings``.

    ``resume``: continue from the checkpoint of ``output.checkpoint_every`` (relsph.checkpoint)
    instead of the initial state; the run ends bit for bit as the uninterrupted one would.
    """
    core = _core_module()
    out_path = check_output_path(
        output if output is not None else cfg.output.file, force=force, inputs=input_files(cfg, config_path)
    )
    lock = OutputLock(out_path)  # refuse a second run on this name before anything is written
    try:
        return _run_locked(cfg, core, out_path, lock, progress, force, warn, resume)
    finally:
        lock.release()


def _stderr_warning(message: str) -> None:
    log.warning(message)


def _warning(text: str) -> str:
    return "relsph: warning: " + " ".join(text.split())


def preflight(cfg: RunConfig, particles: Optional[int] = None) -> tuple[dict[str, Any], list[str]]:
    """Checks before anything is allocated: the particle count (``particles``, else the lattice
    count of an analytic initial state), the memory estimate (:mod:`relsph.resources`) against
    the memory available, and the thread count against the CPU cores. Returns the facts
    (``particles``, ``bytes_per_particle``, ``memory``, ``available``) and the warnings; a run that
    cannot fit in memory is a :class:`relsph.config.ConfigError` naming the key."""
    from relsph import resources

    if particles is None:
        check_engine_combination(cfg)
    facts: dict[str, Any] = {"particles": particles if particles is not None else resources.lattice_particles(cfg)}
    warnings: list[str] = []
    cores = _cores()
    threads = _thread_count(cfg)
    if cores and threads > cores:
        source = f"threads = {cfg.threads}" if cfg.threads is not None else f"OMP_NUM_THREADS = {threads} (threads = null)"
        advice = "threads = null" if cfg.threads is not None else f"OMP_NUM_THREADS unset or at most {cores}"
        warnings.append(_warning(
            f"{source} is more than the {cores} CPU cores this process may use: the "
            f"threads share cores and the run is slower than with {advice}"
        ))  # fmt: skip
    n = facts["particles"]
    if n is None:
        return facts, warnings
    per = resources.bytes_per_particle(cfg)
    need = resources.memory_estimate(cfg, n)
    have = resources.available_memory()
    facts.update(bytes_per_particle=per, memory=need, available=have)
    if have is not None and need > have:
        from relsph.config import ConfigError

        key = "initial_conditions.spacing" if particles is None else "initial_conditions"
        if particles is None and str(cfg.initial_conditions.type) in ("bjorken", "longitudinal"):
            key = "initial_conditions.spacing_eta"
        raise ConfigError(
            f"{key}: {n} particles need about {resources.format_bytes(need)} "
            f"({per:.0f} bytes per particle, docs/performance.md), more than the "
            f"{resources.format_bytes(have)} of memory available; use a coarser initial_conditions spacing"
        )
    if have is not None and need > 0.5 * have:
        warnings.append(_warning(
            f"{n} particles need about {resources.format_bytes(need)}, more than half of the "
            f"{resources.format_bytes(have)} of memory available"
        ))  # fmt: skip
    return facts, warnings


def check_engine_combination(cfg: RunConfig, core: Any = None) -> None:
    """A configuration whose geometry, viscosity and charges the engine is not built for (its
    factory, cpp/src/factory.cpp, refuses it by name) is a :class:`relsph.config.ConfigError`
    naming the keys -- found before any output or initial state, also by ``relsph check``. The
    engine stays the one source of truth: an empty ``Simulation`` is constructed (with the cheap
    conformal EoS standing in for a charged one; the combination does not depend on the family)."""
    core = core if core is not None else _core_module()
    settings = make_settings(cfg, core)
    try:
        if cfg.hydro.charges:
            from relsph.eos import make_eos

            core.Simulation(settings, make_eos("conformal"))
        else:
            core.Simulation(settings)
    except core.EngineError as exc:
        text = " ".join(str(exc).split())
        if "is not built into this engine" not in text:
            return  # another settings problem: the run reports it as before
        from relsph.config import ConfigError

        keys = "dimension, coordinates, hydro.shear / hydro.bulk and hydro.charges"
        raise ConfigError(f"{keys}: {text.removeprefix('relsph: engine: ')}") from None


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 0


def _run_locked(
    cfg: RunConfig, core: Any, out_path: Path, lock: OutputLock, progress: bool | None, force: bool,
    warn: Callable[[str], None] | None, resume: bool = False,
) -> RunResult:  # fmt: skip
    emit = warn if warn is not None else _stderr_warning
    warnings: list[str] = []

    def add_warning(message: str) -> None:
        warnings.append(message)
        emit(message)

    # before the initial state is built: a lattice that cannot fit stops here
    facts, found = preflight(cfg)
    for message in found:
        add_warning(message)
    from relsph.ic import build_initial_conditions

    state = build_initial_conditions(cfg)
    if facts["particles"] is None:  # a file-based initial state: its size is known now
        facts, found = preflight(cfg, int(state.n_particles))
        for message in found:
            if message not in warnings:
                add_warning(message)

    try:
        extra = initialise_arguments(cfg, state)
        sim = make_engine(cfg, core)
        sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values, **extra)
    except core.EngineError as exc:
        raise RunError(str(exc)) from None

    checkpoint_every = cfg.output.checkpoint_every
    ckpt_path = checkpoint_path(out_path)
    cfg_sha = config_hash(cfg.resolved_yaml())
    resumed: Optional[dict[str, Any]] = None
    if resume:
        try:
            resumed = read_checkpoint(ckpt_path, cfg_sha)
            sim.load_state_bytes(resumed["engine_state"])
        except CheckpointError as exc:
            raise RunError(str(exc)) from None
        except core.EngineError as exc:
            raise RunError(f"relsph: run: --resume: checkpoint {ckpt_path}: {str(exc).removeprefix('relsph: engine: ')}") from None
        remove_stale_temporaries(out_path)

    threads = _thread_count(cfg)
    particles = int(sim.n_particles)
    tau0 = float(sim.tau)
    tau_end = float(cfg.time.tau_end)
    times = [float(t) for t in (cfg.output.times or [tau_end])]

    log.info(
        "run: %d particles, dimension %d %s, %s %.6g -> %.6g fm/c, %d threads, output %s",
        particles, cfg.dimension, cfg.coordinates, "t" if cfg.coordinates == "cartesian" else "tau",
        tau0, times[-1], threads, out_path,
    )  # fmt: skip
    bar = ProgressBar(tau0, times[-1]) if _progress_enabled(cfg, progress) else None
    rows: list[dict[str, Any]] = []
    wall = 0.0
    cpu = 0.0
    snapshot: dict[str, np.ndarray] = {}

    writer = OutputWriter(
        out_path,
        config_yaml=cfg.resolved_yaml(),
        version=_version(core),
        dimension=cfg.dimension,
        coordinates=cfg.coordinates,
        force=force,
        lock=lock,
        resume_from=resumed["output"] if resumed is not None else None,
    )
    signals = _StopSignals()

    viscous = cfg.hydro.viscous
    maxima: dict[str, float] = {}
    ladder = cfg.eos.type == "lattice" and cfg.eos.fallback
    eos_rungs: dict[str, list[int]] = {name: [] for name in EOS_RUNGS} if ladder else {}
    rung_changes: list = [0, 0.0]

    freezeout_on = cfg.freezeout.criterion != "off"
    frozen_at_start: list[int] = []
    last_good = LastGood()  # the state an engine failure falls back to (relsph.failure)
    # an engine copy doubles the engine's memory: only where half the free memory holds it
    from relsph.resources import available_memory

    free = available_memory()
    engine_copies = free is None or 2.0 * sum(b for _, b in sim.memory()) < free

    def keep_between_snapshots() -> None:
        if engine_copies:
            last_good.keep_engine(sim)
        else:
            last_good.keep(sim)

    def record() -> None:
        nonlocal snapshot
        start = time.perf_counter()
        snapshot = {k: np.asarray(v) for k, v in sim.snapshot().items()}
        cost = time.perf_counter() - start
        if freezeout_on and not frozen_at_start and "frozen" in snapshot:
            frozen_at_start.append(int(np.count_nonzero(snapshot["frozen"])))
            if frozen_at_start[0] == particles:
                field_name = cfg.freezeout.criterion
                unit = " GeV" if field_name == "temperature" else " GeV/fm^3"
                values = snapshot.get(field_name)
                top = f" (largest {float(np.max(values)):.4g}{unit})" if values is not None and values.size else ""
                add_warning(_warning(
                    f"freezeout.{field_name} = {cfg.freezeout.value:g}{unit} is above the initial {field_name} "
                    f"of every particle{top}: every particle starts frozen out and the freeze-out "
                    "surface stays empty"
                ))  # fmt: skip
        if viscous:  # a diagnostic the engine does not report shows as n/a in the summary
            for key in MAXIMA:
                if key in snapshot and snapshot[key].size:
                    maxima[key] = max(maxima.get(key, 0.0), float(np.max(snapshot[key])))
        if ladder and "eos_rung" in snapshot:
            codes = np.asarray(snapshot["eos_rung"]).astype(np.int64)
            for k, name in enumerate(EOS_RUNGS):
                eos_rungs[name].append(int(np.count_nonzero(codes == k)))
            if "eos_rung_changes" in snapshot:
                rung_changes[0] = int(np.sum(snapshot["eos_rung_changes"]))
                rung_changes[1] = float(np.sum(snapshot["eos_rung_entropy"]))
        writer.write_snapshot(float(sim.tau), snapshot)
        log.info("snapshot %d at tau = %.6g fm/c (step %d)", writer.n_snapshots, float(sim.tau), int(sim.steps))
        row = _conservation_row(sim)
        writer.append_conservation(row)
        rows.append(row)
        last_good.keep(sim, snapshot, row, cost=cost)

    history_every = cfg.output.history_every
    history_steps: list[int] = []
    current_target = [times[0]]  # the time the engine steps towards (a failure's replay needs it)
    first_target = 0  # index into times of the target being worked on (a resumed run skips the earlier)
    recorded_tau = math.nan
    chunk = 1

    def loop_state(target_index: int) -> dict[str, Any]:
        """What the run loop has gathered so far, for a checkpoint (restored by a resume)."""
        return {
            "target_index": target_index, "recorded_tau": recorded_tau, "chunk": chunk, "wall": wall, "cpu": cpu,
            "rows": [{k: np.asarray(v).tolist() for k, v in r.items()} for r in rows],
            "maxima": maxima, "eos_rungs": eos_rungs, "eos_rung_changes": rung_changes,
            "frozen_at_start": frozen_at_start, "warnings": warnings, "history_steps": history_steps,
        }

    def save_checkpoint(target_index: int) -> None:
        start = time.perf_counter()
        write_checkpoint(ckpt_path, engine_state=sim.state_bytes(), output=writer.contents(),
                         loop=loop_state(target_index), config_sha256=cfg_sha, version=_version(core),
                         step=int(sim.steps), tau=float(sim.tau))
        log.info("checkpoint at step %d, tau = %.6g fm/c (%.3f s)", int(sim.steps), float(sim.tau),
                 time.perf_counter() - start)

    if resumed is not None:
        state = resumed["loop"]
        first_target, recorded_tau, chunk = int(state["target_index"]), float(state["recorded_tau"]), int(state["chunk"])
        wall, cpu = float(state["wall"]), float(state["cpu"])
        rows[:] = [{k: np.asarray(v, dtype=np.float64) for k, v in r.items()} for r in state["rows"]]
        maxima.update(state["maxima"])
        eos_rungs.update(state["eos_rungs"])
        rung_changes[:] = state["eos_rung_changes"]
        frozen_at_start[:] = state["frozen_at_start"]
        warnings[:] = state["warnings"]
        history_steps[:] = state["history_steps"]
        log.info("resumed from %s at step %d, tau = %.6g fm/c", ckpt_path, int(sim.steps), float(sim.tau))

    def record_history(data: Optional[dict[str, np.ndarray]] = None) -> None:
        """history/NNNN of the current step (once per step; ``data``: a snapshot taken at it)."""
        step = int(sim.steps)
        if history_every is None or (history_steps and history_steps[-1] == step):
            return
        fields = data if data is not None else {k: np.asarray(v) for k, v in sim.snapshot().items()}
        writer.write_history(float(sim.tau), step, fields)
        history_steps.append(step)
        log.debug("history step %d at tau = %.6g fm/c", step, float(sim.tau))

    def run_attrs(status: str) -> None:
        attrs: dict[str, Any] = dict(
            particles=particles,
            steps=int(sim.steps),
            wall_seconds=float(wall),
            cpu_seconds=float(cpu),
            threads=int(threads),
            regulated=int(getattr(sim, "regulated", 0)),
            knudsen_cuts=int(getattr(sim, "knudsen_cuts", 0)),
            status=status,
            warnings="\n".join(warnings),
        )
        if cfg.freezeout.criterion != "off":
            attrs.update(frozen=int(sim.frozen), isolated=int(sim.isolated), frozen_out=bool(sim.finished))
        writer.set_run(**attrs)

    def write_failure(message: str) -> Optional[FailureReport]:
        """After an engine failure: the last good state as a snapshot (unless it is one already)
        and the ``failure`` group. None when there is no good state to report from."""
        last_good.replay(sim, current_target[0], core.EngineError)
        if not last_good.snapshot:
            return None
        try:
            failed = {k: np.asarray(v) for k, v in sim.snapshot().items()}
        except Exception:  # the failed state cannot be read back: report without it
            failed = {}
        if classify(message) in BEFORE_THE_STEP and failed and first_non_finite(failed) < 0:
            if last_good.step != int(sim.steps):
                last_good.keep(sim, failed, _conservation_row(sim), written=False)
        settings = make_settings(cfg, core)
        report = failure_report(
            message, last_good, failed, float(sim.tau), int(sim.steps), float(settings.sph.h),
            float(settings.sph.h_eta), position_columns(cfg.dimension, cfg.coordinates), cfg.coordinates,
        )  # fmt: skip
        if not last_good.written:
            writer.write_snapshot(last_good.tau, last_good.snapshot, last_good=True)
            writer.append_conservation(last_good.conservation)
            rows.append(last_good.conservation)
        writer.write_failure(report)
        log.info(
            "failure: %s of particle %d at tau = %.6g fm/c; last good state tau = %.6g fm/c (step %d), "
            "%d copies kept in %.3f s", report.cause, report.particle, report.tau, last_good.tau,
            last_good.step, last_good.copies, last_good.copy_seconds,
        )  # fmt: skip
        return report

    def failure_message(message: str, report: Optional[FailureReport]) -> str:
        text = " ".join(message.split())
        if report is None:
            return text
        return (
            f"{text.rstrip('.')}; the last good state ({tname} = {report.tau_last_good:.6g} fm/c, step "
            f"{report.step_last_good}) and a failure report (group failure) are in {out_path}"
        )

    def finished() -> bool:  # the engine stopped because every particle froze out
        return cfg.freezeout.stop_when_frozen and bool(sim.finished)

    status = "ok"
    publish = True
    surface_elements = 0
    tname = "t" if cfg.coordinates == "cartesian" else "tau"
    try:
        try:
            signals.__enter__()
            run_attrs("running")
            if resumed is None:
                record()
                record_history(snapshot)
                recorded_tau = float(sim.tau)
            else:  # an engine copy where it fits (snapshot() refreshes dead particles: skip_dead)
                keep_between_snapshots()
            for target_index, target in enumerate(times):
                if target_index < first_target:
                    continue
                while sim.tau < target and not finished():
                    current_target[0] = target
                    if last_good.due(int(sim.steps)):
                        keep_between_snapshots()
                    w0, c0 = time.perf_counter(), time.process_time()
                    ask = chunk
                    for every in (history_every, checkpoint_every):  # stop on every N-th step
                        if every is not None:
                            ask = min(ask, every - int(sim.steps) % every)
                    done = int(sim.advance(target, ask))
                    dw = time.perf_counter() - w0
                    last_good.advanced(dw)
                    wall += dw
                    cpu += time.process_time() - c0
                    signals.check()
                    if done <= 0 and sim.tau < target and not finished():
                        raise RunError(
                            f"relsph: run: the engine made no progress at tau={sim.tau:.6g} "
                            f"towards {target:.6g}"
                        )
                    # aim for one return from the engine every PROGRESS_INTERVAL seconds
                    per_step = dw / max(done, 1)
                    want = int(PROGRESS_INTERVAL / per_step) if per_step > 0 else MAX_CHUNK
                    chunk = max(1, min(MAX_CHUNK, want, 2 * chunk))
                    log.debug(
                        "tau = %.6g fm/c, step %d, dt = %.3e fm/c, %d steps in %.3f s",
                        float(sim.tau), int(sim.steps), float(sim.last_dt), done, dw,
                    )  # fmt: skip
                    if bar is not None:
                        bar.update(float(sim.tau), int(sim.steps), float(sim.last_dt))
                    if history_every is not None and int(sim.steps) % history_every == 0:
                        record_history()
                    if checkpoint_every is not None and done > 0 and int(sim.steps) % checkpoint_every == 0:
                        save_checkpoint(target_index)
                if float(sim.tau) != recorded_tau:  # (a stop right after a snapshot has it already)
                    record()
                    recorded_tau = float(sim.tau)
                if finished():
                    missed = [t for t in times if t > float(sim.tau)]
                    if missed:
                        add_warning(_warning(
                            f"output.times {', '.join(f'{t:g}' for t in missed)} not reached: every particle "
                            f"had frozen out at {tname} = {float(sim.tau):.4g} fm/c (freezeout.stop_when_frozen)"
                        ))  # fmt: skip
                    break
            record_history(snapshot)  # the last step (the final snapshot was taken at it)
        except core.EngineError as exc:
            status = f"failed: {' '.join(str(exc).split())}"
            try:
                report = write_failure(str(exc))
            except (OutputError, OSError) as write_exc:  # the run's own message matters more
                log.warning("relsph: output: the failure report was not written: %s", write_exc)
                report = None
            raise RunError(failure_message(str(exc), report)) from None
        except RunError as exc:
            status = f"failed: {exc}"
            raise
        except KeyboardInterrupt:
            status = "interrupted"
            raise
        except OutputError as exc:
            status = f"failed: {exc}"
            publish = False
            raise RunError(str(exc)) from None
        except OSError as exc:
            status = f"failed: {exc}"
            publish = False
            raise RunError(f"relsph: output: cannot write {out_path}: {exc}") from None
        except BaseException as exc:
            status = f"failed: {type(exc).__name__}: {exc}"
            raise
    finally:
        signals.__exit__()
        if bar is not None:
            bar.close()
        try:
            if not writer.closed and publish:
                if cfg.freezeout.criterion != "off":  # also after a failure: what it has
                    surface = sim.freezeout_surface()
                    surface_elements = int(len(next(iter(surface.values()), [])))
                    if status == "ok" and surface_elements == 0 and frozen_at_start and frozen_at_start[0] < particles:
                        add_warning(_warning(
                            f"no particle crossed freezeout.{cfg.freezeout.criterion} = {cfg.freezeout.value:g} "
                            f"by {tname} = {float(sim.tau):.4g} fm/c: the freeze-out surface is empty"
                        ))  # fmt: skip
                    writer.write_freezeout(surface, cfg.freezeout.criterion, cfg.freezeout.value)
                if cfg.sources:
                    writer.write_sources(sim.source_history(), [src.model_dump(mode="json") for src in cfg.sources])
                    writer.write_conservation_steps(sim.conservation_steps())
                run_attrs(status)
        except OutputError as exc:
            publish = False
            raise RunError(str(exc)) from None
        except OSError as exc:
            publish = False
            raise RunError(f"relsph: output: cannot write {out_path}: {exc}") from None
        finally:
            writer.close(publish=publish)
            if checkpoint_every is not None and status != "interrupted":
                remove_checkpoint(ckpt_path)  # an interrupted run keeps it for --resume

    log.info(
        "run %s: %d steps, final tau = %.6g fm/c, %.3f s wall, %d snapshots, %d surface elements",
        status, int(sim.steps), float(sim.tau), wall, writer.n_snapshots, surface_elements,
    )  # fmt: skip
    log.info(
        "last good state: %d copies between snapshots in %.3f s (%.2f %% of the wall time)",
        last_good.copies, last_good.copy_seconds, 100.0 * last_good.copy_seconds / wall if wall > 0 else 0.0,
    )  # fmt: skip
    causality: dict[str, int] = {}
    if viscous and "causality" in snapshot:
        codes = np.asarray(snapshot["causality"]).astype(np.int64)
        causality = {name: int(np.count_nonzero(codes == k)) for k, name in enumerate(CAUSALITY_CLASSES)}
    steps = int(sim.steps)
    work = particles * steps
    us = wall * 1e6 / work if work > 0 else math.nan
    return RunResult(
        tau=float(sim.tau),
        steps=steps,
        particles=particles,
        wall_seconds=wall,
        cpu_seconds=cpu,
        threads=threads,
        us_per_particle_step=us,
        us_per_particle_step_core=us * threads,
        conservation=_stack(rows),
        snapshot=snapshot,
        output=out_path,
        snapshots_written=writer.n_snapshots,
        neighbour_rebuilds=int(sim.neighbour_rebuilds),
        status=status,
        tau0=tau0,
        dimension=int(cfg.dimension),
        coordinates=cfg.coordinates,
        shear=bool(cfg.hydro.shear.on),
        bulk=bool(cfg.hydro.bulk.on),
        viscous_initialisation=cfg.viscous_initialisation(),
        regulated=int(getattr(sim, "regulated", 0)),
        knudsen_cuts=int(getattr(sim, "knudsen_cuts", 0)),
        causality=causality,
        maxima=maxima,
        charges=list(cfg.hydro.charges),
        eos=cfg.eos.type,
        eos_rungs=eos_rungs,
        eos_rung_changes=rung_changes[0],
        eos_rung_entropy=rung_changes[1] / float(rows[0]["entropy"]) if rows and float(rows[0]["entropy"]) else 0.0,
        frozen=int(sim.frozen) if cfg.freezeout.criterion != "off" else 0,
        isolated=int(sim.isolated) if cfg.freezeout.criterion != "off" else 0,
        frozen_out=finished(),
        conservation_steps=(
            {k: np.asarray(v) for k, v in sim.conservation_steps().items()} if cfg.sources else {}
        ),
        frozen_at_start=frozen_at_start[0] if frozen_at_start else 0,
        surface_elements=surface_elements,
        warnings=warnings,
        viscous_where=_viscous_where(cfg, snapshot) if viscous else {},
    )


def _viscous_where(cfg: RunConfig, snapshot: dict[str, np.ndarray]) -> dict[str, tuple[int, float, float]]:
    """Count and temperature range (GeV) of the acausal particles, of those with a Knudsen number
    above 1 and of those at the regulator's cap, in a snapshot."""
    T = snapshot.get("temperature")
    if T is None or T.size == 0:
        return {}
    masks: dict[str, np.ndarray] = {}
    if "causality" in snapshot:
        masks["acausal"] = np.asarray(snapshot["causality"]).astype(np.int64) == 2
    kn = [np.asarray(snapshot[k]) for k in ("knudsen_shear", "knudsen_bulk") if k in snapshot]
    if kn:
        masks["knudsen"] = np.any(np.stack(kn) > 1.0, axis=0)
    cap = cfg.hydro.regulator.max_inverse_reynolds
    if cap and "inverse_reynolds_shear" in snapshot:
        masks["capped"] = np.asarray(snapshot["inverse_reynolds_shear"]) >= float(cap) * (1.0 - 1e-6)
    out: dict[str, tuple[int, float, float]] = {}
    for name, mask in masks.items():
        n = int(np.count_nonzero(mask))
        out[name] = (n, float(T[mask].min()), float(T[mask].max())) if n else (0, math.nan, math.nan)
    return out


# ---------------------------------------------------------------------------------- summary


def conservation_changes(conservation: dict[str, np.ndarray]) -> dict[str, Any]:
    """Changes from the first to the last conservation row:

    - ``energy``: relative change of energy + longitudinal_work,
    - ``momentum``: change of each momentum component divided by (energy + longitudinal_work)
      of the first row,
    - ``entropy``: relative change of the entropy.
    """

    def rel(new: float, old: float) -> float:
        return (new - old) / abs(old) if old != 0 else math.nan

    out: dict[str, Any] = {}
    energy = conservation.get("energy")
    if energy is None or len(energy) == 0:
        return out
    work = conservation.get("longitudinal_work", np.zeros_like(energy))
    total = energy + work
    deposited = conservation.get("deposited_energy")
    if deposited is not None and len(deposited):
        # E_fluid(tau) + work - E_fluid(tau0) - deposited, relative to E_fluid(tau0) + deposited
        out["deposited_energy"] = float(deposited[-1] - deposited[0])
        balance = float(total[-1] - total[0]) - out["deposited_energy"]
        out["energy_balance"] = balance / abs(float(total[0]) + out["deposited_energy"])
        total = total - (deposited - deposited[0])
    out["energy"] = rel(float(total[-1]), float(total[0]))
    mom = conservation.get("momentum")
    if mom is not None and len(mom):
        mom = np.asarray(mom).reshape(len(mom), -1)
        scale = abs(float(total[0]))
        dmom = conservation.get("deposited_momentum")
        if dmom is not None and len(dmom):
            mom = mom - np.asarray(dmom).reshape(len(dmom), -1)  # what the sources did not give
        out["momentum"] = [
            (float(mom[-1, k]) - float(mom[0, k])) / scale if scale else math.nan
            for k in range(mom.shape[1])
        ]
    s = conservation.get("entropy")
    if s is not None and len(s):
        out["entropy"] = rel(float(s[-1]), float(s[0]))
    q = conservation.get("charges")
    if q is not None and len(q):
        q = np.asarray(q).reshape(len(q), -1)
        # change of each total charge, relative to its initial value (absolute where that is 0)
        out["charges"] = [
            (float(q[-1, k]) - float(q[0, k])) / (abs(float(q[0, k])) or 1.0) for k in range(q.shape[1])
        ]
    return out


#: Energy the scheme adds outside the equations of motion, columns of the per-step table
#: (cumulative GeV, part of ``energy``): the regulator, and dead particles coming back to life.
SCHEME_ENERGY_TERMS = ("regulator_energy", "revival_energy")


def step_energy_balance(steps: dict[str, np.ndarray], accounted: bool = False) -> np.ndarray:
    """Per row of the engine's per-step table (``RunResult.conservation_steps``):
    E(tau) + work(tau) - E(tau0) - work(tau0) - (deposited(tau) - deposited(tau0)), relative to
    E(tau0) + work(tau0) + deposited(tau) - deposited(tau0) (as ``energy_balance`` of
    :func:`conservation_changes`). ``accounted``: minus the energy the regulator and revived
    dead particles added (:data:`SCHEME_ENERGY_TERMS`), i.e. what the time stepping and the
    discretisation leave. Empty without the table."""
    energy = steps.get("energy")
    if energy is None or len(energy) == 0:
        return np.zeros(0)
    total = np.asarray(energy, dtype=np.float64) + np.asarray(steps["longitudinal_work"], dtype=np.float64)
    deposited = np.asarray(steps["deposited_energy"], dtype=np.float64)
    gained = deposited - deposited[0]
    if accounted:
        for key in SCHEME_ENERGY_TERMS:
            if key in steps:
                term = np.asarray(steps[key], dtype=np.float64)
                gained = gained + term - term[0]
    return (total - total[0] - gained) / np.abs(total[0] + deposited - deposited[0])


def _fmt(x: float, spec: str = ".3e") -> str:
    return "n/a" if x is None or not math.isfinite(x) else format(x, spec)


def _viscous_notes(result: RunResult) -> list[str]:
    """What the causality and Knudsen counts mean, and where they and the regulator are (the
    temperature range of those particles in the last snapshot)."""

    def where(name: str) -> str:
        n, lo, hi = result.viscous_where.get(name, (0, math.nan, math.nan))
        return f"{n} at T {lo:.3g}-{hi:.3g} GeV" if n else "none"

    notes = [
        "    meaning: acausal = a necessary causality condition of the second-order equations fails "
        "(docs/physics.md §7); Knudsen > 1 = the gradients are too steep for viscous hydrodynamics. "
        "Both are usual in the cold, dilute edge and matter only where the fluid is hot",
    ]
    if result.viscous_where:
        notes.append(
            f"    where (last snapshot)        acausal {where('acausal')}; Knudsen > 1 {where('knudsen')}"
            + (f"; at the regulator cap {where('capped')}" if "capped" in result.viscous_where else "")
        )
    steps = result.conservation_steps
    energy = result.conservation.get("regulator_energy")
    if result.regulated and energy is not None and len(energy):
        notes.append(
            f"    regulator                    added {float(energy[-1] - energy[0]):+.4g} GeV by scaling pi, Pi back "
            "(hydro.regulator; part of the energy and entropy changes above)"
        )
    del steps
    return notes


def format_summary(result: RunResult) -> str:
    """A one-screen summary of a run: size, cost and conservation."""
    from relsph.output import position_columns

    changes = conservation_changes(result.conservation)
    axes = (
        position_columns(result.dimension, result.coordinates)
        if result.dimension
        else [str(k) for k in range(len(changes.get("momentum", [])))]
    )
    tname = "t" if result.coordinates == "cartesian" else "tau"
    lines = [
        f"relsph: run {result.status}",
        f"  particles            {result.particles}",
        f"  steps                {result.steps}",
        f"  final {tname:<14} {result.tau:.4f} fm/c"
        + ("  (every particle had frozen out)" if result.frozen_out else ""),
        f"  wall time            {result.wall_seconds:.3f} s",
        f"  CPU time             {result.cpu_seconds:.3f} s",
        f"  threads              {result.threads}",
        f"  cost                 {_fmt(result.us_per_particle_step, '.4g')} µs/particle-step"
        f"  ({_fmt(result.us_per_particle_step_core, '.4g')} per core)",
        "  conservation (last snapshot vs initial state):",
        f"    energy + longitudinal work   {_fmt(changes.get('energy', math.nan), '+.3e')} (relative)",
    ]
    if "deposited_energy" in changes:
        lines.append(f"    deposited by sources         {changes['deposited_energy']:.6g} GeV")
        lines.append(
            f"    E(tau) + work - E(tau0) - deposited   {_fmt(changes['energy_balance'], '+.3e')} (relative)"
        )
        balance = step_energy_balance(result.conservation_steps)
        if balance.size:
            worst = int(np.argmax(np.abs(balance)))
            tau_worst = float(result.conservation_steps["tau"][worst])
            lines.append(
                f"      largest over {balance.size} steps       {_fmt(float(balance[worst]), '+.3e')} "
                f"(at {tname} = {tau_worst:.4g} fm/c)"
            )
            steps = result.conservation_steps
            terms = [(k, float(steps[k][-1] - steps[k][0])) for k in SCHEME_ENERGY_TERMS if k in steps]
            if any(v != 0.0 for _, v in terms):
                for key, value in terms:
                    lines.append(f"      of it {key.replace('_', ' '):<18} {value:+.4g} GeV")
                rest = step_energy_balance(steps, accounted=True)
                w = int(np.argmax(np.abs(rest)))
                lines.append(
                    f"      the rest, largest              {_fmt(float(rest[w]), '+.3e')} "
                    f"(at {tname} = {float(steps['tau'][w]):.4g} fm/c)"
                )
    for name, value in zip(axes, changes.get("momentum", [])):
        lines.append(f"    momentum {name:<6} / energy     {_fmt(value, '+.3e')}")
    lines.append(f"    entropy                      {_fmt(changes.get('entropy', math.nan), '+.3e')} (relative)")
    if result.charges:
        for name, value in zip(("B", "S", "Q"), changes.get("charges", [])):
            if name in result.charges:
                lines.append(f"    charge {name}                     {_fmt(value, '+.3e')} (relative)")
    if result.eos_rungs:
        last = ", ".join(f"{name} {counts[-1]}" for name, counts in result.eos_rungs.items() if counts)
        lines.append(f"  EoS ladder (last snapshot)    {last}")
        lines.append(
            f"  EoS rung changes              {result.eos_rung_changes} (energy and charges kept; "
            f"entropy {_fmt(result.eos_rung_entropy, '+.3e')} relative)"
        )
    if result.shear or result.bulk:
        sectors = [name for name, on in (("shear", result.shear), ("bulk", result.bulk)) if on]
        m = result.maxima

        def both(kind: str) -> str:
            return ", ".join(
                f"{name} {_fmt(m.get(f'{kind}_{name}', math.nan), '.3e')}" for name in sectors
            )

        counts = (
            ", ".join(f"{name} {result.causality[name]}" for name in CAUSALITY_CLASSES)
            if result.causality
            else "n/a"
        )
        lines += [
            f"  viscosity            {' + '.join(sectors)}, initial state {result.viscous_initialisation}",
            f"    max inverse Reynolds         {both('inverse_reynolds')}",
            f"    max Knudsen                  {both('knudsen')}",
            f"    causality (last snapshot)    {counts}",
            f"    regulator actions            {result.regulated}",
            f"    made ideal (Knudsen)         {result.knudsen_cuts}",
        ]
        lines += _viscous_notes(result)
    if result.frozen or result.frozen_out:
        lines.append(
            f"  frozen out           {result.frozen} of {result.particles} particles "
            f"({result.frozen_at_start} already in the initial state, {result.isolated} isolated above "
            f"the threshold); surface {result.surface_elements} elements"
        )
    lines.append(f"  output               {result.output} ({result.snapshots_written} snapshots)")
    return "\n".join(lines)
