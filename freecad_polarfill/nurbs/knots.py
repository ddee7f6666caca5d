"""Knot operations on NURBS curves: insertion, refinement, splitting, reversal.

Everything works on homogeneous control points ``(w x, w)``, so rational
curves are transformed exactly.  The private ``_*_open`` helpers act on raw
arrays ``(U, P)`` of an open B-spline (knots of shape ``(N + p + 1,)``, poles
of shape ``(N, D)`` with any ``D``); they are linear in ``P`` and also serve to
build transformation matrices (``P`` = identity) in ``elevate`` and
``periodic``.

Periodic curves (storage described in ``curve.py``) are handled through their
bi-infinite form: a few periods are unrolled into an open B-spline, every
period receives the same insertions, and one period of poles is extracted
again (:func:`_periodic_insert`).  A knot inserted in a periodic curve is thus
inserted in every period, and ``m`` distinct poles become ``m + times``.
"""
import numpy as np

from ..errors import KernelError
from .tolerances import KNOT_TOL


def breaks_and_mults(knots, tol=KNOT_TOL):
    """Distinct knot values and their multiplicities.

    Parameters
    ----------
    knots : array_like, shape (k,)
        Non-decreasing knots.
    tol : float
        Consecutive knots closer than ``tol`` are one break.

    Returns
    -------
    breaks : ndarray, shape (b,)
        First value of every group of equal knots.
    mults : ndarray of int, shape (b,)
    """
    k = np.asarray(knots, dtype=float).ravel()
    if k.size == 0:
        return np.zeros(0), np.zeros(0, dtype=int)
    # the flags of ``concatenate([[True], diff(k) > tol])`` in one preallocated array, and
    # the multiplicities ``diff(append(starts, k.size))`` by slicing (few numpy calls: this
    # runs hundreds of times per fill)
    start = np.empty(k.size, bool)
    start[0] = True
    np.greater(k[1:] - k[:-1], tol, out=start[1:])
    starts = start.nonzero()[0]
    mults = np.empty(starts.size, starts.dtype)
    mults[:-1] = starts[1:] - starts[:-1]
    mults[-1] = k.size - starts[-1]
    return k[starts], mults


def multiplicity(knots, t, tol=KNOT_TOL):
    """Number of knots within ``tol`` of ``t`` (0 if ``t`` is no knot)."""
    k = np.asarray(knots, dtype=float).ravel()
    return int(np.count_nonzero(np.abs(k - float(t)) <= tol))


# -- array-level helpers (open knot vectors) -------------------------------
def _tol(knots):
    """Knot tolerance scaled to the size of the parameters."""
    return KNOT_TOL * max(1.0, float(np.max(np.abs(knots))))


def _snap(knots, u, tol):
    """``u`` replaced by the nearest knot if it lies within ``tol`` of it."""
    i = int(np.argmin(np.abs(knots - u)))
    return float(knots[i]) if abs(knots[i] - u) <= tol else float(u)


def _insert_open(U, P, p, u, r):
    """Insert ``u`` r times into an open B-spline (NURBS Book A5.1).

    Parameters
    ----------
    U : ndarray, shape (N + p + 1,)
    P : ndarray, shape (N, D)
    p : int
    u : float
        Inside the domain ``[U[p], U[N]]``, exactly equal to a knot if it is one.
    r : int
        Copies to insert; the multiplicity ``s + r`` may reach ``p + 1`` (the
        last copy then duplicates the pole on the curve, a C^-1 break).

    Returns
    -------
    U : ndarray, shape (N + r + p + 1,)
    P : ndarray, shape (N + r, D)
    """
    if r <= 0:
        return U, P
    s = int(np.count_nonzero(U == u))
    if s + r > p:                      # last copy: duplicate the point pole
        U, P = _insert_open(U, P, p, u, r - 1)
        k = int(np.searchsorted(U, u, side="right")) - 1
        return (np.insert(U, k + 1, u), np.insert(P, k - p, P[k - p], axis=0))
    k = int(np.searchsorted(U, u, side="right")) - 1
    Q = np.empty((P.shape[0] + r, P.shape[1]))
    Q[:k - p + 1] = P[:k - p + 1]
    Q[k - s + r:] = P[k - s:]
    R = P[k - p:k - s + 1].copy()
    for j in range(1, r + 1):
        L = k - p + j
        n = p - j - s + 1
        i = np.arange(n)
        alpha = ((u - U[L + i]) / (U[i + k + 1] - U[L + i]))[:, None]
        R[:n] = alpha * R[1:n + 1] + (1.0 - alpha) * R[:n]
        Q[L] = R[0]
        Q[k + r - j - s] = R[n - 1]
    Q[L + 1:k - s] = R[1:k - s - L]
    return np.concatenate([U[:k + 1], np.full(r, u), U[k + 1:]]), Q


