"""Oracles for the tests that do not use gcsbridge's own LPs: scipy's HiGHS through
``scipy.optimize.linprog``.

One copy of the Chebyshev-radius LP ``max r  s.t.  a_i^T x + r ||a_i|| <= b_i``, shared by the test files that
check overlaps, obstacle-freeness and emptiness independently of ``gcsbridge.overlap`` / ``gcsbridge._lp``.
"""

from __future__ import annotations

import numpy as np


def _chebyshev_lp(A, b, r_bounds):
    from scipy.optimize import linprog

    A, b = np.asarray(A, float), np.asarray(b, float)
    c = np.zeros(A.shape[1] + 1)
    c[-1] = -1.0
    return linprog(c, A_ub=np.hstack([A, np.linalg.norm(A, axis=1)[:, None]]), b_ub=b,
                   bounds=[(None, None)] * A.shape[1] + [r_bounds], method="highs")


def lp_chebyshev_radius(A, b) -> float:
    """Radius of the largest ball in ``{x : A x <= b}`` (capped at 1e3); ``-1.0`` if the set is empty."""
    out = _chebyshev_lp(A, b, (None, 1e3))
    assert out.status in (0, 2), out.message
    return -1.0 if out.status == 2 else float(out.x[-1])


def lp_signed_margin(A, b) -> float:
    """The Chebyshev LP with ``r`` free in ``[-1e3, 1e3]``: the radius when the set has interior, negative
    when it is empty (how far from feasible), ~0 when it only touches."""
    out = _chebyshev_lp(A, b, (-1e3, 1e3))
    assert out.status == 0, out.message
    return float(out.x[-1])


def lp_overlap_radius(P, Q) -> float:
    """:func:`lp_chebyshev_radius` of ``P ∩ Q`` (two ``HPolyhedron``)."""
    return lp_chebyshev_radius(np.vstack([P.A, Q.A]), np.concatenate([P.b, Q.b]))


def lp_overlap_margin(P, Q) -> float:
    """:func:`lp_signed_margin` of ``P ∩ Q``: > 0 overlap with interior, < 0 disjoint."""
    return lp_signed_margin(np.vstack([P.A, Q.A]), np.concatenate([P.b, Q.b]))
