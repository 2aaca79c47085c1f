"""Pair the ablation's records (``results.jsonl`` here) with the default-fidelity sweep's records of the same
(scene, trial, strategy) in ``docs/results/table2-default-2026-12-18/`` and print a markdown table.

Usage: ``python docs/results/skip-covered-2026-12-18/analyze.py`` (from the repository root).
"""
from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).parent
SWEEP = HERE.parent / "table2-default-2026-12-18"


def _records(path: Path) -> dict:
    out = {}
    for line in path.read_text().splitlines():
        r = json.loads(line)
        if r.get("kind") == "result":
            out[(r["scene"], r["trial"], r["strategy"])] = r  # the last record of a key wins
    return out


def main() -> None:
    abl = _records(HERE / "results.jsonl")
    base: dict = {}
    for f in sorted(SWEEP.glob("*/results.jsonl")):
        base.update(_records(f))
    print("| scene | trial | strategy | success default / skip | ΔN_R default / skip "
          "| inflations default / skip | CPU s default / skip |")
    print("|---|---|---|---|---|---|---|")
    tot = [0, 0, 0.0, 0.0, 0, 0]
    for key in sorted(abl):
        if key not in base:
            continue
        b, a = base[key], abl[key]
        print(f"| {key[0]} | {key[1]} | {key[2]} | {b['success']} / {a['success']} | {b['delta_regions']} / "
              f"{a['delta_regions']} | {b['num_inflations']} / {a['num_inflations']} | "
              f"{b['cpu_seconds']:.0f} / {a['cpu_seconds']:.0f} |")
        tot[0] += b["num_inflations"]
        tot[1] += a["num_inflations"]
        tot[2] += b["cpu_seconds"]
        tot[3] += a["cpu_seconds"]
        tot[4] += b["delta_regions"]
        tot[5] += a["delta_regions"]
    print(f"\nsums: inflations {tot[0]} / {tot[1]}, CPU s {tot[2]:.0f} / {tot[3]:.0f} "
          f"({tot[2] / max(tot[3], 1e-9):.2f}x), ΔN_R {tot[4]} / {tot[5]}")


if __name__ == "__main__":
    main()
