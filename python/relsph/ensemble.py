"""Event ensembles on dask.distributed: ``relsph ensemble CONFIG.yaml --events SPEC --out DIR``.

One event is one dask task; each task runs exactly what ``relsph run CONFIG.yaml --set
initial_conditions.path=FILE --set initial_conditions.event=N [--set threads=K]`` runs
(:func:`relsph.config.apply_overrides`, :func:`relsph.config.config_from_dict`,
:func:`relsph.run.run_simulation`), so ``DIR/event_NNNN.h5`` is that command's output file.
``DIR/index.csv`` has one row per event (:data:`INDEX_COLUMNS`, docs/ensembles.md), rewritten
after every finished event; a rerun skips the events whose row says ``ok`` and whose file
exists, so a killed ensemble loses only the events in flight. A failed event is retried once
and then recorded with its error; the other events run on.

SPEC (:func:`parse_events`): ``FILE.h5`` or ``FILE.h5:a-b`` (TRENTo HDF5, datasets event_a ..
event_b), a folder of TRENTo text grids, CCAKE/ICCING files (comma-separated paths, shell
patterns, or ``@LIST`` with one path per line), or ``generate:N`` (the built-in generator,
:mod:`relsph.ic.glauber`, writes ``DIR/initial_states.h5`` first).

Needs ``pip install 'relsph[ensemble]'`` (dask.distributed, tqdm).
"""

from __future__ import annotations

import contextlib
import csv
import glob
import hashlib
import io
import json
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np
import yaml

from relsph.errors import one_line

__all__ = [
    "INDEX_COLUMNS",
    "EnsembleError",
    "EventSource",
    "parse_events",
    "event_overrides",
    "config_hash",
    "run_event",
    "run_events",
    "read_index",
    "ensemble_average",
]

#: Columns of DIR/index.csv (units: b fm; mult as in the initial-state file; seconds; the
#: freeze-out volume fm^3 per unit eta_s in (2+1)D; the pi+ yield per unit eta_s in (2+1)D).
INDEX_COLUMNS = (
    "event", "status", "file", "source", "dataset", "seed", "b", "npart", "mult", "centrality",
    "particles", "steps", "cpu_seconds", "wall_seconds", "attempts",
    "eps2_initial", "eps3_initial", "eps_p_final", "mean_vt_final",
    "freezeout_volume", "pi_plus_yield", "config_hash", "error",
)  # fmt: skip
#: Which initial_conditions.type each SPEC kind needs.
KIND_TYPE = {"trento_h5": "trento", "trento_text": "trento", "ccake": "ccake", "generate": "trento"}
#: The generated initial states of ``generate:N``.
GENERATED = "initial_states.h5"
#: pi+ (PDG 211): Bose statistics, one spin state.
PI_PLUS_PDGID = 211
#: Seconds to wait for a scheduler given by address.
CONNECT_TIMEOUT = 10.0


class EnsembleError(ValueError):
    """Bad ensemble input; the message is one line ``relsph: ensemble: ...``."""

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message, "relsph: ensemble: "))


@dataclass
class EventSource:
    """One event of the ensemble: its number, the initial-state file and (HDF5) dataset."""

    event: int
    kind: str
    path: str
    dataset: Optional[int] = None
    properties: dict[str, Any] = field(default_factory=dict)


# ----------------------------------------------------------------------------------- SPEC


def _natural(path: Path) -> tuple[Any, ...]:
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name))


def _hdf5_events(path: Path, select: Optional[tuple[int, int]]) -> list[EventSource]:
    import h5py

    from relsph.ic.trento import _EVENT

    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise EnsembleError(f"--events {path}: cannot read as HDF5: {' '.join(str(exc).split())}") from None
    out = []
    with h5:
        numbers = sorted(int(m.group(1)) for name in h5.keys() if (m := _EVENT.match(name)))
        for n in numbers:
            if select is not None and not (select[0] <= n <= select[1]):
                continue
            props = {}
            for key, value in h5[f"event_{n}"].attrs.items():
                value = np.asarray(value)
                if value.shape == () and value.dtype.kind in "fiu":
                    props[str(key)] = value.item()
            out.append(EventSource(n, "trento_h5", str(path.resolve()), n, props))
    if not out:
        what = f" in {select[0]}-{select[1]}" if select is not None else ""
        raise EnsembleError(f"--events {path}: no dataset event_N{what} (not a TRENTo HDF5 file?)")
    return out


