"""Exact distance kernels and obstacle tables of :class:`~gcsbridge.collision.SphereRobotChecker`.

Collision semantics are those of :mod:`gcsbridge.collision.spheres` (a robot sphere of radius ``r`` at ``x``
hits an obstacle iff ``dist(x, obstacle)^2 < (r + padding)^2``). This module holds the numerical pieces that
semantics needs, independent of any robot:

* point--primitive squared distances: :func:`sq_box` (world frame), :func:`sq_box_local` and
  :func:`sq_cylinder_local` (points already in the primitive's frame), :func:`sq_sphere`, :func:`sq_capsule`,
  :func:`sq_cylinder`. ``X`` is ``(3, ...)`` (one row per coordinate, structure of arrays) and the primitive's
  parameters broadcast against ``X[0]``;
* box--box intersection by the separating-axis theorem: :func:`obb_overlap` (batched over the last axis) and
  :func:`sat_overlap` (the same 15 axes, batched over the leading axes);
* :func:`sat_overlap_one`: the same test for one pair of boxes in plain Python floats (no numpy call: the
  one-configuration path tests the few pairs its prefilters flag with it);
* :class:`ObstacleSet`: a scene's obstacles grouped by kernel (:func:`kernel_kind`: how ``cylinder_model``
  maps a cylinder to a box, capsule or cylinder kernel) as arrays of the checker's dtype.
"""

from __future__ import annotations

import numpy as np

from ..geometry import Obstacle

__all__ = [
    "ObstacleSet",
    "kernel_kind",
    "obb_overlap",
    "sat_overlap",
    "sat_overlap_one",
    "sq_box",
    "sq_box_local",
    "sq_capsule",
    "sq_cylinder",
    "sq_cylinder_local",
    "sq_sphere",
]


def sq_box(X, c, Rt, h):
    """Squared distance from points to solid boxes. ``Rt`` (3, 3, ...) maps world offsets to box
    coordinates."""
    s = None
    for j in range(3):
        d = Rt[j, 0] * (X[0] - c[0])
        d += Rt[j, 1] * (X[1] - c[1])
        d += Rt[j, 2] * (X[2] - c[2])
        np.abs(d, out=d)
        d -= h[j]
        np.maximum(d, 0, out=d)
        d *= d
        s = d if s is None else s + d
    return s


def sq_box_local(loc, h):
    """Squared distance from points ``loc`` (3, ...) given in a box's own frame to the box of half extents
    h."""
    s = None
    for j in range(3):
        d = np.abs(loc[j]) - loc.dtype.type(h[j])
        np.maximum(d, 0, out=d)
        d *= d
        s = d if s is None else s + d
    return s


def sq_cylinder_local(loc, hl, r):
    """Squared distance from points ``loc`` (3, ...) in a cylinder's frame (axis z) to the solid cylinder."""
    t = loc.dtype.type
    dr = np.sqrt(loc[0] * loc[0] + loc[1] * loc[1]) - t(r)
    np.maximum(dr, 0, out=dr)
    dz = np.abs(loc[2]) - t(hl)
    np.maximum(dz, 0, out=dz)
    return dr * dr + dz * dz


def sq_sphere(X, c):
    d = X[0] - c[0]
    s = d * d
    d = X[1] - c[1]
    s += d * d
    d = X[2] - c[2]
    s += d * d
    return s


def sq_capsule(X, a, u, L):
    """Squared distance from points to segments ``a + t u``, ``t in [0, L]`` (``u`` unit)."""
    d0, d1, d2 = X[0] - a[0], X[1] - a[1], X[2] - a[2]
    t = d0 * u[0] + d1 * u[1] + d2 * u[2]
    np.clip(t, 0, L, out=t)
    d0 -= t * u[0]
    d1 -= t * u[1]
    d2 -= t * u[2]
    return d0 * d0 + d1 * d1 + d2 * d2


def sq_cylinder(X, c, u, hl, r):
    """Squared distance from points to solid finite cylinders (centre c, unit axis u, half length hl, radius
    r)."""
    d0, d1, d2 = X[0] - c[0], X[1] - c[1], X[2] - c[2]
    z = d0 * u[0] + d1 * u[1] + d2 * u[2]
    rad2 = d0 * d0 + d1 * d1 + d2 * d2 - z * z
    np.maximum(rad2, 0, out=rad2)
    dr = np.sqrt(rad2) - r
    np.maximum(dr, 0, out=dr)
    np.abs(z, out=z)
    z -= hl
    np.maximum(z, 0, out=z)
    return dr * dr + z * z


