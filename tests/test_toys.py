"""Toy worlds (gcsbridge.collision.toys) and toy scenes (gcsbridge.scenes.toys): exactness and determinism."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge.collision.toys import (
    Ball,
    Box,
    PlanarArm,
    PointWorld,
    _PolytopeDistance,
    point_segment_distance,
)
from gcsbridge.errors import EmptySetError, InvalidInputError
from gcsbridge.scenes.toys import (
    cross_cspace,
    maze_2d,
    narrow_passage_2d,
    narrow_passage_3d,
    planar_arm_scene,
    two_rooms_2d,
)
from gcsbridge.sets import HPolyhedron
from gcsbridge.testing import check_collision_checker

# ------------------------------------------------------------------------------------------------ strategies
seeds = st.integers(0, 2**32 - 1)
dims = st.sampled_from([2, 3])


def random_rotation(rng: np.random.Generator, dim: int) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(dim, dim)))
    return Q * np.sign(np.diag(R))


def random_obstacle(rng: np.random.Generator, dim: int, kind: str):
    """A random obstacle and a few of its own points (inside, by construction) and its circumradius."""
    c = rng.uniform(-1, 1, size=dim)
    if kind == "ball":
        obs = Ball(c, rng.uniform(0.1, 0.8))
        u = rng.normal(size=(20, dim))
        u *= (rng.uniform(0, 1, size=20) / np.linalg.norm(u, axis=1))[:, None]
        return obs, c + obs.radius * u, c, obs.radius
    if kind == "box":
        obs = Box(c, rng.uniform(0.1, 0.6, size=dim), random_rotation(rng, dim))
        inside = obs.center + (rng.uniform(-1, 1, size=(20, dim)) * obs.half_extents) @ obs.rotation.T
        return obs, inside, c, float(np.linalg.norm(obs.half_extents))
    # polytope: hull of random points
    V = c + rng.uniform(-0.6, 0.6, size=(dim + 4, dim))
    obs = HPolyhedron.from_vertices(V)
    w = rng.dirichlet(np.ones(V.shape[0]), size=20)
    return obs, w @ V, c, float(np.max(np.linalg.norm(V - c, axis=1)))


kinds = st.sampled_from(["ball", "box", "polytope"])


# ------------------------------------------------------------------------------------------------ PointWorld
@given(seed=seeds, dim=dims, kind=kinds, radius=st.sampled_from([0.0, 0.05, 0.3]))
def test_point_inside_an_obstacle_is_never_free(seed, dim, kind, radius):
    rng = np.random.default_rng(seed)
    obs, inside, _, _ = random_obstacle(rng, dim, kind)
    world = PointWorld(-3 * np.ones(dim), 3 * np.ones(dim), [obs], robot_radius=radius)
    assert not np.any(world.are_free(inside))
    assert np.allclose(world.distance_to_obstacles(inside), 0.0)


@given(seed=seeds, dim=dims, kind=kinds, radius=st.sampled_from([0.0, 0.05, 0.3]))
def test_point_farther_than_radius_from_every_obstacle_is_free(seed, dim, kind, radius):
    rng = np.random.default_rng(seed)
    obstacles, centers, circum = [], [], []
    for _ in range(3):
        obs, _, c, R = random_obstacle(rng, dim, kind)
        obstacles.append(obs)
        centers.append(c)
        circum.append(R)
    world = PointWorld(-3 * np.ones(dim), 3 * np.ones(dim), obstacles, robot_radius=radius)
    Q = rng.uniform(-3, 3, size=(400, dim))
    # provably far: farther than circumradius + r + margin from every obstacle's reference centre
    far = np.all(
        [np.linalg.norm(Q - c, axis=1) > R + radius + 1e-9 for c, R in zip(centers, circum)], axis=0
    )
    assert np.all(world.are_free(Q[far]))
    # and the free answer is exactly "distance > r"
    d = world.distance_to_obstacles(Q)
    assert np.array_equal(world.are_free(Q), d > radius)


@given(seed=seeds, dim=st.sampled_from([1, 2, 3, 4]), radius=st.sampled_from([0.0, 0.1]))
def test_mixed_obstacles_batched_check_equals_exact_distance(seed, dim, radius):
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(int(rng.integers(1, 6))):
        c = rng.uniform(-1, 1, dim)
        if rng.random() < 0.5:
            obstacles.append(Ball(c, rng.uniform(0.05, 0.5)))
        else:
            rot = random_rotation(rng, dim) if rng.random() < 0.5 else None
            obstacles.append(Box(c, rng.uniform(0.05, 0.5, dim), rot))
    world = PointWorld(-2 * np.ones(dim), 2 * np.ones(dim), obstacles, robot_radius=radius)
    Q = rng.uniform(-2, 2, size=(20000, dim))
    d = np.min([o.distance(Q) for o in obstacles], axis=0)
    free = world.are_free(Q)
    clear = np.abs(d - radius) > 1e-12  # away from exact ties
    assert np.array_equal(free[clear], d[clear] > radius)


@given(seed=seeds, dim=dims)
def test_polytope_distance_matches_projection_qp(seed, dim):
    rng = np.random.default_rng(seed)
    obs, _, _, _ = random_obstacle(rng, dim, "polytope")
    exact = _PolytopeDistance(obs)
    assert exact.mode in ("polygon", "mesh")
    Q = rng.uniform(-2.5, 2.5, size=(12, dim))
    qp = _PolytopeDistance(obs)
    np.testing.assert_allclose(exact.distance(Q), qp._qp_distance(Q) * ~exact.inside(Q), atol=1e-5)


@given(seed=seeds, dim=st.sampled_from([1, 2, 3]))
def test_box_and_its_polytope_agree(seed, dim):
    rng = np.random.default_rng(seed)
    box = Box(rng.uniform(-1, 1, dim), rng.uniform(0.1, 0.6, dim), random_rotation(rng, dim))
    Q = rng.uniform(-2, 2, size=(300, dim))
    a = PointWorld(-2 * np.ones(dim), 2 * np.ones(dim), [box], robot_radius=0.2)
    b = PointWorld(-2 * np.ones(dim), 2 * np.ones(dim), [box.to_hpolyhedron()], robot_radius=0.2)
    np.testing.assert_allclose(a.distance_to_obstacles(Q), b.distance_to_obstacles(Q), atol=1e-9)


@pytest.mark.parametrize("kind", ["ball", "box", "polytope"])
def test_contact_is_collision_and_epsilon_beyond_is_free(kind):
    r, eps = 0.1, 1e-7
    if kind == "ball":
        obs = Ball([0.0, 0.0], 0.5)
    elif kind == "box":
        obs = Box.from_angle([0.0, 0.0], [0.5, 0.3], 0.0)
    else:
        obs = HPolyhedron.from_vertices(np.array([[0.5, -1.0], [0.5, 1.0], [-1.0, 0.0]]))
    world = PointWorld([-2, -2], [2, 2], [obs], robot_radius=r)
    # the right-most point of every obstacle is x = 0.5 at y = 0
    assert not world.is_free([0.5 + r - eps, 0.0])
    assert world.is_free([0.5 + r + eps, 0.0])
    assert world.distance_to_obstacles(np.array([0.9, 0.0])) == pytest.approx(0.4)


def test_higher_dimensional_polytope_uses_qp_fallback():
    box = Box(np.zeros(4), 0.5 * np.ones(4))
    P = box.to_hpolyhedron()
    world = PointWorld(-2 * np.ones(4), 2 * np.ones(4), [P], robot_radius=0.2)
    Q = np.array([[0.69, 0, 0, 0], [0.71, 0, 0, 0], [0.65, 0.65, 0, 0], [0.0, 0.0, 0.0, 0.0]])
    assert world.are_free(Q).tolist() == [False, True, True, False]
    np.testing.assert_allclose(world.distance_to_obstacles(Q), box.distance(Q), atol=1e-6)


def test_obstacle_polytopes_excludes_balls_and_inflates():
    world = PointWorld([-2, -2], [2, 2], [Ball([1, 1], 0.2), Box([0, 0], [0.5, 0.5])], robot_radius=0.1)
    polys = world.obstacle_polytopes()
    assert len(polys) == 1 and polys[0].contains([0.5, 0.0]) and not polys[0].contains([0.55, 0.0])
    inflated = world.obstacle_polytopes(inflate=True)[0]
    assert inflated.contains([0.6, 0.0]) and not inflated.contains([0.61, 0.0])


def test_pointworld_bad_input():
    with pytest.raises(InvalidInputError, match="robot_radius"):
        PointWorld([0, 0], [1, 1], [], robot_radius=-1.0)
    with pytest.raises(InvalidInputError, match="dimension"):
        PointWorld([0, 0], [1, 1], [Ball([0, 0, 0], 1.0)])
    with pytest.raises(InvalidInputError, match="HPolyhedron, Ball or Box"):
        PointWorld([0, 0], [1, 1], ["box"])
    with pytest.raises(EmptySetError):
        PointWorld([0, 0], [1, 1], [HPolyhedron(np.array([[1.0, 0], [-1.0, 0]]), np.array([-1.0, 0.0]))])
    with pytest.raises(InvalidInputError, match="orthogonal"):
        Box([0, 0], [1, 1], [[1.0, 0.5], [0.0, 1.0]])
    with pytest.raises(InvalidInputError, match="half_extents"):
        Box([0, 0], [1, -1])
    with pytest.raises(InvalidInputError, match="radius"):
        Ball([0, 0], 0.0)
    world = PointWorld([0, 0], [1, 1], [Ball([0.5, 0.5], 0.1)])
    with pytest.raises(InvalidInputError):
        world.are_free(np.zeros((3, 3)))
    with pytest.raises(InvalidInputError):
        world.are_free([[np.nan, 0.0]])


def test_point_segment_distance_known_values():
    d = point_segment_distance(np.array([[0.0, 1.0], [2.0, 0.0], [-1.0, 0.0]]), np.zeros(2),
                               np.array([1.0, 0.0]))
    np.testing.assert_allclose(d, [1.0, 1.0, 1.0])
    assert point_segment_distance([1.0, 1.0], [0.0, 0.0], [0.0, 0.0]) == pytest.approx(np.sqrt(2))


# ------------------------------------------------------------------------------------------------ PlanarArm
def test_planar_arm_forward_kinematics():
    arm = PlanarArm([1.0, 0.5])
    P = arm.joint_positions([[np.pi / 2, -np.pi / 2], [0.0, 0.0]])
    np.testing.assert_allclose(P[0], [[0, 0], [0, 1], [0.5, 1]], atol=1e-12)
    np.testing.assert_allclose(P[1], [[0, 0], [1, 0], [1.5, 0]], atol=1e-12)


@given(seed=seeds, links=st.sampled_from([2, 3]), link_radius=st.sampled_from([0.0, 0.05]))
def test_planar_arm_exact_vs_dense_sampling(seed, links, link_radius):
    rng = np.random.default_rng(seed)
    obstacles = [Ball(rng.uniform(-2, 2, 2), rng.uniform(0.1, 0.4)) for _ in range(2)]
    obstacles += [Box.from_angle(rng.uniform(-2, 2, 2), rng.uniform(0.1, 0.4, 2), rng.uniform(0, np.pi))]
    obstacles += [HPolyhedron.from_vertices(rng.uniform(-0.3, 0.3, (5, 2)) + rng.uniform(-2, 2, 2))]
    arm = PlanarArm([1.0] * links if links == 2 else [0.8] * 3, obstacles, link_radius=link_radius)
    Q = rng.uniform(-np.pi, np.pi, size=(80, links))
    exact = arm.are_free(Q)
    # brute force: 250 points per link, each a point (ball) robot
    k = 250
    P = arm.joint_positions(Q)
    t = np.linspace(0, 1, k)
    pts = P[:, :-1, None, :] + t[None, None, :, None] * (P[:, 1:, None, :] - P[:, :-1, None, :])
    world = PointWorld([-5, -5], [5, 5], obstacles, robot_radius=link_radius)
    dense_free = world.are_free(pts.reshape(-1, 2)).reshape(len(Q), -1).all(axis=1)
    dense_dist = world.distance_to_obstacles(pts.reshape(-1, 2)).reshape(len(Q), -1).min(axis=1)
    spacing = float(np.max(arm.link_lengths)) / (k - 1)
    # a sampled colliding point is on the arm: exact must report collision
    assert not np.any(exact & ~dense_free)
    # exact collision missed by sampling only within the sampling spacing of contact
    missed = ~exact & dense_free
    assert np.all(dense_dist[missed] <= link_radius + spacing)
    # distances agree up to the sampling spacing
    d = arm.distance_to_obstacles(Q)
    assert np.all(d <= dense_dist + 1e-9) and np.all(dense_dist <= d + spacing)


def test_planar_arm_segment_grazing_box_corner_counts_as_collision():
    box = Box.from_bounds([1.0, 0.0], [2.0, 1.0])  # bottom edge on y = 0, x in [1, 2]
    arm = PlanarArm([1.0, 1.0], [box])
    assert not arm.is_free([0.0, 0.0])  # the arm lies along y = 0, the box's bottom edge: contact
    assert arm.is_free([-1e-6, 0.0])
    assert not arm.is_free([1e-3, 0.0])


def test_planar_arm_bad_input():
    with pytest.raises(InvalidInputError, match="2 or 3"):
        PlanarArm([1.0])
    with pytest.raises(InvalidInputError, match="positive"):
        PlanarArm([1.0, -1.0])
    with pytest.raises(InvalidInputError, match="2-D"):
        PlanarArm([1.0, 1.0], [Ball([0, 0, 0], 0.1)])
    with pytest.raises(InvalidInputError, match="link_radius"):
        PlanarArm([1.0, 1.0], link_radius=-0.1)


# ------------------------------------------------------------------------------------------------ toy scenes
def _scene_key(scene):
    obs = []
    for o in scene.checker.obstacles:
        if isinstance(o, Ball):
            obs.append(("ball", o.center.tolist(), o.radius))
        elif isinstance(o, Box):
            obs.append(("box", o.center.tolist(), o.half_extents.tolist(), o.rotation.tolist()))
        else:
            obs.append(("poly", o.A.tolist(), o.b.tolist()))
    return (scene.name, scene.start.tolist(), scene.goal.tolist(), scene.seeds.tolist(), obs)


BUILDERS = {
    "maze_2d": lambda rng: maze_2d(rng, rows=4, cols=5),
    "narrow_passage_2d": lambda rng: narrow_passage_2d(0.04, rng=rng),
    "narrow_passage_3d": lambda rng: narrow_passage_3d(0.08, rng=rng, robot_radius=0.02),
    "two_rooms_2d": lambda rng: two_rooms_2d(rng),
    "planar_arm": lambda rng: planar_arm_scene(3, rng=rng),
}


@pytest.mark.parametrize("name", sorted(BUILDERS))
def test_toy_scenes_deterministic_and_valid(name):
    a, b, c = BUILDERS[name](7), BUILDERS[name](7), BUILDERS[name](8)
    assert _scene_key(a) == _scene_key(b)
    assert _scene_key(a) != _scene_key(c)
    for s in (a, c):
        pts = np.vstack([s.start, s.goal, s.seeds])
        assert np.all(s.checker.are_free(pts))
        assert np.all(s.checker.within_limits(pts))
        assert s.domain.contains(s.start)
    check_collision_checker(a.checker, rng=1)


def test_cross_cspace_matches_drake_facts():
    s = cross_cspace()
    w = s.checker
    assert isinstance(w, PointWorld) and w.robot_radius == 0.1 and len(w.obstacles) == 4
    np.testing.assert_array_equal(w.lower, [-2, -2])
    # the nearest obstacle corner from the origin is at distance sqrt(0.5); minus the radius 0.6071
    assert w.distance_to_obstacles(np.zeros(2)) - 0.1 == pytest.approx(np.sqrt(0.5) - 0.1)
    assert w.are_free([[0.39, 1.0], [0.41, 1.0], [1.61, 1.0], [1.59, 1.0]]).tolist() == [True, False, True,
                                                                                         False]
    assert not w.edge_free(s.start, s.goal)
    check_collision_checker(w)


def test_maze_is_a_perfect_maze_and_connected():
    rows, cols = 4, 6
    s = maze_2d(3, rows=rows, cols=cols)
    interior = rows * (cols - 1) + (rows - 1) * cols
    assert len(s.checker.obstacles) == interior - (rows * cols - 1)
    # connectivity: adjacent cell centres joined by a free straight edge form a spanning tree
    centers = s.seeds
    pairs = [(i, j) for i in range(len(centers)) for j in range(i + 1, len(centers))
             if np.isclose(np.linalg.norm(centers[i] - centers[j]), 1.0)]
    free = s.checker.edges_free(centers[[i for i, _ in pairs]], centers[[j for _, j in pairs]])
    assert int(free.sum()) == rows * cols - 1
    import networkx as nx

    g = nx.Graph([p for p, f in zip(pairs, free) if f])
    assert nx.is_connected(g) and g.number_of_nodes() == rows * cols
    loops = maze_2d(3, rows=rows, cols=cols, extra_openings=3)
    assert len(loops.checker.obstacles) == len(s.checker.obstacles) - 3


def test_narrow_passage_width_is_exact():
    w = 0.05
    s = narrow_passage_2d(w, rng=4)
    yc = s.seeds[-1, 1]
    assert s.checker.is_free([0.0, yc + w / 2 - 1e-9])
    assert not s.checker.is_free([0.0, yc + w / 2 + 1e-9])
    s3 = narrow_passage_3d(0.1, robot_radius=0.05)
    assert s3.checker.is_free([0.0, 0.049, 0.049]) and not s3.checker.is_free([0.0, 0.051, 0.0])
    # the passage connects the two sides
    path = np.array([s.start, [-0.3, yc], [0.3, yc], s.goal])
    assert np.all(s.checker.edges_free(path[:-1], path[1:], 0.005))


def test_toy_scene_bad_input():
    with pytest.raises(InvalidInputError):
        maze_2d(0, rows=1, cols=1)
    with pytest.raises(InvalidInputError, match="width"):
        narrow_passage_2d(-0.1)
    with pytest.raises(InvalidInputError):
        planar_arm_scene(4)


# ------------------------------------------------------------------------------------------------ peer
# cross-check
def test_point_world_agrees_with_drake():
    pytest.importorskip("pydrake")
    from gcsbridge.iris.drake_adapter import build_drake_checker

    rng = np.random.default_rng(0)
    worlds = [cross_cspace().checker,
              PointWorld(-np.ones(3), np.ones(3),
                         [Box([0.2, 0.1, 0.0], [0.3, 0.2, 0.25], random_rotation(rng, 3)),
                                                   Ball([-0.5, 0.4, 0.3], 0.25)], robot_radius=0.05)]
    for world in worlds:
        drake = build_drake_checker(world)
        Q = rng.uniform(world.lower, world.upper, size=(4000, world.dim))
        ours = world.are_free(Q)
        theirs = np.array(drake.CheckConfigsCollisionFree(list(Q)), dtype=bool)
        clearance = world.distance_to_obstacles(Q) - world.robot_radius
        bad = ours != theirs
        assert bad.mean() <= 1e-3 and np.all(np.abs(clearance[bad]) < 1e-6)
        assert 0.05 < ours.mean() < 0.99


def test_bench_toys_smoke(tmp_path, capsys):
    from gcsbridge.cli import main

    assert main(["bench", "toys", "--n", "300", "--no-drake", "--out", str(tmp_path)]) == 0
    import json

    rows = json.loads((tmp_path / "toys.json").read_text())["rows"]
    assert [r["scene"] for r in rows][0] == "cross" and all(r["gcsbridge_per_s"] > 0 for r in rows)
    assert "cross" in capsys.readouterr().out
