"""Exception types of PolarFill.

Every error a user can cause is a :class:`PolarFillError` (a ``ValueError``)
whose message names the offending edge, face or argument and says what to do.
"""


class PolarFillError(ValueError):
    """Base class of every error PolarFill raises on bad input."""


class KernelError(PolarFillError):
    """Bad input to a NURBS kernel constructor or operation."""


class HoleError(PolarFillError):
    """The selection does not describe a usable hole."""


class FillError(PolarFillError):
    """A fill method could not build a surface for this hole."""
