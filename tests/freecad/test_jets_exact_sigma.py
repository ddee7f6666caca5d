"""The sign of D without evaluation: on iso-line edges of analytic faces
(:func:`jet_exact._iso_sigma`) against the face normal at the edge's middle
(``Face.normalAt``, the test the exact jets made before), and on fitted sides
(:func:`jets._face_sigma`) against the sampler's S_u x S_v and ``normalAt`` test
(:func:`_sampled_sigma`, the test the sampler made before), on the test and bench holes, their shapes reversed and
their pairs flipped; and the Python-float iso-line and end tests against the array ones."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_exact, jets  # noqa: E402
from freecad_polarfill.freecad.analytic import ANALYTIC_KINDS, Analytic  # noqa: E402

import _hole_shapes as hs  # noqa: E402


def _prism_top():
    prism = hs.polygon_prism(6, 3.0, 0.0, 2.0)
    top = [f"Face{k + 1}" for k, f in enumerate(prism.Faces)
           if abs(f.CenterOfMass.z - 2.0) < 1e-9][0]
    return prism, lambda shape: holes.hole_from_face(shape, top)


def _shapes():
    """(name, shape, hole finder) of holes with iso-line edges on analytic faces."""
    first = holes.find_holes
    out = [("fillet_corner", hs.fillet_corner_shell(), lambda s: first(s)[0]),
           ("sphere_cap", hs.sphere_cap_shell(), lambda s: first(s)[0]),
           ("cylinder_trimmed", hs.trimmed_cylinder(), lambda s: first(s)[0]),
           ("cone_top", hs.cone_face(), lambda s: first(s)[0]),
           ("cone_bottom", hs.cone_face(), lambda s: first(s)[1]),
           ("torus", hs.torus_patch(), lambda s: first(s)[0])]
    out.append(("hex_prism_top",) + _prism_top())
    from bench import cases
    for name, case in (("box_corner", cases.box_corner()), ("cylinders_setback",
                       cases.cylinders_setback()), ("sphere_6gon", cases.sphere_ngon(6))):
        out.append((name, case.shape, lambda s: first(s)[0]))
    return out


def _reference(pair, pc, a, b, direction, surf):
    """The sign by the face normal at the middle: D = S_x, T = sign(step) S_y there."""
    ta, tb = (a, b) if pair.sense == 1 else (b, a)
    pa, pb, pm = (jet_exact._xy(pc.value(t)) for t in (ta, tb, 0.5 * (a + b)))
    fix = 0 if direction == "u" else 1
    first = surf.jets(np.array([pm]), order=1)[0]
    tangent = first[2 - fix] * np.sign(pb[1 - fix] - pa[1 - fix])
    return jet_exact._into_hole(pair, pm, tangent, first[1 + fix]), fix, pb[1 - fix] - pa[1 - fix]


def _analytic_iso_pairs(pairs):
    """The (pair, pcurve, a, b, direction, Analytic) of the analytic iso-line sides."""
    out = []
    for pair in holes.order_hole(pairs):
        pc, a, b = pair.pcurve()
        direction = jet_exact._iso_direction(pc, a, b)
        surface = pair.face.Surface
        if direction is None or type(surface).__name__ not in ANALYTIC_KINDS:
            continue
        out.append((pair, pc, a, b, direction, Analytic.of(surface)))
    return out


@pytest.mark.parametrize("reverse_shape", [False, True])
def test_iso_sigma_is_the_normal_test(reverse_shape):
    """Every analytic iso-line side, its pair flipped too: the same sign (and checked: not all
    the same, so that both branches of each factor are exercised)."""
    seen, signs = 0, set()
    for name, shape, find in _shapes():
        if reverse_shape:
            shape = shape.reversed()
        for pair, pc, a, b, direction, surf in _analytic_iso_pairs(find(shape)):
            for p in (pair, pair.reversed()):
                want, fix, step = _reference(p, pc, a, b, direction, surf)
                got = jet_exact._iso_sigma(p, fix, step)
                assert got == want, (name, p.name, fix, step, p.flipped)
                seen += 1
                signs.add((got, fix, p.flipped, p.face.Orientation))
    assert seen >= 30
    assert len({s[0] for s in signs}) == 2 and len({s[1] for s in signs}) == 2
    assert len({s[2] for s in signs}) == 2 and len({s[3] for s in signs}) == 2


def test_exact_sides_point_into_the_hole_on_reversed_shapes():
    """The exact jets of the reversed shapes' holes: D into the hole, (C' x D) . n > 0 with n
    the face's outward normal, at 13 points of each side."""
    t = np.linspace(0.0, 1.0, 13)
    checked = 0
    for name, shape, find in _shapes():
        pairs = find(shape.reversed())
        hole = jets.engine_hole(pairs)
        for side, pair in zip(hole.sides, holes.order_hole(pairs)):
            if not side.exact:
                continue
            c, d = side.C.evaluate(t, 1), side.D(t)
            s = pair.face.Surface
            for i in range(t.size):
                u, v = s.parameter(FreeCAD.Vector(*c[i, 0]))
                n = np.array(tuple(pair.face.normalAt(u, v)))
                if pair.flipped:
                    n = -n
                cross = np.cross(c[i, 1], d[i])
                scale = np.linalg.norm(c[i, 1]) * np.linalg.norm(d[i])
                if scale > 1e-12:
                    assert cross.dot(n) > 0.05 * scale, (name, side.name, i)
            checked += 1
    assert checked >= 15


