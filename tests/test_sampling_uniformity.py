"""Statistical tests of hit-and-run (:meth:`HPolyhedron.hit_and_run`) against exactly uniform oracles.

The check: for random half-space cuts ``{x : d^T x > t}``, the fraction of sampler draws beyond the cut must
match the fraction of the polytope's volume beyond it within ``Z_MAX`` standard errors. The reference fraction
comes from an oracle that does not use hit-and-run: exactly uniform samples of a rotated box
(``c + R diag(s) U[-1, 1]^n``) or of a simplex (Dirichlet weights of its vertices), and rejection sampling
from enclosing boxes for the Panda fixture.

Standard errors: the default sampler runs one independent chain per sample, so its draws are independent and
the binomial standard error ``sqrt(p (1 - p) / N)`` is honest (no autocorrelation); it is combined with the
oracle's own binomial error. For Drake's single correlated chain the error is estimated by batch means
instead.

Every test uses a fixed seed (deterministic). Negative controls show the check has teeth: the same check with
``rounding=None`` (gcsbridge 0.1.0's sampler: independent chains of 50 isotropic steps from the Chebyshev
centre) fails on the thin bodies.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize
from scipy.stats import special_ortho_group

from gcsbridge.sets import HPolyhedron

DATA = Path(__file__).parent / "data"
Z_MAX = 4.5  # per comparison; about 60 comparisons per test, so a false alarm has probability < 1e-3
N = 4000  # sampler draws per polytope
M = 60_000  # oracle draws per polytope (exact samplers)


# ------------------------------------------------------------------------------------------------ oracles
def rotated_box(dim: int, aspect: float, rng: np.random.Generator):
    """A box with half-widths from ``1`` to ``aspect`` (log-spaced), rotated at random and shifted.

    Returns ``(P, exact_sampler)`` where ``exact_sampler(k, rng)`` draws ``k`` exactly uniform points.
    """
    s = np.geomspace(1.0, aspect, dim) if dim > 1 else np.array([aspect])
    s = rng.permutation(s) * rng.uniform(0.1, 1.0)
    R = special_ortho_group.rvs(dim, random_state=rng) if dim > 1 else np.ones((1, 1))
    c = rng.uniform(-5.0, 5.0, dim)
    # {x : |R^T (x - c)|_i <= s_i}
    A = np.vstack([R.T, -R.T])
    b = np.concatenate([s + R.T @ c, s - R.T @ c])

    def exact(k: int, g: np.random.Generator) -> np.ndarray:
        return c + (g.uniform(-1.0, 1.0, (k, dim)) * s) @ R.T

    return HPolyhedron(A, b), exact


def thin_simplex(dim: int, aspect: float, rng: np.random.Generator):
    """A random simplex stretched by ``aspect`` along a random direction; exact sampler by Dirichlet
    weights."""
    V = rng.standard_normal((dim + 1, dim))
    u = rng.standard_normal(dim)
    u /= np.linalg.norm(u)
    V = V + (aspect - 1.0) * np.outer(V @ u, u)  # stretch along u
    P = HPolyhedron.from_vertices(V)

    def exact(k: int, g: np.random.Generator) -> np.ndarray:
        return g.dirichlet(np.ones(dim + 1), size=k) @ V

    return P, exact


def _box_lps(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tight axis-aligned bounds of ``{y : A y <= b}`` by 2n LPs (``scipy.optimize.linprog``, not gcsbridge's
    LPs)."""
    n = A.shape[1]
    lo, hi = np.empty(n), np.empty(n)
    for i in range(n):
        for sign, out in ((1.0, lo), (-1.0, hi)):
            r = scipy.optimize.linprog(sign * np.eye(n)[i], A_ub=A, b_ub=b, bounds=[(None, None)] * n,
                                       method="highs")
            assert r.status == 0
            out[i] = r.x[i]
    return lo, hi


