"""Work-precision study: run time against error for ideal and viscous Gubser flow.

Sweeps spacing (h = 2 and 3 x spacing), integrator (rk2, rk3, rk4) and time step (adaptive,
fixed), records CPU and wall seconds, peak memory (each run in its own process) and the
relative L2 error of T (and pi^xx for viscous) at tau = 2 fm on y = 0 and y = x, |r| <= 3 fm,
against the analytic (ideal) or semi-analytic (viscous, tests/analytic/viscous_gubser.py)
solution. Writes benchmarks/results/work_precision_<kind>.json, the plot
benchmarks/results/work_precision_<kind>.png (error vs CPU seconds, log-log, one curve per
configuration), prints the observed convergence order in spacing and the fastest configuration
reaching the target error (0.5 % ideal, 1 % viscous, in T).

Run by hand:  .venv/bin/python benchmarks/work_precision.py [--viscous] [--quick]
              .venv/bin/python benchmarks/work_precision.py --gradients
(--gradients: viscous, rk2, adaptive step, spacing 0.05 / 0.035 / 0.025 fm, h = 2 and 3 x spacing,
with the plain SPH gradient and with sph.gradient_correction + gradient_deconvolution; writes
benchmarks/results/work_precision_viscous_gradients.json and prints a table.)
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _run(job: dict) -> dict:
    sys.path.insert(0, str(ROOT))
    from relsph.config import config_from_dict
    from relsph.run import run_simulation

    spacing, ratio, integrator, dt, viscous = job["spacing"], job["ratio"], job["integrator"], job["dt"], job["viscous"]
    cfg = {
        "dimension": 2, "coordinates": "milne", "threads": job["threads"],
        "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": spacing, "extent": 5.0},
        "sph": {"h": ratio * spacing,
                "gradient_correction": job.get("gradients", "plain") in ("corrected", "deconvolved"),
                "gradient_deconvolution": job.get("gradients", "plain") == "deconvolved"},
        "time": {"tau_end": 2.0, "integrator": integrator, "dt": dt},
        "output": {"times": [2.0], "progress": "off"},
    }
    if viscous:
        cfg["hydro"] = {"shear": {"model": "constant", "eta_over_s": 0.2, "tau_pi_coefficient": 5.0,
                                  "second_order": "israel-stewart"},
                      # the outermost, dilute particles reach sqrt(pi:pi)/P ~ 20 (far outside
                      # hydrodynamics) and their entropy would turn negative at fine spacing;
                      # the regulator acts there only (r > 4 fm), not in the compared region
                      "regulator": {"max_inverse_reynolds": 5.0}}
    with tempfile.TemporaryDirectory() as tmp:
        cpu0 = time.process_time()
        result = run_simulation(config_from_dict(cfg), output=str(Path(tmp) / "wp.h5"), progress=False)
        cpu = time.process_time() - cpu0
    snap = result.snapshot
    x, y = snap["position"][:, 0], snap["position"][:, 1]
    sel = ((np.abs(y) < 1e-9) | (np.abs(x - y) < 1e-9)) & (np.hypot(x, y) <= 3.0)
    if viscous:
        from tests.analytic.viscous_gubser import Solution, milne_fields

        ref = milne_fields(Solution(eta_over_s=0.2, C=5.0), 2.0, x[sel], y[sel])
        T_ref, pi_ref = ref["temperature"], ref["pi_xx"]
    else:
        from tests.analytic.gubser import temperature

        T_ref, pi_ref = temperature(2.0, np.hypot(x[sel], y[sel]), 1.0, 1.2), None

    def l2(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.sqrt(np.sum((a - b) ** 2) / np.sum(b**2)))

    return {
        **job, "particles": result.particles, "steps": result.steps, "wall_seconds": result.wall_seconds,
        "cpu_seconds": cpu, "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "error_T": l2(snap["temperature"][sel], T_ref),
        "error_pixx": l2(snap["shear_stress"][sel, 4], pi_ref) if pi_ref is not None else None,
    }


def gradient_sweep(threads: int) -> None:
    jobs = [dict(spacing=s, ratio=r, integrator="rk2", dt=None, viscous=True, threads=threads, gradients=g)
            for g in ("plain", "deconvolved") for r in (2.0, 3.0) for s in (0.05, 0.035, 0.025)]
    ctx = mp.get_context("spawn")
    rows = []
    print("| gradients | h / spacing | spacing (fm) | particles | CPU s | T error | pi^xx error |")
    print("|---|---|---|---|---|---|---|")
    for job in jobs:
        with ctx.Pool(1) as pool:
            row = pool.apply(_run, (job,))
        rows.append(row)
        print(f"| {row['gradients']} | {row['ratio']:.0f} | {row['spacing']} | {row['particles']} | "
              f"{row['cpu_seconds']:.1f} | {row['error_T']:.2e} | {row['error_pixx']:.2e} |", flush=True)
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "work_precision_viscous_gradients.json").write_text(json.dumps(rows, indent=2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--viscous", action="store_true")
    parser.add_argument("--quick", action="store_true", help="a reduced sweep (minutes)")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--gradients", action="store_true",
                        help="viscous: plain against corrected + deconvolved gradients at fine spacings")
    args = parser.parse_args()
    if args.gradients:
        gradient_sweep(args.threads)
        return
    spacings = [0.1, 0.07, 0.05] if args.quick else [0.1, 0.07, 0.05, 0.035]
    ratios = [2.0, 3.0]
    integrators = ["rk2", "rk4"] if args.quick else ["rk2", "rk3", "rk4"]
    dts = [None, 0.01]
    jobs = [dict(spacing=s, ratio=r, integrator=i, dt=d, viscous=args.viscous, threads=args.threads)
            for r in ratios for i in integrators for d in dts for s in spacings]
    ctx = mp.get_context("spawn")
    rows = []
    for job in jobs:
        with ctx.Pool(1) as pool:  # a fresh process per run: its peak memory is the run's
            row = pool.apply(_run, (job,))
        rows.append(row)
        print(f"h={row['ratio']:.0f}dx {row['integrator']} dt={row['dt'] or 'adaptive'} spacing {row['spacing']:.3f}: "
              f"N {row['particles']} steps {row['steps']} cpu {row['cpu_seconds']:.2f} s mem {row['peak_memory_mb']:.0f} MB "
              f"err T {row['error_T']:.2e}" + (f" pi^xx {row['error_pixx']:.2e}" if row["error_pixx"] else ""), flush=True)
    kind = "viscous" if args.viscous else "ideal"
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / f"work_precision_{kind}.json").write_text(json.dumps(rows, indent=2))

    print("\nobserved order in spacing (error ~ spacing^p, fit over the sweep):")
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["ratio"], r["integrator"], r["dt"]), []).append(r)
    for key, grp in groups.items():
        s = np.log([g["spacing"] for g in grp])
        e = np.log([g["error_T"] for g in grp])
        p = np.polyfit(s, e, 1)[0]
        print(f"  h={key[0]:.0f}dx {key[1]} dt={key[2] or 'adaptive'}: p = {p:.2f}")
    target = 0.01 if args.viscous else 0.005
    ok = [r for r in rows if r["error_T"] < target]
    if ok:
        best = min(ok, key=lambda r: r["cpu_seconds"])
        print(f"\nfastest reaching T error < {target:.1%}: spacing {best['spacing']}, h = {best['ratio']:.0f} x spacing, "
              f"{best['integrator']}, dt {best['dt'] or 'adaptive'}: {best['cpu_seconds']:.2f} CPU s, error {best['error_T']:.2e}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for key, grp in groups.items():
        ax.loglog([g["cpu_seconds"] for g in grp], [g["error_T"] for g in grp], "o-",
                  label=f"h={key[0]:.0f}dx {key[1]} dt={key[2] or 'adapt.'}")
    ax.set_xlabel("CPU seconds")
    ax.set_ylabel("relative L2 error of T at tau = 2 fm")
    ax.set_title(f"{kind} Gubser flow: work-precision")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / f"work_precision_{kind}.png", dpi=100)
    print(f"wrote {out / f'work_precision_{kind}.json'} and .png")


if __name__ == "__main__":
    main()
