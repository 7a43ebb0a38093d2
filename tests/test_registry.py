"""One registry per concept: the scripted policies (baselines/registry.py), the scenario families
(actuator_env/scenarios/generators.py) and who reads them: the comparison, imitation, the datasets,
the residual bases and the env card."""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import numpy as np
import pytest

from actuator_env.control.interface import ScriptedPolicy
from actuator_env.errors import ConfigError, ScenarioError
from actuator_env.scenarios.generators import FAMILY_NAMES, FAMILY_SPECS, PRESETS, family
from actuator_env.step.params import TaskKind
from baselines.pcs.settings import EXTENSIONS
from baselines.registry import SCRIPTED_SPECS, ScriptedSpec, scripted_names, scripted_policy, scripted_spec

ROOT = Path(__file__).resolve().parent.parent
# The tables as they were spelled by hand before the registry (training/agents/scripted.py, teachers.py, datasets.py).
DEFAULT = ("pcs", "pcs-paper", "greedy", "greedy-levels", "greedy-squeeze", "random", "all-off")
OPTIONAL = (*(f"pcs-without-{e}" for e in EXTENSIONS), "roadmap", "roadmap-blind", "pcs-replay", "mpc")
IMITATION_TEACHERS = {
    "greedy-levels",
    "greedy",
    "pcs",
    "pcs+greedy",
    "greedy-squeeze",
    "agent+squeeze",
    "mpc",
    "agent+squeeze+mpc",
    "agent+mpc",
}


def test_the_scripted_table_holds_the_policies_the_hand_kept_lists_held_in_their_order() -> None:
    from training.agents import scripted

    assert tuple(SCRIPTED_SPECS) == DEFAULT + OPTIONAL
    assert scripted.SCRIPTED == DEFAULT == scripted_names(default=True)
    assert tuple(scripted.OPTIONAL) == OPTIONAL
    assert tuple(scripted.ABLATIONS) == tuple(f"pcs-without-{e}" for e in EXTENSIONS)
    assert tuple(scripted.ROADMAP_POLICIES) == ("roadmap", "roadmap-blind", "pcs-replay")
    assert tuple(scripted.MPC_POLICIES) == ("mpc",)
    assert scripted.SCRIPTED_OBSERVATIONS == {"roadmap-blind": "blind", "pcs-replay": "blind"}
    assert {spec.group for spec in SCRIPTED_SPECS.values()} == {"pcs", "heuristic", "ablation", "roadmap", "mpc"}


@pytest.mark.parametrize("name", list(SCRIPTED_SPECS))
def test_every_row_makes_a_fresh_scripted_policy_and_its_factory_pickles(name: str) -> None:
    first, second = scripted_policy(name), scripted_policy(name)
    assert isinstance(first, ScriptedPolicy)
    assert first is not second
    pickle.dumps(SCRIPTED_SPECS[name].factory)  # batches run in other processes


def test_imitation_and_the_datasets_read_the_same_teacher_table() -> None:
    from training import datasets
    from training.imitation import teachers

    scripted_teachers = scripted_names(teacher=True)
    assert set(teachers.TEACHERS) == IMITATION_TEACHERS  # the names imitation accepted before
    assert scripted_teachers + tuple(teachers.COMPOSITE_TEACHERS) == teachers.TEACHERS
    assert datasets.DATASET_TEACHERS == ("pcs", "greedy-levels") == scripted_names(dataset=True)  # the CLI's default
    assert set(datasets.DATASET_TEACHERS) <= set(scripted_teachers)
    assert not set(teachers.COMPOSITE_TEACHERS) & set(SCRIPTED_SPECS)
    for name in scripted_teachers:  # a scripted teacher is the registry's policy
        assert type(teachers.make_teacher(name)) is type(scripted_policy(name))


def test_unknown_names_and_bad_rows_are_refused_naming_the_value_and_the_known_ones() -> None:
    from training.agents.policies import make_policy
    from training.imitation.teachers import make_teacher

    with pytest.raises(ConfigError, match=r"unknown scripted policy 'pcss'; known: \['pcs', 'pcs-paper'"):
        scripted_spec("pcss")
    with pytest.raises(ConfigError, match=r"unknown policy 'pcss'; known: \['pcs'"):
        make_policy("pcss", None)
    with pytest.raises(ConfigError, match=r"teacher must be one of \['pcs', 'greedy'.*got 'random'"):
        make_teacher("random")  # a scripted policy, but not a teacher
    with pytest.raises(ConfigError, match="group must be one of"):
        ScriptedSpec("x", scripted_spec("pcs").factory, "planner")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="observation must be one of"):
        ScriptedSpec("x", scripted_spec("pcs").factory, "pcs", observation="pixels")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="a dataset teacher must be a teacher"):
        ScriptedSpec("x", scripted_spec("pcs").factory, "pcs", dataset=True)


def test_the_family_table_is_the_presets_and_every_family_draws_what_its_row_says() -> None:
    assert FAMILY_NAMES == tuple(FAMILY_SPECS) == ("paper", "paper-random", "random", "large", "random-12", "hull-10")
    assert set(PRESETS) == set(FAMILY_SPECS)
    for name, spec in FAMILY_SPECS.items():
        assert spec.name == name
        for rate in (0.0, 0.02):
            scenario = family(name, rate)(np.random.default_rng(0))
            assert scenario.actuators.shape == (spec.actuators, 2), name
            assert len(scenario.obstacles) == spec.obstacles, name
        pickle.dumps(PRESETS[name])
    with pytest.raises(ScenarioError, match=r"unknown scenario family 'huge'; known: \['hull-10', 'large'"):
        family("huge")


