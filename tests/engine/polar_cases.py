"""Analytic test holes for the polar cap tests (jets written in closed form)."""
import numpy as np
from scipy.interpolate import make_interp_spline

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.nurbs.curve import Curve


def interp(f, m=81, k=5):
    """Degree-k interpolating B-spline Curve of f on [0, 1] (error ~ 1e-12 for smooth f)."""
    t = np.linspace(0, 1, m)
    sp = make_interp_spline(t, f(t), k=k)
    return Curve(k, sp.t, sp.c)


def sphere_ngon(n, r=2.0, theta=0.6, phase=0.0):
    """n-gon of great-circle arcs around the north pole of a sphere of radius r.

    Neighbour parameterisation S(t, s) = r (cos s c(t) + sin s g): D = r g, E = -C.
    """
    phi = phase + 2 * np.pi * np.arange(n) / n
    V = np.c_[np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
              np.full(n, np.cos(theta))]
    return sphere_polygon(V, r)


def sphere_polygon(V, r=2.0):
    """Hole bounded by the great-circle arcs between consecutive unit vectors V (n, 3)."""
    n = len(V)
    sides = []
    for k in range(n):
        A, B = V[k], V[(k + 1) % n]
        th = np.arccos(np.clip(A @ B, -1, 1))
        g = np.cross(A, B) / np.linalg.norm(np.cross(A, B))
        c = lambda t, A=A, B=B, th=th: r * (np.sin((1 - t) * th)[:, None] * A
                                            + np.sin(t * th)[:, None] * B) / np.sin(th)
        sides.append(Side(interp(c), interp(lambda t, g=g: np.tile(r * g, (len(t), 1))),
                          interp(lambda t, c=c: -c(t)), name=f"arc{k}"))
    return Hole(sides)


def sphere_short_side(n=5, short=0.01, r=2.0, theta=0.6, phase=0.3):
    """:func:`sphere_ngon` with side 0 split at ``short`` of its length: a side 1 %
    of the others, meeting its neighbour at a straight (G2) corner."""
    phi = phase + 2 * np.pi * np.arange(n) / n
    V = np.c_[np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
              np.full(n, np.cos(theta))]
    A, B = V[0], V[1]
    th = np.arccos(A @ B)
    M = (np.sin((1 - short) * th) * A + np.sin(short * th) * B) / np.sin(th)
    return sphere_polygon(np.insert(V, 1, M, axis=0), r)


def sphere_round(r=2.0, theta=0.7):
    """Round (1-sided) hole: the circle of polar angle theta on a sphere."""
    def c(t):
        p = 2 * np.pi * t
        return r * np.c_[np.sin(theta) * np.cos(p), np.sin(theta) * np.sin(p),
                         np.full(len(t), np.cos(theta))]

    def d(t):
        p = 2 * np.pi * t
        return r * np.c_[-np.cos(theta) * np.cos(p), -np.cos(theta) * np.sin(p),
                         np.full(len(t), np.sin(theta))]
    return Hole([Side(interp(c, 161), interp(d, 161), interp(lambda t: -c(t), 161),
                      name="circle")])


def tube_end(a=1.5, b=1.5, length=2.0, m=161, seam_kink=0.0):
    """Round hole at the end z = length of a tube with elliptic section (radii a, b).

    Neighbour: the extrusion S(t, s) = c(t) + s e_z, so D = e_z (out of the tube,
    into the hole), E = 0, and the neighbour normals C' x D are horizontal: they
    sum to 0 and give no hole normal.  ``seam_kink`` k reparameterizes the loop by
    ``t + k t^2 (1 - t)^2 (t - 1/2)``: C' is still continuous across the seam,
    C'' jumps along the tangent (as a closed edge converted to a clamped curve).
    """
    def c(t):
        p = 2 * np.pi * (t + seam_kink * t * t * (1 - t) ** 2 * (t - 0.5))
        return np.c_[a * np.cos(p), b * np.sin(p), np.full(len(t), length)]
    return Hole([Side(interp(c, m), interp(lambda t: np.tile([0.0, 0.0, 1.0], (len(t), 1)), m),
                      interp(lambda t: np.zeros((len(t), 3)), m), name="rim")])


