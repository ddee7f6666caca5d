"""Newton's method on the pcurve crossings of the knot lines in Python floats
(freecad/jet_sample.py: _newton_roots, FLOAT_NEWTON) against the array steps
(_newton_step on _Sampler._pcurve_uv), bit for bit: on the bench's B-spline hexagon,
ellipsoid, saddle and bumpy holes, and on seeded rational and reversed pcurves (the
quotient rule and a negative speed), with roots that do not converge (steps cut at 1)."""
import sys
import types

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402
from FreeCAD import Base  # noqa: E402

from freecad_polarfill.freecad import holes, jet_sample  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = hs.jet_holes("bspline", "ellipsoid", "saddle", "bumpy")


def _both(sm, x, axes, values, steps, monkeypatch):
    """_newton_roots in floats and with the array steps (FLOAT_NEWTON off)."""
    got = jet_sample._newton_roots(sm, x, axes, values, steps)
    with monkeypatch.context() as m:
        m.setattr(jet_sample, "FLOAT_NEWTON", False)
        ref = jet_sample._newton_roots(sm, x, axes, values, steps)
    return got, ref


@pytest.mark.parametrize("name", sorted(HOLES))
def test_float_newton_is_the_array_newton_on_the_bench_holes(name, monkeypatch):
    ordered = holes.order_hole(HOLES[name]())
    cache = {}
    sms = [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]
    sms = [sm for sm in sms if sm.lines]
    starts = jet_sample._brackets_of(sms)
    assert sum(f is not None for f in starts) >= 2
    for sm, f in zip(sms, starts):
        if f is None:
            continue
        for steps in (1, 2, 6):
            got, ref = _both(sm, f[0], f[1], f[2], steps, monkeypatch)
            assert got.dtype == ref.dtype and np.array_equal(got, ref)
        root = jet_sample._pcurve_crossings_of([sm])[0][0]
        uv = sm.pcurve.points(sm.edge_param(root)[0])
        assert np.abs(uv[np.arange(root.size), f[1]] - f[2]).max() < 1e-12


def _rational_sampler(seed, reverse):
    """A bare sampler on a seeded rational (or plain) Geom2d B-spline of degree 3..7."""
    rng = np.random.default_rng(seed)
    degree, n = int(rng.integers(3, 8)), int(rng.integers(9, 16))
    poles = np.cumsum(rng.uniform(0.2, 1.0, (n, 2)), axis=0)
    weights = rng.uniform(0.5, 2.0, n) if seed % 2 == 0 else np.ones(n)
    inner = np.sort(rng.uniform(0.05, 0.95, n - degree - 1))
    a, b = 0.3, 0.3 + float(rng.uniform(0.7, 3.0))      # a speed that rounds
    knots = (a + (b - a) * np.concatenate(([0.0], inner, [1.0]))).tolist()
    mults = [degree + 1] + [1] * inner.size + [degree + 1]
    bc = Part.Geom2d.BSplineCurve2d()
    bc.buildFromPolesMultsKnots([Base.Vector2d(*p) for p in poles.tolist()], mults, knots,
                                False, degree, weights.tolist())
    sm = object.__new__(jet_sample._Sampler)
    sm.pcurve = jet_sample._PCurve(bc, a, b)
    sm.amap = None
    sm.t0, sm.t1 = (b, a) if reverse else (a, b)
    return sm, poles


