"""The polar engine's time on a built-in case stays under a generous bound (issue #4)."""
import statistics
import time

from freecad_polarfill.blas import single_threaded
from freecad_polarfill.methods.polar.fill import fill

from polar_cases import sphere_ngon

#: About 3x the median CPU time measured for ``fill(sphere_ngon(5))`` (18.6 ms on the
#: 2-core CI machine under load, after the Taylor/banded/column-major rework; 32 ms
#: before it); CPU time, not wall time, so other processes on the machine do not count.
BOUND_SECONDS = 0.06
RUNS = 7


def test_polar_engine_time_on_sphere_5gon():
    with single_threaded():
        fill(sphere_ngon(5))                         # imports, first-call costs
        times = []
        for _ in range(RUNS):
            hole = sphere_ngon(5)                    # new jets every run: nothing is reused
            t0 = time.process_time()
            surfs, rep = fill(hole)
            times.append(time.process_time() - t0)
    assert len(surfs) == 1 and rep["min_weight"] > 0
    assert rep["fit_residuals"]["B_o"] < 1e-8
    assert statistics.median(times) < BOUND_SECONDS
