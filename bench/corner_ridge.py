"""Normal turn of a polar cap across each hole corner's radial line (a ridge finder).

Usage (Debian's interpreter)::

    /usr/bin/python3 bench/corner_ridge.py [--cases ellipsoid_hole,box_corner] [--half 0.005]

A polar cap meets each hole corner at one u (its boundary ``S(u, 1)`` stops
there: ``S_u(u_c, 1) = 0``), so near the corner a whole range of u maps into a
tiny region of space.  Whatever varies across that range (the rows' third and
fourth radial terms) turns the normal there at a spatial rate far above the
rest of the cap.  ``metrics_faces.fold_angle`` samples a quarter knot span
apart and can step over such a ridge (its reading then moves with the sample
density instead of shrinking).  This script samples the ring ``v = const``
densely on ``[u_c - half, u_c + half]`` (``half`` in units of the u-period) and
prints, per ring, the largest over the corners of

* ``turn``: the total turn of the unit normal along the samples (degrees);
* ``net``: the angle between the normals at the two ends (degrees);
* ``width``: the 3D length of that stretch of the ring (model units).

A fair surface has ``turn ~= net``; ``turn >> net`` over a tiny ``width`` is a
ridge.  Corners ``u_c`` are the samples of ``S(u, 1)`` nearest to the hole's
vertices (a 20001-point search on the boundary ring).
"""
import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
for _p in (os.path.dirname(HERE), HERE):
    if _p not in sys.path:
        sys.path.insert(0, _p)

#: Rings v of the profile, samples across each corner bracket, boundary search samples.
RINGS = (0.5, 0.7, 0.9, 0.96, 0.99)
SAMPLES = 2001
SEARCH = 20001
DEFAULT_CASES = "ellipsoid_hole,box_corner,sphere_4gon,saddle_hole,bumpy_hole,cylinders_setback"


def _normal(s, u, v):
    try:
        return np.array([*s.normal(u, v)])
    except RuntimeError:           # OCC: undefined normal at a singular point
        return None


def corner_params(surface, vertices):
    """u of the boundary ring ``S(u, v1)`` nearest to each vertex (list of float)."""
    u0, u1, v0, v1 = surface.bounds()
    us = np.linspace(u0, u1, SEARCH)
    ring = np.array([[*surface.value(u, v1)] for u in us])
    return [float(us[np.argmin(np.linalg.norm(ring - np.array(p), axis=1))]) for p in vertices]


def ring_profile(surface, uc, v, half):
    """(turn, net, width) of the ring v on [uc - half, uc + half] x period (see module doc)."""
    u0, u1, _, _ = surface.bounds()
    us = uc + (u1 - u0) * np.linspace(-half, half, SAMPLES)
    pts, nrm = [], []
    for u in us:
        n = _normal(surface, u, v)
        if n is not None:
            pts.append([*surface.value(u, v)])
            nrm.append(n)
    pts, nrm = np.array(pts), np.array(nrm)
    steps = np.degrees(np.arccos(np.clip((nrm[1:] * nrm[:-1]).sum(axis=1), -1.0, 1.0)))
    net = np.degrees(np.arccos(np.clip(nrm[0] @ nrm[-1], -1.0, 1.0)))
    return float(steps.sum()), float(net), float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default=DEFAULT_CASES)
    ap.add_argument("--half", type=float, default=0.005)
    args = ap.parse_args(argv)
    sys.path.insert(0, "/usr/lib/freecad-python3/lib")
    import FreeCAD  # noqa: F401  (before Part)
    from freecad_polarfill import api
    import cases
    wanted = args.cases.split(",")
    print(f"| case | v | turn (deg) | net (deg) | width | corner |")
    print("|---|---|---|---|---|---|")
    for case in cases.all_cases():
        if case[0] not in wanted:
            continue
        hole = api.find_holes(case[1])[0]
        surface = api.fill_hole(hole, method="polar").surfaces[0]
        vertices = [[*e.Vertexes[0].Point] for e, _ in hole]
        ucs = corner_params(surface, vertices)
        for v in RINGS:
            rows = [ring_profile(surface, uc, v, args.half) + (k,) for k, uc in enumerate(ucs)]
            turn, net, width, k = max(rows)
            print(f"| {case[0]} | {v:g} | {turn:.3g} | {net:.3g} | {width:.2e} | {k} |", flush=True)


if __name__ == "__main__":
    main()
