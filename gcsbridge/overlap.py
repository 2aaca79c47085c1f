"""Overlap of convex regions: LP intersection tests, closest-point (witness) pairs, pairwise intersections.

These are the geometric primitives behind Algorithm 1, lines 3–4 (``BuildConnectivityGraph``: an edge
``(R_j, R_k)`` whenever ``R_j ∩ R_k ≠ ∅``, Eq. (4)) and line 8 (``RankCrossComponentPairs``: the Euclidean
distance between two regions and its closest witness pair ``(q_a, q_b)``). See ``docs/algorithms/overlap.md``.

Intersection test (one LP)
    With the rows of ``R_a = {A_a x <= b_a}`` and ``R_b = {A_b x <= b_b}`` stacked and each row scaled to a
    unit normal, ``(â_i, b̂_i) = (a_i, b_i) / ||a_i||``, solve

        r* = max r   s.t.   â_i^T x + r <= b̂_i   for every row i of R_a and R_b.

    ``r* >= 0`` is the Chebyshev radius of ``R_a ∩ R_b``; ``r* < 0`` means that no point violates every row by
    less than ``-r*`` (a signed-distance-like *margin*). ``intersects`` is ``r* >= -tol`` (solved with
    ``r <= 0`` so that the solver stops at the first feasible point). Touching sets (a common face, edge or
    vertex, ``r* = 0``) intersect, as in Drake's ``IntersectsWith``; two parallel faces with a gap ``g`` give
    ``r* = -g/2``, so gaps up to ``2 tol`` count as touching. Drake's measured behaviour (CLP feasibility
    tolerance) is gaps <= 1e-7 intersect, gaps >= 1e-6 do not; the default ``tol = 1e-7`` agrees with it.

Witness points (one QP)
    ``min ||q_a - q_b||^2  s.t.  A_a q_a <= b_a,  A_b q_b <= b_b`` in CVXPY (default Clarabel). When the sets
    intersect (by the LP above) the QP is skipped and ``q_a = q_b`` is the Chebyshev centre of the
    intersection, distance ``d_ab = 0``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
import warnings
from typing import Any, Mapping, Sequence

import numpy as np

from ._lp import margin_lps_batched, row_norm_ratio, solve_cvxpy, solve_lp, solve_margin_lp, thread_cache
from ._validation import check_scalar
from .errors import EmptySetError, InvalidInputError, SolverError, SolverFailedError, UnboundedSetError
from .sets import HPolyhedron, as_region_list

__all__ = [
    "WitnessPoints",
    "intersects",
    "intersection_margin",
    "intersection_chebyshev_radius",
    "witness_points",
    "closest_points_qp",
    "pairwise_intersections",
    "box_overlap_matrix",
    "box_distance",
    "PairwiseIntersectionStats",
    "pairwise_intersections_with_stats",
    "prefilter_pairs",
    "decide_pairs",
]


def _pair_keywords(fn):
    """Accept the keywords ``P`` and ``Q`` (the names before gcsbridge 0.2; deprecated, they warn) for
    ``region_a`` and ``region_b``."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        for old, new in (("P", "region_a"), ("Q", "region_b")):
            if old in kwargs:
                warnings.warn(f"{fn.__name__}: the keyword {old}= is deprecated, use {new}= (it goes away in "
                              "gcsbridge 0.3)", DeprecationWarning, stacklevel=2)
                kwargs[new] = kwargs.pop(old)
        return fn(*args, **kwargs)

    return wrapper


def _check_pair(region_a, region_b, what: str) -> None:
    if not isinstance(region_a, HPolyhedron) or not isinstance(region_b, HPolyhedron):
        raise InvalidInputError(
            f"{what}: expected two HPolyhedron, got {type(region_a).__name__} and {type(region_b).__name__}"
        )
    if region_a.ambient_dimension != region_b.ambient_dimension:
        raise InvalidInputError(
            f"{what}: dimensions differ ({region_a.ambient_dimension} vs {region_b.ambient_dimension})"
        )


def _check_tol(tol: float, what: str) -> float:
    return check_scalar(tol, f"{what}: tol", float, min_val=0.0)


