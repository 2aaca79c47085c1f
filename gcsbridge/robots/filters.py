"""Robot-environment collision filters of the bimanual iiwa scene (gcs-science-robotics
``filterCollsionGeometry``).

The bimanual scene of Marcucci et al. (2023) excludes some robot-link / obstacle pairs from collision
checking; the filters refer to obstacle *names*, so they are returned as ``(obstacle_name, link_name)`` pairs
for the ``ignored_obstacle_links`` argument of :class:`~gcsbridge.collision.SphereRobotChecker` and
:class:`~gcsbridge.collision.FclChecker`.
"""

from __future__ import annotations

from typing import Iterable

__all__ = ["dual_iiwa_obstacle_filters"]


def dual_iiwa_obstacle_filters(*, shelves: Iterable[str] = (), bin_right: Iterable[str] = (),
                               bin_left: Iterable[str] = (),
                               table: Iterable[str] = ()) -> list[tuple[str, str]]:
    """``(obstacle name, link name)`` pairs ignored in the bimanual iiwa scene (both arms, mirrored).

    * shelves vs links 0-3 (they share a filter group);
    * own-side bin (right bin for arm 1 at y = 0, left bin for arm 2 at y = 0.5) vs links 0 and 2 (link 1 is
      missed by a typo in the original, kept here);
    * far bin vs links 0-4;
    * table vs links 0 and 2.
    """
    shelves, bin_right, bin_left, table = (list(x) for x in (shelves, bin_right, bin_left, table))
    out: list[tuple[str, str]] = []

    def links(prefix: str, ids) -> list[str]:
        return [f"{prefix}iiwa_link_{i}" for i in ids]

    for prefix, own, far in (("iiwa1_", bin_right, bin_left), ("iiwa2_", bin_left, bin_right)):
        out += [(o, ln) for o in shelves for ln in links(prefix, range(4))]
        out += [(o, ln) for o in own for ln in links(prefix, (0, 2))]
        out += [(o, ln) for o in far for ln in links(prefix, range(5))]
        out += [(o, ln) for o in table for ln in links(prefix, (0, 2))]
    return out
