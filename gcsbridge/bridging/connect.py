"""LocalRRTC bridging (Algorithm 2; Section III.A, Eq. (6)-(8)) and DirectLine bridging (Section III.B).

Two convex regions ``R_a`` and ``R_b`` in different connected components are joined by a collision-free
polyline between their closest (witness) points ``q_a`` and ``q_b``:

* :func:`validate_witness_points` -- Algorithm 2, lines 1-4, Eq. (6): check joint limits, membership of the
  original region and collision; retract a bad point towards its region's seed by ``lambda`` per repair.
* :func:`initial_local_margin` -- Algorithm 2, line 5, Eq. (7): the half margin ``rho``.
* :func:`local_box` -- Algorithm 2, line 7, Eq. (8): the axis-aligned box ``B(rho)`` inside the joint limits.
* :func:`local_rrtc` -- Algorithm 2: RRT-Connect inside ``B(2^k rho)`` for ``k = 0..N_maxiter-1`` with
  ``N_restart`` independent restarts each, and a dense collision check of the path before it is returned.
* :func:`direct_line` -- Section III.B: the straight witness segment, accepted if densely collision-free.
* :func:`hybrid` -- DirectLine first, then LocalRRTC (Algorithm 1, line 10, second variant).

Algorithm 2 line by line (numbered as the paper's ``algorithmic`` environment prints them, ``end if`` /
``end for`` included, so that ValidateWitnessPoints is lines 1-4 as the paper's text says):

* line 1, ``(q_a, q_b) <- ValidateWitnessPoints(q_a, q_b, R_a, R_b)``: :func:`validate_witness_points` (Eq. 6,
  :func:`retract_witness_point`);
* lines 2-4, ``if q_a = {} or q_b = {}: return {}``: :func:`local_rrtc` returns ``WITNESS_INVALID``;
* line 5, ``rho <- InitialLocalMargin(q_a, q_b, Q_min, Q_max)``: :func:`initial_local_margin` (Eq. 7), called
  by :func:`_search_local_boxes`;
* line 6, ``for k = 0 .. N_maxiter - 1``: the outer loop of :func:`_search_local_boxes`;
* line 7, ``B_k <- B(2^k rho)``: :func:`_box_k`, i.e. :func:`local_box` (Eq. 8);
* line 8, ``for r = 1 .. N_restart``: the inner loop of :func:`_search_local_boxes` (loop index ``restart``);
* line 9, ``P <- RRTConnect(q_a, q_b, B_k)``: :func:`gcsbridge.rrt.rrt_connect` inside ``B_k``;
* line 10, ``P != {} and DenseCollisionCheck(P)``: :func:`_path_accepted`, i.e. :func:`dense_collision_check`;
* line 11, ``return P``: ``SUCCESS`` from :func:`_search_local_boxes`;
* lines 12-14, ``end if`` / ``end for`` / ``end for``: ``NOT_FOUND`` after both loops.

Counters, times and the pieces of the result are kept by a :class:`_Record` outside the loops.
"""

from __future__ import annotations

import dataclasses
import enum
import warnings
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from .. import _repr
from .._timing import StageClock
from .._validation import check_instance, check_options_fields, check_scalar
from ..collision.base import num_checks
from ..errors import InvalidInputError
from ..rrt import (
    RRTConnectOptions,
    RRTConnectResult,
    as_box,
    check_inside,
    rrt_connect,
    subdivide_path,
)
from ..typing import RngLike, as_config, as_rng

if TYPE_CHECKING:  # pragma: no cover
    from ..collision.base import CollisionChecker
    from ..sets import HPolyhedron

_LIMITS = "the joint limits [Q_min, Q_max]"

__all__ = [
    "BridgeResult",
    "BridgeStats",
    "BridgeStatus",
    "LocalRRTCOptions",
    "WitnessDefect",
    "WitnessStatus",
    "WitnessValidation",
    "dense_collision_check",
    "direct_line",
    "hybrid",
    "initial_local_margin",
    "local_box",
    "local_rrtc",
    "retract_witness_point",
    "validate_witness_points",
]


