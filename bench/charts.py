"""Benchmark pictures (PNG, matplotlib): pole curvature, edge curvature, control nets.

Usage (Debian's interpreter; needs python3-matplotlib, installed by ``make bench``)::

    /usr/bin/python3 bench/charts.py [--cases box_corner,sphere_5gon,cylinders_setback]
                                     [--out bench/img]

Pictures
--------
``pole_curvature.png``
    Gaussian curvature K on rings v = const around the pole of a polar surface,
    against the angle u, before and after the reformation of Shi 2013 §6 (the
    paper's Fig. 7): a non-G2 pole shows K varying with the direction however
    small v is; after reformation every ring is flat at the pole's K.
``edge_curvature_<case>.png``
    Along each hole edge, the normal curvature in the cross-boundary direction
    ``w = N x T`` (DESIGN.md G2 metric) of the neighbour and of each fill
    (polar, coons, Surface::Filling G1 / G2): G2 means the curves coincide.
``control_net_<case>_<method>.png``
    The control nets of the fill surfaces (3D wireframe), with the hole edges.

matplotlib is imported only here, behind :func:`pyplot`; without it the
module says so and exits 0 (the tables of ``bench/run.py`` do not need it).
"""
import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
for _p in (os.path.dirname(HERE), HERE):
    if _p not in sys.path:
        sys.path.insert(0, _p)

#: Rings (v) of the pole chart and the seed of its perturbation.
POLE_RINGS = (1e-1, 1e-2, 1e-3)
POLE_SEED = 7
#: Samples per edge of the edge-curvature chart; at most this many v-lines in a net.
EDGE_SAMPLES = 101
MAX_NET_LINES = 60
DEFAULT_CASES = ("box_corner", "sphere_5gon", "cylinders_setback")
FILL_METHODS = ("polar", "coons")
FILLING_ORDERS = ((1, "Surface::Filling G1"), (3, "Surface::Filling G2"))


