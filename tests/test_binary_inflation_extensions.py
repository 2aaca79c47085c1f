"""BinaryInflation's two extensions beyond the paper's Algorithm 3: gap refinement (``refine_gaps``) and the
relaxed-margin retry of refused seeds (``relax_refused_seeds``).

The inflators here grow a box of a known half-width around the seed, so when a chain must form is decided
by arithmetic (boxes ``h`` apart with half-width ``w`` overlap iff ``h <= 2 w``), not by the code under test;
the overlaps of the committed chain are re-checked by interval arithmetic.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcsbridge.bridging import BinaryInflationOptions, BinaryInflationStatus, binary_inflation
from gcsbridge.errors import InvalidInputError, MarginError
from gcsbridge.graph import RegionGraph
from gcsbridge.iris.base import InflationResult
from gcsbridge.sets import HPolyhedron

DOMAIN = HPolyhedron.from_box([-1.0, -1.0], [2.0, 1.0])


class BoxInflator:
    """A box of half-width ``w`` around the seed; seeds with ``lo < x < hi`` are "within the margin": refused
    with :class:`MarginError` unless ``relaxed`` (then a box of half-width ``0.75 w``)."""

    name = "box"

    def __init__(self, w: float, refuse=(np.inf, -np.inf), relaxed: bool = False) -> None:
        self.w, self.refuse, self.relaxed = w, refuse, relaxed
        self.calls: list[tuple[float, bool]] = []

    def inflate(self, seed, domain, *, rng=None):
        s = np.asarray(seed, float)
        self.calls.append((float(s[0]), self.relaxed))
        near = self.refuse[0] < s[0] < self.refuse[1]
        if near and not self.relaxed:
            raise MarginError("box: the seed is within configuration_space_margin of an obstacle")
        w = 0.75 * self.w if near else self.w
        return InflationResult(HPolyhedron.from_box(s - w, s + w), s, certificate=None, generator=self.name)

    def with_relaxed_margin(self) -> "BoxInflator":
        out = BoxInflator(self.w, self.refuse, relaxed=True)
        out.calls = self.calls  # one log for both
        return out


def _line(h: float, n: int) -> np.ndarray:
    """``n + 1`` points ``h`` apart on the x axis from 0."""
    return np.column_stack([np.arange(n + 1) * h, np.zeros(n + 1)])


def _pair(path: np.ndarray, w: float) -> RegionGraph:
    """``R_a``, ``R_b``: boxes of half-width ``w`` at the path's ends (ids 0 and 1)."""
    return RegionGraph([HPolyhedron.from_box(path[0] - w, path[0] + w),
                        HPolyhedron.from_box(path[-1] - w, path[-1] + w)], seeds=[path[0], path[-1]])


def _options(**kw) -> BinaryInflationOptions:
    return BinaryInflationOptions(max_step=None, max_step_fraction=None, min_num_points=3, batch_size=4, **kw)


def _boxes_overlap(R: HPolyhedron, S: HPolyhedron) -> bool:
    (lo1, hi1), (lo2, hi2) = R.bounding_box(), S.bounding_box()
    return bool(np.all(np.maximum(lo1, lo2) <= np.minimum(hi1, hi2) + 1e-9))


@settings(max_examples=25, deadline=None)
@given(h=st.floats(0.05, 0.2), ratio=st.floats(0.12, 0.95), n=st.integers(3, 9), rounds=st.integers(0, 3))
def test_gap_refinement_connects_exactly_when_the_refined_spacing_closes_the_chain(h, ratio, n, rounds):
    w = ratio * h / 2  # 2 w < h: the path's own points never make a chain
    path = _line(h, n)
    needed = int(np.ceil(np.log2(h / (2 * w))))  # rounds until h / 2^r <= 2 w
    if abs(h / 2 ** needed - 2 * w) < 1e-6 or abs(h / 2 ** max(needed - 1, 0) - 2 * w) < 1e-6:
        return  # a tie: touching boxes, left to the LP tolerance
    inflator = BoxInflator(w)
    res = binary_inflation(path, 0, 1, _pair(path, w), inflator, domain=DOMAIN,
                           options=_options(refine_gaps=rounds), executor="serial", rng=0)
    assert res.success == (rounds >= needed)
    assert res.status is (BinaryInflationStatus.CONNECTED if rounds >= needed
                          else BinaryInflationStatus.PATH_EXHAUSTED)
    m = len(path)
    # every inserted point lies on the path, at its parameter t, and each round halves the spacing
    t = np.asarray(res.refined_parameters)
    assert len(t) == len(res.refined_points)
    if len(t):
        assert np.allclose(res.refined_points, np.column_stack([t * h, np.zeros_like(t)]))
        assert np.all((t > 0) & (t < m - 1)) and len(np.unique(t)) == len(t)
    assert sorted(res.inflated_indices) == list(range(1, m - 1)) + list(range(m, m + len(t)))
    if res.success:
        chain = [res.graph.region(i) for i in res.chain]
        assert all(_boxes_overlap(P, Q) for P, Q in zip(chain, chain[1:]))  # interval arithmetic
        assert res.chain[0] == 0 and res.chain[-1] == 1


