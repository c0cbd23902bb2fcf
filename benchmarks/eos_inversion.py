"""Inversion throughput of the charged EoS families: (e, n_B, n_S, n_Q) -> (T, mu) per second.

Run by hand (single core unless --threads is given):

    python benchmarks/eos_inversion.py [--points 20000] [--repeat 3] [--threads 1]
                                       [--output benchmarks/results/eos_inversion.json]

Points: uniform T in [0.12, 0.5] GeV, mu_B in [-0.3, 0.3], mu_S in [-0.1, 0.1], mu_Q in
[-0.05, 0.05] GeV, restricted to each family's domain. "cold": no guess (the family's own seed);
"warm": the densities changed by 1% and the previous solution (T, mu) given as the guess (what a
hydro step sees). The same cold and warm for from_entropy_densities (the engine's path: it
inverts (s, n) per particle with the previous (T, mu) as the guess), and the forward evaluation
from_temperature_mu. Times are the best of --repeat calls through the vectorised binding (the
Python overhead per call is included but negligible for 20000 points).

    python benchmarks/eos_inversion.py --solvers [--points 4000] [--repeat 5]
                                       [--output benchmarks/results/eos_inversion_solvers.json]

compares the iterative solvers (docs/eos.md "Root finding") on the lattice ladder (lattice for
mu_B/T <= 2.5, tanh_conformal beyond): Newton vs GSL's hybridsj, alone (newton_only, gsl_only)
and as the first solver of the chain (newton, gsl), at mu_B/T = 0 ... 5 with T uniform in
[0.1, 0.5] GeV; cold (the family's seed) and warm (1 % changed densities, the previous solution
as the guess), from (e, n) and from (s, n). The solvers alternate call by call (A/B
interleaved) within each repeat; times are the best repeat. Failure = status != ok; the
agreement is the largest |T_gsl/T_newton - 1| where both converged.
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



def _write(args: argparse.Namespace, record: dict) -> int:
    """The result file: the record plus the machine, Python and date."""
    record = {**record, "machine": {"platform": platform.platform(), "cpu": cpu_model(), "cpus": os.cpu_count()},
              "python": sys.version.split()[0], "date": time.strftime("%Y-%m-%d")}
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.output}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--output", type=Path, default=Path(__file__).parent / "results" / "eos_inversion.json")
    parser.add_argument("--solvers", action="store_true", help="Newton vs GSL hybridsj on the ladder (A/B interleaved)")
    args = parser.parse_args(argv)
    os.environ["OMP_NUM_THREADS"] = str(args.threads)  # before the engine is loaded
    if args.solvers:
        if args.output == parser.get_default("output"):
            args.output = args.output.with_name("eos_inversion_solvers.json")
        return solvers(args)

    import numpy as np

    from relsph import _core
    from relsph.eos import make_eos

    lattice = make_eos("lattice")
    families = {
        "conformal": make_eos("conformal"),
        "conformal_diagonal": make_eos("conformal_diagonal"),
        "tanh_conformal": _core.EoSLadder(lattice).tanh_conformal,  # lattice-matched parameters
        "lattice": lattice,
        "ladder": _core.EoSLadder(lattice),
    }
    rng = np.random.default_rng(12345)
    n = args.points
    T = rng.uniform(0.12, 0.5, n)
    mB = rng.uniform(-0.3, 0.3, n)
    mS = rng.uniform(-0.1, 0.1, n)
    mQ = rng.uniform(-0.05, 0.05, n)

    def best(fn):
        times = []
        out = None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - t0)
        return min(times), out

    results = {}
    for name, eos in families.items():
        dom = eos.in_domain(T, mB, mS, mQ)
        t, m = T[dom], np.column_stack([mB, mS, mQ])[dom]
        k = len(t)
        fwd = eos.from_temperature_mu(t, *m.T)
        e, nB, nS, nQ = (fwd[c] for c in ("energy_density", "n_B", "n_S", "n_Q"))
        t_fwd, _ = best(lambda: eos.from_temperature_mu(t, *m.T))
        t_cold, cold = best(lambda: eos.from_densities(e, nB, nS, nQ))
        guess = np.column_stack([t, m])
        t_warm, warm = best(lambda: eos.from_densities(1.01 * e, 1.01 * nB, 1.01 * nS, 1.01 * nQ, guess=guess))
        s = fwd["entropy_density"]
        t_s, ent = best(lambda: eos.from_entropy_densities(s, nB, nS, nQ))
        t_sw, ent_w = best(lambda: eos.from_entropy_densities(1.01 * s, 1.01 * nB, 1.01 * nS, 1.01 * nQ, guess=guess))
        # the engine's guess: the previous solution moved along the isentrope, T (s/s_old)^cs2
        # and mu by the same factor (charged_thermo_pass)
        moved = guess * (1.01 ** fwd["cs2"])[:, None]
        t_si, ent_i = best(lambda: eos.from_entropy_densities(1.01 * s, 1.01 * nB, 1.01 * nS, 1.01 * nQ, guess=moved))
        results[name] = {
            "points": int(k),
            "forward_per_s": k / t_fwd,
            "cold_per_s": k / t_cold,
            "warm_per_s": k / t_warm,
            "entropy_cold_per_s": k / t_s,
            "entropy_warm_per_s": k / t_sw,
            "entropy_isentrope_per_s": k / t_si,
            "entropy_isentrope_mean_evaluations": float(ent_i["iterations"].mean()),
            "entropy_isentrope_ok_fraction": float((ent_i["status"] == 0).mean()),
            "cold_mean_evaluations": float(cold["iterations"].mean()),
            "warm_mean_evaluations": float(warm["iterations"].mean()),
            "entropy_cold_mean_evaluations": float(ent["iterations"].mean()),
            "entropy_warm_mean_evaluations": float(ent_w["iterations"].mean()),
            "cold_ok_fraction": float((cold["status"] == 0).mean()),
            "warm_ok_fraction": float((warm["status"] == 0).mean()),
            "entropy_ok_fraction": float((ent["status"] == 0).mean()),
            "entropy_warm_ok_fraction": float((ent_w["status"] == 0).mean()),
        }
        r = results[name]
        print(
            f"{name:20s} {k:6d} pts  forward {r['forward_per_s']:10.3g}/s  cold {r['cold_per_s']:10.3g}/s "
            f"({r['cold_mean_evaluations']:.2f} evals)  warm {r['warm_per_s']:10.3g}/s "
            f"({r['warm_mean_evaluations']:.2f} evals)  from s cold {r['entropy_cold_per_s']:10.3g}/s "
            f"({r['entropy_cold_mean_evaluations']:.2f})  warm {r['entropy_warm_per_s']:10.3g}/s "
            f"({r['entropy_warm_mean_evaluations']:.2f})  isentrope {r['entropy_isentrope_per_s']:10.3g}/s "
            f"({r['entropy_isentrope_mean_evaluations']:.2f})"
        )
    record = {
        "benchmark": "eos_inversion",
        "threads": args.threads,
        "points_requested": n,
        "results": results,
    }
    return _write(args, record)


def solvers(args) -> int:
    import numpy as np

    from relsph import _core
    from relsph.eos import load_table

    table = load_table()
    methods = ("newton_only", "gsl_only", "newton", "gsl")
    ladders = {m: _core.EoSLadder(_core.LatticeEoS(table, solver=m)) for m in methods}
    rng = np.random.default_rng(2024)
    results: dict = {}
    for r in (0.0, 1.0, 2.0, 2.5, 3.0, 4.0, 5.0):
        T = rng.uniform(0.1, 0.5, args.points)
        mu = r * T
        fwd = ladders["newton"].from_temperature_mu(T, mu)
        e, s, nB = fwd["energy_density"], fwd["entropy_density"], fwd["n_B"]
        guess = np.column_stack([T, mu, np.zeros_like(T), np.zeros_like(T)])
        cases = {
            "e_cold": lambda L: L.from_densities(e, nB),
            "e_warm": lambda L: L.from_densities(1.01 * e, 1.01 * nB, guess=guess),
            "s_cold": lambda L: L.from_entropy_densities(s, nB),
            "s_warm": lambda L: L.from_entropy_densities(1.01 * s, 1.01 * nB, guess=guess),
        }
        row: dict = {"rung_counts": np.bincount(fwd_rungs(ladders["newton"], T, mu), minlength=4).tolist()}
        for case, call in cases.items():
            best = {m: np.inf for m in methods}
            out: dict = {}
            for _ in range(args.repeat):
                for m in methods:  # interleaved: each repeat times every solver once, in turn
                    t0 = time.perf_counter()
                    out[m] = call(ladders[m])
                    best[m] = min(best[m], time.perf_counter() - t0)
            entry = {}
            for m in methods:
                ok = out[m]["status"] == 0
                entry[m] = {
                    "us_per_inversion": 1e6 * best[m] / args.points,
                    "failure_fraction": float(1.0 - ok.mean()),
                    "mean_evaluations": float(out[m]["iterations"].mean()),
                }
            for a, b in (("newton_only", "gsl_only"), ("newton", "gsl")):
                both = (out[a]["status"] == 0) & (out[b]["status"] == 0)
                dT = np.abs(out[b]["temperature"][both] / out[a]["temperature"][both] - 1.0)
                entry[f"{a}_vs_{b}_max_dT"] = float(dT.max()) if dT.size else None
            row[case] = entry
            print(
                f"mu_B/T {r:3.1f} {case:7s} "
                + "  ".join(f"{m} {entry[m]['us_per_inversion']:6.2f} us fail {entry[m]['failure_fraction']:.4f}" for m in methods)
                + f"  max|dT/T| {entry['newton_only_vs_gsl_only_max_dT']}"
            )
        results[f"{r:g}"] = row
    record = {
        "benchmark": "eos_inversion_solvers",
        "threads": args.threads,
        "points_per_mu_over_T": args.points,
        "repeat": args.repeat,
        "results": results,
    }
    return _write(args, record)


def fwd_rungs(ladder, T, mu):
    """Which rung serves each (T, mu_B) point (the ladder's from_densities at its own e, n)."""
    fwd = ladder.from_temperature_mu(T, mu)
    return ladder.from_densities(fwd["energy_density"], fwd["n_B"])["rung"]


if __name__ == "__main__":
    sys.exit(main())
