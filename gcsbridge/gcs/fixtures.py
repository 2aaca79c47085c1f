"""Region maps with known answers for GCS tests, examples and benchmarks.

* :func:`simple_env_2d`: Drake's ``SimpleEnv2D`` fixture of ``gcs_trajectory_optimization_test.cc`` (twelve
  polygons in ``[0, 5]^2`` that only touch along their boundaries; Drake v1.51.1, BSD-3-Clause). Drake's
  reported optima on it (Clarabel, region path
  0→1→2→3→4→6→9→10→11): 10.9572 for order 1, path length, ``h_min = 1``; 21.7572 for order 3, path length +
  time, ``|v| <= 1`` per axis (:data:`SIMPLE_ENV_2D_REFERENCE`).
* :func:`synthetic_region_chain`: a random branching chain of overlapping polytopes in ``n`` dimensions (a
  stand-in for a 7-D Panda map in benchmarks).
* :func:`random_box_corridor`: a short chain of strongly overlapping boxes, like the regression fixture
  ``gcs_corridor3d_boxes.npz`` (:func:`corridor_3d_boxes`), on which many region paths are optimal (a hard
  case for rounding, ``docs/algorithms/gcs_trajopt.md`` §5).
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from ..errors import InvalidInputError
from ..sets import HPolyhedron
from ..typing import RngLike, as_rng

__all__ = ["simple_env_2d", "SIMPLE_ENV_2D_VERTICES", "SIMPLE_ENV_2D_REFERENCE", "synthetic_region_chain",
           "random_box_corridor", "corridor_3d_boxes", "CORRIDOR_3D_DRAKE_COST"]

# (x coordinates, y coordinates) of each polygon; the region is the convex hull.
SIMPLE_ENV_2D_VERTICES: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] = (
    ((0.4, 0.4, 0.0, 0.0), (0.0, 5.0, 5.0, 0.0)),
    ((0.4, 1.0, 1.0, 0.4), (2.4, 2.4, 2.6, 2.6)),
    ((1.4, 1.4, 1.0, 1.0), (2.2, 4.6, 4.6, 2.2)),
    ((1.4, 2.4, 2.4, 1.4), (2.2, 2.6, 2.8, 2.8)),
    ((2.2, 2.4, 2.4, 2.2), (2.8, 2.8, 4.6, 4.6)),
    ((1.4, 1.0, 1.0, 3.8, 3.8), (2.2, 2.2, 0.0, 0.0, 0.2)),
    ((3.8, 3.8, 1.0, 1.0), (4.6, 5.0, 5.0, 4.6)),
    ((5.0, 5.0, 4.8, 3.8, 3.8), (0.0, 1.2, 1.2, 0.2, 0.0)),
    ((3.4, 4.8, 5.0, 5.0), (2.6, 1.2, 1.2, 2.6)),
    ((3.4, 3.8, 3.8, 3.4), (2.6, 2.6, 4.6, 4.6)),
    ((3.8, 4.4, 4.4, 3.8), (2.8, 2.8, 3.0, 3.0)),
    ((5.0, 5.0, 4.4, 4.4), (2.8, 5.0, 5.0, 2.8)),
)

SIMPLE_ENV_2D_REFERENCE = {
    "region_path": (0, 1, 2, 3, 4, 6, 9, 10, 11),
    "order1_path_length_hmin1": 10.9572,
    "order3_length_plus_time_v1": 21.7572,
}
"""Drake's optimal costs on :func:`simple_env_2d` (Clarabel), as its ``gcs_trajectory_optimization_test.cc``
reports them (``docs/algorithms/gcs_trajopt.md`` §8)."""


def simple_env_2d() -> tuple[list[HPolyhedron], np.ndarray, np.ndarray]:
    """Drake's SimpleEnv2D: ``(regions, start, goal)`` with start ``(0.2, 0.2)`` and goal ``(4.8, 4.8)``."""
    regions = [HPolyhedron.from_vertices(np.column_stack([x, y])) for x, y in SIMPLE_ENV_2D_VERTICES]
    return regions, np.array([0.2, 0.2]), np.array([4.8, 4.8])


