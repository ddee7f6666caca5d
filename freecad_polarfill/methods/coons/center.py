"""Central point and normal with homogeneous weight (Yang 2006 §4, Piegl step 2).

From the side midpoints ``C_k = C_k(1/2)`` (weights ``w_k``) and the 3D
directions ``V_k`` of the cross derivatives there (eq. 6-7; for the field
``(A, 0)`` the 3D derivative is ``A / w``), scaled to
``|V_k| = (arc(C_{k-1}) + arc(C_{k+1})) / 8``:
``Q_k = C_k + V_k``, ``C~ = mean(Q_k)``, ``C`` = projection of ``C~`` onto the
least-squares plane of the ``C_k``, whose unit normal is the central normal
``N_f`` (oriented like the neighbours' normals).  The central weight is the
mean of the ``w_k``; the homogeneous normal is ``(N_f, 0)``.
"""
from dataclasses import dataclass

import numpy as np

from ...errors import FillError
from .splines import at, to3

#: Samples per side for the arc lengths of §4.
ARC_SAMPLES = 257


@dataclass
class Centre:
    """Central data.

    Attributes
    ----------
    point : ndarray (3,)
    normal : ndarray (3,)
        Unit normal of the least-squares plane of the midpoints.
    weight : float
    mids : ndarray (n, 3)
        Side midpoints ``C_k(1/2)``.
    mid_weights : ndarray (n,)
    tangents : ndarray (n, 3)
        Unit 3D cross-derivative directions at the midpoints (``T_s^u`` of §5).
    """
    point: np.ndarray
    normal: np.ndarray
    weight: float
    mids: np.ndarray
    mid_weights: np.ndarray
    tangents: np.ndarray


def arc_length(curve4, m=ARC_SAMPLES):
    """Arc length of the projection of a 4D homogeneous curve (polygon of m samples)."""
    a, b = curve4.domain
    p = curve4(np.linspace(a, b, m))
    p = p[:, :3] / p[:, 3:]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def centre(sides, project=True):
    """Central point, normal and weight of a hole (list of SideData).

    Parameters
    ----------
    sides : list of SideData
    project : bool
        True: Yang/Piegl's central point, ``C~`` projected onto the
        least-squares plane of the midpoints.  False: ``C~`` itself (not in
        the paper): on convex caps the projection pulls the centre below the
        surface the hole was cut from (a box-corner octant: by 0.18 R).

    Returns
    -------
    Centre
    """
    n = len(sides)
    cw = np.array([at(s.Cw, 0.5, 1) for s in sides])          # (n, 2, 4)
    fw = np.array([at(s.Fw, 0.5)[0] for s in sides])          # (n, 4)
    w = cw[:, 0, 3]
    mids = cw[:, 0, :3] / w[:, None]
    v = to3(cw[:, 0], fw)
    tang = v / np.linalg.norm(v, axis=1, keepdims=True)
    arcs = np.array([arc_length(s.Cw) for s in sides])
    length = (np.roll(arcs, 1) + np.roll(arcs, -1)) / 8.0
    q = mids + tang * length[:, None]
    mean = mids.mean(axis=0)
    normal = np.linalg.svd(mids - mean)[2][-1]
    side_normals = np.cross(to3(cw[:, 0], cw[:, 1]), v)
    orient = side_normals.sum(axis=0)
    if np.dot(normal, orient) < 0.0:
        normal = -normal
    if abs(np.dot(normal, orient)) < 1e-3 * np.linalg.norm(side_normals, axis=1).sum():
        raise FillError("the neighbours' normals at the side midpoints cancel out: the"
                        " hole has no consistent orientation; check the side order")
    qm = q.mean(axis=0)
    point = qm - np.dot(qm - mean, normal) * normal if project else qm
    return Centre(point, normal, float(w.mean()), mids, w, tang)
