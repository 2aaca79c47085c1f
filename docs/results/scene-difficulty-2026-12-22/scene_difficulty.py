"""Are our generated MotionBenchMaker-family scenes harder for straight segments than the shipped samples?

Usage (about 4 CPU minutes for the default four families)::

    OPENBLAS_NUM_THREADS=1 nice python docs/results/scene-difficulty-2026-12-22/scene_difficulty.py \
        [--families cage,table_under_pick,box,table_pick] [--trials 40,40,20,20]

Writes ``results.jsonl`` (one record per scene), ``summary.json`` and ``summary_tables.md`` next to this file
(``summary.md`` quotes those tables and adds the conclusion by hand).

Scenes. Per family: the 5 shipped MotionBenchMaker sample problems (``load_mbm_problems``, goal 0) and the
trial problems of ``gcsbridge bench bridging --seed 0``, trials ``0..N-1``: ``make_problem(family,
default_rng(trial_seed(0, t, 0)))`` (its scene, start, goal and sphere checker). No bridging code is run.

Metrics, per scene, all with the scene's 59-sphere checker (``make_checker``) and segments checked densely by
``checker.edges_free(.., step=0.025)`` (the step the bench's DirectLine uses: half the checker's 0.05
resolution; both end points included):

1. ``free``: fraction of ``N_FREE`` configurations uniform in the joint limits that are collision-free.
2. ``ray``: straight-segment visibility from free configurations. ``q_a`` is a free uniform configuration (the
   first ones of metric 1), ``q_b = q_a + L u`` with ``u`` uniform on the unit sphere of R^7 and ``L`` uniform
   in the length bin; a ``(u, L)`` whose ``q_b`` leaves the joint limits is redrawn. Reported: fraction of
   segments ``q_a -> q_b`` that are free, per bin ``[0, .25), [.25, .5), [.5, 1), [1, 2), [2, 3)`` rad.
   Controlled lengths are used (not pairs of uniform configurations) because uniform pairs in the Panda's
   limits are almost all longer than 2 rad, while DirectLine's witness pairs are mostly 0.25-2 rad long.
3. ``goal_ray`` / ``start_ray``: the same with ``q_a`` the trial's goal / start (how star-shaped free space is
   around them; the cage's goal is inside the cage).
4. ``see_goal`` / ``see_start``: fraction of free uniform configurations whose straight segment to the goal /
   start is free (the brief's metric 3 as stated).

Randomness of the metrics: ``default_rng([family index, 0 for samples / 1 for generated, index])``.

Statistics (``summary``): per scene the rate k/n; per group (samples, generated) the mean over scenes with a
95 % percentile bootstrap over scenes (2000 resamples) and the range; and, since each generated scene perturbs
one sample (``metadata["base_problem"]``), the paired difference generated minus its own sample with a
bootstrap over generated scenes. Cross-check: on the samples and the first 5 generated scenes of each family,
``N_FCL`` uniform configurations with python-fcl on the robot's meshes (``make_checker(scene, backend="fcl",
geometry="meshes")``) and ``N_FCL_SEG`` goal rays of bin [0.5, 1) with python-fcl on the same spheres.
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

from gcsbridge.bench import harness
from gcsbridge.bench.bridging import make_problem
from gcsbridge.scenes import load_mbm_problems, make_checker
from gcsbridge.scenes.generators import family_ranges

HERE = Path(__file__).resolve().parent
BINS = ((0.0, 0.25), (0.25, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 3.0))
STEP = 0.025
N_FREE = 4000
N_RAY = 200  # per bin
N_SEE = 400
N_FCL = 200
N_FCL_SEG = 30
N_BOOT = 2000
FAMILY_INDEX = {"cage": 0, "table_under_pick": 1, "box": 2, "table_pick": 3}


def bin_name(b: tuple[float, float]) -> str:
    """``"[lo,hi)"`` label of a length bin, e.g. ``"[0.5,1)"``."""
    return f"[{b[0]:g},{b[1]:g})"


def ray_ends(Q0: np.ndarray, lo: float, hi: float, lower: np.ndarray, upper: np.ndarray,
             gen: np.random.Generator, max_rounds: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """End points ``q_a + L u`` (``u`` uniform on the unit sphere, ``L ~ U[lo, hi)``) inside the joint limits.

    Each row of ``Q0`` gets one end point; a draw that leaves the limits is redrawn (at most ``max_rounds``
    times; rows still outside are dropped). Returns ``(Qa, Qb)`` of the kept rows.
    """
    n, dim = Q0.shape
    Qb = np.full((n, dim), np.nan)
    todo = np.arange(n)
    for _ in range(max_rounds):
        if todo.size == 0:
            break
        u = gen.standard_normal((todo.size, dim))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        L = gen.uniform(lo, hi, size=todo.size)
        cand = Q0[todo] + L[:, None] * u
        ok = np.all((cand >= lower) & (cand <= upper), axis=1)
        Qb[todo[ok]] = cand[ok]
        todo = todo[~ok]
    keep = ~np.isnan(Qb[:, 0])
    return Q0[keep], Qb[keep]


def moved_objects(family: str, scene, base) -> dict[str, float]:
    """Objects of ``scene`` whose pose relative to the furniture differs from ``base``'s: name -> shift, m."""
    ref = family_ranges(family)["reference"]

    def local(s):
        obs = {o.name: o for o in s.obstacles}
        R0, c0 = obs[ref].rotation, obs[ref].center
        return {n: (R0.T @ (o.center - c0), R0.T @ o.rotation) for n, o in obs.items()}

    a, b = local(scene), local(base)
    out = {}
    for name, (p, R) in a.items():
        d = float(np.linalg.norm(p - b[name][0]))
        if d > 1e-6 or np.abs(R - b[name][1]).max() > 1e-6:
            out[name] = round(d, 4)
    return out


