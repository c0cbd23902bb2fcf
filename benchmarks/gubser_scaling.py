"""Ideal (and viscous) Gubser flow at three resolutions with 1 and 2 threads.

Records particles, steps, wall and CPU seconds, microseconds per particle-step (wall, and per
core = wall x threads) and the relative L2 error of T on y = 0 and y = x (|r| <= 3 fm) at
tau = 2 fm against the analytic solution (ideal) or the semi-analytic ODE solution (viscous).
Writes benchmarks/results/gubser_<kind>.json and prints a markdown table for docs/performance.md.

Run by hand (not in CI):  .venv/bin/python benchmarks/gubser_scaling.py [--viscous] [--quick]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # for tests.analytic (the references)

from relsph.config import config_from_dict  # noqa: E402
from relsph.run import run_simulation  # noqa: E402


def reference_temperature(viscous: bool, tau: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    if viscous:
        from tests.analytic.viscous_gubser import Solution, milne_fields

        return milne_fields(Solution(eta_over_s=0.2, C=5.0), tau, x, y)["temperature"]
    from tests.analytic.gubser import temperature

    return temperature(tau, np.hypot(x, y), 1.0, 1.2)


def config(spacing: float, h_ratio: float, threads: int, viscous: bool) -> dict:
    cfg = {
        "dimension": 2,
        "coordinates": "milne",
        "threads": threads,
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": spacing, "extent": 5.0},
        "sph": {"h": h_ratio * spacing},
        "time": {"tau_end": 2.0, "integrator": "rk2"},
        "output": {"times": [2.0], "progress": "off"},
    }
    if viscous:
        cfg["hydro"] = {"shear": {"model": "constant", "eta_over_s": 0.2, "tau_pi_coefficient": 5.0,
                                  "second_order": "israel-stewart"},
                      # the outermost, dilute particles reach sqrt(pi:pi)/P ~ 20 (far outside
                      # hydrodynamics) and their entropy would turn negative at fine spacing;
                      # the regulator acts there only (r > 4 fm), not in the compared region
                      "regulator": {"max_inverse_reynolds": 5.0}}
    return cfg


def measure(spacing: float, h_ratio: float, threads: int, viscous: bool, tmp: Path) -> dict:
    cfg = config_from_dict(config(spacing, h_ratio, threads, viscous))
    result = run_simulation(cfg, output=str(tmp / "bench.h5"), progress=False)
    snap = result.snapshot
    x, y = snap["position"][:, 0], snap["position"][:, 1]
    # particles that started on y = 0 or y = x stay there by symmetry; select them by position
    on_line = (np.abs(y) < 1e-9) | (np.abs(x - y) < 1e-9)
    sel = on_line & (np.hypot(x, y) <= 3.0)
    ref = reference_temperature(viscous, 2.0, x[sel], y[sel])
    err = float(np.sqrt(np.sum((snap["temperature"][sel] - ref) ** 2) / np.sum(ref**2)))
    return {
        "spacing": spacing, "h": h_ratio * spacing, "threads": result.threads,
        "particles": result.particles, "steps": result.steps,
        "wall_seconds": result.wall_seconds, "cpu_seconds": result.cpu_seconds,
        "us_per_particle_step": result.wall_seconds * 1e6 / (result.particles * result.steps),
        "us_per_particle_step_core": result.wall_seconds * 1e6 * result.threads / (result.particles * result.steps),
        "temperature_error": err,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--viscous", action="store_true", help="viscous Gubser (eta/s = 0.2, IS)")
    parser.add_argument("--quick", action="store_true", help="two coarse resolutions only")
    args = parser.parse_args()
    spacings = [0.1, 0.05] if args.quick else [0.1, 0.05, 0.025]
    rows = []
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for spacing in spacings:
            for threads in (1, 2):
                start = time.perf_counter()
                row = measure(spacing, 2.0, threads, args.viscous, Path(tmp))
                rows.append(row)
                print(f"spacing {spacing:5.3f}  threads {threads}  N {row['particles']:7d}  steps {row['steps']:4d}  "
                      f"wall {row['wall_seconds']:7.2f} s  {row['us_per_particle_step']:6.3f} us/pstep  "
                      f"({row['us_per_particle_step_core']:6.3f} per core)  T err {row['temperature_error']:.2e}"
                      f"  [{time.perf_counter() - start:.1f} s]", flush=True)
    kind = "viscous" if args.viscous else "ideal"
    out = ROOT / "benchmarks" / "results" / f"gubser_{kind}.json"
    out.write_text(json.dumps({"machine": platform.platform(), "processor": platform.processor(),
                               "date": time.strftime("%Y-%m-%d"), "rows": rows}, indent=2), encoding="utf-8")
    print(f"\nwrote {out}\n")
    print("| spacing (fm) | h (fm) | threads | particles | steps | wall (s) | µs/particle-step | µs/particle-step/core | T error (τ = 2) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['spacing']} | {r['h']:.3f} | {r['threads']} | {r['particles']} | {r['steps']} | {r['wall_seconds']:.2f} | "
              f"{r['us_per_particle_step']:.3f} | {r['us_per_particle_step_core']:.3f} | {r['temperature_error']:.2e} |")


if __name__ == "__main__":
    main()