def slab_rejection(P: HPolyhedron, k: int, rng: np.random.Generator, slabs: int = 8) -> np.ndarray:
    """``k`` exactly uniform points of ``P`` by rejection from a union of boxes that covers it.

    Frame: the axes ``Q`` of the Dikin ellipsoid at the analytic centre (damped Newton from the Chebyshev
    centre). In ``y = Q^T x`` the body is cut into ``slabs`` slabs of equal width along its longest axis; each
    slab's part of ``P`` gets its tight bounding box. A box is picked with probability proportional to its
    volume, a point drawn uniformly in it and kept iff it lies in ``P``. The boxes lie in disjoint slabs, so
    every point of ``P`` is covered exactly once and the accepted points are exactly uniform; the frame and
    the slabs only set the acceptance rate.
    """
    A, b = P.A, P.b
    n = P.ambient_dimension
    norms = np.linalg.norm(A, axis=1)
    cheb = scipy.optimize.linprog(np.r_[np.zeros(n), -1.0], A_ub=np.hstack([A, norms[:, None]]), b_ub=b,
                                  bounds=[(None, None)] * n + [(0, None)], method="highs")
    assert cheb.status == 0 and cheb.x[-1] > 0
    x = cheb.x[:n]
    for _ in range(40):  # damped Newton steps toward the analytic centre
        s = b - A @ x
        dx = -np.linalg.solve((A / s[:, None] ** 2).T @ A, A.T @ (1.0 / s))
        t = 1.0
        while np.any(b - A @ (x + t * dx) <= 0):
            t *= 0.5
        x = x + 0.9 * t * dx
    s = b - A @ x
    _, Q = np.linalg.eigh((A / s[:, None] ** 2).T @ A)
    AQ = A @ Q
    lo, hi = _box_lps(AQ, b)
    ax = int(np.argmax(hi - lo))
    e = np.eye(n)[ax]
    edges = np.linspace(lo[ax], hi[ax], slabs + 1)
    boxes = [_box_lps(np.vstack([AQ, e, -e]), np.r_[b, edges[j + 1], -edges[j]]) for j in range(slabs)]
    L = np.array([bx[0] for bx in boxes])
    H = np.array([bx[1] for bx in boxes])
    w = np.prod(H - L, axis=1)
    got, count = [], 0
    for _ in range(400):
        j = rng.choice(slabs, size=100_000, p=w / w.sum())
        Y = L[j] + (H[j] - L[j]) * rng.random((100_000, n))
        Y = Y[np.all(Y @ AQ.T <= b, axis=1)]
        got.append(Y @ Q.T)
        count += len(Y)
        if count >= k:
            break
    assert count >= k, f"rejection sampling accepted only {count} of the {k} points needed"
    return np.vstack(got)[:k]


# ------------------------------------------------------------------------------------------------ the check
def random_cuts(P: HPolyhedron, ref: np.ndarray, rng: np.random.Generator, k: int = 6):
    """``k`` cuts ``(d, t)``: half along the polytope's longest oracle axis, half random; ``t`` at a random
    quantile in [0.03, 0.97] of ``d^T x`` under the oracle, so the far ends of thin bodies are probed."""
    centred = ref - ref.mean(axis=0)
    _, _, Vt = np.linalg.svd(centred[:5000], full_matrices=False)
    cuts = []
    for j in range(k):
        d = Vt[0] if j % 2 == 0 else rng.standard_normal(P.ambient_dimension)
        d = d / np.linalg.norm(d)
        t = float(np.quantile(ref @ d, rng.uniform(0.03, 0.97)))
        cuts.append((d, t))
    return cuts


