"""IRIS-ZO: schedule, the cases of Drake's ``iris_zo_test.cc``, certificate, quirk flags, properties, bad
input.

Reference numbers (pydrake 1.51.1, default options; Drake's ``planning/iris/test/iris_zo_test.cc`` fixtures,
run through pydrake): cross C-space seed (0,0) -> 8 faces (4 non-redundant), MVE 1.1225 (max_iterations=1) /
1.1215 (3), bbox +-0.85; seed (-1.8,0) -> 6 faces, MVE 0.454 / 0.569 for max_iterations 1 / 2; double pendulum
-> 6 faces, MVE 2.209, in/out points of Drake's CheckRegion. Our RNG differs from Drake's, so matches are
statistical.
"""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from gcsbridge.collision.base import BatchCollisionChecker
from gcsbridge.errors import InCollisionError, InvalidInputError, UnboundedSetError
from gcsbridge.iris import (
    IrisZoInflator,
    IrisZoOptions,
    IrisZoStatus,
    iris_zo,
    iris_zo_schedule,
    sample_count,
)
from gcsbridge.iris.zo import (
    OuterIteration,
    bisect_toward_center,
    choose_region,
    greedy_separating_planes,
    inner_delta,
    outer_delta,
    tangent_plane,
    unadaptive_test,
)
from gcsbridge.sets import HPolyhedron, Hyperellipsoid
from _shims import import_shim


# --------------------------------------------------------------------------------------------------- fixtures
class CrossChecker(BatchCollisionChecker):
    """Drake's cross C-space, exact: ball r=0.1 in [-2,2]^2 among unit boxes centred (+-1,+-1); touching
    collides."""

    centers = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])

    def __init__(self, radius: float = 0.1) -> None:
        super().__init__([-2.0, -2.0], [2.0, 2.0], resolution=0.01)
        self.radius = radius

    def distance(self, Q: np.ndarray) -> np.ndarray:
        d = np.abs(Q[:, None, :] - self.centers[None]) - 0.5
        out = np.linalg.norm(np.maximum(d, 0.0), axis=2) + np.minimum(np.max(d, axis=2), 0.0)
        return out.min(axis=1)

    def _are_free(self, Q: np.ndarray) -> np.ndarray:
        return self.distance(Q) > self.radius


class PendulumChecker(BatchCollisionChecker):
    """Drake's DoublePendulum: l1=2, l2=1, ball r=0.5 at the tip, walls at x=+-1.83; free iff |x_tip| < w -
    r."""

    def __init__(self) -> None:
        super().__init__([-1.57, -1.57], [1.57, 1.57], resolution=0.01)

    def _are_free(self, Q: np.ndarray) -> np.ndarray:
        x = 2.0 * np.sin(Q[:, 0]) + 1.0 * np.sin(Q[:, 0] + Q[:, 1])
        return np.abs(x) < 1.83 - 0.5


CROSS = CrossChecker()
CROSS_DOMAIN = HPolyhedron.from_box([-2.0, -2.0], [2.0, 2.0])
PEND = PendulumChecker()
PEND_DOMAIN = HPolyhedron.from_box(PEND.lower, PEND.upper)

# a cheaper configuration for property tests (fewer samples; still the full algorithm)
FAST = IrisZoOptions(num_particles=200, epsilon=0.05, delta=0.1, max_iterations=2, mixing_steps=20)


def non_redundant_faces(P: HPolyhedron, tol: float = 1e-7) -> int:
    """Rows i with max_{x in P without row i} a_i x > b_i (one LP each)."""
    keep = 0
    for i in range(P.num_faces):
        mask = np.arange(P.num_faces) != i
        res = scipy.optimize.linprog(-P.A[i], A_ub=np.vstack([P.A[mask], P.A[i]]),
                                     b_ub=np.concatenate([P.b[mask], [P.b[i] + 1.0]]),
                                     bounds=[(None, None)] * P.dim, method="highs")
        keep += int(-res.fun > P.b[i] + tol)
    return keep


