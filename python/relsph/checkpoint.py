"""Checkpoints of a run, for ``relsph run CONFIG --resume`` (``output.checkpoint_every``).

A checkpoint is one HDF5 file next to the output, ``NAME.checkpoint.h5`` for output ``NAME.h5``:

- ``engine_state``: the engine's whole event state (``Simulation.state_bytes``: particles,
  clock, accumulators, freeze-out records, source records, neighbour list; native bytes of this
  build and machine type);
- ``output``: the output file as written so far (its temporary copy, flushed);
- attributes: ``config_sha256`` (of the resolved configuration: a resume needs the same one),
  ``relsph_version``, ``step``, ``tau`` and ``loop`` (JSON: the run loop's counters and the
  conservation rows so far, so that the summary of a resumed run is the uninterrupted one's).

It is written to a temporary file in the same folder, synced and renamed over the previous one,
so that a crash (or ``kill -9``) during the write leaves the previous checkpoint intact. The run
removes it when it ends, unless it was interrupted (SIGINT, SIGTERM): a finished or failed run is
not resumed.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np


__all__ = ["CheckpointError", "checkpoint_path", "config_hash", "read_checkpoint", "remove_checkpoint",
           "remove_stale_temporaries", "write_checkpoint"]


class CheckpointError(Exception):
    """A checkpoint that cannot be read or does not belong to this run (one-line message)."""


def checkpoint_path(output: str | Path) -> Path:
    """The checkpoint of output ``output``: ``NAME.checkpoint.h5`` in the same folder."""
    p = Path(output)
    return p.with_name(p.stem + ".checkpoint.h5")


def config_hash(resolved_yaml: str) -> str:
    return hashlib.sha256(resolved_yaml.encode("utf-8")).hexdigest()


def write_checkpoint(path: Path, *, engine_state: bytes, output: bytes, loop: dict[str, Any], config_sha256: str,
                     version: str, step: int, tau: float) -> None:
    """Write the checkpoint atomically (temporary file, fsync, rename)."""
    from relsph.output import replace_atomically

    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with h5py.File(tmp, "w") as f:
            f.create_dataset("engine_state", data=np.frombuffer(engine_state, dtype=np.uint8))
            f.create_dataset("output", data=np.frombuffer(output, dtype=np.uint8))
            f.attrs.update(config_sha256=config_sha256, relsph_version=version, step=int(step), tau=float(tau),
                           loop=json.dumps(loop))
        replace_atomically(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def read_checkpoint(path: Path, config_sha256: str) -> dict[str, Any]:
    """The checkpoint's contents (keys engine_state, output, loop, step, tau); CheckpointError
    naming the file when it is missing, unreadable or of another configuration."""
    if not path.is_file():
        raise CheckpointError(f"relsph: run: --resume: no checkpoint {path} (output.checkpoint_every writes one)")
    try:
        with h5py.File(path, "r") as f:
            got = str(f.attrs["config_sha256"])
            data = {
                "engine_state": f["engine_state"][()].tobytes(),
                "output": f["output"][()].tobytes(),
                "loop": json.loads(str(f.attrs["loop"])),
                "step": int(f.attrs["step"]),
                "tau": float(f.attrs["tau"]),
            }
    except (OSError, KeyError, ValueError) as exc:
        raise CheckpointError(f"relsph: run: --resume: cannot read checkpoint {path}: {' '.join(str(exc).split())}") from None
    if got != config_sha256:
        raise CheckpointError(
            f"relsph: run: --resume: checkpoint {path} was written by another configuration (the resolved "
            "configuration must be the same); remove it to start afresh"
        )
    return data


def remove_checkpoint(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass


def remove_stale_temporaries(output: Path) -> None:
    """Remove the temporary files a killed run left next to ``output`` and its checkpoint
    (``.NAME.tmp-PID`` of a process that no longer exists)."""
    for name in (Path(output).name, checkpoint_path(output).name):
        for tmp in Path(output).parent.glob(f".{name}.tmp-*"):
            try:
                pid = int(tmp.name.rsplit("-", 1)[1])
            except ValueError:
                continue
            if pid == os.getpid():
                continue
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                tmp.unlink(missing_ok=True)
            except PermissionError:
                pass
