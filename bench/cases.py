"""Benchmark hole cases, built in FreeCAD (Part) in code.

Every case function returns a :class:`Case` ``(name, shape, description,
truth)``:

* ``shape`` is a valid ``Part.Shell`` whose free edges (edges bounding exactly
  one face) form exactly one closed loop: the hole;
* ``truth`` is the ``Part`` surface the hole was cut out of (so a fill can be
  compared with it), or None where no such surface exists.

Most cases are made the same way: a solid is cut with a tool (a prism, a box,
a ball) and the faces lying on the tool are dropped (:func:`open_by_cut`), so
the hole's neighbours keep the solid's original surfaces.

Cases
-----
``box_corner``        3 sides, a box corner with three equal fillets, the
                      spherical corner face removed (truth: that sphere).
``sphere_ngon(n)``    n = 3..8 sides, small-circle arcs on a sphere.
``sphere_round``      1 closed circle on a sphere.
``saddle_hole``       5 sides in a bicubic B-spline saddle.
``ellipsoid_hole``    4 sides in an exact rational (triaxial) ellipsoid.
``bumpy_hole``        6 sides in a bicubic B-spline bump field.
``cylinders_setback`` 6 sides: setback vertex blend of three fillet cylinders
                      (ball of radius 2r cut around the box corner).
``conic_hole``        4 sides, exact ellipse arcs on a cylinder.

Importing this module imports FreeCAD; it is bench/test code, not engine code.
"""
import math
import sys
from collections import namedtuple

_FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if _FREECAD_LIB not in sys.path:
    sys.path.append(_FREECAD_LIB)

import FreeCAD  # noqa: E402
import Part  # noqa: E402
import numpy as np  # noqa: E402

V = FreeCAD.Vector

Case = namedtuple("Case", "name shape description truth")

#: distance (model units) under which a face sample counts as on the tool
ON_TOOL_TOL = 1e-6


# --------------------------------------------------------------------------
# topology helpers (also used by tests and freecad_polarfill/demo.py)
# --------------------------------------------------------------------------

def edge_face_counts(shape):
    """How many face sides each (non-degenerate) edge of ``shape`` bounds.

    A seam edge counts twice for its face.  Edges are identified with
    ``isSame`` (orientation-independent), bucketed by ``hashCode``.

    Returns
    -------
    list of (Part.Edge, int)
    """
    buckets = {}
    for face in shape.Faces:
        for edge in face.Edges:
            if edge.Degenerated:
                continue
            uses = 2 if edge.isSeam(face) else 1
            bucket = buckets.setdefault(edge.hashCode(), [])
            for entry in bucket:
                if entry[0].isSame(edge):
                    entry[1] += uses
                    break
            else:
                bucket.append([edge, uses])
    return [(e, k) for bucket in buckets.values() for e, k in bucket]


def free_edges(shape):
    """The edges of ``shape`` that bound exactly one face, list of Part.Edge."""
    return [e for e, k in edge_face_counts(shape) if k == 1]


def free_loops(shape):
    """The free edges of ``shape`` grouped into connected, ordered chains.

    Returns
    -------
    list of list of Part.Edge
        One list per connected chain, edges in order along it
        (``Part.sortEdges``).
    """
    edges = free_edges(shape)
    return [list(chain) for chain in Part.sortEdges(edges)] if edges else []


def is_closed_loop(edges):
    """True when ``edges`` (one chain) make a closed wire."""
    try:
        return Part.Wire(edges).isClosed()
    except Part.OCCError:
        return False


def loop_tangents(edges):
    """Start and end points and unit tangents of each edge along the loop.

    The traversal direction is the one of ``Part.Wire(edges).OrderedEdges``
    with each edge's orientation taken into account.

    Returns
    -------
    list of (start_point, start_tangent, end_point, end_tangent), Vectors
    """
    wire = Part.Wire(edges)
    out = []
    for e in wire.OrderedEdges:
        a, b = e.ParameterRange
        ta, tb = e.tangentAt(a), e.tangentAt(b)
        pa, pb = e.valueAt(a), e.valueAt(b)
        if e.Orientation == "Reversed":
            pa, pb, ta, tb = pb, pa, -tb, -ta
        out.append((pa, ta, pb, tb))
    return out


