"""Cost per particle-step of (2+1)D Gubser runs on one thread, optionally A/B against another build.

Cases: ideal and viscous (eta/s = 0.2, Israel-Stewart, pi = 0 at tau0) conformal (2+1)D Milne
Gubser flow (the profile of benchmarks/scaling.py), h = 2 x spacing, rk2, adaptive step; a warm-up
step, then --steps timed steps. Every run is a fresh process with OMP_NUM_THREADS=1; with
--baseline FOLDER (holding the relsph package of another build: its python/relsph with its
_core*.so copied in, e.g. of an older commit) the two builds are run
alternately, --repeat times each, so that the load of the shared machine hits both alike, and
the medians are compared; --sort adds this build with sph.sort_particles on (a shuffled-free
lattice input, sorted along a Morton curve by the engine); --skins runs this build once per
sph.skin value instead, --correction adds it with sph.gradient_correction on, --deconvolution
with sph.gradient_correction and sph.gradient_deconvolution on, --shock-on adds it with
sph.shock_capturing.enabled true (named shock_on; off by default).

Run by hand:
    .venv/bin/python benchmarks/step_cost.py [--particles 100000] [--steps 10] [--repeat 5]
                                             [--baseline FOLDER] [--sort]
                                             [--skins 0.1,0.2,0.3,0.5] [--correction]
                                             [--deconvolution] [--shock-on]
writes benchmarks/results/step_cost.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from scenes import gubser_lattice, set_setting  # noqa: E402


def _load_core(package_dir: str | None):
    """relsph._core of this checkout, or (package_dir) of another build: a folder holding a
    relsph package with its _core module, put first on the path (an editable install's import
    hook is removed, so that it cannot redirect relsph to this checkout)."""
    if package_dir:
        sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in type(f).__module__]
        sys.path.insert(0, package_dir)
    from relsph import _core

    return _core


def _run_one(case: str, particles: int, steps: int, core_path: str | None, sort: bool, shuffle: bool = False,
             skin: float | None = None, correction: bool | str = False, shock_on: bool = False) -> dict:
    import numpy as np

    core = _load_core(core_path)
    spacing = 0.05
    s = core.Settings()
    s.threads = 1
    s.dimension, s.coordinates, s.tau0 = 2, "milne", 1.0
    set_setting(s, "sph.h", 2 * spacing)
    if case == "viscous":
        set_setting(s, "hydro.shear.model", "constant")
        set_setting(s, "hydro.shear.eta_over_s", 0.2)
        for name in ("tau_pipi", "lambda_piPi", "phi7"):
            set_setting(s, f"hydro.shear.coefficients.{name}", 0.0)
        set_setting(s, "hydro.shear.coefficients.vorticity", False)
        set_setting(s, "hydro.regulator.max_inverse_reynolds", 5.0)
    if skin is not None:
        set_setting(s, "sph.skin", skin)
    if correction:  # True, or "deconvolved" for the linear correction plus the deconvolution step
        set_setting(s, "sph.gradient_correction", True)
        set_setting(s, "sph.gradient_deconvolution", correction == "deconvolved")
    if sort:
        set_setting(s, "sph.sort_particles", True)
    if shock_on:
        set_setting(s, "sph.shock_capturing.enabled", True)
    pos, u, vol, T = gubser_lattice(particles, spacing)
    if shuffle:  # the lattice handed over in a random order (as from a sampled initial state)
        order = np.random.default_rng(1).permutation(len(T))
        pos, u, T = (np.ascontiguousarray(v[order]) for v in (pos, u, T))
    sim = core.Simulation(s)
    sim.initialise(pos, u, vol, "temperature", T)
    sim.advance(sim.tau + 1e-3, 1)
    steps0, phases0 = sim.steps, dict(sim.timings())
    t0 = time.perf_counter()
    sim.advance(1e9, steps)
    wall = time.perf_counter() - t0
    n, taken = sim.n_particles, sim.steps - steps0
    phases = {k: v - phases0[k] for k, v in sim.timings()}
    return {"us_per_particle_step": wall * 1e6 / (n * taken), "particles": n, "steps": taken,
            "neighbour_rebuilds": sim.neighbour_rebuilds, "skin": (s.sph if hasattr(s, "sph") else s).skin, "phases_seconds": phases}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=100000)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cases", default="ideal,viscous")
    parser.add_argument("--baseline", default=None,
                        help="folder with another build's relsph package (its python/relsph plus _core*.so)")
    parser.add_argument("--sort", action="store_true", help="also this build with sph.sort_particles on")
    parser.add_argument("--shuffle", action="store_true", help="hand the particles over in a random order")
    parser.add_argument("--correction", action="store_true",
                        help="also this build with sph.gradient_correction on (named corrected; viscous case)")
    parser.add_argument("--deconvolution", action="store_true",
                        help="also this build with sph.gradient_correction and gradient_deconvolution on "
                        "(named deconvolved; viscous case)")
    parser.add_argument("--shock-on", action="store_true",
                        help="also this build with sph.shock_capturing.enabled true (named shock_on)")
    parser.add_argument("--skins", default=None,
                        help="comma-separated sph.skin values: this build once per skin (named skin=VALUE)")
    parser.add_argument("--output", type=Path, default=ROOT / "benchmarks" / "results" / "step_cost.json")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        job = json.loads(args.child)
        print(json.dumps(_run_one(job["case"], job["particles"], job["steps"], job["core"], job["sort"], job["shuffle"],
                                  job.get("skin"), job.get("correction", False), job.get("shock_on", False))))
        return
    builds = {"this": (None, False, None, False)}
    shock_on = {"shock_on"}
    if args.skins:
        builds = {f"skin={v}": (None, False, float(v), False) for v in args.skins.split(",")}
    if args.sort:
        builds["sorted"] = (None, True, None, False)
    if args.correction:
        builds["corrected"] = (None, False, None, True)
    if args.deconvolution:
        builds["deconvolved"] = (None, False, None, "deconvolved")
    if args.shock_on:
        builds["shock_on"] = (None, False, None, False)
    if args.baseline:
        builds["baseline"] = (args.baseline, False, None, False)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    runs: dict = {}
    for _ in range(args.repeat):
        for case in args.cases.split(","):
            for name, (core, sort, skin, correction) in builds.items():
                job = dict(case=case, particles=args.particles, steps=args.steps, core=core, sort=sort,
                           shuffle=args.shuffle, skin=skin, correction=correction, shock_on=name in shock_on)
                out = subprocess.run([sys.executable, __file__, "--child", json.dumps(job)], env=env,
                                     capture_output=True, text=True, check=True, encoding="utf-8")
                row = json.loads(out.stdout.strip().splitlines()[-1])
                runs.setdefault(case, {}).setdefault(name, []).append(row)
                print(f"{case:8s} {name:8s} {row['us_per_particle_step']:.3f} us/particle-step"
                      f" ({row['neighbour_rebuilds']} list builds in all)", flush=True)
    summary = {}
    for case, by_build in runs.items():
        summary[case] = {}
        for name, rows in by_build.items():
            vals = [r["us_per_particle_step"] for r in rows]
            phases = {k: statistics.median(r["phases_seconds"][k] for r in rows) for k in rows[0]["phases_seconds"]}
            total = sum(phases.values())
            summary[case][name] = {"median_us_per_particle_step": statistics.median(vals), "min": min(vals),
                                   "neighbour_rebuilds": rows[0]["neighbour_rebuilds"], "skin": rows[0].get("skin"),
                                   "all": vals, "particles": rows[0]["particles"], "steps": rows[0]["steps"],
                                   "phase_fractions": {k: v / total for k, v in phases.items()}}
        line = f"{case:8s} " + "  ".join(f"{name} median {d['median_us_per_particle_step']:.3f} (min {d['min']:.3f})"
                                         for name, d in summary[case].items())
        if "sorted" in summary[case]:
            line += f"  sorted/this {summary[case]['sorted']['median_us_per_particle_step'] / summary[case]['this']['median_us_per_particle_step']:.3f}"
        if "corrected" in summary[case]:
            line += f"  corrected/this {summary[case]['corrected']['median_us_per_particle_step'] / summary[case]['this']['median_us_per_particle_step']:.3f}"
        if "shock_on" in summary[case]:
            line += f"  shock_on/this {summary[case]['shock_on']['median_us_per_particle_step'] / summary[case]['this']['median_us_per_particle_step']:.3f}"
        if "baseline" in summary[case]:
            line += f"  this/baseline {summary[case]['this']['median_us_per_particle_step'] / summary[case]['baseline']['median_us_per_particle_step']:.3f}"
        print(line)
        for name, d in summary[case].items():
            print(f"    {name} phases: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in d["phase_fractions"].items()))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps({"machine": platform.platform(), "date": time.strftime("%Y-%m-%d"),
                                       "threads": 1, "args": {k: v for k, v in vars(args).items() if k != "child"},
                                       "summary": summary}, indent=2, default=str) + "\n", encoding="utf-8")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
