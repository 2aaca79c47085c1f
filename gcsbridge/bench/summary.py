"""Statistics of a sweep in the paper's own columns (Table II), as Markdown, CSV and a box-plot figure.

Every number is computed from the JSON lines of the results file (:mod:`gcsbridge.bench.harness`), nothing else:

- the *trials* of a (scene, strategy) row are its result records; skipped trials (start and goal already connected
  in the initial map) are counted separately and excluded, as in the paper ("excluding initialization failures");
- ``N_R^init`` and ``N_V^init`` (initial regions and connected components): mean ± sample standard deviation
  (``ddof = 1``; 0 for a single trial) over the row's trials;
- ``ΔN_R`` (regions added by bridging): mean and quartiles [Q1, Q3] over *all* the row's trials, failed ones included
  (the paper reports ΔN_R = 1.15 for a strategy with 0/50 successes, so failures count);
- success / trials: start and goal connected after bridging;
- reconnection time (s): median, [Q1, Q3] and the 95th percentile over all the row's trials.

Quantiles are numpy's default (linear interpolation between order statistics, Hyndman–Fan type 7).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from .harness import SweepFile, read_results

__all__ = ["Describe", "describe", "Table2Row", "table2_rows", "TABLE2_COLUMNS", "CSV_FIELDS", "STRATEGY_LABELS",
           "row_cells", "to_markdown", "to_csv", "box_figure", "SummaryFiles", "write_summary", "PAPER_TABLE_II"]


@dataclasses.dataclass(frozen=True)
class Describe:
    """Summary statistics of a sample: ``n``, ``mean``, ``std`` (ddof 1), ``q1``, ``median``, ``q3``, ``p95``."""

    n: int
    mean: float
    std: float
    q1: float
    median: float
    q3: float
    p95: float
    min: float
    max: float


def describe(x: Iterable[float]) -> Describe:
    """Mean, sample standard deviation and the type-7 quantiles Q1, median, Q3, P95 of ``x`` (NaN when empty)."""
    a = np.asarray(list(x), dtype=float)
    if a.size and not np.all(np.isfinite(a)):
        raise InvalidInputError("describe: the sample contains NaN or inf")
    if a.size == 0:
        nan = float("nan")
        return Describe(0, nan, nan, nan, nan, nan, nan, nan, nan)
    q1, med, q3, p95 = np.quantile(a, [0.25, 0.5, 0.75, 0.95])
    std = float(np.std(a, ddof=1)) if a.size > 1 else 0.0
    return Describe(int(a.size), float(a.mean()), std, float(q1), float(med), float(q3), float(p95),
                    float(a.min()), float(a.max()))


@dataclasses.dataclass(frozen=True)
class Table2Row:
    """One row of Table II: a (scene, strategy) pair."""

    robot: str
    scene: str
    strategy: str
    trials: int
    successes: int
    skipped: int
    errors: int
    n_regions_init: Describe
    n_components_init: Describe
    delta_regions: Describe
    seconds: Describe

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else float("nan")


STRATEGY_LABELS = {"direct_line": "DirectLine", "rrtc": "RRT-C", "hybrid": "Hybrid"}
"""Display names of the strategies, as in the paper."""


def table2_rows(records: Iterable[Mapping[str, Any]], strategies: Sequence[str] | None = None) -> list[Table2Row]:
    """Group result records by (scene, strategy) and compute Table II's statistics (see the module docstring).

    ``strategies`` fixes the row order within a scene (default: order of first appearance).
    """
    recs = list(records)
    skipped: dict[str, set[int]] = {}
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    robots: dict[str, str] = {}
    order: list[str] = list(strategies or [])
    for r in recs:
        scene = str(r.get("scene", "?"))
        robots.setdefault(scene, str(r.get("robot", "")))
        if r.get("kind") == "skip":
            skipped.setdefault(scene, set()).add(int(r["trial"]))
            continue
        if r.get("kind", "result") != "result":
            continue
        s = str(r.get("strategy", r.get("unit")))
        if s not in order:
            order.append(s)
        groups.setdefault((scene, s), []).append(r)
    scenes = list(dict.fromkeys([k[0] for k in groups] + list(skipped)))
    rows = []
    for scene in scenes:
        for s in order:
            g = groups.get((scene, s), [])
            if not g and strategies is None:
                continue
            rows.append(Table2Row(
                robot=robots.get(scene, ""),
                scene=scene,
                strategy=s,
                trials=len(g),
                successes=sum(bool(r.get("success")) for r in g),
                skipped=len(skipped.get(scene, ())),
                errors=sum(r.get("status") == "error" for r in g),
                n_regions_init=describe(r["n_regions_init"] for r in g),
                n_components_init=describe(r["n_components_init"] for r in g),
                delta_regions=describe(r.get("delta_regions", 0) for r in g),
                seconds=describe(r["seconds"] for r in g),
            ))
    return rows


def _f(x: float, nd: int = 2) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


TABLE2_COLUMNS = (
    "Robot",
    "Scenario",
    "Reconnection Method",
    "N_R^init [mean±std]",
    "N_V^init [mean±std]",
    "ΔN_R [mean,[Q1,Q3]]",
    "Success/Trials",
    "Reconnection Time (s) [median,[Q1,Q3],P95]",
)
"""The columns of the paper's Table II."""


