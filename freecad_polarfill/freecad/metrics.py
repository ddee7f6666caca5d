"""Continuity metrics of any Part faces against the neighbours of a hole.

The definitions are DESIGN.md "Quality metrics", the same as the engine's
:mod:`freecad_polarfill.analysis` (which the modules below reuse for the maths):

* **G0**: distance from each edge sample to the nearest fill *surface*, each
  fill face's surface taken over the face's parameter box (``ParameterRange``).
  Not the distance to the trimmed topological face: a ``Surface::Filling``
  face is bounded by the hole edges themselves, so that distance is zero by
  construction.
* **G1**: angle (degrees) between the fill normal and the neighbour normal, both
  oriented like ``Face.normalAt`` (so face orientation counts).  *Orientation rule*: the
  sign of each fill face's normal is decided **once per face**, by the majority
  of ``sign(n_fill . n_neighbour)`` over all hole-edge samples that fall on that
  face; the face is then compared with that one sign everywhere.  A face whose
  orientation is simply reversed (as ``Surface::Filling`` may give) is listed in
  ``reversed`` and measured normally; a patch that folds back along part of an
  edge shows angles near 180 degrees there (no ``abs`` is taken).
* **G2** (Pegna-Wolter): ``T`` the unit edge tangent, ``N`` the neighbour
  normal, ``w = N x T``; the normal curvatures of both surfaces in direction
  ``w`` (fill: ``w`` projected into its tangent plane) come from the exact
  second partials and the fundamental forms; ``g2_rel = |k_fill - k_nb| /
  max(|k_nb|, 1/size)`` with ``size`` the bounding-box diagonal of the hole
  edges.

One concept a module; this one assembles the report (:func:`continuity`) and
keeps every former name importable (``metrics.KernelFace`` ...):

* :mod:`.metrics_part` -- hole checks, edge samples, OCC point queries (fallbacks);
* :mod:`.metrics_kernel` -- :class:`KernelFace`, the exact kernel NURBS form of
  a face, for vectorised closest points and partials;
* :mod:`.metrics_edges` -- G0/G1/G2 per hole edge, orientation signs, inner edges;
* :mod:`.metrics_faces` -- minimum weight, pole spread of a polar face;
* :mod:`.metrics_truth` -- distance of the fill from the surface the hole was cut from.
"""
import numpy as np

from .. import analysis  # noqa: F401  (``metrics.analysis`` is used by callers)
from ..errors import PolarFillError
from .metrics_edges import (INNER_EDGE_RTOL, _edge_metrics, _measure_edge,  # noqa: F401
                            _measure_edges, _orientation_signs, _touches, inner_edges,
                            shared_edges)
from .metrics_faces import (POLE_RINGS, _bspline, _fold_params, face_pole_spread,  # noqa: F401
                            fold_angle, min_weight)
from .metrics_kernel import (SIGN_PROBES, START_GRID_MAX, START_GRID_MIN,  # noqa: F401
                             KernelFace, _kernel_faces, _period_box, nearest_fill)
from .metrics_part import (_as_faces, _check_hole, _clamp_uv, _name,  # noqa: F401
                           _nearest_on_face, _vec, edge_samples, face_normals, hole_size,
                           nearest_on_faces, neighbour_uv, surface_jet, surface_jet_points)
from .metrics_truth import (TRUTH_GRID, _distance_to_shape,  # noqa: F401
                            _distance_to_surface, _grid_points, _is_natural, truth_distance)

jacobian_ratio = analysis.jacobian_ratio
_nanmax = analysis.nanmax


def _edge_reports(pairs, raw, signs, size, samples, shape):
    """One report dict per hole edge: name, face, G0/G1/G2 maxima, samples, singular."""
    edges = []
    for k, ((e, f), r) in enumerate(zip(pairs, raw)):
        g0, g1, g2 = _edge_metrics(r, signs, size)
        edges.append(dict(
            name=_name(e, shape.Edges if shape is not None else None, "Edge", k),
            face=_name(f, shape.Faces if shape is not None else None, "Face", k),
            g0_max=_nanmax(g0), g1_max_deg=_nanmax(g1), g2_max_rel=_nanmax(g2),
            g2_mid80_max_rel=_nanmax(g2[r["mid"]]), samples=samples,
            singular=int(np.count_nonzero(~np.isfinite(g2)))))
    return edges


