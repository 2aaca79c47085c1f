"""Deprecation paths for renamed modules.

Some modules used to carry the name of the public function they define (``gcsbridge/bridging/gcs_bridging.py``
defines ``gcs_bridging``). The package re-exported the function under the same name, so the function shadowed
the module: ``import gcsbridge.bridging.gcs_bridging as m`` gave the function and ``help()`` never showed the
module's line-to-function table. Those modules now have their own names; the old module paths are kept, for
one release, as small shim files that call :func:`retire_module`.

A shim must stay *callable*: importing a submodule makes Python set it as an attribute of its package (after
the shim's body has run), which replaces the re-exported function of the same name. ``retire_module``
therefore gives the shim a module type whose ``__call__`` forwards to the function, so
``gcsbridge.bridging.gcs_bridging(...)`` keeps working whether or not someone imported the old path.
"""

from __future__ import annotations

import sys
import types
import warnings
from typing import Callable

__all__ = ["retire_module"]

REMOVAL = "0.3"


class _RetiredModule(types.ModuleType):
    """A module object that forwards calls to the function of the same name (see the module docstring)."""

    _forward_to: Callable | None = None

    def __call__(self, *args, **kwargs):
        if self._forward_to is None:
            raise TypeError(f"module {self.__name__!r} is not callable")
        return self._forward_to(*args, **kwargs)


def retire_module(old_name: str, new_module: types.ModuleType, function: Callable | None = None) -> None:
    """Turn the module ``old_name`` (the caller, a shim file) into a deprecated alias of ``new_module``.

    Warns with :class:`DeprecationWarning`, copies the public names of ``new_module`` into the shim and, when
    ``function`` is given (the public function the old module was named after), makes the shim callable as
    that function. Call it from the shim's body::
        from .._compat import retire_module
        from . import outer_loop as _new

        retire_module(__name__, _new, _new.gcs_bridging)
    """
    warnings.warn(
        f"the module {old_name} was renamed {new_module.__name__}; import from {new_module.__name__} or from "
        f"its package instead (the old path goes away in gcsbridge {REMOVAL})",
        DeprecationWarning,
        stacklevel=3,
    )
    shim = sys.modules[old_name]
    names = getattr(new_module, "__all__", None) or [n for n in vars(new_module) if not n.startswith("_")]
    for n in names:
        setattr(shim, n, getattr(new_module, n))
    shim.__all__ = list(names)
    shim.__class__ = _RetiredModule
    shim._forward_to = function