def row_cells(r: Table2Row) -> list[str]:
    """The formatted cells of one row, in :data:`TABLE2_COLUMNS` order."""
    return [
        r.robot,
        r.scene,
        STRATEGY_LABELS.get(r.strategy, r.strategy),
        f"{_f(r.n_regions_init.mean)} ± {_f(r.n_regions_init.std)}",
        f"{_f(r.n_components_init.mean)} ± {_f(r.n_components_init.std)}",
        f"{_f(r.delta_regions.mean)}, [{_f(r.delta_regions.q1)}, {_f(r.delta_regions.q3)}]",
        f"{r.successes}/{r.trials}",
        f"{_f(r.seconds.median)}, [{_f(r.seconds.q1)}, {_f(r.seconds.q3)}], {_f(r.seconds.p95)}",
    ]


def to_markdown(rows: Sequence[Table2Row]) -> str:
    """Table II as a Markdown table, followed by one line per scene with the skipped and errored trials."""
    lines = ["| " + " | ".join(TABLE2_COLUMNS) + " |", "|" + "|".join("---" for _ in TABLE2_COLUMNS) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(row_cells(r)) + " |")
    notes = []
    for scene in dict.fromkeys(r.scene for r in rows):
        rs = [r for r in rows if r.scene == scene]
        errs = ", ".join(f"{STRATEGY_LABELS.get(r.strategy, r.strategy)} {r.errors}" for r in rs if r.errors)
        notes.append(f"- {scene}: {rs[0].skipped} trial(s) skipped (start and goal already connected)"
                     + (f"; errors: {errs}" if errs else ""))
    return "\n".join(lines) + "\n\n" + "\n".join(notes) + "\n"


CSV_FIELDS = (
    "robot", "scene", "strategy", "trials", "successes", "success_rate", "skipped", "errors",
    "n_regions_init_mean", "n_regions_init_std", "n_components_init_mean", "n_components_init_std",
    "delta_regions_mean", "delta_regions_q1", "delta_regions_q3",
    "seconds_median", "seconds_q1", "seconds_q3", "seconds_p95",
)


