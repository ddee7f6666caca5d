"""The jets' reads of FreeCAD geometry (freecad/jet_eval.py, jet_edge.py, holes.py): the
cheaper reads give the same numbers as the plain ones, bit for bit."""
import sys
import random

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from bench import cases  # noqa: E402
from freecad_polarfill.errors import HoleError  # noqa: E402
from freecad_polarfill.freecad import holes, jet_edge, jet_eval, jets  # noqa: E402

import _hole_shapes as hs  # noqa: E402


def _net_plain(bs):
    """Degrees, flat knots and homogeneous net from getPoles and getWeights (the definition)."""
    ku = np.repeat(bs.getUKnots(), bs.getUMultiplicities())
    kv = np.repeat(bs.getVKnots(), bs.getVMultiplicities())
    pts = np.array([[[p.x, p.y, p.z] for p in row] for row in bs.getPoles()])
    w = np.array(bs.getWeights())
    return bs.UDegree, bs.VDegree, ku, kv, np.concatenate([pts * w[..., None], w[..., None]],
                                                          axis=-1)


def _surfaces():
    """A rational periodic surface (the bench's ellipsoid, opened), a rational torus
    NURBS, a non-square non-rational one and a seeded random non-rational 7 x 5 net."""
    ell = holes.find_holes(cases.ellipsoid_hole().shape)[0][0].face.Surface
    torus = Part.makeTorus(3.0, 1.0).Faces[0].toNurbs().Faces[0].Surface
    hexagon = [p for p in holes.find_holes(hs.bspline_ngon_shell(6)) if len(p) >= 6][0]
    rng = np.random.default_rng(5)
    pts = [[V(float(i), float(j), float(z)) for j, z in enumerate(row)]
           for i, row in enumerate(rng.uniform(-1, 1, (7, 5)))]
    rand = Part.BSplineSurface()
    rand.buildFromPolesMultsKnots(pts, [4, 1, 1, 1, 4], [4, 1, 4], [0, 0.2, 0.5, 0.7, 1],
                                  [0, 0.4, 1], False, False, 3, 3)
    return [jet_eval._open_copy(s) for s in (ell, torus, hexagon[0].face.Surface, rand)]


@pytest.mark.parametrize("k", range(4))
def test_net_from_poles_and_weights_is_the_plain_net(k):
    bs = _surfaces()[k]
    got, ref = jet_eval._net(bs), _net_plain(bs)
    assert got[:2] == ref[:2]
    assert all(np.array_equal(a, b) for a, b in zip(got[2:], ref[2:]))
    assert got[4].shape == (bs.NbUPoles, bs.NbVPoles, 4)


def test_evaluator_with_the_callers_surface_is_the_same():
    """_surface_evaluator / _surface_breaks given face.Surface (read once) give the same
    jets and knot lines as reading it themselves."""
    face = holes.find_holes(cases.ellipsoid_hole().shape)[0][0].face
    uv = np.array([[0.3, 0.4], [1.2, 0.9], [2.5, -0.3]])
    s = face.Surface
    assert np.array_equal(jet_eval._surface_evaluator(face, s)(uv),
                          jet_eval._surface_evaluator(face)(uv))
    assert jet_eval._surface_breaks(face, s) == jet_eval._surface_breaks(face)


def _plain_bspline(crv):
    """EdgeCurve._bspline as it was: always a copy made non-periodic, knots read twice."""
    bc = crv.copy()
    if bc.isPeriodic():
        bc.setNotPeriodic()
    flat = np.repeat(bc.getKnots(), bc.getMultiplicities())
    pw = np.array(bc.getPolesAndWeights(), dtype=float).reshape(-1, 4)
    return flat, pw, bc.Degree