def _unit_margin(region_a: HPolyhedron, region_b: HPolyhedron, upper: float, solver: str, solver_options,
                 what: str, with_solver: bool = False):
    """The margin LP ``max r  s.t.  â_i^T x + r <= b̂_i,  r <= upper`` on the stacked unit rows of
    ``region_a`` and ``region_b``.

    Solved by :func:`gcsbridge._lp.solve_margin_lp` (fallback chain of :func:`gcsbridge._lp.solve_lp`) on the
    rows cached by :meth:`HPolyhedron.unit_rows <gcsbridge.sets.HPolyhedron.unit_rows>`. Returns ``(r*, x*)``
    (``(inf, None)`` when unbounded); ``with_solver``: ``(r*, x*, solver that answered)``.
    """
    A_a, b_a = region_a.unit_rows()
    A_b, b_b = region_b.unit_rows()
    m_a, m_b, n = A_a.shape[0], A_b.shape[0], A_a.shape[1]
    sol = solve_margin_lp(np.vstack([A_a, A_b]), np.concatenate([b_a, b_b]), r_upper=upper, solver=solver,
                          solver_options=solver_options, what=f"{what} ({m_a}x{n} and {m_b}x{n} sets)")
    if sol.status == "unbounded":
        return (np.inf, None, sol.solver) if with_solver else (np.inf, None)
    if sol.status != "optimal":  # cannot be infeasible: r -> -inf is always feasible
        raise SolverError(f"{what}: margin LP returned {sol.status} ({sol.solver})")
    out = sol.r, sol.x
    return (*out, sol.solver) if with_solver else out


@_pair_keywords
def intersection_margin(region_a: HPolyhedron, region_b: HPolyhedron, *, solver: str = "highs",
                        solver_options: Mapping[str, Any] | None = None) -> float:
    """The margin ``r*`` of the stacked, row-normalized system (see the module docstring).

    ``r* > 0``: the intersection has interior (``r*`` is its Chebyshev radius); ``r* = 0``: the sets touch;
    ``r* < 0``: they are disjoint (for two parallel faces at gap ``g``, ``r* = -g/2``). ``inf`` when the
    intersection contains arbitrarily large balls.
    """
    _check_pair(region_a, region_b, "intersection_margin")
    return _unit_margin(region_a, region_b, np.inf, solver, solver_options, "intersection_margin")[0]


@_pair_keywords
def intersects(region_a: HPolyhedron, region_b: HPolyhedron, tol: float = 1e-7, *, solver: str = "highs",
               solver_options: Mapping[str, Any] | None = None) -> bool:
    """``True`` iff ``R_a ∩ R_b ≠ ∅`` up to ``tol`` — the edge test of Eq. (4), Algorithm 1 line 3.

    One LP (module docstring): ``max r  s.t.  â_i^T x + r <= b̂_i,  r <= 0`` over the rows of both sets;
    intersecting iff ``r* >= -tol``. Touching sets intersect (as in Drake).

    Parameters
    ----------
    region_a, region_b : HPolyhedron
        The sets ``R_a``, ``R_b``, of the same ambient dimension.
    tol : float
        Allowed common violation of the unit-normal rows (configuration-space units, e.g. rad); gaps between
        parallel faces up to ``2 tol`` count as touching. Default 1e-7 (Drake's effective tolerance).
    solver : str
        ``"highs"`` (highspy, default), a SciPy ``linprog`` method (``"scipy"``, ``"highs-ds"``,
        ``"highs-ipm"``) or a CVXPY solver name.
    solver_options : mapping, optional
        Passed to the solver.

    Returns
    -------
    bool

    Examples
    --------
    >>> from gcsbridge.sets import HPolyhedron
    >>> A = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0])
    >>> intersects(A, HPolyhedron.from_box([1.0, 0.0], [2.0, 1.0]))  # a common face
    True
    >>> intersects(A, HPolyhedron.from_box([1.1, 0.0], [2.0, 1.0]))
    False
    """
    _check_pair(region_a, region_b, "intersects")
    tol = _check_tol(tol, "intersects")
    return bool(_unit_margin(region_a, region_b, 0.0, solver, solver_options, "intersects")[0] >= -tol)