def corner_angles(edges):
    """Interior angle in degrees at each corner of a closed loop.

    Corner k is where edge k ends and edge k + 1 starts (modulo n); the angle
    is the one between ``-T_k(end)`` and ``T_{k+1}(start)``, 180 for a smooth
    joint.  A one-edge loop has one corner (its own seam vertex).

    Returns
    -------
    list of float, length len(edges)
    """
    tang = loop_tangents(edges)
    angles = []
    for k, (_, _, _, t_end) in enumerate(tang):
        t_start = tang[(k + 1) % len(tang)][1]
        c = -(t_end.dot(t_start)) / max(t_end.Length * t_start.Length, 1e-300)
        angles.append(math.degrees(math.acos(max(-1.0, min(1.0, c)))))
    return angles


def edge_kind(edge):
    """A short name of the edge's curve type, e.g. 'Circle', 'BSplineCurve'."""
    if edge.Degenerated:
        return "Degenerated"
    try:
        return type(edge.Curve).__name__
    except TypeError:
        return "Unknown"


# --------------------------------------------------------------------------
# construction helpers
# --------------------------------------------------------------------------

def _sample_point(face):
    """A point on ``face``: the centroid of its largest mesh triangle."""
    pts, tris = face.tessellate(0.05 * max(face.BoundBox.DiagonalLength, 1e-9))
    p = np.array([[q.x, q.y, q.z] for q in pts])
    t = np.array(tris)
    areas = np.linalg.norm(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]), axis=1)
    c = p[t[int(np.argmax(areas))]].mean(axis=0)
    return V(*c)


def open_by_cut(solid, tool):
    """Cut ``tool`` out of ``solid`` and drop the faces that lie on the tool.

    Returns
    -------
    Part.Shell
        The remaining faces; their free edges are where the tool crossed the
        solid's boundary.
    """
    cut = solid.cut(tool)
    keep = [f for f in cut.Faces if not tool.isInside(_sample_point(f), ON_TOOL_TOL, True)]
    return Part.Shell(keep)


def polygon_prism(n, radius, origin, axis, length, phase=0.0):
    """A right prism on a regular n-gon.

    Parameters
    ----------
    n : int
    radius : float
        Circumradius of the polygon.
    origin : Vector
        Centre of the base polygon.
    axis : Vector
        Extrusion direction (any length; normalised).
    length : float
    phase : float
        Rotation of the first vertex about ``axis``, radians.
    """
    axis = V(axis).normalize()
    helper = V(0, 0, 1) if abs(axis.z) < 0.9 else V(1, 0, 0)
    e1 = axis.cross(helper).normalize()
    e2 = axis.cross(e1)
    pts = [origin + e1 * (radius * math.cos(phase + 2 * math.pi * k / n))
           + e2 * (radius * math.sin(phase + 2 * math.pi * k / n)) for k in range(n)]
    return Part.Face(Part.makePolygon(pts + [pts[0]])).extrude(axis * length)


def grid_surface(f, half=10.0, n=8, degree=3):
    """A clamped B-spline surface with poles ``(x, y, f(x, y))`` on a grid.

    Parameters
    ----------
    f : callable(x, y) -> z on numpy arrays
    half : float
        The grid covers ``[-half, half]^2``.
    n : int
        Poles per direction.
    degree : int
    """
    xs = np.linspace(-half, half, n)
    x, y = np.meshgrid(xs, xs, indexing="ij")
    z = f(x, y)
    poles = [[V(x[i, j], y[i, j], z[i, j]) for j in range(n)] for i in range(n)]
    nk = n - degree + 1
    knots = list(np.linspace(0.0, 1.0, nk))
    mults = [degree + 1] + [1] * (nk - 2) + [degree + 1]
    s = Part.BSplineSurface()
    s.buildFromPolesMultsKnots(poles, mults, mults, knots, knots,
                               False, False, degree, degree)
    return s