@pytest.mark.parametrize("periodic", [False, True])
def test_edge_bspline_reads_the_curve_once(periodic):
    """An open and a periodic (rational) B-spline edge: the same flat knots, poles and
    values as the copy-always construction, and the edge's curve left unchanged."""
    if periodic:                             # a closed rational cubic through 6 poles
        crv = Part.BSplineCurve()
        poles = [V(np.cos(a), np.sin(a), 0.1 * k) for k, a in enumerate(np.arange(6) * np.pi / 3)]
        crv.buildFromPolesMultsKnots(poles, [1] * 7, np.linspace(0, 1, 7).tolist(), True, 3,
                                     [1.0, 1.5, 0.8, 1.2, 1.0, 2.0])
        assert crv.isPeriodic() and crv.isRational()
    else:
        crv = [p for p in holes.find_holes(hs.bspline_ngon_shell(6)) if len(p) >= 6][0][0] \
            .edge.Curve
    edge = crv.toShape()
    ec = jet_edge.EdgeCurve.of(edge)
    flat, pw, degree = _plain_bspline(edge.Curve)
    assert np.array_equal(ec.fast.t, flat) and ec.fast.k == degree
    rational = bool(np.ptp(pw[:, 3]) > 0)
    coef = np.column_stack([pw[:, :3] * pw[:, 3:], pw[:, 3]]) if rational else pw[:, :3]
    assert np.array_equal(ec.fast.c, coef)
    assert np.array_equal(ec.knots, np.asarray(edge.Curve.getKnots()))
    assert ec.mults == list(edge.Curve.getMultiplicities())
    assert edge.Curve.isPeriodic() == crv.isPeriodic()
    a, b = edge.ParameterRange
    t = np.linspace(a, b, 9)
    ref = np.array([tuple(edge.valueAt(float(x))) for x in t])
    assert np.abs(ec.points(t) - ref).max() <= 1e-12 * max(edge.Length, 1.0)


def _chain_plain(pool, tol):
    """holes._chain as it was, on numpy arrays (the definition of the next side)."""
    loop = [pool.pop(0)]
    start = loop[0].endpoints()[0]
    while True:
        end = loop[-1].endpoints()[1]
        if np.linalg.norm(end - start) <= tol:
            return loop
        ends = np.array([p.endpoints() for p in pool])
        dist = np.linalg.norm(ends - end, axis=2) + np.array([0.0, 0.5 * tol])
        k, flip = np.unravel_index(int(np.argmin(dist)), dist.shape)
        if dist[k, flip] > 1.5 * tol:
            raise HoleError("open")
        p = pool.pop(int(k))
        loop.append(p.reversed() if flip else p)


def _key(loop):
    return [(p.edge.hashCode(), p.sense, p.flipped) for p in loop]


@pytest.mark.parametrize("seed", range(6))
def test_chain_on_floats_is_the_numpy_chain(seed):
    """Shuffled sides of several holes, some reversed: the same loop (order, senses,
    flips) as the numpy formulation, and the same hole size recorded by order_hole."""
    shapes = [hs.sphere_ngon_shell(7), hs.fillet_corner_shell(),
              [p for p in holes.find_holes(hs.bspline_ngon_shell(6)) if len(p) >= 6]]
    pick = shapes[seed % 3]
    hole = pick[0] if isinstance(pick, list) else holes.find_holes(pick)[0]
    rnd = random.Random(seed)
    pool = holes._oriented(holes._as_pairs(hole))
    pool = [p.reversed() if rnd.random() < 0.4 else p for p in pool]
    rnd.shuffle(pool)
    tol = holes._tolerance(pool)
    assert _key(holes._chain(list(pool), tol)) == _key(_chain_plain(list(pool), tol))
    ordered = holes.order_hole([(p.edge, p.face) for p in pool])
    box = hole[0].edge.BoundBox
    for p in hole[1:]:
        box.add(p.edge.BoundBox)
    assert all(p.hole_size == box.DiagonalLength for p in ordered)