def scene_metrics(scene, checker, start: np.ndarray, goal: np.ndarray, gen: np.random.Generator,
                  fcl_check: bool) -> dict:
    """All metrics of one scene (module docstring), as ``[k, n]`` counts."""
    lower, upper = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    Q = gen.uniform(lower, upper, size=(N_FREE, len(lower)))
    free = checker.are_free(Q)
    pool = Q[free]
    out: dict = {"free": [int(free.sum()), N_FREE]}
    i = 0
    for b in BINS:
        Qa, Qb = ray_ends(pool[i:i + N_RAY], b[0], b[1], lower, upper, gen)
        i += N_RAY
        f = checker.edges_free(Qa, Qb, STEP)
        out[f"ray{bin_name(b)}"] = [int(f.sum()), int(f.size)]
    for name, q in (("goal", goal), ("start", start)):
        for b in BINS:
            Qa, Qb = ray_ends(np.repeat(q[None], N_RAY, axis=0), b[0], b[1], lower, upper, gen)
            f = checker.edges_free(Qa, Qb, STEP)
            out[f"{name}_ray{bin_name(b)}"] = [int(f.sum()), int(f.size)]
        P = pool[i:i + N_SEE]
        i += N_SEE
        f = checker.edges_free(P, np.repeat(q[None], len(P), axis=0), STEP)
        out[f"see_{name}"] = [int(f.sum()), int(f.size)]
    if fcl_check:
        mesh = make_checker(scene, backend="fcl", geometry="meshes")
        fm = mesh.are_free(Q[:N_FCL])
        out["fcl_mesh_free"] = [int(fm.sum()), N_FCL]
        out["fcl_mesh_agree"] = [int((fm == free[:N_FCL]).sum()), N_FCL]
        sph = make_checker(scene, backend="fcl")
        Qa, Qb = ray_ends(np.repeat(goal[None], N_FCL_SEG, axis=0), 0.5, 1.0, lower, upper, gen)
        fs = sph.edges_free(Qa, Qb, STEP)
        fo = checker.edges_free(Qa, Qb, STEP)
        out["fcl_sph_goal_ray[0.5,1)"] = [int(fs.sum()), int(fs.size)]
        out["fcl_sph_seg_agree"] = [int((fs == fo).sum()), int(fs.size)]
    return out