def _overlap(P: HPolyhedron, Q: HPolyhedron) -> bool:
    A = np.vstack([P.A, Q.A])
    b = np.concatenate([P.b, Q.b])
    norms = np.linalg.norm(A, axis=1)
    # positive-radius overlap: max r s.t. A x + ||a|| r <= b
    c = np.zeros(A.shape[1] + 1)
    c[-1] = -1.0
    res = scipy.optimize.linprog(c, A_ub=np.hstack([A, norms[:, None]]), b_ub=b,
                                 bounds=[(None, None)] * A.shape[1] + [(0, 1)], method="highs")
    return res.status == 0 and -res.fun > 1e-3


def synthetic_region_chain(
    dim: int = 7,
    num_regions: int = 40,
    *,
    rng: RngLike = 0,
    step: float = 0.6,
    half_width: tuple[float, float] = (0.25, 0.4),
    num_cuts: int = 4,
    branch_probability: float = 0.25,
    limit: float = 2.8,
) -> tuple[list[HPolyhedron], np.ndarray, np.ndarray]:
    """A random branching chain of overlapping polytopes in ``[-limit, limit]^dim``.

    Each branch walks in a persistent direction (two random axes, with noise; reflected at the limits): region
    ``k`` is a box of random half-widths around a centre ``step`` away from its parent's centre (the previous
    region, or with ``branch_probability`` a random earlier one, which starts a new branch in a new
    direction), with ``num_cuts`` random corner cuts; each region is redrawn until it overlaps its parent with
    a positive Chebyshev radius. Regions two steps apart rarely overlap, so the overlap graph is sparse, with
    loops where branches cross. The start is the first centre and the goal the centre farthest (in tree hops)
    from it.

    Returns
    -------
    regions : list of HPolyhedron
    start, goal : numpy.ndarray, shape (dim,)
    """
    if dim < 1 or num_regions < 2:
        raise InvalidInputError(
            f"synthetic_region_chain: need dim >= 1 and num_regions >= 2, got {dim}, {num_regions}")
    gen = as_rng(rng)

    def new_direction() -> np.ndarray:
        d = np.zeros(dim)
        axes = gen.choice(dim, size=min(2, dim), replace=False)
        d[axes] = gen.choice([-1.0, 1.0], size=axes.size)
        return d / np.linalg.norm(d)

    hw0 = gen.uniform(*half_width, dim)
    centers = [np.zeros(dim)]
    regions = [HPolyhedron.from_box(-hw0, hw0)]
    depth = [0]
    drift = [new_direction()]
    while len(regions) < num_regions:
        branch = gen.random() < branch_probability
        parent = int(gen.integers(len(regions))) if branch else len(regions) - 1
        base = new_direction() if branch else drift[parent]
        for _ in range(100):
            d = base + 0.3 * gen.standard_normal(dim) / np.sqrt(dim)
            d /= np.linalg.norm(d)
            c = centers[parent] + step * d
            out = np.abs(c) > limit - 0.5
            if np.any(out):  # reflect at the limits
                base = np.where(out, -base, base)
                continue
            hw = gen.uniform(*half_width, dim)
            R = HPolyhedron.from_box(c - hw, c + hw)
            a = gen.standard_normal((num_cuts, dim))
            a /= np.linalg.norm(a, axis=1, keepdims=True)
            r = 0.75 * np.abs(a) @ hw  # cut a corner: the box's support along a is |a| . hw
            R = R.add_halfspaces(a, a @ c + r)
            if _overlap(R, regions[parent]):
                break
        else:  # pragma: no cover - practically unreachable with the defaults
            raise InvalidInputError("synthetic_region_chain: could not place a region overlapping its parent")
        regions.append(R)
        centers.append(c)
        depth.append(depth[parent] + 1)
        drift.append(base)
    goal = centers[int(np.argmax(depth))]
    return regions, centers[0].copy(), goal.copy()


