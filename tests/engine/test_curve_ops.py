"""Curve operations: knot insertion/refinement, split, reverse, degree elevation,
periodic conversion and compatibility.  Every check compares evaluations
(points and derivatives up to order 2) with the original curve."""
import numpy as np
import pytest
from scipy.interpolate import BSpline

from freecad_polarfill.errors import KernelError
from freecad_polarfill.nurbs import Curve, make_compatible
from freecad_polarfill.nurbs import periodic as per
from freecad_polarfill.nurbs.knots import breaks_and_mults, multiplicity, period_multiplicity

A, B = -0.7, 1.9          # domain of every test curve
RTOL = 1e-12
DEGREES = range(1, 8)
DIMS = (1, 3)


def _seed(*args):
    return np.random.default_rng(list(args))


def _interior(rng, p, count, top):
    """Sorted distinct interior breaks in (A, B) and multiplicities 1..top.

    The breaks lie on a grid of spacing (B - A) / 20 so that no knot span is tiny: derivatives of order k evaluated on a
    span h lose about (p / h)^k ulps, which would blur the 1e-12 checks.
    """
    grid = rng.choice(np.arange(1, 20), count, replace=False)
    br = np.sort(A + (B - A) * grid / 20)
    return br, rng.integers(1, top + 1, count)


def open_curve(rng, p, d, clamped=True):
    """Random rational open curve with repeated interior knots."""
    br, mu = _interior(rng, p, 4, p)
    inner = np.repeat(br, mu)
    if clamped:
        U = np.concatenate([np.full(p + 1, A), inner, np.full(p + 1, B)])
    else:
        U = np.concatenate([A - np.sort(rng.uniform(0.05, 1, p))[::-1], [A], inner, [B],
                            B + np.sort(rng.uniform(0.05, 1, p))])
    n = U.size - p - 1
    return Curve(p, U, rng.normal(size=(n, d)), rng.uniform(0.3, 3.0, n))


def periodic_curve(rng, p, d):
    """Random rational periodic curve: repeated knots, seam multiplicity 1..p,
    stored with a random (not necessarily canonical) offset."""
    seam = int(rng.integers(1, p + 1))
    br, mu = _interior(rng, p, 3, p)
    one = np.concatenate([np.full(seam, A), np.repeat(br, mu)])
    m = one.size
    while m < p:                       # the storage needs m >= p poles
        one = np.sort(np.append(one, rng.uniform(A + 0.05, B - 0.05)))
        m = one.size
    off = int(rng.integers(0, seam))   # K[p] may be any knot of the seam's run
    q, r = np.divmod(np.arange(m + 2 * p + 1) - p + off, m)
    K = one[r] + q * (B - A)
    return Curve(p, K, rng.normal(size=(m, d)), rng.uniform(0.3, 3.0, m), periodic=True)


def rounding_scale(c, k):
    """Size of the rounding error of a k-th derivative evaluated from c's poles:
    pole size times (p / shortest span)^k, in units of one ulp."""
    br, _ = breaks_and_mults(c.knots)
    a, b = c.domain
    spans = np.diff(br[(br >= a) & (br <= b)])
    return np.finfo(float).eps * np.abs(c.cpw).max() * (c.degree / spans.min()) ** k


def assert_same(c, ref, ts, n=2, rtol=RTOL):
    """Points agree at ``ts``; derivatives up to n at the ``ts`` strictly inside
    both domains (at a domain end a derivative is one-sided).  Order k is
    compared to ``rtol`` times its size, or to 64 ulps of the rounding scale of
    either representation where that is larger (fine high-degree spans)."""
    got, want = c.evaluate(ts, n), ref.evaluate(ts, n)
    inside = np.ones(len(ts), dtype=bool)
    for cur in (c, ref):
        inside &= (ts > cur.domain[0]) & (ts < cur.domain[1])
    for k in range(n + 1):
        rows = slice(None) if k == 0 else inside
        atol = max(rtol * max(1.0, np.abs(want[rows, k]).max()),
                   64 * rounding_scale(c, k), 64 * rounding_scale(ref, k))
        np.testing.assert_allclose(got[rows, k], want[rows, k], rtol=0, atol=atol,
                                   err_msg=f"derivative order {k}")