def uniform_in(P: HPolyhedron, n: int, rng) -> np.ndarray:
    """Exactly uniform samples of a low-dimensional polytope by rejection from its bounding box (at most 40
    batches of 10 n draws; a sliver that thin falls back to long hit-and-run chains)."""
    lo, hi = P.bounding_box()
    out = []
    got = 0
    for _ in range(40):
        X = rng.uniform(lo, hi, size=(10 * n, P.dim))
        X = X[P.contains(X)]
        out.append(X)
        got += len(X)
        if got >= n:
            return np.vstack(out)[:n]
    return P.hit_and_run(n, rng=rng, mixing_steps=500)


def collision_fraction(P: HPolyhedron, checker, n: int = 4000, seed: int = 12345) -> float:
    """Monte Carlo fraction of P in collision, from n samples of an rng independent of the algorithm's."""
    X = uniform_in(P, n, np.random.default_rng(seed))
    return float(np.mean(~checker.are_free(X)))


def mc_slack(eps: float, n: int) -> float:
    """Four standard deviations of a binomial fraction at eps."""
    return 4.0 * math.sqrt(eps * (1 - eps) / n)


# --------------------------------------------------------------------------------------------------- schedule
def test_schedule_matches_drake_numbers():
    S = iris_zo_schedule()
    assert S[0, :5].tolist() == [3193, 4302, 4951, 5411, 5768]
    assert S[0, 19] == 7986
    assert S[1, 0] == 4302 and S[1, 19] == 9095
    assert S[2, 0] == 4951 and S[2, 19] == 9744
    S1 = iris_zo_schedule(IrisZoOptions(max_iterations=1))
    assert S1.shape == (1, 20)
    assert S1[0, :5].tolist() == [2795, 3904, 4553, 5013, 5370]


@given(
    eps=st.floats(1e-3, 0.5), delta=st.floats(1e-4, 0.5), tau=st.floats(0.05, 0.95),
    i=st.integers(0, 6), k=st.integers(1, 30), max_it=st.integers(1, 5),
)
def test_schedule_closed_form(eps, delta, tau, i, k, max_it):
    basel = 6.0 / math.pi**2
    d_o = delta if max_it == 1 else delta * basel / (i + 1) ** 2
    d_k = d_o * basel / k**2
    expected = math.floor(2.0 * math.log(1.0 / d_k) / (tau**2 * eps) + 0.5)
    assert sample_count(eps, inner_delta(outer_delta(delta, i, max_it), k), tau) == expected


def test_basel_split_sums_to_delta():
    inner = sum(inner_delta(1.0, k) for k in range(1, 4001))
    total = sum(outer_delta(0.05, i, 3) * inner for i in range(4000))
    assert total == pytest.approx(0.05, rel=1e-3) and total < 0.05
    assert outer_delta(0.05, 0, 1) == 0.05


def test_unadaptive_test_caps_and_threshold():
    assert unadaptive_test(5000, 3193, 0.01, 0.5) == (3193, pytest.approx(15.965), False)
    x, thr, ok = unadaptive_test(15, 3193, 0.01, 0.5)
    assert (x, ok) == (15, True)
    assert not unadaptive_test(16, 3193, 0.01, 0.5)[2]


def test_certificate_rounds_follow_the_schedule():
    # num_particles > N_test early: N_draw is the max
    opts = IrisZoOptions(num_particles=4000, max_iterations=2)
    res = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=opts, rng=3)
    S = iris_zo_schedule(opts)
    for r in res.certificate.rounds:
        n_test = sample_count(opts.epsilon, inner_delta(outer_delta(opts.delta, r.outer_iteration,
                                                                    opts.max_iterations), r.round), opts.tau)
        if r.round <= S.shape[1]:
            assert n_test == S[r.outer_iteration, r.round - 1]
        assert r.num_test == n_test
        assert r.num_draw == max(n_test, 4000)
        assert r.num_counted == min(r.num_collisions, r.num_test)
        assert r.threshold == pytest.approx((1 - opts.tau) * opts.epsilon * r.num_test)
        assert r.passed == (r.num_counted <= r.threshold)
    assert res.certificate.delta_spent <= opts.delta
    assert res.certificate.num_checks == res.num_checks > 0
    assert res.certificate.timings.total > 0