def pyplot():
    """matplotlib.pyplot with the Agg backend, or None when matplotlib is missing."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    return plt


# -- 1. Gaussian curvature around the pole (Shi Fig. 7) ---------------------
def non_g2_polar(seed=POLE_SEED):
    """A G1 but not G2 polar surface: Shi §5 surface with its second ring perturbed.

    Returns
    -------
    Surface (kernel), pole at v = 0, periodic in u
    """
    from freecad_polarfill.methods.polar.construct import polar_surface
    s = polar_surface([0, 0, 0], [0, 0, 1], L=0.5, R=0.2)
    rng = np.random.default_rng(seed)
    cpw = s.cpw.copy()
    cpw[:, 2, :3] += 0.05 * rng.standard_normal((cpw.shape[0], 3))
    return s.with_cpw(cpw)


def ring_curvature(surface, rings=POLE_RINGS, m=181):
    """Gaussian curvature on rings around the pole at v = 0.

    Returns
    -------
    u : ndarray, shape (m,)
    K : ndarray, shape (len(rings), m)
    """
    from freecad_polarfill.nurbs.differential import curvatures
    a, b = surface.domain_u
    u = np.linspace(a, b, m)
    K = np.array([curvatures(surface.derivatives(u, np.full(m, v), 2))[0] for v in rings])
    return u, K


def pole_curvature_chart(plt, path, seed=POLE_SEED):
    """Write the before/after pole curvature chart; returns ptp(K) per ring before and after."""
    from freecad_polarfill.methods.polar.reform import reform_polar_g2
    before = non_g2_polar(seed)
    after, rep = reform_polar_g2(before)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    spread = {}
    for ax, surf, title in ((axes[0], before, "before reformation"),
                            (axes[1], after, f"after reformation ({rep['strategy']})")):
        u, K = ring_curvature(surf)
        ang = 360.0 * (u - u[0]) / (u[-1] - u[0])
        for v, k in zip(POLE_RINGS, K):
            ax.plot(ang, k, label=f"v = {v:g}")
        spread[title.split()[0]] = [float(np.ptp(k)) for k in K]
        ax.axhline(rep["L"] * rep["R"] - rep["M"] ** 2, color="k", lw=0.8, ls="--",
                   label="K at the pole (LR - M²)")
        ax.set_title(title)
        ax.set_xlabel("angle around the pole u (degrees)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("Gaussian curvature K")
    axes[1].legend(fontsize=8)
    fig.suptitle("Gaussian curvature on rings around the pole (Shi 2013 §6, Fig. 7)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return spread


# -- 2. cross-boundary normal curvature along each edge ---------------------
def edge_curvatures(faces, hole, samples=EDGE_SAMPLES):
    """Per-sample cross-boundary normal curvatures of a fill, same definitions as metrics.

    Uses ``freecad.metrics``' sampling (edge samples, nearest fill face,
    orientation vote) and ``analysis.normal_curvature`` in ``w = N x T``.

    Returns
    -------
    list of dict, one per hole edge: ``s`` (samples,) in [0, 1], ``k_nb`` and
    ``k_fill`` (samples,)
    """
    from freecad_polarfill import analysis
    from freecad_polarfill.freecad import metrics
    faces = metrics._as_faces(faces)
    pairs = metrics._check_hole(hole)
    size = metrics.hole_size(pairs)
    raw = [metrics._measure_edge(e, f, faces, samples, size) for e, f in pairs]
    signs = metrics._orientation_signs(raw, len(faces))
    out = []
    for r in raw:
        nf = r["n_fill"] * signs[r["idx"]][:, None]
        w = np.cross(r["n_nb"], r["tan"])
        t = r["t"]
        out.append(dict(s=(t - t[0]) / (t[-1] - t[0]),
                        k_nb=analysis.normal_curvature(r["jet_nb"], r["n_nb"], w),
                        k_fill=analysis.normal_curvature(r["jet_fill"], nf, w)))
    return out


def fills_of_case(case, methods=FILL_METHODS, orders=FILLING_ORDERS):
    """Fill one bench case with our methods and Surface::Filling.

    Returns
    -------
    hole : list of (Part.Edge, Part.Face)
    fills : dict label -> (list of Part.Face, list of Part.BSplineSurface or None)
    errors : dict label -> message
    """
    import FreeCAD
    import run as bench_run
    from freecad_polarfill import api
    doc = FreeCAD.newDocument("charts_" + case.name)
    feat = doc.addObject("Part::Feature", "Holed")
    feat.Shape = case.shape
    doc.recompute()
    hole = api.find_holes(feat.Shape)[0]
    fills, errors = {}, {}
    for m in methods:
        try:
            r = api.fill_hole(hole, method=m, samples=3)
            fills[m] = (r.faces, r.surfaces)
        except Exception as exc:  # a failed method is drawn as missing, and reported
            errors[m] = f"{type(exc).__name__}: {exc}"
    for order, label in orders:
        try:
            fills[label] = (bench_run.run_filling(doc, feat, hole, order, 1)[1], None)
        except Exception as exc:
            errors[label] = f"{type(exc).__name__}: {exc}"
    FreeCAD.closeDocument(doc.Name)
    return hole, fills, errors


def _robust_limits(k_nb, k_fills):
    """y-limits showing the neighbour and the fills, ignoring isolated spikes.

    A polar cap is singular at the hole's corners, so its curvature there
    blows up; the limits are the 2nd..98th percentiles of all curves widened
    to include the neighbour's whole range.  Returns (lo, hi, clipped).
    """
    allv = np.concatenate([np.asarray(k_nb, float)] + [np.asarray(k, float) for k in k_fills])
    allv = allv[np.isfinite(allv)]
    nb = np.asarray(k_nb, float)[np.isfinite(k_nb)]
    lo, hi = np.percentile(allv, [2, 98]) if allv.size else (-1.0, 1.0)
    lo, hi = min(lo, nb.min(initial=lo)), max(hi, nb.max(initial=hi))
    pad = 0.1 * max(hi - lo, 1e-3 * max(abs(lo), abs(hi), 1e-9))
    lo, hi = lo - pad, hi + pad
    return lo, hi, bool(((allv < lo) | (allv > hi)).any())


def edge_curvature_chart(plt, path, case_name, hole, fills):
    """One panel per edge: k_nb and each fill's k_fill against the edge parameter."""
    n = len(hole)
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    data = {label: edge_curvatures(faces, hole) for label, (faces, _) in fills.items()}
    for k in range(rows * cols):
        ax = axes.flat[k]
        if k >= n:
            ax.axis("off")
            continue
        first = next(iter(data.values()))[k]
        ax.plot(first["s"], first["k_nb"], color="k", lw=2.5, alpha=0.5, label="neighbour")
        for label, per_edge in data.items():
            ax.plot(per_edge[k]["s"], per_edge[k]["k_fill"], lw=1.2, label=label)
        lo, hi, clipped = _robust_limits(first["k_nb"], [d[k]["k_fill"] for d in data.values()])
        ax.set_ylim(lo, hi)
        ax.set_title(f"edge {k + 1}" + (" (spikes off scale)" if clipped
                                         else ""), fontsize=9)
        ax.set_xlabel("edge parameter (normalised)", fontsize=8)
        ax.set_ylabel("normal curvature k(N x T)", fontsize=8)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(f"{case_name}: cross-boundary normal curvature along each edge "
                 "(G2: fill = neighbour)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return data


# -- 3. control nets ----------------------------------------------------------
def view_from(hole, pts):
    """Elevation and azimuth (degrees) looking at the hole from outside the material.

    The direction is the normal of the least-squares plane of the edge points
    ``pts`` (m, 3), turned to the side of the neighbours' outward normal.
    """
    import FreeCAD
    n = np.linalg.svd(pts - pts.mean(0))[2][-1]
    e, f = hole[0]
    q = e.valueAt(sum(e.ParameterRange) / 2)
    nb = f.normalAt(*f.Surface.parameter(FreeCAD.Vector(q)))
    if n @ np.array([nb.x, nb.y, nb.z]) < 0:
        n = -n
    elev = np.degrees(np.arcsin(np.clip(n[2], -1, 1)))
    return 0.6 * elev + 20.0, np.degrees(np.arctan2(n[1], n[0])) + 20.0


def control_net_chart(plt, path, title, surfaces, hole):
    """3D wireframe of each Part.BSplineSurface's control net, hole edges in black."""
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, s in enumerate(surfaces):
        P = np.array([[[p.x, p.y, p.z] for p in row] for row in s.getPoles()])
        c = colours[i % len(colours)]
        step = max(1, P.shape[0] // MAX_NET_LINES)
        for j in range(P.shape[1]):               # lines along the first index
            q = P[:, j]
            q = np.vstack([q, q[:1]]) if s.isUPeriodic() else q
            ax.plot(q[:, 0], q[:, 1], q[:, 2], color=c, lw=0.6)
        for j in range(0, P.shape[0], step):      # lines along the second index
            ax.plot(P[j, :, 0], P[j, :, 1], P[j, :, 2], color=c, lw=0.4)
    for e, _ in hole:
        q = np.array([[p.x, p.y, p.z] for p in e.discretize(60)])
        ax.plot(q[:, 0], q[:, 1], q[:, 2], color="k", lw=2.0)
    pts = np.array([[p.x, p.y, p.z] for e, _ in hole for p in e.discretize(20)])
    mid, half = pts.mean(0), 0.6 * np.ptp(pts, axis=0).max()
    elev, azim = view_from(hole, pts)
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    npoles = sum(s.NbUPoles * s.NbVPoles for s in surfaces)
    ax.set_title(f"{title}: {len(surfaces)} surface(s), {npoles} control points", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# -- driver -------------------------------------------------------------------
CAPTIONS = {
    "pole_curvature": "Gaussian curvature on rings around the pole, before and after "
                      "reformation (Shi 2013 Fig. 7)",
    "edge_curvature": "cross-boundary normal curvature along each edge: neighbour, polar, "
                      "coons, Surface::Filling G1/G2",
    "control_net": "control net of the fill",
}


def link_section(paths, results_md):
    """Markdown section linking ``paths`` relative to the folder of ``results_md``."""
    base = os.path.dirname(os.path.abspath(results_md))
    lines = ["", "## Pictures", "", "Written by `bench/charts.py` in the same run.", ""]
    for p in paths:
        name = os.path.splitext(os.path.basename(p))[0]
        key = next(k for k in CAPTIONS if name.startswith(k))
        rel = os.path.relpath(os.path.abspath(p), base)
        lines.append(f"- [{name}]({rel}): {CAPTIONS[key]}"
                     + (f" ({name[len(key) + 1:]})" if name != key else ""))
    return "\n".join(lines) + "\n"


def make_charts(out_dir, case_names=DEFAULT_CASES, log=print, results_md=None):
    """Write every chart into ``out_dir``; returns the list of PNG paths (None without matplotlib).

    With ``results_md`` (an existing file, e.g. bench/RESULTS.md) a section
    linking the pictures is appended to it.
    """
    plt = pyplot()
    if plt is None:
        log("charts: matplotlib is not installed (apt-get install python3-matplotlib); "
            "no pictures")
        return None
    os.makedirs(out_dir, exist_ok=True)
    written = []
    path = os.path.join(out_dir, "pole_curvature.png")
    spread = pole_curvature_chart(plt, path)
    log(f"charts: {path} (ptp K per ring before {np.round(spread['before'], 4).tolist()}, "
        f"after {np.array(spread['after']).round(8).tolist()})")
    written.append(path)
    for lib in ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib"):
        if os.path.isdir(lib) and lib not in sys.path:
            sys.path.append(lib)
    import cases as bench_cases
    wanted = set(case_names)
    for case in bench_cases.all_cases():
        if case.name not in wanted:
            continue
        hole, fills, errors = fills_of_case(case)
        for label, msg in errors.items():
            log(f"charts: {case.name} {label} failed: {msg}")
        path = os.path.join(out_dir, f"edge_curvature_{case.name}.png")
        edge_curvature_chart(plt, path, case.name, hole, fills)
        written.append(path)
        log(f"charts: {path}")
        for m in FILL_METHODS:
            if m in fills:
                path = os.path.join(out_dir, f"control_net_{case.name}_{m}.png")
                control_net_chart(plt, path, f"{case.name}, {m}", fills[m][1], hole)
                written.append(path)
                log(f"charts: {path}")
    if results_md and os.path.isfile(results_md):
        with open(results_md, "a") as fh:
            fh.write(link_section(written, results_md))
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(DEFAULT_CASES))
    ap.add_argument("--out", default=os.path.join(HERE, "img"))
    ap.add_argument("--results", default="", help="append links to this markdown file")
    args = ap.parse_args(argv)
    make_charts(args.out, [c for c in args.cases.split(",") if c], results_md=args.results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
