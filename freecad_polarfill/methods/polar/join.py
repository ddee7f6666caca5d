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
  the projection of ``C - O`` into the tangent plane plus a move whose
  components along ``n x T`` and ``T`` (T the unit tangent) are linear in t,
  so that both ends hit the corner vector; (mu, lambda) are its
  coefficients.  B_v is then a function of the point, the normal and the
  edge's direction alone: where the neighbour and the edge are smooth across
  a knot of the jets (an intersection curve's C1 knot), so is B_v (a linear
  correction of (mu, lambda) instead carries the jump of D' there);
* ``B_vv = II(B_v, B_v) n`` with
  ``II(B_v, B_v) = mu^2 E.n - 2 mu lambda D'.n + lambda^2 C''.n``
  (G2 condition of DESIGN.md; tangential part chosen 0).

At a corner the common ``B_v`` points out of the hole in the direction inside
the corner's angle where the two neighbours' normal curvatures agree best;
what remains (normal mismatch, curvature mismatch) is blended over a stretch
``blend`` of each side with a C4 bump (:func:`bump_step`) and reported.
"""
import numpy as np

from ...errors import FillError
from ...nurbs.differential import cross
from .construct import row_norms
from .taylor import PiecewiseTaylor, TaylorSet

#: Directions searched at a corner (radians from the bisector): coarse, then fine around the best.
_COARSE = np.radians(np.linspace(-85, 85, 69))
_FINE = np.radians(np.linspace(-2.5, 2.5, 51))
#: Relative curvature mismatch (x the curvature scale, per radian of turn) that a
#: corner's B_v direction must save to leave the free (chord) direction: above
#: the noise of fitted jets (~1e-10), far below any real mismatch.
CORNER_PREFER = 1e-6


def _taylor(curve):
    """:class:`PiecewiseTaylor` of one jet curve (:class:`_Jet`; the fill uses :class:`HoleJets`)."""
    return PiecewiseTaylor(curve)


class HoleJets:
    """Every side's jets C, D, E in one :class:`TaylorSet`, built once per fill.

    Curve ``k`` of the set is side k's C, ``n + k`` its D, ``2 n + k`` its E
    (when every side has one): one evaluation gives all jets of mixed sides.

    Parameters
    ----------
    hole : Hole
    """

    def __init__(self, hole):
        sides = hole.sides
        self.n = hole.n
        self.has_e = all(s.E is not None for s in sides)
        curves = [s.C for s in sides] + [s.D for s in sides]
        self.set = TaylorSet.from_curves(curves + ([s.E for s in sides] if self.has_e else []))

    def points(self, k, t, n=0):
        """C and its derivatives 0..n of side k[i] at t[i], shape (n + 1, len(t), 3)."""
        return self.set.columns(k, t, n).transpose(0, 2, 1)

    def normals(self, k, t):
        """Points C and unit neighbour normals C' x D of side k[i] at t[i], (len(t), 3) each."""
        m = len(t)
        h = self.set.columns(np.concatenate([k, k + self.n]), np.concatenate([t, t]), 1)
        nrm = _cross_cm(h[1, :, :m], h[0, :, m:])
        return h[0, :, :m].T, (nrm / np.sqrt(_dot(nrm, nrm))).T

    def jets(self, k, t):
        """(C, C', C''), (D, D'), E of side k[i] at t[i], each (len(t), 3); E = 0 if unknown."""
        k = np.asarray(k, int)
        t = np.asarray(t, float)
        m, sets = k.size, 3 if self.has_e else 2
        h = self.set(*_stacked(k, t, sets, self.n), 2)
        E = h[0, 2 * m:] if self.has_e else np.zeros((m, 3))
        return (h[0, :m], h[1, :m], h[2, :m]), (h[0, m:2 * m], h[1, m:2 * m]), E

    def jets_cm(self, k, t):
        """:meth:`jets` component-major: (C, C', C''), (D, D'), E, each (3, len(t))."""
        k = np.asarray(k, int)
        t = np.asarray(t, float)
        m, sets = k.size, 3 if self.has_e else 2
        # C to the second derivative, D to the first, E none (Horner rows on prefixes only)
        kk, tt = _stacked(k, t, sets, self.n)
        h0, h1, h2 = self.set.columns_prefix(kk, tt, (sets * m, 2 * m, m))
        E = h0[:, 2 * m:] if self.has_e else np.zeros((3, m))
        return (h0[:, :m], h1[:, :m], h2), (h0[:, m:2 * m], h1[:, m:]), E

    def size(self, m=33):
        """``Hole.size()``: bounding-box diagonal of m points a side."""
        pts = self.points(np.repeat(np.arange(self.n), m), np.tile(np.linspace(0.0, 1.0, m), self.n))[0]
        return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def smoothstep(s, n=0):
    """Quintic smoothstep h(s) and its first two derivatives, shape (n + 1, k)."""
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    s2 = s * s
    h = [s2 * s * (10 - 15 * s + 6 * s2)]
    if n >= 1:
        h.append(30 * s2 * (1 - s) ** 2)
    if n >= 2:
        h.append(60 * s * (1 - s) * (1 - 2 * s))
    return np.array(h)


def bump_step(s):
    """C4 smoothstep ``126 s^5 - 420 s^6 + 540 s^7 - 315 s^8 + 70 s^9`` on [0, 1], clipped.

    The corner blends use it: the blended data are then C4 where a blend ends,
    so the degree-6 boundary space needs only a double knot there (quintic
    smoothstep: C2, a knot of multiplicity 4 and rougher u-basis functions).
    """
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    return s ** 5 * (126 + s * (-420 + s * (540 + s * (-315 + 70 * s))))


def _stacked(k, t, sets, n):
    """Curve indices ``k + i n`` and parameters t for i = 0 .. sets - 1, stacked: (sets m,) each
    (C of side k, then its D, then its E in :class:`HoleJets`' set)."""
    kk = np.empty((sets, k.size), int)
    kk[:] = k
    kk += n * np.arange(sets)[:, None]
    tt = np.empty((sets, t.size))
    tt[:] = t
    return kk.reshape(-1), tt.reshape(-1)


def arc_scale(g, n):
    """Projection of chords g into the planes of normals n, scaled to arc length.

    ``P_n(g) * 2 psi / sin(2 psi)``, psi the chord's angle to the plane: for a
    circular arc tangent to the plane the length of the projected chord
    becomes the arc's length, so the radial speed is about uniform.
    Shapes (k, 3); n may be one normal (1, 3) for all chords.
    """
    gn = np.add.reduce(g * n, axis=1, keepdims=True)
    gp = g - gn * n
    psi = np.arctan2(np.abs(gn), row_norms(gp, keepdims=True))
    return gp * np.where(psi > 1e-8, 2 * psi / np.sin(2 * np.maximum(psi, 1e-8)), 1.0)


def _dot(a, b):
    """Column-wise dot product of (3, m) arrays, shape (m,)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross_cm(a, b):
    """Column-wise cross product of (3, m) arrays."""
    out = np.empty((3,) + np.shape(a[0]))
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


def _rdot(a, b):
    """Row-wise dot products of (k, d) arrays, shape (k,): ``(a * b).sum(1)``."""
    return np.add.reduce(a * b, 1)


def _unit(a):
    return a / row_norms(a, keepdims=True)


class _Jet:
    """Jets of one side at parameters t (vectorised)."""

    def __init__(self, side, t, need_e):
        t = np.asarray(t, float)
        self.C, self.C1, self.C2 = _taylor(side.C)(t, 2)
        self.D, self.D1 = _taylor(side.D)(t, 1)
        self.n = _unit(cross(self.C1, self.D))
        if side.E is None:
            if need_e:
                raise FillError(f"side {side.name!r} has no second derivative E; G2 needs"
                                " it: give continuity=1 or extract the jets with E")
            self.E = np.zeros_like(self.D)
        else:
            self.E = _taylor(side.E)(t)[0]

    def coeffs(self, vec):
        """(mu, lambda) with P_n(vec) = -mu D + lambda C', shape (k, 2) (2x2 normal equations).

        The normal matrix of (-D, C') is formed once per jet and kept.
        """
        n, a, b = self.n, -self.D, self.C1
        vp = vec - _rdot(vec, n)[:, None] * n
        if getattr(self, "_gram", None) is None:
            aa, ab, bb = _rdot(a, a), _rdot(a, b), _rdot(b, b)
            self._gram = (aa, ab, bb, aa * bb - ab * ab)
        aa, ab, bb, det = self._gram
        ra, rb = _rdot(vp, a), _rdot(vp, b)
        out = np.empty((ra.size, 2))
        out[:, 0] = (bb * ra - ab * rb) / det
        out[:, 1] = (aa * rb - ab * ra) / det
        return out

    def take(self, rows):
        """The jets at the points ``rows`` (indices), a new :class:`_Jet`."""
        jet = _Jet.__new__(_Jet)
        for name in ("C", "C1", "C2", "D", "D1", "E", "n"):
            setattr(jet, name, getattr(self, name)[rows])
        return jet

    def second(self, ml):
        """II(B_v, B_v) for B_v = -mu D + lambda C', shape (k,)."""
        mu, lam = ml[:, 0], ml[:, 1]
        n = self.n
        return (mu * mu * _rdot(self.E, n) - 2 * mu * lam * _rdot(self.D1, n)
                + lam * lam * _rdot(self.C2, n))

    def bv(self, ml):
        return -ml[:, :1] * self.D + ml[:, 1:] * self.C1


def _jet_cm(cm, idx=slice(None)):
    """:class:`_Jet` of the component-major jets ``cm`` (:meth:`HoleJets.jets_cm`) at the
    points ``idx``."""
    jet = _Jet.__new__(_Jet)
    (C, C1, C2), (D, D1), E = cm
    jet.C, jet.C1, jet.C2, jet.D, jet.D1, jet.E = (a[:, idx].T for a in (C, C1, C2, D, D1, E))
    jet.n = _unit(cross(jet.C1, jet.D))
    return jet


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
    jets : HoleJets, optional; size : float, optional (the hole size)
    points : ndarray (33 n, 3), optional
        The sides' points at ``linspace(0, 1, 33)`` each, if known (the side lengths).
    sample_jets : tuple, optional
        :meth:`HoleJets.jets_cm` at those points (n > 1), if known: the corners
        take the sides' end jets from it (``t = 0`` and ``t = 1`` are samples).
    """

    def __init__(self, hole, O, continuity=2, blend=0.1, jets=None, size=None, points=None,
                 sample_jets=None):
        self.hole, self.O, self.blend = hole, np.asarray(O, float), blend
        self.sample_jets = sample_jets
        self.need_e = continuity >= 2
        n = hole.n
        missing = [repr(s.name) for s in hole.sides if s.E is None]
        if self.need_e and missing:
            raise FillError(f"side(s) {', '.join(missing)} have no second derivative E;"
                            " G2 needs it: give continuity=1 or extract the jets with E")
        self.jets = HoleJets(hole) if jets is None else jets
        m = 33
        pts = self.jets.points(np.repeat(np.arange(n), m), np.tile(np.linspace(0, 1, m), n))[0] \
            if points is None else points
        pts3 = pts.reshape(n, m, 3)
        # ndarray.sum / np.cumsum as the ufunc's reduce / the method: the same numbers
        length = np.add.reduce(row_norms(pts3[:, 1:] - pts3[:, :-1]), axis=1)
        self.breaks = np.empty(n + 1)
        self.breaks[0] = 0.0
        self.breaks[1:] = length[::-1].cumsum() / np.add.reduce(length)
        self.size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) \
            if size is None else size
        self.ends = [dict() for _ in range(n)]
        self.corners = [] if n == 1 else self._corners()

    # -- corners ---------------------------------------------------------------
    @staticmethod
    def _curvature(jet, bis, e2):
        """Neighbour normal curvature in the directions cos th bis + sin th e2 at the n corner jets.

        (mu, lambda) of :meth:`_Jet.coeffs` are linear in the direction, so they
        are found for bis and e2 (n, 3) once; II(B_v, B_v) and |B_v|^2 are
        quadratic forms in them.  Returns a function of (cos th, sin th), each
        (n, K), -> (n, K).
        """
        a, b = jet.coeffs(bis), jet.coeffs(e2)                      # (n, 2) each
        n = jet.n
        en, d1n, c2n = _rdot(jet.E, n), _rdot(jet.D1, n), _rdot(jet.C2, n)
        dd, dc, cc = _rdot(jet.D, jet.D), _rdot(jet.D, jet.C1), _rdot(jet.C1, jet.C1)

        def kappa(c, s):
            mu = c * a[:, :1] + s * b[:, :1]
            lam = c * a[:, 1:] + s * b[:, 1:]
            two = mu * mu, mu * lam, lam * lam
            second = two[0] * en[:, None] - 2 * two[1] * d1n[:, None] + two[2] * c2n[:, None]
            # |B_v|^2 = |-mu D + lambda C'|^2
            return second / (two[0] * dd[:, None] - 2 * two[1] * dc[:, None]
                             + two[2] * cc[:, None])
        return kappa

    def _corners(self):
        """All corners at once (k: side k-1 ends, side k starts); fills self.ends.

        The common B_v points out of the hole in the direction inside the
        corner's angle where the two neighbours' normal curvatures agree best
        (coarse search over (-85, 85) degrees from the bisector, then a fine
        one around the best).  Both sides of every corner are one stacked
        (2 n,) jet: rows ``:n`` the ending sides (a), ``n:`` the starting ones (b).
        """
        sides, size, n = self.hole.sides, self.size, self.hole.n
        k = np.arange(n)
        if self.sample_jets is None:
            jet = self.jets_at(np.concatenate([(k - 1) % n, k]), np.repeat([1.0, 0.0], n))
        else:                       # the last and the first of every side's 33 samples
            jet = _jet_cm(self.sample_jets, np.concatenate([(k - 1) % n * 33 + 32, k * 33]))
        self._corner_jet = jet                      # the sides' ends (:meth:`_end_tables`)
        T = _unit(jet.C1)
        nc = _unit(jet.n[:n] + jet.n[n:])
        t1, t2 = T[:n], T[n:]
        bis = -cross(nc, t1 + t2)
        small = row_norms(bis) < 1e-6
        bis[small] = (t1 - t2)[small]
        bis = _unit(bis - _rdot(bis, nc)[:, None] * nc)
        e2 = cross(nc, bis)
        bis2, e22 = np.concatenate([bis, bis]), np.concatenate([e2, e2])
        out = -cross(jet.n, T)                                      # (2 n, 3)
        kap = self._curvature(jet, bis2, e22)
        o = np.empty((2 * n, 2))                                   # (2 n, 2)
        o[:, 0], o[:, 1] = _rdot(bis2, out), _rdot(e22, out)

        def mismatch(th):                                  # th (n, K)
            c, s = np.cos(th), np.sin(th)
            side_ok = (c * o[:n, :1] + s * o[:n, 1:] > 0.05) & (c * o[n:, :1] + s * o[n:, 1:] > 0.05)
            side_ok[~side_ok.any(axis=1)] = True
            kk = kap(np.concatenate([c, c]), np.concatenate([s, s]))
            ka, kb = kk[:n], kk[n:]
            mis = np.abs(ka - kb)
            kscale = np.maximum(np.maximum(np.abs(ka), np.abs(kb)), 1.0 / size)
            cost = mis + CORNER_PREFER * kscale * np.abs(th - th0[:, None])
            return np.where(side_ok, cost, np.inf), mis, ka, kb

        rows = np.arange(n)
        # preferred: the free direction (the chord from the pole, as along the sides);
        # left only where that lowers the curvature mismatch by more than noise
        g = 0.5 * (jet.C[:n] + jet.C[n:]) - self.O
        th0 = np.minimum(np.maximum(np.arctan2(_rdot(g, e2), _rdot(g, bis)), _COARSE[0]),
                         _COARSE[-1])                               # clip
        th = np.empty((n, _COARSE.size + 1))
        th[:, :-1], th[:, -1] = _COARSE, th0
        best = th[rows, mismatch(th)[0].argmin(axis=1)]
        th = np.empty((n, _FINE.size + 1))
        th[:, :-1], th[:, -1] = best[:, None] + _FINE[None], th0
        cost, mis, ka, kb = mismatch(th)
        i = cost.argmin(axis=1)
        thi = th[rows, i][:, None]
        wi, mi = np.cos(thi) * bis + np.sin(thi) * e2, mis[rows, i]
        V = row_norms(arc_scale(g, nc))[:, None] * wi          # (n, 3)
        ml = jet.coeffs(np.concatenate([V, V]))
        bv, bvv = jet.bv(ml), jet.second(ml)[:, None] * jet.n
        ml_a, ml_b, bv_a, bv_b, bvv_a, bvv_b = ml[:n], ml[n:], bv[:n], bv[n:], bvv[:n], bvv[n:]
        W = 0.5 * (bvv_a + bvv_b)
        #: corner k: boundary point (side k-1's end), common B_v and B_vv, each (n, 3)
        self.corner_values = (jet.C[:n], V, W)
        #: corner k: distance between the two sides' boundary points (the jets' gap), (n,)
        self.corner_gap = row_norms(jet.C[:n] - jet.C[n:])
        a_n, b_n = jet.n[:n], jet.n[n:]
        kscale = np.maximum(np.maximum(np.abs(ka[rows, i]), np.abs(kb[rows, i])), 1.0 / size)
        cos_n = _rdot(a_n, b_n)
        rel = mi / kscale
        angle = np.degrees(np.arccos(np.minimum(np.maximum(cos_n, -1), 1)))      # clip
        direction = np.degrees(th[rows, i])
        out = []
        for k in range(n):
            self.ends[(k - 1) % n]["end"] = {"ml": ml_a[k], "bv": bv_a[k], "bvv": bvv_a[k],
                                             "dv": V[k] - bv_a[k], "dvv": W[k] - bvv_a[k]}
            self.ends[k]["start"] = {"ml": ml_b[k], "bv": bv_b[k], "bvv": bvv_b[k],
                                     "dv": V[k] - bv_b[k], "dvv": W[k] - bvv_b[k]}
            out.append({"corner": k, "sides": (sides[k - 1].name, sides[k].name),
                        "normal_angle_deg": float(angle[k]),
                        "curvature_mismatch_rel": float(rel[k]),
                        "direction_deg": float(direction[k]),
                        "blended": bool(rel[k] > 1e-9 or cos_n[k] < 1 - 1e-12)})
        return out

    # -- along the sides (vectorised over all sides) ------------------------------
    def _end_tables(self):
        """Per-side corner data, arrays (n, 2) / (n, 3), built once (n > 1)."""
        if getattr(self, "_ends", None) is None:
            n = self.hole.n
            # side k at t = 0 and t = 1: rows n + k and (k + 1) % n of the corners' jet
            k = np.arange(n)
            rows = np.empty((n, 2), int)
            rows[:, 0], rows[:, 1] = n + k, (k + 1) % n
            jet = self._corner_jet.take(rows.ravel())
            # the free B_v at both ends of every side, and its move to the corner vector in
            # the edge's frame (b = n x T across, T along the edge): columns (b, T), (n, 2)
            free = jet.bv(jet.coeffs(arc_scale(jet.C - self.O, jet.n))).reshape(n, 2, 3)
            T = _unit(jet.C1)
            frame = np.stack([cross(jet.n, T), T], axis=1).reshape(n, 2, 2, 3)
            tab = {}
            for key, end, i in (("0", "start", 0), ("1", "end", 1)):
                move = np.array([e[end]["bv"] for e in self.ends]) - free[:, i]
                tab["dbt" + key] = np.einsum("kd,kcd->kc", move, frame[:, i])
            for key, end in (("0", "start"), ("1", "end")):
                tab["dv" + key] = np.array([e[end]["dv"] for e in self.ends])
                tab["dvv" + key] = np.array([e[end]["dvv"] for e in self.ends])
                tab["dw" + key] = np.concatenate([tab["dv" + key], tab["dvv" + key]], axis=1)
            self._ends = tab
        return self._ends

    def jets_at(self, k, t):
        """Jets of side k[i] at t[i] (a :class:`_Jet` over mixed sides)."""
        return _jet_cm(self.jets.jets_cm(k, t))

    def data(self, k, t):
        """B_o, B_v, B_vv of side k[i] at side parameter t[i], each shape (len(t), 3)."""
        d = self.data_cm(k, t)
        return d[0:3].T, d[3:6].T, d[6:9].T

    def data_cm(self, k, t):
        """B_o, B_v, B_vv of side k[i] at side parameter t[i], component-major (9, len(t)).

        The formulas of the module docstring (:meth:`_Jet.coeffs`,
        :func:`arc_scale`, :meth:`_Jet.second`) on contiguous (3, m) rows.
        """
        k = np.asarray(k, int)
        t = np.asarray(t, float)
        (C, C1, C2), (D, D1), E = self.jets.jets_cm(k, t)
        n = _cross_cm(C1, D)
        n /= np.sqrt(_dot(n, n))
        # free B_v: arc_scale(C - O, n) = -mu D + lambda C' (2x2 normal equations)
        g = C - self.O[:, None]
        gn = _dot(g, n)
        gp = g - gn * n
        psi = np.arctan2(np.abs(gn), np.sqrt(_dot(gp, gp)))
        vp = gp * np.where(psi > 1e-8, 2 * psi / np.sin(2 * np.maximum(psi, 1e-8)), 1.0)
        vp -= _dot(vp, n) * n
        aa, ab, bb = _dot(D, D), -_dot(D, C1), _dot(C1, C1)
        ra, rb = -_dot(vp, D), _dot(vp, C1)
        det = aa * bb - ab * ab
        mu, lam = (bb * ra - ab * rb) / det, (aa * rb - ab * ra) / det
        if self.hole.n > 1:
            e = self._end_tables()
            # the corner moves of B_v, components (a, b) along n x T and T linear in t: B_v
            # stays a function of the point, normal and edge direction (as smooth as the
            # surface, not as its jets' parameterisation).  With |C' x D|^2 = det,
            # n x T = (|C'|^2 D - (C'.D) C') / (sqrt(det) |C'|): the move is -mu' D + lambda' C'
            # with mu' = -a |C'| / sqrt(det), lambda' = (a ab / sqrt(det) + b) / |C'|
            # (ndarray.take: fancy indexing's rows without its per-row memcpy)
            mv = (1 - t) * e["dbt0"].take(k, axis=0).T + t * e["dbt1"].take(k, axis=0).T
            sc, sd = np.sqrt(bb), np.sqrt(det)
            mu -= mv[0] * sc / sd
            lam += (mv[0] * ab / sd + mv[1]) / sc
        bad = mu <= 0
        if bad.any():
            raise FillError(f"side {self.hole.sides[int(k[bad][0])].name!r}: the"
                            " cross-boundary derivative would point into the hole (is the"
                            " loop convex seen from the pole?); give a pole position or"
                            " split the hole")
        out = np.empty((9, t.size))
        out[0:3] = C
        out[3:6] = lam * C1 - mu * D
        out[6:9] = (mu * mu * _dot(E, n) - 2 * mu * lam * _dot(D1, n)
                    + lam * lam * _dot(C2, n)) * n
        if self.hole.n > 1:
            # the corner blends where they do not vanish: bump_step's argument under 1
            # (at 1 and above it is exactly 1, and the blend adds exactly 0)
            d = self.blend
            x0, x1 = t / d, (1 - t) / d
            i = ((x0 < 1) | (x1 < 1)).nonzero()[0]
            ki = k[i]
            pse = 1 - bump_step(np.concatenate([x0[i], x1[i]]))     # start, end weights
            ps, pe = pse[:i.size], pse[i.size:]
            # B_v and B_vv rows together: the corner moves (n, 6) at both ends
            # (gathered by take, added, put back: fancy indexing's += reads and writes
            # column by column; i is unique, so the same sums)
            blend = out[3:9].take(i, axis=1)
            blend += ps * e["dw0"].take(ki, axis=0).T + pe * e["dw1"].take(ki, axis=0).T
            out[3:9, i] = blend
        return out

    def side_of(self, u):
        """Side index and side parameter t of every u in [0, 1], shapes (k,)."""
        n = self.hole.n
        u = np.mod(u, 1.0)
        j = np.minimum(np.maximum(self.breaks.searchsorted(u, side="right") - 1, 0), n - 1)
        s = (u - self.breaks[j]) / (self.breaks[1:] - self.breaks[:-1])[j]
        if n == 1:
            return n - 1 - j, 1 - s
        c = np.minimum(np.maximum(s, 0.0), 1.0)        # smoothstep(s)[0], unstacked
        c2 = c * c
        return n - 1 - j, 1 - c2 * c * (10 - 15 * c + 6 * c2)

    def at_corners(self):
        """B_o, B_v, B_vv at the corners u = breaks[:-1], shape (3, n, 3) (n > 1).

        u = breaks[j] starts side n - 1 - j at its end t = 1: corner (n - j) mod n.
        """
        n = self.hole.n
        k = (n - np.arange(n)) % n
        return np.array([c[k] for c in self.corner_values])

    def points(self, u):
        """B_o at u (the boundary points only), shape (len(u), 3)."""
        k, t = self.side_of(np.asarray(u, float))
        return self.jets.points(k, t)[0]

    def __call__(self, u):
        """B_o, B_v, B_vv at u, shape (3, len(u), 3)."""
        return self.rows(u).reshape(-1, 3, 3).transpose(1, 0, 2)

    def rows(self, u):
        """B_o, B_v, B_vv at u as rows (len(u), 9): x, y, z of each in turn."""
        k, t = self.side_of(np.asarray(u, float))
        return self.data_cm(k, t).T
