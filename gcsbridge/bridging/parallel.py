"""Parallel region inflation: the ``ParallelInflation`` step of Algorithm 3 (line 4).

The paper inflates a batch of path points at once, "each worker process executes the IRIS inflation algorithm
using an independent robot context" (Section III.C). Here a batch is a list of :class:`InflationTask` objects
and :func:`run_inflation_tasks` runs them through one of

``"serial"``
    in this process, one after the other (the reference behaviour, no pickling);
:class:`InflationPool`
    a process pool whose workers each receive the inflator (and with it the collision checker) **once**,
    through the pool initializer, not once per task: this is the "independent robot context" of the paper;
any :class:`concurrent.futures.Executor`
    a user's thread or process pool, or a Dask/Ray executor with the same interface: the inflator is sent with
    every task (pickled for process pools), which is simple and correct but slower than
    :class:`InflationPool`.

Determinism: every task carries its own random stream (a spawned :class:`numpy.random.Generator`, keyed by the
task's position in the binary order, see :func:`gcsbridge.bridging.inflation.binary_inflation`) and the
outcomes are returned in submission order, so the same seed gives the same regions whatever the executor.

Errors: a seed found in collision by the inflator (:class:`~gcsbridge.errors.InCollisionError`) is not fatal,
the task yields no region and the outcome says why (so are other input errors of the inflator about a seed
when the caller passes ``skip_invalid_seeds=True``); any other exception in a worker is re-raised in the
caller as :class:`ParallelInflationError`, chained to the original, naming the task and the seed. Nothing is
committed by this module, so an error here leaves every input unchanged.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import logging
import multiprocessing
import os
import time
from typing import Sequence, Union

import numpy as np

from .. import _repr
from .._validation import check_scalar
from ..errors import GcsBridgeError, InCollisionError, InvalidInputError, SolverError
from ..iris.base import InflationResult, RegionInflator, as_inflation_result
from ..sets import HPolyhedron

__all__ = [
    "ExecutorLike",
    "InflationOutcome",
    "InflationPool",
    "InflationTask",
    "ParallelInflationError",
    "default_num_workers",
    "resolve_executor",
    "run_inflation_tasks",
]

log = logging.getLogger(__name__)

ExecutorLike = Union[None, str, "InflationPool", concurrent.futures.Executor]
"""What the ``executor=`` arguments accept: ``None`` (a default :class:`InflationPool`, created lazily),
``"serial"``, ``"process"`` (same as ``None``), an :class:`InflationPool`, or any
:class:`concurrent.futures.Executor`."""

Runner = Union[str, "InflationPool", concurrent.futures.Executor]
"""A resolved executor (what :func:`resolve_executor` returns): ``"serial"``, an :class:`InflationPool` or an
:class:`concurrent.futures.Executor`."""


class ParallelInflationError(GcsBridgeError, RuntimeError):
    """A region inflation raised an exception (in a worker or in this process); the message names the task."""


@dataclasses.dataclass(frozen=True)
class InflationTask:
    """One inflation of Algorithm 3, line 4: grow a region at ``seed`` inside ``domain`` with stream ``rng``.

    Attributes
    ----------
    index : int
        The task's key: the position of its path point in the binary order ``O`` (Algorithm 3, line 1).
    path_index : int
        Index ``k`` of the path point ``q_k`` of Eq. (9) used as the seed.
    seed : numpy.ndarray, shape (dim,)
        The seed configuration ``q_k``.
    domain : HPolyhedron
        The inflation domain (the joint-limit box).
    rng : numpy.random.Generator
        This task's own random stream (spawned by the caller).
    """

    index: int
    path_index: int
    seed: np.ndarray
    domain: HPolyhedron
    rng: np.random.Generator

    def __repr__(self) -> str:
        return _repr.dataclass_repr(self, ["index", "path_index", "seed", "domain"])


@dataclasses.dataclass(frozen=True)
class InflationOutcome:
    """What became of an :class:`InflationTask`.

    Attributes
    ----------
    index, path_index : int
        Copied from the task.
    result : InflationResult or None
        The region with its certificate, or ``None`` when the inflator refused the seed.
    reason : str
        Empty on success; otherwise why no region was made.
    seconds : float
        Wall time of the inflation inside the worker (s).
    error : InvalidInputError or None
        The inflator's input error for this seed (``InCollisionError`` or another
        :class:`~gcsbridge.errors.InvalidInputError`, e.g. IRIS-ZO's "centre within the margin of an
        obstacle").
    """

    index: int
    path_index: int
    result: InflationResult | None
    reason: str = ""
    seconds: float = 0.0
    error: Exception | None = None

    __repr__ = _repr.dataclass_repr


def _execute(inflator: RegionInflator, task: InflationTask) -> InflationOutcome:
    """Run one task with ``inflator`` (in whichever process this is called)."""
    t0 = time.perf_counter()
    try:
        out = inflator.inflate(task.seed, task.domain, rng=task.rng)
    except (InvalidInputError, SolverError) as exc:  # refused seed or failed program: the caller decides
        if isinstance(exc, InCollisionError):
            what = "seed in collision"
        elif isinstance(exc, SolverError):
            what = "inflator's convex program failed"
        else:
            what = "inflator refused the seed"
        return InflationOutcome(task.index, task.path_index, None, f"{what}: {exc}", time.perf_counter() - t0,
                                exc)
    res = as_inflation_result(out, task.seed, getattr(inflator, "name", type(inflator).__name__))
    return InflationOutcome(task.index, task.path_index, res, "", time.perf_counter() - t0)


# --------------------------------------------------------------------------------------------- worker side
_WORKER_INFLATOR: RegionInflator | None = None


def _init_worker(inflator: RegionInflator) -> None:
    """Pool initializer: keep this worker's own copy of the inflator (built once per worker process)."""
    global _WORKER_INFLATOR
    _WORKER_INFLATOR = inflator