# ------------------------------------------------------------------------------------------------------------
# Options, statuses, results
# ------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, kw_only=True)
class LocalRRTCOptions:
    """Options of :func:`local_rrtc`, :func:`hybrid` and :func:`validate_witness_points`.

    Parameters
    ----------
    n_maxiter : int
        ``N_maxiter`` of Algorithm 2: number of margin levels ``k = 0..N_maxiter-1`` (box ``B(2^k rho)``),
        ``>= 1``.
    n_restart : int
        ``N_restart`` of Algorithm 2: RRT-Connect runs per level, each with its own random stream, ``>= 1``.
    rrt : RRTConnectOptions
        Options of each RRT-Connect run (step ``range``, budgets, edge ``resolution``, shortcutting). Default:
        2000 iterations, 10 s, and batched rounds of 8 targets (``batch_size=8``, one checker call per round,
        in the spirit of the paper's parallel pRRTC); ``docs/algorithms/local_rrtc.md`` has the measured
        comparison with classic rounds (``gcsbridge bench rrtc``).
    witness_step : float
        ``lambda`` of Eq. (6): retraction distance per repair, configuration units, ``> 0``.
    max_witness_repairs : int
        Repairs allowed per witness point, ``>= 0`` (0: no repair, only validation).
    region_tolerance : float
        Slack of the membership test ``A q <= b + tol`` of the original region (witness points of a QP lie on
        the boundary up to solver accuracy), ``>= 0``.
    dense_step : float or None
        Spacing (configuration units) of the dense collision check of the returned path (Algorithm 2, line 10)
        and of DirectLine; ``None``: half of the RRT edge-check resolution (``rrt.resolution`` or the
        checker's).
    waypoint_spacing : float or None
        If set, the returned path is subdivided so consecutive waypoints are at most this far apart
        (configuration units); useful for Algorithm 3's path-index midpoints. ``None``: the planner's
        vertices.
    """

    n_maxiter: int = 4
    n_restart: int = 3
    rrt: RRTConnectOptions = dataclasses.field(
        default_factory=lambda: RRTConnectOptions(max_iterations=2000, max_seconds=10.0, batch_size=8)
    )
    witness_step: float = 0.01
    max_witness_repairs: int = 20
    region_tolerance: float = 1e-6
    dense_step: float | None = None
    waypoint_spacing: float | None = None

    def __post_init__(self) -> None:
        check_options_fields(self, n_maxiter=dict(kind=int, min_val=1), n_restart=dict(kind=int, min_val=1))
        check_instance(self.rrt, "LocalRRTCOptions.rrt", RRTConnectOptions)
        check_options_fields(
            self,
            witness_step=dict(min_val=0, include_min=False),
            max_witness_repairs=dict(kind=int, min_val=0),
            region_tolerance=dict(min_val=0),
            dense_step=dict(min_val=0, include_min=False, optional=True),
            waypoint_spacing=dict(min_val=0, include_min=False, optional=True),
        )


def _deprecated(old: str, new: str) -> None:
    warnings.warn(f"{old} is deprecated, use {new} (goes away in gcsbridge 0.3)", DeprecationWarning,
                  stacklevel=3)


class WitnessDefect(enum.Enum):
    """Why a witness point is not (yet) valid (the first failing test, in the order of Section III.A)."""

    NONE = "none"
    OUTSIDE_LIMITS = "outside_limits"
    OUTSIDE_REGION = "outside_region"
    IN_COLLISION = "in_collision"


class WitnessStatus(enum.Enum):
    """Outcome of :func:`validate_witness_points` (Algorithm 2, lines 1-4)."""

    VALID = "valid"
    """Both points passed as given."""
    REPAIRED = "repaired"
    """At least one point was retracted (Eq. (6)); both now pass."""
    FAILED_A = "failed_a"
    """``q_a`` could not be made valid within the repair budget (line 2: ``q_a = empty``)."""
    FAILED_B = "failed_b"
    """``q_b`` could not be made valid within the repair budget."""
    FAILED_BOTH = "failed_both"
    """Neither could."""

    @property
    def success(self) -> bool:
        """``VALID`` or ``REPAIRED``: both points may be used."""
        return self in (WitnessStatus.VALID, WitnessStatus.REPAIRED)

    @property
    def ok(self) -> bool:
        """Deprecated alias of :attr:`success`."""
        _deprecated("WitnessStatus.ok", "WitnessStatus.success")
        return self.success


@dataclasses.dataclass(frozen=True)
class WitnessValidation:
    """Result of :func:`validate_witness_points`.

    Attributes
    ----------
    status : WitnessStatus
    q_a, q_b : numpy.ndarray, shape (dim,), or None
        The validated (possibly retracted) points; ``None`` for a point that failed.
    defect_a, defect_b : WitnessDefect
        ``NONE`` for a valid point, else the defect of its last candidate.
    repairs_a, repairs_b : int
        Retraction steps applied (Eq. (6)).
    checks : int
        Configurations collision-checked.
    """

    status: WitnessStatus
    q_a: np.ndarray | None
    q_b: np.ndarray | None
    defect_a: WitnessDefect
    defect_b: WitnessDefect
    repairs_a: int
    repairs_b: int
    checks: int

    __repr__ = _repr.dataclass_repr

    @property
    def success(self) -> bool:
        """Both points valid (``status`` is ``VALID`` or ``REPAIRED``)."""
        return self.status.success

    @property
    def ok(self) -> bool:
        """Deprecated alias of :attr:`success`."""
        _deprecated("WitnessValidation.ok", "WitnessValidation.success")
        return self.success


class BridgeStatus(enum.Enum):
    """Outcome of :func:`local_rrtc`, :func:`direct_line` and :func:`hybrid`."""

    SUCCESS = "success"
    """``path`` is a densely checked collision-free polyline from ``q_a`` to ``q_b``."""
    WITNESS_INVALID = "witness_invalid"
    """Algorithm 2, lines 2-3: a witness point could not be validated/repaired; no planning was done."""
    SEGMENT_IN_COLLISION = "segment_in_collision"
    """DirectLine only: the straight segment (or an endpoint) collides."""
    NOT_FOUND = "not_found"
    """LocalRRTC: every level and restart failed (RRT budget exhausted or dense check rejected the path)."""


