"""Pole of a polar surface: finding it, and the curvature spread on rings around it.

On rings at relative parameter distance ``r`` (1e-2, 1e-3, 1e-4) from a pole,
the spread (max - min) of the Gaussian curvature K and mean curvature H over
the ring, relative to the curvature scale ``s = max(max |k_i| on the ring,
1/size)``: ``ptp(K) / s**2`` and ``ptp(H) / s``.  G2 at the pole (Shi 2013,
Condition 2) means both go to 0 with ``r``.  Rounding floor: K and H divide by
``det I ~ r^2``, so even an exact sphere shows spreads of order ``eps / r^2``
(about 1e-8 at r = 1e-4).  No FreeCAD here.

Evaluators.  The figure (:func:`pole_spread`, :func:`rings_around`; the
report's ``pole_spread_rel``) evaluates the stored poles in double precision
with the kernel (NURBS Book A3.6/A4.4) after moving them rigidly into the
pole's frame (:func:`_framed`: normal coordinates in twice double precision).
In model axes (the surface only translated to the pole: ``rings_around(...,
model=True)`` keeps it as ``model_spread_rel``; OCC's evaluation, what a user
sees, does no better) the
rounding ``eps |S_v|`` of the tangential coordinates leaks into the normal
one, pole by pole, and the u-derivatives amplify it by the squared
u-frequency: setback vertex at 1e-4 / 1e-5, 1.8e-7 / 1.5e-6 in model axes,
6.8e-8 / 1.9e-9 in the frame.  :func:`_exact_ring_spread` evaluates the same
poles in exact rational arithmetic (``fractions.Fraction``: A2.3 basis, A4.4
quotient rule, K and H from the unnormalised normal; private until
``analysis`` re-exports it, ~1 s a ring, for tests): on the benchmark caps the
frame figure agrees with it to 2 digits on rings 1e-2 .. 1e-5 (checked with
mpmath at 60 digits as well), so the figure is the stored surface's.
"""
from fractions import Fraction

import numpy as np

from .analysis_geometry import curvatures, net_points, net_size
from .errors import PolarFillError
from .nurbs.tolerances import POINT_TOL

#: Rings (relative parameter distance from the pole) of the pole spread.
POLE_RINGS = (1e-2, 1e-3, 1e-4)
SIDES = ("u0", "u1", "v0", "v1")


def check_side(side):
    """Raise PolarFillError unless ``side`` is one of :data:`SIDES`."""
    if side not in SIDES:
        raise PolarFillError(f"side={side!r} is not a side; use one of {', '.join(SIDES)}")


def side_row(points, side):
    """The control-net row (n, d) of ``points`` (nu, nv, d) on a side."""
    return {"u0": points[0], "u1": points[-1], "v0": points[:, 0], "v1": points[:, -1]}[side]


def translated(surface, offset):
    """The surface moved by ``offset`` (d,): homogeneous poles ``(w x + w o, w)``, exact.

    Evaluating near a pole on the surface moved so that the pole is the
    origin avoids the cancellation ``sum N''_i P ~ 0`` of large coincident
    poles (the basis derivatives are large), so curvatures there keep digits.
    """
    cpw = np.array(surface.cpw, float)
    cpw[..., :-1] += cpw[..., -1:] * np.asarray(offset, float)
    return surface.with_cpw(cpw)


def pole_side(points):
    """Side ("u0", "u1", "v0", "v1") of a control net (nu, nv, d) whose row is one point, or None.

    Rows count as one point when they coincide within ``POINT_TOL`` times the
    net's bounding-box diagonal.
    """
    pts = np.asarray(points, float)
    flat = pts.reshape(-1, pts.shape[-1])
    tol = POINT_TOL * max(float(np.linalg.norm(flat.max(axis=0) - flat.min(axis=0))), 1e-300)
    for side in SIDES:
        if np.max(np.ptp(side_row(pts, side), axis=0)) <= tol:
            return side
    return None


def find_pole(surface):
    """Pole side of a kernel Surface (:func:`pole_side` of its control net), or None."""
    return pole_side(net_points(surface))


def ring_parameters(side, r, domain_u, domain_v, directions, periodic):
    """Parameters (directions, 2) of the ring at relative distance ``r`` from a pole side."""
    check_side(side)
    across, along = (domain_u, domain_v) if side[0] == "u" else (domain_v, domain_u)
    a, b = across
    x = a + r * (b - a) if side[1] == "0" else b - r * (b - a)
    y = np.linspace(along[0], along[1], directions, endpoint=not periodic)
    xs = np.full(directions, x)
    return np.column_stack([xs, y] if side[0] == "u" else [y, xs])


