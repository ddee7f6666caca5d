"""One-pass forms of the Coons engine's small steps (space.merged_knots_many,
spline4.insert_times / evaluate_many / Spline.at at the ends, prepare's derivative
triangle and least squares, tangential.tangential_rates, bcross._lean_groups,
cross._unscaled_ok): each gives the numbers of the step it replaces, written out
here one curve, one insertion, one column at a time."""
import numpy as np
import pytest
from scipy.interpolate import BSpline
from scipy.linalg import lstsq

from freecad_polarfill.methods.coons import bcross, cross, prepare as prep, space, tangential
from freecad_polarfill.methods.coons.spline4 import Spline, evaluate_many, insert, insert_times
from freecad_polarfill.nurbs.tolerances import KNOT_TOL

from coons_cases import sphere_hole
from test_coons_lean import TOL, _halves


def _random_spline(rng, dim=4, values=(0.1, 0.2, 0.25, 0.3, 0.3 + 3e-13, 0.5, 0.5 + 1e-13,
                                       0.7, 0.9)):
    p = int(rng.integers(1, 7))
    br = np.sort(rng.choice(values, int(rng.integers(0, 10))))
    U = np.r_[np.zeros(p + 1), np.repeat(br, rng.integers(1, p + 1, br.size)), np.ones(p + 1)]
    return Spline(p, U, rng.standard_normal((U.size - p - 1, dim)))


def _merged_by_definition(curves, degree, extra, caps=None):
    """merged_space's rule one curve at a time: breaks within KNOT_TOL are one (first value),
    raised multiplicity m + P - p, capped per curve by ``caps`` (None, or None entries: P);
    merged over the curves (stable), largest, capped at P."""
    P = max([c.degree + e for c, e in zip(curves, extra)] + [degree or 0])
    tol = KNOT_TOL                                         # every domain here is [0, 1]
    pairs = []
    for c, cap in zip(curves, caps or [None] * len(curves)):
        inner = list(c.knots[c.degree + 1:c.knots.size - c.degree - 1])
        groups = []
        for u in inner:
            if groups and u - groups[-1][-1] <= tol:
                groups[-1].append(u)
            else:
                groups.append([u])
        pairs += [(g[0], min(len(g) + P - c.degree, P if cap is None else cap)) for g in groups]
    pairs.sort(key=lambda vm: vm[0])                       # Python's sort is stable
    merged = []
    for v, m in pairs:
        if merged and v - merged[-1][2] <= tol:
            merged[-1][1] = max(merged[-1][1], m)
            merged[-1][2] = v
        else:
            merged.append([v, m, v])
    inner = [v for v, m, _ in merged for _ in range(min(m, P))]
    return P, np.array([0.0] * (P + 1) + inner + [1.0] * (P + 1))


def test_merged_knots_many_follows_the_rule_for_every_list():
    rng = np.random.default_rng(7)
    for trial in range(400):
        groups = [[_random_spline(rng) for _ in range(int(rng.integers(1, 5)))]
                  for _ in range(int(rng.integers(1, 6)))]
        extras = [list(rng.integers(0, 2, len(g))) for g in groups]
        degree = (None, 3)[trial % 2]
        for g, e, (P, U) in zip(groups, extras, space.merged_knots_many(groups, degree, extras)):
            P0, U0 = _merged_by_definition(g, degree, e)
            assert P == P0
            np.testing.assert_array_equal(U, U0)


def test_insert_times_is_repeated_insertion():
    rng = np.random.default_rng(3)
    for _ in range(300):
        c = _random_spline(rng, dim=int(rng.integers(1, 9)))
        p, U, P = c.degree, c.knots, c.points
        u = float(rng.choice(np.r_[U[p + 1:U.size - p - 1], rng.uniform(0.01, 0.99, 2)]))
        room = p - np.count_nonzero(U == u)
        if room < 0:                                       # a random knot above degree
            continue
        r = int(rng.integers(0, room + 1))
        U1, P1 = U, P
        for _ in range(r):
            U1, P1 = insert(p, U1, P1, u)
        U2, P2 = insert_times(p, U, P, u, r)
        np.testing.assert_array_equal(U2, U1)
        np.testing.assert_array_equal(P2, P1)


