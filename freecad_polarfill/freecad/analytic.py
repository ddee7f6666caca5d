"""Planes, cylinders, cones, spheres and tori in closed form (no OCC per point).

OCC parameterises these surfaces affinely or trigonometrically (in
span{1, cos, sin}) in each parameter, so ``S(u, v) = sum c_ij f_i(u) g_j(v)``
with a few coefficients that follow exactly from ``Surface.value`` at 2 or 3
nodes per direction.  :class:`Analytic` gives every partial derivative as a
vectorised closed form (the jets of fitted sides) and the exact NURBS jets
of iso-parametric edges (rational quadratic arcs, NURBS Book A7.1).
"""
import numpy as np

from ..nurbs import Curve
from ..nurbs.lean import einsum

#: (k, l) of S, S_u, S_v, S_uu, S_uv, S_vv (the order of the evaluators' jets).
JET_ORDERS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))
JET_K, JET_L = (np.array(c) for c in zip(*JET_ORDERS))


def _jet_groups(jets):
    """For the first ``jets`` partials of JET_ORDERS: [(k, l_count, rows)], one per
    u-order k: the partials d^(k+l) S / du^k dv^l for l < l_count are rows ``rows``
    (a list) of the jets array."""
    out = []
    for k in range(3):
        rows = [i for i, (kk, _) in enumerate(JET_ORDERS[:jets]) if kk == k]
        if rows:
            out.append((k, len(rows), rows))
    return out


#: jets (1, 3 or 6) -> :func:`_jet_groups` (constant).
JET_GROUPS = {j: _jet_groups(j) for j in (1, 3, 6)}

#: Per direction, "lin" (S affine in that parameter) or "trig" (in span{1, cos, sin}).
ANALYTIC_KINDS = {"Plane": ("lin", "lin"), "Cylinder": ("trig", "lin"), "Cone": ("trig", "lin"),
                  "Sphere": ("trig", "trig"), "Toroid": ("trig", "trig")}
#: Interpolation nodes of the two kinds and the inverse of their basis matrix.
_NODES = {"lin": (np.array([0.0, 1.0]), np.array([[1.0, 0.0], [-1.0, 1.0]])),
          "trig": (np.array([0.0, 0.5 * np.pi, np.pi]),
                   np.array([[0.5, 0.0, 0.5], [0.5, 0.0, -0.5], [-0.5, 1.0, -0.5]]))}


def _basis_1d(kind, x, k):
    """k-th derivative of the basis (1, x) or (1, cos x, sin x) at x, shape (m, 2 or 3)."""
    x = np.asarray(x, dtype=float).ravel()
    out = np.empty((x.size, 2 if kind == "lin" else 3))
    out[:, 0] = 1.0 if k == 0 else 0.0
    if kind == "lin":
        out[:, 1] = x if k == 0 else (1.0 if k == 1 else 0.0)
    else:
        y = x + 0.5 * k * np.pi
        out[:, 1], out[:, 2] = np.cos(y), np.sin(y)
    return out


def _basis_stack(kind, x):
    """The 0th to 2nd derivatives of the basis (1, x) or (1, cos x, sin x), shape (m, 3, 2 or 3)."""
    x = np.asarray(x, dtype=float)
    if kind == "lin":
        out = np.zeros((x.size, 3, 2))
        out[:, 0, 0], out[:, 0, 1], out[:, 1, 1] = 1.0, x, 1.0
        return out
    out = np.zeros((x.size, 3, 3))
    c, s = np.cos(x), np.sin(x)
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = 1.0, c, s
    out[:, 1, 1], out[:, 1, 2], out[:, 2, 1], out[:, 2, 2] = -s, c, -c, -s
    return out


