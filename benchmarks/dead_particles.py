"""Saving of freezeout.skip_dead on a run that goes to late times.

    python benchmarks/dead_particles.py [--repeat 3] [--threads 1]

Viscous Gubser flow (eta/s = 0.2, spacing 0.05 fm, h 0.1 fm, 40401 particles) with freeze-out
at T = 150 MeV, fixed dt = 0.02 fm/c, tau 1 -> 4 fm/c, with and without skip_dead; CPU seconds
(minimum of the repeats, interleaved), the number of dead particles at the end, and the largest
shift of a crossing time. Results: benchmarks/results/dead_particles.json.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scenes import cpu_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIG = {
    "dimension": 2,
    "coordinates": "milne",
    "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.05, "extent": 5.0, "viscous": True},
    "sph": {"h": 0.1},
    "time": {"tau_end": 4.0, "dt": 0.02},
    "output": {"times": [4.0]},
    "hydro": {
        "shear": {"model": "constant", "eta_over_s": 0.2, "second_order": "israel-stewart"},
        "initial": "analytic",
        "regulator": {"max_inverse_reynolds": 5.0},
    },
    "freezeout": {"temperature": 0.15},
}


def main() -> None:
    from relsph.config import config_from_dict
    from relsph.run import run_simulation

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    best: dict[bool, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            for skip in (False, True):
                cfg = copy.deepcopy(CONFIG)
                cfg["freezeout"]["skip_dead"] = skip
                cfg["threads"] = args.threads
                out = Path(tmp) / f"run_{skip}.h5"
                r = run_simulation(config_from_dict(cfg), output=out, progress=False)
                with h5py.File(out, "r") as f:
                    crossing = np.sort(f["freezeout/position"][:, 0])
                if skip not in best or r.cpu_seconds < best[skip]["cpu_seconds"]:
                    best[skip] = {"cpu_seconds": r.cpu_seconds, "wall_seconds": r.wall_seconds, "steps": r.steps,
                                  "particles": r.particles, "crossing": crossing}
    shift = float(np.max(np.abs(best[True]["crossing"] - best[False]["crossing"])))
    for b in best.values():
        b.pop("crossing")
    cpu = cpu_model()
    result = {"machine": {"cpu": cpu, "nproc": os.cpu_count()}, "threads": args.threads,
              "without": best[False], "with_skip_dead": best[True],
              "speedup": best[False]["cpu_seconds"] / best[True]["cpu_seconds"], "max_crossing_shift_fm": shift}
    (ROOT / "benchmarks" / "results" / "dead_particles.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    print(f"without {best[False]['cpu_seconds']:.2f} s, with skip_dead {best[True]['cpu_seconds']:.2f} s CPU "
          f"(x{result['speedup']:.2f}); crossing times shift by at most {shift:.2e} fm/c")


if __name__ == "__main__":
    main()
