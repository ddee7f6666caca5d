"""prepare.smooth_all's knot test batched: orders 1..p-1 only, every job's jumps at once.

_local_derivatives(first=1) must give the orders >= 1 of the full evaluation bit for bit
(order 0 left 0), and _all_candidates the tries of _Job.candidates job by job.
"""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import prepare as prep
from freecad_polarfill.nurbs import Curve


def _jet(rng, p, breaks, simple=6, kink=0.0):
    """A fitted-jet-like curve: simple knots, and breaks of multiplicity p (C0 knots) where
    the curve is smooth (inserted p times) or, with ``kink``, has a small first-derivative
    jump (the pole before each break moved)."""
    k = np.sort(rng.random(simple))
    U = np.r_[[0.0] * (p + 1), k, [1.0] * (p + 1)]
    c = Curve(p, U, np.cumsum(rng.standard_normal((U.size - p - 1, 3)), axis=0))
    for b in breaks:
        c = c.insert_knot(float(b), p)
    if kink:
        P = c.points.copy()
        for b in breaks:
            i = int(np.searchsorted(c.knots, b, side="left")) - 1     # pole at the break
            P[i - 1] += kink
        c = Curve(p, c.knots, P)
    return c


@pytest.mark.parametrize("p", [3, 5])
def test_first_order_skips_only_the_values(p):
    rng = np.random.default_rng(p)
    m = 9
    K = np.sort(rng.random((m, 2 * p)), axis=1)
    Q = rng.standard_normal((m, p + 1, 4))
    v = K[:, p - 1] + (K[:, p] - K[:, p - 1]) * rng.random(m)
    full = prep._local_derivatives(p, K, Q.copy(), v)
    got = prep._local_derivatives(p, K, Q.copy(), v, first=1)
    np.testing.assert_array_equal(got[:, 1:], full[:, 1:])
    assert not got[:, 0].any()


@pytest.mark.parametrize("seed", range(4))
def test_all_candidates_are_the_jobs_own(seed):
    rng = np.random.default_rng(seed)
    curves = [_jet(rng, 5, 0.1 + 0.8 * rng.random(int(rng.integers(1, 4))),
                   kink=1e-7 * (i % 2)) for i in range(4)]
    atols = [0.0 if i == 0 else 1e-3 for i in range(len(curves))]
    one = [prep._Job(c, a) for c, a in zip(curves, atols)]
    for j in one:
        left, right = prep._pieces_at_knots(j.H, j.vals[j.multi])
        j.candidates(left, right)
    batch = [prep._Job(c, a) for c, a in zip(curves, atols)]
    prep._all_candidates(batch)
    assert sum(len(j.tries) for j in one) >= 4        # multiplicities to lower, both levels
    for a, b in zip(one, batch):
        assert len(a.tries) == len(b.tries)
        for (la, na, ta), (lb, nb, tb) in zip(a.tries, b.tries):
            assert la == lb and ta == tb
            np.testing.assert_array_equal(na, nb)
    # and smooth_all gives what smooth_knots gives each curve alone
    together = prep.smooth_all(curves, atols)
    assert any(t is not c for c, t in zip(curves, together))
    for c, a, t in zip(curves, atols, together):
        alone = prep.smooth_all([c], [a])[0]
        np.testing.assert_array_equal(alone.knots, t.knots)
        np.testing.assert_array_equal(alone.cpw, t.cpw)