def test_evaluate_many_gives_each_curve_its_own_values():
    rng = np.random.default_rng(5)
    base = [_random_spline(rng) for _ in range(3)]
    curves = base + [Spline(c.degree, c.knots, rng.standard_normal(c.points.shape))
                     for c in base]                        # pairs that share their knots
    t = np.linspace(0.0, 1.0, 41)
    for nu in (0, 1, 2, 7):
        for c, v in zip(curves, evaluate_many(curves, t, nu)):
            want = np.zeros((t.size, 4)) if nu > c.degree else c.spline()(t, nu=nu)
            np.testing.assert_array_equal(v, want)


def test_values_at_the_ends_come_from_the_end_poles():
    """Spline.at at t = 0, 1: the end pole and NURBS Book eq. 3.7, scipy's up to round-off."""
    rng = np.random.default_rng(11)
    for _ in range(100):
        c = _random_spline(rng)
        P, s = c.points, c.spline()
        for t, i in ((0.0, 0), (1.0, -1)):
            e = c.at(t, 1)
            np.testing.assert_array_equal(e[0], P[i])
            scale = np.abs(s(t, nu=1)).max() + np.abs(P).max()
            assert np.abs(e[1] - s(t, nu=1)).max() <= 1e-12 * scale
            assert np.abs(e[0] - s(t)).max() <= 1e-14 * np.abs(P).max()
        assert np.array_equal(c.at(0.5, 1)[1], s(0.5, nu=1))   # inside: scipy's values


def _triangle_by_definition(p, K, Q, v):
    """prepare._local_derivatives one derivative order and one de Boor step at a time."""
    out = np.empty((v.size, p, Q.shape[2]))
    for k in range(p):
        q = p - k
        if k:
            j = np.arange(q + 1)
            Q = (q + 1) * np.diff(Q, axis=1) / (K[:, j + p] - K[:, j + k - 1])[:, :, None]
        d = Q.copy()
        for r in range(1, q + 1):
            jr = np.arange(r, q + 1)
            lo, hi = K[:, jr + k - 1], K[:, jr - r + p]
            a = ((v[:, None] - lo) / (hi - lo))[:, :, None]
            d[:, r:] = d[:, r - 1:q] + a * (d[:, r:] - d[:, r - 1:q])
        out[:, k] = d[:, q]
    return out


@pytest.mark.parametrize("p", [1, 2, 3, 5, 6])
def test_derivative_triangle_in_one_pass(p):
    rng = np.random.default_rng(p)
    m = 37
    K = np.sort(rng.uniform(0.0, 1.0, (m, 2 * p)), axis=1)
    K[:, p:] += 0.1                                        # every span non-empty
    Q = rng.standard_normal((m, p + 1, 5))
    v = rng.uniform(0.2, 1.0, m)
    np.testing.assert_array_equal(prep._local_derivatives(p, K, Q.copy(), v),
                                  _triangle_by_definition(p, K, Q.copy(), v))


def test_gelsy_is_scipys_least_squares():
    rng = np.random.default_rng(2)
    for m, n, d in ((112, 39, 4), (60, 60, 8), (30, 7, 1)):
        B, X = rng.standard_normal((m, n)), rng.standard_normal((m, d))
        np.testing.assert_array_equal(prep._gelsy(B, X),
                                      lstsq(B, X, lapack_driver="gelsy", check_finite=False)[0])


def test_tangential_rates_are_the_single_rates():
    hole = sphere_hole(5, jitter=0.3, seed=4)
    sides = prep.prepare(hole, cancel_tangential=False)
    pairs = [(s.Cw, s.Fw) for s in sides]
    pairs.append((pairs[0][0], Spline(pairs[0][1].degree, pairs[0][1].knots,
                                      pairs[0][1].points * [1.0, -2.0, 0.5, 0.0])))
    rates = tangential.tangential_rates(pairs)
    assert rates.shape == (len(pairs),)
    for r, (H, F) in zip(rates, pairs):
        assert r == tangential.tangential_rate(H, F, tangential.MEASURE_SAMPLES)


