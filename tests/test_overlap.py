"""Tests of gcsbridge.overlap: LP intersection tests, witness-point QPs, pairwise intersections."""

from __future__ import annotations

import numpy as np
from _oracles import lp_overlap_margin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from gcsbridge.errors import InvalidInputError
from gcsbridge.overlap import (box_distance, intersection_chebyshev_radius, intersection_margin, intersects,
                               pairwise_intersections, pairwise_intersections_with_stats, witness_points)
from gcsbridge.sets import HPolyhedron

from strategies import disjoint_pairs, polytopes, random_polytope, seeds, touching_pairs, translated_pairs

box = HPolyhedron.from_box


# ------------------------------------------------------------------ worked examples
def test_boxes_touching_face_edge_vertex_and_gaps():
    A = box([0.0, 0.0], [1.0, 1.0])
    assert intersects(A, box([1.0, 0.0], [2.0, 1.0]))  # face
    assert intersects(A, box([1.0, 1.0], [2.0, 2.0]))  # vertex
    assert intersects(A, box([1.0 + 1e-8, 0.0], [2.0, 1.0]))  # within Drake's 1e-7
    assert not intersects(A, box([1.0 + 1e-6, 0.0], [2.0, 1.0]))
    assert not intersects(A, box([1.1, 0.0], [2.0, 1.0]))


def test_slanted_gap_tolerance_is_two_tol():
    # two half-planes x + y <= 1 and x + y >= 1 + g, inside a big box
    big = box([-5.0, -5.0], [5.0, 5.0])
    a = np.array([[1.0, 1.0]]) / np.sqrt(2)
    for g, expect in ((1e-7, True), (1.9e-7, True), (1e-6, False), (1e-3, False)):
        P = big.add_halfspaces(a, [1.0 / np.sqrt(2)])
        Q = big.add_halfspaces(-a, [-(1.0 / np.sqrt(2) + g)])
        assert intersects(P, Q) is expect, g
        assert intersection_margin(P, Q) == pytest.approx(-g / 2, abs=1e-9)


def test_chebyshev_radius_of_intersection():
    A = box([0.0, 0.0], [2.0, 2.0])
    assert intersection_chebyshev_radius(A, box([1.0, 1.0], [3.0, 3.0])) == pytest.approx(0.5)
    assert intersection_chebyshev_radius(A, box([2.0, 0.0], [3.0, 2.0])) == pytest.approx(0.0, abs=1e-9)
    assert intersection_chebyshev_radius(A, box([2.5, 0.0], [3.0, 2.0])) == -np.inf


def test_witness_points_known_answer():
    w = witness_points(box([0.0, 0.0], [1.0, 1.0]), box([2.0, 2.0], [3.0, 3.0]))
    assert w.distance == pytest.approx(np.sqrt(2), abs=1e-6)
    np.testing.assert_allclose(w.q_a, [1.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(w.q_b, [2.0, 2.0], atol=1e-6)
    w = witness_points(box([0.0, 0.0], [2.0, 2.0]), box([1.0, 1.0], [3.0, 3.0]))
    assert w.distance == 0.0 and np.array_equal(w.q_a, w.q_b)
    np.testing.assert_allclose(w.q_a, [1.5, 1.5], atol=1e-7)  # Chebyshev centre of the intersection


def test_pairwise_known_chain():
    regs = [box([0.0], [1.0]), box([1.0], [2.0]), box([2.5], [3.0]), box([0.5], [0.7])]
    assert pairwise_intersections(regs) == [(0, 1), (0, 3)]
    edges, stats = pairwise_intersections_with_stats(regs)
    assert stats.num_pairs == 6 and stats.num_lps <= stats.num_candidates
    _, raw = pairwise_intersections_with_stats(regs, prefilter=False)
    assert raw.num_lps == raw.num_candidates == stats.num_candidates
    assert stats.num_pairs_pruned == 6 - stats.num_lps
    assert pairwise_intersections([]) == [] and pairwise_intersections(regs[:1]) == []


def test_box_distance():
    d = box_distance(
        np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]), np.array([[4.0, 5.0]]), np.array([[6.0, 6.0]])
    )
    assert d[0] == pytest.approx(5.0)


