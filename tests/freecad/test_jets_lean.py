"""Leaner paths of the jet extraction against their plain definitions, bit for bit: the
follow check's foot points with first-order jets, the knot-line crossings of all sides in
one Newton iteration, LAPACK's banded solver called directly, the edge's length shared; the
crossing search skipping a side's 257 samples where no knot line of its face meets the box of its
pcurve's poles (convex hull property: the same crossings, bit for bit; the box holds the pcurve)."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402
from scipy.linalg import solveh_banded  # noqa: E402

from freecad_polarfill.freecad import holes, jet_fit, jet_project, jet_sample  # noqa: E402
from freecad_polarfill.freecad.jet_edge import EdgeCurve  # noqa: E402
from freecad_polarfill.nurbs.banded import solve_spd_banded  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = {
    "bspline": hs.bspline_hexagon_hole,
    "ellipsoid": lambda: hs.bench_hole("ellipsoid_hole"),
}


def _samplers(name):
    ordered = holes.order_hole(HOLES[name]())
    cache = {}
    return ordered, [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]


@pytest.mark.parametrize("name", sorted(HOLES))
def test_foot_points_with_first_order_jets_are_the_same_points(name):
    ordered, sms = _samplers(name)
    x = np.linspace(0.0, 1.0, 41)
    for pair, sm in zip(ordered, sms):
        if sm.edge3d is None:
            continue
        t = sm.edge_param(x)[0]
        uv0, pts = sm.pcurve.points(t), sm.edge3d.points(t)
        scale = np.full(x.size, sm.scale)
        uv1, j1, moved1, start1 = jet_project.foot_points(sm.surface, uv0, pts, scale, order=1)
        uv2, j2, moved2, start2 = jet_project.foot_points(sm.surface, uv0, pts, scale)
        assert j1.shape == (x.size, 3, 3) and j2.shape == (x.size, 6, 3)
        assert np.array_equal(uv1, uv2) and np.array_equal(j1, j2[:, :3])
        assert np.array_equal(moved1, moved2) and np.array_equal(start1, start2)


def _newton_alone(sm, steps=6):
    """The crossings of one side by the plain loop: sign changes of pcurve - line on its
    own 257 samples, secant starts, then Newton on its own roots until all its steps are
    below 1e-13 (the definition the batched search and iteration must reproduce)."""
    axes, values, ks = (np.array(c) for c in zip(*sm.lines))
    grid = np.linspace(0.0, 1.0, 257)
    f = sm.pcurve.points(sm.edge_param(grid)[0])[:, axes] - values
    i, j = np.nonzero(f[:-1] * f[1:] < 0)
    if not i.size:
        return None
    x = grid[i] - f[i, j] * (grid[i + 1] - grid[i]) / (f[i + 1, j] - f[i, j])
    axes, values, ks = axes[j], values[j], ks[j]
    rows = np.arange(x.size)
    for _ in range(steps):
        t, dt = sm.edge_param(x)
        uv, duv = sm.pcurve.evaluate(t)
        x, step = jet_sample._newton_step(x, uv, duv * dt[:, None], rows, axes, values)
        if np.abs(step).max() < 1e-13:
            break
    return x, axes, values, ks


@pytest.mark.parametrize("name", sorted(HOLES))
def test_crossings_of_all_sides_at_once_are_those_of_each_side(name):
    _, sms = _samplers(name)
    sms = [sm for sm in sms if sm.lines]
    together = jet_sample._pcurve_crossings_of(sms)
    assert sum(f is not None for f in together) >= 2            # several sides cross lines
    for sm, got in zip(sms, together):
        ref = _newton_alone(sm)
        assert (got is None) == (ref is None)
        if ref is not None:
            assert all(np.array_equal(a, b) for a, b in zip(got, ref))
            assert np.array_equal(jet_sample._pcurve_crossings_of([sm])[0][0], ref[0])
            assert all(np.array_equal(a, b)
                       for a, b in zip(jet_sample._brackets_of([sm])[0][1:], ref[1:]))
            uv = sm.pcurve.points(sm.edge_param(ref[0])[0])
            assert np.abs(uv[np.arange(ref[0].size), ref[1]] - ref[2]).max() < 1e-12


def test_direct_banded_solve_is_solveh_banded():
    rng = np.random.default_rng(31)
    k, n = jet_fit.FIT_DEGREE, 40
    a = rng.normal(size=(n, n))
    dense = a @ a.T * np.tri(n, n, k).T * np.tri(n, n, k) + n * np.eye(n)
    dense = np.triu(np.tril(dense, k), -k)
    dense = 0.5 * (dense + dense.T)
    ab = np.zeros((k + 1, n))
    for d in range(k + 1):
        ab[k - d, d:] = np.diag(dense, d)
    rhs = rng.normal(size=(n, 9))
    ref = solveh_banded(ab, rhs, check_finite=False)
    assert np.array_equal(solve_spd_banded(ab.copy(), rhs.copy())[0], ref)
    bad = ab.copy()
    bad[k, 7] = -1.0
    with pytest.raises(np.linalg.LinAlgError):
        solve_spd_banded(bad, rhs.copy())


def test_agrees_with_the_samplers_length_is_agrees():
    edge = Part.makeCircle(2.0, V(1, 0, 0), V(0, 0, 1))
    for shift, expect in ((0.0, True), (1e-3, False)):
        for length in (None, max(edge.Length, 1e-300)):
            crv = EdgeCurve.of(edge, check=False)
            crv.data = (crv.data[0] + shift,) + crv.data[1:]
            assert crv.agrees(length) is expect
    crv = EdgeCurve.of(edge, check=False)
    crv.data = (crv.data[0] + 1e-12,) + crv.data[1:]
    assert crv.agrees(edge.Length) is True
    crv = EdgeCurve.of(edge, check=False)
    crv.data = (crv.data[0] + 1e-12,) + crv.data[1:]
    assert crv.agrees(1e-6) is False                 # the length sets the tolerance


def _foot_points_plain(evaluate, uv0, target, scale, steps=jet_project.MAX_STEPS):
    """Gauss-Newton foot points with the index of every point gathered in every pass
    (the plain loop the first-pass shortcut of foot_points must reproduce)."""
    d1 = evaluate(uv0, 1)
    step, _ = jet_project._solve_tangent(d1[:, 1], d1[:, 2], target - d1[:, 0])
    uv = uv0 + step
    jets = evaluate(uv, 2)
    todo, last = np.arange(uv.shape[0]), np.zeros(uv.shape[0])
    for _ in range(steps - 1):
        d = jets[todo]
        step, _ = jet_project._solve_tangent(d[:, 1], d[:, 2], target[todo] - d[:, 0])
        moved = np.linalg.norm(step[:, :1] * d[:, 1] + step[:, 1:] * d[:, 2], axis=1)
        big = ~(moved <= jet_project.PROJECT_RTOL * scale[todo])
        todo = todo[big]
        if todo.size == 0:
            break
        last[todo] = moved[big]
        uv[todo] += step[big]
        jets[todo] = evaluate(uv[todo], 2)
    done = np.ones(uv.shape[0], dtype=bool)
    done[todo] = False
    last[done] = 0.0
    return uv, jets, last


@pytest.mark.parametrize("far", [0.0, 0.05])
def test_foot_points_are_the_plain_gauss_newton_loop(far):
    """Bit for bit, from the pcurve's start and (far > 0) from starts moved off it so that
    some points take more steps and some do not converge in MAX_STEPS."""
    ordered, sms = _samplers("ellipsoid")
    sm = [s for s in sms if s.edge3d is not None][0]
    x = np.linspace(0.0, 1.0, 57)
    t = sm.edge_param(x)[0]
    uv0 = sm.pcurve.points(t) + far * np.sin(7 * x)[:, None] * np.array([1.0, -0.6])
    pts, scale = sm.edge3d.points(t), np.full(x.size, sm.scale)
    uv, jets, moved, _ = jet_project.foot_points(sm.surface, uv0.copy(), pts, scale)
    ref = _foot_points_plain(sm.surface, uv0.copy(), pts, scale)
    assert np.array_equal(uv, ref[0]) and np.array_equal(jets, ref[1])
    assert np.array_equal(moved, ref[2])
    if far:                            # several passes, some points left unconverged
        assert np.any(moved > 0) and np.any(moved == 0)
    for steps in (1, 2):                                   # MAX_STEPS - 1 = 0, 1 passes
        old = jet_project.MAX_STEPS
        try:
            jet_project.MAX_STEPS = steps
            got = jet_project.foot_points(sm.surface, uv0.copy(), pts, scale)
        finally:
            jet_project.MAX_STEPS = old
        ref = _foot_points_plain(sm.surface, uv0.copy(), pts, scale, steps)
        assert all(np.array_equal(a, b) for a, b in zip(got[:3], ref))


def _quotient_plain(hom):
    """NURBS Book eq. 4.20 on the (m, jets, 4) array as it is (strided columns)."""
    a, w = hom[:, :, :3], hom[:, :, 3:]
    iw = 1.0 / w[:, 0]
    out = np.empty(a.shape)
    s = out[:, 0] = a[:, 0] * iw
    if hom.shape[1] == 1:
        return out
    su = out[:, 1] = (a[:, 1] - w[:, 1] * s) * iw
    sv = out[:, 2] = (a[:, 2] - w[:, 2] * s) * iw
    if hom.shape[1] > 3:
        out[:, 3] = (a[:, 3] - 2 * w[:, 1] * su - w[:, 3] * s) * iw
        out[:, 4] = (a[:, 4] - w[:, 1] * sv - w[:, 2] * su - w[:, 4] * s) * iw
        out[:, 5] = (a[:, 5] - 2 * w[:, 2] * sv - w[:, 5] * s) * iw
    return out


@pytest.mark.parametrize("jets", [1, 3, 6])
def test_quotient_in_the_row_layout_is_the_plain_quotient(jets):
    from freecad_polarfill.freecad import jet_eval
    rng = np.random.default_rng(40 + jets)
    hom = rng.normal(size=(301, jets, 4))
    hom[:, 0, 3] = rng.uniform(0.2, 3.0, 301)
    got = jet_eval._quotient2(hom)
    assert got.shape == (301, jets, 3) and got.flags.c_contiguous
    assert np.array_equal(got, _quotient_plain(hom))


def test_normal_part_is_the_projection_on_the_unit_normal():
    """The geodesic E's normal part with the cross product and norm written out equals
    the one with np.cross and np.linalg.norm, bit for bit (strided inputs, as the
    surface jets give them, and scales far apart)."""
    from freecad_polarfill.freecad import jet_eval
    rng = np.random.default_rng(44)
    jets = rng.normal(size=(613, 6, 3)) * 10.0 ** rng.uniform(-4, 4, (613, 1, 1))
    e, su, sv = jets[:, 3], jets[:, 1], jets[:, 2]
    n = np.cross(su, sv)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    ref = np.einsum("md,md->m", e, n)[:, None] * n
    assert np.array_equal(jet_eval._normal_part(e, su, sv), ref)
    assert np.abs(np.einsum("md,md->m", jet_eval._normal_part(e, su, sv), su)).max() \
        <= 1e-12 * np.abs(e).max() * np.abs(su).max()


def _refine_nested_plain(knots, x, ratio):
    """The nested refinement by np.repeat and np.searchsorted (the definition)."""
    k, sub = jet_fit.FIT_DEGREE, jet_fit._SUBSTEPS.size
    br = jet_fit._distinct(knots)
    worst = ratio.reshape(br.size - 1, sub // 2).max(axis=1)
    worst[np.isnan(worst)] = np.inf
    parts = np.ones(worst.size, dtype=np.int64)
    fail = worst > 1.0
    rate, safety = jet_fit.NESTED_RATE, jet_fit.NESTED_SAFETY
    parts[fail] = np.clip(np.ceil(safety * worst[fail] ** (1.0 / rate)), 2,
                          jet_fit.REFINE_MAX_FACTOR)
    per = np.repeat(parts, sub)
    first = np.repeat(np.cumsum(per) - per, per)
    q = np.arange(first.size) - first
    new = np.empty(first.size + 1)
    new[:-1] = np.repeat(x[:-1], per) + (q / np.repeat(per, per)) * np.repeat(np.diff(x), per)
    new[-1] = x[-1]
    mult = np.ones(int(parts.sum()) - 1, dtype=np.int64)
    inner = br[1:-1]
    mult[np.cumsum(parts)[:-1] - 1] = (np.searchsorted(knots, inner, side="right")
                                       - np.searchsorted(knots, inner, side="left"))
    out = np.concatenate((np.zeros(k + 1), np.repeat(new[sub:-1:sub], mult), np.ones(k + 1)))
    return out, new, np.append(q != 0, False)


@pytest.mark.parametrize("seed", range(4))
def test_nested_refinement_is_its_definition(seed):
    """Two rounds from knots with breaks of several multiplicities, ratios spanning
    passes, small and huge misses and NaN: the same knots, grid and fresh mask."""
    rng = np.random.default_rng(90 + seed)
    breaks = [(0.31, 0), (0.5, 2), (0.77, -1)][:seed]
    knots = jet_fit._fit_knots(5 + 3 * seed, breaks)
    x = jet_fit._grid(knots)
    for _ in range(2):
        ratio = 10.0 ** rng.uniform(-3, 3, x.size // 2)
        ratio[rng.integers(0, ratio.size, 2)] = np.nan
        got = jet_fit._refine_nested(knots, x, ratio)
        ref = _refine_nested_plain(knots, x, ratio)
        assert all(np.array_equal(a, b) for a, b in zip(got, ref))
        assert np.array_equal(got[1][~got[2]], x)               # the old grid, bit for bit
        knots, x = got[0], got[1]


@pytest.mark.parametrize("name", sorted(HOLES))
def test_skipped_sides_find_the_crossings_of_the_full_search(name, monkeypatch):
    sms = [sm for sm in _samplers(name)[1] if sm.lines]
    got = jet_sample._pcurve_crossings_of(sms)
    skipped = [sm._line_gaps()[0] is None for sm in sms]
    monkeypatch.setattr(jet_sample._PCurve, "pole_box", lambda self: None)
    assert not any(sm._line_gaps()[0] is None for sm in sms)
    ref = jet_sample._pcurve_crossings_of(sms)
    assert len(got) == len(ref) == len(sms)
    for a, b, skip in zip(got, ref, skipped):
        assert (a is None) == (b is None)
        if skip:
            assert a is None
        if a is not None:
            assert all(np.array_equal(p, q) for p, q in zip(a, b))
    assert sum(skipped) == {"ellipsoid": 2, "bspline": 0}[name]     # every hexagon side crosses
    assert any(f is not None for f in got)


@pytest.mark.parametrize("name", sorted(HOLES))
def test_pole_box_holds_the_pcurve(name):
    for sm in _samplers(name)[1]:
        lo, hi = sm.pcurve.pole_box()
        t = np.linspace(sm.pcurve.a, sm.pcurve.b, 401)
        pts = sm.pcurve.points(t)
        size = float((hi - lo).max())
        assert size > 0.0
        assert np.all(pts >= lo - 1e-12 * size) and np.all(pts <= hi + 1e-12 * size)
