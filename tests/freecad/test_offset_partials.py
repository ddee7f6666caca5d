"""Second derivatives of Part.OffsetSurface neighbours (jet_offset) in jets, metric and fill.

OCC's getDN(u, v, 1, 0) / (2, 0) of an offset surface are wrong (a few % of
|S_u|, |S_uu| on this sheet) and ``toNurbs`` of an offset is an approximation;
every reference here is finite differences of ``Surface.value`` (independent
of the code under test).
"""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402

from freecad_polarfill import analysis, api  # noqa: E402
from freecad_polarfill.freecad import jets, metrics_kernel  # noqa: E402
from freecad_polarfill.freecad.holes import order_hole  # noqa: E402
from freecad_polarfill.freecad.jet_offset import offset_partials  # noqa: E402
from freecad_polarfill.freecad.metrics_part import edge_samples  # noqa: E402

import _robust_checks as rc  # noqa: E402
from test_robustness_faces import offset_sheet  # noqa: E402

H = 1e-4            # finite-difference step (parameters in [0, 1])
_CACHE = {}


def hole():
    if "hole" not in _CACHE:
        _CACHE["hole"] = rc.inner_hole(offset_sheet())
    return _CACHE["hole"]


def fd_partials(s, u, v, h=H):
    """S, S_u, S_v, S_uu, S_uv, S_vv (6, 3) by central differences of ``s.value``."""
    def p(a, b):
        return np.array(tuple(s.value(a, b)))
    return np.array([p(u, v), (p(u + h, v) - p(u - h, v)) / (2 * h),
                     (p(u, v + h) - p(u, v - h)) / (2 * h),
                     (p(u + h, v) - 2 * p(u, v) + p(u - h, v)) / h ** 2,
                     (p(u + h, v + h) - p(u + h, v - h) - p(u - h, v + h) + p(u - h, v - h))
                     / (4 * h * h),
                     (p(u, v + h) - 2 * p(u, v) + p(u, v - h)) / h ** 2])


def fd_ii(s, p, d):
    """(II(D, D), n) at the point p of s for the tangent vector D, from fd_partials."""
    u, v = s.parameter(FreeCAD.Vector(*p))
    _, su, sv, suu, suv, svv = fd_partials(s, u, v)
    n = np.cross(su, sv)
    n /= np.linalg.norm(n)
    a, b = np.linalg.lstsq(np.stack([su, sv], 1), d, rcond=None)[0]
    return a * a * suu.dot(n) + 2 * a * b * suv.dot(n) + b * b * svv.dot(n), n


def test_offset_partials_match_finite_differences():
    """Seeded random parameters away from the basis' knot lines (1/3, 2/3), where
    the offset is only C^1 in the second derivatives."""
    s = hole()[0][1].Surface
    rng = np.random.default_rng(7)
    uv = rng.uniform(0.02, 0.31, (12, 2)) + rng.integers(0, 3, (12, 2)) / 3.0
    got = offset_partials(s, uv)
    ref = np.array([fd_partials(s, u, v) for u, v in uv])
    scale = np.abs(ref).max(axis=0).max(axis=1)            # per partial (6,)
    err = np.abs(got - ref).max(axis=0).max(axis=1) / scale
    assert err.max() < 1e-6, err


def test_offset_jets_second_derivative_normal_part():
    """E . n of every fitted side equals II(D, D) of the offset surface: 1.2e-8
    (6.3e-3 with getDN's S_u, S_uu)."""
    ordered = order_hole(hole())
    h = jets.engine_hole(hole())
    t = np.linspace(0.05, 0.95, 19)
    worst = 0.0
    for side, pair in zip(h.sides, ordered):
        c, d, e = side.C(t), side.D(t), side.E(t)
        for i in range(t.size):
            ii, n = fd_ii(pair.face.Surface, c[i], d[i])
            worst = max(worst, abs(e[i].dot(n) - ii) / max(abs(ii), d[i].dot(d[i]) / 3.0))
    assert worst < 1e-6, worst


def test_metric_neighbour_curvature_is_exact_on_offset_faces():
    """The metric's neighbour normal curvature along the edges (KernelFace.on_face)
    against finite differences: 2.7e-9 (toNurbs form: 8.8e-5, getDN: 2.3e-3; max |k| 0.08)."""
    worst = 0.0
    for edge, face in hole():
        t, pts, tan = edge_samples(edge, 21)
        kf = metrics_kernel.KernelFace(face)
        assert not kf.exact
        ders, nrm = kf.on_face(edge, t, pts, 1.0)
        w = np.cross(nrm, tan)
        k = analysis.normal_curvature(ders, nrm, w)
        for i in range(1, len(t) - 1):
            ii, n = fd_ii(face.Surface, pts[i], w[i])
            worst = max(worst, abs(k[i] - ii * np.sign(n.dot(nrm[i]))))
    assert worst < 1e-6, worst


def test_offset_sheet_polar_meets_g2():
    """The figures of the offset_sheet-polar robustness case (was G2 mid80 7.7e-3,
    G1 1.4e-3 deg): now G2 mid80 ~4.5e-4 <= 1e-3, G1 ~2.4e-5 deg."""
    r = api.fill_hole(hole(), method="polar", samples=rc.SAMPLES)
    fig = rc.check_fill(hole(), r, "polar")
    assert fig["g2_mid80"] < 7e-4, fig
    assert fig["g1"] < 2e-4, fig


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