# ------------------------------------------------------------------ bad input
def test_bad_input():
    A = box([0.0, 0.0], [1.0, 1.0])
    with pytest.raises(InvalidInputError, match="dimensions differ"):
        intersects(A, box([0.0], [1.0]))
    with pytest.raises(InvalidInputError, match="HPolyhedron"):
        intersects(A, np.eye(2))
    with pytest.raises(InvalidInputError, match="tol"):
        intersects(A, A, tol=-1.0)
    with pytest.raises(InvalidInputError, match="tol"):
        intersects(A, A, tol=float("nan"))
    with pytest.raises(InvalidInputError, match="solver"):
        intersects(A, A, solver="no-such-solver")
    with pytest.raises(InvalidInputError, match="dimension"):
        pairwise_intersections([A, box([0.0], [1.0])])
    with pytest.raises(InvalidInputError, match="HPolyhedron"):
        pairwise_intersections([A, "box"])
    with pytest.raises(InvalidInputError):
        witness_points(A, box([0.0] * 3, [1.0] * 3))


def test_empty_region_never_intersects():
    empty = HPolyhedron(np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([0.0, -1.0]))  # x <= 0 and x >= 1
    assert not intersects(empty, box([-5.0, -5.0], [5.0, 5.0]))


# ------------------------------------------------------------------ properties
_scipy_margin = lp_overlap_margin  # scipy oracle, independent of gcsbridge (tests/_oracles.py)


@st.composite
def same_dim_pairs(draw):
    """Two polytopes of one dimension: independent ones (either answer) or a translated copy."""
    if draw(st.booleans()):
        d = draw(st.integers(1, 7))
        return draw(polytopes(d)), draw(polytopes(d))
    P, Q, _ = draw(translated_pairs())
    return P, Q


@given(same_dim_pairs())
def test_intersects_symmetric(pair):
    P, Q = pair
    hit = intersects(P, Q)
    assert hit == intersects(Q, P)
    assert witness_points(P, Q).distance == pytest.approx(witness_points(Q, P).distance, abs=1e-7)
    m = _scipy_margin(P, Q)
    if abs(m) > 1e-6:  # away from touching, both orders agree with the independent LP
        assert hit == (m > 0)


@given(touching_pairs())
def test_touching_pairs_intersect_with_zero_radius(pair):
    P, Q, x = pair
    assert intersects(P, Q) and intersects(Q, P)
    assert intersection_chebyshev_radius(P, Q) == pytest.approx(0.0, abs=1e-6)
    assert witness_points(P, Q).distance == 0.0


@given(disjoint_pairs())
def test_disjoint_pairs_distance_is_the_gap(pair):
    P, Q, gap = pair
    assert not intersects(P, Q)
    w = witness_points(P, Q)
    assert w.distance == pytest.approx(gap, rel=1e-4, abs=1e-6)
    assert P.contains(w.q_a, tol=1e-6) and Q.contains(w.q_b, tol=1e-6)
    assert np.linalg.norm(w.q_a - w.q_b) == pytest.approx(w.distance)


@given(translated_pairs())
def test_intersects_iff_distance_zero(pair):
    P, Q, _ = pair
    w = witness_points(P, Q)
    hit = intersects(P, Q)
    assert hit == (w.distance == 0.0)
    if not hit:  # a disjoint pair is farther apart than the LP tolerance
        assert w.distance > 1e-7
    assert P.contains(w.q_a, tol=1e-6) and Q.contains(w.q_b, tol=1e-6)


