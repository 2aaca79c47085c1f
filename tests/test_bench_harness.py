"""The sweep runner: resumable JSON lines, config hash, corrupt files, executors (serial, pool, Dask)."""

from __future__ import annotations

import io
import json

import pytest

from gcsbridge.bench import harness
from gcsbridge.bench.harness import Progress, read_results, run_sweep, synthetic_trial, trial_seed
from gcsbridge.errors import FileFormatError, InvalidInputError

CONFIG = {"scene": "synthetic", "seed": 3, "skip_every": 4, "p": {"a": 0.5, "b": 0.9}}
UNITS = ["a", "b"]


def _key(records):
    return sorted((json.dumps(r, sort_keys=True) for r in records))


def _run(tmp_path, trials=8, **kw):
    return run_sweep("synthetic", kw.pop("fn", synthetic_trial), kw.pop("config", CONFIG), trials=trials,
                     units=kw.pop("units", UNITS), out=tmp_path, progress=False, **kw)


def test_records_written_and_resume_skips_finished(tmp_path):
    rep = _run(tmp_path, trials=8)
    sf = read_results(rep.path)
    assert sf.header["kind"] == "header" and sf.header["config_hash"] == harness.config_hash(CONFIG)
    skipped = {r["trial"] for r in sf.skips}
    assert skipped == {0, 4}
    assert len(sf.results) == 2 * (8 - 2)
    assert rep.num_run == 8 and rep.num_records == 2 * 6 + 2
    # rerun: nothing to do, file unchanged
    before = rep.path.read_bytes()
    rep2 = _run(tmp_path, trials=8)
    assert rep2.num_run == 0 and rep2.num_done_before == 8 and rep.path.read_bytes() == before
    # extend: only new trials run, old lines kept verbatim
    rep3 = _run(tmp_path, trials=10)
    assert rep3.num_run == 2 and rep.path.read_bytes().startswith(before)
    # and a new unit runs only that unit on every non-skipped trial
    rep4 = _run(tmp_path, trials=10, units=["a", "b", "c"])
    sf = read_results(rep.path)
    assert rep4.num_records == 10 - 3  # trials 0, 4, 8 are skipped
    assert sum(r["unit"] == "c" for r in sf.results) == 7
    assert rep.log_path.exists() and "sweep synthetic" in rep.log_path.read_text()


def test_trial_seed_independent_of_number_of_trials():
    a = trial_seed(0, 5).generate_state(4)
    b = trial_seed(0, 5).generate_state(4)
    c = trial_seed(0, 6).generate_state(4)
    assert (a == b).all() and not (a == c).all()


_CALLS = {"n": 0, "k": None}


def interrupting_trial(config, trial, units):
    """Raise KeyboardInterrupt in the middle of the (k+1)-th trial, after its first unit."""
    for i, rec in enumerate(synthetic_trial(config, trial, units)):
        if _CALLS["k"] is not None and _CALLS["n"] == _CALLS["k"] and i == 1:
            raise KeyboardInterrupt
        yield rec
    _CALLS["n"] += 1


def test_interrupted_run_resumes_to_the_same_records(tmp_path):
    ref = read_results(_run(tmp_path / "ref", trials=7).path).records
    _CALLS.update(n=0, k=3)
    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path / "run", trials=7, fn=interrupting_trial)
    partial = read_results(tmp_path / "run" / harness.RESULTS_NAME)
    # trials 0..2 complete; trial 3 has its first unit (written as soon as it finished); nothing after
    assert max(r["trial"] for r in partial.records) == 3
    assert {r["unit"] for r in partial.results if r["trial"] == 3} == {"a"}
    _CALLS.update(k=None)
    rep = _run(tmp_path / "run", trials=7, fn=interrupting_trial)
    assert rep.num_done_before == 3
    assert _key(read_results(rep.path).records) == _key(ref)


def test_config_mismatch_is_refused_and_file_kept(tmp_path):
    rep = _run(tmp_path, trials=3)
    before = rep.path.read_bytes()
    with pytest.raises(FileFormatError, match="another configuration.*seed"):
        _run(tmp_path, trials=3, config={**CONFIG, "seed": 4})
    assert rep.path.read_bytes() == before


