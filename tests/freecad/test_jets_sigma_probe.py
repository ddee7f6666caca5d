"""The sign of a fitted side's D (jet_sample._Sampler.sigma) from the S_u, S_v that the
sampling kept at the side's middle sample: the same sign as at x = 0.5, 0.3, 0.7 of the
side (the definition), with no surface call of its own; the face's own point where the
middle sample is singular or the side was not sampled."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_sample  # noqa: E402

import _hole_shapes as hs  # noqa: E402

NAMES = ["ellipsoid_hole", "saddle_hole", "bumpy_hole", "sphere_round", "conic_hole"]


def _sampled(name):
    ordered = holes.order_hole(hs.bench_hole(name))
    cache = {}
    sms = [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]
    jet_sample.setup_samplers(sms)
    jet_sample._sample_sides(sms, [np.linspace(0.0, 1.0, 37) for _ in sms])
    return ordered, sms


def _definition(sm, pair):
    (u, v), nrm = sm._sigma_point()
    n = pair.face.normalAt(u, v)
    dot = nrm[0] * n.x + nrm[1] * n.y + nrm[2] * n.z
    return 1.0 if (dot > 0) != pair.flipped else -1.0


@pytest.mark.parametrize("name", NAMES)
def test_sigma_from_the_kept_sample_is_the_defined_sign(name):
    ordered, sms = _sampled(name)
    for pair, sm in zip(ordered, sms):
        assert sm._probe is not None and len(sm._probe[0]) == 2
        calls = []
        real = sm.surface
        sm.surface = lambda uv, order=2: calls.append(uv) or real(uv, order)
        try:
            got = sm.sigma(pair, {})
        finally:
            sm.surface = real
        assert calls == [] and got == _definition(sm, pair), pair.name


def test_singular_or_missing_sample_falls_back_to_the_side_s_points():
    ordered, sms = _sampled("ellipsoid_hole")
    pair, sm = ordered[0], sms[0]
    want = _definition(sm, pair)
    sm._probe = (sm._probe[0], [0.0, 0.0, 0.0], sm._probe[2])        # S_u = 0: singular
    assert jet_sample._regular_normal(*sm._probe[1:]) is None
    assert sm.sigma(pair, {}) == want
    sm._probe = None
    assert sm.sigma(pair, {}) == want
