"""``_core.neighbour_list`` against a brute-force numpy search (every pair, every geometry)."""

from __future__ import annotations

import numpy as np
import pytest

from relsph import _core

H, H_ETA = 0.2, 0.07


def brute_force(position: np.ndarray, coordinates: str, skin: float) -> list[set[int]]:
    """j != i inside the kernel support (radius 2h, or 2h_eta on the eta axis) times (1 + skin).

    Isotropic geometries: |dx| / h < 2 (1 + skin). Milne (3+1)D, factorised kernel: the support
    is a cylinder, |dx_perp| / h < 2 (1 + skin) and |deta| / h_eta < 2 (1 + skin).
    """
    n, dimension = position.shape
    radius = 2.0 * (1.0 + skin)
    dx = position[:, None, :] - position[None, :, :]
    if coordinates == "milne" and dimension == 3:
        inside = (np.hypot(dx[..., 0], dx[..., 1]) / H < radius) & (np.abs(dx[..., 2]) / H_ETA < radius)
    else:
        h = H_ETA if (coordinates == "milne" and dimension == 1) else H
        inside = np.linalg.norm(dx, axis=2) / h < radius
    np.fill_diagonal(inside, False)
    return [set(np.flatnonzero(row).tolist()) for row in inside]


def engine(position: np.ndarray, coordinates: str, skin: float) -> list[set[int]]:
    offsets, indices = _core.neighbour_list(position, H, H_ETA, coordinates, skin)
    n = position.shape[0]
    assert offsets.shape == (n + 1,) and offsets[0] == 0 and offsets[-1] == indices.size
    assert np.all(np.diff(offsets) >= 0)
    lists = [indices[offsets[i] : offsets[i + 1]] for i in range(n)]
    for i, row in enumerate(lists):
        assert len(set(row.tolist())) == row.size, f"particle {i} lists a neighbour twice"
    return [set(row.tolist()) for row in lists]


def random_set(coordinates: str, dimension: int, n: int, seed: int) -> np.ndarray:
    """Random particles in a box a few supports wide, clustered in one corner (uneven cells)."""
    rng = np.random.default_rng(seed)
    scales = np.array([H_ETA if (coordinates == "milne" and (k == 2 or dimension == 1)) else H
                       for k in range(dimension)])
    box = rng.uniform(0.0, 8.0, size=(n, dimension)) * scales
    cluster = rng.normal(1.0, 0.3, size=(n // 4, dimension)) * scales
    return np.concatenate([box, cluster]) - 3.0 * scales


CASES = [("cartesian", 1), ("cartesian", 2), ("cartesian", 3), ("milne", 1), ("milne", 2), ("milne", 3)]


@pytest.mark.parametrize("skin", [0.0, 0.25])
@pytest.mark.parametrize("coordinates, dimension", CASES, ids=[f"{c}-{d}d" for c, d in CASES])
def test_random_sets_match_brute_force(coordinates: str, dimension: int, skin: float) -> None:
    position = random_set(coordinates, dimension, 400, seed=dimension + (10 if coordinates == "milne" else 0))
    expected = brute_force(position, coordinates, skin)
    got = engine(position, coordinates, skin)
    assert sum(map(len, expected)) > 5 * len(expected)  # a meaningful number of pairs
    for i, (e, g) in enumerate(zip(expected, got)):
        assert g == e, f"particle {i}: missing {sorted(e - g)[:5]}, extra {sorted(g - e)[:5]}"


def test_milne_3d_strongly_anisotropic_lattice_corners() -> None:
    # Lattice spacing 0.9 h in x, y and 0.9 h_eta in eta: the pair (dx, dy, deta) =
    # (1.8 h, 0, 1.8 h_eta) lies in the cylinder's corner, outside any ellipsoid of the same axes.
    ax = np.arange(-3, 4) * 0.9 * H
    eta = np.arange(-3, 4) * 0.9 * H_ETA
    mesh = np.meshgrid(ax, ax, eta, indexing="ij")
    position = np.stack([m.ravel() for m in mesh], axis=1)
    expected = brute_force(position, "milne", 0.0)
    assert engine(position, "milne", 0.0) == expected
    # and the list is consistent with the kernel: every pair with W > 0 is listed
    W = _core.kernel_value((position[:, None, :] - position[None, :, :]).reshape(-1, 3), H, H_ETA, "milne")
    w_pairs = W.reshape(len(position), len(position)) > 0.0
    np.fill_diagonal(w_pairs, False)
    assert [set(np.flatnonzero(r).tolist()) for r in w_pairs] == expected


def test_degenerate_sets() -> None:
    # all particles on one point: everyone neighbours everyone
    same = np.zeros((7, 2))
    assert engine(same, "cartesian", 0.0) == [set(range(7)) - {i} for i in range(7)]
    # far apart: nobody has a neighbour; a single particle works
    far = np.arange(5, dtype=float)[:, None] * 10.0
    assert engine(far, "cartesian", 0.1) == [set()] * 5
    assert engine(np.zeros((1, 3)), "milne", 0.0) == [set()]
    # long thin (1+1)D Milne chain spanning many cells
    chain = np.linspace(-4.0, 4.0, 3001)[:, None]
    assert engine(chain, "milne", 0.1) == brute_force(chain, "milne", 0.1)
