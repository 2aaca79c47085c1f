"""Table II statistics on a synthetic JSON-lines file with known quantiles."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge.bench import harness
from gcsbridge.bench.summary import (
    CSV_FIELDS,
    PAPER_TABLE_II,
    TABLE2_COLUMNS,
    box_figure,
    describe,
    table2_rows,
    to_csv,
    to_markdown,
    write_summary,
)
from gcsbridge.errors import InvalidInputError


def _write_synthetic(path):
    """Scene 'cage', 11 trials: trials 9 and 10 skipped; 9 trials per strategy with seconds 1..9 (rrtc) or
    10..90 (direct_line), ΔN_R 0..8, N_R^init = 10 + trial, N_V^init 2 or 4; rrtc succeeds on all, direct_line
    on
    6."""
    lines = [{"kind": "header", "format": harness.FORMAT, "name": "bridging", "config": {"seed": 0},
              "config_hash": "x", "trial_fn": "t", "created": "now", "gcsbridge_version": "0"}]
    for t in range(9):
        for s, scale in (("rrtc", 1.0), ("direct_line", 10.0)):
            lines.append({"kind": "result", "trial": t, "unit": s, "strategy": s, "scene": "cage",
                          "robot": "panda", "success": s == "rrtc" or t < 6, "status": "ok",
                          "n_regions_init": 10 + t, "n_components_init": 2 if t % 2 else 4,
                          "delta_regions": 8 - t, "seconds": scale * (t + 1)})
    lines += [{"kind": "skip", "trial": t, "scene": "cage", "reason": "already_connected"} for t in (9, 10)]
    path.write_text("".join(json.dumps(x) + "\n" for x in lines))


def test_known_quantiles(tmp_path):
    p = tmp_path / "results.jsonl"
    _write_synthetic(p)
    rows = table2_rows(harness.read_results(p).records, ["direct_line", "rrtc"])
    dl, rr = rows
    assert (dl.strategy, rr.strategy) == ("direct_line", "rrtc")
    assert rr.trials == 9 and rr.successes == 9 and dl.successes == 6 and rr.skipped == 2
    # seconds 1..9: median 5, Q1 3, Q3 7, P95 = 1 + 0.95 * 8 = 8.6 (linear interpolation)
    assert (rr.seconds.median, rr.seconds.q1, rr.seconds.q3) == (5.0, 3.0, 7.0)
    assert rr.seconds.p95 == pytest.approx(8.6)
    assert dl.seconds.p95 == pytest.approx(86.0)
    # N_R^init 10..18: mean 14, sample std sqrt(7.5)
    assert rr.n_regions_init.mean == 14.0 and rr.n_regions_init.std == pytest.approx(math.sqrt(7.5))
    # N_V^init: five 4s and four 2s
    assert rr.n_components_init.mean == pytest.approx(28 / 9)
    # ΔN_R 0..8 over all trials (failures included): mean 4, Q1 2, Q3 6
    assert (dl.delta_regions.mean, dl.delta_regions.q1, dl.delta_regions.q3) == (4.0, 2.0, 6.0)
    md = to_markdown(rows)
    assert "| " + " | ".join(TABLE2_COLUMNS) + " |" in md
    assert ("| panda | cage | RRT-C | 14.00 ± 2.74 | 3.11 ± 1.05 | 4.00, [2.00, 6.00] | 9/9 "
            "| 5.00, [3.00, 7.00], 8.60 |") in md
    assert "6/9" in md and "2 trial(s) skipped" in md
    parsed = list(csv.DictReader(io.StringIO(to_csv(rows))))
    assert tuple(parsed[0]) == CSV_FIELDS
    assert float(parsed[1]["seconds_p95"]) == pytest.approx(8.6) and parsed[0]["successes"] == "6"

    files = write_summary(p, tmp_path / "summary")
    assert files.markdown.read_text().count("| panda | cage |") == 2
    assert files.figure is not None and files.figure.stat().st_size > 1000


def test_box_figure_has_one_box_per_strategy(tmp_path):
    p = tmp_path / "results.jsonl"
    _write_synthetic(p)
    fig = box_figure(harness.read_results(p).records, ["direct_line", "rrtc"])
    ax_t, ax_d = fig.axes
    assert [t.get_text() for t in ax_t.get_xticklabels()] == ["DirectLine", "RRT-C"]
    # medians drawn at 50 (direct_line) and 5 (rrtc)
    medians = [ln.get_ydata()[0] for ln in ax_t.lines if len(ln.get_ydata()) == 2 and ln.get_ydata()[0] ==
               ln.get_ydata()[1]]
    assert 50.0 in medians and 5.0 in medians
    assert "ΔN_R" in ax_d.get_title()


@given(st.lists(st.floats(0, 1e4, allow_nan=False), min_size=1, max_size=40))
def test_describe_orders_quantiles(x):
    d = describe(x)
    assert d.min <= d.q1 <= d.median <= d.q3 <= d.p95 <= d.max
    assert d.n == len(x) and d.std >= 0
    assert np.isclose(d.mean, np.mean(x), rtol=1e-9, atol=1e-9)


def test_describe_empty_and_bad():
    assert describe([]).n == 0 and math.isnan(describe([]).median)
    with pytest.raises(InvalidInputError):
        describe([1.0, float("nan")])


def test_paper_headline_from_table():
    """The paper's overall success rates (69.2 %, 99.8 %, 100 %) follow from its Table II."""
    tot = {s: [sum(PAPER_TABLE_II[sc][s][i] for sc in PAPER_TABLE_II) for i in (0, 1)]
           for s in ("direct_line", "rrtc", "hybrid")}
    assert round(100 * tot["direct_line"][0] / tot["direct_line"][1], 1) == 69.2
    assert round(100 * tot["rrtc"][0] / tot["rrtc"][1], 1) == 99.8
    assert tot["hybrid"][0] == tot["hybrid"][1]


