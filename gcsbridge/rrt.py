"""In-house RRT-Connect (Kuffner & LaValle, ICRA 2000) over an axis-aligned box domain.

GCS-Bridging uses RRT-Connect as the local planner of Algorithm 2 (line 9, ``RRTConnect(q_a, q_b, B_k)``): it grows
one tree from ``q_start`` and one from ``q_goal`` inside the box ``[lower, upper]`` and stops when they meet.

Design (see ``docs/algorithms/local_rrtc.md``):

* One step function, :func:`extend_towards`, is shared by both trees: ``EXTEND`` is ``extend_towards`` with one
  step of length ``range``, ``CONNECT`` is ``extend_towards`` with an unbounded number of steps (the greedy
  extension of Kuffner & LaValle).
* Trees are preallocated arrays (:class:`_ArrayTree`): node coordinates ``(capacity, dim)`` and parent indices.
  Nearest neighbours are one vectorized squared-distance ``argmin`` (optionally a ``scipy.spatial.cKDTree`` over
  the older nodes, rebuilt each time the tree doubles, plus brute force over the newer ones). No per-node Python
  objects exist in the hot loop.
* Edge checks are batched at the checker's ``resolution``: every interpolation point of one extension goes to the
  checker in ONE ``are_free`` call; ``CONNECT`` checks its greedy multi-step extension in chunks of 1, 2, 4, ...
  steps (one call per chunk) and keeps the longest collision-free prefix of whole steps.
* ``batch_size = m > 1`` (opt-in; ``gcsbridge bench rrtc`` runs it as ``gcsbridge-batched``, m = 8) runs
  rounds of ``m`` targets: their EXTEND steps and the first CONNECT step towards each candidate go to the
  checker in one call (parallel RRT-Connect in the spirit of pRRTC). ``batch_size = 1`` (the default) is the
  classic algorithm, whose EXTEND step and first CONNECT chunk are fused into one call (``fuse_extend_connect``)
  without changing the trees.
* Randomness comes only from ``rng`` (``gcsbridge.typing.as_rng``); the tree stream and the shortcut stream are
  split with ``rng.spawn(2)`` so that turning shortcutting on or off does not change the trees.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from typing import Any

import numpy as np

from .errors import InvalidInputError
from .typing import RngLike, as_config, as_rng

__all__ = [
    "ExtendStatus",
    "RRTConnectOptions",
    "RRTConnectResult",
    "RRTConnectStats",
    "RRTStatus",
    "RRTTree",
    "extend_towards",
    "path_length",
    "rrt_connect",
    "shortcut_path",
    "subdivide_path",
]


# ---------------------------------------------------------------------------------------------------------------
# Options, statuses, results
# ---------------------------------------------------------------------------------------------------------------
class RRTStatus(enum.Enum):
    """Outcome of :func:`rrt_connect` (each returned exactly when it applies; checked in this order)."""

    START_IN_COLLISION = "start_in_collision"
    """``q_start`` is not collision-free (checked first)."""
    GOAL_IN_COLLISION = "goal_in_collision"
    """``q_start`` is free but ``q_goal`` is not."""
    SUCCESS = "success"
    """The trees met; ``path`` is a collision-free (at ``resolution``) polyline from ``q_start`` to ``q_goal``."""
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
        Maximum length of one EXTEND step, Euclidean, in configuration units (rad for revolute joints). ``None``:
        ``0.2 * ||upper - lower||`` of the planning box (OMPL's default: 20 % of the space's maximum extent).
    goal_bias : float
        Probability in ``[0, 1]`` that a tree extends towards the other tree's root instead of a uniform sample.
    max_iterations : int
        Iteration budget (one iteration = one EXTEND of one tree + one CONNECT of the other), ``>= 1``.
    max_seconds : float
        Wall-clock budget in seconds, ``> 0`` (``math.inf``: none). With a finite time budget the result is
        reproducible under a seed only when the iteration budget binds first.
    resolution : float or None
        C-space step (Euclidean, configuration units) of edge checks; ``None``: the checker's ``resolution``.
    connect_first : bool
        If ``True``, the first iteration extends the start tree towards ``q_goal`` (and then CONNECTs the goal tree),
        so a straight collision-free segment is found in the first iteration.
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
        Steps of the greedy CONNECT checked in its first checker call (then 2x, 4x, ...), ``>= 1``. Larger values
        mean fewer calls and more wasted checks when CONNECT is trapped early.
    fuse_extend_connect : bool
        Check EXTEND's step and CONNECT's first chunk (towards the would-be new node) in one checker call. The trees
        are exactly those of separate calls; only wasted checks (when EXTEND is trapped) and the call count change.
    batch_size : int
        Targets per round, ``>= 1``. ``1`` is classic RRT-Connect. With ``m > 1`` each round draws ``m`` targets,
        EXTENDs the active tree towards all of them from the tree as it was at the start of the round, and checks
        the ``m`` EXTEND steps together with the first CONNECT step of the other tree towards each candidate in ONE
        checker call (in the spirit of parallel RRT-Connect, e.g. pRRTC); CONNECTs that advance continue one by
        one. Each target counts as one iteration. Pays off when a checker call costs much more than a
        configuration.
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
        if self.range is not None and not (math.isfinite(self.range) and self.range > 0):
            raise InvalidInputError(f"RRTConnectOptions.range must be positive and finite (or None), got {self.range!r}")
        if not (0.0 <= self.goal_bias <= 1.0):
            raise InvalidInputError(f"RRTConnectOptions.goal_bias must lie in [0, 1], got {self.goal_bias!r}")
        if int(self.max_iterations) != self.max_iterations or self.max_iterations < 1:
            raise InvalidInputError(f"RRTConnectOptions.max_iterations must be an int >= 1, got {self.max_iterations!r}")
        if not (self.max_seconds > 0):
            raise InvalidInputError(f"RRTConnectOptions.max_seconds must be > 0, got {self.max_seconds!r}")
        if self.resolution is not None and not (math.isfinite(self.resolution) and self.resolution > 0):
            raise InvalidInputError(
                f"RRTConnectOptions.resolution must be positive and finite (or None), got {self.resolution!r}"
            )
        if int(self.shortcut_iterations) != self.shortcut_iterations or self.shortcut_iterations < 0:
            raise InvalidInputError(
                f"RRTConnectOptions.shortcut_iterations must be an int >= 0, got {self.shortcut_iterations!r}"
            )
        if self.kdtree_min_nodes is not None and self.kdtree_min_nodes < 1:
            raise InvalidInputError(f"RRTConnectOptions.kdtree_min_nodes must be >= 1 or None, got {self.kdtree_min_nodes!r}")
        if int(self.connect_chunk_steps) != self.connect_chunk_steps or self.connect_chunk_steps < 1:
            raise InvalidInputError(
                f"RRTConnectOptions.connect_chunk_steps must be an int >= 1, got {self.connect_chunk_steps!r}"
            )
        if int(self.batch_size) != self.batch_size or self.batch_size < 1:
            raise InvalidInputError(f"RRTConnectOptions.batch_size must be an int >= 1, got {self.batch_size!r}")
        if self.initial_capacity < 2:
            raise InvalidInputError(f"RRTConnectOptions.initial_capacity must be >= 2, got {self.initial_capacity!r}")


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
        from ._repr import seconds

        return (f"RRTConnectStats(iterations={self.iterations}, nodes={tuple(self.nodes)}, checks={self.checks}, "
                f"shortcut_checks={self.shortcut_checks}, {seconds(self.seconds)})")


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


# ---------------------------------------------------------------------------------------------------------------
# Tree storage and nearest neighbours
# ---------------------------------------------------------------------------------------------------------------
class _ArrayTree:
    """Preallocated node array + parent indices; nearest neighbour by vectorized distance (or cKDTree + tail)."""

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


def _num_checks(checker: Any) -> int:
    return int(getattr(checker, "num_checks", 0))


# ---------------------------------------------------------------------------------------------------------------
# EXTEND / CONNECT
# ---------------------------------------------------------------------------------------------------------------
class _Extension:
    """The state of one :func:`extend_towards` call, split into "next points to check" and "commit the answer".

    The split lets :func:`rrt_connect` check the EXTEND step of one tree and the first CONNECT chunk of the other
    in ONE checker call (the CONNECT target, the new EXTEND node, is known before it is checked); the trees grow
    exactly as with two separate calls.
    """

    __slots__ = ("tree", "q_target", "q_near", "u", "dist", "step", "k_full", "resolution", "n_total", "n_steps",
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

    def run(self, checker: Any) -> tuple[ExtendStatus, int]:
        """Check and commit chunks until the extension ends; return ``(status, last index)``."""
        while self.status is None:
            self.commit(checker.are_free(self.next_points()))
        return self.status, self.parent


def extend_towards(
    tree: _ArrayTree,
    q_target: np.ndarray,
    checker: Any,
    *,
    step: float,
    resolution: float,
    max_steps: int | float = 1,
    first_chunk: int = 1,
) -> tuple[ExtendStatus, int]:
    """Grow ``tree`` from its nearest node towards ``q_target`` by up to ``max_steps`` steps of length ``step``.

    This one function is both trees' EXTEND (``max_steps=1``) and CONNECT (``max_steps=inf``) of Kuffner &
    LaValle (2000). The new nodes lie on the segment nearest -> target at arc lengths ``step, 2 step, ...`` (the
    last one at the target if it is reached). Each chunk of steps is checked in ONE batched ``checker.are_free``
    call on all its interpolation points (spacing ``<= resolution``, the nearest node excluded); chunks hold
    ``first_chunk``, then twice as many, ... steps, so a long CONNECT costs O(log) calls and checks at most about
    twice the configurations it needs. Only whole collision-free steps are added.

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
        Index of the last node added (``REACHED`` / ``ADVANCED``) or of the nearest node (``TRAPPED``, or a target
        already in the tree).
    """
    return _Extension(tree, q_target, step=step, resolution=resolution, max_steps=max_steps,
                      first_chunk=first_chunk).run(checker)


# ---------------------------------------------------------------------------------------------------------------
# Path utilities
# ---------------------------------------------------------------------------------------------------------------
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
    if not (math.isfinite(max_spacing) and max_spacing > 0):
        raise InvalidInputError(f"subdivide_path: max_spacing must be positive and finite, got {max_spacing!r}")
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
    path: np.ndarray, checker: Any, *, iterations: int, resolution: float, rng: RngLike = None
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


# ---------------------------------------------------------------------------------------------------------------
# RRT-Connect
# ---------------------------------------------------------------------------------------------------------------
def _batched_rounds(trees, roots, checker, options: RRTConnectOptions, step: float, resolution: float,
                    lower: np.ndarray, span: np.ndarray, rng: np.random.Generator, deadline: float):
    """The main loop of :func:`rrt_connect` with ``batch_size = m > 1`` targets per round.

    Returns ``(connected, iterations)`` with ``connected = (side, i_new, j)`` or ``None``.
    """
    m = int(options.batch_size)
    dim = lower.shape[0]
    max_it = int(options.max_iterations)
    iterations = 0
    rnd = 0
    while iterations < max_it:
        if rnd and time.perf_counter() > deadline:
            break
        mm = min(m, max_it - iterations)
        targets = lower + rng.random((mm, dim)) * span
        coins = rng.random(mm)
        side = rnd & 1
        grow, other = trees[side], trees[1 - side]
        biased = coins < options.goal_bias
        if rnd == 0 and options.connect_first:
            biased[0] = True
        targets[biased] = roots[side]
        iterations += mm
        rnd += 1
        # EXTEND candidates from the tree as it is now, and a speculative first CONNECT step towards each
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
                sizes.append(pb.shape[0])
            else:
                sizes.append(0)
        if not exts:
            continue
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
                return (side, ext.parent, j), iterations
    return None, iterations


def _validate_box(lower, upper, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Validated finite bounds of dimension ``dim`` with ``lower <= upper``."""
    lower = as_config(lower, dim=dim, name="lower")
    upper = as_config(upper, dim=dim, name="upper")
    if np.any(lower > upper):
        raise InvalidInputError(f"box: lower > upper at indices {np.flatnonzero(lower > upper).tolist()}")
    return lower, upper


