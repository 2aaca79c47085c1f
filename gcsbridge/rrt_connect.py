"""Deprecated alias of :mod:`gcsbridge.rrt` (renamed: the module shared its name with :func:`rrt_connect`);
goes away in gcsbridge 0.3."""
from ._compat import retire_module
from . import rrt as _new

retire_module(__name__, _new, _new.rrt_connect)
