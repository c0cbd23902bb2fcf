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
              .venv/bin/python benchmarks/work_precision.py --peers
(--peers: viscous Gubser with the default options (rk2, adaptive step, h = 2 x spacing) and with
h = 3 x spacing, spacing 0.1 -> 0.025 fm, the errors of T, u^x and pi^xx on y = 0, |x| <= 3 fm (the
peers' metric) against CPU seconds, with the grid codes' and CCAKE's points of PEERS; writes
benchmarks/results/work_precision_peers.json and .png and prints the convergence orders.)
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
                                  "second_order": "israel-stewart"}}
        # no regulator: the outermost, dilute corner particles (Knudsen numbers > 30, far outside
        # hydrodynamics; their entropy turned negative at fine spacing) are ideal fluid by the
        # default hydro.max_knudsen (docs/physics.md §4.7), at r > 6 fm, outside the compared region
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

    extra = {}
    if viscous and job.get("peer_metric"):
        # the peers' metric: the line y = 0, |x| <= 3 fm
        line = (np.abs(y) < 1e-9) & (np.abs(x) <= 3.0)
        ref = milne_fields(Solution(eta_over_s=0.2, C=5.0), 2.0, x[line], y[line])
        extra = {"error_T_line": l2(snap["temperature"][line], ref["temperature"]),
                 "error_ux_line": l2(snap["u"][line, 0], ref["ux"]),
                 "error_pixx_line": l2(snap["shear_stress"][line, 4], ref["pi_xx"])}
    return {
        **job, **extra, "particles": result.particles, "steps": result.steps, "wall_seconds": result.wall_seconds,
        "cpu_seconds": cpu, "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "error_T": l2(snap["temperature"][sel], T_ref),
        "error_pixx": l2(snap["shear_stress"][sel, 4], pi_ref) if pi_ref is not None else None,
    }


def run_table(jobs: list[dict], header: tuple[str, ...], row_line) -> list[dict]:
    """Each job in a fresh process (its peak memory is the run's), printed as a Markdown row."""
    ctx = mp.get_context("spawn")
    rows = []
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for job in jobs:
        with ctx.Pool(1) as pool:
            row = pool.apply(_run, (job,))
        rows.append(row)
        print("| " + " | ".join(row_line(row)) + " |", flush=True)
    return rows


def gradient_sweep(threads: int) -> None:
    jobs = [dict(spacing=s, ratio=r, integrator="rk2", dt=None, viscous=True, threads=threads, gradients=g)
            for g in ("plain", "deconvolved") for r in (2.0, 3.0) for s in (0.05, 0.035, 0.025)]
    rows = run_table(jobs, ("gradients", "h / spacing", "spacing (fm)", "particles", "CPU s", "T error", "pi^xx error"),
                     lambda r: (r["gradients"], f"{r['ratio']:.0f}", f"{r['spacing']}", f"{r['particles']}",
                                f"{r['cpu_seconds']:.1f}", f"{r['error_T']:.2e}", f"{r['error_pixx']:.2e}"))
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "work_precision_viscous_gradients.json").write_text(json.dumps(rows, indent=2), encoding="utf-8")


#: Other codes on the same test (viscous Gubser, eta/s = 0.2, Israel-Stewart, y = 0, |x| <= 3 fm,
#: relative L2 at tau = 2 fm/c, one thread, CPU seconds on an AMD EPYC with AVX-512, +-30 %),
#: measured for this project with MUSIC (Kurganov-Tadmor), vHLLE and CCAKE:
#: (code, dx or spacing [fm], CPU s, T, u^x, pi^xx).
PEERS = (
    ("MUSIC", 0.1, 19.0, 2.7e-3, 8.9e-3, 1.3e-1),
    ("MUSIC", 0.05, 165.0, 1.2e-3, 3.6e-3, 2.7e-2),
    ("MUSIC", 0.025, 1237.0, 5.1e-4, 1.5e-3, 1.4e-2),
    ("vHLLE", 0.05, 267.0, 1.4e-3, 6.4e-3, 1.5e-1),
    ("vHLLE", 0.025, 2079.0, 7.6e-4, 2.7e-3, 1.0e-1),
    ("CCAKE, h 0.2", 0.1, 251.0, 4.5e-3, 8.0e-3, 7.5e-2),
    ("CCAKE, h 0.1", 0.05, 965.0, 2.9e-3, 2.9e-3, 3.6e-2),
)


