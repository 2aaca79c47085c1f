"""Shared hypothesis strategies: valid geometric objects by construction (DESIGN.md §3.12).

Every polytope is built around a known interior point ``c``: ``d + 1`` rows whose normals positively span
``R^d`` (a randomly rotated regular-simplex fan: ``e_1, ..., e_d, -1/sqrt(d)``) make it bounded, extra random
rows shape it, and every offset is ``a_i^T c + s_i`` with ``s_i >= min_slack``, so the ball of radius
``min_slack`` around ``c`` is inside. Random numbers come from a numpy Generator seeded by a drawn integer, so
each example is reproducible from its seed.

Strategies
----------
polytopes(...)                    -> HPolyhedron
polytopes_with_point(...)         -> (HPolyhedron, c)          c interior, ball(c, min_slack) inside
translated_pairs(...)             -> (P, P + t, t)
touching_pairs(...)               -> (P, Q, x)                 Q = mirror image of P across a supporting plane
at x disjoint_pairs(...)               -> (P, Q, gap)               as touching, Q moved ``gap`` further away:
d(P, Q) = gap points_inside(P)                  -> (k, d) samples of P (hit-and-run)
dims(lo, hi)                      -> int
"""

from __future__ import annotations

import numpy as np
import scipy.optimize
from hypothesis import strategies as st

from gcsbridge.sets import HPolyhedron

__all__ = [
    "dims",
    "seeds",
    "random_polytope",
    "polytopes",
    "polytopes_with_point",
    "translated_pairs",
    "touching_pairs",
    "disjoint_pairs",
    "points_inside",
    "mirror_across",
    "support_point",
]

seeds = st.integers(min_value=0, max_value=2**32 - 1)


def dims(lo: int = 1, hi: int = 7):
    return st.integers(min_value=lo, max_value=hi)


def _rotation(rng: np.random.Generator, d: int) -> np.ndarray:
    Qm, R = np.linalg.qr(rng.standard_normal((d, d)))
    return Qm * np.sign(np.diag(R))


def random_polytope(rng: np.random.Generator, dim: int, *, center=None, extra_faces: int = 4,
                    min_slack: float = 0.1, max_slack: float = 2.0,
                    scale_rows: bool = True) -> tuple[HPolyhedron, np.ndarray]:
    """A bounded polytope around ``center`` (default: uniform in ``[-2, 2]^dim``) and that centre."""
    c = rng.uniform(-2.0, 2.0, dim) if center is None else np.asarray(center, dtype=float)
    if dim == 1:
        fan = np.array([[1.0], [-1.0]])
    else:
        fan = np.vstack([np.eye(dim), -np.ones((1, dim)) / np.sqrt(dim)]) @ _rotation(rng, dim).T
    extra = rng.standard_normal((extra_faces, dim))
    extra /= np.maximum(np.linalg.norm(extra, axis=1), 1e-12)[:, None]
    A = np.vstack([fan, extra])
    s = rng.uniform(min_slack, max_slack, A.shape[0])
    if scale_rows:  # rows need not be unit normals
        k = rng.uniform(0.5, 3.0, A.shape[0])
        A = A * k[:, None]
        s = s * k
    b = A @ c + s
    return HPolyhedron(A, b), c


@st.composite
def polytopes_with_point(draw, dim=None, *, min_dim: int = 1, max_dim: int = 7, max_extra_faces: int = 8,
                         min_slack: float = 0.1):
    d = draw(dims(min_dim, max_dim)) if dim is None else dim
    seed = draw(seeds)
    k = draw(st.integers(min_value=0, max_value=max_extra_faces))
    rng = np.random.default_rng(seed)
    return random_polytope(rng, d, extra_faces=k, min_slack=min_slack)


def polytopes(dim=None, *, min_dim: int = 1, max_dim: int = 7, max_extra_faces: int = 8):
    return polytopes_with_point(dim, min_dim=min_dim, max_dim=max_dim, max_extra_faces=max_extra_faces).map(
        lambda pc: pc[0]
    )


@st.composite
def translated_pairs(draw, *, min_dim: int = 1, max_dim: int = 7):
    P, _ = draw(polytopes_with_point(min_dim=min_dim, max_dim=max_dim))
    rng = np.random.default_rng(draw(seeds))
    t = rng.uniform(-4.0, 4.0, P.ambient_dimension)
    return P, HPolyhedron(P.A, P.b + P.A @ t), t


def support_point(P: HPolyhedron, u: np.ndarray) -> tuple[np.ndarray, float]:
    """A maximizer ``x`` of ``u^T x`` over ``P`` and the value ``h = u^T x`` (SciPy HiGHS)."""
    res = scipy.optimize.linprog(-u, A_ub=P.A, b_ub=P.b, bounds=[(None, None)] * P.ambient_dimension,
                                 method="highs")
    assert res.status == 0, res.message
    return res.x, float(u @ res.x)


def mirror_across(P: HPolyhedron, u: np.ndarray, h: float) -> HPolyhedron:
    """The mirror image of ``P`` across the plane ``u^T x = h`` (``||u|| = 1``).

    ``y = H x + 2 h u`` with ``H = I - 2 u u^T``; ``A x <= b`` becomes ``A H y <= b - 2 h A u``.
    """
    d = P.ambient_dimension
    H = np.eye(d) - 2.0 * np.outer(u, u)
    return HPolyhedron(P.A @ H, P.b - 2.0 * h * (P.A @ u))


def _unit(rng: np.random.Generator, d: int) -> np.ndarray:
    u = rng.standard_normal(d)
    return u / np.linalg.norm(u)


@st.composite
def touching_pairs(draw, *, min_dim: int = 1, max_dim: int = 7):
    """``(P, Q, x)``: ``P ⊆ {u^T x <= h}``, ``Q`` its mirror image, touching exactly at the face through
    ``x``."""
    P, _ = draw(polytopes_with_point(min_dim=min_dim, max_dim=max_dim))
    rng = np.random.default_rng(draw(seeds))
    u = _unit(rng, P.ambient_dimension)
    x, h = support_point(P, u)
    return P, mirror_across(P, u, h), x


@st.composite
def disjoint_pairs(draw, *, min_dim: int = 1, max_dim: int = 7, min_gap: float = 1e-3, max_gap: float = 3.0):
    """``(P, Q, gap)`` with ``dist(P, Q) = gap`` exactly (a mirrored copy moved ``gap`` along the normal)."""
    P, _ = draw(polytopes_with_point(min_dim=min_dim, max_dim=max_dim))
    rng = np.random.default_rng(draw(seeds))
    gap = draw(st.floats(min_value=min_gap, max_value=max_gap))
    u = _unit(rng, P.ambient_dimension)
    x, h = support_point(P, u)
    Q = mirror_across(P, u, h)
    Q = HPolyhedron(Q.A, Q.b + gap * (Q.A @ u))  # translate by gap * u
    return P, Q, gap


def points_inside(P: HPolyhedron, k: int = 16):
    """``k`` hit-and-run samples of ``P`` (seed drawn by hypothesis)."""
    return seeds.map(lambda s: P.hit_and_run(k, rng=s, mixing_steps=20))
