"""Statistics of a sweep in the paper's own columns (Table II), as Markdown, CSV and a box-plot figure.

Every number is computed from the JSON lines of the results file (:mod:`gcsbridge.bench.harness`), nothing
else:

- the *trials* of a (scene, strategy) row are its result records; skipped trials (start and goal already
  connected in the initial map) are counted separately and excluded, as in the paper ("excluding
  initialization failures");
- ``N_R^init`` and ``N_V^init`` (initial regions and connected components): mean ± sample standard deviation
  (``ddof = 1``; 0 for a single trial) over the row's trials;
- ``ΔN_R`` (regions added by bridging): mean and quartiles [Q1, Q3] over *all* the row's trials, failed ones
  included (the paper reports ΔN_R = 1.15 for a strategy with 0/50 successes, so failures count);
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

__all__ = ["Describe", "describe", "Table2Row", "table2_rows", "TABLE2_COLUMNS", "CSV_FIELDS",
           "STRATEGY_LABELS", "row_cells", "to_markdown", "to_csv", "box_figure", "SummaryFiles",
           "write_summary", "PAPER_TABLE_II", "PAPER_INIT", "PAPER_ROWS", "VS_PAPER_COLUMNS",
           "to_markdown_vs_paper", "InitialMapRow", "initial_map_rows", "initial_maps_markdown",
           "summarize_files"]


@dataclasses.dataclass(frozen=True)
class Describe:
    """Statistics of a sample: ``n``, ``mean``, ``std`` (ddof 1), ``q1``, ``median``, ``q3``, ``p95``."""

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
    """Mean, sample standard deviation, type-7 quantiles Q1, median, Q3, P95 of ``x`` (NaN when empty)."""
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
    cpu_seconds: Describe | None = None  # CPU time of the trial's thread (records that have it; NaN if none)

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else float("nan")


STRATEGY_LABELS = {"direct_line": "DirectLine", "rrtc": "RRT-C", "hybrid": "Hybrid"}
"""Display names of the strategies, as in the paper."""


def table2_rows(records: Iterable[Mapping[str, Any]],
                strategies: Sequence[str] | None = None) -> list[Table2Row]:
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
                cpu_seconds=describe(r["cpu_seconds"] for r in g if r.get("cpu_seconds") is not None),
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
            g = [r for r in rows
                 if str(r.get("scene", "?")) == sc and str(r.get("strategy", r.get("unit"))) == s]
            if not g:
                continue
            labels.append(f"{sc}\n{STRATEGY_LABELS.get(s, s)}" if len(scenes) > 1
                          else STRATEGY_LABELS.get(s, s))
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


def _seed_distribution_text(cfg: dict) -> str:
    """``", seed distribution `near_path` (sigma 0.1)"`` for a config with a non-default seed distribution,
    ``""`` for uniform seeds (configs without the key)."""
    d = cfg.get("seed_distribution")
    return "" if not d else f", seed distribution `{d.get('kind')}` (sigma {d.get('sigma')})"


def write_summary(results: str | os.PathLike | SweepFile, out: str | os.PathLike | None = None, *,
                  strategies: Sequence[str] | None = None, figure: bool = True,
                  stem: str = "table2") -> SummaryFiles:
    """Read a results file; write ``table2.md``, ``table2.csv``, ``table2.png`` beside it (or in ``out``)."""
    sf = results if isinstance(results, SweepFile) else read_results(results)
    out = Path(out) if out is not None else sf.path.parent
    out.mkdir(parents=True, exist_ok=True)
    rows = table2_rows(sf.records, strategies)
    md = out / f"{stem}.md"
    header = sf.header
    cfg = header.get("config", {})
    prelude = (f"# Table II (measured)\n\nResults file: `{sf.path.name}`, config hash "
               f"`{header.get('config_hash')}`, gcsbridge {header.get('gcsbridge_version')}, seed "
               f"{cfg.get('seed')}.\n\n")
    if any(r.get("unit") == "initial_map" for r in sf.results):
        body = "## Initial maps (no bridging)\n\n" + initial_maps_markdown(initial_map_rows(sf.records))
    else:
        body = to_markdown(rows) + "\n## Beside the paper's Table II\n\n" + to_markdown_vs_paper(rows)
    fid = cfg.get("fidelity", "quick" if cfg.get("quick") else "default")
    prelude += (f"Fidelity: `{fid}`; seeds per initial map: `{cfg.get('num_random_seeds')}`"
                f"{_seed_distribution_text(cfg)}.\n\n")
    md.write_text(prelude + body, encoding="utf-8")
    csv_path = out / f"{stem}.csv"
    csv_path.write_text(to_csv(rows), encoding="utf-8")
    fig_path = None
    if figure and sf.results and not any(r.get("unit") == "initial_map" for r in sf.results):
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

PAPER_INIT: dict[str, tuple[float, float, float, float]] = {
    "cage": (18.74, 7.98, 5.94, 1.46), "box": (15.21, 6.17, 5.94, 1.53),
    "table_under_pick": (12.88, 5.43, 5.86, 1.36), "table_pick": (12.88, 5.43, 5.86, 1.36),
    "dual_iiwa": (21.46, 2.21, 6.00, 0.00), "dual_panda": (10.70, 3.74, 3.52, 0.52),
}
"""The paper's ``N_R^init`` (mean, std) and ``N_V^init`` (mean, std) per scene (Table II, one per scene)."""

