"""training.agents.load_agent: every shipped agent loads with an env it fits and acts as the comparison
runs it; the published cells are reproduced; mismatches and bad manifests are refused by name; a
user's run folder outside the repository loads and enters a comparison."""

from __future__ import annotations

import csv
import dataclasses
import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from actuator_env.control.rollout import rollout
from actuator_env.errors import ConfigError, ModelFileError
from actuator_env.step.params import TASK_SPECS, TaskKind
from training import LoadedAgent, load_agent
from training.agents.model_files import load_agent as load_model
from training.agents.policies import AGENTS_DIR, AgentEntry, ModelPolicy, load_manifest, make_policy
from training.comparison.arguments import user_agents
from training.comparison.batches import _run
from training.comparison.evaluation import run_episode
from training.comparison.suite import build_suite
from training.rl.residual import ResidualPolicy, residual_space
from training.rl.train_args import Args

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = load_manifest()
CASES = 5


def _model(loaded: LoadedAgent) -> Any:
    return loaded.policy.boundary.model


@pytest.mark.parametrize("agent", SHIPPED, ids=lambda a: Path(a.file).name)
def test_every_shipped_agent_loads_by_name_with_an_env_it_fits(agent: AgentEntry) -> None:
    task: TaskKind = agent.task or "reach"  # type: ignore[assignment]
    loaded = load_agent(agent.name, task=task, seed=agent.seed)
    assert loaded.entry.file == agent.file
    unwrapped = loaded.env.unwrapped
    assert loaded.env.spec is not None
    assert loaded.env.spec.id == TASK_SPECS[task].env_id == loaded.env_id
    assert unwrapped.params.task.kind == task  # type: ignore[attr-defined]
    assert unwrapped.params.amplitude_mode == agent.amplitude_mode  # type: ignore[attr-defined]
    assert unwrapped.params.layout.kind == agent.observation  # type: ignore[attr-defined]
    expected = loaded.env.observation_space
    if agent.recipe == "residual":  # its rows carry the base's action: the model's space is the residual one
        assert isinstance(loaded.policy.boundary, ResidualPolicy)
        expected = residual_space(expected)
    assert _model(loaded).observation_space == expected
    assert _model(loaded).action_space == loaded.env.action_space
    observation, _ = loaded.env.reset(seed=0)
    action, state = loaded.policy.predict(observation)
    assert state is None
    assert action.shape == loaded.env.action_space.shape
    loaded.env.step(action)


def test_a_vector_agent_loads_for_every_task_and_a_set_agent_for_its_own() -> None:
    assert load_agent("ppo", task="hold").env_id == "ActuatorNetHold-v0"
    assert load_agent("dagger-agent-squeeze-gate").entry.task == "hold"  # its only task, without task=
    with pytest.raises(ConfigError, match=r"agent 'dagger-agent-squeeze-gate' runs on task \['hold'\] only"):
        load_agent("dagger-agent-squeeze-gate", task="reach")
    with pytest.raises(ConfigError, match=r"agent 'ppo-set' on task 'hold' has seeds \[0, 1, 2\], got seed=7"):
        load_agent("ppo-set", task="hold", seed=7)
    with pytest.raises(ConfigError, match=r"no agent 'nope' in .*manifest\.json; its agents: \['dagger'"):
        load_agent("nope")


def _published_cells() -> list[tuple[str, str, str, float, float]]:
    """Per learned agent, a published cell every case of every seed succeeded or failed in (its
    per-case successes are then known without the episodes): a success one where there is one (its
    episodes end early), at the lowest noise."""
    names = {a.name for a in SHIPPED}
    with (ROOT / "docs" / "results" / "summary.csv").open(encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["policy"] in names and float(r["success_rate"]) in (0.0, 1.0)]
    cells: dict[str, tuple[str, str, str, float, float]] = {}
    for r in sorted(rows, key=lambda r: (float(r["success_rate"]) != 1.0, float(r["noise"]))):  # quick ones first
        cells.setdefault(
            r["policy"], (r["policy"], r["task"], r["family"], float(r["noise"]), float(r["success_rate"]))
        )
    return sorted(cells.values())


CELLS = _published_cells()


def test_the_published_cells_cover_every_shipped_agent_but_one() -> None:
    assert {c[0] for c in CELLS} == {a.name for a in SHIPPED} - {"sac-set"}  # sac-set: next test's check


