"""Tests of gcsbridge.sets: HPolyhedron / Hyperellipsoid geometry, sampling, volume, redundancy removal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given

from gcsbridge.errors import EmptySetError, InvalidInputError, UnboundedSetError
from gcsbridge.sets import HPolyhedron, Hyperellipsoid, VolumeEstimate

from strategies import polytopes, polytopes_with_point, seeds

box = HPolyhedron.from_box


# ------------------------------------------------------------------ worked examples
def test_box_basics():
    P = box([0.0, -1.0], [2.0, 1.0])
    assert P.ambient_dimension == P.dim == 2 and P.num_faces == 4
    c, r = P.chebyshev_center()
    np.testing.assert_allclose(c[1], 0.0, atol=1e-9)
    assert r == pytest.approx(1.0)
    lo, hi = P.bounding_box()
    np.testing.assert_allclose(lo, [0.0, -1.0])
    np.testing.assert_allclose(hi, [2.0, 1.0])
    assert P.contains(P.bounding_box_points()).all()
    assert not P.is_empty() and P.is_bounded()


def test_empty_and_unbounded():
    empty = HPolyhedron(np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([0.0, -1.0]))
    assert empty.is_empty()
    with pytest.raises(EmptySetError):
        empty.chebyshev_center()
    with pytest.raises(EmptySetError):
        empty.bounding_box()
    with pytest.raises(EmptySetError):
        empty.reduce_redundant()
    assert empty.volume() == 0.0
    half = HPolyhedron(np.array([[1.0, 0.0]]), np.array([1.0]))
    assert not half.is_bounded() and not half.is_empty()
    with pytest.raises(UnboundedSetError):
        half.bounding_box()
    with pytest.raises(UnboundedSetError):
        half.volume()
    with pytest.raises(UnboundedSetError):
        half.hit_and_run(3, rng=0, start=[0.0, 0.0])
    assert HPolyhedron(np.zeros((0, 2)), np.zeros(0)).is_empty() is False


def test_bad_input_names_the_problem():
    with pytest.raises(InvalidInputError, match="NaN or inf"):
        HPolyhedron([[1.0, np.nan]], [1.0])
    with pytest.raises(InvalidInputError, match="NaN or inf"):
        HPolyhedron([[1.0, 0.0]], [np.inf])
    with pytest.raises(InvalidInputError, match="rows"):
        HPolyhedron(np.eye(2), [1.0])
    with pytest.raises(InvalidInputError, match="2-D"):
        HPolyhedron([1.0, 2.0], [1.0])
    with pytest.raises(EmptySetError, match="lower > upper"):
        box([1.0], [0.0])
    with pytest.raises(InvalidInputError, match="dimension"):
        box([0.0, 0.0], [1.0, 1.0]).contains([0.5])
    with pytest.raises(InvalidInputError, match="dimensions differ"):
        box([0.0], [1.0]).intersection(box([0.0, 0.0], [1.0, 1.0]))
    with pytest.raises(InvalidInputError, match="not inside"):
        box([0.0], [1.0]).hit_and_run(2, rng=0, start=[3.0])
    with pytest.raises(InvalidInputError, match="num_samples"):
        box([0.0] * 4, [1.0] * 4).volume(num_samples=0)
    with pytest.raises(InvalidInputError, match="tol"):
        box([0.0], [1.0]).reduce_redundant(tol=-1.0)


def test_exact_volumes():
    assert box([0.0], [2.5]).volume() == pytest.approx(2.5)
    assert box([0.0, 0.0], [2.0, 3.0]).volume() == pytest.approx(6.0)
    tri = HPolyhedron.from_vertices(np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]))
    assert tri.volume() == pytest.approx(2.0)
    simplex = HPolyhedron.from_vertices(np.vstack([np.zeros(3), np.eye(3)]))
    est = simplex.volume_estimate()
    assert est.exact and est.stderr == 0.0 and est.value == pytest.approx(1.0 / 6.0)
    flat = HPolyhedron(
        np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]), np.array([1.0, 0.0, 0.0, 0.0])
    )
    assert flat.volume() == pytest.approx(0.0, abs=1e-12)  # a segment: no interior


def test_monte_carlo_volume_with_stderr():
    P = box([0.0] * 4, [1.0, 2.0, 1.0, 1.0]).add_halfspaces(np.ones((1, 4)), [2.0])
    est = P.volume_estimate(rng=1, num_samples=40_000)
    assert isinstance(est, VolumeEstimate) and not est.exact and est.stderr > 0
    # closed form: with y = (x1, x3, x4) uniform on [0, 1]^3, vol = int_0^2 F(2 - x2) dx2 = int_0^2 F(s) ds
    # where F is the Irwin-Hall CDF F(s) = (1/6) sum_k (-1)^k C(3, k) (s - k)_+^3, so vol = (1/24) (2^4 - 3 *
    # 1^4) = 13/24
    exact = 13.0 / 24.0
    assert abs(est.value - exact) < 4 * est.stderr
    # the reported standard error is the binomial one of the rejection estimate (box volume 2, p = exact / 2)
    assert est.stderr == pytest.approx(2.0 * math.sqrt((exact / 2) * (1 - exact / 2) / 40_000), rel=0.05)
    assert P.volume_estimate(rng=1, num_samples=40_000) == est  # same seed, same estimate
    assert P.volume(rng=1, num_samples=40_000) == est.value


def test_reduce_redundant_removes_only_redundant_rows():
    P = box([0.0, 0.0], [1.0, 1.0])
    Q = P.add_halfspaces([[1.0, 1.0], [1.0, 0.0], [0.0, 0.0], [1.0, 1.0]], [5.0, 1.0, 3.0, 1.5])
    R = Q.reduce_redundant()
    # x + y <= 5 and 0 <= 3 are redundant; x <= 1 appears twice (one copy kept); x + y <= 1.5 cuts a corner
    assert R.num_faces == 5
    assert R.volume() == pytest.approx(Q.volume()) == pytest.approx(1.0 - 0.125)
    assert not any(np.allclose(a, [1.0, 1.0]) and bb == 5.0 for a, bb in zip(R.A, R.b))


def test_hyperellipsoid():
    E = Hyperellipsoid.from_ball([1.0, 2.0], 2.0)
    assert E.volume() == pytest.approx(4 * math.pi)
    assert E.contains([2.9, 2.0]) and not E.contains([3.1, 2.0])
    with pytest.raises(InvalidInputError):
        Hyperellipsoid.from_ball([0.0], -1.0)


# ------------------------------------------------------------------ properties
@given(polytopes_with_point(), seeds)
def test_hit_and_run_samples_inside_and_deterministic(Pc, seed):
    P, c = Pc
    X = P.hit_and_run(64, rng=seed, mixing_steps=10)
    assert X.shape == (64, P.ambient_dimension)
    assert P.contains(X, tol=1e-9).all()
    np.testing.assert_array_equal(X, P.hit_and_run(64, rng=seed, mixing_steps=10))
    Y = P.hit_and_run(64, rng=seed + 1 if seed < 2**32 - 1 else 0, mixing_steps=10)
    assert not np.array_equal(X, Y)
    Z = P.hit_and_run(8, rng=np.random.default_rng(seed), start=c, mixing_steps=3)
    assert P.contains(Z, tol=1e-9).all()


@given(polytopes_with_point(), seeds)
def test_chebyshev_ball_inside(Pc, seed):
    P, c = Pc
    center, r = P.chebyshev_center()
    assert r >= 0.1 - 1e-7  # the strategy guarantees ball(c, 0.1) inside
    u = np.random.default_rng(seed).standard_normal((64, P.ambient_dimension))
    u /= np.linalg.norm(u, axis=1)[:, None]
    assert P.contains(center + r * u, tol=1e-7).all()
    assert P.contains(center)


@given(polytopes(), seeds)
def test_bounding_box_is_tight_and_solvers_agree(P, seed):
    lo, hi = P.bounding_box()
    X = P.bounding_box_points()
    assert P.contains(X, tol=1e-7).all()
    n = P.ambient_dimension
    np.testing.assert_allclose(X[0::2][np.arange(n), np.arange(n)], lo, atol=1e-7)
    np.testing.assert_allclose(X[1::2][np.arange(n), np.arange(n)], hi, atol=1e-7)
    S = P.hit_and_run(200, rng=seed, mixing_steps=5)
    assert np.all(S >= lo - 1e-7) and np.all(S <= hi + 1e-7)
    P2 = HPolyhedron(P.A, P.b)
    lo2, hi2 = P2.bounding_box(solver="scipy")
    np.testing.assert_allclose(lo2, lo, atol=1e-7)
    np.testing.assert_allclose(hi2, hi, atol=1e-7)
    c1, r1 = P.chebyshev_center()
    c2, r2 = HPolyhedron(P.A, P.b).chebyshev_center(solver="scipy")
    assert r1 == pytest.approx(r2, abs=1e-7)


@given(polytopes(max_dim=3), seeds)
def test_reduce_redundant_keeps_the_set(P, seed):
    rng = np.random.default_rng(seed)
    n = P.ambient_dimension
    # append rows implied by the set: a random direction at (support value + margin)
    D = rng.standard_normal((3, n))
    lo, hi = P.bounding_box()
    extra_b = np.maximum(D, 0) @ hi + np.minimum(D, 0) @ lo + rng.uniform(0.0, 1.0, 3)
    Q = P.add_halfspaces(D, extra_b)
    R = Q.reduce_redundant()
    assert R.num_faces <= P.num_faces
    assert R.volume() == pytest.approx(P.volume(), rel=1e-6)
    X = Q.hit_and_run(100, rng=seed, mixing_steps=5)
    assert R.contains(X, tol=1e-9).all()


@given(polytopes(min_dim=2, max_dim=3), seeds)
def test_exact_volume_matches_monte_carlo(P, seed):
    exact = P.volume()
    lo, hi = P.bounding_box()
    X = lo + (hi - lo) * np.random.default_rng(seed).random((20000, P.ambient_dimension))
    p = P.contains(X, tol=0.0).mean()
    vb = float(np.prod(hi - lo))
    se = vb * math.sqrt(max(p * (1 - p), 1e-4) / len(X))
    assert abs(exact - vb * p) < 6 * se


@given(polytopes(max_dim=4))
def test_max_volume_ellipsoid_inside(P):
    E = P.max_volume_inscribed_ellipsoid()
    n = P.ambient_dimension
    u = np.random.default_rng(0).standard_normal((200, n))
    u /= np.linalg.norm(u, axis=1)[:, None]
    boundary = E.center + np.linalg.solve(E.A, u.T).T  # A (x - c) = u
    assert P.contains(boundary, tol=1e-5).all()
    assert E.volume() <= P.volume(rng=0, num_samples=20000) * 1.05 + 1e-9


def test_singular_ellipsoid_is_rejected():
    from gcsbridge.errors import UnboundedSetError

    with pytest.raises(UnboundedSetError, match="full column rank"):
        Hyperellipsoid(np.zeros((2, 2)), [0.0, 0.0])
    with pytest.raises(UnboundedSetError):
        Hyperellipsoid(np.array([[1.0, 0.0]]), [0.0, 0.0])


def test_as_region_list_names_caller_and_problem():
    from gcsbridge.sets import as_region_list

    A = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0])
    assert as_region_list((A, A), "f") == [A, A]
    assert as_region_list([], "f", allow_empty=True) == []
    for bad, msg in (
        ([], "f: regions is empty"),
        (A, "single HPolyhedron"),
        (3, "sequence"),
        ([A, "x"], r"regions\[1\] is a str"),
        ([A, HPolyhedron.from_box([0.0], [1.0])], "mixed dimension: dim 1 \\(e.g. regions\\[1\\]\\)"),
    ):
        with pytest.raises(InvalidInputError, match=msg):
            as_region_list(bad, "f")