def test_vs_paper_table_and_summarize_files(tmp_path):
    from gcsbridge.bench.summary import PAPER_INIT, summarize_files, to_markdown_vs_paper

    (tmp_path / "a").mkdir()
    _write_synthetic(tmp_path / "a" / "results.jsonl")
    (tmp_path / "a" / "sessions.jsonl").write_text(json.dumps(
        {"command": "gcsbridge bench bridging --scene cage", "commit": "abc123", "started": "s", "ended": "e",
         "machine": {"host": "h", "cpus": 2, "loadavg": [1, 1, 1]}, "trials_run": 11}) + "\n")
    rows = table2_rows(harness.read_results(tmp_path / "a" / "results.jsonl").records,
                       ["rrtc", "direct_line"])
    md = to_markdown_vs_paper(rows)
    # 9 evaluated + 2 skipped trials; the paper's cage numbers beside ours
    assert "| cage | RRT-C | 9 + 2 | 14.00 ± 2.74 vs " in md
    assert f"{PAPER_INIT['cage'][0]:.2f} ± {PAPER_INIT['cage'][1]:.2f}" in md
    assert "9/9 (100 %) vs 97/97 (100 %)" in md
    assert "6/9 (67 %) vs 77/97 (79 %)" in md
    assert md.splitlines()[2].endswith("| – |")  # no cpu_seconds in these records: no CPU column value
    # with cpu_seconds = t / 2 on rrtc: median of 0, 0.5, ..., 4 is 2, quartiles (type 7) 1 and 3
    recs = [dict(r, cpu_seconds=r["trial"] / 2) if r.get("strategy") == "rrtc" else r
            for r in harness.read_results(tmp_path / "a" / "results.jsonl").records]
    cpu_md = to_markdown_vs_paper(table2_rows(recs, ["rrtc", "direct_line"]))
    assert "| 2.00 [1.00, 3.00] |" in cpu_md.splitlines()[2] and cpu_md.splitlines()[3].endswith("| – |")
    # re-summarize from the folder, without rerunning: same rows, provenance listed
    files = summarize_files([tmp_path], tmp_path / "out", figure=False, strategies=["rrtc", "direct_line"])
    assert [(r.scene, r.strategy, r.trials, r.successes, r.skipped) for r in files.rows] == \
        [(r.scene, r.strategy, r.trials, r.successes, r.skipped) for r in rows]
    text = files.markdown.read_text()
    assert "commit `abc123`" in text and "9 + 2" in text and "Beside the paper" in text
    with pytest.raises(InvalidInputError, match="no results"):
        summarize_files([tmp_path / "out"], tmp_path / "o2")


def test_initial_map_rows():
    from gcsbridge.bench.summary import initial_map_rows, initial_maps_markdown

    recs = [{"kind": "result", "trial": t, "unit": "initial_map", "scene": "cage", "num_random_seeds": 10 + t,
             "n_regions_init": 12 + t, "n_components_init": 3, "start_goal_connected": t == 0,
             "num_failed_inflations_init": 0} for t in range(5)]
    (row,) = initial_map_rows(recs)
    assert (row.trials, row.disconnected) == (5, 4)
    assert row.n_regions_all.mean == 14 and row.n_regions.mean == 14.5  # trial 0 (12 regions) is connected
    assert "| cage | 5 [4] | 12.00 ± 1.58 |" in initial_maps_markdown([row])
