"""The component-major (jets, 3, m) paths of the jet extraction against the row-major
definitions they replace, bit for bit: the B-spline evaluator's de Boor path (v-contraction
by einsum, quotient rule; its patch path to 1e-13), the foot points' normal equations, the
foot points themselves and the chain rule with the geodesic E.  Seeded random data and the bench's B-spline hexagon and
rational ellipsoid faces (a surface C^1 at its equator, periodic in u)."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_eval, jet_project, jet_sample  # noqa: E402
from freecad_polarfill.freecad.analytic import JET_K, JET_L  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = {
    "bspline": hs.bspline_hexagon_hole,
    "ellipsoid": lambda: hs.bench_hole("ellipsoid_hole"),
}


def _evaluator_plain(ev, uv, order):
    """The row-major evaluation: A_k(u) (m, nv, width) contracted with the v-basis rows by
    einsum per partial, then the quotient rule on (m, jets, 4) (the definition)."""
    u, v = ev._uv_rows(uv)
    m, n = u.size, order + 1
    jets = (1, 3, 6)[order]
    rv = [ev.basis_v(v, k) for k in range(n)]
    au = [ev.rows_u(u, k).reshape(m, ev.nv, ev.width) for k in range(n)]
    hom = np.empty((m, jets, ev.width))
    for i in range(jets):
        np.einsum("mj,mjc->mc", rv[JET_L[i]], au[JET_K[i]], out=hom[:, i])
    return jet_eval._quotient2(hom) if ev.rational else hom


def _face_evaluator(name):
    pair = holes.order_hole(HOLES[name]())[0]
    ev = jet_eval._surface_evaluator(pair.face)
    u0, u1, v0, v1 = pair.face.ParameterRange
    return ev, (u0, u1, v0, v1)


@pytest.mark.parametrize("name", sorted(HOLES))
@pytest.mark.parametrize("order", [0, 1, 2])
def test_net_evaluator_is_the_einsum_contraction(name, order):
    """The de Boor path (degrees above PATCH_MAX_DEGREE; here forced) bit for bit; the
    patches' power forms (these faces' degrees 3 and 2) within 1e-13 of it."""
    ev, (u0, u1, v0, v1) = _face_evaluator(name)
    assert isinstance(ev, jet_eval._NetEvaluator) and ev.patches is not None
    patches, ev.patches = ev.patches, None
    rng = np.random.default_rng(7 + order)
    uv = np.column_stack([rng.uniform(u0 - 0.3 * (u1 - u0), u1 + 0.3 * (u1 - u0), 517),
                          rng.uniform(v0, v1, 517)])
    knots = np.unique(ev.kv)                          # on the v-knots too (ends, C^1 lines)
    uv[:knots.size, 1] = knots
    ref = _evaluator_plain(ev, uv, order)
    got = ev(uv, order)
    cm = ev.cm(uv, order)
    assert got.shape == ref.shape == (517, (1, 3, 6)[order], 3) and got.flags.c_contiguous
    assert np.array_equal(got, ref)
    assert cm.flags.c_contiguous and np.array_equal(cm, ref.transpose(1, 2, 0))
    assert np.isfinite(got).all() and np.abs(got[:, 0]).max() > 0.1
    ev.patches = patches
    fast = ev.cm(uv, order)
    scale = np.abs(cm).max(axis=(1, 2))                 # per partial
    assert fast.shape == cm.shape and fast.flags.c_contiguous
    assert (np.abs(fast - cm).max(axis=(1, 2)) <= 1e-13 * scale).all()


def test_solve_tangent_in_columns_is_the_einsum_solve():
    """Scales far apart and singular rows (su equal to sv, zero rows: solution 0)."""
    rng = np.random.default_rng(21)
    m = 733
    jets = rng.normal(size=(m, 6, 3)) * 10.0 ** rng.uniform(-4, 4, (m, 1, 1))
    jets[:9, 2] = jets[:9, 1]                      # parallel: det exactly 0
    jets[9:12, 1:3] = 0.0
    rhs = rng.normal(size=(m, 3))
    ref, ref_det = jet_project._solve_tangent(jets[:, 1], jets[:, 2], rhs)
    cm = np.ascontiguousarray(jets.transpose(1, 2, 0))
    got, det = jet_project._solve_tangent_cm(cm[1], cm[2], np.ascontiguousarray(rhs.T))
    assert np.array_equal(got.T, ref) and np.array_equal(det, ref_det)
    assert np.all(got[:, :12] == 0.0) and np.abs(got[:, 12:]).max() > 0.0
    # the plain definition: np.einsum's dots, np.where's guard
    g = [np.einsum("md,md->m", a, b) for a, b in ((jets[:, 1], jets[:, 1]),
                                                    (jets[:, 1], jets[:, 2]),
                                                    (jets[:, 2], jets[:, 2]))]
    d = g[0] * g[2] - g[1] * g[1]
    assert np.array_equal(d, det)


@pytest.mark.parametrize("name", sorted(HOLES))
def test_foot_points_in_columns_are_the_row_foot_points(name):
    """foot_points (the row-major API, now through foot_points_cm) against the plain
    Gauss-Newton loop on the row-major evaluator, with and without extra points."""
    ordered = holes.order_hole(HOLES[name]())
    cache, x = {}, np.linspace(0.0, 1.0, 53)
    sms = [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]
    sm = next(s for s in sms if s.edge3d is not None)
    t = sm.edge_param(x)[0]
    uv0, pts = sm.pcurve.points(t), sm.edge3d.points(t)
    uv0 = uv0 + np.random.default_rng(3).normal(0, 1e-4, uv0.shape)
    scale = np.full(x.size, sm.scale)
    sm.surface.patches = None            # the de Boor path, bit for bit the einsum definition
    plain = lambda uv, order=2: _evaluator_plain(sm.surface, uv, order)  # noqa: E731
    ref = jet_project.foot_points(plain, uv0.copy(), pts, scale)
    got = jet_project.foot_points(sm.surface, uv0.copy(), pts, scale)
    extra = uv0[::7] + 1e-3
    with_extra = jet_project.foot_points(sm.surface, uv0.copy(), pts, scale, extra=extra)
    for a, b, c in zip(ref, got, with_extra):
        assert np.array_equal(a, b) and np.array_equal(a, c)
    assert np.array_equal(with_extra[4], plain(extra))
    assert np.abs(ref[1][:, 0] - pts).max() < 1e-6 * sm.scale


def _combine_plain(d, duv, continuity, geodesic):
    """The row-major chain rule with np.cross / np.linalg.norm / einsum (the definition)."""
    du, dv = -duv[:, 1], duv[:, 0]
    out = np.zeros((d.shape[0], 9))
    out[:, 0:3] = d[:, 0]
    out[:, 3:6] = d[:, 1] * du[:, None] + d[:, 2] * dv[:, None]
    if continuity >= 2:
        e = (d[:, 3] * (du ** 2)[:, None] + 2 * d[:, 4] * (du * dv)[:, None]
             + d[:, 5] * (dv ** 2)[:, None])
        g = np.broadcast_to(geodesic, du.shape)
        n = np.cross(d[g, 1], d[g, 2])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        e[g] = np.einsum("md,md->m", e[g], n)[:, None] * n
        out[:, 6:9] = e
    return out


@pytest.mark.parametrize("continuity,geodesic", [(1, False), (2, False), (2, True),
                                                 (2, "mixed")])
def test_combine_in_columns_is_the_row_chain_rule(continuity, geodesic):
    rng = np.random.default_rng(31)
    m = 641
    d = rng.normal(size=(m, 6, 3)) * 10.0 ** rng.uniform(-3, 3, (m, 1, 1))
    duv = rng.normal(size=(m, 2))
    geo = rng.random(m) < 0.4 if geodesic == "mixed" else geodesic
    ref = _combine_plain(d, duv, continuity, geo)
    got = jet_sample._combine(d, duv, continuity, geo)
    cm = jet_sample._combine_cm(np.ascontiguousarray(d.transpose(1, 2, 0)), duv, continuity,
                                geo)
    assert np.array_equal(got, ref) and np.array_equal(cm.T, ref)
    if continuity < 2:
        assert np.all(got[:, 6:] == 0.0)


@pytest.mark.parametrize("kind", ["Plane", "Cylinder", "Cone", "Sphere", "Toroid"])
@pytest.mark.parametrize("order", [0, 1, 2])
def test_analytic_component_major_is_its_jets(kind, order):
    """Analytic.cm (one einsum per u-order on contiguous rows) against Analytic.jets (the
    gathered einsum), bit for bit, on a moved and scaled surface of each kind."""
    from freecad_polarfill.freecad.analytic import Analytic
    s = getattr(Part, kind)()
    s.scale(FreeCAD.Vector(), 2.5)
    s.rotate(FreeCAD.Placement(FreeCAD.Vector(1, -2, 0.5), FreeCAD.Rotation(20, 35, -10)))
    an = Analytic.of(s)
    rng = np.random.default_rng(50 + order)
    uv = rng.uniform(-1.5, 1.5, (389, 2))
    ref = an.jets(uv, order)
    got = an.cm(uv, order)
    assert got.shape == (ref.shape[1], 3, 389) and got.flags.c_contiguous
    assert np.array_equal(got, ref.transpose(1, 2, 0)) and np.array_equal(an(uv, order), ref)
    assert np.abs(ref[:, 0]).max() > 0.1