def obb_overlap(ca, Ra, ha, cb, Rb, hb, eps=1e-9):
    """Separating-axis test of oriented boxes, batched over the last axis. ``Ra`` (3, 3, K): columns = box
    axes in the world. Returns ``bool[K]``: True where the boxes intersect (touching counts as
    intersecting)."""
    R = np.einsum("ji...,jk...->ik...", Ra, Rb)  # Ra^T Rb
    t = np.einsum("ji...,j...->i...", Ra, cb - ca)  # Ra^T (cb - ca)
    AR = np.abs(R) + eps
    sep = np.zeros(t.shape[1:], dtype=bool)
    for i in range(3):
        sep |= np.abs(t[i]) > ha[i] + (hb[0] * AR[i, 0] + hb[1] * AR[i, 1] + hb[2] * AR[i, 2])
    for j in range(3):
        proj = t[0] * R[0, j] + t[1] * R[1, j] + t[2] * R[2, j]
        sep |= np.abs(proj) > (ha[0] * AR[0, j] + ha[1] * AR[1, j] + ha[2] * AR[2, j]) + hb[j]
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            lhs = np.abs(t[i2] * R[i1, j] - t[i1] * R[i2, j])
            rhs = ha[i1] * AR[i2, j] + ha[i2] * AR[i1, j] + hb[j1] * AR[i, j2] + hb[j2] * AR[i, j1]
            sep |= lhs > rhs
    return ~sep


_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def sat_overlap(ca, Ra, ha, cb, Rb, hb, eps=1e-9):
    """Separating-axis test of oriented boxes (the 15 axes of :func:`obb_overlap`, all at once), batched over
    the leading axes: centres ``(..., 3)``, axes ``(..., 3, 3)`` (columns = box axes in the world), half
    extents ``(..., 3)``. Returns ``bool[...]``: True where the boxes intersect (touching counts as
    intersecting)."""
    RaT = np.swapaxes(Ra, -1, -2)
    R = np.matmul(RaT, Rb)  # Ra^T Rb
    t = np.matmul(RaT, (cb - ca)[..., None])[..., 0]  # Ra^T (cb - ca)
    AR = np.abs(R) + eps
    sep = (np.abs(t) > ha + np.matmul(AR, hb[..., None])[..., 0]).any(-1)  # the axes of box a
    tb = np.matmul(t[..., None, :], R)[..., 0, :]  # R^T t
    sep |= (np.abs(tb) > np.matmul(ha[..., None, :], AR)[..., 0, :] + hb).any(-1)  # the axes of box b
    # cross products a_i x b_j
    lhs = np.abs(t[..., _I2, None] * R[..., _I1, :] - t[..., _I1, None] * R[..., _I2, :])
    rhs = (ha[..., _I1, None] * AR[..., _I2, :] + ha[..., _I2, None] * AR[..., _I1, :]
           + hb[..., None, _I1] * AR[..., :, _I2] + hb[..., None, _I2] * AR[..., :, _I1])
    sep |= (lhs > rhs).any(axis=(-1, -2))
    return ~sep


