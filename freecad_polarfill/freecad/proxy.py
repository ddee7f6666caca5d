"""Base class of every PolarFill proxy and view provider."""


class Stateless:
    """Keeps no pickled state: a saved document stores only the object's properties.

    FreeCAD 0.20 calls ``__getstate__``/``__setstate__``; 0.21+ calls
    ``dumps``/``loads``.  Returning None keeps documents free of anything
    machine-specific, so they reopen wherever the add-on is installed.
    """

    def __getstate__(self):
        return None

    def __setstate__(self, state):
        return None

    dumps = __getstate__
    loads = __setstate__
