"""Deprecated alias of :mod:`gcsbridge.bridging.inflation` (renamed: the module shared its name with
:func:`binary_inflation`); goes away in gcsbridge 0.3."""
from .._compat import retire_module
from . import inflation as _new

retire_module(__name__, _new, _new.binary_inflation)
