"""gcsbridge: a solver-agnostic reference implementation of GCS-Bridging.

GCS-Bridging repairs a disconnected map of collision-free convex regions (``A q <= b``) so that a Graph of
Convex Sets trajectory optimizer can plan from start to goal: build the overlap graph, rank cross-component
region pairs by distance, bridge each pair with a local RRT-Connect (or a straight line), and inflate new
regions along the bridge in binary-midpoint order until the two components connect.
"""

from .errors import (EmptySetError, FileFormatError, GcsBridgeError, InCollisionError, InvalidInputError,
                     MarginError, SolverError, SolverFailedError, UnboundedSetError)
from .sets import HPolyhedron, Hyperellipsoid
from .overlap import WitnessPoints, intersects, pairwise_intersections, witness_points
from .graph import CandidatePair, RegionGraph
from .regions_io import load_regions_yaml, save_regions_yaml

__version__ = "0.1.0"

__all__ = [
    "CandidatePair",
    "RegionGraph",
    "WitnessPoints",
    "intersects",
    "load_regions_yaml",
    "save_regions_yaml",
    "pairwise_intersections",
    "witness_points",
    "EmptySetError",
    "FileFormatError",
    "GcsBridgeError",
    "HPolyhedron",
    "Hyperellipsoid",
    "InCollisionError",
    "InvalidInputError",
    "MarginError",
    "SolverError",
    "SolverFailedError",
    "UnboundedSetError",
    "__version__",
]