def _hole_in_surface(surface, sides, radius, depth=20.0, phase=0.3):
    """A slab under ``surface`` with an n-gon pocket through the surface only.

    The slab is the surface's face extruded by ``-depth`` along z; the prism
    pocket starts half-way down the slab, so after dropping its faces the only
    free-edge loop is the hole in the top face.
    """
    slab = Part.Face(surface).extrude(V(0, 0, -depth))
    zmin = surface.value(0.5, 0.5).z - 0.5 * depth
    prism = polygon_prism(sides, radius, V(0, 0, zmin), V(0, 0, 1), 2 * depth, phase)
    return open_by_cut(slab, prism)


# --------------------------------------------------------------------------
# the cases
# --------------------------------------------------------------------------

def box_corner(size=10.0, radius=3.0):
    """3-sided hole: box corner, three equal fillets, spherical corner face removed."""
    box = Part.makeBox(size, size, size)
    corner = V(size, size, size)
    edges = [e for e in box.Edges
             if any(v.Point.distanceToPoint(corner) < 1e-9 for v in e.Vertexes)]
    solid = box.makeFillet(radius, edges)
    spheres = [f for f in solid.Faces if isinstance(f.Surface, Part.Sphere)]
    shell = Part.Shell([f for f in solid.Faces if not isinstance(f.Surface, Part.Sphere)])
    return Case("box_corner", shell,
                f"box {size:g}, three fillets r={radius:g} at one corner, "
                "spherical corner face removed (3 circular arcs)",
                spheres[0].Surface)


def sphere_ngon(n, radius=10.0, hole=4.0):
    """n-sided hole in a sphere: a regular n-gon prism along -x cut out.

    The hole is centred on the equator at -x, away from the sphere's seam
    (the +x meridian) and its poles; each side is a small-circle arc.
    """
    if not 3 <= n <= 8:
        raise ValueError(f"sphere_ngon: n={n} is outside 3..8; pass 3 <= n <= 8")
    sphere = Part.makeSphere(radius)
    prism = polygon_prism(n, hole, V(0, 0, 0), V(-1, 0, 0), 2 * radius)
    return Case(f"sphere_{n}gon", open_by_cut(sphere, prism),
                f"sphere r={radius:g}, regular {n}-gon prism (circumradius {hole:g}) "
                "cut at -x: small-circle arcs",
                sphere.Faces[0].Surface)


def sphere_round(radius=10.0, depth=3.0):
    """1-sided hole: a sphere cap cut off by the plane x = -(radius - depth)."""
    sphere = Part.makeSphere(radius)
    d = 2 * radius
    box = Part.makeBox(d, 2 * d, 2 * d, V(-(radius - depth) - d, -d, -d))
    return Case("sphere_round", open_by_cut(sphere, box),
                f"sphere r={radius:g}, cap of height {depth:g} cut off at -x: one circle",
                sphere.Faces[0].Surface)


def saddle_hole():
    """5-sided hole in a bicubic B-spline saddle z = (x^2 - y^2) / 20."""
    surf = grid_surface(lambda x, y: (x * x - y * y) / 20.0)
    return Case("saddle_hole", _hole_in_surface(surf, 5, 4.0),
                "bicubic B-spline saddle z=(x^2-y^2)/20 on [-10,10]^2, pentagon hole",
                surf)


def bumpy_hole():
    """6-sided hole in a bicubic B-spline bump field."""
    def f(x, y):
        return 1.5 * np.sin(0.35 * x) * np.cos(0.3 * y) + 0.8 * np.exp(-(x * x + y * y) / 30.0)
    surf = grid_surface(f, n=10)
    return Case("bumpy_hole", _hole_in_surface(surf, 6, 4.5, phase=0.1),
                "bicubic B-spline bumps (10x10 poles) on [-10,10]^2, hexagon hole",
                surf)


def ellipsoid_hole(a=12.0, b=8.0, c=6.0):
    """4-sided hole in an exact rational ellipsoid (a scaled sphere)."""
    m = FreeCAD.Matrix()
    m.scale(V(a, b, c))
    solid = Part.makeSphere(1.0).transformGeometry(m)
    prism = polygon_prism(4, 3.0, V(0, 0, 0), V(-1, 0, 0), 2 * a, phase=0.2)
    return Case("ellipsoid_hole", open_by_cut(solid, prism),
                f"rational biquadratic ellipsoid {a:g}x{b:g}x{c:g}, square prism cut at -x",
                solid.Faces[0].Surface)


