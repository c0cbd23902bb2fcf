"""relsph's Cooper-Frye spectra against frzout's sampler (Duke-QCD frzout 1.0.0) on one relsph
freeze-out surface (docs/freezeout.md, section 3).

A (2+1)D ideal Gubser run with a T = 0.15 GeV surface is exported with ``write_frzout`` (the
.npz file a user hands to frzout); frzout's ``Sampler`` (``frzout.sample`` with an ``HRG`` of
pi, K, p, no resonance widths, so every sampled hadron is a direct one) draws many events from it;
the sampled pi+, K+ and p dN/dy and <p_T> must equal relsph's ``dN_dy`` and the mean p_T of its
``spectrum`` within 4 standard errors of the sample mean (the errors from the sample itself:
per-event counts for dN/dy, p_T spread for <p_T>). frzout drops p.dsigma < 0 contributions, relsph
keeps them; on this surface they are 1e-4 of the pion yield (docs/freezeout.md), far below the
errors (~0.4 % for pi+).

frzout 1.0.0 is a source distribution of Cython 0.28 output that compiles only on Python 3.8 and
3.9, so it is usually not importable here: the test runs when ``import frzout`` works, or when
RELSPH_FRZOUT_PYTHON names a Python interpreter that has frzout (the sampling then runs in that
interpreter on the exported file); it is skipped otherwise.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hydro_run import HANG_GUARD_S, cli_env, run_config
from relsph.freezeout import Surface, dN_dy, read_surface, spectrum, write_frzout

T_FO = 0.15
YMAX = 0.5
EVENTS = 100_000
SPECIES = {211: "pi+", 321: "K+", 2212: "p"}
SIGMAS = 4.0

# Runs in the frzout interpreter: numpy and frzout only (not relsph). argv: surface .npz, out
# .npz, number of events. Per event and species: the count; per species: sum p_T, sum p_T^2, and
# the largest |y| (frzout samples |y| < ymax for a boost-invariant surface).
SAMPLER = r"""
import sys
import numpy as np
import frzout

surface_file, out_file, events = sys.argv[1], sys.argv[2], int(sys.argv[3])
with np.load(surface_file) as data:
    kw = {k: data[k] for k in data.files}
ymax = float(kw.pop("ymax"))
pi = {k[3:]: kw.pop(k) for k in list(kw) if k.startswith("pi_")}
surface = frzout.Surface(ymax=ymax, **kw, **({"pi": pi} if pi else {}))
ids = [211, 321, 2212]
hrg = frzout.HRG(float(sys.argv[4]), species=ids, res_width=False)
counts = np.zeros((events, len(ids)), dtype=np.int64)
sum_pt = np.zeros(len(ids)); sum_pt2 = np.zeros(len(ids)); y_max = 0.0
for e in range(events):
    parts = frzout.sample(surface, hrg)
    p = parts["p"]
    pt = np.hypot(p[:, 1], p[:, 2])
    if len(parts):
        y_max = max(y_max, float(np.abs(np.arctanh(p[:, 3] / p[:, 0])).max()))
    for j, i in enumerate(ids):
        sel = parts["ID"] == i
        counts[e, j] = sel.sum()
        sum_pt[j] += pt[sel].sum(); sum_pt2[j] += (pt[sel] ** 2).sum()
np.savez(out_file, counts=counts, sum_pt=sum_pt, sum_pt2=sum_pt2, y_max=y_max,
         volume=surface.volume, ids=np.array(ids))
