"""Fixed against adaptive smoothing lengths (sph.adaptive_h) on events run to full freeze-out:
particles, steps, CPU seconds, the freeze-out surface (elements, the fraction frozen out isolated
from the live fluid, the hottest element) and energy + longitudinal work.

Cases: "lumpy", the b = 10 fm event of tests/physics/test_stress.py (trento_event, 521 particles,
ideal, (2+1)D Milne, grid step 0.4 fm, h = 0.8 fm) frozen out at T = 0.15 GeV; with --realistic
also input/trento_event.yaml (the event its header names is made into a temporary folder with
`relsph generate`, never into the repository). Each run is a fresh process with
OMP_NUM_THREADS=1; the variants (VARIANTS: fixed h, adaptive h with growth_start 2, each with
freezeout.isolation live and all, growth_start 1 without and with the regulator at
max_inverse_reynolds 3) alternate (interleaved,
--repeat times each), so that the load of the shared machine hits all alike; the CPU seconds
are the medians.

Run by hand:
    .venv/bin/python benchmarks/adaptive_h.py [--repeat 1] [--realistic]
writes benchmarks/results/adaptive_h.json.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from scenes import cpu_model  # noqa: E402  (benchmarks/scenes.py)

RUN = r"""
import json, sys
import h5py, numpy as np
from relsph.config import config_from_dict
from relsph.run import run_simulation
cfg = json.loads(sys.argv[1])
out = sys.argv[2]
r = run_simulation(config_from_dict(cfg), output=out, progress=False)
with h5py.File(r.output, "r") as f:
    T = f["freezeout/temperature"][()]
