"""Bimanual scenes: the dual-iiwa shelves + bins + table scene of Marcucci et al. 2023, and a dual-Panda
scene.

**Bimanual iiwa** (:func:`bimanual_shelves_scene`; GCS-Bridging Table I). Facts from
RobotLocomotion/gcs-science-robotics (``models/``, ``reproduction/bimanual/helpers.py``, MIT), restated in our
own words and numbers in this module and in ``data/bimanual_iiwa/configurations.json``:

* robot ``"dual_iiwa14"``: iiwa 1 welded at the world origin, iiwa 2 at ``(0, 0.5, 0)``; ``q`` = arm 1 joints
  1-7, then arm 2 joints 1-7; joint limits
  ``+-[2.96706, 2.09440, 2.96706, 2.09440, 2.96706, 2.09440, 3.05433]`` rad per arm (iiwa14 URDF after Drake
  PR #16003);
* shelves at ``(0.8, 0.25, 0.4)``: two walls 0.3 x 0.016 x 0.783 at local ``y = +-0.292`` and three boards
  0.3 x 0.6 x 0.016 at local ``z = 0.3995, 0.13115, -0.13115`` (the bottom board has no collision geometry);
* bins ``binR`` at ``(0, -0.6, 0)`` and ``binL`` at ``(0, 1.1, 0)``, both turned 90 deg about z: front/back
  walls 0.05 x 0.63 x 0.21 at local ``x = +-0.22``, sides 0.49 x 0.05 x 0.21 at local ``y = +-0.29`` (wall
  centres at height 0.105), bottom 0.49 x 0.63 x 0.015 at height 0.0075;
* table ``[-0.85, -1.0, -0.2]`` -- ``[1.65, 1.5, 0.0]`` (top surface at z = 0);
* obstacle--robot collision filters of ``filterCollsionGeometry`` (mirrored per arm; arm 1's own bin is binR,
  arm 2's is binL): links 0-3 vs the shelves; own bin vs links 0 and 2 (link 1 is missing in the original, a
  typo we keep); far bin vs links 0-4; table vs links 0 and 2. They are stored as ``[obstacle, link]`` pairs
  in ``metadata["ignored_obstacle_links"]`` and applied by :func:`~gcsbridge.scenes.make_checker`.
  (The robot's own self-collision filters live in the robot model.)
* 4 milestones (start = q0 neutral, goals = q1 middle shelf, q2 crossed, q3 over the bins: planned in sequence
  0 -> 1 -> 2 -> 3) and the 22 active IRIS seeds of ``getConfigurationSeeds``. The paper says 26 seeds;
  22 + the 4 milestones = 26 (and milestone q0 equals seed ``neutral/neutral``).

**Dual Panda** (:func:`dual_panda_scene`): our own composition (not from a paper).
"""

from __future__ import annotations

import functools
import json
from importlib import resources
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..geometry import Obstacle
from ..robots import load_robot
from ..typing import RngLike, as_rng
from .checkers import make_checker
from .format import Scene

__all__ = [
    "bimanual_shelves_scene",
    "bimanual_configurations",
    "bimanual_obstacles",
    "dual_panda_scene",
    "IIWA_JOINT_LIMITS",
    "DUAL_PANDA_BASES",
]

IIWA_JOINT_LIMITS = np.array([2.96706, 2.09440, 2.96706, 2.09440, 2.96706, 2.09440, 3.05433])
"""Symmetric iiwa14 position limits (rad), joints 1-7 (the iiwa14 URDF after Drake PR #16003; see the module
docstring)."""

DUAL_PANDA_BASES = ((0.0, 0.0, 0.0), (0.0, 0.8, 0.0))
"""Base positions (m) of the two Pandas of ``load_robot("dual_panda")`` (both facing +x)."""

_ID = [1.0, 0.0, 0.0, 0.0]


def _aabb(name: str, lo, hi) -> Obstacle:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return Obstacle("box", (lo + hi) / 2.0, _ID, half_extents=(hi - lo) / 2.0, name=name)


def _box(name: str, center, size) -> Obstacle:
    return Obstacle("box", center, _ID, half_extents=np.asarray(size, float) / 2.0, name=name)


@functools.lru_cache(maxsize=None)
def bimanual_configurations() -> dict[str, Any]:
    """The package's ``bimanual_iiwa/configurations.json``: milestones, the 22 seeds, the 5 inactive seeds."""
    text = resources.files("gcsbridge.scenes").joinpath("data/bimanual_iiwa/configurations.json").read_text()
    return json.loads(text)


