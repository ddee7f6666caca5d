"""G1 jets on the knots G1 needs (freecad/jet_sample.py: _Sampler.breaks, G1_BREAKS_OF_D).

Where a side crosses a knot line on which its neighbour S is C^m, C is C^m, D C^(m - 1)
and E C^(m - 2): a G1 fit (C and D only) gets D's continuity there, one order above the
G2 fit's (bicubic neighbour: multiplicity FIT_DEGREE - 1, not FIT_DEGREE).  At a knot of
the side's own curve D and E are equally smooth, so those breaks stay as they are."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.freecad import holes, jet_fit, jet_sample, jets  # noqa: E402
from freecad_polarfill.nurbs.tolerances import FIT_RTOL, KINK_RTOL  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = {
    "saddle": lambda: hs.bench_hole("saddle_hole"),
    "bspline": hs.bspline_hexagon_hole,
}


def _samplers(pairs, continuity):
    cache, out = {}, []
    for pair in holes.order_hole(pairs):
        pcd = pair.pcurve()
        if jets._try_exact(pair, continuity, cache, pcd) is None:
            out.append(jet_sample._Sampler(pair, continuity, cache, pcd, setup=False))
    return jet_sample.setup_samplers(out)


def _mults_at(knots, x):
    """Multiplicity of the knot x in a knot vector (0 if absent)."""
    return int(np.count_nonzero(np.abs(np.asarray(knots) - x) < 1e-14))


@pytest.mark.parametrize("name", sorted(HOLES))
def test_g1_breaks_are_ds_continuity(name):
    """Every G1 break is the G2 break at the same place, one order smoother exactly at the
    face's knot-line crossings (the breaks of the side's curve are equal); the sampled
    C, D show no first-derivative jump at a G1 break with k >= 1 (D is C^1 there: the
    measured jump times h is under KINK_RTOL) and one above it at the C^0 ones."""
    pairs = HOLES[name]()
    g1, g2 = _samplers(pairs, 1), _samplers(pairs, 2)
    smoother = 0
    for a, b in zip(g1, g2):
        assert [x for x, _ in a.breaks()] == [x for x, _ in b.breaks()]
        own = len(b._pcurve_breaks())
        for j, ((_, k1), (_, k2)) in enumerate(zip(a.breaks(), b.breaks())):
            assert k1 == (k2 + 1 if j >= own else k2)
            smoother += j >= own
        x = np.array([x for x, _ in a.breaks()])
        if x.size:
            j1, _ = a._jumps(x)
            h = 1.0 / jet_fit.FIRST_SPANS
            for (_, k), jump in zip(a.breaks(), j1):
                if k >= 1:
                    assert jump * h < KINK_RTOL
                else:
                    assert jump * h > KINK_RTOL
    assert smoother >= 4


@pytest.mark.parametrize("name", sorted(HOLES))
def test_g1_fit_has_ds_multiplicities_and_meets_its_tolerance(name):
    """The fitted G1 D has multiplicity FIT_DEGREE - k at each break C^k (4 at a bicubic
    crossing), fewer coefficients than the G2 fit's C, D on the same side, and its check
    errors are within the stated tolerance (jets._batch_tolerances of its first samples)."""
    pairs = HOLES[name]()
    hole1, hole2 = jets.engine_hole(pairs, 1), jets.engine_hole(pairs, 2)
    sms = _samplers(pairs, 1)
    knots, xs = jets._first_grids(sms)
    tols = jets._batch_tolerances(jets._sample_sides(sms, xs), FIT_RTOL)
    fitted = [s for s in hole1.sides if not s.exact]
    fewer = 0
    for s1, s2, sm, tol in zip(fitted, [s for s in hole2.sides if not s.exact], sms, tols):
        for x, k in sm.breaks():
            assert _mults_at(s1.D.knots, x) == jet_fit.FIT_DEGREE - max(k, 0)
        assert np.all(s1.fit_error[:2] <= tol[:2])
        assert s1.E is None and s1.fit_error[2] == 0.0
        assert s1.D.cpw.shape[0] <= s2.D.cpw.shape[0]
        fewer += s1.D.cpw.shape[0] < s2.D.cpw.shape[0]
    assert fewer >= 2


@pytest.mark.parametrize("name", sorted(HOLES))
def test_g2_jets_unchanged(name, monkeypatch):
    """G2 jets are those of E's multiplicities (the switch off), bit for bit; the G1 ones
    with the switch off have more coefficients."""
    pairs = HOLES[name]()
    got2, got1 = jets.engine_hole(pairs, 2), jets.engine_hole(pairs, 1)
    monkeypatch.setattr(jet_sample, "G1_BREAKS_OF_D", False)
    ref2, ref1 = jets.engine_hole(pairs, 2), jets.engine_hole(pairs, 1)
    for a, b in zip(got2.sides, ref2.sides):
        for ca, cb in ((a.C, b.C), (a.D, b.D), (a.E, b.E)):
            assert np.array_equal(ca.cpw, cb.cpw) and np.array_equal(ca.knots, cb.knots)
    n_got = sum(s.D.cpw.shape[0] for s in got1.sides)
    n_ref = sum(s.D.cpw.shape[0] for s in ref1.sides)
    assert n_got < n_ref


def test_saddle_coons_fewer_poles_same_promises(monkeypatch):
    """The Coons fill of the saddle hole on D's multiplicities: fewer control points than on
    E's, G0 under 1e-7 x size, G1 under epsilon on the boundary and the inner edges (in the
    merged leaner space: the thin one, bcross.THIN_LEANER, makes D's multiplicities moot)."""
    from freecad_polarfill.methods.coons import bcross
    monkeypatch.setattr(bcross, "THIN_LEANER", False)
    pairs = HOLES["saddle"]()
    new = api.fill_hole(pairs, method="coons", angular_tolerance=0.1)
    monkeypatch.setattr(jet_sample, "G1_BREAKS_OF_D", False)
    old = api.fill_hole(pairs, method="coons", angular_tolerance=0.1)
    count = [sum(s.NbUPoles * s.NbVPoles for s in r.surfaces) for r in (new, old)]
    assert count[0] < 0.96 * count[1]
    rep = new.report
    assert rep["g0_max"] <= 1e-7 * rep["size"]
    assert rep["g1_max_deg"] <= 0.1 and rep["g1_inner_max_deg"] <= 0.1
    assert rep["min_weight"] > 0 and rep["unmet"] == []
