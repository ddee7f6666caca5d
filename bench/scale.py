"""Scale study: time and memory of a fill as the hole grows.

Usage (Debian's interpreter)::

    /usr/bin/python3 bench/scale.py [--sides 3,4,6,8,12] [--ctrl 10,50,100,500]
                                    [--methods polar,coons] [--repeat 3] [--out bench/SCALE.md]

Holes are engine-level :class:`freecad_polarfill.hole.Hole` objects cut in the
elliptic paraboloid ``z = a x^2 + b y^2`` (:func:`paraboloid_hole`): n sides,
each boundary curve C and its jets D, E cubic B-splines with ``ctrl`` control
points, so the fill's input grows in both directions independently of
FreeCAD (the timing is the method's ``fill(hole)``, the engine part of
``api.fill_hole``; ``--api`` times ``api.fill_hole`` itself on holes in a
B-spline surface, jets and conversion included, metrics excluded).

Printed: one table row per (method, sides, ctrl) with the median seconds of
``--repeat`` runs and the tracemalloc peak (MiB), then the growth exponents:
least-squares slopes of log(time) and log(memory) against log(sides) (at the
largest ctrl) and against log(ctrl) (at the largest side count).  With
``--out`` the printed text is appended verbatim to that file.
"""
import argparse
import io
import os
import statistics
import sys
import time
import tracemalloc

import numpy as np
from scipy.interpolate import make_interp_spline

HERE = os.path.dirname(os.path.abspath(__file__))
if os.path.dirname(HERE) not in sys.path:
    sys.path.insert(0, os.path.dirname(HERE))

from freecad_polarfill import methods  # noqa: E402
from freecad_polarfill.hole import Hole, Side  # noqa: E402
from freecad_polarfill.nurbs.curve import Curve  # noqa: E402

#: Paraboloid coefficients (z = A x^2 + B y^2) and hole size of the synthetic holes.
PARABOLOID = (0.05, 0.02)
HOLE_RADIUS = 4.0
#: Outward bulge of each side (fraction of its chord) and the wiggle that
#: makes many control points carry real shape (small enough that every side
#: stays convex: the polar cap needs a convex loop).
BULGE, WIGGLE = 0.08, 0.0015


def _interp(t, values, degree=3):
    """Cubic interpolating B-spline through ``values`` (m, 3) at ``t`` (m,): m control points."""
    sp = make_interp_spline(t, values, k=degree)
    return Curve(degree, sp.t, sp.c)


def _plane_side(a, b, t):
    """Planar side from vertex a to b (2,), bulging outwards, with a small wiggle.

    Returns points (m, 2), unit tangents (m, 2), inward unit normals (m, 2)
    (the hole runs counter-clockwise, so inward is the tangent turned +90 deg).
    """
    chord = b - a
    out = np.array([chord[1], -chord[0]])            # right of the chord = outwards
    bump = BULGE * np.sin(np.pi * t) + WIGGLE * np.sin(6 * np.pi * t) * np.sin(np.pi * t)
    dbump = BULGE * np.pi * np.cos(np.pi * t) + WIGGLE * np.pi * (
        6 * np.cos(6 * np.pi * t) * np.sin(np.pi * t) + np.sin(6 * np.pi * t) * np.cos(np.pi * t))
    p = a + np.outer(t, chord) + np.outer(bump, out)
    d = chord + np.outer(dbump, out)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return p, d, np.c_[-d[:, 1], d[:, 0]]


def paraboloid_hole(sides, ctrl, coeffs=PARABOLOID, radius=HOLE_RADIUS):
    """An n-sided hole in ``z = a x^2 + b y^2`` with jets of ``ctrl`` control points each.

    The neighbour's transversal parameterisation is ``S(t, s) = F(p(t) + s nu(t))``
    with ``F(x, y) = (x, y, f(x, y))``, ``p`` the planar side and ``nu`` its
    inward unit normal, so (hole.py conventions) ``C = F(p)``,
    ``D = (nu, grad f . nu)``, ``E = (0, 0, nu^T Hess f nu)``.

    Parameters
    ----------
    sides : int >= 3
    ctrl : int >= 4
        Control points of every C, D and E (cubic interpolation at ``ctrl``
        uniform parameters).

    Returns
    -------
    Hole
    """
    if sides < 3 or ctrl < 4:
        raise ValueError(f"paraboloid_hole: sides={sides} (>= 3) and ctrl={ctrl} (>= 4)")
    a2, b2 = coeffs
    ang = 0.3 + 2 * np.pi * np.arange(sides) / sides
    verts = radius * np.c_[np.cos(ang), np.sin(ang)]
    t = np.linspace(0.0, 1.0, ctrl)
    out = []
    for k in range(sides):
        p, _, nu = _plane_side(verts[k], verts[(k + 1) % sides], t)
        x, y = p.T
        C = np.c_[x, y, a2 * x * x + b2 * y * y]
        D = np.c_[nu, 2 * a2 * x * nu[:, 0] + 2 * b2 * y * nu[:, 1]]
        E = np.c_[np.zeros((ctrl, 2)), 2 * a2 * nu[:, 0] ** 2 + 2 * b2 * nu[:, 1] ** 2]
        out.append(Side(_interp(t, C), _interp(t, D), _interp(t, E), name=f"side{k}",
                        exact=False))
    return Hole(out)


def measure(fn, repeat):
    """Median seconds of ``repeat`` calls and the tracemalloc peak (bytes) of one more call."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    tracemalloc.start()
    try:
        fn()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return statistics.median(times), peak


def growth_exponent(x, y):
    """Least-squares slope of log(y) against log(x) (the growth exponent), NaN if < 2 points."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0)
    if np.count_nonzero(ok) < 2 or np.ptp(x[ok]) == 0:
        return float("nan")
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def engine_runner(method, sides, ctrl):
    """A no-argument callable filling the synthetic hole with ``method`` (engine level)."""
    fill = methods.get(method)
    hole = paraboloid_hole(sides, ctrl)
    return lambda: fill(hole)


