"""Toy worlds, initial maps and test inflators for the bridging tests (importable by spawned worker
processes).

* :func:`random_box_world` -- a point robot in ``[0, 1]^dim`` among random axis-aligned boxes, and
  collision-free seeds (the free set is known exactly).
* :func:`small_free_boxes` -- an initial map: one small box around each seed, inscribed in the seed's
  clearance ball, so every initial region is exactly collision-free.
* :class:`TinyInflator` (never bridges anything), :class:`FailingInflator` (raises),
  :class:`CollidingInflator` (reports every seed in collision), :class:`RandomBoxInflator` (a box whose size
  comes from the task's stream, to test determinism and bookkeeping), :class:`RefusingInflator` (refuses
  every seed with an input error, like IRIS-ZO's margin check).
"""

from __future__ import annotations

import numpy as np

from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.errors import InCollisionError
from gcsbridge.iris.base import InflationResult
from gcsbridge.sets import HPolyhedron


def random_box_world(rng: np.random.Generator, dim: int, num_boxes: int, num_seeds: int, *,
                     max_half: float = 0.15, resolution: float = 0.01):
    """``PointWorld`` in ``[0, 1]^dim`` with ``num_boxes`` random boxes, plus ``num_seeds`` free seeds
    (clearance >= 0.03)."""
    boxes = []
    for _ in range(num_boxes):
        c = rng.uniform(0.15, 0.85, dim)
        h = rng.uniform(0.04, max_half, dim)
        boxes.append(Box(c, h))
    world = PointWorld(np.zeros(dim), np.ones(dim), boxes, resolution=resolution)
    seeds = []
    while len(seeds) < num_seeds:
        Q = rng.uniform(0.02, 0.98, (64, dim))
        d = world.distance_to_obstacles(Q)
        for q, dq in zip(Q, d):
            if dq >= 0.03 and len(seeds) < num_seeds:
                seeds.append(q)
    return world, np.array(seeds)


def small_free_boxes(world: PointWorld, seeds: np.ndarray, *, max_half: float = 0.06) -> list[HPolyhedron]:
    """A cube around each seed inscribed in its clearance ball (so it is exactly free), clipped to the world
    box."""
    d = world.distance_to_obstacles(seeds)
    n = seeds.shape[1]
    out = []
    for s, ds in zip(seeds, d):
        h = min(max_half, 0.9 * ds / np.sqrt(n))
        lo = np.maximum(s - h, world.lower)
        hi = np.minimum(s + h, world.upper)
        out.append(HPolyhedron.from_box(lo, hi))
    return out


class TinyInflator:
    """Returns a cube of half-width ``h`` around the seed: regions too small to ever chain two far regions."""

    name = "tiny"

    def __init__(self, h: float = 1e-3) -> None:
        self.h = h

    def inflate(self, seed, domain, *, rng=None):
        s = np.asarray(seed, float)
        return InflationResult(HPolyhedron.from_box(s - self.h, s + self.h), s, certificate="tiny",
                               generator=self.name)


class FailingInflator:
    """Raises ``RuntimeError`` on the ``fail_at``-th call (0-based, counted per process)."""

    name = "failing"

    def __init__(self, fail_at: int = 0) -> None:
        self.fail_at = fail_at
        self.calls = 0

    def inflate(self, seed, domain, *, rng=None):
        k = self.calls
        self.calls += 1
        if k >= self.fail_at:
            raise RuntimeError("boom: deliberate failure in the test inflator")
        s = np.asarray(seed, float)
        return HPolyhedron.from_box(s - 1e-3, s + 1e-3)


class CollidingInflator:
    """Reports every seed in collision (``InCollisionError``)."""

    name = "colliding"

    def inflate(self, seed, domain, *, rng=None):
        raise InCollisionError("the test inflator says every seed collides")


class RandomBoxInflator:
    """A cube around the seed with a half-width drawn from ``rng`` in ``[lo, hi]`` (collision is ignored).

    Used where only determinism or bookkeeping is tested, in an obstacle-free world.
    """

    name = "random_box"

    def __init__(self, lo: float = 0.17, hi: float = 0.25) -> None:
        self.lo, self.hi = lo, hi

    def inflate(self, seed, domain, *, rng=None):
        s = np.asarray(seed, float)
        h = float(np.random.default_rng(rng).uniform(self.lo, self.hi))
        box = HPolyhedron.from_box(s - h, s + h).intersection(domain)
        return InflationResult(box, s, certificate=("random_box", h), generator=self.name)


class RefusingInflator:
    """Raises a plain ``InvalidInputError`` about the seed (like IRIS-ZO's margin check) for every seed."""

    name = "refusing"

    def inflate(self, seed, domain, *, rng=None):
        from gcsbridge.errors import InvalidInputError

        raise InvalidInputError("the centre is within configuration_space_margin of an obstacle")