def samples(rng, c, lo=None, hi=None, k=40):
    """Both ends and random parameters of [lo, hi] (default: the domain of c)."""
    a, b = c.domain
    lo, hi = (a if lo is None else lo), (b if hi is None else hi)
    return np.concatenate([[lo, hi], rng.uniform(lo, hi, k)])


def one_period(c):
    """Knots of one period [a, b) of a periodic curve, sorted (any storage offset)."""
    a, b = c.domain
    v = c.knots[c.degree:c.degree + c.n_ctrl]
    return np.sort(np.where(v >= b - 1e-12, v - c.period, v))


def both(rng, p, d):
    return [open_curve(rng, p, d), open_curve(rng, p, d, clamped=False),
            periodic_curve(rng, p, d)]


# -- knot vector helpers ------------------------------------------------------
def test_breaks_and_mults_and_multiplicity():
    U = [0, 0, 0, 0.25, 0.5, 0.5, 0.5 + 1e-14, 1, 1, 1]
    br, mu = breaks_and_mults(U)
    np.testing.assert_array_equal(br, [0, 0.25, 0.5, 1])
    np.testing.assert_array_equal(mu, [3, 1, 3, 3])
    assert multiplicity(U, 0.5) == 3
    assert multiplicity(U, 0.3) == 0
    assert multiplicity(U, 0.25 + 1e-13) == 1


@pytest.mark.parametrize("p", DEGREES)
def test_periodic_evaluation_matches_scipy(p):
    rng = _seed(p, 0)
    c = periodic_curve(rng, p, 3)
    ts = samples(rng, c)[2:]               # inside the domain
    spl = BSpline(c.knots, c.unwrapped_cpw(), p, extrapolate=False)
    h = spl(ts)
    want = h[:, :-1] / h[:, -1:]
    np.testing.assert_allclose(c(ts), want, rtol=0, atol=RTOL * np.abs(want).max())
    d1 = spl.derivative(1)(ts)
    want1 = (d1[:, :-1] - want * d1[:, -1:]) / h[:, -1:]      # quotient rule
    np.testing.assert_allclose(c.evaluate(ts, 1)[:, 1], want1, rtol=0,
                               atol=RTOL * np.abs(want1).max())
    # outside the domain the curve wraps with the period
    np.testing.assert_allclose(c(ts + 2 * (B - A)), c(ts), rtol=0, atol=1e-11)


# -- knot insertion and refinement --------------------------------------------
@pytest.mark.parametrize("p", DEGREES)
@pytest.mark.parametrize("d", DIMS)
def test_insert_knot_keeps_curve(p, d):
    rng = _seed(p, d, 1)
    for c in both(rng, p, d):
        ts = samples(rng, c)
        # a new knot, inserted up to the degree
        u = float(rng.uniform(A, B))
        times = int(rng.integers(1, p + 1))
        c2 = c.insert_knot(u, times)
        assert c2.n_ctrl == c.n_ctrl + times
        assert c2.domain == c.domain and c2.periodic == c.periodic and c2.rational
        assert multiplicity(c2.knots, u) >= times
        assert_same(c2, c, ts)
        # an existing interior knot (from the curve's knot vector)
        br, mu = breaks_and_mults(c.knots[p + 1:-p - 1])
        free = [(b, m) for b, m in zip(br, mu) if m < p and A < b < B]
        if free:
            b, m = free[0]
            c3 = c.insert_knot(b, p - m)
            assert multiplicity(c3.knots, b) == (multiplicity(c.knots, b) + p - m)
            assert_same(c3, c, ts)


@pytest.mark.parametrize("p", DEGREES)
def test_insert_knot_periodic_every_period(p):
    rng = _seed(p, 2)
    c = periodic_curve(rng, p, 3)
    seam = period_multiplicity(c, A)
    ts = samples(rng, c)
    if seam < p:                           # insertion at the seam (a == b)
        for u in c.domain:
            c2 = c.insert_knot(u, 1)
            assert period_multiplicity(c2, A) == seam + 1
            assert c2.n_ctrl == c.n_ctrl + 1
            assert_same(c2, c, ts)
    u = float(rng.uniform(A, B))
    c2 = c.insert_knot(u, 1)
    assert period_multiplicity(c2, u) == 1
    # the stored knots are periodic: the knot appears once in each period
    np.testing.assert_allclose(np.setdiff1d(one_period(c2), one_period(c)), [u],
                               rtol=0, atol=1e-14)
    assert_same(c2, c, ts)


