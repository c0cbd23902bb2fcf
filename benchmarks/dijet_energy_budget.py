"""Energy budget of the 500 GeV di-jet in viscous (2+1)D Gubser flow run to freeze-out
(tests/physics/test_sources.py::test_500_GeV_dijet_in_viscous_hydro_runs_to_freezeout).

Runs the test's configuration with one change at a time and prints the per-step energy balance
(relsph.run.step_energy_balance) at a few times, its largest jumps, and, where the engine reports
them, the budget terms of conservation/steps. A diagnostic, not a test:

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/dijet_energy_budget.py [--out DIR] [variant ...]

variants: base, no_skip_dead, no_regulator, regulator2 (max_inverse_reynolds 2), half_dt
(cfl, relaxation and deformation factors halved), tenth_dt. The per-step tables go to
DIR/dijet_budget_<variant>.npz (DIR: the current folder unless --out is given).
"""

from __future__ import annotations

import argparse
import copy
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from relsph.config import config_from_dict
from relsph.run import run_simulation, step_energy_balance

BASE: dict[str, Any] = {
    "dimension": 2,
    "coordinates": "milne",
    "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.05, "extent": 5.0, "viscous": True},
    "sph": {"h": 0.1},
    "time": {"tau_end": 12.0},
    "output": {"times": [2.0, 12.0]},
    "hydro": {
        "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
        "initial": "analytic",
        "regulator": {"max_inverse_reynolds": 1.0},
    },
    "freezeout": {"temperature": 0.15, "skip_dead": True, "stop_when_frozen": True},
    "sources": [{"type": "dijet", "energy": 500.0}],
}


def variant(name: str) -> dict[str, Any]:
    cfg = copy.deepcopy(BASE)
    name, _, until = name.partition("@")  # name@tau: stop at tau
    if until:
        cfg["time"]["tau_end"] = float(until)
        cfg["output"]["times"] = [2.0, float(until)]
    if name == "base":
        pass
    elif name == "no_skip_dead":
        cfg["freezeout"]["skip_dead"] = False
    elif name == "no_regulator":
        cfg["hydro"]["regulator"] = {"max_inverse_reynolds": None}
    elif name == "ideal":
        cfg["initial_conditions"]["viscous"] = False
        del cfg["hydro"]
    elif name == "regulator2":
        cfg["hydro"]["regulator"] = {"max_inverse_reynolds": 2.0}
    elif name in ("half_dt", "tenth_dt"):
        f = 0.5 if name == "half_dt" else 0.1
        cfg["time"].update(cfl=0.25 * f, relaxation_factor=0.5 * f, deformation_factor=0.2 * f)
    else:
        raise SystemExit(f"unknown variant {name}")
    return cfg


def report(out: Path, name: str) -> None:
    cfg = variant(name)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        import relsph.run as rr

        made = []
        make = rr.make_engine
        rr.make_engine = lambda *a, **k: made.append(make(*a, **k)) or made[-1]  # keep the engine
        r = run_simulation(config_from_dict(cfg), output=Path(tmp) / "run.h5", progress=False)
        rr.make_engine = make
        revivals = getattr(made[0], "revivals", "n/a")
        wall = time.perf_counter() - t0
    st = r.conservation_steps
    tau = st["tau"]
    bal = step_energy_balance(st)
    np.savez(out / f"dijet_budget_{name.replace('@', '_')}.npz", **st)
    print(f"== {name}: status {r.status}, tau {r.tau:.3f}, steps {r.steps}, wall {wall:.0f} s, "
          f"regulated {r.regulated}, frozen {r.frozen}, isolated {r.isolated}, revivals {revivals}")
    early = tau <= 2.5
    print(f"   balance: max |early| {np.max(np.abs(bal[early])):.3e}, final {bal[-1]:+.3e}, "
          f"max |all| {np.max(np.abs(bal)):.3e}")
    for t in (1.5, 2.0, 2.5, 3.0, 3.3, 3.5, r.tau):
        i = min(np.searchsorted(tau, t), len(tau) - 1)
        print(f"   tau {tau[i]:.3f}  balance {bal[i]:+.3e}  E {st['energy'][i]:.2f}  "
              f"work {st['longitudinal_work'][i]:.2f}  deposited {st['deposited_energy'][i]:.2f}")
    jumps = np.diff(bal)
    top = np.argsort(-np.abs(jumps))[:8]
    print("   largest per-step changes of the balance:")
    for i in sorted(top):
        print(f"     step {i}->{i + 1}  tau {tau[i]:.4f}  d balance {jumps[i]:+.3e}")
    norm = st["energy"][0] + st["longitudinal_work"][0] + st["deposited_energy"][-1] - st["deposited_energy"][0]
    gain = bal[-1] * norm
    print(f"   gain at the end {gain:+.3f} GeV of {norm:.2f}")
    for k in ("regulator_energy", "revival_energy"):
        if k in st:
            print(f"   {k}: {st[k][-1]:+.4f} GeV ({st[k][-1] / norm:+.3e}); at tau 2.5 "
                  f"{st[k][np.searchsorted(tau, 2.5)]:+.4f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path.cwd(), help="folder for the per-step tables")
    parser.add_argument("variants", nargs="*", default=["base"])
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.variants:
        report(args.out, name)
