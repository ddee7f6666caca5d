"""Kernel speed figures (engine only, no FreeCAD).

Run: ``/usr/bin/python3 bench/bench_kernel_engine.py``.  Prints the best of 5
runs of

* ``Surface.derivatives``: 10^5 points of a degree-5 x 5 rational surface with
  12 x 12 poles, all partials up to order 2 (target < 0.5 s);
* the same with curvatures (``differential.curvatures``);
* ``product``: a degree-5 scalar times a degree-5 3D B-spline, 20 poles each.
"""
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from freecad_polarfill.nurbs import Curve, Surface, product  # noqa: E402
from freecad_polarfill.nurbs import differential  # noqa: E402


def clamped(rng, p, n):
    return np.r_[[0.0] * (p + 1), np.sort(rng.uniform(0, 1, n - p - 1)), [1.0] * (p + 1)]


def best_of(fn, runs=5):
    fn()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    rng = np.random.default_rng(0)
    s = Surface(5, 5, clamped(rng, 5, 12), clamped(rng, 5, 12),
                rng.normal(size=(12, 12, 3)), rng.uniform(0.5, 2.0, (12, 12)))
    u, v = rng.uniform(0, 1, 100_000), rng.uniform(0, 1, 100_000)
    t = best_of(lambda: s.derivatives(u, v, 2))
    print(f"Surface.derivatives  1e5 pts, deg 5 rational 12x12, n=2 : {t:.3f} s"
          f"  (target 0.5 s)")
    t = best_of(lambda: differential.curvatures(s.derivatives(u, v, 2)))
    print(f"  + curvatures (K, H)                                   : {t:.3f} s")
    a = Curve(5, clamped(rng, 5, 20), rng.normal(size=20))
    b = Curve(5, clamped(rng, 5, 20), rng.normal(size=(20, 3)))
    t = best_of(lambda: product(a, b))
    print(f"product  deg 5 scalar x deg 5 3D, 20 poles each         : {t * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
