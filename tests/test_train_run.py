"""What a training run does around ``model.learn``: its threads, its progress bar's total, its final
report, and the refusal of a run of no steps."""

from __future__ import annotations

import json
from pathlib import Path

import numba
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC

import training.networks.set_policy  # noqa: F401  (registers "SetPolicy")
from actuator_env.cli import run_cli
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.errors import ConfigError
from training.rl.run_tools import set_threads, steps_run
from training.train import Args, main, parse_args, train


@pytest.mark.parametrize("value", ["-5", "0"])
def test_a_run_of_no_steps_is_refused_naming_the_flag_and_value(value: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ConfigError, match=rf"--timesteps must be a positive number of environment steps, got {value}"):
        parse_args(["--timesteps", value])
    with pytest.raises(SystemExit) as stop:
        run_cli(main, ["--timesteps", value])
    assert stop.value.code == 2  # not 0, as it was
    assert f"--timesteps must be a positive number of environment steps, got {value}" in capsys.readouterr().err


@pytest.mark.parametrize("scenario", ["random+nope", "random+large", "no-such-family"])
def test_a_bad_scenario_is_refused_before_the_run_folder_exists(scenario: str, tmp_path: Path) -> None:
    from actuator_env.errors import ScenarioError

    with pytest.raises(ScenarioError, match=scenario.replace("+", r"\+")):
        train(Args(scenario=scenario, timesteps=64, out=str(tmp_path / "runs")))
    assert not (tmp_path / "runs").exists()  # no args.json, no empty checkpoints/ left to look like a run


def test_threads_set_torch_and_numba_the_latter_bounded_by_its_pool() -> None:
    before = torch.get_num_threads(), numba.get_num_threads()
    try:
        assert set_threads(1) == (1, 1)
        pool = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
        assert set_threads(pool + 7) == (pool + 7, pool)
        assert set_threads(0) == (pool + 7, pool)  # 0 leaves both as they are
    finally:
        torch.set_num_threads(before[0])
        numba.set_num_threads(before[1])
    with pytest.raises(ConfigError, match=r"--threads must be 0 .* got -1"):
        Args(threads=-1)


def test_the_steps_a_run_takes_are_whole_rollouts_and_collections() -> None:
    env = ActuatorNetSB3VecEnv(2, scenario="random", observation="set")
    ppo = PPO("SetPolicy", env, n_steps=64, batch_size=64, device="cpu")
    assert steps_run(ppo, 100, 0) == 128
    assert steps_run(ppo, 128, 0) == 128
    assert steps_run(ppo, 228, 128) == 256  # a resumed run counts from its checkpoint's step
    sac = SAC("MlpPolicy", ActuatorNetSB3VecEnv(2), buffer_size=100, device="cpu")
    assert steps_run(sac, 101, 0) == 102


def test_a_run_reports_its_final_validation_and_counts_its_real_steps(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = torch.get_num_threads(), numba.get_num_threads()
    args = Args(
        algo="ppo", scenario="random", observation="set", timesteps=100, n_envs=2, eval_freq=64,
        eval_episodes=3, out=str(tmp_path), run_name="r", progress=True, threads=1,
    )  # fmt: skip
    try:
        run = train(args, {"n_steps": 32, "batch_size": 64, "n_epochs": 1})
        assert (torch.get_num_threads(), numba.get_num_threads()) == (1, 1)
    finally:
        torch.set_num_threads(before[0])
        numba.set_num_threads(before[1])
    summary = json.loads((run / "summary.json").read_text(encoding="utf-8"))
    with np.load(run / "evaluations.npz") as data:
        last, step = float(data["successes"][-1].mean()), int(data["timesteps"][-1])
    assert summary["timesteps"] == step == 128  # two rollouts of 2 envs x 32 steps: the final model's validation
    assert (summary["validation_success"], summary["validation_step"]) == (last, 128)
    assert (summary["validation_episodes"], summary["validation_curve"]) == (3, "evaluations.npz")
    out = capsys.readouterr()
    assert f"validation success {last:.3f} at step 128 (3 episodes; curve: {run / 'evaluations.npz'})" in out.out
    assert "128/128" in out.err  # the bar's total is the steps run, not the 100 asked for
    assert "/100" not in out.err
