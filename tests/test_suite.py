"""The suite: its seven families as described, its cases per family, and two splits with disjoint,
reproducible seeds and scenarios, apart from the validation stream."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from actuator_env.scenarios.generators import paper_scenario
from actuator_env.step.params import TASKS
from training.comparison.suite import (
    FAMILIES,
    FAMILY_STRIDE,
    SEED_BLOCKS,
    SPLIT_SEEDS,
    SUITE_FAMILIES,
    TASK_STRIDE,
    Case,
    SuiteFamily,
    build_suite,
    suite_table,
)
from training.rl.validation import VALIDATION_SEED

CASES = 3
# What suite.py's docstring says of each family: (actuators, obstacles, fixed start and goal, noise model).
DESCRIBED = {
    "paper": (8, 1, True, "project"),
    "paper-random": (8, 1, False, "project"),
    "random": (8, 1, False, "project"),
    "large": (20, 3, False, "project"),
    "random-12": (12, 1, False, "project"),
    "paper-cone": (8, 1, True, "paper"),
    "hull-10": (10, 0, False, "project"),
}


@pytest.fixture(scope="module")
def splits() -> dict[str, list[Case]]:
    return {split: build_suite(CASES, split=split) for split in ("dev", "test")}


def _drawn(case: Case) -> bytes:
    """What a random draw decides: the layout and both endpoints."""
    s = case.scenario
    return b"".join([s.actuators.tobytes(), s.start.tobytes(), s.goal.tobytes(), *(p.tobytes() for p in s.obstacles)])


def test_the_families_are_the_seven_described(splits: dict[str, list[Case]]) -> None:
    assert set(FAMILIES) == set(DESCRIBED)
    assert len(FAMILIES) == 7
    paper = paper_scenario()
    for case in splits["dev"] + splits["test"]:
        actuators, obstacles, fixed, noise_model = DESCRIBED[case.family]
        s = case.scenario
        assert s.actuators.shape == (actuators, 2), case.family
        assert len(s.obstacles) == obstacles, case.family
        assert case.noise_model == noise_model, case.family
        if case.family.startswith("paper"):  # the paper layout, with its endpoints or random ones
            np.testing.assert_array_equal(s.actuators, paper.actuators)
        assert (np.array_equal(s.start, paper.start) and np.array_equal(s.goal, paper.goal)) == fixed, case.family
        if case.family == "hull-10" or case.task == "hold":
            assert case.goal_rate > 0.0, f"{case.family} {case.task}: the goal must be holdable"


def test_every_family_and_task_has_the_cases_asked_for(splits: dict[str, list[Case]]) -> None:
    for cases in splits.values():
        counts = Counter((c.family, c.task) for c in cases)
        assert counts == {(f, t): CASES for f in FAMILIES for t in TASKS}
        for family in FAMILIES:
            for task in TASKS:
                assert [c.index for c in cases if (c.family, c.task) == (family, task)] == list(range(CASES))
    assert len(build_suite(5, tasks=["reach"], families=["hull-10"])) == 5


def test_the_seeds_follow_the_blocks_and_the_cases_are_reproducible(splits: dict[str, list[Case]]) -> None:
    for split, cases in splits.items():
        for c in cases:
            assert c.split == split
            block = SUITE_FAMILIES[c.family].seed_block
            expected = SPLIT_SEEDS[split] + block * FAMILY_STRIDE + TASKS.index(c.task) * TASK_STRIDE
            assert c.seed == expected + c.index
    again = build_suite(CASES, split="test")
    assert [c.seed for c in again] == [c.seed for c in splits["test"]]
    assert [_drawn(c) for c in again] == [_drawn(c) for c in splits["test"]]
    assert [c.goal_rate for c in again] == [c.goal_rate for c in splits["test"]]


def test_dev_and_test_splits_are_disjoint_and_apart_from_validation(splits: dict[str, list[Case]]) -> None:
    dev, test = splits["dev"], splits["test"]
    assert not {c.seed for c in dev} & {c.seed for c in test}
    # Whole blocks, not just these cases: every seed a split can give (up to TASK_STRIDE cases per family
    # and task) lies in its own range, apart from the other split's and from validation's first 100,000.
    ranges = {
        split: (base, base + (SEED_BLOCKS - 1) * FAMILY_STRIDE + len(TASKS) * TASK_STRIDE)
        for split, base in SPLIT_SEEDS.items()
    }
    (dev_lo, dev_hi), (test_lo, test_hi) = ranges["dev"], ranges["test"]
    assert dev_hi <= test_lo or test_hi <= dev_lo
    for lo, hi in ranges.values():
        assert hi <= VALIDATION_SEED or lo >= VALIDATION_SEED + 100_000
        assert lo >= 100_000  # training draws small seeds
    # The random draws differ between the splits (the fixed paper preset, by design, does not).
    drawn = [c for c in dev + test if c.family not in ("paper", "paper-cone")]
    dev_draws = {_drawn(c) for c in drawn if c.split == "dev"}
    test_draws = {_drawn(c) for c in drawn if c.split == "test"}
    assert len(dev_draws) == len(test_draws) == CASES * len(TASKS) * (len(FAMILIES) - 2)  # no repeats within
    assert not dev_draws & test_draws


def test_the_default_split_is_dev_and_a_bad_split_is_refused() -> None:
    assert build_suite(1, tasks=["reach"], families=["paper"])[0].seed == 2_000_000
    assert build_suite(1, tasks=["reach"], families=["paper"], split="test")[0].seed == 4_000_000
    with pytest.raises(ValueError, match="split must be one of"):
        build_suite(1, split="train")  # type: ignore[arg-type]


def test_the_seed_blocks_are_explicit_so_the_tables_order_moves_no_case() -> None:
    # The blocks the families had when their place in the table gave them: kept as numbers.
    assert {n: f.seed_block for n, f in SUITE_FAMILIES.items()} == {
        "paper": 0, "paper-random": 1, "random": 2, "large": 3, "random-12": 4, "paper-cone": 5, "hull-10": 6,
    }  # fmt: skip
    assert all(f.seed_block < SEED_BLOCKS for f in SUITE_FAMILIES.values())
    # A subset, in another order, holds the same cases as the whole suite.
    whole = {(c.family, c.task, c.index): c.seed for c in build_suite(1, tasks=["reach"])}
    part = build_suite(1, tasks=["reach"], families=["hull-10", "random"])
    assert [(c.family, c.seed) for c in part] == [(f, whole[(f, "reach", 0)]) for f in ("hull-10", "random")]


def test_the_suite_table_refuses_a_shared_block_a_repeated_name_and_unknown_values() -> None:
    with pytest.raises(ValueError, match="'a' and 'b' share seed block 7"):
        suite_table(SuiteFamily("a", "random", 7), SuiteFamily("b", "large", 7))
    with pytest.raises(ValueError, match="suite family 'a' is listed twice"):
        suite_table(SuiteFamily("a", "random", 7), SuiteFamily("a", "large", 8))
    with pytest.raises(ValueError, match="unknown scenario family 'huge'; known: \\['paper'"):
        SuiteFamily("a", "huge", 7)
    with pytest.raises(ValueError, match="seed_block must be in \\[0, 10\\), got 10"):
        SuiteFamily("a", "random", 10)
    with pytest.raises(ValueError, match="noise_model must be one of \\['project', 'paper'\\], got 'loud'"):
        SuiteFamily("a", "random", 7, noise_model="loud")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown family 'huge'; known: \\['paper'"):
        build_suite(1, families=["huge"])
