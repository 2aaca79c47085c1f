"""Piecewise Bézier trajectories: the output of GCS trajectory optimization.

Segment ``j`` covers ``[t_j, t_j + h_j]`` and is ``q(t) = r_j((t - t_j) / h_j)`` with ``r_j`` a Bézier curve
of order ``N`` (:mod:`gcsbridge.gcs.bezier`). Segments are stored as one array of control points of shape
``(num_segments, N + 1, dim)`` so that evaluation over many times is one batched numpy operation.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .._validation import check_scalar
from ..collision.base import CollisionChecker
from ..errors import InvalidInputError
from .bezier import bernstein_basis, derivative_control_points

__all__ = ["Trajectory"]

# Gauss-Legendre nodes on [0, 1] for the numerical arc length (composite rule, 8 panels x 8 nodes per
# segment).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_PANELS = 8


class Trajectory:
    """A piecewise Bézier curve ``q : [start_time, end_time] -> R^dim``.

    Parameters
    ----------
    control_points : array_like, shape (num_segments, N + 1, dim)
        Control points of every segment (all segments share the order ``N``).
    durations : array_like, shape (num_segments,)
        Segment durations ``h_j > 0`` in seconds.
    start_time : float
        Time of the first point (s).
    region_sequence : sequence of int, optional
        Index of the region that contains each segment (as passed to the optimizer).

    Examples
    --------
    >>> traj = Trajectory([[[0.0, 0.0], [1.0, 0.0]]], [2.0])
    >>> traj.value([0.0, 1.0, 2.0]).tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]
    >>> round(traj.path_length(), 6)
    1.0
    """

    __slots__ = ("_P", "_h", "_t0", "_breaks", "_regions")

    def __init__(self, control_points, durations, start_time: float = 0.0,
                 region_sequence: Sequence[int] | None = None):
        P = np.array(control_points, dtype=float)
        h = np.atleast_1d(np.array(durations, dtype=float))
        if P.ndim != 3 or P.shape[0] < 1 or P.shape[1] < 1:
            raise InvalidInputError(
                "Trajectory: control_points must have shape (num_segments >= 1, N + 1 >= 1, dim), "
                f"got {P.shape}"
            )
        if h.shape != (P.shape[0],):
            raise InvalidInputError(f"Trajectory: durations must have shape ({P.shape[0]},), got {h.shape}")
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(h))):
            raise InvalidInputError("Trajectory: control points or durations contain NaN or inf")
        if np.any(h < 0):
            raise InvalidInputError(f"Trajectory: durations must be >= 0, got {h.tolist()}")
        if not np.isfinite(start_time):
            raise InvalidInputError(f"Trajectory: start_time must be finite, got {start_time!r}")
        P.setflags(write=False)
        h.setflags(write=False)
        self._P = P
        self._h = h
        self._t0 = float(start_time)
        self._breaks = self._t0 + np.concatenate([[0.0], np.cumsum(h)])
        if region_sequence is not None:
            region_sequence = tuple(int(r) for r in region_sequence)
            if len(region_sequence) != P.shape[0]:
                raise InvalidInputError(
                    f"Trajectory: region_sequence has {len(region_sequence)} entries for {P.shape[0]} "
                    "segments"
                )
        self._regions = region_sequence

    # ------------------------------------------------------------------ properties
    @property
    def control_points(self) -> np.ndarray:
        """Read-only array ``(num_segments, N + 1, dim)``."""
        return self._P

    @property
    def durations(self) -> np.ndarray:
        """Segment durations ``h_j`` (s), read-only ``(num_segments,)``."""
        return self._h

    @property
    def breaks(self) -> np.ndarray:
        """Segment boundary times ``(num_segments + 1,)``."""
        return self._breaks.copy()

    @property
    def order(self) -> int:
        """Bézier order ``N`` of every segment."""
        return int(self._P.shape[1] - 1)

    @property
    def dim(self) -> int:
        return int(self._P.shape[2])

    @property
    def num_segments(self) -> int:
        return int(self._P.shape[0])

    @property
    def start_time(self) -> float:
        return float(self._breaks[0])

    @property
    def end_time(self) -> float:
        return float(self._breaks[-1])

    @property
    def duration(self) -> float:
        """``T = sum_j h_j`` (s)."""
        return float(self._breaks[-1] - self._breaks[0])

    @property
    def region_sequence(self) -> tuple[int, ...] | None:
        """Region index of every segment, when known."""
        return self._regions

    def __repr__(self) -> str:
        return (
            f"Trajectory(dim={self.dim}, order={self.order}, segments={self.num_segments}, "
            f"t=[{self.start_time:.4g}, {self.end_time:.4g}])"
        )

    # ------------------------------------------------------------------ evaluation
    def _locate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and normalized time ``s in [0, 1]`` of each time (clamped to the time span)."""
        t = np.clip(t, self._breaks[0], self._breaks[-1])
        idx = np.searchsorted(self._breaks, t, side="right") - 1
        idx = np.clip(idx, 0, self.num_segments - 1)
        h = self._h[idx]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(h > 0, (t - self._breaks[idx]) / np.where(h > 0, h, 1.0), 0.0)
        return idx, np.clip(s, 0.0, 1.0)

    def value(self, t):
        """``q(t)``; times outside ``[start_time, end_time]`` are clamped.

        Parameters
        ----------
        t : float or array_like, shape (m,)

        Returns
        -------
        numpy.ndarray, shape (dim,) for a scalar ``t``, else (m, dim)
        """
        t_arr = np.asarray(t, dtype=float)
        scalar = t_arr.ndim == 0
        t_arr = np.atleast_1d(t_arr)
        if not np.all(np.isfinite(t_arr)):
            raise InvalidInputError("Trajectory.value: t contains NaN or inf")
        idx, s = self._locate(t_arr)
        B = bernstein_basis(self.order, s)  # (m, N + 1)
        Q = np.einsum("mk,mkd->md", B, self._P[idx])
        return Q[0] if scalar else Q

    __call__ = value

    def derivative(self, order: int = 1) -> "Trajectory":
        """The trajectory ``d^order q / dt^order`` (piecewise Bézier of order ``N - order``).

        Segment ``j`` has control points ``(d^order r_j / ds^order) / h_j^order``. Zero-duration segments get
        zero derivative. ``order = 0`` returns ``self``.
        """
        order = check_scalar(order, "Trajectory.derivative: order", int, min_val=0)
        if order == 0:
            return self
        D = derivative_control_points(self._P, int(order))
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(self._h > 0, 1.0 / np.where(self._h > 0, self._h, 1.0) ** int(order), 0.0)
        return Trajectory(D * scale[:, None, None], self._h, self._t0, self._regions)

    def sample(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Times ``start_time, start_time + dt, ...`` plus ``end_time`` and the configurations there.

        Returns
        -------
        times : numpy.ndarray, shape (m,)
        Q : numpy.ndarray, shape (m, dim)
        """
        check_scalar(dt, "Trajectory.sample: dt", min_val=0.0, include_min=False)
        times = np.arange(self.start_time, self.end_time, float(dt))
        if times.size == 0 or times[-1] < self.end_time:
            times = np.append(times, self.end_time)
        return times, self.value(times)

    def path_length(self) -> float:
        """Arc length ``int ||q'(t)|| dt`` by composite Gauss-Legendre quadrature (8 panels x 8 nodes per
        segment).

        It is at most the control-polygon length ``sum ||p_{k+1} - p_k||`` (the path-length cost).
        """
        if self.order == 0:
            return 0.0
        D = derivative_control_points(self._P, 1)  # (S, N, dim), derivative w.r.t. s
        x = (np.arange(_PANELS)[:, None] + 0.5 * (_GL_X[None, :] + 1.0)).ravel() / _PANELS
        w = np.tile(_GL_W, _PANELS) / (2.0 * _PANELS)
        B = bernstein_basis(self.order - 1, x)  # (q, N)
        speed = np.linalg.norm(np.einsum("qk,skd->sqd", B, D), axis=2)  # (S, q)
        return float(np.sum(speed @ w))

    def control_polygon_length(self) -> float:
        """``sum_j sum_k ||p_{j,k+1} - p_{j,k}||``, the path-length cost term (an upper bound on the arc
        length)."""
        return float(np.sum(np.linalg.norm(np.diff(self._P, axis=1), axis=2)))

    # ------------------------------------------------------------------ checking
    def verification_points(self, step: float) -> np.ndarray:
        """Points along the curve no more than ``step`` apart (Euclidean, consecutive), endpoints included.

        Segment ``j`` is sampled uniformly in ``s`` with ``ceil(N max_k ||p_{k+1} - p_k|| / step) + 1``
        points: the speed ``||r'(s)||`` is at most ``N max_k ||p_{k+1} - p_k||``, so consecutive points are at
        most ``step`` apart.
        """
        return self.verification_samples(step)[1]

    def verification_samples(self, step: float) -> tuple[np.ndarray, np.ndarray]:
        """Times and points of :meth:`verification_points` (the same points, in order).

        Returns
        -------
        times : numpy.ndarray, shape (m,)
            Non-decreasing; a segment boundary time appears twice (end of one segment, start of the next).
        Q : numpy.ndarray, shape (m, dim)
        """
        check_scalar(step, "Trajectory.verification_points: step", min_val=0.0, include_min=False)
        if self.order == 0:
            return self._breaks[:-1].copy(), self._P[:, 0, :].copy()
        vmax = self.order * np.max(np.linalg.norm(np.diff(self._P, axis=1), axis=2), axis=1)  # (S,)
        counts = np.ceil(vmax / step).astype(int) + 1
        seg = np.repeat(np.arange(self.num_segments), counts)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        local = np.arange(seg.size) - np.repeat(starts, counts)
        s = local / np.maximum(np.repeat(counts, counts) - 1, 1)
        B = bernstein_basis(self.order, s)
        times = self._breaks[seg] + s * self._h[seg]
        return times, np.einsum("mk,mkd->md", B, self._P[seg])

    def verify(self, checker: CollisionChecker, step: float | None = None) -> float:
        """Fraction of sampled configurations that are in collision.

        IRIS regions are only probabilistically collision-free (the paper, Sec. II), so a trajectory inside
        the regions may still touch obstacles; this measures how much.

        Parameters
        ----------
        checker : CollisionChecker
            Anything with ``are_free(Q) -> bool[n]`` (and ``resolution`` when ``step`` is None).
        step : float, optional
            Maximum distance between consecutive checked configurations (default ``checker.resolution``).

        Returns
        -------
        float
            In ``[0, 1]``; ``0.0`` means every checked configuration is free.
        """
        if step is None:
            step = float(getattr(checker, "resolution"))
        Q = self.verification_points(step)
        free = np.asarray(checker.are_free(Q), dtype=bool)
        return float(1.0 - np.mean(free))

    # ------------------------------------------------------------------ composition
    def restrict(self, t0: float, t1: float) -> "Trajectory":
        """The same curve on ``[t0, t1]`` only (de Casteljau subdivision of the segments it overlaps).

        The result starts at time ``t0``; its segments are the parts of this trajectory's segments inside
        ``[t0, t1]`` (same order, same region indices), so ``restrict(t0, t1).value(t) == value(t)`` there.
        """
        t0, t1 = float(t0), float(t1)
        if not (np.isfinite(t0) and np.isfinite(t1)) or t1 < t0:
            raise InvalidInputError(f"Trajectory.restrict: need finite t0 <= t1, got {t0!r}, {t1!r}")
        t0 = min(max(t0, self.start_time), self.end_time)
        t1 = min(max(t1, self.start_time), self.end_time)
        j0 = int(np.clip(np.searchsorted(self._breaks, t0, side="right") - 1, 0, self.num_segments - 1))
        j1 = int(np.clip(np.searchsorted(self._breaks, t1, side="left") - 1, j0, self.num_segments - 1))
        P, h, regs = [], [], []
        for j in range(j0, j1 + 1):
            a, b = self._breaks[j], self._breaks[j + 1]
            lo, hi = max(a, t0), min(b, t1)
            if hi < lo or (hi == lo and j0 != j1):
                continue
            hj = self._h[j]
            s0 = (lo - a) / hj if hj > 0 else 0.0
            s1 = (hi - a) / hj if hj > 0 else 1.0
            P.append(_bezier_piece(self._P[j], s0, s1))
            h.append(hi - lo)
            regs.append(None if self._regions is None else self._regions[j])
        if not P:  # t0 == t1 at a breakpoint
            q = self.value(t0)
            P, h, regs = [np.repeat(q[None], self.order + 1, axis=0)], [0.0], [None if self._regions is None
                                                                            else self._regions[j0]]
        return Trajectory(np.array(P), np.array(h), t0, None if self._regions is None else regs)

    @staticmethod
    def from_polyline(points, order: int, velocity_limits=None, start_time: float = 0.0,
                      min_duration: float = 1e-6) -> "Trajectory":
        """Straight segments through ``points`` as Bézier segments of ``order`` (control points evenly
        spaced).

        Segment ``k`` takes ``max_i |Δq_i| / v_i`` seconds with ``velocity_limits`` ``v`` (shape ``(dim,)``,
        positive), else ``||Δq||`` (unit speed); at least ``min_duration``. Its velocity is constant, so it
        meets the same velocity bounds.
        """
        path = np.asarray(points, dtype=float)
        if path.ndim != 2 or path.shape[0] < 2:
            raise InvalidInputError(
                f"Trajectory.from_polyline: points must have shape (k >= 2, dim), got {path.shape}")
        order = check_scalar(order, "Trajectory.from_polyline: order", int, min_val=1)
        D = np.diff(path, axis=0)
        if velocity_limits is None:
            h = np.linalg.norm(D, axis=1)
        else:
            v = np.broadcast_to(np.asarray(velocity_limits, dtype=float), (path.shape[1],))
            if not np.all(v > 0):
                raise InvalidInputError("Trajectory.from_polyline: velocity_limits must be positive")
            h = np.max(np.abs(D) / v, axis=1)
        h = np.maximum(h, float(min_duration))
        w = np.arange(int(order) + 1) / int(order)
        P = path[:-1, None, :] + w[None, :, None] * D[:, None, :]
        return Trajectory(P, h, start_time)

    @staticmethod
    def concatenate(trajectories: Sequence["Trajectory"]) -> "Trajectory":
        """Join trajectories end to end in time (each starts when the previous one ends)."""
        trajs = list(trajectories)
        if not trajs:
            raise InvalidInputError("Trajectory.concatenate: need at least one trajectory")
        orders = {t.order for t in trajs}
        dims = {t.dim for t in trajs}
        if len(orders) != 1 or len(dims) != 1:
            raise InvalidInputError(f"Trajectory.concatenate: orders {orders} / dims {dims} differ")
        P = np.concatenate([t.control_points for t in trajs], axis=0)
        h = np.concatenate([t.durations for t in trajs])
        regions = None
        if all(t.region_sequence is not None for t in trajs):
            regions = [r for t in trajs for r in t.region_sequence]  # type: ignore[union-attr]
        return Trajectory(P, h, trajs[0].start_time, regions)


def _bezier_piece(P: np.ndarray, s0: float, s1: float) -> np.ndarray:
    """Control points of the Bézier curve ``P`` restricted to ``[s0, s1]`` (two de Casteljau splits)."""
    def split(C, s):  # -> (left, right) control points at parameter s
        left, right = [C[0]], [C[-1]]
        W = C.copy()
        for _ in range(C.shape[0] - 1):
            W = (1.0 - s) * W[:-1] + s * W[1:]
            left.append(W[0])
            right.append(W[-1])
        return np.array(left), np.array(right[::-1])

    P = np.asarray(P, dtype=float)
    left, _ = split(P, s1)
    if s1 <= 0:
        return np.repeat(P[:1], P.shape[0], axis=0)
    _, piece = split(left, s0 / s1)
    return piece
