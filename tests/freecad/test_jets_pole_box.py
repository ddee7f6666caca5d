"""The crossing search skips a side's 257 samples where no knot line of its face meets the
box of its pcurve's poles (convex hull property): the crossings found are those of the
full search, bit for bit, on the bench's ellipsoid (two of its four sides skip) and the
B-spline hexagon, and the box holds the pcurve's points."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_sample  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = {
    "bspline": hs.bspline_hexagon_hole,
    "ellipsoid": lambda: hs.bench_hole("ellipsoid_hole"),
}


def _samplers(name):
    cache = {}
    return [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False)
            for p in holes.order_hole(HOLES[name]())]


@pytest.mark.parametrize("name", sorted(HOLES))
def test_skipped_sides_find_the_crossings_of_the_full_search(name, monkeypatch):
    sms = [sm for sm in _samplers(name) if sm.lines]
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
    for sm in _samplers(name):
        lo, hi = sm.pcurve.pole_box()
        t = np.linspace(sm.pcurve.a, sm.pcurve.b, 401)
        pts = sm.pcurve.points(t)
        size = float((hi - lo).max())
        assert size > 0.0
        assert np.all(pts >= lo - 1e-12 * size) and np.all(pts <= hi + 1e-12 * size)
