"""Test helper: run a configuration through ``relsph.run.run_simulation`` and read it back."""

from __future__ import annotations

import os
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np


#: Seconds after which a subprocess of a test counts as hung. A guard against hangs, not a
#: measurement: generous enough for a machine several times slower than this one under load
#: (performance claims live in benchmarks/).
HANG_GUARD_S = 900


def cli_env(**extra: str) -> dict[str, str]:
    """The environment of a CLI subprocess, read when the subprocess starts, so that it carries the
    session's cache and temporary folders (conftest.py sets them after the test modules are
    imported: an environment copied at import would send the subprocess's files to the home
    directory); one OpenMP thread; UTF-8 streams whatever the locale (the tests read them as UTF-8);
    ``extra`` on top."""
    return {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONUTF8": "1", **extra}


@dataclass
class HydroRun:
    """A finished run: the RunResult, and the output file read back with h5py."""

    result: Any
    #: (tau, datasets) per snapshot, in time order; snapshot 0 is the initial state
    snapshots: list[tuple[float, dict[str, np.ndarray]]]
    #: one row per snapshot: tau, energy, longitudinal_work, momentum (rows x D), entropy
    conservation: dict[str, np.ndarray]

    def at(self, tau: float) -> dict[str, np.ndarray]:
        """The snapshot written at ``tau`` (to 1e-9 fm/c)."""
        for t, data in self.snapshots:
            if abs(t - tau) < 1e-9:
                return data
        raise KeyError(f"no snapshot at tau = {tau}; have {[t for t, _ in self.snapshots]}")

    def energy_drift(self) -> float:
        """Largest relative change of energy + longitudinal work over the snapshots."""
        total = self.conservation["energy"] + self.conservation["longitudinal_work"]
        return float(np.max(np.abs(total / total[0] - 1)))

    def momentum_drift(self) -> float:
        """Largest change of the total momentum vector over the snapshots, relative to the initial
        energy + longitudinal work (as the run summary reports it: finite for a fluid at rest)."""
        c = self.conservation
        scale = abs(c["energy"][0] + c["longitudinal_work"][0])
        change = np.linalg.norm(c["momentum"] - c["momentum"][0], axis=1)
        return float(np.max(change) / scale)


def read_run(path: Path) -> tuple[list[tuple[float, dict[str, np.ndarray]]], dict[str, np.ndarray]]:
    """Snapshots (``snapshots/NNNN`` groups, attribute ``tau``) and the ``conservation`` table."""
    with h5py.File(path, "r") as f:
        snapshots = [
            (float(group.attrs["tau"]), {key: group[key][()] for key in group})
            for _, group in sorted(f["snapshots"].items())
        ]
        conservation = {
            key: ds[()] for key, ds in f["conservation"].items() if isinstance(ds, h5py.Dataset)
        }  # (conservation/steps, the per-step table of runs with sources, is a group)
    snapshots.sort(key=lambda item: item[0])
    return snapshots, conservation


def run_config(config: dict[str, Any], output: Path) -> HydroRun:
    """Validate ``config`` (a YAML-like dict), run it with ``run_simulation`` into ``output``."""
    from relsph.config import config_from_dict
    from relsph.run import run_simulation

    result = run_simulation(config_from_dict(config), output=output, progress=False)
    snapshots, conservation = read_run(output)
    return HydroRun(result, snapshots, conservation)


def engine_settings(**fields: Any) -> Any:
    """A fresh ``_core.Settings`` with ``fields`` set, sections as nested dicts in the engine's
    layout (docs/engine_api.md), e.g. ``engine_settings(dimension=2, sph={"h": 0.2},
    hydro={"shear": {"model": "constant", "eta_over_s": 0.2}})``; the other fields keep the
    engine's defaults. A name the engine lacks, a plain value for a section, a dict for a field or
    a value of the wrong type is a ValueError naming the dotted field."""
    from relsph import _core
    from relsph.schema import SETTINGS_CLASSES

    missing = object()

    def fill(section: Any, values: dict[str, Any], prefix: str) -> None:
        for name, value in values.items():
            path = prefix + name
            # checked here, not left to the binding: a class that takes new attributes (pybind11's
            # dynamic_attr) would keep a misspelt name and the run would use the default unnoticed
            current = getattr(section, name, missing) if not name.startswith("_") else missing
            if current is missing or callable(current):
                raise ValueError(f"engine_settings: the engine has no setting '{path}'")
            is_section = type(current).__name__ in SETTINGS_CLASSES
            if isinstance(value, dict) != is_section:
                what = "a section: give a dict of its fields" if is_section else "a field, not a section"
                raise ValueError(f"engine_settings: '{path}' is {what}")
            if is_section:
                fill(current, value, path + ".")
                continue
            try:
                setattr(section, name, value)
            except TypeError:
                raise ValueError(f"engine_settings: '{path}' cannot be {value!r} "
                                 f"(the engine's field is {type(current).__name__})") from None

    settings = _core.Settings()
    fill(settings, fields, "")
    return settings


def engine_at_start(config: dict[str, Any], u: Any = None) -> tuple[Any, Any]:
    """The engine of ``config`` initialised at its initial state (no step taken), optionally with
    the velocities ``u`` instead of the state's; returns (simulation, initial state)."""
    from relsph.config import config_from_dict
    from relsph.ic import build_initial_conditions
    from relsph.run import initialise_arguments, make_engine

    c = config_from_dict(config)
    state = build_initial_conditions(c)
    sim = make_engine(c)
    sim.initialise(state.position, state.u if u is None else u(state), state.cell_volume, state.field, state.values,
                   **initialise_arguments(c, state))
    return sim, state


#: header line of an example whose event file the repository does not hold
GENERATE = "#   relsph generate "
_GENERATED: dict[str, Path] = {}


def example_overrides(path: Path, tmp_path: Path) -> list[str]:
    """An example (input/*.yaml) whose header holds a ``relsph generate`` command reads a file the
    repository does not hold: make it with that very command into tmp_path (once per session and
    command) and return the override pointing the example at it; [] for the other examples."""
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.startswith(GENERATE):
            command = line[len("#   relsph "):]
            if command not in _GENERATED or not _GENERATED[command].is_file():
                from relsph.cli import main

                args = shlex.split(command)
                out = tmp_path / Path(args[args.index("--out") + 1]).name
                args[args.index("--out") + 1] = str(out)
                assert main(args) == 0, command
                _GENERATED[command] = out
            return [f"initial_conditions.path={_GENERATED[command]}"]
    return []
