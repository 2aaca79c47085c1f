"""String names of region generators (for the CLI, config files and benchmark sweeps).

>>> from gcsbridge.iris.registry import available_inflators
>>> "iris_zo" in available_inflators() and "convex" in available_inflators()
True
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..errors import InvalidInputError
from . import drake_adapter
from .base import RegionInflator
from .convex import ConvexIrisOptions, ConvexObstacleIris
from .drake_adapter import DrakeInflator
from .zo import IrisZoInflator, IrisZoOptions

if TYPE_CHECKING:  # pragma: no cover
    from ..collision.base import CollisionChecker

__all__ = ["make_inflator", "available_inflators", "register_inflator"]


def _make_iris_zo(checker: CollisionChecker | None, **kw: Any) -> IrisZoInflator:
    if checker is None:
        raise InvalidInputError("make_inflator('iris_zo'): a collision checker is required")
    options = kw.pop("options", None)
    if options is None:
        options = IrisZoOptions(**kw)
    elif kw:
        raise InvalidInputError(
            f"make_inflator('iris_zo'): give options= or option fields, not both ({sorted(kw)})"
        )
    return IrisZoInflator(checker, options)


def _make_convex(checker: CollisionChecker | None, **kw: Any) -> ConvexObstacleIris:
    obstacles = kw.pop("obstacles", None)
    options = kw.pop("options", None)
    if options is None:
        options = ConvexIrisOptions(**kw)
    elif kw:
        raise InvalidInputError(
            f"make_inflator('convex'): give options= or option fields, not both ({sorted(kw)})"
        )
    if obstacles is not None:
        return ConvexObstacleIris(obstacles, options)
    if checker is None:
        raise InvalidInputError(
            "make_inflator('convex'): give obstacles= or a checker with obstacle_polytopes()"
        )
    return ConvexObstacleIris.from_checker(checker, options)


def _make_drake(kind: str) -> Callable[..., DrakeInflator]:
    def factory(checker: CollisionChecker | None, **kw: Any) -> DrakeInflator:
        return DrakeInflator(kind, checker, **kw)

    return factory


_REGISTRY: dict[str, tuple[Callable[..., RegionInflator], Callable[[], bool]]] = {
    "iris_zo": (_make_iris_zo, lambda: True),
    "convex": (_make_convex, lambda: True),
    "drake_iris_zo": (_make_drake("iris_zo"), lambda: drake_adapter.drake_available()),
    "drake_iris_np2": (_make_drake("iris_np2"), lambda: drake_adapter.drake_available()),
}
"""name -> (factory, is it available here?); the Drake entries ask :func:`drake_adapter.drake_available` at
each call (pydrake is optional)."""


def register_inflator(
    name: str, factory: Callable[..., RegionInflator], *, available: Callable[[], bool] | None = None
) -> None:
    """Register ``factory(checker, **kw) -> RegionInflator`` under ``name`` (replacing an existing entry)."""
    if not isinstance(name, str) or not name:
        raise InvalidInputError(f"register_inflator: name must be a non-empty string, got {name!r}")
    if not callable(factory):
        raise InvalidInputError("register_inflator: factory must be callable")
    _REGISTRY[name] = (factory, available or (lambda: True))


def available_inflators() -> list[str]:
    """Names :func:`make_inflator` can build here (the Drake ones only when pydrake is installed), sorted."""
    return sorted(k for k, (_, ok) in _REGISTRY.items() if ok())


def make_inflator(name: str, checker: CollisionChecker | None = None, **kw: Any) -> RegionInflator:
    """Build the region generator called ``name`` ("iris_zo", "convex", "drake_iris_zo", "drake_iris_np2", or
    a registered one) for ``checker``; ``kw`` are its options (either ``options=`` or the option fields)."""
    if name not in _REGISTRY:
        raise InvalidInputError(f"make_inflator: unknown inflator {name!r}; known: {sorted(_REGISTRY)}")
    factory, ok = _REGISTRY[name]
    if not ok():
        raise InvalidInputError(
            f"make_inflator: {name!r} is not available here (is its dependency installed?)"
        )
    return factory(checker, **kw)