def _group(values, knots, tol):
    """Sorted distinct values (snapped to ``knots``) and their counts."""
    vals = np.sort(np.asarray(values, dtype=float).ravel())
    vals = np.array([_snap(knots, v, tol) for v in vals]) if vals.size else vals
    br, mu = breaks_and_mults(vals, tol)
    return [(_snap(knots, b, tol), int(c)) for b, c in zip(br, mu)]


def _refine_open(U, P, p, values):
    """Insert every value of ``values`` (repeats = multiplicity), open B-spline.

    Repeated insertion A5.1 per distinct value; equivalent to A5.4.
    """
    for u, r in _group(values, U, _tol(U)):
        U, P = _insert_open(U, P, p, u, r)
    return U, P


def _raise_to_p(U, P, p, t):
    """Insert ``t`` up to multiplicity p; returns (U, P, first, last) of its run."""
    t = _snap(U, t, _tol(U))
    U, P = _insert_open(U, P, p, t, max(0, p - int(np.count_nonzero(U == t))))
    run = np.flatnonzero(U == t)
    return U, P, int(run[0]), int(run[-1])


def _left_open(U, P, p, t):
    """The clamped piece of an open B-spline on ``[U[p], t]``."""
    U, P, f, _ = _raise_to_p(U, P, p, t)
    return np.append(U[:f + p], U[f]), P[:f].copy()


def _right_open(U, P, p, t):
    """The clamped piece of an open B-spline on ``[t, U[-p-1]]``."""
    U, P, _, last = _raise_to_p(U, P, p, t)
    return np.concatenate([[U[last]], U[last - p + 1:]]), P[last - p:].copy()


def _clamp_open(U, P, p):
    """Clamped form (end knots of multiplicity p + 1), same curve on the domain."""
    U, P = _right_open(U, P, p, U[p])
    return _left_open(U, P, p, U[-p - 1])


# -- periodic helpers --------------------------------------------------------
def _periodic_knots(one_period, p, period):
    """Stored periodic knots (length m + 2p + 1) from one period ``t_0 .. t_{m-1}``.

    ``t_{i + m} = t_i + period``; the result is ``t_{-p} .. t_{m + p}``.
    """
    m = len(one_period)
    q, r = np.divmod(np.arange(m + 2 * p + 1) - p, m)
    return np.asarray(one_period, dtype=float)[r] + q * period


def _unroll(U, P, p, reps):
    """Open B-spline of a periodic one over ``reps`` extra periods on each side."""
    m = P.shape[0]
    period = U[p + m] - U[p]
    q, r = np.divmod(np.arange(-reps * m, m + 2 * p + reps * m + 1) - p, m)
    Ue = U[p + r] + q * period
    return Ue, P[np.arange(-reps * m, m + p + reps * m) % m]


def _extract_period(Ue, Pe, p, a, period, m):
    """Stored periodic (knots, poles) with ``K[p] = a``, from an unrolled spline.

    The first knot of the run at ``a`` becomes ``K[p]`` (canonical form).
    """
    i = int(np.searchsorted(Ue, a - _tol(Ue), side="left"))
    one = Ue[i:i + m].copy()
    one[np.abs(one - a) <= _tol(Ue)] = a
    return _periodic_knots(one, p, period), Pe[i - p:i - p + m].copy()


def _periodic_insert(U, P, p, items):
    """Insert ``(u, r)`` items into a periodic spline, in every period.

    Parameters
    ----------
    U : ndarray, shape (m + 2p + 1,)
        Stored periodic knots.
    P : ndarray, shape (m, D)
    items : list of (float, int)
        Parameters in ``[U[p], U[p + m])`` and copies; may be empty (the
        result is then the canonical storage of the same curve).

    Returns
    -------
    (ndarray (m' + 2p + 1,), ndarray (m', D)) with ``m' = m + sum(r)``.
    """
    m = P.shape[0]
    a, period = float(U[p]), float(U[p + m] - U[p])
    Ue, Pe = _unroll(U, P, p, 3)
    tol = _tol(Ue)
    for u, r in items:
        for k in range(-2, 3):
            Ue, Pe = _insert_open(Ue, Pe, p, _snap(Ue, u + k * period, tol), r)
    return _extract_period(Ue, Pe, p, a, period, m + sum(r for _, r in items))


def period_multiplicity(curve, t, tol=None):
    """Multiplicity of ``t`` (modulo the period) in a periodic curve's knots."""
    p, m = curve.degree, curve.n_ctrl
    tol = _tol(curve.knots) if tol is None else tol
    d = np.mod(curve.knots[p:p + m] - float(t), curve.period)
    return int(np.count_nonzero(np.minimum(d, curve.period - d) <= tol))


# -- curve operations -------------------------------------------------------
def _make(curve, degree, knots, cpw, periodic):
    from .curve import Curve
    return Curve.from_homogeneous(degree, knots, cpw, curve.rational, periodic)