@dataclasses.dataclass(frozen=True)
class BridgeStats:
    """Counters of one bridging call.

    Attributes
    ----------
    rrt_iterations : int
        RRT-Connect iterations summed over all runs.
    rrt_calls : int
        RRT-Connect runs (``<= N_maxiter * N_restart``).
    checks : int
        Configurations collision-checked in total (delta of ``checker.num_checks``).
    seconds : float
        Wall-clock time of the call.
    margin_level : int
        ``k`` of the last box ``B(2^k rho)`` tried (the successful one on success); ``-1`` if none was tried.
    restart : int
        ``r`` (1-based) of the last RRT-Connect run at that level; ``0`` if none.
    dense_rejections : int
        RRT paths rejected by the dense collision check (Algorithm 2, line 10).
    witness_repairs : tuple of int
        Retraction steps applied to ``(q_a, q_b)``.
    """

    rrt_iterations: int = 0
    rrt_calls: int = 0
    checks: int = 0
    seconds: float = 0.0
    margin_level: int = -1
    restart: int = 0
    dense_rejections: int = 0
    witness_repairs: tuple[int, int] = (0, 0)

    def __repr__(self) -> str:
        return (f"BridgeStats(rrt_calls={self.rrt_calls}, rrt_iterations={self.rrt_iterations}, "
                f"checks={self.checks}, margin_level={self.margin_level}, restart={self.restart}, "
                f"dense_rejections={self.dense_rejections}"
                f", witness_repairs={self.witness_repairs}, {_repr.seconds(self.seconds)})")


@dataclasses.dataclass(frozen=True)
class BridgeResult:
    """Result of :func:`local_rrtc`, :func:`direct_line` or :func:`hybrid`.

    Attributes
    ----------
    status : BridgeStatus
    path : numpy.ndarray, shape (k, dim), or None
        ``k >= 2``; from the validated ``q_a`` to the validated ``q_b`` (equal to the inputs unless a witness
        point was retracted), every segment densely collision-free; ``None`` unless ``status`` is ``SUCCESS``.
    method : str
        ``"direct_line"`` or ``"rrtc"`` (LocalRRTC): the method that produced the result, named as the
        strategies of :func:`~gcsbridge.bridging.gcs_bridging` (for :func:`hybrid`, the one that succeeded or,
        on failure, ``"rrtc"``, the last tried).
    stats : BridgeStats
    witness : WitnessValidation or None
        Witness validation (``None`` for a bare :func:`direct_line`).
    box : tuple of numpy.ndarray or None
        ``(lo, hi)`` of the last local box ``B_k`` used by LocalRRTC.
    margin : numpy.ndarray or None
        The initial half margin ``rho`` of Eq. (7) (``rho`` is a deprecated alias of this attribute).
    rrt : RRTConnectResult or None
        The last RRT-Connect run (its trees are useful for figures).
    """

    status: BridgeStatus
    path: np.ndarray | None
    method: str
    stats: BridgeStats
    witness: WitnessValidation | None = None
    box: tuple[np.ndarray, np.ndarray] | None = None
    margin: np.ndarray | None = None
    rrt: RRTConnectResult | None = None

    @property
    def rho(self) -> np.ndarray | None:
        """Deprecated alias of :attr:`margin`."""
        _deprecated("BridgeResult.rho", "BridgeResult.margin")
        return self.margin

    @property
    def success(self) -> bool:
        """``status is BridgeStatus.SUCCESS``."""
        return self.status is BridgeStatus.SUCCESS

    def __repr__(self) -> str:
        path = "None" if self.path is None else f"{len(self.path)} points"
        return (f"BridgeResult(status={self.status.name}, method={self.method!r}, path={path}, "
                f"rrt_calls={self.stats.rrt_calls}, checks={self.stats.checks}, "
                f"{_repr.seconds(self.stats.seconds)})")

    def summary(self) -> str:
        """A few lines: status, method, path length, counters."""
        lines = [f"bridge ({self.method}): {self.status.name}",
                 f"  path: {'none' if self.path is None else f'{len(self.path)} points'}",
                 f"  {self.stats!r}"]
        if self.witness is not None:
            lines.append(f"  witness points: {self.witness.status.name}, repairs {self.witness.repairs_a}/"
                         f"{self.witness.repairs_b}")
        return "\n".join(lines)

    def plot(self, ax=None, *, dims=(0, 1)):
        """Draw the bridge path (2-D/3-D: in configuration space; higher: joint values along the path)."""
        from ..viz import plots

        if self.path is None:
            raise ValueError("BridgeResult.plot: no path to draw (status " + self.status.name + ")")
        if self.path.shape[1] <= 3:
            return plots.plot_bridge(ax, path=self.path, dims=dims, three_d=self.path.shape[1] == 3)
        return plots.plot_joint_trajectory(self.path, ax)


