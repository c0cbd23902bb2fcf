"""Nonlinear causality classifier (docs/physics.md §7, docs/causality.md) via ``_core``.

Besides hand-made states with numbers worked out by hand, the classifier is checked against an
independent reference written here: the characteristic speeds of the shear + bulk equations
(DNMR signs, no vorticity term), i.e. the eigenvalues v of (A^0)^-1 n.A of the principal symbol
linearised in the local rest frame, for wave direction n. Variables: e, u^1..3, Pi and the five
independent pi^{ij} (pi^33 = -pi^11 - pi^22; pi^{0i} = pi^{ij} u^j from transversality).
"""

from __future__ import annotations

import numpy as np
import pytest

from relsph import _core

CAUSAL, UNDETERMINED, ACAUSAL = 0, 1, 2
NEC = ("4a", "4b", "4c", "4d", "4e", "4f")
SUF = ("5a", "5b", "5c", "5d", "5e", "5f", "5g", "5h")
COEFFS = ("eta", "zeta", "tau_pi", "tau_Pi", "delta_pipi", "tau_pipi", "lambda_piPi", "delta_PiPi", "lambda_Pipi")

# Reference equilibrium: w = e + P = 4, conformal c_s^2 = 1/3, eta = 0.4, tau_pi = 5 eta/w = 0.5,
# 14-moment ratios delta_pipi = 4/3 tau_pi, tau_pipi = 10/7 tau_pi, lambda_piPi = 6/5 tau_pi, no bulk.
# Shear speed^2 eta/(tau_pi w) = 0.2, sound speed^2 1/3 + (4/3) 0.2 = 0.6.
BASE = dict(e=3.0, P=1.0, cs2=1.0 / 3.0, Pi=0.0, Lambda=(0.0, 0.0, 0.0), eta=0.4, zeta=0.0, tau_pi=0.5,
            tau_Pi=1.0, delta_pipi=2.0 / 3.0, tau_pipi=5.0 / 7.0, lambda_piPi=0.6, delta_PiPi=0.0, lambda_Pipi=0.0)
TINY = (-4e-3, 1.5e-3, 2.5e-3)  # |Lambda|/w ~ 1e-3


def state(**changes) -> dict:
    s = dict(BASE)
    s.update(changes)
    return s


def report(s: dict) -> dict:
    return _core.causality_report(**s)


def classify(s: dict):
    return _core.classify_causality(**s)


def failing(rep: dict) -> list[str]:
    return [lab for lab, ok in zip(NEC, rep["necessary"]) if not ok] + [
        lab for lab, ok in zip(SUF, rep["sufficient"]) if not ok
    ]


# ---------------------------------------------------------------- independent reference
_PIDX = [(0, 0), (1, 1), (0, 1), (0, 2), (1, 2)]


def _unit_pi(k: int) -> np.ndarray:
    m = np.zeros((3, 3))
    a, b = _PIDX[k]
    m[a, b] = m[b, a] = 1.0
    if k < 2:
        m[2, 2] = -1.0
    return m


