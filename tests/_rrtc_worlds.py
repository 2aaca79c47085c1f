"""Tiny exact box worlds for the RRT-Connect / LocalRRTC tests (a point robot among closed axis-aligned
boxes).

Independent of ``gcsbridge.collision.toys`` so these tests state their own ground truth: a configuration
collides iff it lies in a closed box, and :meth:`BoxWorld.segment_free_exact` decides exactly (slab method)
whether the whole continuous segment misses every box.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from gcsbridge.collision.base import BatchCollisionChecker


class BoxWorld(BatchCollisionChecker):
    """Point robot in ``[lower, upper]`` among closed boxes ``boxes[i] = (lo_i, hi_i)`` (shape
    ``(m, 2, dim)``)."""

    def __init__(self, lower, upper, boxes=(), resolution: float = 0.01) -> None:
        super().__init__(lower, upper, resolution)
        b = np.asarray(boxes, dtype=float).reshape(-1, 2, self.dim)
        self.box_lo = b[:, 0, :].copy()
        self.box_hi = b[:, 1, :].copy()

    def _are_free(self, Q: np.ndarray) -> np.ndarray:
        if self.box_lo.shape[0] == 0:
            return np.ones(Q.shape[0], dtype=bool)
        inside = np.all((Q[:, None, :] >= self.box_lo[None]) & (Q[:, None, :] <= self.box_hi[None]), axis=2)
        return ~inside.any(axis=1)

    def segment_free_exact(self, a, b, margin: float = 0.0) -> bool:
        """Whether the closed segment ``a -> b`` misses every box grown by ``margin`` (exact slab
        clipping)."""
        a = np.asarray(a, float)
        d = np.asarray(b, float) - a
        for lo, hi in zip(self.box_lo - margin, self.box_hi + margin):
            t0, t1 = 0.0, 1.0
            hit = True
            for l in range(self.dim):
                if abs(d[l]) < 1e-15:
                    if a[l] < lo[l] or a[l] > hi[l]:
                        hit = False
                        break
                    continue
                ta, tb = (lo[l] - a[l]) / d[l], (hi[l] - a[l]) / d[l]
                if ta > tb:
                    ta, tb = tb, ta
                t0, t1 = max(t0, ta), min(t1, tb)
                if t0 > t1:
                    hit = False
                    break
            if hit:
                return False
        return True


@st.composite
def box_worlds(draw, dims=(2, 3), max_boxes: int = 4):
    """``(world, q_start, q_goal)`` in ``[0, 1]^dim`` with free endpoints (rejection on the drawn seed)."""
    dim = draw(st.sampled_from(list(dims)))
    seed = draw(st.integers(0, 2**32 - 1))
    m = draw(st.integers(0, max_boxes))
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0.0, 0.8, size=(m, dim))
    size = rng.uniform(0.05, 0.35, size=(m, dim))
    boxes = np.stack([lo, np.minimum(lo + size, 1.0)], axis=1) if m else np.zeros((0, 2, dim))
    world = BoxWorld(np.zeros(dim), np.ones(dim), boxes, resolution=0.02)
    for _ in range(200):
        q = rng.uniform(0.0, 1.0, size=(2, dim))
        if world._are_free(q).all():
            return world, q[0], q[1]
    world = BoxWorld(np.zeros(dim), np.ones(dim), np.zeros((0, 2, dim)), resolution=0.02)
    return world, rng.uniform(0, 1, dim), rng.uniform(0, 1, dim)


def wall_world(dim: int = 2, gap: bool = False) -> BoxWorld:
    """``[0, 1]^dim`` split by a wall ``x_0 in [0.45, 0.55]``; with ``gap`` the wall stops at
    ``x_1 = 0.8``."""
    lo = np.zeros(dim)
    hi = np.ones(dim)
    wlo = np.full(dim, -0.1)
    whi = np.full(dim, 1.1)
    wlo[0], whi[0] = 0.45, 0.55
    if gap:
        whi[1] = 0.8
    return BoxWorld(lo, hi, [np.stack([wlo, whi])], resolution=0.01)
