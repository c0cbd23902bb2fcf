"""The failure report of a run the engine stops (relsph.failure, docs/formats.md "After an engine
failure"): runs made to fail for real -- a Navier-Stokes start on a lumpy TRENTo-like event
(non-positive entropy at the dilute edge), a buffer of cutoff-density particles (the adaptive step
collapses), a fixed time.dt beyond the CFL bound -- each ending in one line naming the cause, rc 1,
the last good state and a ``failure`` group whose numbers are checked against the snapshots."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from relsph import _core
from relsph.failure import LastGood, classify, kernel_neighbours
from relsph.output import read_output
from hydro_run import HANG_GUARD_S, cli_env
from test_reliability import one_line_error, tiny
from scenes import VISCOUS, trento_event, trento_run


def run_cli(cfg: dict[str, Any], tmp_path: Path, name: str) -> tuple[str, dict[str, Any]]:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, "-m", "relsph", "run", str(path), "-o", f"{name}.h5"],
        cwd=tmp_path, capture_output=True, text=True, timeout=HANG_GUARD_S, env=cli_env(), encoding="utf-8"
    )  # fmt: skip
    line = one_line_error(proc, 1, "relsph: engine: ", f"group failure) are in {name}.h5")
    return line, read_output(tmp_path / f"{name}.h5")


def brute_force_neighbours(position: np.ndarray, a: int, h: float) -> set[int]:
    """Every particle with W(x_b - x_a) > 0 ((2+1)D Milne: x, y scaled by h), from all pairs."""
    w = _core.kernel_value(np.ascontiguousarray(position - position[a]), h, h, "milne")
    return set(np.flatnonzero(np.asarray(w) > 0).tolist()) - {a}


def test_non_positive_entropy_on_a_lumpy_navier_stokes_start(tmp_path: Path) -> None:
    """TRENTo-like event (521 particles), eta/s = 0.2 from the unbounded Navier-Stokes start
    (hydro.navier_stokes_bound 0; the default bound runs it, tests/physics/test_viscous_start.py): the first
    step (0.6 -> 0.663971 fm/c, set by the deformation limit: its acceleration term sees the
    lumpy state's pressure gradients; before that term the step was dt_max, to 0.7) drives the edge
    particle 5 to s < 0 with sqrt(pi:pi)/P = 335 (engine message). The last good state is the
    initial one (snapshot 0); the report holds the particle's positive s before and negative s
    after, its 18 kernel neighbours, and the shear inverse Reynolds number as the largest term."""
    line, out = run_cli(trento_run(trento_event(tmp_path), 1.0, {**VISCOUS, "initial": "navier_stokes", "navier_stokes_bound": 0.0}), tmp_path, "ns")
    assert line.startswith("relsph: engine: non-positive entropy of particle 5 at tau = 0.663971 fm/c after step 1 ")
    assert "the viscous stresses exceed the pressure" in line
    assert "the last good state (tau = 0.6 fm/c, step 0)" in line
    f = out["failure"]
    assert (f["cause"], f["particle"], f["tau"], f["step"]) == ("non_positive_entropy", 5, 0.663971, 1)
    assert (f["tau_last_good"], f["step_last_good"]) == (0.6, 0)
    assert f["message"] == out["run"]["status"].removeprefix("failed: ")
    assert len(out["snapshots"]) == len(out["conservation"]["tau"]) == 1  # the initial state is the last good one
    first = out["snapshots"][0]
    assert f["fields"]["entropy_density"] == first["entropy_density"][5] > 0
    assert f["failed_fields"]["entropy_density"] < 0
    assert f["largest_term"] == "inverse_reynolds_shear"
    assert f["largest_term_value"] == f["failed_fields"]["inverse_reynolds_shear"] > 100
    assert f["step_limits"]["limiter"] == "deformation" and f["limiter"] == "deformation"
    h = yaml.safe_load(out["config"])["sph"]["h"]
    nb = f["neighbours"]
    assert set(nb["index"].tolist()) == brute_force_neighbours(first["position"], 5, h)
    assert len(nb["index"]) == 18 and np.all(np.diff(nb["q"]) >= 0) and np.all(nb["q"] < 2)
    np.testing.assert_array_equal(nb["temperature"], first["temperature"][nb["index"]])
    np.testing.assert_allclose(nb["q"], np.linalg.norm(first["position"][nb["index"]] - first["position"][5], axis=1) / h)


@pytest.mark.slow
def test_failure_after_steps_keeps_the_state_before_the_failing_step(tmp_path: Path) -> None:
    """The same event with a buffer of cutoff-density particles, eta/s = 0.2 from pi = 0: near
    tau = 0.61 fm/c (0.7 before the deformation limit saw the acceleration: the steps are shorter
    from the start, measured step 970 at tau = 0.6107 on a Xeon) the buffer's Knudsen numbers reach ~1e8 and the run ends in a collapse of the
    adaptive step (deformation limit) or in a non-positive entropy, whichever comes first; which,
    and at which step, depends on round-off in libm and so on the machine (a Xeon: collapse after
    2 steps; an AMD EPYC: non-positive entropy after 3130 steps). Either way the last good state
    is the start of the failing step: written as the last snapshot, with its conservation row,
    and the report's fields are that snapshot's. Without the Knudsen cut (hydro.max_knudsen null):
    with it the buffer particles are ideal fluid and the run ends well
    (tests/physics/test_stress.py::test_trento_lumpy_viscous_starts)."""
    line, out = run_cli(trento_run(trento_event(tmp_path), 1.0, {**VISCOUS, "max_knudsen": None}, buffer=True),
                        tmp_path, "buffer")
    f = out["failure"]
    assert f["cause"] in {"time_step_collapsed", "non_positive_entropy"}, line
    assert f["step_last_good"] == f["step"] - 1 >= 1
    assert f"particle {f['particle']}" in line
    assert f"the last good state (tau = {f['tau_last_good']:.6g} fm/c, step {f['step_last_good']})" in line
    last = out["snapshots"][-1]
    assert last.get("last_good") == 1 and last["tau"] == f["tau_last_good"]
    assert 0.6 < f["tau_last_good"] < 0.71
    assert len(out["snapshots"]) == len(out["conservation"]["tau"]) == 2
    assert out["conservation"]["tau"][-1] == last["tau"]
    assert f["fields"]["temperature"] == last["temperature"][f["particle"]]
    # (measured on a Xeon: deformation rate 1.3e4 1/fm, sqrt(pi:pi)/P = 6.6e3 at the failure; 1e5 and
    # 1e6 before the acceleration term made the steps shorter from the start)
    assert f["step_limits"]["limiter"] == "deformation" and f["step_limits"]["deformation_rate"] > 1e3
    if f["cause"] == "time_step_collapsed":
        assert "adaptive time step collapsed to" in line and "set by the deformation limit" in line
        # the refused step did not change the state
        assert f["failed_fields"]["temperature"] == f["fields"]["temperature"]
        assert f["largest_term"] == "knudsen_shear" and f["largest_term_value"] > 1e9  # measured 5.3e9 (AMD EPYC)
    else:
        assert f["failed_fields"]["entropy_density"] <= 0 < f["fields"]["entropy_density"]
        assert f["largest_term"].startswith(("inverse_reynolds", "knudsen")) and f["largest_term_value"] > 1e3


def test_refused_fixed_dt(tmp_path: Path) -> None:
    """time.dt = 0.5 fm/c on ideal Gubser flow (441 particles): beyond the CFL bound, refused
    before step 1; the report names the CFL limit and the particle the message names."""
    cfg = tiny(dt=0.5)
    cfg["time"]["tau_end"] = 2.0
    cfg["output"]["times"] = [2.0]
    line, out = run_cli(cfg, tmp_path, "dt")
    f = out["failure"]
    assert (f["cause"], f["limiter"], f["step"], f["step_last_good"]) == ("time_step_refused", "cfl", 1, 0)
    assert f"CFL limit (signal speed" in line and f"of particle {f['particle']}," in line
    assert f["particle"] == f["step_limits"]["signal_particle"]
    assert f["largest_term"] == "" and math.isnan(f["largest_term_value"])  # ideal: no viscous terms
    assert len(out["snapshots"]) == 1 and "last_good" not in out["snapshots"][0]


def test_classify_engine_messages() -> None:
    cases = {
        "relsph: engine: non-finite velocity of particle 7 at tau = 1.03 fm/c": "non_finite",
        "relsph: engine: neighbour search: non-finite particle position on axis 1": "non_finite",
        "relsph: engine: EoS inversion failed for particle 17 at tau = 0.6 fm/c after step 0 (...)": "eos_inversion",
        "relsph: engine: time.dt = 0.5 fm/c exceeds the stability bound 0.1 fm/c": "time_step_refused",
        "relsph: engine: something else": "engine_error",
    }
    for message, cause in cases.items():
        assert classify(message) == cause


def test_kernel_neighbours_eta_axis() -> None:
    """(3+1)D Milne: eta_s is scaled by h_eta, x and y by h; a particle 1.9 h_eta away in eta is
    a neighbour, one at 2.1 h_eta is not."""
    pos = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.19], [0.0, 0.0, 0.21], [0.5, 0.0, 0.0], [0.7, 0.0, 0.0]])
    idx, q, w = kernel_neighbours(pos, 0, 0.3, 0.1, ["x", "y", "eta"], "milne")
    assert idx.tolist() == [3, 1] and q == pytest.approx([0.5 / 0.3, 1.9]) and np.all(w > 0)


class _Clock:
    """A stand-in engine for LastGood: snapshot() costs ``cost`` seconds of (fake) time."""

    def __init__(self) -> None:
        self.tau, self.steps = 1.0, 0

    def snapshot(self) -> dict[str, np.ndarray]:
        return {"temperature": np.full(3, self.tau)}

    def conservation(self) -> dict[str, float]:
        return {"energy": 1.0}

    def step_limits(self) -> dict[str, Any]:
        return {"limiter": "cfl"}


def test_last_good_copies_stay_within_the_budget() -> None:
    """A copy is due only once the engine ran cost / budget seconds since the last one."""
    sim = _Clock()
    keeper = LastGood(budget=0.01)
    keeper.keep(sim, sim.snapshot(), {"energy": np.float64(1.0)}, cost=0.002)  # a written snapshot
    assert keeper.written and keeper.copies == 0 and keeper.cost == 0.002
    sim.steps = 1
    keeper.advanced(0.1)
    assert not keeper.due(1)  # 0.1 s * 1 % < 2 ms
    keeper.advanced(0.1)
    assert keeper.due(1) and not keeper.due(0)  # 0.2 s * 1 % = 2 ms; no copy of an unchanged step
    sim.tau = 1.5
    keeper.keep(sim)
    assert not keeper.written and keeper.copies == 1 and keeper.tau == 1.5 and keeper.step == 1
    assert keeper.snapshot["temperature"][0] == 1.5 and keeper.since == 0.0


def test_last_good_state_is_the_start_of_the_failing_step(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Engine copies (Simulation.save_state) between snapshots are replayed to the start of the
    failing step: a run whose engine fails in step 10 (a wrapper raises the engine's error there)
    reports step 9 as the last good state, bit for bit the state of an undisturbed engine after
    nine steps, although the last copy was taken several steps earlier."""
    import relsph.run as rr
    from relsph.config import config_from_dict
    from relsph.failure import LastGood as RealLastGood

    real = rr._core_module()

    class Failing:
        def __init__(self, *args: Any) -> None:
            self._s = real.Simulation(*args)

        def __getattr__(self, name: str) -> Any:
            return getattr(self._s, name)

        def advance(self, tau: float, n: int) -> int:
            if self._s.steps + n > 9:  # steps 1..9 succeed, step 10 fails
                done = self._s.advance(tau, 9 - self._s.steps)
                raise real.EngineError("relsph: engine: non-positive entropy of particle 3 at tau = 1.5 fm/c "
                                       f"after step {self._s.steps + 1} (after {done} steps)")
            return self._s.advance(tau, n)

    class Shim:
        def __getattr__(self, name: str) -> Any:
            return Failing if name == "Simulation" else getattr(real, name)

    copies: list[int] = []

    class Keeper(RealLastGood):
        def keep_engine(self, sim: Any) -> None:
            if int(sim.steps) == 3:  # one copy, six steps before the failure (chunks of 1, 2, 4, ...)
                super().keep_engine(sim)
                copies.append(self.engine_step)

        def due(self, step: int) -> bool:
            return True

    monkeypatch.setattr(rr, "_core_module", lambda: Shim())
    monkeypatch.setattr(rr, "LastGood", Keeper)
    cfg = config_from_dict({**tiny(), "time": {"tau_end": 1.2, "dt": 0.01},
                            "output": {"times": [1.2], "file": "f.h5", "progress": "off"}})
    with pytest.raises(rr.RunError, match=r"last good state \(tau = [0-9.]+ fm/c, step 9\)"):
        rr.run_simulation(cfg, output=tmp_path / "f.h5", progress=False)
    assert copies == [3]
    out = read_output(tmp_path / "f.h5")
    assert out["failure"]["step_last_good"] == 9
    last = out["snapshots"][-1]
    assert last.get("last_good") == 1

    reference = rr.make_engine(cfg, real)
    from relsph.ic import build_initial_conditions

    state = build_initial_conditions(cfg)
    reference.initialise(state.position, state.u, state.cell_volume, state.field, state.values)
    target = (cfg.output.times or [cfg.time.tau_end])[0]
    for _ in range(9):
        reference.advance(target, 1)
    assert last["tau"] == reference.tau == out["failure"]["tau_last_good"]
    for key, value in reference.snapshot().items():
        np.testing.assert_array_equal(last[key], value, err_msg=key)
