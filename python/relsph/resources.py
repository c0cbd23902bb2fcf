"""What a run will need before it allocates it: the particle count of a configuration and an
estimate of the memory (bytes per particle as measured in docs/performance.md, "Memory per
particle"), compared with the memory this machine has available."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any, Optional

from relsph.config import ConfigError

__all__ = [
    "ENGINE_BYTES_PER_PARTICLE",
    "lattice_particles",
    "memory_estimate",
    "available_memory",
    "cgroup_memory_left",
    "parse_memory_size",
    "MemoryLimitError",
    "format_bytes",
]

#: Bytes the engine holds per particle (every array of ``Simulation.memory()``, rk2, h = 2 x
#: spacing, skin 0.1), by dimension and ideal/viscous: docs/performance.md, "Memory per particle"
#: ((2+1)D, 90601 particles) and "Scaling" ((3+1)D blob); (1+1)D and (3+1)D viscous measured
#: the same way. The ideal runs hold the pair gradient factors (8 B per pair), hence (3+1)D ideal >
#: viscous.
ENGINE_BYTES_PER_PARTICLE: dict[int, dict[str, float]] = {
    1: {"ideal": 250.0, "viscous": 390.0},
    2: {"ideal": 612.0, "viscous": 607.0},
    3: {"ideal": 2062.0, "viscous": 1130.0},
}
#: Extra bytes per particle: three conserved charges ((2+1)D viscous B S Q 761 - 607) and
#: freeze-out records (891 - 761), docs/performance.md.
CHARGES_BYTES_PER_PARTICLE = 154.0
FREEZEOUT_BYTES_PER_PARTICLE = 130.0
#: A snapshot exists twice for a moment (the engine's copy and the numpy arrays made from it).
SNAPSHOT_COPIES = 2


def _snapshot_columns(dimension: int, viscous: bool, freezeout: bool, diffusion: bool) -> int:
    """Doubles per particle of one ``Simulation.snapshot()`` (docs/formats.md): position and u
    (D each), e, P, s, T, volume, mu (3), n (3), eos_rung, eos_status; viscous runs shear_stress
    (10), bulk_pressure and 6 diagnostics; frozen; diffusion_current (3 D)."""
    columns = 2 * dimension + 13
    if viscous:
        columns += 17
    if freezeout:
        columns += 1
    if diffusion:
        columns += 3 * dimension
    return columns


def bytes_per_particle(cfg: Any) -> float:
    """Estimated peak bytes per particle of a run: the engine's arrays, the snapshot copies and
    the initial state (position, u, volume, value; the viscous initial state where it has one)."""
    dimension = int(cfg.dimension)
    viscous = bool(cfg.hydro.viscous)
    freezeout = cfg.freezeout.criterion != "off"
    diffusion = bool(cfg.hydro.diffusion.on)
    engine = ENGINE_BYTES_PER_PARTICLE[dimension]["viscous" if viscous else "ideal"]
    if cfg.hydro.charges:
        engine += CHARGES_BYTES_PER_PARTICLE
    if freezeout:
        engine += FREEZEOUT_BYTES_PER_PARTICLE
    snapshot = 8.0 * _snapshot_columns(dimension, viscous, freezeout, diffusion)
    initial = 8.0 * (2 * dimension + 2 + (11 if viscous else 0) + (3 if cfg.hydro.charges else 0))
    return engine + SNAPSHOT_COPIES * snapshot + initial


def lattice_particles(cfg: Any) -> Optional[int]:
    """Particles of an analytic initial state before any cutoff (the lattice points), or None for
    the file-based types (their count is known once the file is read)."""
    from relsph.ic.analytic import lattice_half_width

    ic = cfg.initial_conditions
    kind = str(ic.type)

    def axis(extent: float, spacing: float) -> int:
        return 2 * lattice_half_width(extent, spacing) + 1

    if kind in ("bjorken", "longitudinal"):
        return axis(ic.eta_max, ic.spacing_eta)
    if kind == "sound_wave":
        return axis(ic.extent, ic.spacing)
    if kind == "gubser":
        return axis(ic.extent, ic.spacing) ** 2
    if kind == "blob":
        return axis(ic.extent, ic.spacing) ** int(cfg.dimension)
    return None


def memory_estimate(cfg: Any, particles: int) -> float:
    """Estimated peak bytes of a run with ``particles`` particles."""
    return float(particles) * bytes_per_particle(cfg)


#: Suffixes of a memory size (``RELSPH_MEMORY_LIMIT``): SI powers of 1000 and IEC powers of 1024,
#: as Kubernetes writes them (``8G`` = 8e9 bytes, ``8Gi`` = 8 x 2^30); a trailing ``B`` is allowed.
MEMORY_UNITS: dict[str, float] = {
    "": 1.0, "k": 1e3, "K": 1e3, "M": 1e6, "G": 1e9, "T": 1e12,
    "Ki": 2.0**10, "Mi": 2.0**20, "Gi": 2.0**30, "Ti": 2.0**40,
}  # fmt: skip
#: A cgroup limit at or above this many bytes means "no limit" (cgroup v1 writes 2^63 - page size).
CGROUP_UNLIMITED = 2.0**62

_MEMORY_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([kKMGT]i?)?B?\s*$")


class MemoryLimitError(ConfigError):
    """``RELSPH_MEMORY_LIMIT`` is not a positive memory size (a configuration error: exit 2)."""


def parse_memory_size(text: str) -> float:
    """Bytes of a memory size such as ``64000000000``, ``8G``, ``8GB``, ``512Mi`` or ``1.5GiB``
    (:data:`MEMORY_UNITS`); a ValueError for anything else, or a size that is not positive."""
    match = _MEMORY_SIZE.match(text)
    if match is None:
        raise ValueError(f"{text!r} is not a memory size (bytes, or a number with k, M, G, T, Ki, Mi, Gi or Ti)")
    value = float(match.group(1)) * MEMORY_UNITS[match.group(2) or ""]
    if not value > 0.0:
        raise ValueError(f"{text!r} is not a positive memory size")
    return value


def _read_number(path: Path) -> Optional[float]:
    try:
        text = path.read_text(encoding="utf-8").strip()
    except OSError:
        return None
    if text == "max":
        return math.inf
    try:
        return float(text)
    except ValueError:
        return None


def cgroup_memory_left(proc_self_cgroup: Path = Path("/proc/self/cgroup"),
                       cgroup_root: Path = Path("/sys/fs/cgroup")) -> Optional[float]:
    """Bytes this process's control group (a container's or a batch job's memory limit, cgroup v2
    ``memory.max`` - ``memory.current`` or v1 ``memory.limit_in_bytes`` - ``memory.usage_in_bytes``)
    still allows; None where there is no such limit or it cannot be read. The group's folder is
    the path of /proc/self/cgroup under the mount, or the mount itself inside a container (whose
    cgroup namespace makes its own group the root)."""
    try:
        lines = proc_self_cgroup.read_text(encoding="utf-8").splitlines()
    except OSError:
        return None
    candidates: list[tuple[Path, str, str]] = []
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, group = parts
        group = group.lstrip("/")
        if controllers == "":  # cgroup v2
            for folder in (cgroup_root / group, cgroup_root):
                candidates.append((folder, "memory.max", "memory.current"))
        elif "memory" in controllers.split(","):  # cgroup v1
            for folder in (cgroup_root / "memory" / group, cgroup_root / "memory"):
                candidates.append((folder, "memory.limit_in_bytes", "memory.usage_in_bytes"))
    for folder, limit_file, usage_file in candidates:
        limit = _read_number(folder / limit_file)
        if limit is None:
            continue
        if limit >= CGROUP_UNLIMITED:
            return None
        usage = _read_number(folder / usage_file) or 0.0
        return max(limit - usage, 0.0)
    return None


def available_memory() -> Optional[float]:
    """Bytes this process may still allocate: MemAvailable of /proc/meminfo (Linux), else the
    physical memory, and at most what the process's control group allows
    (:func:`cgroup_memory_left`); None where nothing is known. ``RELSPH_MEMORY_LIMIT`` (bytes, or
    a size such as ``8G``, :func:`parse_memory_size`) overrides it (e.g. a batch job's limit); a
    malformed value is a :class:`MemoryLimitError`."""
    limit = os.environ.get("RELSPH_MEMORY_LIMIT", "").strip()
    if limit:
        try:
            return parse_memory_size(limit)
        except ValueError as err:
            raise MemoryLimitError(f"RELSPH_MEMORY_LIMIT: {err}") from None
    machine = _machine_memory()
    group = cgroup_memory_left()
    if group is None:
        return machine
    return group if machine is None else min(machine, group)


def _machine_memory() -> Optional[float]:
    try:
        with open("/proc/meminfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def format_bytes(n: float) -> str:
    """``1.2 GB`` style (powers of 1000)."""
    if not math.isfinite(n):
        return "n/a"
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} B"