# ---------------------------------------------------------------------------------------------- Drake's cases
def test_cross_origin_default_path():
    res = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, rng=0)  # default options
    assert res.status in (IrisZoStatus.CONVERGED, IrisZoStatus.CONVERGED_RELATIVE)
    assert res.certified
    assert res.region.num_faces == 8
    assert non_redundant_faces(res.region) == 4
    assert res.ellipsoid.volume() == pytest.approx(1.1215, rel=0.10)
    lo, hi = res.region.bounding_box()
    np.testing.assert_allclose(hi, [0.85, 0.85], atol=0.05)
    np.testing.assert_allclose(lo, [-0.85, -0.85], atol=0.05)
    np.testing.assert_allclose(np.linalg.norm(res.region.A, axis=1), 1.0)
    np.testing.assert_array_equal(res.region.A[:4], CROSS_DOMAIN.A)  # domain rows first
    # the diamond's planes sit about 0.5975 from the origin (corner distance 0.6071 minus the margin)
    np.testing.assert_allclose(res.region.b[4:], 0.5975, atol=0.01)
    assert collision_fraction(res.region, CROSS) <= 0.01 + mc_slack(0.01, 4000)
    # the best region is returned (QUIRK 3 fixed): the largest MVE among the outer iterations
    assert res.ellipsoid.volume() == pytest.approx(max(res.mve_volumes))


def test_cross_origin_one_iteration_first_rounds():
    res = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=IrisZoOptions(max_iterations=1), rng=1)
    r0, r1 = res.certificate.rounds[:2]
    assert (r0.num_test, r1.num_test) == (2795, 3904)
    assert r0.threshold == pytest.approx(13.975) and r1.threshold == pytest.approx(19.52)
    assert 0.30 < r0.num_collisions / r0.num_draw < 0.41  # Drake logged N_col 989 of 2795 (0.354)
    assert r1.passed
    assert res.ellipsoid.volume() == pytest.approx(1.1225, rel=0.10)
    assert res.status is IrisZoStatus.MAX_ITERATIONS


@pytest.mark.parametrize("max_iterations, volume, faces", [(1, 0.454, 6), (2, 0.569, 6)])
def test_cross_arm_seed(max_iterations, volume, faces):
    vols = []
    for s in range(3):
        res = iris_zo([-1.8, 0.0], CROSS_DOMAIN, CROSS, options=IrisZoOptions(max_iterations=max_iterations),
                      rng=s)
        assert res.region.contains([-1.8, 0.0])
        assert res.region.num_faces == faces  # Drake's table counts all rows here (4 domain + 2 planes)
        vols.append(res.ellipsoid.volume())
    assert np.mean(vols) == pytest.approx(volume, rel=0.10)
    if max_iterations == 1:
        assert res.region.bounding_box()[1][0] == pytest.approx(-0.89, abs=0.05)


def test_cross_vertical_arm_seed():
    # Drake: seed (0,1), default options -> 8 faces, MVE 2.532, y in [-2, 2] (the whole vertical arm)
    vols, faces = [], []
    for s in range(3):
        res = iris_zo([0.0, 1.0], CROSS_DOMAIN, CROSS, rng=s)
        vols.append(res.ellipsoid.volume())
        faces.append(res.region.num_faces)
        lo, hi = res.region.bounding_box()
        assert lo[1] == pytest.approx(-2.0) and hi[1] == pytest.approx(2.0)
        assert abs(lo[0]) < 0.45 and abs(hi[0]) < 0.45
    assert np.median(vols) == pytest.approx(2.532, rel=0.10)
    assert np.median(faces) == 8


def test_cross_containment_points_like_drakes_python_test():
    # Drake's iris_test.py: containment_points [[0,0],[1,0]] (a 2 x m matrix: points (0,1) and (0,0))
    Q = np.array([[0.0, 1.0], [0.0, 0.0]])
    res = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=IrisZoOptions(max_iterations=1),
                  containment_points=Q, rng=0)
    assert np.all(res.region.contains(np.array([[0.0, 0.5], [0.0, 1.0], [0.0, 0.0]])))


