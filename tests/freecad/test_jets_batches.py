"""Work the jets no longer do twice or in vain (freecad/jets.py, jet_fit.py,
jet_sample.py): G1 fits without the E columns, the pcurve crossings of all sides in one
batch, no foot points for a side that cannot follow its 3D curve; same numbers."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_fit, jet_sample, jets  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = hs.jet_holes("sphere", "bspline", "ellipsoid")


def _samplers(pairs, continuity=2, setup=True):
    cache, out = {}, []
    for pair in holes.order_hole(pairs):
        pcd = pair.pcurve()
        if jets._try_exact(pair, continuity, cache, pcd) is None:
            out.append(jet_sample._Sampler(pair, continuity, cache, pcd, setup=False))
    return jet_sample.setup_samplers(out) if setup else out


@pytest.mark.parametrize("seed", range(3))
def test_six_column_fit_is_the_nine_column_fit(seed):
    """Random C, D samples with zero E on knots with breaks: the C, D coefficients and
    check errors of the 6-column fit are those of the 9-column one bit for bit, E's are
    zeros, as the 9-column fit of zero samples gives."""
    rng = np.random.default_rng(40 + seed)
    knots = [jet_fit._fit_knots(12, []), jet_fit._fit_knots(9, [(0.3, 0), (0.61, 2)]),
             jet_fit._fit_knots(5 + seed, [(0.5, -1)])]
    xs = [jet_fit._grid(kn) for kn in knots]
    ys = []
    for x in xs:
        y = np.zeros((x.size, 9))
        y[:, :6] = np.cos(np.outer(x, rng.uniform(0.5, 9.0, 6)) + rng.uniform(0, 3, 6))
        ys.append(y)
    c9, e9 = jet_fit._Batch(knots).fit(xs, ys)
    c6, e6 = jet_fit._Batch(knots).fit(xs, ys, 6)
    for a, b in zip(c9, c6):
        assert a.shape == b.shape and np.array_equal(a, b)
        assert not np.any(b[:, 6:])
    for a, b in zip(e9, e6):
        assert np.array_equal(a, b) and not np.any(b[:, 2])


@pytest.mark.parametrize("name", sorted(HOLES))
def test_g1_jets_are_those_of_the_nine_column_fit(name, monkeypatch):
    """engine_hole(continuity=1) fits 6 columns (jets._fit_columns); forcing 9 gives the
    same C, D and fit errors, bit for bit (C on D's knots: jets.C_OWN_KNOTS off; C's own
    knots are tests/freecad/test_jets_c_knots.py's)."""
    pairs = HOLES[name]()
    monkeypatch.setattr(jets, "C_OWN_KNOTS", False)
    got = jets.engine_hole(pairs, continuity=1)
    with monkeypatch.context() as m:
        m.setattr(jets, "_fit_columns", lambda samplers: 9)
        ref = jets.engine_hole(pairs, continuity=1)
    for a, b in zip(got.sides, ref.sides):
        assert a.E is None and b.E is None
        for ca, cb in ((a.C, b.C), (a.D, b.D)):
            assert np.array_equal(ca.cpw, cb.cpw) and np.array_equal(ca.knots, cb.knots)
        assert np.array_equal(a.fit_error, b.fit_error)
    assert jets._fit_columns(_samplers(pairs, 1)) == 6
    assert jets._fit_columns(_samplers(pairs, 2)) == 9


@pytest.mark.parametrize("name", ["bspline", "ellipsoid"])
def test_early_crossings_in_one_batch_are_each_sides_own(name, monkeypatch):
    """setup_samplers locates the pcurve crossings of every side in one batch
    (jet_sample._locate_early, one _pcurve_crossings_of call), the same roots as each
    side alone, and the follow check's and the crossings' stages locate none again."""
    sms = _samplers(HOLES[name](), setup=False)
    calls = []
    real = jet_sample._pcurve_crossings_of
    monkeypatch.setattr(jet_sample, "_pcurve_crossings_of",
                        lambda s, *a: calls.append(len(s)) or real(s, *a))
    jet_sample.setup_samplers(sms)
    early = [sm for sm in sms if jet_sample._early_crossings(sm)]
    assert early and [c for c in calls if c] == [len(early)]     # (empty calls: none to do)
    for sm in early:
        alone = real([sm])[0]
        got = sm._pcurve_found
        assert (alone is None) == (got is None)
        if got is not None:
            assert all(np.array_equal(a, b) for a, b in zip(got, alone))


def test_side_beyond_its_follow_tolerance_gets_no_foot_points(monkeypatch):
    """A side whose pcurve misses its 3D curve by more than follow_tol at the probes is not
    followed (as before), and the follow check computes no foot points for it: on the
    ellipsoid, with one side's tolerance made tiny, only the others' probes are
    projected, and their decisions are unchanged."""
    pairs = HOLES["ellipsoid"]()
    ref = _samplers(pairs)
    sms = _samplers(pairs, setup=False)
    followed = [sm.edge3d is not None for sm in ref]
    k = followed.index(True)
    sms[k].follow_tol = 1e-300
    sizes = []
    real = jet_sample.foot_points_cm                  # the follow check's foot points
    monkeypatch.setattr(jet_sample, "foot_points_cm",
                        lambda ev, uv, *a, **kw: sizes.append(uv.shape[0])
                        or real(ev, uv, *a, **kw))
    jet_sample.setup_samplers(sms)
    assert sms[k].edge3d is None
    assert [sm.edge3d is not None for i, sm in enumerate(sms) if i != k] == \
        [f for i, f in enumerate(followed) if i != k]
    probes = jet_sample.FOOT_PROBES
    assert sizes and sizes[0] < probes * (sum(followed) - 1) + 8   # + the crossings' starts
    assert sizes[0] >= probes * (sum(followed) - 1)