@pytest.mark.parametrize("seed", range(8))
def test_float_newton_is_the_array_newton_on_rational_and_reversed_pcurves(seed, monkeypatch):
    sm, poles = _rational_sampler(seed, reverse=seed % 4 >= 2)
    assert sm.pcurve.rational == (seed % 2 == 0)
    rng = np.random.default_rng(100 + seed)
    k = 7
    x = rng.uniform(0.0, 1.0, k)
    axes = rng.integers(0, 2, k)
    lo, hi = poles.min(axis=0), poles.max(axis=0)
    values = lo[axes] + rng.uniform(-0.2, 1.2, k) * (hi - lo)[axes]   # some roots off the curve
    for steps in (1, 3, 6):
        got, ref = _both(sm, x, axes, values, steps, monkeypatch)
        assert np.array_equal(got, ref)
    assert np.all((got >= 0.0) & (got <= 1.0))
    # one step from starts near x = 0 (x and the step of one size: every rounding shows)
    x = rng.uniform(1e-3, 5e-2, 400)
    axes = rng.integers(0, 2, x.size)
    near = x * rng.uniform(0.3, 0.9, x.size)
    t = sm.t0 + near * (sm.t1 - sm.t0)
    values = sm.pcurve.points(t)[np.arange(x.size), axes]
    got, ref = _both(sm, x, axes, values, 1, monkeypatch)
    assert np.array_equal(got, ref)
    assert np.abs(got - x).min() > 0.0


def test_float_newton_keeps_the_array_path_for_other_sides(monkeypatch):
    """A side with an arc-length map takes the array steps (the map is not affine)."""
    sm, _ = _rational_sampler(1, reverse=False)
    calls = []
    real = jet_sample._newton_step
    monkeypatch.setattr(jet_sample, "_newton_step", lambda *a: calls.append(1) or real(*a))
    sm.amap = types.SimpleNamespace()
    monkeypatch.setattr(jet_sample._Sampler, "_pcurve_uv",
                        lambda self, x: self.pcurve.evaluate(x))
    jet_sample._newton_roots(sm, np.array([0.3]), np.array([0]), np.array([1.0]), 2)
    assert calls
    calls.clear()
    sm.amap = None
    jet_sample._newton_roots(sm, np.array([0.3]), np.array([0]), np.array([1.0]), 2)
    assert not calls


def test_tangent_solve_in_floats_is_the_array_solve():
    """jet_project.solve_tangent_floats against _solve_tangent_cm, bit for bit: seeded
    vectors of mixed scales, a singular Jacobian (0, 0) and a NaN."""
    from freecad_polarfill.freecad import jet_project
    rng = np.random.default_rng(7)
    m = 300
    su = rng.normal(size=(3, m)) * 10.0 ** rng.uniform(-3, 3, m)
    sv = rng.normal(size=(3, m)) * 10.0 ** rng.uniform(-3, 3, m)
    rhs = rng.normal(size=(3, m)) * 10.0 ** rng.uniform(-8, 1, m)
    sv[:, 5] = 2.0 * su[:, 5]                    # parallel (exactly): singular
    su[1, 9] = np.nan
    ref, _ = jet_project._solve_tangent_cm(su, sv, rhs)
    got = np.array([jet_project.solve_tangent_floats(a, b, r)
                    for a, b, r in zip(su.T.tolist(), sv.T.tolist(), rhs.T.tolist())]).T
    assert np.array_equal(got, ref, equal_nan=True)
    assert got[0, 5] == got[1, 5] == 0.0 and np.isnan(got[:, 9]).all()


def test_crossing_step_on_the_foot_points_in_floats_is_the_array_step():
    """jet_sample._foot_newton (the followed sides' crossings, ellipsoid) against the array
    form: the foot velocity by foot_velocity_cm and _newton_step."""
    from freecad_polarfill.freecad import jet_project
    ordered = holes.order_hole(HOLES["ellipsoid"]())
    cache = {}
    sms = [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]
    jet_sample._locate_early(sms)
    jet_sample._decide_follow(sms)
    done = 0
    for sm in sms:
        if sm._crossing_feet is None:
            continue
        x, axes, values, _ = sm._pcurve_found
        uv, jets = sm._crossing_feet
        t, dt = sm.edge_param(x)
        duv = jet_project.foot_velocity_cm(jets, (sm.edge3d.evaluate(t)[1] * dt[:, None]).T).T
        ref = jet_sample._newton_step(x, uv, duv, np.arange(x.size), axes, values)[0]
        got = jet_sample._foot_newton(sm, x, axes, values)
        assert np.array_equal(got, ref) and np.abs(got - x).max() > 0.0
        done += 1
    assert done == 2