def run(families: list[str], trials: list[int]) -> list[dict]:
    """Measure every scene; one record per scene, printed as it finishes."""
    recs = []
    for fam, n in zip(families, trials):
        fi = FAMILY_INDEX[fam]
        samples = load_mbm_problems(fam)
        for k, s in enumerate(samples):
            c0 = time.process_time()
            m = scene_metrics(s, make_checker(s), np.asarray(s.start, float), np.asarray(s.goals[0], float),
                              np.random.default_rng([fi, 0, k]), fcl_check=True)
            recs.append(dict(family=fam, source="mbm", index=k, base_problem=k, moved={}, delta=0.0, **m,
                             cpu_s=round(time.process_time() - c0, 2)))
            print(json.dumps(recs[-1]), flush=True)
        for t in range(n):
            c0 = time.process_time()
            p = make_problem(fam, np.random.default_rng(harness.trial_seed(0, t, 0)))
            k = int(p.scene.metadata["base_problem"])
            m = scene_metrics(p.scene, p.checker, p.start, p.goal, np.random.default_rng([fi, 1, t]),
                              fcl_check=t < 5)
            recs.append(dict(family=fam, source="generated", index=t, base_problem=k,
                             moved=moved_objects(fam, p.scene, samples[k]),
                             delta=round(float(p.scene.metadata["delta"]), 4), **m,
                             cpu_s=round(time.process_time() - c0, 2)))
            print(json.dumps(recs[-1]), flush=True)
    return recs


def boot_mean(x: np.ndarray, gen: np.random.Generator) -> tuple[float, float, float]:
    """Mean of ``x`` and its 95 % percentile bootstrap interval (``N_BOOT`` resamples)."""
    x = np.asarray(x, float)
    idx = gen.integers(len(x), size=(N_BOOT, len(x)))
    bm = x[idx].mean(axis=1)
    return float(x.mean()), float(np.quantile(bm, 0.025)), float(np.quantile(bm, 0.975))


def summarize(recs: list[dict]) -> dict:
    """Per family and metric: sample and generated means (bootstrap CIs, ranges) and the paired difference."""
    gen = np.random.default_rng(12345)
    metrics = [k for k in recs[0] if isinstance(recs[0][k], list) and not k.startswith("fcl")]
    out = {}
    for fam in dict.fromkeys(r["family"] for r in recs):
        S = [r for r in recs if r["family"] == fam and r["source"] == "mbm"]
        G = [r for r in recs if r["family"] == fam and r["source"] == "generated"]
        fam_out = {"n_samples": len(S), "n_generated": len(G), "metrics": {}}
        for m in metrics:
            s = np.array([r[m][0] / r[m][1] for r in S])
            g = np.array([r[m][0] / r[m][1] for r in G])
            d = g - s[[r["base_problem"] for r in G]]
            fam_out["metrics"][m] = {"samples": boot_mean(s, gen), "samples_range": [s.min(), s.max()],
                                     "generated": boot_mean(g, gen), "generated_range": [g.min(), g.max()],
                                     "paired_diff": boot_mean(d, gen)}
        fc = [r for r in S + G if "fcl_mesh_free" in r]
        fam_out["fcl"] = {k: [sum(r[k][0] for r in fc), sum(r[k][1] for r in fc)]
                          for k in ("fcl_mesh_agree", "fcl_sph_seg_agree")}
        fam_out["fcl"]["scenes"] = len(fc)
        fam_out["fcl"]["mesh_free_minus_sphere_free"] = float(np.mean(
            [r["fcl_mesh_free"][0] / N_FCL - r["free"][0] / r["free"][1] for r in fc]))
        fam_out["base_problem_counts"] = np.bincount([r["base_problem"] for r in G], minlength=5).tolist()
        moved = {}
        for r in G:
            for name, dist in r["moved"].items():
                moved.setdefault(name, []).append(dist)
        fam_out["moved_objects"] = {n: {"scenes": len(v), "median_shift_m": float(np.median(v)),
                                        "max_shift_m": float(np.max(v))} for n, v in sorted(moved.items())}
        ranges = family_ranges(fam)["objects"]
        fam_out["object_ranges"] = {n: (o["hi"] - o["lo"]).round(4).tolist()
                                    for n, o in sorted(ranges.items()) if np.any(o["hi"] - o["lo"] > 1e-6)}
        fam_out["delta_range"] = [min(r["delta"] for r in G), max(r["delta"] for r in G)]
        out[fam] = fam_out
    return out


