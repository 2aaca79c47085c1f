"""Plotting and HTML viewers. Imported lazily; algorithm code never imports this package.

- :func:`plot_regions`, :func:`plot_graph`, :func:`plot_bridge`, :func:`plot_trajectory`,
  :func:`plot_obstacles` (matplotlib, 2-D and 3-D; see :mod:`gcsbridge.viz.plots`);
  :func:`plot_joint_trajectory` (joint values against time, for arms) and :func:`plot_pair_log`
  (GCS-Bridging's pair attempts);
- :func:`animate_robot`: a self-contained HTML page animating a robot's collision spheres along a trajectory
  (plotly; see :mod:`gcsbridge.viz.animate`).

Importing ``gcsbridge.viz`` itself imports neither matplotlib nor plotly; each is imported at first use.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "plot_regions": "plots",
    "plot_graph": "plots",
    "plot_bridge": "plots",
    "plot_trajectory": "plots",
    "plot_obstacles": "plots",
    "plot_joint_trajectory": "plots",
    "plot_pair_log": "plots",
    "polytope_vertices": "plots",
    "artists_with_gid": "plots",
    "component_colors": "plots",
    "animate_robot": "animate",
    "obstacle_mesh": "animate",
    "parse_render_summary": "animate",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'gcsbridge.viz' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{mod}", __name__), name)


def __dir__() -> list[str]:
    return __all__
