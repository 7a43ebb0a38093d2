"""training/recipes/: every shipped agent loads through its recipe and acts as it did before them;
a run's recipe is chosen by its options, named in the manifest, and owns its options."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from actuator_env.errors import ConfigError
from training.agents.policies import AGENTS_DIR, load_manifest
from training.recipes import RECIPES, check_run, migrate_entry, recipe_for, recipe_of_record
from training.train import Args, parse_args, train

SHIPPED = Path(__file__).parent / "data" / "shipped_actions.npz"
_spec = importlib.util.spec_from_file_location("make_shipped_actions", SHIPPED.with_name("make_shipped_actions.py"))
assert _spec is not None
assert _spec.loader is not None
make_shipped_actions = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_shipped_actions)
MANIFEST = json.loads((AGENTS_DIR / "manifest.json").read_text(encoding="utf-8"))["agents"]


@pytest.mark.parametrize("agent", load_manifest(), ids=lambda agent: Path(agent.file).name)
def test_every_shipped_agent_acts_as_it_did_before_the_recipes(agent: Any) -> None:
    recorded = np.load(SHIPPED)[Path(agent.file).name]
    np.testing.assert_array_equal(make_shipped_actions.record(agent), recorded)


def test_every_shipped_agent_was_recorded_and_names_its_recipe() -> None:
    assert sorted(np.load(SHIPPED).files) == sorted(e["file"] for e in MANIFEST)
    for entry in MANIFEST:
        assert entry["recipe"] in RECIPES, entry["file"]
        assert migrate_entry(entry) == entry  # the shipped manifest is in the new form already
        assert "residual" not in entry
        assert "teacher" not in entry


def test_the_shipped_names_are_their_recipes_choices_or_given() -> None:
    chosen = {RECIPES[e["recipe"]].default_names.get(RECIPES[e["recipe"]].name_key(e)) for e in MANIFEST}
    names = {e["name"] for e in MANIFEST}
    # dagger-agent-squeeze-gate-2 and distill-mpc were shipped with --name; every other is a recipe's choice.
    assert names - chosen == {"dagger-agent-squeeze-gate-2", "distill-mpc"}


OLD_ENTRIES = [
    ({"algo": "ppo", "seed": 0, "file": "ppo_s0.zip", "command": "python -m training.train --algo ppo"}, "rl", {}),
    (
        {"algo": "ppo", "seed": 0, "file": "r.zip", "residual": {"base": "pcs", "scale": 0.25}, "command": ""},
        "residual",
        {"base": "pcs", "scale": 0.25},
    ),
    (
        {"algo": "ppo", "seed": 1, "file": "f.zip",
         "command": "python -m training.train --algo ppo --init agents/d_s1.zip --anchor-weight 0.5"},
        "finetune",
        {"init": "agents/d_s1.zip", "anchor_weight": 0.5, "anchor_halflife": 250_000},
    ),
    (
        {"algo": "ppo", "seed": 0, "file": "g.zip", "teacher": "agent+squeeze",
         "command": "python -m training.imitate --teacher agent+squeeze --teacher-agent a.zip --squeeze-gate"},
        "imitation",
        {"teacher": "agent+squeeze", "teacher_agent": "a.zip", "squeeze_gate": True},
    ),
]  # fmt: skip


@pytest.mark.parametrize(("old", "recipe", "params"), OLD_ENTRIES, ids=[r for _, r, _ in OLD_ENTRIES])
def test_an_entry_written_before_recipes_reads_in_the_new_form(
    old: dict[str, Any], recipe: str, params: dict[str, Any]
) -> None:
    new = migrate_entry(old)
    assert (new["recipe"], new["recipe_params"]) == (recipe, params)
    assert {k: v for k, v in new.items() if k not in ("recipe", "recipe_params")} == {
        k: v for k, v in old.items() if k not in ("residual", "teacher")
    }


def test_an_unknown_recipe_in_a_manifest_is_named(tmp_path: Path) -> None:
    entry = {"algo": "ppo", "seed": 0, "file": "x.zip", "recipe": "nope"}
    (tmp_path / "manifest.json").write_text(json.dumps({"agents": [entry]}), encoding="utf-8")
    with pytest.raises(ConfigError, match=r"manifest entry 'x.zip': recipe must be one of .*got 'nope'"):
        load_manifest(tmp_path)


@pytest.mark.parametrize(
    ("kwargs", "recipe"),
    [
        ({}, "rl"),
        ({"observation": "set", "algo": "sac"}, "rl"),
        ({"observation": "set", "init": "agents/dagger_reach_s0.zip"}, "finetune"),
        ({"observation": "set", "residual_base": "pcs"}, "residual"),
        ({"observation": "set", "residual_base": "pcs", "recipe": "residual"}, "residual"),
    ],
)
def test_a_runs_recipe_is_the_one_its_options_select(kwargs: dict[str, Any], recipe: str) -> None:
    args = Args(**kwargs)
    assert recipe_for(args).name == recipe
    assert recipe_of_record(vars(args)).name == recipe  # its args.json says the same


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"residual_scale": 0.5}, r"--residual-scale 0.5 is an option of recipe 'residual'.*pass --residual-base"),
        ({"anchor_halflife": 10}, r"--anchor-halflife 10 is an option of recipe 'finetune'.*pass --init"),
        ({"recipe": "finetune"}, r"recipe 'finetune' starts from a model file: pass --init"),
        ({"recipe": "imitation"}, r"--recipe must be one of \[.*'rl'\], got 'imitation'"),
        ({"recipe_param": "a"}, r"--recipe-param: 'a' is not NAME=VALUE"),
    ],
)
def test_a_recipes_options_are_refused_elsewhere_by_name(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        check_run(Args(**kwargs))


def test_the_command_and_train_check_the_recipe_before_writing(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"--residual-scale 0.5 is an option of recipe 'residual'"):
        parse_args(["--residual-scale", "0.5"])
    with pytest.raises(ConfigError, match=r"--anchor-halflife 10 is an option of recipe 'finetune'"):
        train(Args(anchor_halflife=10, out=str(tmp_path / "runs")))
    assert not (tmp_path / "runs").exists()


def test_a_kind_of_agent_its_recipe_chose_no_name_for_needs_one() -> None:
    entry = {"algo": "td3", "observation": "set", "amplitude_mode": "log"}
    with pytest.raises(ConfigError, match=r"recipe 'rl' has no name chosen for \('td3', 'set', 'log'\).*--name"):
        RECIPES["rl"].default_name(entry)
    assert RECIPES["rl"].default_name({"algo": "sac", "observation": "set"}) == "sac-set"
