"""Test kit for third-party components: verify that an object honours gcsbridge's protocols.

:func:`check_collision_checker` exercises any object claiming to implement
:class:`~gcsbridge.collision.base.CollisionChecker` and raises :class:`AssertionError` with a message naming
the violated rule. Use it in your own test suite::

    from gcsbridge.testing import check_collision_checker
    check_collision_checker(MyChecker(...))
"""

from __future__ import annotations

import dataclasses
import numbers

import numpy as np

from .collision.base import interpolate_edges
from .typing import RngLike, as_rng

__all__ = ["check_collision_checker", "CheckerReport"]


@dataclasses.dataclass(frozen=True)
class CheckerReport:
    """What :func:`check_collision_checker` observed (returned when every check passed).

    Attributes
    ----------
    num_samples : int
        Configurations sampled uniformly in the joint limits.
    free_fraction : float
        Fraction of them reported free.
    num_edges : int
        Segments compared against point checks.
    num_edges_free : int
        How many of them were free.
    """

    num_samples: int
    free_fraction: float
    num_edges: int
    num_edges_free: int


def _fail(obj, rule: str, detail: str) -> None:
    raise AssertionError(f"check_collision_checker({type(obj).__name__}): {rule}: {detail}")


def _counter(obj) -> int:
    n = getattr(obj, "num_checks")
    if isinstance(n, bool) or not isinstance(n, numbers.Integral):
        _fail(obj, "num_checks", f"must be an int, got {type(n).__name__} {n!r}")
    return int(n)


def _as_bool_array(obj, out, n: int, what: str) -> np.ndarray:
    if not isinstance(out, np.ndarray):
        _fail(obj, f"{what} return type", f"must return a numpy.ndarray, got {type(out).__name__}")
    if out.dtype != np.bool_:
        _fail(obj, f"{what} dtype", f"must return dtype bool, got {out.dtype}")
    if out.shape != (n,):
        _fail(obj, f"{what} shape", f"must return shape ({n},), got {out.shape}")
    return out


