"""One place for the checks of user-given scalars (options fields, function arguments).

Every options class and public function checks its scalars with :func:`check_scalar` (or
:func:`check_options_fields`), so every error has the same form and names what the user passed::

    InvalidInputError: LocalRRTCOptions.n_maxiter must be an int >= 1, got 0

The model is scikit-learn's ``check_scalar(x, name, target_type, min_val, max_val)``; the differences are
ours: ``bool`` is never accepted where a number is asked for (``True`` is an ``int`` in Python, and
``n_restart=True`` is a bug), an integral float such as ``3.0`` is accepted for an ``int`` field and returned
as ``int``, NaN and ±inf are refused unless ``finite=False`` (an infinite bound is then allowed, NaN never),
and ``None`` is allowed only where ``optional=True``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any

from .errors import InvalidInputError

__all__ = ["check_scalar", "check_options_fields", "check_instance"]


def _bound_text(kind: str, min_val, max_val, include_min: bool, include_max: bool) -> str:
    parts = []
    if min_val is not None:
        parts.append(f"{'>=' if include_min else '>'} {min_val:g}")
    if max_val is not None:
        parts.append(f"{'<=' if include_max else '<'} {max_val:g}")
    return f"{kind} " + " and ".join(parts) if parts else kind


def check_scalar(
    value: Any,
    name: str,
    kind: type = float,
    *,
    min_val: float | None = None,
    max_val: float | None = None,
    include_min: bool = True,
    include_max: bool = True,
    optional: bool = False,
    finite: bool = True,
):
    """Check one scalar and return it as ``kind`` (``int`` or ``float``); raise :class:`InvalidInputError`.

    Parameters
    ----------
    value
        What the user passed.
    name
        How the error names it, e.g. ``"LocalRRTCOptions.n_maxiter"`` or ``"max_time"``.
    kind
        ``int`` (integral values only; ``3.0`` is accepted and returned as ``3``) or ``float``.
    min_val, max_val, include_min, include_max
        Bounds, closed unless ``include_min`` / ``include_max`` is False.
    optional
        Accept ``None`` (returned as ``None``).
    finite
        Refuse ±inf (NaN is always refused).

    Returns
    -------
    int, float or None
        ``value`` converted to ``kind``.
    """
    if kind not in (int, float):
        raise TypeError(f"check_scalar: kind must be int or float, got {kind!r}")
    if value is None:
        if optional:
            return None
    kind_text = "an int" if kind is int else ("a finite number" if finite else "a number")
    what = _bound_text(kind_text, min_val, max_val, include_min, include_max)
    what += " (or None)" if optional else ""
    bad = InvalidInputError(f"{name} must be {what}, got {value!r}")
    if value is None or isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise bad
    x = float(value)
    if math.isnan(x) or (finite and math.isinf(x)):
        raise bad
    if kind is int:
        if math.isinf(x) or x != math.floor(x):
            raise bad
        out: int | float = int(value)
    else:
        out = x
    if min_val is not None and (out < min_val if include_min else out <= min_val):
        raise bad
    if max_val is not None and (out > max_val if include_max else out >= max_val):
        raise bad
    return out


def check_instance(value: Any, name: str, types: type | tuple[type, ...], *, optional: bool = False):
    """Check ``isinstance(value, types)`` (or ``None`` where ``optional``) and return ``value``."""
    if value is None and optional:
        return None
    if not isinstance(value, types):
        names = " or ".join(t.__name__ for t in (types if isinstance(types, tuple) else (types,)))
        none = " (or None)" if optional else ""
        raise InvalidInputError(f"{name} must be of type {names}{none}, got {value!r}")
    return value


def check_options_fields(options: Any, **rules: dict[str, Any]) -> None:
    """Check several fields of a (frozen or not) dataclass with :func:`check_scalar`, in place.

    ``rules`` maps a field name to the keyword arguments of :func:`check_scalar` (``kind``, bounds, ...).
    The error names the field as ``ClassName.field``. A checked value is written back converted
    (``3.0 -> 3``), with ``object.__setattr__`` so that frozen dataclasses work too. Meant for
    ``__post_init__``::

        def __post_init__(self):
            check_options_fields(self, n_maxiter=dict(kind=int, min_val=1),
                                 witness_step=dict(min_val=0, include_min=False))
    """
    if not dataclasses.is_dataclass(options):
        raise TypeError(f"check_options_fields expects a dataclass instance, got {type(options)!r}")
    cls = type(options).__name__
    for field, kw in rules.items():
        value = check_scalar(getattr(options, field), f"{cls}.{field}", **kw)
        object.__setattr__(options, field, value)