def test_gap_refinement_refines_only_the_gap():
    """Points already on R_a's or R_b's side are not refined: the inserted points all lie in the stretch
    where the sides break off."""
    h, w = 0.1, 0.04
    path = _line(h, 12)  # x = 0 .. 1.2
    graph = _pair(path, w)
    # both ends are already joined to the path's inner points by wide boxes
    graph.add_regions([HPolyhedron.from_box([-0.05, -0.1], [0.42, 0.1]),
                       HPolyhedron.from_box([0.78, -0.1], [1.25, 0.1])])
    res = binary_inflation(path, 0, 1, graph, BoxInflator(w), domain=DOMAIN,
                           options=_options(refine_gaps=1), executor="serial", rng=0)
    assert res.success
    x = res.refined_points[:, 0]
    assert len(x) and np.all((x > 0.35) & (x < 0.85))


def test_relaxed_retry_of_refused_seeds():
    """Without the retry the refused points leave a hole no box spans (0.4 between the boxes at 0.2 and
    0.6); with it they are inflated again, relaxed (half-width 0.0525: 0.1 apart they overlap), and close
    it."""
    h, w = 0.1, 0.07
    path = _line(h, 8)
    refuse = (0.25, 0.55)  # x = 0.3, 0.4, 0.5 are within the "margin"
    plain = BoxInflator(w, refuse)
    res = binary_inflation(path, 0, 1, _pair(path, w), plain, domain=DOMAIN, options=_options(),
                           executor="serial", rng=0)
    assert not res.success and sorted(res.failed_indices) == [3, 4, 5] and res.relaxed_indices == ()
    inflator = BoxInflator(w, refuse)
    res = binary_inflation(path, 0, 1, _pair(path, w), inflator, domain=DOMAIN,
                           options=_options(relax_refused_seeds=True), executor="serial", rng=0)
    assert res.success and res.failed_indices == () and sorted(res.relaxed_indices) == [3, 4, 5]
    retried = sorted(x for x, relaxed in inflator.calls if relaxed)
    assert np.allclose(retried, [0.3, 0.4, 0.5])
    chain = [res.graph.region(i) for i in res.chain]
    assert all(_boxes_overlap(P, Q) for P, Q in zip(chain, chain[1:]))
    centres = sorted(float(r.seed[0]) for r in res.committed)
    assert {0.3, 0.4, 0.5} <= {round(c, 6) for c in centres}  # the relaxed regions are on the chain


def test_extension_options_are_checked():
    with pytest.raises(InvalidInputError, match="refine_gaps"):
        BinaryInflationOptions(refine_gaps=-1)
    with pytest.raises(InvalidInputError, match="relax_refused_seeds must be a bool"):
        BinaryInflationOptions(relax_refused_seeds=1)
    with pytest.raises(InvalidInputError, match="needs skip_invalid_seeds=True"):
        BinaryInflationOptions(relax_refused_seeds=True, skip_invalid_seeds=False)

    class NoRelax(BoxInflator):
        with_relaxed_margin = None

    path = _line(0.1, 4)
    with pytest.raises(InvalidInputError, match="with_relaxed_margin"):
        binary_inflation(path, 0, 1, _pair(path, 0.03), NoRelax(0.03), domain=DOMAIN,
                         options=_options(relax_refused_seeds=True), executor="serial")


def test_defaults_are_the_papers_algorithm():
    o = BinaryInflationOptions()
    assert o.refine_gaps == 0 and o.relax_refused_seeds is False
    h, w = 0.1, 0.03
    path = _line(h, 6)
    res = binary_inflation(path, 0, 1, _pair(path, w), BoxInflator(w), domain=DOMAIN,
                           options=_options(), executor="serial", rng=0)
    assert res.status is BinaryInflationStatus.PATH_EXHAUSTED and len(res.refined_points) == 0


def test_iris_zo_margin_refusal_is_a_margin_error_and_the_relaxed_copy_inflates():
    from gcsbridge.collision.toys import Box, PointWorld
    from gcsbridge.iris.zo import IrisZoInflator, IrisZoOptions

    world = PointWorld([0.0, 0.0], [1.0, 1.0], [Box([0.5, 0.5], [0.1, 0.1])], resolution=0.001)
    seed = np.array([0.395, 0.5])  # 5 mm from the box's face, margin 10 mm
    inflator = IrisZoInflator(world, IrisZoOptions(max_iterations=1, num_particles=200, epsilon=0.05,
                                                   configuration_space_margin=0.01))
    domain = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0])
    with pytest.raises(MarginError, match="configuration_space_margin"):
        inflator.inflate(seed, domain, rng=0)
    relaxed = inflator.with_relaxed_margin()
    assert relaxed.options.relax_margin and not inflator.options.relax_margin
    R = relaxed.inflate(seed, domain, rng=0).region
    assert R.contains(seed)
    assert not R.contains([0.4005, 0.5])  # the obstacle's face straight ahead of the seed stays outside