def check_collision_checker(obj, *, rng: RngLike = 0, num_samples: int = 64, num_edges: int = 24,
                            strict_edges: bool = True, check_errors: bool = True) -> CheckerReport:
    """Verify that ``obj`` implements the :class:`~gcsbridge.collision.base.CollisionChecker` protocol.

    Rules checked, in order (the first violation raises):

    1. **attributes** -- ``dim`` a positive int; ``lower``, ``upper`` finite float arrays of shape ``(dim,)``
       with ``lower <= upper``; ``resolution`` a positive finite number; ``num_checks`` a non-negative int;
       methods ``are_free``, ``is_free``, ``edges_free`` callable.
    2. **are_free** -- on ``num_samples`` configurations drawn uniformly in the limits: a ``bool`` ndarray of
       shape ``(n,)``; an empty batch gives shape ``(0,)``; the input array is not modified.
    3. **counting** -- ``num_checks`` grows by exactly ``n`` per ``are_free`` call of ``n`` rows and by 1 per
       ``is_free``; never decreases (also across ``edges_free``).
    4. **determinism and batch independence** -- the same batch twice, a permutation of it, and every row
       through ``is_free`` give the same answers.
    5. **edges_free** -- a ``bool`` ndarray of shape ``(n,)``; a zero-length edge is free iff its point is
       free; an edge with a colliding end point is never free; ``step=None`` means ``step=resolution``; with
       ``strict_edges`` (the default) every answer equals the conjunction of ``are_free`` over the
       interpolation points of :func:`~gcsbridge.collision.base.interpolate_edges` at that step.
    6. **errors** (``check_errors``) -- a batch with the wrong number of columns, or containing NaN, raises a
       :class:`ValueError`.

    Parameters
    ----------
    obj : object
        The checker under test. It is used (its counter grows) but otherwise left unchanged.
    rng : int, Generator or None
        Randomness of the sampled configurations and edges (same seed, same checks).
    num_samples, num_edges : int
        Sizes of the sampled batches.
    strict_edges : bool
        Require exact agreement of ``edges_free`` with point checks at the interpolation points (turn off for
        a checker that certifies edges by another method, e.g. continuous collision checking).
    check_errors : bool
        Also check that malformed input raises ``ValueError``.

    Returns
    -------
    CheckerReport

    Raises
    ------
    AssertionError
        Naming the first violated rule.
    """
    gen = as_rng(rng)
    # 1. attributes ------------------------------------------------------------------------------------------
    for attr in ("dim", "lower", "upper", "resolution", "num_checks", "are_free", "is_free", "edges_free"):
        if not hasattr(obj, attr):
            _fail(obj, "attributes", f"missing attribute {attr!r}")
    for meth in ("are_free", "is_free", "edges_free"):
        if not callable(getattr(obj, meth)):
            _fail(obj, "attributes", f"{meth!r} must be callable")
    dim = obj.dim
    if isinstance(dim, bool) or not isinstance(dim, numbers.Integral) or dim < 1:
        _fail(obj, "dim", f"must be a positive int, got {dim!r}")
    dim = int(dim)
    bounds = {}
    for name in ("lower", "upper"):
        arr = getattr(obj, name)
        if not isinstance(arr, np.ndarray):
            _fail(obj, name, f"must be a numpy.ndarray, got {type(arr).__name__}")
        if arr.shape != (dim,):
            _fail(obj, name, f"must have shape ({dim},), got {arr.shape}")
        if not np.issubdtype(arr.dtype, np.floating) or not np.all(np.isfinite(arr)):
            _fail(obj, name, f"must be finite floats, got dtype {arr.dtype} values {arr.tolist()}")
        bounds[name] = np.array(arr, dtype=float)
    lower, upper = bounds["lower"], bounds["upper"]
    if np.any(lower > upper):
        _fail(obj, "limits", f"lower > upper at indices {np.flatnonzero(lower > upper).tolist()}")
    res = obj.resolution
    if isinstance(res, bool) or not isinstance(res, numbers.Real) or not (np.isfinite(res) and res > 0):
        _fail(obj, "resolution", f"must be a positive finite number, got {res!r}")
    res = float(res)
    if _counter(obj) < 0:
        _fail(obj, "num_checks", f"must be >= 0, got {obj.num_checks}")

    # 2.-3. are_free shape, dtype, counting ------------------------------------------------------------------
    n = int(num_samples)
    Q = gen.uniform(lower, upper, size=(n, dim))
    Q_copy = Q.copy()
    c0 = _counter(obj)
    free = _as_bool_array(obj, obj.are_free(Q), n, "are_free")
    free = free.copy()
    c1 = _counter(obj)
    if c1 != c0 + n:
        _fail(
            obj, "counting", f"are_free on {n} configurations changed num_checks by {c1 - c0}, expected {n}"
        )
    if not np.array_equal(Q, Q_copy):
        _fail(obj, "are_free", "modified its input array")
    empty = obj.are_free(np.zeros((0, dim)))
    _as_bool_array(obj, empty, 0, "are_free (empty batch)")
    c1b = _counter(obj)
    if c1b != c1:
        _fail(obj, "counting", f"are_free on an empty batch changed num_checks by {c1b - c1}, expected 0")

    # 4. determinism, permutation, is_free -------------------------------------------------------------------
    again = _as_bool_array(obj, obj.are_free(Q), n, "are_free")
    if not np.array_equal(again, free):
        bad = np.flatnonzero(again != free)
        _fail(obj, "determinism",
              f"are_free gave different answers for the same batch at rows {bad[:10].tolist()}")
    perm = gen.permutation(n)
    permuted = _as_bool_array(obj, obj.are_free(Q[perm]), n, "are_free")
    if not np.array_equal(permuted, free[perm]):
        bad = perm[np.flatnonzero(permuted != free[perm])]
        _fail(obj, "batch independence", f"answers depend on the batch order (rows {bad[:10].tolist()})")
    k_single = min(n, 8)
    for i in range(k_single):
        c_before = _counter(obj)
        single = obj.is_free(Q[i])
        if not isinstance(single, (bool, np.bool_)):
            _fail(obj, "is_free return type", f"must return a bool, got {type(single).__name__}")
        if bool(single) != bool(free[i]):
            _fail(obj, "is_free == are_free",
                  f"is_free(Q[{i}]) = {bool(single)} but are_free(Q)[{i}] = {free[i]}")
        if _counter(obj) != c_before + 1:
            _fail(obj, "counting", f"is_free changed num_checks by {_counter(obj) - c_before}, expected 1")

    # 5. edges_free ------------------------------------------------------------------------------------------
    m = int(num_edges)
    span = float(np.linalg.norm(upper - lower))
    step = max(res, span / 40.0) if span > 0 else res
    ia = gen.integers(n, size=m)
    Qa = Q[ia]
    # half long edges between samples, half short edges around a sample
    Qb = Q[gen.integers(n, size=m)]
    short = np.arange(m) % 2 == 1
    delta = gen.normal(size=(m, dim))
    delta *= (3.0 * step / np.maximum(np.linalg.norm(delta, axis=1), 1e-12))[:, None]
    Qb[short] = np.clip(Qa[short] + delta[short], lower, upper)
    # penetrating edges: from a free sample a through a colliding sample c to b = 2 c - a (c is the midpoint)
    free_idx, coll_idx = np.flatnonzero(free), np.flatnonzero(~free)
    if free_idx.size and coll_idx.size:
        k_pen = max(1, m // 2)
        A_pen = Q[free_idx[gen.integers(free_idx.size, size=k_pen)]]
        C_pen = Q[coll_idx[gen.integers(coll_idx.size, size=k_pen)]]
        Qa = np.vstack([Qa, A_pen])
        Qb = np.vstack([Qb, np.clip(2.0 * C_pen - A_pen, lower, upper)])
        ia = np.concatenate([ia, np.full(k_pen, -1)])
    m = Qa.shape[0]
    c_before = _counter(obj)
    ef = _as_bool_array(obj, obj.edges_free(Qa, Qb, step), m, "edges_free")
    ef = ef.copy()
    if _counter(obj) < c_before:
        _fail(obj, "counting", "num_checks decreased during edges_free")
    end_free = _as_bool_array(obj, obj.are_free(Qa), m, "are_free") & _as_bool_array(
        obj, obj.are_free(Qb), m, "are_free"
    )
    bad = np.flatnonzero(ef & ~end_free)
    if bad.size:
        _fail(obj, "edges_free vs end points",
              f"edges {bad[:10].tolist()} reported free but an end point collides")
    zero = _as_bool_array(obj, obj.edges_free(Q, Q, step), n, "edges_free (zero-length)")
    if not np.array_equal(zero, free):
        bad = np.flatnonzero(zero != free)
        _fail(obj, "edges_free zero-length",
              f"edges q -> q disagree with are_free(q) at rows {bad[:10].tolist()}")
    if strict_edges:
        points, offsets = interpolate_edges(Qa, Qb, step)
        expected = np.logical_and.reduceat(np.asarray(obj.are_free(points), dtype=bool), offsets)
        bad = np.flatnonzero(expected != ef)
        if bad.size:
            _fail(
                obj,
                "edges_free vs are_free at interpolation points",
                f"edges {bad[:10].tolist()} (step {step:g}): edges_free says {ef[bad[:10]].tolist()}, "
                f"the interpolation points say {expected[bad[:10]].tolist()}",
            )
        # step=None means step=resolution: same answers and the same number of checks, on short edges
        Sa = Qa[: short.shape[0]][short]
        Sb = Sa + (Qb[: short.shape[0]][short] - Sa) * (res / step)
        c_a = _counter(obj)
        ef_default = _as_bool_array(obj, obj.edges_free(Sa, Sb), Sa.shape[0], "edges_free (default step)")
        c_b = _counter(obj)
        ef_res = _as_bool_array(obj, obj.edges_free(Sa, Sb, res), Sa.shape[0], "edges_free (step=resolution)")
        c_c = _counter(obj)
        if not np.array_equal(ef_default, ef_res) or (c_b - c_a) != (c_c - c_b):
            _fail(
                obj,
                "edges_free default step",
                f"step=None must mean step=resolution ({res:g}): it checked {c_b - c_a} configurations, "
                f"step=resolution checked {c_c - c_b}",
            )
    ef2 = _as_bool_array(obj, obj.edges_free(Qa, Qb, step), m, "edges_free")
    if not np.array_equal(ef2, ef):
        _fail(obj, "determinism", "edges_free gave different answers for the same edges")
    c_end = _counter(obj)
    if c_end < c1b:
        _fail(obj, "counting", "num_checks decreased")

    # 6. errors ----------------------------------------------------------------------------------------------
    if check_errors:
        for what, bad_Q in (("wrong number of columns", np.zeros((2, dim + 1))),
                            ("NaN", np.full((2, dim), np.nan))):
            try:
                obj.are_free(bad_Q)
            except ValueError:
                pass
            except Exception as exc:  # noqa: BLE001 - reported as a violation
                _fail(
                    obj, "errors", f"are_free with {what} raised {type(exc).__name__}, expected a ValueError"
                )
            else:
                _fail(obj, "errors", f"are_free with {what} did not raise (expected a ValueError)")
    return CheckerReport(num_samples=n, free_fraction=float(free.mean()) if n else 0.0, num_edges=m,
                         num_edges_free=int(ef.sum()))
