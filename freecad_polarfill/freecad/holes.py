"""Holes in FreeCAD shapes: finding, ordering and orienting (edge, face) loops.

A *hole* is a list of (Part.Edge, Part.Face) pairs: the boundary edges of the
hole, each with the neighbour face whose jets the fill must match.  The
functions here return :class:`HolePair` objects (2-tuples ``(edge, face)``
that also carry names for messages and the orientation found here).

Orientation (the contract of :mod:`freecad_polarfill.hole`)
-----------------------------------------------------------
The loop runs counter-clockwise seen from outside the material: with ``n``
the neighbour's outward normal (``face.normalAt``, which honours
``face.Orientation``) and ``T`` the loop's tangent, the direction ``n x T``
points into the hole.  Which side of an edge the face's material lies on is
decided in the face's parameter plane: a point a small step to the left of
the pcurve is classified with ``face.isPartOfDomain`` (this is independent of
how OCC stores edge and wire orientations).  Such a classification can cost a
millisecond, so within one hole only the first edge of each face is probed;
it calibrates OCC's orientation of the edges in that face for the others.  ``sense = +1`` means the hole
runs along the edge's own parameter direction, ``-1`` against it.
"""
import math

import numpy as np

import FreeCAD
import Part  # noqa: F401  (FreeCAD adapter module)

from ..errors import HoleError
from ..nurbs.tolerances import VERTEX_RTOL

#: Step (relative to the face's parameter box) of the side test's probe.
_SIDE_STEP = 1e-4


class HolePair(tuple):
    """``(edge, face)`` with names and the hole direction along the edge.

    Attributes
    ----------
    edge, face : Part.Edge, Part.Face
    edge_name, face_name : str
    sense : int
        +1 if the hole loop runs along the edge's parameter, -1 against it.
    flipped : bool
        True when the face's normal had to be reversed to make the loop
        consistent (faces of inconsistent orientation).
    """

    def __new__(cls, edge, face, edge_name="edge", face_name="face", sense=None,
                flipped=False):
        self = super().__new__(cls, (edge, face))
        self.edge_name, self.face_name = edge_name, face_name
        self.sense, self.flipped = sense, flipped
        return self

    @property
    def edge(self):
        return self[0]

    @property
    def face(self):
        return self[1]

    #: Bounding-box diagonal of the whole loop (set by :func:`order_hole` and
    #: :func:`find_holes`), or None.
    hole_size = None

    @property
    def name(self):
        return f"{self.edge_name} ({self.face_name})"

    def endpoints(self):
        """Start and end point of the side in the hole direction, shape (2, 3)."""
        pts = getattr(self, "_ends", None)
        if pts is None:
            a, b = self.edge.ParameterRange
            pts = self._ends = np.array([tuple(self.edge.valueAt(a)), tuple(self.edge.valueAt(b))])
        return pts if self.sense != -1 else pts[::-1]

    def pcurve(self):
        """The edge's pcurve on the face, ``(Geom2d curve, first, last)`` (:func:`pcurve`),
        computed once per pair (and shared with the pairs made from it)."""
        pcd = getattr(self, "_pcd", None)
        if pcd is None:
            pcd = self._pcd = pcurve(self.edge, self.face, self.name)
        return pcd

    def edge_box(self):
        """The edge's bounding box (a Base.BoundBox), read once per pair and shared with the
        pairs made from it: not to be modified (:func:`_union_box` copies it)."""
        box = getattr(self, "_box", None)
        if box is None:
            box = self._box = self.edge.BoundBox
        return box

    def vertex_tolerance(self):
        """The largest tolerance of the edge's vertices (0.0 without any), read once."""
        vtol = getattr(self, "_vtol", None)
        if vtol is None:
            vtol = self._vtol = max((v.Tolerance for v in self.edge.Vertexes), default=0.0)
        return vtol

    def _keep(self, other):
        """Share the cached end points, pcurve, edge box and vertex tolerance of ``other``
        (same edge and face)."""
        for key in ("_ends", "_pcd", "_sense", "hole_size", "_box", "_vtol"):
            if getattr(other, key, None) is not None:
                setattr(self, key, getattr(other, key))
        return self

    def _known_sense(self, other):
        """Remember :func:`edge_sense` of the edge and face from an oriented ``other``
        (its sense, undone if it was reversed to fit a loop: ``flipped``), so that
        ordering pairs that were ordered before costs no classification."""
        if other.sense in (1, -1) and getattr(self, "_sense", None) is None:
            self._sense = -other.sense if other.flipped else other.sense
        return self

    def reversed(self):
        return HolePair(self.edge, self.face, self.edge_name, self.face_name,
                        -self.sense, not self.flipped)._keep(self)


