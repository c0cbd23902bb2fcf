"""sph.sort_particles: the engine reorders the particles along a Morton curve, and every
output keeps the input order. A run with sorting equals the run without it particle by particle
to round-off (the pair sums only add in another order), also with a shuffled input order."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
from hydro_run import engine_settings

BSQ: dict[str, Any] = {
    "dimension": 2,
    "coordinates": "milne",
    "initial_conditions": {"type": "gubser", "tau0": 1.0, "spacing": 0.1, "q": 1.0, "T_hat": 1.2,
                           "mu_over_T": [0.3, 0.2, 0.1], "extent": 2.5, "viscous": True},
    "sph": {"h": 0.2},
    "time": {"tau_end": 1.6},
    "eos": {"type": "conformal", "T0": 1.0, "mu0": [1.0, 1.0, 1.0]},
    "hydro": {
        "charges": ["B", "S", "Q"],
        "shear": {"model": "constant", "eta_over_s": 0.2, "eta_definition": "entropy",
                  "tau_pi_coefficient": 5.0, "second_order": "israel-stewart"},
        "initial": "analytic",
        "regulator": {"max_inverse_reynolds": 5.0},
    },
    "freezeout": {"temperature": 0.2},
}


def _run(cfg_dict: dict[str, Any], sort: bool, shuffle: np.ndarray | None) -> dict[str, Any]:
    from relsph.config import config_from_dict
    from relsph.ic import build_initial_conditions
    from relsph.run import initialise_arguments, make_engine

    d = copy.deepcopy(cfg_dict)
    d["sph"]["sort_particles"] = sort
    cfg = config_from_dict(d)
    state = build_initial_conditions(cfg)
    args = initialise_arguments(cfg, state)
    fields = [np.asarray(state.position), np.asarray(state.u), np.asarray(state.cell_volume), np.asarray(state.values)]
    if shuffle is not None:  # the same particles handed over in another order
        fields = [np.ascontiguousarray(f[shuffle]) for f in fields]
        args = {k: (np.ascontiguousarray(np.asarray(v)[shuffle]) if isinstance(v, np.ndarray) else v)
                for k, v in args.items()}
    sim = make_engine(cfg)
    sim.initialise(fields[0], fields[1], fields[2], state.field, fields[3], **args)
    first = sim.snapshot()
    sim.advance(cfg.time.tau_end)
    return {"first": first, "last": sim.snapshot(), "surface": sim.freezeout_surface(),
            "conservation": sim.conservation(), "id": sim.particle_id(), "steps": sim.steps}


@pytest.mark.parametrize("shuffled", [False, True])
def test_sorted_run_equals_unsorted_run(shuffled: bool) -> None:
    from relsph.config import config_from_dict
    from relsph.ic import build_initial_conditions

    n = len(build_initial_conditions(config_from_dict(BSQ)).values)
    shuffle = np.random.default_rng(7).permutation(n) if shuffled else None
    plain = _run(BSQ, False, shuffle)
    sorted_ = _run(BSQ, True, shuffle)
    # the engine did reorder (its storage order is a permutation, not the identity) ...
    assert np.array_equal(np.sort(sorted_["id"]), np.arange(n)) and not np.array_equal(sorted_["id"], np.arange(n))
    assert np.array_equal(plain["id"], np.arange(n))
    assert plain["steps"] == sorted_["steps"]
    # ... and every output is in the input order, equal to round-off
    for when in ("first", "last"):
        a, b = plain[when], sorted_[when]
        assert set(a) == set(b)
        for name in a:
            np.testing.assert_allclose(b[name], a[name], rtol=1e-10, atol=1e-12, err_msg=f"{when} {name}")
    sa, sb = plain["surface"], sorted_["surface"]
    assert len(sa["temperature"]) > 100  # the outer particles crossed T = 0.2 GeV
    for name in sa:  # the same elements in the same order
        np.testing.assert_allclose(sb[name], sa[name], rtol=1e-9, atol=1e-12, err_msg=f"surface {name}")
    ca, cb = plain["conservation"], sorted_["conservation"]
    for key in ("energy", "entropy", "longitudinal_work"):
        assert cb[key] == pytest.approx(ca[key], rel=1e-12)
    np.testing.assert_allclose(cb["charges"], ca["charges"], rtol=1e-12)


def test_sorted_errors_name_the_input_particle() -> None:
    """An engine message names a particle by its input index, not by its storage place."""
    from relsph import _core

    s = engine_settings(dimension=2, coordinates="cartesian", tau0=0.0, sph={"h": 0.2, "sort_particles": True})
    g = np.arange(-5, 6) * 0.1
    X, Y = (m.ravel() for m in np.meshgrid(g, g, indexing="ij"))
    e = np.ones(X.size)
    e[37] = -1.0
    sim = _core.Simulation(s)
    with pytest.raises(_core.EngineError, match="particle 37 "):
        sim.initialise(np.c_[X, Y], np.zeros((X.size, 2)), np.full(X.size, 0.01), "energy_density", e)