def api_runner(method, sides, ctrl):
    """A callable running ``api.fill_hole`` on an n-gon hole in a ctrl x ctrl B-spline surface."""
    for lib in ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib"):
        if os.path.isdir(lib) and lib not in sys.path:
            sys.path.append(lib)
    if HERE not in sys.path:
        sys.path.insert(0, HERE)
    import cases
    from freecad_polarfill import api
    a2, b2 = PARABOLOID
    surf = cases.grid_surface(lambda x, y: a2 * x * x + b2 * y * y, n=ctrl)
    holes = api.find_holes(cases._hole_in_surface(surf, sides, HOLE_RADIUS))
    if len(holes) != 1:
        raise RuntimeError(f"api hole sides={sides} ctrl={ctrl}: {len(holes)} holes found")
    return lambda: api.fill_hole(holes[0], method=method, samples=3)


def study(sides_list, ctrl_list, methods_list, repeat, runner=engine_runner, progress=None):
    """Rows dict(method, sides, ctrl, seconds, peak_mib, error) over the whole grid."""
    rows = []
    for method in methods_list:
        for n in sides_list:
            for m in ctrl_list:
                row = dict(method=method, sides=n, ctrl=m, seconds=None, peak_mib=None, error="")
                try:
                    sec, peak = measure(runner(method, n, m), repeat)
                    row.update(seconds=sec, peak_mib=peak / 2 ** 20)
                except Exception as exc:  # a failing size is a result, not a crash
                    row["error"] = f"{type(exc).__name__}: {str(exc)[:80]}"
                rows.append(row)
                if progress:
                    progress(row)
    return rows


def exponents(rows):
    """Growth exponents per method: time and memory vs sides and vs ctrl (dict of dicts)."""
    out = {}
    for method in dict.fromkeys(r["method"] for r in rows):
        mine = [r for r in rows if r["method"] == method and r["seconds"] is not None]
        if not mine:
            continue
        mmax, nmax = max(r["ctrl"] for r in mine), max(r["sides"] for r in mine)
        by_n = [r for r in mine if r["ctrl"] == mmax]
        by_m = [r for r in mine if r["sides"] == nmax]
        out[method] = dict(
            time_vs_sides=growth_exponent([r["sides"] for r in by_n], [r["seconds"] for r in by_n]),
            mem_vs_sides=growth_exponent([r["sides"] for r in by_n], [r["peak_mib"] for r in by_n]),
            time_vs_ctrl=growth_exponent([r["ctrl"] for r in by_m], [r["seconds"] for r in by_m]),
            mem_vs_ctrl=growth_exponent([r["ctrl"] for r in by_m], [r["peak_mib"] for r in by_m]),
            at_ctrl=mmax, at_sides=nmax)
    return out


def format_report(rows, exps, header):
    """The printed text: header, the table, the exponents (markdown)."""
    f = io.StringIO()
    f.write(header + "\n\n| method | sides | ctrl/curve | ms (median) | peak MiB | error |\n"
            "|---|---|---|---|---|---|\n")
    for r in rows:
        ms = "-" if r["seconds"] is None else f"{1e3 * r['seconds']:.1f}"
        mib = "-" if r["peak_mib"] is None else f"{r['peak_mib']:.2f}"
        f.write(f"| {r['method']} | {r['sides']} | {r['ctrl']} | {ms} | {mib} | {r['error']} |\n")
    f.write("\nGrowth exponents (log-log least-squares slopes):\n\n"
            "| method | time vs sides | memory vs sides | time vs ctrl | memory vs ctrl |\n"
            "|---|---|---|---|---|\n")
    for method, e in exps.items():
        f.write(f"| {method} | {e['time_vs_sides']:.2f} (ctrl {e['at_ctrl']}) | "
                f"{e['mem_vs_sides']:.2f} | {e['time_vs_ctrl']:.2f} (sides {e['at_sides']}) | "
                f"{e['mem_vs_ctrl']:.2f} |\n")
    return f.getvalue()


def _ints(text):
    return [int(x) for x in text.split(",") if x.strip()]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sides", default="3,4,6,8,12")
    ap.add_argument("--ctrl", default="10,50,100,500")
    ap.add_argument("--methods", default="polar,coons")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--api", action="store_true",
                    help="time api.fill_hole on holes in a ctrl x ctrl B-spline surface")
    ap.add_argument("--out", default="")
    args = ap.parse_args(argv)
    runner = api_runner if args.api else engine_runner

    def progress(r):
        state = r["error"] or f"{1e3 * r['seconds']:.1f} ms, {r['peak_mib']:.2f} MiB"
        print(f"# {r['method']} sides={r['sides']} ctrl={r['ctrl']}: {state}",
              file=sys.stderr, flush=True)

    rows = study(_ints(args.sides), _ints(args.ctrl), args.methods.split(","), args.repeat,
                 runner, progress)
    level = ("api.fill_hole on n-gon holes in a ctrl x ctrl bicubic B-spline paraboloid "
             "(jets + fill + conversion; metrics with samples=3)") if args.api else \
        "engine fill(hole) on synthetic paraboloid holes (bench/scale.py paraboloid_hole)"
    header = (f"## Scale study {time.strftime('%Y-%m-%d %H:%M')}\n\n{level}; median of "
              f"{args.repeat} runs, peak = tracemalloc peak of one further run.")
    text = format_report(rows, exponents(rows), header)
    print(text, flush=True)
    if args.out:
        with open(args.out, "a") as fh:
            fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
