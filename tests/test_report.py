"""The comparison's report as a person reads it: the leaderboard first, no table wider than 12
columns, signed numbers that keep their sign, a compact list of the agents not run, and the
published leaderboard (its JSON, its docs page, the README's tables) generated, not typed."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from actuator_env import paper_scenario
from training.comparison.analysis import NO_DIFFERENCE, aggregate_rows, paired_rows, summarize
from training.comparison.evaluation import Episode
from training.comparison.publish import RESULTS, load_summary, published_leaderboard
from training.comparison.report.document import Skipped, merge_note, skipped_table, write_report
from training.comparison.report.leaderboard import (
    REFERENCE,
    leaderboard,
    leaderboard_page,
    leaderboard_table,
    short_leaderboard_table,
    terminal_text,
)
from training.comparison.report.tables import difference_text, signed_points
from training.comparison.suite import FAMILIES, Case

ROOT = Path(__file__).resolve().parent.parent
MOST_COLUMNS = 12


def _episode(policy: str, family: str, index: int, success: bool, noise: float, task: str, variant: str) -> Episode:
    return Episode(
        policy=policy, variant=variant, family=family, task=task, index=index, noise=noise, success=success,
        ending="success" if success else "time_limit", collision=False, exited=False, steps=1, time=1.0,
        path_length=0.0, energy=0.0, final_distance=0.0, held_time=0.0, reached=success, goal_rate=0.0, note="",
        trajectory=[[15.0, 85.0], [20.0, 80.0]],
    )  # fmt: skip


def _cell(policy: str, family: str, successes: int, noise: float = 1.0, task: str = "reach", variant: str = "",
          cases: int = 20) -> list[Episode]:  # fmt: skip
    """``cases`` episodes of one cell, the first ``successes`` of them successes."""
    return [_episode(policy, family, i, i < successes, noise, task, variant) for i in range(cases)]


@pytest.mark.parametrize(
    ("value", "text"),
    [(-0.003, "-0"), (0.003, "+0"), (0.0, "+0"), (-1e-17, "+0"), (-0.006, "-1"), (0.12, "+12"), (-0.63, "-63")],
)
def test_a_signed_number_keeps_its_sign_when_it_rounds_to_zero(value: float, text: str) -> None:
    assert signed_points(value) == text


def test_an_interval_below_zero_does_not_end_at_plus_zero() -> None:
    # The published reach row of greedy-levels at noise 0: its upper end is -0.3 points.
    assert difference_text({"difference": -0.034, "low": -0.071, "high": -0.003}) == "-3 [-7, -0]"
    assert difference_text({"difference": 0.0, "low": 0.0, "high": 0.0}) == "+0 [+0, +0]"


def _run() -> list[Episode]:
    """pcs and two policies on two families at noise 1, pcs and one of them at noise 2."""
    episodes: list[Episode] = []
    for family in ("random", "paper"):  # arrive out of the suite's order
        episodes += _cell("pcs", family, 16) + _cell("worse", family, 4)
        for seed in range(3):
            episodes += _cell("close", family, 15 + seed % 2, variant=f"s{seed}")
        episodes += _cell("pcs", family, 10, noise=2.0) + _cell("worse", family, 9, noise=2.0)
    episodes += _cell("only-paper", "paper", 20)  # no pcs-run family of its own missing: paired on paper
    return episodes


def test_the_leaderboard_ranks_every_policy_by_its_difference_to_pcs_at_the_default_noise() -> None:
    episodes = _run()
    rows, aggregate = summarize(episodes), aggregate_rows(episodes)
    board = leaderboard(rows, aggregate, run="a test")
    assert (board["noise"], board["reference"], board["families"]) == (1.0, "pcs", ["paper", "random"])
    assert board["holm_tests"] == len(aggregate) == 4  # worse at 1 and 2, close and only-paper at 1
    reach = board["tasks"]["reach"]
    assert [e["policy"] for e in reach] == ["only-paper", "pcs", "close", "worse"]
    pcs = reach[1]
    assert (pcs["success"], pcs["difference"], pcs["verdict"]) == (0.8, 0.0, REFERENCE)
    worse = reach[3]
    assert worse["families"] == {"paper": 0.2, "random": 0.2}
    assert worse["difference"] == pytest.approx(-0.6)
    assert worse["verdict"] == "behind"
    assert worse["compared_families"] == ["paper", "random"]
    close = reach[2]
    assert close["success"] == pytest.approx((15 + 16 + 15) / 60)  # the seed mean, each case weighing the same
    assert close["verdict"] == NO_DIFFERENCE
    assert reach[0]["compared_families"] == ["paper"]
    lines = leaderboard_table(board, "reach").splitlines()
    assert lines[0] == "| policy | paper | random | all | vs pcs [95%] | verdict |"
    assert re.fullmatch(
        r"\| only-paper \(1 of 2 families\) \| 100% \| - \| 100% \| \+20 \[\+\d+, \+\d+\] \| no difference detected \|",
        lines[2],
    )
    assert lines[3] == "| pcs | 80% | 80% | 80% | 0 | reference |"
    assert re.fullmatch(r"\| worse \| 20% \| 20% \| 20% \| -60 \[-\d+, -\d+\] \| behind \|", lines[5])
    # The README's: the first two and the ones always shown, in the leaderboard's order.
    short = short_leaderboard_table(board, "reach", top=1, always=("worse",)).splitlines()
    assert short[0] == "| policy | success | vs pcs [95%] | verdict |"
    assert [line.split(" | ")[0] for line in short[2:]] == ["| only-paper (1 of 2 families)", "| worse"]
    # The JSON is what the comparison writes: it survives the round trip unchanged.
    assert json.loads(json.dumps(board)) == board


def test_without_the_default_noise_the_leaderboard_takes_the_nearest_level() -> None:
    episodes = [e for e in _run() if e.noise == 2.0]
    board = leaderboard(summarize(episodes), aggregate_rows(episodes))
    assert board["noise"] == 2.0
    assert [e["policy"] for e in board["tasks"]["reach"]] == ["pcs", "worse"]
    alone = leaderboard(summarize(_cell("greedy", "paper", 5)), [])
    assert alone["reference"] is None
    assert alone["tasks"]["reach"][0]["verdict"] is None
    assert leaderboard_table(alone, "reach").splitlines()[2] == "| greedy | 25% | 25% | - | - |"


def _tables(text: str) -> list[list[str]]:
    """The markdown tables of ``text``, each as its lines."""
    tables: list[list[str]] = []
    previous = False
    for line in text.splitlines():
        row = line.startswith("|")
        if row and not previous:
            tables.append([])
        if row:
            tables[-1].append(line)
        previous = row
    return tables


def _columns(line: str) -> int:
    return len(line.strip().strip("|").split("|"))


def test_a_full_report_leads_with_the_leaderboard_and_no_table_is_wider_than_12_columns(tmp_path: Path) -> None:
    suite = [Case(f, t, i, paper_scenario(), i, goal_rate=0.1) for f in FAMILIES for t in ("reach", "hold")
             for i in range(3)]  # fmt: skip
    episodes: list[Episode] = []
    for task in ("reach", "hold"):
        for family in FAMILIES:
            for noise in (0.0, 1.0, 2.0):
                episodes += _cell("pcs", family, 3, noise, task, cases=3)
                episodes += _cell("greedy", family, 1, noise, task, cases=3)
                for seed in range(3):
                    episodes += _cell("ppo-set", family, seed, noise, task, variant=f"s{seed}", cases=3)
    rows, paired, aggregate = summarize(episodes), paired_rows(episodes), aggregate_rows(episodes)
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "figures").symlink_to(tmp_path / "elsewhere")  # like docs/figures -> ../figures
    figures = {"success": tmp_path / "figures" / "s.png", "trajectories_reach": tmp_path / "t.png"}
    skipped = [Skipped("ppo", seed, family, task) for task in ("reach", "hold") for seed in (2, 0, 1)
               for family in ("hull-10", "large", "random-12")]  # fmt: skip
    report = tmp_path / "report.md"
    write_report(report, "a test", rows, suite, episodes, figures, skipped, paired, aggregate)
    text = report.read_text(encoding="utf-8")
    tables = _tables(text)
    assert len(tables) > 20
    widest = max(_columns(line) for table in tables for line in table)
    assert widest <= MOST_COLUMNS
    sections = re.findall(r"^## (.+)$", text, re.MULTILINE)
    assert sections[0] == "Leaderboard (noise 1)"
    assert sections[1] == "Verdicts against pcs"
    assert tables[0] == leaderboard_table(leaderboard(rows, aggregate), "reach").splitlines()
    assert "![success against noise](figures/s.png)" in text  # by its path from the report, the link kept
    # The agents not run: a row per policy and task, not a line per seed and family.
    assert text.endswith(skipped_table(skipped) + "\n")
    assert skipped_table(skipped).splitlines()[2:] == [  # the families in the suite's order
        "| ppo | reach | 0, 1, 2 | large, random-12, hull-10 |",
        "| ppo | hold | 0, 1, 2 | large, random-12, hull-10 |",
    ]


def test_the_terminal_gets_the_leaderboard_first_and_where_the_rest_is() -> None:
    episodes = _run()
    board = leaderboard(summarize(episodes), aggregate_rows(episodes))
    text = terminal_text(board, Path("results/report.md"))
    assert text.startswith("# Leaderboard at noise 1\n")
    assert text.index(leaderboard_table(board, "reach")) < text.index("results/report.md")
    assert text.rstrip().endswith("per-seed rates and how episodes ended.")


def test_the_report_header_names_the_merged_run_and_its_policies() -> None:
    merged = _cell("pcs-paper", "paper", 2, cases=3) + _cell("greedy", "paper", 2, cases=3)
    note = merge_note(merged, [Path("results-full")], ["pcs", "pcs-paper", "greedy"])
    assert note == (
        "; 6 more episodes, of 2 policies not run now (pcs-paper, greedy), merged from the earlier run in "
        "`results-full` (`--merge`, the folder as given on the command line)"
    )
    assert merge_note([], [Path("results-full")], ["pcs"]) == ""


# The published run (docs/results): its leaderboard is generated from its data, the docs page and the
# README's tables from the leaderboard.


def _published() -> dict[str, Any]:
    board: dict[str, Any] = json.loads((RESULTS / "leaderboard.json").read_text(encoding="utf-8"))
    return board


def test_the_published_leaderboard_is_the_one_of_the_published_data() -> None:
    assert _published() == json.loads(json.dumps(published_leaderboard(RESULTS))), (
        "docs/results/leaderboard.json is stale: python -m training.comparison.publish"
    )
    rows = load_summary(RESULTS)  # summary.csv: its numbers read back as numbers
    assert {type(rows[0][k]) for k in ("noise", "success_rate", "cases")} == {float, int}


def test_the_leaderboard_page_is_generated_from_the_published_json() -> None:
    page = (ROOT / "docs" / "leaderboard.md").read_text(encoding="utf-8")
    assert page == leaderboard_page(_published()), "docs/leaderboard.md is stale: python -m training.comparison.publish"
    assert "leaderboard.md" in (ROOT / "mkdocs.yml").read_text(encoding="utf-8")


@pytest.mark.parametrize("task", ["reach", "hold"])
def test_the_readme_leaderboard_tables_are_the_published_ones(task: str) -> None:
    table = short_leaderboard_table(_published(), task)
    assert table in (ROOT / "README.md").read_text(encoding="utf-8"), (
        f"README.md's {task} leaderboard is not short_leaderboard_table(docs/results/leaderboard.json):\n{table}"
    )


def test_the_published_report_leads_with_the_published_leaderboard_and_no_table_is_wider_than_12_columns() -> None:
    text = (RESULTS / "report.md").read_text(encoding="utf-8")
    board = _published()
    tables = _tables(text)
    assert max(_columns(line) for table in tables for line in table) <= MOST_COLUMNS
    assert re.findall(r"^## (.+)$", text, re.MULTILINE)[0] == "Leaderboard (noise 1)"
    assert tables[:2] == [leaderboard_table(board, task).splitlines() for task in ("reach", "hold")]
    assert f"Written by `python -m training.comparison`: {board['run']}." in text
