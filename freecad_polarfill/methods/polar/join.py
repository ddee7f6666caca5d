"""Boundary jets of a hole -> periodic boundary data B_o, B_v, B_vv (SYSP11, DESIGN.md).

The cap ``S(u, v)`` has its boundary at v = 1.  u runs around the loop in
the *reverse* direction of the sides (so that ``S_u x S_v`` points along the
neighbours' normals); side ``k`` occupies ``[u_j, u_{j+1}]`` with
``j = n - 1 - k`` and side parameter ``t = 1 - h(s)``, ``h`` the quintic
smoothstep ``10 s^3 - 15 s^4 + 6 s^5`` (DESIGN.md "Corners of a polar cap":
every side function composed with h has zero first and second u-derivatives
at the corners, so values that agree there join C2).  A 1-sided hole uses
``t = 1 - u``.

Along a side (neighbour normal n, jets C, D, E, t-derivatives '):

* ``B_v = -mu D + lambda C'`` (in the tangent plane, transversal, mu > 0):
  the projection of ``C - O`` into the tangent plane, with the coefficients
  (mu, lambda) corrected linearly in t so that both ends hit the corner vector;
* ``B_vv = II(B_v, B_v) n`` with
  ``II(B_v, B_v) = mu^2 E.n - 2 mu lambda D'.n + lambda^2 C''.n``
  (G2 condition of DESIGN.md; tangential part chosen 0).

At a corner the common ``B_v`` points out of the hole in the direction inside
the corner's angle where the two neighbours' normal curvatures agree best;
what remains (normal mismatch, curvature mismatch) is blended over a stretch
``blend`` of each side with a C2 bump and reported.
"""
import numpy as np

from ...errors import FillError


def smoothstep(s, n=0):
    """Quintic smoothstep h(s) and its first two derivatives, shape (n + 1, k)."""
    s = np.clip(s, 0.0, 1.0)
    h = [s ** 3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2,
         60 * s * (1 - s) * (1 - 2 * s)]
    return np.array(h[:n + 1])


def arc_scale(g, n):
    """Projection of chords g into the planes of normals n, scaled to arc length.

    ``P_n(g) * 2 psi / sin(2 psi)``, psi the chord's angle to the plane: for a
    circular arc tangent to the plane the length of the projected chord
    becomes the arc's length, so the radial speed is about uniform.
    Shapes (k, 3).
    """
    gn = np.sum(g * n, axis=1, keepdims=True)
    gp = g - gn * n
    psi = np.arctan2(np.abs(gn), np.linalg.norm(gp, axis=1, keepdims=True))
    return gp * np.where(psi > 1e-8, 2 * psi / np.sin(2 * np.maximum(psi, 1e-8)), 1.0)


