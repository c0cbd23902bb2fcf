"""Memory per particle, by array, of (2+1)D Gubser runs (target: viscous with B, S, Q < 1 KB).

Every case runs in a fresh process so that its peak resident set (ru_maxrss) is its own:
the initial state is built, the resident set noted, then the engine is initialised and steps
(the first step builds every buffer). Reported per particle:
  * peak RSS growth: (peak RSS - RSS before initialise) / N, what the operating system saw;
  * the engine's own accounting (Simulation.memory(): the capacity of every array it holds,
    grouped as state, Runge-Kutta registers, per-particle derived arrays, neighbour list,
    pair gradient factors, pair buffers, freeze-out records).
Set-up: the (2+1)D Milne ideal Gubser profile of benchmarks/charges_cost.py (T = 0.4 GeV at the
centre, mu/T = (0.3, 0.2, 0.1) for B, S, Q with charges), h = 2 x spacing, rk2, adaptive step;
viscous: eta/s = 0.2, Israel-Stewart, pi = 0 at tau0.

Run by hand:  .venv/bin/python benchmarks/memory.py [--spacing 0.02] [--extent 3] [--threads 1]
writes benchmarks/results/memory.json and prints the per-array table (markdown).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import resource
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = [("ideal", False, False), ("viscous", True, False), ("viscous_BSQ", True, True),
         ("viscous_BSQ_freezeout", True, True)]
MU_OVER_T = (0.3, 0.2, 0.1)

# groups of Simulation.memory() names (prefix before the first '.')
GROUPS = {
    "state": "state vector",
    "rk": "Runge-Kutta registers",
    "particles": "per-particle derived arrays",
    "neighbours": "neighbour list (CSR + build scratch)",
    "pair_factors": "pair gradient factors",
    "pair_buffers": "per-thread pair buffers",
    "freezeout": "freeze-out records",
    "other": "other",
}


def _rss_bytes() -> int:
    with open("/proc/self/status", encoding="utf-8") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return -1


def _job(job: dict) -> dict:
    os.environ["OMP_NUM_THREADS"] = str(job["threads"])
    import numpy as np

    from relsph import _core
    from relsph.config import EoSConfig, config_from_dict
    from relsph.eos import engine_eos
    from relsph.ic.analytic import gubser
    from relsph.run import make_settings

    T_hat = 0.4 / 0.1973269804
    state = gubser(q=1.0, T_hat=T_hat, tau0=1.0, extent=job["extent"], spacing=job["spacing"])
    T = np.asarray(state.values)
    mu = np.ascontiguousarray(T[:, None] * np.asarray(MU_OVER_T)[None, :])
    d = {
        "dimension": 2, "coordinates": "milne", "threads": job["threads"],
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": job["spacing"], "q": 1.0,
                               "T_hat": T_hat, "extent": job["extent"]},
        "sph": {"h": 2 * job["spacing"]},
        "time": {"tau_end": 10.0},
        "eos": {"type": "conformal"},
        "hydro": {"charges": ["B", "S", "Q"] if job["charged"] else []},
    }
    if job["viscous"]:
        d["hydro"].update({
            "shear": {"model": "constant", "eta_over_s": 0.2, "eta_definition": "entropy",
                      "tau_pi_coefficient": 5.0, "second_order": "israel-stewart"},
            "initial": "zero", "regulator": {"max_inverse_reynolds": 5.0}})
    if job["freezeout"]:
        d["freezeout"] = {"temperature": 0.15}
    cfg = config_from_dict(d)
    settings = make_settings(cfg, _core)
    eos = engine_eos(EoSConfig(type="conformal"), job["charged"])
    sim = _core.Simulation(settings) if eos is None else _core.Simulation(settings, eos)
    extra = {"charge_field": "chemical_potential", "charges": mu} if job["charged"] else {}
    if job["viscous"]:
        extra["navier_stokes"] = False
    rss0 = _rss_bytes()
    sim.initialise(state.position, state.u, state.cell_volume, state.field, state.values, **extra)
    t0 = time.perf_counter()
    sim.advance(10.0, job["steps"])
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    n = int(sim.n_particles)
    arrays = dict(sim.memory()) if hasattr(sim, "memory") else {}
    groups: dict[str, float] = {}
    for name, b in arrays.items():
        g = name.split(".", 1)[0]
        g = g if g in GROUPS else "other"
        groups[g] = groups.get(g, 0.0) + b / n
    return {**job, "particles": n, "steps": int(sim.steps), "wall_seconds": wall,
            "peak_rss_growth_bytes_per_particle": (peak - rss0) / n,
            "engine_bytes_per_particle": sum(arrays.values()) / n,
            "groups_bytes_per_particle": groups,
            "arrays_bytes_per_particle": {k: v / n for k, v in arrays.items()},
            "stored_pairs_per_particle": float(sim.memory_pairs()) / n if hasattr(sim, "memory_pairs") else None}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spacing", type=float, default=0.02)
    parser.add_argument("--extent", type=float, default=3.0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--output", type=Path, default=ROOT / "benchmarks" / "results" / "memory.json")
    args = parser.parse_args()
    ctx = mp.get_context("spawn")
    rows = []
    for name, viscous, charged in CASES:
        freezeout = name.endswith("freezeout")
        job = dict(case=name, viscous=viscous, charged=charged, freezeout=freezeout, spacing=args.spacing,
                   extent=args.extent, threads=args.threads, steps=args.steps)
        with ctx.Pool(1) as pool:
            row = pool.apply(_job, (job,))
        rows.append(row)
        print(f"{name:22s} N {row['particles']:7d}  peak RSS growth {row['peak_rss_growth_bytes_per_particle']:7.1f} B/particle"
              f"  engine arrays {row['engine_bytes_per_particle']:7.1f} B/particle", flush=True)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps({"machine": platform.platform(), "date": time.strftime("%Y-%m-%d"),
                                       "threads": args.threads, "rows": rows}, indent=2) + "\n", encoding="utf-8")
    print(f"\nwrote {args.output}\n")
    names = [r["case"] for r in rows]
    print("| bytes per particle | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for g, label in GROUPS.items():
        vals = [r["groups_bytes_per_particle"].get(g, 0.0) for r in rows]
        if any(vals):
            print(f"| {label} | " + " | ".join(f"{v:.1f}" for v in vals) + " |")
    print("| **engine total** | " + " | ".join(f"**{r['engine_bytes_per_particle']:.1f}**" for r in rows) + " |")
    print("| peak RSS growth | " + " | ".join(f"{r['peak_rss_growth_bytes_per_particle']:.1f}" for r in rows) + " |")
    if rows and rows[0]["stored_pairs_per_particle"] is not None:
        print("| stored pairs per particle | " + " | ".join(f"{r['stored_pairs_per_particle']:.1f}" for r in rows) + " |")
    print("\nper array (bytes per particle):")
    keys = sorted({k for r in rows for k in r["arrays_bytes_per_particle"]})
    print("| array | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for k in keys:
        print(f"| {k} | " + " | ".join(f"{r['arrays_bytes_per_particle'].get(k, 0.0):.1f}" for r in rows) + " |")


if __name__ == "__main__":
    main()
