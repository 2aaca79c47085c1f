"""End to end on the 7-DoF Panda: ``plan`` on a shipped MotionBenchMaker problem, re-checked densely.

The planner checks collisions with :class:`~gcsbridge.collision.spheres.SphereRobotChecker`. The re-check here
is independent of it:

1. **A second sphere checker written in this file**: forward kinematics recomputed from the URDF as parsed by
   ``yourdfpy`` (joint origins and axes, vectorised numpy; cross-checked against ``yourdfpy``'s own scene
   graph), the robot's collision spheres read from the URDF, the obstacles read from the raw problem JSON
   (oriented boxes, capsules as VAMP models cylinders), self-collision pairs = all pairs of links with
   geometry minus the SRDF's ``disable_collisions``. Exact sphere/box and sphere/segment distances.
2. **python-fcl on the same spheres** (:class:`~gcsbridge.collision.fcl_checker.FclChecker`, another collision
   kernel).
3. **python-fcl on the Panda's collision meshes**, reported (the planner's model is the sphere model, so the
   mesh result is printed and recorded as a warning, not asserted).

The trajectory is sampled here, from ``Trajectory.value`` on a time grid refined until consecutive
configurations are at most ``STEP`` rad apart (checked), not with the trajectory's own
``verification_points``.
"""

from __future__ import annotations

import json
import warnings
import xml.etree.ElementTree as ET
from importlib import resources

import numpy as np
import pytest

yourdfpy = pytest.importorskip("yourdfpy")
pytest.importorskip("fcl")

from gcsbridge.api import VERIFIED_STATUSES, plan  # noqa: E402
from gcsbridge.bench.bridging import QUICK_BRIDGING, QUICK_IRIS_ZO, options_from_dict  # noqa: E402
from gcsbridge.bridging import GcsBridgingOptions  # noqa: E402
from gcsbridge.robots import load_robot  # noqa: E402
from gcsbridge.scenes.generators import make_checker  # noqa: E402
from gcsbridge.scenes.mbm import load_mbm_problem  # noqa: E402

STEP = 0.01  # rad between consecutive re-checked configurations (the planner's checker resolution is 0.05)
PROBLEMS = [("table_pick", 0),
            ("box", 0)]  # box/0 exercises the repair path (SUCCESS_WITH_FALLBACK when written)


