"""Leaner §7.2 rounds (compat): spline4.insert_end against spline4.insert, compat._trials
against one _End.trial_poles per end, and a round's edge samples taken once per edge and
abscissae (two fields on one inner curve); the numbers of the one-at-a-time steps."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import compat
from freecad_polarfill.methods.coons import fill as cf
from freecad_polarfill.methods.coons.spline4 import Spline, insert, insert_end

from coons_cases import paraboloid_hole, sphere_hole
from test_coons_onepass import _random_spline


def test_insert_end_is_insert():
    rng = np.random.default_rng(11)
    done = 0
    for _ in range(300):
        c = _random_spline(rng, dim=int(rng.integers(1, 9)))
        p, U, P = c.degree, c.knots, c.points
        if P.shape[0] < p + 1:
            continue
        for end in (0, 1):
            lo, hi = (U[p], U[p + 1]) if end == 0 else (U[-p - 2], U[-1])
            for f in (rng.uniform(0.0, 1.0), 0.5, 1e-9):
                u = lo + (hi - lo) * f if end == 0 else hi - (hi - lo) * f
                U1, P1 = insert(p, U, P, u)
                U2, P2 = insert_end(p, U, P, u, end)
                np.testing.assert_array_equal(U2, U1)
                np.testing.assert_array_equal(P2, P1)
                done += 1
    assert done > 1000


def _states(hole, eps):
    """The §7.2 end-0 states of a fill (first round) and a few end-1 states on them."""
    jobs = []
    orig = cf.impose_batch

    def spy(j, budget, spread=False, *, confined=None):
        jobs.append((j, budget))
        return orig(j, budget, spread, confined=confined)
    cf.impose_batch = spy
    try:
        cf.fill(hole, angular_tolerance=eps)
    finally:
        cf.impose_batch = orig
    j, budget = jobs[0]
    first, _ = compat._impose(j, budget, False)
    rng = np.random.default_rng(2)
    ends = []
    for e in first:
        ends.append(compat._End(e.planes, e.p, e.U, e.PR, e.T, 0))
        ends.append(compat._End(e.planes, e.p, e.U, e.PR, rng.normal(size=4), 1))
    return ends


@pytest.mark.parametrize("make", [lambda: sphere_hole(5, jitter=0.3, seed=2),
                                  lambda: paraboloid_hole(4, seed=2)], ids=["sphere", "parab"])
def test_trials_are_one_trial_poles_per_end(make):
    ends = _states(make(), 0.1)
    got = compat._trials(ends)
    assert len(got) == len(ends) > 4
    for e, (q, t) in zip(ends, got):
        q1, t1 = e.trial_poles()
        assert t.flags.c_contiguous
        np.testing.assert_array_equal(t, t1)
        np.testing.assert_array_equal(q, q1)
    assert compat._trials([]) == []


def test_round_samples_share_an_edge_at_equal_abscissae():
    """Two ends on one _Planes at the same abscissae: one evaluation, both get its numbers."""
    ends = _states(sphere_hole(5, jitter=0.3, seed=2), 0.1)
    e = ends[0]
    pair = [e, compat._End(e.planes, e.p, e.U, e.PR, e.T * 0.5, e.end)]
    for e in pair:
        e.planes.known.clear()
    calls = []
    real = compat.evaluate_raw

    def spy(*a, **k):
        calls.append(a[1].shape[1])
        return real(*a, **k)
    compat.evaluate_raw = spy
    try:
        e0, e1, f = compat._round_samples(pair)
    finally:
        compat.evaluate_raw = real
    want = [np.concatenate(v) for v in zip(*(e.trial() for e in pair))]
    for g, w in zip((e0, e1, f), want):
        np.testing.assert_array_equal(g, w)
    m = compat._GRID1.size
    np.testing.assert_array_equal(e0[:m], e0[m:])
    assert calls.count(4) <= 2                    # the edge and its hodograph, once each


def test_evaluate_raw_calls_the_float_specialization():
    """spline4 calls scipy's de Boor through its float signature (no fused-type dispatch per
    call) where scipy has one: the same numbers as BSpline's call, bit for bit."""
    from scipy.interpolate import BSpline
    from scipy.interpolate import _bspl
    from freecad_polarfill.methods.coons import spline4
    fused = getattr(_bspl.evaluate_spline, "__signatures__", None)
    if fused and "double" in fused:
        assert spline4._EVALUATE is fused["double"]
    rng = np.random.default_rng(5)
    for _ in range(50):
        c = _random_spline(rng, dim=int(rng.integers(1, 9)))
        x = np.sort(rng.uniform(c.knots[0], c.knots[-1], 17))
        for nu in range(min(c.degree, 2) + 1):
            want = BSpline.construct_fast(c.knots, c.points, c.degree)(x, nu=nu)
            np.testing.assert_array_equal(spline4.evaluate_raw(
                np.ascontiguousarray(c.knots), c.points, c.degree, x, nu), want)