def test_double_pendulum():
    res = iris_zo([0.0, 0.0], PEND_DOMAIN, PEND, rng=0)
    assert res.certified
    assert res.ellipsoid.volume() >= 2.0
    assert res.ellipsoid.volume() == pytest.approx(2.209, rel=0.10)
    assert 5 <= res.region.num_faces <= 7  # Drake: 6 (4 joint-limit rows + 2 planes)
    inside = np.array([[0.4, 0.0], [0.3, 0.3], [-0.4, 0.0], [-0.3, -0.3]])
    outside = np.array([[0.5, 0.0], [0.4, 0.3], [-0.5, 0.0], [-0.4, -0.3]])
    assert np.all(res.region.contains(inside))
    assert not np.any(res.region.contains(outside))
    assert collision_fraction(res.region, PEND) <= 0.01 + mc_slack(0.01, 4000)


@pytest.mark.parametrize("remove_all", [False, True])
def test_postprocess_remove_collisions(remove_all):
    # Drake's PostprocessRemoveCollisions: tau=0.01, eps=delta=0.99, max_iterations=1; (0.5, 0) collides
    opts = IrisZoOptions(tau=0.01, epsilon=0.99, delta=0.99, max_iterations=1,
                         remove_all_collisions_possible=remove_all)
    res = iris_zo([0.0, 0.0], PEND_DOMAIN, PEND, options=opts, rng=0)
    assert res.region.contains([0.5, 0.0]) == (not remove_all)
    assert res.certified
    if remove_all:  # QUIRK 9 fixed: the polytope after the clean-up pass was tested again
        assert res.certificate.final_round.kind == "retest"
        assert res.certificate.rounds[0].passed and res.certificate.rounds[0].num_planes_added > 0
        compat = iris_zo([0.0, 0.0], PEND_DOMAIN, PEND, options=opts.__class__(
            **{**opts.__dict__, "drake_compat_no_retest": True}), rng=0)
        assert compat.certificate.final_round is None and not compat.certified
        assert len(compat.certificate.rounds) == 1


# ------------------------------------------------------------------------------------------------ QUIRK flags
def test_uint8_argsort_flag_limits_candidates():
    fixed = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=IrisZoOptions(max_iterations=1), rng=0)
    compat = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS,
                     options=IrisZoOptions(max_iterations=1, drake_compat_uint8_argsort=True), rng=0)
    r_fixed, r_compat = fixed.certificate.rounds[0], compat.certificate.rounds[0]
    assert r_fixed.num_collisions > 256
    assert r_fixed.num_candidates == min(r_fixed.num_collisions, 1000)
    assert all(r.num_candidates <= 256 for r in compat.certificate.rounds)
    # same stream, same first round: only the candidate cap differs
    assert r_compat.num_collisions == r_fixed.num_collisions and r_compat.num_candidates == 256


def test_return_best_vs_current():
    # seed (0,0), default options: the second MVE is (slightly) smaller than the first
    for s in range(10):
        fixed = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, rng=s)
        v = fixed.mve_volumes
        if len(v) == 2 and v[1] < v[0]:
            break
    else:  # pragma: no cover
        pytest.skip("no shrinking second iteration in 10 seeds")
    assert fixed.returned_iteration == 0 and fixed.ellipsoid.volume() == pytest.approx(v[0])
    compat = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=IrisZoOptions(drake_compat_return_current=True),
                     rng=s)
    assert compat.mve_volumes == v
    assert compat.returned_iteration == 1 and compat.ellipsoid.volume() == pytest.approx(v[1])


def _outer(i, vol, seed_in, passed=True):
    from gcsbridge.iris.zo import IrisZoRound

    P = HPolyhedron.from_box([-1.0 - i, -1.0], [1.0 + i, 1.0])
    rnd = IrisZoRound(i, 1, 0.01, 10, 10, 0, 0, 1.0, passed, 0, 0)
    return OuterIteration(i, P, Hyperellipsoid.from_ball([0.0, 0.0], 1.0), vol, rnd, seed_in)