@_pair_keywords
def intersection_chebyshev_radius(region_a: HPolyhedron, region_b: HPolyhedron, *, tol: float = 1e-7,
                                  solver: str = "highs",
                                  solver_options: Mapping[str, Any] | None = None) -> float:
    """Chebyshev radius of ``R_a ∩ R_b`` (a diagnostic of how robust an edge is): ``-inf`` if they do not
    intersect.

    Returns ``0.0`` for sets that only touch (measure-zero contacts, e.g. all 14 edges of Drake's
    SimpleEnv2D), the radius of the largest ball inside both otherwise, and ``inf`` when that is unbounded.
    The emptiness decision is the same as :func:`intersects` with the same ``tol``.
    """
    _check_pair(region_a, region_b, "intersection_chebyshev_radius")
    tol = _check_tol(tol, "intersection_chebyshev_radius")
    r = intersection_margin(region_a, region_b, solver=solver, solver_options=solver_options)
    if r < -tol:
        return -np.inf
    return max(r, 0.0)


@dataclasses.dataclass(frozen=True)
class WitnessPoints:
    """Closest pair between two convex sets (Algorithm 1, line 8: ``q_a``, ``q_b`` and ``d_ab``).

    Attributes
    ----------
    q_a : numpy.ndarray, shape (n,)
        Point of the first set ``R_a``.
    q_b : numpy.ndarray, shape (n,)
        Point of the second set ``R_b``.
    distance : float
        ``d_ab = ||q_a - q_b||_2`` (0 when the sets intersect, then ``q_a == q_b``).
    solver : str
        The solver that answered: the LP's (``"highs"``, or a fallback step) when the sets intersect, the QP's
        (``"CLARABEL"``, or a fallback step) otherwise.

    ``p`` and ``q`` are deprecated aliases of ``q_a`` and ``q_b`` (they warn; removed in gcsbridge 0.3).
    """

    q_a: np.ndarray
    q_b: np.ndarray
    distance: float
    solver: str = ""

    @property
    def p(self) -> np.ndarray:
        """Deprecated alias of :attr:`q_a`."""
        _warn_renamed("WitnessPoints.p", "WitnessPoints.q_a")
        return self.q_a

    @property
    def q(self) -> np.ndarray:
        """Deprecated alias of :attr:`q_b`."""
        _warn_renamed("WitnessPoints.q", "WitnessPoints.q_b")
        return self.q_b

    def __repr__(self) -> str:
        return f"WitnessPoints(dim={self.q_a.shape[0]}, distance={self.distance:.6g}, solver={self.solver!r})"


def _warn_renamed(old: str, new: str) -> None:
    warnings.warn(f"{old} is deprecated, use {new} (the paper's name; {old} goes away in gcsbridge 0.3)",
                  DeprecationWarning, stacklevel=3)


def _ro(x) -> np.ndarray:
    x = np.array(x, dtype=float, copy=True)
    x.setflags(write=False)
    return x


