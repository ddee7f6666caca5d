"""Fuzzed kernel constructors and operations: bad input gets a clear KernelError.

Hypothesis (derandomized) builds valid curve and surface arguments, then
corrupts one of them (bad knot vectors, zero / negative / NaN / infinite
weights, NaN points, wrong shapes, degree 0, fractional or huge).  A corrupted
call must raise :class:`KernelError` whose message names the bad argument
(degree, knot, weight or point); nothing else may escape.  Uncorrupted
arguments must construct a curve that evaluates to finite values and, with
all points 1, to 1 (partition of unity).  Random operations on valid curves
either raise KernelError (bad parameter) or keep the geometry.
"""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from freecad_polarfill.errors import KernelError, PolarFillError
from freecad_polarfill.nurbs import Curve, Surface, make_compatible, product
from freecad_polarfill.nurbs import periodic as periodic_mod

FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])


# -- valid arguments ------------------------------------------------------------
def open_knots(rng, p, n):
    """Clamped knots, shape (n + p + 1,), random interior multiplicities <= p."""
    k = n - p - 1                                   # interior knots
    inner = np.sort(rng.uniform(0.05, 0.95, k))
    if k >= 2 and rng.uniform() < 0.5:              # a repeated interior knot
        j = int(rng.integers(0, k - 1))
        inner[j + 1:j + 1 + min(p - 1, k - j - 1)] = inner[j]
        inner = np.sort(inner)
    a, b = rng.uniform(-5, 5), rng.uniform(0.5, 20)
    return a + b * np.concatenate([np.zeros(p + 1), inner, np.ones(p + 1)])


def periodic_knots(rng, p, m):
    """Unwrapped periodic knots, shape (m + 2p + 1,): t[i + m] - t[i] = period."""
    spans = rng.uniform(0.2, 1.5, m)
    x = np.concatenate([[0.0], np.cumsum(spans)])   # one period, x[m] = period
    T = x[-1]
    j = np.arange(-p, m + p + 1)
    return rng.uniform(-3, 3) + x[j % m] + T * np.floor_divide(j, m)


