"""GCS trajectory optimization (Marcucci et al. 2023): convex relaxation, rounding, convex restrictions.

The programs are built directly in conic form (:mod:`gcsbridge.gcs.conic`) and solved by Clarabel's API or,
for any other solver name, through CVXPY on the same matrices.

Public entry point: :func:`solve_gcs_trajopt` (the paper's Eq. (5) with the cost of Eq. (11)); reusable across
queries: :class:`GcsTrajectoryOptimizer`. The package takes a list of ``HPolyhedron`` regions and knows
nothing of IRIS or bridging.
"""

from .bezier import bernstein_basis, bezier_value, derivative_control_points
from .fixtures import simple_env_2d, synthetic_region_chain
from .preprocessing import PreprocessingResult, preprocess_edges
from .relaxation import SOURCE, TARGET, GcsConvexProgram, vertex_set_matrix
from .rounding import sample_paths, solve_convex_restrictions
from .trajectory import Trajectory
from .trajopt import (
    GcsTrajectoryOptimizer,
    GcsTrajoptOptions,
    GcsTrajoptResult,
    GcsTrajoptStatus,
    mixed_integer_solvers,
    region_edges,
    solve_gcs_trajopt,
)

__all__ = [
    "SOURCE",
    "TARGET",
    "GcsConvexProgram",
    "GcsTrajectoryOptimizer",
    "GcsTrajoptOptions",
    "GcsTrajoptResult",
    "GcsTrajoptStatus",
    "PreprocessingResult",
    "Trajectory",
    "bernstein_basis",
    "bezier_value",
    "derivative_control_points",
    "mixed_integer_solvers",
    "preprocess_edges",
    "region_edges",
    "sample_paths",
    "simple_env_2d",
    "solve_convex_restrictions",
    "solve_gcs_trajopt",
    "synthetic_region_chain",
    "vertex_set_matrix",
]
