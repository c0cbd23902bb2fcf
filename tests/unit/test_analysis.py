"""relsph.analysis on synthetic particle sets with known answers.

The snapshots carry no SPH volume yet (docs/analysis.md); the tests pass the particles' cell
volumes explicitly (``volume=``), which is the exact volume of a lattice particle set.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from relsph.analysis import (
    AnalysisError,
    causality_summary,
    centre,
    conservation_summary,
    eccentricities,
    evolution,
    mean_transverse_velocity,
    momentum_anisotropy,
    particle_volume,
)

SPACING = 0.05


def lattice(extent: float = 8.0, spacing: float = SPACING) -> tuple[np.ndarray, np.ndarray]:
    axis = np.arange(-extent, extent + spacing / 2, spacing)
    xx, yy = np.meshgrid(axis, axis, indexing="ij")
    return xx.ravel(), yy.ravel()


def snapshot(x: np.ndarray, y: np.ndarray, e: np.ndarray, u: np.ndarray | None = None) -> dict:
    n = x.size
    return {
        "position": np.stack([x, y], axis=1),
        "u": np.zeros((n, 2)) if u is None else u,
        "energy_density": e,
        "pressure": e / 3.0,
        "entropy_density": e**0.75,
    }


def gaussian(x: np.ndarray, y: np.ndarray, sx: float, sy: float, angle: float = 0.0) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    xr, yr = c * x + s * y, -s * x + c * y
    return 10.0 * np.exp(-(xr**2) / (2 * sx**2) - yr**2 / (2 * sy**2))


@pytest.mark.parametrize("sx, sy", [(1.0, 1.5), (1.2, 0.8), (1.0, 1.0)])
def test_elliptic_gaussian_eps2(sx: float, sy: float) -> None:
    x, y = lattice()
    ecc = eccentricities(snapshot(x, y, gaussian(x, y, sx, sy)), n=(2, 3), volume=SPACING**2)
    expected = (sy**2 - sx**2) / (sy**2 + sx**2)
    # the convention eps_n e^{in Phi_n} = -<r^n e^{in phi}>/<r^n>: real and positive for sy > sx
    assert abs(ecc[2] - expected) < 1e-3
    assert abs(ecc[3]) < 1e-10


def test_recentring_and_rotation() -> None:
    x, y = lattice(10.0, 0.05)
    sx, sy, psi = 1.0, 1.6, 0.4
    e = gaussian(x - 1.3, y + 0.7, sx, sy, angle=psi)
    snap = snapshot(x, y, e)
    x0, y0 = centre(snap, volume=SPACING**2)
    assert abs(x0 - 1.3) < 1e-6 and abs(y0 + 0.7) < 1e-6
    eps2 = eccentricities(snap, n=(2,), volume=SPACING**2)[2]
    assert abs(abs(eps2) - (sy**2 - sx**2) / (sy**2 + sx**2)) < 1e-3
    assert abs(np.angle(eps2) / 2 - psi) < 1e-3  # Phi_2: the short axis, rotated with the profile


def test_triangular_profile_eps3() -> None:
    # e = g(r) (1 + a cos 3(phi - psi)): eps_3 e^{3i Phi_3} = -(a/2) e^{3i psi} exactly
    x, y = lattice(9.0, 0.04)
    a, psi = 0.4, 0.25
    phi = np.arctan2(y, x)
    e = np.exp(-(x**2 + y**2) / 2.0) * (1.0 + a * np.cos(3 * (phi - psi)))
    ecc = eccentricities(snapshot(x, y, e), n=(2, 3), volume=0.04**2)
    assert abs(ecc[3] - (-(a / 2) * np.exp(3j * psi))) < 1e-3
    assert abs(ecc[2]) < 1e-3


def test_non_uniform_volumes_are_used() -> None:
    # a lattice stretched in x: x = sinh(xi), so each particle's volume is cosh(xi) dxi dy
    xi = np.arange(-3.0, 3.0 + 1e-9, 0.01)
    yv = np.arange(-8.0, 8.0 + 1e-9, 0.04)
    XI, yy = np.meshgrid(xi, yv, indexing="ij")
    xx = np.sinh(XI)
    volume = (np.cosh(XI) * 0.01 * 0.04).ravel()
    sx, sy = 0.9, 1.4
    snap = snapshot(xx.ravel(), yy.ravel(), gaussian(xx.ravel(), yy.ravel(), sx, sy))
    eps2 = eccentricities(snap, n=(2,), volume=volume)[2]
    assert abs(eps2 - (sy**2 - sx**2) / (sy**2 + sx**2)) < 1e-3
    uniform = eccentricities(snap, n=(2,), volume=0.01 * 0.04)[2]
    assert abs(uniform - eps2) > 1e-2  # ignoring the volumes would be wrong


def test_matches_trento_definition() -> None:
    # TRENTo: eps_2 = |sum t (y^2 - x^2) + 2i sum t x y| / sum t r^2 about the centre of t
    rng = np.random.default_rng(3)
    x, y = lattice(5.0, 0.2)
    t = gaussian(x, y, 1.1, 1.7, 0.3) + 0.3 * rng.random(x.size)
    xc, yc = np.sum(t * x) / t.sum(), np.sum(t * y) / t.sum()
    dx, dy = x - xc, y - yc
    trento = abs(np.sum(t * (dy**2 - dx**2)) + 2j * np.sum(t * dx * dy)) / np.sum(t * (dx**2 + dy**2))
    ours = eccentricities({**snapshot(x, y, t), "entropy_density": t}, n=(2,), weight="entropy", volume=0.04)[2]
    assert abs(abs(ours) - trento) < 1e-12


def test_momentum_anisotropy() -> None:
    x, y = lattice(3.0, 0.1)
    n = x.size
    e = 2.0 + np.exp(-(x**2 + y**2))
    snap = snapshot(x, y, e)
    assert abs(momentum_anisotropy(snap, volume=0.01)) < 1e-15  # at rest: T^xx = T^yy = P
    u = np.stack([0.3 * x, 0.1 * y], axis=1)
    snap = snapshot(x, y, e, u)
    # independent evaluation: T^{mu nu} = (e + P) u^mu u^nu - P g^{mu nu}, g = diag(1, -1, -1)
    P = e / 3.0
    u4 = np.stack([np.sqrt(1 + np.sum(u * u, axis=1)), u[:, 0], u[:, 1]], axis=1)
    g = np.diag([1.0, -1.0, -1.0])
    T = (e + P)[:, None, None] * u4[:, :, None] * u4[:, None, :] - P[:, None, None] * g
    expected = np.sum(T[:, 1, 1] - T[:, 2, 2]) / np.sum(T[:, 1, 1] + T[:, 2, 2])
    assert abs(momentum_anisotropy(snap, volume=0.01) - expected) < 1e-14
    # viscous: + pi^{xx}, pi^{yy} (tetrad columns 4 and 7) and the bulk pressure
    pi = np.zeros((n, 10))
    pi[:, 4], pi[:, 7], pi[:, 9] = 0.05, -0.02, -0.03
    Pi = np.full(n, -0.01)
    viscous = {**snap, "shear_stress": pi, "bulk_pressure": Pi}
    Tv = T + (Pi[:, None, None] * (u4[:, :, None] * u4[:, None, :] - g))
    Tv[:, 1, 1] += 0.05
    Tv[:, 2, 2] += -0.02
    expected_v = np.sum(Tv[:, 1, 1] - Tv[:, 2, 2]) / np.sum(Tv[:, 1, 1] + Tv[:, 2, 2])
    assert abs(momentum_anisotropy(viscous, volume=0.01) - expected_v) < 1e-14
    assert abs(momentum_anisotropy(viscous, volume=0.01, viscous=False) - expected) < 1e-14


def test_mean_transverse_velocity() -> None:
    x, y = lattice(3.0, 0.1)
    r = np.hypot(x, y)
    v = 0.6
    ur = v / math.sqrt(1 - v * v)
    with np.errstate(invalid="ignore"):
        u = np.stack([np.where(r > 0, ur * x / r, ur), np.where(r > 0, ur * y / r, 0.0)], axis=1)
    snap = snapshot(x, y, 1.0 + np.exp(-r * r), u)
    assert abs(mean_transverse_velocity(snap, volume=0.01) - v) < 1e-14
    # (3+1)D: a longitudinal velocity lowers v_T = |u_T| / u^0
    snap3 = {**snap, "position": np.stack([x, y, 0 * x], axis=1), "u": np.stack([u[:, 0], u[:, 1], np.full(x.size, 0.5)], axis=1)}
    expected = ur / math.sqrt(1 + ur * ur + 0.25)
    assert abs(mean_transverse_velocity(snap3, volume=0.01) - expected) < 1e-14


def test_errors() -> None:
    x, y = lattice(1.0, 0.5)
    snap = snapshot(x, y, np.ones(x.size))
    with pytest.raises(AnalysisError, match=r"^relsph: analysis: the snapshot has no 'volume' dataset \(the SPH volume nu/sigma\* of each particle\)"):
        eccentricities(snap)
    assert np.all(particle_volume({**snap, "volume": np.full(x.size, 0.25)}) == 0.25)
    with pytest.raises(AnalysisError, match=r"volume has shape \(3,\), expected \(25,\)"):
        eccentricities(snap, volume=np.ones(3))
    with pytest.raises(AnalysisError, match=r"n must be >= 2"):
        eccentricities(snap, n=(1,), volume=1.0)
    with pytest.raises(AnalysisError, match=r"weight must be one of energy, entropy, gamma_energy"):
        eccentricities(snap, weight="mass", volume=1.0)
    one_d = {**snap, "position": x[:, None]}
    with pytest.raises(AnalysisError, match=r"transverse observables need x and y"):
        eccentricities(one_d, volume=1.0)
    with pytest.raises(AnalysisError, match=r"mask selects no particle"):
        eccentricities(snap, volume=1.0, mask=np.zeros(x.size, dtype=bool))


def write_output(path: Path, viscous: bool) -> Path:
    from relsph.output import OutputWriter

    x, y = lattice(2.0, 0.25)
    n = x.size
    with OutputWriter(path, config_yaml="{}", version="test", dimension=2, coordinates="milne") as w:
        for k, tau in enumerate((1.0, 1.5, 2.0)):
            e = 5.0 * np.exp(-(x**2) / (1 + k) - y**2 / 2)
            data = {**snapshot(x, y, e, np.stack([0.1 * k * x, 0.05 * k * y], axis=1)), "temperature": e**0.25}
            if viscous:
                data["causality"] = np.where(np.arange(n) < k, 2.0, np.where(np.arange(n) < 5, 1.0, 0.0))
                data["inverse_reynolds_shear"] = np.linspace(0, 0.1 * (k + 1), n)
            w.write_snapshot(tau, data)
            w.append_conservation(
                {"tau": tau, "energy": 100.0 - 10 * k, "longitudinal_work": 10 * k + 1e-6 * k, "momentum": np.array([0.0, 1e-8 * k]), "entropy": 50.0 * (1 + 0.01 * k)}
            )
    return path


def test_conservation_and_causality_summaries(tmp_path: Path) -> None:
    path = write_output(tmp_path / "v.h5", viscous=True)
    cons = conservation_summary(path)
    np.testing.assert_allclose(cons["tau"], [1.0, 1.5, 2.0])
    np.testing.assert_allclose(cons["energy_change"], [0.0, 1e-8, 2e-8], atol=1e-15)
    np.testing.assert_allclose(cons["momentum_change"][:, 1], [0.0, 1e-10, 2e-10], atol=1e-18)
    np.testing.assert_allclose(cons["entropy_change"], [0.0, 0.01, 0.02], atol=1e-14)
    assert math.isclose(float(cons["max_abs_entropy_change"]), 0.02, rel_tol=1e-12)
    caus = causality_summary(path)
    np.testing.assert_array_equal(caus["acausal"], [0, 1, 2])
    np.testing.assert_array_equal(caus["undetermined"], [5, 4, 3])
    np.testing.assert_array_equal(caus["causal"] + caus["undetermined"] + caus["acausal"], caus["particles"])
    np.testing.assert_allclose(caus["max_inverse_reynolds_shear"], [0.1, 0.2, 0.3])
    ideal = write_output(tmp_path / "i.h5", viscous=False)
    with pytest.raises(AnalysisError, match=r"no snapshot has a 'causality' dataset"):
        causality_summary(ideal)
    ev = evolution(ideal, volume=0.0625)
    np.testing.assert_allclose(ev["tau"], [1.0, 1.5, 2.0])
    assert ev["eps_2"][0] > 0 and ev["eps_p"][0] == 0.0 and ev["mean_vt"][0] == 0.0 and ev["mean_vt"][2] > 0.0