def principal_symbol(s: dict, n) -> tuple[np.ndarray, np.ndarray]:
    """(A^0, n.A) for d/dt U = ... with U = (e, u^1..3, Pi, pi^11, pi^22, pi^12, pi^13, pi^23)."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    L = np.diag(np.asarray(s["Lambda"], float))
    wt = s["e"] + s["P"] + s["Pi"]
    W = wt * np.eye(3) + L  # T^{0i} = (w~ delta_ij + pi_ij) u^j
    A0, An = np.zeros((10, 10)), np.zeros((10, 10))
    A0[0, 0] = 1.0
    An[0, 1:4] = n @ W
    A0[1:4, 1:4] = W
    for j in range(3):
        An[1 + j, 0] = n[j] * s["cs2"]
        An[1 + j, 4] = n[j]
        for k in range(5):
            An[1 + j, 5 + k] = (n @ _unit_pi(k))[j]
    A0[4, 4] = s["tau_Pi"]
    for k in range(5):
        A0[5 + k, 5 + k] = s["tau_pi"]
    for j in range(3):
        du = np.eye(3)[j]
        S = 0.5 * (np.outer(n, du) + np.outer(du, n)) - n[j] / 3.0 * np.eye(3)  # -sigma (metric -+++ ... -)
        An[4, 1 + j] = (s["zeta"] + s["delta_PiPi"] * s["Pi"]) * n[j] + s["lambda_Pipi"] * np.trace(L @ S)
        T = ((2 * s["eta"] + s["lambda_piPi"] * s["Pi"]) * S + s["delta_pipi"] * L * n[j]
             + s["tau_pipi"] * (0.5 * (L @ S + S @ L) - np.trace(L @ S) / 3.0 * np.eye(3)))
        for k, (a, b) in enumerate(_PIDX):
            An[5 + k, 1 + j] = T[a, b]
    return A0, An


def speeds(s: dict, n) -> tuple[np.ndarray, np.ndarray]:
    A0, An = principal_symbol(s, n)
    return np.linalg.eig(np.linalg.solve(A0, An))


def max_speed2(s: dict, directions) -> tuple[float, float]:
    """(max Re v^2, max |Im v|) over the given directions."""
    worst, imag = 0.0, 0.0
    for n in directions:
        v = speeds(s, n)[0]
        worst = max(worst, float(np.max(v.real**2)))
        imag = max(imag, float(np.max(np.abs(v.imag))))
    return worst, imag


def directions(m: int, seed: int) -> np.ndarray:
    v = np.random.default_rng(seed).normal(size=(m, 3))
    return np.vstack([np.eye(3), v / np.linalg.norm(v, axis=1)[:, None]])


def random_states(n: int, seed: int, spread: float = 0.6) -> dict:
    """n random states with w = 1 (e = 0.75, P = 0.25), traceless Lambda, coefficients >= 0."""
    rng = np.random.default_rng(seed)
    l2 = rng.uniform(-spread, spread, (n, 2))
    lam = np.sort(np.column_stack([l2, -l2.sum(axis=1)]), axis=1)
    return dict(e=np.full(n, 0.75), P=np.full(n, 0.25), cs2=rng.uniform(0.0, 1.0 / 3.0, n),
                Pi=rng.uniform(-0.3, 0.3, n), Lambda=lam, eta=rng.uniform(0.0, 0.5, n),
                zeta=rng.uniform(0.0, 0.3, n), tau_pi=rng.uniform(0.5, 2.0, n), tau_Pi=rng.uniform(0.5, 2.0, n),
                delta_pipi=rng.uniform(0.0, 2.0, n), tau_pipi=rng.uniform(0.0, 3.0, n),
                lambda_piPi=rng.uniform(0.0, 2.0, n), delta_PiPi=rng.uniform(0.0, 1.0, n),
                lambda_Pipi=rng.uniform(0.0, 1.0, n))


def row(batch: dict, i: int) -> dict:
    return {k: (tuple(v[i]) if k == "Lambda" else float(v[i])) for k, v in batch.items()}


# ---------------------------------------------------------------- hand-made states
def test_near_equilibrium_state_is_causal_with_hand_computed_margins():
    rep = report(state(Lambda=TINY))
    assert rep["class"] == CAUSAL and rep["valid"] and failing(rep) == []
    # Lambda = 0 values (hand-computed): (4d) w - eta/tau_pi = 4 - 0.8; (4f) w (1 - 0.6) = 1.6;
    # (4e) w * 0.6 = 2.4; (5e) = (4f); (5h) 2 eta/(3 tau_pi) + w (cs2 - 1/3) = 0.5333.
    eq = report(state())
    assert eq["class"] == CAUSAL
    assert eq["necessary_margin"][3] == pytest.approx(3.2, rel=1e-14)
    assert eq["necessary_margin"][4] == pytest.approx(2.4, rel=1e-14)
    assert eq["necessary_margin"][5] == pytest.approx(1.6, rel=1e-14)
    assert eq["sufficient_margin"][4] == pytest.approx(1.6, rel=1e-14)
    assert eq["sufficient_margin"][7] == pytest.approx(1.6 / 3.0, rel=1e-13)
    assert eq["sufficient_margin"][3] == pytest.approx(1.0 / 3.0 - 10.0 / 84.0, rel=1e-14)  # B
    # the tiny anisotropy moves the margins by O(1e-3) only
    assert np.allclose(rep["necessary_margin"], eq["necessary_margin"], atol=2e-2)


def test_small_tau_pi_violates_the_linear_sound_condition():
    # tau_pi = eta/(0.6 w): (4/3) eta/(tau_pi w) + c_s^2 = 0.8 + 1/3 = 1.1333 > 1
    s = state(tau_pi=0.4 / 2.4, delta_pipi=4 / 3 * 0.4 / 2.4, tau_pipi=10 / 7 * 0.4 / 2.4, lambda_piPi=1.2 * 0.4 / 2.4)
    rep = report(s)
    assert rep["class"] == ACAUSAL
    assert [lab for lab, ok in zip(NEC, rep["necessary"]) if not ok] == ["4f"]
    assert rep["necessary_margin"][5] == pytest.approx(4.0 * (1.0 - 0.8 - 1.0 / 3.0), rel=1e-13)  # -0.5333
    # the independent characteristic speeds agree: sound speed^2 1.1333 along every axis
    v = speeds(s, [1.0, 0.0, 0.0])[0]
    assert np.max(v.real**2) == pytest.approx(0.8 + 1.0 / 3.0, rel=1e-12)


def test_large_negative_lambda1_violates_4a():
    # 2 eta + lambda_piPi Pi - (tau_pipi/2)|Lambda_1| = 0.8 - (5/14) 2.4 = -0.05714
    rep = report(state(Lambda=(-2.4, 1.0, 1.4)))
    assert rep["class"] == ACAUSAL and not rep["necessary"][0]
    assert rep["necessary_margin"][0] == pytest.approx(0.8 - 5.0 / 14.0 * 2.4, rel=1e-13)


def test_large_negative_bulk_pressure_gives_negative_effective_shear_viscosity():
    # G = (2 eta + lambda_piPi Pi)/(2 tau_pi) = (0.8 - 0.6*2)/1 = -0.4 < 0: (4a) and (4c) fail
    rep = report(state(Pi=-2.0))
    assert rep["class"] == ACAUSAL
    assert not rep["necessary"][0] and not rep["necessary"][2]
    assert rep["necessary_margin"][2] == pytest.approx(-0.4, rel=1e-13)
    # same Pi without the lambda_piPi coupling is harmless for the shear sector
    assert report(state(Pi=-2.0, lambda_piPi=0.0))["necessary"][2]


def test_large_positive_bulk_pressure_makes_sound_superluminal():
    # bulk on: zeta/tau_Pi = 0.2, delta_PiPi/tau_Pi = 2/3; Pi = 1.5, w~ = 5.5:
    # K = 4 eta/(3 tau_pi) + (zeta + delta_PiPi Pi)/tau_Pi = 1.0667 + 1.2 = 2.2667, (4f) = 5.5 * 2/3 - 2.2667
    s = state(Pi=1.5, zeta=0.2, tau_Pi=1.0, delta_PiPi=2.0 / 3.0, lambda_piPi=0.0)
    assert report(s)["necessary_margin"][5] == pytest.approx(5.5 * 2 / 3 - (1.6 / 1.5 + 1.2), rel=1e-13)
    s["Pi"] = 9.0  # w~ = 13, K = 1.0667 + 6.2 -> (4f) = 8.6667 - 7.2667 > 0 still; raise delta_PiPi
    s["delta_PiPi"] = 1.0
    rep = report(s)
    assert rep["class"] == ACAUSAL and not rep["necessary"][5]
    assert rep["necessary_margin"][5] == pytest.approx(13.0 * 2 / 3 - (1.6 / 1.5 + 9.2), rel=1e-13)


def test_undetermined_state_violating_only_5h_is_in_fact_causal():
    # c_s^2 = 0.15: all necessary hold, (5h) needs 2 eta/(3 tau_pi) + zeta/tau_Pi >= w (1/3 - c_s^2),
    # 0.5333 >= 0.7333 fails. The state is nevertheless causal (the sufficient set is not sharp).
    s = state(cs2=0.15, Lambda=TINY)
    rep = report(s)
    assert rep["class"] == UNDETERMINED and failing(rep) == ["5h"]
    assert report(state(cs2=0.15))["sufficient_margin"][7] == pytest.approx(1.6 / 3 - 4 * (1 / 3 - 0.15), rel=1e-12)
    worst, imag = max_speed2(s, directions(200, seed=1))
    assert worst < 0.5 and imag < 1e-9  # sound^2 = 0.15 + 0.2667 = 0.4167


def test_undetermined_state_violating_only_5c():
    rep = report(state(delta_pipi=0.1, Lambda=TINY))  # tau_pipi = 0.714 > 6 * 0.1
    assert rep["class"] == UNDETERMINED and failing(rep) == ["5c"]
    assert rep["sufficient_margin"][2] == pytest.approx(0.6 - 5.0 / 7.0, rel=1e-13)


def test_lambda_order_does_not_matter():
    a = report(state(Lambda=(0.3, -0.5, 0.2)))
    b = report(state(Lambda=(-0.5, 0.2, 0.3)))
    for k in ("necessary_margin", "sufficient_margin", "necessary", "sufficient"):
        assert np.array_equal(a[k], b[k])


# ---------------------------------------------------------------- linear limit
@pytest.mark.parametrize("zeta,tau_Pi", [(0.0, 1.0), (0.3, 0.5)])
def test_linear_limit_reproduces_the_linear_conditions(zeta, tau_Pi):
    """Lambda = Pi = 0, c_s^2 = 1/3: (4f) = (5e) = w (1 - cs2) - 4 eta/(3 tau_pi) - zeta/tau_Pi and
    (4d) = (5a) = w - eta/tau_pi; the class is exactly Causal iff the linear conditions hold."""
    w, eta = 4.0, 0.4
    tau_star = (4.0 / 3.0) * eta / (w * (2.0 / 3.0) - zeta / tau_Pi)  # sound speed exactly 1
    for tau_pi in np.linspace(0.5 * tau_star, 2.0 * tau_star, 31):
        s = state(tau_pi=tau_pi, delta_pipi=4 / 3 * tau_pi, tau_pipi=10 / 7 * tau_pi, lambda_piPi=1.2 * tau_pi,
                  zeta=zeta, tau_Pi=tau_Pi, delta_PiPi=2 / 3 * tau_Pi)
        rep = report(s)
        lin_sound = w * (2.0 / 3.0) - 4.0 * eta / (3.0 * tau_pi) - zeta / tau_Pi
        assert rep["necessary_margin"][5] == pytest.approx(lin_sound, abs=1e-12)
        assert rep["sufficient_margin"][4] == pytest.approx(lin_sound, abs=1e-12)
        assert rep["necessary_margin"][3] == pytest.approx(w - eta / tau_pi, abs=1e-12)
        assert rep["sufficient_margin"][0] == pytest.approx(w - eta / tau_pi, abs=1e-12)
        causal_linear = (4.0 / 3.0) * eta / (tau_pi * w) + zeta / (tau_Pi * w) + 1.0 / 3.0 <= 1.0
        assert rep["class"] == (CAUSAL if causal_linear else ACAUSAL)


def test_shear_channel_linear_condition():
    # (4d) at Lambda = Pi = 0 is the transverse condition eta/(tau_pi w) <= 1; with c_s^2 = 0 the sound
    # condition (4/3) eta/(tau_pi w) <= 1 fails first, so use tau_pipi = 0 and look at the margin only.
    s = state(tau_pi=0.09, cs2=0.0)
    assert report(s)["necessary_margin"][3] == pytest.approx(4.0 - 0.4 / 0.09, rel=1e-13)
    assert not report(s)["necessary"][3]


# ---------------------------------------------------------------- invariance
SCALE_STATES = [state(Lambda=TINY), state(cs2=0.15, Lambda=TINY), state(Lambda=(-2.4, 1.0, 1.4)),
                state(Lambda=(-0.6, 0.2, 0.4), Pi=-0.3, zeta=0.1, delta_PiPi=0.2, lambda_Pipi=0.3)]
# degree of each margin in the energy scale s and in the time scale t
NEC_DEG_E, SUF_DEG_E = [1, 1, 1, 1, 1, 1], [1, 1, 0, 0, 1, 1, 2, 1]
NEC_DEG_T, SUF_DEG_T = [1, 0, 0, 0, 0, 0], [0, 1, 1, 0, 0, 0, 0, 0]


@pytest.mark.parametrize("i", range(len(SCALE_STATES)))
def test_energy_rescaling_keeps_the_class(i):
    s0 = SCALE_STATES[i]
    f = 8.0  # power of two: the rescaled margins are exact
    s1 = dict(s0, e=f * s0["e"], P=f * s0["P"], Pi=f * s0["Pi"], Lambda=tuple(f * x for x in s0["Lambda"]),
              eta=f * s0["eta"], zeta=f * s0["zeta"])
    r0, r1 = report(s0), report(s1)
    assert r0["class"] == r1["class"]
    assert np.array_equal(r0["necessary"], r1["necessary"]) and np.array_equal(r0["sufficient"], r1["sufficient"])
    assert np.allclose(r1["necessary_margin"], r0["necessary_margin"] * f ** np.array(NEC_DEG_E), rtol=1e-13)
    assert np.allclose(r1["sufficient_margin"], r0["sufficient_margin"] * f ** np.array(SUF_DEG_E), rtol=1e-13)


@pytest.mark.parametrize("i", range(len(SCALE_STATES)))
def test_time_rescaling_keeps_the_class(i):
    s0 = SCALE_STATES[i]
    f = 4.0  # all relaxation times and second-order coefficients, and eta, zeta (eta/tau_pi fixed)
    s1 = dict(s0, **{k: f * s0[k] for k in COEFFS})
    r0, r1 = report(s0), report(s1)
    assert r0["class"] == r1["class"]
    assert np.allclose(r1["necessary_margin"], r0["necessary_margin"] * f ** np.array(NEC_DEG_T), rtol=1e-13)
    assert np.allclose(r1["sufficient_margin"], r0["sufficient_margin"] * f ** np.array(SUF_DEG_T), rtol=1e-13)


# ---------------------------------------------------------------- against the characteristic speeds
def _sorted_axis_modes(s: dict, d: int) -> dict:
    """Speeds^2 along principal axis d, labelled by the velocity component they move."""
    v, vec = speeds(s, np.eye(3)[d])
    out = {}
    for k in np.argsort(-v.real):
        if v[k].real <= 1e-9:
            break
        comp = int(np.argmax(np.abs(vec[1:4, k])))
        out.setdefault(comp, float(v[k].real ** 2))
    return out


def test_necessary_margins_are_the_principal_axis_characteristic_speeds():
    """(4e)/(4f): (w~+L_d) v_d^2 >= 0 and (w~+L_d)(1 - v_d^2) >= 0 for the longitudinal mode along d;
    (4c)/(4d): the same for the transverse mode along d polarised along a (min over a != d)."""
    batch = random_states(40, seed=11, spread=0.4)
    rep = _core.causality_report(**batch)
    compared = 0
    for i in range(40):
        s = row(batch, i)
        lam, wt = np.sort(s["Lambda"]), s["e"] + s["P"] + s["Pi"]
        s["Lambda"] = tuple(lam)
        m4c, m4d, m4e, m4f = np.inf, np.inf, np.inf, np.inf
        for d in range(3):
            modes = _sorted_axis_modes(s, d)
            if len(modes) < 3:  # a squared speed <= 0: check the sign of the margins instead
                break
            m4e = min(m4e, (wt + lam[d]) * modes[d])
            m4f = min(m4f, (wt + lam[d]) * (1 - modes[d]))
            for a in range(3):
                if a != d:
                    m4c = min(m4c, (wt + lam[a]) * modes[a])
                    m4d = min(m4d, (wt + lam[a]) * (1 - modes[a]))
        else:
            got = rep["necessary_margin"][i]
            assert got[2] == pytest.approx(m4c, abs=1e-10) and got[3] == pytest.approx(m4d, abs=1e-10)
            assert got[4] == pytest.approx(m4e, abs=1e-10) and got[5] == pytest.approx(m4f, abs=1e-10)
            compared += 1
            continue
        assert not (rep["necessary"][i][2] and rep["necessary"][i][4])
    assert compared == 20  # the other 20 draws have a squared speed <= 0 along some axis


def test_causal_class_implies_subluminal_real_speeds_in_all_sampled_directions():
    batch = random_states(2000, seed=3, spread=0.2)
    cls = _core.classify_causality(**batch)
    causal = np.flatnonzero(cls == CAUSAL)
    assert len(causal) >= 40  # this draw: 52 causal, 1059 undetermined, 889 acausal
    dirs = directions(60, seed=4)
    worst = 0.0
    for i in causal:
        v2, imag = max_speed2(row(batch, i), dirs)
        assert imag < 1e-8
        worst = max(worst, v2)
    assert worst < 1.0


def test_violated_sound_or_transverse_condition_shows_a_superluminal_axis_speed():
    batch = random_states(3000, seed=8, spread=0.3)
    rep = _core.causality_report(**batch)
    nec = rep["necessary"]
    picked = np.flatnonzero(nec[:, 0] & nec[:, 1] & nec[:, 2] & nec[:, 4] & ~(nec[:, 3] & nec[:, 5]))
    assert len(picked) >= 10
    for i in picked[:30]:
        v2, _ = max_speed2(row(batch, i), np.eye(3))
        assert v2 > 1.0


# ---------------------------------------------------------------- absent sectors, invalid input
def test_absent_bulk_sector_with_zero_tau_Pi():
    a = report(state(Lambda=TINY, tau_Pi=1.0))
    b = report(state(Lambda=TINY, tau_Pi=0.0))
    assert b["valid"] and b["bulk_absent"] and b["class"] == a["class"] == CAUSAL
    assert np.array_equal(a["necessary_margin"], b["necessary_margin"])
    assert np.array_equal(a["sufficient_margin"], b["sufficient_margin"])


def test_tau_pipi_zero():
    rep = report(state(Lambda=(-0.1, 0.04, 0.06), tau_pipi=0.0))
    assert rep["valid"] and rep["class"] == CAUSAL and failing(rep) == []
    assert rep["necessary_margin"][0] == pytest.approx(0.8, rel=1e-14)  # 2 eta
    assert rep["sufficient_margin"][2] == pytest.approx(4.0, rel=1e-14)  # 6 delta_pipi


def test_bulk_only_and_ideal_fluid_use_the_exact_reduction():
    shear_off = dict(eta=0.0, tau_pi=0.0, delta_pipi=0.0, tau_pipi=0.0, lambda_piPi=0.0)
    # bulk-only: speed^2 = cs2 + (zeta + delta_PiPi Pi)/(tau_Pi w~) = 1/3 + (0.5 + 0.2)/(1.0 * 4.5) = 0.4889
    s = state(Pi=0.5, zeta=0.5, tau_Pi=1.0, delta_PiPi=0.4, **shear_off)
    rep = report(s)
    assert rep["shear_absent"] and rep["class"] == CAUSAL and not rep["sufficient"][1]  # (5b) alone would say 1
    assert rep["necessary_margin"][5] == pytest.approx(4.5 * (2 / 3) - 0.7, rel=1e-13)
    v2, imag = max_speed2(dict(s, tau_pi=1.0), directions(20, seed=2))  # reference needs tau_pi > 0
    assert v2 == pytest.approx(1 / 3 + 0.7 / 4.5, rel=1e-12) and imag < 1e-12
    s["zeta"] = 3.0  # speed^2 = 1/3 + 3.2/4.5 = 1.044
    assert classify(s) == ACAUSAL
    assert classify(state(**shear_off)) == CAUSAL  # ideal fluid, cs2 = 1/3
    assert classify(state(cs2=1.2, **shear_off)) == ACAUSAL


@pytest.mark.parametrize("bad", [dict(e=float("nan")), dict(eta=float("inf")), dict(Lambda=(0.0, float("nan"), 0.0)),
                                 dict(tau_pi=-0.5), dict(zeta=0.3, tau_Pi=0.0), dict(tau_pi=0.0)])
def test_invalid_input_is_acausal_and_flagged(bad):
    rep = report(state(**bad))
    assert rep["class"] == ACAUSAL and not rep["valid"]
    assert not rep["necessary"].any() and np.isnan(rep["necessary_margin"]).all()


# ---------------------------------------------------------------- vectorised API
def test_vectorised_calls_broadcast_and_match_scalar_calls():
    batch = random_states(50, seed=21)
    cls = _core.classify_causality(**batch)
    assert cls.shape == (50,) and cls.dtype.kind == "i"
    assert [classify(row(batch, i)) for i in range(50)] == list(cls)
    # scalars broadcast against one array argument; Lambda (3,) broadcast against N rows
    taus = np.array([0.1, 0.2, 0.5, 1.0])
    out = _core.classify_causality(**dict(BASE, tau_pi=taus))
    assert list(out) == [classify(state(tau_pi=t)) for t in taus] == [ACAUSAL, CAUSAL, CAUSAL, CAUSAL]
    rep = _core.causality_report(**dict(BASE, tau_pi=taus.reshape(2, 2)))
    assert rep["class"].shape == (2, 2) and rep["necessary"].shape == (2, 2, 6)
    assert rep["sufficient_margin"].shape == (2, 2, 8)
    assert rep["necessary_labels"] == NEC and rep["sufficient_labels"] == SUF
    lam = _core.causality_report(**dict(BASE, Lambda=np.array([TINY, (-2.4, 1.0, 1.4)])))
    assert list(lam["class"]) == [CAUSAL, ACAUSAL]
    with pytest.raises(RuntimeError, match="expected 1 or"):
        _core.classify_causality(**dict(BASE, tau_pi=taus, eta=np.ones(3)))
    with pytest.raises(RuntimeError, match="Lambda"):
        _core.classify_causality(**dict(BASE, Lambda=(0.0, 0.0)))
    assert _core.CAUSALITY_CLASSES == {0: "causal", 1: "undetermined", 2: "acausal"}


def test_shear_eigenvalues_match_numpy():
    rng = np.random.default_rng(5)
    m = rng.normal(size=(200, 3, 3))
    m = m + np.swapaxes(m, 1, 2)
    special = np.array([np.diag([3.0, -1.0, 2.0]), 2.0 * np.eye(3), [[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 2.0]]])
    m = np.concatenate([m, special])
    got = _core.shear_eigenvalues(m)
    assert got.shape == (203, 3)
    assert np.allclose(got, np.linalg.eigvalsh(m), atol=1e-12)
    assert _core.shear_eigenvalues(special[0]).tolist() == [-1.0, 2.0, 3.0]
