"""Deprecated alias of :mod:`gcsbridge.iris.convex` (renamed: the module shared its name with
:func:`convex_iris`); goes away in gcsbridge 0.3."""
from .._compat import retire_module
from . import convex as _new

retire_module(__name__, _new, _new.convex_iris)