def test_choose_seed_check_and_best():
    o = IrisZoOptions()
    outs = [_outer(0, 1.0, True), _outer(1, 2.0, True), _outer(2, 3.0, False)]
    # a termination exit whose polytope lost the seed: fixed -> best containing the seed; Drake -> current
    assert choose_region(outs, IrisZoStatus.MAX_ITERATIONS, o).index == 1
    compat = IrisZoOptions(drake_compat_seed_check=True, drake_compat_return_current=True)
    assert choose_region(outs, IrisZoStatus.MAX_ITERATIONS, compat).index == 2
    assert choose_region(outs, IrisZoStatus.SEED_NOT_CONTAINED, compat).index == 1
    # certified regions first, then volume
    outs2 = [_outer(0, 1.0, True), _outer(1, 2.0, True, passed=False)]
    assert choose_region(outs2, IrisZoStatus.MAX_ITERATIONS, o).index == 0
    assert IrisZoOptions.drake_compatible().drake_compat_no_retest


# ---------------------------------------------------------------------------------------------------- steps
def test_hit_and_run_samples_uniform_inside_and_deterministic():
    from gcsbridge.iris.zo import hit_and_run_samples

    P = HPolyhedron.from_box([0.0, -1.0, 2.0], [1.0, 1.0, 5.0])
    X = hit_and_run_samples(P, 6000, rng=np.random.default_rng(0))
    assert X.shape == (6000, 3) and np.all(P.contains(X, tol=1e-9))
    np.testing.assert_allclose(X.mean(axis=0), [0.5, 0.0, 3.5], atol=0.05)
    # uniform variances
    np.testing.assert_allclose(X.var(axis=0), np.array([1.0, 2.0, 3.0]) ** 2 / 12, rtol=0.08)
    Y = hit_and_run_samples(P, 6000, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(X, Y)
    # a triangle: the fraction of samples in the corner triangle x + y >= 1.5 is its area share (1/8 / 1/2)
    T = HPolyhedron(np.array([[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]]), np.array([0.0, 0.0, 2.0]))
    Z = hit_and_run_samples(T, 8000, rng=np.random.default_rng(1))
    assert np.mean(Z.sum(axis=1) >= 1.5) == pytest.approx(0.4375, abs=0.03)


def test_bisection_batched_and_on_the_colliding_side():
    calls = []

    def free(Q):
        calls.append(len(Q))
        return CROSS.are_free(Q)

    P = np.array([[0.9, 0.9], [-0.7, 0.8], [1.0, -1.0]])
    out = bisect_toward_center(np.zeros(2), P, free, 10)
    assert calls == [3] * 10  # one batched call per step for all candidates
    assert np.all(~CROSS.are_free(out))
    # within |p - c| / 2^10 of the boundary along each ray
    back = out - (out / np.linalg.norm(out, axis=1)[:, None]) * np.linalg.norm(P, axis=1)[:, None] / 2**10
    assert np.all(CROSS.are_free(back - 1e-12 * out))


def test_tangent_plane_and_relax_margin():
    E = Hyperellipsoid(np.diag([1.0, 4.0]), [0.0, 0.0])
    a, beta = tangent_plane(E, np.array([1.0, 1.0]), 0.01, False)
    np.testing.assert_allclose(a, np.array([1.0, 16.0]) / np.hypot(1.0, 16.0))
    assert beta == pytest.approx(a @ [1.0, 1.0] - 0.01)
    with pytest.raises(InvalidInputError, match="configuration_space_margin"):
        tangent_plane(E, np.array([0.1, 0.0]), 1.0, False)
    a, beta = tangent_plane(E, np.array([0.1, 0.0]), 1.0, True)
    assert beta == pytest.approx(0.05)


def test_greedy_planes_nearest_first_and_skips_cut_particles():
    E = Hyperellipsoid.from_ball([0.0, 0.0], 1.0)
    C = np.array([[2.0, 0.0], [1.0, 0.0], [3.0, 0.1], [0.0, -1.5]])
    A, b = greedy_separating_planes(E, C, margin=0.0, relax_margin=False, max_planes=0)
    np.testing.assert_allclose(A, [[1.0, 0.0], [0.0, -1.0]])  # (1,0) first; it cuts (2,0) and (3,0.1)
    np.testing.assert_allclose(b, [1.0, 1.5])
    A1, _ = greedy_separating_planes(E, C, margin=0.0, relax_margin=False, max_planes=1)
    assert A1.shape == (1, 2)


# ------------------------------------------------------------------------------------------------- properties
def _random_world(seed: int):
    from gcsbridge.collision.toys import Box, PointWorld

    rng = np.random.default_rng(seed)
    boxes = []
    for _ in range(int(rng.integers(1, 5))):
        boxes.append(Box(rng.uniform(-1.5, 1.5, 2), rng.uniform(0.1, 0.6, 2)))
    world = PointWorld([-2.0, -2.0], [2.0, 2.0], boxes, robot_radius=float(rng.uniform(0.0, 0.1)))
    cand = rng.uniform(-2.0, 2.0, (200, 2))
    # seeds farther than 2 configuration_space_margin from every obstacle (a seed within the margin is refused
    # with a documented InvalidInputError): the point and a ring of radius 0.02 around it are free
    ring = 0.02 * np.c_[np.cos(np.linspace(0, 2 * np.pi, 64)), np.sin(np.linspace(0, 2 * np.pi, 64))]
    ring_free = world.are_free((cand[:, None, :] + ring).reshape(-1, 2)).reshape(200, 64).all(1)
    clear = world.are_free(cand) & ring_free
    free = cand[clear]
    if len(free) >= 2:  # put a containment partner first whose segment to free[0] is collision-free
        ok = world.edges_free(np.repeat(free[:1], len(free) - 1, axis=0), free[1:], step=0.01)
        if np.any(ok):
            j = 1 + int(np.flatnonzero(ok)[0])
            free = np.vstack([free[0], free[j], np.delete(free, [0, j], axis=0)])
        else:
            free = free[:1]
    return world, free


@settings(deadline=None)
@given(seed=st.integers(0, 2**31 - 1), rseed=st.integers(0, 2**31 - 1))
def test_property_region_contains_seed_inside_domain_and_mostly_free(seed, rseed):
    world, free = _random_world(seed)
    if len(free) < 2:
        return
    q = free[0]
    res = iris_zo(q, CROSS_DOMAIN, world, options=FAST, containment_points=np.vstack([q, free[1]]), rng=rseed)
    R = res.region
    assert R.contains(q)
    assert R.contains(free[1], tol=1e-7)
    lo, hi = R.bounding_box()
    assert np.all(lo >= -2.0 - 1e-7) and np.all(hi <= 2.0 + 1e-7)
    assert res.ellipsoid.center.shape == (2,) and R.contains(res.ellipsoid.center)
    if res.certified:
        frac = collision_fraction(R, world, n=4000, seed=rseed + 1)
        assert frac <= FAST.epsilon + mc_slack(FAST.epsilon, 4000)


def test_regions_are_certified_and_mostly_free_on_fixed_worlds():
    """The property above only checks certified regions; here certification is required to happen: 20 fixed
    random worlds (20 of 20 certified when written), each certified region <= epsilon in collision by exact
    rejection sampling (``uniform_in``, an rng independent of the algorithm's)."""
    certified = tried = 0
    for seed in range(20):
        world, free = _random_world(seed)
        if len(free) < 2:
            continue
        tried += 1
        res = iris_zo(free[0], CROSS_DOMAIN, world, options=FAST, containment_points=free[:2], rng=seed)
        if res.certified:
            certified += 1
            assert collision_fraction(res.region, world, n=4000, seed=seed + 1) <= (
                FAST.epsilon + mc_slack(FAST.epsilon, 4000))
    assert tried >= 15 and certified >= 0.9 * tried, (certified, tried)


@settings(deadline=None)
@given(seed=st.integers(0, 2**31 - 1), rseed=st.integers(0, 2**31 - 1))
def test_property_same_seed_same_region(seed, rseed):
    world, free = _random_world(seed)
    if len(free) < 1:
        return
    a = iris_zo(free[0], CROSS_DOMAIN, world, options=FAST, rng=rseed)
    b = iris_zo(free[0], CROSS_DOMAIN, world, options=FAST, rng=rseed)
    assert a.region == b.region
    assert a.certificate.rounds == b.certificate.rounds


def test_different_rng_gives_different_region():
    a = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=FAST, rng=1)
    b = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=FAST, rng=2)
    assert a.region != b.region


