"""Source terms: jets depositing energy, momentum and charge into the fluid
(docs/physics.md §2, §8; docs/sources.md).

- the engine's own module is checked by the C++ unit test cpp/tests/physics/test_sources.cpp
  (built and run by tests/cpp/test_cpp_units.py);
- bookkeeping through the whole engine: what the jets lose is what the fluid receives (to
  round-off, every snapshot), and the fluid's energy change (source on minus off) equals the
  deposit to 1e-3, converging at the integrator's order, in a static medium (Cartesian) and in
  Bjorken flow (Milne);
- the loss rate dE/dl|0 s/s0, the deposition direction (along the jet / along the fluid),
  charge deposits, sources: [] = no key, a 500 GeV di-jet in viscous hydro, config errors.
Measured numbers are quoted next to each bound.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from hydro_run import engine_settings

from relsph import _core
from relsph.config import ConfigError, config_from_dict

HBARC = 0.1973269804


# ------------------------------------------------------------------------------------------
# engine-level runs


def box(milne: bool, T: float, dt: float, jets: list[dict[str, Any]] | None = None, deposits: list | None = None,
        u: tuple[float, float] = (0.0, 0.0), charges: list[str] | None = None, integrator: str = "rk2",
        viscous: bool = False, extent: float = 3.0, spacing: float = 0.1, freezeout: float | None = None) -> Any:
    hydro: dict[str, Any] = {"charges": charges} if charges else {}
    if viscous:
        hydro["shear"] = {"model": "constant", "eta_over_s": 0.2}
    s = engine_settings(dimension=2, coordinates="milne" if milne else "cartesian", tau0=0.6 if milne else 0.0,
                        sph={"h": 2 * spacing}, time={"dt": dt, "integrator": integrator}, hydro=hydro,
                        freezeout={} if freezeout is None else {"criterion": "temperature", "value": freezeout})
    from relsph.eos import make_eos

    sim = _core.Simulation(s, make_eos("conformal")) if charges else _core.Simulation(s)
    if jets is not None or deposits is not None:
        sim.set_sources(jets or [], deposits or [])
    x = np.arange(-extent, extent + 1e-9, spacing)
    X, Y = np.meshgrid(x, x, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel()])
    n = len(pos)
    vel = np.tile(np.asarray(u, dtype=float), (n, 1))
    extra: dict[str, Any] = {}
    if charges:
        extra = {"charge_field": "chemical_potential", "charges": np.zeros((n, 3))}
    sim.initialise(pos, vel, np.full(n, spacing**2), "temperature", np.full(n, T), **extra)
    return sim


def jet(**over: Any) -> dict[str, Any]:
    d = {"key": "sources[0]", "tau_form": 0.0, "origin": [-0.5, 0.0, 0.0], "direction": [1.0, 0.0], "energy": 100.0,
         "T_cut": 0.1, "slab_width": 1.0, "deposition": "jet_velocity"}
    d.update(over)
    return d


def energy_gain(on: Any, off: Any, tau: float) -> tuple[float, dict, dict]:
    a0, b0 = off.conservation(), on.conservation()
    off.advance(tau)
    on.advance(tau)
    a1, b1 = off.conservation(), on.conservation()
    gain = (b1["energy"] + b1["longitudinal_work"] - b0["energy"] - b0["longitudinal_work"]) - (
        a1["energy"] + a1["longitudinal_work"] - a0["energy"] - a0["longitudinal_work"])
    return gain, b0, b1


def test_static_medium_loss_rate_and_bookkeeping() -> None:
    """Uniform static medium at T = 0.3 GeV: the jet loses dE/dl|0 s/s0; jet energy + deposited
    energy (slab 1 fm) is the initial energy to round-off at every step."""
    sim = box(False, 0.3, 0.02, [jet()])
    s = 4 * 4.6332309550 * (0.3 / HBARC) ** 3  # conformal s(T) [1/fm^3]
    history = []
    for k in range(1, 11):
        sim.advance(0.02 * k)
        c = sim.conservation()
        history.append(c["jet_energy"][0] + c["deposited_energy"])
    np.testing.assert_allclose(history, 100.0, rtol=1e-12, atol=0)  # measured 1e-15
    h = sim.source_history()
    assert h["energy_loss_rate"][0] == pytest.approx(30.0 * s / 200.0, rel=1e-3)  # measured 2e-6
    assert h["entropy_density"][0] == pytest.approx(s, rel=1e-3)
    np.testing.assert_allclose(h["position"][:, 0], -0.5 + h["tau"], rtol=0, atol=1e-12)  # speed of light
    assert np.all(np.diff(h["energy"]) < 0) and np.all(h["active"] == 1)


def test_static_medium_energy_and_momentum_to_the_fluid() -> None:
    """Source on minus off: the fluid gains the deposited energy (1e-3, order 2 in dt for rk2);
    along-jet deposition gives it momentum = deposited energy along the jet."""
    diffs = []
    for dt in (0.04, 0.02, 0.01):
        gain, _, b1 = energy_gain(box(False, 0.3, dt, [jet()]), box(False, 0.3, dt), 1.0)
        diffs.append(abs(gain / b1["deposited_energy"] - 1))
        p = b1["momentum"]
        assert p[0] == pytest.approx(b1["deposited_momentum"][0], rel=1e-3)
        assert b1["deposited_momentum"][0] == pytest.approx(b1["deposited_energy"], rel=1e-13)  # |J^x| = J^0
        assert abs(p[1]) < 1e-10 * p[0]
    # measured 2.0e-4, 7.6e-5, 2.2e-5
    assert diffs[1] < 1e-3 and diffs[2] < diffs[1] < diffs[0]
    assert math.log2(diffs[1] / diffs[2]) > 1.6, diffs


def test_static_medium_rk4_order() -> None:
    diffs = []
    for dt in (0.04, 0.02):
        gain, _, b1 = energy_gain(box(False, 0.3, dt, [jet()], integrator="rk4"), box(False, 0.3, dt, integrator="rk4"), 0.8)
        diffs.append(abs(gain / b1["deposited_energy"] - 1))
    assert diffs[1] < 1e-4 and diffs[0] / diffs[1] > 4, diffs  # measured above second order


def test_jets_couple_only_to_fluid_that_has_not_frozen_out() -> None:
    """With a freeze-out criterion the medium is the unfrozen fluid: a static medium at
    T = 0.3 GeV that is below a freeze-out temperature of 0.35 GeV (frozen from the start)
    neither slows the jet nor receives anything; above a freeze-out temperature of 0.25 GeV it
    is medium, and the run is the one without a criterion."""
    runs = {}
    for T_fo in (None, 0.25, 0.35):
        sim = box(False, 0.3, 0.02, [jet()], freezeout=T_fo)
        sim.advance(0.2)
        runs[T_fo] = sim.conservation()
    assert runs[None]["deposited_energy"] > 1.0
    assert runs[0.25]["deposited_energy"] == runs[None]["deposited_energy"]
    assert runs[0.35]["deposited_energy"] == 0.0 and runs[0.35]["jet_energy"][0] == 100.0


def test_fluid_velocity_deposition_has_no_momentum_in_the_fluid_frame() -> None:
    """In a uniformly moving medium (u^x = 0.5) a jet along y with fluid_velocity deposition gives
    momentum = v_fluid x energy (nothing in the fluid frame); jet_velocity gives it along y."""
    u = 0.5
    v = u / math.sqrt(1 + u * u)
    # Each evaluation deposits dP^i = v^i dP^0 exactly; within a step the heated particles start
    # to accelerate (heating uniform in the lab time is not uniform in the fluid frame), so the
    # ratio deviates by O(dt): 1.5e-4 at dt = 1e-3, 1.5e-6 at dt = 1e-5.
    dt = 1e-5
    fluid = box(False, 0.3, dt, [jet(direction=[0.0, 1.0], origin=[0.0, -0.5, 0.0], deposition="fluid_velocity")], u=(u, 0.0))
    fluid.advance(dt)
    c = fluid.conservation()
    assert c["deposited_momentum"][0] == pytest.approx(v * c["deposited_energy"], rel=1e-5)
    assert abs(c["deposited_momentum"][1]) < 1e-9 * c["deposited_energy"]
    along = box(False, 0.3, dt, [jet(direction=[0.0, 1.0], origin=[0.0, -0.5, 0.0])], u=(u, 0.0))
    along.advance(dt)
    c = along.conservation()
    assert c["deposited_momentum"][1] == pytest.approx(c["deposited_energy"], rel=1e-13)
    assert c["deposited_momentum"][0] == 0.0


def test_bjorken_medium_milne() -> None:
    """A jet in (2+1)D Bjorken flow (Milne, tau0 = 0.6): jet energy + Delta eta x deposited =
    initial to round-off; the fluid's extra energy (+ work) equals the deposit to 1e-3."""
    j = jet(tau_form=0.6, slab_width=0.1)
    on, off = box(True, 0.4, 0.01, [j]), box(True, 0.4, 0.01)
    gain, b0, b1 = energy_gain(on, off, 1.6)
    assert b1["jet_energy"][0] + 0.1 * b1["deposited_energy"] == pytest.approx(100.0, rel=1e-12)
    assert b1["jet_energy"][0] < 95.0  # it did lose energy
    assert abs(gain / b1["deposited_energy"] - 1) < 1e-3  # measured 1.6e-4


