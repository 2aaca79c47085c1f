"""Convex sets in configuration space: :class:`HPolyhedron` ``{q : A q <= b}`` and :class:`Hyperellipsoid`.

Conventions follow Drake where the concept is the same, so that regions can be exchanged with Drake users:

* ``HPolyhedron(A, b)`` is the set ``{q : A q <= b}``; rows are kept in the order given (IRIS puts the domain
  rows first and appends separating planes in the order they were found).
* ``Hyperellipsoid(A, center)`` is ``{x : ||A (x - center)||_2 <= 1}`` (Drake's convention); the
  maximum-volume inscribed ellipsoid of a polytope is ``{C u + d : ||u|| <= 1}``, i.e. ``A = C^{-1}``,
  ``center = d``.

Both types are immutable: their arrays are read-only copies, and every operation returns a new object. Results
of linear programs that depend only on the set (Chebyshev centre, bounding box) are cached on the instance.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import numpy as np
from scipy.special import gammaln

from ._lp import box_lps, row_norm_ratio, solve_cvxpy, solve_lp, solve_margin_lp, thread_cache
from ._validation import check_instance, check_scalar
from .errors import EmptySetError, InvalidInputError, SolverError, SolverFailedError, UnboundedSetError
from .typing import RngLike, as_config, as_configs, as_rng

__all__ = ["HPolyhedron", "Hyperellipsoid", "VolumeEstimate", "unit_ball_log_volume"]


def unit_ball_log_volume(dim: int) -> float:
    """Natural log of the volume of the unit Euclidean ball in ``dim`` dimensions: pi^(n/2) / Gamma(n/2 +
    1)."""
    return 0.5 * dim * math.log(math.pi) - float(gammaln(0.5 * dim + 1.0))


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float, copy=True)
    arr.setflags(write=False)
    return arr


class HPolyhedron:
    """The polyhedron ``{q in R^n : A q <= b}`` (a *polytope* when bounded).

    Parameters
    ----------
    A : array_like, shape (m, n)
        Finite float matrix of face normals (rows need not be normalized).
    b : array_like, shape (m,)
        Finite float offsets.

    Raises
    ------
    InvalidInputError
        If ``A`` is not 2-D with at least one column, ``b`` is not 1-D with ``len(b) == A.shape[0]``, or
        either contains NaN or inf.

    Examples
    --------
    >>> P = HPolyhedron.from_box([0.0, 0.0], [1.0, 2.0])
    >>> P.ambient_dimension, P.num_faces
    (2, 4)
    >>> bool(P.contains([0.5, 1.5])), bool(P.contains([1.5, 0.0]))
    (True, False)
    """

    __slots__ = ("_A", "_b", "_cache")

    def __init__(self, A, b) -> None:
        A = np.asarray(A, dtype=float)
        b = np.asarray(b, dtype=float)
        if A.ndim != 2:
            raise InvalidInputError(f"HPolyhedron: A must be a 2-D array (m, n), got shape {A.shape}")
        if A.shape[1] < 1:
            raise InvalidInputError(
                f"HPolyhedron: A must have at least one column (the dimension), got {A.shape}"
            )
        if b.ndim != 1:
            raise InvalidInputError(f"HPolyhedron: b must be a 1-D array (m,), got shape {b.shape}")
        if b.shape[0] != A.shape[0]:
            raise InvalidInputError(
                f"HPolyhedron: A has {A.shape[0]} rows but b has {b.shape[0]} entries; they must match"
            )
        if not np.all(np.isfinite(A)):
            raise InvalidInputError("HPolyhedron: A contains NaN or inf")
        if not np.all(np.isfinite(b)):
            raise InvalidInputError("HPolyhedron: b contains NaN or inf")
        self._A = _readonly(A)
        self._b = _readonly(b)
        self._cache: dict[str, Any] = {}

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_box(cls, lower, upper) -> "HPolyhedron":
        """The axis-aligned box ``lower <= q <= upper`` as ``A = [I; -I]``, ``b = [upper; -lower]`` (Drake's
        MakeBox)."""
        lower = as_config(lower, name="lower")
        upper = as_config(upper, dim=lower.shape[0], name="upper")
        if np.any(lower > upper):
            bad = np.flatnonzero(lower > upper)
            raise EmptySetError(f"from_box: lower > upper in coordinates {bad.tolist()}")
        n = lower.shape[0]
        A = np.vstack([np.eye(n), -np.eye(n)])
        b = np.concatenate([upper, -lower])
        P = cls(A, b)
        P._cache["bbox"] = (_readonly(lower), _readonly(upper))
        return P

    @classmethod
    def from_vertices(cls, V) -> "HPolyhedron":
        """Convex hull of the rows of ``V`` (shape ``(k, n)``), via :class:`scipy.spatial.ConvexHull` (Qhull).

        The hull must be full-dimensional (``k >= n + 1`` affinely independent points); in one dimension the
        interval ``[min V, max V]`` is returned.
        """
        V = as_configs(V, name="V")
        n = V.shape[1]
        if n == 1:
            lo, hi = float(V.min()), float(V.max())
            return cls(np.array([[1.0], [-1.0]]), np.array([hi, -lo]))
        if V.shape[0] < n + 1:
            raise InvalidInputError(f"from_vertices: need at least {n + 1} points in {n}-D, got {V.shape[0]}")
        from scipy.spatial import ConvexHull, QhullError

        try:
            hull = ConvexHull(V)
        except QhullError as exc:
            raise InvalidInputError(
                f"from_vertices: the points do not span a full-dimensional hull ({exc})"
            ) from exc
        eq = hull.equations  # rows [normal, offset] with normal . x + offset <= 0 inside
        return cls(eq[:, :-1], -eq[:, -1])

    # ------------------------------------------------------------------ basic properties
    @property
    def A(self) -> np.ndarray:
        """Face normals, read-only array of shape ``(m, n)``."""
        return self._A

    @property
    def b(self) -> np.ndarray:
        """Offsets, read-only array of shape ``(m,)``."""
        return self._b

    @property
    def ambient_dimension(self) -> int:
        """The dimension ``n`` of the space the set lives in."""
        return int(self._A.shape[1])

    dim = ambient_dimension

    @property
    def num_faces(self) -> int:
        """Number of inequality rows ``m`` (redundant rows included)."""
        return int(self._A.shape[0])

    def __repr__(self) -> str:
        return f"HPolyhedron(dim={self.ambient_dimension}, faces={self.num_faces})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, HPolyhedron):
            return NotImplemented
        return (
            self._A.shape == other._A.shape
            and bool(np.array_equal(self._A, other._A))
            and bool(np.array_equal(self._b, other._b))
        )

    def __hash__(self) -> int:
        return hash((self._A.shape, self._A.tobytes(), self._b.tobytes()))

    def __getstate__(self):
        return {"A": self._A, "b": self._b}

    def __setstate__(self, state) -> None:
        self._A = _readonly(state["A"])
        self._b = _readonly(state["b"])
        self._cache = {}

    # ------------------------------------------------------------------ membership
    def contains(self, Q, tol: float = 1e-9):
        """Membership test ``A q <= b + tol``.

        Parameters
        ----------
        Q : array_like, shape (n,) or (k, n)
            One configuration or a batch.
        tol : float
            Absolute slack on every row.

        Returns
        -------
        bool or numpy.ndarray of bool, shape (k,)
        """
        Q = np.asarray(Q, dtype=float)
        n = self.ambient_dimension
        if Q.ndim == 1:
            as_config(Q, dim=n, name="q")
            return bool(np.all(self._A @ Q <= self._b + tol))
        as_configs(Q, dim=n, name="Q")
        return np.all(Q @ self._A.T <= self._b + tol, axis=1)

    def intersection(self, other: "HPolyhedron") -> "HPolyhedron":
        """The intersection, by stacking the rows of both (no redundancy removal)."""
        check_instance(other, "intersection: other", HPolyhedron)
        if other.ambient_dimension != self.ambient_dimension:
            raise InvalidInputError(
                f"intersection: dimensions differ ({self.ambient_dimension} vs {other.ambient_dimension})"
            )
        return HPolyhedron(np.vstack([self._A, other._A]), np.concatenate([self._b, other._b]))

    def add_halfspaces(self, A, b) -> "HPolyhedron":
        """A new polyhedron with the rows ``A q <= b`` appended after the existing ones."""
        A = np.atleast_2d(np.asarray(A, dtype=float))
        b = np.atleast_1d(np.asarray(b, dtype=float))
        return HPolyhedron(np.vstack([self._A, A]), np.concatenate([self._b, b]))

    # ------------------------------------------------------------------ linear programs
    def chebyshev_center(self, solver: str = "highs", solver_options: Mapping[str, Any] | None = None):
        """Centre and radius of the largest Euclidean ball inside the set (one LP).

        Solves ``max r  s.t.  â_i^T x + r <= b̂_i,  r >= 0`` on the unit-normal rows
        ``(â_i, b̂_i) = (a_i, b_i) /
        ||a_i||`` (an all-zero row ``0 <= b_i`` is kept as is), through :func:`gcsbridge._lp.solve_margin_lp`
        (which re-solves a radius below ``1e-2`` in the set's own length scale, so that tiny sets are judged
        relative to their size) and the fallback chain of :func:`gcsbridge._lp.solve_lp` (``solver``: the
        first solver tried, ``"highs"`` = highspy, a SciPy ``linprog`` method or a CVXPY solver name).
        Statuses that are not an answer (HiGHS ``Unknown``, ...) never reach the caller: the chain gives a
        definite answer or :class:`~gcsbridge.errors.SolverFailedError` (``docs/numerics.md``).

        Returns
        -------
        center : numpy.ndarray, shape (n,)
        radius : float
            ``0`` for a non-empty set without interior (e.g. a facet); the ball is
            ``{x : ||x - center|| <= r}``.

        Raises
        ------
        EmptySetError
            If the set is empty.
        UnboundedSetError
            If the set contains arbitrarily large balls.
        SolverFailedError
            If no solver of the fallback chain gives a definite answer (names the size and conditioning).
        """
        key = ("cheb", solver)
        if key in self._cache and solver_options is None:
            c, r = self._cache[key]
            return c.copy(), r
        m = self.num_faces
        if m == 0:
            raise UnboundedSetError(
                "chebyshev_center: a polyhedron without rows is the whole space (unbounded)"
            )
        An, bn = self.unit_rows()
        sol = solve_margin_lp(An, bn, np.linalg.norm(An, axis=1),  # w_i = 1, or 0 for an all-zero row
                              r_lower=0.0, refine_below=1e-2, solver=solver, solver_options=solver_options,
                              what="chebyshev_center")
        if sol.status == "infeasible":
            raise EmptySetError("chebyshev_center: the polyhedron is empty (infeasible LP)")
        if sol.status == "unbounded":
            raise UnboundedSetError(
                "chebyshev_center: the polyhedron contains arbitrarily large balls (unbounded)"
            )
        center = np.asarray(sol.x, dtype=float)
        radius = max(sol.r, 0.0)
        if solver_options is None:
            self._cache[key] = (center.copy(), radius)
        return center, radius

    def is_empty(self, solver: str = "highs") -> bool:
        """``True`` iff no point satisfies ``A q <= b`` (one feasibility LP, cached; a 0-row set is
        ``R^n``)."""
        if "empty" in self._cache:
            return self._cache["empty"]
        n = self.ambient_dimension
        if self.num_faces == 0:
            return False
        if "bbox" in self._cache or any(k[0] == "cheb" for k in self._cache if isinstance(k, tuple)):
            return False  # a box or a Chebyshev centre was found: non-empty
        sol = solve_lp(np.zeros(n), self._A, self._b, None, None, solver=solver, what="is_empty")
        if sol.status == "unbounded":  # pragma: no cover - zero cost cannot be unbounded
            raise SolverError("is_empty: a feasibility LP was reported unbounded")
        empty = sol.status == "infeasible"
        self._cache["empty"] = empty
        return empty

    def is_bounded(self, solver: str = "highs") -> bool:
        """``True`` iff the recession cone ``{d : A d <= 0}`` is ``{0}``.

        Equivalently the rows of ``A`` positively span ``R^n``: ``rank(A) = n`` and some ``y >= 1`` has
        ``Â^T y = 0`` (one LP on the unit-normal rows ``Â``, a positive rescaling of ``A`` that changes
        neither answer, through :func:`gcsbridge._lp.solve_lp` and its fallback chain). An empty polyhedron
        with such rows counts as bounded.
        """
        if "bounded" in self._cache:
            return self._cache["bounded"]
        if "bbox" in self._cache:
            return True
        n, m = self.ambient_dimension, self.num_faces
        if m <= n or np.linalg.matrix_rank(self._A) < n:
            bounded = False
        else:
            An, _ = self.unit_rows()
            keep = np.linalg.norm(An, axis=1) > 0  # an all-zero row spans nothing
            An = An[keep]
            mk = An.shape[0]
            sol = solve_lp(np.zeros(mk), np.zeros((0, mk)), np.zeros(0), np.ones(mk), None, A_eq=An.T,
                           b_eq=np.zeros(n), solver=solver, what=f"is_bounded ({m}x{n} set)")
            if sol.status == "unbounded":  # pragma: no cover - zero cost cannot be unbounded
                raise SolverError("is_bounded: a feasibility LP was reported unbounded")
            bounded = sol.status == "optimal"
        self._cache["bounded"] = bounded
        return bounded

    def reduce_redundant(self, tol: float = 1e-9, *, solver: str = "highs") -> "HPolyhedron":
        """The same set with redundant rows removed (one LP per row, kept rows in their original order).

        Row ``i`` is redundant if ``max a_i^T x  s.t.  (kept rows other than i),  a_i^T x <= b_i + 1`` is at
        most ``b_i + tol`` (the extra row keeps the LP bounded; the same test as Drake's
        ``ReduceInequalities``). Rows are tested in order and a redundant row is dropped at once, so of two
        identical rows the first is dropped and the second kept. All-zero rows ``0 <= b_i`` (with
        ``b_i >= 0``) are always redundant.

        Parameters
        ----------
        tol : float
            Redundancy tolerance (units of ``b``), >= 0.
        solver : str
            LP solver (see :func:`gcsbridge._lp.solve_lp`).

        Raises
        ------
        EmptySetError
            If the set is empty (every row would be "redundant").
        """
        tol = check_scalar(tol, "reduce_redundant: tol", float, min_val=0.0)
        if self.is_empty(solver=solver):
            raise EmptySetError("reduce_redundant: the polyhedron is empty")
        A, b = self._A, self._b
        keep = np.ones(self.num_faces, dtype=bool)
        norms = np.linalg.norm(A, axis=1)
        keep &= ~((norms == 0) & (b >= 0))
        for i in range(self.num_faces):
            if not keep[i]:
                continue
            others = keep.copy()
            others[i] = False
            A_ub = np.vstack([A[others], A[i : i + 1]])
            b_ub = np.concatenate([b[others], [b[i] + 1.0]])
            sol = solve_lp(-A[i], A_ub, b_ub, None, None, solver=solver, what="reduce_redundant")
            if sol.status != "optimal":
                raise SolverError(f"reduce_redundant: row {i}: LP returned {sol.status}")
            if -sol.fun <= b[i] + tol:
                keep[i] = False
        out = HPolyhedron(A[keep], b[keep])
        if "bbox" in self._cache:
            out._cache["bbox"] = self._cache["bbox"]
        return out

    def volume(self, *, rng: RngLike = None, num_samples: int = 100_000, solver: str = "highs") -> float:
        """Volume (Lebesgue measure) of the set; exact in 1-D to 3-D, a Monte Carlo estimate above.

        The value of :meth:`volume_estimate` (which also gives the standard error). Exact: the interval length
        in 1-D; in 2-D / 3-D the vertices by :class:`scipy.spatial.HalfspaceIntersection` (around the
        Chebyshev centre) and the volume of their :class:`scipy.spatial.ConvexHull`. A set without interior
        has volume 0.

        Raises
        ------
        UnboundedSetError
            If the set is unbounded. (An empty set has volume 0.)
        """
        return self.volume_estimate(rng=rng, num_samples=num_samples, solver=solver).value

    def volume_estimate(
        self, *, rng: RngLike = None, num_samples: int = 100_000, solver: str = "highs"
    ) -> "VolumeEstimate":
        """Volume with its standard error: exact (``stderr = 0``, ``exact=True``) up to 3-D, Monte Carlo
        above.

        Monte Carlo (``dim > 3``): ``num_samples`` uniform points in the bounding box ``B``; the estimate is
        ``vol(B) p̂`` with ``p̂`` the fraction inside, and standard error ``vol(B) sqrt(p̂ (1 - p̂) / N)``.
        (Thin sets in high dimension fill little of their box; raise ``num_samples`` until ``stderr`` is small
        enough for your use.) Deterministic under ``rng``.
        """
        num_samples = check_scalar(num_samples, "volume: num_samples", int, min_val=1)
        n = self.ambient_dimension
        if self.num_faces == 0 or not self.is_bounded(solver=solver):
            if not self.is_empty(solver=solver):
                raise UnboundedSetError("volume: the polyhedron is unbounded")
        if self.is_empty(solver=solver):
            return VolumeEstimate(value=0.0, stderr=0.0, exact=True, num_samples=0)
        lo, hi = self.bounding_box(solver=solver)
        if n == 1:
            return VolumeEstimate(value=float(hi[0] - lo[0]), stderr=0.0, exact=True, num_samples=0)
        center, radius = self.chebyshev_center(solver=solver)
        if radius <= 1e-12 * max(1.0, float(np.max(hi - lo))):
            return VolumeEstimate(value=0.0, stderr=0.0, exact=True, num_samples=0)
        if n <= 3:
            from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

            try:
                hs = HalfspaceIntersection(np.hstack([self._A, -self._b[:, None]]), center)
                V = hs.intersections
                V = V[np.all(np.isfinite(V), axis=1)]
                vol = float(ConvexHull(V).volume)
            except QhullError as exc:
                raise SolverError(f"volume: Qhull failed on the vertices ({exc})") from exc
            return VolumeEstimate(value=vol, stderr=0.0, exact=True, num_samples=0)
        gen = as_rng(rng)
        box_vol = float(np.prod(hi - lo))
        inside = 0
        N = int(num_samples)
        chunk = 65536
        done = 0
        while done < N:
            k = min(chunk, N - done)
            X = lo + (hi - lo) * gen.random((k, n))
            inside += int(np.count_nonzero(self.contains(X, tol=0.0)))
            done += k
        p = inside / N
        return VolumeEstimate(value=box_vol * p, stderr=box_vol * math.sqrt(p * (1 - p) / N), exact=False,
                              num_samples=N)

    def bounding_box(self, solver: str = "highs"):
        """Tight axis-aligned bounding box ``(lower, upper)`` by ``2 n`` LPs (cached).

        Raises
        ------
        UnboundedSetError
            If the set is unbounded along some axis.
        EmptySetError
            If the set is empty.
        """
        if "bbox" in self._cache:
            lo, hi = self._cache["bbox"]
            return lo.copy(), hi.copy()
        lo, hi, X = _bounding_box_lps(self._A, self._b, solver)
        self._cache["bbox"] = (_readonly(lo), _readonly(hi))
        self._cache["bbox_points"] = _readonly(X)
        return lo, hi

    def bounding_box_points(self, solver: str = "highs") -> np.ndarray:
        """``2 n`` points of the set attaining its bounding box (``[2k]``: min of ``q_k``, ``[2k+1]``: max).

        By-products of :meth:`bounding_box` (no extra LP when that was computed by LPs); for a set built with
        :meth:`from_box` the face centres. Used as cheap overlap witnesses by :mod:`gcsbridge.overlap`.
        """
        if "bbox_points" not in self._cache:
            lo, hi = self.bounding_box(solver=solver)
            if "bbox_points" not in self._cache:  # box known without LPs (from_box)
                n = lo.shape[0]
                mid = 0.5 * (lo + hi)
                X = np.repeat(mid[None, :], 2 * n, axis=0)
                X[0::2][np.arange(n), np.arange(n)] = lo
                X[1::2][np.arange(n), np.arange(n)] = hi
                self._cache["bbox_points"] = _readonly(X)
        return self._cache["bbox_points"]

    def unit_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows scaled to unit normals: ``(Â, b̂)`` with ``(â_i, b̂_i) = (a_i, b_i) / ||a_i||``.

        The same set as ``(A, b)``; the intersection and Chebyshev LPs and the closest-pair program are
        written on these rows (:mod:`gcsbridge.overlap`, ``docs/numerics.md``). An all-zero row ``0 <= b_i``
        is kept as is. Computed once per instance; both arrays are read-only.

        Returns
        -------
        A_unit : numpy.ndarray, shape (m, n)
        b_unit : numpy.ndarray, shape (m,)
        """
        if "unit_rows" not in self._cache:
            norms = np.linalg.norm(self._A, axis=1)
            norms = np.where(norms > 0, norms, 1.0)
            self._cache["unit_rows"] = (_readonly(self._A / norms[:, None]), _readonly(self._b / norms))
        return self._cache["unit_rows"]

    def has_cached_bounding_box(self) -> bool:
        """``True`` iff :meth:`bounding_box` is already known (no LP needed); used to count LPs."""
        return "bbox" in self._cache

    # ------------------------------------------------------------------ sampling
    def hit_and_run(self, n: int, *, rng: RngLike = None, mixing_steps: int = 50, start=None,
                    tol: float = 1e-9, rounding="mve", chain: str = "independent") -> np.ndarray:
        """Approximately uniform samples by hit-and-run (Smith 1984) in rounded coordinates, vectorized over
        chains.

        One step from ``x`` draws a direction ``v``, intersects the line ``x + theta v`` with the polytope
        (``theta_min = max_{(Av)_i < 0} (b - Ax)_i / (Av)_i``,
        ``theta_max = min_{(Av)_i > 0} (b - Ax)_i / (Av)_i``) and moves to ``theta ~ U[theta_min, theta_max]``
        (the step of Drake's ``UniformSample``).

        **Rounding.** With ``rounding`` an ellipsoid ``E = {C u + d : ||u|| <= 1}`` the directions are
        ``v = C w``, ``w ~ N(0, I)``: this is hit-and-run on the affine image ``{u : A (C u + d) <= b}``, in
        which ``E`` is the unit ball, mapped back by ``x = C u + d``. The uniform distribution is stationary
        for *any* invertible ``C`` (an affine map preserves uniformity), so rounding never biases the samples;
        it decides how fast the chains mix. Hit-and-run mixes in ``O(n^2 (R/r)^2)`` steps, ``R/r`` the ratio
        of an enclosing and an enclosed ball (Lovász & Vempala 2006); for the maximum-volume inscribed
        ellipsoid ``P - d`` lies in ``n (E - d)`` (John 1948), so ``R/r <= n`` in the rounded coordinates
        whatever the aspect ratio of ``P``. Without rounding, chains of a few dozen steps started at the
        centre of a thin, elongated polytope stay near the centre and never reach its far ends
        (``tests/test_sampling_uniformity.py`` shows both).

        Parameters
        ----------
        n : int
            Number of samples (>= 0).
        rng : int, Generator or None
            Randomness (:func:`gcsbridge.typing.as_rng`). Same ``rng`` seed, same samples.
        mixing_steps : int
            Hit-and-run steps per sample (Drake's default is 50).
        start : array_like, shape (dim,), optional
            Starting point inside the set (checked with tolerance ``tol``). Default: the centre of the
            rounding ellipsoid, or the Chebyshev centre when ``rounding=None``.
        tol : float
            Tolerance of the ``start`` check.
        rounding : "mve", Hyperellipsoid or None
            The frame of the directions. ``"mve"`` (default): the maximum-volume inscribed ellipsoid of the
            set, computed once per instance (a log-det program, :meth:`max_volume_inscribed_ellipsoid`) and
            cached; a :class:`Hyperellipsoid` of the same dimension (need not be inside the set: any
            invertible frame gives the same stationary distribution, one close to the set's shape mixes fast);
            ``None``: isotropic directions ``N(0, I)`` (gcsbridge 0.1.0's sampler, which does not mix on thin
            sets).
        chain : {"independent", "single"}
            ``"independent"`` (default): sample ``j`` is the end of its own chain of ``mixing_steps`` steps
            from ``start``; the ``n`` chains run in lock-step, one numpy operation per step for a whole chunk
            of chains, and the samples are independent. ``"single"``: Drake's ``UniformSample`` loop, one
            chain in which sample ``j`` is ``mixing_steps`` steps after sample ``j - 1`` (correlated samples;
            a Python loop over the ``n * mixing_steps`` steps, so about 100x slower).

        Returns
        -------
        numpy.ndarray, shape (n, dim)
            Samples; every one satisfies ``A q <= b + tol``.

        Raises
        ------
        UnboundedSetError
            If a chord is unbounded (the polyhedron is unbounded).
        InvalidInputError
            Bad ``n``, ``mixing_steps``, ``start``, ``rounding`` or ``chain``.
        SolverError, EmptySetError
            ``rounding="mve"`` and the ellipsoid program fails, or the set has no interior (pass
            ``rounding=None`` or an ellipsoid of your own).

        Examples
        --------
        >>> P = HPolyhedron.from_box([0.0, 0.0], [100.0, 1.0])  # aspect ratio 100
        >>> X = P.hit_and_run(2000, rng=0, mixing_steps=20)
        >>> bool(P.contains(X).all()), bool(abs(X[:, 0].mean() - 50.0) < 3.0)
        (True, True)
        """
        n = check_scalar(n, "hit_and_run: n", int, min_val=0)
        mixing_steps = check_scalar(mixing_steps, "hit_and_run: mixing_steps", int, min_val=1)
        if chain not in ("independent", "single"):
            raise InvalidInputError(f"hit_and_run: chain must be 'independent' or 'single', got {chain!r}")
        n = int(n)
        gen = as_rng(rng)
        dim = self.ambient_dimension
        E = self._rounding_ellipsoid(rounding)
        if start is None:
            x0 = E.center if E is not None else self.chebyshev_center()[0]
        else:
            x0 = as_config(start, dim=dim, name="start")
            if not self.contains(x0, tol=tol):
                raise InvalidInputError("hit_and_run: start is not inside the polyhedron")
        if n == 0:
            return np.empty((0, dim))
        if self.num_faces == 0:
            raise UnboundedSetError("hit_and_run: a polyhedron without rows is the whole space (unbounded)")
        kernel = _hit_and_run_chains if chain == "independent" else _hit_and_run_single_chain
        if E is None:
            return kernel(self._A, self._b, x0, n, int(mixing_steps), gen)
        C, d = _ellipsoid_frame(E)
        # the body in rounded coordinates u (x = C u + d): {u : (A C) u <= b - A d}
        U = kernel(self._A @ C, self._b - self._A @ d, np.linalg.solve(C, x0 - d), n, int(mixing_steps), gen)
        return U @ C.T + d

    def _rounding_ellipsoid(self, rounding) -> "Hyperellipsoid | None":
        """Resolve the ``rounding`` argument of :meth:`hit_and_run` (``"mve"`` is computed once and
        cached)."""
        if rounding is None:
            return None
        if isinstance(rounding, Hyperellipsoid):
            if rounding.ambient_dimension != self.ambient_dimension:
                raise InvalidInputError(
                    f"hit_and_run: rounding ellipsoid has dimension {rounding.ambient_dimension}, "
                    f"expected {self.ambient_dimension}"
                )
            return rounding
        if isinstance(rounding, str) and rounding == "mve":
            if "rounding_mve" not in self._cache:
                if self.num_faces == 0:
                    raise UnboundedSetError(
                        "hit_and_run: a polyhedron without rows is the whole space (unbounded)"
                    )
                self._cache["rounding_mve"] = self.max_volume_inscribed_ellipsoid()
            return self._cache["rounding_mve"]
        raise InvalidInputError(
            f"hit_and_run: rounding must be 'mve', a Hyperellipsoid or None, got {rounding!r}"
        )

    # ------------------------------------------------------------------ ellipsoids
    def max_volume_inscribed_ellipsoid(
        self, solver: str = "CLARABEL", solver_options: Mapping[str, Any] | None = None
    ) -> "Hyperellipsoid":
        """Maximum-volume inscribed ellipsoid (Boyd & Vandenberghe 2004, Sec. 8.4.2), a log-det program in
        CVXPY.

        Solves ``max log det C  s.t.  ||C a_i||_2 + a_i^T d <= b_i,  C PSD`` and returns
        ``{C u + d : ||u|| <= 1}`` as ``Hyperellipsoid(A=C^{-1}, center=d)``, formulated for conditioning
        (:func:`_mve_scaled_data`): unit-norm rows, translated to the Chebyshev centre ``x0`` and scaled by
        the Chebyshev radius ``r`` (``x = x0 + r y``), so that the scaled set contains the unit ball and
        touches it. The log-det objective is CVXPY's ``log_det``; the problem is built once per (padded) row
        count and dimension with CVXPY Parameters and re-used (:func:`_mve_problem`), and solved through
        :func:`gcsbridge._lp.solve_cvxpy` and its fallback chain (other Clarabel settings, then SCS / ECOS).
        The solution is checked: the ellipsoid must lie in the set to ``1e-6 r``.

        Parameters
        ----------
        solver : str
            First CVXPY solver tried (default Clarabel).
        solver_options : mapping, optional
            Its ``solve`` keywords (the fallback steps use their own).

        Raises
        ------
        EmptySetError, UnboundedSetError
            If the set is empty, unbounded or has no interior (radius 0).
        SolverFailedError
            If no solver of the chain answers (names the size, row-norm ratio and Chebyshev radius).
        """
        x0, r = self.chebyshev_center()
        if not self.is_bounded():
            raise UnboundedSetError("max_volume_inscribed_ellipsoid: the polyhedron is unbounded")
        if r <= 1e-12:
            raise EmptySetError(
                f"max_volume_inscribed_ellipsoid: the polyhedron has no interior (Chebyshev radius {r:g})"
            )
        n = self.ambient_dimension
        An, bs = _mve_scaled_data(self, x0, r)
        m = An.shape[0]
        prob, (A_par, b_par), (C, d) = _mve_problem(_mve_pad(m), n)
        A_val = np.zeros(A_par.shape)
        b_val = np.ones(b_par.shape[0])  # padding rows 0 y <= 1
        A_val[:m] = An
        b_val[:m] = bs
        A_par.value, b_par.value = A_val, b_val
        what = "max_volume_inscribed_ellipsoid"
        ratio = row_norm_ratio(self._A)

        def check():  # a usable answer: C positive definite, the ellipsoid inside the set up to 1e-4 r
            return _mve_answer_problem(C.value, d.value, An, bs)

        sol = solve_cvxpy(prob, solver=solver, solver_options=solver_options, what=what, check=check,
                          shape=(self.num_faces, n), row_norm_ratio=ratio, chebyshev_radius=r)
        if sol.status not in ("optimal", "optimal_inaccurate"):
            raise SolverFailedError(  # pragma: no cover - the set has interior and is bounded
                f"{what}: {sol.solver} reported the program {sol.status} on a bounded "
                f"{self.num_faces}x{n} set with interior (row-norm ratio {ratio:.3g}, Chebyshev radius "
                f"{r:.3g})",
                what=what,
                shape=(self.num_faces, n),
                row_norm_ratio=ratio,
                chebyshev_radius=r,
            )
        Cy, dy = _mve_inside(C.value, d.value, An, bs)
        w, V = np.linalg.eigh(Cy)
        # back to x = x0 + r y: shape r Cy, centre x0 + r dy; A_ell = (r Cy)^{-1}
        A_ell = (V / (r * w)) @ V.T
        return Hyperellipsoid(A_ell, x0 + r * dy)