def to_csv(rows: Sequence[Table2Row]) -> str:
    """Table II as CSV with one numeric value per column (:data:`CSV_FIELDS`)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_FIELDS)
    for r in rows:
        w.writerow([
            r.robot, r.scene, r.strategy, r.trials, r.successes, _f(r.success_rate, 4), r.skipped, r.errors,
            _f(r.n_regions_init.mean, 4), _f(r.n_regions_init.std, 4),
            _f(r.n_components_init.mean, 4), _f(r.n_components_init.std, 4),
            _f(r.delta_regions.mean, 4), _f(r.delta_regions.q1, 4), _f(r.delta_regions.q3, 4),
            _f(r.seconds.median, 4), _f(r.seconds.q1, 4), _f(r.seconds.q3, 4), _f(r.seconds.p95, 4),
        ])
    return buf.getvalue()


def box_figure(records: Iterable[Mapping[str, Any]], strategies: Sequence[str] | None = None):
    """A matplotlib figure with box plots of the reconnection time and of ΔN_R per (scene, strategy)."""
    from matplotlib.figure import Figure  # no pyplot: works under any backend, no global state

    rows = [r for r in records if r.get("kind", "result") == "result"]
    order = list(strategies or dict.fromkeys(str(r.get("strategy", r.get("unit"))) for r in rows))
    scenes = list(dict.fromkeys(str(r.get("scene", "?")) for r in rows))
    labels, times, deltas = [], [], []
    for sc in scenes:
        for s in order:
            g = [r for r in rows if str(r.get("scene", "?")) == sc and str(r.get("strategy", r.get("unit"))) == s]
            if not g:
                continue
            labels.append(f"{sc}\n{STRATEGY_LABELS.get(s, s)}" if len(scenes) > 1 else STRATEGY_LABELS.get(s, s))
            times.append([float(r["seconds"]) for r in g])
            deltas.append([float(r.get("delta_regions", 0)) for r in g])
    fig = Figure(figsize=(max(6.0, 1.3 * len(labels) + 3), 4))
    axes = fig.subplots(1, 2)
    for ax, data, title, ylabel in (
        (axes[0], times, "Reconnection time", "seconds"),
        (axes[1], deltas, "Regions added ΔN_R", "regions"),
    ):
        if data:
            ax.boxplot(data, showfliers=True)
            ax.set_xticks(range(1, len(labels) + 1))
            ax.set_xticklabels(labels, fontsize=8)
        ax.set_title(title)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


@dataclasses.dataclass(frozen=True)
class SummaryFiles:
    markdown: Path
    csv: Path
    figure: Path | None
    rows: list[Table2Row]


def write_summary(results: str | os.PathLike | SweepFile, out: str | os.PathLike | None = None, *,
                  strategies: Sequence[str] | None = None, figure: bool = True,
                  stem: str = "table2") -> SummaryFiles:
    """Read a results file and write ``table2.md``, ``table2.csv`` and ``table2.png`` beside it (or in ``out``)."""
    sf = results if isinstance(results, SweepFile) else read_results(results)
    out = Path(out) if out is not None else sf.path.parent
    out.mkdir(parents=True, exist_ok=True)
    rows = table2_rows(sf.records, strategies)
    md = out / f"{stem}.md"
    header = sf.header
    cfg = header.get("config", {})
    prelude = (f"# Table II (measured)\n\nResults file: `{sf.path.name}`, config hash `{header.get('config_hash')}`, "
               f"gcsbridge {header.get('gcsbridge_version')}, seed {cfg.get('seed')}.\n\n")
    md.write_text(prelude + to_markdown(rows), encoding="utf-8")
    csv_path = out / f"{stem}.csv"
    csv_path.write_text(to_csv(rows), encoding="utf-8")
    fig_path = None
    if figure and sf.results:
        fig = box_figure(sf.records, strategies)
        fig_path = out / f"{stem}.png"
        fig.savefig(fig_path, dpi=110)
    return SummaryFiles(md, csv_path, fig_path, rows)


# The paper's Table II (success / trials), for side-by-side comparison in docs/reproduction.md.
PAPER_TABLE_II: dict[str, dict[str, tuple[int, int]]] = {
    "cage": {"direct_line": (77, 97), "rrtc": (97, 97), "hybrid": (97, 97)},
    "box": {"direct_line": (93, 100), "rrtc": (100, 100), "hybrid": (100, 100)},
    "table_under_pick": {"direct_line": (83, 100), "rrtc": (100, 100), "hybrid": (100, 100)},
    "table_pick": {"direct_line": (91, 100), "rrtc": (100, 100), "hybrid": (100, 100)},
    "dual_iiwa": {"direct_line": (0, 50), "rrtc": (50, 50), "hybrid": (50, 50)},
    "dual_panda": {"direct_line": (0, 50), "rrtc": (49, 50), "hybrid": (50, 50)},
}