# -- names -------------------------------------------------------------------------
def _index(shapes):
    return {s.hashCode(): k for k, s in enumerate(shapes)}


def _named_pairs(shape, pairs):
    """HolePairs named after the shape's ``EdgeN`` / ``FaceN`` sub-elements."""
    edges, faces = _index(shape.Edges), _index(shape.Faces)
    out = []
    for e, f in pairs:
        en = f"Edge{edges[e.hashCode()] + 1}" if e.hashCode() in edges else "edge"
        fn = f"Face{faces[f.hashCode()] + 1}" if f.hashCode() in faces else "face"
        out.append(HolePair(e, f, en, fn))
    return out


def _as_pairs(pairs):
    """Validate user pairs; keep names of HolePairs, name the others by position."""
    if pairs is None or len(pairs) == 0:
        raise HoleError("the hole is empty: give at least one (edge, face) pair,"
                        " or select the edges or faces around the hole")
    out = []
    for k, item in enumerate(pairs):
        if isinstance(item, HolePair):
            out.append(HolePair(item.edge, item.face, item.edge_name, item.face_name)._keep(item)
                       ._known_sense(item))
            continue
        try:
            e, f = item
        except (TypeError, ValueError):
            raise HoleError(f"hole item {k + 1} is not an (edge, face) pair; give a list"
                            " of (Part.Edge, Part.Face) tuples") from None
        try:  # a null shape raises on .ShapeType
            kinds = (None,) if e.isNull() or f.isNull() else (e.ShapeType, f.ShapeType)
        except Exception:  # noqa: BLE001 - not a Part shape at all
            kinds = (None,)
        if kinds != ("Edge", "Face"):
            raise HoleError(f"hole item {k + 1} is not an (edge, face) pair of Part shapes"
                            " (or one is a null shape); give (Part.Edge, Part.Face)")
        out.append(HolePair(e, f, f"edge {k + 1}", f"face of edge {k + 1}"))
    seen = {}
    for p in out:
        for q in seen.get(p.edge.hashCode(), []):
            if q.edge.isSame(p.edge):
                raise HoleError(f"{p.edge_name} is given twice (also as {q.edge_name});"
                                " give every hole edge once")
        seen.setdefault(p.edge.hashCode(), []).append(p)
    return out


# -- which side of an edge is the face ---------------------------------------------
def pcurve(edge, face, name="edge"):
    """The edge's pcurve on the face: ``(Geom2d curve, first, last)``.

    Raises HoleError when the edge is not one of the face's edges.
    """
    if not any(fe.isSame(edge) for fe in face.Edges):
        raise HoleError(f"{name} is not an edge of its face; pair every hole edge with"
                        " the neighbour face it bounds")
    pc = face.curveOnSurface(edge)
    if pc is None:
        raise HoleError(f"{name} has no curve on its face's surface; repair the shape"
                        " (Part > Check geometry, shape.fix)")
    return pc


def pcurve_tangent(pc, t, h):
    """Central-difference derivative of a Geom2d curve, a tuple (du, dv)."""
    p1, p0 = pc.value(t + h), pc.value(t - h)
    return ((p1.x - p0.x) / (2.0 * h), (p1.y - p0.y) / (2.0 * h))


def _probe_side(face, uv, left):
    """+1 if the face lies on the ``left`` (a parameter-plane vector) of the point
    ``uv`` of its boundary, else -1.

    One ``isPartOfDomain`` probe (each costs a face classification, up to
    milliseconds on boolean-cut faces) a small step to the left decides: the
    edge bounds the face, so exactly one side is inside there.  A step that
    leaves the face's parameter box needs no probe.
    """
    q = _SIDE_STEP * left
    u0, u1, v0, v1 = face.ParameterRange
    pu, pv = uv.x + q[0], uv.y + q[1]
    if not (u0 <= pu <= u1 and v0 <= pv <= v1):
        return -1
    return 1 if face.isPartOfDomain(pu, pv) else -1


def _topological_side(edge, face):
    """+1 if OCC's orientation of the edge in the face puts the face on the left of
    the pcurve's parameter direction (material on the left of a Forward edge),
    -1 if on the right, 0 if the face does not use the edge once."""
    uses = [fe.Orientation for fe in face.Edges if fe.isSame(edge)]
    if len(uses) != 1 or uses[0] not in ("Forward", "Reversed"):
        return 0
    return 1 if uses[0] == "Forward" else -1