def random_box_corridor(
    num_boxes: int = 8,
    dim: int = 3,
    *,
    rng: RngLike = 0,
    half_width: tuple[float, float] = (0.3, 0.8),
    step: tuple[float, float] = (0.5, 1.0),
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A chain of overlapping axis-aligned boxes: box 0 centred at the origin, each next centre a random step
    away.

    The walk keeps a persistent direction (a unit vector redrawn with noise at each step); a step is shortened
    until the new box overlaps its predecessor with a positive margin on every axis. Boxes several steps apart
    usually overlap too, so the overlap graph is dense and many region paths share the optimal trajectory. The
    start is the origin, the goal a uniform point of the last box.

    Returns
    -------
    lower, upper : numpy.ndarray, shape (num_boxes, dim)
        Box corners (the layout of ``gcs_corridor3d_boxes.npz``).
    start, goal : numpy.ndarray, shape (dim,)
    """
    if num_boxes < 2 or dim < 1:
        raise InvalidInputError(
            f"random_box_corridor: need num_boxes >= 2 and dim >= 1, got {num_boxes}, {dim}")
    gen = as_rng(rng)
    hw = [gen.uniform(*half_width, dim)]
    centers = [np.zeros(dim)]
    d = gen.standard_normal(dim)
    d /= np.linalg.norm(d)
    while len(centers) < num_boxes:
        d = d + 0.6 * gen.standard_normal(dim)
        d /= np.linalg.norm(d)
        h = gen.uniform(*half_width, dim)
        length = gen.uniform(*step)
        while np.any(np.abs(length * d) > 0.9 * (hw[-1] + h)):  # keep a positive overlap with the predecessor
            length *= 0.8
        centers.append(centers[-1] + length * d)
        hw.append(h)
    C, H = np.array(centers), np.array(hw)
    lower, upper = C - H, C + H
    goal = gen.uniform(lower[-1], upper[-1])
    return lower, upper, np.zeros(dim), goal


_CORRIDOR_3D_LOWER = [
    [-0.6125477333023335, -0.7486069004847877, -0.6878428451225967],
    [0.529993230828121, -0.736776722698131, -0.30263265228278735],
    [0.28154165890771055, -0.5339674764218604, -0.9357284570621165],
    [-0.5650139635449657, -0.5225381529413233, -1.0364863731314364],
    [-0.9353293114350998, 0.1397300850992409, -1.0953018583730412],
    [-0.5452335188357029, 0.45595502777719515, -2.068225429341905],
    [-1.1076662676931806, 0.2786166345704323, -1.9950586398680346],
    [-1.4044392555518876, 0.27900222140636055, -1.1574275246419108],
]
_CORRIDOR_3D_UPPER = [
    [0.6125477333023335, 0.7486069004847877, 0.6878428451225967],
    [1.4301595157393463, 0.736776722698131, 0.30263265228278735],
    [1.6786110876597569, 0.5339674764218604, -0.03269603024280304],
    [0.2898556241091589, 0.5225381529413233, 0.06806188582651679],
    [0.660170971999293, 1.532392004312994, 0.12687737106812152],
    [0.27007517939989606, 1.2161670616350397, -0.8556858250688746],
    [-0.4719859889195845, 1.3935054548418027, -0.9288526145427454],
    [-0.17521300106087734, 1.3931198680058743, -0.06055408924840644],
]
_CORRIDOR_3D_GOAL = [-0.7898261283063825, 0.8360610447061174, -0.6089908069451586]
CORRIDOR_3D_DRAKE_COST = 2.137480726894855
"""Drake's ``SolvePath`` cost on :func:`corridor_3d_boxes` (order 3, ``h_min = 1e-6``, ``|v| <= 1``,
L + T)."""


def corridor_3d_boxes() -> tuple[list[HPolyhedron], np.ndarray, np.ndarray]:
    """The rounding regression corridor (``tests/data/gcs_corridor3d_boxes.npz``): 8 overlapping 3-D boxes,
    start at the origin; many region paths are optimal (see ``docs/algorithms/gcs_trajopt.md`` §5)."""
    regions = [HPolyhedron.from_box(lo, hi) for lo, hi in zip(_CORRIDOR_3D_LOWER, _CORRIDOR_3D_UPPER)]
    return regions, np.zeros(3), np.array(_CORRIDOR_3D_GOAL)
