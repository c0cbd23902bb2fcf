"""The seed's di-jet study as pictures (docs/gallery.md, "Event-averaged di-jet maps"): N events of
0-5 % Pb+Pb from the built-in generator, run with the di-jet of input/ensemble/dijet_ebe.yaml on and
off on the same initial states, averaged on a common grid (relsph.ensemble.ensemble_average) and
drawn as on / off / on - off for T, the shear inverse Reynolds number sqrt(pi:pi)/P and the shear
Knudsen number tau_pi sqrt(sigma:sigma).

    python docs/images/make_ensemble_gallery.py --events 20 --work WORKDIR   # hours on 2 cores

The event folders stay in WORKDIR (rerunning resumes them); the pictures and a table of the
measured cost go to docs/images/ and are printed.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
IMAGES = ROOT / "docs" / "images"
CONFIG = ROOT / "input" / "ensemble" / "dijet_ebe.yaml"
FIELDS = {"temperature": ("T [GeV]", "T"), "inverse_reynolds_shear": ("√(π:π)/P", "Re⁻¹"),
          "knudsen_shear": ("τ_π √(σ:σ)", "Kn")}
TAUS = (1.0, 2.0, 3.0)
EXTENT = 8.0


def ensemble(*args: str) -> float:
    start = time.monotonic()
    subprocess.run([sys.executable, "-m", "relsph", "ensemble", str(CONFIG), *args], check=True, cwd=ROOT)
    return time.monotonic() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--events", type=int, default=20)
    parser.add_argument("--work", type=Path, required=True)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    on, off = args.work / "ebe_on", args.work / "ebe_off"
    common = ["--workers", str(args.workers), "--no-progress"]
    wall_on = ensemble("--events", f"generate:{args.events}", "--centrality", "0-5", "--seed", "1",
                       "--generator", "grid_max=9", "--out", str(on), *common)
    wall_off = ensemble("--set", "sources=[]", "--events", str(on / "initial_states.h5"), "--out", str(off), *common)

    from relsph.ensemble import ensemble_average
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stats = {}
    for name, folder in (("on", on), ("off", off)):
        with open(folder / "index.csv") as f:
            rows = [r for r in csv.DictReader(f)]
        ok = [r for r in rows if r["status"] == "ok"]
        stats[name] = {"events": len(rows), "ok": len(ok),
                       "cpu_seconds_mean": float(np.mean([float(r["cpu_seconds"]) for r in ok])),
                       "particles_mean": float(np.mean([float(r["particles"]) for r in ok])),
                       "steps_mean": float(np.mean([float(r["steps"]) for r in ok]))}
    stats["on"]["wall_seconds"], stats["off"]["wall_seconds"] = wall_on, wall_off
    for field, (label, short) in FIELDS.items():
        fig, axes = plt.subplots(len(TAUS), 3, figsize=(11, 3.4 * len(TAUS)), constrained_layout=True)
        for row, tau in zip(axes, TAUS):
            a = ensemble_average(on, field, tau, resolution=120, extent=EXTENT)
            b = ensemble_average(off, field, tau, resolution=120, extent=EXTENT)
            lo = float(np.nanmin([np.nanmin(a["mean"]), np.nanmin(b["mean"])]))
            hi = float(np.nanmax([np.nanmax(a["mean"]), np.nanmax(b["mean"])]))
            if field != "temperature":
                lo, hi = 0.0, float(np.nanpercentile(np.concatenate([a["mean"].ravel(), b["mean"].ravel()]), 99))
            ext = [a["x"][0], a["x"][-1], a["y"][0], a["y"][-1]]
            diff = a["mean"] - b["mean"]
            span = float(np.nanmax(np.abs(diff))) or 1.0
            for ax, data, title, cmap, vmin, vmax in (
                (row[0], a["mean"], f"{short} on, τ = {tau:g} fm/c", "inferno", lo, hi),
                (row[1], b["mean"], f"{short} off, τ = {tau:g} fm/c", "inferno", lo, hi),
                (row[2], diff, f"on − off, τ = {tau:g} fm/c", "RdBu_r", -span, span),
            ):
                im = ax.imshow(data.T, origin="lower", extent=ext, cmap=cmap, vmin=vmin, vmax=vmax)
                ax.set_title(title, fontsize=10)
                ax.set_xlabel("x [fm]")
                ax.set_ylabel("y [fm]")
                fig.colorbar(im, ax=ax, shrink=0.85, label=label if ax is not row[2] else f"Δ {label}")
            stats.setdefault("maps", {}).setdefault(field, {})[str(tau)] = {
                "max_on": float(np.nanmax(a["mean"])), "max_off": float(np.nanmax(b["mean"])),
                "max_abs_difference": span, "events": int(len(a["events"]))}
        fig.suptitle(f"di-jet on vs off, mean of {stats['on']['ok']} events (0–5 % Pb+Pb, η/s = 0.2, lattice EoS)")
        fig.savefig(IMAGES / f"dijet_ebe_{field}.png", dpi=80)
        plt.close(fig)
    (IMAGES / "dijet_ebe_stats.json").write_text(json.dumps(stats, indent=2) + "\n")
    print(json.dumps(stats, indent=2))


if __name__ == "__main__":
    main()
