"""Generate and load the lattice + HRG EoS table (HDF5).

The table holds functions of T only -- the mu dependence of both sides is analytic:
  * lattice side: the 22 BQS Taylor coefficients chi_ijk(T) (arXiv:1902.06723, ``bqs.py``);
  * HRG side: a_c(T) with p_HRG/T^4 = sum_c a_c(T) exp((B_c muB + S_c muS + Q_c muQ)/T) (``hrg.py``);
each with its first and second derivative in x = ln(T/GeV) (analytic), on a uniform grid in x:
T from 10 MeV (the HRG alone is used below 30 MeV, the lower edge of the parametrisation's validity,
and up to T_switch - dT_switch) to 800 MeV (upper edge), HRG up to
400 MeV. The C++ engine interpolates with quintic Hermite polynomials (C^2).

It is not shipped: ``ensure_table()`` generates it on first use into the user cache
(``$RELSPH_EOS_TABLE`` if set, else ``$RELSPH_CACHE_DIR``, ``$XDG_CACHE_HOME/relsph`` or
``~/.cache/relsph``), which takes about 2 s and 7 MB. Command line:

    python -m relsph.eos.lattice_table [--output PATH] [--force]

HDF5 layout (format ``relsph-lattice-eos``, version ``FORMAT_VERSION``):
  attrs: format, version, x0, dx (x = ln(T/GeV)), T_min_GeV, T_max_GeV, T_hrg_max_GeV, sources,
         hrg_selection, hrg_statistics, particle_version, generation_seconds, created
  lattice/orders (terms, 3) int  powers of muB, muS, muQ;  lattice/names (terms,) str
  lattice/weights (terms,)       1/(i! j! k!)
  lattice/chi (nodes, terms, 3)  chi, dchi/dx, d2chi/dx2
  hrg/charges (classes, 3) int   effective (B, S, Q) of each class
  hrg/a (hrg_nodes, classes, 3)  a_c, da_c/dx, d2a_c/dx2
  hrg/threshold_charges (n, 3), hrg/threshold_mass (n,) [GeV]: lightest state per charge vector
  hrg/species/{name, pdgid, mass, degeneracy, B, S, Q, fermion, series_order}: the states used
"""

from __future__ import annotations

import argparse
import datetime
import logging
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Optional, Union

import numpy as np

from . import bqs, hrg

log = logging.getLogger(__name__)

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "default_table_path",
    "ensure_table",
    "generate_table",
    "load_table",
    "read_table_arrays",
]

FORMAT = "relsph-lattice-eos"
FORMAT_VERSION = 2
T_MIN_GEV = 0.010
T_MAX_GEV = 0.800
T_HRG_MAX_GEV = 0.400
N_NODES = 1762

SOURCES = (
    "lattice: J. Noronha-Hostler, P. Parotto, C. Ratti, J. M. Stafford, PRC 100, 064910 (2019), "
    "arXiv:1902.06723 (chi_ijk parametrisation and fit parameters); "
    "HRG: PDG data of the PyPI package particle"
)


def default_table_path() -> Path:
    """Where ``eos.table`` points by default (the table is generated there on first use):
    ``RELSPH_EOS_TABLE`` if set, else in ``RELSPH_CACHE_DIR`` if set, else in the platform's user
    cache folder (``platformdirs.user_cache_dir("relsph")``: ~/.cache/relsph or
    $XDG_CACHE_HOME/relsph on Linux, ~/Library/Caches/relsph on macOS, %LOCALAPPDATA% on
    Windows)."""
    env = os.environ.get("RELSPH_EOS_TABLE")
    if env:
        return Path(env)
    base = os.environ.get("RELSPH_CACHE_DIR")
    if not base:
        from platformdirs import user_cache_dir

        base = user_cache_dir("relsph", appauthor=False)
    return Path(base) / f"lattice_eos_v{FORMAT_VERSION}.h5"


def _grid() -> tuple[float, float, int, int]:
    x0 = float(np.log(T_MIN_GEV))
    dx = float((np.log(T_MAX_GEV) - x0) / (N_NODES - 1))
    n_hrg = int(np.ceil((np.log(T_HRG_MAX_GEV) - x0) / dx)) + 1
    return x0, dx, N_NODES, n_hrg


