"""Record a hash of every case of the benchmark suite's two splits (``python tests/data/make_suite_hashes.py``).

``suite_hashes.json`` holds, per split, one SHA-256 per case of :func:`training.comparison.suite.build_suite`
at the comparison's default size (:data:`CASES` per family and task): its family, task, index and seed,
the scenario's arrays (actuators, obstacles, start, goal, bounds) and name, the goal's holdability rate
and the noise model with the noise it gives at level 1. ``tests/test_suite_hashes.py`` rebuilds the
suite and compares: a refactor of the families, the suite's table or the generators must leave every
case as it was. Recorded from the code before the family registry (issue #36); a change that means to
move the cases re-records the file in the same commit and says why.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from training.comparison.suite import Case, SplitName, build_suite

CASES = 50  # the comparison's DEFAULT_CASES
SPLITS: tuple[SplitName, ...] = ("dev", "test")
OUT = Path(__file__).with_name("suite_hashes.json")


def case_key(case: Case) -> str:
    """``family/task/index``: a case's place in the suite."""
    return f"{case.family}/{case.task}/{case.index}"


def case_hash(case: Case) -> str:
    """SHA-256 of everything that makes the case: its identity, seed, scenario, goal rate and noise."""
    h = hashlib.sha256()
    s = case.scenario
    h.update(json.dumps([case.family, case.task, case.index, case.seed, case.split, case.noise_model, s.name]).encode())
    for array in (s.actuators, s.start, s.goal, *s.obstacles, np.asarray(s.bounds, dtype=float)):
        a = np.ascontiguousarray(array, dtype=np.float64)
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    h.update(np.float64(case.goal_rate).tobytes())
    h.update(json.dumps(dataclasses.asdict(case.noise(1.0)), sort_keys=True).encode())
    return h.hexdigest()


def record() -> dict[str, dict[str, str]]:
    """``{split: {case_key: case_hash}}`` for both splits at :data:`CASES` cases per family and task."""
    return {split: {case_key(c): case_hash(c) for c in build_suite(CASES, split=split)} for split in SPLITS}


if __name__ == "__main__":
    OUT.write_text(json.dumps(record(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {OUT}")