def peer_sweep(threads: int) -> None:
    """The defaults (h = 2 x spacing) and h = 3 x spacing against PEERS, errors on the peers' line."""
    spacings = (0.1, 0.07, 0.05, 0.035, 0.025)
    jobs = [dict(spacing=s, ratio=r, integrator="rk2", dt=None, viscous=True, threads=threads, peer_metric=True)
            for r in (2.0, 3.0) for s in spacings]
    rows = run_table(jobs, ("h / spacing", "spacing (fm)", "particles", "steps", "CPU s", "T", "u^x", "pi^xx"),
                     lambda r: (f"{r['ratio']:.0f}", f"{r['spacing']}", f"{r['particles']}", f"{r['steps']}",
                                f"{r['cpu_seconds']:.1f}", f"{r['error_T_line']:.2e}", f"{r['error_ux_line']:.2e}",
                                f"{r['error_pixx_line']:.2e}"))
    keys = (("error_T_line", "T"), ("error_ux_line", "u^x"), ("error_pixx_line", "pi^xx"))
    orders = {}
    for ratio in (2.0, 3.0):
        grp = [r for r in rows if r["ratio"] == ratio]
        for key, name in keys:
            # order between the two finest spacings and over the whole sweep
            a, b = grp[-2], grp[-1]
            finest = float(np.log(a[key] / b[key]) / np.log(a["spacing"] / b["spacing"]))
            fit = float(np.polyfit(np.log([g["spacing"] for g in grp]), np.log([g[key] for g in grp]), 1)[0])
            orders[f"h={ratio:.0f}dx {name}"] = {"finest_pair": finest, "fit": fit}
            print(f"order h={ratio:.0f}dx {name}: {fit:.2f} (fit), {finest:.2f} (0.035 -> 0.025)")
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "work_precision_peers.json").write_text(json.dumps({"runs": rows, "orders": orders, "peers": PEERS}, indent=2), encoding="utf-8")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.4))
    markers = {"MUSIC": "s", "vHLLE": "^", "CCAKE, h 0.2": "D", "CCAKE, h 0.1": "D"}
    for ax, (key, name), column in zip(axes, keys, (3, 4, 5)):
        for ratio, label in ((2.0, "relsph defaults (h = 2 x spacing)"), (3.0, "relsph, h = 3 x spacing")):
            grp = [r for r in rows if r["ratio"] == ratio]
            ax.loglog([g["cpu_seconds"] for g in grp], [g[key] for g in grp], "o-", label=label)
        for code in ("MUSIC", "vHLLE", "CCAKE"):
            pts = [p for p in PEERS if p[0].startswith(code)]
            ax.loglog([p[2] for p in pts], [p[column] for p in pts], markers[pts[0][0]] + "--", label=code)
        ax.set_xlabel("CPU seconds (one thread)")
        ax.set_ylabel(f"relative L2 error of {name}, tau = 2 fm/c")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("viscous Gubser flow (eta/s = 0.2), y = 0, |x| <= 3 fm: relsph against grid codes and CCAKE")
    fig.tight_layout()
    fig.savefig(out / "work_precision_peers.png", dpi=90)
    print(f"wrote {out / 'work_precision_peers.json'} and .png")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--viscous", action="store_true")
    parser.add_argument("--quick", action="store_true", help="a reduced sweep (minutes)")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--gradients", action="store_true",
                        help="viscous: plain against corrected + deconvolved gradients at fine spacings")
    parser.add_argument("--peers", action="store_true",
                        help="viscous, the defaults and h = 3 x spacing against MUSIC, vHLLE and CCAKE")
    args = parser.parse_args()
    if args.peers:
        peer_sweep(args.threads)
        return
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
    (out / f"work_precision_{kind}.json").write_text(json.dumps(rows, indent=2), encoding="utf-8")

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