def test_charge_deposit_appears_in_total_baryon_number(tmp_path: Path) -> None:
    path = tmp_path / "deposits.txt"
    path.write_text("tau x y z dE dpx dpy dpz dnB dnS dnQ\n0.05 0.0 0.0 0.0 2.0 0.0 0.0 0.0 3.0 0.0 0.0\n", encoding="utf-8")
    deposits = _core.read_deposit_file(str(path), 2, "cartesian", ["B"], 0.1, 0.3, 1.0, "sources[0]")
    sim = box(False, 0.3, 0.01, [], deposits, charges=["B"])
    assert sim.conservation()["charges"][0] == 0.0
    sim.advance(0.3)
    c = sim.conservation()
    assert c["deposited_charges"][0] == pytest.approx(3.0, rel=1e-13)  # the whole window lies inside
    assert c["charges"][0] == pytest.approx(c["deposited_charges"][0], rel=1e-12)
    assert c["deposited_energy"] == pytest.approx(2.0, rel=1e-13)
    snap = sim.snapshot()
    assert snap["charge_density"][:, 0].max() > 0 and snap["chemical_potential"][:, 0].max() > 0


def test_deposits_need_the_charge_evolved(tmp_path: Path) -> None:
    path = tmp_path / "deposits.txt"
    path.write_text("tau x y z dE dpx dpy dpz dnB dnS dnQ\n0.05 0.0 0.0 0.0 2.0 0.0 0.0 0.0 0.0 1.0 0.0\n", encoding="utf-8")
    deposits = _core.read_deposit_file(str(path), 2, "cartesian", ["B"], 0.1, 0.3, 1.0, "sources[0]")
    with pytest.raises(_core.EngineError, match=r"sources\[0\].*S"):
        box(False, 0.3, 0.01, [], deposits, charges=["B"])


