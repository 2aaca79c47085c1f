"""Deprecated alias of :mod:`gcsbridge.iris.zo` (renamed: the module shared its name with :func:`iris_zo`);
goes away in gcsbridge 0.3."""
from .._compat import retire_module
from . import zo as _new

retire_module(__name__, _new, _new.iris_zo)