"""


def _frzout_runner() -> list[str] | None:
    """The interpreter to run SAMPLER with, or None when frzout is nowhere."""
    try:
        import frzout  # noqa: F401

        return [sys.executable]
    except ImportError:
        pass
    other = os.environ.get("RELSPH_FRZOUT_PYTHON")
    if other:
        probe = subprocess.run([other, "-c", "import frzout"], capture_output=True, text=True,
                               timeout=HANG_GUARD_S, env=cli_env(), encoding="utf-8")
        assert probe.returncode == 0, f"RELSPH_FRZOUT_PYTHON={other} cannot import frzout:\n{probe.stderr}"
        return [other]
    return None


def mean_pT(surface: Surface, species: str, pT_max: float = 10.0, points: int = 64) -> float:
    """<p_T> of relsph's spectrum at y = 0 (boost invariant: any y): Gauss-Legendre in p_T."""
    x, w = np.polynomial.legendre.leggauss(points)
    pT = 0.5 * pT_max * (x + 1.0)
    phi = 2.0 * math.pi * np.arange(16) / 16
    dN = spectrum(surface, species, pT, phi, 0.0).mean(axis=1) * pT * w  # dN/dpT weights
    return float((dN * pT).sum() / dN.sum())


@pytest.mark.slow
def test_frzout_samples_relsph_spectra(tmp_path: Path) -> None:
    runner = _frzout_runner()
    if runner is None:
        pytest.skip("frzout is not importable and RELSPH_FRZOUT_PYTHON is not set "
                    "(frzout 1.0.0 builds on Python 3.8/3.9 only; docs/freezeout.md)")
    cfg = {"dimension": 2, "coordinates": "milne", "threads": 1,
           "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.25, "q": 1.0,
                                  "T_hat": 1.2, "extent": 4.0},
           "sph": {"h": 0.5}, "time": {"tau_end": 3.0}, "freezeout": {"temperature": T_FO}}
    run_config(cfg, tmp_path / "g.h5")
    surface = read_surface(tmp_path / "g.h5")
    assert surface.boost_invariant and len(surface) > 100
    assert np.allclose(surface.temperature, T_FO)
    npz = write_frzout(surface, tmp_path / "g.npz", ymax=YMAX, viscous=False)

    script = tmp_path / "sample.py"
    script.write_text(SAMPLER, encoding="utf-8")
    out = tmp_path / "sampled.npz"
    proc = subprocess.run([*runner, str(script), str(npz), str(out), str(EVENTS), str(T_FO)],
                          capture_output=True, text=True, timeout=1800, env=cli_env(), encoding="utf-8")
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = dict(np.load(out))

    # frzout's volume is relsph's sum of u.dsigma times 2 ymax (its boost-invariant scaling)
    u_dsigma = float(np.einsum("ij,ij->", surface.u, surface.tetrad_dsigma()))
    assert got["volume"] == pytest.approx(2 * YMAX * u_dsigma, rel=1e-12)
    assert float(got["y_max"]) <= YMAX + 1e-12

    counts = got["counts"]
    rows = []
    for j, (pdg, name) in enumerate(SPECIES.items()):
        assert int(got["ids"][j]) == pdg
        n = counts[:, j]
        sampled = n.mean() / (2 * YMAX)
        err = n.std(ddof=1) / math.sqrt(EVENTS) / (2 * YMAX)
        ours = dN_dy(surface, name)
        assert abs(sampled - ours) < SIGMAS * err, (name, sampled, err, ours)

        total = n.sum()
        mean = got["sum_pt"][j] / total
        spread = math.sqrt(got["sum_pt2"][j] / total - mean**2)
        err_pt = spread / math.sqrt(total)
        ours_pt = mean_pT(surface, name)
        assert abs(mean - ours_pt) < SIGMAS * err_pt, (name, mean, err_pt, ours_pt)
        rows.append(f"{name}: dN/dy {sampled:.5f} +- {err:.5f} (relsph {ours:.5f}), "
                    f"<pT> {mean:.5f} +- {err_pt:.5f} GeV (relsph {ours_pt:.5f})")
    print("\n".join(rows))
    # relsph's quadratures (dN_dy's defaults) are converged far below these errors, also for the
    # flowing protons' tail (a 4 GeV cut-off loses 1.4 % of them: 4 standard errors here)
    for name in SPECIES.values():
        fine = dN_dy(surface, name, pT_max=14.0, pT_points=128, phi_points=32)
        assert dN_dy(surface, name) == pytest.approx(fine, rel=1e-5), name
        assert mean_pT(surface, name) == pytest.approx(mean_pT(surface, name, 14.0, 128), rel=1e-5)
