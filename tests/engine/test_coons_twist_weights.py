"""Yang 2006 §7.2, eq. 14-16: the weight restriction of the twists, checked numerically."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import compat
from freecad_polarfill.methods.coons.compat import (corner_steps, corner_weights,
                                                    impose_twists, restrict_twist,
                                                    restrict_twists)
from freecad_polarfill.methods.coons.fill import corner_data, fill
from freecad_polarfill.methods.coons.patch import coons_patch
from freecad_polarfill.methods.coons.splines import at

from coons_cases import front_half, mobius_sphere_hole, paraboloid_hole, sphere_hole

K = 1                       # the patch looked at
BUDGET = 4.5                # 0.45 * epsilon for epsilon = 10 degrees (Yang Fig. 10a)


@pytest.fixture(scope="module")
def corner():
    """Patch K of a rational 5-sided sphere hole (Möbius-reparameterized sides)."""
    _, out, inn, _, ci, _, xa, xb = front_half(mobius_sphere_hole(5))
    cd = corner_data(K, out, inn, ci, xa, xb, BUDGET)
    return out, inn, ci, xa, xb, cd


def _pre_imposition(out, inn, ci, xa, xb):
    """Patch K's curves and averaged twists before §7.2 (budget so large nothing changes)."""
    cd = corner_data(K, out, inn, ci, xa, xb, 1e9)
    from freecad_polarfill.methods.coons.compat import average_twist, boundary_cross
    dl, _ = boundary_cross(out[K], at(inn[K].edge, 0.0, 1)[1], at(ci[K], 0.0, 1)[1])
    dr, _ = boundary_cross(inn[K], at(out[K].edge, 0.0, 1)[1], at(ci[K - 1], 0.0, 1)[1])
    d1, f1 = xb[K - 1], xa[K]
    d = lambda c, t: at(c, t, 1)[1]                                        # noqa: E731
    tw = {(0, 0): average_twist(d(dl, 0.0), d(dr, 0.0)),
          (1, 0): average_twist(d(dl, 1.0), d(f1, 0.0)),
          (0, 1): average_twist(d(d1, 0.0), d(dr, 1.0)),
          (1, 1): average_twist(d(d1, 1.0), d(f1, 1.0))}
    su = corner_steps([cd.C0, dl, cd.C1, d1])
    sv = corner_steps([cd.E0, dr, cd.E1, f1])
    return cd, (dl, dr, d1, f1), tw, su, sv


def _broken(tw, c=-1000.0):
    """The twists with the lower left one's weight coordinate far below eq. 15's bound."""
    out = {key: np.array(v, dtype=float) for key, v in tw.items()}
    out[0, 0][3] = c
    return out


def _patch_from(cd, crosses, tw, budget=BUDGET):
    dl, dr, d1, f1 = crosses
    dl, a = impose_twists(cd.C0, dl, tw[0, 0], tw[1, 0], budget)
    dr, b = impose_twists(cd.E0, dr, tw[0, 0], tw[0, 1], budget)
    d1, c = impose_twists(cd.C1, d1, tw[0, 1], tw[1, 1], budget)
    f1, e = impose_twists(cd.E1, f1, tw[1, 0], tw[1, 1], budget)
    S, _ = coons_patch(cd.C0, dl, cd.C1, d1, cd.E0, dr, cd.E1, f1, tw)
    return S, sum(len(i["knots"]) for i in (a, b, c, e))


def _patch_steps(S):
    """Signed steps h / p of the patch's own first and last spans, both directions."""
    def st(U, p):
        inner = np.r_[U[p + 1:-p - 1], 1.0]
        return np.array([inner[0] / p, -(1.0 - inner[-2] if inner.size > 1 else 1.0) / p])
    return st(S.knots_u, S.degree_u), st(S.knots_v, S.degree_v)


