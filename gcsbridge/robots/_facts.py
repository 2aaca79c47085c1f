"""Robot facts (kinematics, collision primitives, collision filters) from which the package URDF/SRDF are
written.

Sources (numbers only; see ``data/README.md``):

* Franka Emika Panda: kinematics, limits and the 59-sphere model of ``panda_spherized.urdf`` and the
  ``disable_collisions`` pairs of ``panda.srdf`` from robowflex_resources (Kavraki Lab) as redistributed in
  the VAMP planner (vamp-planner 0.6.4, Apache-2.0); kinematics originally from Franka Emika's
  franka_description (Apache-2.0). Fingers are fixed at 0.065 m (as in the MotionBenchMaker problems).
* KUKA iiwa14: chain, limits and the 13-primitive collision model of Drake's ``iiwa14_spheres_collision.urdf``
  (BSD-3-Clause), the Schunk WSG-50 welded-finger boxes and the collision filters of
  RobotLocomotion/gcs-science-robotics (``models/schunk_wsg_50_welded_fingers.sdf``, ``bimanual_iiwa.yaml``,
  ``reproduction/bimanual/helpers.py``; MIT).

Units: metres, radians, rad/s. Each joint: (name, type, parent, child, xyz, rpy, axis, (lower, upper,
velocity, effort) or None).
"""

from __future__ import annotations

import math

PI = math.pi