@pytest.mark.parametrize("p", DEGREES)
@pytest.mark.parametrize("d", DIMS)
def test_refine_keeps_curve(p, d):
    rng = _seed(p, d, 3)
    for c in both(rng, p, d):
        new = np.concatenate([rng.uniform(A, B, 5), np.full(min(p, 2), 0.123)])
        c2 = c.refine(new)
        assert c2.n_ctrl == c.n_ctrl + new.size
        assert multiplicity(c2.knots, 0.123) >= min(p, 2)
        assert_same(c2, c, samples(rng, c))
        assert c.refine([]).n_ctrl == c.n_ctrl


def test_insert_knot_bad_input():
    rng = _seed(3, 3, 4)
    c = open_curve(rng, 3, 3)
    pc = periodic_curve(rng, 3, 3)
    u = float(rng.uniform(A, B))
    with pytest.raises(KernelError, match="multiplicity"):
        c.insert_knot(u, 4)
    with pytest.raises(KernelError, match="multiplicity"):
        c.insert_knot(u, 2).insert_knot(u, 2)
    with pytest.raises(KernelError, match="multiplicity"):
        c.insert_knot(A)                   # clamped end: already p + 1
    with pytest.raises(KernelError, match="multiplicity"):
        pc.refine([u, u, u, u])
    for bad in (B + 0.01, A - 1.0, np.nan):
        with pytest.raises(KernelError, match="outside"):
            c.insert_knot(bad)
        with pytest.raises(KernelError, match="outside"):
            pc.insert_knot(bad)
    with pytest.raises(KernelError, match="times"):
        c.insert_knot(u, -1)
    with pytest.raises(KernelError, match="times"):
        c.insert_knot(u, 1.5)
    with pytest.raises(KernelError, match="number"):
        c.insert_knot("x")


# -- split and reverse ---------------------------------------------------------
@pytest.mark.parametrize("p", DEGREES)
@pytest.mark.parametrize("d", DIMS)
def test_split(p, d):
    rng = _seed(p, d, 5)
    for c in both(rng, p, d):
        t = float(rng.uniform(A + 0.2, B - 0.2))
        left, right = c.split(t)
        a, b = c.domain
        assert left.domain == (a, t) and right.domain == (t, b)
        for piece in (left, right):
            assert not piece.periodic and piece.rational and piece.degree == p
            assert np.all(piece.knots[:p + 1] == piece.knots[0])
            assert np.all(piece.knots[-p - 1:] == piece.knots[-1])
        assert_same(left, c, samples(rng, c, hi=t))
        assert_same(right, c, samples(rng, c, lo=t))
        # the pieces meet at C(t)
        np.testing.assert_allclose(left.points[-1], right.points[0], rtol=0, atol=1e-14)
        np.testing.assert_allclose(left.points[-1], c(t)[0], rtol=0, atol=1e-12)
    # split at an existing knot
    c = open_curve(rng, p, d)
    t = float(c.knots[p + 1])
    left, right = c.split(t)
    assert_same(left, c, samples(rng, c, hi=t))
    assert_same(right, c, samples(rng, c, lo=t))


def test_split_bad_input():
    c = open_curve(_seed(2, 1, 6), 2, 1)
    for t in (A, B, B + 1):
        with pytest.raises(KernelError):
            c.split(t)


@pytest.mark.parametrize("p", DEGREES)
@pytest.mark.parametrize("d", DIMS)
def test_reverse(p, d):
    rng = _seed(p, d, 7)
    for c in both(rng, p, d):
        r = c.reverse()
        assert r.domain == c.domain and r.periodic == c.periodic and r.n_ctrl == c.n_ctrl
        a, b = c.domain
        ts = rng.uniform(a, b, 40)
        got, want = r.evaluate(a + b - ts, 2), c.evaluate(ts, 2)
        for k, sign in enumerate((1, -1, 1)):
            scale = max(1.0, np.abs(want[:, k]).max())
            np.testing.assert_allclose(got[:, k], sign * want[:, k], rtol=0,
                                       atol=RTOL * scale)
        assert_same(r.reverse(), c, samples(rng, c))


