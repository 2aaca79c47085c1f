"""The sweep runner behind ``gcsbridge bench bridging`` (and any other trial-by-trial experiment).

A *sweep* runs ``trials`` independent trials; each trial produces one record per *unit* (for Table II a unit
is a reconnection strategy, so the strategies of one trial run on the identical initial map: a paired
comparison) or a single *skip* record (for Table II: start and goal already connected in the initial map).

Results file format (``results.jsonl``, one JSON object per line)
-----------------------------------------------------------------
- line 1, the header: ``{"kind": "header", "format": "gcsbridge-sweep/1", "name", "config", "config_hash",
  "trial_fn", "created", "gcsbridge_version"}``. ``config_hash`` is the SHA-256 of the canonical JSON of
  ``config`` (sorted keys); the number of trials and the list of units are *not* part of it, so a finished
  sweep can be extended with more trials or another strategy.
- then ``{"kind": "result", "trial": t, "unit": u, ...}`` for each finished (trial, unit) and
  ``{"kind": "skip", "trial": t, "reason": ..., ...}`` for a skipped trial.

Each line is written with one ``write`` call, flushed and ``fsync``-ed as soon as it is known, so a killed run
loses at most the trials in progress. Rerunning the same sweep resumes: finished (trial, unit) pairs are not
run again. A file whose header hash differs, or with a line that is not a valid record, raises
:class:`~gcsbridge.errors.FileFormatError` naming the file and line; existing results are never overwritten.
The only repair done automatically is for a *torn* last line (no final newline, not valid JSON: the write of a
killed run): its bytes are moved to ``results.jsonl.torn`` and the file is truncated to its last complete
line.

Parallelism: ``jobs=N`` runs trials on a local process pool; ``executor=`` accepts any
:class:`concurrent.futures.Executor` (a ``dask.distributed`` cluster through
``Client(address).get_executor()``, see :func:`make_executor`). Trials are independent and seeded by
``(seed, trial)`` only, so the records do not depend on the executor or on the order in which trials finish.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import datetime as _dt
import hashlib
import importlib
import json
import logging
import math
import os
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from .._lp import reset_solver_caches
from .._validation import check_scalar
from ..errors import FileFormatError, InvalidInputError
from ..progress import Progress, ProgressLogHandler, hms

__all__ = ["FORMAT", "RESULTS_NAME", "LOG_NAME", "TrialFn", "SweepFile", "SweepReport", "Progress",
           "ResultsWriter", "config_hash", "trial_seed", "to_jsonable", "read_results", "open_results",
           "make_executor", "run_sweep", "iter_units", "resolve_fn", "synthetic_trial", "region_arrays",
           "write_npz"]

logger = logging.getLogger(__name__)

FORMAT = "gcsbridge-sweep/1"
RESULTS_NAME = "results.jsonl"
LOG_NAME = "sweep.log"

TrialFn = Callable[[Mapping[str, Any], int, Sequence[str]], Iterable[dict]]
"""``trial_fn(config, trial, units)`` yields records: ``{"kind": "result", "unit": u, ...}`` for each unit it
runs, or one ``{"kind": "skip", "reason": ...}``. It must be a module-level function (it is pickled by
name)."""


# ------------------------------------------------------------------------------------------------------------
# configuration hashing and JSON helpers
# ------------------------------------------------------------------------------------------------------------
def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, dataclasses, enums, tuples and paths into plain JSON values."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "value") and hasattr(obj, "name") and type(obj).__module__ != "builtins":  # enum
        return to_jsonable(obj.value)
    if obj is None or isinstance(obj, (bool, int, str)):
        return obj
    return repr(obj)


def region_arrays(regions: Sequence[Any]) -> dict[str, np.ndarray]:
    """``{"A_k": A, "b_k": b}`` (float64) of every region ``k``: how the ``.npz`` result files store a map."""
    out: dict[str, np.ndarray] = {}
    for k, R in enumerate(regions):
        out[f"A_{k}"], out[f"b_{k}"] = np.asarray(R.A, float), np.asarray(R.b, float)
    return out


def write_npz(path: str | os.PathLike, **arrays: Any) -> Path:
    """Write ``arrays`` to the compressed ``.npz`` file ``path`` (its folder created) through a temporary file
    beside it, so a stop while writing leaves the previous file intact."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(path)
    return path


