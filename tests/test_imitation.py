"""DAgger for the set policy: the exponential head, the teachers, and a short run end to end."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from actuator_env.errors import ConfigError
from training.agents.model_files import load_agent
from training.imitate import PlanOrGreedy, main, make_teacher
from training.networks.set_policy import ExponentialHead


def test_exponential_head_spans_decades_and_inverts() -> None:
    head = ExponentialHead(hidden=4, decades=3.0)
    z = th.tensor([-1.0, 0.0, 1.0])
    actions = head.to_action(z)
    amplitudes = (actions + 1.0) / 2.0
    np.testing.assert_allclose(amplitudes.numpy(), [0.0, (10**1.5 - 1.0) / 999.0, 1.0], atol=1e-6)
    grid = th.linspace(-1.0, 1.0, 41)
    np.testing.assert_allclose(head.to_latent(head.to_action(grid)).numpy(), grid.numpy(), atol=1e-5)
    # 0.01 and 0.03 are as far apart in z as 0.1 and 0.3 are, roughly (log spacing).

    def z_of(amplitude: float) -> float:
        return float(head.to_latent(th.tensor([2.0 * amplitude - 1.0]))[0])

    assert z_of(0.03) - z_of(0.01) == pytest.approx(z_of(0.3) - z_of(0.1), rel=0.35)


def test_unknown_teacher_is_an_error() -> None:
    with pytest.raises(ValueError, match="teacher must be one of"):
        make_teacher("oracle")
    assert isinstance(make_teacher("pcs+greedy"), PlanOrGreedy)


def test_plan_or_greedy_uses_pcs_where_it_has_a_plan_and_greedy_elsewhere() -> None:
    from actuator_env.envs.vector import ActuatorNetVectorEnv
    from baselines.heuristics import GreedyPusher
    from baselines.pcs import PCSPolicy
    from training.comparison.suite import build_suite

    cases = build_suite(20, tasks=["hold"], families=["random"])  # PCS plans 34 of the first 50
    env = ActuatorNetVectorEnv(len(cases), scenario=cases[0].scenario, task="hold")
    env.reset(seed=[c.seed for c in cases], options={"scenarios": [c.scenario for c in cases]})
    view = env.policy_view()
    teacher = PlanOrGreedy()
    actions = teacher.act(None, view)
    planned = np.array([c is not None and not c.reason for c in teacher.pcs.controllers])
    assert planned.any()
    assert not planned.all()
    np.testing.assert_array_equal(actions[planned], PCSPolicy().act(None, view)[planned])
    np.testing.assert_array_equal(actions[~planned], GreedyPusher().act(None, view)[~planned])


@pytest.mark.integration
def test_a_dagger_run_on_a_mixture_draws_and_records_its_families(tmp_path: Path) -> None:
    from training.ship import entry

    run = main(
        ["--task", "reach", "--scenario", "random+paper-random", "--rounds", "1", "--steps-per-round", "10",
         "--num-envs", "2", "--epochs", "1", "--validation-cases", "4", "--out", str(tmp_path)]
    )  # fmt: skip
    assert json.loads((run / "args.json").read_text())["scenario"] == "random+paper-random"
    shipped = entry(run, "mixed")
    assert shipped["scenario"] == "random+paper-random"
    assert "--scenario random+paper-random" in shipped["command"]


@pytest.mark.integration
def test_a_short_dagger_run_writes_a_model_that_loads(tmp_path: Path) -> None:
    run = main(
        ["--task", "reach", "--rounds", "2", "--steps-per-round", "20", "--num-envs", "4", "--epochs", "1",
         "--validation-cases", "4", "--out", str(tmp_path)]
    )  # fmt: skip
    summary = json.loads((run / "summary.json").read_text())
    assert summary["best_phase"] in ("dagger 0", "dagger 1")
    rows = (run / "progress.csv").read_text().splitlines()
    assert len(rows) == 1 + 1 + 2  # header, the teacher's validation, two rounds
    import gymnasium as gym

    env = gym.make("ActuatorNet-v0", scenario="random", observation="set")
    model = load_agent("ppo", run / "model.zip", env)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (8,)
    assert model.policy.amplitude_decades == 3.0

    # Fine-tuning only, from that model: validated at the start and every 1,024 PPO steps.
    tuned = main(
        ["--task", "reach", "--rounds", "0", "--num-envs", "4", "--validation-cases", "4", "--init",
         str(run / "model.zip"), "--finetune-timesteps", "2048", "--finetune-check", "1024",
         "--out", str(tmp_path / "ft")]
    )  # fmt: skip
    with (tuned / "progress.csv").open() as f:
        phases = [row["phase"] for row in csv.DictReader(f)]
    assert phases == ["teacher", "init", "ppo", "ppo"]

    from training.diagnostics.curves import load_curve

    name, (steps, success) = load_curve(tuned)
    assert name == "dagger (reach)"
    np.testing.assert_array_equal(steps, [1024, 2048])
    assert success.shape == (2,)


def test_a_squeeze_imitation_from_a_shipped_agent_starts_as_it_and_ships_under_its_own_name(tmp_path: Path) -> None:
    from training.ship import entry

    agent = "agents/ppo-set-ft-log_hold_s0.zip"
    run = main(
        ["--task", "hold", "--teacher", "agent+squeeze", "--teacher-agent", agent, "--init", agent,
         "--observation", "set-squeeze", "--z-clip", "--noise-range", "1,2", "--eval-noise", "1,2",
         "--rounds", "1", "--steps-per-round", "10", "--num-envs", "4", "--epochs", "1",
         "--validation-cases", "4", "--out", str(tmp_path)]
    )  # fmt: skip
    with (run / "progress.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [row["phase"] for row in rows] == ["teacher", "init", "dagger"]
    # The start is the agent itself (the same amplitudes), validated on the same layouts and levels.
    from training.agents.policies import ModelPolicy
    from training.imitate import Args, validate

    probe = gym.make("ActuatorNetHold-v0", scenario="random", observation="set")
    alone = ModelPolicy(load_agent("ppo", agent, probe), "log")
    args = Args(task="hold", observation="set", eval_noise="1,2", validation_cases=4)
    assert float(rows[1]["validation_success"]) == pytest.approx(validate(None, args, alone))
    shipped = entry(run)
    assert (shipped["name"], shipped["file"], shipped["observation"]) == (
        "dagger-agent-squeeze",
        "dagger-agent-squeeze_hold_s0.zip",
        "set-squeeze",
    )
    assert "--teacher-agent agents/ppo-set-ft-log_hold_s0.zip" in shipped["command"]


def test_the_planner_around_the_bare_agent_has_the_agent_as_its_base_and_shields_it_in_both_tasks() -> None:
    from actuator_env.envs.vector import ActuatorNetVectorEnv
    from baselines.mpc import MPCPolicy
    from training.imitation.teachers import SetAgent, make_teacher

    agent = "agents/ppo-set-ft-log_reach_s0.zip"
    teacher = make_teacher("agent+mpc", agent)
    assert isinstance(teacher, MPCPolicy)
    assert isinstance(teacher.base, SetAgent)
    assert teacher.settings.shield_reach
    env = ActuatorNetVectorEnv(4, scenario="random", task="reach", observation="set", noise=2.0)
    observation, _ = env.reset(seed=1)
    view = env.policy_view()
    planned = teacher.act(observation, view)
    alone = SetAgent(agent).act(observation, view)
    changed = [row for row in range(4) if teacher.statistics(row)[1]]
    kept = [row for row in range(4) if row not in changed]
    assert kept
    np.testing.assert_array_equal(planned[kept], alone[kept])
    assert all(not np.array_equal(planned[row], alone[row]) for row in changed)
    np.testing.assert_array_equal(teacher.deviated, [row in changed for row in range(4)])


def test_the_planner_teachers_take_their_settings_from_the_option() -> None:
    from baselines.mpc import MPCPolicy
    from training.imitation.args import Args
    from training.imitation.teachers import make_teacher

    args = Args(task="hold", teacher="agent+mpc", teacher_agent="agents/ppo-set-ft-log_hold_s0.zip",
                teacher_settings='{"engage_radius": 0.001, "draws": 8}')  # fmt: skip
    teacher = make_teacher(args.teacher, args.teacher_agent, args.planner_settings())
    assert isinstance(teacher, MPCPolicy)
    assert (teacher.settings.engage_radius, teacher.settings.draws, teacher.settings.shield_reach) == (0.001, 8, True)
    planner = make_teacher("mpc", settings={"shield_draws": 0})
    assert isinstance(planner, MPCPolicy)
    assert planner.settings.shield_draws == 0
    with pytest.raises(ConfigError, match="planner settings are for the planner teachers"):
        make_teacher("agent+squeeze", "agents/ppo-set-ft-log_hold_s0.zip", {"draws": 8})


def test_the_planner_around_the_agent_teacher_keeps_its_actions_unless_a_look_ahead_changes_them() -> None:
    from actuator_env.envs.vector import ActuatorNetVectorEnv
    from baselines.heuristics import SqueezeEndgame
    from baselines.mpc import MPCPolicy
    from training.imitation.teachers import make_teacher

    agent = "agents/ppo-set-ft-log_hold_s0.zip"
    teacher = make_teacher("agent+squeeze+mpc", agent)
    assert isinstance(teacher, MPCPolicy)
    assert isinstance(teacher.base, SqueezeEndgame)
    env = ActuatorNetVectorEnv(4, scenario="random", task="hold", observation="set-squeeze", noise=2.0)
    observation, _ = env.reset(seed=0)
    view = env.policy_view()
    planned = teacher.act(observation, view)
    alone = make_teacher("agent+squeeze", agent).act(observation, view)
    changed = [row for row in range(4) if teacher.statistics(row)[1]]
    kept = [row for row in range(4) if row not in changed]
    np.testing.assert_array_equal(planned[kept], alone[kept])
    assert all(not np.array_equal(planned[row], alone[row]) for row in changed)
