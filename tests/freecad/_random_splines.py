"""Seeded random OCC B-splines for the conversion and accuracy tests."""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import numpy as np  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402


def random_knots(rng, degree, periodic, n_distinct=None):
    """OCC knots and multiplicities: non-uniform, repeated, first knot != 0.

    Returns
    -------
    knots : list of float, shape (K + 1,)
    mults : list of int, shape (K + 1,)
    """
    p = degree
    k = int(rng.integers(3, 7)) if n_distinct is None else n_distinct
    if not periodic and rng.uniform() < 0.2:     # unclamped: simple knots, 2p + 2 or more
        k = 2 * p + 2 + int(rng.integers(0, 3))
        start = float(rng.uniform(-3.0, 3.0))
        knots = start + np.cumsum(np.concatenate([[0.0], rng.uniform(0.2, 1.5, k - 1)]))
        return knots.tolist(), [1] * k
    start = float(rng.uniform(-3.0, 3.0))
    knots = start + np.cumsum(np.concatenate([[0.0], rng.uniform(0.2, 1.5, k - 1)]))
    mults = rng.integers(1, p + 1, k)            # interior: 1 .. p
    if periodic:
        mults[-1] = mults[0]
    else:
        mults[0] = mults[-1] = p + 1             # clamped
    n = int(mults.sum() - (mults[-1] if periodic else p + 1))
    while n < p + 1:                              # enough poles for the degree
        i = int(rng.integers(1, k - 1)) if k > 2 else 0
        if mults[i] < p:
            mults[i] += 1
        else:
            knots = np.append(knots, knots[-1] + 0.7)
            mults = np.append(mults, mults[-1])
            mults[-2] = 1
            k += 1
        n = int(mults.sum() - (mults[-1] if periodic else p + 1))
    return knots.tolist(), [int(m) for m in mults]


def n_poles(mults, degree, periodic):
    return int(sum(mults) - (mults[-1] if periodic else degree + 1))


def random_curve(rng, degree, periodic, rational):
    """A random ``Part.BSplineCurve`` of the given kind."""
    knots, mults = random_knots(rng, degree, periodic)
    n = n_poles(mults, degree, periodic)
    poles = rng.normal(size=(n, 3)) * 10.0
    weights = rng.uniform(0.3, 3.0, n).tolist() if rational else None
    bc = Part.BSplineCurve()
    bc.buildFromPolesMultsKnots([FreeCAD.Vector(*p) for p in poles.tolist()], mults, knots,
                                periodic, degree, weights)
    return bc


def random_surface(rng, pu, pv, periodic_u, periodic_v, rational):
    """A random ``Part.BSplineSurface`` of the given kind."""
    ku, mu = random_knots(rng, pu, periodic_u, n_distinct=int(rng.integers(3, 5)))
    kv, mv = random_knots(rng, pv, periodic_v, n_distinct=int(rng.integers(3, 5)))
    nu, nv = n_poles(mu, pu, periodic_u), n_poles(mv, pv, periodic_v)
    poles = rng.normal(size=(nu, nv, 3)) * 10.0
    weights = rng.uniform(0.3, 3.0, (nu, nv)).tolist() if rational else None
    bs = Part.BSplineSurface()
    bs.buildFromPolesMultsKnots([[FreeCAD.Vector(*p) for p in row] for row in poles.tolist()],
                                mu, mv, ku, kv, periodic_u, periodic_v, pu, pv, weights)
    return bs


def sample_params(rng, first, last, knots, count):
    """Random parameters in ``[first, last]``, the ends and the knots inside.

    Returns
    -------
    ndarray, shape (count + 2 + k,)
    """
    knots = np.asarray(knots, dtype=float)
    inner = knots[(knots > first) & (knots < last)]
    return np.concatenate([rng.uniform(first, last, count), [first, last], inner])


def continuity_order(knots, mults, degree, t, first, last, periodic):
    """Highest derivative order continuous at each parameter, shape (m,).

    Inside spans: any order (99).  At an interior knot of multiplicity m:
    ``degree - m``.  At the ends of an open curve derivatives are one-sided
    and unambiguous (99); at the seam of a periodic curve ``degree - m_0``.
    """
    t = np.asarray(t)
    out = np.full(t.shape, 99)
    for k, m in zip(knots, mults):
        out[t == k] = degree - m
    if not periodic:
        out[(t == first) | (t == last)] = 99
    else:
        out[(t == first) | (t == last)] = degree - mults[0]
    return out