def test_parameterization_checks_in_the_image():
    # regions grow in q; the checker sees f(q) = 2 q, so the region is the cross's origin region scaled by 1/2
    opts = IrisZoOptions(max_iterations=1, parameterization=_double)
    res = iris_zo([0.0, 0.0], HPolyhedron.from_box([-1.0, -1.0], [1.0, 1.0]), CROSS, options=opts, rng=0)
    assert res.ellipsoid.volume() == pytest.approx(1.1225 / 4, rel=0.15)


def _double(Q):
    return 2.0 * np.asarray(Q)


def test_inflator_is_picklable_and_wraps_iris_zo():
    inf = IrisZoInflator(CROSS, FAST)
    inf2 = pickle.loads(pickle.dumps(inf))
    out = inf2.inflate([0.0, 0.0], CROSS_DOMAIN, rng=0)
    assert out.generator == "iris_zo" and out.region.contains([0.0, 0.0])
    assert out.certificate.certified and out.num_checks > 0
    assert out.region == iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=FAST, rng=0).region


# -------------------------------------------------------------------------------------------------- bad input
def test_bad_inputs():
    with pytest.raises(InCollisionError, match="seed"):
        iris_zo([1.0, 1.0], CROSS_DOMAIN, CROSS)
    with pytest.raises(InvalidInputError, match="outside the domain"):
        iris_zo([3.0, 0.0], CROSS_DOMAIN, CROSS)
    with pytest.raises(UnboundedSetError):
        iris_zo([0.0, 0.0], HPolyhedron(np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([1.0, 1.0])), CROSS)
    with pytest.raises(InvalidInputError, match="dimension"):
        iris_zo([0.0, 0.0, 0.0], CROSS_DOMAIN, CROSS)
    with pytest.raises(InvalidInputError, match="checker has dimension"):
        iris_zo([0.0, 0.0, 0.0], HPolyhedron.from_box([-1] * 3, [1] * 3), CROSS)
    with pytest.raises(InvalidInputError, match="NaN"):
        iris_zo([np.nan, 0.0], CROSS_DOMAIN, CROSS)
    with pytest.raises(InCollisionError, match="containment points"):
        iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, containment_points=[[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(InvalidInputError, match="convex hull"):
        iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, containment_points=[[0.0, 1.0], [0.0, 0.5]])
    with pytest.raises(InvalidInputError, match="shape"):
        iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, containment_points=[[0.0, 1.0, 0.0]])
    with pytest.raises(InvalidInputError, match="centred at the seed"):
        iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS,
                starting_ellipsoid=Hyperellipsoid.from_ball([0.1, 0.0], 0.01))
    with pytest.raises(InvalidInputError, match="configuration_space_margin"):
        iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS,
                options=IrisZoOptions(configuration_space_margin=1e8, max_iterations=1))
    res = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, rng=0,
                  options=IrisZoOptions(configuration_space_margin=1e8, relax_margin=True, max_iterations=1))
    assert res.region.contains([0.0, 0.0])