def _text_header(path: Path) -> dict[str, Any]:
    """The ``# key = value`` header of a TRENTo text grid (the grid itself is read by the task)."""
    props: dict[str, Any] = {}
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                s = line.strip()
                if not s.startswith("#"):
                    break
                key, eq, value = s[1:].partition("=")
                if eq:
                    with contextlib.suppress(ValueError):
                        props[key.strip()] = float(value)
    except (OSError, UnicodeDecodeError):
        pass  # the task reports the unreadable file
    return props


def parse_events(spec: str, base_dir: Union[str, Path, None] = None) -> tuple[str, list[EventSource]]:
    """``(kind, events)`` of a SPEC (module docstring); ``generate:N`` gives ``("generate", [])``
    with N in ``events`` filled in by :func:`run_events`. Paths are relative to ``base_dir``
    (default: the current directory)."""
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    spec = str(spec).strip()
    if not spec:
        raise EnsembleError("--events is empty")
    m = re.fullmatch(r"generate:(\d+)", spec)
    if m:
        n = int(m.group(1))
        if n < 1:
            raise EnsembleError(f"--events {spec}: names no events (N must be >= 1)")
        return "generate", [EventSource(k, "generate", "") for k in range(n)]
    if spec.startswith("generate"):
        raise EnsembleError(f"--events {spec}: expected generate:N with N >= 1")

    from relsph.ic.trento import HDF5_SUFFIXES

    m = re.fullmatch(r"(.+?):(\d+)-(\d+)", spec)
    if m and Path(m.group(1)).suffix.lower() in HDF5_SUFFIXES:
        a, b = int(m.group(2)), int(m.group(3))
        if b < a:
            raise EnsembleError(f"--events {spec}: empty range {a}-{b}")
        path = base / m.group(1)
        if not path.is_file():
            raise EnsembleError(f"--events {spec}: file not found: {path}")
        return "trento_h5", _hdf5_events(path, (a, b))
    single = base / spec
    if single.is_file() and single.suffix.lower() in HDF5_SUFFIXES:
        return "trento_h5", _hdf5_events(single, None)
    if single.is_dir():
        files = sorted((p for p in single.iterdir() if p.is_file() and not p.name.startswith(".")), key=_natural)
        if not files:
            raise EnsembleError(f"--events {spec}: the folder holds no files")
        return "trento_text", [EventSource(k, "trento_text", str(p.resolve()), None, _text_header(p))
                               for k, p in enumerate(files)]  # fmt: skip
    # CCAKE / ICCING files: @LIST, comma-separated paths, shell patterns
    items: list[str]
    if spec.startswith("@"):
        listing = base / spec[1:]
        try:
            lines = listing.read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            raise EnsembleError(f"--events {spec}: cannot read the list: {exc}") from None
        items = [ln.strip() for ln in lines if ln.strip() and not ln.strip().startswith("#")]
        root = listing.parent
    else:
        items = [s.strip() for s in spec.split(",") if s.strip()]
        root = base
    paths: list[Path] = []
    for item in items:
        if any(c in item for c in "*?["):
            matched = sorted((Path(p) for p in glob.glob(str(root / item))), key=_natural)
            if not matched:
                raise EnsembleError(f"--events: pattern {item!r} matches no file")
            paths.extend(matched)
        else:
            paths.append(root / item)
    if not paths:
        raise EnsembleError(f"--events {spec}: names no events")
    # a missing or unreadable file among many is recorded as a failed event, not refused here
    return "ccake", [EventSource(k, "ccake", str(p.absolute()), None) for k, p in enumerate(paths)]


def event_overrides(ev: EventSource, threads: Optional[int]) -> list[str]:
    """The ``--set`` overrides that make the ensemble's config this event's (and ``threads``)."""
    key = "file" if ev.kind == "ccake" else "path"
    out = [f"initial_conditions.{key}={json.dumps(ev.path)}"]
    if ev.kind != "ccake":
        out.append(f"initial_conditions.event={'null' if ev.dataset is None else int(ev.dataset)}")
    if threads is not None:
        out.append(f"threads={int(threads)}")
    return out