def config_hash(config: Mapping[str, Any]) -> str:
    """SHA-256 (hex, first 16 digits) of the canonical JSON of ``config`` (sorted keys, no whitespace)."""
    text = json.dumps(to_jsonable(config), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def trial_seed(seed: int, trial: int, *stream: int) -> np.random.SeedSequence:
    """The seed of one trial: ``SeedSequence(seed, spawn_key=(trial, *stream))``.

    It depends only on the sweep seed and the trial index (and an optional sub-stream), never on the number of
    trials or the executor, so trial ``t`` of a 10-trial and of a 100-trial sweep are the same trial.
    """
    return np.random.SeedSequence(int(seed), spawn_key=(int(trial), *map(int, stream)))


def _fn_name(fn: Callable) -> str:
    return f"{fn.__module__}:{fn.__qualname__}"


def resolve_fn(name: str) -> Callable:
    """Import ``"package.module:function"``."""
    mod, _, qual = name.partition(":")
    obj: Any = importlib.import_module(mod)
    for part in qual.split("."):
        obj = getattr(obj, part)
    return obj


# ------------------------------------------------------------------------------------------------------------
# the results file
# ------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SweepFile:
    """The parsed content of a results file."""

    path: Path
    header: dict
    records: list[dict]

    def done(self) -> dict[int, set[str] | None]:
        """Finished work: ``trial -> set of finished units`` (``None``: a skipped trial, all units done)."""
        out: dict[int, set[str] | None] = {}
        for r in self.records:
            t = int(r["trial"])
            if r["kind"] == "skip":
                out[t] = None
            elif out.get(t, set()) is not None:
                out.setdefault(t, set()).add(str(r["unit"]))
        return out

    @property
    def results(self) -> list[dict]:
        return [r for r in self.records if r["kind"] == "result"]

    @property
    def skips(self) -> list[dict]:
        return [r for r in self.records if r["kind"] == "skip"]


def _check_record(rec: Any, where: str) -> dict:
    if not isinstance(rec, dict):
        raise FileFormatError(f"{where}: expected a JSON object, got {type(rec).__name__}")
    kind = rec.get("kind")
    if kind not in ("result", "skip"):
        raise FileFormatError(f"{where}: expected kind 'result' or 'skip', got {kind!r}")
    if not isinstance(rec.get("trial"), int) or rec["trial"] < 0:
        raise FileFormatError(f"{where}: 'trial' must be a non-negative integer, got {rec.get('trial')!r}")
    if kind == "result" and not isinstance(rec.get("unit"), str):
        raise FileFormatError(f"{where}: a result record needs a string 'unit', got {rec.get('unit')!r}")
    return rec


def read_results(path: str | os.PathLike, *, allow_torn_tail: bool = True) -> SweepFile:
    """Parse a results file, validating every line.

    Raises
    ------
    FileFormatError
        The file is empty, does not start with a header, or a line is not a valid record (the message names
        the line). A torn last line (no final newline and not valid JSON) is ignored when ``allow_torn_tail``.
    """
    path = Path(path)
    data = path.read_bytes()
    if not data.strip():
        raise FileFormatError(f"{path}: empty results file (no header line)")
    lines = data.split(b"\n")
    torn = lines[-1] != b""  # the last line has no newline
    header: dict | None = None
    records: list[dict] = []
    for k, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        try:
            rec = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            if torn and k == len(lines) and allow_torn_tail and header is not None:
                logger.warning("%s: ignoring a torn last line (%d bytes) from an interrupted run", path,
                               len(raw))
                break
            raise FileFormatError(
                f"{path}, line {k}: not valid JSON ({exc}); the file is corrupt. Move it away or choose "
                "another --out folder; gcsbridge never overwrites existing results"
            ) from None
        where = f"{path}, line {k}"
        if header is None:
            if not (isinstance(rec, dict) and rec.get("kind") == "header"):
                raise FileFormatError(f"{where}: expected the header line first, got {str(raw[:80])}")
            if rec.get("format") != FORMAT:
                raise FileFormatError(f"{where}: unknown results format {rec.get('format')!r}, expected "
                                      f"{FORMAT!r}")
            header = rec
            continue
        records.append(_check_record(rec, where))
    assert header is not None
    return SweepFile(path, header, records)


def _repair_torn_tail(path: Path) -> None:
    """Move a torn last line (a killed writer's partial record) to ``<path>.torn`` and truncate the file."""
    data = path.read_bytes()
    if not data or data.endswith(b"\n"):
        return
    cut = data.rfind(b"\n") + 1
    tail = data[cut:]
    try:
        json.loads(tail)
    except (json.JSONDecodeError, UnicodeDecodeError):
        with open(str(path) + ".torn", "ab") as f:
            f.write(tail + b"\n")
        with open(path, "r+b") as f:
            f.truncate(cut)
            f.flush()
            os.fsync(f.fileno())
        logger.warning("%s: moved a torn last line to %s.torn", path, path)
    else:  # complete JSON without its newline: add the newline
        with open(path, "ab") as f:
            f.write(b"\n")
            f.flush()
            os.fsync(f.fileno())


class ResultsWriter:
    """Append-only writer: one ``write`` + ``flush`` + ``fsync`` per record; holds an exclusive ``flock``."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._f = open(path, "a", encoding="utf-8")
        try:
            import fcntl

            fcntl.flock(self._f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # pragma: no cover - not POSIX
            pass
        except OSError:
            self._f.close()
            raise InvalidInputError(f"{path} is being written by another running sweep") from None

    def write(self, rec: Mapping[str, Any]) -> None:
        line = json.dumps(to_jsonable(rec), sort_keys=True, allow_nan=False) + "\n"
        self._f.write(line)
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> "ResultsWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_results(path: Path, name: str, config: Mapping[str, Any], trial_fn: str) -> SweepFile:
    """Create the results file with its header, or open an existing one after checking its config hash."""
    h = config_hash(config)
    if path.exists() and path.stat().st_size > 0:
        sf = read_results(path)
        if sf.header.get("config_hash") != h or sf.header.get("name") != name:
            old = sf.header.get("config", {})
            new = to_jsonable(config)
            diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise FileFormatError(
                f"{path} holds results of another configuration (benchmark {sf.header.get('name')!r}, hash "
                f"{sf.header.get('config_hash')}; this run: {name!r}, hash {h}; differing keys: {diff}). "
                "Choose another --out folder or move the file away; existing results are never overwritten"
            )
        _repair_torn_tail(path)
        return read_results(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = {
        "kind": "header",
        "format": FORMAT,
        "name": name,
        "config": to_jsonable(config),
        "config_hash": h,
        "trial_fn": trial_fn,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "gcsbridge_version": _version(),
    }
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(json.dumps(header, sort_keys=True) + "\n")
        f.flush()
        os.fsync(f.fileno())
    return SweepFile(path, header, [])


def _version() -> str:
    from .. import __version__

    return __version__


# ------------------------------------------------------------------------------------------------------------
# progress bar: gcsbridge.progress.Progress (stderr, no dependency), re-exported here
# ------------------------------------------------------------------------------------------------------------
_hms = hms


# ------------------------------------------------------------------------------------------------------------
# executors
# ------------------------------------------------------------------------------------------------------------
def make_executor(address: str | None = None, jobs: int = 1) -> tuple[cf.Executor | None, Callable[[], None]]:
    """Build the executor of a sweep and return ``(executor, close)``.

    ``address`` is a ``dask.distributed`` scheduler address (``tcp://host:8786``) or ``"local"`` /
    ``"local:N"`` for a :class:`~dask.distributed.LocalCluster` of ``N`` worker processes; ``None`` uses a
    local process pool of ``jobs`` workers, or no executor at all (serial, in this process) when
    ``jobs == 1``.
    """
    if address:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise InvalidInputError(
                "--executor needs dask.distributed: pip install 'gcsbridge[dask]' (or \"dask[distributed]\")"
            ) from None
        if address == "local" or address.startswith("local:"):
            n = int(address.partition(":")[2] or max(jobs, 1))
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)

            def close() -> None:
                client.close()
                cluster.close()
        else:
            client = Client(address)
            close = client.close
        return client.get_executor(), close
    jobs = check_scalar(jobs, "jobs", int, min_val=1)
    if jobs == 1:
        return None, lambda: None
    ex = cf.ProcessPoolExecutor(max_workers=jobs)
    return ex, lambda: ex.shutdown(wait=True, cancel_futures=True)


# ------------------------------------------------------------------------------------------------------------
# the sweep
# ------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SweepReport:
    """What :func:`run_sweep` did: counts of (trial, unit) work items and the results file."""

    path: Path
    log_path: Path
    num_trials: int
    num_done_before: int  # trials complete before this run
    num_run: int  # trials run now
    num_records: int  # records written now
    num_errors: int  # trials whose trial_fn raised (nothing written for them; rerun retries them)
    seconds: float

    def __repr__(self) -> str:
        return (f"SweepReport(path={str(self.path)!r}, trials={self.num_trials}, done "
                f"before={self.num_done_before}, run={self.num_run}, records={self.num_records}, "
                f"errors={self.num_errors}, {hms(self.seconds)} (m:ss))")

    def summary(self) -> str:
        """One line per count, plus the files."""
        return "\n".join([f"sweep: {self.num_trials} trials; {self.num_done_before} finished before, "
                          f"{self.num_run} run now, {self.num_errors} raised; {self.num_records} records in "
                          f"{hms(self.seconds)}", f"  results: {self.path}", f"  log: {self.log_path}"])


def _collect(trial_fn: Callable | str, config: Mapping[str, Any], trial: int,
             units: Sequence[str]) -> list[dict]:
    """Run one trial to the end (in a worker) and return all its records."""
    fn = resolve_fn(trial_fn) if isinstance(trial_fn, str) else trial_fn
    reset_solver_caches()  # trial t must not depend on what this worker solved before
    return list(fn(config, trial, list(units)))


def _stamp(rec: Mapping[str, Any], trial: int, units: Sequence[str]) -> dict:
    rec = dict(rec)
    rec.setdefault("kind", "result")
    rec["trial"] = int(trial)
    if rec["kind"] == "result" and rec.get("unit") not in units:
        raise InvalidInputError(f"trial {trial}: record for unit {rec.get('unit')!r}, expected one of "
                                f"{list(units)}")
    return rec


def run_sweep(
    name: str,
    trial_fn: TrialFn,
    config: Mapping[str, Any],
    *,
    trials: int,
    units: Sequence[str],
    out: str | os.PathLike,
    executor: cf.Executor | None = None,
    jobs: int = 1,
    progress: bool = True,
    progress_stream: TextIO | None = None,
) -> SweepReport:
    """Run (or resume) a sweep and append its records to ``out/results.jsonl``.

    Parameters
    ----------
    name
        Benchmark name, stored in the header (a file of another benchmark is refused).
    trial_fn
        ``trial_fn(config, trial, units)`` yielding the records of one trial (see :data:`TrialFn`). A
        module-level function, so that it can be pickled for a process pool or a Dask cluster.
    config
        The JSON-serializable configuration (scene, seed, options...). Its hash identifies the results file.
    trials, units
        Trials ``0 .. trials-1``; each trial runs the units not yet finished.
    out
        The output folder (results file ``results.jsonl`` and log file ``sweep.log``).
    executor, jobs
        Any :class:`concurrent.futures.Executor`; else a process pool of ``jobs`` workers (``jobs > 1``) or
        the current process. In the current process each record is written as soon as its unit finishes;
        through an executor, when its trial finishes.

    Raises
    ------
    FileFormatError
        The results file is corrupt or belongs to another configuration (nothing is written then).
    KeyboardInterrupt
        Re-raised after the records finished so far are safely on disk.
    """
    trials = check_scalar(trials, "trials", int, min_val=0)
    jobs = check_scalar(jobs, "jobs", int, min_val=1)
    units = list(dict.fromkeys(units))
    if not units:
        raise InvalidInputError("at least one unit (strategy) is needed")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RESULTS_NAME
    log_path = out / LOG_NAME
    sf = open_results(path, name, config, _fn_name(trial_fn))

    handler = logging.FileHandler(log_path, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger("gcsbridge")
    old_level = root.level
    root.addHandler(handler)
    if root.getEffectiveLevel() > logging.INFO:
        root.setLevel(logging.INFO)

    done = sf.done()
    todo: list[tuple[int, list[str]]] = []
    for t in range(trials):
        d = done.get(t, set())
        if d is None:
            continue
        missing = [u for u in units if u not in d]
        if missing:
            todo.append((t, missing))
    n_before = trials - len(todo)
    logger.info(
        "sweep %s: %d trials x %s, %d already finished, %d to run, results in %s (config hash %s)",
        name, trials, units, n_before, len(todo), path, sf.header["config_hash"],
    )
    # the bar counts (trial, unit) items, drawn at once; its note is the latest INFO message of a gcsbridge.*
    # logger (a heartbeat inside a trial, in this process) and a ticker moves its clock on a terminal
    bar = Progress(sum(len(m) for _, m in todo), f"{name}", stream=progress_stream, enabled=progress,
                   interval=10.0)
    bar_handler = ProgressLogHandler(bar)
    if progress:
        root.addHandler(bar_handler)
        bar.start()
    t0 = time.perf_counter()
    n_records = 0
    n_errors = 0
    n_ok = 0
    writer = ResultsWriter(path)
    try:
        if executor is None and jobs > 1:
            own_executor, close = make_executor(None, jobs)
        else:
            own_executor, close = None, (lambda: None)
        ex = executor if executor is not None else own_executor
        try:
            if ex is None:
                for t, missing in todo:
                    logger.info("trial %d: running %s", t, ", ".join(missing))
                    n_units = 0
                    reset_solver_caches()  # the same records as in a fresh process or on another worker
                    try:
                        for rec in trial_fn(config, t, missing):
                            writer.write(_stamp(rec, t, missing))
                            n_records += 1
                            if rec.get("kind", "result") == "result":
                                n_units += 1
                                bar.update(1, note=f"trial {t} {rec.get('unit')} done"
                                           + (f", errors {n_errors}" if n_errors else ""))
                        n_ok += 1
                    except Exception:  # a bug in a trial: log, continue, retry on the next run
                        n_errors += 1
                        logger.error("trial %d raised:\n%s", t, traceback.format_exc())
                    if n_units < len(missing):  # skipped (or raised): its remaining units are done with
                        bar.update(len(missing) - n_units, note=f"errors {n_errors}" if n_errors else None)
            else:
                futures = {ex.submit(_collect, trial_fn, config, t, missing): (t, missing)
                           for t, missing in todo}
                try:
                    for fut in cf.as_completed(futures):
                        t, missing = futures[fut]
                        try:
                            recs = fut.result()
                        except Exception:
                            n_errors += 1
                            logger.error("trial %d raised:\n%s", t, traceback.format_exc())
                        else:
                            for rec in recs:
                                writer.write(_stamp(rec, t, missing))
                                n_records += 1
                            n_ok += 1
                        bar.update(len(missing), note=f"trial {t} done" + (f", errors {n_errors}" if n_errors
                                                                             else ""))
                except BaseException:
                    for fut in futures:
                        fut.cancel()
                    raise
        finally:
            close()
    except KeyboardInterrupt:
        logger.warning("sweep %s interrupted: %d records written in this run; rerun to resume", name,
                       n_records)
        raise
    finally:
        writer.close()
        root.removeHandler(bar_handler)
        bar.close()
        logger.info("sweep %s: %d trials run, %d records written, %d errors, %.1f s",
                    name, n_ok, n_records, n_errors, time.perf_counter() - t0)
        root.removeHandler(handler)
        handler.close()
        root.setLevel(old_level)
    return SweepReport(path, log_path, trials, n_before, n_ok, n_records, n_errors, time.perf_counter() - t0)


def iter_units(records: Iterable[dict], unit: str) -> Iterator[dict]:
    """The result records of one unit."""
    return (r for r in records if r.get("kind") == "result" and r.get("unit") == unit)


# ------------------------------------------------------------------------------------------------------------
# a synthetic trial (tests, docs and a self-check of the harness; no robot, no solver)
# ------------------------------------------------------------------------------------------------------------
def synthetic_trial(config: Mapping[str, Any], trial: int, units: Sequence[str]) -> Iterator[dict]:
    """A deterministic stand-in trial: skips every ``config["skip_every"]``-th trial, else yields one record
    per unit with a seeded ``seconds`` and ``delta_regions`` and ``success`` drawn with probability
    ``config["p"][unit]``."""
    rng = np.random.default_rng(trial_seed(int(config.get("seed", 0)), trial))
    n_regions = int(rng.integers(5, 20))
    n_comp = int(rng.integers(2, 5))
    k = int(config.get("skip_every", 0))
    if k and trial % k == 0:
        yield {"kind": "skip", "reason": "already_connected", "n_regions_init": n_regions,
               "n_components_init": 1}
        return
    for i, u in enumerate(units):
        r = np.random.default_rng(trial_seed(int(config.get("seed", 0)), trial, 1 + sum(map(ord, u))))
        p = float(dict(config.get("p", {})).get(u, 0.9))
        yield {
            "kind": "result", "unit": u, "strategy": u, "scene": config.get("scene", "synthetic"),
            "success": bool(r.random() < p), "status": "ok",
            "n_regions_init": n_regions, "n_components_init": n_comp,
            "delta_regions": int(r.integers(0, 6)), "seconds": float(r.gamma(2.0, 1.0)),
        }