@pytest.mark.parametrize(("name", "task", "family", "noise", "rate"), CELLS)
def test_the_readme_recipe_reproduces_a_published_cell_on_its_first_cases(
    name: str, task: str, family: str, noise: float, rate: float
) -> None:
    """The suite's first cases of the test split are the published run's (a subset holds the same cases)."""
    cases = build_suite(CASES, tasks=[task], families=[family], split="test")  # type: ignore[list-item]
    successes = []
    for case in cases:
        agent = load_agent(name, task=task, seed=0, scenario=case.scenario, noise=case.noise(noise))
        successes.append(rollout(agent.env, agent.policy, seed=case.seed).success)
    assert successes == [bool(rate)] * CASES


@pytest.mark.parametrize(
    ("name", "task", "family"), [("ppo-set-ft-log", "reach", "paper-random"), ("sac-set", "reach", "paper-random")]
)
def test_a_loaded_agent_acts_as_the_comparison_builds_it(name: str, task: str, family: str) -> None:
    """Bit for bit in the comparison's env (its amplitude mode, the repulsive one); the same
    successes in the agent's own mode, as load_agent builds its env."""
    agent = next(a for a in SHIPPED if a.name == name and a.runs_on(task) and a.seed == 0)
    own, comparison = [], []
    for case in build_suite(CASES, tasks=[task], families=[family], split="test"):  # type: ignore[list-item]
        env_kwargs: dict[str, Any] = {"scenario": case.scenario, "noise": case.noise(1.0)}
        theirs = run_episode(name, lambda env: make_policy(name, env, agent), case, 1.0, "s0", agent.observation)
        mine = load_agent(name, task=task, seed=0, amplitude_mode="repulsive", **env_kwargs)
        record = rollout(mine.env, mine.policy, seed=case.seed)
        np.testing.assert_array_equal(record.positions.round(3), np.array(theirs.trajectory))
        assert record.success == theirs.success
        trained = load_agent(name, task=task, seed=0, **env_kwargs)
        assert trained.env_kwargs["amplitude_mode"] == agent.amplitude_mode
        own.append(rollout(trained.env, trained.policy, seed=case.seed).success)
        comparison.append(theirs.success)
    assert own == comparison
    assert 0 < sum(comparison) < CASES  # cases that tell a right agent from a wrong one


def test_the_usual_sb3_way_acts_wrong_where_the_loaded_agent_does_not() -> None:
    """The issue's ``PPO.load`` into ``gym.make("ActuatorNet-v0", scenario="random", observation="set")``:
    the log-mode agent's actions read as repulsive amplitudes (0/5); loaded with its mode, 2/5."""
    loaded = load_agent("ppo-set-ft-log", task="reach", seed=0)
    plain = gym.make("ActuatorNet-v0", scenario="random", observation="set")
    usual = ModelPolicy(_model(loaded))  # model.predict's actions, taken in the env's mode
    assert [rollout(plain, usual, seed=s).success for s in range(5)] == [False] * 5
    assert [rollout(loaded.env, loaded.policy, seed=s).success for s in range(5)] == [False, True, True, False, False]


def test_the_issues_residual_mismatch_names_both_spaces_and_what_to_pass() -> None:
    file = AGENTS_DIR / "ppo-set-residual-pcs-log_hold_s0.zip"
    env = gym.make("ActuatorNetHold-v0", scenario="random", observation="set")
    with pytest.raises(ModelFileError, match=r"\(9, 11\).*\(9, 10\).*a residual agent.*load_agent"):
        load_model("ppo", file, env)
    with pytest.raises(ModelFileError, match=r"agent 'ppo-set-residual-pcs-log' \(hold, seed 0\): .*residual"):
        load_agent("ppo-set-residual-pcs-log", task="hold", observation="vector")


@pytest.mark.parametrize(
    ("name", "observation", "message"),
    [
        ("ppo-set", "vector", r"\(9, 10\).*\(31,\), float32\): it reads a set observation: .*observation='set'.*"
         r"its record says observation='set', you passed observation='vector'"),
        ("ppo", "set", r"\(31,\).*\(9, 10\), float32\): it reads the vector observation: .*observation='vector'"),
    ],
)  # fmt: skip
def test_a_model_in_an_env_it_does_not_fit_raises_one_error(name: str, observation: str, message: str) -> None:
    with pytest.raises(ModelFileError, match=message):
        load_agent(name, task="reach", observation=observation)


