"""The Coons engine's time on a built-in case stays under a generous bound (issue #5)."""
import statistics
import time

from freecad_polarfill.blas import single_threaded
from freecad_polarfill.methods.coons.fill import fill

from coons_cases import sphere_hole

#: 3x the median CPU time measured for ``fill(sphere_hole(5))`` (37.5 ms on the 2-core CI
#: machine under load, after the batched twist imposition); CPU time, not wall time, so
#: other processes on the machine do not count.
BOUND_SECONDS = 0.115
RUNS = 7


def test_coons_engine_time_on_sphere_5gon():
    hole = sphere_hole(5)
    with single_threaded():
        fill(hole)                                   # imports, first-call costs
        times = []
        for _ in range(RUNS):
            t0 = time.process_time()
            surfs, rep = fill(hole)
            times.append(time.process_time() - t0)
    assert len(surfs) == 5 and rep["min_weight"] > 0
    assert statistics.median(times) < BOUND_SECONDS
