"""Deprecated alias of :mod:`gcsbridge.bridging.outer_loop` (renamed: the module shared its name with
:func:`gcs_bridging`); goes away in gcsbridge 0.3."""
from .._compat import retire_module
from . import outer_loop as _new

retire_module(__name__, _new, _new.gcs_bridging)