def _corrupt(tmp_path: Path, change: dict[str, Any], drop: str = "") -> Path:
    """A copy of the shipped manifest's residual entry (and its file) in ``tmp_path``, changed."""
    (entry,) = [e for e in json.loads((AGENTS_DIR / "manifest.json").read_text())["agents"]
                if e["file"] == "ppo-set-residual-pcs-log_hold_s0.zip"]  # fmt: skip
    tmp_path.mkdir(parents=True, exist_ok=True)
    shutil.copy(AGENTS_DIR / entry["file"], tmp_path / entry["file"])
    entry = {**entry, **change}
    entry.pop(drop, None)
    (tmp_path / "manifest.json").write_text(json.dumps({"agents": [entry]}), encoding="utf-8")
    return tmp_path


WHERE = r"manifest entry 'ppo-set-residual-pcs-log_hold_s0.zip' in .* \(agent 'ppo-set-residual-pcs-log'\): "
CORRUPTIONS = [
    ({"algo": "a2c"}, WHERE + r"algo must be one of \['ppo', 'sac', 'td3'\], got 'a2c'"),
    ({"seed": "0"}, WHERE + r"seed must be a non-negative integer, got '0'"),
    ({"seed": -1}, WHERE + r"seed must be a non-negative integer, got -1"),
    ({"observation": "sets"}, WHERE + r"observation must be one of \['vector', 'set', .*got 'sets'"),
    ({"amplitude_mode": "exp"}, WHERE + r"amplitude_mode must be one of .*got 'exp'"),
    ({"env_id": "ActuatorNet-v0"}, WHERE + r"env_id must be its task's registered id 'ActuatorNetHold-v0'"),
    ({"tasks": ["reach", "hold"]}, WHERE + r"tasks must be \[\] \(every task\) or its own task \['hold'\]"),
    ({"package_version": "1.0"}, WHERE + r"package_version must be a version X.Y.Z, got '1.0'"),
    ({"noise": "high"}, WHERE + r"noise must be a non-negative number, got 'high'"),
    ({"name": "a/b"}, r"name must be letters, digits and '-', got 'a/b'"),
    ({"recipe_params": {"base": "nope", "scale": 0.25}}, WHERE + r"recipe_params base must be one of .*got 'nope'"),
    ({"recipe_params": {"base": "pcs", "scale": 5}}, WHERE + r"recipe_params scale must be in \(0, 2\].*got 5"),
    ({"recipe_params": {"base": "pcs"}}, WHERE + r"recipe 'residual' takes .*missing \['scale'\]"),
    ({"recipe_params": {"base": "pcs", "scale": "big"}}, WHERE + r"recipe_params scale must be int or float"),
    ({"obsrvation": "set"}, r"unknown fields \['obsrvation'\]; an entry's fields are"),
    ({"recipe": "nope"}, r"recipe must be one of .*got 'nope'"),
]


@pytest.mark.parametrize(("change", "message"), CORRUPTIONS, ids=lambda c: str(c)[:40])
def test_a_corrupted_manifest_is_refused_on_load_naming_the_field(
    tmp_path: Path, change: dict[str, Any], message: str
) -> None:
    folder = _corrupt(tmp_path, change)
    with pytest.raises(ConfigError, match=message):
        load_manifest(folder)
    with pytest.raises(ConfigError, match=message):
        load_agent("ppo-set-residual-pcs-log", task="hold", agents_dir=folder)


def test_a_manifest_entry_without_its_file_or_a_required_field_is_refused(tmp_path: Path) -> None:
    folder = _corrupt(tmp_path / "no-file", {})
    (folder / "ppo-set-residual-pcs-log_hold_s0.zip").unlink()
    with pytest.raises(ModelFileError, match=r"file 'ppo-set-residual-pcs-log_hold_s0.zip' is not in"):
        load_manifest(folder)
    with pytest.raises(ConfigError, match=r"missing the required fields \['seed'\]"):
        load_manifest(_corrupt(tmp_path / "no-seed", {}, drop="seed"))
    intact = _corrupt(tmp_path / "intact", {})  # the copy as shipped loads
    assert load_agent("ppo-set-residual-pcs-log", task="hold", agents_dir=intact).entry.seed == 0