# -- degree elevation ----------------------------------------------------------
@pytest.mark.parametrize("p", DEGREES)
@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("times", (1, 2))
def test_elevate_degree(p, d, times):
    rng = _seed(p, d, 8 + times)
    for c in both(rng, p, d):
        e = c.elevate_degree(times)
        assert e.degree == p + times and e.periodic == c.periodic and e.rational
        assert e.domain == c.domain
        assert_same(e, c, samples(rng, c))
        if c.periodic:
            one, onee = one_period(c), one_period(e)
        else:
            one = per.to_open(c).knots[p + 1:-p - 1]
            onee = e.knots[p + times + 1:-p - times - 1]
        br, mu = breaks_and_mults(one)
        bre, mue = breaks_and_mults(onee)
        np.testing.assert_allclose(bre, br, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(mue, mu + times)


def test_elevate_bezier_circle_exact():
    """Quarter circle as a rational quadratic, elevated: still on the circle."""
    w = np.sqrt(0.5)
    c = Curve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, w, 1])
    e = c.elevate_degree(2)
    ts = np.linspace(0, 1, 101)
    np.testing.assert_allclose(np.linalg.norm(e(ts), axis=1), 1.0, rtol=0, atol=1e-14)
    # the degree-3 elevation of a Bezier curve has the known poles (eq. 5.36)
    e1 = c.elevate_degree(1)
    P = c.cpw
    want = np.array([P[0], (P[0] + 2 * P[1]) / 3, (2 * P[1] + P[2]) / 3, P[2]])
    np.testing.assert_allclose(e1.cpw, want, rtol=0, atol=1e-15)


def test_elevate_bad_input():
    c = open_curve(_seed(2, 1, 9), 2, 1)
    with pytest.raises(KernelError, match="times"):
        c.elevate_degree(-1)
    assert c.elevate_degree(0).degree == 2


# -- periodic conversion ------------------------------------------------------
@pytest.mark.parametrize("p", DEGREES)
@pytest.mark.parametrize("d", DIMS)
def test_open_periodic_round_trip(p, d):
    rng = _seed(p, d, 10)
    c = periodic_curve(rng, p, d)
    ts = samples(rng, c)
    o = per.to_open(c)
    assert not o.periodic and o.domain == c.domain
    a, b = c.domain
    assert np.all(o.knots[:p + 1] == a) and np.all(o.knots[-p - 1:] == b)
    assert_same(o, c, ts)
    back = per.to_periodic(o)
    assert back.periodic and back.n_ctrl == c.n_ctrl and back.domain == c.domain
    assert per.seam_continuity(back) == per.seam_continuity(c)
    assert_same(back, c, ts)
    # canonical storage: the same knots as the canonical form of the input
    np.testing.assert_allclose(back.knots, per.canonical(c).knots, rtol=0, atol=1e-12)
    # a lower requested continuity keeps more poles and the same geometry
    k = per.seam_continuity(c)
    if k > 0:
        low = per.to_periodic(o, continuity=k - 1)
        assert low.n_ctrl == c.n_ctrl + 1
        assert_same(low, c, ts)


def test_to_periodic_c1_closed_curve():
    """A clamped curve closed with C^1 by construction (not made by to_open)."""
    rng = _seed(3, 3, 11)
    p = 3
    U = np.concatenate([np.full(p + 1, A), np.sort(rng.uniform(A, B, 5)), np.full(p + 1, B)])
    P = rng.normal(size=(U.size - p - 1, 3))
    P[-1] = P[0]
    P[-2] = P[0] - (P[1] - P[0]) * (B - U[-p - 2]) / (U[p + 1] - A)
    c = Curve(p, U, P)
    pc = per.to_periodic(c)
    assert per.seam_continuity(pc) == 1 and not pc.rational
    assert_same(pc, c, samples(rng, c))
    with pytest.raises(KernelError, match="C\\^2"):
        per.to_periodic(c, continuity=2)
    # C^0 only when the tangent is broken
    P[-2] += 0.1
    pc0 = per.to_periodic(Curve(p, U, P))
    assert per.seam_continuity(pc0) == 0


