"""Shared type aliases and small helpers for argument validation and randomness.

Randomness: every function that draws random numbers takes ``rng`` (an int seed, a
:class:`numpy.random.Generator`, a :class:`numpy.random.SeedSequence` or ``None``) and turns it into a
Generator with :func:`as_rng`; the same seed gives the same result.
"""

from __future__ import annotations

from typing import Union

import numpy as np
import numpy.typing as npt

from .errors import InvalidInputError

Config = npt.NDArray[np.float64]
"""A single configuration, shape ``(dim,)``."""
Configs = npt.NDArray[np.float64]
"""A batch of configurations, shape ``(n, dim)``."""
RngLike = Union[int, np.random.Generator, np.random.SeedSequence, None]
"""Anything :func:`as_rng` accepts."""


def as_rng(rng: RngLike) -> np.random.Generator:
    """Return ``np.random.default_rng(rng)``; a Generator is passed through unchanged (see the module
    docstring)."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is not None and not isinstance(rng, (int, np.integer, np.random.SeedSequence)):
        raise InvalidInputError(
            f"rng must be an int, a numpy Generator, a SeedSequence or None, got {type(rng)!r}"
        )
    return np.random.default_rng(rng)


def as_config(q, dim: int | None = None, name: str = "q") -> Config:
    """Validate one configuration: a finite 1-D float array of length ``dim``."""
    arr = np.asarray(q, dtype=float)
    if arr.ndim != 1:
        raise InvalidInputError(f"{name} must be a 1-D array, got shape {arr.shape}")
    if dim is not None and arr.shape[0] != dim:
        raise InvalidInputError(f"{name} must have dimension {dim}, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} contains NaN or inf: {arr}")
    return arr


def as_configs(Q, dim: int | None = None, name: str = "Q") -> Configs:
    """Validate a batch of configurations: a finite 2-D float array of shape ``(n, dim)``."""
    arr = np.asarray(Q, dtype=float)
    if arr.ndim != 2:
        raise InvalidInputError(f"{name} must be a 2-D array of shape (n, dim), got shape {arr.shape}")
    if dim is not None and arr.shape[1] != dim:
        raise InvalidInputError(f"{name} must have {dim} columns, got {arr.shape[1]}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} contains NaN or inf")
    return arr
