"""The published leaderboard, regenerated from a comparison's saved results without running an episode.

Usage::

    python -m training.comparison.publish    # docs/results -> its leaderboard.json, docs/leaderboard.md
    python -m training.comparison.publish --results results --page leaderboard.md

Reads ``aggregate.json`` and the summary rows (``summary.json``, else ``summary.csv``) of
``--results`` and the run's description from its ``report.md`` (the ``Written by ...`` line), and
writes ``--results/leaderboard.json`` (:func:`~training.comparison.report.leaderboard.leaderboard`) and the
page ``--page`` (:func:`~training.comparison.report.leaderboard.leaderboard_page` of that JSON).
"""

from __future__ import annotations

import argparse
import csv
import json
import re
from pathlib import Path
from typing import Any

from actuator_env.cli import HelpFormatter, run_cli
from actuator_env.errors import ConfigError
from training.atomic import atomic_write_text
from training.comparison.report.leaderboard import leaderboard, leaderboard_page

ROOT = Path(__file__).resolve().parent.parent.parent
RESULTS = ROOT / "docs" / "results"  # the published run's data
PAGE = ROOT / "docs" / "leaderboard.md"
TEXT_FIELDS = ("policy", "task", "family")  # summary.csv's columns that are no numbers
INT_FIELDS = ("seeds", "cases", "errors")
WRITTEN_BY = re.compile(r"^Written by `python -m training\.comparison`: (.*)\.$", re.MULTILINE)


def load_summary(folder: Path) -> list[dict[str, Any]]:
    """The summary rows of a comparison's ``folder``: ``summary.json``, else ``summary.csv`` with its
    numbers read back as numbers (``per_seed``, which the CSV leaves out, missing).

    Raises:
        ConfigError: the folder has neither.
    """
    if (folder / "summary.json").exists():
        rows: list[dict[str, Any]] = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        return rows
    if not (folder / "summary.csv").exists():
        raise ConfigError(f"{folder}: no summary.json or summary.csv there (a comparison's --out folder)")
    with (folder / "summary.csv").open(encoding="utf-8", newline="") as table:
        return [
            {
                key: value if key in TEXT_FIELDS else int(value) if key in INT_FIELDS else float(value)
                for key, value in row.items()
            }
            for row in csv.DictReader(table)
        ]


def run_description(folder: Path) -> str:
    """The run's description: the header of ``folder/report.md`` (``""`` without one)."""
    report = folder / "report.md"
    if not report.exists():
        return ""
    found = WRITTEN_BY.search(report.read_text(encoding="utf-8"))
    return found.group(1) if found else ""


def published_leaderboard(folder: Path = RESULTS) -> dict[str, Any]:
    """The leaderboard of the comparison saved in ``folder``
    (:func:`~training.comparison.report.leaderboard.leaderboard`).

    Raises:
        ConfigError: ``folder`` holds no ``aggregate.json`` or no summary.
    """
    if not (folder / "aggregate.json").exists():
        raise ConfigError(f"{folder}: no aggregate.json there (a comparison's --out folder)")
    aggregate = json.loads((folder / "aggregate.json").read_text(encoding="utf-8"))
    return leaderboard(load_summary(folder), aggregate, run=run_description(folder))


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Write ``leaderboard.json`` into ``--results`` and the docs page ``--page``; returns the leaderboard."""
    parser = argparse.ArgumentParser(
        prog="python -m training.comparison.publish", description=__doc__, formatter_class=HelpFormatter
    )
    parser.add_argument("--results", type=Path, default=RESULTS, help="a comparison's output folder")
    parser.add_argument("--page", type=Path, default=PAGE, help="the markdown page to write")
    args = parser.parse_args(argv)
    board = published_leaderboard(args.results)
    atomic_write_text(args.results / "leaderboard.json", json.dumps(board, indent=2) + "\n")
    atomic_write_text(args.page, leaderboard_page(board))
    print(f"wrote {args.results / 'leaderboard.json'} and {args.page}")
    return board


if __name__ == "__main__":
    run_cli(main)