def cut_zscores(X: np.ndarray, ref: np.ndarray, cuts, batch_means: int | None = None) -> np.ndarray:
    """z-scores of the sampler's fraction beyond each cut against the oracle's.

    ``batch_means=None``: independent draws, binomial error. Otherwise the error of the correlated draws is
    the standard deviation of ``batch_means`` batch fractions over ``sqrt(batch_means)`` (batch means).
    """
    z = []
    for d, t in cuts:
        hx = (X @ d > t).astype(float)
        hr = (ref @ d > t).astype(float)
        p_ref = hr.mean()
        if batch_means is None:
            p = 0.5 * (hx.mean() + p_ref)
            var_x = max(p * (1 - p), 1.0 / len(X)) / len(X)
        else:
            bm = hx[: len(hx) // batch_means * batch_means].reshape(batch_means, -1).mean(axis=1)
            var_x = max(bm.var(ddof=1), 1.0 / len(X)) / batch_means
        var_r = max(p_ref * (1 - p_ref), 1.0 / len(ref)) / len(ref)
        z.append((hx.mean() - p_ref) / math.sqrt(var_x + var_r))
    return np.asarray(z)


def _cases():
    """(name, polytope, exact sampler) for rotated thin boxes and thin simplices, dims 2-7, aspect up to
    100."""
    rng = np.random.default_rng(20261218)
    out = []
    for dim in range(2, 8):
        for aspect in (10.0, 100.0):
            P, ex = rotated_box(dim, aspect, rng)
            out.append((f"box{dim}d_x{aspect:g}", P, ex))
    for dim in range(2, 8):
        P, ex = thin_simplex(dim, 30.0 if dim % 2 else 100.0, rng)
        out.append((f"simplex{dim}d", P, ex))
    return out


CASES = _cases()


def _max_abs_z(rounding, cases=CASES, seed: int = 7, mixing_steps: int = 50) -> tuple[float, str]:
    rng = np.random.default_rng(seed)
    worst, where = 0.0, ""
    for name, P, exact in cases:
        ref = exact(M, rng)
        assert P.contains(ref, tol=1e-9).all()
        X = P.hit_and_run(N, rng=rng, mixing_steps=mixing_steps, rounding=rounding)
        z = np.abs(cut_zscores(X, ref, random_cuts(P, ref, rng)))
        if z.max() > worst:
            worst, where = float(z.max()), name
    return worst, where


# ------------------------------------------------------------------------------------------------ tests
def test_rounded_sampler_matches_exact_fractions_on_thin_boxes_and_simplices():
    worst, where = _max_abs_z("mve")
    assert worst < Z_MAX, f"|z| = {worst:.2f} on {where}"


def test_negative_control_unrounded_sampler_fails_the_same_check():
    # the same check, gcsbridge 0.1.0's sampler (isotropic directions from the Chebyshev centre): it must
    # fail,
    # or the check above proves nothing
    thin = [c for c in CASES if c[0].endswith("x100") or c[0].startswith("simplex")]
    worst, where = _max_abs_z(None, cases=thin)
    assert worst > 3 * Z_MAX, f"the unrounded sampler passed the check (|z| <= {worst:.2f}, worst on {where})"


def test_drake_single_chain_matches_with_batch_means():
    # Drake's correlated single chain (rounded here, so that 50 steps between draws mix on the thin box;
    # unrounded
    # the same chain has to crawl along the long axis), judged with batch-means errors
    rng = np.random.default_rng(3)
    name, P, exact = CASES[9]  # box 6-D, aspect 100
    ref = exact(M, rng)
    X = P.hit_and_run(3000, rng=rng, mixing_steps=5, chain="single", rounding="mve")
    z = np.abs(cut_zscores(X, ref, random_cuts(P, ref, rng), batch_means=30))
    assert z.max() < Z_MAX, f"|z| = {z.max():.2f} on {name}"


def test_explicit_ellipsoid_and_start():
    # any invertible frame is unbiased: an ellipsoid that is NOT the MVE (twice the MVE, off-centre start)
    # passes
    from gcsbridge.sets import Hyperellipsoid

    rng = np.random.default_rng(11)
    name, P, exact = CASES[7]  # box 5-D, aspect 100
    E = P.max_volume_inscribed_ellipsoid()
    E2 = Hyperellipsoid(0.5 * E.A, E.center)
    ref = exact(M, rng)
    start = ref[0]
    X = P.hit_and_run(N, rng=rng, rounding=E2, start=start)
    z = np.abs(cut_zscores(X, ref, random_cuts(P, ref, rng)))
    assert z.max() < Z_MAX, f"|z| = {z.max():.2f} on {name}"


@pytest.fixture(scope="module")
def thin_panda():
    d = np.load(DATA / "thin_panda_region.npz")
    P = HPolyhedron(d["A"], d["b"])
    ref = slab_rejection(P, 5000, np.random.default_rng(5))
    return P, ref


def test_thin_panda_region_face_cuts(thin_panda):
    P, ref = thin_panda
    rng = np.random.default_rng(6)
    X = P.hit_and_run(N, rng=rng)
    assert P.contains(X, tol=1e-9).all()
    # face-parallel cuts: the 10 % of the oracle's mass nearest each face, and the random cuts
    Au = P.A / np.linalg.norm(P.A, axis=1)[:, None]
    cuts = [(a, float(np.quantile(ref @ a, 0.9))) for a in Au] + random_cuts(P, ref, rng)
    z = np.abs(cut_zscores(X, ref, cuts))
    assert z.max() < Z_MAX, f"|z| = {z.max():.2f} at cut {int(np.argmax(z))}"
    X0 = P.hit_and_run(N, rng=rng, rounding=None)  # negative control: the unrounded sampler
    assert np.abs(cut_zscores(X0, ref, cuts)).max() > 3 * Z_MAX


def test_thin_panda_region_collision_fraction_matches_rejection(thin_panda):
    """The fixture's issue: 6.4 % of this region collides, 0 % of the old sampler's draws did."""
    from gcsbridge.scenes.mbm import load_mbm_problem

    P, ref = thin_panda
    checker = load_mbm_problem("table_pick", 0).checker  # the table_pick problem whose goal grew the region
    p_ref = float(np.mean(~checker.are_free(ref)))
    assert 0.05 < p_ref < 0.08  # the 6.4 % (6,358 rejection samples)
    rng = np.random.default_rng(8)
    X = P.hit_and_run(N, rng=rng)
    p = float(np.mean(~checker.are_free(X)))
    se = math.sqrt(p_ref * (1 - p_ref) * (1 / N + 1 / len(ref)))
    assert abs(p - p_ref) < Z_MAX * se, f"{p:.4f} vs {p_ref:.4f} (se {se:.4f})"
    X0 = P.hit_and_run(N, rng=rng, rounding=None)  # negative control
    p0 = float(np.mean(~checker.are_free(X0)))
    assert abs(p0 - p_ref) > Z_MAX * se, f"old sampler {p0:.4f} vs {p_ref:.4f}"