@dataclasses.dataclass(frozen=True)
class VolumeEstimate:
    """A volume and its standard error (:meth:`HPolyhedron.volume_estimate`).

    Attributes
    ----------
    value : float
        Volume (configuration-space units to the power ``dim``).
    stderr : float
        Standard error of ``value`` (0 when exact).
    exact : bool
        ``True`` for the exact computation (dim <= 3), ``False`` for Monte Carlo.
    num_samples : int
        Monte Carlo samples used (0 when exact).
    """

    value: float
    stderr: float
    exact: bool
    num_samples: int


def as_region_list(regions, caller: str, *, allow_empty: bool = False) -> list["HPolyhedron"]:
    """Validate a sequence of regions of one dimension and return it as a list.

    Raises :class:`InvalidInputError` naming ``caller`` when ``regions`` is a single polytope or not iterable,
    is empty (unless ``allow_empty``), holds something other than an :class:`HPolyhedron`, or mixes dimensions
    (the message names one region of each dimension).
    """
    if isinstance(regions, HPolyhedron):
        raise InvalidInputError(
            f"{caller}: regions must be a sequence of HPolyhedron, got a single HPolyhedron"
        )
    try:
        regions = list(regions)
    except TypeError as exc:
        raise InvalidInputError(
            f"{caller}: regions must be a sequence of HPolyhedron, got {type(regions)!r}"
        ) from exc
    if not regions and not allow_empty:
        raise InvalidInputError(f"{caller}: regions is empty (need at least one region)")
    for k, R in enumerate(regions):
        if not isinstance(R, HPolyhedron):
            raise InvalidInputError(f"{caller}: regions[{k}] is a {type(R).__name__}, not an HPolyhedron")
    dims = sorted({R.ambient_dimension for R in regions})
    if len(dims) > 1:
        first = {d: next(k for k, R in enumerate(regions) if R.ambient_dimension == d) for d in dims}
        desc = ", ".join(f"dim {d} (e.g. regions[{k}])" for d, k in first.items())
        raise InvalidInputError(f"{caller}: regions of mixed dimension: {desc}")
    return regions


