"""Region inflation: the :class:`RegionInflator` protocol, IRIS-ZO and other generators."""

from .base import InflationResult, RegionInflator, as_inflation_result

__all__ = ["InflationResult", "RegionInflator", "as_inflation_result"]