PAPER_ROWS: dict[str, dict[str, tuple]] = {
    # scene: strategy: (ΔN_R mean, Q1, Q3), (median, Q1, Q3, P95) of the reconnection time (s)
    "cage": {"direct_line": ((7.06, 5.0, 9.0), (14.98, 11.73, 18.57, 25.80)),
             "rrtc": ((9.74, 7.0, 11.0), (30.21, 14.56, 37.43, 42.47)),
             "hybrid": ((8.46, 6.0, 10.0), (17.81, 14.23, 24.11, 76.24))},
    "box": {"direct_line": ((2.93, 2.0, 3.0), (21.31, 18.71, 25.69, 33.77)),
            "rrtc": ((3.30, 3.0, 4.0), (10.20, 9.02, 12.09, 15.39)),
            "hybrid": ((3.05, 3.0, 3.0), (21.66, 19.00, 25.80, 34.47))},
    "table_under_pick": {"direct_line": ((2.48, 2.0, 3.0), (12.33, 9.66, 14.44, 18.51)),
                         "rrtc": ((2.83, 2.0, 4.0), (9.64, 6.65, 12.91, 15.26)),
                         "hybrid": ((2.73, 2.0, 3.0), (12.55, 10.35, 15.19, 19.39))},
    "table_pick": {"direct_line": ((1.98, 1.0, 2.0), (8.04, 6.85, 9.18, 12.53)),
                   "rrtc": ((2.19, 2.0, 3.0), (5.00, 4.01, 6.91, 11.97)),
                   "hybrid": ((2.09, 2.0, 2.0), (8.19, 7.15, 9.41, 13.07))},
    "dual_iiwa": {"direct_line": ((4.18, 3.0, 3.0), (63.49, 57.38, 69.69, 81.06)),
                  "rrtc": ((11.30, 7.0, 14.0), (778.78, 471.58, 1219.09, 2747.08)),
                  "hybrid": ((10.56, 7.0, 13.0), (741.99, 209.97, 1514.07, 3590.49))},
    "dual_panda": {"direct_line": ((1.15, 1.0, 1.0), (717.00, 627.45, 825.22, 865.00)),
                   "rrtc": ((16.70, 5.5, 26.5), (1660.44, 1051.11, 3539.47, 11939.32)),
                   "hybrid": ((14.74, 5.0, 18.0), (1812.03, 1666.23, 3182.89, 16664.17))},
}
"""The paper's Table II, the other columns (transcribed from the paper's LaTeX source)."""

VS_PAPER_COLUMNS = (
    "Scenario", "Method", "Trials [evaluated + skipped]", "N_R^init ours vs paper", "N_V^init ours vs paper",
    "ΔN_R ours vs paper", "Success ours vs paper", "Time (s) median [Q1, Q3] ours vs paper",
    "CPU time (s) median [Q1, Q3], ours",
)