def _user_run(folder: Path) -> Path:
    """A finished ``training.train`` run folder of a set PPO agent (the shipped ppo-set's model)."""
    folder.mkdir(parents=True)
    args = dataclasses.asdict(Args(algo="ppo", scenario="random", observation="set", task="reach", timesteps=1000))
    (folder / "args.json").write_text(json.dumps(args), encoding="utf-8")
    (folder / "summary.json").write_text(json.dumps({"timesteps": 1024, "wall_time_s": 1.5}), encoding="utf-8")
    np.savez(folder / "evaluations.npz", timesteps=np.array([1000]), results=np.zeros((1, 2)),
             successes=np.array([[1, 0]]))  # fmt: skip
    shutil.copy(AGENTS_DIR / "ppo-set_reach_s0.zip", folder / "model.zip")
    (folder / "checkpoints").mkdir()
    shutil.copy(AGENTS_DIR / "ppo-set_reach_s0.zip", folder / "checkpoints" / "model_1000_steps.zip")
    return folder


def _status() -> str:
    return subprocess.run(["git", "status", "--porcelain"], cwd=ROOT, capture_output=True, text=True, check=True).stdout


def test_a_users_run_outside_the_repository_loads_and_enters_a_comparison(tmp_path: Path) -> None:
    from training import ship

    before = _status()
    run = _user_run(tmp_path / "runs" / "mine")
    shipped = load_agent("ppo-set", task="reach", seed=0)
    observation, _ = shipped.env.reset(seed=3)
    for path in (run, run / "model.zip", run / "checkpoints" / "model_1000_steps.zip"):
        mine = load_agent(path)
        assert mine.env_kwargs == shipped.env_kwargs
        assert (mine.entry.name, mine.entry.observation, mine.entry.task) == ("ppo-set", "set", "reach")
        np.testing.assert_array_equal(mine.policy.predict(observation)[0], shipped.policy.predict(observation)[0])
    shutil.copy(run / "model.zip", tmp_path / "loose.zip")
    with pytest.raises(ModelFileError, match=r"no manifest.json entry or args.json beside it says how it was trained"):
        load_agent(tmp_path / "loose.zip")

    folder = tmp_path / "my-agents"
    ship.main([str(run), "--agents", str(folder), "--name", "my-ppo-set"])
    assert load_agent("my-ppo-set", agents_dir=folder).entry.file == str(folder / "my-ppo-set_reach_s0.zip")
    assert load_agent(folder / "my-ppo-set_reach_s0.zip").entry.name == "my-ppo-set"
    with pytest.raises(ConfigError, match=r"a folder of agents \['my-ppo-set'\]: pass load_agent\(name, agents_dir="):
        load_agent(folder)
    (agent,) = user_agents(folder, SHIPPED)  # what `python -m training.comparison --agents DIR` runs
    cases = tuple(build_suite(CASES, tasks=["reach"], families=["paper"], split="test"))
    episodes = _run(("my-ppo-set", agent, cases, 0.0))  # a comparison batch, as a worker runs it
    assert episodes is not None  # it fits the cases' spaces
    assert [e.success for e in episodes] == [True] * CASES  # ppo-set's published paper/reach/0 cell: 1.0
    assert _status() == before


@pytest.mark.parametrize(
    ("name", "task"),
    [("ppo-set-ft-log", "reach"), ("dagger-agent-squeeze-gate-2", "hold"), ("ppo-set-residual-pcs-log", "reach"),
     ("sac-set", "reach")],
)  # fmt: skip
def test_the_comparisons_deterministic_actions_are_predicts_exactly(name: str, task: TaskKind) -> None:
    """``deterministic_actions`` (what ModelPolicy and ResidualPolicy call at every step) gives the
    numbers ``model.predict(..., deterministic=True)`` gives, bit for bit, on a batch of observations
    along real episodes: the PPO agents by their distribution's mode, SAC through predict itself;
    an observation of another shape goes to predict, which raises SB3's own error."""
    from training.agents.model_files import deterministic_actions

    model = _model(load_agent(name, task=task, seed=0))
    rng = np.random.default_rng(0)
    shape = model.observation_space.shape
    batch = rng.uniform(-1.0, 1.0, size=(16, *shape)).astype(np.float32)
    np.testing.assert_array_equal(deterministic_actions(model, batch), model.predict(batch, deterministic=True)[0])
    model.policy.set_training_mode(True)  # as a training loop leaves it: evaluation mode is set back
    np.testing.assert_array_equal(deterministic_actions(model, batch), model.predict(batch, deterministic=True)[0])
    with pytest.raises(ValueError, match="observation"):
        deterministic_actions(model, batch[:, :-1])
