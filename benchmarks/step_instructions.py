"""Instructions per particle-step of the (2+1)D Gubser step of benchmarks/step_cost.py, counted by
valgrind's callgrind: repeatable to a few parts in 1e4 whatever else the machine runs, so an A/B
of two builds needs no quiet machine (a wall-clock A/B on a shared 2-core machine scatters by
tens of per cent).

Each build and case runs twice in a fresh process, once with --short and once with --long timed
steps after the same warm-up; the difference over the extra steps and the particles removes
Python start-up, initialise and the warm-up step. Instructions are not seconds (memory stalls
and vector width do not show), so this pins code-path changes, not the machine's speed.

Run by hand (about a minute per run at 20000 particles):
    .venv/bin/python benchmarks/step_instructions.py --baseline FOLDER [--particles 20000]
FOLDER holds another build's relsph package with its _core*.so (as for step_cost.py --baseline).
Writes benchmarks/results/step_instructions.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def instructions(case: str, particles: int, steps: int, core: str | None) -> int:
    job = dict(case=case, particles=particles, steps=steps, core=core, sort=False, shuffle=False)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable,
                        str(ROOT / "benchmarks" / "step_cost.py"), "--child", json.dumps(job)],
                       check=True, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"), encoding="utf-8")
        match = re.search(r"^(?:summary|totals): (\d+)", out.read_text(encoding="utf-8"), re.M)
        assert match, "no instruction total in the callgrind output"
        return int(match.group(1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="folder with the other build's relsph package")
    parser.add_argument("--particles", type=int, default=20000)
    parser.add_argument("--short", type=int, default=2)
    parser.add_argument("--long", type=int, default=6)
    parser.add_argument("--cases", default="ideal,viscous")
    parser.add_argument("--output", type=Path, default=ROOT / "benchmarks" / "results" / "step_instructions.json")
    args = parser.parse_args()
    results: dict = {}
    for case in args.cases.split(","):
        for name, core in (("this", None), ("baseline", args.baseline)):
            a = instructions(case, args.particles, args.short, core)
            b = instructions(case, args.particles, args.long, core)
            per = (b - a) / ((args.long - args.short) * args.particles)
            results.setdefault(case, {})[name] = per
            print(f"{case:8s} {name:8s} {per:10.1f} instructions/particle-step", flush=True)
        r = results[case]
        r["this/baseline"] = r["this"] / r["baseline"]
        print(f"{case:8s} this/baseline {r['this/baseline']:.4f}")
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps({"machine": platform.processor() or platform.machine(), "args": {
        k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}, "results": results}, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
