"""gcsbridge.api.plan: the one-call facade (a fast 2-D door world), its legs, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from gcsbridge.api import PlanStatus, inflate_seeds, plan
from gcsbridge.bridging import BinaryInflationOptions, GcsBridgingOptions
from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.errors import InvalidInputError
from gcsbridge.sets import HPolyhedron

WORLD = PointWorld([0, 0], [4, 2], [Box.from_bounds([1.7, 0.0], [2.3, 0.85]),
                                    Box.from_bounds([1.7, 1.15], [2.3, 2.0])])
START, GOAL = np.array([0.4, 0.4]), np.array([3.6, 1.6])
FAST = GcsBridgingOptions(
    stop_when_start_goal_connected=True, binary_inflation=BinaryInflationOptions(batch_size=2)
)


def test_plan_bridges_then_plans_a_free_trajectory():
    res = plan(checker=WORLD, start=START, goal=GOAL, inflator="convex", bridging_options=FAST, rng=0)
    assert res.status is PlanStatus.SUCCESS and res.success
    assert res.num_components_initial == 2 and res.num_added >= 1 and len(res.bridging) == 1
    assert res.graph.num_components == 1 and len(res.regions) == res.num_regions_initial + res.num_added
    assert np.allclose(res.trajectory.value(res.trajectory.start_time), START, atol=1e-6)
    assert np.allclose(res.trajectory.value(res.trajectory.end_time), GOAL, atol=1e-6)
    assert res.trajectory.verify(WORLD) == 0.0
    assert res.cost >= np.linalg.norm(GOAL - START)  # L alone is at least the straight-line distance
    assert set(res.seconds) == {"inflate", "bridge", "trajopt", "verify", "repair", "total"}
    assert res.verification.success and res.verification.step <= 1 / 64 and res.repair is None


def test_plan_with_given_regions_needs_no_bridging_when_connected():
    regions = [HPolyhedron.from_box([0, 0], [1.7, 2]), HPolyhedron.from_box([1.6, 0.86], [2.4, 1.14]),
               HPolyhedron.from_box([2.3, 0], [4, 2])]
    res = plan(
        checker=WORLD, start=START, goals=[[2.0, 1.0], GOAL], regions=regions, inflator="convex", rng=0
    )
    assert res.success and res.bridging == () and res.num_added == 0


def test_inflate_seeds_skips_covered():
    inflator = __import__("gcsbridge.iris.registry", fromlist=["make_inflator"]).make_inflator(
        "convex", WORLD
    )
    regs, used = inflate_seeds([START, START + 0.01, GOAL], WORLD, inflator, rng=0)
    assert len(regs) == 2 and np.allclose(used[1], GOAL)


def test_bad_input():
    with pytest.raises(InvalidInputError, match="checker"):
        plan(start=START, goal=GOAL)
    with pytest.raises(InvalidInputError, match="goal or goals"):
        plan(checker=WORLD, start=START, goal=GOAL, goals=[GOAL])
    with pytest.raises(InvalidInputError, match="dimension"):
        plan(checker=WORLD, start=[0.4, 0.4, 0.0], goal=GOAL)
    with pytest.raises(InvalidInputError, match="lies in no region"):
        plan(checker=WORLD, start=START, goal=GOAL, regions=[HPolyhedron.from_box([0, 0], [1, 1])],
             inflator="convex")
    with pytest.raises(InvalidInputError, match="registry name or a RegionInflator"):
        plan(checker=WORLD, start=START, goal=GOAL, inflator=42)
