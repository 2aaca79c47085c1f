"""``gcsbridge bench iris-compat`` (Table I): formatting, bad input, results-file checks (the run itself is a
benchmark, minutes to hours in 14-D, so it is not run here)."""

from __future__ import annotations

import json

from gcsbridge.bench import iris_compat
from gcsbridge.cli import main

ROW = {"generator": "iris_zo", "label": "IRIS-ZO (gcsbridge)", "quick": True, "N_R": [25, 40], "N_V": [17, 1],
       "T_inflate_s": 120.0, "ORI": [16, 102, 28], "T_bridge_s": [60.0, 30.0, 6.0], "gcs_status": "success",
       "cost": 34.289}


def test_table1_columns_and_paper_rows():
    md = iris_compat.format_table1([ROW])
    head = md.splitlines()[0]
    for col in ("N_R init → final", "N_V init → final", "T_inflate (min)", "[O, R, I]", "T_bridge (min) [R + I + C]",
                "GCS cost L + T"):
        assert col in head
    assert "| IRIS-ZO (gcsbridge) (quick) | 25 → 40 | 17 → 1 | 2.00 | 16, 102, 28 | 1.00 + 0.50 + 0.10 | 34.29" in md
    assert "| paper: IRIS-NP2 | 24 → 28 | 6 → 1 | 180.35 | 4, 7, 4 | 0.73 + 106.40 + 0.20 | 19.26 |" in md
    assert set(iris_compat.available()) <= set(iris_compat.INFLATORS) and "iris_zo" in iris_compat.available()


def test_bad_input(tmp_path, capsys):
    assert main(["bench", "iris-compat", "--inflators", "iris_np", "--out", str(tmp_path)]) == 2
    assert "unknown region generator ['iris_np']" in capsys.readouterr().err
    (tmp_path / "table1.json").write_text(json.dumps({"config_hash": "other", "config": {"seed": 9}, "rows": []}))
    before = (tmp_path / "table1.json").read_bytes()
    assert main(["bench", "iris-compat", "--inflators", "iris_zo", "--out", str(tmp_path)]) == 2
    assert "another configuration" in capsys.readouterr().err
    assert (tmp_path / "table1.json").read_bytes() == before
    (tmp_path / "table1.json").write_text("{not json")
    assert main(["bench", "iris-compat", "--inflators", "iris_zo", "--out", str(tmp_path)]) == 2
    assert "corrupt" in capsys.readouterr().err