def bimanual_obstacles() -> list[Obstacle]:
    """The shelves, the two bins and the table as 16 world-frame, axis-aligned boxes (names as in the module
    doc)."""
    obs = []
    # shelves at (0.8, 0.25, 0.4), yaw 0
    sx, sy, sz = 0.8, 0.25, 0.4
    for side, y in (("right_wall", 0.292), ("left_wall", -0.292)):
        obs.append(_box(f"shelves_{side}", [sx, sy + y, sz], [0.3, 0.016, 0.783]))
    for board, z in (("top", 0.3995), ("upper_shelf", 0.13115), ("lower_shelf", -0.13115)):
        obs.append(_box(f"shelves_{board}", [sx, sy, sz + z], [0.3, 0.6, 0.016]))
    # bins, yaw 90 deg: local (x, y) -> world (-y, x), extents swap
    for bin_name, by in (("binR", -0.6), ("binL", 1.1)):
        obs.append(_box(f"{bin_name}_front", [0.0, by + 0.22, 0.105], [0.63, 0.05, 0.21]))
        obs.append(_box(f"{bin_name}_back", [0.0, by - 0.22, 0.105], [0.63, 0.05, 0.21]))
        obs.append(_box(f"{bin_name}_side_a", [-0.29, by, 0.105], [0.05, 0.49, 0.21]))
        obs.append(_box(f"{bin_name}_side_b", [0.29, by, 0.105], [0.05, 0.49, 0.21]))
        obs.append(_box(f"{bin_name}_bottom", [0.0, by, 0.0075], [0.63, 0.49, 0.015]))
    obs.append(_aabb("table", [-0.85, -1.0, -0.2], [1.65, 1.5, 0.0]))
    return obs


def _bimanual_filters(obstacles: list[Obstacle]) -> list[list[str]]:
    """``[obstacle name, link name]`` pairs not checked (gcs-science-robotics ``filterCollsionGeometry``)."""
    pairs = []
    names = [o.name for o in obstacles]
    for arm, own, far in ((1, "binR", "binL"), (2, "binL", "binR")):
        link = [f"iiwa{arm}_iiwa_link_{i}" for i in range(8)]
        for n in names:
            if n.startswith("shelves_"):
                pairs += [[n, link[i]] for i in range(4)]
            elif n.startswith(own + "_"):
                pairs += [[n, link[i]] for i in (0, 2)]
            elif n.startswith(far + "_"):
                pairs += [[n, link[i]] for i in range(5)]
            elif n == "table":
                pairs += [[n, link[i]] for i in (0, 2)]
    return pairs


def bimanual_shelves_scene() -> Scene:
    """The dual-iiwa shelves + bins + table scene (GCS-Bridging Table I; Marcucci et al. 2023).

    Returns
    -------
    Scene
        Robot ``"dual_iiwa14"`` (identity base pose; the second arm's base offset is in the robot model), the
        16 obstacles of :func:`bimanual_obstacles`, ``start`` = milestone q0 and ``goals`` = [q1, q2, q3]
        (planned in sequence), the 22 seeds (names in ``metadata["seed_names"]``), joint limits
        :data:`IIWA_JOINT_LIMITS` per arm, and the collision filters in
        ``metadata["ignored_obstacle_links"]``.
    """
    cfg = bimanual_configurations()
    obstacles = bimanual_obstacles()
    lim = np.concatenate([IIWA_JOINT_LIMITS, IIWA_JOINT_LIMITS])
    milestones = [np.array(m["q"], float) for m in cfg["milestones"]]
    return Scene(
        robot="dual_iiwa14",
        base_pose=None,
        obstacles=obstacles,
        start=milestones[0],
        goals=milestones[1:],
        name="bimanual_iiwa_shelves",
        joint_limits=(-lim, lim),
        seeds=np.array([s["q"] for s in cfg["seeds"]], float),
        metadata={
            "source": "Marcucci et al., Science Robotics 2023 (RobotLocomotion/gcs-science-robotics, MIT)",
            "milestone_names": [m["name"] for m in cfg["milestones"]],
            "seed_names": [s["name"] for s in cfg["seeds"]],
            "goals_are_sequential": True,
            "ignored_obstacle_links": _bimanual_filters(obstacles),
            "velocity_limit_scale": 0.6,
        },
    )


# ------------------------------------------------------------------------------------------------------------
def dual_panda_obstacles() -> list[Obstacle]:
    """Obstacles of :func:`dual_panda_scene`: a table and a two-compartment shelf shared by both arms.

    World frame (m): table top ``x in [0.25, 1.05]``, ``y in [-0.6, 1.4]``, top surface at ``z = 0``; shelf
    on the table centred at ``(0.75, 0.4)``: depth 0.3 (x from 0.6 to 0.9), width 0.9 (y from -0.05 to 0.85),
    boards 0.02 thick with top faces at z = 0.3 and 0.6 plus a roof at z = 0.9, two side walls and a back
    wall.
    """
    obs = [_aabb("table", [0.25, -0.6, -0.04], [1.05, 1.4, 0.0])]
    x0, x1, y0, y1 = 0.6, 0.9, -0.05, 0.85
    for name, z in (("shelf_lower", 0.3), ("shelf_upper", 0.6), ("shelf_roof", 0.9)):
        obs.append(_aabb(name, [x0, y0, z - 0.02], [x1, y1, z]))
    obs.append(_aabb("shelf_wall_right", [x0, y0 - 0.02, 0.0], [x1, y0, 0.92]))
    obs.append(_aabb("shelf_wall_left", [x0, y1, 0.0], [x1, y1 + 0.02, 0.92]))
    obs.append(_aabb("shelf_back", [x1, y0 - 0.02, 0.0], [x1 + 0.02, y1 + 0.02, 0.92]))
    return obs


_PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def _hand_targets_free(arm_q: np.ndarray, base_xyz, boxes: list[tuple[np.ndarray, np.ndarray]]):
    """Which 7-D Panda configurations put the grasp target inside one of the axis-aligned ``boxes``
    (world)."""
    robot = load_robot("panda")
    T = robot.fk(arm_q, base_pose=np.asarray(base_xyz, float))
    p = T[:, robot.link_names.index("panda_grasptarget"), :3, 3]
    inside = np.zeros((len(boxes), arm_q.shape[0]), dtype=bool)
    for k, (lo, hi) in enumerate(boxes):
        inside[k] = np.all((p >= lo) & (p <= hi), axis=1)
    return inside


def dual_panda_scene(rng: RngLike = None, *, num_seeds: int = 6, max_samples: int = 200_000) -> Scene:
    """Two Pandas (bases at ``(0, 0, 0)`` and ``(0, 0.8, 0)``, facing +x) sharing a table and a shelf.

    The obstacles are :func:`dual_panda_obstacles`. Start: both arms in the Panda "ready" pose
    ``[0, -0.785, 0, -2.356, 0, 1.571, 0.785]``. Goals (found by seeded rejection sampling, then checked with
    the 14-D sphere checker including arm--arm collisions): goal 0 has arm 1's grasp target in the lower
    compartment and arm 2's in the upper one; goal 1 the other way round. Seeds: start, goals and
    ``num_seeds`` further free configurations. Deterministic under ``rng`` (default seed 0).

    Raises
    ------
    InvalidInputError
        If no goal is found within ``max_samples`` samples per arm.
    """
    gen = as_rng(0 if rng is None else rng)
    obstacles = dual_panda_obstacles()
    scene = Scene(robot="dual_panda", obstacles=obstacles, start=np.concatenate([_PANDA_READY, _PANDA_READY]),
                  goals=[], name="dual_panda_shelf")
    checker = make_checker(scene)
    lo, hi = checker.lower, checker.upper
    compartments = [
        (np.array([0.65, 0.0, 0.33]), np.array([0.85, 0.8, 0.5])),  # lower compartment (z 0.30-0.58)
        (np.array([0.65, 0.0, 0.63]), np.array([0.85, 0.8, 0.8])),  # upper compartment (z 0.60-0.88)
    ]
    single = [make_checker(Scene(robot="panda", base_pose={"xyz": b}, obstacles=obstacles, goals=[]))
              for b in DUAL_PANDA_BASES]
    found: dict[tuple[int, int], list[np.ndarray]] = {}
    batch = 4096
    for arm in (0, 1):
        for comp in (0, 1):
            found[(arm, comp)] = []
        drawn = 0
        while drawn < max_samples and min(len(found[(arm, c)]) for c in (0, 1)) < 4:
            Q = gen.uniform(lo[7 * arm: 7 * arm + 7], hi[7 * arm: 7 * arm + 7], size=(batch, 7))
            drawn += batch
            inside = _hand_targets_free(Q, DUAL_PANDA_BASES[arm], compartments)
            for comp in (0, 1):
                cand = Q[inside[comp]]
                if cand.shape[0]:
                    found[(arm, comp)].extend(cand[single[arm].are_free(cand)])
    goals = []
    for a_comp, b_comp in ((0, 1), (1, 0)):
        goal = None
        for qa in found[(0, a_comp)]:
            for qb in found[(1, b_comp)]:
                q = np.concatenate([qa, qb])
                if checker.is_free(q):
                    goal = q
                    break
            if goal is not None:
                break
        if goal is None:
            raise InvalidInputError("dual_panda_scene: no collision-free goal found; raise max_samples")
        goals.append(goal)
    extra: list[np.ndarray] = []
    while len(extra) < num_seeds:
        Q = gen.uniform(lo, hi, size=(256, 14))
        extra.extend(Q[checker.are_free(Q)])
    seeds = np.vstack([scene.start[None], np.array(goals), np.array(extra[:num_seeds]).reshape(-1, 14)])
    return scene.replace(
        goals=goals,
        seeds=seeds,
        metadata={
            "source": "gcsbridge composition (not from a paper)",
            "base_positions": [list(b) for b in DUAL_PANDA_BASES],
            "goal_description": ["arm 1 lower / arm 2 upper compartment",
                                 "arm 1 upper / arm 2 lower compartment"],
        },
    )