# ------------------------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------------------------
def _checker_dim(checker: "CollisionChecker") -> int:
    try:
        return int(checker.dim)
    except (AttributeError, TypeError) as exc:
        raise InvalidInputError(f"checker must expose an integer 'dim', got {type(checker)!r}") from exc


def _region_dim_check(region: Any, dim: int, name: str) -> None:
    n = getattr(region, "ambient_dimension", None)
    if n is None or not hasattr(region, "contains"):
        raise InvalidInputError(f"{name} must be an HPolyhedron, got {type(region)!r}")
    if int(n) != dim:
        raise InvalidInputError(f"{name} has dimension {n}, the checker has dimension {dim}")


def _seed_of(region: "HPolyhedron", s, dim: int, name: str) -> np.ndarray:
    """The region's seed, or its Chebyshev centre when no seed is given."""
    if s is None:
        center, _ = region.chebyshev_center()
        return np.asarray(center, dtype=float)
    return as_config(s, dim=dim, name=name)


def dense_collision_check(path: np.ndarray, checker: "CollisionChecker", step: float) -> bool:
    """``DenseCollisionCheck(P)`` of Algorithm 2, line 10: every segment of ``path`` free at spacing ``step``.

    One batched ``checker.edges_free`` call over all segments.

    Parameters
    ----------
    path : numpy.ndarray, shape (k, dim), ``k >= 1``
    checker : CollisionChecker
    step : float
        Spacing of the interpolation points, configuration units, ``> 0``.
    """
    check_scalar(step, "dense_collision_check: step", min_val=0, include_min=False)
    path = np.asarray(path, dtype=float)
    if path.shape[0] == 1:
        return bool(np.asarray(checker.are_free(path), dtype=bool)[0])
    return bool(np.all(checker.edges_free(path[:-1], path[1:], step)))


# ------------------------------------------------------------------------------------------------------------
# Algorithm 2, lines 1-4: ValidateWitnessPoints (Eq. 6)
# ------------------------------------------------------------------------------------------------------------
def retract_witness_point(q: np.ndarray, s: np.ndarray, lam: float) -> np.ndarray:
    """Eq. (6): ``q* = q + lambda (s_i - q) / ||s_i - q||_2`` -- move ``q`` a distance ``lambda`` towards the
    seed.

    The step is capped at the seed (``q* = s_i`` when ``||s_i - q|| <= lambda``) so the retraction never
    overshoots it; by convexity ``q*`` then stays on the segment ``[q, s_i]``.

    Parameters
    ----------
    q, s : numpy.ndarray, shape (dim,)
        Witness point and the seed ``s_i`` of its region ``R_i``.
    lam : float
        ``lambda``, configuration units, ``> 0``.
    """
    d = s - q
    n = float(np.linalg.norm(d))
    if n <= lam:
        return s.copy()
    return q + lam * d / n


def _point_defect(q, region, lower, upper, tol: float) -> WitnessDefect:
    """The first failing test of Section III.A that needs no checker call: joint limits, then region
    membership."""
    if np.any(q < lower - 1e-12) or np.any(q > upper + 1e-12):
        return WitnessDefect.OUTSIDE_LIMITS
    if not region.contains(q, tol=tol):
        return WitnessDefect.OUTSIDE_REGION
    return WitnessDefect.NONE


def _validate_one(q, region, s, checker: "CollisionChecker", lower, upper,
                  options: LocalRRTCOptions) -> tuple[np.ndarray | None, WitnessDefect, int]:
    """Check ``q``; while it fails, retract it towards ``s`` (Eq. (6)), at most ``max_witness_repairs``
    times."""
    repairs = 0
    while True:
        defect = _point_defect(q, region, lower, upper, options.region_tolerance)
        if defect is WitnessDefect.NONE:
            free = bool(np.asarray(checker.are_free(q[None, :]), dtype=bool)[0])
            if free:
                return q, WitnessDefect.NONE, repairs
            defect = WitnessDefect.IN_COLLISION
        if repairs >= options.max_witness_repairs or np.array_equal(q, s):
            return None, defect, repairs
        q = retract_witness_point(q, s, options.witness_step)
        repairs += 1


def _witness_status(q_a, q_b, repairs_a: int, repairs_b: int) -> WitnessStatus:
    """Algorithm 2, line 2: which point is ``{}`` (``None``), else whether a retraction (Eq. (6)) was
    needed."""
    if q_a is None and q_b is None:
        return WitnessStatus.FAILED_BOTH
    if q_a is None:
        return WitnessStatus.FAILED_A
    if q_b is None:
        return WitnessStatus.FAILED_B
    return WitnessStatus.REPAIRED if repairs_a or repairs_b else WitnessStatus.VALID


