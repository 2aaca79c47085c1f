"""Region inflation: the :class:`RegionInflator` protocol, IRIS-ZO, the exact convex-obstacle IRIS, Drake
adapters.

* :func:`iris_zo` / :class:`IrisZoInflator` — IRIS-ZO (Werner et al. 2024), probabilistically certified.
* :func:`convex_iris` / :class:`ConvexObstacleIris` — IRIS of Deits & Tedrake (2015) among convex obstacles.
* :class:`~gcsbridge.iris.drake_adapter.DrakeInflator` — Drake's IrisZo / IrisNp2 (optional, needs pydrake).
* :func:`make_inflator` / :func:`available_inflators` — build generators by name.
"""

from .base import InflationResult, RegionInflator, as_inflation_result
from .drake_adapter import DrakeInflator, drake_available
from .convex import ConvexIrisOptions, ConvexIrisResult, ConvexIrisStatus, ConvexObstacleIris, convex_iris
from .zo import (
    IrisZoCertificate,
    IrisZoInflator,
    IrisZoOptions,
    IrisZoResult,
    IrisZoRound,
    IrisZoStatus,
    IrisZoTimings,
    iris_zo,
    iris_zo_schedule,
    sample_count,
)
from .registry import available_inflators, make_inflator, register_inflator

__all__ = [
    "ConvexIrisOptions",
    "ConvexIrisResult",
    "ConvexIrisStatus",
    "ConvexObstacleIris",
    "DrakeInflator",
    "InflationResult",
    "IrisZoCertificate",
    "IrisZoInflator",
    "IrisZoOptions",
    "IrisZoResult",
    "IrisZoRound",
    "IrisZoStatus",
    "IrisZoTimings",
    "RegionInflator",
    "as_inflation_result",
    "available_inflators",
    "convex_iris",
    "drake_available",
    "iris_zo",
    "iris_zo_schedule",
    "make_inflator",
    "register_inflator",
    "sample_count",
]