c = r.conservation
total = c["energy"] + c["longitudinal_work"]
print(json.dumps({
    "status": r.status, "particles": r.particles, "steps": r.steps, "tau_end": r.tau,
    "cpu_s": r.cpu_seconds, "wall_s": r.wall_seconds, "us_per_particle_step": r.us_per_particle_step_core,
    "elements": int(T.size), "isolated": int(r.isolated), "isolated_fraction": r.isolated / max(T.size, 1),
    "hottest_GeV": float(T.max()), "above_3pct": float(np.mean(T > 1.03 * 0.15)), "regulated": int(r.regulated),
    "energy_work_change": float(total[-1] / total[0] - 1),
    "energy_work_max": float(np.max(np.abs(total / total[0] - 1))), "knudsen_cuts": int(getattr(r, "knudsen_cuts", 0)),
}))
"""


def lumpy_config(folder: Path) -> dict:
    # tests/scenes.py, under its own name (benchmarks/scenes.py is "scenes" here)
    sys.path.insert(0, str(ROOT / "tests"))
    spec = importlib.util.spec_from_file_location("test_scenes", ROOT / "tests" / "scenes.py")
    test_scenes = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(test_scenes)
    trento_event, trento_run = test_scenes.trento_event, test_scenes.trento_run

    cfg = trento_run(trento_event(folder), 30.0)
    cfg["freezeout"] = {"temperature": 0.15, "stop_when_frozen": True}
    cfg["output"]["times"] = [1.0]
    return cfg


def realistic_config(folder: Path) -> dict:
    import yaml

    event = folder / "trento_event.h5"
    subprocess.run([sys.executable, "-m", "relsph", "generate", "--events", "1", "--seed", "7", "--centrality", "0-5",
                    "--calibration", "60", "--generator", "grid_step=0.3", "--out", str(event)],
                   check=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    cfg = yaml.safe_load((ROOT / "input" / "trento_event.yaml").read_text(encoding="utf-8"))
    cfg["initial_conditions"]["path"] = str(event)
    cfg["output"] = {"times": [2.0], "progress": "off"}
    cfg["threads"] = 1
    return cfg


#: name -> (sph.adaptive_h, hydro.regulator.max_inverse_reynolds or None, freezeout.isolation)
VARIANTS: dict[str, tuple[dict, float | None, str]] = {
    "fixed": ({"enabled": False}, None, "live"),
    "fixed, isolation all": ({"enabled": False}, None, "all"),
    "adaptive, growth_start 2": ({"enabled": True, "growth_start": 2.0}, None, "live"),
    "adaptive, growth_start 2, isolation all (input/trento_event.yaml)": ({"enabled": True, "growth_start": 2.0}, None, "all"),
    "adaptive, growth_start 1": ({"enabled": True, "growth_start": 1.0}, None, "live"),
    "adaptive, growth_start 1, regulator 3": ({"enabled": True, "growth_start": 1.0}, 3.0, "live"),
}


def run(cfg: dict, variant: str, out: Path) -> dict:
    cfg = json.loads(json.dumps(cfg))
    adaptive_h, regulator, isolation = VARIANTS[variant]
    cfg.setdefault("sph", {})["adaptive_h"] = adaptive_h
    cfg["freezeout"]["isolation"] = isolation
    if regulator is not None and "shear" not in cfg.get("hydro", {}):
        return {"status": "skipped", "error": "the regulator needs a viscous run"}
    if regulator is not None:
        cfg.setdefault("hydro", {}).setdefault("regulator", {})["max_inverse_reynolds"] = regulator
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    p = subprocess.run([sys.executable, "-c", RUN, json.dumps(cfg), str(out)], capture_output=True, text=True, env=env, encoding="utf-8")
    if p.returncode != 0:
        return {"status": "failed", "error": (p.stderr.strip().splitlines() or [""])[-1]}
    return json.loads(p.stdout.strip().splitlines()[-1])


#: --knudsen: name -> the hydro options over input/trento_event.yaml's (docs/physics.md §4.7)
KNUDSEN_VARIANTS: dict[str, dict] = {
    "defaults (max_knudsen 30, free-streamed start)": {},
    "max_knudsen null": {"max_knudsen": None},
    "navier_stokes start": {"initial": "navier_stokes"},
    "navier_stokes start, max_knudsen null": {"initial": "navier_stokes", "max_knudsen": None},
}


def knudsen(repeat: int, out: Path) -> None:
    """input/trento_event.yaml at its defaults with and without the Knudsen cut, from its
    free-streamed start and from the Navier-Stokes start, the variants alternating."""
    results: dict = {"machine": platform.node(), "cpu": cpu_model(), "date": time.strftime("%Y-%m-%d"), "runs": {}}
    with tempfile.TemporaryDirectory() as tmp:
        cfg = realistic_config(Path(tmp))
        runs: dict[str, list[dict]] = {v: [] for v in KNUDSEN_VARIANTS}
        for i in range(repeat):
            for k, (name, hydro) in enumerate(KNUDSEN_VARIANTS.items()):
                c = json.loads(json.dumps(cfg))
                c["hydro"].update(hydro)
                p = subprocess.run([sys.executable, "-c", RUN, json.dumps(c), str(Path(tmp) / f"k{k}_{i}.h5")],
                                   capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"},
                                   encoding="utf-8")
                r = json.loads(p.stdout.strip().splitlines()[-1]) if p.returncode == 0 else {
                    "status": "failed", "error": (p.stderr.strip().splitlines() or [""])[-1]}
                print(name, r, flush=True)
                runs[name].append(r)
        for name, rs in runs.items():
            ok = [r for r in rs if r.get("status") == "ok"]
            results["runs"][name] = {**(ok[0] if ok else rs[0]),
                                     "cpu_s": statistics.median(r["cpu_s"] for r in ok) if ok else None,
                                     "cpu_s_runs": [r.get("cpu_s") for r in rs]}
    out.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--realistic", action="store_true", help="also input/trento_event.yaml")
    ap.add_argument("--knudsen", action="store_true",
                    help="only input/trento_event.yaml with and without hydro.max_knudsen (results/knudsen_cut.json)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "adaptive_h.json"))
    args = ap.parse_args()
    if args.knudsen:
        knudsen(args.repeat, ROOT / "benchmarks" / "results" / "knudsen_cut.json")
        return
    results: dict = {"machine": platform.node(), "python": platform.python_version(), "cases": {}}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cases = {"lumpy": lumpy_config(folder)}
        if args.realistic:
            cases["realistic"] = realistic_config(folder)
        for name, cfg in cases.items():
            runs: dict[str, list[dict]] = {v: [] for v in VARIANTS}
            for i in range(args.repeat):
                for k, mode in enumerate(VARIANTS):
                    r = run(cfg, mode, folder / f"{name}_{k}_{i}.h5")
                    print(name, mode, r, flush=True)
                    runs[mode].append(r)
            summary = {}
            for mode, rs in runs.items():
                ok = [r for r in rs if r.get("status") == "ok"]
                summary[mode] = {**(ok[0] if ok else rs[0]),
                                 "cpu_s": statistics.median(r["cpu_s"] for r in ok) if ok else None,
                                 "cpu_s_runs": [r.get("cpu_s") for r in rs]}
            results["cases"][name] = summary
    Path(args.out).write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
