import subprocess
import sys

from gcsbridge.cli import BENCHMARKS, main


def test_help_lists_commands(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "demo" in out and "bench" in out


def test_unknown_benchmark_is_a_clear_error(capsys):
    assert main(["bench", "no-such-bench"]) == 2
    assert "unknown benchmark" in capsys.readouterr().err


def test_bench_list(capsys):
    assert main(["bench", "--help"]) == 0
    out = capsys.readouterr().out
    for name in BENCHMARKS:
        assert name in out


def test_console_script_runs_demo(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "gcsbridge.cli", "demo", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert "gcsbridge demo" in proc.stdout
