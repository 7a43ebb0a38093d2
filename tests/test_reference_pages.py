"""The reference generated from the declarations: the per-env pages, the reward terms and the
registered ids, checked against what the live envs do."""

from __future__ import annotations

import dataclasses
import re

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env.envs import reference
from actuator_env.envs.registration import ENV_IDS
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.errors import ConfigError
from actuator_env.step import observation_tables
from actuator_env.step.rewards import NONNEG_FIELDS, REWARD_TERMS, TERM_NAMES, TERM_WEIGHTS, RewardParams

HEADER_ROW = re.compile(r"^\| (?P<name>[^|]+) \| `(?P<value>[^`]+)` \|$", re.MULTILINE)


def _page(env_id: str) -> str:
    path = next(name for name, page_id in reference.PAGES.items() if page_id == env_id)
    return (reference.ROOT / path).read_text(encoding="utf-8")


def _made(env_id: str) -> ActuatorNetEnv:
    """``gymnasium.make(env_id)``, unwrapped."""
    env = gym.make(env_id).unwrapped
    assert isinstance(env, ActuatorNetEnv)
    return env


def test_every_registered_id_has_a_page() -> None:
    assert sorted(reference.PAGES.values()) == sorted(ENV_IDS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_page_is_what_the_generator_writes_now(env_id: str) -> None:
    assert _page(env_id) == reference.page(env_id), f"run: {reference.COMMAND}"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_pages_header_table_is_the_live_envs_spaces(env_id: str) -> None:
    env = gym.make(env_id)
    header = {m["name"]: m["value"] for m in HEADER_ROW.finditer(_page(env_id))}
    assert header == {
        "Action Space": repr(env.action_space),
        "Observation Space": repr(env.observation_space),
        "import": f'gymnasium.make("{env_id}")',
    }
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_page_has_gymnasiums_sections_in_order(env_id: str) -> None:
    titles = re.findall(r"^## (.+)$", _page(env_id), re.MULTILINE)
    assert [title for title in titles if title in reference.SECTIONS] == list(reference.SECTIONS)
    assert titles[-1] == "Version History"
    assert len(titles) == len(set(titles))


def test_the_goal_page_takes_its_own_sections_and_inherits_the_others() -> None:
    goal = _page("ActuatorNetGoal-v0")
    assert "`compute_reward(achieved_goal, desired_goal, info)`" in goal  # its own Rewards
    assert "| `progress` |" not in goal  # not the dense terms' table of ActuatorNet-v0
    assert "## Starting State\n\nThe element starts at the scenario's `start`." in goal  # inherited
    assert ":class:" not in goal  # Markdown, not reStructuredText
    assert not re.search(r"(?<!`)``(?!`)", goal)
    assert "```python\nimport gymnasium\n" in goal  # the literal block of "Checking with SB3", fenced
    assert "<!-- generated:" not in goal
    assert "<!-- end generated -->" not in goal


def test_the_registered_ids_table_is_what_gymnasium_make_builds() -> None:
    lines = observation_tables.table("registered ids", reference.TABLES)[2:]
    assert len(lines) == len(ENV_IDS)
    for env_id, line in zip(ENV_IDS, lines, strict=True):
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        env = _made(env_id)
        assert cells[0] == f"`{env_id}`"
        assert cells[1] == f"{type(env).__module__}:{type(env).__name__}"
        assert cells[2] == env.params.task.kind
        assert int(cells[3]) == env.params.max_episode_steps
        # Each default argument shown is what the made env runs with.
        for name, value in reference.default_arguments(env_id).items():
            assert f"`{name}={value!r}`" in cells[4]
            assert (env.params.task.kind if name == "task" else getattr(env.params, name)) == value
        env.close()
    goal = _made("ActuatorNetGoal-v0")
    assert goal.params.terminate_on_collision is False  # the goal row's default argument
    goal.close()


def test_the_reward_table_shows_every_term_and_the_live_default_weights() -> None:
    lines = observation_tables.table("reward terms")
    env = _made("ActuatorNetHold-v0")  # the hold task's weights are the reach task's
    for term, row in zip(REWARD_TERMS, lines[2 : 2 + len(REWARD_TERMS)], strict=True):
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        assert cells[:2] == [f"`{term.name}`", f"`{term.field}`"]
        assert float(cells[2]) == getattr(env.params.rewards, term.field) == getattr(RewardParams(), term.field)
        assert f"- `{term.name}`: " in "\n".join(lines)
    env.close()


def test_the_reward_declaration_gives_the_names_the_weights_and_the_validation() -> None:
    assert tuple(term.name for term in REWARD_TERMS) == TERM_NAMES
    assert [field.name for field in dataclasses.fields(RewardParams) if field.name != "discount"] == list(
        TERM_WEIGHTS.values()
    )  # every weight is a term's, in the kernel's column order
    assert set(NONNEG_FIELDS) == {*TERM_WEIGHTS.values(), "discount"}
    np.testing.assert_array_equal(RewardParams().weights, [getattr(RewardParams(), f) for f in TERM_WEIGHTS.values()])
    for term in REWARD_TERMS:
        with pytest.raises(ConfigError, match=f"rewards.{term.field}"):
            RewardParams(**{term.field: -1.0})


def test_a_table_cell_with_a_bar_is_refused() -> None:
    with pytest.raises(ValueError, match="may not contain"):
        observation_tables.rows_table(("a",), [("x | y",)])
    assert observation_tables.rows_table(("a", "b"), [("1", "2")]) == ["| a | b |", "|---|---|", "| 1 | 2 |"]