# ------------------------------------------------------------------------------------------
# through the configuration


def dijet_config(**over: Any) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "dimension": 2,
        "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "extent": 4.0, "viscous": False},
        "sph": {"h": 0.2},
        "time": {"tau_end": 1.4, "dt": 0.01},
        "output": {"times": [1.2, 1.4]},
        "sources": [{"type": "dijet", "energy": 100.0}],
    }
    cfg.update(over)
    return cfg


def test_empty_sources_are_bit_identical(run_hydro: Any) -> None:
    cfg = dijet_config(sources=[])
    with_key = run_hydro(cfg, "empty")
    del cfg["sources"]
    without = run_hydro(cfg, "absent")
    for (t1, a), (t2, b) in zip(with_key.snapshots, without.snapshots):
        assert t1 == t2 and set(a) == set(b)
        for key in a:
            assert np.array_equal(a[key], b[key]), key
    for run in (with_key, without):  # no per-step table either
        assert run.result.conservation_steps == {}
        with h5py.File(run.result.output, "r") as f:
            assert "steps" not in f["conservation"]


def test_dijet_run_output_and_summary(run_hydro: Any) -> None:
    from relsph.run import format_summary

    run = run_hydro(dijet_config(), "dijet")
    c = run.conservation
    assert c["jet_energy"].shape == (3, 2) and np.all(c["jet_energy"][-1] < 100.0)
    # two jets: each has lost what the fluid (per unit eta, slab 0.1) received
    np.testing.assert_allclose(c["jet_energy"].sum(axis=1) + 0.1 * c["deposited_energy"], 200.0, rtol=1e-12)
    import h5py

    with h5py.File(run.result.output, "r") as f:
        g = f["sources"]
        assert set(g) >= {"jet", "tau", "position", "energy", "energy_loss_rate", "active"}
        assert g["energy"].attrs["units"] == "GeV"
        jets = g["jet"][()]
        pos = g["position"][()]
        assert set(np.unique(jets)) == {0.0, 1.0}
        # back to back along +x and -x from the centre, at the speed of light
        tau = g["tau"][()]
        np.testing.assert_allclose(pos[jets == 0, 0], tau[jets == 0] - 1.0, atol=1e-12)
        np.testing.assert_allclose(pos[jets == 1, 0], -(tau[jets == 1] - 1.0), atol=1e-12)
        # per-step deposited totals: what the two jets have lost, over the slab, at every record
        energy = g["energy"][()]
        dep = g["deposited_energy"][()]
        for t in np.unique(tau):
            rows = tau == t
            assert dep[rows][0] == pytest.approx(np.sum(100.0 - energy[rows]) / 0.1, rel=1e-10, abs=1e-9)
        assert np.all(np.diff(dep[jets == 0]) >= 0) and dep[-1] > 0
    text = format_summary(run.result)
    assert "deposited by sources" in text and "E(tau) + work - E(tau0) - deposited" in text
    # the balance is second order in dt (measured 1.4e-2 at the adaptive step, 1e-4 at dt = 0.01)
    from relsph.run import conservation_changes

    assert abs(conservation_changes(c)["energy_balance"]) < 2e-3