def _iso_array_plain(pts):
    """The iso-line test on an array of points (the definition: np.ptp against the scale)."""
    spread = np.ptp(pts, axis=0)
    scale = max(np.abs(pts).max(), spread.max(), 1e-300)
    return "u" if spread[0] <= jet_exact.ISO_RTOL * scale else \
        "v" if spread[1] <= jet_exact.ISO_RTOL * scale else None


@pytest.mark.parametrize("seed", range(3))
def test_iso_of_points_is_the_array_test(seed):
    """Two points in Python floats: the array test's answer, on random segments with one
    coordinate equal, off by a few ulps or by ~ISO_RTOL (both sides of the bar), and on
    zero, huge and tiny coordinates."""
    rng = np.random.default_rng(seed)
    answers = set()
    for _ in range(400):
        p = rng.normal(size=2) * 10.0 ** rng.integers(-6, 7)
        q = rng.normal(size=2) * 10.0 ** rng.integers(-6, 7)
        axis = int(rng.integers(2))
        how = rng.integers(5)
        if how == 1:
            q[axis] = p[axis]
        elif how == 2:
            q[axis] = p[axis] + rng.integers(-4, 5) * np.spacing(p[axis])
        elif how == 3:
            bar = jet_exact.ISO_RTOL * np.abs(np.concatenate([p, q])).max()
            q[axis] = p[axis] + rng.uniform(0.5, 1.5) * bar
        elif how == 4:
            p[axis] = q[axis] = 0.0
        pp, qq = tuple(p.tolist()), tuple(q.tolist())
        want = _iso_array_plain(np.array([pp, qq]))
        assert jet_exact._iso_of_points(pp, qq) == want, (pp, qq)
        answers.add(want)
    assert answers == {"u", "v", None}


def test_check_ends_is_the_array_test():
    """_check_ends in Python floats against the array formula, on the exact sides of the test
    holes with their C moved by 0.5, 1 and 2 times the tolerance, and a NaN."""
    from freecad_polarfill.nurbs.tolerances import POINT_TOL
    checked = set()
    for name, shape, find in _shapes()[:4]:
        pairs = holes.order_hole(find(shape))
        hole = jets.engine_hole(pairs)
        for side, pair in zip(hole.sides, pairs):
            tol = 1e3 * POINT_TOL * max(pair.edge.Length, 1.0)
            for shift in (0.0, 0.5, 1.0, 2.0, np.nan):
                c = side.C.with_cpw(side.C.cpw.copy())
                c.cpw[-1, 1] += shift * tol * c.cpw[-1, 3]
                ends = c.cpw[[0, -1], :3] / c.cpw[[0, -1], 3:]
                want = bool(np.abs(ends - pair.endpoints()).max() <= tol)
                assert jet_exact._check_ends(pair, c) == want, (name, shift)
                checked.add(want)
    assert checked == {True, False}


def _fitted_shapes():
    """(name, shape, hole finder) of holes with fitted sides: the bench cases, the test
    faces (plane, oblique sphere, B-spline with and without trims) and the hexagons."""
    from bench import cases
    first = holes.find_holes
    out = [(c[0], c[1], lambda s: first(s)[0]) for c in cases.all_cases()]
    out += [("plane_triangle", hs.plane_triangle(), lambda s: first(s)[0]),
            ("sphere_oblique", hs.oblique_sphere_face(), lambda s: first(s)[0]),
            ("sphere_pentagon", hs.sphere_ngon_shell(5), lambda s: first(s)[0]),
            ("bspline_trimmed", hs.bspline_trimmed_face(4), lambda s: first(s)[1]),
            ("bspline_hexagon", hs.bspline_ngon_shell(6),
             lambda s: [p for p in first(s) if len(p) >= 6][0])]
    return out


def _sampled_sigma(sampler, pair):
    """The sign the sampler's D had before jets._face_sigma: +1.0 if S_u x S_v agrees with
    Face.normalAt at a regular point of the side (the middle, else 0.3 or 0.7), the other
    way on a flipped pair."""
    x = np.array([0.5, 0.3, 0.7])
    uv = sampler.pcurve.points(sampler.edge_param(x)[0])
    d = sampler.surface(uv, 1)[:, 1:3]
    nrm = np.cross(d[:, 0], d[:, 1])
    size = np.linalg.norm(d[:, 0], axis=1) * np.linalg.norm(d[:, 1], axis=1)
    regular = np.flatnonzero(np.linalg.norm(nrm, axis=1) > 1e-9 * size)
    i = int(regular[0]) if regular.size else 0
    n = pair.face.normalAt(float(uv[i, 0]), float(uv[i, 1]))
    return 1.0 if (nrm[i] @ np.array([n.x, n.y, n.z]) > 0) != pair.flipped else -1.0


def test_face_sigma_is_the_sampled_normal_test():
    """jets._face_sigma (orientation and flip only) = the sampled sign (S_u x S_v against
    Face.normalAt at a regular point of the side, _sampled_sigma) on every fitted side of
    the shapes and of their reversed copies, each pair flipped too: both signs and both
    face orientations seen."""
    from freecad_polarfill.freecad.jet_sample import _Sampler
    seen = set()
    count = 0
    for name, shape, find in _fitted_shapes():
        for reverse in (False, True):
            for pair in holes.order_hole(find(shape.reversed() if reverse else shape)):
                pc, a, b = pair.pcurve()
                if jet_exact._try_exact(pair, 2, {}, (pc, a, b)) is not None:
                    continue
                for p in (pair, pair.reversed()):
                    want = _sampled_sigma(_Sampler(p, 2, {}, (pc, a, b)), p)
                    got = jets._face_sigma(p)
                    assert got == want, (name, reverse, p.name, p.flipped, p.face.Orientation)
                    seen.add((got, p.face.Orientation))
                    count += 1
    assert count >= 200 and len(seen) == 4