def ring_spread(ders, size):
    """Spread of K and H over one ring, relative to the curvature scale.

    Parameters
    ----------
    ders : ndarray, shape (m, 3, 3, 3)
        Partials at the ring's points.
    size : float
        Length scale; the curvature scale is at least ``1/size``.

    Returns
    -------
    dict
        ``K_spread_rel`` = ptp(K) / s^2, ``H_spread_rel`` = ptp(H) / s (H signed
        by the normal ``S_u x S_v``, consistent around a ring), ``scale`` s,
        ``K_mean``, ``H_mean``.
    """
    k, h = curvatures(ders)
    kmax = np.abs(h) + np.sqrt(np.maximum(h * h - k, 0.0))
    scale = max(float(np.nanmax(kmax)) if np.isfinite(kmax).any() else 0.0, 1.0 / size)
    return dict(K_spread_rel=float(np.ptp(k)) / scale ** 2, H_spread_rel=float(np.ptp(h)) / scale,
                scale=scale, K_mean=float(np.mean(k)), H_mean=float(np.mean(h)))


def _first_ring(points, side):
    """The control-net row (n, d) next to a pole side (the first ring of poles)."""
    return {"u0": points[1], "u1": points[-2], "v0": points[:, 1], "v1": points[:, -2]}[side]


def _pole_frame(surface, side, pole):
    """Orthonormal frame at a pole, rows X, Y, N (3, 3).

    N is the unit normal of the least-squares plane through the pole and the
    first ring of poles (Shi 2013 Condition 1: the tangent plane at the pole),
    X the direction of the farthest first-ring pole in that plane.
    """
    d = _first_ring(net_points(surface), side) - np.asarray(pole, float)
    N = np.linalg.svd(d, full_matrices=False)[2][-1]
    X = d[np.argmax(np.linalg.norm(d, axis=1))]
    X = X - (X @ N) * N
    X /= np.linalg.norm(X)
    return np.array([X, np.cross(N, X), N])


def _framed(surface, pole, frame):
    """The surface moved rigidly into a pole's frame: pole at the origin, normal along z.

    Cartesian poles ``P -> ((P - O) . X, (P - O) . Y, (P - O) . N)``, the
    normal coordinate by :func:`pole_ring.exact_heights` (twice double
    precision, so a first ring on the tangent plane has height 0, not
    ``eps |O|``), homogeneous ``(w p', w)``.  The same surface to rounding of
    the tangential coordinates (``eps |P - O|``, along the plane).
    """
    from .methods.polar.pole_ring import exact_heights
    cpw = np.asarray(surface.cpw, float)
    P = (cpw[..., :-1] / cpw[..., -1:]).reshape(-1, 3)
    O = np.asarray(pole, float)
    local = np.column_stack([(P - O) @ frame[0], (P - O) @ frame[1],
                             exact_heights(P, O, frame[2])]).reshape(cpw.shape[:-1] + (3,))
    return surface.with_cpw(np.concatenate([local * cpw[..., -1:], cpw[..., -1:]], axis=-1))


def rings_around(surface, side, pole, size, rings=POLE_RINGS, directions=64, model=False):
    """:func:`ring_spread` on each ring around the pole ``pole`` (d,) on ``side``.

    Evaluated in double precision on the surface moved into the pole's frame
    (:func:`_framed`, :func:`_pole_frame`): no cancellation of large coincident
    poles, and the normal coordinates of the poles near the pole exact, so
    the rounding left is ``eps`` relative to the (small) normal offsets rather
    than ``eps |S_v|``, which the u-derivatives would amplify by the squared
    u-frequency of the poles (setback vertex at 1e-4: 1.8e-7 in model axes,
    6.8e-8 in the frame, 6.8e-8 exact).

    Parameters
    ----------
    model : bool
        Also the figure of the surface only translated to the pole, in model
        axes (what an evaluation of the stored poles in the model's
        coordinates, OCC's included, shows at best): ``model_spread_rel`` in
        each ring's dict (one more evaluation per ring).

    Returns
    -------
    rings : dict
        {r: :func:`ring_spread` dict (plus ``model_spread_rel`` with ``model``)}.
    spread_rel : dict
        {r: max(K_spread_rel, H_spread_rel)}.
    """
    per = getattr(surface, "periodic_v" if side[0] == "u" else "periodic_u", False)
    local = _framed(surface, pole, _pole_frame(surface, side, pole))
    axes = translated(surface, -np.asarray(pole, float)) if model else None
    out = {}
    for r in rings:
        uv = ring_parameters(side, r, surface.domain_u, surface.domain_v, directions, per)
        out[r] = ring_spread(local.derivatives(uv[:, 0], uv[:, 1], 2), size)
        if model:
            m = ring_spread(axes.derivatives(uv[:, 0], uv[:, 1], 2), size)
            out[r]["model_spread_rel"] = max(m["K_spread_rel"], m["H_spread_rel"])
    return out, {r: max(d["K_spread_rel"], d["H_spread_rel"]) for r, d in out.items()}