def config_hash(raw: Mapping[str, Any]) -> str:
    """SHA-256 (first 16 hex digits) of the configuration mapping without the per-event keys
    (initial_conditions path/file/event): two ensembles with the same hash run the same physics."""
    data = json.loads(json.dumps(raw, default=str))
    ic = data.get("initial_conditions")
    if isinstance(ic, dict):
        for key in ("path", "file", "event"):
            ic.pop(key, None)
    text = json.dumps(data, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------------- one event


def _observables(output: Path, cfg: Any) -> dict[str, Any]:
    """Per-event observables from the output file (existing analysis functions)."""
    from relsph.analysis import AnalysisError, eccentricities, mean_transverse_velocity, momentum_anisotropy
    from relsph.output import read_output

    out: dict[str, Any] = {}
    data = read_output(output)
    snaps = data["snapshots"]
    if snaps and int(data["dimension"]) >= 2:
        with contextlib.suppress(AnalysisError, KeyError):
            ecc = eccentricities(snaps[0], (2, 3), weight="entropy")
            out["eps2_initial"], out["eps3_initial"] = abs(ecc[2]), abs(ecc[3])
        with contextlib.suppress(AnalysisError, KeyError):
            out["eps_p_final"] = momentum_anisotropy(snaps[-1])
            out["mean_vt_final"] = mean_transverse_velocity(snaps[-1])
    if cfg.freezeout.criterion != "off":
        from particle import Particle

        from relsph.freezeout import FreezeoutError, cooper_frye_yield, read_surface

        with contextlib.suppress(FreezeoutError):
            surface = read_surface(output)
            out["freezeout_volume"] = float(surface.volume) if len(surface) else 0.0
            mass = float(Particle.from_pdgid(PI_PLUS_PDGID).mass) / 1000.0  # MeV -> GeV
            out["pi_plus_yield"] = cooper_frye_yield(surface, mass, 1.0, -1)
    return out


def run_event(
    raw: Mapping[str, Any],
    base_dir: str,
    overrides: Sequence[str],
    output: str,
    log: Optional[str] = None,
) -> dict[str, Any]:
    """Run one event (a dask task): the configuration ``raw`` with ``overrides`` as ``relsph run``
    builds it, into ``output``. Never raises: returns the index row (status ``ok`` or
    ``failed``, the error as one line)."""
    from relsph.config import apply_overrides, config_from_dict
    from relsph.run import format_summary, run_simulation

    row: dict[str, Any] = {"file": Path(output).name}
    start = time.perf_counter()
    text = io.StringIO()
    try:
        cfg = config_from_dict(apply_overrides(dict(raw), list(overrides)), base_dir=base_dir)
        result = run_simulation(cfg, output=output, progress=False)
        row.update(status="ok", particles=result.particles, steps=result.steps,
                   cpu_seconds=result.cpu_seconds, wall_seconds=result.wall_seconds)  # fmt: skip
        text.write(format_summary(result) + "\n")
        row.update(_observables(Path(output), cfg))
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # every failure is recorded, one line
        message = " ".join(str(exc).split()) or type(exc).__name__
        if not message.startswith("relsph:"):
            message = f"relsph: {type(exc).__name__}: {message}"
        row.update(status="failed", error=message)
        text.write(message + "\n")
    row["task_seconds"] = time.perf_counter() - start
    if log is not None:
        with contextlib.suppress(OSError):
            with open(log, "a", encoding="utf-8") as f:
                f.write(f"# relsph ensemble event {Path(output).name}, overrides {list(overrides)}\n")
                f.write(text.getvalue())
    return row


# ----------------------------------------------------------------------------------- index


def read_index(out_dir: Union[str, Path]) -> list[dict[str, str]]:
    """The rows of ``DIR/index.csv`` (strings; empty list when there is none)."""
    path = Path(out_dir) / "index.csv"
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _write_index(out_dir: Path, rows: Mapping[int, Mapping[str, Any]]) -> None:
    tmp = out_dir / "index.csv.tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(INDEX_COLUMNS), extrasaction="ignore")
        writer.writeheader()
        for k in sorted(rows):
            writer.writerow({key: _cell(rows[k].get(key, "")) for key in INDEX_COLUMNS})
    os.replace(tmp, out_dir / "index.csv")


def _cell(value: Any) -> Any:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return value


# ----------------------------------------------------------------------------------- ensembles


def _raw_config(cfg: Union[str, Path, Mapping[str, Any]], overrides: Sequence[str]) -> tuple[dict[str, Any], Path]:
    from relsph.config import ConfigError, apply_overrides, yaml_load

    if isinstance(cfg, Mapping):
        return apply_overrides(dict(cfg), list(overrides)), Path.cwd()
    path = Path(cfg)
    try:
        data = yaml_load(path.read_text(encoding="utf-8")) or {}
    except FileNotFoundError:
        raise ConfigError(f"file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: {getattr(exc, 'problem', None) or 'invalid YAML'}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of keys")
    return apply_overrides(data, list(overrides)), path.resolve().parent


def _connect(client: Any, scheduler: Optional[str], workers: int) -> tuple[Any, Any]:
    """(client, cluster we started or None)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise EnsembleError("needs dask.distributed: pip install 'relsph[ensemble]'") from None
    if client is not None:
        return client, None
    if scheduler:
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT), None
        except (OSError, TimeoutError, ValueError) as exc:
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise EnsembleError(f"--scheduler {scheduler}: no scheduler answers ({reason}); nothing started") from None
    if workers < 1:
        raise EnsembleError(f"--workers must be >= 1, got {workers}")
    # No dashboard; the scheduler's own HTTP server (metrics) on a free port, not 8787: a second
    # cluster on the machine would otherwise warn that the port is taken.
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           scheduler_kwargs={"dashboard_address": ":0"})
    return Client(cluster), cluster


def _generate(out_dir: Path, n: int, raw: Mapping[str, Any], generator: Mapping[str, Any],
              seed: int, centrality: Optional[tuple[float, float]], calibration: int,
              force: bool) -> list[EventSource]:  # fmt: skip
    """``generate:N``: write (or reuse) DIR/initial_states.h5, return its events."""
    import h5py

    from relsph.ic.glauber import GlauberParameters, generate_events, write_events

    ic = raw.get("initial_conditions") or {}
    values = dict(generator)
    if ic.get("grid_spacing") is not None:
        values.setdefault("grid_step", float(ic["grid_spacing"]))
    if ic.get("grid_max") is not None:
        values.setdefault("grid_max", float(ic["grid_max"]))
    params = GlauberParameters.from_dict(values)
    request = {"n_events": n, "base_seed": int(seed), "centrality": list(centrality) if centrality else None,
               "calibration": int(calibration), **params.as_dict()}  # fmt: skip
    path = out_dir / GENERATED
    if path.is_file():
        with h5py.File(path, "r") as f:
            stored = json.loads(str(f.attrs.get("request", "null")))
        if stored == json.loads(json.dumps(request)):
            return _hdf5_events(path, None)
        if not force:
            raise EnsembleError(f"{path} was generated with other settings ({stored}); use another --out or --force")
    events, meta = generate_events(params, n, seed=seed, centrality=centrality,
                                   calibration=calibration)  # fmt: skip
    meta["request"] = json.dumps(request)
    write_events(path, events, params, meta)
    return _hdf5_events(path, None)


def run_events(
    cfg: Union[str, Path, Mapping[str, Any]],
    events: Union[str, Sequence[EventSource]],
    client: Any = None,
    out_dir: Union[str, Path] = "ensemble",
    *,
    overrides: Sequence[str] = (),
    workers: int = 2,
    threads_per_event: Optional[int] = 1,
    scheduler: Optional[str] = None,
    force: bool = False,
    progress: Optional[bool] = None,
    retries: int = 1,
    generator: Optional[Mapping[str, Any]] = None,
    seed: int = 0,
    centrality: Optional[tuple[float, float]] = None,
    calibration: int = 2000,
) -> list[dict[str, Any]]:
    """Run the events of ``events`` (a SPEC or :class:`EventSource` list) for the configuration
    ``cfg`` (a YAML path or mapping, ``overrides`` applied as ``--set``) on ``client`` (a
    ``distributed.Client``; None: the scheduler at ``scheduler``, else a LocalCluster of
    ``workers`` processes, one thread each). ``threads_per_event``: the engine's threads per
    event (``threads``; None keeps the config's). Writes ``out_dir`` (module docstring) and
    returns the index rows, ordered by event. ``generator``, ``seed``, ``centrality``,
    ``calibration``: the built-in generator's parameters for ``generate:N``."""
    raw, base_dir = _raw_config(cfg, overrides)
    if isinstance(events, str):
        spec_text = events
        kind, sources = parse_events(events)
    else:
        sources = list(events)
        spec_text = ",".join(s.path for s in sources)
        kind = sources[0].kind if sources else ""
    if not sources:
        raise EnsembleError("--events names no events")
    ic = raw.get("initial_conditions")
    ic_type = ic.get("type") if isinstance(ic, dict) else None
    need = KIND_TYPE.get(kind)
    if ic_type != need:
        raise EnsembleError(
            f"initial_conditions.type: the events ({kind.replace('_', ' ')}) need type {need}, the "
            f"configuration has {ic_type}"
        )
    if retries < 0:
        raise EnsembleError(f"retries must be >= 0, got {retries}")
    digest = config_hash({**raw, "threads": threads_per_event} if threads_per_event is not None else raw)
    out = Path(out_dir)
    previous = read_index(out)
    other = {r.get("config_hash") for r in previous} - {digest, ""}
    if other and not force:
        raise EnsembleError(
            f"{out} holds results of another configuration (config hash {sorted(other)[0]}, this one "
            f"{digest}); use another --out or --force"
        )
    client, cluster = _connect(client, scheduler, workers)  # before anything is written
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "logs").mkdir(exist_ok=True)
        if kind == "generate":
            sources = _generate(out, len(sources), raw, generator or {}, seed, centrality, calibration, force)
        (out / "ensemble.yaml").write_text(
            yaml.safe_dump({"config_hash": digest, "events": spec_text, "config": raw}, sort_keys=False),
            encoding="utf-8",
        )
        rows: dict[int, dict[str, Any]] = {}
        for r in previous:
            if r.get("config_hash") == digest:
                rows[int(r["event"])] = dict(r)
        todo = []
        for ev in sources:
            name = f"event_{ev.event:04d}.h5"
            done = rows.get(ev.event, {})
            if done.get("status") == "ok" and (out / name).is_file():
                continue
            rows[ev.event] = _base_row(ev, name, digest)
            todo.append(ev)
        _write_index(out, rows)
        _execute(client, raw, base_dir, todo, out, rows, threads_per_event, retries, progress)
    finally:
        if cluster is not None:
            client.close()
            cluster.close()
    return [rows[k] for k in sorted(rows)]


def _base_row(ev: EventSource, name: str, digest: str) -> dict[str, Any]:
    props = ev.properties
    return {
        "event": ev.event, "status": "pending", "file": name, "source": ev.path,
        "dataset": "" if ev.dataset is None else ev.dataset,
        "seed": props.get("seed", ""), "b": props.get("b", ""), "npart": props.get("npart", ""),
        "mult": props.get("mult", ""), "centrality": props.get("centrality", ""),
        "config_hash": digest, "attempts": 0,
    }  # fmt: skip


def _execute(client: Any, raw: Mapping[str, Any], base_dir: Path, todo: list[EventSource], out: Path,
             rows: dict[int, dict[str, Any]], threads: Optional[int], retries: int,
             progress: Optional[bool]) -> None:  # fmt: skip
    import sys

    from distributed import as_completed

    if not todo:
        return
    show = progress if progress is not None else sys.stderr.isatty()
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="event", desc="relsph ensemble")
    raw_plain = json.loads(json.dumps(raw, default=str))

    def submit(ev: EventSource) -> Any:
        name = f"event_{ev.event:04d}"
        rows[ev.event]["attempts"] = int(rows[ev.event].get("attempts") or 0) + 1
        return client.submit(
            run_event, raw_plain, str(base_dir), event_overrides(ev, threads), str((out / f"{name}.h5").resolve()),
            str((out / "logs" / f"{name}.log").resolve()), pure=False, key=f"relsph-{name}-{time.time_ns()}",
        )  # fmt: skip

    by_future = {}
    for ev in todo:
        by_future[submit(ev)] = ev
    queue = as_completed(list(by_future))
    try:
        for future in queue:
            ev = by_future.pop(future)
            try:
                result = future.result()
            except Exception as exc:  # the worker died or the task could not run
                result = {"status": "failed", "error": f"relsph: ensemble: task failed: {' '.join(str(exc).split())}"}
            row = rows[ev.event]
            row.update(result)
            if result.get("status") != "ok" and int(row["attempts"]) <= retries:
                again = submit(ev)
                by_future[again] = ev
                queue.add(again)
                continue
            if result.get("status") == "ok":
                row["error"] = ""
            _write_index(out, rows)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        _write_index(out, rows)


