"""String names of region generators (for the CLI, config files and benchmark sweeps).

>>> from gcsbridge.iris.registry import available_inflators
>>> "iris_zo" in available_inflators() and "convex" in available_inflators()
True
"""

from __future__ import annotations

from typing import Any, Callable

from ..errors import InvalidInputError

__all__ = ["make_inflator", "available_inflators", "register_inflator"]


def _make_iris_zo(checker, **kw: Any):
    from .zo import IrisZoInflator, IrisZoOptions

    if checker is None:
        raise InvalidInputError("make_inflator('iris_zo'): a collision checker is required")
    options = kw.pop("options", None)
    if options is None:
        options = IrisZoOptions(**kw)
    elif kw:
        raise InvalidInputError(f"make_inflator('iris_zo'): give options= or option fields, not both ({sorted(kw)})")
    return IrisZoInflator(checker, options)


def _make_convex(checker, **kw: Any):
    from .convex import ConvexIrisOptions, ConvexObstacleIris

    obstacles = kw.pop("obstacles", None)
    options = kw.pop("options", None)
    if options is None:
        options = ConvexIrisOptions(**kw)
    elif kw:
        raise InvalidInputError(f"make_inflator('convex'): give options= or option fields, not both ({sorted(kw)})")
    if obstacles is not None:
        return ConvexObstacleIris(obstacles, options)
    if checker is None:
        raise InvalidInputError("make_inflator('convex'): give obstacles= or a checker with obstacle_polytopes()")
    return ConvexObstacleIris.from_checker(checker, options)


def _make_drake(kind: str) -> Callable[..., Any]:
    def factory(checker, **kw: Any):
        from .drake_adapter import DrakeInflator

        return DrakeInflator(kind, checker, **kw)

    return factory


_REGISTRY: dict[str, tuple[Callable[..., Any], Callable[[], bool]]] = {
    "iris_zo": (_make_iris_zo, lambda: True),
    "convex": (_make_convex, lambda: True),
    "drake_iris_zo": (_make_drake("iris_zo"), lambda: _drake()),
    "drake_iris_np2": (_make_drake("iris_np2"), lambda: _drake()),
}


def _drake() -> bool:
    from .drake_adapter import drake_available

    return drake_available()


def register_inflator(name: str, factory: Callable[..., Any], *, available: Callable[[], bool] | None = None) -> None:
    """Register ``factory(checker, **kw) -> RegionInflator`` under ``name`` (replacing an existing entry)."""
    if not isinstance(name, str) or not name:
        raise InvalidInputError(f"register_inflator: name must be a non-empty string, got {name!r}")
    if not callable(factory):
        raise InvalidInputError("register_inflator: factory must be callable")
    _REGISTRY[name] = (factory, available or (lambda: True))


def available_inflators() -> list[str]:
    """Names :func:`make_inflator` can build here (the Drake ones only when pydrake is installed), sorted."""
    return sorted(k for k, (_, ok) in _REGISTRY.items() if ok())


def make_inflator(name: str, checker=None, **kw: Any):
    """Build the region generator called ``name`` ("iris_zo", "convex", "drake_iris_zo", "drake_iris_np2", or a
    registered one) for ``checker``; ``kw`` are its options (either ``options=`` or the option fields)."""
    if name not in _REGISTRY:
        raise InvalidInputError(f"make_inflator: unknown inflator {name!r}; known: {sorted(_REGISTRY)}")
    factory, ok = _REGISTRY[name]
    if not ok():
        raise InvalidInputError(f"make_inflator: {name!r} is not available here (is its dependency installed?)")
    return factory(checker, **kw)
