"""prepare.smooth_all's knot test with one multiplicity test per level for all jobs
(:func:`prepare._level_tries`) and the pole windows of ``H.points`` (no column of ones):
the tries of :meth:`prepare._Job.candidates` job by job, on curves where nothing is to be
lowered (the refitted jets fed back), where only some jobs lower, and with exact jets
(atol 0: no loose level).  No FreeCAD.
"""
import numpy as np
import pytest

from test_coons_smooth_batch import _jet
from freecad_polarfill.methods.coons import prepare as prep


def _tries_one_by_one(curves, atols):
    jobs = [prep._Job(c, a) for c, a in zip(curves, atols)]
    for j in jobs:
        left, right = prep._pieces_at_knots(j.H, j.vals[j.multi])     # 5 columns (cpw)
        j.candidates(left, right)
    return jobs


def _same_tries(one, batch):
    for a, b in zip(one, batch):
        assert len(a.tries) == len(b.tries)
        for (la, na, ta), (lb, nb, tb) in zip(a.tries, b.tries):
            assert la == lb and ta == tb
            np.testing.assert_array_equal(na, nb)


def _curves(seed, kinks):
    rng = np.random.default_rng(seed)
    return [_jet(rng, 5, 0.1 + 0.8 * rng.random(int(rng.integers(1, 4))), kink=k)
            for k in kinks]


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("atols", [(1e-3, 1e-3, 1e-3, 1e-3), (0.0, 0.0, 0.0, 0.0),
                                   (0.0, 1e-3, 0.0, 1e-9)])
def test_level_tries_are_the_jobs_own(seed, atols):
    curves = _curves(seed, [0.0, 1e-7, 0.3, 0.0])         # smooth, slightly kinked, kinked
    one = _tries_one_by_one(curves, atols)
    batch = [prep._Job(c, a) for c, a in zip(curves, atols)]
    prep._all_candidates(batch)
    _same_tries(one, batch)
    assert not one[2].tries                                 # a real kink keeps its knots
    assert one[0].tries                                     # a smooth C0 knot is lowered


def _c1_curve(rng, p=5, breaks=(0.3, 0.55, 0.8)):
    """Random poles on knots of multiplicity p - 1 at ``breaks``: truly C1 there."""
    U = np.r_[[0.0] * (p + 1), np.repeat(breaks, p - 1), np.sort(rng.random(4)), [1.0] * (p + 1)]
    U.sort()
    from freecad_polarfill.nurbs import Curve
    return Curve(p, U, np.cumsum(rng.standard_normal((U.size - p - 1, 3)), axis=0))


@pytest.mark.parametrize("seed", range(3))
def test_nothing_to_lower_gives_the_curves_themselves(seed):
    rng = np.random.default_rng(seed)
    c1 = [_c1_curve(rng) for _ in range(3)]
    atols = [1e-6, 0.0, 1e-6]
    batch = [prep._Job(c, a) for c, a in zip(c1, atols)]
    prep._all_candidates(batch)
    assert not any(j.tries for j in batch)                  # their multiplicities are true
    _same_tries(_tries_one_by_one(c1, atols), batch)
    assert all(a is c for a, c in zip(prep.smooth_all(c1, atols), c1))
    # the same curves with the C1 knots inserted once more (C0 knots of a fitted jet):
    # lowered back to p - 1, and then nothing is left
    c0 = [c.insert_knot(0.55, 1) for c in c1]
    smooth = prep.smooth_all(c0, atols)
    for s, c in zip(smooth, c1):
        np.testing.assert_array_equal(s.knots, c.knots)
    assert all(a is s for a, s in zip(prep.smooth_all(smooth, atols), smooth))


@pytest.mark.parametrize("p", [1, 2, 4, 5, 7])
@pytest.mark.parametrize("first", [0, 1, 2, 3])
def test_joint_triangles_are_each_orders_own(p, first):
    """_local_derivatives steps all orders' de Boor triangles together (padded): each
    order >= first is the one-order-at-a-time triangle bit for bit, the others 0."""
    from test_coons_onepass import _triangle_by_definition
    rng = np.random.default_rng(10 * p + first)
    m = 23
    K = np.sort(rng.uniform(0.0, 1.0, (m, 2 * p)), axis=1)
    K[:, p:] += 0.1
    Q = rng.standard_normal((m, p + 1, 4))
    v = rng.uniform(-0.2, 1.3, m)                     # inside and outside the span
    got = prep._local_derivatives(p, K, Q.copy(), v, first=first)
    ref = _triangle_by_definition(p, K, Q.copy(), v)
    f = min(first, p)
    np.testing.assert_array_equal(got[:, f:], ref[:, f:])
    assert not got[:, :f].any()