def half_space(point, normal, size):
    """A cube of edge ``2 size`` standing on the plane through ``point``.

    It covers ``{x : (x - point) . normal >= 0}`` within ``size`` of
    ``point`` (``normal`` any length): a bounded half-space for booleans.
    """
    cube = Part.makeBox(2 * size, 2 * size, size, V(-size, -size, 0))
    cube.Placement = FreeCAD.Placement(V(point), FreeCAD.Rotation(V(0, 0, 1), V(normal)))
    return cube


def setback_tool(corner, setback, springline, size):
    """Convex polyhedron cutting a setback vertex blend at a box corner.

    With ``c`` the box corner, ``d`` the setback and ``r`` the fillet radius
    (``springline = r``), the tool is ``{x_i > c_i - d} & {x_i + x_j >
    c_i + c_j - r - d}``: the first three planes cut each fillet cylinder
    across (a circle arc), the last three cut each primary face along a line
    joining the springline points of its two fillets.
    """
    tool = None
    for i in range(3):
        n = V(0, 0, 0)
        n[i] = 1.0
        p = V(corner)
        p[i] -= setback
        box = half_space(p, n, size)
        tool = box if tool is None else tool.common(box)
    for i, j in ((0, 1), (1, 2), (0, 2)):
        n = V(0, 0, 0)
        n[i], n[j] = 1.0, 1.0
        p = V(corner)
        p[i] -= springline + setback
        tool = tool.common(half_space(p, n, size))
    return tool


def cylinders_setback(size=10.0, radius=3.0, setback=5.0):
    """6-sided setback vertex blend of three fillet cylinders.

    A box corner with three equal fillets of radius ``radius``; each fillet is
    cut across ``setback`` from the corner and each of the three primary faces
    is cut along the line joining its two fillets' cut points
    (:func:`setback_tool`).  The hole's sides alternate between circle arcs on
    the cylinders and lines on the planes, with 135-degree corners at the
    springlines.  No truth surface.
    """
    if not radius < setback < size - radius:
        raise ValueError(f"cylinders_setback: setback={setback:g} must lie in "
                         f"(radius, size - radius) = ({radius:g}, {size - radius:g})")
    box = Part.makeBox(size, size, size)
    corner = V(size, size, size)
    edges = [e for e in box.Edges
             if any(v.Point.distanceToPoint(corner) < 1e-9 for v in e.Vertexes)]
    solid = box.makeFillet(radius, edges)
    tool = setback_tool(corner, setback, radius, 2 * size)
    return Case("cylinders_setback", open_by_cut(solid, tool),
                f"box {size:g}, fillets r={radius:g}, setback {setback:g}: "
                "3 cylinder cross-section arcs + 3 plane lines",
                None)


def conic_hole(radius=8.0, height=20.0, half=3.0):
    """4-sided hole bounded by exact ellipse arcs on a cylinder.

    A square prism along -x, turned 45 degrees about x, cuts the cylinder's
    wall; its faces are planes oblique to the cylinder axis, so every side is
    an ellipse arc (a rational quadratic conic).
    """
    cyl = Part.makeCylinder(radius, height, V(0, 0, -height / 2))
    prism = polygon_prism(4, half * math.sqrt(2.0), V(0, 0, 0), V(-1, 0, 0), 2 * radius)
    return Case("conic_hole", open_by_cut(cyl, prism),
                f"cylinder r={radius:g}, square prism turned 45 deg cut at -x: 4 ellipse arcs",
                cyl.Faces[0].Surface)


def all_cases():
    """Every benchmark case, list of :class:`Case`."""
    cases = [box_corner()]
    cases += [sphere_ngon(n) for n in range(3, 9)]
    cases += [sphere_round(), saddle_hole(), ellipsoid_hole(), bumpy_hole(),
              cylinders_setback(), conic_hole()]
    return cases


#: expected number of hole sides per case name (checked by the tests)
EXPECTED_SIDES = dict(box_corner=3, sphere_round=1, saddle_hole=5, ellipsoid_hole=4,
                      bumpy_hole=6, cylinders_setback=6, conic_hole=4,
                      **{f"sphere_{n}gon": n for n in range(3, 9)})
