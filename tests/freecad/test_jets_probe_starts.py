"""The follow check evaluates its probes and the crossings' starts in one call per curve
and S, S_u, S_v at all of them in one surface call (jet_sample._probe_starts,
jet_project.foot_points_cm(first=...)): the same numbers as separate calls."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_project, jet_sample  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = hs.jet_holes("bspline", "ellipsoid")


def _samplers(name):
    cache = {}
    return [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False)
            for p in holes.order_hole(HOLES[name]())]


@pytest.mark.parametrize("name", ["ellipsoid", "bspline"])
def test_probe_starts_are_the_separate_evaluations(name):
    """_probe_starts: the probes' and the crossings' points of each side as calls of their
    own, probes of all sides first; foot_points_cm with ``first`` as without."""
    sms = _samplers(name)
    jet_sample._locate_early(sms)
    group = [sm for sm in sms if sm.edge3d is not None]
    assert group
    x = jet_sample._probe_parameters()
    uv0, pts, cols = jet_sample._probe_starts(group, x)
    n = len(group) * x.size
    for k, sm in enumerate(group):
        t = sm._param_speed(x)[0]
        assert np.array_equal(uv0[k * x.size:(k + 1) * x.size], sm.pcurve.points(t))
        assert np.array_equal(pts[k * x.size:(k + 1) * x.size], sm.edge3d.points(t))
        found = sm._pcurve_found
        assert (cols[k] is None) == (found is None)
        if found is not None:
            a, c = cols[k]
            assert a >= n and c == found[0].size
            tc = sm.edge_param(found[0])[0]
            assert np.array_equal(uv0[a:a + c], sm.pcurve.points(tc))
            assert np.array_equal(pts[a:a + c], sm.edge3d.points(tc))
    assert uv0.shape[0] == pts.shape[0] == n + sum(c[1] for c in cols if c is not None)
    surface = jet_project.cm_evaluator(group[0].surface)
    scale = np.full(uv0.shape[0], group[0].scale)
    ref = jet_project.foot_points_cm(surface, uv0, pts.T.copy(), scale, order=1)
    got = jet_project.foot_points_cm(surface, uv0, pts.T.copy(), scale, order=1,
                                     first=surface(uv0, 1))
    assert all(np.array_equal(a, b) for a, b in zip(got, ref))