def test_eq16_sets_the_diagonal_weight_to_the_mean(corner):
    out, inn, ci, xa, xb, _ = corner
    cd, _, tw, su, sv = _pre_imposition(out, inn, ci, xa, xb)
    bad = _broken(tw)
    du, dv = at(cd.C0, 0.0, 1), at(cd.E0, 0.0, 1)
    w00, w10, w01, w11 = corner_weights(du[0], du[1], dv[1], bad[0, 0][3], su[0], sv[0])
    assert w11 < 0 < min(w00, w10, w01)                       # eq. 15 fails
    P = max(3, cd.C0.degree, cd.D0.degree, cd.C1.degree, cd.D1.degree)
    Q = max(3, cd.E0.degree, cd.F0.degree, cd.E1.degree, cd.F1.degree)
    u1, v1 = su[0] * P, sv[0] * Q                             # first knots of the patch
    # eq. 15 in the paper's form: c_s > -(w10 p q + w0 p v1) / (u1 v1), w0 = E4(S_v^w)
    bound = -(w10 * P * Q + dv[1][3] * P * v1) / (u1 * v1)
    assert bad[0, 0][3] < bound < tw[0, 0][3]
    new, changed = restrict_twists(bad, cd.C0, cd.C1, cd.E0, cd.E1, su, sv)
    assert changed == [(0, 0)]
    assert np.array_equal(new[0, 0][:3], bad[0, 0][:3])       # only the weight coordinate
    w = corner_weights(du[0], du[1], dv[1], new[0, 0][3], su[0], sv[0])
    assert w[3] == pytest.approx(0.5 * (w01 + w10), rel=1e-14, abs=1e-15)   # eq. 16
    # Yang's closed form of eq. 16
    cs = (P * Q * (w01 - w10) - 2 * P * dv[1][3] * v1) / (2 * u1 * v1)
    assert new[0, 0][3] == pytest.approx(cs, rel=1e-13)
    for key in ((1, 0), (0, 1), (1, 1)):                      # eq. 15 holds there: unchanged
        assert new[key] is bad[key]


def test_restricted_weights_stay_positive_for_smaller_steps(corner):
    """w11 is bilinear in the steps: positive at the four corners -> for every smaller step."""
    out, inn, ci, xa, xb, _ = corner
    cd, _, tw, su, sv = _pre_imposition(out, inn, ci, xa, xb)
    rng = np.random.default_rng(3)
    for (i, j), T in _broken(tw).items():
        cu, ev = (cd.C0, cd.C1)[j], (cd.E0, cd.E1)[i]
        du, dv = at(cu, float(i), 1), at(ev, float(j), 1)
        T2, _ = restrict_twist(du[0], du[1], dv[1], T, su[i], sv[j])
        f = rng.uniform(1e-6, 1.0, (200, 2))
        w = np.array([corner_weights(du[0], du[1], dv[1], T2[3], su[i] * a, sv[j] * b)
                      for a, b in f])
        assert w.min() > 0.0


def test_final_patch_obeys_eq14_and_needs_fewer_knots(corner):
    out, inn, ci, xa, xb, _ = corner
    cd, crosses, tw, su, sv = _pre_imposition(out, inn, ci, xa, xb)
    bad = _broken(tw)
    fixed, changed = restrict_twists(bad, cd.C0, cd.C1, cd.E0, cd.E1, su, sv)
    S_fix, n_fix = _patch_from(cd, crosses, fixed)
    S_bad, n_bad = _patch_from(cd, crosses, bad)
    assert S_fix.weights.min() > 0.0 and S_bad.weights.min() > 0.0
    # eq. 14 on the final patch: its pole (1, 1) has the weight of the corner data
    pu, pv = _patch_steps(S_fix)
    du, dv = at(cd.C0, 0.0, 1), at(cd.E0, 0.0, 1)
    w = corner_weights(du[0], du[1], dv[1], fixed[0, 0][3], pu[0], pv[0])
    assert S_fix.cpw[1, 1, 3] == pytest.approx(w[3], rel=1e-11)
    assert S_fix.cpw[1, 0, 3] == pytest.approx(w[1], rel=1e-12)
    assert S_fix.cpw[0, 1, 3] == pytest.approx(w[2], rel=1e-12)
    # the twist the patch really has is the restricted one
    H = S_fix.homogeneous_derivatives(np.array([0.0]), np.array([0.0]), 2)
    assert np.allclose(H[0, 1, 1], fixed[0, 0], rtol=0, atol=1e-9 * np.abs(fixed[0, 0]).max())
    # the unrestricted twist is only made harmless by knots the angle check inserts
    assert n_fix < n_bad


@pytest.mark.parametrize("make", [lambda: sphere_hole(5, jitter=0.3, seed=7),
                                  lambda: paraboloid_hole(6, seed=2)])
@pytest.mark.parametrize("eps", [1.0, 0.1, 0.01])
def test_fills_meet_eq15_and_epsilon(make, eps):
    surfs, rep = fill(make(), angular_tolerance=eps, measure=True)
    assert rep["twists_restricted"] == [[] for _ in surfs]
    assert rep["min_weight"] > 0 and rep["engine_g1_max_deg"] <= eps
    for S in surfs:                  # eq. 15 at every corner of every patch
        for i, j in ((0, 0), (1, 0), (0, 1), (1, 1)):
            a, b = (1 if i == 0 else -2), (1 if j == 0 else -2)
            assert S.cpw[a, b, 3] > compat.TWIST_WEIGHT_SHARE * 0.5 * (
                S.cpw[a, b - (1 if j == 0 else -1), 3] + S.cpw[a - (1 if i == 0 else -1), b, 3])