def test_per_step_totals_in_the_conservation_group(run_hydro: Any) -> None:
    """conservation/steps: the engine's totals at every time step (cumulative). At every step the
    fluid's energy + longitudinal work - its initial value - what the sources deposited is small;
    the per-snapshot rows are the per-step rows at the snapshot times, value for value."""
    from relsph.output import read_output
    from relsph.run import format_summary, step_energy_balance

    run = run_hydro(dijet_config(), "steps")
    out = read_output(run.result.output)
    steps, snaps = out["conservation_steps"], out["conservation"]
    assert set(steps) == {"tau", "energy", "longitudinal_work", "momentum", "deposited_energy",
                          "deposited_momentum", "jet_energy", "regulator_energy", "revival_energy"}
    # ideal, no freeze-out: nothing added outside the equations of motion
    assert np.all(steps["regulator_energy"] == 0.0) and np.all(steps["revival_energy"] == 0.0)
    # one row at the start of each of the 40 steps (dt = 0.01 from 1.0) and one at the end
    assert len(steps["tau"]) == run.result.steps + 1 == 41
    np.testing.assert_allclose(steps["tau"], 1.0 + 0.01 * np.arange(41), rtol=0, atol=1e-12)
    assert steps["momentum"].shape == steps["deposited_momentum"].shape == (41, 2)
    # the snapshot rows (tau = 1.0, 1.2, 1.4) are rows of the per-step table, bit for bit
    for i, tau in enumerate(snaps["tau"]):
        (row,) = np.flatnonzero(steps["tau"] == tau)
        for key in steps:
            np.testing.assert_array_equal(steps[key][row], snaps[key][i], err_msg=f"{key} at tau = {tau}")
    # energy balance at every step: measured at most 2.8e-4 (relative, second order in dt)
    balance = step_energy_balance(steps)
    assert balance[0] == 0.0 and np.max(np.abs(balance)) < 1e-3, np.max(np.abs(balance))
    # cumulative, and exactly what the jets lost (slab 0.1) at every step
    assert np.all(np.diff(steps["deposited_energy"]) >= 0) and steps["deposited_energy"][-1] > 0
    np.testing.assert_allclose(steps["jet_energy"].sum(axis=1) + 0.1 * steps["deposited_energy"], 200.0, rtol=1e-12)
    with h5py.File(run.result.output, "r") as f:
        assert f["conservation/steps/energy"].attrs["units"] == "GeV"
    assert "largest over 41 steps" in format_summary(run.result)


def test_random_direction_is_reproducible() -> None:
    from relsph.run import source_terms

    cfg = config_from_dict(dijet_config(sources=[{"type": "dijet", "phi": "random", "seed": 7}]))
    j1, _ = source_terms(cfg)
    j2, _ = source_terms(config_from_dict(dijet_config(sources=[{"type": "dijet", "phi": "random", "seed": 7}])))
    j3, _ = source_terms(config_from_dict(dijet_config(sources=[{"type": "dijet", "phi": "random", "seed": 8}])))
    assert j1 == j2 and j1[0]["direction"] != j3[0]["direction"]
    d0, d1 = j1[0]["direction"], j1[1]["direction"]
    assert d0[0] == -d1[0] and d0[1] == -d1[1]
    assert cfg.sources[0].tau_form == 1.0 and cfg.sources[0].slab_width == 0.1  # defaults resolved