def _pole_reports(faces, kfill):
    """(per-face pole spreads {index: dict}, max over faces per ring or None)."""
    poles = {i: ps for i, ps in enumerate(face_pole_spread(f, kface=kf)
                                          for f, kf in zip(faces, kfill)) if ps}
    pole_rel = {r: max(p["spread_rel"][r] for p in poles.values()) for r in POLE_RINGS} \
        if poles else None
    return poles, pole_rel


def _fold_report(faces, kfill):
    """The largest normal turn between neighbouring samples over the faces (:func:`fold_angle`):
    ``{"deg", "face", "uv"}``, or None if no face has a kernel form."""
    best = None
    for i, (f, kf) in enumerate(zip(faces, kfill)):
        got = fold_angle(f, kface=kf)
        if got is not None and (best is None or got["fold_max_deg"] > best["deg"]):
            best = {"deg": got["fold_max_deg"], "face": i, "uv": got["fold_uv"]}
    return best


def continuity(faces, hole, samples=101, truth=None, shape=None):
    """Continuity figures of ``faces`` filling ``hole`` (DESIGN.md "Quality metrics").

    Parameters
    ----------
    faces : Part.Face, Part.Shape or list of them
        The fill (ours or ``Surface::Filling``'s), trimmed or not.
    hole : list of (Part.Edge, Part.Face)
        Each boundary edge with its neighbour face, any order.
    samples : int
        Samples per edge (>= 101 recommended; at least 3).
    truth : Part surface, face or shape, optional
        The surface the hole was cut from; gives ``truth_max``.
    shape : Part.Shape, optional
        The neighbours' shape, used only to name edges and faces ("Edge3").

    Returns
    -------
    dict
        ``g0_max``, ``g1_max_deg``, ``g2_max_rel``, ``g2_mid80_max_rel``,
        ``edges`` (per edge: name, face, g0_max, g1_max_deg, g2_max_rel,
        g2_mid80_max_rel, samples), ``size``, ``min_weight``, ``pole_spread``
        (per fill face index with a pole), ``pole_spread_rel`` (max over faces,
        per ring), ``inner_edges``, ``g0_inner_max``, ``g1_inner_max_deg``,
        ``valid``, ``reversed`` (fill faces whose normals were flipped),
        ``fold`` (the largest turn of the normal between neighbouring interior
        samples, ``{"deg", "face", "uv"}``: near 180 where a face folds),
        ``truth_max`` (None without truth), ``occ_fallbacks`` (edge samples
        measured by OCC because the kernel projection failed; a diagnostic).
    """
    faces = _as_faces(faces)
    pairs = _check_hole(hole)
    samples = int(samples)
    if samples < 3:
        raise PolarFillError(f"samples={samples} is too few; use 101 or more")
    size = hole_size(pairs)
    cache = {}
    kfill = _kernel_faces(faces, cache)
    raw = _measure_edges(pairs, kfill, samples, size, cache)
    signs = _orientation_signs(raw, len(faces))
    edges = _edge_reports(pairs, raw, signs, size, samples, shape)
    poles, pole_rel = _pole_reports(faces, kfill)
    inner = inner_edges(faces, signs, samples, size, kfill) if len(faces) > 1 else []
    return dict(
        g0_max=max(d["g0_max"] for d in edges),
        g1_max_deg=_nanmax([d["g1_max_deg"] for d in edges]),
        g2_max_rel=_nanmax([d["g2_max_rel"] for d in edges]),
        g2_mid80_max_rel=_nanmax([d["g2_mid80_max_rel"] for d in edges]),
        edges=edges, size=size, min_weight=min_weight(faces),
        pole_spread=poles, pole_spread_rel=pole_rel, inner_edges=inner,
        g0_inner_max=max((d["g0_max"] for d in inner), default=None),
        g1_inner_max_deg=max((d["g1_max_deg"] for d in inner), default=None),
        valid=all(f.isValid() for f in faces), fold=_fold_report(faces, kfill),
        reversed=[i for i, s in enumerate(signs) if s < 0],
        truth_max=truth_distance(faces, truth, kfaces=kfill, size=size)
        if truth is not None else None,
        occ_fallbacks=sum(kf.fallbacks for kf in cache.values()))
