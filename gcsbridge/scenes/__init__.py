"""Scene format (JSON) and seeded scene generators; 2-D/3-D toy scenes.

Toy scenes (:mod:`gcsbridge.scenes.toys`) come with exact checkers; robot scenes (:class:`Scene`) are built by
the MotionBenchMaker loader (:mod:`gcsbridge.scenes.mbm`), the generators (:mod:`gcsbridge.scenes.generators`)
and the bimanual scenes (:mod:`gcsbridge.scenes.bimanual`). :func:`make_checker`
(:mod:`gcsbridge.scenes.checkers`) builds a scene's collision checker; the obstacle primitives re-exported
here live in :mod:`gcsbridge.geometry`.
"""

from .bimanual import bimanual_configurations, bimanual_obstacles, bimanual_shelves_scene, dual_panda_scene
from ..geometry import OBSTACLE_TYPES, Obstacle, quat_wxyz_to_rotation
from .checkers import make_checker
from .format import SCENE_FORMAT, Pose, Scene, read_scene, write_scene
from .generators import FAMILIES, family_ranges, generate_scene
from .mbm import load_mbm_problem, load_mbm_problems, mbm_scene_names
from .toys import (
    ToyScene,
    cross_cspace,
    maze_2d,
    narrow_passage_2d,
    narrow_passage_3d,
    planar_arm_scene,
    two_rooms_2d,
)

__all__ = [
    "bimanual_configurations",
    "bimanual_obstacles",
    "bimanual_shelves_scene",
    "dual_panda_scene",
    "FAMILIES",
    "family_ranges",
    "generate_scene",
    "make_checker",
    "SCENE_FORMAT",
    "Pose",
    "Scene",
    "read_scene",
    "write_scene",
    "load_mbm_problem",
    "load_mbm_problems",
    "mbm_scene_names",
    "OBSTACLE_TYPES",
    "Obstacle",
    "quat_wxyz_to_rotation",
    "ToyScene",
    "cross_cspace",
    "maze_2d",
    "narrow_passage_2d",
    "narrow_passage_3d",
    "planar_arm_scene",
    "two_rooms_2d",
]
