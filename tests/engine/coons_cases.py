"""Analytic test holes for the Coons fill (no FreeCAD).

* ``sphere_hole(n)``: a cap of the unit sphere bounded by n circular arcs
  (plane sections), each an exact rational quadratic Bézier; the cross
  derivative is the exact rational field ``D = R^2 z - (P . z) P`` (the pole
  direction projected into the tangent plane), degree 4.
* ``paraboloid_hole(n)``: non-rational polynomial boundaries on
  ``z = -(x^2 + y^2) / 2`` with the polynomial field ``D = -(x, y, x f_x + y f_y)``.
"""
import numpy as np

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.nurbs import Curve
from freecad_polarfill.nurbs.product import product

BEZ2 = [0, 0, 0, 1, 1, 1]


def arc(q0, q1, base):
    """Minor arc of the circle through q0, q1 on the unit sphere, in the plane through base."""
    m = np.cross(q1 - base, q0 - base)
    m /= np.linalg.norm(m)
    c0 = np.dot(m, q0) * m
    a, b = q0 - c0, q1 - c0
    r = np.linalg.norm(a)
    gamma = 0.5 * np.arccos(np.clip(np.dot(a, b) / r ** 2, -1, 1))
    mid = (a + b) / np.linalg.norm(a + b)
    p1 = c0 + mid * r / np.cos(gamma)
    return Curve(2, BEZ2, np.array([q0, p1, q1]), np.array([1.0, np.cos(gamma), 1.0]))


def sphere_field(C):
    """Exact rational D = z - (P . z) P along a rational curve on the unit sphere."""
    X = Curve(C.degree, C.knots, C.cpw[:, :3])
    w = Curve(C.degree, C.knots, C.cpw[:, 3:])
    xz = Curve(C.degree, C.knots, C.cpw[:, 2:3])
    ww = product(w, w)
    zx = product(xz, X)
    num = np.outer(ww.points[:, 0], [0, 0, 1.0]) - zx.points
    return Curve.from_homogeneous(ww.degree, ww.knots,
                                  np.concatenate([num, ww.points], axis=1), rational=True)


def sphere_hole(n, polar_deg=50.0, base_z=-0.4, jitter=0.0, seed=0, elevate=0, refine=None):
    """n-sided cap of the unit sphere around the north pole, CCW seen from outside."""
    rng = np.random.default_rng(seed)
    phi = 2 * np.pi * np.arange(n) / n + jitter * rng.uniform(-1, 1, n) * np.pi / n
    th = np.radians(polar_deg) * (1 + jitter * rng.uniform(-0.2, 0.2, n))
    q = np.stack([np.sin(th) * np.cos(phi), np.sin(th) * np.sin(phi), np.cos(th)], 1)
    base = np.array([0.0, 0.0, base_z])
    sides = []
    for k in range(n):
        C = arc(q[k], q[(k + 1) % n], base)
        if elevate:
            C = C.elevate_degree(elevate)
        if refine is not None:
            C = C.refine(refine)
        sides.append(Side(C, sphere_field(C), None, name=f"Edge{k + 1}"))
    return Hole(sides)


def paraboloid_hole(n, radius=1.0, seed=0):
    """n-sided hole on z = -(x^2 + y^2)/2 with cubic planar boundaries lifted (degree 6)."""
    rng = np.random.default_rng(seed)
    phi = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.1, 0.1, n)
    q = radius * np.stack([np.cos(phi), np.sin(phi)], 1)
    sides = []
    for k in range(n):
        a, b = q[k], q[(k + 1) % n]
        mid = 0.5 * (a + b) * 1.15
        ctrl = np.array([a, a + (mid - a) * 0.7, b + (mid - b) * 0.7, b])   # planar cubic
        xy = Curve(3, [0, 0, 0, 0, 1, 1, 1, 1], ctrl)
        x = Curve(3, xy.knots, ctrl[:, :1])
        y = Curve(3, xy.knots, ctrl[:, 1:])
        r2 = product(x, x).points + product(y, y).points
        xx = x.elevate_degree(3).points
        yy = y.elevate_degree(3).points
        C = Curve(6, [0] * 7 + [1] * 7, np.concatenate([xx, yy, -0.5 * r2], 1))
        D = Curve(6, C.knots, np.concatenate([-xx, -yy, r2], 1))   # -(x, y, -(x^2+y^2))
        sides.append(Side(C, D, None, name=f"Edge{k + 1}"))
    return Hole(sides)


def _minor(q0, q1, c0, r):
    a, b = q0 - c0, q1 - c0
    gamma = 0.5 * np.arccos(np.clip(np.dot(a, b) / r ** 2, -1, 1))
    mid = (a + b) / np.linalg.norm(a + b)
    return c0 + mid * r / np.cos(gamma), np.cos(gamma)


def arc3(q0, m, q1):
    """Circular arc q0 -> m -> q1 as a two-segment rational quadratic (double knot at 1/2)."""
    nrm = np.cross(m - q0, q1 - q0)
    nrm /= np.linalg.norm(nrm)
    # circumcentre in the plane
    A = np.array([m - q0, q1 - q0, nrm])
    rhs = np.array([0.5 * (m @ m - q0 @ q0), 0.5 * (q1 @ q1 - q0 @ q0), nrm @ q0])
    c0 = np.linalg.solve(A, rhs)
    r = np.linalg.norm(q0 - c0)
    p1, w1 = _minor(q0, m, c0, r)
    p3, w3 = _minor(m, q1, c0, r)
    return Curve(2, [0, 0, 0, 0.5, 0.5, 1, 1, 1], np.array([q0, p1, m, p3, q1]),
                 np.array([1.0, w1, 1.0, w3, 1.0]))