# ------------------------------------------------------------------------------------------------------------
# Franka Emika Panda
# ------------------------------------------------------------------------------------------------------------
PANDA_JOINTS = [
    ("panda_joint1", "revolute", "panda_link0", "panda_link1", (0, 0, 0.333), (0, 0, 0), (0, 0, 1),
     (-2.9671, 2.9671, 2.3925, 87)),
    ("panda_joint2", "revolute", "panda_link1", "panda_link2", (0, 0, 0), (-1.57079632679, 0, 0), (0, 0, 1),
     (-1.8326, 1.8326, 2.3925, 87)),
    ("panda_joint3", "revolute", "panda_link2", "panda_link3", (0, -0.316, 0), (1.57079632679, 0, 0),
     (0, 0, 1), (-2.9671, 2.9671, 2.3925, 87)),
    ("panda_joint4", "revolute", "panda_link3", "panda_link4", (0.0825, 0, 0), (1.57079632679, 0, 0),
     (0, 0, 1), (-3.1416, 0.0873, 2.3925, 87)),
    ("panda_joint5", "revolute", "panda_link4", "panda_link5", (-0.0825, 0.384, 0), (-1.57079632679, 0, 0),
     (0, 0, 1), (-2.9671, 2.9671, 2.8710, 12)),
    ("panda_joint6", "revolute", "panda_link5", "panda_link6", (0, 0, 0), (1.57079632679, 0, 0), (0, 0, 1),
     (-0.0873, 3.8223, 2.8710, 12)),
    ("panda_joint7", "revolute", "panda_link6", "panda_link7", (0.088, 0, 0), (1.57079632679, 0, 0),
     (0, 0, 1), (-2.9671, 2.9671, 2.8710, 12)),
    ("panda_joint8", "fixed", "panda_link7", "panda_link8", (0, 0, 0.107), (0, 0, 0), None, None),
    ("panda_hand_joint", "fixed", "panda_link8", "panda_hand", (0, 0, 0), (0, 0, -0.785398163397), None,
     None),
    # fingers fixed at 0.065 m (MotionBenchMaker problems)
    ("panda_finger_joint1", "fixed", "panda_hand", "panda_leftfinger", (0, 0.065, 0.0584), (0, 0, 0), None,
     None),
    ("panda_finger_joint2", "fixed", "panda_hand", "panda_rightfinger", (0, -0.065, 0.0584), (0, 0, 0), None,
     None),
    ("panda_grasptarget_hand", "fixed", "panda_hand", "panda_grasptarget", (0, 0, 0.105), (0, 0, 0), None,
     None),
]
PANDA_LINKS = [
    "panda_link0", "panda_link1", "panda_link2", "panda_link3", "panda_link4", "panda_link5", "panda_link6",
    "panda_link7", "panda_link8", "panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_grasptarget",
]
# radius, centre (link frame)
PANDA_SPHERES = {
    "panda_link0": [(0.08, (0.0, 0.0, 0.05))],
    "panda_link1": [(0.06, (0.0, -0.08, 0.0)), (0.06, (0.0, -0.03, 0.0)), (0.06, (0.0, 0.0, -0.12)),
                    (0.06, (0.0, 0.0, -0.17))],
    "panda_link2": [(0.06, (0.0, 0.0, 0.03)), (0.06, (0.0, 0.0, 0.08)), (0.06, (0.0, -0.12, 0.0)),
                    (0.06, (0.0, -0.17, 0.0))],
    "panda_link3": [(0.06, (0.0, 0.0, -0.1)), (0.05, (0.0, 0.0, -0.06)), (0.055, (0.08, 0.06, 0.0)),
                    (0.055, (0.08, 0.02, 0.0))],
    "panda_link4": [(0.06, (-0.08, 0.095, 0.0)), (0.055, (0.0, 0.0, 0.02)), (0.055, (0.0, 0.0, 0.06)),
                    (0.055, (-0.08, 0.06, 0.0))],
    "panda_link5": [(0.06, (0.0, 0.055, 0.0)), (0.06, (0.0, 0.075, 0.0)), (0.06, (0.0, 0.0, -0.22)),
                    (0.05, (0.0, 0.05, -0.18)),
                    (0.025, (0.01, 0.08, -0.14)), (0.025, (0.01, 0.085, -0.11)), (0.025, (0.01, 0.09, -0.08)),
                    (0.025, (0.01, 0.095, -0.05)), (0.025, (-0.01, 0.08, -0.14)),
                    (0.025, (-0.01, 0.085, -0.11)),
                    (0.025, (-0.01, 0.09, -0.08)), (0.025, (-0.01, 0.095, -0.05))],
    "panda_link6": [(0.05, (0.0, 0.0, 0.0)), (0.05, (0.08, -0.01, 0.0)), (0.052, (0.08, 0.035, 0.0))],
    "panda_link7": [(0.05, (0.0, 0.0, 0.07)), (0.025, (0.02, 0.04, 0.08)), (0.025, (0.04, 0.02, 0.08)),
                    (0.02, (0.04, 0.06, 0.085)), (0.02, (0.06, 0.04, 0.085))],
    "panda_hand": [(0.028, (0.0, y, 0.01)) for y in (-0.075, -0.045, -0.015, 0.015, 0.045, 0.075)]
    + [(0.026, (0.0, y, 0.03)) for y in (-0.075, -0.045, -0.015, 0.015, 0.045, 0.075)]
    + [(0.024, (0.0, y, 0.05)) for y in (-0.075, -0.045, -0.015, 0.015, 0.045, 0.075)],
    "panda_leftfinger": [(0.012, (0.0, 0.015, 0.022)), (0.012, (0.0, 0.008, 0.044))],
    "panda_rightfinger": [(0.012, (0.0, -0.015, 0.022)), (0.012, (0.0, -0.008, 0.044))],
}
# collision meshes (file, rpy of the collision origin)
PANDA_MESHES = {
    "panda_link0": ("link0.obj", (0, 0, 0)), "panda_link1": ("link1.obj", (0, 0, 0)),
    "panda_link2": ("link2.obj", (0, 0, 0)), "panda_link3": ("link3.obj", (0, 0, 0)),
    "panda_link4": ("link4.obj", (0, 0, 0)), "panda_link5": ("link5.obj", (0, 0, 0)),
    "panda_link6": ("link6.obj", (0, 0, 0)), "panda_link7": ("link7.obj", (0, 0, 0)),
    "panda_hand": ("hand.obj", (0, 0, 0)), "panda_leftfinger": ("finger.obj", (0, 0, 0)),
    "panda_rightfinger": ("finger.obj", (0, 0, PI)),
}
PANDA_DISABLED = [
    ("panda_link0", "panda_link1"), ("panda_link0", "panda_link2"), ("panda_link0", "panda_link3"),
    ("panda_link0", "panda_link4"), ("panda_link1", "panda_link2"), ("panda_link1", "panda_link3"),
    ("panda_link1", "panda_link4"), ("panda_link2", "panda_link3"), ("panda_link2", "panda_link4"),
    ("panda_link2", "panda_link6"), ("panda_link3", "panda_link4"), ("panda_link3", "panda_link5"),
    ("panda_link3", "panda_link6"), ("panda_link3", "panda_link7"), ("panda_link4", "panda_link5"),
    ("panda_link4", "panda_link6"), ("panda_link4", "panda_link7"), ("panda_link5", "panda_link6"),
    ("panda_link6", "panda_link7"), ("panda_hand", "panda_leftfinger"), ("panda_hand", "panda_rightfinger"),
    ("panda_leftfinger", "panda_rightfinger"), ("panda_hand", "panda_link3"), ("panda_hand", "panda_link4"),
    ("panda_hand", "panda_link6"), ("panda_hand", "panda_link7"), ("panda_leftfinger", "panda_link3"),
    ("panda_leftfinger", "panda_link4"), ("panda_leftfinger", "panda_link6"),
    ("panda_leftfinger", "panda_link7"),
    ("panda_link3", "panda_rightfinger"), ("panda_link4", "panda_rightfinger"),
    ("panda_link6", "panda_rightfinger"),
    ("panda_link7", "panda_rightfinger"),
]