@given(st.one_of(translated_pairs(max_dim=4), disjoint_pairs(max_dim=4)), seeds)
def test_no_sampled_pair_is_closer_than_witnesses(pair, seed):
    import scipy.optimize

    P, Q, _ = pair
    w = witness_points(P, Q)
    assume(w.distance > 1e-6)  # an intersecting pair (distance 0) would pass trivially
    assert P.contains(w.q_a, tol=1e-6) and Q.contains(w.q_b, tol=1e-6)
    # no closer pair: the minimum distance by an independent solver (scipy SLSQP on |x - y|^2 with x in P, y
    # in Q, started from the two Chebyshev centres found by scipy's HiGHS; gcsbridge solves this with
    # CLARABEL)
    d = P.ambient_dimension
    free = [(None, None)] * (d + 1)

    def centre(R):
        nr = np.linalg.norm(R.A, axis=1)[:, None]
        out = scipy.optimize.linprog(
            np.r_[np.zeros(d), -1.0], A_ub=np.hstack([R.A, nr]), b_ub=R.b, bounds=free, method="highs"
        )
        return out.x[:d]

    cons = [{"type": "ineq", "fun": lambda z: P.b - P.A @ z[:d], "jac": lambda z: np.hstack([-P.A, 0 * P.A])},
            {"type": "ineq", "fun": lambda z: Q.b - Q.A @ z[d:], "jac": lambda z: np.hstack([0 * Q.A, -Q.A])}]
    opt = scipy.optimize.minimize(lambda z: np.sum((z[:d] - z[d:]) ** 2), np.r_[centre(P), centre(Q)],
                                  jac=lambda z: np.r_[2 * (z[:d] - z[d:]), -2 * (z[:d] - z[d:])],
                                  method="SLSQP", constraints=cons, options={"ftol": 1e-12, "maxiter": 500})
    # status 8 (line search stalls at round-off near the optimum) is accepted once the point is feasible
    assert opt.success or opt.status == 8, opt.message
    assert np.all(P.A @ opt.x[:d] <= P.b + 1e-7) and np.all(Q.A @ opt.x[d:] <= Q.b + 1e-7)
    assert np.sqrt(opt.fun) >= w.distance - 1e-6  # nothing closer than the witnesses
    assert w.distance <= np.sqrt(opt.fun) + 1e-6  # and the witnesses are (near) the closest pair
    rng = np.random.default_rng(seed)
    rP, rQ = rng.spawn(2)
    X = P.hit_and_run(2000, rng=rP, mixing_steps=10)
    Y = Q.hit_and_run(2000, rng=rQ, mixing_steps=10)
    # closest sampled pair (nearest of Y for each X on a random subset, plus aligned pairs)
    sub = X[:300]
    d2 = ((sub[:, None, :] - Y[None, :, :]) ** 2).sum(-1)
    assert np.sqrt(d2.min()) >= w.distance - 1e-6


@given(translated_pairs(), st.lists(st.floats(-5, 5), min_size=7, max_size=7))
def test_distance_invariant_under_common_translation(pair, shift):
    P, Q, _ = pair
    t = np.array(shift[: P.ambient_dimension])
    P2 = HPolyhedron(P.A, P.b + P.A @ t)
    Q2 = HPolyhedron(Q.A, Q.b + Q.A @ t)
    d1, d2 = witness_points(P, Q).distance, witness_points(P2, Q2).distance
    assert d2 == pytest.approx(d1, rel=1e-4, abs=1e-6)
    assert intersects(P, Q) == intersects(P2, Q2) or min(d1, d2) < 1e-6


@given(translated_pairs())
def test_solvers_agree(pair):
    P, Q, _ = pair
    m = intersection_margin(P, Q)
    if abs(m) < 1e-5:  # too close to the decision boundary for solver-independent answers
        return
    a = intersects(P, Q)
    assert intersects(P, Q, solver="scipy") == a
    assert intersects(P, Q, solver="highs-ds") == a
    assert intersects(P, Q, solver="CLARABEL") == a
    assert intersection_margin(P, Q, solver="scipy") == pytest.approx(m, abs=1e-7)


@given(seeds, st.integers(2, 5), st.integers(2, 14))
def test_pairwise_equals_brute_force(seed, dim, n):
    rng = np.random.default_rng(seed)
    regs = [random_polytope(rng, dim, min_slack=0.3, max_slack=1.5)[0] for _ in range(n)]
    # brute force over all pairs, each decided by scipy in the test (not gcsbridge's intersects LP)
    margins = {(i, j): _scipy_margin(regs[i], regs[j]) for i in range(n) for j in range(i + 1, n)}
    assume(all(abs(m) > 1e-6 for m in margins.values()))  # no pair at touching, where tolerances decide
    brute = [ij for ij, m in margins.items() if m > 0]
    assert pairwise_intersections(regs) == brute
    assert pairwise_intersections(regs, solver="scipy") == brute