def test_corrupt_line_is_refused_and_file_kept(tmp_path):
    rep = _run(tmp_path, trials=3)
    lines = rep.path.read_text().splitlines(keepends=True)
    lines.insert(2, '{"kind": "result", "trial": 1, "unit": "a", "seconds": 1.0\n')  # missing brace
    rep.path.write_text("".join(lines))
    before = rep.path.read_bytes()
    with pytest.raises(FileFormatError, match="line 3: not valid JSON"):
        _run(tmp_path, trials=5)
    assert rep.path.read_bytes() == before
    # a valid JSON line that is not a record
    lines[2] = '{"kind": "result", "trial": -1, "unit": "a"}\n'
    rep.path.write_text("".join(lines))
    with pytest.raises(FileFormatError, match="line 3: 'trial'"):
        read_results(rep.path)
    # no header
    (tmp_path / "x.jsonl").write_text('{"kind": "result", "trial": 0, "unit": "a"}\n')
    with pytest.raises(FileFormatError, match="header"):
        read_results(tmp_path / "x.jsonl")
    (tmp_path / "e.jsonl").write_text("")
    with pytest.raises(FileFormatError, match="empty"):
        read_results(tmp_path / "e.jsonl")


def test_torn_last_line_is_set_aside(tmp_path):
    ref = read_results(_run(tmp_path / "ref", trials=4).path).records
    rep = _run(tmp_path / "run", trials=2)
    with open(rep.path, "a") as f:
        f.write('{"kind": "result", "trial": 2, "un')  # a killed writer
    assert max(r["trial"] for r in read_results(rep.path).records) == 1  # the torn line is not a record
    rep = _run(tmp_path / "run", trials=4)
    assert (tmp_path / "run" / (harness.RESULTS_NAME + ".torn")).read_text().startswith('{"kind": "result"')
    assert _key(read_results(rep.path).records) == _key(ref)


def broken_trial(config, trial, units):
    if trial == 1:
        raise RuntimeError("boom in trial 1")
    yield from synthetic_trial(config, trial, units)


def test_trial_exception_is_logged_and_retried(tmp_path):
    rep = _run(tmp_path, trials=3, fn=broken_trial, config={**CONFIG, "skip_every": 0})
    assert rep.num_errors == 1 and rep.num_run == 2
    assert "boom in trial 1" in rep.log_path.read_text()
    rep = _run(tmp_path, trials=3, config={**CONFIG, "skip_every": 0})
    assert rep.num_run == 1 and rep.num_errors == 0


def test_bad_arguments(tmp_path):
    with pytest.raises(InvalidInputError):
        _run(tmp_path, units=[])
    with pytest.raises(InvalidInputError):
        _run(tmp_path, trials=-1)
    # the scalar checks of gcsbridge._validation: the message names the argument; bools and fractions are
    # refused
    for kw, text in [({"trials": -1}, "trials must be an int >= 0, got -1"),
                     ({"trials": True}, "trials must be an int >= 0, got True"),
                     ({"trials": 2.5}, "trials must be an int >= 0, got 2.5"),
                     ({"jobs": 0}, "jobs must be an int >= 1, got 0")]:
        with pytest.raises(InvalidInputError) as err:
            _run(tmp_path / "bad", **kw)
        assert str(err.value) == text
    assert not (tmp_path / "bad").exists()  # checked before anything is written
    with pytest.raises(InvalidInputError, match="jobs must be an int >= 1, got 0"):
        harness.make_executor(None, 0)
    assert harness.make_executor(None, 1.0)[0] is None  # an integral float is an int (serial: no executor)


def test_process_pool_gives_the_same_records(tmp_path):
    ref = read_results(_run(tmp_path / "serial", trials=6).path).records
    par = read_results(_run(tmp_path / "pool", trials=6, jobs=2).path).records
    assert _key(par) == _key(ref)


def test_dask_local_cluster_gives_the_same_records(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    ref = read_results(_run(tmp_path / "serial", trials=5).path).records
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        rep = _run(tmp_path / "dask", trials=5, executor=client.get_executor())
    assert rep.num_run == 5
    assert _key(read_results(rep.path).records) == _key(ref)


def test_progress_bar_text():
    buf = io.StringIO()
    p = Progress(4, "bench", stream=buf)
    for _ in range(4):
        p.update()
    p.close()
    out = buf.getvalue()
    assert "bench [" in out and "4/4" in out and "#" * 24 in out
    quiet = io.StringIO()
    Progress(3, "x", stream=quiet, enabled=False).update()
    assert quiet.getvalue() == ""