# ------------------------------------------------------------------------------------------ independent FK
class UrdfSpheres:
    """The Panda's collision spheres in the world frame, from the URDF (via yourdfpy) and numpy only."""

    def __init__(self, urdf_path: str, srdf_path: str) -> None:
        self.urdf = yourdfpy.URDF.load(urdf_path, build_scene_graph=True, load_meshes=False,
                                       load_collision_meshes=False)
        robot = self.urdf.robot
        self.joint_names = list(self.urdf.actuated_joint_names)
        self.root = self.urdf.base_link
        by_child = {j.child: j for j in robot.joints}
        # joints in topological order (parents before children)
        order, seen = [], {self.root}
        pending = list(robot.joints)
        while pending:
            for j in list(pending):
                if j.parent in seen:
                    order.append(j)
                    seen.add(j.child)
                    pending.remove(j)
        assert len(by_child) == len(order)
        self.joints = order
        centers, radii, links = [], [], []
        for link in robot.links:
            for c in link.collisions:
                msg = f"{link.name}: only spheres expected in the spherized URDF"
                assert c.geometry.sphere is not None, msg
                T = np.eye(4) if c.origin is None else np.asarray(c.origin, float)
                centers.append(T[:3, 3])
                radii.append(float(c.geometry.sphere.radius))
                links.append(link.name)
        self.local = np.array(centers)
        self.radii = np.array(radii)
        self.sphere_link = np.array(links)
        self.link_names = sorted(set(links))
        disabled = set()
        for e in ET.parse(srdf_path).getroot().iter("disable_collisions"):
            disabled.add(frozenset((e.get("link1"), e.get("link2"))))
        self.self_pairs = [(a, b) for i, a in enumerate(self.link_names) for b in self.link_names[i + 1:]
                           if frozenset((a, b)) not in disabled]

    @staticmethod
    def _axis_rotation(axis: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Rodrigues: (N, 3, 3) rotations by angles ``q`` about the unit ``axis``."""
        k = axis / np.linalg.norm(axis)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
        return np.eye(3)[None] + s * K[None] + (1 - c) * (K @ K)[None]

    def link_poses(self, Q: np.ndarray) -> dict[str, np.ndarray]:
        """``{link: (N, 4, 4)}`` world poses of every link (base at the identity)."""
        Q = np.atleast_2d(np.asarray(Q, float))
        n = Q.shape[0]
        col = {name: k for k, name in enumerate(self.joint_names)}
        poses = {self.root: np.broadcast_to(np.eye(4), (n, 4, 4)).copy()}
        for j in self.joints:
            T = poses[j.parent] @ (np.eye(4) if j.origin is None else np.asarray(j.origin, float))
            if j.type in ("revolute", "continuous"):
                M = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
                M[:, :3, :3] = self._axis_rotation(np.asarray(j.axis, float), Q[:, col[j.name]])
                T = T @ M
            else:
                assert j.type == "fixed", j.type
            poses[j.child] = T
        return poses

    def spheres(self, Q: np.ndarray) -> np.ndarray:
        """(N, S, 3) sphere centres in the world."""
        poses = self.link_poses(Q)
        out = np.empty((np.atleast_2d(Q).shape[0], len(self.radii), 3))
        for link in self.link_names:
            m = self.sphere_link == link
            T = poses[link]
            out[:, m] = np.einsum("nij,sj->nsi", T[:, :3, :3], self.local[m]) + T[:, None, :3, 3]
        return out


def _point_obb_distance(X, center, R, half):
    """Euclidean distance from points ``X`` (..., 3) to the solid oriented box."""
    loc = (X - center) @ R  # coordinates in the box frame
    d = np.maximum(np.abs(loc) - half, 0.0)
    return np.linalg.norm(d, axis=-1)


def _point_segment_distance(X, a, b):
    ab = b - a
    t = np.clip(((X - a) @ ab) / float(ab @ ab), 0.0, 1.0)
    return np.linalg.norm(X - (a + t[..., None] * ab), axis=-1)


def raw_obstacles(family: str, index: int):
    """The problem's obstacles straight from the shipped JSON: ``[(name, kind, params)]``."""
    path = resources.files("gcsbridge") / "scenes" / "data" / "mbm_sample" / f"{family}.json"
    d = json.loads(path.read_text())
    out = []
    for o in d["problems"][index]["obstacles"]:
        R = np.asarray(o["rotation"], float)
        c = np.asarray(o["center"], float)
        if o["type"] == "box":
            out.append((o["name"], "box", (c, R, np.asarray(o["size"], float) / 2)))
        elif o["type"] == "cylinder" and o.get("vamp_model") == "box":
            r, L = float(o["radius"]), float(o["length"])
            out.append((o["name"], "box", (c, R, np.array([r, r, L / 2]))))
        elif o["type"] == "cylinder" and o.get("vamp_model", "capsule") == "capsule":
            a, b = (np.asarray(p, float) for p in o["axis_endpoints"])
            np.testing.assert_allclose(np.linalg.norm(b - a), o["length"], rtol=1e-9)
            out.append((o["name"], "capsule", (a, b, float(o["radius"]))))
        else:
            raise AssertionError(f"unexpected obstacle {o['type']}/{o.get('vamp_model')}")
    return out


def independent_collisions(model: UrdfSpheres, obstacles, Q) -> np.ndarray:
    """bool (N,): configuration collides (a sphere inside an obstacle, or an enabled self pair overlaps)."""
    X = model.spheres(Q)
    r = model.radii
    hit = np.zeros(X.shape[0], dtype=bool)
    for _, kind, p in obstacles:
        if kind == "box":
            d = _point_obb_distance(X, *p)
            hit |= np.any(d < r[None], axis=1)
        else:
            a, b, rad = p
            d = _point_segment_distance(X, a, b)
            hit |= np.any(d < r[None] + rad, axis=1)
    for la, lb in model.self_pairs:
        ia, ib = np.flatnonzero(model.sphere_link == la), np.flatnonzero(model.sphere_link == lb)
        D = np.linalg.norm(X[:, ia, None, :] - X[:, None, ib, :], axis=-1)
        hit |= np.any(D < r[ia][:, None] + r[ib][None, :], axis=(1, 2))
    return hit


def dense_samples(traj, step: float) -> np.ndarray:
    """Configurations along ``traj`` on a uniform time grid, refined until neighbours are <= step apart."""
    n = 64
    while True:
        t = np.linspace(traj.start_time, traj.end_time, n)
        Q = np.asarray(traj.value(t), float)
        if np.max(np.linalg.norm(np.diff(Q, axis=0), axis=1)) <= step:
            return Q
        n *= 2
        assert n < 2**22


# -------------------------------------------------------------------------------------------- the tests
@pytest.fixture(scope="module")
def urdf_spheres():
    robot = load_robot("panda")
    return UrdfSpheres(robot.urdf_path, robot.srdf_path)


def test_independent_fk_matches_yourdfpy_and_finds_collisions(urdf_spheres):
    """The re-check can fail: its FK agrees with yourdfpy's scene graph, and it flags known collisions."""
    robot = load_robot("panda")
    rng = np.random.default_rng(0)
    Q = rng.uniform(robot.lower, robot.upper, size=(5, 7))
    poses = urdf_spheres.link_poses(Q)
    for k, q in enumerate(Q):
        urdf_spheres.urdf.update_cfg(dict(zip(urdf_spheres.joint_names, q)))
        for link in urdf_spheres.link_names:
            np.testing.assert_allclose(poses[link][k], urdf_spheres.urdf.get_transform(link), atol=1e-9)
    # a box around the base collides everywhere; MBM's valid start and goal are free
    big = [("wall", "box", (np.zeros(3), np.eye(3), np.array([0.2, 0.2, 0.2])))]
    assert independent_collisions(urdf_spheres, big, Q).all()
    sc = load_mbm_problem(*PROBLEMS[0])
    assert sc.metadata["start_valid"] and sc.metadata["goals_valid"]
    endpoints = np.vstack([sc.start, sc.goals[0]])
    assert not independent_collisions(urdf_spheres, raw_obstacles(*PROBLEMS[0]), endpoints).any()
    chk = make_checker(sc)
    S = robot.sample_uniform(2000, rng=rng)
    ours = independent_collisions(urdf_spheres, raw_obstacles(*PROBLEMS[0]), S)
    theirs = ~chk.are_free(S)
    assert ours.any() and (~ours).any()
    # the two sphere models agree on random configurations, except at float32 contact
    assert np.mean(ours == theirs) >= 0.995, np.mean(ours == theirs)


@pytest.mark.parametrize("family,index", PROBLEMS)
def test_panda_plan_trajectory_is_collision_free(family, index, urdf_spheres):
    sc = load_mbm_problem(family, index)
    checker = make_checker(sc)
    opts = options_from_dict(GcsBridgingOptions, {**QUICK_BRIDGING, "stop_when_start_goal_connected": True})
    res = plan(checker=checker, start=sc.start, goal=sc.goals[0], inflator="iris_zo",
               inflator_options=QUICK_IRIS_ZO, bridging_options=opts, rng=0)
    # plan() verifies (and if needed repairs) its trajectory; only these statuses promise a collision-free one
    assert res.status in VERIFIED_STATUSES and res.trajectory is not None, res.status
    traj = res.trajectory
    Q = dense_samples(traj, STEP)
    np.testing.assert_allclose(Q[0], sc.start, atol=1e-6)
    np.testing.assert_allclose(Q[-1], sc.goals[0], atol=1e-6)
    assert np.all(Q >= checker.lower - 1e-6) and np.all(Q <= checker.upper + 1e-6)
    Qc = np.clip(Q, checker.lower, checker.upper)

    # (1) independent numpy sphere checker
    ours = independent_collisions(urdf_spheres, raw_obstacles(family, index), Qc)
    # (2) python-fcl on the robot's spheres
    from gcsbridge.collision.fcl_checker import FclChecker

    fcl_spheres = make_checker(sc, backend="fcl")
    assert isinstance(fcl_spheres, FclChecker)
    fcl_hit = ~fcl_spheres.are_free(Qc)
    # (3) python-fcl on the collision meshes: reported, not asserted
    fcl_meshes = make_checker(sc, backend="fcl", geometry="meshes")
    mesh_hit = ~fcl_meshes.are_free(Qc)
    msg = (f"{family}/{index} ({res.status.value}): {len(Qc)} configurations <= {STEP} rad apart; in "
           f"collision: independent spheres {int(ours.sum())}, FCL spheres {int(fcl_hit.sum())}, FCL meshes "
           f"{int(mesh_hit.sum())}")
    print(msg)
    warnings.warn(msg, UserWarning, stacklevel=1)
    assert not ours.any(), msg
    assert not fcl_hit.any(), msg
    # (4) plan() certified it (or said it could not); a certified trajectory passes the independent sphere
    # check at 16x finer sampling too
    assert res.certification is not None and res.certified == res.certification.success
    if res.certified:
        Qf = np.clip(dense_samples(traj, STEP / 16), checker.lower, checker.upper)
        assert not independent_collisions(urdf_spheres, raw_obstacles(family, index), Qf).any(), msg