def _unit(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


class _Jet:
    """Jets of one side at parameters t (vectorised)."""

    def __init__(self, side, t, need_e):
        c = side.C.evaluate(t, 2)
        d = side.D.evaluate(t, 1)
        self.C, self.C1, self.C2 = c[:, 0], c[:, 1], c[:, 2]
        self.D, self.D1 = d[:, 0], d[:, 1]
        self.n = _unit(np.cross(self.C1, self.D))
        if side.E is None:
            if need_e:
                raise FillError(f"side {side.name!r} has no second derivative E; G2 needs"
                                " it: give continuity=1 or extract the jets with E")
            self.E = np.zeros_like(self.D)
        else:
            self.E = side.E(t)

    def coeffs(self, vec):
        """(mu, lambda) with P_n(vec) = -mu D + lambda C', shape (k, 2)."""
        vp = vec - np.sum(vec * self.n, axis=1, keepdims=True) * self.n
        a, b = -self.D, self.C1
        g = np.stack([np.stack([np.sum(a * a, 1), np.sum(a * b, 1)], -1),
                      np.stack([np.sum(a * b, 1), np.sum(b * b, 1)], -1)], -2)
        r = np.stack([np.sum(vp * a, 1), np.sum(vp * b, 1)], -1)
        return np.linalg.solve(g, r[..., None])[..., 0]

    def second(self, ml):
        """II(B_v, B_v) for B_v = -mu D + lambda C', shape (k,)."""
        mu, lam = ml[:, 0], ml[:, 1]
        en = np.sum(self.E * self.n, 1)
        dn = np.sum(self.D1 * self.n, 1)
        cn = np.sum(self.C2 * self.n, 1)
        return mu * mu * en - 2 * mu * lam * dn + lam * lam * cn

    def bv(self, ml):
        return -ml[:, :1] * self.D + ml[:, 1:] * self.C1


class Boundary:
    """Joined periodic boundary data of a hole around a pole O.

    Parameters
    ----------
    hole : Hole
    O : ndarray (3,)
        Pole (the free B_v is the projection of C - O).
    continuity : int, 1 or 2
    blend : float
        Fraction of each side, at each end, over which corner mismatches are
        blended (G2 is kept exactly on the rest).
    """

    def __init__(self, hole, O, continuity=2, blend=0.1):
        self.hole, self.O, self.blend = hole, np.asarray(O, float), blend
        self.need_e = continuity >= 2
        n = hole.n
        length = np.array([np.linalg.norm(np.diff(s.C(np.linspace(0, 1, 33)), axis=0),
                                          axis=1).sum() for s in hole.sides])
        self.breaks = np.r_[0.0, np.cumsum(length[::-1]) / length.sum()]
        self.size = hole.size()
        self.ends = [dict() for _ in range(n)]
        self.corners = [] if n == 1 else [self._corner(k) for k in range(n)]

    # -- corners ---------------------------------------------------------------
    def _corner(self, k):
        """Corner between side k-1 (end) and side k (start); fills self.ends."""
        sides, size = self.hole.sides, self.size
        a = _Jet(sides[k - 1], np.array([1.0]), self.need_e)
        b = _Jet(sides[k], np.array([0.0]), self.need_e)
        nc = _unit(a.n[0] + b.n[0])
        t1, t2 = _unit(a.C1[0]), _unit(b.C1[0])
        bis = -np.cross(nc, t1 + t2)
        if np.linalg.norm(bis) < 1e-6:
            bis = t1 - t2
        bis = _unit(bis - (bis @ nc) * nc)
        e2 = np.cross(nc, bis)
        th = np.radians(np.linspace(-85, 85, 341))
        w = np.cos(th)[:, None] * bis + np.sin(th)[:, None] * e2
        out_a, out_b = -np.cross(a.n[0], t1), -np.cross(b.n[0], t2)
        ok = (w @ out_a > 0.05) & (w @ out_b > 0.05)
        if not ok.any():
            ok[:] = True
        kap = []
        for jet in (a, b):
            rep = lambda x: np.repeat(x, len(w), axis=0)  # noqa: E731
            jj = _Jet.__new__(_Jet)
            for name in ("C", "C1", "C2", "D", "D1", "E", "n"):
                setattr(jj, name, rep(getattr(jet, name)))
            ml = jj.coeffs(w)
            kap.append(jj.second(ml) / np.sum(jj.bv(ml) ** 2, 1))
        mis = np.abs(kap[0] - kap[1])
        cost = np.where(ok, mis + 1e-9 / size * np.abs(th), np.inf)
        i = int(np.argmin(cost))
        point = 0.5 * (a.C[0] + b.C[0])
        g = point - self.O
        V = np.linalg.norm(arc_scale(g[None], nc[None])[0]) * w[i]
        vals = []
        for jet, key, idx in ((a, "end", k - 1), (b, "start", k)):
            ml = jet.coeffs(V[None])
            bv = jet.bv(ml)[0]
            bvv = jet.second(ml)[0] * jet.n[0]
            self.ends[idx % len(sides)][key] = {"ml": ml[0], "bv": bv, "bvv": bvv}
            vals.append((bv, bvv))
        W = 0.5 * (vals[0][1] + vals[1][1])
        for idx, key in ((k - 1, "end"), (k, "start")):
            e = self.ends[idx % len(sides)][key]
            e["dv"], e["dvv"] = V - e["bv"], W - e["bvv"]
        kscale = max(abs(kap[0][i]), abs(kap[1][i]), 1.0 / size)
        return {"corner": k, "sides": (sides[k - 1].name, sides[k].name),
                "normal_angle_deg": float(np.degrees(np.arccos(np.clip(
                    a.n[0] @ b.n[0], -1, 1)))),
                "curvature_mismatch_rel": float(mis[i] / kscale),
                "direction_deg": float(np.degrees(th[i])),
                "blended": bool(mis[i] / kscale > 1e-9 or a.n[0] @ b.n[0] < 1 - 1e-12)}

    # -- along a side --------------------------------------------------------------
    def side_data(self, k, t):
        """B_o, B_v, B_vv of side k at side parameters t, each shape (len(t), 3)."""
        jet = _Jet(self.hole.sides[k], t, self.need_e)
        ml = jet.coeffs(arc_scale(jet.C - self.O, jet.n))
        ends = self.ends[k]
        if ends:
            j0 = _Jet(self.hole.sides[k], np.array([0.0, 1.0]), self.need_e)
            f = j0.coeffs(arc_scale(j0.C - self.O, j0.n))
            ml = ml + (1 - t)[:, None] * (ends["start"]["ml"] - f[0]) \
                + t[:, None] * (ends["end"]["ml"] - f[1])
        if np.any(ml[:, 0] <= 0):
            raise FillError(f"side {self.hole.sides[k].name!r}: the cross-boundary"
                            " derivative would point into the hole (is the loop convex"
                            " seen from the pole?); give a pole position or split the hole")
        bv = jet.bv(ml)
        bvv = jet.second(ml)[:, None] * jet.n
        if ends:
            d = self.blend
            ps = 1 - smoothstep(t / d)[0]
            pe = 1 - smoothstep((1 - t) / d)[0]
            for psi, e in ((ps, ends["start"]), (pe, ends["end"])):
                bv = bv + psi[:, None] * e["dv"]
                bvv = bvv + psi[:, None] * e["dvv"]
        return jet.C, bv, bvv

    def side_of(self, u):
        """Side index and side parameter t of every u in [0, 1], shapes (k,)."""
        n = self.hole.n
        u = np.mod(u, 1.0)
        j = np.clip(np.searchsorted(self.breaks, u, side="right") - 1, 0, n - 1)
        s = (u - self.breaks[j]) / np.diff(self.breaks)[j]
        t = 1 - s if n == 1 else 1 - smoothstep(s)[0]
        return n - 1 - j, t

    def __call__(self, u):
        """B_o, B_v, B_vv at u, each shape (len(u), 3)."""
        k, t = self.side_of(np.asarray(u, float))
        out = np.zeros((3, len(t), 3))
        for side in np.unique(k):
            sel = k == side
            out[:, sel] = np.array(self.side_data(side, t[sel]))
        return out
