"""Robot models: shipped data, FK against yourdfpy, collision model facts, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import yourdfpy
from hypothesis import given, settings
from hypothesis import strategies as st

from gcsbridge.errors import FileFormatError, InvalidInputError
from gcsbridge.robots import as_pose, load_robot, robot_data_path, robot_names
from gcsbridge.robots import _generate
from gcsbridge.robots.filters import dual_iiwa_obstacle_filters

ROBOTS = {}


def robot(name):
    if name not in ROBOTS:
        ROBOTS[name] = load_robot(name)
    return ROBOTS[name]


def yourdfpy_fk(urdf_path, model, Q):
    u = yourdfpy.URDF.load(urdf_path, load_meshes=False)
    out = np.empty((len(Q), len(model.link_names), 4, 4))
    for i, q in enumerate(Q):
        u.update_cfg(q)
        for j, name in enumerate(model.link_names):
            out[i, j] = u.get_transform(name, model.base_link)
    return out


def test_shipped_files_equal_generator_output():
    for rel, text in _generate.files().items():
        assert robot_data_path(*rel.split("/")).read_text() == text, rel


@pytest.mark.parametrize("name", robot_names())
def test_fk_matches_yourdfpy(name):
    r = robot(name)
    Q = r.sample_uniform(6, rng=1)
    T = r.fk(Q)
    assert T.shape == (6, len(r.link_names), 4, 4)
    ref = yourdfpy_fk(r.urdf_path, r, Q)
    assert np.max(np.abs(T - ref)) < 1e-9


def test_fk_single_and_base_pose():
    r = robot("panda")
    q = r.sample_uniform(1, rng=4)[0]
    T = r.fk(q)
    assert T.shape == (len(r.link_names), 4, 4)
    B = as_pose(([0.1, -0.2, 0.3], [np.cos(0.3), 0.0, 0.0, np.sin(0.3)]))
    np.testing.assert_allclose(r.fk(q, base_pose=B), B @ T, atol=1e-12)
    d = r.fk_dict(q[None])
    np.testing.assert_allclose(d["panda_hand"][0], T[r.link_index("panda_hand")])


def test_panda_facts():
    r = robot("panda")
    assert r.dim == 7 and r.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    li, C, rad = r.spheres
    assert len(rad) == 59
    assert len(r.collision_link_pairs) == 21
    assert len(r.self_collision_sphere_pairs()) == 690
    np.testing.assert_allclose(r.upper[3], 0.0873)
    np.testing.assert_allclose(r.velocity_limits, [2.3925] * 4 + [2.8710] * 3)
    # fingers fixed at 0.065 m
    T = r.fk(np.zeros(7))
    rel = np.linalg.inv(T[r.link_index("panda_hand")]) @ T[r.link_index("panda_leftfinger")]
    np.testing.assert_allclose(rel[:3, 3], [0, 0.065, 0.0584], atol=1e-12)
    assert r.mesh_urdf_path is not None and r.static_links == ("panda_link0",)


def test_iiwa_facts():
    r = robot("iiwa14")
    kinds = [p.kind for p in r.primitives]
    arm = [p for p in r.primitives if p.link.startswith("iiwa_link")]
    assert len(arm) == 13 and kinds.count("cylinder") == 1 and kinds.count("box") == 3
    np.testing.assert_allclose(r.upper, [2.96705972839, 2.09439510239] * 3 + [3.05432619099])
    np.testing.assert_allclose(r.velocity_limits,
                               [1.48353, 1.48353, 1.74533, 1.30900, 2.26893, 2.35619, 2.35619],
                               atol=1e-5)
    pairs = {frozenset(p) for p in r.collision_link_pairs}
    assert frozenset(("iiwa_link_0", "iiwa_link_4")) in pairs
    assert frozenset(("iiwa_link_2", "iiwa_link_6")) in pairs
    assert frozenset(("iiwa_link_3", "iiwa_link_6")) not in pairs
    assert frozenset(("iiwa_link_5", "wsg_body")) not in pairs


def test_dual_iiwa_composition():
    r = robot("dual_iiwa14")
    single = robot("iiwa14")
    assert r.dim == 14
    q1, q2 = single.sample_uniform(2, rng=3)
    T = r.fk(np.concatenate([q1, q2]))
    Ts = single.fk(np.stack([q1, q2]))
    i7 = single.link_index("wsg_body")
    np.testing.assert_allclose(T[r.link_index("iiwa1_wsg_body")], Ts[0, i7], atol=1e-12)
    shifted = Ts[1, i7].copy()
    shifted[:3, 3] += [0, 0.5, 0]
    np.testing.assert_allclose(T[r.link_index("iiwa2_wsg_body")], shifted, atol=1e-12)
    pairs = {frozenset(p) for p in r.collision_link_pairs}
    assert frozenset(("iiwa1_iiwa_link_2", "iiwa2_iiwa_link_1")) not in pairs
    assert frozenset(("iiwa1_iiwa_link_2", "iiwa2_iiwa_link_2")) in pairs
    f = dual_iiwa_obstacle_filters(table=["table"], shelves=["s"])
    assert ("table", "iiwa2_iiwa_link_2") in f and ("table", "iiwa2_iiwa_link_1") not in f
    assert ("s", "iiwa1_iiwa_link_3") in f


def test_dual_panda_composition():
    r = robot("dual_panda")
    assert r.dim == 14 and len(r.spheres[2]) == 118
    T = r.fk(np.zeros(14))
    np.testing.assert_allclose(T[r.link_index("panda2_panda_link0")][:3, 3], [0, 0.8, 0])


def test_sampling_deterministic():
    r = robot("panda")
    np.testing.assert_array_equal(r.sample_uniform(5, rng=7), r.sample_uniform(5, rng=7))
    assert not np.array_equal(r.sample_uniform(5, rng=7), r.sample_uniform(5, rng=8))


# ------------------------------------------------------------------------------------------------------------
# general URDFs: prismatic, continuous, mimic, arbitrary axes and origins (hypothesis)
# ------------------------------------------------------------------------------------------------------------
def _urdf(axes, origins, rpys, types):
    links = "".join(f'<link name="l{i}"><collision><geometry><sphere '
                    'radius="0.05"/></geometry></collision></link>'
                    for i in range(len(axes) + 1))
    joints = []
    for i, (a, o, r, t) in enumerate(zip(axes, origins, rpys, types)):
        a = np.asarray(a) / np.linalg.norm(a)  # URDF axes are unit vectors
        lim = '<limit lower="-1.5" upper="1.5" velocity="1" effort="1"/>' if t != "continuous" else ""
        mimic = '<mimic joint="j0" multiplier="0.5" offset="0.1"/>' if t == "mimic" else ""
        jt = "revolute" if t == "mimic" else t
        joints.append(
            f'<joint name="j{i}" type="{jt}"><parent link="l{i}"/><child link="l{i + 1}"/>'
            f'<origin xyz="{o[0]} {o[1]} {o[2]}" rpy="{r[0]} {r[1]} {r[2]}"/><axis xyz="{a[0]} {a[1]} '
            f'{a[2]}"/>'
            f"{lim}{mimic}</joint>")
    return f'<robot name="t">{links}{"".join(joints)}</robot>'


vec = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3)


@settings(deadline=None)
@given(axes=st.lists(vec.filter(lambda v: np.linalg.norm(v) > 0.1), min_size=4, max_size=4),
       origins=st.lists(vec, min_size=4, max_size=4), rpys=st.lists(vec, min_size=4, max_size=4),
       types=st.lists(st.sampled_from(["revolute", "prismatic", "continuous", "fixed"]), min_size=3,
                      max_size=3),
       seed=st.integers(0, 2**16))
def test_fk_general_urdf_matches_yourdfpy(tmp_path_factory, axes, origins, rpys, types, seed):
    path = tmp_path_factory.mktemp("urdf") / "t.urdf"
    path.write_text(_urdf(axes, origins, rpys, ["revolute"] + types[:2] + ["mimic"] if types[2] == "fixed"
                          else ["revolute"] + types))
    r = load_robot(path)
    Q = r.sample_uniform(3, rng=seed)
    ref = yourdfpy_fk(str(path), r, Q)
    assert np.max(np.abs(r.fk(Q) - ref)) < 1e-9
    assert r.collision_link_pairs  # adjacency filtering leaves non-adjacent pairs


# ------------------------------------------------------------------------------------------------------------
# bad input
# ------------------------------------------------------------------------------------------------------------
def test_bad_files(tmp_path):
    p = tmp_path / "bad.urdf"
    p.write_text("<robot name='x'><link name='a'/><joint name='j' type='fixed'><parent link='a'/>")
    with pytest.raises(FileFormatError, match="bad.urdf"):
        load_robot(p)
    p.write_text("<robot name='x'><link name='a'/><joint name='j' type='fixed'><parent link='a'/>"
                 "<child link='ghost'/></joint></robot>")
    with pytest.raises(FileFormatError, match="ghost"):
        load_robot(p)
    p.write_text("<robot name='x'><link name='a'/><link name='b'/></robot>")
    with pytest.raises(FileFormatError, match="root"):
        load_robot(p)
    with pytest.raises(FileFormatError, match="unknown robot"):
        load_robot("no_such_robot")
    s = tmp_path / "x.srdf"
    s.write_text("<robot name='panda'><disable_collisions link1='panda_link0' link2='nope'/></robot>")
    with pytest.raises(FileFormatError, match="nope"):
        load_robot(robot("panda").urdf_path, srdf=s)


def test_bad_configurations():
    r = robot("panda")
    with pytest.raises(InvalidInputError, match="7 joints"):
        r.validate_configs(np.zeros((2, 6)))
    with pytest.raises(InvalidInputError, match="NaN"):
        r.validate_configs([np.nan] * 7)
    with pytest.raises(InvalidInputError, match="panda_joint4"):
        r.validate_configs(np.zeros(7) + [0, 0, 0, 1.0, 0, 0, 0])
    with pytest.raises(InvalidInputError):
        as_pose(np.diag([1.0, 2.0, 1.0, 1.0]))
