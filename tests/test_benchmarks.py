"""The benchmark scripts' measuring functions run (their timings are printed, never asserted)."""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.mark.parametrize("pool", [False, True])
def test_the_single_env_rate_is_measured_with_sampled_and_pre_drawn_actions(
    pool: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(BENCHMARKS))  # the scripts import their siblings, as when run as scripts
    run = importlib.import_module("benchmarks.run")
    rate = run.steps_per_second("ActuatorNet-v0", 20, pool)  # sampled actions once compared an array with None
    assert math.isfinite(rate)
    assert rate > 0
