"""Making curves compatible: one degree and one knot vector for all.

NURBS Book §10.3: raise every curve to the highest degree (A5.9), then
refine each with the knots it lacks (A5.1/A5.4) so that every break has the
largest multiplicity any curve has there.  Knots of different curves within
``KNOT_TOL`` (relative to the domain) of each other are first snapped onto
one value, so knots that differ only by round-off merge.  Open curves are clamped first;
periodic curves are merged over one period and stored canonically.
"""
import numpy as np

from ..errors import KernelError
from .knots import _tol, clamp, refine
from .periodic import canonical
from .tolerances import KNOT_TOL


def _check(curves):
    from .curve import Curve
    curves = list(curves)
    if not curves:
        raise KernelError("make_compatible: give at least one curve")
    for i, c in enumerate(curves):
        if not isinstance(c, Curve):
            raise KernelError(f"make_compatible: item {i} is a {type(c).__name__},"
                              " not a Curve")
    if len({c.periodic for c in curves}) > 1:
        raise KernelError("make_compatible: the curves are partly periodic, partly"
                          " open; convert them with periodic.to_open or to_periodic")
    a0, b0 = curves[0].domain
    tol = _tol(np.array([a0, b0]))
    for i, c in enumerate(curves):
        a, b = c.domain
        if abs(a - a0) > tol or abs(b - b0) > tol:
            raise KernelError(f"make_compatible: curve {i} has domain [{a}, {b}], curve 0"
                              f" has [{a0}, {b0}]; reparameterize them onto one domain")
    return curves


def _one_period(c):
    """Knot values of one period ``[a, b)`` of a periodic curve."""
    return c.knots[c.degree:c.degree + c.n_ctrl]


def _representatives(values, a, b, tol):
    """One value per cluster of knots: a new cluster starts more than ``tol`` after
    the first value of the current one (anchored, so a cluster never spreads wider
    than ``tol``); clusters at the domain ends are represented by ``a`` and ``b``."""
    reps = []
    for v in np.sort(values):
        if not reps or v - reps[-1] > tol:
            reps.append(float(v))
    reps = np.array(reps)
    reps[np.abs(reps - a) <= tol] = a
    reps[np.abs(reps - b) <= tol] = b
    return reps


def _snapped(c, reps, period, tol):
    """Curve ``c`` with every knot within ``tol`` of a representative moved onto it.

    Knots of different curves that differ only by round-off (Möbius maps,
    splits, fitted jets) then compare equal; moving a knot by ``tol`` changes
    the curve by the same order.  For a periodic curve the representatives
    are repeated one period either side (its knots are stored unwrapped).
    """
    cand = np.concatenate([reps - period, reps, reps + period]) if period else reps
    k = c.knots.copy()
    j = np.abs(k[:, None] - cand[None, :]).argmin(axis=1)
    near = np.abs(k - cand[j]) <= tol
    k[near] = cand[j[near]]
    if np.array_equal(k, c.knots):
        return c
    return type(c).from_homogeneous(c.degree, k, c.cpw, c.rational, c.periodic)


def _merged(knot_sets):
    """Breaks and the largest multiplicity of each over several (snapped) knot sets."""
    breaks = np.unique(np.concatenate(knot_sets))
    mult = np.zeros(breaks.size, dtype=int)
    for k in knot_sets:
        mult = np.maximum(mult, np.bincount(np.searchsorted(breaks, k),
                                            minlength=breaks.size))
    return breaks, mult


def _missing(knots, breaks, mult):
    """Knots to add so that ``knots`` has multiplicity ``mult`` at ``breaks``."""
    have = np.bincount(np.searchsorted(breaks, knots), minlength=breaks.size)
    return np.repeat(breaks, mult - have)


def make_compatible(curves):
    """Curves with one degree and one knot vector, geometry unchanged.

    Parameters
    ----------
    curves : sequence of Curve
        All open or all periodic, on one domain (any dimensions, rational or not).

    Returns
    -------
    list of Curve
        Same degree, identical ``knots`` arrays; rational curves stay rational.
    """
    curves = _check(curves)
    deg = max(c.degree for c in curves)
    curves = [c.elevate_degree(deg - c.degree) for c in curves]
    periodic = curves[0].periodic
    curves = [canonical(c) if periodic else clamp(c) for c in curves]
    a, b = curves[0].domain
    tol = KNOT_TOL * max(1.0, abs(a), abs(b), b - a)
    sets = [_one_period(c) if periodic else c.knots for c in curves]
    reps = _representatives(np.concatenate(sets), a, b, tol)
    curves = [_snapped(c, reps, (b - a) if periodic else 0.0, tol) for c in curves]
    sets = [_one_period(c) if periodic else c.knots for c in curves]
    breaks, mult = _merged(sets)
    out = [refine(c, _missing(s, breaks, mult)) for c, s in zip(curves, sets)]
    ref = out[0].knots
    for c in out[1:]:
        if c.knots.shape != ref.shape or np.max(np.abs(c.knots - ref)) > tol:
            raise KernelError("make_compatible: knot vectors did not merge; this is a"
                              " kernel bug, please report the curves")
    return [c.with_cpw(c.cpw) if c is out[0] else
            type(c).from_homogeneous(deg, ref.copy(), c.cpw, c.rational, periodic)
            for c in out]
