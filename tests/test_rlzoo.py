"""RL Zoo trains and replays ActuatorNet-v0 with the shipped hyperparameter file."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

# Not imported here: rl_zoo3 patches gymnasium's TimeLimit process-wide, which would change other tests.
if importlib.util.find_spec("rl_zoo3") is None:
    pytest.skip("RL Zoo is the optional 'zoo' extra", allow_module_level=True)
CONF = Path(__file__).resolve().parent.parent / "training" / "rlzoo" / "ppo.yml"


pytestmark = pytest.mark.integration


def test_rl_zoo_trains_and_enjoys_a_few_hundred_steps(tmp_path: Path) -> None:
    common = ["--algo", "ppo", "--env", "ActuatorNet-v0", "--gym-packages", "actuator_env"]
    logs = tmp_path / "logs"
    train = [sys.executable, "-m", "rl_zoo3.train", *common, "--conf-file", str(CONF), "-n", "512",
             "--eval-freq", "-1", "--log-folder", str(logs), "--seed", "0"]  # fmt: skip
    done = subprocess.run(train, cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert list(logs.glob("ppo/ActuatorNet-v0_1/ActuatorNet-v0.zip"))
    # One whole episode (400 steps at most): the file's paper-random layouts do not end in 30 steps.
    enjoy = [sys.executable, "-m", "rl_zoo3.enjoy", *common, "-f", str(logs), "-n", "450", "--no-render"]
    done = subprocess.run(enjoy, cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Mean reward" in done.stdout


def test_rl_zoo_optimize_runs_its_trials_and_finishes(tmp_path: Path) -> None:
    # Optuna trials, then the report RL Zoo writes with pandas (the step that used to fail). The
    # shipped file with 2 envs instead of 16: a sampled trial collects n_steps from every env (up to
    # 2048) and trains on them for up to 20 epochs, minutes with 16 envs on a busy 2-core machine.
    conf = tmp_path / "ppo.yml"
    conf.write_text(CONF.read_text(encoding="utf-8").replace("n_envs: 16", "n_envs: 2"), encoding="utf-8")
    assert "n_envs: 2" in conf.read_text(encoding="utf-8")
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "ActuatorNet-v0",
               "--gym-packages", "actuator_env", "--conf-file", str(conf), "-n", "256", "--optimize",
               "--n-trials", "2", "--n-jobs", "1", "--n-startup-trials", "1", "--n-evaluations", "1",
               "--eval-episodes", "1", "--log-folder", str(tmp_path / "logs"), "--seed", "0",
               "--sampler", "random", "--pruner", "none"]  # fmt: skip
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    assert list((tmp_path / "logs").rglob("report_*.csv"))


def test_rl_zoo_trains_the_set_policy_by_name(tmp_path: Path) -> None:
    conf = CONF.parent / "ppo_set.yml"
    # No --env-kwargs: the file's env_kwargs give the set rows (and the training reward weights).
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "ActuatorNet-v0", "--gym-packages",
               "actuator_env", "training.networks.set_policy", "--conf-file", str(conf), "-n", "512",
               "--eval-freq", "-1", "--log-folder", str(tmp_path / "logs"), "--seed", "0"]  # fmt: skip
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    (saved,) = (tmp_path / "logs").glob("ppo/ActuatorNet-v0_1/ActuatorNet-v0.zip")
    from stable_baselines3 import PPO

    from training.networks.set_policy import SetActorCriticPolicy

    assert isinstance(PPO.load(saved, device="cpu").policy, SetActorCriticPolicy)
