"""Ablation: BinaryInflation with ``skip_covered_points=True``, paired with the default-fidelity sweep.

Usage (repository root; resumable: trials already in ``results.jsonl`` are skipped)::

    OPENBLAS_NUM_THREADS=1 python docs/results/skip-covered-2026-12-18/run.py SCENE TRIAL [TRIAL ...]

For each trial, runs ``gcsbridge.bench.bridging.bridging_trial`` with the configuration of the sweep in
``docs/results/table2-default-2026-12-18/`` (protocol 2, Drake's default IRIS-ZO options, ``--max-time 900``)
except ``BinaryInflationOptions.skip_covered_points=True``: a path point already inside an existing or staged
region is not inflated. Same scene, initial map and random streams as the sweep's trial, so each record pairs
with the sweep's record of the same (scene, trial, strategy). Strategies: rrtc and hybrid (DirectLine's
bridges are two-point lines whose interior points are rarely covered). Records go to ``results.jsonl`` here,
one JSON line per strategy, with the commit.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from gcsbridge.bench.bridging import bridging_trial, make_config

HERE = Path(__file__).parent
STRATEGIES = ["rrtc", "hybrid"]


def main() -> None:
    scene, trials = sys.argv[1], [int(t) for t in sys.argv[2:]]
    out = HERE / "results.jsonl"
    done = set()
    if out.exists():
        for line in out.read_text().splitlines():
            r = json.loads(line)
            done.add((r["scene"], r["trial"], r["strategy"]))
    commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True,
                            cwd=HERE).stdout.strip()
    cfg = make_config(scene, bridging_options={"max_time": 900.0,
                                               "binary_inflation": {"skip_covered_points": True}})
    for t in trials:
        units = [s for s in STRATEGIES if (scene, t, s) not in done]
        if not units:
            continue
        for rec in bridging_trial(cfg, t, units):
            rec.update(trial=t, commit=commit, ablation="skip_covered_points=True")
            with open(out, "a") as f:
                f.write(json.dumps(rec) + "\n")
            print(scene, t, rec.get("strategy"), rec.get("success"), rec.get("delta_regions"),
                  rec.get("num_inflations"), round(rec.get("cpu_seconds", 0), 1), flush=True)


if __name__ == "__main__":
    main()