def _exact_basis(knots, p, span, t, n):
    """Non-zero basis functions and derivatives 0..n at t, exact (NURBS Book A2.3), (n+1) x (p+1).

    ``knots`` and ``t`` are Fractions; ``n <= p``.
    """
    left, right = [0] * (p + 1), [0] * (p + 1)
    ndu = [[Fraction(0)] * (p + 1) for _ in range(p + 1)]
    ndu[0][0] = Fraction(1)
    for j in range(1, p + 1):
        left[j], right[j] = t - knots[span + 1 - j], knots[span + j] - t
        saved = Fraction(0)
        for r in range(j):
            ndu[j][r] = right[r + 1] + left[j - r]
            tmp = ndu[r][j - 1] / ndu[j][r]
            ndu[r][j] = saved + right[r + 1] * tmp
            saved = left[j - r] * tmp
        ndu[j][j] = saved
    ders = [[ndu[j][p] for j in range(p + 1)]] + [[Fraction(0)] * (p + 1) for _ in range(n)]
    for r in range(p + 1):
        a, s1, s2 = [[Fraction(1)] + [Fraction(0)] * p, [Fraction(0)] * (p + 1)], 0, 1
        for k in range(1, n + 1):
            d, rk, pk = Fraction(0), r - k, p - k
            if r >= k:
                a[s2][0] = a[s1][0] / ndu[pk + 1][rk]
                d = a[s2][0] * ndu[rk][pk]
            for j in range(1 if rk >= -1 else -rk, (k - 1 if r - 1 <= pk else p - r) + 1):
                a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j]
                d += a[s2][j] * ndu[rk + j][pk]
            if r <= pk:
                a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r]
                d += a[s2][k] * ndu[r][pk]
            ders[k][r] = d
            s1, s2 = s2, s1
    fac = p
    for k in range(1, n + 1):
        ders[k] = [x * fac for x in ders[k]]
        fac *= p - k
    return ders


def _exact_partials(net, basis_u, basis_v):
    """S and its partials up to order 2, exact: {(k, l): [x, y, z]} (NURBS Book A4.4 quotient rule).

    ``net`` (p+1) x (q+1) homogeneous Fraction poles of the point's spans,
    ``basis_u``, ``basis_v`` from :func:`_exact_basis`.
    """
    d, nu, nv = len(net[0][0]), len(net), len(net[0])
    T = [[[sum(basis_v[l][j] * net[i][j][c] for j in range(nv)) for c in range(d)]
          for i in range(nu)] for l in range(3)]                 # v contracted first
    A = {(k, l): [sum(basis_u[k][i] * T[l][i][c] for i in range(nu)) for c in range(d)]
         for k in range(3) for l in range(3 - k)}
    w = {kl: v[-1] for kl, v in A.items()}
    S = {}
    for k, l in sorted(A, key=sum):                       # lower orders first
        acc = A[k, l][:-1]
        for (i, j), Sij in S.items():
            if i <= k and j <= l:
                c = Fraction(_binom(k, i) * _binom(l, j)) * w[k - i, l - j]
                acc = [x - c * y for x, y in zip(acc, Sij)]
        S[k, l] = [x / w[0, 0] for x in acc]
    return S


def _binom(n, k):
    return 1 if k in (0, n) else n       # n <= 2


def _exact_kh(S):
    """Gaussian and mean curvature (floats) from exact partials ``S`` of :func:`_exact_partials`.

    With the unnormalised normal ``n = S_u x S_v`` (``|n|^2 = EG - F^2``):
    ``K = (l n - m^2) / det^2`` exactly, ``H = (E n - 2 F m + G l) / (2 det^1.5)``
    (the numerator exact, the root in double: relative error a few eps).
    """
    dot = lambda a, b: sum(x * y for x, y in zip(a, b))  # noqa: E731
    su, sv = S[1, 0], S[0, 1]
    nrm = [su[1] * sv[2] - su[2] * sv[1], su[2] * sv[0] - su[0] * sv[2],
           su[0] * sv[1] - su[1] * sv[0]]
    E, F, G = dot(su, su), dot(su, sv), dot(sv, sv)
    ll, mm, nn = dot(S[2, 0], nrm), dot(S[1, 1], nrm), dot(S[0, 2], nrm)
    det = E * G - F * F
    return float((ll * nn - mm * mm) / (det * det)), float(E * nn - 2 * F * mm + G * ll) / (
        2.0 * float(det) ** 1.5)


