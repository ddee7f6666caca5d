"""The foot points' length scale from the follow check's probes (jet_sample.PROBE_SCALE):
within 2 % under the edge's length, and the ellipsoid's jets (three sides follow their 3D
curve) the same, bit for bit, as with OCC's edge length."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402

import FreeCAD  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_sample, jets  # noqa: E402

import _hole_shapes as hs  # noqa: E402


def test_probe_length_is_the_edge_s_length_within_two_percent():
    for name in ("ellipsoid_hole", "saddle_hole", "bumpy_hole"):
        ordered = holes.order_hole(hs.bench_hole(name))
        cache = {}
        sms = [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]
        jet_sample.setup_samplers(sms)
        ratios = [sm._scale / sm.edge.Length for sm in sms if sm._scale is not None]
        assert len(ratios) == len(sms)
        assert 0.98 < min(ratios) and max(ratios) < 1.0


def _coefficients(pairs):
    hole = jets.engine_hole(pairs)
    return [getattr(s, c).cpw for s in hole.sides for c in "CDE"]


def test_ellipsoid_jets_are_those_with_the_edge_length(monkeypatch):
    pairs = hs.bench_hole("ellipsoid_hole")
    got = _coefficients(pairs)
    monkeypatch.setattr(jet_sample, "PROBE_SCALE", False)
    ref = _coefficients(pairs)
    assert len(got) == 12 and all(np.array_equal(a, b) for a, b in zip(got, ref))