@_pair_keywords
def closest_points_qp(region_a: HPolyhedron, region_b: HPolyhedron, *, solver: str = "CLARABEL",
                      solver_options: Mapping[str, Any] | None = None) -> WitnessPoints:
    """The closest-pair program ``min ||q_a - q_b||  s.t.  A_a q_a <= b_a,  A_b q_b <= b_b`` in CVXPY, always
    solved.

    The QP ``min ||q_a - q_b||^2`` of the paper, solved in its equivalent second-order-cone form (same
    minimizers; the distance is then accurate to the solver's tolerance even when it is small).

    Conditioning (:func:`_qp_frame`): the rows are scaled to unit normals, and the problem is written in
    ``y = (x - x0) / s`` with ``x0`` the midpoint of the two Chebyshev centres and ``s`` a length of the pair
    (the larger Chebyshev radius or half the distance between the centres), so that the data are O(1) for sets
    of any size and position; the solution is mapped back. The CVXPY problem is parametrized and cached per
    (padded) shape, so repeated calls skip CVXPY's compilation. It is solved through
    :func:`gcsbridge._lp.solve_cvxpy` (fallback chain: other Clarabel settings, then ECOS / SCS); an answer
    whose points leave their sets by more than ``1e-6 s`` is rejected and the chain goes on. Use
    :func:`witness_points`, which first checks intersection, unless you know the sets are disjoint.

    Returns
    -------
    WitnessPoints
        ``solver`` names the solver that answered.

    Raises
    ------
    EmptySetError
        If a set is empty.
    SolverFailedError
        If no solver of the chain answers (names the sizes and conditioning of the two sets).
    """
    _check_pair(region_a, region_b, "closest_points_qp")
    n = region_a.ambient_dimension
    x0, s = _qp_frame(region_a, region_b)
    swap = region_a.num_faces > region_b.num_faces  # canonical order: fewer cached problem shapes
    S, T = (region_b, region_a) if swap else (region_a, region_b)
    prob, (AS, bS, AT, bT), (p, q) = _closest_pair_problem(_pad(S.num_faces), _pad(T.num_faces), n)
    AS.value, bS.value = _padded(S, x0, s, AS.shape[0])
    AT.value, bT.value = _padded(T, x0, s, AT.shape[0])

    def check():  # both points inside their sets, to 1e-6 in the scaled units
        if p.value is None or q.value is None:
            return "no solution values"
        vs = float(np.max(AS.value @ p.value - bS.value))
        vt = float(np.max(AT.value @ q.value - bT.value))
        if max(vs, vt) > 1e-6:
            return f"witness points leave their sets by {max(vs, vt) * s:.3g}"
        return None

    what = f"witness_points ({region_a.num_faces}x{n} and {region_b.num_faces}x{n} sets)"
    ratio = max(row_norm_ratio(region_a.A), row_norm_ratio(region_b.A))
    sol = solve_cvxpy(prob, solver=solver, solver_options=solver_options, what=what, check=check,
                      shape=(region_a.num_faces + region_b.num_faces, 2 * n), row_norm_ratio=ratio)
    if sol.status not in ("optimal", "optimal_inaccurate"):
        raise SolverFailedError(  # pragma: no cover - non-empty sets always have a closest pair
            f"{what}: {sol.solver} reported the closest-pair program {sol.status}", what=what,
            shape=(region_a.num_faces + region_b.num_faces, 2 * n), row_norm_ratio=ratio)
    pv = x0 + s * np.asarray(p.value, dtype=float)
    qv = x0 + s * np.asarray(q.value, dtype=float)
    if swap:
        pv, qv = qv, pv
    return WitnessPoints(q_a=_ro(pv), q_b=_ro(qv), distance=float(np.linalg.norm(pv - qv)), solver=sol.solver)


def _which_empty(region_a: HPolyhedron, region_b: HPolyhedron) -> str:
    """``"region_a (the first set)"``, ``"region_b (the second set)"`` or ``"region_a and region_b"``: which
    of two sets is empty (an LP each)."""
    empty = []
    for name, R in (("region_a (the first set)", region_a), ("region_b (the second set)", region_b)):
        sol = solve_lp(np.zeros(R.ambient_dimension), R.A, R.b, solver="highs", what="emptiness check")
        if sol.status == "infeasible":
            empty.append(name)
    return " and ".join(empty) if empty else "a set"


def _qp_frame(region_a: HPolyhedron, region_b: HPolyhedron) -> tuple[np.ndarray, float]:
    """Origin ``x0`` and length ``s`` of the scaled closest-pair problem ``y = (x - x0) / s``.

    ``x0`` is the midpoint of the Chebyshev centres and ``s = max(r_a, r_b, ||c_a - c_b|| / 2)`` (``1`` if
    that is 0); for unbounded sets (no Chebyshev centre) a feasible point of each set and ``s = 1``.

    Raises
    ------
    EmptySetError
        If either set is empty.
    """
    n = region_a.ambient_dimension
    try:
        c_a, r_a = region_a.chebyshev_center()
        c_b, r_b = region_b.chebyshev_center()
    except UnboundedSetError:
        pts = []
        for R in (region_a, region_b):
            sol = solve_lp(np.zeros(n), R.A, R.b, solver="highs", what="witness_points (feasible point)")
            if sol.status != "optimal":
                raise EmptySetError("witness_points: a set is empty")
            pts.append(sol.x)
        return 0.5 * (pts[0] + pts[1]), 1.0
    s = max(r_a, r_b, 0.5 * float(np.linalg.norm(c_a - c_b)))
    if not (np.isfinite(s) and s > 0):
        s = 1.0
    return 0.5 * (c_a + c_b), float(s)


_qp_cache = thread_cache()


