"""Hole geometry built in code for the hole and jet tests (and bench/bench_jets.py)."""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import numpy as np  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402


def fillet_corner_shell(size=10.0, radius=2.0):
    """Box with the three edges at one corner filleted, the corner (sphere) face removed."""
    box = Part.makeBox(size, size, size)
    corner = V(size, size, size)
    edges = [e for e in box.Edges if any((v.Point - corner).Length < 1e-9 for v in e.Vertexes)]
    solid = box.makeFillet(radius, edges)
    return Part.Shell([f for f in solid.Faces if not isinstance(f.Surface, Part.Sphere)])


def polygon_prism(n, radius, z0, height, phase=0.3):
    pts = [V(radius * np.cos(phase + 2 * np.pi * k / n), radius * np.sin(phase + 2 * np.pi * k / n), z0)
           for k in range(n)]
    return Part.Face(Part.makePolygon(pts + pts[:1])).extrude(V(0, 0, height))


def sphere_ngon_shell(n, r=3.0):
    """Sphere with an n-gon hole cut at the top by a prism (edges: arcs of plane sections)."""
    cut = Part.makeSphere(r).cut(polygon_prism(n, 0.45 * r, 0.0, 2 * r))
    return Part.Shell([f for f in cut.Faces if isinstance(f.Surface, Part.Sphere)])


def sphere_cap_shell(r=3.0, z=1.5):
    """Sphere with its cap above z removed: one circular hole along a latitude (iso-line)."""
    cut = Part.makeSphere(r).cut(Part.makeBox(4 * r, 4 * r, 4 * r, V(-2 * r, -2 * r, z)))
    return Part.Shell([f for f in cut.Faces if isinstance(f.Surface, Part.Sphere)])


def surface_faces(solid, kind):
    return [f for f in solid.Faces if type(f.Surface).__name__ == kind]


def trimmed_cylinder():
    """Cylinder face trimmed by a box: boundary = arcs (v iso) and lines (u iso)."""
    cyl = Part.makeCylinder(2, 5).common(Part.makeBox(3, 3, 3, V(-0.5, -0.5, 1)))
    return surface_faces(cyl, "Cylinder")[0]


def cone_face():
    return surface_faces(Part.makeCone(2, 1, 4), "Cone")[0]


def torus_patch():
    """Quarter of a torus cut by a box through the axis planes (iso boundaries)."""
    tor = Part.makeTorus(5, 1).common(Part.makeBox(10, 10, 4, V(0, 0, -2)))
    return surface_faces(tor, "Toroid")[0]


def oblique_sphere_face():
    """Sphere cut by an inclined half space: the boundary circle is not an iso-line."""
    box = Part.makeBox(20, 20, 20, V(-10, -10, 1.0))
    box.rotate(V(0, 0, 0), V(1, 0, 0), 25)
    return surface_faces(Part.makeSphere(3).cut(box), "Sphere")[0]


def plane_triangle():
    pts = [V(0, 0, 0), V(4, 0.5, 0), V(1, 3, 0.2)]
    return Part.Face(Part.makePolygon(pts + pts[:1]))


def random_bspline_surface(seed, rational=False, nu=6, nv=5, degree=(3, 3)):
    """Seeded random B-spline surface over [0, 4] x [0, 3], clamped, non-uniform knots."""
    rng = np.random.default_rng(seed)
    pu, pv = degree
    uk = list(np.linspace(0.0, 4.0, nu - pu + 1))
    vk = list(np.linspace(0.0, 3.0, nv - pv + 1))
    uk[1:-1] = [x + 0.1 for x in uk[1:-1]]                 # non-uniform
    um = [pu + 1] + [1] * (len(uk) - 2) + [pu + 1]
    vm = [pv + 1] + [1] * (len(vk) - 2) + [pv + 1]
    x, y = np.meshgrid(np.linspace(0, 8, nu), np.linspace(0, 6, nv), indexing="ij")
    z = rng.uniform(-1.0, 1.0, (nu, nv))
    poles = [[V(x[i, j] + rng.uniform(-.3, .3), y[i, j] + rng.uniform(-.3, .3), z[i, j])
              for j in range(nv)] for i in range(nu)]
    w = rng.uniform(0.6, 1.8, (nu, nv)).tolist() if rational else None
    bs = Part.BSplineSurface()
    bs.buildFromPolesMultsKnots(poles, um, vm, uk, vk, False, False, pu, pv, w)
    return bs


def bspline_face(seed, rational=False):
    return random_bspline_surface(seed, rational).toShape()


def bspline_trimmed_face(seed):
    """B-spline face cut by a vertical cylinder: circular-ish, non-iso boundary."""
    face = bspline_face(seed)
    tool = Part.makeCylinder(1.5, 20, V(4, 3, -10))
    return Part.Shell([f for f in face.cut(tool).Faces]).Faces[0]


def bspline_ngon_shell(n, seed=3):
    """B-spline surface with an n-gon hole punched through it (prism cut)."""
    face = bspline_face(seed)
    prism = polygon_prism(n, 1.6, -10.0, 20.0)
    prism.translate(V(4, 3, 0))
    return Part.Shell(face.cut(prism).Faces)


def bspline_hexagon_hole():
    """The 6-sided hole of ``bspline_ngon_shell(6)`` as (edge, face) pairs (the shell's
    other free-edge loops are smaller)."""
    from freecad_polarfill.freecad import holes
    return [p for p in holes.find_holes(bspline_ngon_shell(6)) if len(p) >= 6][0]


def bench_hole(name):
    """The hole of bench/cases.py's case ``name`` (e.g. "ellipsoid_hole") as (edge, face) pairs."""
    from bench import cases
    from freecad_polarfill.freecad import holes
    return holes.find_holes(getattr(cases, name)().shape)[0]


def _sphere_pentagon_hole():
    from freecad_polarfill.freecad import holes
    return holes.find_holes(sphere_ngon_shell(5))[0]


#: Hole makers of the jets tests by name (each call builds the hole anew).
JET_HOLES = {
    "sphere": _sphere_pentagon_hole,
    "bspline": bspline_hexagon_hole,
    "ellipsoid": lambda: bench_hole("ellipsoid_hole"),
    "saddle": lambda: bench_hole("saddle_hole"),
    "bumpy": lambda: bench_hole("bumpy_hole"),
}


def jet_holes(*names):
    """The :data:`JET_HOLES` of the given names, as a dict."""
    return {n: JET_HOLES[n] for n in names}


def record_fit_sides(monkeypatch, jets):
    """Spy on ``jets._fit_sides``: the returned dict gets the samplers and fits of the
    last call ("samplers", "fits")."""
    got = {}
    real = jets._fit_sides

    def keep(samplers, names, *a, **k):
        out = real(samplers, names, *a, **k)
        got["samplers"], got["fits"] = samplers, out
        return out
    monkeypatch.setattr(jets, "_fit_sides", keep)
    return got