@pytest.mark.parametrize("kw", [
    dict(tau=1.5), dict(epsilon=0.0), dict(delta=1.0), dict(num_particles=0),
    dict(max_iterations_separating_planes=0),
    dict(mixing_steps=0), dict(configuration_space_margin=-1.0), dict(num_particles=10.5), dict(solver=3),
    dict(starting_ellipsoid_radius=0.0), dict(termination_threshold=float("nan")), dict(sampler="rounding"),
])
def test_options_validation(kw):
    with pytest.raises(InvalidInputError):
        IrisZoOptions(**kw)


@pytest.mark.parametrize("field, value", [
    ("num_particles", 0), ("num_particles", True), ("tau", 1.0), ("delta", float("nan")), ("epsilon", 0.0),
    ("mixing_steps", 2.5), ("bisection_steps", -1), ("configuration_space_margin", -0.1),
    ("starting_ellipsoid_radius", 0.0), ("qp_solver", None), ("qp_solver_options", 3),
])
def test_options_validation_names_the_field(field, value):
    with pytest.raises(InvalidInputError, match=rf"^IrisZoOptions\.{field} must be .*, got "):
        IrisZoOptions(**{field: value})


def test_options_are_frozen_keyword_only():
    o = IrisZoOptions()
    with pytest.raises(Exception):
        o.tau = 0.3  # type: ignore[misc]
    with pytest.raises(TypeError):
        IrisZoOptions(1000)  # type: ignore[misc]


