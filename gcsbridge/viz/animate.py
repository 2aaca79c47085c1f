"""A self-contained interactive HTML page (plotly, WebGL via three-d traces) that animates a robot's collision
spheres along a trajectory among obstacles.

The page embeds plotly.js (``include_plotlyjs=True``: about 3.5 MB, no CDN, it opens offline). Obstacles are
static ``Mesh3d`` traces; the robot is ONE ``Mesh3d`` made of low-polygon spheres whose vertices move from
frame to frame; a play button and a time slider drive the animation. After the first render a small script
stores a summary in ``document.body.dataset.gcsbridge`` (number of traces, frames, robot vertices) so a
headless browser test can check that the scene is not empty.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError


# ------------------------------------------------------------------------------------------------------------
# meshes
# ------------------------------------------------------------------------------------------------------------
def _uv_sphere(n_lat: int = 6, n_lon: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Unit sphere: vertices ``(v, 3)``, triangles ``(f, 3)`` (poles + ``n_lat - 1`` rings of ``n_lon``)."""
    V = [[0.0, 0.0, 1.0]]
    for i in range(1, n_lat):
        th = np.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * np.pi * j / n_lon
            V.append([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    V.append([0.0, 0.0, -1.0])
    V = np.array(V)
    F = []
    ring = lambda i, j: 1 + (i - 1) * n_lon + (j % n_lon)  # noqa: E731
    for j in range(n_lon):
        F.append([0, ring(1, j), ring(1, j + 1)])
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            F += [[a, c, b], [b, c, d]]
    last = len(V) - 1
    for j in range(n_lon):
        F.append([last, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)])
    return V, np.array(F)


def _cylinder(n: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Unit-radius cylinder of length 1 along z (centred): vertices and triangles."""
    ang = 2 * np.pi * np.arange(n) / n
    ring = np.c_[np.cos(ang), np.sin(ang)]
    V = np.vstack([np.c_[ring, -0.5 * np.ones(n)], np.c_[ring, 0.5 * np.ones(n)],
                   [[0, 0, -0.5], [0, 0, 0.5]]])
    F = []
    for j in range(n):
        k = (j + 1) % n
        F += [[j, k, n + j], [k, n + k, n + j], [2 * n, k, j], [2 * n + 1, n + j, n + k]]
    return V, np.array(F)


_BOX_V = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
_BOX_F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def obstacle_mesh(ob: Any) -> tuple[np.ndarray, np.ndarray]:
    """World-frame triangle mesh ``(V, F)`` of a :class:`~gcsbridge.geometry.Obstacle`."""
    R = np.asarray(ob.rotation)
    c = np.asarray(ob.center, float)
    if ob.type == "box":
        V, F = _BOX_V * np.asarray(ob.half_extents, float), _BOX_F
    elif ob.type == "sphere":
        V, F = _uv_sphere(10, 16)
        V = V * float(ob.radius)
    elif ob.type in ("cylinder", "capsule"):
        V, F = _cylinder()
        V = V * np.array([ob.radius, ob.radius, ob.length])
        if ob.type == "capsule":  # add the two end spheres
            S, SF = _uv_sphere(8, 12)
            parts = [(V, F)]
            for z in (-ob.length / 2, ob.length / 2):
                parts.append((S * ob.radius + [0, 0, z], SF))
            V, F = _merge(parts)
    else:
        raise InvalidInputError(f"cannot mesh an obstacle of type {ob.type!r}")
    return V @ R.T + c, F


def _merge(parts: Sequence[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    Vs, Fs, off = [], [], 0
    for V, F in parts:
        Vs.append(V)
        Fs.append(F + off)
        off += len(V)
    return np.vstack(Vs), np.vstack(Fs)


def spheres_mesh(centers: np.ndarray, radii: np.ndarray, template=None) -> tuple[np.ndarray, np.ndarray]:
    """One mesh of ``S`` spheres: vertices ``(S * v, 3)``, triangles ``(S * f, 3)`` (batched, no loop)."""
    Vt, Ft = template if template is not None else _uv_sphere()
    centers = np.asarray(centers, float).reshape(-1, 3)
    radii = np.broadcast_to(np.asarray(radii, float), (len(centers),))
    V = (centers[:, None, :] + radii[:, None, None] * Vt[None]).reshape(-1, 3)
    F = (Ft[None] + (len(Vt) * np.arange(len(centers)))[:, None, None]).reshape(-1, 3)
    return V, F


# ------------------------------------------------------------------------------------------------------------
# robot spheres
# ------------------------------------------------------------------------------------------------------------
SpheresFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""``spheres(Q) -> (centers (n, S, 3), radii (S,))`` in the world frame for ``n`` configurations."""


def as_spheres_fn(robot: Any) -> SpheresFn:
    """Turn a robot description into :data:`SpheresFn`.

    Accepted: a callable ``Q -> (centers, radii)``; or an object with a method ``sphere_centers(Q)`` (or
    ``world_spheres(Q)`` / ``spheres(Q)``) returning ``(centers, radii)`` or just centers, with ``radii`` (or
    ``sphere_radii``) as attribute — e.g. a :class:`~gcsbridge.collision.spheres.SphereRobotChecker`.
    """
    if callable(robot) and not hasattr(robot, "are_free"):
        return robot
    for name in ("world_spheres", "sphere_centers", "spheres"):
        fn = getattr(robot, name, None)
        if callable(fn):
            def spheres(Q, fn=fn, robot=robot):
                out = fn(np.atleast_2d(Q))
                if isinstance(out, tuple) and len(out) == 2:
                    return np.asarray(out[0]), np.asarray(out[1])
                radii = getattr(robot, "radii", getattr(robot, "sphere_radii", None))
                if radii is None:
                    raise InvalidInputError(f"{type(robot).__name__}.{name} gave centres but no radii")
                return np.asarray(out), np.asarray(radii)
            return spheres
    raise InvalidInputError(
        f"cannot get collision spheres from a {type(robot).__name__}: pass a function Q -> (centers, radii)"
    )


# ------------------------------------------------------------------------------------------------------------
# the page
# ------------------------------------------------------------------------------------------------------------
_POST_SCRIPT = """
(function() {
  var gd = document.getElementById('{plot_id}');
  function report() {
    var info = {traces: gd.data.length,
                frames: (gd._transitionData && gd._transitionData._frames || []).length,
                robot_vertices: 0,
                webgl: !!(gd._fullLayout && gd._fullLayout.scene && gd._fullLayout.scene._scene
                          && gd._fullLayout.scene._scene.glplot)};
    var full = gd._fullData || [];
    for (var i = 0; i < full.length; i++) {
      if (full[i].name === 'robot' && full[i].x) { info.robot_vertices = full[i].x.length; }
    }
    document.body.dataset.gcsbridge = JSON.stringify(info);
  }
  try { report(); } catch (e) { console.error('gcsbridge viewer: ' + e); }
  gd.on && gd.on('plotly_afterplot', function() { try { report(); } catch (e) { console.error(e); } });
})();
"""


def animate_robot(
    robot: Any,
    trajectory: Any,
    obstacles: Iterable[Any] = (),
    out: str | os.PathLike | None = None,
    *,
    num_frames: int = 60,
    duration_ms: int = 60,
    title: str = "gcsbridge",
    robot_color: str = "#ff7f0e",
    obstacle_color: str = "#7f7f7f",
    trace_point: int | None = -1,
    extra_traces: Sequence[Any] = (),
):
    """Animate a robot's collision spheres along a trajectory; write a self-contained HTML page.

    Parameters
    ----------
    robot
        A :data:`SpheresFn` or an object with sphere positions (see :func:`as_spheres_fn`).
    trajectory
        A ``(k, dim)`` array of configurations or a Trajectory-like object (``value(t)``); resampled to
        ``num_frames`` frames.
    obstacles
        :class:`~gcsbridge.geometry.Obstacle` primitives (world frame).
    out
        The HTML file to write (its folder is created). None: write nothing, return the figure only.
    trace_point
        Index of the sphere whose path is drawn as a line (default the last one, near the tool); None for
        none.

    Returns
    -------
    plotly.graph_objects.Figure
        The figure (with ``frames``); the file at ``out`` is self-contained (plotly.js embedded, no network).
    """
    import plotly.graph_objects as go

    from .plots import trajectory_points

    spheres = as_spheres_fn(robot)
    Q = trajectory_points(trajectory, num_frames)
    if len(Q) != num_frames and len(Q) > 1:  # resample waypoints uniformly in path length
        s = np.r_[0, np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))]
        if s[-1] > 0:
            t = np.linspace(0, s[-1], num_frames)
            Q = np.column_stack([np.interp(t, s, Q[:, j]) for j in range(Q.shape[1])])
    centers, radii = spheres(Q)
    centers = np.asarray(centers, float)
    radii = np.asarray(radii, float).ravel()
    if centers.ndim != 3 or centers.shape[0] != len(Q) or centers.shape[2] != 3:
        raise InvalidInputError(f"robot spheres: expected centers of shape ({len(Q)}, S, 3), got "
                                f"{centers.shape}")
    if centers.shape[1] == 0:
        raise InvalidInputError("robot spheres: the robot has no collision spheres")
    template = _uv_sphere()
    traces = []
    for k, ob in enumerate(obstacles):
        V, F = obstacle_mesh(ob)
        traces.append(go.Mesh3d(x=V[:, 0], y=V[:, 1], z=V[:, 2], i=F[:, 0], j=F[:, 1], k=F[:, 2],
                                color=obstacle_color, opacity=0.45, name=ob.name or f"obstacle {k}",
                                flatshading=True, hoverinfo="name", showlegend=False))
    V0, F0 = spheres_mesh(centers[0], radii, template)
    robot_idx = len(traces)
    traces.append(go.Mesh3d(x=V0[:, 0], y=V0[:, 1], z=V0[:, 2], i=F0[:, 0], j=F0[:, 1], k=F0[:, 2],
                            color=robot_color, opacity=1.0, name="robot", flatshading=True, hoverinfo="name"))
    if trace_point is not None:
        P = centers[:, trace_point, :]
        traces.append(go.Scatter3d(x=P[:, 0], y=P[:, 1], z=P[:, 2], mode="lines", name="tool path",
                                   line=dict(color="black", width=4)))
    traces.extend(extra_traces)
    frames = []
    for f in range(len(Q)):
        V, _ = spheres_mesh(centers[f], radii, template)
        frames.append(go.Frame(name=str(f), traces=[robot_idx],
                               data=[go.Mesh3d(x=np.round(V[:, 0], 4), y=np.round(V[:, 1], 4),
                                               z=np.round(V[:, 2], 4))]))
    allpts = [centers.reshape(-1, 3) + radii.max(), centers.reshape(-1, 3) - radii.max()]
    for t in traces[:robot_idx]:
        allpts.append(np.c_[t.x, t.y, t.z])
    A = np.vstack(allpts)
    lo, hi = A.min(axis=0), A.max(axis=0)
    mid, half = (lo + hi) / 2, (hi - lo).max() / 2 * 1.05
    rng = [[m - half, m + half] for m in mid]
    steps = [dict(method="animate", label=str(f), args=[[str(f)], dict(mode="immediate", frame=dict(
        duration=0, redraw=True), transition=dict(duration=0))]) for f in range(len(Q))]
    fig = go.Figure(data=traces, frames=frames)
    fig.update_layout(
        title=title,
        scene=dict(xaxis=dict(range=rng[0], title="x (m)"), yaxis=dict(range=rng[1], title="y (m)"),
                   zaxis=dict(range=rng[2], title="z (m)"), aspectmode="cube"),
        margin=dict(l=0, r=0, t=40, b=0),
        updatemenus=[dict(type="buttons", showactive=False, x=0.05, y=0.05, buttons=[
            dict(label="Play", method="animate",
                 args=[None, dict(frame=dict(duration=duration_ms, redraw=True), fromcurrent=True,
                                  transition=dict(duration=0))]),
            dict(label="Pause", method="animate", args=[[None], dict(mode="immediate", frame=dict(
                duration=0, redraw=False))]),
        ])],
        sliders=[dict(active=0, steps=steps, x=0.2, len=0.75, y=0.05, currentvalue=dict(prefix="frame "))],
    )
    if out is not None:
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(out.name + ".part")
        fig.write_html(tmp, include_plotlyjs=True, full_html=True, auto_play=False, post_script=_POST_SCRIPT,
                       config=dict(responsive=True, displaylogo=False))
        os.replace(tmp, out)
    return fig


def html_summary_script() -> str:
    """The JavaScript snippet that writes the render summary (exposed for tests and docs)."""
    return _POST_SCRIPT


def parse_render_summary(dom: str) -> dict | None:
    """The ``data-gcsbridge`` JSON that the page's script writes into ``<body>`` (from a dumped DOM)."""
    import html
    import re

    m = re.search(r'data-gcsbridge="([^"]*)"', dom)
    if not m:
        return None
    return json.loads(html.unescape(m.group(1)))
