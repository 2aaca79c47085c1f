"""Pair the two sweeps of this folder trial by trial and write ``summary.md``.

Reads ``paper/results.jsonl`` and ``extensions/results.jsonl`` (``gcsbridge bench bridging`` records, RRT-C
only) and lists, for every trial both have: the initial map (which must be the same: same problem and seed
streams, same code), then each variant's status, pairs tried, regions added, wall and CPU seconds. Success is
the paper's criterion (start and goal connected). Below the table: McNemar's exact test on the discordant
trials (two-sided binomial test, p = 1/2), a sign test on wall time (two-sided; a trial whose two times
differ by less than 5 % is a tie and left out: there the extensions were not needed or changed little, and
the runs are the same up to timing noise) and the median wall time of each variant (a failed run counts with
the time it spent, at most its budget).

Usage::

    python docs/results/cage-remedy-2026-12-22/compare.py
"""

from __future__ import annotations

import json
from pathlib import Path
from statistics import median

from scipy.stats import binomtest

HERE = Path(__file__).resolve().parent


def records(variant: str) -> dict[int, dict]:
    out = {}
    for line in (HERE / variant / "results.jsonl").read_text().splitlines():
        r = json.loads(line)
        if r.get("kind") == "result" and r.get("strategy") == "rrtc":
            out[int(r["trial"])] = r
    return out


def main() -> None:
    paper, ext = records("paper"), records("extensions")
    trials = sorted(set(paper) & set(ext))
    rows = ["| trial | initial map: regions, components | paper: status, pairs, +regions, wall s, CPU s "
            "| extensions: status, pairs, +regions, wall s, CPU s |", "|---|---|---|---|"]
    for t in trials:
        p, e = paper[t], ext[t]
        same = (p["n_regions_init"], p["n_components_init"]) == (e["n_regions_init"], e["n_components_init"])
        init = f"{p['n_regions_init']}, {p['n_components_init']}" + ("" if same else " (differs!)")

        def cell(r: dict) -> str:
            return (f"{'**connected**' if r['success'] else r['status']}, {r['iterations'][0]}, "
                    f"+{r['delta_regions']}, {r['seconds']:.0f}, {r['cpu_seconds']:.0f}")

        rows.append(f"| {t} | {init} | {cell(p)} | {cell(e)} |")
    ps = sum(paper[t]["success"] for t in trials)
    es = sum(ext[t]["success"] for t in trials)
    both = sum(paper[t]["success"] and ext[t]["success"] for t in trials)
    only_e = sum(ext[t]["success"] and not paper[t]["success"] for t in trials)
    only_p = sum(paper[t]["success"] and not ext[t]["success"] for t in trials)
    lines = [f"Success: paper {ps}/{len(trials)}, extensions {es}/{len(trials)} (both {both}, "
             f"extensions only {only_e}, paper only {only_p})."]
    if only_e + only_p:
        lines.append(f"McNemar's exact test (discordant {only_e} against {only_p}): two-sided p = "
                     f"{binomtest(only_e, only_e + only_p, 0.5).pvalue:.3g}.")
    faster = sum(ext[t]["seconds"] < 0.95 * paper[t]["seconds"] for t in trials)
    slower = sum(ext[t]["seconds"] > 1.05 * paper[t]["seconds"] for t in trials)
    if faster + slower:
        lines.append(f"Wall time: extensions faster on {faster}, slower on {slower}, within 5 % on "
                     f"{len(trials) - faster - slower} of {len(trials)} trials "
                     f"(sign test, two-sided p = {binomtest(faster, faster + slower, 0.5).pvalue:.3g}); "
                     f"median {median(ext[t]['seconds'] for t in trials):.0f} s against "
                     f"{median(paper[t]['seconds'] for t in trials):.0f} s.")
    text = "\n".join([
        "# Cage, RRT-C: the paper's Algorithm 3 against BinaryInflation's two extensions (paired trials)", "",
        *rows, "", " ".join(lines), ""])
    (HERE / "summary.md").write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