def _pad(m: int) -> int:
    """Row counts are padded (with rows ``0 x <= 1``) to a multiple of 8 so that few problem shapes exist."""
    return max(8, -(-m // 8) * 8)


def _padded(R: HPolyhedron, x0: np.ndarray, s: float, m: int):
    """Unit rows of ``R`` in the frame ``y = (x - x0) / s``: ``â_i^T y <= (b̂_i - â_i^T x0) / s``, padded to
    ``m``."""
    An, bn = R.unit_rows()
    A = np.zeros((m, R.ambient_dimension))
    b = np.ones(m)
    A[: R.num_faces] = An
    b[: R.num_faces] = (bn - An @ x0) / s
    return A, b


def _closest_pair_problem(mS: int, mT: int, n: int):
    """A parametrized (DPP) CVXPY problem ``min ||p - q||  s.t.  A_S p <= b_S, A_T q <= b_T``, cached per
    shape.

    CVXPY compiles a parametrized problem once; later solves only update the parameter values (no
    recompilation). The cache is per thread (parameters are mutable) and holds at most 64 shapes.
    """
    import cvxpy as cp

    cache = getattr(_qp_cache, "problems", None)
    if cache is None:
        cache = _qp_cache.problems = {}
    key = (mS, mT, n)
    hit = cache.get(key)
    if hit is None:
        AS, AT = cp.Parameter((mS, n)), cp.Parameter((mT, n))
        bS, bT = cp.Parameter(mS), cp.Parameter(mT)
        p, q = cp.Variable(n), cp.Variable(n)
        # min ||p - q||_2 has the minimizers of min ||p - q||^2; as a second-order cone program its optimal
        # value is the distance itself, accurate to the solver tolerance (~1e-8) even when the distance is
        # small, where the squared objective loses half the digits (an error e in d^2 is an error e / 2d in
        # d).
        prob = cp.Problem(cp.Minimize(cp.norm(p - q, 2)), [AS @ p <= bS, AT @ q <= bT])
        hit = (prob, (AS, bS, AT, bT), (p, q))
        if len(cache) >= 64:
            cache.pop(next(iter(cache)))
        cache[key] = hit
    return hit


@_pair_keywords
def witness_points(region_a: HPolyhedron, region_b: HPolyhedron, *, solver: str = "CLARABEL",
                   solver_options: Mapping[str, Any] | None = None, tol: float = 1e-7,
                   lp_solver: str = "highs") -> WitnessPoints:
    """Closest witness pair ``(q_a, q_b)`` and distance ``d_ab`` of two regions (Algorithm 1, line 8).

    First the intersection LP of :func:`intersects` (with ``r`` free, so its optimum is the Chebyshev centre
    of ``R_a ∩ R_b``): if the sets intersect up to ``tol``, ``q_a = q_b =`` that centre and ``d_ab`` is
    exactly 0. Otherwise the QP ``min ||q_a - q_b||^2  s.t.  q_a ∈ R_a, q_b ∈ R_b`` (see
    :func:`closest_points_qp`).

    Parameters
    ----------
    region_a, region_b : HPolyhedron
    solver : str
        CVXPY solver for the QP (default ``"CLARABEL"``; never chosen implicitly).
    solver_options : mapping, optional
        Keywords for ``cvxpy.Problem.solve``.
    tol : float
        Intersection tolerance of :func:`intersects`.
    lp_solver : str
        Solver of the intersection LP.

    Returns
    -------
    WitnessPoints
        ``q_a ∈ R_a``, ``q_b ∈ R_b`` (to solver accuracy, ~1e-8), ``distance = d_ab = ||q_a - q_b||``.

    Examples
    --------
    >>> from gcsbridge.sets import HPolyhedron
    >>> box_a = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0])
    >>> w = witness_points(box_a, HPolyhedron.from_box([3.0, 0.0], [4.0, 1.0]))
    >>> round(w.distance, 6)
    2.0
    """
    _check_pair(region_a, region_b, "witness_points")
    tol = _check_tol(tol, "witness_points")
    r, x, used = _unit_margin(region_a, region_b, np.inf, lp_solver, None, "witness_points", with_solver=True)
    if r == np.inf:  # unbounded intersection: any feasible point
        r, x, used = _unit_margin(
            region_a, region_b, 0.0, lp_solver, None, "witness_points", with_solver=True
        )
    if r >= -tol:
        return WitnessPoints(q_a=_ro(x), q_b=_ro(x), distance=0.0, solver=used)
    try:
        return closest_points_qp(region_a, region_b, solver=solver, solver_options=solver_options)
    except EmptySetError as exc:  # name the function the user called and which argument is empty
        raise EmptySetError(f"witness_points: {_which_empty(region_a, region_b)} is empty ({exc})") from None


# -------------------------------------------------------------------------------------------- boxes and pairs
def box_overlap_matrix(lo_a, hi_a, lo_b, hi_b, slack: float = 0.0) -> np.ndarray:
    """``M[i, j]`` is ``True`` iff box ``i`` of ``a`` and box ``j`` of ``b`` overlap (touching, or a gap
    ``<= slack``).

    Vectorized over all pairs: arrays of shape ``(k_a, n)`` and ``(k_b, n)``; returns ``bool (k_a, k_b)``.
    """
    lo_a, hi_a = np.asarray(lo_a, float), np.asarray(hi_a, float)
    lo_b, hi_b = np.asarray(lo_b, float), np.asarray(hi_b, float)
    ok = (lo_a[:, None, :] <= hi_b[None, :, :] + slack) & (lo_b[None, :, :] <= hi_a[:, None, :] + slack)
    return np.all(ok, axis=2)


def box_distance(lo_a, hi_a, lo_b, hi_b) -> np.ndarray:
    """Euclidean distance between axis-aligned boxes, rowwise (shapes ``(k, n)`` -> ``(k,)``).

    A lower bound on the distance between any sets inside the boxes, used to prune witness QPs
    (:meth:`gcsbridge.graph.RegionGraph.rank_cross_component_pairs`).
    """
    gap = np.maximum(
        0.0, np.maximum(np.asarray(lo_b) - np.asarray(hi_a), np.asarray(lo_a) - np.asarray(hi_b))
    )
    return np.linalg.norm(gap, axis=-1)


def _padded_unit_rows(regions: Sequence[HPolyhedron]):
    """Unit rows of all regions stacked into ``(N, m_max, n)`` / ``(N, m_max)``, padded with ``0 x <= 1``."""
    n = regions[0].ambient_dimension
    m_max = max(R.num_faces for R in regions)
    A = np.zeros((len(regions), m_max, n))
    b = np.ones((len(regions), m_max))
    for k, R in enumerate(regions):
        An, bn = R.unit_rows()
        A[k, : An.shape[0]] = An
        b[k, : An.shape[0]] = bn
    return A, b


def prefilter_pairs(regions: Sequence[HPolyhedron], I, J, tol: float = 1e-7) -> np.ndarray:
    """Decide pairs ``(I[k], J[k])`` without an LP where a cheap certificate exists (vectorized).

    Returns an ``int8`` array: ``+1`` intersecting, ``-1`` disjoint, ``0`` undecided (needs the LP).

    * **Accept** (certificate: a point). Each region carries ``4 n + 1`` of its own points: the ``2 n`` points
      where its bounding-box LPs attain their optima, their mean, and the midpoints between the mean and each
      of them (convex combinations, so inside the region). If one of them, ``x``, violates the unit
      rows of both regions by at most ``tol`` (``max_i â_i^T x - b̂_i <= tol``), then ``(x, r = -tol)`` is
      feasible in the margin LP of :func:`intersects`, so that LP would answer ``True`` as well.
    * **Reject** (certificate: a face). If some face ``â^T x <= b̂`` of one region has the other region's whole
      bounding box beyond it by more than ``2 tol``
      (``min_{x in box} â^T x = â⁺·lo + â⁻·hi > b̂ + 2 tol``), the regions are separated by that face.

    Both tests only use data cached on the regions (no solver call).
    """
    I = np.asarray(I, dtype=int)
    J = np.asarray(J, dtype=int)
    out = np.zeros(len(I), dtype=np.int8)
    if len(I) == 0:
        return out
    A, b = _padded_unit_rows(regions)  # (N, m, n), (N, m)
    N, m, n = A.shape
    boxes = [R.bounding_box() for R in regions]
    LO = np.array([bx[0] for bx in boxes])
    HI = np.array([bx[1] for bx in boxes])
    pts = []
    for R in regions:
        X = R.bounding_box_points()
        mean = X.mean(axis=0, keepdims=True)
        pts.append(np.vstack([X, mean, 0.5 * (X + mean)]))  # convex combinations: all in R
    X = np.array(pts)  # (N, k, n), k = 4n + 1
    k = X.shape[1]
    self_viol = np.max(np.einsum("ikn,imn->ikm", X, A) - b[:, None, :], axis=2)  # (N, k)
    Ap, An_ = np.maximum(A, 0.0), np.minimum(A, 0.0)
    order = np.argsort(I, kind="stable")
    I_s, J_s = I[order], J[order]
    cuts = np.flatnonzero(np.diff(I_s)) + 1
    for grp in np.split(np.arange(len(I_s)), cuts):  # all candidate partners of one region i at once (BLAS)
        i = int(I_s[grp[0]])
        Js = J_s[grp]
        nj = len(Js)
        # reject: the rows of i against the boxes of the js, and the rows of each j against the box of i
        # (einsum, not BLAS: these products are small, and threaded BLAS is slow for them on a loaded machine)
        g_ij = (np.einsum("mn,jn->mj", Ap[i], LO[Js]) + np.einsum("mn,jn->mj", An_[i], HI[Js])
                - b[i][:, None]).max(axis=0)
        g_ji = (np.einsum("jmn,n->jm", Ap[Js], LO[i]) + np.einsum("jmn,n->jm", An_[Js], HI[i]) - b[Js]).max(
            axis=1
        )
        reject = (g_ij > 2 * tol) | (g_ji > 2 * tol)
        # accept: a point of i inside every j (up to tol), or a point of some j inside i
        V = (
            (np.einsum("kn,rn->kr", X[i], A[Js].reshape(nj * m, n)) - b[Js].reshape(-1))
            .reshape(k, nj, m)
            .max(axis=2)
        )
        acc_ij = np.maximum(V, self_viol[i][:, None]).min(axis=0) <= tol
        W = (np.einsum("pn,mn->pm", X[Js].reshape(nj * k, n), A[i]) - b[i]).max(axis=1).reshape(nj, k)
        acc_ji = np.maximum(W, self_viol[Js]).min(axis=1) <= tol
        accept = acc_ij | acc_ji
        res = np.zeros(nj, dtype=np.int8)
        res[accept] = 1
        res[reject & ~accept] = -1
        out[order[grp]] = res
    return out


def decide_pairs(regions: Sequence[HPolyhedron], I, J, tol: float = 1e-7, *, solver: str = "highs",
                 solver_options: Mapping[str, Any] | None = None, prefilter: bool = False,
                 batch_size: int = 12):
    """``intersects(regions[I[k]], regions[J[k]])`` for candidate pairs: :func:`prefilter_pairs`, then LPs.

    With ``solver="highs"`` the remaining LPs are solved ``batch_size`` at a time as one block-diagonal LP
    (:func:`gcsbridge._lp.margin_lps_batched`; the blocks share no variable, so the answers are those of the
    single LPs).

    Returns
    -------
    hits : numpy.ndarray of bool
    num_lps : int
        LPs solved (pairs the prefilter left undecided).
    """
    I = np.asarray(I, dtype=int)
    J = np.asarray(J, dtype=int)
    if prefilter:
        dec = prefilter_pairs(regions, I, J, tol)
    else:
        dec = np.zeros(len(I), dtype=np.int8)
    hits = dec > 0
    todo = np.flatnonzero(dec == 0)
    if solver.lower() == "highs" and not solver_options:
        # independent LPs, solved in block-diagonal batches (one HiGHS call each; same optima as single LPs)
        for s0 in range(0, len(todo), batch_size):
            ks = todo[s0 : s0 + batch_size]
            blocks = []
            for k in ks.tolist():
                A_a, b_a = regions[I[k]].unit_rows()
                A_b, b_b = regions[J[k]].unit_rows()
                blocks.append((np.concatenate([A_a, A_b]), np.concatenate([b_a, b_b])))
            try:
                r = margin_lps_batched(blocks, 0.0)
            except SolverError:  # pragma: no cover - fall back to one LP per pair
                r = np.array([_unit_margin(regions[I[k]], regions[J[k]], 0.0, solver, None, "intersects")[0]
                              for k in ks.tolist()])
            hits[ks] = r >= -tol
        return hits, len(todo)
    for k in todo.tolist():
        hits[k] = intersects(regions[I[k]], regions[J[k]], tol, solver=solver, solver_options=solver_options)
    return hits, len(todo)


@dataclasses.dataclass(frozen=True)
class PairwiseIntersectionStats:
    """Counts and timings of one :func:`pairwise_intersections_with_stats` call.

    ``num_candidates`` pairs passed the bounding-box test; of those, ``num_lps`` needed an LP (the rest were
    decided by :func:`prefilter_pairs`); ``num_pairs_pruned = num_pairs - num_lps`` pairs cost no LP.
    """

    num_regions: int
    num_pairs: int
    num_candidates: int
    num_pairs_pruned: int
    num_lps: int
    num_box_lps: int
    seconds_boxes: float
    seconds_lps: float


def _box(R: HPolyhedron, solver: str):
    """Bounding box of a region and the number of LPs it cost (0 when cached)."""
    n_lps = 0 if R.has_cached_bounding_box() else 2 * R.ambient_dimension
    lo, hi = R.bounding_box(solver=solver)
    return lo, hi, n_lps


def pairwise_intersections_with_stats(regions: Sequence[HPolyhedron], *, tol: float = 1e-7,
                                      solver: str = "highs", solver_options: Mapping[str, Any] | None = None,
                                      box_slack: float | None = None, prefilter: bool = False):
    """:func:`pairwise_intersections` plus a :class:`PairwiseIntersectionStats`.

    ``prefilter=True`` first tries :func:`prefilter_pairs` certificates; by default (as Drake) every
    box-overlapping pair gets an LP, because on random 7-D polytopes the certificates cost more time than the
    LPs they save (same edges either way; ``gcsbridge bench overlap`` measures both).
    """
    regions = as_region_list(regions, "pairwise_intersections", allow_empty=True)
    tol = _check_tol(tol, "pairwise_intersections")
    N = len(regions)
    # intersects() accepts gaps up to 2 tol between parallel faces, so the box test must not reject those
    slack = 2.0 * tol if box_slack is None else float(box_slack)
    t0 = time.perf_counter()
    n_box = 0
    if N:
        boxes = [_box(R, solver) for R in regions]
        LO = np.array([bx[0] for bx in boxes])
        HI = np.array([bx[1] for bx in boxes])
        n_box = sum(bx[2] for bx in boxes)
    t1 = time.perf_counter()
    edges: list[tuple[int, int]] = []
    n_cand = 0
    n_lps = 0
    if N > 1:
        M = box_overlap_matrix(LO, HI, LO, HI, slack)
        I, J = np.nonzero(np.triu(M, 1))
        n_cand = len(I)
        hits, n_lps = decide_pairs(regions, I, J, tol, solver=solver, solver_options=solver_options,
                                   prefilter=prefilter)
        edges = [(int(i), int(j)) for i, j in zip(I[hits], J[hits])]
    t2 = time.perf_counter()
    num_pairs = N * (N - 1) // 2
    stats = PairwiseIntersectionStats(num_regions=N, num_pairs=num_pairs, num_candidates=n_cand,
                                      num_pairs_pruned=num_pairs - n_lps, num_lps=n_lps, num_box_lps=n_box,
                                      seconds_boxes=t1 - t0, seconds_lps=t2 - t1)
    return edges, stats


def pairwise_intersections(regions: Sequence[HPolyhedron], *, tol: float = 1e-7, solver: str = "highs",
                           solver_options: Mapping[str, Any] | None = None) -> list[tuple[int, int]]:
    """All intersecting pairs ``(i, j)``, ``i < j`` (sorted) — ``BuildConnectivityGraph``, Algorithm 1 line 3.

    1. Bounding box of every region (``2 n`` LPs each, one HiGHS model per region, cached on the region).
    2. Candidates: pairs whose boxes overlap or touch (a gap up to ``tol`` is allowed), one vectorized test.
    3. One :func:`intersects` LP per candidate, solved in block-diagonal batches (one HiGHS call per batch).

    (``pairwise_intersections_with_stats(..., prefilter=True)`` adds cheap certificates before the LPs.)

    As Drake's ``ComputePairwiseIntersections``, but the edge list is undirected (``i < j``).
    """
    edges, _ = pairwise_intersections_with_stats(
        regions, tol=tol, solver=solver, solver_options=solver_options
    )
    return edges