def _check_inside(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, name: str, tol: float = 1e-9,
                  what: str = "the box [lower, upper]") -> None:
    """Raise :class:`InvalidInputError` naming the coordinates where ``q`` leaves ``[lower, upper]``."""
    out = np.flatnonzero((q < lower - tol) | (q > upper + tol))
    if out.size:
        raise InvalidInputError(
            f"{name} lies outside {what} at indices {out.tolist()}: "
            f"{name}={q[out].tolist()}, lower={lower[out].tolist()}, upper={upper[out].tolist()}"
        )


def rrt_connect(
    q_start,
    q_goal,
    checker: Any,
    *,
    lower,
    upper,
    options: RRTConnectOptions | None = None,
    rng: RngLike = None,
) -> RRTConnectResult:
    """RRT-Connect (Kuffner & LaValle 2000) from ``q_start`` to ``q_goal`` inside the box ``[lower, upper]``.

    This is ``RRTConnect(q_a, q_b, B_k)`` of Algorithm 2, line 9. Each iteration picks a target (the other tree's
    root with probability ``goal_bias``, else a uniform sample of the box), EXTENDs the active tree one step of
    length ``range`` towards it and, if that step was free, CONNECTs the other tree greedily towards the new node;
    the trees swap roles every iteration (every round of ``batch_size`` targets, whose EXTEND steps and first
    CONNECT steps share one checker call). Both use :func:`extend_towards` / its ``_Extension`` state. Samples are drawn in blocks, nearest
    neighbours are vectorized, and edges are checked in batches at ``resolution``.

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
        ``status`` is ``START_IN_COLLISION`` if ``q_start`` collides (checked first), else ``GOAL_IN_COLLISION`` if
        ``q_goal`` collides, else ``SUCCESS`` or ``BUDGET_EXHAUSTED``.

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
    t0 = time.perf_counter()
    options = RRTConnectOptions() if options is None else options
    if not isinstance(options, RRTConnectOptions):
        raise InvalidInputError(f"options must be an RRTConnectOptions, got {type(options)!r}")
    dim = int(checker.dim)
    q_start = as_config(q_start, dim=dim, name="q_start")
    q_goal = as_config(q_goal, dim=dim, name="q_goal")
    lower, upper = _validate_box(lower, upper, dim)
    _check_inside(q_start, lower, upper, "q_start")
    _check_inside(q_goal, lower, upper, "q_goal")
    q_start = np.clip(q_start, lower, upper)
    q_goal = np.clip(q_goal, lower, upper)
    rng = as_rng(rng)
    rng_tree, rng_short = rng.spawn(2)

    step = float(options.range) if options.range is not None else 0.2 * float(np.linalg.norm(upper - lower))
    if step <= 0:  # degenerate box (a point): any positive step works
        step = 1.0
    resolution = float(options.resolution) if options.resolution is not None else float(checker.resolution)
    if not (math.isfinite(resolution) and resolution > 0):
        raise InvalidInputError(f"rrt_connect: resolution must be positive and finite, got {resolution!r}")
    checks0 = _num_checks(checker)

    cap = int(options.initial_capacity)
    ta = _ArrayTree(q_start, cap, options.kdtree_min_nodes)
    tb = _ArrayTree(q_goal, cap, options.kdtree_min_nodes)

    def result(status: RRTStatus, path, iterations: int, shortcut_checks: int = 0) -> RRTConnectResult:
        if path is not None:
            path.setflags(write=False)
        stats = RRTConnectStats(
            iterations=iterations,
            nodes=(ta.n, tb.n),
            checks=_num_checks(checker) - checks0,
            seconds=time.perf_counter() - t0,
            shortcut_checks=shortcut_checks,
        )
        return RRTConnectResult(status, path, stats, (ta.freeze(), tb.freeze()), options)

    # Endpoint statuses, exactly when they apply: start first, then goal.
    free = np.asarray(checker.are_free(np.vstack([q_start, q_goal])), dtype=bool)
    if not free[0]:
        return result(RRTStatus.START_IN_COLLISION, None, 0)
    if not free[1]:
        return result(RRTStatus.GOAL_IN_COLLISION, None, 0)

    trees = (ta, tb)
    roots = (q_goal, q_start)  # the other tree's root, for goal bias
    block = 256
    span = upper - lower
    samples = np.empty((0, dim))
    coins = np.empty(0)
    pos = block
    max_seconds = float(options.max_seconds)
    deadline = t0 + max_seconds
    connected = None
    iterations = 0
    connect_chunk = int(options.connect_chunk_steps)
    if options.batch_size > 1:
        connected, iterations = _batched_rounds(trees, roots, checker, options, step, resolution, lower, span,
                                                rng_tree, deadline)
    for it in range(int(options.max_iterations) if options.batch_size == 1 else 0):
        if it and time.perf_counter() > deadline:
            break
        iterations = it + 1
        if pos >= samples.shape[0]:
            samples = lower + rng_tree.random((block, dim)) * span
            coins = rng_tree.random(block)
            pos = 0
        side = it & 1
        grow, other = trees[side], trees[1 - side]
        if (it == 0 and options.connect_first) or coins[pos] < options.goal_bias:
            target = roots[side]
        else:
            target = samples[pos]
        pos += 1
        ext = _Extension(grow, target, step=step, resolution=resolution, max_steps=1)
        q_cand = ext.first_end()
        if q_cand is None:  # the target is already a node of `grow`
            status, i_new = ext.status, ext.parent
        elif not options.fuse_extend_connect:
            status, i_new = ext.run(checker)
        else:
            # EXTEND's step and CONNECT's first chunk towards the candidate node in one checker call
            con = _Extension(other, q_cand, step=step, resolution=resolution, max_steps=math.inf,
                             first_chunk=connect_chunk)
            pts_a = ext.next_points()
            pts_b = con.next_points()
            if pts_b is None:
                free = np.asarray(checker.are_free(pts_a), dtype=bool)
            else:
                free = np.asarray(checker.are_free(np.vstack([pts_a, pts_b])), dtype=bool)
            ext.commit(free[: pts_a.shape[0]])
            if ext.status is ExtendStatus.TRAPPED:
                continue
            i_new = ext.parent
            if pts_b is not None:
                con.commit(free[pts_a.shape[0]:])
            status_b, j = con.run(checker)
            if status_b is ExtendStatus.REACHED:
                connected = (side, i_new, j)
                break
            continue
        if status is ExtendStatus.TRAPPED:
            continue
        q_new = grow.nodes[i_new]
        status_b, j = extend_towards(other, q_new, checker, step=step, resolution=resolution, max_steps=math.inf,
                                     first_chunk=connect_chunk)
        if status_b is ExtendStatus.REACHED:
            connected = (side, i_new, j)
            break

    if connected is None:
        return result(RRTStatus.BUDGET_EXHAUSTED, None, iterations)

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
    shortcut_checks = 0
    if options.shortcut and options.shortcut_iterations > 0 and path.shape[0] > 2:
        c0 = _num_checks(checker)
        path = shortcut_path(path, checker, iterations=options.shortcut_iterations, resolution=resolution, rng=rng_short)
        shortcut_checks = _num_checks(checker) - c0
    return result(RRTStatus.SUCCESS, np.ascontiguousarray(path), iterations, shortcut_checks)
