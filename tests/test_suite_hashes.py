"""Every case of both splits reproduces its recording (tests/data/suite_hashes.json, made by
tests/data/make_suite_hashes.py before the family registry): the scenario arrays, seeds, goal rates
and noise model of each case, so a refactor of the families or the suite moves no case."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path

import pytest

from training.comparison.suite import SplitName, build_suite

DATA = Path(__file__).resolve().parent / "data"
_spec = importlib.util.spec_from_file_location("make_suite_hashes", DATA / "make_suite_hashes.py")
assert _spec is not None
assert _spec.loader is not None
make_suite_hashes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_suite_hashes)

RECORDED: dict[str, dict[str, str]] = json.loads((DATA / "suite_hashes.json").read_text())


@pytest.mark.parametrize("split", make_suite_hashes.SPLITS)
def test_every_case_of_the_split_hashes_as_recorded(split: SplitName) -> None:
    cases = build_suite(make_suite_hashes.CASES, split=split)
    now = {make_suite_hashes.case_key(c): make_suite_hashes.case_hash(c) for c in cases}
    assert set(now) == set(RECORDED[split])  # the same families, tasks and indices
    moved = sorted(key for key, digest in now.items() if RECORDED[split][key] != digest)
    assert not moved, f"{len(moved)} cases of the {split} split changed, e.g. {moved[:5]}"


def test_the_hash_sees_a_changed_case() -> None:
    case = build_suite(1, tasks=["reach"], families=["random"], split="test")[0]
    digest = make_suite_hashes.case_hash(case)
    assert digest == RECORDED["test"]["random/reach/0"]
    moved = case.scenario.replace(goal=case.scenario.goal + 1e-9)
    assert make_suite_hashes.case_hash(dataclasses.replace(case, scenario=moved)) != digest
    assert make_suite_hashes.case_hash(dataclasses.replace(case, seed=case.seed + 1)) != digest
    assert make_suite_hashes.case_hash(dataclasses.replace(case, noise_model="paper")) != digest
