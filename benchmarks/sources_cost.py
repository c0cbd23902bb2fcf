"""Cost of a di-jet source: the same (2+1)D viscous run with the source on and off.

    python benchmarks/sources_cost.py [--repeat 3] [--threads 1]

input/dijet_gubser.yaml at its default resolution (spacing 0.05 fm, 40401 particles), a fixed
step (so both runs take the same steps), tau 1 -> 1.5 fm/c; reports µs per particle-step per
core (minimum of the repeats, cases interleaved) and the extra cost of the source. Results go
to benchmarks/results/sources_cost.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scenes import cpu_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def run(sources_on: bool, threads: int, folder: Path) -> dict:
    from relsph.config import load_config
    from relsph.run import run_simulation

    overrides = [
        "time.dt=0.01", "time.tau_end=1.5", "output.times=null", f"threads={threads}", "freezeout.temperature=null",
    ]
    if not sources_on:
        overrides.append("sources=[]")
    cfg = load_config(ROOT / "input" / "dijet_gubser.yaml", overrides)
    r = run_simulation(cfg, output=folder / f"run_{int(sources_on)}.h5", progress=False)
    return {"us_per_particle_step_core": r.us_per_particle_step_core, "steps": r.steps, "particles": r.particles,
            "wall_seconds": r.wall_seconds}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    best: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            for name, on in (("off", False), ("on", True)):
                r = run(on, args.threads, Path(tmp))
                if name not in best or r["us_per_particle_step_core"] < best[name]["us_per_particle_step_core"]:
                    best[name] = r
    extra = best["on"]["us_per_particle_step_core"] / best["off"]["us_per_particle_step_core"] - 1
    cpu = cpu_model()
    result = {"machine": {"cpu": cpu, "nproc": os.cpu_count(), "python": platform.python_version()},
              "threads": args.threads, "repeat": args.repeat, "off": best["off"], "on": best["on"], "extra_cost": extra}
    out = ROOT / "benchmarks" / "results" / "sources_cost.json"
    out.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    print(f"off {best['off']['us_per_particle_step_core']:.3f} µs, on {best['on']['us_per_particle_step_core']:.3f} µs "
          f"per particle-step per core: {100 * extra:+.1f} % for the di-jet ({best['on']['steps']} steps)")


if __name__ == "__main__":
    main()
