"""Bézier-curve algebra used by GCS trajectory optimization (Marcucci et al. 2023, Sec. 5.1).

A segment of order ``N`` is ``r(s) = sum_{k=0..N} B_{k,N}(s) p_k`` for ``s in [0, 1]`` with Bernstein
polynomials ``B_{k,N}(s) = C(N, k) s^k (1 - s)^(N - k)``; the trajectory piece is ``q(t) = r((t - t0) / h)``.
Two facts carry the whole formulation:

* convex hull: ``r(s)`` lies in the convex hull of ``p_0..p_N`` so control points in a convex region keep the
  whole piece in it;
* derivatives: ``r'(s)`` is a Bézier curve of order ``N - 1`` with control points ``N (p_{k+1} - p_k)``, hence
  ``q'(t) = r'(s) / h``.

Every function here is pure numpy and batched over evaluation points.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.special import comb

from .._validation import check_scalar
from ..errors import InvalidInputError

__all__ = [
    "bernstein_basis",
    "bezier_value",
    "derivative_control_points",
    "difference_matrix",
    "derivative_matrix",
]


def bernstein_basis(order: int, s) -> np.ndarray:
    """Bernstein basis ``B_{k,N}(s)`` for every ``s`` (batched).

    Parameters
    ----------
    order : int
        Curve order ``N >= 0``.
    s : array_like, shape (m,)
        Normalized times in ``[0, 1]`` (values outside are extrapolated).

    Returns
    -------
    numpy.ndarray, shape (m, N + 1)
        ``B[i, k] = C(N, k) s_i^k (1 - s_i)^(N - k)``; each row sums to 1.
    """
    N = check_scalar(order, "bernstein_basis: order", int, min_val=0)
    s = np.atleast_1d(np.asarray(s, dtype=float))
    k = np.arange(N + 1)
    coeff = comb(N, k)
    return coeff[None, :] * s[:, None] ** k[None, :] * (1.0 - s[:, None]) ** (N - k)[None, :]


def bezier_value(control_points, s) -> np.ndarray:
    """Evaluate ``r(s) = sum_k B_{k,N}(s) p_k``.

    Parameters
    ----------
    control_points : array_like, shape (N + 1, n)
        Control points ``p_0..p_N`` as rows.
    s : array_like, shape (m,)

    Returns
    -------
    numpy.ndarray, shape (m, n)
    """
    P = np.asarray(control_points, dtype=float)
    if P.ndim != 2:
        raise InvalidInputError(f"bezier_value: control_points must have shape (N+1, n), got {P.shape}")
    return bernstein_basis(P.shape[0] - 1, s) @ P


def derivative_control_points(control_points, order: int = 1) -> np.ndarray:
    """Control points of ``d^order r / ds^order``: repeated ``N (p_{k+1} - p_k)``.

    Parameters
    ----------
    control_points : array_like, shape (..., N + 1, n)
        Control points along the second-to-last axis (a stack of segments is allowed).
    order : int
        Derivative order ``d >= 0``. For ``d > N`` one zero control point is returned.

    Returns
    -------
    numpy.ndarray, shape (..., max(N + 1 - d, 1), n)
    """
    P = np.asarray(control_points, dtype=float)
    for _ in range(check_scalar(order, "derivative_control_points: order", int, min_val=0)):
        N = P.shape[-2] - 1
        if N == 0:
            return np.zeros_like(P)
        P = N * np.diff(P, axis=-2)
    return P


def difference_matrix(order: int, dim: int) -> sp.csr_matrix:
    """Sparse ``(N n) x ((N + 1) n)`` matrix mapping ``vec(p_0..p_N)`` to
    ``vec(p_1 - p_0, ..., p_N - p_{N-1})``.

    The vector layout is control-point-major: entries ``k n .. (k + 1) n - 1`` are ``p_k``. Used for the
    path-length cost ``sum_k ||p_{k+1} - p_k||`` (Drake's ``AddPathLengthCost``), the energy cost and the
    velocity bounds.
    """
    N = int(order)
    if N < 1:
        return sp.csr_matrix((0, (N + 1) * dim))
    D1 = sp.diags([-np.ones(N), np.ones(N)], [0, 1], shape=(N, N + 1))
    return sp.kron(D1, sp.identity(dim), format="csr")


def derivative_matrix(order: int, dim: int, derivative: int) -> sp.csr_matrix:
    """Sparse matrix ``M_d`` with ``vec(derivative control points of r^(d)) = M_d vec(p_0..p_N)``.

    Shape ``((N + 1 - d) n) x ((N + 1) n)`` (Drake's ``AsLinearInControlPoints(d)``, in our layout). ``d = 0``
    is the identity.
    """
    N = int(order)
    d = int(derivative)
    if d < 0 or d > N:
        raise InvalidInputError(f"derivative_matrix: need 0 <= derivative <= order, got {d} for order {N}")
    M = sp.identity(N + 1, format="csr")
    for j in range(d):
        m = N - j  # current order
        D1 = sp.diags([-np.ones(m), np.ones(m)], [0, 1], shape=(m, m + 1))
        M = (m * D1) @ M
    return sp.kron(M, sp.identity(dim), format="csr")
