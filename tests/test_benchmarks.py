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


def test_the_planner_benchmark_runs_and_prints_its_ratios(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    mpc = importlib.import_module("benchmarks.mpc")
    mpc.main(["--quick", "--repeats", "1"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("one core (numba threads 1)")
    labels = [line.split("  ")[1] if "  " in line else line for line in lines[1:]]
    assert len(labels) == 6
    ratio = float(lines[3].split()[-2])  # look-ahead / vector env
    assert math.isfinite(ratio)
    assert ratio > 0