def test_lean_groups_check_all_groups_as_each_alone():
    halves, starts, ends = _halves(sphere_hole(5, jitter=0.3, seed=4))
    prepd = bcross._fit_ends(halves, starts, ends)[0]
    items = [(h.edge, h.field, prepd[i, 0], prepd[i, 1], np.zeros(4), np.zeros(4))
             for i, h in enumerate(halves)]
    groups = [[it] for it in items]
    for tol in (0.0, TOL):
        together = bcross._lean_groups(groups, tol)
        for g, got in zip(groups, together):
            alone = bcross._lean_group(g, tol)
            assert [d is None for d in got] == [d is None for d in alone]
            for d, d1 in zip(got, alone):
                if d is not None:
                    np.testing.assert_array_equal(d.points, d1.points)


def test_unscaled_ok_is_ratios_test_at_one():
    rng = np.random.default_rng(9)
    seen = []
    for d in (3, 4):
        m = 8
        Qd = rng.uniform(0.5, 1.5, (m, d + 1, 4))
        fixed, Y, Z = (rng.uniform(-2.0, 2.0, (2 * m, d + 1, 4)) for _ in range(3))
        ok = cross._unscaled_ok(Qd, fixed, Y, Z)
        for i in range(m):
            parts = [(fixed[i], Y[i], Z[i]), (fixed[m + i], Y[m + i], Z[m + i])]
            margin = cross.WEIGHT_MARGIN * min(Qd[i, 0, 3], Qd[i, -1, 3])
            a = np.concatenate([Qd[i, 1:-1, 3] - f[1:-1, 3] / 3.0 for f, _, _ in parts])
            b = np.concatenate([-y[1:-1, 3] / 3.0 for _, y, _ in parts])
            c = np.concatenate([-z[1:-1, 3] / 3.0 for _, _, z in parts])
            assert ok[i] == bool(np.all(a + b + c >= margin * (1.0 - 1e-9)))
            if ok[i]:
                assert cross._ratio(Qd[i], parts) == 1.0
        seen += list(ok)
    assert any(seen) and not all(seen)                     # both outcomes were tested


def _parts_by_definition(Q, c0, c1, res0, res1, ts, te, d):
    """One inner-curve field of cross._parts_many with Bézier products written out."""
    L, E = cross._LIN, cross._ELEV
    times = lambda P, a0, a1: (a0 * L[P.shape[0] - 1][0] + a1 * L[P.shape[0] - 1][1]) @ P  # noqa
    up = lambda P, deg: E[(P.shape[0] - 1, deg)] @ P                                   # noqa
    fixed = times(3.0 * np.diff(Q, axis=0), c0[0], c1[0])
    fixed = fixed + up(np.array([c0[1] * ts, np.zeros(4), c1[1] * te]), 3)
    fixed = up(fixed + up(np.array([res0, res1]), 3), d)
    if d == 4:
        fixed = fixed + times(Q, c0[2], c1[2])
    zero = np.zeros(4)
    return (fixed, up(np.array([zero, 0.5 * c0[1] * te, zero]), d),
            up(np.array([zero, 0.5 * c1[1] * ts, zero]), d))


@pytest.mark.parametrize("d", [3, 4])
def test_parts_many_are_the_fields_one_by_one(d):
    rng = np.random.default_rng(d)
    m = 5
    Q = rng.standard_normal((m, 4, 4))
    c0, c1 = rng.standard_normal((m, 3)), rng.standard_normal((m, 3))
    res0, res1, ts, te = (rng.standard_normal((m, 4)) for _ in range(4))
    got = cross._parts_many(Q, c0, c1, res0, res1, ts, te, d)
    for i in range(m):
        want = _parts_by_definition(Q[i], c0[i], c1[i], res0[i], res1[i], ts[i], te[i], d)
        for a, b in zip(got, want):
            assert a[i].shape == (d + 1, 4)
            assert np.abs(a[i] - b).max() <= 1e-14 * max(1.0, np.abs(b).max())
