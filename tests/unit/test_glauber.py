"""The built-in Monte-Carlo Glauber generator (relsph.ic.glauber): closed forms of the model
(arXiv:1412.4708, Eqs. (5), (9)-(11)), published Glauber numbers, TRENTo's file layout."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from relsph.ic.glauber import (
    NUCLEI,
    GlauberError,
    GlauberParameters,
    centrality_cuts,
    collision_probability,
    cross_section_parameter,
    event_seed,
    generate_event,
    generate_events,
    grid_centres,
    nucleon_thickness,
    reduced_thickness,
    sample_nucleus,
    write_events,
)


@pytest.mark.parametrize("sigma, width", [(7.0, 0.5), (4.23, 0.6), (6.4, 0.4)])
def test_cross_section_parameter_reproduces_sigma_nn(sigma: float, width: float) -> None:
    """∫ 2π d P(d) dd = σ_NN with P(d) = 1 - exp(-σ_gg T_pp(d))."""
    sgg = cross_section_parameter(sigma, width)
    total, _ = quad(lambda d: 2 * math.pi * d * collision_probability(d, sgg, width), 0, 20 * width, limit=200)
    assert abs(total - sigma) < 1e-9 * sigma
    # and a head-on pair collides with probability 1 - exp(-sgg/(4 pi w^2))
    assert collision_probability(0.0, sgg, width) == pytest.approx(-math.expm1(-sgg / (4 * math.pi * width**2)))


def test_single_nucleon_thickness_integral_and_profile() -> None:
    """T_p(r) = exp(-r^2/(2w^2))/(2π w^2): its integral on TRENTo's grid is the weight and the
    profile is the closed form at every cell centre."""
    w, step = 0.5, 0.1
    xs = grid_centres(5.0, step)
    assert xs.size == 100 and xs[0] == pytest.approx(-4.95)
    centre = np.array([[0.33, -0.71]])
    T = nucleon_thickness(xs, xs, centre, np.array([1.7]), w)
    assert step * step * T.sum() == pytest.approx(1.7, rel=1e-9)
    X, Y = np.meshgrid(xs, xs)  # T[iy, ix]
    exact = 1.7 * np.exp(-((X - 0.33) ** 2 + (Y + 0.71) ** 2) / (2 * w * w)) / (2 * math.pi * w * w)
    np.testing.assert_allclose(T, exact, rtol=1e-12, atol=1e-300)


def test_reduced_thickness_generalised_mean() -> None:
    TA = np.array([0.0, 1.0, 2.0, 4.0])
    TB = np.array([3.0, 1.0, 8.0, 1.0])
    np.testing.assert_allclose(reduced_thickness(TA, TB, 0.0), np.sqrt(TA * TB))
    np.testing.assert_allclose(reduced_thickness(TA, TB, 1.0), 0.5 * (TA + TB))
    harmonic = np.where(TA * TB > 0, 2 * TA * TB / np.where(TA + TB > 0, TA + TB, 1), 0.0)
    np.testing.assert_allclose(reduced_thickness(TA, TB, -1.0), harmonic)


def test_woods_saxon_nucleus_and_minimum_distance() -> None:
    rng = np.random.default_rng(5)
    A, R, a = NUCLEI["Pb"]
    r = np.concatenate([np.linalg.norm(sample_nucleus(rng, "Pb"), axis=1) for _ in range(20)])
    rho = lambda x: x * x / (1 + math.exp((x - R) / a))  # noqa: E731
    mean = quad(lambda x: x * rho(x), 0, R + 10 * a)[0] / quad(rho, 0, R + 10 * a)[0]
    assert abs(r.mean() - mean) < 4 * r.std() / math.sqrt(r.size)  # about 0.6 % here
    p = sample_nucleus(rng, "Pb", min_dist=1.0)
    d = np.linalg.norm(p[:, None] - p[None], axis=2)[np.triu_indices(A, 1)]
    assert p.shape == (A, 3) and d.min() >= 1.0


def complex_e2(ev) -> complex:  # ε2 e^{2iΦ} about the centroid, from the stored grid
    xs = grid_centres(10.0, 0.2)
    X, Y = np.meshgrid(xs, xs)
    t = ev.grid
    z = (X - np.sum(t * X) / t.sum()) + 1j * (Y - np.sum(t * Y) / t.sum())
    return complex(np.sum(t * z**2) / np.sum(t * abs(z) ** 2))


@pytest.mark.slow
def test_head_on_collisions_are_symmetric_and_eccentricity_rises_with_b() -> None:
    """b = 0: no preferred direction, <ε2 e^{2iΦ}> ≈ 0; at b > 0 the overlap is elongated along
    y (Re ε2 e^{2iΦ} < 0) and |ε2| grows with b."""
    params = {b: GlauberParameters(b_min=b, b_max=b, fluctuation=100.0) for b in (0.0, 6.0, 10.0)}
    e2 = {b: [complex_e2(generate_event(p, event_seed(7, k))) for k in range(30)] for b, p in params.items()}
    # the complex mean cancels (random orientation), unlike its magnitude
    assert abs(np.mean(e2[0.0])) < 0.5 * np.mean(np.abs(e2[0.0]))
    assert np.mean(np.abs(e2[0.0])) < 0.1
    assert np.mean(np.real(e2[6.0])) < -0.15 and np.mean(np.real(e2[10.0])) < np.mean(np.real(e2[6.0]))
    for b in (0.0, 10.0):  # the overlap region is centred on the grid
        ev = generate_event(params[b], event_seed(7, 0))
        xs = grid_centres(10.0, 0.2)
        assert abs(np.sum(ev.grid.sum(axis=0) * xs) / ev.grid.sum()) < 0.5


@pytest.mark.slow
def test_participants_match_published_glauber() -> None:
    """0-5 % Pb+Pb at 2.76 TeV (σ_NN = 6.4 fm^2, b in 0-3.5 fm): <Npart> = 382.7 ± 3.0 in the
    ALICE Glauber calculation with a sharp b cut (PRC 88 (2013) 044909); 100 events here."""
    p = GlauberParameters(cross_section=6.4, b_max=3.5)
    npart = [generate_event(p, event_seed(3, k)).npart for k in range(100)]
    assert abs(np.mean(npart) - 382.7) < 0.02 * 382.7
    head_on = GlauberParameters(cross_section=7.0, b_max=0.0)
    n0 = np.mean([generate_event(head_on, event_seed(4, k)).npart for k in range(20)])
    assert 0.95 * 416 < n0 < 416


def test_events_file_is_read_by_the_trento_reader(tmp_path: Path) -> None:
    from relsph.analysis import eccentricities
    from relsph.ic.trento import from_trento, read_trento

    params = GlauberParameters(grid_max=8.0, grid_step=0.25, normalisation=12.0)
    events, meta = generate_events(params, 3, seed=11)
    path = write_events(tmp_path / "pbpb.h5", events, params, meta)
    for k, ev in enumerate(events):
        stored = read_trento(path, k)
        np.testing.assert_array_equal(stored.grid, ev.grid)
        assert stored.properties["npart"] == ev.npart and stored.properties["seed"] == ev.seed
        again = generate_event(params, stored.properties["seed"])  # alone, from the recorded seed
        np.testing.assert_array_equal(again.grid, ev.grid)
        state = from_trento(path, k, grid_spacing=0.25, normalisation=1.0, energy_cutoff=0.0)
        assert abs(np.sum(state.values * state.cell_volume) / ev.mult - 1) < 1e-12
        snap = {"position": state.position, "u": state.u, "entropy_density": state.values}
        ecc = eccentricities(snap, n=(2, 3), weight="entropy", volume=state.cell_volume)
        for n in (2, 3):
            assert abs(abs(ecc[n]) - stored.properties[f"e{n}"]) < 1e-10


def test_centrality_class_by_total_entropy() -> None:
    params = GlauberParameters(grid_max=9.0, grid_step=0.3)
    events, meta = generate_events(params, 4, seed=2, centrality=(0.0, 10.0), calibration=60)
    assert len(events) == 4 and meta["trials"] >= 4
    assert all(ev.mult >= meta["mult_min"] for ev in events)
    assert all(0.0 <= ev.centrality < 10.0 for ev in events)
    lo, hi = centrality_cuts(np.arange(100.0), 10.0, 20.0)
    assert hi == pytest.approx(89.1) and lo == pytest.approx(79.2)


def test_bad_parameters() -> None:
    with pytest.raises(GlauberError, match="unknown nucleus 'Xx'"):
        GlauberParameters(projectile="Xx")
    with pytest.raises(GlauberError, match="nucleon_width must be > 0"):
        GlauberParameters(nucleon_width=0.0)
    with pytest.raises(GlauberError, match="unknown parameter 'sigma'"):
        GlauberParameters.from_dict({"sigma": 7.0})


def test_generate_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from relsph.cli import main
    from relsph.ic.trento import read_trento

    out = tmp_path / "g.h5"
    assert main(["generate", "--events", "2", "--out", str(out), "--seed", "9", "--generator", "grid_max=6",
                 "--generator", "b_max=4"]) == 0  # fmt: skip
    ev = read_trento(out, 1)
    assert ev.grid.shape == (60, 60) and ev.properties["b"] <= 4.0
    assert ev.properties["seed"] == event_seed(9, 1)
    assert main(["generate", "--events", "2", "--out", str(out), "--generator", "width=1"]) == 2
    assert capsys.readouterr().err.strip().startswith("relsph: generate: unknown parameter 'width'")
