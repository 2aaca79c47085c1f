"""Short ``repr`` / ``summary()`` text and ``plot()`` helpers shared by the result types.

Every result type (``PlanResult``, ``GcsBridgingResult``, ``GcsTrajoptResult``, ``IrisZoResult``,
``TimeSplit``, ``RRTConnectResult``, ...) prints on one screen: status, counts, cost and rounded times; arrays
are shown as their shape (``<array 12x7>``), sequences of objects as their length (``[12 HPolyhedron]``),
nested results by their own short form. ``summary()`` is a few labelled lines. ``plot()`` imports
:mod:`gcsbridge.viz` (matplotlib) only when called.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["fmt", "dataclass_repr", "dataclass_summary", "seconds", "trajectory", "MAX_REPR"]

MAX_REPR = 1500
"""Upper bound on the length of a result's ``repr`` (characters): about one screen."""


def seconds(x: Any) -> str:
    """A duration rounded for people: ``0.000678 -> '0.0007 s'``, ``12.345 -> '12.3 s'``, ``nan -> '-'``."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(v):
        return "-"
    if abs(v) >= 100:
        return f"{v:.0f} s"
    if abs(v) >= 1:
        return f"{v:.1f} s"
    return f"{v:.2g} s"


def trajectory(traj: Any) -> str:
    """``"None"`` or ``"<duration> s, <segments> segments"``: a trajectory inside a result's one-line repr."""
    return "None" if traj is None else f"{traj.duration:.3g} s, {traj.num_segments} segments"


def fmt(v: Any, depth: int = 0) -> str:
    """A short text for one field value (no raw arrays; floats to 4 significant digits)."""
    if isinstance(v, enum.Enum):
        return v.name
    if v is None or isinstance(v, bool):
        return repr(v)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return "nan" if math.isnan(f) else f"{f:.4g}"
    if isinstance(v, str):
        return repr(v if len(v) <= 60 else v[:57] + "...")
    if isinstance(v, np.ndarray):
        return "<array " + "x".join(map(str, v.shape)) + ">" if v.ndim else fmt(v.item())
    if isinstance(v, (list, tuple, frozenset, set)):
        items = list(v)
        if not items:
            return "()" if isinstance(v, tuple) else "[]"
        if len(items) <= 4 and all(isinstance(x, (int, float, np.integer, np.floating, bool, enum.Enum, str))
                                   for x in items):
            text = ", ".join(fmt(x, depth + 1) for x in items)
            return f"({text})" if isinstance(v, tuple) else f"[{text}]"
        kinds = {type(x).__name__ for x in items}
        kind = kinds.pop() if len(kinds) == 1 else "items"
        if kind == "ndarray":
            kind = "arrays"
        return f"[{len(items)} {kind}]"
    if isinstance(v, Mapping):
        return f"{{{len(v)} keys}}"
    if depth >= 2:
        return f"{type(v).__name__}(...)"
    try:
        text = repr(v)
    except Exception:  # pragma: no cover - a broken repr must not break ours
        text = f"{type(v).__name__}(...)"
    return text if len(text) <= 160 else f"{type(v).__name__}(...)"


def dataclass_repr(obj: Any, fields: list[str] | None = None) -> str:
    """``Type(field=value, ...)`` of a dataclass with :func:`fmt` values (``fields``: which, in order)."""
    names = fields if fields is not None else [f.name for f in dataclasses.fields(obj) if f.repr]
    text = f"{type(obj).__name__}(" + ", ".join(f"{n}={fmt(getattr(obj, n), 1)}" for n in names) + ")"
    return text if len(text) <= MAX_REPR else text[: MAX_REPR - 4] + "...)"


def dataclass_summary(obj: Any, title: str | None = None, fields: list[str] | None = None) -> str:
    """``title`` then one ``  name: value`` line per field."""
    names = fields if fields is not None else [f.name for f in dataclasses.fields(obj) if f.repr]
    lines = [title or type(obj).__name__]
    for n in names:
        lines.append(f"  {n}: {fmt(getattr(obj, n), 1)}")
    return "\n".join(lines)
