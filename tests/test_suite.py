"""The suite's two splits: disjoint seeds and scenarios, apart from the validation stream."""

from __future__ import annotations

import pytest

from training.comparison.suite import FAMILIES, build_suite
from training.validation import VALIDATION_SEED


def test_dev_and_test_splits_are_disjoint_and_apart_from_validation() -> None:
    dev = build_suite(3, split="dev")
    test = build_suite(3, split="test")
    assert {c.split for c in dev} == {"dev"}
    assert {c.split for c in test} == {"test"}
    assert len(dev) == len(test) == 3 * 2 * len(FAMILIES)
    dev_seeds, test_seeds = {c.seed for c in dev}, {c.seed for c in test}
    assert not dev_seeds & test_seeds
    # Each split's seed blocks span 5 families x 100,000: validation (3,000,000 + up to 64) is in neither.
    for seeds in (dev_seeds, test_seeds):
        assert not any(VALIDATION_SEED <= s < VALIDATION_SEED + 100_000 for s in seeds)
    random_dev = [c.scenario.actuators.tobytes() for c in dev if c.family == "random"]
    random_test = [c.scenario.actuators.tobytes() for c in test if c.family == "random"]
    assert not set(random_dev) & set(random_test)


def test_the_default_split_is_dev_and_a_bad_split_is_refused() -> None:
    assert build_suite(1, tasks=["reach"], families=["paper"])[0].seed == 2_000_000
    assert build_suite(1, tasks=["reach"], families=["paper"], split="test")[0].seed == 4_000_000
    with pytest.raises(ValueError, match="split must be one of"):
        build_suite(1, split="train")  # type: ignore[arg-type]