# ----------------------------------------------------------------------------------- averaging


def _centrality_of(rows: list[dict[str, str]]) -> list[float]:
    """Each row's centrality [%]: the ``centrality`` column where the initial state recorded
    one, else the fraction of the ensemble's events with a larger ``mult``."""
    given = [r.get("centrality", "") for r in rows]
    if all(g not in ("", None) for g in given):
        return [float(g) for g in given]
    mult = [float(r["mult"]) if r.get("mult") not in ("", None) else math.nan for r in rows]
    if any(math.isnan(m) for m in mult):
        raise EnsembleError("--centrality: the index has no centrality or mult for every event")
    return [100.0 * sum(o > m for o in mult) / len(mult) for m in mult]


def ensemble_average(
    out_dir: Union[str, Path],
    field: str,
    tau: float,
    centrality: Optional[tuple[float, float]] = None,
    resolution: int = 100,
    extent: Optional[float] = None,
) -> dict[str, Any]:
    """The event average of ``field`` at ``tau`` on a common x-y grid over the ``ok`` events of
    ``DIR/index.csv`` (optionally those in the centrality class ``(low, high)`` %). Each event is
    interpolated with :func:`relsph.analysis.to_grid`; a pixel averages the events that have fluid
    there. Returns ``x``, ``y`` [fm], ``mean``, ``std`` (over events), ``count`` (events per
    pixel), ``events`` (their numbers)."""
    from relsph.analysis import AnalysisError, select_snapshot, to_grid
    from relsph.output import OutputError, read_output
    from relsph.plot import PlotError, field_values

    out = Path(out_dir)
    rows = read_index(out)
    if not rows:
        raise EnsembleError(f"{out}: no index.csv (not an ensemble folder?)")
    ok = [r for r in rows if r.get("status") == "ok"]
    if centrality is not None:
        cent = _centrality_of(ok)
        ok = [r for r, c in zip(ok, cent) if centrality[0] <= c < centrality[1]]
    if not ok:
        raise EnsembleError(f"{out}: no finished event" + (f" in {centrality[0]:g}-{centrality[1]:g} %" if centrality else ""))
    mean: Optional[np.ndarray] = None
    m2: Optional[np.ndarray] = None
    count: Optional[np.ndarray] = None
    axes: list[np.ndarray] = []
    for r in ok:
        path = out / r["file"]
        try:
            data = read_output(path)
            snap = select_snapshot(data["snapshots"], tau)
            dimension, coordinates = int(data["dimension"]), str(data["coordinates"])
            values = field_values(dict(snap), field, dimension, coordinates)
        except (OutputError, AnalysisError, PlotError) as exc:
            raise EnsembleError(f"{path}: {' '.join(str(exc).split())}") from None
        sph = (yaml.safe_load(data["config"]) or {}).get("sph", {}) or {}
        h, h_eta = float(sph.get("h") or 0.0), float(sph.get("h_eta") or 1.0)
        position = np.asarray(snap["position"], dtype=np.float64).reshape(-1, dimension)
        columns = {("milne", 2): ["x", "y"], ("milne", 3): ["x", "y", "eta"],
                   ("cartesian", 2): ["x", "y"], ("cartesian", 3): ["x", "y", "z"]}.get((coordinates, dimension))  # fmt: skip
        if columns is None:
            raise EnsembleError(f"{path}: ensemble-average draws x-y maps; the run is ({dimension}+1)D {coordinates}")
        if not axes:
            half = extent if extent is not None else float(np.abs(position[:, :2]).max())
            axes = [np.linspace(-half, half, resolution) if c in ("x", "y") else np.array([0.0]) for c in columns]
        grid, _ = to_grid(position, values, axes, h, h_eta, coordinates, snap.get("volume"))
        grid = grid.reshape(resolution, resolution)
        have = np.isfinite(grid)
        if mean is None:
            mean, m2, count = np.zeros_like(grid), np.zeros_like(grid), np.zeros(grid.shape, dtype=np.int64)
        # Welford's running mean and sum of squared deviations (no cancellation)
        count[have] += 1
        delta = grid[have] - mean[have]
        mean[have] += delta / count[have]
        m2[have] += delta * (grid[have] - mean[have])
    assert mean is not None and m2 is not None and count is not None
    mean = np.where(count > 0, mean, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        var = np.where(count > 1, m2 / np.maximum(count - 1, 1), np.nan)
    return {
        "x": axes[0], "y": axes[1], "mean": mean, "std": np.sqrt(np.maximum(var, 0.0)),
        "count": count, "events": [int(r["event"]) for r in ok], "field": field, "tau": float(tau),
    }  # fmt: skip


def write_average(result: Mapping[str, Any], path: Union[str, Path]) -> Path:
    """Write :func:`ensemble_average`'s result: ``.h5`` (datasets x, y, mean, std, count, events;
    ``mean[ix, iy]``), ``.npz`` (the same arrays) or ``.png`` (a map of the mean)."""
    path = Path(path)
    suffix = path.suffix.lower()
    arrays = {k: np.asarray(result[k]) for k in ("x", "y", "mean", "std", "count", "events")}
    if suffix in (".h5", ".hdf5"):
        import h5py

        with h5py.File(path, "w") as f:
            for key, value in arrays.items():
                f.create_dataset(key, data=value)
            f.attrs["field"] = str(result["field"])
            f.attrs["tau"] = float(result["tau"])
        return path
    if suffix == ".npz":
        np.savez(path, **arrays, field=str(result["field"]), tau=float(result["tau"]))
        return path
    if suffix == ".png":
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from relsph.plot import _label

        fig = plt.figure(figsize=(7, 6), dpi=100)
        ax = fig.add_axes([0.12, 0.1, 0.7, 0.8])
        x, y = arrays["x"], arrays["y"]
        image = ax.imshow(arrays["mean"].T, origin="lower", aspect="equal", cmap="inferno",
                          extent=(x[0], x[-1], y[0], y[-1]))  # fmt: skip
        ax.set_xlabel("x [fm]")
        ax.set_ylabel("y [fm]")
        ax.set_title(f"⟨{_label(str(result['field']))}⟩ over {len(arrays['events'])} events, τ = {result['tau']:g} fm/c", fontsize=10)
        fig.colorbar(image, cax=fig.add_axes([0.85, 0.1, 0.03, 0.8]))
        fig.savefig(path)
        plt.close(fig)
        return path
    raise EnsembleError(f"--out {path}: use .h5, .npz or .png")


def parse_range(text: str, what: str) -> tuple[float, float]:
    """``a-b`` -> (a, b) with 0 <= a < b <= 100."""
    m = re.fullmatch(r"\s*([0-9.]+)\s*-\s*([0-9.]+)\s*", str(text))
    if not m:
        raise EnsembleError(f"{what}: expected a-b (percent), got {text!r}")
    a, b = float(m.group(1)), float(m.group(2))
    if not (0.0 <= a < b <= 100.0):
        raise EnsembleError(f"{what}: expected 0 <= a < b <= 100, got {text!r}")
    return a, b


def parse_assignments(items: Iterable[str], what: str) -> dict[str, Any]:
    """``KEY=VALUE`` strings (VALUE as YAML) -> dict."""
    out: dict[str, Any] = {}
    for item in items:
        key, eq, value = str(item).partition("=")
        if not eq or not key.strip():
            raise EnsembleError(f"{what}: expected KEY=VALUE, got {item!r}")
        out[key.strip()] = yaml.safe_load(value)
    return out
