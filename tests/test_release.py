"""The release's ids and the shipped agents' records: what users build by name works."""

from __future__ import annotations

import json
import re
from pathlib import Path

import gymnasium as gym
import pytest

import actuator_env
from actuator_env.step.params import TASK_SPECS
from training.agents.policies import AGENTS_DIR, load_manifest

ROOT = Path(__file__).resolve().parent.parent
VERSION = re.compile(r"^\d+\.\d+\.\d+$")


def test_the_design_cards_usage_works() -> None:
    """``gymnasium.make("ActuatorNet-v0")`` is the current reach env (not a deprecated id)."""
    env = gym.make("ActuatorNet-v0")
    env.reset(seed=0)
    assert env.unwrapped.params.task.kind == "reach"  # type: ignore[attr-defined]
    hold = gym.make("ActuatorNetHold-v0")
    hold.reset(seed=0)
    assert hold.unwrapped.params.task.kind == "hold"  # type: ignore[attr-defined]
    goal = gym.make("ActuatorNetGoal-v0")
    observation, _ = goal.reset(seed=0)
    assert set(observation) == {"observation", "achieved_goal", "desired_goal"}


def test_the_task_table_names_the_registered_ids() -> None:
    assert {task: spec.env_id for task, spec in TASK_SPECS.items()} == {
        "reach": "ActuatorNet-v0",
        "hold": "ActuatorNetHold-v0",
    }


def test_the_package_pyproject_and_citation_agree_on_the_version() -> None:
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    citation = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert f'version = "{actuator_env.__version__}"' in pyproject
    assert f"version: {actuator_env.__version__}" in citation
    assert f"## [{actuator_env.__version__}]" in (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("entry", json.loads((AGENTS_DIR / "manifest.json").read_text(encoding="utf-8"))["agents"])
def test_every_manifest_entry_builds_its_env_and_says_what_it_was_trained_under(entry: dict[str, object]) -> None:
    env_id = entry["env_id"]
    assert isinstance(env_id, str)
    gym.make(env_id).close()  # refuses an unregistered or deprecated id
    task = entry.get("task") or "reach"
    ids: dict[str, str] = {name: spec.env_id for name, spec in TASK_SPECS.items()}
    assert env_id == ids[str(task)]
    version = entry["package_version"]
    assert isinstance(version, str)
    assert VERSION.match(version), version
    assert entry["scenario"] in ("paper", "paper-random", "random"), entry["scenario"]  # a preset name


def test_agents_trained_under_a_development_snapshot_are_marked() -> None:
    agents = load_manifest()
    assert agents
    for agent in agents:
        assert agent.from_snapshot == agent.package_version.startswith("0.")
    assert any(a.from_snapshot for a in agents)  # every agent shipped so far predates 1.0.0


SNAPSHOTS = [("0.6.0", True), ("0.1.0", True), ("1.0.0", False), ("10.0.0", False)]


@pytest.mark.parametrize(("version", "snapshot"), SNAPSHOTS)
def test_a_snapshot_is_a_0x_version(version: str, snapshot: bool) -> None:
    from training.agents.policies import AgentEntry

    assert AgentEntry("ppo", 0, "a.zip", {}, package_version=version).from_snapshot is snapshot