# ------------------------------------------------------------------------------------------------------------
# KUKA iiwa14 with a welded Schunk WSG-50
# ------------------------------------------------------------------------------------------------------------
_IIWA_POS = (2.96705972839, 2.09439510239, 2.96705972839, 2.09439510239, 2.96705972839, 2.09439510239,
             3.05432619099)
_IIWA_VEL = (1.4835298641951802, 1.4835298641951802, 1.7453292519943295, 1.3089969389957472,
             2.2689280275926285,
             2.356194490192345, 2.356194490192345)
_IIWA_EFFORT = (320, 320, 176, 176, 110, 40, 40)
_IIWA_ORIGINS = [
    ((0, 0, 0.1575), (0, 0, 0)),
    ((0, 0, 0.2025), (PI / 2, 0, PI)),
    ((0, 0.2045, 0), (PI / 2, 0, PI)),
    ((0, 0, 0.2155), (PI / 2, 0, 0)),
    ((0, 0.1845, 0), (-PI / 2, PI, 0)),
    ((0, 0, 0.2155), (PI / 2, 0, 0)),
    ((0, 0.081, 0), (-PI / 2, PI, 0)),
]
IIWA_JOINTS = [
    (f"iiwa_joint_{i + 1}", "revolute", f"iiwa_link_{i}", f"iiwa_link_{i + 1}", xyz, rpy, (0, 0, 1),
     (-_IIWA_POS[i], _IIWA_POS[i], _IIWA_VEL[i], _IIWA_EFFORT[i]))
    for i, (xyz, rpy) in enumerate(_IIWA_ORIGINS)
] + [
    # WSG-50 body welded to link 7: translation (0, 0, 0.114), rpy (90 deg, 0, 90 deg)
    ("wsg_weld", "fixed", "iiwa_link_7", "wsg_body", (0, 0, 0.114), (PI / 2, 0, PI / 2), None, None),
]
IIWA_LINKS = [f"iiwa_link_{i}" for i in range(8)] + ["wsg_body"]
IIWA_SPHERES = {
    "iiwa_link_1": [(0.07959901601, (0.0, -0.03344534434, 0.1974815417))],
    "iiwa_link_2": [(0.06602481863, (0.0, 0.203225991, -0.002065464272)),
                    (0.07959901601, (0.0, -0.003217678485, 0.05239182903))],
    "iiwa_link_3": [(0.06062598796, (0.0, 0.05241123123, 0.213459395)),
                    (0.06602481863, (0.0, -0.002046062069, 0.03788349888)),
                    (0.06799385346, (0.0, -0.001027406431, 0.2148769469))],
    "iiwa_link_4": [(0.06644602201, (0.0, 0.1787589211, -0.001869578351)),
                    (0.05993984276, (0.0, 0.003913255811, 0.05368034657))],
    "iiwa_link_5": [(0.05281876964, (0.0, 0.0445161559, 0.2150550559)),
                    (0.06644602201, (0.0, 9.478746123e-05, 0.0302530688))],
    "iiwa_link_6": [(0.06341754633, (0.0, -0.01623589495, 0.00748218906))],
    "iiwa_link_7": [(0.05285650291, (0.0, -0.001260393754, -0.001625199191))],
}
# (link, radius, length, xyz) -- cylinder along the local z axis
IIWA_CYLINDERS = [("iiwa_link_0", 0.139, 0.17, (-0.015, 0.0, 0.07))]
# (link, full size, xyz, rpy): WSG body box at the body frame; finger boxes at the model-frame offsets
# (-+0.06, 0.028, 0) shifted by the body link's model-frame pose (0, -0.049133, 0).
IIWA_BOXES = [
    ("wsg_body", (0.146, 0.0725, 0.05), (0.0, 0.0, 0.0), (0, 0, 0)),
    ("wsg_body", (0.012, 0.082, 0.02), (-0.06, 0.028 + 0.049133, 0.0), (0, PI, 0)),
    ("wsg_body", (0.012, 0.082, 0.02), (0.06, 0.028 + 0.049133, 0.0), (0, 0, 0)),
]