def pct(t: tuple | list) -> str:
    """``"m [lo, hi]"`` in percent."""
    return f"{100 * t[0]:.1f} [{100 * t[1]:.1f}, {100 * t[2]:.1f}]"


def write_markdown(summ: dict, header: dict) -> str:
    """The tables of ``summary.md`` (the conclusion is written by hand below them)."""
    lines = ["# Scene difficulty for straight segments: MBM samples vs our generated scenes (tables)", "",
             f"Command: `{header['command']}`; commit {header['commit']}; {header['machine']}; "
             f"{header['cpu_s']:.0f} CPU s.", "",
             "Rates in %, mean over scenes [95 % bootstrap over scenes] (range). Paired: generated scene "
             "minus the sample it perturbs, mean [95 % bootstrap over generated scenes].", ""]
    for fam, f in summ.items():
        lines += [f"## {fam} ({f['n_samples']} samples, {f['n_generated']} generated; base problems "
                  f"{f['base_problem_counts']}, z rotation {f['delta_range'][0]:+.3f}.."
                  f"{f['delta_range'][1]:+.3f} rad)", "",
                  "| metric | MBM samples | generated | paired gen - sample |", "|---|---|---|---|"]
        for m, v in f["metrics"].items():
            sr, gr = v["samples_range"], v["generated_range"]
            lines.append(f"| {m} | {pct(v['samples'])} ({100 * sr[0]:.0f}-{100 * sr[1]:.0f}) | "
                         f"{pct(v['generated'])} ({100 * gr[0]:.0f}-{100 * gr[1]:.0f}) | "
                         f"{pct(v['paired_diff'])} |")
        fc = f["fcl"]
        lines += ["", f"Loose objects with a range (family_ranges, width of local x, y, z, yaw): "
                  f"{f['object_ranges'] or 'none'}; moved in the generated scenes: "
                  f"{f['moved_objects'] or 'none'}.", "",
                  f"python-fcl cross-check on {fc['scenes']} scenes: meshes vs spheres per configuration "
                  f"{fc['fcl_mesh_agree'][0]}/{fc['fcl_mesh_agree'][1]} agree (mesh free fraction minus "
                  f"sphere free fraction {100 * fc['mesh_free_minus_sphere_free']:+.1f} points); goal rays "
                  f"[0.5,1) fcl spheres vs sphere checker {fc['fcl_sph_seg_agree'][0]}/"
                  f"{fc['fcl_sph_seg_agree'][1]} agree.", ""]
    return "\n".join(lines)


def main() -> None:
    """Parse arguments, measure, write ``results.jsonl``, ``summary.json`` and ``summary_tables.md``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", default="cage,table_under_pick,box,table_pick")
    ap.add_argument("--trials", default="40,40,20,20", help="generated scenes per family")
    ap.add_argument("--out", default=str(HERE))
    a = ap.parse_args()
    families = a.families.split(",")
    trials = [int(x) for x in a.trials.split(",")]
    c0 = time.process_time()
    recs = run(families, trials)
    out = Path(a.out)
    with open(out / "results.jsonl", "w") as fh:
        for r in recs:
            fh.write(json.dumps(r) + "\n")
    summ = summarize(recs)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=HERE).stdout.strip()
    header = {"command": f"python {Path(__file__).name} --families {a.families} --trials {a.trials}",
              "commit": commit, "machine": f"{platform.node()}, {platform.processor() or platform.machine()}",
              "cpu_s": time.process_time() - c0}
    (out / "summary.json").write_text(json.dumps({"header": header, "families": summ}, indent=1) + "\n")
    (out / "summary_tables.md").write_text(write_markdown(summ, header) + "\n")


if __name__ == "__main__":
    main()
