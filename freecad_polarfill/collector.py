"""Python's cyclic garbage collector paused for the duration of a fill.

A fill allocates a few thousand tracked containers (lists, tuples, small objects): the
Part conversion alone builds one list per pole (2970 on the ellipsoid's polar cap), so
the collector's young generation fills (700 allocations) four or five times during one
fill, and each collection traverses every young object still alive -- the pole lists
being built.  The fill makes no reference cycles that must be freed before it returns
(its arrays are freed by reference counting), so :func:`paused` switches the collector
off inside and back on after (only if it was on: a caller's ``gc.disable()`` is kept);
the objects allocated meanwhile are counted and collected at the next collection as
usual.  ``timeit`` pauses the collector the same way.  Measured (paired medians, 21
rounds, m9): ellipsoid polar fill 15.74 -> 15.27 ms, Coons 14.57 -> 14.39.
Standard library only.
"""
import contextlib
import gc


@contextlib.contextmanager
def paused():
    """Context manager: the cyclic collector off inside, its previous state after."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
