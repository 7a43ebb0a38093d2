"""The entropy-decay recipe (training/recipes/entropy_decay.py): the worked example of adding a recipe."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3 import PPO

from actuator_env.errors import ConfigError
from training.agents.policies import load_manifest
from training.recipes import check_run, recipe_for
from training.recipes.entropy_decay import entropy_coefficient
from training.ship import main as ship
from training.train import Args, train


def test_a_run_decays_its_entropy_bonus_and_ships_with_its_parameters(tmp_path: Path) -> None:
    args = Args(
        recipe="entropy-decay", recipe_param="start=0.02,halflife=64", scenario="random", observation="set",
        timesteps=128, n_envs=2, eval_freq=10_000, eval_episodes=2, out=str(tmp_path), run_name="r",
        progress=False, threads=1,
    )  # fmt: skip
    assert recipe_for(args).name == "entropy-decay"
    run = train(args, {"n_steps": 32, "batch_size": 64, "n_epochs": 1})
    model = PPO.load(run / "model.zip", device="cpu")
    assert model.ent_coef == pytest.approx(entropy_coefficient(0.02, 64, 128)) == pytest.approx(0.005)
    ship([str(run), "--agents", str(tmp_path / "agents"), "--name", "ppo-set-entropy"])
    (agent,) = load_manifest(tmp_path / "agents")
    assert (agent.recipe, agent.recipe_params) == ("entropy-decay", {"start": 0.02, "halflife": 64})
    assert "--recipe entropy-decay --recipe-param start=0.02,halflife=64" in agent.record["command"]
    entry = json.loads((tmp_path / "agents" / "manifest.json").read_text(encoding="utf-8"))["agents"][0]
    assert entry["recipe"] == "entropy-decay"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"recipe_param": "start=0"}, r"start must be a number > 0, got 0"),
        ({"recipe_param": "halflife=1.5"}, r"halflife must be a whole number of steps >= 1, got 1.5"),
        ({"recipe_param": "rate=1"}, r"takes \['halflife', 'start'\], got \['rate'\]"),
        ({"algo": "sac"}, r"sets PPO's entropy coefficient, got --algo sac"),
    ],
)
def test_bad_parameters_are_refused_by_name(kwargs: dict[str, str], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        check_run(Args(recipe="entropy-decay", **kwargs))  # type: ignore[arg-type]


def test_the_coefficient_halves_every_halflife() -> None:
    np.testing.assert_allclose([entropy_coefficient(0.04, 10, s) for s in (0, 10, 20, 30)], [0.04, 0.02, 0.01, 0.005])
