"""Cost of the conserved charges and of the lattice EoS in a (2+1)D Milne run.

Run by hand (one thread; every case is run --repeat times, round robin, and the fastest kept):

    python benchmarks/charges_cost.py [--spacing 0.05] [--extent 3] [--steps 20] [--repeat 5]
                                      [--output benchmarks/results/charges_cost.json]

Set-up: the ideal Gubser profile (q = 1/fm, tau0 = 1 fm) with T_hat scaled so that the centre is at
T = 0.4 GeV (0.14 GeV at r = 3 fm, the corners of the square lower), given to the engine as a
temperature field, so every EoS starts from the same T(x, y) and u(x, y); it is a smooth profile,
not a solution, for the non-conformal EoS. With charges, mu_X = (mu/T)_X T with
(mu/T) = (0.3, 0.2, 0.1) for B, S, Q. h = 2 x spacing, rk2, adaptive step; viscous: eta/s = 0.2,
tau_pi = 5 eta/(e+P), Israel-Stewart, pi = 0 at tau0, max_inverse_reynolds 5.

Cases (ideal and viscous each): conformal without charges (the engine's closed-form uncharged
path), conformal with B, S, Q (the charged conformal family), lattice without charges and lattice
with B, S, Q (both the fallback ladder lattice -> tanh_conformal -> conformal -> conformal_diagonal
of eos.type lattice, eos.fallback true). The initialisation and one warm-up step are not timed;
then --steps steps are timed. us/particle-step = wall / (particles x steps) on one thread (= per
core). The ladder rung counts after the last step and the engine's phase fractions
(Simulation.timings() over the timed steps) are recorded.

The configuration validator allows the gubser initial conditions with eos.type conformal only, so
the script builds the initial state and the engine itself, the way relsph.run does
(make_settings, engine_eos, Simulation.initialise with charge_field chemical_potential).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scenes import cpu_model  # noqa: E402

MU_OVER_T = (0.3, 0.2, 0.1)
T_CENTRE = 0.4  # GeV at r = 0, tau0



def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spacing", type=float, default=0.05)
    parser.add_argument("--extent", type=float, default=3.0)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--output", type=Path, default=Path(__file__).parent / "results" / "charges_cost.json")
    parser.add_argument("--conformal-only", action="store_true",
                        help="only the conformal cases (no lattice runs), e.g. for the ideal / viscous BSQ ratio")
    args = parser.parse_args(argv)
    os.environ["OMP_NUM_THREADS"] = "1"  # before the engine is loaded

    import numpy as np

    from relsph import _core
    from relsph.config import EoSConfig, config_from_dict
    from relsph.eos import engine_eos
    from relsph.ic.analytic import gubser
    from relsph.run import make_settings

    hbarc = 0.1973269804
    T_hat = T_CENTRE / hbarc  # T(tau0 = 1, r = 0) = T_hat / fm for q = 1/fm
    state = gubser(q=1.0, T_hat=T_hat, tau0=1.0, extent=args.extent, spacing=args.spacing)
    T = np.asarray(state.values)
    mu = np.ascontiguousarray(T[:, None] * np.asarray(MU_OVER_T)[None, :])

    def config(viscous: bool, charges: list[str]):
        d = {
            "dimension": 2,
            "coordinates": "milne",
            "threads": 1,
            "initial_conditions": {
                "type": "gubser", "tau0": 1.0, "spacing": args.spacing, "q": 1.0,
                "T_hat": T_hat, "extent": args.extent,
            },
            "sph": {"h": 2 * args.spacing},
            "time": {"tau_end": 10.0},
            "eos": {"type": "conformal"},
            "hydro": {"charges": charges},
        }
        if viscous:
            d["hydro"].update({
                "shear": {"model": "constant", "eta_over_s": 0.2, "eta_definition": "entropy",
                          "tau_pi_coefficient": 5.0, "second_order": "israel-stewart"},
                "initial": "zero",
                "regulator": {"max_inverse_reynolds": 5.0},
            })
        return config_from_dict(d)

    def one_run(viscous: bool, eos_type: str, charged: bool):
        cfg = config(viscous, ["B", "S", "Q"] if charged else [])
        settings = make_settings(cfg, _core)
        eos = engine_eos(EoSConfig(type=eos_type), charged)  # lattice: the ladder (fallback true)
        sim = _core.Simulation(settings) if eos is None else _core.Simulation(settings, eos)
        extra = {"charge_field": "chemical_potential", "charges": mu} if charged else {}
        if viscous:
            extra["navier_stokes"] = False
        sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values, **extra)
        sim.advance(10.0, 1)  # warm-up: first neighbour list, first (cold) inversions
        s0, tau0 = int(sim.steps), float(sim.tau)
        phases0 = dict(sim.timings())
        t0 = time.perf_counter()
        sim.advance(10.0, args.steps)
        wall = time.perf_counter() - t0
        phases = {k: v - phases0.get(k, 0.0) for k, v in sim.timings()}
        total = sum(phases.values())
        steps = int(sim.steps) - s0
        snap = sim.snapshot()
        rungs = None
        if eos_type == "lattice" and "eos_rung" in snap:
            codes = np.asarray(snap["eos_rung"]).astype(np.int64)
            rungs = [int(np.count_nonzero(codes == k)) for k in range(4)]
        return {
            "wall_seconds": wall,
            "steps": steps,
            "tau": [tau0, float(sim.tau)],
            "us_per_particle_step": 1e6 * wall / (int(sim.n_particles) * steps),
            "rungs_lattice_tanh_conformal_diagonal": rungs,
            "phase_fractions": {k: v / total for k, v in phases.items()} if total > 0 else {},
            "T_range_GeV": [float(np.min(snap["temperature"])), float(np.max(snap["temperature"]))],
        }

    cases = [
        ("conformal", False),
        ("conformal", True),
        ("lattice", False),
        ("lattice", True),
    ]
    if args.conformal_only:
        cases = cases[:2]
    names = {
        (viscous, eos_type, charged): f"{'viscous' if viscous else 'ideal'}/{eos_type}/{'BSQ' if charged else 'none'}"
        for viscous in (False, True)
        for eos_type, charged in cases
    }
    runs_of = {key: [] for key in names}
    for _ in range(args.repeat):  # round robin: a disturbance of the machine hits all cases alike
        for key in names:
            runs_of[key].append(one_run(*key))
    results = {}
    for key, name in names.items():
        runs = runs_of[key]
        best = min(runs, key=lambda r: r["us_per_particle_step"])
        best["all_us_per_particle_step"] = [r["us_per_particle_step"] for r in runs]
        results[name] = best
        print(
            f"{name:28s} {best['us_per_particle_step']:8.3f} us/particle-step  (runs "
            + ", ".join(f"{v:.3f}" for v in best["all_us_per_particle_step"])
            + f"; {best['steps']} steps, tau {best['tau'][0]:.3f}->{best['tau'][1]:.3f}"
            + (f"; rungs {best['rungs_lattice_tanh_conformal_diagonal']}" if best["rungs_lattice_tanh_conformal_diagonal"] else "")
            + ")"
        )
    ratios = {}
    for kind in ("ideal", "viscous"):
        c = {k.split("/", 1)[1]: v["us_per_particle_step"] for k, v in results.items() if k.startswith(kind)}
        if args.conformal_only:
            ratios[kind] = {"conformal_BSQ_over_conformal_none": c["conformal/BSQ"] / c["conformal/none"]}
            print(kind, " ".join(f"{k} {v:.2f}" for k, v in ratios[kind].items()))
            continue
        ratios[kind] = {
            "lattice_BSQ_over_conformal_BSQ": c["lattice/BSQ"] / c["conformal/BSQ"],
            "lattice_BSQ_over_conformal_none": c["lattice/BSQ"] / c["conformal/none"],
            "lattice_BSQ_over_lattice_none": c["lattice/BSQ"] / c["lattice/none"],
            "conformal_BSQ_over_conformal_none": c["conformal/BSQ"] / c["conformal/none"],
            "lattice_none_over_conformal_none": c["lattice/none"] / c["conformal/none"],
        }
        print(kind, " ".join(f"{k} {v:.2f}" for k, v in ratios[kind].items()))
    c_v = {k: v["us_per_particle_step"] for k, v in results.items()}
    for kind in ("conformal/none", "conformal/BSQ") + (() if args.conformal_only else ("lattice/none", "lattice/BSQ")):
        ratios.setdefault("viscous_over_ideal", {})[kind] = c_v[f"viscous/{kind}"] / c_v[f"ideal/{kind}"]
    ratios["ideal_conformal_none_over_viscous_conformal_BSQ"] = c_v["ideal/conformal/none"] / c_v["viscous/conformal/BSQ"]
    print(f"ideal (conformal, no charges) / viscous (conformal, B S Q): {ratios['ideal_conformal_none_over_viscous_conformal_BSQ']:.3f}")
    record = {
        "benchmark": "charges_cost",
        "threads": 1,
        "setup": {
            "profile": "ideal Gubser T(x, y), u(x, y) at tau0 = 1 fm, q = 1/fm, T_hat = T_centre / hbarc",
            "T_centre_GeV": T_CENTRE,
            "mu_over_T": list(MU_OVER_T),
            "spacing_fm": args.spacing,
            "h_fm": 2 * args.spacing,
            "extent_fm": args.extent,
            "particles": int(state.position.shape[0]),
            "timed_steps": args.steps,
            "repeat": args.repeat,
            "viscous": "eta/s 0.2, tau_pi 5 eta/(e+P), israel-stewart, pi = 0 at tau0, max_inverse_reynolds 5",
            "lattice": "eos.type lattice with fallback (the ladder), default table and parameters",
        },
        "machine": {"platform": platform.platform(), "cpu": cpu_model(), "cpus": os.cpu_count()},
        "python": sys.version.split()[0],
        "date": time.strftime("%Y-%m-%d"),
        "results": results,
        "ratios": ratios,
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
