"""Shock tube accuracy vs resolution (sph.shock_capturing, docs/physics.md §5.9 and §10.5).

(1+1)D Cartesian, P = e/3, e_L = 10 GeV/fm^3 on x < 0.5 and e_L/ratio beyond, at rest, particles on
-0.5 < x < 1.5 (cell centres of a uniform grid, read from an .npz file), t = 0.4; the exact solution
is tests/analytic/riemann.py. Per ratio, spacing, h/spacing and shock capturing on/off: L1(e)/e_L on
0 <= x <= 1 (sum over particles of |e - e_exact| times the particle's share of the line), split into
the rarefaction (x < tail + 0.03), the shock (|x - x_shock| < 0.05) and the rest; the shock position
(where e crosses (e* + e_R)/2) relative to the exact one, as a fraction of the distance moved; the
fastest particle over v*; steps and wall seconds (one thread).

Run by hand:
    .venv/bin/python benchmarks/shock_tube.py [--ratios 10,1000] [--spacings 0.0025,0.00125,0.000625]
                                              [--h-factors 2,4]
writes benchmarks/results/shock_tube.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from analytic import riemann  # noqa: E402

E_LEFT, T_END, X0, LO, HI = 10.0, 0.4, 0.5, -0.5, 1.5


def one(folder: Path, ratio: float, dx: float, h_factor: float, enabled: bool) -> dict:
    from relsph.config import config_from_dict
    from relsph.run import RunError, run_simulation

    n = int(round((HI - LO) / dx))
    x = LO + dx * (np.arange(n) + 0.5)
    grid = folder / f"tube_{ratio:g}_{dx:g}.npz"
    np.savez(grid, x=x, energy_density=np.where(x < X0, E_LEFT, E_LEFT / ratio), ux=np.zeros_like(x))
    cfg = {
        "dimension": 1, "coordinates": "cartesian", "threads": 1,
        "initial_conditions": {"type": "file", "path": str(grid), "tau0": 0.0, "energy_cutoff": 0.0},
        "sph": {"h": h_factor * dx, "shock_capturing": {"enabled": enabled}},
        "time": {"tau_end": T_END}, "output": {"times": [T_END], "progress": "off"},
    }  # fmt: skip
    out = folder / "run.h5"
    t0 = time.perf_counter()
    try:
        result = run_simulation(config_from_dict(cfg), output=out, progress=False, force=True)
    except RunError as exc:
        return {"failed": str(exc).split(";")[0]}
    wall = time.perf_counter() - t0
    import h5py

    with h5py.File(out, "r") as f:
        group = sorted(f["snapshots"].items())[-1][1]
        pos, e, u = group["position"][:, 0], group["energy_density"][()], group["u"][:, 0]
    order = np.argsort(pos)
    xp, ep, up = pos[order], e[order], u[order]
    vp = up / np.sqrt(1 + up * up)
    e_right = E_LEFT / ratio
    es, vs, tail, speed = riemann.plateau(E_LEFT, e_right)
    x_shock = X0 + speed * T_END
    ee, _ = riemann.profile(xp, T_END, E_LEFT, e_right, x0=X0)
    box = (xp >= 0) & (xp <= 1)
    d = np.abs(ep - ee) * np.gradient(xp) / E_LEFT
    rare = box & (xp < X0 + tail * T_END + 0.03)
    shock = box & (np.abs(xp - x_shock) < 0.05)
    half = 0.5 * (es + e_right)
    i = np.where((ep[:-1] >= half) & (ep[1:] < half))[0][-1]
    crossing = xp[i] + (half - ep[i]) * (xp[i + 1] - xp[i]) / (ep[i + 1] - ep[i])
    return {"L1": float(d[box].sum()), "L1_rarefaction": float(d[rare].sum()), "L1_shock": float(d[shock].sum()),
            "L1_rest": float(d[box & ~rare & ~shock].sum()), "position": float((crossing - X0) / (x_shock - X0) - 1),
            "fastest_over_v_star": float(vp[box].max() / vs), "steps": int(result.steps), "wall_s": wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ratios", default="10,1000")
    parser.add_argument("--spacings", default="0.0025,0.00125,0.000625")
    parser.add_argument("--h-factors", default="2,4")
    parser.add_argument("--output", type=Path, default=ROOT / "benchmarks" / "results" / "shock_tube.json")
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for ratio in (float(v) for v in args.ratios.split(",")):
            for hf in (float(v) for v in args.h_factors.split(",")):
                for enabled in (True, False):
                    for dx in (float(v) for v in args.spacings.split(",")):
                        row = {"ratio": ratio, "spacing": dx, "h_over_spacing": hf, "shock_capturing": enabled,
                               **one(Path(tmp), ratio, dx, hf, enabled)}
                        rows.append(row)
                        print(json.dumps(row), flush=True)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps({"machine": platform.platform(), "date": time.strftime("%Y-%m-%d"), "threads": 1,
                                       "args": {k: str(v) for k, v in vars(args).items()}, "rows": rows}, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
