"""Matplotlib figures of the GCS-Bridging pipeline in 2-D and 3-D.

All functions draw into a given ``ax`` (a new figure is made when ``ax`` is None; a 3-D axes for 3-D data) and
return it. Artists carry a ``gid`` (``"region:<id>"``, ``"edge:<i>-<j>"``, ``"witness:<k>"``,
``"bridge-path"``, ``"inflation-order:<k>"``, ``"trajectory"``, ``"obstacle:<k>"``) so that tests and scripts
can find what was drawn. They use :class:`matplotlib.figure.Figure` directly (no ``pyplot`` state), so they
work under any backend.

Only the first two (or three) coordinates are drawn: ``dims`` selects them. A region is drawn exactly in 2-D
and 3-D (its vertices are computed by half-space intersection around its Chebyshev centre); for ``dim > 3``
regions are drawn as the projection of their bounding boxes, which is labelled as such.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..sets import HPolyhedron

COMPONENT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
                    "tab:olive", "tab:cyan", "tab:gray")


# ------------------------------------------------------------------------------------------------------------
# geometry helpers
# ------------------------------------------------------------------------------------------------------------
def polytope_vertices(P: HPolyhedron, dims: Sequence[int] | None = None) -> np.ndarray:
    """Vertices of a bounded polytope of dimension 2 or 3 (``(k, dim)``; 2-D ones in counter-clockwise order).

    An empty or flat polytope (Chebyshev radius ~ 0) has no drawable interior: an empty ``(0, dim)`` array.
    """
    from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

    d = P.ambient_dimension
    if d not in (2, 3):
        raise InvalidInputError("polytope_vertices: only 2-D and 3-D polytopes have drawable vertices, got "
                                f"{d}-D")
    try:
        c, r = P.chebyshev_center()
    except Exception:  # empty / unbounded: nothing to draw
        return np.zeros((0, d))
    if not np.isfinite(r) or r <= 1e-12:
        return np.zeros((0, d))
    A, b = np.asarray(P.A), np.asarray(P.b)
    norms = np.linalg.norm(A, axis=1)
    keep = norms > 1e-14
    hs = np.hstack([A[keep], -b[keep, None]])
    try:
        V = HalfspaceIntersection(hs, np.asarray(c, float)).intersections
        hull = ConvexHull(V)
    except (QhullError, ValueError):
        return np.zeros((0, d))
    V = V[hull.vertices]
    if d == 2:  # ConvexHull gives 2-D vertices counter-clockwise already
        return V
    return V


def _region_faces_3d(P: HPolyhedron) -> list[np.ndarray]:
    from scipy.spatial import ConvexHull

    V = polytope_vertices(P)
    if len(V) < 4:
        return []
    hull = ConvexHull(V)
    return [V[s] for s in hull.simplices]


def _as_regions(regions: Any) -> tuple[list[int], list[HPolyhedron], Any]:
    """Accept a RegionGraph (ids, regions, graph) or a sequence of polytopes (ids 0..n-1)."""
    if hasattr(regions, "ids") and hasattr(regions, "region"):
        ids = list(regions.ids())
        return ids, [regions.region(i) for i in ids], regions
    regs = list(regions)
    for k, R in enumerate(regs):
        if not isinstance(R, HPolyhedron):
            raise InvalidInputError(f"regions[{k}] must be an HPolyhedron, got {type(R).__name__}")
    return list(range(len(regs))), regs, None


def _dim_of(regs: Sequence[HPolyhedron]) -> int:
    dims = {R.ambient_dimension for R in regs}
    if len(dims) > 1:
        raise InvalidInputError(f"regions of mixed dimension {sorted(dims)}")
    return dims.pop() if dims else 2


def _new_axes(three_d: bool, ax=None):
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 6) if not three_d else (7, 6))
    if three_d:
        return fig.add_subplot(projection="3d")
    return fig.add_subplot()


def _is3d(ax) -> bool:
    return getattr(ax, "name", "") == "3d"


def component_colors(ids: Sequence[int], components: Iterable[Iterable[int]] | None) -> dict[int, str]:
    """Map region id -> colour; regions of one component share a colour (all one colour if ``components`` is
    None)."""
    if components is None:
        return {i: COMPONENT_COLORS[0] for i in ids}
    out: dict[int, str] = {}
    for k, comp in enumerate(components):
        for i in comp:
            out[int(i)] = COMPONENT_COLORS[k % len(COMPONENT_COLORS)]
    for i in ids:
        out.setdefault(i, "lightgray")
    return out


# ------------------------------------------------------------------------------------------------------------
# public plots
# ------------------------------------------------------------------------------------------------------------
def plot_regions(
    regions: Any,
    ax=None,
    *,
    components: Iterable[Iterable[int]] | str | None = "auto",
    colors: Mapping[int, str] | None = None,
    labels: bool = True,
    alpha: float = 0.35,
    dims: Sequence[int] = (0, 1),
    highlight: Iterable[int] = (),
):
    """Draw convex regions, coloured by connected component.

    Parameters
    ----------
    regions
        A :class:`~gcsbridge.graph.RegionGraph` or a sequence of :class:`HPolyhedron` (2-D or 3-D; higher
        dimensions are drawn as bounding-box projections on ``dims``).
    components
        ``"auto"``: the graph's components when ``regions`` is a RegionGraph, else one colour; or an explicit
        list of sets of region ids; or None (one colour).
    colors
        Explicit id -> colour map (overrides ``components``).
    labels
        Write ``R<id>`` at each Chebyshev centre.
    highlight
        Region ids drawn with a thick black outline (e.g. the regions a bridge added).

    Returns
    -------
    The axes. Each region's patch has ``gid = "region:<id>"``.
    """
    from matplotlib.patches import Polygon, Rectangle

    ids, regs, graph = _as_regions(regions)
    d = _dim_of(regs)
    if components == "auto":
        components = graph.components() if graph is not None else None
    cmap = dict(colors) if colors is not None else component_colors(ids, components)  # type: ignore[arg-type]
    highlight = set(int(i) for i in highlight)
    three_d = d == 3 and (ax is None or _is3d(ax))
    ax = _new_axes(three_d, ax)
    for i, R in zip(ids, regs):
        color = cmap.get(i, COMPONENT_COLORS[0])
        lw, ec = (2.0, "black") if i in highlight else (1.0, color)
        if d == 2:
            V = polytope_vertices(R)
            if len(V) < 3:
                continue
            patch = Polygon(V, closed=True, facecolor=color, edgecolor=color, alpha=alpha, lw=1.0,
                            gid=f"region:{i}")
            ax.add_patch(patch)
            if i in highlight:
                ax.add_patch(Polygon(V, closed=True, fill=False, edgecolor=ec, lw=lw, gid=f"highlight:{i}"))
            center = V.mean(axis=0)
        elif three_d:
            from mpl_toolkits.mplot3d.art3d import Poly3DCollection

            faces = _region_faces_3d(R)
            if not faces:
                continue
            coll = Poly3DCollection(faces, facecolor=color, edgecolor=ec, alpha=alpha * 0.6, lw=0.3 * lw,
                                    gid=f"region:{i}")
            ax.add_collection3d(coll)
            center = np.vstack(faces).mean(axis=0)
        else:  # projection of the bounding box on dims
            lo, hi = R.bounding_box()
            lo, hi = np.asarray(lo)[list(dims)], np.asarray(hi)[list(dims)]
            ax.add_patch(Rectangle(lo, *(hi - lo), facecolor=color, edgecolor=ec, alpha=alpha * 0.6, lw=lw,
                                   gid=f"region:{i}"))
            center = (lo + hi) / 2
        if labels:
            if three_d:
                ax.text(*center, f"R{i}", fontsize=7, ha="center")
            else:
                ax.text(center[0], center[1], f"R{i}", fontsize=7, ha="center", va="center")
    if not three_d:
        ax.autoscale_view()
        ax.set_aspect("equal", adjustable="box")
        if d > 3:
            ax.set_title(f"bounding-box projections on coordinates {tuple(dims)}", fontsize=9)
    else:
        _autoscale_3d(ax, regs)
    return ax


def _autoscale_3d(ax, regs: Sequence[HPolyhedron]) -> None:
    boxes = [R.bounding_box() for R in regs]
    if not boxes:
        return
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])


def plot_graph(graph: Any, ax=None, *, dims: Sequence[int] = (0, 1), regions: bool = True, **kw):
    """Draw the overlap graph: regions (optional, coloured by component), a node at each region's Chebyshev
    centre and a line for each edge (an LP-verified non-empty intersection). ``gid = "edge:<i>-<j>"`` per
    edge."""
    ids, regs, g = _as_regions(graph)
    if g is None:
        raise InvalidInputError("plot_graph needs a RegionGraph (with edges()), got a plain sequence of "
                                "regions")
    d = _dim_of(regs)
    three_d = d == 3 and (ax is None or _is3d(ax))
    ax = _new_axes(three_d, ax)
    if regions:
        plot_regions(graph, ax, alpha=0.15, labels=False, **kw)
    centers = {}
    for i, R in zip(ids, regs):
        c, _ = R.chebyshev_center()
        centers[i] = np.asarray(c)[list(dims) if not three_d else [0, 1, 2]]
    for i, j in g.edges():
        a, b = centers[i], centers[j]
        ax.plot(*np.vstack([a, b]).T, color="black", lw=1.2, gid=f"edge:{i}-{j}")
    P = np.array([centers[i] for i in ids]) if ids else np.zeros((0, 3 if three_d else 2))
    if len(P):
        ax.scatter(*P.T, s=18, color="black", zorder=3, gid="nodes")
    return ax


def _proj(Q: np.ndarray, ax, dims: Sequence[int]) -> np.ndarray:
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    return Q[:, [0, 1, 2]] if _is3d(ax) else Q[:, list(dims)]


def plot_bridge(
    ax=None,
    *,
    witness_pairs: Iterable[tuple[Any, Any]] = (),
    path: Any = None,
    order: Sequence[int] | None = None,
    seeds_inflated: Sequence[int] | None = None,
    dims: Sequence[int] = (0, 1),
    three_d: bool = False,
):
    """Draw the bridging steps: witness pairs (Algorithm 1, line 8), the bridge path P (Algorithm 2) and the
    binary inflation order O (Algorithm 3, line 1).

    Parameters
    ----------
    witness_pairs
        ``(q_a, q_b)`` closest-point pairs; each drawn as a dashed segment with its two end points
        (``gid = "witness:<k>"``).
    path
        ``(m, dim)`` bridge path (``gid = "bridge-path"``).
    order
        Path indices in binary-midpoint order; the ``k``-th is annotated with ``k+1``
        (``gid = "inflation-order:<k>"``). ``seeds_inflated``, if given, are the indices actually inflated
        (filled markers); the others are hollow.
    """
    ax = _new_axes(three_d, ax)
    for k, (qa, qb) in enumerate(witness_pairs):
        W = _proj(np.vstack([qa, qb]), ax, dims)
        ax.plot(*W.T, ls="--", color="black", lw=1.0, marker="o", ms=4, gid=f"witness:{k}")
    if path is not None:
        P = _proj(path, ax, dims)
        ax.plot(*P.T, color="crimson", lw=1.8, marker=".", ms=5, gid="bridge-path", label="bridge path")
        if order is not None:
            inflated = set(seeds_inflated) if seeds_inflated is not None else set(order)
            for k, idx in enumerate(order):
                if not 0 <= int(idx) < len(P):
                    raise InvalidInputError(f"order[{k}] = {idx} is not an index of the {len(P)}-point path")
                q = P[int(idx)]
                filled = int(idx) in inflated
                ax.scatter(*q, s=60, facecolors="gold" if filled else "none", edgecolors="black", zorder=4,
                           gid=f"inflation-order:{k}")
                ax.text(*(q + 0.0), f" {k + 1}", fontsize=8, color="black", zorder=5)
    return ax


def plot_trajectory(
    trajectory: Any,
    ax=None,
    *,
    num_samples: int = 200,
    dims: Sequence[int] = (0, 1),
    color: str = "black",
    three_d: bool | None = None,
    label: str = "trajectory",
):
    """Draw a trajectory: a :class:`~gcsbridge.gcs.Trajectory`-like object (``value(t)`` or ``sample``, with
    ``start_time``/``end_time`` or ``duration``) or a ``(k, dim)`` array of waypoints. Start and goal are
    marked. ``gid = "trajectory"``."""
    Q = trajectory_points(trajectory, num_samples)
    if three_d is None:
        three_d = Q.shape[1] == 3 and (ax is None or _is3d(ax))
    ax = _new_axes(three_d, ax)
    P = _proj(Q, ax, dims)
    ax.plot(*P.T, color=color, lw=2.0, gid="trajectory", label=label)
    ax.scatter(*P[0], s=70, marker="o", color="green", zorder=5, gid="start", label="start")
    ax.scatter(*P[-1], s=90, marker="*", color="red", zorder=5, gid="goal", label="goal")
    return ax


def trajectory_points(trajectory: Any, num_samples: int = 200) -> np.ndarray:
    """``(k, dim)`` points of a trajectory object or waypoint array."""
    if isinstance(trajectory, np.ndarray) or isinstance(trajectory, (list, tuple)):
        Q = np.asarray(trajectory, dtype=float)
    else:
        t0 = float(getattr(trajectory, "start_time", 0.0))
        if hasattr(trajectory, "end_time"):
            t1 = float(trajectory.end_time)
        else:
            t1 = t0 + float(getattr(trajectory, "duration"))
        ts = np.linspace(t0, t1, num_samples)
        v = trajectory.value(ts)
        Q = np.asarray(v, dtype=float)
        if Q.ndim == 2 and Q.shape[0] != num_samples and Q.shape[1] == num_samples:
            Q = Q.T
        if Q.ndim != 2:
            Q = np.array([np.asarray(trajectory.value(t), float).ravel() for t in ts])
    if Q.ndim != 2 or len(Q) < 1:
        raise InvalidInputError(f"a trajectory must give a (k, dim) array of points, got shape {Q.shape}")
    return Q


def plot_joint_trajectory(
    trajectory: Any,
    ax=None,
    *,
    num_samples: int = 200,
    lower: Sequence[float] | None = None,
    upper: Sequence[float] | None = None,
    labels: Sequence[str] | None = None,
):
    """Joint-space plot of an arm trajectory: each coordinate ``q_i`` against time (a trajectory object) or
    against the waypoint index (a ``(k, dim)`` array). Joint limits ``lower``/``upper``, if given, are drawn
    as dotted lines in the joint's colour. ``gid = "joint:<i>"``. Returns the axes."""
    Q = trajectory_points(trajectory, num_samples)
    if isinstance(trajectory, (np.ndarray, list, tuple)):
        t, xlabel = np.arange(len(Q), dtype=float), "waypoint"
    else:
        t0 = float(getattr(trajectory, "start_time", 0.0))
        t1 = float(trajectory.end_time) if hasattr(trajectory,
                                                   "end_time") else t0 + float(trajectory.duration)
        t, xlabel = np.linspace(t0, t1, len(Q)), "time (s)"
    ax = _new_axes(False, ax)
    for i in range(Q.shape[1]):
        c = COMPONENT_COLORS[i % len(COMPONENT_COLORS)]
        ax.plot(t, Q[:, i], color=c, lw=1.5, gid=f"joint:{i}", label=labels[i] if labels else f"q{i + 1}")
        for lim in (lower, upper):
            if lim is not None:
                ax.axhline(float(lim[i]), color=c, ls=":", lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("joint value (rad / m)")
    ax.legend(fontsize=7, ncol=min(Q.shape[1], 7), loc="upper center")
    return ax


def plot_pair_log(result: Any, ax=None):
    """GCS-Bridging's pair log: components after each pair attempt (Algorithm 1's outer iterations), one
    marker per attempt coloured by outcome (bridged, no path, path rejected, inflation failed).
    ``gid = "pair:<k>"``."""
    ax = _new_axes(False, ax)
    colors = {"bridged": "tab:green", "no_path": "tab:red", "path_rejected": "tab:purple",
              "inflation_failed": "tab:orange"}
    log = list(result.pair_log)
    x = [p.iteration for p in log]
    y = [p.num_components for p in log]
    if log:
        ax.plot(x, y, color="gray", lw=1.0)
    seen = set()
    for k, p in enumerate(log):
        o = p.outcome.value
        ax.scatter([p.iteration], [p.num_components], color=colors.get(o, "black"), zorder=3, gid=f"pair:{k}",
                   label=o if o not in seen else None)
        seen.add(o)
    ax.set_xlabel("pair attempt (outer iteration O)")
    ax.set_ylabel("components after the attempt")
    ax.set_title(f"{result.strategy}: {result.status.name}, {result.num_components_before} -> "
                 f"{result.num_components_after} components, +{result.num_added} regions")
    if seen:
        ax.legend(fontsize=8)
    return ax


def plot_obstacles(obstacles: Iterable[Any], ax=None, *, color: str = "dimgray"):
    """Draw 2-D obstacles: :class:`HPolyhedron` polygons and ball-like objects (``center``, ``radius``)."""
    from matplotlib.patches import Circle, Polygon

    ax = _new_axes(False, ax)
    for k, ob in enumerate(obstacles):
        if isinstance(ob, HPolyhedron):
            V = polytope_vertices(ob)
            if len(V) >= 3:
                ax.add_patch(Polygon(V, closed=True, facecolor=color, edgecolor="black", alpha=0.9,
                                     gid=f"obstacle:{k}"))
        elif hasattr(ob, "center") and hasattr(ob, "radius"):
            c = np.asarray(ob.center, float)
            ax.add_patch(Circle(c[:2], float(ob.radius), facecolor=color, edgecolor="black", alpha=0.9,
                                gid=f"obstacle:{k}"))
        else:
            raise InvalidInputError(f"obstacle {k}: cannot draw a {type(ob).__name__}")
    ax.autoscale_view()
    return ax


def artists_with_gid(ax, prefix: str) -> list:
    """All artists of ``ax`` (patches, lines, collections, texts) whose gid starts with ``prefix``."""
    out = []
    for a in list(ax.patches) + list(ax.lines) + list(ax.collections) + list(ax.texts):
        gid = a.get_gid()
        if gid and gid.startswith(prefix):
            out.append(a)
    return out
