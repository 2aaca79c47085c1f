"""``gcsbridge bench summarize``: re-summarize committed Table II results without rerunning anything.

Reads ``results.jsonl`` files (or every one under the folders given, e.g. ``docs/results/table2``), pools
their records, and writes ``table2.md`` (Table II in the paper's columns, the same rows beside the paper's
numbers with the number of evaluated and skipped trials of every row, and each file's provenance from its
header and ``sessions.jsonl``), ``table2.csv`` and ``table2.png`` into ``--out``. Example::

    gcsbridge bench summarize docs/results/table2 --out runs/table2-summary
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Command-line options of ``gcsbridge bench summarize``."""
    parser.add_argument("paths", nargs="+", type=Path,
                        help="results.jsonl files, or folders searched recursively for results.jsonl")
    parser.add_argument("--out", type=Path, default=Path("bench-results/summary"),
                        help="output folder for table2.md / table2.csv / table2.png")
    parser.add_argument("--no-figure", action="store_true", help="no box-plot figure")


def run(args: argparse.Namespace) -> int:
    """Write the summary; print Table II beside the paper's. Returns 0."""
    from .summary import summarize_files, to_markdown_vs_paper

    files = summarize_files(args.paths, args.out, figure=not args.no_figure)
    print(to_markdown_vs_paper(files.rows) if files.rows else files.markdown.read_text(encoding="utf-8"))
    print(f"wrote {files.markdown}, {files.csv}" + (f", {files.figure}" if files.figure else ""))
    return 0