def test_chain_names_the_open_end():
    """A loop with a side missing: HoleError naming the side where it stops."""
    hole = holes.find_holes(hs.sphere_ngon_shell(5))[0]
    with pytest.raises(HoleError, match="the hole is not closed: nothing starts where"):
        holes.order_hole([(p.edge, p.face) for p in hole[:-1]])


def test_jets_unchanged_by_the_reads():
    """The fitted jets of the ellipsoid (rational periodic net, 3D-curve foot points) are
    those of the plain net, bit for bit (the net is the only input that was re-read)."""
    pairs = holes.find_holes(cases.ellipsoid_hole().shape)[0]
    got = jets.engine_hole(pairs)
    real = jet_eval._net
    jet_eval._net = _net_plain
    try:
        ref = jets.engine_hole(pairs)
    finally:
        jet_eval._net = real
    for a, b in zip(got.sides, ref.sides):
        for ca, cb in ((a.C, b.C), (a.D, b.D), (a.E, b.E)):
            assert np.array_equal(ca.cpw, cb.cpw) and np.array_equal(ca.knots, cb.knots)


def _iso_jets_plain(surf, direction, c0, xa, xb, continuity=2, sigma=1.0):
    """Analytic.iso_jets of trigonometric along-directions as it was (np.linspace, the
    fixed basis built per call, broadcast weights): the reference."""
    from freecad_polarfill.freecad.analytic import _ONES3, _ZEROS3, _basis_1d
    fix = 0 if direction == "u" else 1
    n_fix = 3 if continuity >= 2 else 2
    signs = np.array([1.0, sigma, 1.0])[:n_fix, None, None]
    n_seg = max(1, int(np.ceil(abs(xb - xa) / (0.5 * np.pi) - 1e-9)))
    x = np.linspace(xa, xb, n_seg + 1)
    phi = 0.5 * (xb - xa) / n_seg
    knots = np.concatenate((_ZEROS3, (np.arange(1, n_seg) / n_seg).repeat(2), _ONES3))
    weights = np.empty(2 * n_seg + 1)
    weights[0::2], weights[1::2] = 1.0, np.cos(phi)

    def along(xx, k):
        f_fix = np.concatenate([_basis_1d(surf.kinds[fix], [c0], j) for j in range(n_fix)])
        spec = "ja,abd,mb->jmd" if fix == 0 else "jb,abd,ma->jmd"
        return np.einsum(spec, f_fix, surf.coef, _basis_1d(surf.kinds[1 - fix], xx, k))
    ends, slopes = along(x, 0) * signs, along(x[:-1], 1) * signs
    pts = np.empty((n_fix, 2 * n_seg + 1, 3))
    pts[:, 0::2] = ends
    pts[:, 1::2] = ends[:, :-1] + np.tan(phi) * slopes
    cpw = np.concatenate([pts * weights[:, None],
                          np.broadcast_to(weights[:, None], (n_fix, weights.size, 1))], axis=2)
    return knots, cpw


@pytest.mark.parametrize("span", [0.3, 1.5, 2.0, 3.1, 4.7, 6.2, -2.5])
def test_trig_iso_jets_are_the_plain_ones(span):
    """Iso-lines of a torus over 1 to 4 quarter-turn segments, both directions and
    continuities, either sign: the same knots and control points, bit for bit."""
    from freecad_polarfill.freecad.analytic import Analytic
    surf = Analytic.of(Part.Toroid())
    for direction, c0 in (("u", 0.7), ("v", -1.1)):
        for continuity, sigma in ((2, 1.0), (1, -1.0)):
            got = surf.iso_jets(direction, c0, 0.4, 0.4 + span, continuity, sigma)
            knots, cpw = _iso_jets_plain(surf, direction, c0, 0.4, 0.4 + span, continuity,
                                         sigma)
            assert len(got) == cpw.shape[0]
            for crv, ref in zip(got, cpw):
                assert np.array_equal(crv.knots, knots) and np.array_equal(crv.cpw, ref)
