"""What a fill promised and what its report says it did not achieve.

Each method promises figures on every edge of the hole (DESIGN.md "Quality
metrics"; issues 4, 5 and 8 give the numbers); where the input makes a promise
impossible (neighbours that are not tangent at a corner, curvatures that
disagree there, incompatible Coons twist data) the fill still succeeds and the
report says so.  :func:`unmet` turns a full report (``api.continuity`` figures
plus the method's own) into one entry per promise not met, each with a
sentence a designer can act on; an empty list means every promise holds.

Pure dict logic: no FreeCAD, no numpy (the GUI and batch runs print it too).
"""
import re

from .nurbs.tolerances import (PROMISE_FOLD_DEG, PROMISE_G0_RTOL, PROMISE_G1_POLAR_DEG,
                               PROMISE_G2_REL, PROMISE_POLE_SPREAD)

#: Ring (relative radial parameter) whose pole spread is promised.
POLE_RING = 1e-4


def targets(method, continuity, angular_tolerance=None):
    """The figures a fill promises.

    Parameters
    ----------
    method : {"polar", "coons", "piegl"}
    continuity : 1 or 2
    angular_tolerance : float, optional
        The Coons epsilon in degrees (its default 0.1 when None).

    Returns
    -------
    dict
        ``g0_rel`` (G0 / hole size), ``g1_deg``, ``g2_rel`` (None where G2 is
        not promised: the Coons methods, or continuity 1), ``pole_spread``
        (None without a pole).
    """
    polar = method == "polar"
    if polar:
        g1 = PROMISE_G1_POLAR_DEG
    else:
        g1 = 0.1 if angular_tolerance is None else float(angular_tolerance)
    return {"g0_rel": PROMISE_G0_RTOL, "g1_deg": g1,
            "g2_rel": PROMISE_G2_REL if polar and continuity == 2 else None,
            "pole_spread": PROMISE_POLE_SPREAD if polar else None}


def _entry(what, where, value, limit, text):
    return {"what": what, "where": where, "value": float(value), "limit": float(limit),
            "text": text}


def _corner_entries(corner_angles, corner_names, g1_deg):
    """Corners where the neighbours' normals differ by more than the G1 promise."""
    out = []
    for k, a in enumerate(corner_angles):
        if a > g1_deg:
            name = corner_names[k] if k < len(corner_names) else f"corner {k + 1}"
            out.append(_entry("corner", name, a, g1_deg,
                              f"the neighbours' normals differ by {a:.3g} deg at {name}: no"
                              f" surface is G1 to both there (round or fillet that corner"
                              f" first for a tangent fill)"))
    return out


def _edge_entries(edges, edge_names, size, t, blamed):
    """G0/G1/G2 promises per hole edge; ``blamed`` names the corners already reported."""
    out = []
    for k, e in enumerate(edges):
        name = edge_names[k] if k < len(edge_names) else str(e.get("name", k + 1))
        near = [c for c in blamed if re.search(rf"(?<!\w){re.escape(name)}(?!\w)", c)]
        why = f" (next to {', '.join(near)})" if near else ""
        g0, g1 = e.get("g0_max"), e.get("g1_max_deg")
        if g0 is not None and g0 > t["g0_rel"] * size:
            out.append(_entry("G0", name, g0, t["g0_rel"] * size,
                              f"gap {g0:.3g} to the neighbour along {name} (promised"
                              f" {t['g0_rel'] * size:.3g}){why}"))
        if g1 is not None and g1 > t["g1_deg"]:
            out.append(_entry("G1", name, g1, t["g1_deg"],
                              f"normals differ by {g1:.3g} deg along {name} (promised"
                              f" {t['g1_deg']:.3g}){why}"))
        g2, mid = e.get("g2_max_rel"), e.get("g2_mid80_max_rel")
        if t["g2_rel"] is not None and g2 is not None and g2 > t["g2_rel"]:
            where = "" if mid is None else f"; {mid:.3g} on its middle 80%"
            out.append(_entry("G2", name, g2, t["g2_rel"],
                              f"curvature differs by {g2:.3g} (relative) along {name}{where}"
                              f" (promised {t['g2_rel']:.3g}){why}"))
    return out