@st.composite
def curve_args(draw):
    """Valid keyword arguments of Curve(...) and a generator seed."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    periodic = draw(st.booleans())
    p = draw(st.one_of(st.integers(1, 5), st.integers(12, 20)))      # huge degrees too
    n = p + 1 + draw(st.integers(0, 6))
    d = draw(st.integers(1, 3))
    knots = periodic_knots(rng, p, n) if periodic else open_knots(rng, p, n)
    weights = rng.uniform(0.2, 5.0, n) if draw(st.booleans()) else None
    return dict(degree=p, knots=knots, points=rng.normal(size=(n, d)) * 10, weights=weights,
                periodic=periodic), seed


BAD_DEGREES = [0, -1, 2.5, np.nan, np.inf, None, "3", "three", True, [2, 3]]
BAD_NUMBERS = [0.0, -1.0, -1e-3, np.nan, np.inf, -np.inf]


def corrupt(args, kind, rng):
    """One corruption of valid Curve/Surface arguments; returns (args, keyword)."""
    a = dict(args)
    key, _, how = kind.partition(":")
    if key == "degree":
        a[how] = BAD_DEGREES[int(rng.integers(len(BAD_DEGREES)))]
        return a, "degree"
    if key == "degree_too_high":
        a[how] = a[how] + int(rng.integers(1, 4)) + a["points"].shape[0 if how != "degree_v"
                                                                      else 1]
        return a, "degree"
    if key.startswith("knots"):
        kname = how or "knots"
        k = np.array(a[kname], dtype=float)
        sub = key.partition("/")[2]
        i = int(rng.integers(0, k.size))
        if sub == "short":
            k = k[:-1]
        elif sub == "long":
            k = np.append(k, k[-1])
        elif sub == "nan":
            k[i] = np.nan
        elif sub == "inf":
            k[i] = np.inf
        elif sub == "decreasing":
            k = k[::-1].copy()
        elif sub == "flat":
            k[:] = k[0]
        elif sub == "none":
            k = None
        elif sub == "text":
            k = "0 0 1 1"
        a[kname] = k
        return a, "knot"
    if key == "weights":
        n_shape = a["points"].shape[:-1]
        w = rng.uniform(0.5, 2.0, n_shape) if a.get("weights") is None \
            else np.array(a["weights"], dtype=float)
        if how == "shape":
            w = w.ravel()[:-1]
        else:
            w.flat[int(rng.integers(0, w.size))] = BAD_NUMBERS[int(how)]
        a["weights"] = w
        return a, "weight"
    if key == "points":
        pts = np.array(a["points"], dtype=float)
        if how == "nan":
            pts.flat[int(rng.integers(0, pts.size))] = np.nan
        elif how == "inf":
            pts.flat[int(rng.integers(0, pts.size))] = -np.inf
        elif how == "ndim":
            pts = pts[..., None, :]
        elif how == "empty":
            pts = pts[..., :0]
        elif how == "complex":
            pts = pts + 1j
        elif how == "text":
            pts = "points"
        a["points"] = pts
        return a, "point"
    raise AssertionError(kind)


CURVE_CORRUPTIONS = (["degree:degree", "degree_too_high:degree"]
                     + [f"knots/{s}" for s in ("short", "long", "nan", "inf", "decreasing",
                                               "flat", "none", "text")]
                     + [f"weights:{i}" for i in range(len(BAD_NUMBERS))] + ["weights:shape"]
                     + [f"points:{s}" for s in ("nan", "inf", "ndim", "empty", "complex",
                                                "text")])


def expect_kernel_error(fn, keyword):
    """Call ``fn``; it must raise KernelError whose message contains ``keyword``."""
    try:
        fn()
    except KernelError as exc:
        msg = str(exc)
        assert keyword in msg.lower(), f"message {msg!r} does not name the {keyword}"
        assert len(msg) > 20
        return msg
    except Exception as exc:  # noqa: BLE001 - the point of the test
        pytest.fail(f"{type(exc).__name__} escaped instead of KernelError: {exc}")
    pytest.fail("bad input was accepted")


def sample_params(curve, rng, m=25):
    a, b = curve.domain
    return np.concatenate([[a, b], rng.uniform(a, b, m)])


# -- curves ---------------------------------------------------------------------
@FUZZ
@given(curve_args())
def test_valid_curve_constructs_and_is_partition_of_unity(case):
    args, seed = case
    rng = np.random.default_rng(seed)
    c = Curve(**args)
    t = sample_params(c, rng)
    ders = c.evaluate(t, 2)
    assert ders.shape == (t.size, 3, args["points"].shape[1])
    assert np.all(np.isfinite(ders))
    ones = Curve(args["degree"], args["knots"], np.ones((c.n_ctrl, 1)), args["weights"],
                 args["periodic"])
    vals = ones.evaluate(t, 2)
    assert np.allclose(vals[:, 0, 0], 1.0, atol=1e-10)        # sum of rational basis = 1
    # its derivatives vanish, relative to the bound (p w_max / (h_min w_min))^k of the basis'
    w = np.ones(1) if args["weights"] is None else args["weights"]
    bound = args["degree"] * w.max() / (np.diff(np.unique(args["knots"])).min() * w.min())
    assert np.all(np.abs(vals[:, 1, 0]) <= 1e-9 * bound)
    assert np.all(np.abs(vals[:, 2, 0]) <= 1e-9 * bound ** 2)
    # the homogeneous round trip is the same curve
    h = Curve.from_homogeneous(c.degree, c.knots, c.cpw, c.rational, c.periodic)
    assert np.allclose(h(t), c(t), rtol=0, atol=1e-9 * np.abs(c.points).max())


@FUZZ
@given(curve_args(), st.sampled_from(CURVE_CORRUPTIONS))
def test_corrupted_curve_raises_kernel_error(case, kind):
    args, seed = case
    rng = np.random.default_rng(seed)
    bad, keyword = corrupt(args, kind, rng)
    expect_kernel_error(lambda: Curve(**bad), keyword)


@FUZZ
@given(curve_args(), st.sampled_from(["w0", "w-", "wnan", "pnan", "ndim", "d0"]))
def test_corrupted_homogeneous_curve_raises_kernel_error(case, kind):
    args, seed = case
    rng = np.random.default_rng(seed)
    cpw = Curve(**args).cpw.copy()
    i = int(rng.integers(0, cpw.shape[0]))
    if kind == "w0":
        cpw[i, -1] = 0.0
    elif kind == "w-":
        cpw[i, -1] = -rng.uniform(0.1, 2.0)
    elif kind == "wnan":
        cpw[i, -1] = np.nan
    elif kind == "pnan":
        cpw[i, 0] = np.nan
    elif kind == "ndim":
        cpw = cpw[None]
    else:
        cpw = cpw[:, -1:]
    expect_kernel_error(lambda: Curve.from_homogeneous(args["degree"], args["knots"], cpw,
                                                       periodic=args["periodic"]),
                        "homogeneous")


def test_periodic_knots_that_are_not_periodic_raise():
    rng = np.random.default_rng(7)
    k = periodic_knots(rng, 3, 6)
    k[-1] += 0.05                                   # still increasing, period broken
    msg = expect_kernel_error(lambda: Curve(3, k, rng.normal(size=(6, 3)), periodic=True),
                              "knot")
    assert "periodic" in msg


def test_interior_multiplicity_above_degree_raises():
    k = [0, 0, 0, 0, 0.5, 0.5, 0.5, 0.5, 0.5, 1, 1, 1, 1]
    msg = expect_kernel_error(lambda: Curve(3, k, np.zeros((9, 2))), "knot")
    assert "multiplicity 5" in msg


@pytest.mark.parametrize("n", [-1, 1.5, "2", None])
def test_derivative_order_must_be_a_nonnegative_integer(n):
    c = Curve(2, [0, 0, 0, 1, 1, 1], np.eye(3))
    expect_kernel_error(lambda: c.evaluate([0.5], n), "derivative order")
    s = Surface(1, 1, [0, 0, 1, 1], [0, 0, 1, 1], np.zeros((2, 2, 3)))
    expect_kernel_error(lambda: s.derivatives([0.5], [0.5], n), "derivative order")


# -- operations on valid curves ------------------------------------------------------
OPS = ["insert", "insert_many", "refine", "split", "elevate", "reparam", "mobius", "reverse"]


def run_op(c, op, rng, bad):
    """Apply a random (valid or, with ``bad``, invalid) operation; returns (curve, map)."""
    a, b = c.domain
    if op in ("insert", "insert_many"):
        t = rng.choice([a - 1.0, b + 0.5, np.nan]) if bad else rng.uniform(a, b)
        times = (c.degree + 1 + int(rng.integers(0, 3))) if bad and op == "insert_many" \
            else int(rng.integers(1, 3)) if op == "insert_many" else 1
        if bad and op == "insert_many":
            t = rng.uniform(a, b)
        return c.insert_knot(t, min(times, c.degree) if not bad else times), None
    if op == "refine":
        vals = rng.uniform(a, b, 3)
        if bad:
            vals[1] = rng.choice([np.inf, a - 3.0])
        return c.refine(np.sort(vals)), None
    if op == "split":
        t = rng.choice([a, b, b + 1.0]) if bad else a + (b - a) * rng.uniform(0.1, 0.9)
        left, right = c.split(t)
        return left, None                       # left agrees with c on [a, t]
    if op == "elevate":
        return c.elevate_degree(-1 if bad else int(rng.integers(0, 3))), None
    if op == "reparam":
        lo, hi = (1.0, 1.0 - rng.uniform(0, 1)) if bad else (-2.0, 5.0)
        return c.reparameterize(lo, hi), (lambda t: lo + (t - a) * (hi - lo) / (b - a))
    if op == "mobius":
        alpha = rng.choice([0.0, 1.0, -0.5, 1.5]) if bad else rng.uniform(0.2, 0.8)
        from freecad_polarfill.nurbs.reparam import mobius_parameter
        out = c.mobius(alpha)
        # C_new(s) = C(psi(s)): compare C_new at s with C at psi(s)
        return out, ("mobius", lambda s: mobius_parameter(alpha, s, a, b))
    if op == "reverse":
        return c.reverse(), (lambda t: a + b - t)
    raise AssertionError(op)


@FUZZ
@given(curve_args(), st.sampled_from(OPS), st.booleans())
def test_operations_raise_kernel_error_or_keep_the_curve(case, op, bad):
    args, seed = case
    if args["degree"] > 8:
        args = dict(args, degree=3, knots=(periodic_knots if args["periodic"] else open_knots)(
            np.random.default_rng(seed), 3, args["points"].shape[0]))
    rng = np.random.default_rng(seed + 1)
    c = Curve(**args)
    bad = bad and op != "reverse"              # reversal has no bad argument
    if bad or (op == "mobius" and c.periodic):
        expect_kernel_error(lambda: run_op(c, op, rng, bad=True) if bad else
                            run_op(c, op, rng, bad=False), "")
        return
    out, mapping = run_op(c, op, rng, bad=False)
    lo, hi = out.domain
    s = np.linspace(lo, hi, 31)
    size = np.abs(c.points).max()
    if mapping is None:                          # same parameterization
        ref = c(s)
    elif isinstance(mapping, tuple):             # C_new(s) = C(psi(s))
        ref = c(mapping[1](s))
    else:                                        # C_new(map(t)) = C(t)
        t = np.linspace(*c.domain, 31)
        s, ref = mapping(t), c(t)
    assert np.allclose(out(s), ref, rtol=0, atol=1e-8 * size)


def test_misuse_of_helpers_raises_kernel_error():
    c = Curve(3, [0, 0, 0, 0, 1, 1, 1, 1], np.random.default_rng(3).normal(size=(4, 3)))
    scalar = Curve(1, [0, 0, 2, 2], np.ones((2, 1)))
    expect_kernel_error(lambda: make_compatible([]), "curve")
    expect_kernel_error(lambda: make_compatible([c, "edge"]), "curve")
    expect_kernel_error(lambda: make_compatible([c, scalar]), "domain")
    expect_kernel_error(lambda: product(c, c), "scalar")
    expect_kernel_error(lambda: product(scalar, c), "domain")
    expect_kernel_error(lambda: periodic_mod.to_periodic(c), "join")
    expect_kernel_error(lambda: c.insert_knot("middle"), "number")


# -- surfaces -------------------------------------------------------------------------
@st.composite
def surface_args(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    out = {}
    shape = []
    for name in ("u", "v"):
        per = draw(st.booleans())
        p = draw(st.integers(1, 4))
        n = p + 1 + draw(st.integers(0, 3))
        out[f"degree_{name}"] = p
        out[f"knots_{name}"] = periodic_knots(rng, p, n) if per else open_knots(rng, p, n)
        out[f"periodic_{name}"] = per
        shape.append(n)
    out["points"] = rng.normal(size=tuple(shape) + (3,))
    out["weights"] = rng.uniform(0.3, 3.0, shape) if draw(st.booleans()) else None
    return out, seed


SURFACE_CORRUPTIONS = (["degree:degree_u", "degree:degree_v", "degree_too_high:degree_u",
                        "degree_too_high:degree_v"]
                       + [f"knots/{s}:knots_{d}" for s in ("short", "nan", "decreasing", "flat",
                                                           "text") for d in "uv"]
                       + [f"weights:{i}" for i in range(len(BAD_NUMBERS))] + ["weights:shape"]
                       + [f"points:{s}" for s in ("nan", "inf", "ndim", "empty", "text")])


@FUZZ
@given(surface_args())
def test_valid_surface_constructs_and_is_partition_of_unity(case):
    args, seed = case
    rng = np.random.default_rng(seed)
    s = Surface(**args)
    (a, b), (c, d) = s.domain_u, s.domain_v
    u, v = rng.uniform(a, b, 20), rng.uniform(c, d, 20)
    ders = s.derivatives(u, v, 2)
    assert ders.shape == (20, 3, 3, 3) and np.all(np.isfinite(ders))
    ones = Surface(**dict(args, points=np.ones(args["points"].shape[:2] + (1,))))
    assert np.allclose(ones.evaluate(u, v)[:, 0], 1.0, atol=1e-10)


@FUZZ
@given(surface_args(), st.sampled_from(SURFACE_CORRUPTIONS))
def test_corrupted_surface_raises_kernel_error(case, kind):
    args, seed = case
    rng = np.random.default_rng(seed)
    bad, keyword = corrupt(args, kind, rng)
    msg = expect_kernel_error(lambda: Surface(**bad), keyword)
    assert isinstance(msg, str)


@FUZZ
@given(surface_args(), st.sampled_from(["w0", "w-", "wnan", "ndim"]))
def test_corrupted_homogeneous_surface_raises_kernel_error(case, kind):
    args, seed = case
    rng = np.random.default_rng(seed)
    cpw = Surface(**args).cpw.copy()
    i, j = (int(rng.integers(0, n)) for n in cpw.shape[:2])
    if kind == "w0":
        cpw[i, j, -1] = 0.0
    elif kind == "w-":
        cpw[i, j, -1] = -1.0
    elif kind == "wnan":
        cpw[i, j, -1] = np.nan
    else:
        cpw = cpw[0]
    expect_kernel_error(lambda: Surface.from_homogeneous(
        args["degree_u"], args["degree_v"], args["knots_u"], args["knots_v"], cpw,
        periodic_u=args["periodic_u"], periodic_v=args["periodic_v"]), "homogeneous")


def test_kernel_error_is_a_polarfill_value_error():
    assert issubclass(KernelError, PolarFillError) and issubclass(KernelError, ValueError)
    with pytest.raises(ValueError, match="weights must be finite and positive"):
        Curve(1, [0, 0, 1, 1], np.eye(2), weights=[1.0, 0.0])
