"""The benchmark's verdicts: the test's false-positive rate at equal success, Holm over a table's
cells, the aggregate over families, and the tables that show them."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from baselines.statistics import permutation_p
from training.comparison.analysis import NO_DIFFERENCE, aggregate_rows, paired_rows, summarize
from training.comparison.evaluation import Episode
from training.comparison.report.document import write_report
from training.comparison.report.tables import paired_table, task_table
from training.comparison.report.verdicts import aggregate_table, verdict_table
from training.comparison.suite import FAMILIES

ALPHA = 0.05
TABLES = 2000  # simulated tables of CASES cases: the rejection rate's standard error is ~0.5 points
CASES = 50
TOLERANCE = 0.01  # the rejection rate may exceed ALPHA by this much (about twice its standard error)


def _rejection_rate(seeds: int, spread: str, shift: float = 0.0, tables: int = TABLES) -> float:
    """Rejections at ALPHA among ``tables`` simulated tables: per case a success probability (drawn
    from Beta(1/2, 1/2) for ``"beta"``, else the constant ``float(spread)``), the policy's ``seeds``
    runs and the reference's one run Bernoulli with it (the policy's plus ``shift``)."""
    rng = np.random.default_rng(seeds * 1000 + len(spread))
    p = rng.beta(0.5, 0.5, (tables, CASES)) if spread == "beta" else np.full((tables, CASES), float(spread))
    policy = (rng.random((tables, seeds, CASES)) < np.minimum(1.0, p + shift)[:, None, :]).astype(float)
    reference = (rng.random((tables, 1, CASES)) < p[:, None, :]).astype(float)
    rejected = sum(permutation_p([(a, b)]) < ALPHA for a, b in zip(policy, reference, strict=True))
    return rejected / tables


@pytest.mark.parametrize(
    ("seeds", "spread", "tables"),
    # Beta(1/2, 1/2): cases from nearly always solved to nearly never. The constants are where the
    # old tests failed with 3 seeds: counting the cases above / below the reference (McNemar on seed
    # means) rejects ~37% at 15%; a sign flip of the seed means ~7% at 95% (twice the tables there,
    # to tell 7% from 6%).
    [(1, "beta", TABLES), (3, "beta", TABLES), (3, "0.15", TABLES), (3, "0.95", 2 * TABLES)],
)
def test_at_equal_true_success_the_test_rejects_at_most_alpha(seeds: int, spread: str, tables: int) -> None:
    assert _rejection_rate(seeds, spread, tables=tables) <= ALPHA + TOLERANCE


def test_the_test_detects_a_real_difference() -> None:
    # 30 points more likely to succeed on every case (capped at 1; Beta-spread cases): most tables see it.
    assert _rejection_rate(3, "beta", shift=0.3, tables=200) > 0.8


def _episode(policy: str, family: str, index: int, success: bool, variant: str = "", **where: Any) -> Episode:
    return Episode(
        policy=policy, variant=variant, family=family, task=where.get("task", "reach"), index=index,
        noise=where.get("noise", 1.0), success=success, ending="success" if success else "time_limit",
        collision=False, exited=False, steps=1, time=1.0, path_length=0.0, energy=0.0, final_distance=0.0,
        held_time=0.0, reached=success, goal_rate=0.0, note="", trajectory=[],
    )  # fmt: skip


def _cell(policy: str, family: str, successes: list[bool], variant: str = "", **where: Any) -> list[Episode]:
    return [_episode(policy, family, i, s, variant, **where) for i, s in enumerate(successes)]


BASE = [True] * 30 + [False] * 20
CLEAR = [True] * 38 + [False] * 12  # 8 more cases than BASE, none fewer: exact p = 2 * 0.5^8
WORSE = [True] * 20 + [False] * 30  # 10 fewer, none more: p = 2 * 0.5^10


def test_holm_over_a_tables_cells_turns_a_lone_significant_cell_into_no_difference() -> None:
    alone = paired_rows(_cell("pcs", "paper", BASE) + _cell("a", "paper", CLEAR))
    (row,) = alone
    assert row["p"] == pytest.approx(2 * 0.5**8, rel=1e-9)
    assert (row["p_holm"], row["holm_tests"], row["verdict"]) == (pytest.approx(row["p"]), 1, "ahead")
    assert (row["cases_policy_higher"], row["cases_reference_higher"]) == (8, 0)
    # The same cell among six more families where a equals pcs: Holm multiplies its p by 7.
    episodes = _cell("pcs", "paper", BASE) + _cell("a", "paper", CLEAR)
    for family in FAMILIES[1:]:
        episodes += _cell("pcs", family, BASE) + _cell("a", family, BASE)
    episodes += _cell("pcs", "paper", BASE, noise=2.0) + _cell("a", "paper", WORSE, noise=2.0)  # another table
    rows = {(r["family"], r["noise"]): r for r in paired_rows(episodes)}
    paper = rows[("paper", 1.0)]
    assert paper["p"] == pytest.approx(2 * 0.5**8, rel=1e-9)
    assert paper["p_holm"] == pytest.approx(7 * 2 * 0.5**8, rel=1e-9)
    assert paper["holm_tests"] == 7
    assert paper["verdict"] == NO_DIFFERENCE
    assert all(rows[(f, 1.0)]["verdict"] == NO_DIFFERENCE for f in FAMILIES)
    worse = rows[("paper", 2.0)]  # alone in its table (noise 2): its own Holm family
    assert (worse["holm_tests"], worse["verdict"]) == (1, "behind")
    assert worse["p_holm"] == pytest.approx(2 * 0.5**10, rel=1e-9)
    assert not any("mcnemar" in key for key in paper)
    assert {r["policy"] for r in rows.values()} == {"a"}


def test_a_cell_with_several_seeds_is_tested_on_its_seed_matrix() -> None:
    rng = np.random.default_rng(11)
    seeds = (rng.random((3, CASES)) < 0.5).tolist()
    episodes = _cell("pcs", "random", BASE)
    for k, successes in enumerate(seeds):
        episodes += _cell("agent", "random", successes, variant=f"s{k}")
    (row,) = paired_rows(episodes)
    mine, theirs = np.array(seeds, dtype=float), np.array([BASE], dtype=float)
    assert (row["seeds"], row["reference_runs"], row["cases"]) == (3, 1, CASES)
    assert row["p"] == pytest.approx(permutation_p([(mine, theirs)]), rel=1e-12)
    assert row["difference"] == pytest.approx(mine.mean() - theirs.mean())
    assert row["improvement_probability"] == pytest.approx((1 + row["difference"]) / 2)
    assert row["low"] <= row["difference"] <= row["high"]
    assert row["mdd"] is not None
    assert row["mdd"] > 0


def test_the_aggregate_pools_the_families_both_ran_and_is_its_own_holm_family() -> None:
    episodes: list[Episode] = []
    for family in reversed(FAMILIES[:3]):  # arrive out of the suite's order
        episodes += _cell("pcs", family, BASE) + _cell("a", family, CLEAR)
        episodes += _cell("pcs", family, BASE, noise=2.0) + _cell("a", family, BASE, noise=2.0)
    episodes += _cell("pcs", "large", BASE) + _cell("b", "large", WORSE)  # b ran one family only
    rows = {(r["policy"], r["noise"]): r for r in aggregate_rows(episodes)}
    assert set(rows) == {("a", 1.0), ("a", 2.0), ("b", 1.0)}
    pooled = rows[("a", 1.0)]
    assert pooled["families"] == list(FAMILIES[:3])
    assert pooled["cases"] == 3 * CASES
    assert pooled["difference"] == pytest.approx(8 / 50)
    assert pooled["p"] == pytest.approx(2 * 0.5**24, rel=1e-9)  # 24 discordant cases, all one way
    assert all(r["holm_tests"] == 3 for r in rows.values())  # every row of the aggregate: one family
    assert pooled["p_holm"] == pytest.approx(min(1.0, 3 * pooled["p"]), rel=1e-9)
    assert pooled["verdict"] == "ahead"
    assert rows[("a", 2.0)]["verdict"] == NO_DIFFERENCE
    assert rows[("a", 2.0)]["mdd"] is None  # identical on every case: no discordance to size a test by
    assert rows[("b", 1.0)]["families"] == ["large"]
    assert rows[("b", 1.0)]["verdict"] == "behind"


def test_a_cells_case_interval_is_wilson_and_the_tables_are_split_by_noise() -> None:
    episodes = _cell("pcs", "paper", [True] * CASES) + _cell("pcs", "random", BASE)
    episodes += _cell("pcs", "paper", [False] * CASES, noise=2.0)
    rows = summarize(episodes)
    full = next(r for r in rows if (r["family"], r["noise"]) == ("paper", 1.0))
    assert full["case_ci_low"] == pytest.approx(50 / (50 + 1.96**2))  # Wilson at 50/50: not 100-100
    assert full["case_ci_high"] == 1.0
    lines = task_table(rows, "reach", 1.0).splitlines()
    assert lines[0] == "| policy | paper | random |"
    assert lines[2] == "| pcs | 100% [93-100] | 60% [46-72] |"
    assert task_table(rows, "reach", 2.0).splitlines()[2] == "| pcs | 0% [0-7] |"


def test_a_paired_table_shows_only_the_verdicts_that_hold() -> None:
    rows = paired_rows(
        _cell("pcs", "paper", BASE)
        + _cell("a", "paper", CLEAR)
        + _cell("pcs", "random", BASE)
        + _cell("a", "random", BASE)
    )
    lines = paired_table(rows, "reach", 1.0).splitlines()
    assert lines[0] == "| policy | paper | random |"
    assert re.fullmatch(r"\| a \| \+16 \[\+\d+, \+\d+\] \*\*ahead\*\* \| \+0 \[\+0, \+0\] \|", lines[2])


def _aggregate(policy: str, noise: float, families: int, verdict: str, **values: float) -> dict[str, Any]:
    row: dict[str, Any] = {"policy": policy, "reference": "pcs", "task": "reach", "noise": noise,
                           "families": list(FAMILIES[:families]), "cases": 50 * families, "verdict": verdict,
                           "improvement_low": 0.4, "improvement_high": 0.5, "p": 0.2, "p_holm": 0.9}  # fmt: skip
    row.update(values)
    row["improvement_probability"] = (1 + row["difference"]) / 2
    return row


VERDICT_CELL = re.compile(r"(\d+)% vs (\d+)%, ([+-]\d+) \[([+-]\d+), ([+-]\d+)\]( \*\*(ahead|behind)\*\*)?")


def test_the_readme_verdict_table_has_its_documented_format() -> None:
    aggregate = [
        _aggregate("ppo-set", 0.0, 7, "behind", policy_success=0.86, reference_success=0.97, difference=-0.11,
                   low=-0.14, high=-0.08),
        _aggregate("ppo-set", 1.0, 7, NO_DIFFERENCE, policy_success=0.88, reference_success=0.9, difference=-0.021,
                   low=-0.07, high=0.004),
        _aggregate("ppo", 1.0, 4, "behind", policy_success=0.4, reference_success=0.97, difference=-0.57,
                   low=-0.62, high=-0.52),
    ]  # fmt: skip
    lines = verdict_table(aggregate, "reach").splitlines()
    assert lines[:2] == ["| policy | noise 0 | noise 1 |", "|---|---|---|"]
    assert lines[2] == "| ppo-set | 86% vs 97%, -11 [-14, -8] **behind** | 88% vs 90%, -2 [-7, +0] |"
    assert lines[3] == "| ppo (4 of 7 families) | - | 40% vs 97%, -57 [-62, -52] **behind** |"
    # Every cell parses back to its row (the published tables' test's job: docs/comparison.md).
    levels = [float(h.strip().removeprefix("noise ")) for h in lines[0].strip("|").split("|")[1:]]
    by_key = {(r["policy"], r["noise"]): r for r in aggregate}
    for line in lines[2:]:
        name, *cells = (c.strip() for c in line.strip("|").split("|"))
        for level, cell in zip(levels, cells, strict=True):
            row = by_key.get((name.split(" (")[0], level))
            if row is None:
                assert cell == "-"
                continue
            match = VERDICT_CELL.fullmatch(cell)
            assert match is not None
            keys = ("policy_success", "reference_success", "difference", "low", "high")
            assert [int(v) for v in match.groups()[:5]] == [round(100 * row[k]) for k in keys]
            assert (match.group(7) or NO_DIFFERENCE) == row["verdict"]
    assert verdict_table([], "reach") == "No aggregate rows for reach."


def test_the_report_leads_with_the_aggregate_verdicts(tmp_path: Path) -> None:
    episodes = _cell("pcs", "paper", BASE) + _cell("a", "paper", CLEAR)
    rows, paired, aggregate = summarize(episodes), paired_rows(episodes), aggregate_rows(episodes)
    table = aggregate_table(aggregate, "reach", 1.0).splitlines()
    assert table[0].startswith("| policy | cases | success | pcs | difference [95%] | P(X > pcs) [95%] | p |")
    assert table[2].startswith("| a | 50 | 76% | 60% | +16 [")
    assert table[2].endswith("| 0.008 | 0.008 | ahead |")
    report = tmp_path / "report.md"
    write_report(report, "test", rows, [], episodes, {"success": tmp_path / "s.png"}, [], paired, aggregate)
    text = report.read_text(encoding="utf-8")
    assert text.index("## Verdicts against pcs") < text.index("### reach, noise 1") < text.index("## The suite")
    assert text.index("## Success: reach") < text.index("## Paired differences to pcs")
    assert "Holm over the 1 cells of this table (50 cases each): 1 ahead, 0 behind" in text
    detectable = r"50 cases pooled. Minimum detectable difference \(80% power at the Bonferroni level 0.05/1, "
    assert re.search(detectable + r"from each row's own discordance\): \d+ points\.", text)
    assert "McNemar's exact test on the discordant" not in text