def test_the_suite_families_draw_from_the_scenario_families() -> None:
    from training.comparison.suite import SUITE_FAMILIES

    assert {f.scenario_family for f in SUITE_FAMILIES.values()} == set(FAMILY_NAMES)  # every family is benchmarked
    assert [n for n, f in SUITE_FAMILIES.items() if n != f.scenario_family] == ["paper-cone"]  # the paper's noise


def test_the_env_card_lists_every_preset_from_the_table() -> None:
    from actuator_env.envs.single import ActuatorNetEnv
    from actuator_env.step import observation_tables

    card = ActuatorNetEnv.__doc__ or ""
    start = card.index("<!-- generated: scenario presets -->")
    block = card[start : card.index("<!-- end generated -->", start)]
    assert re.findall(r"^\s*\| `([a-z0-9-]+)` \|", block, re.MULTILINE) == list(FAMILY_SPECS)
    assert observation_tables.table("scenario presets")[2].startswith("| `paper` | 8 | 1 |")


@pytest.mark.parametrize("task", ["reach", "hold"])
def test_imitation_draws_another_family_or_a_mixture_as_the_envs_do(task: TaskKind) -> None:
    from training.imitation.layouts import generator
    from training.rl.validation import validation_scenarios

    for scenario in ("paper-random", "random+paper-random"):
        ours = validation_scenarios(generator(task, 8, scenario), task, 4)
        theirs = validation_scenarios(scenario, task, 4)
        assert [s.name for s in ours] == [s.name for s in theirs]
        for a, b in zip(ours, theirs, strict=True):
            np.testing.assert_array_equal(a.goal, b.goal)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"scenario": "mars"}, "--scenario: scenario 'mars' is neither a preset"),
        ({"scenario": "random+large"}, "--scenario: .*one shape"),
        ({"scenario": "paper-random", "num_actuators": 6}, "--num-actuators 6 is the random family's"),
    ],
)
def test_imitation_refuses_a_scenario_it_cannot_draw(kwargs: dict[str, object], message: str) -> None:
    from training.imitation.args import Args

    with pytest.raises(ConfigError, match=message):
        Args(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("task", ["reach", "hold"])
def test_imitation_draws_the_random_family_and_validates_on_the_validation_scenarios(task: str) -> None:
    from dataclasses import replace

    from training.imitation.layouts import generator
    from training.rl.validation import validation_scenarios

    rate = 0.02 if task == "hold" else 0.0
    assert generator(task, 8) == family("random", rate)  # the family's row, not a second spelling of it
    assert generator(task, 6) == replace(family("random", rate), num_actuators=6)  # type: ignore[type-var]
    ours = validation_scenarios(generator(task, 8), task, 3)  # type: ignore[arg-type]
    theirs = validation_scenarios("random", task, 3)  # type: ignore[arg-type]
    for a, b in zip(ours, theirs, strict=True):
        np.testing.assert_array_equal(a.actuators, b.actuators)
        np.testing.assert_array_equal(a.goal, b.goal)


def test_the_manifest_has_one_parser(tmp_path: Path) -> None:
    import json

    from training.agents.manifest import manifest_entries
    from training.agents.policies import load_manifest
    from training.rl.finetune import recorded, recorded_set_observation

    assert manifest_entries(tmp_path) == [] == load_manifest(tmp_path)
    entry = {"algo": "ppo", "seed": 0, "file": "a.zip", "recipe": "rl", "observation": "set-squeeze"}
    (tmp_path / "manifest.json").write_text(json.dumps({"agents": [entry]}))
    (tmp_path / "a.zip").write_bytes(b"")  # the manifest's schema checks that the file is there
    assert manifest_entries(tmp_path) == [entry]
    assert [e.file for e in load_manifest(tmp_path)] == [str(tmp_path / "a.zip")]
    assert recorded_set_observation(tmp_path / "a.zip") == "set-squeeze"
    assert recorded(tmp_path / "a.zip", "amplitude_mode", "repulsive") == "repulsive"
    assert recorded(tmp_path / "b.zip", "observation", "set") is None  # no entry, no args.json


def test_the_architecture_pages_worked_diffs_are_the_files_as_they_are() -> None:
    """Every hunk of a ```diff block with a ``+++ b/<file>`` header reads, on its new side, as
    consecutive lines of that file: the worked examples are real diffs, kept true."""
    page = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^```diff\n(.*?)^```$", page, re.MULTILINE | re.DOTALL)
    checked = 0
    for block in blocks:
        target: list[str] = []
        hunk: list[str] = []
        for line in [*block.splitlines(), "@@ end"]:
            if line.startswith(("@@", "--- ", "+++ ")) and hunk:
                new_side = [h[1:] for h in hunk if h[:1] in (" ", "+", "")]
                assert any(target[k : k + len(new_side)] == new_side for k in range(len(target))), hunk
                checked, hunk = checked + 1, []
            if line.startswith("+++ b/"):
                target = (ROOT / line.removeprefix("+++ b/")).read_text(encoding="utf-8").splitlines()
            elif target and not line.startswith(("@@", "--- ")):
                hunk.append(line)
    assert checked == 5  # the registry's two hunks, the family's three