def dijet500_config(skip_dead: bool, times: list[float]) -> dict[str, Any]:
    """A 500 GeV di-jet (docs/physics.md §8.2, no flow factor) in viscous (2+1)D Gubser flow, spacing
    0.05 fm, h 0.1 fm, run until every particle has frozen out at 150 MeV."""
    return dijet_config(
        initial_conditions={"type": "gubser", "tau0": 1.0, "spacing": 0.05, "extent": 5.0, "viscous": True},
        sph={"h": 0.1},
        time={"tau_end": 12.0},
        output={"times": times},
        hydro={
            "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
            "initial": "analytic",
            "regulator": {"max_inverse_reynolds": 1.0},
        },
        freezeout={"temperature": 0.15, "skip_dead": skip_dead, "stop_when_frozen": True},
        sources=[{"type": "dijet", "energy": 500.0}],
    )


@pytest.mark.slow
def test_500_GeV_dijet_in_viscous_hydro_runs_to_freezeout(run_hydro: Any) -> None:
    """A 500 GeV di-jet (docs/physics.md §8.2: no flow factor) in viscous (2+1)D Gubser flow (spacing
    0.05 fm, h 0.1 fm) runs without NaN until every particle has frozen out
    (freezeout.stop_when_frozen); the causality classes of the particles the jets crossed are
    counted, and the per-step energy balance is checked.

    What it takes (docs/sources.md, "Violent jets"): the jets couple only to fluid that has not
    frozen out, so they stop when they leave the hydrodynamic medium instead of re-heating frozen
    fluid; particles isolated from the live fluid (the other unfrozen particles weigh less in
    their kernel than they do) freeze out where they are instead of cooling only as tau^(-1/3)
    under their own kernel's density; dead particles stream freely and do not limit the step."""
    run = run_hydro(dijet500_config(skip_dead=True, times=[2.0, 12.0]), "dijet500")
    r = run.result
    # ended by freeze-out, not by tau_end: measured at tau = 6.26 fm/c after 421 steps (30 s on
    # 1 thread)
    assert r.status == "ok" and r.frozen_out and r.tau < 7.0
    assert r.frozen == r.particles == 40401
    assert [t for t, _ in run.snapshots] == [1.0, 2.0, r.tau]
    last = run.snapshots[-1][1]
    for key, value in last.items():
        assert np.all(np.isfinite(value)), key
    assert np.all(last["frozen"] == 1)
    # every particle that started above T_fo left one element
    first = run.snapshots[0][1]
    with h5py.File(r.output, "r") as f:
        elements = f["freezeout/temperature"].shape[0]
        tau_h, active = f["sources/tau"][()], f["sources/active"][()]
    assert elements == np.count_nonzero(first["temperature"] > 0.15) == 4621
    # the jets stopped when they left the live fluid (each has 456.3 GeV left; last active at
    # tau = 2.59 fm/c)
    c = run.conservation
    assert np.all(c["jet_energy"][-1] < 480.0) and np.all(c["jet_energy"][-1] > 400.0)
    assert np.all(active[tau_h > 3.0] == 0)
    # causality near the jets (|y| < 0.5) at tau = 2, while they deposit: measured causal 370,
    # undetermined 2659, acausal 38 of 3067, none of the acausal ones live (the 202 live: 70
    # causal, 132 undetermined). (At the end every particle there is frozen fluid, whose pi the
    # regulator holds at sqrt(pi:pi) = P: 969 of 1717 acausal, not a hydrodynamic state.) The
    # regulator acts 103800 times.
    mid = dict(run.snapshots)[2.0]
    near = np.abs(mid["position"][:, 1]) < 0.5
    counts = np.bincount(mid["causality"][near].astype(int), minlength=3)
    assert counts.sum() == np.count_nonzero(near) > 0
    assert counts[2] < 0.02 * counts.sum()
    assert np.count_nonzero(mid["causality"][near & (mid["frozen"] == 0)] == 2) == 0
    assert r.regulated > 0
    # 273 particles froze out isolated from the live fluid (jet-heated particles in the cavities
    # the jets blew); 205 are above T_fo at the end, all frozen out
    hot = np.count_nonzero(last["temperature"] > 0.15)
    assert 0 < r.isolated < 0.1 * elements and hot < 0.01 * r.particles
    # energy balance at every step, E + work - E0 - deposited (dead particles count with what
    # they had when they died; docs/sources.md, "Violent jets"): measured at most 1.30e-2 while
    # the jets deposit (tau <= 2.5; the second step, as without skip_dead, where the regulator
    # scales back the initial pi next to the jets' start; 6.8e-3 while dead particles could border
    # evolved ones, whose energy loss offset part of it), -1.9e-3 at tau = 3.5 and -2.45e-2 at the end, of which the
    # regulator's rescaling of pi is -9.57 GeV (-1.0e-2) and dead particles coming back to life
    # -7.76 GeV (-8.1e-3, nearly all in one revival at tau ~ 6.2); the rest (time stepping and
    # the jets' coupling) is at most 6.4e-3. (Before the viscous gradients were taken of
    # u_hat/gamma, the balance grew to +6.4e-2 by tau = 4.)
    from relsph.run import format_summary, step_energy_balance

    steps = r.conservation_steps
    balance = step_energy_balance(steps)
    rest = step_energy_balance(steps, accounted=True)
    early = steps["tau"] <= 2.5
    assert np.max(np.abs(balance[early])) < 1.5e-2
    assert np.max(np.abs(balance[steps["tau"] <= 4.0])) < 1.5e-2
    assert np.max(np.abs(balance)) < 0.04
    assert np.max(np.abs(rest)) < 1e-2
    scale = steps["energy"][0] + steps["deposited_energy"][-1]
    for key in ("regulator_energy", "revival_energy"):
        assert steps[key][0] == 0.0 and 0.0 < abs(steps[key][-1]) < 0.02 * scale, key
    summary = format_summary(r)  # the summary says where the energy went
    assert "of it regulator energy" in summary and "of it revival energy" in summary
    assert "the rest, largest" in summary