def validate_witness_points(
    q_a,
    q_b,
    R_a: "HPolyhedron",
    R_b: "HPolyhedron",
    s_a,
    s_b,
    checker: "CollisionChecker",
    *,
    options: LocalRRTCOptions | None = None,
    lower=None,
    upper=None,
) -> WitnessValidation:
    """``ValidateWitnessPoints(q_a, q_b, R_a, R_b)`` -- Algorithm 2, lines 1-4; Eq. (6).

    Each witness point must (in this order) lie within the joint limits ``[Q_min, Q_max]``, lie in its
    original region (``A q <= b + region_tolerance``) and be collision-free. A point that fails any test is
    retracted towards its region's seed ``s_i`` by ``lambda = witness_step`` (Eq. (6)) and rechecked, at most
    ``max_witness_repairs`` times; since ``s_i`` is in ``R_i`` and the region is convex, each candidate stays
    on the segment ``[q, s_i]``. Points that pass are returned unchanged.

    Parameters
    ----------
    q_a, q_b : array_like, shape (dim,)
        Witness points (closest pair of ``R_a`` and ``R_b``).
    R_a, R_b : HPolyhedron
        Their regions.
    s_a, s_b : array_like, shape (dim,), or None
        The regions' seeds; ``None``: the region's Chebyshev centre (one LP).
    checker : CollisionChecker
    options : LocalRRTCOptions, optional
        ``witness_step`` (lambda), ``max_witness_repairs``, ``region_tolerance``.
    lower, upper : array_like, optional
        Joint limits ``Q_min, Q_max``; default ``checker.lower, checker.upper``.

    Returns
    -------
    WitnessValidation
        ``status`` VALID / REPAIRED with both points, or FAILED_A / FAILED_B / FAILED_BOTH (Algorithm 2, line
        2).

    Raises
    ------
    InvalidInputError
        Wrong dimension or NaN / inf in a point, seed or limit; a region of the wrong dimension.
    """
    options = LocalRRTCOptions() if options is None else options
    dim = _checker_dim(checker)
    q_a = as_config(q_a, dim=dim, name="q_a").copy()
    q_b = as_config(q_b, dim=dim, name="q_b").copy()
    region_a, region_b = R_a, R_b
    _region_dim_check(region_a, dim, "R_a")
    _region_dim_check(region_b, dim, "R_b")
    lower, upper = _joint_limits(checker, lower, upper, dim)
    s_a = _seed_of(region_a, s_a, dim, "s_a")
    s_b = _seed_of(region_b, s_b, dim, "s_b")
    c0 = num_checks(checker)
    q_a, defect_a, repairs_a = _validate_one(q_a, region_a, s_a, checker, lower, upper, options)
    q_b, defect_b, repairs_b = _validate_one(q_b, region_b, s_b, checker, lower, upper, options)
    for q in (q_a, q_b):
        if q is not None:
            q.setflags(write=False)
    status = _witness_status(q_a, q_b, repairs_a, repairs_b)
    return WitnessValidation(status, q_a, q_b, defect_a, defect_b, repairs_a, repairs_b,
                             num_checks(checker) - c0)


# ------------------------------------------------------------------------------------------------------------
# Eq. (7), Eq. (8)
# ------------------------------------------------------------------------------------------------------------
def _endpoints_in_limits(q_a, q_b, lower, upper):
    """``q_a``, ``q_b`` and the joint limits, checked: same dimension, finite, both points inside the
    limits."""
    q_a = as_config(q_a, name="q_a")
    dim = q_a.shape[0]
    q_b = as_config(q_b, dim=dim, name="q_b")
    lower, upper = as_box(lower, upper, dim)
    check_inside(q_a, lower, upper, "q_a", what=_LIMITS)
    check_inside(q_b, lower, upper, "q_b", what=_LIMITS)
    return q_a, q_b, lower, upper


def initial_local_margin(q_a, q_b, lower, upper) -> np.ndarray:
    """``InitialLocalMargin(q_a, q_b, Q_min, Q_max)`` -- Algorithm 2, line 5; Eq. (7).

    ``rho_l = min(0.1 Q_l, max(d_ab, 0.5 |q_a,l - q_b,l|, 0.005 Q_l))`` with ``d_ab = ||q_a - q_b||_2`` and
    ``Q_l = |Q_max,l - Q_min,l|`` (the joint range of axis ``l``).

    Parameters
    ----------
    q_a, q_b : array_like, shape (dim,)
        Endpoints of the bridge, inside the joint limits.
    lower, upper : array_like, shape (dim,)
        Joint limits ``Q_min``, ``Q_max`` (configuration units).

    Returns
    -------
    rho : numpy.ndarray, shape (dim,)
        Half local margin per axis, configuration units, ``0 <= rho_l <= 0.1 Q_l``.

    Raises
    ------
    InvalidInputError
        Shapes differ, NaN / inf, ``lower > upper``, or a point outside the limits.

    Examples
    --------
    >>> initial_local_margin([0.0, 0.0], [0.3, 0.4], [-1.0, -1.0], [1.0, 1.0]).tolist()
    [0.2, 0.2]
    """
    q_a, q_b, lower, upper = _endpoints_in_limits(q_a, q_b, lower, upper)
    joint_range = np.abs(upper - lower)  # Q_l
    d_ab = float(np.linalg.norm(q_a - q_b))
    inner = np.maximum(np.maximum(d_ab, 0.5 * np.abs(q_a - q_b)), 0.005 * joint_range)
    return np.minimum(0.1 * joint_range, inner)


