"""Small 2-D / 3-D toy scenes with exact collision checkers (:mod:`gcsbridge.collision.toys`).

Each builder returns a :class:`ToyScene` with a checker, a start, a goal and a list of seeds (all
collision-free), and is deterministic under its ``rng`` argument (same seed, same scene).

* :func:`cross_cspace` -- Drake's "cross" C-space (``bindings/pydrake/planning/test/iris_test.py``): a ball of
  radius 0.1 on x/y prismatic joints in ``[-2, 2]^2`` among four unit boxes (side 1) centred at
  ``(+-1, +-1)``.
* :func:`maze_2d` -- a random perfect maze (depth-first carving) on a grid, walls as thin boxes.
* :func:`narrow_passage_2d` / :func:`narrow_passage_3d` -- a wall with one narrow gap / square hole.
* :func:`two_rooms_2d` -- two rooms joined by a door, cluttered with random boxes.
* :func:`planar_arm_scene` -- a 2- or 3-link planar arm among discs and boxes (non-convex C-space obstacles).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..collision.base import BatchCollisionChecker
from ..collision.toys import Ball, Box, PlanarArm, PointWorld
from .._validation import check_scalar
from ..errors import InvalidInputError
from ..sets import HPolyhedron
from ..typing import RngLike, as_rng

__all__ = [
    "ToyScene",
    "cross_cspace",
    "maze_2d",
    "narrow_passage_2d",
    "narrow_passage_3d",
    "two_rooms_2d",
    "planar_arm_scene",
]


@dataclasses.dataclass(frozen=True)
class ToyScene:
    """A toy planning problem.

    Attributes
    ----------
    checker : BatchCollisionChecker
        Exact collision checker (:class:`~gcsbridge.collision.toys.PointWorld` or
        :class:`~gcsbridge.collision.toys.PlanarArm`).
    start, goal : numpy.ndarray, shape (dim,)
        Collision-free start and goal configurations.
    seeds : numpy.ndarray, shape (k, dim)
        Collision-free seed configurations for region inflation.
    name : str
        Scene name.
    """

    checker: BatchCollisionChecker
    start: np.ndarray
    goal: np.ndarray
    seeds: np.ndarray
    name: str

    def __post_init__(self) -> None:
        for field in ("start", "goal", "seeds"):
            arr = np.array(getattr(self, field), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, field, arr)

    @property
    def dim(self) -> int:
        """Configuration-space dimension."""
        return int(self.checker.dim)

    @property
    def domain(self) -> HPolyhedron:
        """The configuration box ``[lower, upper]`` as an :class:`HPolyhedron`."""
        return HPolyhedron.from_box(self.checker.lower, self.checker.upper)


def _check_free(scene: ToyScene) -> ToyScene:
    """Internal: assert (cheaply, without counting) that start, goal and seeds are collision-free."""
    checker = scene.checker
    n0 = checker.num_checks
    pts = np.vstack([scene.start[None], scene.goal[None], scene.seeds])
    free = checker.are_free(pts)
    checker.num_checks = n0
    if not np.all(free):  # pragma: no cover - a builder bug
        raise AssertionError(f"toy scene {scene.name!r}: configurations {np.flatnonzero(~free).tolist()} "
                             "collide")
    return scene


def _positive(value, name: str) -> float:
    return check_scalar(value, name, min_val=0, include_min=False)


# ------------------------------------------------------------------------------------------------------------
def cross_cspace(*, robot_radius: float = 0.1, resolution: float = 0.01) -> ToyScene:
    """Drake's "cross" C-space: a ball of radius 0.1 in ``[-2, 2]^2`` among four unit boxes centred
    ``(+-1, +-1)``.

    The free space is a cross (``|x| < 0.4`` or ``|y| < 0.4``) plus a frame (``|x| > 1.6`` or ``|y| > 1.6``).
    Start ``(-1.8, -1.8)``, goal ``(1.8, 1.8)``; seeds are the points used in Drake's IRIS tests and the
    reference runs of ``docs`` ((0, 0), (-1.8, 0), (0, 1)) plus the other arm ends and two frame corners.
    """
    boxes = [Box([sx, sy], [0.5, 0.5]) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)]
    checker = PointWorld([-2.0, -2.0], [2.0, 2.0], boxes, robot_radius=robot_radius, resolution=resolution)
    seeds = np.array(
        [[0.0, 0.0], [-1.8, 0.0], [0.0, 1.0], [1.8, 0.0], [0.0, -1.8], [0.0, 1.8], [-1.8, -1.8], [1.8, 1.8]]
    )
    return _check_free(ToyScene(checker, np.array([-1.8, -1.8]), np.array([1.8, 1.8]), seeds, "cross"))


# ------------------------------------------------------------------------------------------------------------
def maze_2d(
    rng: RngLike = 0,
    *,
    rows: int = 5,
    cols: int = 5,
    cell: float = 1.0,
    wall_thickness: float = 0.1,
    robot_radius: float = 0.0,
    extra_openings: int = 0,
    resolution: float = 0.01,
) -> ToyScene:
    """A random perfect maze on a ``rows x cols`` grid of square cells (side ``cell``) in
    ``[0, cols c] x [0, rows c]``.

    Passages are carved by a randomized depth-first search (every cell reachable by exactly one path); then
    ``extra_openings`` further interior walls are removed at random (creating loops). Each remaining interior
    wall is an axis-aligned box of thickness ``wall_thickness`` centred on its grid line, extended by half a
    thickness at both ends so walls meet without gaps. The domain boundary is the outer wall. Start: the
    centre of the bottom-left cell; goal: the centre of the top-right cell; seeds: every cell centre
    (row-major).
    """
    gen = as_rng(rng)
    rows = check_scalar(rows, "maze_2d: rows", int, min_val=1)
    cols = check_scalar(cols, "maze_2d: cols", int, min_val=1)
    if rows * cols < 2:
        raise InvalidInputError(f"maze_2d: the maze needs >= 2 cells, got rows={rows}, cols={cols}")
    rows, cols = int(rows), int(cols)
    cell = _positive(cell, "maze_2d: cell")
    t = _positive(wall_thickness, "maze_2d: wall_thickness")
    if t / 2 + robot_radius >= cell / 2:
        raise InvalidInputError("maze_2d: wall_thickness/2 + robot_radius must be < cell/2 (cells must stay "
                                "open)")
    # walls between (r, c) and (r, c+1): vertical; between (r, c) and (r+1, c): horizontal
    vwall = np.ones((rows, cols - 1), dtype=bool)
    hwall = np.ones((rows - 1, cols), dtype=bool)
    visited = np.zeros((rows, cols), dtype=bool)
    stack = [(0, 0)]
    visited[0, 0] = True
    while stack:
        r, c = stack[-1]
        nbrs = [(r + dr, c + dc) for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0))
                if 0 <= r + dr < rows and 0 <= c + dc < cols and not visited[r + dr, c + dc]]
        if not nbrs:
            stack.pop()
            continue
        nr, nc = nbrs[int(gen.integers(len(nbrs)))]
        if nr == r:
            vwall[r, min(c, nc)] = False
        else:
            hwall[min(r, nr), c] = False
        visited[nr, nc] = True
        stack.append((nr, nc))
    closed = [("v", r, c) for r, c in zip(*np.nonzero(vwall))] + [("h", r, c) for r,
                                                                  c in zip(*np.nonzero(hwall))]
    if extra_openings > 0 and closed:
        drop = set(gen.choice(len(closed), size=min(int(extra_openings), len(closed)),
                              replace=False).tolist())
        closed = [w for k, w in enumerate(closed) if k not in drop]
    boxes = []
    for kind, r, c in closed:
        if kind == "v":  # on the line x = (c + 1) cell, spanning row r
            center = [(c + 1) * cell, (r + 0.5) * cell]
            half = [t / 2, (cell + t) / 2]
        else:  # on the line y = (r + 1) cell, spanning column c
            center = [(c + 0.5) * cell, (r + 1) * cell]
            half = [(cell + t) / 2, t / 2]
        boxes.append(Box(center, half))
    checker = PointWorld([0.0, 0.0], [cols * cell, rows * cell], boxes, robot_radius=robot_radius,
                         resolution=resolution)
    centers = np.array([[(c + 0.5) * cell, (r + 0.5) * cell] for r in range(rows) for c in range(cols)])
    return _check_free(ToyScene(checker, centers[0], centers[-1], centers, f"maze_{rows}x{cols}"))


# ------------------------------------------------------------------------------------------------------------
def narrow_passage_2d(
    width: float = 0.05,
    *,
    rng: RngLike = None,
    wall_thickness: float = 0.2,
    robot_radius: float = 0.0,
    resolution: float = 0.005,
) -> ToyScene:
    """``[-1, 1]^2`` split by a vertical wall ``|x| <= wall_thickness / 2`` with one gap of free width
    ``width``.

    The gap's centre height is ``0`` when ``rng`` is None, else uniform in ``[-0.5, 0.5]``. ``width`` is the
    width of the free channel the robot's centre can pass (the gap in the wall is ``width + 2 robot_radius``).
    Start ``(-0.8, 0)``, goal ``(0.8, 0)``; seeds: start, goal, ``(-0.4, +-0.6)``, ``(0.4, +-0.6)`` and the
    gap centre.
    """
    width = _positive(width, "narrow_passage_2d: width")
    t = _positive(wall_thickness, "narrow_passage_2d: wall_thickness")
    if width + 2 * robot_radius >= 1.0:
        raise InvalidInputError("narrow_passage_2d: width + 2 robot_radius must be < 1")
    yc = 0.0 if rng is None else float(as_rng(rng).uniform(-0.5, 0.5))
    gap = width + 2 * robot_radius
    lo_top, hi_bot = yc + gap / 2, yc - gap / 2
    boxes = [Box.from_bounds([-t / 2, lo_top], [t / 2, 1.0]),
             Box.from_bounds([-t / 2, -1.0], [t / 2, hi_bot])]
    checker = PointWorld([-1.0, -1.0], [1.0, 1.0], boxes, robot_radius=robot_radius, resolution=resolution)
    seeds = np.array([[-0.8, 0.0], [0.8, 0.0], [-0.4, 0.6], [-0.4, -0.6], [0.4, 0.6], [0.4, -0.6], [0.0, yc]])
    return _check_free(ToyScene(checker, np.array([-0.8, 0.0]), np.array([0.8, 0.0]), seeds,
                                f"narrow_passage_2d(w={width:g})"))


def narrow_passage_3d(
    width: float = 0.1,
    *,
    rng: RngLike = None,
    wall_thickness: float = 0.2,
    robot_radius: float = 0.0,
    resolution: float = 0.01,
) -> ToyScene:
    """``[-1, 1]^3`` split by a wall ``|x| <= wall_thickness / 2`` with one square hole of free side
    ``width``.

    The hole's centre ``(y, z)`` is ``(0, 0)`` when ``rng`` is None, else uniform in ``[-0.5, 0.5]^2``. The
    wall is four boxes around the hole. Start ``(-0.8, 0, 0)``, goal ``(0.8, 0, 0)``; seeds: start, goal, four
    more points on each side and the hole centre.
    """
    width = _positive(width, "narrow_passage_3d: width")
    t = _positive(wall_thickness, "narrow_passage_3d: wall_thickness")
    if width + 2 * robot_radius >= 1.0:
        raise InvalidInputError("narrow_passage_3d: width + 2 robot_radius must be < 1")
    yc, zc = (0.0, 0.0) if rng is None else as_rng(rng).uniform(-0.5, 0.5, size=2).tolist()
    g = (width + 2 * robot_radius) / 2
    h = t / 2
    boxes = [
        Box.from_bounds([-h, -1.0, -1.0], [h, yc - g, 1.0]),  # y below the hole
        Box.from_bounds([-h, yc + g, -1.0], [h, 1.0, 1.0]),  # y above the hole
        Box.from_bounds([-h, yc - g, -1.0], [h, yc + g, zc - g]),  # under the hole
        Box.from_bounds([-h, yc - g, zc + g], [h, yc + g, 1.0]),  # over the hole
    ]
    checker = PointWorld(-np.ones(3), np.ones(3), boxes, robot_radius=robot_radius, resolution=resolution)
    side = [[s * 0.5, y, z] for s in (-1.0, 1.0) for y,
            z in ((0.6, 0.6), (-0.6, 0.6), (0.6, -0.6), (-0.6, -0.6))]
    seeds = np.array([[-0.8, 0.0, 0.0], [0.8, 0.0, 0.0], *side, [0.0, yc, zc]])
    return _check_free(ToyScene(checker, np.array([-0.8, 0.0, 0.0]), np.array([0.8, 0.0, 0.0]), seeds,
                                f"narrow_passage_3d(w={width:g})"))


# ------------------------------------------------------------------------------------------------------------
def two_rooms_2d(
    rng: RngLike = 0,
    *,
    door_width: float = 0.3,
    num_clutter: int = 4,
    clutter_size: tuple[float, float] = (0.1, 0.25),
    robot_radius: float = 0.0,
    num_seeds: int = 6,
    resolution: float = 0.01,
) -> ToyScene:
    """Two rooms ``[-2, 0] x [-1, 1]`` and ``[0, 2] x [-1, 1]`` joined by a door in the wall ``|x| <= 0.05``.

    The door's centre height is uniform in ``[-0.5, 0.5]``; each room gets ``num_clutter`` randomly rotated
    boxes (half extents uniform in ``clutter_size``) kept away from the door. Start and goal are sampled
    (collision-free) in the left and right room, seeds: start, goal and ``num_seeds`` further free points
    (half per room).
    """
    gen = as_rng(rng)
    door_width = _positive(door_width, "two_rooms_2d: door_width")
    if door_width + 2 * robot_radius >= 1.5:
        raise InvalidInputError("two_rooms_2d: door too wide")
    yc = float(gen.uniform(-0.5, 0.5))
    g = door_width / 2 + robot_radius
    boxes: list[Box] = [Box.from_bounds([-0.05, -1.0], [0.05, yc - g]),
                        Box.from_bounds([-0.05, yc + g], [0.05, 1.0])]
    lo_s, hi_s = clutter_size
    for side in (-1.0, 1.0):
        placed = 0
        while placed < int(num_clutter):
            c = np.array([side * gen.uniform(0.4, 1.8), gen.uniform(-0.85, 0.85)])
            half = gen.uniform(lo_s, hi_s, size=2)
            ang = float(gen.uniform(0, np.pi))
            if np.hypot(c[0], c[1] - yc) < 0.5 + np.linalg.norm(half):  # keep the door approach open
                continue
            boxes.append(Box.from_angle(c, half, ang))
            placed += 1
    checker = PointWorld([-2.0, -1.0], [2.0, 1.0], boxes, robot_radius=robot_radius, resolution=resolution)

    def sample(side: float, k: int) -> np.ndarray:
        out: list[np.ndarray] = []
        n0 = checker.num_checks
        while len(out) < k:
            cand = np.column_stack([side * gen.uniform(0.2, 1.9, size=16), gen.uniform(-0.9, 0.9, size=16)])
            out.extend(cand[checker.are_free(cand)])
        checker.num_checks = n0
        return np.array(out[:k])

    start = sample(-1.0, 1)[0]
    goal = sample(1.0, 1)[0]
    extra = np.vstack([sample(-1.0, (num_seeds + 1) // 2), sample(1.0, num_seeds // 2)])
    seeds = np.vstack([start, goal, extra])
    return _check_free(ToyScene(checker, start, goal, seeds, "two_rooms_2d"))


# ------------------------------------------------------------------------------------------------------------
def planar_arm_scene(
    num_links: int = 2, *, rng: RngLike = None, link_radius: float = 0.0, num_seeds: int = 6
) -> ToyScene:
    """A planar arm (links of 1 m, 2 or 3 joints in ``[-pi, pi]``) among two discs and a rotated box.

    Obstacles are fixed: a disc of radius 0.3 at ``(1.4, 0.9)``, a disc of radius 0.25 at ``(-1.2, -1.1)`` and
    a box of half extents ``(0.3, 0.15)`` at ``(0.2, -1.5)`` rotated by 0.4 rad (for 3 links every coordinate
    is scaled by 1.5). Start and goal are fixed configurations on either side of the disc at ``(1.4, 0.9)``;
    seeds: start, goal and ``num_seeds`` free configurations drawn with ``rng`` (default seed 0).
    """
    if num_links not in (2, 3):
        raise InvalidInputError(f"planar_arm_scene: num_links must be 2 or 3, got {num_links!r}")
    s = 1.0 if num_links == 2 else 1.5
    obstacles = [
        Ball([1.4 * s, 0.9 * s], 0.3),
        Ball([-1.2 * s, -1.1 * s], 0.25),
        Box.from_angle([0.2 * s, -1.5 * s], [0.3, 0.15], 0.4),
    ]
    arm = PlanarArm([1.0] * num_links, obstacles, link_radius=link_radius)
    if num_links == 2:
        start, goal = np.array([0.0, 0.3]), np.array([1.4, -0.6])
    else:
        start, goal = np.array([0.0, 0.3, 0.0]), np.array([1.4, -0.6, 0.0])
    gen = as_rng(0 if rng is None else rng)
    n0 = arm.num_checks
    extra: list[np.ndarray] = []
    while len(extra) < num_seeds:
        cand = gen.uniform(arm.lower, arm.upper, size=(32, num_links))
        extra.extend(cand[arm.are_free(cand)])
    arm.num_checks = n0
    seeds = np.vstack([start, goal, np.array(extra[:num_seeds]).reshape(-1, num_links)])
    return _check_free(ToyScene(arm, start, goal, seeds, f"planar_arm_{num_links}link"))
