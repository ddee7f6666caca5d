"""One evaluation of every side for prepare's checks, the tangential measures and the
centre (issue #5).  No FreeCAD.

:func:`prepare._side_samples` evaluates each side's ``C^w`` and field once at
``center.ARC_SAMPLES`` parameters (and ``C^w'`` at every other one); the 33-point
checks, :func:`tangential.tangential_measures` and :func:`center.centre` read
subsets of it.  These tests hold the reused numbers to the fresh evaluations
bit for bit, and the fills to those made without the kept samples.
"""
import numpy as np
import pytest

from coons_cases import bumped_paraboloid_hole, lens_hole, mobius_sphere_hole, paraboloid_hole
from coons_cases import sphere_hole
from test_coons_lean_fold import CASES, leaning_circle
from freecad_polarfill.methods.coons import center, prepare as prep, tangential
from freecad_polarfill.methods.coons import fill as cf
from freecad_polarfill.methods.coons.prepare import prepare

HOLES = {"sphere5": lambda: sphere_hole(5, jitter=0.3, seed=2),
         "parab4": lambda: paraboloid_hole(4, seed=2),
         "bumped": lambda: bumped_paraboloid_hole(),
         "lens": lens_hole,
         "lean0": lambda: leaning_circle(*CASES[0]),
         "mobius": lambda: mobius_sphere_hole()}


def test_grids_nest():
    assert prep._NESTED
    assert np.array_equal(prep._ARC_T[::prep._EVERY_CHECK], np.linspace(0.0, 1.0, 33))
    assert np.array_equal(prep._HALF_T, np.linspace(0.0, 1.0, tangential.MEASURE_SAMPLES))


@pytest.mark.parametrize("name", sorted(HOLES))
def test_check_points_are_the_33_samples(name):
    hole = HOLES[name]()
    triples = prep.split_sides(hole.sides, smooth=True)
    raw = [(prep.h4(C), prep.field4(D)) for C, D, _ in triples]
    pts, fv = prep._samples(raw, fields=True)
    pts2, fv2 = prep._check_points(*prep._side_samples(raw)[:2])
    assert np.array_equal(pts, pts2) and np.array_equal(fv, fv2)
    flips = [True] + [False] * (len(raw) - 1)
    h, f, d1 = prep._flipped_fields(prep._side_samples(raw), flips)
    neg = prep.Spline(raw[0][1].degree, raw[0][1].knots, -raw[0][1].points)
    assert np.array_equal(f[0], neg(prep._ARC_T))                  # the flipped field's values
    assert not np.signbit(f[0][:, 3]).any()                          # its zero weights stay +0


@pytest.mark.parametrize("name", sorted(HOLES))
def test_kept_samples_are_fresh_evaluations(name):
    sides = prepare(HOLES[name]())
    kept = [s for s in sides if s.samples is not None]
    if name == "mobius":
        assert not kept                             # Möbius-mapped sides: not the sampled curves
        return
    assert not any(s.straightened for s in kept)     # a changed field: not the sampled one
    if name != "lean0":                              # lean0: its fields are straightened
        assert kept
    if not kept:
        return
    for s in kept:
        assert s.samples.of(s)
        assert np.array_equal(s.samples.values, s.Cw(prep._ARC_T))
        assert np.array_equal(s.samples.f_mid, s.Fw(np.array([0.5]))[0])
        d1 = prep.evaluate_many([s.Cw], np.array([0.5]), nu=1)[0][0]
        assert np.array_equal(s.samples.d1_mid, d1)
    pairs = [(s.Cw, s.Fw) for s in kept]
    mine = tangential.tangential_measures(pairs, samples=tuple(
        np.stack(x) for x in zip(*[(s.Cw(prep._HALF_T),
                                    prep.evaluate_many([s.Cw], prep._HALF_T, nu=1)[0],
                                    s.Fw(prep._HALF_T)) for s in kept])))
    for a, b in zip(mine, tangential.tangential_measures(pairs)):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("name", sorted(HOLES))
def test_centre_and_fill_same_without_kept_samples(name):
    sides = prepare(HOLES[name]())
    a = center.centre(sides)
    for s in sides:
        s.samples = None
    b = center.centre(sides)
    for f in ("point", "normal", "mids", "mid_weights", "tangents", "fields"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert a.weight == b.weight


def test_samples_of_a_changed_field_are_not_used():
    sides = prepare(HOLES["sphere5"]())
    s = sides[0]
    assert s.samples.of(s)
    s.Fw = prep.Spline(s.Fw.degree, s.Fw.knots, 2.0 * s.Fw.points)
    assert not s.samples.of(s)
    cw, fw, _ = center._side_data(sides)                  # evaluated afresh
    assert np.allclose(fw[0], s.Fw(np.array([0.5]))[0], rtol=0, atol=0)


@pytest.mark.parametrize("name", ["sphere5", "parab4"])
def test_fill_uses_the_kept_samples(name, monkeypatch):
    hole = HOLES[name]()
    monkeypatch.setattr(prep, "_NESTED", False)              # every stage evaluates itself
    ref = cf.fill(hole, 0.1)[0]
    monkeypatch.setattr(prep, "_NESTED", True)
    calls = []
    orig = center._kept_data
    monkeypatch.setattr(center, "_kept_data", lambda k: calls.append(1) or orig(k))
    again = cf.fill(hole, 0.1)[0]
    assert calls
    assert len(ref) == len(again)
    for S, T in zip(ref, again):
        assert np.array_equal(S.cpw, T.cpw)
        assert np.array_equal(S.knots_u, T.knots_u) and np.array_equal(S.knots_v, T.knots_v)