def sat_overlap_one(ca, Ra, ha, cb, Rb, hb, eps=1e-9) -> bool:
    """:func:`sat_overlap` of one pair of boxes, in plain Python floats: centres ``ca``, ``cb`` (3 floats),
    axes ``Ra``, ``Rb`` (3x3 nested lists, columns = box axes in the world), half extents ``ha``, ``hb`` (3
    floats). The same 15 axes, ``eps`` and comparisons, unrolled (touching counts as intersecting); one
    overlapping pair takes ~10 us, against ~0.2 ms in :func:`sat_overlap` (measured; loaded 2 cores)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = Ra
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = Rb
    d0, d1, d2 = cb[0] - ca[0], cb[1] - ca[1], cb[2] - ca[2]
    ha0, ha1, ha2 = ha
    hb0, hb1, hb2 = hb
    # R = Ra^T Rb: R[i][j] = sum_k Ra[k][i] Rb[k][j]
    r00 = a00 * b00 + a10 * b10 + a20 * b20
    r01 = a00 * b01 + a10 * b11 + a20 * b21
    r02 = a00 * b02 + a10 * b12 + a20 * b22
    r10 = a01 * b00 + a11 * b10 + a21 * b20
    r11 = a01 * b01 + a11 * b11 + a21 * b21
    r12 = a01 * b02 + a11 * b12 + a21 * b22
    r20 = a02 * b00 + a12 * b10 + a22 * b20
    r21 = a02 * b01 + a12 * b11 + a22 * b21
    r22 = a02 * b02 + a12 * b12 + a22 * b22
    t0 = a00 * d0 + a10 * d1 + a20 * d2
    t1 = a01 * d0 + a11 * d1 + a21 * d2
    t2 = a02 * d0 + a12 * d1 + a22 * d2
    e00, e01, e02 = abs(r00) + eps, abs(r01) + eps, abs(r02) + eps
    e10, e11, e12 = abs(r10) + eps, abs(r11) + eps, abs(r12) + eps
    e20, e21, e22 = abs(r20) + eps, abs(r21) + eps, abs(r22) + eps
    if (abs(t0) > ha0 + (hb0 * e00 + hb1 * e01 + hb2 * e02)
            or abs(t1) > ha1 + (hb0 * e10 + hb1 * e11 + hb2 * e12)
            or abs(t2) > ha2 + (hb0 * e20 + hb1 * e21 + hb2 * e22)
            or abs(t0 * r00 + t1 * r10 + t2 * r20) > (ha0 * e00 + ha1 * e10 + ha2 * e20) + hb0
            or abs(t0 * r01 + t1 * r11 + t2 * r21) > (ha0 * e01 + ha1 * e11 + ha2 * e21) + hb1
            or abs(t0 * r02 + t1 * r12 + t2 * r22) > (ha0 * e02 + ha1 * e12 + ha2 * e22) + hb2):
        return False
    # a_i x b_j, i1 = i + 1, i2 = i + 2 (mod 3): |t[i2] R[i1][j] - t[i1] R[i2][j]| >
    # ha[i1] AR[i2][j] + ha[i2] AR[i1][j] + hb[j1] AR[i][j2] + hb[j2] AR[i][j1]
    return not (
        abs(t2 * r10 - t1 * r20) > ha1 * e20 + ha2 * e10 + hb1 * e02 + hb2 * e01
        or abs(t2 * r11 - t1 * r21) > ha1 * e21 + ha2 * e11 + hb2 * e00 + hb0 * e02
        or abs(t2 * r12 - t1 * r22) > ha1 * e22 + ha2 * e12 + hb0 * e01 + hb1 * e00
        or abs(t0 * r20 - t2 * r00) > ha2 * e00 + ha0 * e20 + hb1 * e12 + hb2 * e11
        or abs(t0 * r21 - t2 * r01) > ha2 * e01 + ha0 * e21 + hb2 * e10 + hb0 * e12
        or abs(t0 * r22 - t2 * r02) > ha2 * e02 + ha0 * e22 + hb0 * e11 + hb1 * e10
        or abs(t1 * r00 - t0 * r10) > ha0 * e10 + ha1 * e00 + hb1 * e22 + hb2 * e21
        or abs(t1 * r01 - t0 * r11) > ha0 * e11 + ha1 * e01 + hb2 * e20 + hb0 * e22
        or abs(t1 * r02 - t0 * r12) > ha0 * e12 + ha1 * e02 + hb0 * e21 + hb1 * e20)


class ObstacleSet:
    """Obstacles grouped by kernel type, as arrays of the checker's dtype (world frame)."""

    def __init__(self, obstacles: list[Obstacle], cylinder_model: str, dtype) -> None:
        boxes, spheres, capsules, cylinders = [], [], [], []
        order = {"box": [], "sphere": [], "capsule": [], "cylinder": []}
        for i, o in enumerate(obstacles):
            order[kernel_kind(o, cylinder_model)].append(i)
        self.order = order["box"] + order["sphere"] + order["capsule"] + order["cylinder"]
        for o in obstacles:
            R = o.rotation
            if o.type == "box":
                boxes.append((o.center, R, o.half_extents))
            elif o.type == "sphere":
                spheres.append((o.center, o.radius))
            elif o.type == "capsule" or (o.type == "cylinder" and cylinder_model == "capsule"):
                capsules.append((o.center, R[:, 2], o.length, o.radius))
            elif o.type == "cylinder" and cylinder_model == "box":
                boxes.append((o.center, R, np.array([o.radius, o.radius, o.length / 2])))
            else:
                cylinders.append((o.center, R[:, 2], o.length / 2, o.radius))
        self.obstacles = obstacles
        f = lambda a: np.asarray(a, dtype=dtype)  # noqa: E731
        self.box_c = f([b[0] for b in boxes]).reshape(-1, 3)
        self.box_R = f([b[1] for b in boxes]).reshape(-1, 3, 3)  # columns = axes
        self.box_h = f([b[2] for b in boxes]).reshape(-1, 3)
        self.sph_c = f([s[0] for s in spheres]).reshape(-1, 3)
        self.sph_r = f([s[1] for s in spheres]).reshape(-1)
        cu = np.array([c[1] for c in capsules], dtype=float).reshape(-1, 3)
        cc = np.array([c[0] for c in capsules], dtype=float).reshape(-1, 3)
        cl = np.array([c[2] for c in capsules], dtype=float).reshape(-1)
        self.cap_a = f(cc - cu * cl[:, None] / 2)
        self.cap_u = f(cu)
        self.cap_L = f(cl)
        self.cap_r = f([c[3] for c in capsules]).reshape(-1)
        self.cyl_c = f([c[0] for c in cylinders]).reshape(-1, 3)
        self.cyl_u = f([c[1] for c in cylinders]).reshape(-1, 3)
        self.cyl_hl = f([c[2] for c in cylinders]).reshape(-1)
        self.cyl_r = f([c[3] for c in cylinders]).reshape(-1)
        # bounding spheres (for reach culling), in float64
        bc, br = [], []
        for c, R, h in boxes:
            bc.append(c)
            br.append(float(np.linalg.norm(h)))
        for c, r in spheres:
            bc.append(c)
            br.append(r)
        for c, u, L, r in capsules:
            bc.append(c)
            br.append(L / 2 + r)
        for c, u, hl, r in cylinders:
            bc.append(c)
            br.append(float(np.hypot(hl, r)))
        self.bound_c = np.array(bc, dtype=float).reshape(-1, 3)
        self.bound_r = np.array(br, dtype=float)
        self.kinds = (["box"] * len(boxes) + ["sphere"] * len(spheres) + ["capsule"] * len(capsules)
                      + ["cylinder"] * len(cylinders))
        self.local_index = (list(range(len(boxes))) + list(range(len(spheres))) + list(range(len(capsules)))
                            + list(range(len(cylinders))))
        self.n = len(self.kinds)

    def sqdist(self, kind: str, X, idx, dense: bool):
        """Squared distance and the obstacle's own radius (0 for boxes) for points ``X`` and obstacles
        ``idx``.

        ``dense``: X (3, M), idx int[O] -> (O, M); else X (3, S, K), idx int[K] -> (S, K).
        """
        if dense:
            g = lambda a: np.moveaxis(a[idx], 0, -1)[..., :, None]  # noqa: E731  (…, O, 1)
            Xb = X[:, None, :]
        else:
            g = lambda a: np.moveaxis(a[idx], 0, -1)[..., None, :]  # noqa: E731  (…, 1, K)
            Xb = X
        if kind == "box":
            Rt = np.swapaxes(self.box_R[idx], 1, 2)
            Rt = np.moveaxis(Rt, 0, -1)[..., :, None] if dense else np.moveaxis(Rt, 0, -1)[..., None, :]
            return sq_box(Xb, g(self.box_c), Rt, g(self.box_h)), 0.0
        if kind == "sphere":
            return sq_sphere(Xb, g(self.sph_c)), g(self.sph_r)
        if kind == "capsule":
            return sq_capsule(Xb, g(self.cap_a), g(self.cap_u), g(self.cap_L)), g(self.cap_r)
        return sq_cylinder(Xb, g(self.cyl_c), g(self.cyl_u), g(self.cyl_hl), g(self.cyl_r)), 0.0


def kernel_kind(o: Obstacle, cylinder_model: str) -> str:
    if o.type == "cylinder":
        return {"capsule": "capsule", "box": "box", "cylinder": "cylinder"}[cylinder_model]
    return o.type
