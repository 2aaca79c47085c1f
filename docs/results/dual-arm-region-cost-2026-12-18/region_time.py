"""CPU time of one default-fidelity IRIS-ZO region at a dual-arm scene's start and first goal: the cost
estimate of rows (e) and (f) at default fidelity.

Usage: ``OPENBLAS_NUM_THREADS=1 python docs/results/dual-arm-region-cost-2026-12-18/region_time.py SCENE``
(``dual_iiwa`` or ``dual_panda``). Trial 0 of seed 0 of ``gcsbridge bench bridging`` (its scene and inflator:
Drake's default ``IrisZoOptions``), domain the joint limits, ``rng=1``; prints one JSON line per seed.
"""
import json
import sys
import time

import numpy as np

from gcsbridge.bench import harness
from gcsbridge.bench.bridging import make_config, make_problem, make_trial_inflator
from gcsbridge.bridging.inflation import default_domain

scene = sys.argv[1]
cfg = make_config(scene)
problem = make_problem(scene, np.random.default_rng(harness.trial_seed(0, 0, 0)))
inflator = make_trial_inflator(cfg, problem)
dom = default_domain(inflator)
for name, q in (("start", problem.start), ("goal", problem.goal)):
    c0, t0 = time.process_time(), time.perf_counter()
    try:
        res = inflator.inflate(q, dom, rng=1)
        reg = getattr(res, "region", res)
        cert = getattr(res, "certificate", None)
        out = dict(faces=int(reg.A.shape[0]), certified=None if cert is None else bool(cert.certified))
    except Exception as e:  # recorded, not hidden
        out = dict(error=f"{type(e).__name__}: {e}")
    out.update(scene=scene, seed=name, cpu_s=round(time.process_time() - c0, 1),
               wall_s=round(time.perf_counter() - t0, 1))
    print(json.dumps(out), flush=True)
