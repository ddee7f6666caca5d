"""Kernel vs FreeCAD: speed and agreement of surface partials up to order 2.

Run: ``/usr/bin/python3 bench/bench_kernel.py [--points N] [--full]``.

A random (seeded) rational surface of degree 5 x 5 with 12 x 12 poles and
interior double knots is built in FreeCAD (``Part.BSplineSurface``) and
converted exactly to the kernel (``convert.surface_from_part``).  At N random
parameters (default 10^5) the kernel computes the point and all partials up to
order 2 in one call (``Surface.derivatives(u, v, 2)``); FreeCAD needs one Python
call per partial (``value`` + ``getDN(u, v, k, l)`` for the 5 others; FreeCAD
0.20 has no call returning all of them).  The FreeCAD loop is timed on the
first 10^4 parameters and scaled to N unless ``--full`` is given (the output
says which).  Prints best-of-3 times, the ratio and the max relative difference
of each partial (relative to its max magnitude over the samples).
"""
import argparse
import os
import sys
import time

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

import FreeCAD  # noqa: E402
import Part  # noqa: E402

from freecad_polarfill.freecad import convert  # noqa: E402

PARTIALS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))


def make_surface(rng, degree=5, n_poles=12):
    """Random rational ``Part.BSplineSurface``: clamped, one double interior knot per direction."""
    inner = n_poles - degree - 1 - 1                     # one knot doubled
    knots = np.concatenate([[0.0], np.sort(rng.uniform(0.05, 0.95, inner)), [1.0]])
    mults = [degree + 1] + [1] * inner + [degree + 1]
    mults[1] = 2
    poles = rng.normal(size=(n_poles, n_poles, 3)) + np.stack(
        np.meshgrid(np.arange(n_poles), np.arange(n_poles), [0.0], indexing="ij"), -1)[..., 0, :]
    weights = rng.uniform(0.5, 2.0, (n_poles, n_poles))
    bs = Part.BSplineSurface()
    bs.buildFromPolesMultsKnots([[FreeCAD.Vector(*p) for p in row] for row in poles.tolist()],
                                mults, mults, knots.tolist(), knots.tolist(), False, False,
                                degree, degree, weights.tolist())
    return bs


def freecad_partials(bs, u, v):
    """The six partials from FreeCAD, shape (m, 6, 3), one Python call each."""
    out = np.empty((len(u), 6, 3))
    value, dn = bs.value, bs.getDN
    for i, (x, y) in enumerate(zip(u.tolist(), v.tolist())):
        out[i, 0] = tuple(value(x, y))
        out[i, 1] = tuple(dn(x, y, 1, 0))
        out[i, 2] = tuple(dn(x, y, 0, 1))
        out[i, 3] = tuple(dn(x, y, 2, 0))
        out[i, 4] = tuple(dn(x, y, 1, 1))
        out[i, 5] = tuple(dn(x, y, 0, 2))
    return out


def best_of(fn, runs=3):
    best, result = np.inf, None
    for _ in range(runs):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--full", action="store_true", help="time FreeCAD on all points")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(20240601)
    bs = make_surface(rng)
    surf = convert.surface_from_part(bs)
    m = args.points
    u, v = rng.uniform(0, 1, m), rng.uniform(0, 1, m)
    t_kernel, ders = best_of(lambda: surf.derivatives(u, v, 2))
    kernel = np.stack([ders[:, k, l] for k, l in PARTIALS], axis=1)
    m_fc = m if args.full else min(m, 10_000)
    t_fc, occ = best_of(lambda: freecad_partials(bs, u[:m_fc], v[:m_fc]),
                        runs=3 if m_fc <= 10_000 else 1)
    t_fc_scaled = t_fc * m / m_fc
    scale = np.linalg.norm(occ, axis=-1).max(axis=0)
    rel = np.linalg.norm(kernel[:m_fc] - occ, axis=-1).max(axis=0) / scale
    note = "measured" if m_fc == m else f"measured on {m_fc} points, scaled x{m / m_fc:g}"
    print(f"surface: degree 5x5, 12x12 poles, rational; {m} points, point + 5 partials")
    print(f"{'kernel s':>10} | {'FreeCAD s':>10} | {'ratio':>7} | (ratio = FreeCAD s / kernel s)")
    print(f"{t_kernel:10.4f} | {t_fc_scaled:10.4f} | {t_fc_scaled / t_kernel:7.2f} | {note}")
    print("max relative difference per partial (kernel vs FreeCAD):")
    for (k, l), r in zip(PARTIALS, rel):
        name = "S" if k + l == 0 else "S_" + "u" * k + "v" * l
        print(f"  {name:5}: {r:.2e}")
    print(f"max over all partials: {rel.max():.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