def local_box(q_a, q_b, rho, lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """The local region ``B(rho)`` -- Algorithm 2, line 7; Eq. (8).

    ``B(rho) = prod_l [max(Q_min,l, min(q_a,l, q_b,l) - rho_l), min(Q_max,l, max(q_a,l, q_b,l) + rho_l)]``.

    Parameters
    ----------
    q_a, q_b : array_like, shape (dim,)
        Endpoints, inside the joint limits.
    rho : float or array_like, shape (dim,)
        Half margin per axis (e.g. ``2**k * initial_local_margin(...)``), configuration units, ``>= 0`` and
        not all zero.
    lower, upper : array_like, shape (dim,)
        Joint limits ``Q_min``, ``Q_max``.

    Returns
    -------
    lo, hi : numpy.ndarray, shape (dim,)
        ``Q_min <= lo <= min(q_a, q_b)`` and ``max(q_a, q_b) <= hi <= Q_max``.

    Raises
    ------
    InvalidInputError
        Shapes, NaN / inf, a negative or all-zero ``rho``, points outside the limits.

    Examples
    --------
    >>> lo, hi = local_box([0.0, 0.0], [0.3, 0.4], 0.2, [-1.0, -1.0], [1.0, 0.5])
    >>> lo.tolist(), hi.tolist()
    ([-0.2, -0.2], [0.5, 0.5])
    """
    q_a, q_b, lower, upper = _endpoints_in_limits(q_a, q_b, lower, upper)
    margin = np.asarray(rho, dtype=float)
    if margin.ndim == 0:
        margin = np.full(q_a.shape[0], float(margin))
    margin = as_config(margin, dim=q_a.shape[0], name="rho")
    if np.any(margin < 0) or not np.any(margin > 0):
        raise InvalidInputError(f"local_box: the margin rho must be >= 0 on every axis and positive on one, "
                                f"got {margin}")
    lo = np.maximum(lower, np.minimum(q_a, q_b) - margin)
    hi = np.minimum(upper, np.maximum(q_a, q_b) + margin)
    return lo, hi


# ------------------------------------------------------------------------------------------------------------
# Bookkeeping (outside the algorithm's loops)
# ------------------------------------------------------------------------------------------------------------
def _joint_limits(checker: "CollisionChecker", lower, upper, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """``q_min, q_max``: the given joint limits, or the checker's."""
    return as_box(checker.lower if lower is None else lower, checker.upper if upper is None else upper, dim)


def _finish_path(path: np.ndarray, waypoint_spacing: float | None) -> np.ndarray:
    """The returned path: subdivided to ``waypoint_spacing`` if asked, contiguous and read-only."""
    if waypoint_spacing is not None:
        path = subdivide_path(path, waypoint_spacing)
    path = np.ascontiguousarray(path, dtype=float)
    path.setflags(write=False)
    return path


class _Record:
    """Counters, times and the pieces of one bridging call's :class:`BridgeResult`, kept outside the loops."""

    def __init__(self, checker: "CollisionChecker") -> None:
        self.clock = StageClock()
        self.checker = checker
        self.checks0 = num_checks(checker)
        self.rrt_iterations = self.num_rrt_calls = self.dense_rejections = 0
        self.k, self.restart = -1, 0
        self.witness: WitnessValidation | None = None
        self.margin: np.ndarray | None = None
        self.box: tuple[np.ndarray, np.ndarray] | None = None
        self.rrt: RRTConnectResult | None = None

    def start_checks(self) -> None:
        """Count checks from here (after the inputs are validated)."""
        self.checks0 = num_checks(self.checker)

    def rrt_run(self, rrt: RRTConnectResult, k: int, restart: int, accepted: bool) -> None:
        """One RRT-Connect run in ``B_k`` (Algorithm 2, lines 9-10) and whether its path was accepted."""
        self.rrt = rrt
        self.num_rrt_calls += 1
        self.rrt_iterations += rrt.stats.iterations
        self.k, self.restart = k, restart
        if rrt.success and not accepted:
            self.dense_rejections += 1

    def result(self, status: BridgeStatus, path: np.ndarray | None = None, method: str = "rrtc",
               waypoint_spacing: float | None = None) -> BridgeResult:
        w = self.witness
        stats = BridgeStats(
            rrt_iterations=self.rrt_iterations, rrt_calls=self.num_rrt_calls,
            checks=num_checks(self.checker) - self.checks0, seconds=self.clock.elapsed(),
            margin_level=self.k,
            restart=self.restart, dense_rejections=self.dense_rejections,
            witness_repairs=(0, 0) if w is None else (w.repairs_a, w.repairs_b),
        )
        if path is not None:
            path = _finish_path(path, waypoint_spacing)
        return BridgeResult(status, path, method, stats, w, self.box, self.margin, self.rrt)


# ------------------------------------------------------------------------------------------------------------
# Section III.B: DirectLine
# ------------------------------------------------------------------------------------------------------------
def direct_line(q_a, q_b, checker: "CollisionChecker", step: float | None = None, *,
                waypoint_spacing: float | None = None) -> BridgeResult:
    """``DirectLine(q_a, q_b)`` -- Section III.B: accept the straight segment if it is densely collision-free.

    The segment ``q_a -> q_b`` is checked at spacing ``step`` (both endpoints included) in one batched
    ``edges_free`` call.

    Parameters
    ----------
    q_a, q_b : array_like, shape (dim,)
    checker : CollisionChecker
    step : float, optional
        Check spacing, configuration units, ``> 0``; default ``checker.resolution``.
    waypoint_spacing : float, optional
        Subdivide the returned segment into waypoints at most this far apart (configuration units).

    Returns
    -------
    BridgeResult
        ``SUCCESS`` with ``path = [q_a, (waypoints,) q_b]`` or ``SEGMENT_IN_COLLISION``;
        ``method="direct_line"``.

    Raises
    ------
    InvalidInputError
        Wrong dimension, NaN / inf, non-positive ``step`` or ``waypoint_spacing``.
    """
    record = _Record(checker)
    dim = _checker_dim(checker)
    q_a = as_config(q_a, dim=dim, name="q_a")
    q_b = as_config(q_b, dim=dim, name="q_b")
    step = check_scalar(checker.resolution if step is None else step, "direct_line: step", min_val=0,
                        include_min=False)
    check_scalar(waypoint_spacing, "direct_line: waypoint_spacing", min_val=0, include_min=False,
                 optional=True)
    record.start_checks()
    free = bool(np.asarray(checker.edges_free(q_a[None, :], q_b[None, :], step), dtype=bool)[0])
    if not free:
        return record.result(BridgeStatus.SEGMENT_IN_COLLISION, method="direct_line")
    return record.result(BridgeStatus.SUCCESS, np.vstack([q_a, q_b]), "direct_line", waypoint_spacing)


# ------------------------------------------------------------------------------------------------------------
# Algorithm 2: LocalRRTC
# ------------------------------------------------------------------------------------------------------------
def _dense_step(options: LocalRRTCOptions, checker: "CollisionChecker") -> float:
    """Spacing of DenseCollisionCheck (line 10): ``options.dense_step`` or half the RRT edge-check spacing."""
    if options.dense_step is not None:
        return float(options.dense_step)
    res = options.rrt.resolution if options.rrt.resolution is not None else float(checker.resolution)
    return 0.5 * float(res)


def _prepare(q_a, q_b, checker: "CollisionChecker", seeds, options, lower, upper):
    """Checked inputs of :func:`local_rrtc` / :func:`hybrid`: options, witness points, joint limits, seeds."""
    options = LocalRRTCOptions() if options is None else options
    check_instance(options, "options", LocalRRTCOptions)
    dim = _checker_dim(checker)
    q_a = as_config(q_a, dim=dim, name="q_a")
    q_b = as_config(q_b, dim=dim, name="q_b")
    lower, upper = _joint_limits(checker, lower, upper, dim)
    check_inside(q_a, lower, upper, "q_a", what=_LIMITS)
    check_inside(q_b, lower, upper, "q_b", what=_LIMITS)
    if seeds is None:
        seeds = (None, None)
    if len(seeds) != 2:
        raise InvalidInputError(f"seeds must be a pair (s_a, s_b), got {len(seeds)} entries")
    return options, q_a, q_b, lower, upper, seeds


def _box_k(q_a, q_b, margin: np.ndarray, k: int, lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 2, line 7: ``B_k = B(2^k rho)`` (Eq. (8)); the whole joint range when ``rho = 0`` (a
    point)."""
    if not np.any(margin > 0):  # zero joint ranges everywhere: the box is the point q_a = q_b
        return lower.copy(), upper.copy()
    return local_box(q_a, q_b, (2.0**k) * margin, lower, upper)


def _path_accepted(rrt: RRTConnectResult, checker: "CollisionChecker", dense_step: float) -> bool:
    """Algorithm 2, line 10: ``P != {} and DenseCollisionCheck(P)``."""
    return rrt.success and dense_collision_check(rrt.path, checker, dense_step)


def _search_local_boxes(witness: WitnessValidation, checker: "CollisionChecker", options: LocalRRTCOptions,
                        lower, upper, rng: RngLike, record: _Record) -> BridgeResult:
    """Algorithm 2, lines 5-14, from validated witness points: the loops over ``k`` and ``restart``.

    Each ``(k, restart)`` gets its own random stream (``rng.spawn(N_maxiter * N_restart)``, in loop order).
    """
    q_a, q_b = witness.q_a, witness.q_b
    margin = initial_local_margin(q_a, q_b, lower, upper)  # line 5, Eq. (7)
    record.margin = margin
    dense_step = _dense_step(options, checker)
    streams = iter(as_rng(rng).spawn(options.n_maxiter * options.n_restart))
    for k in range(options.n_maxiter):  # line 6
        box = record.box = _box_k(q_a, q_b, margin, k, lower, upper)  # line 7, Eq. (8)
        for restart in range(1, options.n_restart + 1):  # line 8
            rrt = rrt_connect(q_a, q_b, checker, lower=box[0], upper=box[1], options=options.rrt,
                              rng=next(streams))  # line 9
            accepted = _path_accepted(rrt, checker, dense_step)  # line 10
            record.rrt_run(rrt, k, restart, accepted)
            if accepted:
                return record.result(BridgeStatus.SUCCESS, rrt.path,  # line 11
                                     waypoint_spacing=options.waypoint_spacing)
    return record.result(BridgeStatus.NOT_FOUND)  # lines 12-14: no path within N_maxiter x N_restart runs


def local_rrtc(
    q_a,
    q_b,
    R_a: "HPolyhedron",
    R_b: "HPolyhedron",
    checker: "CollisionChecker",
    *,
    seeds: Sequence[Any] | None = None,
    options: LocalRRTCOptions | None = None,
    rng: RngLike = None,
    lower=None,
    upper=None,
) -> BridgeResult:
    """``LocalRRTC(q_a, q_b, R_a, R_b)`` -- Algorithm 2 (Section III.A).

    1. Line 1: :func:`validate_witness_points` (Eq. (6)); lines 2-4: on failure return ``WITNESS_INVALID``.
    2. Line 5: ``rho = initial_local_margin(q_a, q_b, Q_min, Q_max)`` (Eq. (7)).
    3. Lines 6-14: for ``k = 0..N_maxiter-1``: ``B_k = local_box(q_a, q_b, 2^k rho)`` (Eq. (8)); for
       ``r = 1..N_restart``: ``P = rrt_connect(q_a, q_b, B_k)`` with its own stream (``rng.spawn``); return
       ``P`` if it exists and passes :func:`dense_collision_check` at ``dense_step`` (lines 10-11).

    Parameters
    ----------
    q_a, q_b : array_like, shape (dim,)
        Witness points of ``R_a`` and ``R_b`` (inside the joint limits).
    R_a, R_b : HPolyhedron
        The two regions to bridge.
    checker : CollisionChecker
    seeds : (s_a, s_b), optional
        The regions' seeds (for Eq. (6)); an entry ``None`` uses the region's Chebyshev centre.
    options : LocalRRTCOptions, optional
    rng : int, numpy.random.Generator or None
        The same seed gives the same path (when the RRT iteration budget, not the time budget, binds).
    lower, upper : array_like, optional
        Joint limits ``Q_min, Q_max`` (``q_min, q_max``); default the checker's.

    Returns
    -------
    BridgeResult
        ``SUCCESS`` (path from the validated ``q_a`` to the validated ``q_b``, inside ``B_k``),
        ``WITNESS_INVALID`` or ``NOT_FOUND``; ``method="rrtc"``.

    Raises
    ------
    InvalidInputError
        Wrong dimensions, NaN / inf, points outside the joint limits, bad options.
    """
    record = _Record(checker)
    options, q_a, q_b, lower, upper, seeds = _prepare(q_a, q_b, checker, seeds, options, lower, upper)
    record.start_checks()
    witness = record.witness = validate_witness_points(q_a, q_b, R_a, R_b, seeds[0], seeds[1], checker,
                                                       options=options, lower=lower, upper=upper)  # line 1
    if not witness.success:  # lines 2-4
        return record.result(BridgeStatus.WITNESS_INVALID)
    return _search_local_boxes(witness, checker, options, lower, upper, rng, record)  # lines 5-14


def hybrid(
    q_a,
    q_b,
    R_a: "HPolyhedron",
    R_b: "HPolyhedron",
    checker: "CollisionChecker",
    *,
    seeds: Sequence[Any] | None = None,
    options: LocalRRTCOptions | None = None,
    rng: RngLike = None,
    lower=None,
    upper=None,
) -> BridgeResult:
    """``DirectLine & LocalRRTC(q_a, q_b, R_a, R_b)`` -- Algorithm 1, line 10 (second variant); Section III.B.

    Validates the witness points once (Algorithm 2, lines 1-4), tries :func:`direct_line` between the
    validated points at ``dense_step`` and, if the segment collides, runs LocalRRTC (Algorithm 2, lines 5-14)
    from them. Parameters and result as :func:`local_rrtc`; ``method`` says which of the two produced the
    result. The stats count both attempts.
    """
    record = _Record(checker)
    options, q_a, q_b, lower, upper, seeds = _prepare(q_a, q_b, checker, seeds, options, lower, upper)
    record.start_checks()
    witness = record.witness = validate_witness_points(q_a, q_b, R_a, R_b, seeds[0], seeds[1], checker,
                                                       options=options, lower=lower, upper=upper)
    if not witness.success:
        return record.result(BridgeStatus.WITNESS_INVALID)
    line = direct_line(witness.q_a, witness.q_b, checker, _dense_step(options, checker),
                       waypoint_spacing=options.waypoint_spacing)
    if line.success:
        return record.result(BridgeStatus.SUCCESS, line.path, "direct_line")
    return _search_local_boxes(witness, checker, options, lower, upper, rng, record)
