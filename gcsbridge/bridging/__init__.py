"""GCS-Bridging (Algorithms 1–3 of the paper): repair a disconnected map of convex regions.

* :func:`gcs_bridging` — Algorithm 1 (:mod:`gcsbridge.bridging.outer_loop`).
* :func:`local_rrtc`, :func:`direct_line`, :func:`hybrid`, :func:`validate_witness_points`,
  :func:`initial_local_margin`, :func:`local_box` — Algorithm 2 and Section III.B
  (:mod:`gcsbridge.bridging.connect`).
* :func:`binary_inflation`, :func:`binary_midpoint_order`, :func:`consecutive_batches` — Algorithm 3
  (:mod:`gcsbridge.bridging.inflation`), with parallel inflation in :mod:`gcsbridge.bridging.parallel`.
* :func:`build_initial_map` — the paper's initial-map protocol of Section IV
  (:mod:`gcsbridge.bridging.initial_map`).
"""

from .inflation import (
    BatchEvent,
    BinaryInflationOptions,
    BinaryInflationResult,
    BinaryInflationStatus,
    binary_inflation,
    binary_midpoint_order,
    consecutive_batches,
    default_domain,
    resample_path,
)
from .outer_loop import (
    STRATEGIES,
    BridgingEvent,
    BridgingStatus,
    GcsBridgingOptions,
    GcsBridgingResult,
    IterationCounts,
    PairAttempt,
    PairOutcome,
    TimeSplit,
    bridge_witness_points,
    gcs_bridging,
    verify_bridge_path,
)
from .initial_map import InitialMap, build_initial_map, sample_free_seeds
from .connect import (
    BridgeResult,
    BridgeStats,
    BridgeStatus,
    LocalRRTCOptions,
    WitnessDefect,
    WitnessStatus,
    WitnessValidation,
    dense_collision_check,
    direct_line,
    hybrid,
    initial_local_margin,
    local_box,
    local_rrtc,
    retract_witness_point,
    validate_witness_points,
)
from .parallel import (
    ExecutorLike,
    InflationOutcome,
    InflationPool,
    InflationTask,
    ParallelInflationError,
    default_num_workers,
    resolve_executor,
    run_inflation_tasks,
)

__all__ = [
    "STRATEGIES",
    "BatchEvent",
    "BinaryInflationOptions",
    "BinaryInflationResult",
    "BinaryInflationStatus",
    "BridgeResult",
    "BridgeStats",
    "BridgeStatus",
    "BridgingEvent",
    "BridgingStatus",
    "ExecutorLike",
    "GcsBridgingOptions",
    "GcsBridgingResult",
    "InflationOutcome",
    "InflationPool",
    "InflationTask",
    "InitialMap",
    "IterationCounts",
    "LocalRRTCOptions",
    "PairAttempt",
    "PairOutcome",
    "ParallelInflationError",
    "TimeSplit",
    "WitnessDefect",
    "WitnessStatus",
    "WitnessValidation",
    "binary_inflation",
    "binary_midpoint_order",
    "bridge_witness_points",
    "build_initial_map",
    "consecutive_batches",
    "default_domain",
    "default_num_workers",
    "dense_collision_check",
    "direct_line",
    "gcs_bridging",
    "hybrid",
    "initial_local_margin",
    "local_box",
    "local_rrtc",
    "resample_path",
    "resolve_executor",
    "retract_witness_point",
    "run_inflation_tasks",
    "sample_free_seeds",
    "validate_witness_points",
    "verify_bridge_path",
]