def _hit_and_run_chains(
    A: np.ndarray, b: np.ndarray, x0: np.ndarray, n: int, mixing_steps: int, gen: np.random.Generator
) -> np.ndarray:
    """Kernel of :meth:`HPolyhedron.hit_and_run`: ``n`` independent chains of ``mixing_steps`` steps from
    ``x0``.

    Four things make it fast (it is the hot path of IRIS-ZO, about three quarters of a default-fidelity
    region's CPU time; ``docs/reproduction.md``): the slack ``S = b - A x`` is updated incrementally
    (``S -= theta A u``) instead of recomputed; both chord ends come from one division ``W = (A u) / S``
    (``theta_max = 1 / max W`` over the rows, ``theta_min = 1 / min W``); chains run in cache-sized chunks;
    and a chunk's random numbers are drawn before its steps run (they do not depend on the chains), so the
    step loop makes no generator calls. Randomness per chunk and step, in this order: ``U ~ N(0, I)`` of
    shape ``(m, dim)``, then ``m`` uniforms (the order of the step-by-step draws of earlier versions, so the
    samples are bit-identical to theirs; after an UnboundedSetError the generator has advanced further).
    """
    dim = A.shape[1]
    s0 = b - A @ x0
    At = np.ascontiguousarray(A.T)
    chunk = int(np.clip(2**16 // max(A.shape[0], 1), 64, 2048))
    out = np.empty((n, dim))
    for i0 in range(0, n, chunk):
        m = min(chunk, n - i0)
        U_all = np.empty((mixing_steps, m, dim))
        u_all = np.empty((mixing_steps, m))
        for t in range(mixing_steps):  # the chunk's randomness, in the step-by-step order
            gen.standard_normal(out=U_all[t])
            gen.random(out=u_all[t])
        X = np.repeat(x0[None, :], m, axis=0)
        S = np.repeat(s0[None, :], m, axis=0)
        AU = np.empty_like(S)
        W = np.empty_like(S)
        for U, u in zip(U_all, u_all):
            np.matmul(U, At, out=AU)
            if S.min() < 1e-300:  # rarely true; the clamp then changes S exactly as an unconditional one
                np.maximum(S, 1e-300, out=S)
            np.divide(AU, S, out=W)
            w_max = W.max(axis=1)
            w_min = W.min(axis=1)
            if not (w_max.min() > 0 and w_min.max() < 0):  # also False on NaN
                raise UnboundedSetError(
                    "hit_and_run: the polyhedron is unbounded (a chord has infinite length)"
                )
            t_min = 1.0 / w_min
            theta = (t_min + (1.0 / w_max - t_min) * u)[:, None]
            X += theta * U
            np.multiply(AU, theta, out=AU)
            S -= AU
        out[i0 : i0 + m] = X
    return out


def _ellipsoid_frame(E: "Hyperellipsoid") -> tuple[np.ndarray, np.ndarray]:
    """``(C, d)`` with ``E = {C u + d : ||u|| <= 1}``: ``C = A^{-1}`` (the square root of ``(A^T A)^{-1}``
    when ``A`` has more rows than columns), ``d`` the centre."""
    A = E.A
    if A.shape[0] == A.shape[1]:
        C = np.linalg.inv(A)
    else:
        w, V = np.linalg.eigh(E.metric)
        C = (V / np.sqrt(w)) @ V.T
    return C, np.array(E.center, dtype=float)


def _hit_and_run_single_chain(
    A: np.ndarray, b: np.ndarray, x0: np.ndarray, n: int, mixing_steps: int, gen: np.random.Generator
) -> np.ndarray:
    """Drake's ``UniformSample`` loop: ONE chain from ``x0``; sample ``j`` is ``mixing_steps`` steps after
    ``j - 1``.

    The steps are inherently sequential (each chord depends on the last point), so this is a Python loop over
    the ``n * mixing_steps`` steps; directions, ``A v`` and the uniforms are drawn in blocks, and the slack
    ``b - A x`` is updated incrementally as in :func:`_hit_and_run_chains`. Randomness per block of steps:
    directions of shape ``(k, dim)``, then ``k`` uniforms.
    """
    dim = A.shape[1]
    x = np.array(x0, dtype=float)
    s = b - A @ x
    out = np.empty((n, dim))
    total = n * mixing_steps
    block = 4096
    t = 0
    while t < total:
        k = min(block, total - t)
        V = gen.standard_normal((k, dim))
        AV = V @ A.T
        u = gen.random(k)  # the uniforms of the k steps
        for j in range(k):
            av = AV[j]
            w = av / np.maximum(s, 1e-300)
            w_max = w.max()
            w_min = w.min()
            if not (w_max > 0 and w_min < 0):
                raise UnboundedSetError(
                    "hit_and_run: the polyhedron is unbounded (a chord has infinite length)")
            t_min = 1.0 / w_min
            theta = t_min + (1.0 / w_max - t_min) * u[j]
            x += theta * V[j]
            s -= theta * av
            if (t + j + 1) % mixing_steps == 0:
                out[(t + j + 1) // mixing_steps - 1] = x
        t += k
    return out


def _mve_scaled_data(P: "HPolyhedron", x0: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the MVE program in scaled coordinates ``y = (x - x0) / r``:
    ``â_i^T y <= (b̂_i - â_i^T x0) / r``.

    ``(â_i, b̂_i)`` are the unit-normal rows (all-zero rows, ``0 <= b_i``, dropped: they constrain nothing on
    a non-empty set). With ``x0, r`` the Chebyshev centre and radius every right-hand side is ``>= 1`` (the
    unit ball is inside) and at least one is ``1``: the data are O(1) whatever the scale and offset of the
    set.
    """
    An, bn = P.unit_rows()
    keep = np.linalg.norm(An, axis=1) > 0
    An = An[keep]
    return np.ascontiguousarray(An), (bn[keep] - An @ x0) / r


def _mve_answer_problem(C, d, A, b, tol: float = 1e-4):
    """``None`` if ``{C u + d : ||u|| <= 1}`` (``C`` symmetrized) is a usable MVE answer for ``A y <= b``,
    else why.

    Usable: ``C`` positive definite and ``max_i ||C a_i|| + a_i^T d - b_i <= tol`` (scaled units, where the
    set contains the unit ball), so that :func:`_mve_inside` loses at most a factor ``(1 - tol)^n`` of volume.
    """
    if C is None or d is None or not (np.all(np.isfinite(C)) and np.all(np.isfinite(d))):
        return "no finite solution"
    Cs = 0.5 * (C + C.T)
    w = np.linalg.eigvalsh(Cs)
    if w[0] <= 1e-12 * max(w[-1], 1.0):
        return f"singular shape matrix (eigenvalues {w[0]:.3g} .. {w[-1]:.3g})"
    viol = float(np.max(np.linalg.norm(A @ Cs, axis=1) + A @ d - b))
    if viol > tol:
        return f"ellipsoid leaves the set by {viol:.3g} (Chebyshev-radius units)"
    return None


def _mve_inside(C, d, A, b):
    """Symmetrize ``C`` and shrink it about ``d`` just enough that ``||C a_i|| + a_i^T d <= b_i`` holds
    exactly.

    Solvers satisfy the constraints to their tolerance (~1e-8 Clarabel, ~1e-5 SCS); the factor
    ``t = min(1, min_i (b_i - a_i^T d) / ||C a_i||)`` makes the returned ellipsoid a subset of the polytope.
    """
    Cs = 0.5 * (C + C.T)
    d = np.asarray(d, dtype=float)
    reach = np.linalg.norm(A @ Cs, axis=1)
    room = b - A @ d
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(reach > 0, room / reach, np.inf)
    t = float(min(1.0, np.min(t)))
    return Cs * t, d


def _mve_pad(m: int) -> int:
    """Padded row count of the cached MVE problem: multiples of 8 up to 64, of 32 up to 256, then of 128."""
    if m <= 64:
        return max(8, -(-m // 8) * 8)
    if m <= 256:
        return -(-m // 32) * 32
    return -(-m // 128) * 128


_mve_cache = thread_cache()


def _mve_problem(m: int, n: int):
    """The parametrized (DPP) MVE program ``max log det C  s.t.  ||C a_i|| + a_i^T d <= b_i`` for ``m`` rows.

    ``A`` and ``b`` are CVXPY Parameters, so CVXPY compiles the problem once per ``(m, n)`` and a later solve
    only loads the new data (no recompilation). Rows are padded with ``0 y <= 1`` (:func:`_mve_pad`). The
    cache is per thread (Parameters are mutable) and holds at most 32 shapes.
    """
    import cvxpy as cp

    cache = getattr(_mve_cache, "problems", None)
    if cache is None:
        cache = _mve_cache.problems = {}
    hit = cache.get((m, n))
    if hit is None:
        A = cp.Parameter((m, n))
        b = cp.Parameter(m)
        C = cp.Variable((n, n), PSD=True)
        d = cp.Variable(n)
        prob = cp.Problem(cp.Maximize(cp.log_det(C)), [cp.norm(A @ C, 2, axis=1) + A @ d <= b])
        hit = (prob, (A, b), (C, d))
        if len(cache) >= 32:
            cache.pop(next(iter(cache)))
        cache[(m, n)] = hit
    return hit


def _bounding_box_lps(A: np.ndarray, b: np.ndarray, solver: str):
    """``2 n`` LPs min/max e_k^T x over ``{A x <= b}``; typed errors for empty or unbounded sets.

    Uses :func:`gcsbridge._lp.box_lps`: with ``solver="highs"`` one HiGHS model, only the cost changed.
    """
    lo, hi, X, _ = box_lps(A, b, solver=solver)
    return lo, hi, X


class Hyperellipsoid:
    """The ellipsoid ``{x : ||A (x - center)||_2 <= 1}`` (Drake's convention).

    Parameters
    ----------
    A : array_like, shape (k, n)
        Finite matrix with ``k >= n`` and full column rank (a bounded ellipsoid).
    center : array_like, shape (n,)

    Examples
    --------
    >>> E = Hyperellipsoid.from_ball([0.0, 0.0], 2.0)
    >>> round(E.volume(), 6)  # pi r^2
    12.566371
    """

    __slots__ = ("_A", "_center")

    def __init__(self, A, center) -> None:
        A = np.asarray(A, dtype=float)
        center = np.asarray(center, dtype=float)
        if A.ndim != 2:
            raise InvalidInputError(f"Hyperellipsoid: A must be 2-D, got shape {A.shape}")
        if center.ndim != 1 or center.shape[0] != A.shape[1]:
            raise InvalidInputError(
                f"Hyperellipsoid: center must have shape ({A.shape[1]},) to match A {A.shape}, "
                f"got {center.shape}"
            )
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(center))):
            raise InvalidInputError("Hyperellipsoid: A or center contains NaN or inf")
        if A.shape[0] < A.shape[1] or np.linalg.matrix_rank(A) < A.shape[1]:
            raise UnboundedSetError(
                f"Hyperellipsoid: A {A.shape} must have full column rank {A.shape[1]} (else the set is "
                "unbounded)"
            )
        self._A = _readonly(A)
        self._center = _readonly(center)

    @classmethod
    def from_ball(cls, center, radius: float) -> "Hyperellipsoid":
        """The Euclidean ball of ``radius`` around ``center`` (``A = I / radius``; Drake's
        MakeHypersphere)."""
        center = as_config(center, name="center")
        radius = check_scalar(
            radius, "Hyperellipsoid.from_ball: radius", float, min_val=0.0, include_min=False
        )
        return cls(np.eye(center.shape[0]) / radius, center)

    @property
    def A(self) -> np.ndarray:
        return self._A

    @property
    def center(self) -> np.ndarray:
        return self._center

    @property
    def ambient_dimension(self) -> int:
        return int(self._A.shape[1])

    dim = ambient_dimension

    @property
    def metric(self) -> np.ndarray:
        """``A^T A``: ``x`` is inside iff ``(x - c)^T A^T A (x - c) <= 1``."""
        return self._A.T @ self._A

    def __repr__(self) -> str:
        return f"Hyperellipsoid(dim={self.ambient_dimension}, log_volume={self.log_volume():.4g})"

    def __getstate__(self):
        return {"A": self._A, "center": self._center}

    def __setstate__(self, state) -> None:
        self._A = _readonly(state["A"])
        self._center = _readonly(state["center"])

    def contains(self, Q, tol: float = 1e-9):
        """``||A (q - c)|| <= 1 + tol`` for one configuration ``(n,)`` or a batch ``(k, n)``."""
        Q = np.asarray(Q, dtype=float)
        n = self.ambient_dimension
        if Q.ndim == 1:
            as_config(Q, dim=n, name="q")
            return bool(np.linalg.norm(self._A @ (Q - self._center)) <= 1.0 + tol)
        as_configs(Q, dim=n, name="Q")
        return np.linalg.norm((Q - self._center) @ self._A.T, axis=1) <= 1.0 + tol

    def log_volume(self) -> float:
        """``log V_ball(n) - log |det A|`` (for square ``A``; otherwise via ``det(A^T A)^{1/2}``)."""
        n = self.ambient_dimension
        if self._A.shape[0] == n:
            sign, logdet = np.linalg.slogdet(self._A)
        else:
            sign, logdet2 = np.linalg.slogdet(self.metric)
            logdet = 0.5 * logdet2
        if sign == 0:
            return math.inf
        return unit_ball_log_volume(n) - float(logdet)

    def volume(self) -> float:
        """``V_ball(n) / |det A|``."""
        return float(math.exp(self.log_volume()))
