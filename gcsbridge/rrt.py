"""In-house RRT-Connect (Kuffner & LaValle, ICRA 2000) over an axis-aligned box domain.

GCS-Bridging uses RRT-Connect as the local planner of Algorithm 2 (line 9, ``RRTConnect(q_a, q_b, B_k)``): it
grows one tree from ``q_start`` and one from ``q_goal`` inside the box ``[lower, upper]`` and stops when they
meet.

Design (see ``docs/algorithms/local_rrtc.md``):

* One step function, :func:`extend_towards`, is shared by both trees: ``EXTEND`` is ``extend_towards`` with
  one step of length ``range``, ``CONNECT`` is ``extend_towards`` with an unbounded number of steps (the
  greedy extension of Kuffner & LaValle).
* Trees are preallocated arrays (:class:`_ArrayTree`): node coordinates ``(capacity, dim)`` and parent
  indices. Nearest neighbours are one vectorized squared-distance ``argmin`` (optionally a
  ``scipy.spatial.cKDTree`` over the older nodes, rebuilt each time the tree doubles, plus brute force over
  the newer ones). No per-node Python objects exist in the hot loop.
* Edge checks are batched at the checker's ``resolution``: every interpolation point of one extension goes to
  the checker in ONE ``are_free`` call; ``CONNECT`` checks its greedy multi-step extension in chunks of 1, 2,
  4, ... steps (one call per chunk) and keeps the longest collision-free prefix of whole steps.
* ``batch_size = m > 1`` (opt-in; ``gcsbridge bench rrtc`` runs it as ``gcsbridge-batched``, m = 8) runs
  rounds of ``m`` targets: their EXTEND steps and the first CONNECT step towards each candidate go to the
  checker in one call (parallel RRT-Connect in the spirit of pRRTC). ``batch_size = 1`` (the default) is the
  classic algorithm, whose EXTEND step and first CONNECT chunk are fused into one call
  (``fuse_extend_connect``) without changing the trees.
* Randomness comes only from ``rng`` (``gcsbridge.typing.as_rng``); the tree stream and the shortcut stream
  are split with ``rng.spawn(2)`` so that turning shortcutting on or off does not change the trees.

:func:`rrt_connect` reads as its stages: :func:`_planning_inputs` (checks, step and resolution),
:func:`_endpoint_status` (start, then goal), the main loop (:func:`_classic_iterations` with one target per
iteration, :func:`_batched_rounds` with ``batch_size`` targets per round; each iteration is
:func:`_extend_then_connect`), :func:`_join_branches` (the path through the meeting node) and
:func:`_shortcut_stage`; the counters live in :class:`_Record`, outside the loops.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from . import _repr
from ._timing import StageClock
from ._validation import check_instance, check_options_fields, check_scalar
from .collision.base import num_checks
from .errors import InvalidInputError
from .typing import RngLike, as_config, as_rng

if TYPE_CHECKING:  # pragma: no cover
    from .collision.base import CollisionChecker

__all__ = [
    "ExtendStatus",
    "RRTConnectOptions",
    "RRTConnectResult",
    "RRTConnectStats",
    "RRTStatus",
    "RRTTree",
    "as_box",
    "check_inside",
    "extend_towards",
    "path_length",
    "rrt_connect",
    "shortcut_path",
    "subdivide_path",
]


# ------------------------------------------------------------------------------------------------------------
# Options, statuses, results
# ------------------------------------------------------------------------------------------------------------
class RRTStatus(enum.Enum):
    """Outcome of :func:`rrt_connect` (each returned exactly when it applies; checked in this order)."""

    START_IN_COLLISION = "start_in_collision"
    """``q_start`` is not collision-free (checked first)."""
    GOAL_IN_COLLISION = "goal_in_collision"
    """``q_start`` is free but ``q_goal`` is not."""
    SUCCESS = "success"
    """The trees met; ``path`` is a collision-free (at ``resolution``) polyline from ``q_start`` to
    ``q_goal``."""
    BUDGET_EXHAUSTED = "budget_exhausted"
    """``max_iterations`` or ``max_seconds`` ran out before the trees met."""


class ExtendStatus(enum.Enum):
    """Outcome of one :func:`extend_towards` call (Kuffner & LaValle's EXTEND / CONNECT)."""

    REACHED = "reached"
    """The target was reached (the last node added, or the nearest node, equals the target)."""
    ADVANCED = "advanced"
    """At least one step was added but the target was not reached."""
    TRAPPED = "trapped"
    """The first step towards the target collides; nothing was added."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class RRTConnectOptions:
    """Options of :func:`rrt_connect` (names follow OMPL / Drake where the concept is the same).

    Parameters
    ----------
    range : float or None
        Maximum length of one EXTEND step, Euclidean, in configuration units (rad for revolute joints).
        ``None``: ``0.2 * ||upper - lower||`` of the planning box (OMPL's default: 20 % of the space's maximum
        extent).
    goal_bias : float
        Probability in ``[0, 1]`` that a tree extends towards the other tree's root instead of a uniform
        sample.
    max_iterations : int
        Iteration budget (one iteration = one EXTEND of one tree + one CONNECT of the other), ``>= 1``.
    max_seconds : float
        Wall-clock budget in seconds, ``> 0`` (``math.inf``: none). With a finite time budget the result is
        reproducible under a seed only when the iteration budget binds first.
    resolution : float or None
        C-space step (Euclidean, configuration units) of edge checks; ``None``: the checker's ``resolution``.
    connect_first : bool
        If ``True``, the first iteration extends the start tree towards ``q_goal`` (and then CONNECTs the goal
        tree), so a straight collision-free segment is found in the first iteration.
    shortcut : bool
        Shortcut the path after success (random vertex pairs, each candidate segment densely checked at
        ``resolution``).
    shortcut_iterations : int
        Number of shortcut candidates tried, ``>= 0``.
    kdtree_min_nodes : int or None
        Use a periodically rebuilt ``scipy.spatial.cKDTree`` for nearest neighbours once a tree has this many
        nodes; ``None``: always brute force (vectorized).
    initial_capacity : int
        Initial number of preallocated node rows per tree (grown by doubling), ``>= 2``.
    connect_chunk_steps : int
        Steps of the greedy CONNECT checked in its first checker call (then 2x, 4x, ...), ``>= 1``. Larger
        values mean fewer calls and more wasted checks when CONNECT is trapped early.
    fuse_extend_connect : bool
        Check EXTEND's step and CONNECT's first chunk (towards the would-be new node) in one checker call. The
        trees are exactly those of separate calls; only wasted checks (when EXTEND is trapped) and the call
        count change.
    batch_size : int
        Targets per round, ``>= 1``. ``1`` is classic RRT-Connect. With ``m > 1`` each round draws ``m``
        targets, EXTENDs the active tree towards all of them from the tree as it was at the start of the
        round, and checks the ``m`` EXTEND steps together with the first CONNECT step of the other tree
        towards each candidate in ONE checker call (in the spirit of parallel RRT-Connect, e.g. pRRTC);
        CONNECTs that advance continue one by one. Each target counts as one iteration. Pays off when a
        checker call costs much more than a configuration.
    """

    range: float | None = None
    goal_bias: float = 0.05
    max_iterations: int = 10_000
    max_seconds: float = 30.0
    resolution: float | None = None
    connect_first: bool = True
    shortcut: bool = True
    shortcut_iterations: int = 50
    kdtree_min_nodes: int | None = 4096
    initial_capacity: int = 1024
    connect_chunk_steps: int = 4
    fuse_extend_connect: bool = True
    batch_size: int = 1

    def __post_init__(self) -> None:
        check_options_fields(
            self,
            range=dict(min_val=0, include_min=False, optional=True),
            goal_bias=dict(min_val=0, max_val=1),
            max_iterations=dict(kind=int, min_val=1),
            max_seconds=dict(min_val=0, include_min=False, finite=False),
            resolution=dict(min_val=0, include_min=False, optional=True),
            shortcut_iterations=dict(kind=int, min_val=0),
            kdtree_min_nodes=dict(kind=int, min_val=1, optional=True),
            initial_capacity=dict(kind=int, min_val=2),
            connect_chunk_steps=dict(kind=int, min_val=1),
            batch_size=dict(kind=int, min_val=1),
        )


@dataclasses.dataclass(frozen=True)
class RRTTree:
    """A search tree: ``nodes[i]`` has parent ``nodes[parents[i]]``; the root has ``parents[0] == -1``.

    Attributes
    ----------
    nodes : numpy.ndarray, shape (n, dim)
        Node configurations (read-only).
    parents : numpy.ndarray of int, shape (n,)
        Parent index of each node, ``-1`` for the root (read-only).
    """

    nodes: np.ndarray
    parents: np.ndarray

    def __repr__(self) -> str:
        return f"RRTTree(nodes={len(self.nodes)}, dim={self.nodes.shape[1] if self.nodes.ndim == 2 else '?'})"

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """``(Qa, Qb)``, shape ``(n - 1, dim)`` each: the segments parent -> child (for plotting)."""
        child = np.flatnonzero(self.parents >= 0)
        return self.nodes[self.parents[child]], self.nodes[child]


@dataclasses.dataclass(frozen=True)
class RRTConnectStats:
    """Counters of one :func:`rrt_connect` call.

    Attributes
    ----------
    iterations : int
        Iterations run (EXTEND + CONNECT pairs).
    nodes : tuple of int
        Nodes in the (start tree, goal tree), roots included.
    checks : int
        Configurations checked (delta of ``checker.num_checks``; 0 if the checker has no counter).
    seconds : float
        Wall-clock time of the call, shortcutting included.
    shortcut_checks : int
        Part of ``checks`` spent in shortcutting.
    """

    iterations: int
    nodes: tuple[int, int]
    checks: int
    seconds: float
    shortcut_checks: int = 0

    def __repr__(self) -> str:
        return (f"RRTConnectStats(iterations={self.iterations}, nodes={tuple(self.nodes)}, "
                f"checks={self.checks}, "
                f"shortcut_checks={self.shortcut_checks}, {_repr.seconds(self.seconds)})")


@dataclasses.dataclass(frozen=True)
class RRTConnectResult:
    """Result of :func:`rrt_connect`.

    Attributes
    ----------
    status : RRTStatus
    path : numpy.ndarray, shape (k, dim), or None
        ``path[0] == q_start``, ``path[-1] == q_goal``; ``None`` unless ``status`` is ``SUCCESS``.
    stats : RRTConnectStats
    trees : tuple of RRTTree
        The (start tree, goal tree) as grown (empty-of-edges trees when an endpoint is in collision).
    options : RRTConnectOptions
        The options used.
    """

    status: RRTStatus
    path: np.ndarray | None
    stats: RRTConnectStats
    trees: tuple[RRTTree, RRTTree]
    options: RRTConnectOptions

    @property
    def success(self) -> bool:
        """``status is RRTStatus.SUCCESS``."""
        return self.status is RRTStatus.SUCCESS

    def __repr__(self) -> str:
        path = "None" if self.path is None else f"{len(self.path)} waypoints"
        return f"RRTConnectResult(status={self.status.name}, path={path}, stats={self.stats!r})"

    def summary(self) -> str:
        """Two lines: status and path, then the counters."""
        path = "no path" if self.path is None else f"path of {len(self.path)} waypoints, length " \
            f"{float(np.sum(np.linalg.norm(np.diff(self.path, axis=0), axis=1))):.4g}"
        return f"RRT-Connect: {self.status.name}, {path}\n  {self.stats!r}"

    def plot(self, ax=None, *, dims=(0, 1)):
        """Draw the path (2-D/3-D: in configuration space with the trees' edges; higher: joint values)."""
        from .viz import plots

        if self.path is None:
            raise ValueError(f"RRTConnectResult.plot: no path to draw (status {self.status.name})")
        if self.path.shape[1] > 3:
            return plots.plot_joint_trajectory(self.path, ax)
        ax = plots.plot_bridge(ax, path=self.path, dims=dims, three_d=self.path.shape[1] == 3)
        for tree, c in zip(self.trees, ("tab:green", "tab:red")):
            for a, b in zip(*tree.edges()):
                ax.plot(*np.vstack([a, b])[:, list(dims)[: self.path.shape[1]]].T, color=c, lw=0.4, alpha=0.5)
        return ax


# ------------------------------------------------------------------------------------------------------------
# Tree storage and nearest neighbours
# ------------------------------------------------------------------------------------------------------------
class _ArrayTree:
    """Preallocated node array + parent indices; nearest neighbour by vectorized distance (or a cKDTree over
    the older nodes + brute force over the newer ones)."""

    __slots__ = ("nodes", "parents", "n", "kd", "kd_n", "kd_min")

    def __init__(self, root: np.ndarray, capacity: int, kd_min: int | None) -> None:
        self.nodes = np.empty((capacity, root.shape[0]))
        self.parents = np.empty(capacity, dtype=np.int64)
        self.nodes[0] = root
        self.parents[0] = -1
        self.n = 1
        self.kd = None
        self.kd_n = 0
        self.kd_min = kd_min

    def add_chain(self, points: np.ndarray, parent: int) -> int:
        """Append ``points`` as a chain hanging from ``parent``; return the index of the last one."""
        k = points.shape[0]
        need = self.n + k
        if need > self.nodes.shape[0]:
            cap = max(2 * self.nodes.shape[0], need)
            nodes = np.empty((cap, self.nodes.shape[1]))
            nodes[: self.n] = self.nodes[: self.n]
            parents = np.empty(cap, dtype=np.int64)
            parents[: self.n] = self.parents[: self.n]
            self.nodes, self.parents = nodes, parents
        i0 = self.n
        self.nodes[i0:need] = points
        self.parents[i0] = parent
        if k > 1:
            self.parents[i0 + 1 : need] = np.arange(i0, need - 1)
        self.n = need
        return need - 1

    def nearest(self, q: np.ndarray) -> int:
        n = self.n
        if self.kd_min is None or n < self.kd_min:
            diff = self.nodes[:n] - q
            return int(np.einsum("ij,ij->i", diff, diff).argmin())
        if self.kd is None or n >= 2 * self.kd_n:
            from scipy.spatial import cKDTree

            self.kd = cKDTree(self.nodes[:n].copy())
            self.kd_n = n
        d_kd, i_kd = self.kd.query(q)
        m = self.kd_n
        if m < n:
            diff = self.nodes[m:n] - q
            d2 = np.einsum("ij,ij->i", diff, diff)
            j = int(d2.argmin())
            if d2[j] < d_kd * d_kd:
                return m + j
        return int(i_kd)

    def branch(self, i: int) -> np.ndarray:
        """Nodes from ``i`` up to the root (inclusive), in that order."""
        idx = []
        while i >= 0:
            idx.append(i)
            i = int(self.parents[i])
        return self.nodes[idx]

    def freeze(self) -> RRTTree:
        nodes = self.nodes[: self.n].copy()
        parents = self.parents[: self.n].copy()
        nodes.setflags(write=False)
        parents.setflags(write=False)
        return RRTTree(nodes, parents)


# ------------------------------------------------------------------------------------------------------------
# EXTEND / CONNECT
# ------------------------------------------------------------------------------------------------------------
class _Extension:
    """The state of one :func:`extend_towards` call, split into "next points to check" and "commit the
    answer".

    The split lets :func:`rrt_connect` check the EXTEND step of one tree and the first CONNECT chunk of the
    other in ONE checker call (the CONNECT target, the new EXTEND node, is known before it is checked); the
    trees grow exactly as with two separate calls.
    """

    __slots__ = ("tree", "q_target", "q_near", "u", "dist", "step", "k_full", "resolution", "n_total",
                 "n_steps",
                 "done", "chunk", "parent", "added", "status", "_pending")

    def __init__(self, tree: _ArrayTree, q_target: np.ndarray, *, step: float, resolution: float,
                 max_steps: int | float, first_chunk: int = 1) -> None:
        self.tree = tree
        self.q_target = q_target
        i_near = tree.nearest(q_target)
        self.parent = i_near
        self.q_near = tree.nodes[i_near].copy()
        delta = q_target - self.q_near
        self.dist = math.sqrt(float(delta @ delta))
        self.step = step
        self.resolution = resolution
        self.added = False
        self.done = 0
        self.chunk = max(1, int(first_chunk))
        self._pending = None
        if self.dist <= 1e-12:
            self.status = ExtendStatus.REACHED
            self.n_total = self.n_steps = 0
            return
        self.status = None
        self.u = delta / self.dist
        self.n_total = math.ceil(self.dist / step - 1e-12)  # steps to reach the target
        self.n_steps = int(min(self.n_total, max_steps))
        self.k_full = max(1, math.ceil(step / resolution - 1e-12))  # check points per full step

    def first_end(self) -> np.ndarray | None:
        """The node the first step would add (``None`` if the target is already in the tree)."""
        if self.status is not None:
            return None
        if self.n_total == 1:
            return self.q_target
        return self.q_near + min(self.step, self.dist) * self.u

    def next_points(self) -> np.ndarray | None:
        """Interpolation points of the next chunk of steps (each step's start excluded, its end included)."""
        if self.status is not None:
            return None
        s_steps = min(self.chunk, self.n_steps - self.done)
        ends = np.minimum(self.step * np.arange(self.done + 1, self.done + s_steps + 1), self.dist)
        starts = np.concatenate(([self.step * self.done], ends[:-1]))
        lens = ends - starts
        k = np.where(lens >= self.step - 1e-12, self.k_full,
                     np.maximum(1, np.ceil(lens / self.resolution - 1e-12))).astype(np.int64)
        seg = np.repeat(np.arange(s_steps), k)
        first = np.concatenate(([0], np.cumsum(k)[:-1]))
        local = np.arange(int(k.sum())) - np.repeat(first, k) + 1
        s = starts[seg] + lens[seg] * (local / k[seg])
        self._pending = (s_steps, ends, np.cumsum(k))
        return self.q_near + s[:, None] * self.u

    def commit(self, free: np.ndarray) -> None:
        """Add the whole collision-free steps of the pending chunk; set ``status`` when the extension ends."""
        s_steps, ends, cum_k = self._pending
        self._pending = None
        free = np.asarray(free, dtype=bool)
        if free.all():
            n_ok = s_steps
        else:
            bad = int(np.argmin(free))  # first colliding point
            n_ok = int(np.searchsorted(cum_k, bad, side="right"))  # steps whose last point precedes it
        if n_ok > 0:
            ends_pts = self.q_near + ends[:n_ok, None] * self.u
            if self.done + n_ok == self.n_total:
                ends_pts[-1] = self.q_target  # exact target, no round-off
            self.parent = self.tree.add_chain(ends_pts, self.parent)
            self.added = True
            self.done += n_ok
        if n_ok < s_steps:
            self.status = ExtendStatus.ADVANCED if self.added else ExtendStatus.TRAPPED
        elif self.done == self.n_total:
            self.status = ExtendStatus.REACHED
        elif self.done == self.n_steps:
            self.status = ExtendStatus.ADVANCED
        else:
            self.chunk *= 2

    def run(self, checker: "CollisionChecker") -> tuple[ExtendStatus, int]:
        """Check and commit chunks until the extension ends; return ``(status, last index)``."""
        while self.status is None:
            self.commit(checker.are_free(self.next_points()))
        return self.status, self.parent


def extend_towards(
    tree: _ArrayTree,
    q_target: np.ndarray,
    checker: "CollisionChecker",
    *,
    step: float,
    resolution: float,
    max_steps: int | float = 1,
    first_chunk: int = 1,
) -> tuple[ExtendStatus, int]:
    """Grow ``tree`` from its nearest node towards ``q_target`` by up to ``max_steps`` steps of length
    ``step``.

    This one function is both trees' EXTEND (``max_steps=1``) and CONNECT (``max_steps=inf``) of Kuffner &
    LaValle (2000). The new nodes lie on the segment nearest -> target at arc lengths ``step, 2 step, ...``
    (the last one at the target if it is reached). Each chunk of steps is checked in ONE batched
    ``checker.are_free`` call on all its interpolation points (spacing ``<= resolution``, the nearest node
    excluded); chunks hold ``first_chunk``, then twice as many, ... steps, so a long CONNECT costs O(log)
    calls and checks at most about twice the configurations it needs. Only whole collision-free steps are
    added.

    Parameters
    ----------
    tree : _ArrayTree
        The tree to grow (modified in place).
    q_target : numpy.ndarray, shape (dim,)
    checker : CollisionChecker
    step : float
        Step length (``range``), configuration units, ``> 0``.
    resolution : float
        Edge-check spacing, configuration units, ``> 0``.
    max_steps : int or float
        ``1`` for EXTEND, ``math.inf`` for CONNECT.
    first_chunk : int
        Steps checked in the first call (then doubled).

    Returns
    -------
    status : ExtendStatus
    index : int
        Index of the last node added (``REACHED`` / ``ADVANCED``) or of the nearest node (``TRAPPED``, or a
        target already in the tree).
    """
    return _Extension(tree, q_target, step=step, resolution=resolution, max_steps=max_steps,
                      first_chunk=first_chunk).run(checker)


# ------------------------------------------------------------------------------------------------------------
# Path utilities
# ------------------------------------------------------------------------------------------------------------
def path_length(path: np.ndarray) -> float:
    """Euclidean length of the polyline ``path`` (shape ``(k, dim)``), configuration units."""
    path = np.asarray(path, dtype=float)
    if path.shape[0] < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def subdivide_path(path: np.ndarray, max_spacing: float) -> np.ndarray:
    """Insert points so that consecutive waypoints are at most ``max_spacing`` apart (vertices kept).

    Parameters
    ----------
    path : numpy.ndarray, shape (k, dim)
    max_spacing : float
        Configuration units, ``> 0``.

    Returns
    -------
    numpy.ndarray, shape (k', dim), ``k' >= k``; the same polyline.
    """
    path = np.asarray(path, dtype=float)
    check_scalar(max_spacing, "subdivide_path: max_spacing", min_val=0, include_min=False)
    if path.ndim != 2 or path.shape[0] < 2:
        return path.copy()
    seg = np.diff(path, axis=0)
    lens = np.linalg.norm(seg, axis=1)
    k = np.maximum(1, np.ceil(lens / max_spacing - 1e-12).astype(np.int64))
    idx = np.repeat(np.arange(len(k)), k)
    first = np.concatenate(([0], np.cumsum(k)[:-1]))
    t = (np.arange(int(k.sum())) - np.repeat(first, k)) / k[idx]
    out = np.vstack([path[idx] + t[:, None] * seg[idx], path[-1:]])
    return out


def shortcut_path(
    path: np.ndarray, checker: "CollisionChecker", *, iterations: int, resolution: float, rng: RngLike = None
) -> np.ndarray:
    """Random shortcutting: try ``iterations`` random vertex pairs ``i < j - 1``; if the straight segment
    ``path[i] -> path[j]`` is free (checked densely at ``resolution`` with one ``edges_free`` call), drop the
    vertices in between. Endpoints are kept exactly; the result lies in the convex hull of ``path``.

    Parameters
    ----------
    path : numpy.ndarray, shape (k, dim)
    checker : CollisionChecker
    iterations : int
        Number of candidates, ``>= 0``.
    resolution : float
        Edge-check spacing, configuration units, ``> 0``.
    rng : int, Generator or None

    Returns
    -------
    numpy.ndarray, shape (k', dim), ``2 <= k' <= k``.
    """
    rng = as_rng(rng)
    path = np.array(path, dtype=float, copy=True)
    for _ in range(int(iterations)):
        k = path.shape[0]
        if k <= 2:
            break
        i, j = np.sort(rng.choice(k, size=2, replace=False))
        if j - i < 2:
            continue
        if bool(checker.edges_free(path[i][None, :], path[j][None, :], resolution)[0]):
            path = np.vstack([path[: i + 1], path[j:]])
    return path


# ------------------------------------------------------------------------------------------------------------
# Inputs and bookkeeping
# ------------------------------------------------------------------------------------------------------------
def as_box(lower, upper, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Validated finite bounds ``(lower, upper)`` of dimension ``dim`` with ``lower <= upper``.

    Raises
    ------
    InvalidInputError
        Wrong dimension, NaN / inf, or ``lower > upper`` (the message names the indices).
    """
    lower = as_config(lower, dim=dim, name="lower")
    upper = as_config(upper, dim=dim, name="upper")
    if np.any(lower > upper):
        raise InvalidInputError(f"box: lower > upper at indices {np.flatnonzero(lower > upper).tolist()}")
    return lower, upper


def check_inside(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, name: str, tol: float = 1e-9,
                 what: str = "the box [lower, upper]") -> None:
    """Raise :class:`InvalidInputError` naming the coordinates where ``q`` leaves ``[lower, upper]`` by more
    than ``tol``."""
    out = np.flatnonzero((q < lower - tol) | (q > upper + tol))
    if out.size:
        raise InvalidInputError(
            f"{name} lies outside {what} at indices {out.tolist()}: "
            f"{name}={q[out].tolist()}, lower={lower[out].tolist()}, upper={upper[out].tolist()}"
        )


def _planning_inputs(q_start, q_goal, checker: "CollisionChecker", lower, upper, options):
    """Checked options, endpoints (clipped into the box after the inside test) and box of
    :func:`rrt_connect`."""
    options = RRTConnectOptions() if options is None else options
    check_instance(options, "options", RRTConnectOptions)
    dim = int(checker.dim)
    q_start = as_config(q_start, dim=dim, name="q_start")
    q_goal = as_config(q_goal, dim=dim, name="q_goal")
    lower, upper = as_box(lower, upper, dim)
    check_inside(q_start, lower, upper, "q_start")
    check_inside(q_goal, lower, upper, "q_goal")
    return options, np.clip(q_start, lower, upper), np.clip(q_goal, lower, upper), lower, upper


def _step_and_resolution(options: RRTConnectOptions, checker: "CollisionChecker", lower, upper):
    """EXTEND step ``range`` (default ``0.2 ||upper - lower||``, 1 for a point box) and edge-check spacing."""
    step = float(options.range) if options.range is not None else 0.2 * float(np.linalg.norm(upper - lower))
    if step <= 0:  # degenerate box (a point): any positive step works
        step = 1.0
    resolution = options.resolution if options.resolution is not None else checker.resolution
    resolution = check_scalar(resolution, "rrt_connect: resolution", min_val=0, include_min=False)
    return step, resolution


class _Record:
    """Counters and times of one :func:`rrt_connect` call, and the result they go into."""

    def __init__(self, checker: "CollisionChecker", trees: tuple[_ArrayTree, _ArrayTree],
                 options: RRTConnectOptions, clock: StageClock) -> None:
        self.checker, self.trees, self.options, self.clock = checker, trees, options, clock
        self.checks0 = num_checks(checker)

    def result(self, status: RRTStatus, path=None, iterations: int = 0,
               shortcut_checks: int = 0) -> RRTConnectResult:
        if path is not None:
            path.setflags(write=False)
        ta, tb = self.trees
        stats = RRTConnectStats(iterations=iterations, nodes=(ta.n, tb.n),
                                checks=num_checks(self.checker) - self.checks0, seconds=self.clock.elapsed(),
                                shortcut_checks=shortcut_checks)
        return RRTConnectResult(status, path, stats, (ta.freeze(), tb.freeze()), self.options)


# ------------------------------------------------------------------------------------------------------------
# The stages of RRT-Connect
# ------------------------------------------------------------------------------------------------------------
def _endpoint_status(q_start, q_goal, checker: "CollisionChecker") -> RRTStatus | None:
    """``START_IN_COLLISION`` / ``GOAL_IN_COLLISION`` exactly when they apply (start first), else ``None``.

    Both endpoints go to the checker in one call.
    """
    free = np.asarray(checker.are_free(np.vstack([q_start, q_goal])), dtype=bool)
    if not free[0]:
        return RRTStatus.START_IN_COLLISION
    if not free[1]:
        return RRTStatus.GOAL_IN_COLLISION
    return None


class _TargetStream:
    """Targets of the classic loop: uniform samples of the box and goal-bias coins, drawn in blocks of 256."""

    block = 256

    def __init__(self, lower: np.ndarray, span: np.ndarray, rng: np.random.Generator,
                 goal_bias: float) -> None:
        self.lower, self.span, self.rng, self.goal_bias = lower, span, rng, goal_bias
        self.samples = np.empty((0, lower.shape[0]))
        self.coins = np.empty(0)
        self.pos = self.block

    def next(self, root: np.ndarray, force_root: bool) -> np.ndarray:
        """The other tree's ``root`` (if ``force_root`` or with probability ``goal_bias``), else a sample."""
        if self.pos >= self.samples.shape[0]:
            self.samples = self.lower + self.rng.random((self.block, self.lower.shape[0])) * self.span
            self.coins = self.rng.random(self.block)
            self.pos = 0
        i = self.pos
        self.pos += 1
        return root if force_root or self.coins[i] < self.goal_bias else self.samples[i]


def _extend_then_connect(grow: _ArrayTree, other: _ArrayTree, target: np.ndarray, checker: "CollisionChecker",
                         options: RRTConnectOptions, step: float,
                         resolution: float) -> tuple[int, int] | None:
    """One iteration: EXTEND ``grow`` one step towards ``target``, then CONNECT ``other`` to the new node.

    Returns ``(i_new, j)`` (the meeting nodes of ``grow`` and ``other``) when CONNECT reaches the new node,
    else ``None``. With ``fuse_extend_connect`` the EXTEND step and the first CONNECT chunk share one checker
    call.
    """
    chunk = int(options.connect_chunk_steps)
    ext = _Extension(grow, target, step=step, resolution=resolution, max_steps=1)
    q_cand = ext.first_end()
    if q_cand is None:  # the target is already a node of `grow`
        status, i_new = ext.status, ext.parent
    elif options.fuse_extend_connect:
        return _fused_extend_connect(ext, q_cand, other, checker, step, resolution, chunk)
    else:
        status, i_new = ext.run(checker)
    if status is ExtendStatus.TRAPPED:
        return None
    status_b, j = extend_towards(other, grow.nodes[i_new], checker, step=step, resolution=resolution,
                                 max_steps=math.inf, first_chunk=chunk)
    return (i_new, j) if status_b is ExtendStatus.REACHED else None


def _fused_extend_connect(ext: _Extension, q_cand: np.ndarray, other: _ArrayTree, checker: "CollisionChecker",
                          step: float, resolution: float, chunk: int) -> tuple[int, int] | None:
    """EXTEND's step and CONNECT's first chunk towards the candidate node ``q_cand`` in one checker call."""
    con = _Extension(other, q_cand, step=step, resolution=resolution, max_steps=math.inf, first_chunk=chunk)
    pts_a = ext.next_points()
    pts_b = con.next_points()
    if pts_b is None:
        free = np.asarray(checker.are_free(pts_a), dtype=bool)
    else:
        free = np.asarray(checker.are_free(np.vstack([pts_a, pts_b])), dtype=bool)
    ext.commit(free[: pts_a.shape[0]])
    if ext.status is ExtendStatus.TRAPPED:
        return None
    i_new = ext.parent
    if pts_b is not None:
        con.commit(free[pts_a.shape[0]:])
    status_b, j = con.run(checker)
    return (i_new, j) if status_b is ExtendStatus.REACHED else None


def _classic_iterations(trees, roots, checker: "CollisionChecker", options: RRTConnectOptions, step: float,
                        resolution: float, lower: np.ndarray, span: np.ndarray, rng: np.random.Generator,
                        deadline: float):
    """The main loop with ``batch_size = 1``: one target per iteration; the trees swap roles every iteration.

    Returns ``(connected, iterations)`` with ``connected = (side, i_new, j)`` (``side``: the tree that was
    grown) or ``None``.
    """
    targets = _TargetStream(lower, span, rng, options.goal_bias)
    max_it = int(options.max_iterations)
    for it in range(max_it):
        if it and time.perf_counter() > deadline:
            return None, it
        side = it & 1
        target = targets.next(roots[side], force_root=it == 0 and options.connect_first)
        met = _extend_then_connect(trees[side], trees[1 - side], target, checker, options, step, resolution)
        if met is not None:
            return (side, *met), it + 1
    return None, max_it


def _round_targets(mm: int, root: np.ndarray, lower: np.ndarray, span: np.ndarray, rng: np.random.Generator,
                   goal_bias: float, force_first: bool) -> np.ndarray:
    """The ``mm`` targets of one batched round: uniform samples, each replaced by ``root`` with probability
    ``goal_bias`` (the first one always when ``force_first``)."""
    targets = lower + rng.random((mm, lower.shape[0])) * span
    biased = rng.random(mm) < goal_bias
    if force_first:
        biased[0] = True
    targets[biased] = root
    return targets


def _batched_round(grow: _ArrayTree, other: _ArrayTree, targets: np.ndarray, checker: "CollisionChecker",
                   step: float, resolution: float) -> tuple[int, int] | None:
    """One round of ``m`` targets: EXTEND candidates from ``grow`` as it is now, and a speculative first
    CONNECT step of ``other`` towards each candidate, all checked in ONE call; then each CONNECT continues on
    its own.

    Returns ``(i_new, j)`` for the first CONNECT that reaches its candidate, else ``None``.
    """
    exts, cons, pts, sizes = [], [], [], []
    for t in targets:
        ext = _Extension(grow, t, step=step, resolution=resolution, max_steps=1)
        q_cand = ext.first_end()
        if q_cand is None:
            continue
        con = _Extension(other, q_cand, step=step, resolution=resolution, max_steps=math.inf, first_chunk=1)
        pa = ext.next_points()
        pb = con.next_points()
        exts.append(ext)
        cons.append(con)
        pts.append(pa)
        sizes.append(pa.shape[0])
        if pb is not None:
            pts.append(pb)
        sizes.append(0 if pb is None else pb.shape[0])
    if not exts:
        return None
    free = np.asarray(checker.are_free(np.vstack(pts)), dtype=bool)
    bounds = np.concatenate(([0], np.cumsum(sizes)))
    for idx, (ext, con) in enumerate(zip(exts, cons)):
        ext.commit(free[bounds[2 * idx] : bounds[2 * idx + 1]])
        if ext.status is ExtendStatus.TRAPPED:
            continue
        if con.status is None:
            con.commit(free[bounds[2 * idx + 1] : bounds[2 * idx + 2]])
        status_b, j = con.run(checker)
        if status_b is ExtendStatus.REACHED:
            return ext.parent, j
    return None


def _batched_rounds(trees, roots, checker: "CollisionChecker", options: RRTConnectOptions, step: float,
                    resolution: float, lower: np.ndarray, span: np.ndarray, rng: np.random.Generator,
                    deadline: float):
    """The main loop with ``batch_size = m > 1`` targets per round (each target counts as one iteration).

    Returns ``(connected, iterations)`` as :func:`_classic_iterations`.
    """
    m = int(options.batch_size)
    max_it = int(options.max_iterations)
    iterations = rnd = 0
    while iterations < max_it:
        if rnd and time.perf_counter() > deadline:
            break
        side = rnd & 1
        mm = min(m, max_it - iterations)
        targets = _round_targets(mm, roots[side], lower, span, rng, options.goal_bias,
                                 force_first=rnd == 0 and options.connect_first)
        iterations += mm
        rnd += 1
        met = _batched_round(trees[side], trees[1 - side], targets, checker, step, resolution)
        if met is not None:
            return (side, *met), iterations
    return None, iterations


def _join_branches(trees, connected: tuple[int, int, int], q_start: np.ndarray,
                   q_goal: np.ndarray) -> np.ndarray:
    """The path ``q_start -> q_goal`` through the meeting nodes ``connected = (side, i_new, j)``; ``k >= 2``
    rows."""
    side, i_new, j = connected
    branch_grow = trees[side].branch(i_new)[::-1]  # root_grow -> meeting node
    branch_other = trees[1 - side].branch(j)[1:]  # node after the meeting node -> root_other
    path = np.vstack([branch_grow, branch_other])
    if path.shape[0] == 1:  # q_start == q_goal: keep the (k >= 2)-row contract
        path = np.vstack([path, path])
    if side == 1:  # grown tree was the goal tree
        path = path[::-1].copy()
    path[0] = q_start
    path[-1] = q_goal
    return path


def _shortcut_stage(path: np.ndarray, checker: "CollisionChecker", options: RRTConnectOptions,
                    resolution: float, rng: np.random.Generator) -> tuple[np.ndarray, int]:
    """:func:`shortcut_path` when ``options.shortcut`` asks for it; returns the path and the checks it
    cost."""
    if not (options.shortcut and options.shortcut_iterations > 0 and path.shape[0] > 2):
        return path, 0
    c0 = num_checks(checker)
    path = shortcut_path(path, checker, iterations=options.shortcut_iterations, resolution=resolution,
                         rng=rng)
    return path, num_checks(checker) - c0


# ------------------------------------------------------------------------------------------------------------
# RRT-Connect
# ------------------------------------------------------------------------------------------------------------
def rrt_connect(
    q_start,
    q_goal,
    checker: "CollisionChecker",
    *,
    lower,
    upper,
    options: RRTConnectOptions | None = None,
    rng: RngLike = None,
) -> RRTConnectResult:
    """RRT-Connect (Kuffner & LaValle 2000) from ``q_start`` to ``q_goal`` inside the box ``[lower, upper]``.

    This is ``RRTConnect(q_a, q_b, B_k)`` of Algorithm 2, line 9. Each iteration picks a target (the other
    tree's root with probability ``goal_bias``, else a uniform sample of the box), EXTENDs the active tree one
    step of length ``range`` towards it and, if that step was free, CONNECTs the other tree greedily towards
    the new node; the trees swap roles every iteration (every round of ``batch_size`` targets, whose EXTEND
    steps and first CONNECT steps share one checker call). Both use :func:`extend_towards` / its
    ``_Extension`` state. Samples are drawn in blocks, nearest neighbours are vectorized, and edges are
    checked in batches at ``resolution``.

    The body reads as its stages: inputs, endpoint statuses (start first), the main loop, the path through the
    meeting node, shortcutting; counters and times are kept by a :class:`_Record` outside the loop.

    Parameters
    ----------
    q_start, q_goal : array_like, shape (dim,)
        Start and goal configurations; must lie in ``[lower, upper]``.
    checker : CollisionChecker
        Provides ``dim``, ``are_free(Q)``, ``edges_free(Qa, Qb, step)``, ``resolution`` and (optionally)
        ``num_checks``.
    lower, upper : array_like, shape (dim,)
        The sampling box (e.g. the local box B_k of Eq. (8)); every node and path point lies in it.
    options : RRTConnectOptions, optional
    rng : int, numpy.random.Generator or None
        Source of randomness; the same seed (and an iteration-bound budget) gives the same path.

    Returns
    -------
    RRTConnectResult
        ``status`` is ``START_IN_COLLISION`` if ``q_start`` collides (checked first), else
        ``GOAL_IN_COLLISION`` if ``q_goal`` collides, else ``SUCCESS`` or ``BUDGET_EXHAUSTED``.

    Raises
    ------
    InvalidInputError
        Wrong dimension, NaN / inf, ``lower > upper``, or ``q_start`` / ``q_goal`` outside the box.

    Examples
    --------
    >>> import numpy as np
    >>> from gcsbridge.collision.base import BatchCollisionChecker
    >>> class Free(BatchCollisionChecker):
    ...     def _are_free(self, Q):
    ...         return np.ones(len(Q), dtype=bool)
    >>> res = rrt_connect([0, 0], [1, 1], Free([0, 0], [1, 1]), lower=[0, 0], upper=[1, 1], rng=0)
    >>> res.status.name, res.path[0].tolist(), res.path[-1].tolist()
    ('SUCCESS', [0.0, 0.0], [1.0, 1.0])
    """
    clock = StageClock()
    options, q_start, q_goal, lower, upper = _planning_inputs(q_start, q_goal, checker, lower, upper, options)
    rng_tree, rng_short = as_rng(rng).spawn(2)
    step, resolution = _step_and_resolution(options, checker, lower, upper)
    deadline = time.perf_counter() + float(options.max_seconds)
    cap = int(options.initial_capacity)
    trees = (_ArrayTree(q_start, cap, options.kdtree_min_nodes),
             _ArrayTree(q_goal, cap, options.kdtree_min_nodes))
    record = _Record(checker, trees, options, clock)

    endpoint = _endpoint_status(q_start, q_goal, checker)
    if endpoint is not None:
        return record.result(endpoint)
    main_loop = _batched_rounds if options.batch_size > 1 else _classic_iterations
    roots = (q_goal, q_start)  # for each side, the other tree's root (goal bias)
    connected, iterations = main_loop(trees, roots, checker, options, step, resolution, lower, upper - lower,
                                      rng_tree, deadline)
    if connected is None:
        return record.result(RRTStatus.BUDGET_EXHAUSTED, None, iterations)
    path = _join_branches(trees, connected, q_start, q_goal)
    path, shortcut_checks = _shortcut_stage(path, checker, options, resolution, rng_short)
    return record.result(RRTStatus.SUCCESS, np.ascontiguousarray(path), iterations, shortcut_checks)