def _material_side(edge, face, uv, left, cache):
    """+1 if the face lies on the ``left`` of its pcurve at ``uv``, else -1.

    The first edge of each face is probed (:func:`_probe_side`, a face
    classification, up to a millisecond); its result calibrates OCC's
    orientation rule (:func:`_topological_side`) for the face's other edges,
    which then cost no classification.  ``cache`` (dict or None) holds the
    calibration per face and face orientation.
    """
    topo = _topological_side(edge, face) if cache is not None else 0
    key = (face.hashCode(), face.Orientation)
    if topo and key in cache:
        return topo * cache[key]
    side = _probe_side(face, uv, left)
    if topo:
        cache[key] = side * topo
    return side


def edge_sense(edge, face, name="edge", cache=None, pcd=None):
    """+1 if the hole (the side away from the face) is on the left of the
    face normal times the edge tangent, i.e. the hole loop runs along the
    edge parameter; -1 otherwise (see the module docstring).

    ``cache``: a dict shared by the edges of one hole (see
    :func:`_material_side`), or None to probe every edge; ``pcd``: the
    edge's :func:`pcurve` triple if known."""
    pc, a, b = pcurve(edge, face, name) if pcd is None else pcd
    tm = 0.5 * (a + b)
    uv = pc.value(tm)
    du = pcurve_tangent(pc, tm, 1e-6 * (b - a))
    left = np.array([-du[1], du[0]]) / math.hypot(du[0], du[1])
    u0, u1, v0, v1 = face.ParameterRange
    box = math.hypot(u1 - u0, v1 - v0)
    side = _material_side(edge, face, uv, left * box, cache)
    if side == 0:
        raise HoleError(f"cannot tell on which side of {name} its face lies; check that"
                        " the edge bounds the face (Part > Check geometry)")
    s = face.Surface          # FreeCAD Vector arithmetic: no numpy call overhead
    su, sv = s.getDN(uv.x, uv.y, 1, 0), s.getDN(uv.x, uv.y, 0, 1)
    tangent = su * float(du[0]) + sv * float(du[1])
    hole_dir = (su * float(left[0]) + sv * float(left[1])) * float(-side)
    n = face.normalAt(uv.x, uv.y)
    return 1 if n.cross(tangent).dot(hole_dir) > 0 else -1


# -- ordering --------------------------------------------------------------------
def _union_box(pairs):
    """The bounding box of the pairs' edges (a new Base.BoundBox, from the pairs' cached
    :meth:`HolePair.edge_box`: the same boxes as ``edge.BoundBox``)."""
    box = FreeCAD.BoundBox(pairs[0].edge_box())
    for p in pairs[1:]:
        box.add(p.edge_box())
    return box


def _tolerance(pairs, box=None):
    """The end-point matching tolerance of a set of sides: VERTEX_RTOL times the
    diagonal of their edges' box (``box`` if the caller has it), at least twice the
    largest vertex tolerance."""
    box = _union_box(pairs) if box is None else box
    vtol = max(p.vertex_tolerance() for p in pairs)     # (tolerances are >= 0: the same max)
    return max(VERTEX_RTOL * box.DiagonalLength, 2.0 * vtol)


def _gap(a, b):
    """|a - b| of two 3D points given as lists (the squares summed in axis order, as
    np.linalg.norm(..., axis=-1) sums them)."""
    d0, d1, d2 = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


def _chain(pool, tol):
    """Take one closed loop out of ``pool`` (oriented HolePairs), starting at pool[0].

    Sides whose face orientation disagrees with the loop are reversed
    (``flipped``).  Returns the loop; ``pool`` keeps the unused sides.  The next
    side is the one with an end nearest to the loop's end (a reversed one pays
    half the tolerance), the first of equals in pool order, start before end;
    on plain floats (a few sides: numpy's per-call cost would dominate).
    """
    loop = [pool.pop(0)]
    start, end = loop[0].endpoints().tolist()
    ends = [p.endpoints().tolist() for p in pool]                # (start, end) per side
    penalty = 0.5 * tol
    while True:
        if _gap(end, start) <= tol:
            return loop
        best, best_d, best_flip = None, math.inf, False
        for k, (a, b) in enumerate(ends):
            d = _gap(a, end)
            if d < best_d:
                best, best_d, best_flip = k, d, False
            d = _gap(b, end) + penalty
            if d < best_d:
                best, best_d, best_flip = k, d, True
        if best is None or best_d > 1.5 * tol:
            gap = "" if best is None else f" (nearest other edge end {best_d:.3g} away)"
            raise HoleError(f"the hole is not closed: nothing starts where {loop[-1].name}"
                            f" ends, at {np.round(end, 6).tolist()}{gap}; add the missing"
                            " edges or faces, or sew the faces first")
        p = pool.pop(best)
        a, b = ends.pop(best)
        loop.append(p.reversed() if best_flip else p)
        end = a if best_flip else b


