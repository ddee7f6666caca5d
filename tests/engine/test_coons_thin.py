"""The thin leaner space of the boundary cross derivatives (bcross._lean_spaces): the
field's breaks with the edge's continuity, tried before the field's own multiplicities.

A side's cross derivative D of a fitted jet keeps a C0 knot wherever the neighbour's
3D curve has a knot (its parametric speed jumps there), while the boundary C was
smoothed to C1 (prepare.smooth_knots): the jump of D' is along D itself (magnitude),
so the planes span(C', D) do not kink and ``D~`` fits the space with C's continuity
within the lean tolerance.  Where the field's planes really kink, the thin space
fails the same check and the field's own multiplicities (then the lean, the exact
space) are used.  Seeded, no FreeCAD."""
from types import SimpleNamespace

import numpy as np
import pytest

from freecad_polarfill.methods.coons import bcross, space
from freecad_polarfill.methods.coons.spline4 import Spline, insert_times, spline
from freecad_polarfill.methods.coons.splines import angle_deg, plane_normals

from coons_cases import sphere_hole
from test_coons_lean import TOL, _halves, assert_ends_and_planes

T = np.linspace(0.0, 1.0, 2001)
#: Knots inserted into the sphere arcs: every half has several breaks.
REFINED = np.linspace(0.1, 0.9, 9)


def _breaks(U, p):
    inner = U[p + 1:U.size - p - 1]
    vals, cnt = np.unique(inner, return_counts=True)
    return vals, cnt


def _curve(p, breaks, mults):
    U = np.r_[[0.0] * (p + 1), np.repeat(breaks, mults), [1.0] * (p + 1)]
    return SimpleNamespace(degree=p, knots=U)


@pytest.mark.parametrize("seed", range(4))
def test_caps_give_the_breaks_at_the_capped_multiplicity(seed):
    rng = np.random.default_rng(seed)
    p = int(rng.integers(3, 6))
    br = np.sort(rng.uniform(0.05, 0.95, 5))
    F = _curve(p, br[:4], rng.integers(1, p + 1, 4))
    H = _curve(p, br[1:], rng.integers(1, p, 4))
    plain, capped, none = space.merged_knots_many([[F, H], [F, H], [F, H]], None,
                                                  [[0, 0]] * 3, [None, [1, None], [None, None]])
    assert np.array_equal(plain[1], none[1])                   # no cap: the old rule
    # the capped merge is the merge with F's breaks simple
    simple = SimpleNamespace(degree=p, knots=np.r_[[0.0] * (p + 1), br[:4], [1.0] * (p + 1)])
    (P, U), = space.merged_knots_many([[simple, H]], None, [[0, 0]])
    assert capped[0] == P and np.array_equal(capped[1], U)
    vals, cnt = _breaks(capped[1], P)
    hv, hc = _breaks(H.knots, p)
    assert np.array_equal(vals, br)                             # every break of both
    for v, c in zip(vals, cnt):                                 # H's multiplicity, else 1
        assert c == (hc[hv == v][0] if v in hv else 1)
    assert capped[1].size <= plain[1].size


def _with_multiple_field_knots(halves, rotate_deg=0.0):
    """The halves with the first interior break of the field raised to multiplicity p
    (the same field: exact Boehm insertion), and with ``rotate_deg`` the poles after it
    tilted out of the tangent plane by that angle (a crease of the planes)."""
    out = []
    for h in halves:
        F = spline(h.field)
        p, U, P = F.degree, F.knots, F.points
        vals, cnt = _breaks(U, p)
        if vals.size:
            U, P = insert_times(p, U, P, float(vals[0]), int(p - cnt[0]))
        if rotate_deg and vals.size:
            j = int(np.searchsorted(U, vals[0], side="left")) - 1     # the C0 joint pole
            e = spline(h.edge)
            x = e(np.array([vals[0]]))[0]
            n = x[:3] / x[3]                         # the unit sphere's normal there
            P = P.copy()
            size = np.linalg.norm(P[j + 1:, :3], axis=1, keepdims=True)
            P[j + 1:, :3] += np.tan(np.radians(rotate_deg)) * size * n
        out.append(type(h)(h.edge, Spline(p, U, P), h.side))
    return out


def _fields(halves, starts, ends, monkeypatch=None, thin=True):
    names = [f"half {i}" for i in range(len(halves))]
    if monkeypatch is not None:
        monkeypatch.setattr(bcross, "THIN_LEANER", thin)
    return bcross.cross_fields(halves, starts, ends, names, tolerance=TOL)


def _check_planes_and_ends(halves, got, exact, starts, ends):
    for h, g, x, s, e in zip(halves, got, exact, starts, ends):
        assert_ends_and_planes(h, g, x, s, e, T)


