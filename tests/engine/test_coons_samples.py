"""Fewer evaluation points where scipy's de Boor costs per point (issue #5), and the
shared frames of the §7.2 rounds.  No FreeCAD.

* :func:`tangential.tangential_measures` at ``MEASURE_SAMPLES`` decides as at
  ``RATE_SAMPLES`` (only its decisions are used);
* the lean boundary cross derivatives checked at 3 fractions of a span take the
  same fields as at 5 (the fill is bit for bit the same);
* the §7.2 angle sampled at ``TWIST_SAMPLES`` per changed interval keeps the
  planes within the budget at 4x denser samples too;
* :func:`merge._kinks` without planes where no corner turns little, one
  :class:`compat._Planes` per edge, :func:`center._side_data` with the fields
  evaluated at t = 1/2 only: the numbers of the full computations.
"""
import numpy as np
import pytest

from coons_cases import bumped_paraboloid_hole, lens_hole, paraboloid_hole, sphere_hole
from test_coons_lean_fold import CASES, leaning_circle, scaled_circle
from freecad_polarfill.methods.coons import bcross, center, compat, merge, tangential
from freecad_polarfill.methods.coons import fill as cf
from freecad_polarfill.methods.coons.prepare import prepare
from freecad_polarfill.methods.coons.spline4 import spline
from freecad_polarfill.methods.coons.splines import angle_deg, cross3
from freecad_polarfill.nurbs.tolerances import KINK_MIN_SINE, KINK_PLANE_DEG, KINK_TURN_DEG

HOLES = {"sphere5": lambda: sphere_hole(5, jitter=0.3, seed=2),
         "sphere6": lambda: sphere_hole(6, jitter=0.3, seed=5),
         "parab4": lambda: paraboloid_hole(4, seed=2),
         "bumped": lambda: bumped_paraboloid_hole(),
         "lens": lens_hole,
         "lean0": lambda: leaning_circle(*CASES[0]),
         "lean1": lambda: leaning_circle(*CASES[1]),
         "sized": lambda: scaled_circle((0.0, 170.0, 265.0), 10.0)}


def _same_surfaces(a, b):
    assert len(a) == len(b)
    for S, T in zip(a, b):
        assert np.array_equal(S.cpw, T.cpw)
        assert np.array_equal(S.knots_u, T.knots_u) and np.array_equal(S.knots_v, T.knots_v)


@pytest.mark.parametrize("name", sorted(HOLES))
def test_measures_decide_as_the_dense_samples(name):
    """Rate, lean and spread at MEASURE_SAMPLES against their thresholds: the decisions of
    RATE_SAMPLES (the leaning and sized circles lie above a threshold, the others below);
    lean and spread at the coarse samples (a subset) never exceed the dense ones."""
    pairs = [(s.Cw, s.Fw) for s in prepare(HOLES[name](), cancel_tangential=False)]
    assert tangential.MEASURE_SAMPLES < tangential.RATE_SAMPLES
    assert (tangential.RATE_SAMPLES - 1) % (tangential.MEASURE_SAMPLES - 1) == 0
    rates, leans, spreads = tangential.tangential_measures(pairs)
    dense = [np.array([f(H, F) for H, F in pairs]) for f in
             (tangential.tangential_rate, tangential.tangential_lean, tangential.size_spread)]
    limits = (tangential.TANGENTIAL_RATE, tangential.TANGENTIAL_LEAN, tangential.SIZE_RATIO)
    for got, want, limit in zip((rates, leans, spreads), dense, limits):
        assert np.array_equal(got > limit, want > limit)
        np.testing.assert_allclose(got, want, rtol=0.02, atol=1e-12)
    # (a subset of the samples; H' from the hodograph there, hence the round-off allowance)
    assert np.all(leans <= dense[1] * (1 + 1e-9) + 1e-12)
    assert np.all(spreads <= dense[2] * (1 + 1e-9) + 1e-12)
    if name.startswith("lean"):
        assert np.any(leans > tangential.TANGENTIAL_LEAN)
    if name == "sized":
        assert np.any(spreads > tangential.SIZE_RATIO)


@pytest.mark.parametrize("name", sorted(HOLES))
@pytest.mark.parametrize("eps", [1.0, 0.1, 0.01])
def test_three_check_fractions_take_the_fields_of_five(name, eps, monkeypatch):
    """The lean-space check at 0.1, 0.5, 0.9 of every span: the very fill of the check at
    0.1, 0.3, 0.5, 0.7, 0.9 (same fields taken, so the same poles and knots)."""
    hole = HOLES[name]()
    got, rep = cf.fill(hole, angular_tolerance=eps)
    assert bcross.CHECK_FRACTIONS.tolist() == [0.1, 0.5, 0.9]
    monkeypatch.setattr(bcross, "CHECK_FRACTIONS", np.array([0.1, 0.3, 0.5, 0.7, 0.9]))
    want, wrep = cf.fill(hole, angular_tolerance=eps)
    _same_surfaces(got, want)
    assert rep["knots_inserted"] == wrep["knots_inserted"]


def _jobs(hole, eps, monkeypatch):
    """The §7.2 jobs and budget of a fill (cf.impose_batch spied)."""
    seen = []
    orig = cf.impose_batch

    def spy(jobs, budget, spread=False, *, confined=None):
        seen.append((list(jobs), budget, dict(confined or {})))
        return orig(jobs, budget, spread, confined=confined)
    monkeypatch.setattr(cf, "impose_batch", spy)
    cf.fill(hole, angular_tolerance=eps)
    monkeypatch.setattr(cf, "impose_batch", orig)
    return seen


