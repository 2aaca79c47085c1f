"""Deprecated alias of :mod:`gcsbridge.bridging.connect` (renamed: the module shared its name with
:func:`local_rrtc`); goes away in gcsbridge 0.3."""
from .._compat import retire_module
from . import connect as _new

retire_module(__name__, _new, _new.local_rrtc)