def test_field_knots_of_high_multiplicity_leave_the_space(monkeypatch):
    """A field whose breaks are p-fold (but the field smooth): the thin space holds
    ``D~`` with the edge's continuity there, not the field's C0 multiplicity."""
    halves, starts, ends = _halves(sphere_hole(4, refine=REFINED))
    halves = _with_multiple_field_knots(halves)
    names = [f"half {i}" for i in range(len(halves))]
    exact = bcross.cross_fields(halves, starts, ends, names)
    thin = _fields(halves, starts, ends, monkeypatch, True)
    plain = _fields(halves, starts, ends, monkeypatch, False)
    _check_planes_and_ends(halves, thin, exact, starts, ends)
    _check_planes_and_ends(halves, plain, exact, starts, ends)
    saved = 0
    for h, (dt, _), (dp, _) in zip(halves, thin, plain):
        assert dt.degree == dp.degree
        P, (vals, cnt) = dt.degree, _breaks(dt.knots, dt.degree)
        e = spline(h.edge)
        ev, ec = _breaks(e.knots, e.degree)
        assert np.allclose(vals, ev) and np.array_equal(cnt, ec + P - e.degree)
        saved += dp.n_ctrl - dt.n_ctrl
    assert saved >= len(halves)


def test_field_crease_keeps_the_field_multiplicity(monkeypatch):
    """Tilted by 0.5 degree after a break, the field's planes crease there: the thin
    space would smooth the crease beyond the tolerance, so the field's own (C0)
    multiplicity is kept, and the planes stay within the tolerance."""
    halves, starts, ends = _halves(sphere_hole(4, refine=REFINED))
    halves = _with_multiple_field_knots(halves, rotate_deg=0.5)
    names = [f"half {i}" for i in range(len(halves))]
    exact = bcross.cross_fields(halves, starts, ends, names)
    got = _fields(halves, starts, ends, monkeypatch, True)
    _check_planes_and_ends(halves, got, exact, starts, ends)
    smooth = _with_multiple_field_knots(_halves(sphere_hole(4, refine=REFINED))[0])
    lean = _fields(smooth, starts, ends)
    kept = 0
    for (dg, _), (ds, _) in zip(got, lean):
        kept += dg.n_ctrl > ds.n_ctrl
    assert kept == len(halves)


def test_same_multiplicities_same_fields(monkeypatch):
    """Where the field has no break more multiple than the edge's, the thin space is the
    old leaner space: the very same fields."""
    halves, starts, ends = _halves(sphere_hole(5, jitter=0.3, refine=REFINED))
    thin = _fields(halves, starts, ends, monkeypatch, True)
    plain = _fields(halves, starts, ends, monkeypatch, False)
    for (a, _), (b, _) in zip(thin, plain):
        assert np.array_equal(a.knots, b.knots) and np.array_equal(a.points, b.points)


@pytest.mark.parametrize("rotate_deg", [0.005, 0.015, 0.02, 0.03])
def test_small_creases_are_checked_at_the_breaks(rotate_deg, monkeypatch):
    """Creases of 0.005 .. 0.03 degree: the thin space's plane error peaks at the break
    itself, where the plain CHECK_FRACTIONS do not look (they let 0.02 and 0.03 through at
    1.1 and 1.7 x the tolerance); THIN_CHECK_FRACTIONS keep every taken field within it."""
    halves, starts, ends = _halves(sphere_hole(5, jitter=0.3, refine=REFINED))
    halves = _with_multiple_field_knots(halves, rotate_deg=rotate_deg)
    names = [f"half {i}" for i in range(len(halves))]
    exact = bcross.cross_fields(halves, starts, ends, names)
    got = _fields(halves, starts, ends, monkeypatch, True)
    _check_planes_and_ends(halves, got, exact, starts, ends)
    monkeypatch.setattr(bcross, "THIN_CHECK_FRACTIONS", bcross.CHECK_FRACTIONS)
    blind = _fields(halves, starts, ends)
    worst = max(angle_deg(plane_normals(h.edge, d, T), plane_normals(h.edge, e, T)).max()
                for h, (d, _), (e, _) in zip(halves, blind, exact))
    assert (worst > TOL) == (rotate_deg >= 0.02)


@pytest.mark.parametrize("rotate_deg", [0.0, 0.005, 0.015, 0.02, 0.03, 0.5])
def test_two_thin_check_fractions_take_the_fields_of_twelve(rotate_deg, monkeypatch):
    """The thin space checked at each span's start (the break) and middle takes the very
    fields (knots and poles, bit for bit) of the check at 12 fractions 0 .. 0.95, on smooth
    fields and on creases from below to far above the tolerance; the creases that fail
    the thin space fail it either way."""
    assert bcross.THIN_CHECK_FRACTIONS.tolist() == [0.0, 0.5]
    halves, starts, ends = _halves(sphere_hole(5, jitter=0.3, refine=REFINED))
    halves = _with_multiple_field_knots(halves, rotate_deg=rotate_deg)
    tried = []
    real = bcross._lean_groups

    def spy(groups, tol, spaces=None, fractions=bcross.CHECK_FRACTIONS):
        fr = fractions if isinstance(fractions, list) else [fractions] * len(groups)
        tried.extend(len(g) for g, f in zip(groups, fr) if f is bcross.THIN_CHECK_FRACTIONS)
        return real(groups, tol, spaces, fractions)
    monkeypatch.setattr(bcross, "_lean_groups", spy)
    got = _fields(halves, starts, ends, monkeypatch, True)
    assert sum(tried) == len(halves)                 # every half went through the thin check
    dense = np.array([0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95])
    monkeypatch.setattr(bcross, "THIN_CHECK_FRACTIONS", dense)
    want = _fields(halves, starts, ends, monkeypatch, True)
    for (a, _), (b, _) in zip(got, want):
        assert np.array_equal(a.knots, b.knots) and np.array_equal(a.points, b.points)
