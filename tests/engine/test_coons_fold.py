"""Coons patches must not fold next to their edges (micro-folds from the §7 steps).

Two causes, both seen on the Part faces as a G1 error a projection's parameter
error (1e-9 .. 1e-7) inside an edge while the edge itself was G1:

* a side with a C0 knot close to a corner (a loop joined from edges): the
  tangential term of the boundary cross derivative was confined to the first
  piece, a turn of the field 100x faster than the patch (capsule junction:
  ``|D'(0)| = 310``, ``|D| = 1.3``); :func:`splines.tangent_field` keeps it
  continuous across G1 joins;
* the twist change of §7.2 made over one short span: its tangential part can be
  spread over the field in its own tangent planes (:mod:`coons.twist`, opt-in
  ``impose_batch(..., spread=True)``: it still breaks a flat seam hole and the
  knot growth with epsilon on the box corner, so it is off by default).
No FreeCAD.
"""
import numpy as np
import pytest

from coons_cases import sphere_hole
from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.coons import compat, fill as cf, splines
from freecad_polarfill.methods.coons.fill import fill
from freecad_polarfill.methods.coons.spline4 import Spline
from freecad_polarfill.methods.coons.splines import angle_deg, hodograph, tangent_field, to3
from freecad_polarfill.nurbs import Curve


def inward_turn(surfs, h, m=97):
    """Largest angle (deg) between a patch's normal on its edges u = 0, v = 0 and a step h inside."""
    s = np.linspace(0.02, 0.98, m)
    z = np.zeros_like(s)
    worst = 0.0
    for S in surfs:
        for (u0, v0), (u1, v1) in (((s, z), (s, z + h)), ((z, s), (z + h, s))):
            worst = max(worst, float(angle_deg(cf._normals(S, u0, v0)[1],
                                               cf._normals(S, u1, v1)[1]).max()))
    return worst


def sphere_with_c0_knot(at=0.02, split=0.03):
    """Sphere triangle whose sides are each joined from two pieces of one arc, cut at
    ``split`` and put at parameter ``at``: the same arcs, a C0 knot of multiplicity 2
    whose speeds differ 1.5x (a G1 join, as a loop joined from edges)."""
    from coons_cases import sphere_field
    base = sphere_hole(3)
    sides = []
    for s in base.sides:
        a, b = s.C.split(split)
        cpw = np.concatenate([a.cpw, b.cpw[1:]])
        C = Curve.from_homogeneous(2, [0, 0, 0, at, at, 1, 1, 1], cpw, rational=True)
        sides.append(Side(C, sphere_field(C), None, name=s.name))
    return Hole(sides)


def test_tangent_field_is_continuous_and_tangent():
    """On a rational circle arc joined from two pieces of different speed, G is continuous,
    starts as H' and has the 3D direction of the tangent everywhere."""
    s = np.sqrt(0.5)
    C = Curve(2, [0, 0, 0, 0.3, 0.3, 1, 1, 1],
              np.array([[1, 0, 0], [1, 1, 0], [0, 1, 0], [-1, 1, 0], [-1, 0, 0]], float),
              np.array([1, s, 1, s, 1]))
    H = Spline(C.degree, C.knots, C.cpw)
    dH = hodograph(H)
    G, ab = tangent_field(H, dH)
    assert G is not None and ab[0] > 0
    t = np.linspace(0, 1, 401)
    h, d, g = H(t), dH(t), G(t)
    ang = angle_deg(to3(h, d), to3(h, g))
    assert ang.max() < 1e-9
    assert np.allclose(G(np.array([0.0]))[0], dH(np.array([0.0]))[0], atol=1e-12)
    jump = np.abs(G(np.array([0.3 - 1e-9])) - G(np.array([0.3 + 1e-9]))).max()
    assert jump < 1e-7                                        # dH itself jumps
    assert np.abs(dH(np.array([0.3 - 1e-9])) - dH(np.array([0.3 + 1e-9]))).max() > 0.1


def test_tangent_field_refuses_a_crease():
    C = Curve(2, [0, 0, 0, 0.5, 0.5, 1, 1, 1],
              np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [2, 2, 0]], float))
    H = Spline(C.degree, C.knots, C.cpw)
    assert tangent_field(H, hodograph(H))[0] is None


@pytest.fixture(scope="module")
def c0_fills():
    hole = sphere_with_c0_knot()
    new = fill(hole, angular_tolerance=0.1, measure=True)
    orig = splines.tangent_field
    try:
        from freecad_polarfill.methods.coons import bcross
        bcross.tangent_field = lambda H, dH: (None, None)        # the confined corner term
        old = fill(hole, angular_tolerance=0.1, measure=True)
    finally:
        bcross.tangent_field = orig
    return new, old


def test_c0_knot_next_to_a_corner_does_not_fold(c0_fills):
    (surfs, rep), (old_surfs, old_rep) = c0_fills
    assert rep["engine_g1_max_deg"] <= 0.1 and rep["min_weight"] > 0
    assert rep["engine_g1_inside_max_deg"] <= 0.1 and rep["engine_g0_max"] <= 1e-8
    # the normal a short step inside stays with the edge's: no strip turning fast
    assert inward_turn(surfs, 1e-6) <= 0.01
    assert inward_turn(surfs, 1e-4) <= 0.1
    # the confined tangential term folded it (the measure sees the fold)
    assert inward_turn(old_surfs, 1e-4) > 10 * inward_turn(surfs, 1e-4)


def test_engine_g1_sees_a_fold_just_inside(c0_fills):
    """The report's ``engine_g1_inside_max_deg`` (a step inside the edges) sees a micro-fold."""
    (_, rep), (old_surfs, old_rep) = c0_fills
    flat = old_rep["singular_corners"]
    hole = sphere_with_c0_knot()
    from freecad_polarfill.methods.coons.prepare import prepare
    ref = cf._Reference([p for s in prepare(hole) for p in s.pieces])
    on_edge = max(cf._metrics(old_surfs, ref, flat, step=0.0)[1:3])
    inside = cf._metrics(old_surfs, ref, flat, step=1e-4)[3]
    assert inside > 10 * on_edge
    assert rep["engine_g1_inside_max_deg"] <= 0.1


@pytest.mark.parametrize("eps", [1.0, 0.1, 0.01])
def test_spread_twist_needs_fewer_knots_and_keeps_epsilon(eps, monkeypatch):
    """The tangential part of the twist change spread over the field: G1 within epsilon
    (also a step inside), weights > 0, fewer knots than Yang's step 3 alone, and no
    steeper turn next to the edges."""
    hole = sphere_hole(3)
    plain, prep = fill(hole, angular_tolerance=eps, measure=True)
    monkeypatch.setattr(compat.impose_batch, "__defaults__", (True,))    # off by default
    surfs, rep = fill(hole, angular_tolerance=eps, measure=True)
    assert rep["engine_g1_max_deg"] <= eps and rep["min_weight"] > 0
    assert rep["knots_inserted_total"] <= prep["knots_inserted_total"]
    assert inward_turn(surfs, 1e-4) <= inward_turn(plain, 1e-4) * 1.05 + 1e-4
    if eps == 0.01:
        assert rep["knots_inserted_total"] < prep["knots_inserted_total"]
        # plain (Yang's step 3 on the inner fields raised to the patch degree,
        # fill.raised): 0.192 deg (0.435 when they were imposed as cubics); spread 0.104
        assert inward_turn(surfs, 1e-3) < 0.6 * inward_turn(plain, 1e-3)
