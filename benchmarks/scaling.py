"""Cost per particle-step against particle number, threads and physics, and memory per particle.

(2+1)D Gubser flow (ideal and viscous) at spacings giving ~1e4, 1e5 and 1e6 particles, and a
(3+1)D Cartesian blob, each for a few steps, with 1 and 2 threads; every run in a fresh process
so that its peak resident memory (ru_maxrss) is its own. Records microseconds per particle-step
(wall; and per core = wall x threads), parallel efficiency and bytes per particle (peak RSS minus
the RSS of the same process before the run, over N), plus the engine's per-phase timings.
Writes benchmarks/results/scaling.json and prints a markdown table for docs/performance.md.

Run by hand:  .venv/bin/python benchmarks/scaling.py [--max-particles 1000000] [--steps 4]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from scenes import gubser_lattice  # noqa: E402


def _rss_mb() -> float:
    with open("/proc/self/status", encoding="utf-8") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return float(line.split()[1]) / 1024.0
    return float("nan")


def _job(job: dict) -> dict:
    import numpy as np

    from relsph import _core

    s = _core.Settings()
    s.threads = job["threads"]
    if job.get("skin") is not None:
        s.sph.skin = job["skin"]
    if job["case"].startswith("gubser"):
        spacing = job["spacing"]
        s.dimension, s.coordinates, s.sph.h, s.tau0 = 2, "milne", 2 * spacing, 1.0
        if job["case"] == "gubser_viscous":
            s.hydro.shear.model, s.hydro.shear.eta_over_s = "constant", 0.2
            s.hydro.shear.coefficients.tau_pipi = s.hydro.shear.coefficients.lambda_piPi = s.hydro.shear.coefficients.phi7 = 0.0
            s.hydro.shear.coefficients.vorticity = False
        pos, u, vol, values = gubser_lattice(job["particles"], spacing)
        field = "temperature"
    else:  # 3D Cartesian blob
        spacing = job["spacing"]
        s.dimension, s.coordinates, s.sph.h, s.tau0 = 3, "cartesian", 2 * spacing, 0.0
        n_side = int(round(job["particles"] ** (1 / 3)))
        g = (np.arange(n_side) - (n_side - 1) / 2) * spacing
        P = np.stack([m.ravel() for m in np.meshgrid(g, g, g, indexing="ij")], axis=1)
        L = g[-1]
        e = 0.05 + np.exp(-np.sum(P**2, axis=1) / (2 * (L / 2) ** 2))
        pos, u, vol, field, values = P, np.zeros_like(P), np.full(len(P), spacing**3), "energy_density", e
    sim = _core.Simulation(s)
    rss0 = _rss_mb()
    sim.initialise(pos, u, vol, field, values)
    sim.advance(sim.tau + 1e-3, 1)  # warm-up: builds every buffer
    steps0 = sim.steps
    t0 = time.perf_counter()
    sim.advance(1e9, job["steps"])
    wall = time.perf_counter() - t0
    n, steps = sim.n_particles, sim.steps - steps0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return {**job, "particles": n, "steps": steps, "wall_seconds": wall,
            "us_per_particle_step": wall * 1e6 / (n * steps),
            "us_per_particle_step_core": wall * 1e6 * sim.threads / (n * steps),
            "threads": sim.threads, "bytes_per_particle": (peak - rss0) * 1024 * 1024 / n,
            "timings": dict(sim.timings()), "neighbour_rebuilds": sim.neighbour_rebuilds}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-particles", type=float, default=1e6)
    parser.add_argument("--steps", type=int, default=4)
    args = parser.parse_args()
    sizes = [n for n in (1e4, 1e5, 1e6) if n <= args.max_particles]
    jobs = []
    for case in ("gubser_ideal", "gubser_viscous"):
        for n in sizes:
            for threads in (1, 2):
                jobs.append(dict(case=case, particles=int(n), spacing=0.05, threads=threads, steps=args.steps))
    for n in sizes:
        for threads in (1, 2):
            jobs.append(dict(case="blob3d_ideal", particles=int(n), spacing=0.1, threads=threads, steps=args.steps))
    ctx = mp.get_context("spawn")
    rows = []
    for job in jobs:
        with ctx.Pool(1) as pool:
            row = pool.apply(_job, (job,))
        rows.append(row)
        print(f"{row['case']:15s} N {row['particles']:8d} threads {row['threads']}  "
              f"{row['us_per_particle_step']:7.3f} us/pstep ({row['us_per_particle_step_core']:7.3f} per core)  "
              f"{row['bytes_per_particle']:7.0f} B/particle", flush=True)
    out = ROOT / "benchmarks" / "results" / "scaling.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "date": time.strftime("%Y-%m-%d"), "rows": rows},
                              indent=2), encoding="utf-8")
    print(f"\nwrote {out}\n")
    print("| case | particles | threads | µs/particle-step | µs/particle-step/core | parallel efficiency | bytes/particle |")
    print("|---|---|---|---|---|---|---|")
    one = {(r["case"], r["particles"]): r for r in rows if r["threads"] == 1}
    for r in rows:
        base = one.get((r["case"], r["particles"]))
        eff = base["wall_seconds"] / (r["wall_seconds"] * r["threads"]) if base else float("nan")
        print(f"| {r['case']} | {r['particles']} | {r['threads']} | {r['us_per_particle_step']:.3f} | "
              f"{r['us_per_particle_step_core']:.3f} | {eff:.2f} | {r['bytes_per_particle']:.0f} |")


if __name__ == "__main__":
    main()