def _execute_in_worker(task: InflationTask) -> InflationOutcome:
    if _WORKER_INFLATOR is None:  # pragma: no cover - only if the initializer did not run
        raise RuntimeError("inflation worker has no inflator (pool initializer did not run)")
    return _execute(_WORKER_INFLATOR, task)


def default_num_workers() -> int:
    """Number of CPU cores this process may use (``os.sched_getaffinity`` where available), at least 1."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - non-Linux
        n = os.cpu_count() or 1
    return max(1, int(n))


class InflationPool:
    """A process pool for one inflator; each worker receives the inflator once, by the pool initializer.

    The pool starts lazily, at the first :meth:`map`, so creating one costs nothing when no inflation happens.
    Use it as a context manager or call :meth:`shutdown`.

    Parameters
    ----------
    inflator : RegionInflator
        Must be picklable (it is sent to every worker once, together with its collision checker).
    max_workers : int, optional
        Number of worker processes (default :func:`default_num_workers`).
    mp_context : str
        Start method of :mod:`multiprocessing` (default ``"spawn"``: workers do not inherit the parent's
        threads or locks, which is safe with BLAS / HiGHS / Clarabel threads; ``"fork"`` starts faster on
        Linux). With ``"spawn"`` the workers re-import the main module, so scripts need an
        ``if __name__ == "__main__":`` guard, and the inflator's class must be importable (defined in a
        module, not in ``__main__`` of a notebook).

    Examples
    --------
    >>> from gcsbridge.bridging.parallel import InflationPool
    >>> pool = InflationPool(inflator=None, max_workers=2)   # nothing started yet
    >>> pool.started
    False
    >>> pool.shutdown()
    """

    def __init__(self, inflator: RegionInflator, *, max_workers: int | None = None,
                 mp_context: str = "spawn") -> None:
        max_workers = check_scalar(max_workers, "InflationPool.max_workers", int, min_val=1, optional=True)
        if mp_context not in multiprocessing.get_all_start_methods():
            raise InvalidInputError(
                f"InflationPool: mp_context must be one of {multiprocessing.get_all_start_methods()}, "
                f"got {mp_context!r}"
            )
        self.inflator = inflator
        self.max_workers = int(max_workers) if max_workers is not None else default_num_workers()
        self.mp_context = mp_context
        self._executor: concurrent.futures.ProcessPoolExecutor | None = None

    @property
    def started(self) -> bool:
        """Whether the worker processes have been created."""
        return self._executor is not None

    def _ensure(self) -> concurrent.futures.ProcessPoolExecutor:
        if self._executor is None:
            self._executor = concurrent.futures.ProcessPoolExecutor(
                max_workers=self.max_workers,
                mp_context=multiprocessing.get_context(self.mp_context),
                initializer=_init_worker,
                initargs=(self.inflator,),
            )
        return self._executor

    def submit(self, task: InflationTask) -> concurrent.futures.Future:
        """Submit one task to the workers (starting them if needed)."""
        return self._ensure().submit(_execute_in_worker, task)

    def shutdown(self, wait: bool = True) -> None:
        """Stop the workers (if started); the pool can be used again afterwards (it restarts lazily)."""
        if self._executor is not None:
            self._executor.shutdown(wait=wait, cancel_futures=True)
            self._executor = None

    def __enter__(self) -> "InflationPool":
        return self

    def __exit__(self, *exc) -> None:
        self.shutdown()

    def __repr__(self) -> str:
        return (f"InflationPool(max_workers={self.max_workers}, mp_context={self.mp_context!r}, "
                f"started={self.started})")


def resolve_executor(executor: ExecutorLike, inflator: RegionInflator) -> tuple[Runner, bool]:
    """Turn an ``executor=`` argument into ``(runner, owned)``.

    ``owned`` is ``True`` when this call created the runner (a default :class:`InflationPool`), in which case
    the caller must shut it down when done.

    Raises
    ------
    InvalidInputError
        For an unknown string or type, or an :class:`InflationPool` built for a different inflator.
    """
    if executor is None or (isinstance(executor, str) and executor == "process"):
        return InflationPool(inflator), True
    if isinstance(executor, str):
        if executor == "serial":
            return "serial", False
        raise InvalidInputError(f"executor must be None, 'serial', 'process', an InflationPool or a "
                                f"concurrent.futures.Executor, got {executor!r}")
    if isinstance(executor, InflationPool):
        if executor.inflator is not inflator:
            raise InvalidInputError("executor: this InflationPool was built for a different inflator object")
        return executor, False
    if isinstance(executor, concurrent.futures.Executor):
        return executor, False
    raise InvalidInputError(f"executor must be None, 'serial', 'process', an InflationPool or a "
                            f"concurrent.futures.Executor, got {type(executor)!r}")


def _describe(task: InflationTask) -> str:
    seed = np.array2string(np.asarray(task.seed), precision=4, separator=", ")
    return f"inflation task {task.index} (path point {task.path_index}, seed {seed})"


def _check_outcome(out: InflationOutcome, task: InflationTask, dim: int) -> InflationOutcome:
    if out.result is not None:
        region = out.result.region
        if not isinstance(region, HPolyhedron):
            raise ParallelInflationError(f"{_describe(task)}: the inflator returned {type(region)!r}, "
                                         f"not an HPolyhedron")
        if region.ambient_dimension != dim:
            raise ParallelInflationError(f"{_describe(task)}: the inflator returned a region of dimension "
                                         f"{region.ambient_dimension}, expected {dim}")
    return out


def _settle(out: InflationOutcome, task: InflationTask, dim: int, skip_invalid_seeds: bool,
            where: str) -> InflationOutcome:
    if out.error is not None and not isinstance(out.error, InCollisionError) and not skip_invalid_seeds:
        raise ParallelInflationError(
            f"{_describe(task)} failed{where}: {type(out.error).__name__}: {out.error}") from out.error
    return _check_outcome(out, task, dim)


def run_inflation_tasks(inflator: RegionInflator, tasks: Sequence[InflationTask], runner: Runner, *,
                        skip_invalid_seeds: bool = False) -> list[InflationOutcome]:
    """``ParallelInflation(M)`` (Algorithm 3, line 4): run ``tasks`` and return their outcomes in task order.

    Parameters
    ----------
    inflator : RegionInflator
        Used directly for ``"serial"`` and generic executors; an :class:`InflationPool` uses its own copies.
    tasks : sequence of InflationTask
        One batch ``M`` of the binary order.
    runner : ``"serial"``, InflationPool or concurrent.futures.Executor
        As returned by :func:`resolve_executor`.
    skip_invalid_seeds : bool
        A seed the inflator reports in collision (:class:`~gcsbridge.errors.InCollisionError`) never stops the
        batch: its outcome has no region. With ``True``, any other
        :class:`~gcsbridge.errors.InvalidInputError` of the inflator about a seed, or a
        :class:`~gcsbridge.errors.SolverError` of its convex programs at that seed, is treated the same way;
        with ``False`` (the default of this low-level function) it raises :class:`ParallelInflationError`.

    Returns
    -------
    list of InflationOutcome
        In the order of ``tasks`` (submission order), whatever order the workers finish in.

    Raises
    ------
    ParallelInflationError
        If any inflation raised (other than a seed in collision) or a worker died; chained to the cause. The
        remaining futures of the batch are cancelled.
    """
    tasks = list(tasks)
    if not tasks:
        return []
    dim = int(np.asarray(tasks[0].seed).shape[0])
    if isinstance(runner, str) and runner == "serial":
        outs = []
        for task in tasks:
            try:
                out = _execute(inflator, task)
            except Exception as exc:
                raise ParallelInflationError(
                    f"{_describe(task)} failed: {type(exc).__name__}: {exc}") from exc
            outs.append(_settle(out, task, dim, skip_invalid_seeds, ""))
        return outs
    if isinstance(runner, InflationPool):
        futures = [runner.submit(task) for task in tasks]
    elif isinstance(runner, concurrent.futures.Executor):
        futures = [runner.submit(_execute, inflator, task) for task in tasks]
    else:  # pragma: no cover - resolve_executor guards this
        raise InvalidInputError(f"unknown inflation runner {runner!r}")
    outs = []
    try:
        for task, fut in zip(tasks, futures):
            try:
                out = fut.result()
            except Exception as exc:
                raise ParallelInflationError(
                    f"{_describe(task)} failed in a worker of {type(runner).__name__}: "
                    f"{type(exc).__name__}: {exc}"
                ) from exc
            where = f" in a worker of {type(runner).__name__}"
            outs.append(_settle(out, task, dim, skip_invalid_seeds, where))
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
    return outs
