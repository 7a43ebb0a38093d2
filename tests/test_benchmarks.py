"""Every benchmark script runs: its ``main(["--quick", ...])`` in this process, and the lines it
prints have the promised structure (every row, finite positive numbers, the ratios). Timings are
printed by the scripts, never asserted here. Each test also checks that the script left the
process's global state (numba's threads, the BLAS pools' threads, the environment variables) as it
found it."""

from __future__ import annotations

import importlib
import math
import os
import re
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import gymnasium  # noqa: F401  (imported before any test: its import sets PYGAME_HIDE_SUPPORT_PROMPT)
import numba
import pytest
from threadpoolctl import threadpool_info

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
NUMBER = re.compile(r"(?<![\w.])-?\d[\d,]*(?:\.\d+)?")  # not the 95 of p95, nor the -9 of (1-9)


def _script(name: str, monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    """The benchmark script ``name`` imported as a module (importing it does no work)."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))  # the scripts import their siblings, as when run as scripts
    return importlib.import_module(f"benchmarks.{name}")


def _numbers(text: str) -> list[float]:
    """The numbers in ``text`` (thousands separators allowed)."""
    return [float(match.replace(",", "")) for match in NUMBER.findall(text)]


def _positive(values: list[float]) -> None:
    assert values
    for value in values:
        assert math.isfinite(value)
        assert value > 0


def _table(lines: list[str], header: str) -> list[list[str]]:
    """The cells of the Markdown table whose header line starts with ``header``."""
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    assert set(lines[start + 1]) <= set("|-")
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def _spread(cell: str) -> tuple[float, float, float]:
    """``median (min-max)`` as three numbers."""
    match = re.fullmatch(r"([\d,.]+) \(([\d,.]+)-([\d,.]+)\)", cell)
    assert match, cell
    median, low, high = (float(group.replace(",", "")) for group in match.groups())
    assert low <= median <= high
    return median, low, high


@pytest.fixture(autouse=True)
def _global_state_kept() -> Iterator[None]:
    """The script under test leaves numba's threads, the loaded BLAS pools' threads and the
    environment variables as they were."""
    threads = numba.get_num_threads()
    pools = {pool["filepath"]: pool["num_threads"] for pool in threadpool_info()}
    environment = _environment()
    yield
    assert numba.get_num_threads() == threads
    after = {pool["filepath"]: pool["num_threads"] for pool in threadpool_info()}
    assert {path: after[path] for path in pools} == pools
    assert _environment() == environment


# Set by others than the scripts: pytest (the test's phase) and torch's inductor (at PPO's first use).
FOREIGN_VARIABLES = frozenset({"PYTEST_CURRENT_TEST", "KMP_DUPLICATE_LIB_OK", "TORCHINDUCTOR_CACHE_DIR"})


def _environment() -> dict[str, str]:
    """The environment variables but :data:`FOREIGN_VARIABLES`."""
    return {name: value for name, value in os.environ.items() if name not in FOREIGN_VARIABLES}


@pytest.mark.parametrize("pool", [False, True])
def test_the_single_env_rate_is_measured_with_sampled_and_pre_drawn_actions(
    pool: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    run = _script("run", monkeypatch)
    rate = run.steps_per_second("ActuatorNet-v0", 20, pool)  # sampled actions once compared an array with None
    assert math.isfinite(rate)
    assert rate > 0


@pytest.mark.integration  # PPO trains 6 times and the 1000 x 1000 capture grid runs 3 times: minutes on 2 cores
def test_run_prints_every_table_with_its_ratios(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _script("run", monkeypatch).main(["--quick"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("machine: ")
    single = _table(lines, "| single env")
    assert [row[0] for row in single] == [
        "Pendulum-v1, sampled each step", "Pendulum-v1, pre-drawn actions", "CartPole-v1, sampled each step"
    ]  # fmt: skip
    vector = _table(lines, "| vector env, N")
    assert [row[0] for row in vector] == ["1", "64", "1024", "8192"]
    for row in single + vector + _table(lines, "| PPO training"):
        _positive([_spread(cell)[0] for cell in row[1:]])
    captures = _table(lines, "| capture region")
    assert [row[0] for row in captures] == ["100 x 100 grid", "1000 x 1000 grid"]
    plans = _table(lines, "| PCS, random layout")
    assert [row[0] for row in plans] == ["8 actuators", "100 actuators", "1000 actuators"]
    assert all("triangle path" in row[3] for row in plans)


def test_the_planner_benchmark_runs_and_prints_its_ratios(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _script("mpc", monkeypatch).main(["--quick", "--repeats", "1"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("one core (numba threads 1)")
    labels = [line.split("  ")[1] if "  " in line else line for line in lines[1:]]
    assert len(labels) == 6
    ratio = float(lines[3].split()[-2])  # look-ahead / vector env
    assert math.isfinite(ratio)
    assert ratio > 0


def test_env_rates_prints_the_vector_and_single_rates(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _script("env_rates", monkeypatch).main(["--quick"])
    (line,) = capsys.readouterr().out.splitlines()
    cells = [cell.split(": ") for cell in line.split(" | ")]
    assert [label for label, _ in cells] == ["N=1", "N=64", "N=1024", "single"]
    _positive([_numbers(rate)[0] for _, rate in cells])


def test_integrator_accuracy_prints_evaluations_and_deviations(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _script("integrator_accuracy", monkeypatch).main(["--quick"])
    compared, evaluations, deviation = capsys.readouterr().out.splitlines()
    assert re.fullmatch(r"steps compared: \d+ \(3 trajectories of up to 40 steps, seed 0\)", compared)
    _positive(_numbers(compared)[:1])
    assert evaluations.startswith("field evaluations per step: mean ")
    mean, most = _numbers(evaluations)
    assert 1 <= mean <= most
    match = re.fullmatch(r"deviation from solve_ivp \[units\]: max ([\d.]+), p95 ([\d.]+), mean ([\d.]+)", deviation)
    assert match, deviation
    largest, p95, average = (float(group) for group in match.groups())
    assert 0 <= average <= largest
    assert 0 <= p95 <= largest
    assert largest < 2.55  # 0.1.0's explicit Euler's largest deviation over the full run's 200 trajectories


def test_pcs_planning_prints_a_row_per_task_with_the_plan_share(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _script("pcs_planning", monkeypatch).main(["--quick"])
    rows = _table(capsys.readouterr().out.splitlines(), "| task ")
    assert [row[0] for row in rows] == ["reach", "hold"]
    for _, plan, episode, steps, share in rows:
        _positive([_spread(plan)[0], float(episode), float(steps)])
        assert re.fullmatch(r"\d+%", share)


def test_profile_step_prints_the_splits_and_the_row_parts(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _script("profile_step", monkeypatch).main(["--quick"])
    lines = capsys.readouterr().out.splitlines()
    assert re.fullmatch(
        r"single env: sample [\d.]+ us, step [\d.]+ us, of which transition [\d.]+ us and resets [\d.]+ us", lines[0]
    )
    _positive(_numbers(lines[0])[:3])  # resets may take 0.0 us in so few steps
    assert re.fullmatch(
        r"vector env, N = 1024: step [\d.]+ ms \([\d,]+ env-steps/s\), transition \d+%, resets \d+%, "
        r"field evaluations per env step [\d.]+",
        lines[1],
    )
    _positive([_numbers(lines[1])[i] for i in (1, 2, 3, 5)])  # resets may take 0% in so few calls
    assert lines[2] == "compiled row, one thread, N = 1024: ns per row, median of 3 (min-max), share"
    parts = [line.split("  ")[1].strip() for line in lines[3:9]]
    assert parts == ["transition", "integrator", "path query", "observation", "noise draw", "the rest"]
    for line in lines[3:8]:
        _positive(_numbers(line)[:3])
        assert line.endswith("%")
    assert lines[9] == "  (the integrator's figure includes the noise draw)"


def test_roadmap_build_prints_a_row_per_size_against_the_first(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _script("roadmap_build", monkeypatch).main(["--quick"])
    rows = _table(capsys.readouterr().out.splitlines(), "| actuators | build [s] median (min-max) | x the 8-actuator")
    assert [row[0] for row in rows] == ["8", "10"]
    assert rows[0][2] == "1.00"
    for _, build, ratio, nodes, edges in rows:
        _spread(build)  # a build can round to 0.00 s
        _positive([float(ratio), float(nodes), float(edges)])


def test_soak_reports_its_progress_and_no_non_finite_value(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _script("soak", monkeypatch).main(["--quick"]) == 0
    header, *progress, done = capsys.readouterr().out.splitlines()
    assert header.split() == ["steps", "steps/s", "episodes", "max", "evals", "non-finite", "RSS", "MB"]
    assert [int(line.split()[0]) for line in progress] == [1000, 2000]
    for line in progress:
        _, rate, episodes, evaluations, bad, memory = _numbers(line)
        _positive([rate, episodes, evaluations, memory])
        assert bad == 0
    assert re.fullmatch(
        r"done: 2000 steps, \d+ episodes, largest field-evaluation count of a step \d+, "
        r"\d+ steps ran out of substeps, 0 non-finite values",
        done,
    )


def test_threads_prints_idle_and_busy_rates_of_each_build(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _script("threads", monkeypatch).main(["--quick"])  # starts the busy-looping process twice, ~0.5 s each
    lines = capsys.readouterr().out.splitlines()
    assert re.fullmatch(r"numba [\d.]+, \d+ threads; env-steps/s, medians of 1", lines[0])
    rows = _table(lines, "| N | serial | threaded | adaptive |")
    assert [row[0] for row in rows] == ["16", "256"]
    for row in rows:
        assert len(row) == 8
        _positive([float(cell.replace(",", "")) for cell in row[1:]])  # six rates and busy / idle
    assert lines[-1].startswith("threading layer: ")
