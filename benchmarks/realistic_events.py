"""Realistic events at the default settings: the targets of a TRENTo/ICCING event run to freeze-out.

The set-up a user takes from TRENTo (as described in docs/initial_conditions.md, "type: trento"):
Pb+Pb events of the built-in TRENTo-model generator (`relsph generate`, grid step 0.2 fm,
generator normalisation 70, so that a 0-5 % event has dS/deta ~ 1.1e4 at tau0) in three
centrality classes (0-5, 20-30, 50-60 %; two events each), read as the entropy density at
tau0 = 0.6 fm/c with normalisation 1/tau0, no free streaming, eta/s = 0.2, eos.type lattice,
freeze-out at 0.15 GeV with stop_when_frozen -- every other key at its default. Plus an
ICCING-format event with B, S, Q charge densities (tests/scenes.py iccing_event at 0.2 fm
cells, hydro.charges [B, S, Q]). For each: status, particles, steps, CPU s (one thread),
surface elements, the fraction frozen out isolated, the hottest element and energy +
longitudinal work over the run (benchmarks/adaptive_h.py's measurement). Results:
benchmarks/results/realistic_events.json; table in docs/performance.md ("Realistic events").
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from adaptive_h import RUN  # noqa: E402  (the run and its measurement, in a subprocess)
from scenes import cpu_model  # noqa: E402

CLASSES = ("0-5", "20-30", "50-60")
EVENTS_PER_CLASS = 2


def trento_config(path: Path, event: int) -> dict:
    return {
        "dimension": 2, "coordinates": "milne", "threads": 1,
        "initial_conditions": {"type": "trento", "path": str(path), "event": event, "grid_spacing": 0.2,
                               "normalisation": 1.0 / 0.6, "interpretation": "entropy_density", "tau0": 0.6},
        "eos": {"type": "lattice"},
        "hydro": {"shear": {"model": "constant", "eta_over_s": 0.2}},
        "freezeout": {"temperature": 0.15, "stop_when_frozen": True},
        "time": {"tau_end": 30.0},
        "output": {"times": [2.0], "progress": "off"},
    }  # fmt: skip


def iccing_config(folder: Path) -> dict:
    spec = importlib.util.spec_from_file_location("test_scenes", ROOT / "tests" / "scenes.py")
    test_scenes = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(test_scenes)
    return test_scenes.iccing_config(test_scenes.iccing_event(folder, seed=1, step=0.2))


def measure(cfg: dict, out: Path) -> dict:
    p = subprocess.run([sys.executable, "-c", RUN, json.dumps(cfg), str(out)], capture_output=True, text=True,
                       env={**os.environ, "OMP_NUM_THREADS": "1"}, encoding="utf-8")
    if p.returncode != 0:
        return {"status": "failed", "error": (p.stderr.strip().splitlines() or [""])[-1]}
    return json.loads(p.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "realistic_events.json"))
    args = ap.parse_args()
    results: dict = {"machine": platform.node(), "cpu": cpu_model(), "date": time.strftime("%Y-%m-%d"), "events": {}}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cases: dict[str, dict] = {}
        for cls in CLASSES:
            path = folder / f"trento_{cls}.h5"
            subprocess.run([sys.executable, "-m", "relsph", "generate", "--events", str(EVENTS_PER_CLASS), "--seed", "11",
                            "--centrality", cls, "--calibration", "100", "--generator", "grid_step=0.2",
                            "--generator", "normalisation=70", "--out", str(path)],
                           check=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
            for event in range(EVENTS_PER_CLASS):
                cases[f"TRENTo-model {cls} %, event {event}"] = trento_config(path, event)
        cases["ICCING-format, B S Q"] = iccing_config(folder)
        for k, (name, cfg) in enumerate(cases.items()):
            r = measure(cfg, folder / f"run_{k}.h5")
            print(name, r, flush=True)
            results["events"][name] = r
    Path(args.out).write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