# max_examples=12, below the profile's count: each example solves up to 190 pair LPs four ways (about 0.8 s
# per example on a loaded 2-core machine, 33 s at the CI profile's 40)
@settings(max_examples=12)
@given(seeds, st.integers(2, 7), st.integers(5, 20))
def test_certificates_and_batching_never_change_answers(seed, dim, n):
    from gcsbridge.overlap import decide_pairs, intersection_margin, prefilter_pairs

    rng = np.random.default_rng(seed)
    regs = [random_polytope(rng, dim, center=rng.uniform(-1.5, 1.5, dim), min_slack=0.3, max_slack=1.5)[0]
            for _ in range(n)]
    I, J = np.triu_indices(n, 1)
    margins = np.array([intersection_margin(regs[i], regs[j]) for i, j in zip(I, J)])
    dec = prefilter_pairs(regs, I, J)
    assert np.all(margins[dec > 0] >= -1e-7)  # an accept certificate is never wrong
    assert np.all(margins[dec < 0] < -1e-7)  # nor a reject certificate
    single, n1 = decide_pairs(regs, I, J, prefilter=False, batch_size=1)
    batched, n2 = decide_pairs(regs, I, J, prefilter=True, batch_size=5)
    scipy_, _ = decide_pairs(regs, I, J, solver="scipy")
    clear = np.abs(margins) > 1e-6
    assert np.array_equal(single[clear], (margins >= -1e-7)[clear])
    assert np.array_equal(single[clear], batched[clear]) and np.array_equal(single[clear], scipy_[clear])
    assert n1 == len(I) and n2 == np.count_nonzero(dec == 0)


def test_witness_points_of_an_empty_set_is_an_empty_set_error():
    from gcsbridge.errors import EmptySetError

    empty = HPolyhedron(
        np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]), np.array([-1.0, -1.0, 1.0, 1.0])
    )
    with pytest.raises(EmptySetError):
        witness_points(empty, HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0]))


def test_witness_points_deprecated_p_q_aliases_warn_and_agree():
    w = witness_points(box([0.0, 0.0], [1.0, 1.0]), box([3.0, 0.0], [4.0, 1.0]))
    with pytest.warns(DeprecationWarning, match="q_a"):
        p = w.p
    with pytest.warns(DeprecationWarning, match="q_b"):
        q = w.q
    assert p is w.q_a and q is w.q_b
    assert w.distance == pytest.approx(float(np.linalg.norm(w.q_a - w.q_b)))


def test_solver_warnings_capture_is_thread_safe():
    # two threads' solver calls interleave as A enters, B enters, A leaves, B leaves; warnings.catch_warnings
    # would leave B's exit restoring A's temporary state (the "always" filter leaks) and drop B's capture
    # early
    import threading
    import warnings

    from gcsbridge._lp import solver_warnings

    filters0, show0 = warnings.filters[:], warnings.showwarning
    a_in, b_in, a_out = threading.Event(), threading.Event(), threading.Event()
    got: dict[str, list] = {}

    def thread_a():
        with solver_warnings() as caught:
            a_in.set()
            b_in.wait(5)
            warnings.warn("from A", RuntimeWarning)
        got["A"] = [str(w.message) for w in caught]
        a_out.set()

    def thread_b():
        a_in.wait(5)
        with solver_warnings() as caught:
            b_in.set()
            a_out.wait(5)
            warnings.warn("from B", RuntimeWarning)  # after A left: must still be captured here
        got["B"] = [str(w.message) for w in caught]

    ts = [threading.Thread(target=thread_a), threading.Thread(target=thread_b)]
    for t in ts:
        t.start()
    for t in ts:
        t.join(10)
    assert got == {"A": ["from A"], "B": ["from B"]}
    assert warnings.filters == filters0 and warnings.showwarning is show0


def test_old_keywords_P_Q_still_work_and_warn():
    A, B = box([0.0, 0.0], [1.0, 1.0]), box([3.0, 0.0], [4.0, 1.0])
    with pytest.warns(DeprecationWarning) as caught:
        assert intersects(P=A, Q=B) is intersects(A, B) is False
    assert sorted(str(w.message).split("=")[0] for w in caught) == ["intersects: the keyword P",
                                                                    "intersects: the keyword Q"]
    with pytest.warns(DeprecationWarning, match="region_b"):
        w = witness_points(A, Q=B)
    assert w.distance == pytest.approx(2.0, abs=1e-6)
    assert intersection_margin(region_a=A, region_b=B) == pytest.approx(intersection_margin(A, B))