class Analytic:
    """Plane, cylinder, cone, sphere or torus as a tensor sum S = sum c_ij f_i(u) g_j(v).

    OCC's parameterisations of these surfaces are affine or trigonometric
    (span{1, cos, sin}) in each parameter, so the coefficients c_ij follow
    exactly from S at 2 or 3 nodes per direction (a few ``value`` calls),
    and every derivative is then a vectorised closed form.
    """

    def __init__(self, surface, kinds):
        self.kinds = kinds
        (nu, iu), (nv, iv) = _NODES[kinds[0]], _NODES[kinds[1]]
        vals = np.array([[tuple(surface.value(float(u), float(v))) for v in nv] for u in nu])
        self.coef = np.einsum("ai,ijd,bj->abd", iu, vals, iv)

    @classmethod
    def of(cls, surface):
        kinds = ANALYTIC_KINDS.get(type(surface).__name__)
        return None if kinds is None else cls(surface, kinds)

    def derivative(self, u, v, k, l):
        """d^(k+l) S / du^k dv^l at (u, v), shape (m, 3)."""
        fu, gv = _basis_1d(self.kinds[0], u, k), _basis_1d(self.kinds[1], v, l)
        return np.einsum("ma,abd,mb->md", fu, self.coef, gv)

    def jets(self, uv, order=2):
        """(m, 6, 3): S, S_u, S_v, S_uu, S_uv, S_vv (the :func:`_surface_evaluator` form);
        ``order`` 1: (m, 3, 3), S, S_u, S_v; ``order`` 0: (m, 1, 3), S.

        One plain matmul T = F_u(m * 3, a) C(a, b * 3), then the six (three)
        needed contractions with G_v(m, 3, b) in one einsum."""
        m, n = uv.shape[0], (6 if order >= 2 else 3)
        na, nb = self.coef.shape[:2]
        fu, gv = _basis_stack(self.kinds[0], uv[:, 0]), _basis_stack(self.kinds[1], uv[:, 1])
        rows = (fu.reshape(m * 3, na) @ self.coef.reshape(na, nb * 3)).reshape(m, 3, nb, 3)
        if order <= 0:                        # S only: the einsum's sum over b, in its order
            g, r = gv[:, 0], rows[:, 0]
            out = g[:, 0, None] * r[:, 0]
            for b in range(1, nb):
                out += g[:, b, None] * r[:, b]
            return out[:, None]
        return np.einsum("mjb,mjbd->mjd", gv[:, JET_L[:n]], rows[:, JET_K[:n]])

    #: the face's evaluator (:func:`.jet_eval._surface_evaluator`): ``analytic(uv, order)``
    __call__ = jets

    def cm(self, uv, order=2):
        """:meth:`jets` in component-major layout: (6, 3, m), (3, 3, m) or (1, 3, m), the
        same numbers: the same matmul, then per u-order k one einsum over contiguous rows
        (the sum over b in its order, from +0, as ``einsum("mjb,mjbd->mjd")`` adds it;
        tests/freecad/test_jets_cm.py), without gathering the partials' rows."""
        if order <= 0:
            return np.ascontiguousarray(self.jets(uv, order).transpose(1, 2, 0))
        m, n = uv.shape[0], (6 if order >= 2 else 3)
        na, nb = self.coef.shape[:2]
        fu, gv = _basis_stack(self.kinds[0], uv[:, 0]), _basis_stack(self.kinds[1], uv[:, 1])
        rows = (fu.reshape(m * 3, na) @ self.coef.reshape(na, nb * 3)).reshape(m, 3, nb, 3)
        r = np.ascontiguousarray(rows.transpose(1, 2, 3, 0))        # (k, b, xyz, m)
        g = np.ascontiguousarray(gv.transpose(1, 2, 0))              # (l, b, m)
        out = np.empty((n, 3, m))
        for k, count, at in JET_GROUPS[n]:
            out[at] = einsum("lbm,bdm->ldm", g[:count], r[k])
        return out

    def _fixed_basis(self, fix, c0, n_fix):
        """The basis of the fixed direction and its derivatives j < n_fix at c0, (n_fix, a)."""
        return np.concatenate([_basis_1d(self.kinds[fix], [c0], j) for j in range(n_fix)])

    def _along(self, fix, c0, x, n_fix, along, f_fix=None):
        """d^j/d(fixed)^j d^along/d(along)^along S on the iso-line ``fix = c0`` at the
        along-values x, for j < n_fix, shape (n_fix, m, 3) (two basis stacks, one einsum;
        ``f_fix``: :meth:`_fixed_basis` if the caller has it)."""
        kinds = self.kinds
        if f_fix is None:
            f_fix = self._fixed_basis(fix, c0, n_fix)
        f_along = _basis_1d(kinds[1 - fix], x, along)
        spec = "ja,abd,mb->jmd" if fix == 0 else "jb,abd,ma->jmd"
        return np.einsum(spec, f_fix, self.coef, f_along)

    def iso_jets(self, direction, c0, xa, xb, continuity=2, sigma=1.0):
        """Exact C, D = sigma S_x, E = S_xx along the iso-line ``direction = c0``, x from xa to xb.

        Each is affine or trigonometric in the along parameter, hence exactly a
        line (degree 1) or a chain of rational quadratic arcs of at most 90
        degrees with the common weights (1, cos phi, 1) and the middle point
        f(a) + tan(phi) f'(a) (NURBS Book A7.1's construction, which holds for
        every f in span{1, cos, sin}).  Returns Curves on [0, 1].
        """
        fix = 0 if direction == "u" else 1
        kind = self.kinds[1 - fix]
        n_fix = 3 if continuity >= 2 else 2
        signs = np.array([1.0, sigma, 1.0])[:n_fix, None, None]
        if kind == "lin":
            ends = self._along(fix, c0, np.array([xa, xb]), n_fix, 0) * signs
            knots = np.array([0.0, 0.0, 1.0, 1.0])
            return [trusted_curve(1, knots, np.column_stack([e, np.ones(2)]), False)
                    for e in ends]
        n_seg = max(1, int(np.ceil(abs(xb - xa) / (0.5 * np.pi) - 1e-9)))
        x = np.arange(n_seg + 1.0) * ((xb - xa) / n_seg) + xa    # np.linspace's arithmetic
        x[-1] = xb
        phi = 0.5 * (xb - xa) / n_seg
        knots = np.concatenate((_ZEROS3, (np.arange(1, n_seg) / n_seg).repeat(2), _ONES3))
        weights = np.empty(2 * n_seg + 1)
        weights[0::2], weights[1::2] = 1.0, np.cos(phi)
        f_fix = self._fixed_basis(fix, c0, n_fix)
        ends = self._along(fix, c0, x, n_fix, 0, f_fix) * signs
        slopes = self._along(fix, c0, x[:-1], n_fix, 1, f_fix) * signs
        pts = np.empty((n_fix, 2 * n_seg + 1, 3))
        pts[:, 0::2] = ends
        pts[:, 1::2] = ends[:, :-1] + np.tan(phi) * slopes
        cpw = np.empty((n_fix, weights.size, 4))
        cpw[:, :, :3] = pts * weights[:, None]
        cpw[:, :, 3] = weights
        return [trusted_curve(2, knots, c, True) for c in cpw]


_ZEROS3, _ONES3 = np.zeros(3), np.ones(3)


def trusted_curve(degree, knots, cpw, rational):
    """A :class:`~freecad_polarfill.nurbs.Curve` from arrays valid by construction
    (clamped knots, positive weights), without the checks of ``Curve.__init__``
    (they cost more than building the jets of a side); the same attributes as
    ``Curve._init`` sets (a test compares them)."""
    c = Curve.__new__(Curve)
    c.degree, c.periodic, c.rational = degree, False, rational
    c.knots = np.asarray(knots, dtype=float)
    c.cpw = np.ascontiguousarray(cpw, dtype=float)
    return c