def _parameter(curve, t, what):
    """``t`` as a float inside the closed domain (snapped), else KernelError."""
    try:
        t = float(t)
    except (TypeError, ValueError):
        raise KernelError(f"{what}: the parameter must be a number, got {t!r}") from None
    a, b = curve.domain
    tol = _tol(curve.knots)
    if not np.isfinite(t) or t < a - tol or t > b + tol:
        raise KernelError(f"{what}: parameter {t!r} is outside the curve's domain"
                          f" [{a}, {b}]; give a parameter inside it")
    return min(max(t, a), b)


def _times(times, what):
    if int(times) != times or times < 0:
        raise KernelError(f"{what}: times must be an integer >= 0, got {times!r}")
    return int(times)


def _items(curve, values, what):
    """Group parameters to insert into ``(u, r)``, checking domain and multiplicity."""
    p, U = curve.degree, curve.knots
    vals = [_parameter(curve, v, what) for v in np.asarray(values, dtype=float).ravel()]
    if curve.periodic:
        a, b = curve.domain
        vals = [a if v >= b - _tol(U) else v for v in vals]
    items = _group(vals, U, _tol(U))
    for u, r in items:
        s = period_multiplicity(curve, u) if curve.periodic else multiplicity(U, u, _tol(U))
        if s + r > p:
            raise KernelError(
                f"{what}: knot {u!r} would get multiplicity {s + r} > degree {p}"
                f" (it has {s}); insert it at most {max(p - s, 0)} more times")
    return items


def refine(curve, new_knots):
    """Curve with the knots ``new_knots`` added (repeats raise multiplicity).

    Repeated knot insertion (NURBS Book A5.1), equivalent to A5.4.  For a
    periodic curve each value is inserted in every period.

    Parameters
    ----------
    curve : Curve
    new_knots : array_like, shape (k,)
        Parameters inside the domain.

    Returns
    -------
    Curve
        Same geometry, ``n_ctrl + k`` poles.
    """
    items = _items(curve, new_knots, "refine")
    p = curve.degree
    if curve.periodic:
        U, P = _periodic_insert(curve.knots, curve.cpw, p, items)
    else:
        U, P = curve.knots, curve.cpw
        for u, r in items:
            U, P = _insert_open(U, P, p, u, r)
    return _make(curve, p, U, P, curve.periodic)


def insert_knot(curve, t, times=1):
    """Curve with the knot ``t`` inserted ``times`` times (NURBS Book A5.1).

    Parameters
    ----------
    curve : Curve
    t : float
        Inside the domain; for a periodic curve ``b`` means ``a``.
    times : int
        The multiplicity may not exceed the degree.

    Returns
    -------
    Curve
        Same geometry, ``n_ctrl + times`` poles.
    """
    t = _parameter(curve, t, "insert_knot")
    return refine(curve, np.full(_times(times, "insert_knot"), t))


def clamp(curve):
    """Open curve with end knots of multiplicity p + 1, same curve on the domain.

    A periodic curve gives its clamped open form (see ``periodic.to_open``).
    """
    p = curve.degree
    U, P = _clamp_open(curve.knots, curve.unwrapped_cpw(), p)
    return _make(curve, p, U, P, False)


def split(curve, t):
    """The two clamped pieces on ``[a, t]`` and ``[t, b]``, parameter kept.

    Knot insertion to multiplicity p (A5.1), then the knots and poles are
    cut at ``t``.  A periodic curve is cut on its domain ``[a, b]``.

    Returns
    -------
    left, right : Curve
    """
    t = _parameter(curve, t, "split")
    a, b = curve.domain
    tol = _tol(curve.knots)
    if t <= a + tol or t >= b - tol:
        raise KernelError(f"split: parameter {t!r} must lie strictly inside the domain"
                          f" ({a}, {b}); a piece would be empty")
    p = curve.degree
    U, P = _clamp_open(curve.knots, curve.unwrapped_cpw(), p)
    left = _make(curve, p, *_left_open(U, P, p, t), False)
    right = _make(curve, p, *_right_open(U, P, p, t), False)
    return left, right


def reverse(curve):
    """The curve traversed backwards: ``R(t) = C(a + b - t)`` on the same domain.

    Knots ``a + b - U[::-1]``, poles reversed (periodic: poles re-indexed so
    that the unwrapped poles are reversed).
    """
    a, b = curve.domain
    p, m = curve.degree, curve.n_ctrl
    U = (a + b) - curve.knots[::-1]
    tol = _tol(U)
    U[np.abs(U - a) <= tol] = a
    U[np.abs(U - b) <= tol] = b
    if curve.periodic:
        P = curve.cpw[(m + p - 1 - np.arange(m)) % m]
    else:
        P = curve.cpw[::-1]
    return _make(curve, p, U, P.copy(), curve.periodic)
