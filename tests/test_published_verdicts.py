"""What the README and the docs say about who is ahead of PCS is what the corrected test gave.

``docs/results/`` holds the published run's ``aggregate.json`` and ``paired.json`` (from
``python -m training.comparison``, the commands in ``docs/comparison.md``); the verdict tables of
``docs/comparison.md`` must be :func:`training.comparison.report.verdicts.verdict_table` of that file, cell for
cell (the README's leaderboard tables are checked against it in ``tests/test_report.py``), and no
page may use the words of the uncorrected verdicts of the 0.x snapshots.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from training.comparison.analysis import NO_DIFFERENCE
from training.comparison.report.verdicts import verdict_table

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results"
DOCS = sorted(p for p in (ROOT / "docs").glob("**/*.md") if p.name != "changelog.md")  # the changelog keeps history
PAGES = ("README.md", *(str(p.relative_to(ROOT)) for p in DOCS))
# 0.x's words for a cell that had not passed a corrected test: "ties PCS", "a win", "beats PCS".
UNCORRECTED = re.compile(r"\bties? (?:with )?(?:`?pcs`?|PCS)\b|\bwins?\b|\bbeats? (?:`?pcs`?|PCS)\b", re.IGNORECASE)


def _aggregate() -> list[dict[str, object]]:
    rows: list[dict[str, object]] = json.loads((RESULTS / "aggregate.json").read_text(encoding="utf-8"))
    return rows


@pytest.mark.parametrize("task", ["reach", "hold"])
def test_the_comparison_pages_verdict_table_is_the_published_aggregate(task: str) -> None:
    table = verdict_table(_aggregate(), task)
    assert table in (ROOT / "docs" / "comparison.md").read_text(encoding="utf-8"), (
        f"docs/comparison.md's {task} verdict table is not verdict_table(docs/results/aggregate.json):\n{table}"
    )


def test_the_published_verdicts_are_corrected_ones() -> None:
    rows = _aggregate() + json.loads((RESULTS / "paired.json").read_text(encoding="utf-8"))
    for row in rows:
        assert row["verdict"] in ("ahead", "behind", NO_DIFFERENCE)
        significant = float(str(row["p_holm"])) < 0.05
        assert (row["verdict"] != NO_DIFFERENCE) == significant, row


@pytest.mark.parametrize("page", PAGES)
def test_no_page_calls_a_cell_a_win_or_a_tie(page: str) -> None:
    text = (ROOT / page).read_text(encoding="utf-8")
    found = [m.group(0) for m in UNCORRECTED.finditer(text)]
    assert not found, f"{page}: {found[:5]} (say ahead / behind / no difference detected, from the corrected test)"