def _majority(loop, box=None):
    """Reverse the loop if most of its sides had to be flipped; record its size (the
    diagonal of its edges' box: ``box`` if the caller has it)."""
    if 2 * sum(p.flipped for p in loop) > len(loop):
        loop = [p.reversed() for p in loop[::-1]]
    size = (_union_box(loop) if box is None else box).DiagonalLength
    for p in loop:
        p.hole_size = size
    return loop


def _oriented(pairs):
    """The pairs with their :func:`edge_sense` (known from an earlier ordering, or
    computed), set in place: ``pairs`` are fresh HolePairs of :func:`_as_pairs` or
    :func:`_named_pairs` (sense None, not the caller's objects), so no copy is made."""
    cache = {}
    for p in pairs:
        sense = getattr(p, "_sense", None)
        if sense is None:
            sense = edge_sense(p.edge, p.face, p.name, cache, p.pcurve())
        p.sense = p._sense = sense
    return pairs


def order_hole(pairs):
    """Order and orient (edge, face) pairs given in any order and orientation.

    Parameters
    ----------
    pairs : sequence of (Part.Edge, Part.Face)

    Returns
    -------
    list of HolePair
        Side k ends where side k + 1 starts; counter-clockwise seen from
        outside the material (module docstring).

    Raises
    ------
    HoleError
        Empty hole, duplicate edges, an edge not on its face, an open loop,
        or pairs forming more than one loop.
    """
    pool = _oriented(_as_pairs(pairs))
    box = _union_box(pool)
    loop = _chain(pool, _tolerance(pool, box))
    if pool:
        raise HoleError(f"the edges form more than one loop ({', '.join(p.name for p in pool)}"
                        " are left over); fill one hole at a time")
    return _majority(loop, box)                   # one loop: the same edges' box


# -- finding -----------------------------------------------------------------------
def _edge_uses(face):
    """The face's edges, a seam twice (each wire walked with BRepTools_WireExplorer)."""
    out = []
    for w in face.Wires:
        try:
            out += w.OrderedEdges
        except Exception:  # noqa: BLE001 - odd wires: the plain edge list
            out += w.Edges
    return out


def free_edges(shape):
    """(edge, face) of every edge used once by exactly one face (no seams, no degenerate)."""
    count, owner = {}, {}
    for f in shape.Faces:
        for e in _edge_uses(f):
            if e.Degenerated:
                continue
            key = e.hashCode()
            count[key] = count.get(key, 0) + 1
            owner[key] = (e, f)
    return [owner[k] for k, c in count.items() if c == 1]


def find_holes(shape):
    """Every loop of free edges of a shape.

    Returns
    -------
    list of holes, each a list of HolePair (ordered, oriented); ``[]`` for a
    closed shell or solid.
    """
    if shape is None or shape.isNull():
        raise HoleError("the shape is empty; select a shape with faces")
    pool = _oriented(_named_pairs(shape, free_edges(shape)))
    if not pool:
        return []
    tol = _tolerance(pool)
    holes = []
    while pool:
        holes.append(_majority(_chain(pool, tol)))
    return holes


def _face_index(shape, name):
    n = len(shape.Faces)
    ok = isinstance(name, str) and name.startswith("Face") and name[4:].isdigit()
    if not ok or not 1 <= int(name[4:]) <= n:
        raise HoleError(f"the shape has no face {name!r} (it has Face1 .. Face{n});"
                        " give existing face names")
    return int(name[4:]) - 1


def hole_from_faces(shape, names):
    """The free-edge loop next to the named faces (the one touching most of them)."""
    if isinstance(names, str):
        names = [names]
    if not names:
        raise HoleError("no face names given; name the faces around the hole")
    faces = [shape.Faces[_face_index(shape, nm)] for nm in names]
    best, score = None, 0
    for hole in find_holes(shape):
        s = sum(any(p.face.isSame(f) for p in hole) for f in faces)
        if s > score:
            best, score = hole, s
    if best is None:
        raise HoleError(f"there is no hole (loop of free edges) next to {', '.join(names)};"
                        " select faces that border an open boundary")
    return best


def hole_from_face(shape, name):
    """The outer wire of one face with its adjacent faces as neighbours.

    Used to replace that face by a fill: the jets come from the faces around it.
    """
    face = shape.Faces[_face_index(shape, name)]
    pairs = []
    for e in face.OuterWire.Edges:
        if e.Degenerated:
            continue
        nbs = [f for f in shape.ancestorsOfType(e, Part.Face) if not f.isSame(face)]
        if not nbs:
            raise HoleError(f"an edge of {name} has no neighbouring face (a free edge or"
                            " a seam); use hole_from_faces or find_holes instead")
        pairs.append((e, nbs[0]))
    return order_hole(_named_pairs(shape, pairs))
