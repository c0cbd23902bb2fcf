"""What a run keeps and reports when the engine fails mid-run (``EngineError``: non-positive
entropy, a non-finite value, a failed EoS inversion, a collapsed or refused time step).

The engine raises after the failing step has changed its state (``Simulation.snapshot()`` then
holds the failed values). So the run loop keeps the *last good state* itself (:class:`LastGood`):
every snapshot it writes, and between snapshots a copy of the whole engine state
(``Simulation.save_state``) taken between two engine calls, no more often than the measured cost
of a copy allows within :data:`COPY_BUDGET` of the run's wall time. After a failure that copy is
advanced step by step to the start of the failing step (:meth:`LastGood.replay`; the engine is
deterministic for a given thread count), so the last good state is exactly the state before the
failing step. The run writes it as a snapshot (attribute ``last_good``) and the ``failure``
group (:func:`failure_report`; layout in docs/formats.md): the particle the engine names, tau,
its fields before and after the failure, the fields of its neighbours within the kernel support
2h (found here with a k-d tree on the positions of the last good state), the limiter of the time
step and the largest inverse Reynolds / Knudsen number at the particle.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

__all__ = [
    "COPY_BUDGET",
    "FAILURE_CAUSES",
    "LastGood",
    "FailureReport",
    "classify",
    "first_non_finite",
    "BEFORE_THE_STEP",
    "failure_report",
    "kernel_neighbours",
]

#: Largest fraction of the run's wall time spent copying the last good state between snapshots.
COPY_BUDGET = 0.01

#: cause -> the start of the engine's message (``relsph: engine: ...``) that names it
FAILURE_CAUSES = {
    "non_positive_entropy": "non-positive entropy",
    "non_finite": "non-finite",
    "eos_inversion": "EoS inversion failed",
    "time_step_collapsed": "adaptive time step collapsed",
    "time_step_refused": "time.dt = ",
}

#: causes the engine finds before it changes the state: its present state is the last good one
#: (the start of the step it refused)
BEFORE_THE_STEP = ("time_step_collapsed", "time_step_refused")

#: per-particle ratios whose largest value at the failing particle the report names
TERMS = ("inverse_reynolds_shear", "inverse_reynolds_bulk", "knudsen_shear", "knudsen_bulk")

_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf)"


def classify(message: str) -> str:
    """The cause a message of the engine names (a key of :data:`FAILURE_CAUSES`, else
    ``engine_error``)."""
    text = " ".join(message.split()).removeprefix("relsph: engine: ")
    for cause, start in FAILURE_CAUSES.items():
        if text.startswith(start) or (cause == "non_finite" and "non-finite" in text):
            return cause
    return "engine_error"


@dataclass
class LastGood:
    """The last state of a run known to be good, kept between engine calls (see the module
    docstring). ``keep`` stores one; ``due`` says whether another copy fits the budget."""

    budget: float = COPY_BUDGET
    tau: float = math.nan
    step: int = -1
    snapshot: dict[str, np.ndarray] = field(default_factory=dict)
    conservation: dict[str, np.ndarray] = field(default_factory=dict)
    limits: dict[str, Any] = field(default_factory=dict)
    #: True when the state is also a snapshot already written to the file
    written: bool = False
    #: seconds one copy of the state took (the last measured), and engine seconds since the last copy
    cost: float = 0.0
    since: float = 0.0
    #: copies taken between snapshots, and the seconds they took
    copies: int = 0
    copy_seconds: float = 0.0
    #: a copy of the whole engine state (Simulation.save_state) newer than the kept one, and its step
    engine: Any = None
    engine_step: int = -1

    def keep(
        self, sim: Any, snapshot: Optional[dict[str, np.ndarray]] = None,
        conservation: Optional[dict[str, np.ndarray]] = None, cost: Optional[float] = None,
        written: bool = True,
    ) -> None:  # fmt: skip
        """Keep the engine's present state: ``snapshot`` / ``conservation`` when the caller has
        them (a written snapshot, unless ``written`` is False), else fresh copies (timed: they set
        :attr:`cost`)."""
        start = time.perf_counter()
        self.written = snapshot is not None and written
        self.snapshot = snapshot if snapshot is not None else {k: np.asarray(v) for k, v in sim.snapshot().items()}
        self.conservation = (
            conservation if conservation is not None
            else {k: np.asarray(v, dtype=np.float64) for k, v in sim.conservation().items()}
        )  # fmt: skip
        self.limits = dict(sim.step_limits())
        self.tau = float(sim.tau)
        self.step = int(sim.steps)
        spent = time.perf_counter() - start
        if snapshot is None:
            self.copies += 1
            self.copy_seconds += spent
            self.cost = spent
        elif cost is not None:
            self.cost = max(self.cost, float(cost))
        self.since = 0.0

    def keep_engine(self, sim: Any) -> None:
        """Keep a copy of the engine's whole state (cheaper than :meth:`keep`'s output copies);
        :meth:`replay` turns it into the last good state after a failure."""
        start = time.perf_counter()
        self.engine = sim.save_state()
        self.engine_step = int(sim.steps)
        spent = time.perf_counter() - start
        self.copies += 1
        self.copy_seconds += spent
        self.cost = spent
        self.since = 0.0

    def replay(self, sim: Any, target: float, engine_error: type[BaseException]) -> bool:
        """After a failure of ``sim`` (stepping towards ``target``): advance the engine copy to
        the start of the failing step and keep that state. False when there is no newer copy
        than the kept state, or the replay does not reach the failed run's step."""
        if self.engine is None or self.engine_step <= self.step:
            return False
        replay, failed_steps = self.engine, int(sim.steps)
        try:
            while int(replay.steps) < failed_steps - 1:
                if int(replay.advance(target, 1)) != 1:
                    return False
            candidate = replay.save_state()
            if int(replay.steps) < failed_steps:
                try:  # the failed run counted the failing step when the state check after it failed
                    replay.advance(target, 1)
                except engine_error:
                    replay = candidate
        except engine_error:
            return False
        self.keep(replay, written=False)
        self.engine = None
        return True

    def advanced(self, seconds: float) -> None:
        """The engine ran ``seconds`` since the last copy."""
        self.since += seconds

    def due(self, step: int) -> bool:
        """A fresh copy keeps the copying within the budget (and the state has moved on)."""
        return step != self.step and self.since * self.budget >= self.cost