def _exact_ring_spread(surface, side, r, size, directions=64):
    """:func:`ring_spread` of the ring at ``r`` with the partials evaluated exactly.

    Every stored pole, knot and parameter is a double, so a Fraction holds it
    exactly; the basis functions (A2.3), the partials (A3.6 sums, A4.4
    quotient rule) and K, H (:func:`_exact_kh`) follow in exact rational
    arithmetic: the spread of the stored surface itself, free of the
    evaluation's rounding (~1 s per ring of 64 points, for tests and checks,
    not the report).

    Parameters
    ----------
    surface : nurbs.Surface
    side : {"u0", "u1", "v0", "v1"}
    r : float
        Relative parameter distance of the ring from the pole side.
    size : float
        Length scale (the curvature scale is at least ``1/size``).

    Returns
    -------
    dict
        As :func:`ring_spread` (``K_spread_rel``, ``H_spread_rel``, ``scale``, ...).
    """
    from .nurbs import basis
    per = getattr(surface, "periodic_v" if side[0] == "u" else "periodic_u", False)
    uv = ring_parameters(side, r, surface.domain_u, surface.domain_v, directions, per)
    q = surface.unwrapped_cpw()
    (pu, ku), (pv, kv) = [surface._params(a)[:2] for a in (0, 1)]
    su = basis.find_span(ku, pu, uv[:, 0], q.shape[0])          # ring parameters lie in the domain
    sv = basis.find_span(kv, pv, uv[:, 1], q.shape[1])
    fk = [[Fraction(float(x)) for x in k] for k in (ku, kv)]
    kh = []
    for (u, v), i, j in zip(uv, su, sv):
        net = [[[Fraction(float(x)) for x in q[a, b]] for b in range(j - pv, j + 1)]
               for a in range(i - pu, i + 1)]
        S = _exact_partials(net, _exact_basis(fk[0], pu, int(i), Fraction(float(u)), 2),
                            _exact_basis(fk[1], pv, int(j), Fraction(float(v)), 2))
        kh.append(_exact_kh(S))
    k, h = np.array(kh).T
    kmax = np.abs(h) + np.sqrt(np.maximum(h * h - k, 0.0))
    scale = max(float(np.max(kmax)), 1.0 / size)
    return dict(K_spread_rel=float(np.ptp(k)) / scale ** 2, H_spread_rel=float(np.ptp(h)) / scale,
                scale=scale, K_mean=float(np.mean(k)), H_mean=float(np.mean(h)))


def pole_spread(surface, side="v0", rings=POLE_RINGS, directions=64):
    """Spread of Gaussian and mean curvature on rings around a pole of a kernel Surface.

    Parameters
    ----------
    surface : nurbs.Surface
    side : {"u0", "u1", "v0", "v1"} or None
        Side collapsed to the pole; None detects it (:func:`find_pole`).
    rings : sequence of float
        Relative parameter distances from the pole side.
    directions : int
        Points per ring (uniform in the other parameter).

    Returns
    -------
    dict
        ``side``, ``pole`` (3,), ``rings`` {r: :func:`ring_spread` dict},
        ``spread_rel`` {r: max(K_spread_rel, H_spread_rel)}.
    """
    found = find_pole(surface)
    if side is not None:
        check_side(side)
    side = found if side is None else side
    if side is None:
        raise PolarFillError(f"the surface has no pole (no side whose control points coincide);"
                             f" side={side!r}: pass a polar surface or its pole side")
    row = side_row(net_points(surface), side)
    size = net_size(surface)
    if np.max(np.ptp(row, axis=0)) > POINT_TOL * size:
        hint = f"use side={found!r}" if found else "pass a polar surface"
        raise PolarFillError(f"side {side} of the surface is not a pole (its control points "
                             f"differ by {np.max(np.ptp(row, axis=0)):.3g}); {hint}")
    out = {"side": side, "pole": row[0].copy()}
    out["rings"], out["spread_rel"] = rings_around(surface, side, row[0], size, rings, directions)
    return out


def min_weight(surfaces):
    """Smallest weight over kernel surfaces (or curves): min of ``cpw[..., -1]``."""
    if hasattr(surfaces, "cpw"):
        surfaces = [surfaces]
    ws = [float(np.min(np.asarray(s.cpw)[..., -1])) for s in surfaces]
    if not ws:
        raise PolarFillError("min_weight() got no surfaces")
    return min(ws)