# ----------------------------------------------------------------------------------------------- avoid_points
def test_avoid_points_are_excluded_and_validated():
    from gcsbridge.iris.zo import IrisZoInflator

    o = IrisZoOptions(max_iterations=1)
    plain = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=o, rng=0)
    # free points inside the plain region (a region never has to exclude them): the caller says "avoid"
    avoid = np.array([[0.35, 0.0], [0.0, -0.3], [3.0, 3.0]])  # the last one is outside the domain (ignored)
    assert plain.region.contains(avoid[:2]).all() and CROSS.are_free(avoid[:2]).all()
    res = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=o, avoid_points=avoid, rng=0)
    assert not res.region.contains(avoid[:2], tol=0.0).any() and res.avoid_points_inside == 0
    assert res.region.contains([0.0, 0.0]) and res.certified
    assert res.certificate.final_round.num_avoid == 0  # the returned polytope was tested after the last cut
    assert any(r.num_avoid > 0 for r in res.certificate.rounds)
    # avoid points never enter the statistic: the first round (same rng, same polytope) counts what plain
    # counts too
    assert res.certificate.rounds[0].num_collisions == plain.certificate.rounds[0].num_collisions
    out = IrisZoInflator(CROSS, o).inflate([0.0, 0.0], CROSS_DOMAIN, rng=0, avoid_points=avoid[:1])
    assert not out.region.contains(avoid[0], tol=0.0)
    for bad, msg in ((np.zeros((2, 3)), "avoid_points must have shape"), ([[np.nan, 0.0]], "NaN or inf"),
                     ([[0.0, 0.0]], "within configuration_space_margin")):
        with pytest.raises(InvalidInputError, match=msg):
            iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=o, avoid_points=bad, rng=0)


def test_samplers_and_drake_compatible():
    assert IrisZoOptions().sampler == "rounded"
    assert IrisZoOptions.drake_compatible().sampler == "drake_single_chain"
    assert IrisZoOptions.drake_compatible(sampler="rounded").sampler == "rounded"
    o = IrisZoOptions(max_iterations=1, num_particles=200, epsilon=0.05)
    for sampler in ("rounded", "independent_chains", "drake_single_chain"):
        res = iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=dataclasses.replace(o, sampler=sampler), rng=1)
        assert res.region.contains([0.0, 0.0]) and res.certified
        assert {r.rounding for r in res.certificate.rounds} == ({"mve"} if sampler == "rounded" else {"none"})


def test_deprecated_module_path_iris_zo(monkeypatch):
    """``gcsbridge.iris.iris_zo`` (the module's old path) is a shim: it warns, re-exports
    :mod:`gcsbridge.iris.zo`, and the package attribute it replaces on import stays callable as
    :func:`iris_zo`."""
    import gcsbridge.iris
    from gcsbridge.iris import zo as new

    old = import_shim(monkeypatch, "gcsbridge.iris.iris_zo", new)
    assert set(new.__all__) <= set(old.__all__)
    assert old.iris_zo is new.iris_zo and old.IrisZoOptions is new.IrisZoOptions
    assert old.IrisZoInflator is new.IrisZoInflator and old.sample_count is new.sample_count
    assert gcsbridge.iris.iris_zo is old  # the import replaced the function by the module ...
    o = IrisZoOptions(max_iterations=1, num_particles=100, epsilon=0.1)
    # ... still iris_zo
    via_shim = gcsbridge.iris.iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=o, rng=0)
    direct = new.iris_zo([0.0, 0.0], CROSS_DOMAIN, CROSS, options=o, rng=0)
    np.testing.assert_array_equal(via_shim.region.A, direct.region.A)
    np.testing.assert_array_equal(via_shim.region.b, direct.region.b)


# ---------------------------------------------------------------------------------------------------- example
def test_example_draws_png(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "iris_zo_2d.py"
    spec = importlib.util.spec_from_file_location("iris_zo_2d_example", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    png = mod.main(str(tmp_path))
    assert Path(png).is_file() and Path(png).stat().st_size > 10_000
    V = mod.polygon_vertices(HPolyhedron.from_box([0.0, 0.0], [1.0, 2.0]))
    assert len(V) == 4