def test_500_GeV_dijet_without_skip_dead_conserves_energy(run_hydro: Any) -> None:
    """The same 500 GeV di-jet with every frozen particle evolved (freezeout.skip_dead off): the
    viscous scheme alone conserves energy to the time stepping at every step, through the jets'
    deposit and after it, to full freeze-out (docs/sources.md, "Violent jets")."""
    r = run_hydro(dijet500_config(skip_dead=False, times=[12.0]), "dijet500_all").result
    # measured: every particle frozen out at tau = 3.77 fm/c after 156 steps (19 s on 1 thread)
    assert r.status == "ok" and r.frozen_out and r.frozen == r.particles and r.tau < 5.0
    from relsph.run import step_energy_balance

    steps = r.conservation_steps
    balance = step_energy_balance(steps)
    rest = step_energy_balance(steps, accounted=True)
    late = steps["tau"] >= 2.5
    # measured: balance +1.45e-3 at the end, at most 1.3e-2 (the first step, where the
    # regulator scales back the initial pi next to the jets' start: +1.0e-2); without the
    # regulator's +0.70 GeV at most 4.5e-3, and after tau = 2.5 it moves by 1.4e-4 only
    assert abs(balance[-1]) < 3e-3
    assert np.max(np.abs(rest)) < 6e-3
    assert np.max(np.abs(balance[late] - balance[late][0])) < 1e-3
    assert np.all(steps["revival_energy"] == 0.0)


def test_config_errors() -> None:
    with pytest.raises(ConfigError, match=r"^relsph: config: sources\[0\]\.energy"):
        config_from_dict(dijet_config(sources=[{"type": "dijet", "energy": -3.0}]))
    with pytest.raises(ConfigError, match=r"sources need \(2\+1\)D or \(3\+1\)D"):
        config_from_dict(
            {"dimension": 1, "initial_conditions": {"type": "bjorken"}, "sources": [{"type": "dijet"}]}
        )
    with pytest.raises(ConfigError, match=r"sources\[0\]\.tau_form must be >= initial_conditions\.tau0"):
        config_from_dict(dijet_config(sources=[{"type": "dijet", "tau_form": 0.5}]))
    with pytest.raises(ConfigError, match=r"sources\[0\]\.path: file not found"):
        config_from_dict(dijet_config(sources=[{"type": "file", "path": "/nonexistent/deposits.txt"}]))
    with pytest.raises(ConfigError, match=r"sources\[0\]\.deposition"):
        config_from_dict(dijet_config(sources=[{"type": "dijet", "deposition": "sideways"}]))