def iiwa_disabled_pairs() -> list[tuple[str, str]]:
    """Self-collision filters of one arm (gcs-science-robotics ``filterCollsionGeometry`` + Drake's
    adjacency).

    Filtered: all pairs within links 0-3; links 1-3 vs links 4-5; links 3-4 vs link 6; links 2-6 vs link 7 and
    the gripper; and the joint-adjacent pairs (4, 5), (5, 6), (6, 7), (7, gripper) that Drake filters by
    default.
    """
    L = [f"iiwa_link_{i}" for i in range(8)]
    g = "wsg_body"
    pairs: set[tuple[str, str]] = set()

    def add(a: str, b: str) -> None:
        if a != b:
            pairs.add(tuple(sorted((a, b))))  # type: ignore[arg-type]

    for i in range(4):
        for j in range(4):
            add(L[i], L[j])
    for i in (1, 2, 3):
        for j in (4, 5):
            add(L[i], L[j])
    for i in (3, 4):
        add(L[i], L[6])
    for i in (2, 3, 4, 5, 6):
        add(L[i], L[7])
        add(L[i], g)
    for a, b in ((4, 5), (5, 6), (6, 7)):
        add(L[a], L[b])
    add(L[7], g)
    return sorted(pairs)


def dual_iiwa_cross_disabled(p1: str, p2: str) -> list[tuple[str, str]]:
    """Cross-arm filters: arm1 links 0-1 vs arm2 links 0-1; arm1 link 2 vs arm2 links 0-1; arm1 links 0-1 vs
    arm2 link 2."""
    out = []
    for i in (0, 1):
        for j in (0, 1):
            out.append((f"{p1}iiwa_link_{i}", f"{p2}iiwa_link_{j}"))
        out.append((f"{p1}iiwa_link_2", f"{p2}iiwa_link_{i}"))
        out.append((f"{p1}iiwa_link_{i}", f"{p2}iiwa_link_2"))
    return out


DUAL_IIWA_BASES = {"iiwa1_": (0.0, 0.0, 0.0), "iiwa2_": (0.0, 0.5, 0.0)}
DUAL_PANDA_BASES = {"panda1_": (0.0, 0.0, 0.0), "panda2_": (0.0, 0.8, 0.0)}
