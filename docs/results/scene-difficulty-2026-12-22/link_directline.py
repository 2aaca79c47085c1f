"""Do the DirectLine failures of the DirectLine gap experiment fall on the scenes with low visibility?

Usage: ``python docs/results/scene-difficulty-2026-12-22/link_directline.py`` (a second, no collision checks).

Reads this folder's ``results.jsonl`` (per-scene metrics of ``scene_difficulty.py``) and
``docs/results/directline-gap-2026-12-18/results.jsonl``. That experiment's trial ``t`` of scene ``s`` has the
scene of ``make_problem(s, default_rng(trial_seed(0, t, 0)))``, i.e. our generated scene ``t`` of family
``s``.
For each (scene, arm) and metric it compares the metric on the trials where bench DirectLine succeeded with
those where it failed: medians and the exact two-sided Mann-Whitney U p-value (``scipy.stats.mannwhitneyu``).
Writes ``link.json`` and ``link.md``.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.stats import mannwhitneyu

HERE = Path(__file__).resolve().parent
GAP = HERE.parent / "directline-gap-2026-12-18" / "results.jsonl"
METRICS = ("goal_ray[0,0.25)", "goal_ray[0.5,1)", "goal_ray[1,2)", "ray[1,2)", "see_goal", "start_ray[0.5,1)")


def load() -> tuple[dict, dict]:
    """``(outcomes, metrics)``: ``{(scene, arm): {trial: success}}`` and ``{(family, trial): rates}``."""
    out: dict = {}
    for line in GAP.open():
        r = json.loads(line)
        if r.get("kind") == "result" and r.get("strategy") == "direct_line":
            out.setdefault((r["scene"], r["arm"]), {})[r["trial"]] = bool(r["success"])
    met = {}
    for line in (HERE / "results.jsonl").open():
        r = json.loads(line)
        if r["source"] == "generated":
            met[(r["family"], r["index"])] = {m: r[m][0] / r[m][1] for m in METRICS}
    return out, met


def main() -> None:
    """Compare metrics between DirectLine successes and failures per (scene, arm); write link.json/.md."""
    outcomes, met = load()
    rows = []
    for (scene, arm), d in sorted(outcomes.items()):
        ok = [t for t, s in d.items() if s and (scene, t) in met]
        bad = [t for t, s in d.items() if not s and (scene, t) in met]
        for m in METRICS:
            a = np.array([met[(scene, t)][m] for t in ok])
            b = np.array([met[(scene, t)][m] for t in bad])
            p = float(mannwhitneyu(a, b, method="exact").pvalue) if len(a) and len(b) else None
            rows.append(dict(scene=scene, arm=arm, metric=m, n_success=len(a), n_fail=len(b),
                             median_success=float(np.median(a)) if len(a) else None,
                             median_fail=float(np.median(b)) if len(b) else None, p=p))
    (HERE / "link.json").write_text(json.dumps(rows, indent=1) + "\n")
    lines = ["# DirectLine outcome (gap experiment) against scene visibility (this folder)", "",
             "| scene | arm | metric | successes | failures | median % (success) | median % (failure) | "
             "Mann-Whitney p |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ms = "-" if r["median_success"] is None else f"{100 * r['median_success']:.1f}"
        mf = "-" if r["median_fail"] is None else f"{100 * r['median_fail']:.1f}"
        p = "-" if r["p"] is None else f"{r['p']:.3f}"
        lines.append(f"| {r['scene']} | {r['arm']} | {r['metric']} | {r['n_success']} | {r['n_fail']} | "
                     f"{ms} | {mf} | {p} |")
    (HERE / "link.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
