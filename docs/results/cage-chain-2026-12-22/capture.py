"""Capture the first ``inflation_failed`` pair of one cage trial (RRT-C GCS-Bridging, default fidelity).

Rebuilds the trial exactly as :func:`gcsbridge.bench.bridging.bridging_trial` does (problem stream
``(seed, trial, 0)``, initial map ``(seed, trial, 1)``, bridging ``(seed, trial, 2)``), runs the ``rrtc``
strategy with a callback and, at the ``pair_done`` event of the first pair whose outcome is
``inflation_failed``, writes everything needed for an offline analysis to ``capture_trial<T>.npz`` and stops
the run (a private exception raised from the callback).

Usage (code of the sweep, one core)::

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=/work/sweep2 \
        python docs/results/cage-chain-2026-12-22/capture.py --trial 2
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np

from gcsbridge.bench import harness
from gcsbridge.bench.bridging import _trial_setup, bridging_options, make_config
from gcsbridge.bridging import gcs_bridging

HERE = Path(__file__).resolve().parent


class StopCapture(Exception):
    """Raised from the callback once the failing pair is saved (ends the run early)."""


def stack_regions(regions) -> dict:
    """Stack H-polyhedra ``A x <= b`` into ``A`` (rows of all), ``b`` and row offsets ``rows`` (n + 1)."""
    A = [np.asarray(R.A, float) for R in regions]
    b = [np.asarray(R.b, float) for R in regions]
    rows = np.concatenate([[0], np.cumsum([len(x) for x in b])]).astype(np.int64)
    dim = A[0].shape[1] if A else 0
    return {
        "A": np.vstack(A) if A else np.zeros((0, dim)),
        "b": np.concatenate(b) if b else np.zeros(0),
        "rows": rows,
    }


def cert_fields(results) -> dict:
    """Certificate summary of each InflationResult: certified flag and IRIS-ZO status name."""
    certified, status = [], []
    for r in results:
        c = r.certificate
        certified.append(bool(getattr(c, "certified", False)))
        st = getattr(c, "status", None)
        status.append(str(getattr(st, "name", st)))
    return {"certified": np.array(certified, bool), "status": np.array(status)}


def capture(trial: int, out: Path, max_iterations: int) -> None:
    """Run trial ``trial``'s RRT-C bridging until the first inflation_failed pair and save it to ``out``."""
    config = make_config("cage")
    seed = int(config["seed"])
    cpu0, t0 = time.process_time(), time.perf_counter()
    problem, inflator, init, base = _trial_setup(config, trial)
    graph0 = init.graph
    print(
        "initial map:",
        json.dumps({k: v for k, v in base.items() if not isinstance(v, float)}),
        f"cpu {time.process_time() - cpu0:.1f} s",
        flush=True,
    )
    init_ids = graph0.ids()
    init_regions = [graph0.region(i) for i in init_ids]
    init_seeds = [graph0.seed(i) for i in init_ids]
    committed: list[tuple[int, object]] = []  # (id, InflationResult) of earlier bridged pairs
    batches: list[tuple[int, int, int, bool]] = []  # (pair, batch, new regions, connected)

    def cb(ev) -> None:
        if ev.kind == "inflation_batch":
            batches.append((ev.iteration, ev.data.batch, ev.data.num_new_regions, ev.data.connected))
        if ev.kind != "pair_done":
            return
        att = ev.data
        print(
            f"pair {ev.iteration} {att.pair}: {att.outcome.value}, {att.num_batches} batches, "
            f"{att.seconds:.0f} s, cpu {time.process_time() - cpu0:.0f} s",
            flush=True,
        )
        if att.outcome.value == "bridged":
            committed.extend(zip(att.added_ids, att.inflation.committed))
            return
        if att.outcome.value != "inflation_failed":
            return
        bi = att.inflation
        all_ids = list(init_ids) + [i for i, _ in committed]
        all_regions = init_regions + [r.region for _, r in committed]
        all_seeds = [np.asarray(s, float) for s in init_seeds] + [
            np.asarray(r.seed, float) for _, r in committed
        ]
        g = stack_regions(all_regions)
        s = stack_regions([r.region for r in bi.staged])
        cf = cert_fields(bi.staged)
        ok_idx = [k for k in bi.inflated_indices if k not in set(bi.failed_indices)]
        np.savez_compressed(
            out,
            trial=trial,
            iteration=ev.iteration,
            pair=np.array(att.pair),
            q_a=att.q_a,
            q_b=att.q_b,
            start=problem.start,
            goal=problem.goal,
            lower=problem.checker.lower,
            upper=problem.checker.upper,
            graph_ids=np.array(all_ids),
            graph_A=g["A"],
            graph_b=g["b"],
            graph_rows=g["rows"],
            graph_seeds=np.vstack(all_seeds),
            path_raw=att.path,
            path=bi.path,
            order=np.array(bi.order),
            inflated=np.array(bi.inflated_indices),
            failed=np.array(bi.failed_indices, dtype=np.int64),
            staged_path_index=np.array(ok_idx),
            staged_A=s["A"],
            staged_b=s["b"],
            staged_rows=s["rows"],
            staged_seed=np.vstack([r.seed for r in bi.staged]),
            staged_certified=cf["certified"],
            staged_status=cf["status"],
            staged_seconds=np.array([r.seconds for r in bi.staged]),
            batches=np.array(batches),
            status=str(bi.status.value),
            num_batches=bi.num_batches,
            cpu_seconds=time.process_time() - cpu0,
            wall_seconds=time.perf_counter() - t0,
        )
        print(
            f"saved {out}: path {len(bi.path)} points, {len(bi.staged)} staged regions, failed "
            f"{list(bi.failed_indices)}",
            flush=True,
        )
        raise StopCapture

    options = bridging_options(config)
    import dataclasses

    options = dataclasses.replace(options, max_iterations=max_iterations)
    rng = np.random.default_rng(harness.trial_seed(seed, trial, 2))
    try:
        gcs_bridging(
            graph0,
            problem.checker,
            inflator,
            strategy="rrtc",
            options=options,
            executor="serial",
            rng=rng,
            start=problem.start,
            goal=problem.goal,
            callback=cb,
        )
        print("no inflation_failed pair within the budget", flush=True)
    except StopCapture:
        pass
    print(f"total cpu {time.process_time() - cpu0:.0f} s, wall {time.perf_counter() - t0:.0f} s", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trial", type=int, default=2)
    ap.add_argument("--max-iterations", type=int, default=6, help="safety budget on pairs")
    args = ap.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    capture(args.trial, HERE / f"capture_trial{args.trial}.npz", args.max_iterations)


if __name__ == "__main__":
    main()
