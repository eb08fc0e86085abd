"""yade_ext — Luding's adhesive, plastic, hysteretic contact law as an Ip2/Law2 functor pair, a
YADE-style DEM engine loop, and an in-run toroidal averaging engine for the split-bottom ring
shear cell.

Import from your own script with the repository root on ``sys.path``::

    import sys; sys.path.insert(0, "/path/to/repo")
    import yade_ext

All quantities are SI. Errors in input raise :class:`ParameterError` (a ``ValueError``).
"""
from ._yade_ext import *  # noqa: F401,F403
from ._yade_ext import ParameterError, BlowUpError  # noqa: F401