def test_compare_maps_show_the_jets(run_hydro: Any, tmp_path: Path) -> None:
    """relsph plot --compare: side-by-side PNGs of source on and off; the on-run is hotter where
    the jets went (the kernel-interpolated maps are returned)."""
    from relsph.cli import main
    from relsph.plot import plot_comparison

    on = run_hydro(dijet_config(), "on")
    off = run_hydro(dijet_config(sources=[]), "off")
    written, grids = plot_comparison(on.result.output, off.result.output, [1.4], None, tmp_path / "maps",
                                     resolution=60, extent=3.0)
    assert [p.name for p in written] == ["compare_energy_density_tau1.4.png"]  # ideal: no pi diagnostics
    assert all(p.stat().st_size > 1000 for p in written)
    e_on, e_off = grids[("energy_density", 1.4)]
    centre = slice(25, 35)
    assert np.nanmax(e_on[:, centre]) > 2 * np.nanmax(e_off[:, centre])  # along y = 0, the jets' path
    assert main(["plot", str(on.result.output), "--compare", str(off.result.output), "--tau", "1.4",
                 "--resolution", "40", "--out", str(tmp_path / "cli")]) == 0
    assert len(list((tmp_path / "cli").glob("compare_*.png"))) == 1


@pytest.mark.parametrize("milne", [False, True])
def test_3d_bookkeeping(milne: bool) -> None:
    """(3+1)D (Cartesian and Milne): jet energy + deposited = initial to round-off (no slab in
    3D), and the fluid's extra energy equals the deposit to 1e-3."""
    def make(with_jet: bool) -> Any:
        s = engine_settings(dimension=3, coordinates="milne" if milne else "cartesian", tau0=0.6 if milne else 0.0,
                            sph={"h": 0.3, "h_eta": 0.3}, time={"dt": 0.01})
        sim = _core.Simulation(s)
        if with_jet:
            sim.set_sources([jet(tau_form=s.tau0, origin=[-0.3, 0.0, 0.0], h_jet=0.4)], [])
        x = np.arange(-1.5, 1.5 + 1e-9, 0.15)
        z = np.arange(-1.5, 1.5 + 1e-9, 0.15)
        X, Y, Z = np.meshgrid(x, x, z, indexing="ij")
        pos = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
        n = len(pos)
        sim.initialise(pos, np.zeros((n, 3)), np.full(n, 0.15**3), "temperature", np.full(n, 0.4))
        return sim

    on, off = make(True), make(False)
    t_end = (0.6 if milne else 0.0) + 0.3
    gain, _, b1 = energy_gain(on, off, t_end)
    assert b1["jet_energy"][0] + b1["deposited_energy"] == pytest.approx(100.0, rel=1e-12)
    assert b1["deposited_energy"] > 1.0
    assert abs(gain / b1["deposited_energy"] - 1) < 1e-3


def test_flow_factor() -> None:
    """flow_factor: the loss is multiplied by u.n = gamma (1 - v.n_hat) of the fluid at the jet:
    1 at rest; in a medium moving along the jet at u^x = 0.5 (same rest-frame s) the jet loses
    gamma (1 - v) times as much; against the flow gamma (1 + v)."""
    u = 0.5
    gamma = math.sqrt(1 + u * u)
    v = u / gamma
    rates = {}
    for name, flow, ux in (("rest", True, 0.0), ("plain", False, 0.5), ("along", True, 0.5), ("against", True, -0.5)):
        sim = box(False, 0.3, 1e-4, [jet(flow_factor=flow)], u=(ux, 0.0))
        sim.advance(1e-4)
        rates[name] = sim.source_history()["energy_loss_rate"][0]
    assert rates["rest"] == pytest.approx(rates["plain"], rel=1e-12)  # a uniform flow does not change s
    assert rates["along"] == pytest.approx(rates["plain"] * gamma * (1 - v), rel=1e-12)
    assert rates["against"] == pytest.approx(rates["plain"] * gamma * (1 + v), rel=1e-12)
