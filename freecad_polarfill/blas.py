"""Run small dense linear algebra single-threaded.

The fill methods solve many small systems (tens to hundreds of unknowns).
A threaded BLAS (Debian's OpenBLAS starts one thread per core) spends more
on waking and syncing threads than on such solves; on a loaded 2-core
machine the Coons engine measured 107 ms with threads and 70 ms without.
:func:`single_threaded` limits BLAS to one thread for the duration of a fill
and restores the previous count afterwards, so the rest of the process
(FreeCAD, other add-ons) keeps its setting.

Uses ``threadpoolctl`` when it is installed, else OpenBLAS's own
``openblas_set_num_threads`` through ctypes; anything else is a no-op.
Standard library only (plus numpy's BLAS), so the engine may use it.
"""
import contextlib
import ctypes

_LIBS = ("libopenblas.so.0", "libblas.so.3", "libopenblas.so")
_lib = None
_NO_TPL = object()
_tpl = None


def _threadpool_limits():
    """``threadpoolctl.threadpool_limits``, or None; looked up once (a failed
    import searches sys.path again on every call: ~0.1 ms per fill)."""
    global _tpl
    if _tpl is None:
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:
            threadpool_limits = _NO_TPL
        _tpl = threadpool_limits
    return None if _tpl is _NO_TPL else _tpl


def _openblas():
    """The loaded OpenBLAS exposing ``openblas_set_num_threads``, or None."""
    global _lib
    if _lib is None:
        _lib = False
        for name in _LIBS:
            try:
                lib = ctypes.CDLL(name)
            except OSError:
                continue
            if hasattr(lib, "openblas_set_num_threads") and hasattr(lib, "openblas_get_num_threads"):
                _lib = lib
                break
    return _lib or None


@contextlib.contextmanager
def single_threaded():
    """Context manager: BLAS on one thread inside, the previous setting after."""
    threadpool_limits = _threadpool_limits()
    if threadpool_limits is not None:
        with threadpool_limits(limits=1, user_api="blas"):
            yield
        return
    lib = _openblas()
    if lib is None:
        yield
        return
    before = lib.openblas_get_num_threads()
    lib.openblas_set_num_threads(1)
    try:
        yield
    finally:
        lib.openblas_set_num_threads(before)
