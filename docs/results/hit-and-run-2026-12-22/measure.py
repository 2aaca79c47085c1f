"""Is there slack left in IRIS-ZO's hit-and-run, the largest CPU share of a default-fidelity trial?

Usage: ``OPENBLAS_NUM_THREADS=1 python docs/results/hit-and-run-2026-12-22/measure.py [SCENE]`` (default
``table_under_pick``); prints JSON lines, about 2 CPU minutes.

1. Inflate default-fidelity IRIS-ZO regions (Drake's default options, the bench's inflator for trial 0 of
   seed 0) at the scene's start, goal and 6 uniform collision-free configurations, recording the polytope
   ``P`` and the CPU time of every hit-and-run call.
2. Redundant faces: for every recorded ``P``, one LP per face (HiGHS, ``max a_i x`` over the other faces and
   ``a_i x <= b_i + 1``); a face is redundant when that maximum is below ``b_i - 1e-9``. A redundant face
   never bounds a chord, so removing it would leave the samples bit-identical; the question is how much it
   would save.
3. The kernel's chunk size: :func:`gcsbridge.sets._hit_and_run_chains` on the recorded ``P`` with the most
   faces, best of 3, against a copy with other chunk sizes and without the slack clamp test.
"""
import json
import sys
import time

import numpy as np
from scipy.optimize import linprog

import gcsbridge.iris.zo as zo
from gcsbridge.bench import harness
from gcsbridge.bench.bridging import make_config, make_problem, make_trial_inflator
from gcsbridge.bridging.inflation import default_domain
from gcsbridge.sets import HPolyhedron, _hit_and_run_chains

scene = sys.argv[1] if len(sys.argv) > 1 else "table_under_pick"
calls = []
_orig = zo.hit_and_run_samples


def _recording(P, n, **kw):
    c0 = time.process_time()
    out = _orig(P, n, **kw)
    calls.append({"A": P.A.copy(), "b": P.b.copy(), "n": n, "cpu_s": time.process_time() - c0})
    return out


zo.hit_and_run_samples = _recording
problem = make_problem(scene, np.random.default_rng(harness.trial_seed(0, 0, 0)))
inflator = make_trial_inflator(make_config(scene), problem)
dom = default_domain(inflator)
X = dom.hit_and_run(2000, rng=3)
seeds = [problem.start, problem.goal] + list(X[problem.checker.are_free(X)][:6])
for k, q in enumerate(seeds):
    first, c0 = len(calls), time.process_time()
    try:
        reg = getattr(inflator.inflate(q, dom, rng=1), "region", None)
        faces = None if reg is None else int(reg.A.shape[0])
        err = None
    except Exception as exc:  # recorded, not hidden (e.g. a seed within the margin of an obstacle)
        faces, err = None, f"{type(exc).__name__}: {exc}"
    print(json.dumps({"region": k, "cpu_s": round(time.process_time() - c0, 2), "faces": faces, "error": err,
                      "sampling_cpu_s": round(sum(c["cpu_s"] for c in calls[first:]), 2),
                      "sampling_calls": len(calls) - first}), flush=True)


def nonredundant(A, b):
    keep = np.ones(len(b), bool)
    for i in range(len(b)):
        bb = b.copy()
        bb[i] += 1.0
        r = linprog(-A[i], A_ub=A, b_ub=bb, bounds=[(None, None)] * A.shape[1], method="highs")
        keep[i] = not (r.status == 0 and -r.fun <= b[i] - 1e-9)
    return keep


faces = kept = 0
cpu = cpu_saved = 0.0
for c in calls:
    k = nonredundant(c["A"], c["b"])
    faces, kept = faces + len(k), kept + int(k.sum())
    cpu += c["cpu_s"]
    cpu_saved += c["cpu_s"] * (1.0 - k.sum() / len(k))  # the kernel's cost is linear in the faces
print(json.dumps({"scene": scene, "hit_and_run_calls": len(calls), "faces": faces,
                  "redundant_faces": faces - kept, "redundant_share": round(1 - kept / faces, 4),
                  "sampling_cpu_s": round(cpu, 2),
                  "cpu_pruning_would_save_s": round(cpu_saved, 2)}), flush=True)


def chains(A, b, x0, n, steps, gen, chunk_elems, clamp_test):
    """A copy of the kernel with the chunk size and the clamp test as parameters (same arithmetic)."""
    dim = A.shape[1]
    s0 = b - A @ x0
    At = np.ascontiguousarray(A.T)
    chunk = int(np.clip(chunk_elems // max(A.shape[0], 1), 64, 2048))
    out = np.empty((n, dim))
    for i0 in range(0, n, chunk):
        m = min(chunk, n - i0)
        U_all, u_all = np.empty((steps, m, dim)), np.empty((steps, m))
        for t in range(steps):
            gen.standard_normal(out=U_all[t])
            gen.random(out=u_all[t])
        X = np.repeat(x0[None, :], m, axis=0)
        S = np.repeat(s0[None, :], m, axis=0)
        AU, W = np.empty_like(S), np.empty_like(S)
        for U, u in zip(U_all, u_all):
            np.matmul(U, At, out=AU)
            if clamp_test and S.min() < 1e-300:
                np.maximum(S, 1e-300, out=S)
            np.divide(AU, S, out=W)
            t_min = 1.0 / W.min(axis=1)
            theta = (t_min + (1.0 / W.max(axis=1) - t_min) * u)[:, None]
            X += theta * U
            np.multiply(AU, theta, out=AU)
            S -= AU
        out[i0:i0 + m] = X
    return out


def best_cpu(fn, *args, **kw):
    best = np.inf
    for _ in range(3):
        c0 = time.process_time()
        fn(*args, **kw)
        best = min(best, time.process_time() - c0)
    return round(best, 3)


big = max(calls, key=lambda c: len(c["b"]))
A, b, n = big["A"], big["b"], big["n"]
x0, _ = HPolyhedron(A, b).chebyshev_center()
res = {"faces": len(b), "dim": A.shape[1], "chains": n, "steps": 50,
       "kernel_cpu_s": best_cpu(_hit_and_run_chains, A, b, x0, n, 50, np.random.default_rng(0))}
res["ns_per_chain_step_face"] = round(1e9 * res["kernel_cpu_s"] / (n * 50 * len(b)), 2)
for ce in (2**13, 2**14, 2**15, 2**16, 2**17):
    res[f"chunk_{ce}"] = best_cpu(chains, A, b, x0, n, 50, np.random.default_rng(0), ce, True)
    res[f"chunk_{ce}_no_clamp_test"] = best_cpu(chains, A, b, x0, n, 50, np.random.default_rng(0), ce, False)
print(json.dumps(res), flush=True)
