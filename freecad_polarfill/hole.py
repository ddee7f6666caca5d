"""The engine's input model: an ordered loop of boundary sides with jets.

No FreeCAD here.  ``freecad/jets.py`` builds a :class:`Hole` from Part edges
and faces; the fill methods in ``methods/`` consume it.

Conventions
-----------
* Sides are ordered around the loop: side k ends where side k + 1 starts
  (indices modulo n).  The loop runs counter-clockwise seen from outside the
  material, i.e. with ``n`` the neighbour's outward unit normal,
  ``C'(t) x D(t)`` points along ``+n``.
* Each side holds three kernel curves on the *same* parameter domain
  ``[0, 1]``: the boundary ``C(t)`` (points in R^3), the cross-boundary first
  derivative ``D(t)`` (vectors in R^3, in the neighbour's tangent plane,
  transversal to ``C'``, pointing into the hole) and the cross-boundary second
  derivative ``E(t)``.  They are the derivatives of one transversal
  parameterisation ``S(t, s)`` of the neighbour (continued across the edge):
  ``C = S(t, 0)``, ``D = S_s(t, 0)``, ``E = S_ss(t, 0)``.  Hence
  ``E . n = II(D, D)``, ``D' . n = II(C', D)``, ``C'' . n = II(C', C')``.
* ``exact`` is true when the jets are the exact NURBS of the neighbour
  (iso-line of its NURBS form); otherwise ``fit_error`` gives the measured
  maximum fit error (model units) of C, D and E.
"""
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from .errors import HoleError


@dataclass
class Side:
    """One side of a hole: a boundary curve and its cross-boundary jets.

    Attributes
    ----------
    C, D, E : nurbs.Curve
        Boundary, first and second cross-boundary derivative, domain [0, 1];
        ``E`` may be None when only G1 data are known.
    name : str
        Human-readable name used in messages, e.g. ``"Edge4 (Face2)"``.
    exact : bool
    fit_error : ndarray, shape (3,)
        Max fit error of C, D, E (zero where exact).
    c_knots_final : bool
        True when C's interior multiplicities are already its continuity, so that the
        Coons preparation need not test them (:func:`.methods.coons.prepare.split_sides`):
        set by ``freecad/jets.py`` on a fitted G1 side that follows its 3D curve and whose
        C was fitted on knots of its own (every multiple knot of C is a knot of that
        curve, at the continuity the curve's knots give, one order above D's there;
        its other knots are simple).  False (the default): C is tested.
    """
    C: object
    D: object
    E: Optional[object] = None
    name: str = "side"
    exact: bool = True
    fit_error: np.ndarray = field(default_factory=lambda: np.zeros(3))
    c_knots_final: bool = False

    def jet(self, t, n=1):
        """C, D, E and their t-derivatives at ``t``.

        Returns
        -------
        tuple of ndarray, each of shape (len(t), n + 1, 3) (E is None if absent)
        """
        e = self.E.evaluate(t, n) if self.E is not None else None
        return self.C.evaluate(t, n), self.D.evaluate(t, n), e

    def normal(self, t):
        """Neighbour unit normal ``C' x D / |C' x D|``, shape (len(t), 3)."""
        c = self.C.evaluate(t, 1)[:, 1]
        d = self.D(t)
        nrm = np.cross(c, d)
        return nrm / np.linalg.norm(nrm, axis=1, keepdims=True)


@dataclass
class Corner:
    """The corner where side ``k - 1`` ends and side ``k`` starts."""
    point: np.ndarray
    normal_in: np.ndarray      # normal of side k-1 at its end
    normal_out: np.ndarray     # normal of side k at its start
    gap: float                 # |C_{k-1}(1) - C_k(0)|

    @property
    def angle_deg(self):
        """Angle between the two neighbours' normals at the corner (degrees)."""
        c = np.clip(np.dot(self.normal_in, self.normal_out), -1.0, 1.0)
        return float(np.degrees(np.arccos(c)))


@dataclass
class Hole:
    """An ordered loop of sides (see the module docstring)."""
    sides: List[Side]

    def __post_init__(self):
        if len(self.sides) == 0:
            raise HoleError("the hole has no sides; select the edges or faces around a hole")

    @property
    def n(self):
        return len(self.sides)

    def corners(self):
        """Corner data, ``corners()[k]`` between side k-1 and side k.

        Each side's C (with C') and D are evaluated once, at both ends
        (two kernel calls a side instead of six a corner)."""
        ends = np.array([0.0, 1.0])
        pts, nrm = [], []
        for s in self.sides:
            c = s.C.evaluate(ends, 1)                          # (2, 2, 3)
            n = np.cross(c[:, 1], s.D(ends))
            pts.append(c[:, 0])
            nrm.append(n / np.linalg.norm(n, axis=1, keepdims=True))
        out = []
        for k in range(self.n):
            p_end, p_start = pts[k - 1][1], pts[k][0]
            out.append(Corner(point=0.5 * (p_end + p_start), normal_in=nrm[k - 1][1],
                              normal_out=nrm[k][0],
                              gap=float(np.linalg.norm(p_end - p_start))))
        return out

    def sample(self, m=101):
        """Boundary points, shape (n * m, 3)."""
        t = np.linspace(0.0, 1.0, m)
        return np.concatenate([s.C(t) for s in self.sides])

    def size(self):
        """Bounding-box diagonal of the boundary (the metrics' length scale)."""
        pts = self.sample(33)
        return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
