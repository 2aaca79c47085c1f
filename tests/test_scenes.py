"""Scene format (JSON round trip, validation, atomic writes), MotionBenchMaker loader, generators, bimanual
scenes."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge.errors import FileFormatError, InvalidInputError
from gcsbridge.robots.model import load_robot
from gcsbridge.scenes import (
    SCENE_FORMAT,
    Obstacle,
    Pose,
    Scene,
    load_mbm_problem,
    load_mbm_problems,
    mbm_scene_names,
    read_scene,
    write_scene,
)
from _shims import import_shim

finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


@st.composite
def obstacles(draw):
    kind = draw(st.sampled_from(["box", "sphere", "cylinder", "capsule"]))
    center = draw(st.lists(finite, min_size=3, max_size=3))
    q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
    if np.linalg.norm(q) < 0.1:
        q = np.array([1.0, 0, 0, 0])
    q = q / np.linalg.norm(q)
    pos = st.floats(0.01, 2.0)
    kw = {}
    if kind == "box":
        kw["half_extents"] = draw(st.lists(pos, min_size=3, max_size=3))
    else:
        kw["radius"] = draw(pos)
    if kind in ("cylinder", "capsule"):
        kw["length"] = draw(pos)
    return Obstacle(kind, center, q, name=draw(st.text(max_size=5)), **kw)


def _limits(robot):
    r = load_robot(robot)
    return np.asarray(r.lower, float), np.asarray(r.upper, float)


@st.composite
def scenes(draw):
    robot = draw(st.sampled_from(["panda", "iiwa14", "dual_iiwa14"]))
    lo, hi = _limits(robot)
    # configurations inside the robot's joint limits (checked when the scene is made)
    cfg = st.tuples(*[st.floats(float(a), float(b), allow_nan=False) for a, b in zip(lo, hi)]).map(list)
    has_limits = draw(st.booleans())
    return Scene(
        robot=robot,
        base_pose=Pose(draw(st.lists(finite, min_size=3, max_size=3)), [np.cos(0.3), 0, 0, np.sin(0.3)]),
        obstacles=draw(st.lists(obstacles(), max_size=4)),
        start=draw(cfg),
        goals=draw(st.lists(cfg, min_size=1, max_size=3)),
        name=draw(st.text(max_size=8)),
        joint_limits=(lo.tolist(), hi.tolist()) if has_limits else None,
        seeds=draw(st.lists(cfg, max_size=3)) or None,
        metadata={"k": draw(st.integers()), "flags": [True, None]},
    )


# ------------------------------------------------------------------------------------------------ format
@given(scene=scenes())
def test_json_round_trip(scene):
    again = Scene.from_json(scene.to_json())
    assert again == scene
    assert again.to_dict().keys() == scene.to_dict().keys()
    assert Scene.from_json(again.to_json()) == scene
    for a, b in zip(again.obstacles, scene.obstacles):
        np.testing.assert_allclose(a.rotation, b.rotation, rtol=0, atol=1e-12)
    if scene.start is not None:
        np.testing.assert_array_equal(again.start, scene.start)


def test_save_load_round_trip_and_atomic(tmp_path, monkeypatch):
    scene = load_mbm_problem("table_pick", 0)
    path = scene.save(tmp_path / "sub" / "scene.json")
    assert read_scene(path) == scene == Scene.load(path)
    assert json.loads(path.read_text())["format"] == SCENE_FORMAT
    before = path.read_text()
    other = load_mbm_problem("cage", 0)
    # a failure while replacing the file leaves the old file intact and no temporary behind
    import gcsbridge.scenes.format as fmt

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(fmt.os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        write_scene(other, path)
    monkeypatch.undo()
    assert path.read_text() == before
    assert sorted(os.listdir(path.parent)) == ["scene.json"]
    write_scene(other, path)
    assert read_scene(path) == other


def test_relative_urdf_path_resolved(tmp_path):
    scene = Scene("robots/arm.urdf", goals=[[0.0]])
    p = scene.save(tmp_path / "s.json")
    assert read_scene(p).robot == str((tmp_path / "robots" / "arm.urdf").resolve())


def test_obstacles_in_base_frame():
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    scene = Scene("panda", {"xyz": [0, 0.5, 0], "quat_wxyz": [c, 0, 0, s]},
                  [Obstacle("box", [1.0, 0.0, 0.2], half_extents=[0.1, 0.2, 0.3])], goals=[Q0])
    (o,) = scene.obstacles_in_base_frame()
    np.testing.assert_allclose(o.center, [-0.5, -1.0, 0.2], atol=1e-12)
    # world = base_pose * local: composing back gives the original pose
    R = scene.base_pose.rotation @ o.rotation
    np.testing.assert_allclose(R, np.eye(3), atol=1e-12)
    assert Scene("panda", goals=[Q0]).obstacles_in_base_frame() == []


Q0 = [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]  # a Panda configuration inside its joint limits


def _doc(**over):
    d = {"format": SCENE_FORMAT, "robot": "panda", "start": Q0, "goals": [Q0], "obstacles": []}
    d.update(over)
    return json.dumps(d)


@pytest.mark.parametrize(
    "text, field",
    [
        ("{not json", "malformed"),
        (json.dumps({"robot": "panda"}), "'format'"),
        (_doc(format="gcsbridge-scene/0"), "'format'"),
        (_doc(obstacles=[{"type": "cone", "center": [0, 0, 0]}]), "obstacles\\[0\\].*unknown obstacle type"),
        (_doc(obstacles=[{"type": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1],
                          "quat_wxyz": [1, 1, 0, 0]}]),
         "obstacles\\[0\\].*unit quaternion"),
        (_doc(obstacles=[{"type": "sphere", "center": [0, 0]}]), "obstacles\\[0\\]"),
        (_doc(obstacles=[{"type": "sphere", "center": [0, 0, 0]}]), "obstacles\\[0\\].*radius"),
        (_doc(base_pose={"xyz": [0, 0, 0], "quat_wxyz": [2, 0, 0, 0]}), "base_pose.quat_wxyz"),
        (_doc(goals=[[1.0, 2.0, 3.0]]), "goals\\[0\\].*expected 7 values"),
        (_doc(goals=[1.0, 2.0]), "'goals'"),
        (_doc(start=[0.0, "a"]), "'start'"),
        (_doc(seeds=[[0.0]]), "'seeds'"),
        (_doc(goals=[[float("nan"), 0.0]]).replace("NaN", "NaN"), "NaN"),
        (_doc(start=[0.0, 5.0] + Q0[2:], joint_limits={"lower": [-1] * 7, "upper": [1] * 7}),
         "'start'.*outside"),
        (_doc(joint_limits={"lower": [1] * 7, "upper": [0] * 7}), "joint_limits"),
        (_doc(robot="pandaa"), "'robot'.*unknown robot 'pandaa'"),
        (_doc(start=[0.0] * 6), "'start'.*expected 7 values"),
        (_doc(goals=[[100.0] * 7]), "'goals\\[0\\]'.*joint 0 = 100 is outside"),
        (_doc(units={"length": "mm", "angle": "rad"}), "units"),
        (_doc(colour="red"), "unknown fields"),
        (json.dumps({"format": SCENE_FORMAT, "robot": "panda", "obstacles": []}), "'goals'"),
        (json.dumps({"format": SCENE_FORMAT, "goals": [], "obstacles": []}), "'robot'"),
    ],
)
def test_bad_files_raise_file_format_error_naming_the_field(text, field):
    with pytest.raises(FileFormatError, match=field):
        Scene.from_json(text)


def test_bad_python_input_names_the_field():
    with pytest.raises(InvalidInputError, match="goals"):
        Scene("panda", start=Q0, goals=Q0)
    with pytest.raises(InvalidInputError, match="obstacles\\[0\\]"):
        Scene("panda", obstacles=["box"], goals=[])
    with pytest.raises(InvalidInputError, match="robot"):
        Scene("", goals=[])
    with pytest.raises(InvalidInputError, match="metadata"):
        Scene("panda", goals=[], metadata={"x": float("nan")})


def test_robot_name_dimension_and_joint_limits_checked_when_the_scene_is_made():
    """Issue 15: a typo in the robot, a 6-value start, or a start outside the robot's limits fail at load
    time, blaming the field the user gave, with plain numbers."""
    with pytest.raises(InvalidInputError, match="'robot'.*unknown robot 'pandaa'.*'panda'"):
        Scene("pandaa", start=Q0, goals=[Q0])
    with pytest.raises(InvalidInputError, match="'start': expected 7 values per configuration, got 6"):
        Scene("panda", start=Q0[:6], goals=[Q0])
    with pytest.raises(InvalidInputError, match="'goals\\[1\\]': expected 7"):
        Scene("panda", start=Q0, goals=[Q0, Q0[:6]])
    lo, hi = _limits("panda")
    with pytest.raises(InvalidInputError) as err:
        Scene("panda", start=[100.0] * 7, goals=[Q0])
    msg = str(err.value)
    assert "'start'" in msg and "joint 0 = 100 is outside the joint limits of robot 'panda'" in msg
    assert f"[{lo[0]:.6g}, {hi[0]:.6g}]" in msg and "np.float64" not in msg and "and 6 more" in msg
    # the scene's own joint_limits take precedence over the robot's
    Scene("panda", start=[3.5] + Q0[1:], goals=[Q0], joint_limits=([-4.0] * 7, [4.0] * 7))
    with pytest.raises(InvalidInputError, match="'joint_limits.lower': expected 7 values"):
        Scene("panda", goals=[Q0], joint_limits=([-4.0] * 6, [4.0] * 6))
    # a URDF path is checked when the robot is loaded, not here
    Scene("robots/arm.urdf", goals=[[0.0]])


def test_read_missing_file(tmp_path):
    with pytest.raises(FileFormatError, match="cannot read"):
        read_scene(tmp_path / "nope.json")


# ------------------------------------------------------------------------------------------------
# MotionBenchMaker
FAMILIES = ["bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick",
            "table_under_pick"]


def test_mbm_scene_names():
    assert list(mbm_scene_names()) == FAMILIES


@pytest.mark.parametrize("family", FAMILIES)
def test_mbm_problems_load_with_vamp_cylinders(family):
    problems = load_mbm_problems(family)
    assert len(problems) == 5
    raw = json.loads(
        (__import__("importlib").resources.files("gcsbridge.scenes")
         / f"data/mbm_sample/{family}.json").read_text()
    )
    for scene, p in zip(problems, raw["problems"]):
        assert scene.robot == "panda" and scene.dim == 7 and len(scene.goals) == 1
        assert scene.metadata["valid"] == p["valid"] and scene.metadata["goals_valid"] == p["goals_valid"]
        assert scene.metadata["index"] == p["index"]
        np.testing.assert_array_equal(scene.start, p["start"])
        assert len(scene.obstacles) == len(p["obstacles"])
        for o, r in zip(scene.obstacles, p["obstacles"]):
            assert o.name == r["name"]
            np.testing.assert_allclose(o.rotation, np.array(r["rotation"]), atol=1e-9)
            if r["type"] == "cylinder":
                if family == "box":
                    assert o.type == "box"
                    np.testing.assert_allclose(o.half_extents, r["vamp_half_extents"])
                    np.testing.assert_allclose(o.half_extents, [r["radius"], r["radius"], r["length"] / 2])
                else:
                    assert o.type == "capsule" and o.radius == r["radius"] and o.length == r["length"]
            else:
                assert o.type == "box"
                np.testing.assert_allclose(2 * o.half_extents, r["size"])
    kept = load_mbm_problems(family, cylinders="cylinder")
    assert all(o.type in ("box", "cylinder") for s in kept for o in s.obstacles)


def test_mbm_problem_index_and_errors():
    s = load_mbm_problem("cage", 2)
    assert s.metadata["index"] == 3 and s.name == "mbm/cage/0003"
    with pytest.raises(InvalidInputError, match="index"):
        load_mbm_problem("cage", 5)
    with pytest.raises(InvalidInputError, match="unknown MotionBenchMaker scene"):
        load_mbm_problem("kitchen", 0)
    with pytest.raises(InvalidInputError, match="cylinders"):
        load_mbm_problems("cage", cylinders="mesh")


# ------------------------------------------------------------------------------------------------ generators
from gcsbridge.scenes import (  # noqa: E402
    FAMILIES as GEN_FAMILIES,
    bimanual_obstacles,
    bimanual_shelves_scene,
    dual_panda_scene,
    family_ranges,
    generate_scene,
    make_checker,
)

# the sphere checker ships with the package: a broken import must fail, not skip
import gcsbridge.collision.spheres  # noqa: F401


def test_generate_scene_deterministic_without_checker():
    for family in GEN_FAMILIES:
        a = generate_scene(family, 11, checker_factory=None)
        b = generate_scene(family, 11, checker_factory=None)
        c = generate_scene(family, 12, checker_factory=None)
        assert a == b and a != c
        assert a.metadata["family"] == family and not a.metadata["validated"]


@given(seed=st.integers(0, 2**32 - 1))
@pytest.mark.parametrize("family", GEN_FAMILIES)
def test_generated_scene_within_sample_ranges(family, seed):
    info = family_ranges(family)
    scene = generate_scene(family, seed, checker_factory=None)
    obs = {o.name: o for o in scene.obstacles}
    ref = obs[info["reference"]]
    az = float(np.arctan2(ref.center[1], ref.center[0]))
    lo_az, hi_az = info["azimuth"]
    assert lo_az - 0.05 <= az <= hi_az + 0.05
    R0 = ref.rotation
    assert sorted(obs) == sorted(info["objects"])
    for name, o in obs.items():
        rng_o = info["objects"][name]
        p = R0.T @ (o.center - ref.center)
        # within the samples' local range, up to the furniture jitter (1 cm, 0.02 rad: <= 2.5 cm at 1 m)
        assert np.all(p >= rng_o["lo"][:3] - 0.03) and np.all(p <= rng_o["hi"][:3] + 0.03), name
        assert o.type in ("box", "capsule")
    lower, upper = scene.joint_limits
    assert np.all(scene.start >= lower) and np.all(scene.start <= upper)


@pytest.mark.parametrize("family", GEN_FAMILIES)
def test_generated_scene_valid_and_deterministic(family):
    a = generate_scene(family, 5)
    assert a == generate_scene(family, 5)
    checker = make_checker(a)
    assert checker.is_free(a.start)
    assert np.all(checker.are_free(np.array(a.goals)))
    assert a.metadata["validated"]
    # the JSON round trip keeps everything the checker needs
    assert Scene.from_json(a.to_json()) == a


def test_generate_scene_bad_input():
    with pytest.raises(InvalidInputError, match="unknown scene family"):
        generate_scene("kitchen", 0)
    with pytest.raises(InvalidInputError, match="max_attempts"):
        generate_scene("cage", 0, max_attempts=0)
    with pytest.raises(InvalidInputError, match="move_probability"):
        generate_scene("cage", 0, move_probability=2.0)


def test_generate_scene_gives_up_with_in_collision_error():
    from gcsbridge.errors import InCollisionError

    class AlwaysColliding:
        def are_free(self, Q):
            return np.zeros(len(Q), dtype=bool)

    with pytest.raises(InCollisionError, match="3 attempts"):
        generate_scene("cage", 0, checker_factory=lambda s: AlwaysColliding(), max_attempts=3)


@pytest.mark.parametrize("family", FAMILIES)
def test_mbm_flags_agree_with_sphere_checker(family):
    for scene in load_mbm_problems(family):
        c = make_checker(scene)
        assert c.is_free(scene.start) == scene.metadata["start_valid"]
        assert c.are_free(np.array(scene.goals)).tolist() == scene.metadata["goals_valid"]
    fcl = make_checker(scene, backend="fcl")
    assert fcl.are_free(np.vstack([scene.start, *scene.goals])).tolist() == [
        scene.metadata["start_valid"], *scene.metadata["goals_valid"]]
    # Scene.checker is make_checker(scene), built once
    assert scene.checker is scene.checker
    assert scene.checker.is_free(scene.start) == scene.metadata["start_valid"]


# ------------------------------------------------------------------------------------------------ bimanual
def test_bimanual_scene_facts():
    s = bimanual_shelves_scene()
    assert s.robot == "dual_iiwa14" and s.dim == 14
    assert len(s.goals) == 3 and s.seeds.shape == (22, 14)
    assert len(s.metadata["seed_names"]) == 22
    assert s.metadata["seed_names"][-1] == "shelf_2_cross/top_shelf_cross"
    # milestone q0 is the neutral pose and equals seed neutral/neutral
    np.testing.assert_allclose(s.start, [0, -0.2, 0, -1.2, 0, 1.6, 0] * 2)
    np.testing.assert_allclose(s.seeds[s.metadata["seed_names"].index("neutral/neutral")], s.start)
    lo, hi = s.joint_limits
    np.testing.assert_allclose(hi[:7], [2.96706, 2.09440, 2.96706, 2.09440, 2.96706, 2.09440, 3.05433])
    np.testing.assert_allclose(lo, -hi)
    # world AABBs of bimanual_iiwa.md Sec. 3.2
    obs = {o.name: o for o in bimanual_obstacles()}
    expect = {
        "shelves_right_wall": ([0.65, 0.534, 0.0085], [0.95, 0.55, 0.7915]),
        "shelves_left_wall": ([0.65, -0.05, 0.0085], [0.95, -0.034, 0.7915]),
        "shelves_top": ([0.65, -0.05, 0.7915], [0.95, 0.55, 0.8075]),
        "shelves_upper_shelf": ([0.65, -0.05, 0.5232], [0.95, 0.55, 0.5392]),
        "shelves_lower_shelf": ([0.65, -0.05, 0.2609], [0.95, 0.55, 0.2769]),
        "table": ([-0.85, -1.0, -0.2], [1.65, 1.5, 0.0]),
    }
    for name, (lo_, hi_) in expect.items():
        o = obs[name]
        np.testing.assert_allclose(o.center - o.half_extents, lo_, atol=1e-4)
        np.testing.assert_allclose(o.center + o.half_extents, hi_, atol=1e-4)
    for bin_name, (lo_, hi_) in {"binR": ([-0.315, -0.845, 0], [0.315, -0.355, 0.21]),
                                 "binL": ([-0.315, 0.855, 0], [0.315, 1.345, 0.21])}.items():
        parts = [o for n, o in obs.items() if n.startswith(bin_name)]
        assert len(parts) == 5
        np.testing.assert_allclose(np.min([o.center - o.half_extents for o in parts], axis=0), lo_, atol=1e-9)
        np.testing.assert_allclose(np.max([o.center + o.half_extents for o in parts], axis=0), hi_, atol=1e-9)


def test_bimanual_milestones_and_seeds_free_with_filters():
    s = bimanual_shelves_scene()
    c = make_checker(s)
    assert np.all(c.are_free(np.vstack([s.start, *s.goals])))
    assert np.all(c.are_free(s.seeds))
    try:  # the FCL reference on the same primitives agrees
        fcl = make_checker(s, backend="fcl")
    except ImportError:  # pragma: no cover
        fcl = None
    if fcl is not None:
        assert np.all(fcl.are_free(np.vstack([s.start, *s.goals, s.seeds])))
    with pytest.raises(InvalidInputError, match="backend"):
        make_checker(s, backend="vamp")
    # without the obstacle-link filters the base links touch the table: the filters matter
    assert not np.any(make_checker(s.replace(metadata={})).are_free(s.seeds))


def test_dual_panda_scene():
    a = dual_panda_scene()
    assert a == dual_panda_scene(0) and a.robot == "dual_panda" and a.dim == 14 and len(a.goals) == 2
    c = make_checker(a)
    assert np.all(c.are_free(np.vstack([a.start, *a.goals, a.seeds])))
    from gcsbridge.robots import load_robot

    robot = load_robot("dual_panda")
    T = robot.fk(np.array(a.goals))
    tips = [robot.link_names.index(f"panda{k}_panda_grasptarget") for k in (1, 2)]
    z = T[:, tips, 2, 3]
    assert z[0, 0] < 0.6 < z[0, 1] and z[1, 0] > 0.6 > z[1, 1]  # lower/upper and swapped


def test_scenes_obstacles_is_a_deprecated_alias_of_geometry(monkeypatch):
    """The obstacle primitives moved to gcsbridge.geometry; the old module path warns and re-exports them."""
    import gcsbridge.geometry as geometry
    import gcsbridge.scenes as scenes

    old = import_shim(monkeypatch, "gcsbridge.scenes.obstacles", geometry, function=False)
    for name in ("Obstacle", "OBSTACLE_TYPES", "quat_wxyz_to_rotation"):
        assert getattr(old, name) is getattr(geometry, name)
        assert name in old.__all__
    assert scenes.Obstacle is geometry.Obstacle
    assert scenes.quat_wxyz_to_rotation is geometry.quat_wxyz_to_rotation


def test_rotation_quaternion_round_trip():
    """rotation_to_quat_wxyz inverts quat_wxyz_to_rotation (up to the sign of q; w >= 0), checked with
    scipy."""
    from scipy.spatial.transform import Rotation

    from gcsbridge.geometry import quat_wxyz_to_rotation, rotation_to_quat_wxyz

    for R in Rotation.random(200, random_state=5).as_matrix():
        q = rotation_to_quat_wxyz(R)
        assert q[0] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
        assert np.allclose(quat_wxyz_to_rotation(q), R, atol=1e-12)
        x, y, z, w = Rotation.from_matrix(R).as_quat()
        assert np.allclose(np.abs(q), np.abs([w, x, y, z]), atol=1e-12)
