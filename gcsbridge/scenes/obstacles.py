"""Deprecated alias of :mod:`gcsbridge.geometry` (moved: the obstacle primitives sit below the robot,
collision and scene layers, which all build on them); goes away in gcsbridge 0.3. Import from
:mod:`gcsbridge.geometry` or :mod:`gcsbridge.scenes`."""

from .._compat import retire_module
from .. import geometry as _new

retire_module(__name__, _new)