def to_markdown_vs_paper(rows: Sequence[Table2Row]) -> str:
    """Each measured row beside the paper's numbers (:data:`PAPER_TABLE_II`, :data:`PAPER_INIT`,
    :data:`PAPER_ROWS`), with the number of trials it rests on; ``–`` where the paper has no such row."""
    lines = ["| " + " | ".join(VS_PAPER_COLUMNS) + " |",
             "|" + "|".join("---" for _ in VS_PAPER_COLUMNS) + "|"]
    for r in rows:
        pi = PAPER_INIT.get(r.scene)
        ps = PAPER_TABLE_II.get(r.scene, {}).get(r.strategy)
        pr = PAPER_ROWS.get(r.scene, {}).get(r.strategy)
        nr = f"{_f(r.n_regions_init.mean)} ± {_f(r.n_regions_init.std)} vs " + (
            f"{pi[0]:.2f} ± {pi[1]:.2f}" if pi else "–")
        nv = f"{_f(r.n_components_init.mean)} ± {_f(r.n_components_init.std)} vs " + (
            f"{pi[2]:.2f} ± {pi[3]:.2f}" if pi else "–")
        dn = f"{_f(r.delta_regions.mean)} [{_f(r.delta_regions.q1)}, {_f(r.delta_regions.q3)}] vs " + (
            f"{pr[0][0]:.2f} [{pr[0][1]:.2f}, {pr[0][2]:.2f}]" if pr else "–")
        pct = f" ({100 * r.success_rate:.0f} %)" if r.trials else ""
        sc = f"{r.successes}/{r.trials}{pct} vs " + (f"{ps[0]}/{ps[1]} ({100 * ps[0] / ps[1]:.0f} "
                                                     "%)" if ps else "–")
        tm = f"{_f(r.seconds.median)} [{_f(r.seconds.q1)}, {_f(r.seconds.q3)}] vs " + (
            f"{pr[1][0]:.2f} [{pr[1][1]:.2f}, {pr[1][2]:.2f}]" if pr else "–")
        c = r.cpu_seconds
        cpu = f"{_f(c.median)} [{_f(c.q1)}, {_f(c.q3)}]" if c is not None and c.n else "–"
        lines.append("| " + " | ".join([r.scene, STRATEGY_LABELS.get(r.strategy, r.strategy),
                                        f"{r.trials} + {r.skipped}", nr, nv, dn, sc, tm, cpu]) + " |")
    return "\n".join(lines) + "\n"


@dataclasses.dataclass(frozen=True)
class InitialMapRow:
    """Initial-map statistics of one scene (calibration runs): all trials, and the disconnected ones only."""

    scene: str
    trials: int
    disconnected: int
    num_random_seeds: Describe
    n_regions_all: Describe
    n_components_all: Describe
    n_regions: Describe  # disconnected trials (those Table II evaluates)
    n_components: Describe
    failed_inflations: int


def initial_map_rows(records: Iterable[Mapping[str, Any]]) -> list[InitialMapRow]:
    """Group ``initial_map`` records (``--initial-maps-only``) by scene."""
    by: dict[str, list[Mapping[str, Any]]] = {}
    for r in records:
        if r.get("kind") == "result" and r.get("unit") == "initial_map":
            by.setdefault(str(r.get("scene", "?")), []).append(r)
    out = []
    for scene, g in by.items():
        d = [r for r in g if not r.get("start_goal_connected")]
        out.append(InitialMapRow(
            scene, len(g), len(d), describe(r.get("num_random_seeds") or 0 for r in g),
            describe(r["n_regions_init"] for r in g), describe(r["n_components_init"] for r in g),
            describe(r["n_regions_init"] for r in d), describe(r["n_components_init"] for r in d),
            int(sum(r.get("num_failed_inflations_init", 0) for r in g))))
    return out