@pytest.mark.parametrize("name", ["sphere5", "sphere6", "parab4", "bumped", "lens"])
@pytest.mark.parametrize("eps", [0.1, 0.01])
def test_twist_samples_keep_the_budget_at_dense_samples(name, eps, monkeypatch):
    """Each field after §7.2 (TWIST_SAMPLES per changed interval) against the exact one:
    at 4x denser samples over the whole edge the planes stay within 1.02 budgets."""
    checked = 0
    for jobs, budget, confined in _jobs(HOLES[name](), eps, monkeypatch):
        done = compat.impose_batch(jobs, budget, confined=confined)
        t = np.linspace(0.0, 1.0, 4 * (compat.TWIST_SAMPLES - 1) * 8 + 1)
        for i, ((edge, X, *_), (Y, info)) in enumerate(zip(jobs, done)):
            if i in confined or not info["knots"]:
                continue
            E, X, Y = spline(edge), spline(X), spline(Y)
            d = compat._Planes(edge).tangent
            f = np.concatenate([Y(t), X(t)], axis=1)
            ang = compat.angles(E(t), d(t), f)
            assert ang.max() <= 1.02 * budget, (name, i, ang.max() / budget)
            checked += 1
    if name != "parab4" or eps < 0.1:
        assert checked > 0


@pytest.mark.parametrize("name", ["sphere5", "lens", "lean0", "bumped"])
@pytest.mark.parametrize("eps", [0.1, 0.01])
def test_one_planes_per_edge_is_the_planes_per_job(name, eps, monkeypatch):
    """An inner curve is the edge of two fields: their shared _Planes give the fields and
    knots of one _Planes per job (edges copied), bit for bit."""
    for jobs, budget, confined in _jobs(HOLES[name](), eps, monkeypatch):
        ids = [id(j[0]) for j in jobs]
        assert len(set(ids)) < len(ids)                      # some edge is shared
        got = compat.impose_batch(jobs, budget, confined=confined)
        copies = [(spline(j[0]).__class__(j[0].degree, j[0].knots.copy(),
                                         spline(j[0]).points.copy()),) + tuple(j[1:])
                  for j in jobs]
        want = compat.impose_batch(copies, budget, confined=confined)
        for (X, a), (Y, b) in zip(got, want):
            assert np.array_equal(X.knots, Y.knots) and np.array_equal(X.points, Y.points)
            assert a["knots"] == b["knots"]


def _kinks_reference(ta, na, tb, nb):
    """merge._kinks as it was (planes and crease on every corner)."""
    def unit(v):
        n = np.linalg.norm(v, axis=-1, keepdims=True)
        return v / np.where(n > 0.0, n, 1.0)
    nc = np.cross(ta, tb)
    ok = np.linalg.norm(nc, axis=1) > 0.0
    nc[~ok] = na[~ok]
    tilt = np.maximum(*(np.minimum(a, 180.0 - a) for a in (angle_deg(nc, na), angle_deg(nc, nb))))
    d = unit(np.cross(na, nb))
    sines = [np.linalg.norm(np.cross(d, unit(t)), axis=1) for t in (ta, tb)]
    return (~merge._flat(ta, na, tb, nb) & (angle_deg(ta, tb) < KINK_TURN_DEG) & ok
            & (tilt > KINK_PLANE_DEG) & (np.minimum(*sines) > KINK_MIN_SINE))


@pytest.mark.parametrize("seed", range(6))
def test_kinks_are_the_full_test(seed):
    """Random corner frames, some turning by less than KINK_TURN_DEG (kinks among them),
    some flat, some ordinary: the flags of the full test, with and without ``flat``."""
    rng = np.random.default_rng(seed)
    n = 40
    ta = rng.normal(size=(n, 3))
    turn = np.radians(rng.choice([0.0, 0.05, 0.5 * KINK_TURN_DEG, 60.0, 120.0], size=n))
    axis = np.cross(ta, rng.normal(size=(n, 3)))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    tb = (ta * np.cos(turn)[:, None] + cross3(axis, ta) * np.sin(turn)[:, None]
          + axis * (axis * ta).sum(1, keepdims=True) * (1 - np.cos(turn))[:, None])
    na = cross3(ta, rng.normal(size=(n, 3)))
    nb = np.where(rng.random((n, 1)) < 0.5, na, cross3(tb, rng.normal(size=(n, 3))))
    want = _kinks_reference(ta, na, tb, nb)
    assert np.array_equal(merge._kinks(ta, na, tb, nb), want)
    assert np.array_equal(merge._kinks(ta, na, tb, nb, flat=merge._flat(ta, na, tb, nb)), want)
    far = turn > np.radians(KINK_TURN_DEG)
    assert not merge._kinks(ta[far], na[far], tb[far], nb[far]).any()


@pytest.mark.parametrize("name", sorted(HOLES))
def test_side_data_is_every_sample(name):
    """The fields at t = 1/2 alone (where their knots are not the boundary's): the values
    of all ARC_SAMPLES samples' middle one, and the boundary samples unchanged."""
    sides = prepare(HOLES[name]())
    cw, fw, pts = center._side_data(sides)
    t = np.linspace(0.0, 1.0, center.ARC_SAMPLES)
    m = center.ARC_SAMPLES // 2
    for k, s in enumerate(sides):
        F, C = spline(s.Fw), spline(s.Cw)
        assert np.array_equal(fw[k], F(t)[m])
        h = C(t)
        assert np.array_equal(cw[k, 0], h[m])
        assert np.array_equal(pts[k], h[:, :3] / h[:, 3:])
    if name.startswith("lean") or name == "sized":
        assert any(s.straightened for s in sides)          # fields on other knots: the F path