@dataclass
class FailureReport:
    """The ``failure`` group of the output (docs/formats.md)."""

    message: str
    cause: str
    particle: int
    tau: float
    step: int
    tau_last_good: float
    step_last_good: int
    limiter: str
    largest_term: str
    largest_term_value: float
    #: the particle's fields in the last good state and in the engine's state after the failure
    fields: dict[str, np.ndarray]
    failed_fields: dict[str, np.ndarray]
    #: neighbours within the kernel support in the last good state: index, q = |dx|/h, W, fields
    neighbours: dict[str, np.ndarray]
    #: ``Simulation.step_limits()`` of the last good state
    limits: dict[str, Any]

    def attributes(self) -> dict[str, Any]:
        return {
            "message": self.message, "cause": self.cause, "particle": self.particle, "tau": self.tau,
            "step": self.step, "tau_last_good": self.tau_last_good, "step_last_good": self.step_last_good,
            "limiter": self.limiter, "largest_term": self.largest_term,
            "largest_term_value": self.largest_term_value,
        }  # fmt: skip


def kernel_neighbours(
    position: np.ndarray, index: int, h: float, h_eta: float, columns: list[str], coordinates: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Particles (other than ``index``) inside the kernel support of particle ``index``: a k-d
    tree on the positions scaled by h (h_eta on an eta_s axis) finds those within 2, and the
    engine's kernel (``_core.kernel_value``, > 0) confirms them. Returns (indices, q, W) sorted by
    the scaled distance q."""
    from scipy.spatial import cKDTree  # type: ignore[import-untyped]

    from relsph import _core

    pos = np.asarray(position, dtype=np.float64).reshape(len(position), -1)
    scale = np.array([h_eta if c == "eta" else h for c in columns], dtype=np.float64)
    finite = np.all(np.isfinite(pos), axis=1)
    if not finite[index]:
        return np.zeros(0, np.int64), np.zeros(0), np.zeros(0)
    rows = np.flatnonzero(finite)
    tree = cKDTree(pos[rows] / scale)
    found = rows[np.asarray(tree.query_ball_point(pos[index] / scale, r=2.0), dtype=np.int64)]
    found = found[found != index]
    if found.size == 0:
        return found, np.zeros(0), np.zeros(0)
    dx = pos[found] - pos[index]
    w = np.asarray(_core.kernel_value(np.ascontiguousarray(-dx), h, h_eta, coordinates), dtype=np.float64)
    q = np.linalg.norm(dx / scale, axis=1)
    keep = w > 0.0
    order = np.argsort(q[keep], kind="stable")
    return found[keep][order], q[keep][order], w[keep][order]


def first_non_finite(snapshot: dict[str, np.ndarray]) -> int:
    """The first particle with a non-finite field (-1: none)."""
    bad: Optional[np.ndarray] = None
    for value in snapshot.values():
        arr = np.asarray(value)
        if arr.ndim == 0 or not np.issubdtype(arr.dtype, np.floating):
            continue
        row = ~np.all(np.isfinite(arr.reshape(len(arr), -1)), axis=1)
        bad = row if bad is None else bad | row
    if bad is None or not bad.any():
        return -1
    return int(np.flatnonzero(bad)[0])


def _row(snapshot: dict[str, np.ndarray], index: int) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for key, value in snapshot.items():
        arr = np.asarray(value)
        if arr.ndim >= 1 and 0 <= index < len(arr):
            out[key] = np.array(arr[index])
    return out


def _largest_term(*rows: dict[str, np.ndarray]) -> tuple[str, float]:
    """The largest finite inverse Reynolds / Knudsen number among the rows (the failed state
    first, then the last good one); ("", nan) for an ideal run."""
    for row in rows:
        terms = {k: float(row[k]) for k in TERMS if k in row and np.isfinite(row[k])}
        if terms:
            name = max(terms, key=lambda k: terms[k])
            return name, terms[name]
    return "", math.nan


def _limiter(message: str, cause: str, limits: dict[str, Any]) -> str:
    """For a time-step failure the limit the engine's message names; else the limiter of the
    adaptive step in the last good state (``step_limits()['limiter']``)."""
    if cause in ("time_step_collapsed", "time_step_refused"):
        found = re.search(r"set by the (CFL|relaxation|deformation) limit", message)
        if found:
            return found.group(1).lower()
        if "set by the time.dt_max" in message:
            return "dt_max"
    return str(limits.get("limiter", ""))


def failure_report(
    message: str, last: LastGood, failed: dict[str, np.ndarray], sim_tau: float, sim_step: int,
    h: float, h_eta: float, columns: list[str], coordinates: str,
) -> FailureReport:  # fmt: skip
    """The report of an engine failure with ``message``: the particle it names (else the first
    with a non-finite field after the failure, else -1) and the tau it names (else the engine's
    present tau), with ``last`` the last good state and ``failed`` the engine's snapshot after the
    failure (empty if it could not be taken)."""
    text = " ".join(message.split())
    cause = classify(text)
    found = re.search(r"particle (\d+)", text)
    n = len(next(iter(last.snapshot.values()), []))
    particle = int(found.group(1)) if found else first_non_finite(failed)
    if not 0 <= particle < n:
        particle = -1
    at = re.search(r"at tau = " + _NUMBER, text)
    tau = float(at.group(1)) if at else float(sim_tau)
    after = re.search(r"after step (\d+)", text)
    # the failed step's number: named by the message, else the step the engine refused to take
    step = int(after.group(1)) if after else int(sim_step) + (1 if cause in BEFORE_THE_STEP else 0)
    fields = _row(last.snapshot, particle) if particle >= 0 else {}
    failed_fields = _row(failed, particle) if particle >= 0 else {}
    neighbours: dict[str, np.ndarray] = {}
    if particle >= 0 and "position" in last.snapshot:
        idx, q, w = kernel_neighbours(last.snapshot["position"], particle, h, h_eta, columns, coordinates)
        neighbours = {"index": idx, "q": q, "kernel": w}
        for key, value in last.snapshot.items():
            arr = np.asarray(value)
            if arr.ndim >= 1 and len(arr) == n:
                neighbours[key] = arr[idx]
    term, term_value = _largest_term(failed_fields, fields)
    return FailureReport(
        message=text, cause=cause, particle=particle, tau=tau, step=step,
        tau_last_good=last.tau, step_last_good=last.step, limiter=_limiter(text, cause, last.limits),
        largest_term=term, largest_term_value=term_value, fields=fields, failed_fields=failed_fields,
        neighbours=neighbours, limits=last.limits,
    )  # fmt: skip