def _method_entries(report, corner_names):
    """The method's own admissions: Coons twists left unmet, polar curvature blends."""
    out = []
    for u in report.get("twist_unmet") or []:
        name = str(u.get("corner"))
        out.append(_entry("twist", name, u["deviation_deg"], u.get("limit_deg", 0.0),
                          f"Coons twist at {name}: the neighbours' normal curvatures"
                          f" disagree, so the patch corner deviates by up to"
                          f" {u['deviation_deg']:.3g} deg over a stretch of"
                          f" {u.get('stretch_length', u.get('stretch', 0.0)):.3g} next to it"))
    for c in report.get("corners") or []:
        rel = c.get("curvature_mismatch_rel", 0.0)
        if c.get("blended") and rel > PROMISE_G2_REL:
            name = "/".join(str(s) for s in c.get("sides", ())) or f"corner {c['corner'] + 1}"
            out.append(_entry("G2 corner", name, rel, PROMISE_G2_REL,
                              f"the neighbours' curvatures disagree by {rel:.3g} (relative) at"
                              f" {name}: G2 is blended over a short stretch there"))
    return out


def unmet(report, t, edge_names=(), corner_names=()):
    """Every promise of ``t`` (:func:`targets`) that ``report`` shows was not met.

    Parameters
    ----------
    report : dict
        A fill report: ``api.continuity`` figures (``size``, ``edges``,
        ``pole_spread_rel``, ``fold``, ``min_weight``, ``valid``), ``corner_angles_deg``
        and the method's figures (``twist_unmet``, ``corners``).
    t : dict
        :func:`targets`.
    edge_names : sequence of str
        Names of the report's ``edges`` entries ("Edge3"), in their order.
    corner_names : sequence of str
        ``corner_names[k]`` names corner k of ``corner_angles_deg``.

    Returns
    -------
    list of dict
        Each ``what`` ("corner", "G0", "G1", "G2", "G2 corner", "twist",
        "pole", "fold", "weight", "valid"), ``where``, ``value``, ``limit``, ``text``.
    """
    size = float(report.get("size") or 1.0)
    corners = _corner_entries(report.get("corner_angles_deg") or [], list(corner_names),
                              t["g1_deg"])
    out = corners + _edge_entries(report.get("edges") or [], list(edge_names), size, t,
                                  [c["where"] for c in corners])
    out += _method_entries(report, corner_names)
    spread = report.get("pole_spread_rel") or {}
    if t["pole_spread"] is not None and spread.get(POLE_RING, 0.0) > t["pole_spread"]:
        out.append(_entry("pole", "pole", spread[POLE_RING], t["pole_spread"],
                          f"curvature spread {spread[POLE_RING]:.3g} on the ring {POLE_RING:g}"
                          f" around the pole (promised {t['pole_spread']:.3g})"))
    fold = report.get("fold")
    if fold and fold["deg"] > PROMISE_FOLD_DEG:
        u, v = fold["uv"]
        out.append(_entry("fold", f"face {fold['face'] + 1}", fold["deg"], PROMISE_FOLD_DEG,
                          f"fill face {fold['face'] + 1} folds: its normal turns by"
                          f" {fold['deg']:.3g} deg between neighbouring samples near"
                          f" (u, v) = ({u:.4g}, {v:.4g})"))
    w = report.get("min_weight")
    if w is not None and not w > 0:
        out.append(_entry("weight", "fill", w, 0.0, f"a weight is {w:.3g} (must be > 0)"))
    if report.get("valid") is False:
        out.append(_entry("valid", "fill", 0.0, 1.0, "a fill face is not valid (Part.check)"))
    return out


def summary(entries):
    """One line per unmet promise (empty string when all are met)."""
    return "\n".join(e["text"] for e in entries)
