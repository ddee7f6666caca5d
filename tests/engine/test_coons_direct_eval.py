"""scipy's compiled de Boor called directly, and edge samples not taken twice in §7.2
(issue #5, second round).  No FreeCAD.

* :class:`spline4.Spline` (``__call__``, ``evaluate``, ``at``), the one-curve branch of
  :func:`spline4.evaluate_many` and the collocation matrix (``space._collocation``, which
  prepare uses too) give the numbers of ``BSpline.construct_fast(...)(x, nu)``
  bit for bit, without its Python-level argument handling;
* :func:`compat._round_samples` takes an edge's samples at abscissae it has seen
  from ``_Planes.known``: the same arrays as evaluating again, fewer compiled calls, and
  whole fills with and without the store are bit for bit the same.
"""
import numpy as np
import pytest
from scipy.interpolate import BSpline

from coons_cases import paraboloid_hole, sphere_hole
from freecad_polarfill.methods.coons import compat, prepare as prep, space
from freecad_polarfill.methods.coons import fill as cf
from freecad_polarfill.methods.coons.spline4 import Spline, evaluate_many


def _random_spline(rng, p, d=4, repeated=False):
    n = int(rng.integers(p + 1, p + 9))
    inner = np.sort(rng.random(n - p - 1))
    if repeated and inner.size >= 3:
        inner[2] = inner[1]
    U = np.concatenate([np.zeros(p + 1), inner, np.ones(p + 1)])
    return Spline(p, U, rng.standard_normal((n, d)))


def _abscissae(rng, s):
    t = np.sort(rng.random(17))
    inner = s.knots[s.degree + 1:-s.degree - 1]
    t[:2] = 0.0, 1.0
    if inner.size:
        t[2] = inner[0]                       # on a knot
    return t


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5, 6])
def test_spline_evaluations_are_scipys_bit_for_bit(p):
    rng = np.random.default_rng(10 + p)
    for repeated in (False, True):
        s = _random_spline(rng, p, repeated=repeated)
        t = _abscissae(rng, s)
        ref = BSpline.construct_fast(s.knots, s.points, p)
        assert np.array_equal(s(t), ref(t))
        e = s.evaluate(t, p)
        for k in range(p + 1):                # never an order above the degree
            assert np.array_equal(e[:, k], ref(t, nu=k))
        for x in t[2:6]:
            a = s.at(float(x), min(2, p))
            for k in range(min(2, p) + 1):
                assert np.array_equal(a[k], ref(float(x), nu=k))
        (one,) = evaluate_many([s], t, nu=1)
        assert np.array_equal(one, ref(t, nu=1))


def test_spline_call_keeps_the_shape_of_its_parameters():
    rng = np.random.default_rng(3)
    s = _random_spline(rng, 3, d=2)
    t = rng.random((3, 5))
    ref = BSpline.construct_fast(s.knots, s.points, 3)(t)
    assert s(t).shape == (3, 5, 2) and np.array_equal(s(t), ref)
    assert s(0.25).shape == (1, 2)


@pytest.mark.parametrize("p", [1, 3, 5])
def test_collocation_matrices_are_scipys_bit_for_bit(p):
    rng = np.random.default_rng(20 + p)
    s = _random_spline(rng, p, repeated=True)
    n = s.n_ctrl
    g = space.greville(p, s.knots)
    ref = BSpline.construct_fast(s.knots, np.eye(n), p)(g)
    assert np.array_equal(space._collocation(g, s.knots, p), ref)
    assert prep._collocation is space._collocation      # prepare's is the same one


class _NoStore(dict):
    """A ``_Planes.known`` that never keeps anything (every sample evaluated again)."""

    def __setitem__(self, key, value):
        pass


class _CountingStore(dict):
    """A ``_Planes.known`` that counts the samples it hands out."""
    hits = 0

    def get(self, key, default=None):
        got = dict.get(self, key, default)
        _CountingStore.hits += got is not None
        return got


def _with_store(monkeypatch, kind):
    init = compat._Planes.__init__

    def patched(self, *a, **k):
        init(self, *a, **k)
        self.known = kind()
    monkeypatch.setattr(compat._Planes, "__init__", patched)


def _ends(hole, eps):
    """The §7.2 end-0 states of a hole's inner cross derivatives (first round)."""
    sides = prep.prepare(hole)
    out, inn = cf.split_halves(sides)
    cen = cf.centre(sides)
    ci, _ = cf.inner_curves(cen, sides)
    xa, xb = cf.inner_cross(ci, out, inn, cen)
    corners = cf.all_corner_twists(out, inn, ci, xa, xb)
    jobs = []
    for cd in corners:
        jobs += [(cd.C1, cd.D1, cd.twists[0, 1], cd.twists[1, 1]),
                 (cd.E1, cd.F1, cd.twists[1, 0], cd.twists[1, 1])]
    state, _ = compat._impose(jobs, cf.BUDGET_SHARE * eps, False)
    return state


def test_round_samples_from_the_store_are_the_evaluated_ones(monkeypatch):
    ends = _ends(sphere_hole(5, jitter=0.3, seed=2), 0.01)
    first = compat._round_samples(ends)
    calls = []
    real = compat.evaluate_raw
    monkeypatch.setattr(compat, "evaluate_raw", lambda *a, **k: calls.append(1) or real(*a, **k))
    again = compat._round_samples(ends)              # every edge sample from the store
    for a, b in zip(first, again):
        assert np.array_equal(a, b)
    fields = len({(e.p, e.end, e.U.tobytes()) for e in ends})
    assert len(calls) <= fields                      # the trial fields only
    for e in ends:
        e.planes.known.clear()
    fresh = compat._round_samples(ends)
    for a, b in zip(first, fresh):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("make,eps", [(lambda: sphere_hole(5, jitter=0.3, seed=2), 0.01),
                                      (lambda: paraboloid_hole(4, seed=2), 0.1),
                                      (lambda: sphere_hole(3), 0.01)])
def test_fills_with_and_without_the_store_are_the_same(monkeypatch, make, eps):
    hole = make()
    _CountingStore.hits = 0
    with monkeypatch.context() as m:
        _with_store(m, _CountingStore)
        S1, r1 = cf.fill(hole, angular_tolerance=eps)
    assert r1["knots_inserted_total"] > 0            # rounds that insert knots
    assert _CountingStore.hits > 0                   # and samples taken from the store
    _with_store(monkeypatch, _NoStore)
    S2, r2 = cf.fill(hole, angular_tolerance=eps)
    assert r1["knots_inserted"] == r2["knots_inserted"]
    for S, T in zip(S1, S2):
        assert np.array_equal(S.cpw, T.cpw)
        assert np.array_equal(S.knots_u, T.knots_u) and np.array_equal(S.knots_v, T.knots_v)