def initial_maps_markdown(rows: Sequence[InitialMapRow]) -> str:
    """Calibration table: seeds drawn, ``N_R^init``, ``N_V^init`` (all / disconnected trials) vs the paper."""
    cols = ("Scenario", "Trials [disconnected]", "K drawn [mean ± std]", "N_R^init all", "N_V^init all",
            "N_R^init disconnected vs paper", "N_V^init disconnected vs paper", "Failed inflations")
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for r in rows:
        pi = PAPER_INIT.get(r.scene)
        ms = lambda d: f"{_f(d.mean)} ± {_f(d.std)}"  # noqa: E731
        lines.append("| " + " | ".join([
            r.scene, f"{r.trials} [{r.disconnected}]", ms(r.num_random_seeds), ms(r.n_regions_all),
            ms(r.n_components_all), ms(r.n_regions) + " vs " + (f"{pi[0]:.2f} ± {pi[1]:.2f}" if pi else "–"),
            ms(r.n_components) + " vs " + (f"{pi[2]:.2f} ± {pi[3]:.2f}" if pi else "–"),
            str(r.failed_inflations),
        ]) + " |")
    return "\n".join(lines) + "\n"


def summarize_files(paths: Sequence[str | os.PathLike], out: str | os.PathLike, *, figure: bool = True,
                    strategies: Sequence[str] | None = None) -> SummaryFiles:
    """Re-summarize finished (or partial) sweeps without running anything: read every ``results.jsonl`` given
    (or found under a given folder), pool their records and write ``table2.md`` (Table II, the comparison with
    the paper, the trial counts and the provenance of every file: its header and ``sessions.jsonl``),
    ``table2.csv`` and ``table2.png`` into ``out``.

    Raises
    ------
    InvalidInputError
        No results file found.
    FileFormatError
        A results file is corrupt (the message names the file and line).
    """
    import json

    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            files += sorted(p.rglob("results.jsonl"))
        elif p.exists():
            files.append(p)
        else:
            raise InvalidInputError(f"summarize: {p} does not exist")
    if not files:
        raise InvalidInputError(f"summarize: no results.jsonl under {[str(p) for p in paths]}")
    records: list[dict] = []
    prov = []
    init_only = []
    for f in files:
        sf = read_results(f)
        for r in sf.records:
            if "scene" not in r:
                r = {**r, "scene": sf.header.get("config", {}).get("scene", "?")}
            records.append(r)
        cfg = sf.header.get("config", {})
        sess = []
        sp = f.parent / "sessions.jsonl"
        if sp.exists():
            sess = [json.loads(x) for x in sp.read_text(encoding="utf-8").splitlines() if x.strip()]
        init_only.append(bool(cfg.get("initial_maps_only")))
        prov.append(f"- `{f}`: scene `{cfg.get('scene')}`, fidelity "
                    f"`{cfg.get('fidelity', 'quick' if cfg.get('quick') else 'default')}`, seeds "
                    f"`{cfg.get('num_random_seeds')}`{_seed_distribution_text(cfg)}, config hash "
                    f"`{sf.header.get('config_hash')}`, created "
                    f"{sf.header.get('created')}, {len(sf.records)} records"
                    + "".join(f"\n  - session {s.get('started')} – {s.get('ended')}: commit "
                              f"`{s.get('commit')}`, host `{s.get('machine', {}).get('host')}` "
                              f"({s.get('machine', {}).get('cpus')} CPUs, load "
                              f"{s.get('machine', {}).get('loadavg')}), {s.get('trials_run')} trial(s) run; "
                              f"`{s.get('command')}`" for s in sess))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = table2_rows([r for r in records if r.get("unit") != "initial_map"], strategies)
    parts = ["# Table II (measured, re-summarized)\n"]
    if rows:
        parts += [to_markdown(rows), "## Beside the paper's Table II\n", to_markdown_vs_paper(rows)]
    irows = initial_map_rows(records)
    if irows:
        parts += ["## Initial maps only (calibration; no bridging)\n", initial_maps_markdown(irows)]
    parts += ["## Files\n", "\n".join(prov) + "\n"]
    md = out / "table2.md"
    md.write_text("\n".join(parts), encoding="utf-8")
    csv_path = out / "table2.csv"
    csv_path.write_text(to_csv(rows), encoding="utf-8")
    fig_path = None
    res = [r for r in records if r.get("kind") == "result" and r.get("unit") != "initial_map"]
    if figure and res:
        fig = box_figure(res, strategies)
        fig_path = out / "table2.png"
        fig.savefig(fig_path, dpi=110)
    return SummaryFiles(md, csv_path, fig_path, rows)