def generate_table(path: Union[str, Path], verbose: bool = False) -> Path:
    """Compute the table and write it to ``path`` (atomically: temporary file + rename)."""
    import h5py
    import particle

    start = time.perf_counter()
    path = Path(path)
    x0, dx, n, n_hrg = _grid()
    x = x0 + dx * np.arange(n)
    T = np.exp(x)

    terms = bqs.load_terms()
    chi = np.empty((n, len(terms), 3))
    for m, term in enumerate(terms):
        v, d1, d2 = bqs.chi(term, T)
        chi[:, m, 0], chi[:, m, 1], chi[:, m, 2] = v, d1, d2

    species = hrg.select_species()
    orders = hrg.series_orders(species)
    classes = hrg.charge_classes(species, orders)
    T_h = T[:n_hrg]
    a = np.zeros((n_hrg, len(classes), 3))
    for c, (_, members) in enumerate(classes):
        for i, k in members:
            v, d1, d2 = hrg.series_term(species[i], k, T_h)
            a[:, c, 0] += v
            a[:, c, 1] += d1
            a[:, c, 2] += d2
    thresholds: dict[tuple[int, int, int], float] = {}
    for s in species:
        if s.charges != (0, 0, 0):
            thresholds[s.charges] = min(thresholds.get(s.charges, np.inf), s.mass)
    th_q = sorted(thresholds)

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["version"] = FORMAT_VERSION
            f.attrs["x0"] = x0
            f.attrs["dx"] = dx
            f.attrs["T_min_GeV"] = T[0]
            f.attrs["T_max_GeV"] = T[-1]
            f.attrs["T_hrg_max_GeV"] = T[n_hrg - 1]
            f.attrs["sources"] = SOURCES
            f.attrs["hrg_selection"] = (
                "hadrons with PDG status R or D (established), mass < 2 GeV, no c/b/t quark, "
                "without K_S/K_L and nuclear codes; g = 2J+1; zero width"
            )
            f.attrs["hrg_statistics"] = (
                "quantum (Bose/Fermi) series sum_k (+-1)^(k+1) z^2 K2(kz)/k^2, truncated per state where the "
                "term drops below 1e-10 of the first at T = 0.2 GeV (at most 40 terms)"
            )
            f.attrs["particle_version"] = particle.__version__
            f.attrs["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
            g = f.create_group("lattice")
            g["orders"] = np.array([t.order for t in terms], dtype=np.int32)
            g["names"] = np.array([t.name for t in terms], dtype=h5py.string_dtype())
            g["weights"] = np.array([t.factorial_weight for t in terms])
            g.create_dataset("chi", data=chi, compression="gzip", shuffle=True)
            h = f.create_group("hrg")
            h["charges"] = np.array([q for q, _ in classes], dtype=np.int32)
            h.create_dataset("a", data=a, compression="gzip", shuffle=True)
            h["threshold_charges"] = np.array(th_q, dtype=np.int32).reshape(-1, 3)
            h["threshold_mass"] = np.array([thresholds[q] for q in th_q])
            sp = h.create_group("species")
            sp["name"] = np.array([s.name for s in species], dtype=h5py.string_dtype())
            sp["pdgid"] = np.array([s.pdgid for s in species], dtype=np.int64)
            sp["mass"] = np.array([s.mass for s in species])
            sp["degeneracy"] = np.array([s.degeneracy for s in species], dtype=np.int32)
            for k, name in enumerate("BSQ"):
                sp[name] = np.array([s.charges[k] for s in species], dtype=np.int32)
            sp["fermion"] = np.array([s.fermion for s in species])
            sp["series_order"] = np.array(orders, dtype=np.int32)
            f.attrs["generation_seconds"] = time.perf_counter() - start
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    log.log(
        logging.INFO if verbose else logging.DEBUG,
        "relsph: wrote %s (%.1f MB, %d hadron states, %d HRG classes, %d nodes) in %.1f s",
        path, path.stat().st_size / 1e6, len(species), len(classes), n, time.perf_counter() - start,
    )
    return path


def _table_ok(path: Path) -> bool:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            return f.attrs.get("format") == FORMAT and int(f.attrs.get("version", -1)) == FORMAT_VERSION
    except OSError:
        return False


def ensure_table(path: Optional[Union[str, Path]] = None) -> Path:
    """The table path; generates the default table on first use (or if it is stale)."""
    if path is not None:
        p = Path(path)
        if not p.exists():
            raise FileNotFoundError(f"relsph: eos: lattice table {p} does not exist (generate it with "
                                    "python -m relsph.eos.lattice_table --output PATH)")
        return p
    p = default_table_path()
    if not (p.exists() and _table_ok(p)):
        try:
            generate_table(p)
        except OSError:
            # Unwritable cache: fall back to the temporary directory.
            p = Path(tempfile.gettempdir()) / "relsph-cache" / p.name
            if not (p.exists() and _table_ok(p)):
                generate_table(p)
    return p


def read_table_arrays(path: Union[str, Path]) -> dict:
    """All datasets and attributes of a table file as NumPy arrays / Python values."""
    import h5py

    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT:
            raise ValueError(f"relsph: eos: {path} is not a {FORMAT} table")
        if int(f.attrs.get("version", -1)) != FORMAT_VERSION:
            raise ValueError(f"relsph: eos: {path} has table version {f.attrs.get('version')}, expected {FORMAT_VERSION}")
        out: dict = {"attrs": {k: (v.item() if hasattr(v, "item") else v) for k, v in f.attrs.items()}}

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data = obj[()]
                if obj.dtype.kind == "O":
                    data = np.array([d.decode() if isinstance(d, bytes) else d for d in data])
                out[name] = data

        f.visititems(visit)
    return out


def load_table(path: Optional[Union[str, Path]] = None):
    """A ``relsph._core.LatticeTable`` from ``path`` (default: the cached table, generated if needed)."""
    from .._core import LatticeTable

    d = read_table_arrays(ensure_table(path))
    return LatticeTable(
        x0=float(d["attrs"]["x0"]),
        dx=float(d["attrs"]["dx"]),
        orders=d["lattice/orders"],
        weights=d["lattice/weights"],
        chi=d["lattice/chi"],
        charges=d["hrg/charges"],
        hrg=d["hrg/a"],
        threshold_charges=d["hrg/threshold_charges"],
        threshold_mass=d["hrg/threshold_mass"],
    )


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m relsph.eos.lattice_table", description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=None, help=f"default: {default_table_path()}")
    parser.add_argument("--force", action="store_true", help="regenerate even if the file exists")
    args = parser.parse_args(argv)
    path = args.output or default_table_path()
    if path.exists() and not args.force and _table_ok(path):
        print(f"relsph: {path} exists (use --force to regenerate)")
        return 0
    from relsph.logs import configured

    with configured("info"):
        generate_table(path, verbose=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