def edge_metrics(surf, hole, pole, trim=0.01, m=101, sides=None):
    """G0, G1 (deg), G2 (relative) of a cap against the hole's jets (DESIGN.md metrics),
    over all sides or the side indices ``sides``."""
    from freecad_polarfill.methods.polar.join import Boundary, _Jet
    bnd = Boundary(hole, pole)
    size = hole.size()
    g0 = g1 = g2 = 0.0
    for j in range(hole.n):
        if sides is not None and hole.n - 1 - j not in sides:
            continue
        a, b = bnd.breaks[j], bnd.breaks[j + 1]
        u = a + (b - a) * np.linspace(trim, 1 - trim, m)
        k, t = bnd.side_of(u)
        jet = _Jet(hole.sides[k[0]], t, True)
        d = surf.derivatives(u, np.ones_like(u), 2)
        g0 = max(g0, np.linalg.norm(d[:, 0, 0] - jet.C, axis=1).max() / size)
        Su, Sv = d[:, 1, 0], d[:, 0, 1]
        nf = np.cross(Su, Sv)
        nf /= np.linalg.norm(nf, axis=1, keepdims=True)
        g1 = max(g1, np.degrees(np.arccos(np.clip(np.abs((nf * jet.n).sum(1)), 0, 1))).max())
        T = jet.C1 / np.linalg.norm(jet.C1, axis=1, keepdims=True)
        w = np.cross(jet.n, T)
        # fill curvature in direction w: w = x Su + y Sv
        G = np.stack([np.c_[(Su * Su).sum(1), (Su * Sv).sum(1)],
                      np.c_[(Su * Sv).sum(1), (Sv * Sv).sum(1)]], 1)
        rhs = np.c_[(w * Su).sum(1), (w * Sv).sum(1)]
        x, y = np.linalg.solve(G, rhs[..., None])[..., 0].T
        II = (x * x * (d[:, 2, 0] * nf).sum(1) + 2 * x * y * (d[:, 1, 1] * nf).sum(1)
              + y * y * (d[:, 0, 2] * nf).sum(1))
        II *= np.sign((nf * jet.n).sum(1))
        kf = II / ((x[:, None] * Su + y[:, None] * Sv) ** 2).sum(1)
        ml = jet.coeffs(w)
        kn = jet.second(ml) / (jet.bv(ml) ** 2).sum(1)
        g2 = max(g2, (np.abs(kf - kn) / np.maximum(np.abs(kn), 1 / size)).max())
    return g0, g1, g2


def pole_spread(surf, vs=(1e-2, 1e-3, 1e-4), m=64):
    """Relative spread of K and H on rings v around the pole at v = 0."""
    from freecad_polarfill.nurbs.differential import curvatures
    out = []
    u = np.arange(m) / m
    for v in vs:
        K, H = curvatures(surf.derivatives(u, np.full(m, v), 2))
        scale = max(np.abs(H).max(), np.sqrt(np.abs(K).max()), 1e-300)
        out.append(max(np.ptp(K) / scale ** 2, np.ptp(H) / scale))
    return out


def mapped_hole(hole, F, J=None):
    """The hole's jets under the map F (points (k, 3) -> (k, 3)) with Jacobian J (k, 3, 3).

    The neighbour S(t, s) becomes F(S): C -> F(C), D -> J(C) D; E -> J(C) E
    (exact for a linear F; for a non-linear F, E misses the second-order term
    and only C and D are meaningful).
    """
    def side(s):
        def fc(t):
            return F(s.C(t))

        def fd(t, X):
            x = s.C(t)
            return np.einsum("kij,kj->ki", J(x), X(t)) if J is not None else X(t)
        return Side(interp(fc), interp(lambda t: fd(t, s.D)), interp(lambda t: fd(t, s.E)),
                    name=s.name)
    return Hole([side(s) for s in hole.sides])


def ellipsoid_ngon(n, axes=(3.0, 2.0, 1.5), r=2.0, theta=0.6, phase=0.0):
    """:func:`sphere_ngon` under the linear map diag(axes) / r: a hole in the ellipsoid
    ``sum (x_i / axes_i)^2 = 1`` around its vertex (0, 0, axes[2])."""
    S = np.diag(np.asarray(axes, float) / r)
    return mapped_hole(sphere_ngon(n, r, theta, phase), lambda x: x @ S.T,
                       lambda x: np.broadcast_to(S, (len(x), 3, 3)))
