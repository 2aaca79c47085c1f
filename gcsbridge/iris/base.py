"""The :class:`RegionInflator` protocol: anything that grows a collision-free convex region around a seed.

GCS-Bridging (Algorithm 3, ``ParallelInflation``) and the experiment harness only talk to inflators through
this protocol, so IRIS-ZO, the exact convex-obstacle IRIS, Drake's IrisZo / IrisNp2, or a user's own generator
can be swapped by passing a different object (the paper's Table I compares four generators).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .._repr import seconds
from ..errors import InvalidInputError
from ..sets import HPolyhedron
from ..typing import RngLike

__all__ = ["InflationResult", "RegionInflator", "as_inflation_result"]


@dataclasses.dataclass(frozen=True)
class InflationResult:
    """A region and how it was made.

    Attributes
    ----------
    region : HPolyhedron
        The collision-free convex region (probabilistically free for sampling-based inflators).
    seed : numpy.ndarray
        The configuration it was grown from.
    certificate : Any
        Generator-specific evidence that the region is free (e.g. IRIS-ZO's per-round statistical tests);
        ``None`` when the generator offers none.
    num_checks : int
        Collision checks spent.
    seconds : float
        Wall time.
    generator : str
        Name of the generator (for logs and tables).
    """

    region: HPolyhedron
    seed: np.ndarray
    certificate: Any = None
    num_checks: int = 0
    seconds: float = 0.0
    generator: str = ""

    def __repr__(self) -> str:
        cert = "None" if self.certificate is None else type(self.certificate).__name__
        return (f"InflationResult(generator={self.generator!r}, region={self.region!r}, certificate={cert}, "
                f"num_checks={self.num_checks}, {seconds(self.seconds)})")


@runtime_checkable
class RegionInflator(Protocol):
    """Protocol of region generators: ``inflate(seed, domain, *, rng) -> InflationResult | HPolyhedron``."""

    name: str

    def inflate(self, seed, domain: HPolyhedron, *, rng: RngLike = None) -> "InflationResult | HPolyhedron":
        """Grow a collision-free convex region inside ``domain`` around the collision-free ``seed``."""
        ...


def as_inflation_result(out, seed, generator: str = "") -> InflationResult:
    """Normalize what an inflator returned (an :class:`InflationResult` or a bare :class:`HPolyhedron`)."""
    if isinstance(out, InflationResult):
        return out
    if isinstance(out, HPolyhedron):
        return InflationResult(region=out, seed=np.asarray(seed, dtype=float), generator=generator)
    raise InvalidInputError(
        f"a RegionInflator must return an InflationResult or an HPolyhedron, got {type(out)!r}"
    )