def test_to_periodic_bad_input():
    rng = _seed(3, 1, 12)
    c = open_curve(rng, 3, 3)                  # random ends: not closed
    with pytest.raises(KernelError, match="do not join"):
        per.to_periodic(c)
    pc = periodic_curve(rng, 3, 3)
    o = per.to_open(pc)
    with pytest.raises(KernelError, match="continuity"):
        per.to_periodic(o, continuity=3)
    k = per.seam_continuity(pc)
    if k < 2:
        with pytest.raises(KernelError, match="do not join"):
            per.to_periodic(o, continuity=k + 1)


# -- compatibility -------------------------------------------------------------
@pytest.mark.parametrize("d", DIMS)
@pytest.mark.parametrize("kind", ("open", "periodic"))
def test_make_compatible(d, kind):
    rng = _seed(len(kind), d, 13)
    make = periodic_curve if kind == "periodic" else open_curve
    curves = [make(rng, p, d) for p in (1, 3, 4, 6)]
    if kind == "open":
        curves.append(open_curve(rng, 2, d, clamped=False))
        curves.append(Curve(2, [A, A, A, B, B, B], rng.normal(size=(3, d))))  # non-rational
    out = make_compatible(curves)
    assert len(out) == len(curves)
    for c, o in zip(curves, out):
        assert o.degree == 6 and o.periodic == (kind == "periodic")
        assert o.rational == c.rational and o.domain == c.domain
        np.testing.assert_array_equal(o.knots, out[0].knots)
        assert o.n_ctrl == out[0].n_ctrl
        assert_same(o, c, samples(rng, c))
    # every break keeps at least its multiplicity raised by the elevation
    def knots(c):
        return one_period(c) if c.periodic else per.to_open(c).knots

    br, mu = breaks_and_mults(knots(out[0]))
    for c in curves:
        e = c.elevate_degree(6 - c.degree)
        for b, m in zip(*breaks_and_mults(knots(e))):
            j = np.argmin(np.abs(br - b))
            if abs(br[j] - b) < 1e-12:
                assert mu[j] >= min(m, 7)


def test_make_compatible_bad_input():
    rng = _seed(2, 3, 14)
    c, pc = open_curve(rng, 2, 3), periodic_curve(rng, 2, 3)
    with pytest.raises(KernelError, match="periodic"):
        make_compatible([c, pc])
    other = Curve(2, [0, 0, 0, 1, 1, 1], rng.normal(size=(3, 3)))
    with pytest.raises(KernelError, match="reparameterize"):
        make_compatible([c, other])
    with pytest.raises(KernelError, match="at least one"):
        make_compatible([])
    with pytest.raises(KernelError, match="not a Curve"):
        make_compatible([c, np.zeros((3, 3))])


@pytest.mark.parametrize("shift", (1e-16, 3e-13, 2e-12, 1e-11))
def test_make_compatible_knots_differing_in_last_bits(shift):
    """Knots of different curves within KNOT_TOL merge into one; farther ones stay apart."""
    rng = _seed(3, 3, 15)
    m = 0.4
    a = Curve(3, [A] * 4 + [m] * 3 + [B] * 4, rng.normal(size=(7, 3)))
    b = Curve(3, [A] * 4 + [m + shift] * 3 + [B] * 4, rng.normal(size=(7, 3)))
    c = Curve(3, [A] * 4 + [m + min(shift, 1e-12) / 2, m + shift] + [B] * 4, rng.normal(size=(6, 3)),
              rng.uniform(0.5, 2.0, 6))
    out = make_compatible([a, b, c])
    for o in out[1:]:
        np.testing.assert_array_equal(o.knots, out[0].knots)
    br, mu = breaks_and_mults(out[0].knots[4:-4], 0.0)
    tol = 1e-12 * (B - A)                  # KNOT_TOL relative to the domain
    assert list(mu) == ([3] if shift < tol else [3, 3])
    t = np.linspace(A, B, 23)
    for o, q in zip(out, (a, b, c)):      # moving a C0 knot by ~shift moves the curve by ~shift
        assert np.abs(o(t) - q(t)).max() <= 1e-11