def _on_sphere(polar_deg, phi):
    th = np.radians(polar_deg)
    return np.array([np.sin(th) * np.cos(phi), np.sin(th) * np.sin(phi), np.cos(th)])


def lens_hole(polar_deg=45.0, bulge_deg=35.0):
    """2-sided hole on the unit sphere: two arcs between opposite points."""
    q0, q1 = _on_sphere(polar_deg, 0.0), _on_sphere(polar_deg, np.pi)
    m0, m1 = _on_sphere(bulge_deg, np.pi / 2), _on_sphere(bulge_deg + 10, -np.pi / 2)
    sides = []
    for k, (a, m, b) in enumerate(((q0, m0, q1), (q1, m1, q0))):
        C = arc3(a, m, b)
        sides.append(Side(C, sphere_field(C), None, name=f"Edge{k + 1}"))
    return Hole(sides)


def circle_hole(polar_deg=40.0):
    """1-sided hole: a full small circle of the unit sphere (closed clamped NURBS)."""
    z = np.cos(np.radians(polar_deg))
    r = np.sin(np.radians(polar_deg))
    s = np.sqrt(0.5)
    xy = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1],
                   [1, 0]], float) * r
    pts = np.concatenate([xy, np.full((9, 1), z)], axis=1)
    w = np.array([1, s, 1, s, 1, s, 1, s, 1])
    C = Curve(2, [0, 0, 0, .25, .25, .5, .5, .75, .75, 1, 1, 1], pts, w)
    return Hole([Side(C, sphere_field(C), None, name="Edge1")])


def bumped_paraboloid_hole(n=5, seed=4, amp=3.0, side=0):
    """``paraboloid_hole(n)`` with a steep tangential bump ``g(t) C'(t)`` added to one
    side's cross derivative (same tangent planes, a field that turns fast near a corner).

    ``g`` is a cubic spline rising from 0 at t = 0 to ``amp`` at t ~ 0.06 and back to 0
    by t = 0.15; the field then is ``D + g C'`` (exact product, degree 8).
    """
    from freecad_polarfill.nurbs import make_compatible
    hole = paraboloid_hole(n, seed=seed)
    s = hole.sides[side]
    C, D = s.C, s.D
    g = Curve(3, [0, 0, 0, 0, 0.03, 0.06, 0.1, 0.15, 1, 1, 1, 1],
              np.array([[0.0], [0.0], [amp], [amp], [0.0], [0.0], [0.0], [0.0]]))
    dC = Curve(C.degree - 1, C.knots[1:-1],
               C.degree * np.diff(C.points, axis=0)
               / (C.knots[C.degree + 1:-1] - C.knots[1:-C.degree - 1])[:, None])
    gc = product(g, dC)
    D2, gc = make_compatible([D, gc])
    bumped = Side(C, Curve(D2.degree, D2.knots, D2.points + gc.points), None, name=s.name)
    sides = list(hole.sides)
    sides[side] = bumped
    return Hole(sides)


def mobius_sphere_hole(n=5, alpha=0.35, jitter=0.3, seed=7):
    """``sphere_hole(n)`` with Moebius-reparameterized sides (weights no longer 1 at the
    ends) and the exact sphere field of the new parameterization."""
    from freecad_polarfill.nurbs import reparam
    base = sphere_hole(n, jitter=jitter, seed=seed)
    sides = [Side(reparam.mobius(s.C, alpha), None, None, s.name) for s in base.sides]
    return Hole([Side(s.C, sphere_field(s.C), None, s.name) for s in sides])


def front_half(hole):
    """Yang sections 2-6 on ``hole``: (sides, out, inn, centre, inner curves, alphas, xa, xb)."""
    from freecad_polarfill.methods.coons.boundary import split_halves
    from freecad_polarfill.methods.coons.center import centre
    from freecad_polarfill.methods.coons.cross import inner_cross
    from freecad_polarfill.methods.coons.inner import inner_curves
    from freecad_polarfill.methods.coons.prepare import prepare
    data = prepare(hole)
    out, inn = split_halves(data)
    cen = centre(data)
    ci, alphas = inner_curves(cen, data)
    xa, xb = inner_cross(ci, out, inn, cen)
    return data, out, inn, cen, ci, alphas, xa, xb


def hyperplane_residual(ci, xa, xb, t):
    """Largest scaled det |X_a X_b CI' CI| over the inner curves at parameters t (Yang
    matrix 12): 0 where both sides' cross derivatives span one hyperplane with CI."""
    worst = 0.0
    for j in range(len(ci)):
        c = ci[j].evaluate(t, 1)
        M = np.stack([xa[j](t), xb[j](t), c[:, 1], c[:, 0]], axis=1)
        scale = np.prod(np.linalg.norm(M, axis=2), axis=1)
        worst = max(worst, float(np.abs(np.linalg.det(M) / scale).max()))
    return worst
