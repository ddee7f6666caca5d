"""Making curves compatible: one degree and one knot vector for all.

NURBS Book §10.3: raise every curve to the highest degree (A5.9), then
refine each with the knots it lacks (A5.1/A5.4) so that every break has the
largest multiplicity any curve has there.  Open curves are clamped first;
periodic curves are merged over one period and stored canonically.
"""
import numpy as np

from ..errors import KernelError
from .knots import _tol, breaks_and_mults, clamp, refine
from .periodic import canonical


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


def _merged(knot_sets, tol):
    """Breaks and the largest multiplicity of each over several knot sets."""
    allk = np.sort(np.concatenate(knot_sets))
    breaks, _ = breaks_and_mults(allk, tol)
    mult = np.zeros(breaks.size, dtype=int)
    for k in knot_sets:
        idx = np.abs(k[:, None] - breaks[None, :]).argmin(axis=1)
        mult = np.maximum(mult, np.bincount(idx, minlength=breaks.size))
    return breaks, mult


def _missing(knots, breaks, mult):
    """Knots to add so that ``knots`` has multiplicity ``mult`` at ``breaks``."""
    idx = np.abs(knots[:, None] - breaks[None, :]).argmin(axis=1)
    have = np.bincount(idx, minlength=breaks.size)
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
    sets = [_one_period(c) if periodic else c.knots for c in curves]
    tol = _tol(np.concatenate(sets))
    breaks, mult = _merged(sets, tol)
    out = [refine(c, _missing(s, breaks, mult)) for c, s in zip(curves, sets)]
    ref = out[0].knots
    for c in out[1:]:
        if c.knots.shape != ref.shape or np.max(np.abs(c.knots - ref)) > tol:
            raise KernelError("make_compatible: knot vectors did not merge; this is a"
                              " kernel bug, please report the curves")
    return [c.with_cpw(c.cpw) if c is out[0] else
            type(c).from_homogeneous(deg, ref.copy(), c.cpw, c.rational, periodic)
            for c in out]
