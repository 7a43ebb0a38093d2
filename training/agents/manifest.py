"""Reading ``manifest.json``, the list of shipped agents in an agents folder: the one parser of the
file (:func:`manifest_entries`; :func:`training.agents.policies.load_manifest` makes
:class:`~training.agents.policies.AgentEntry` rows of its entries, :mod:`training.ship` merges into them,
:func:`training.rl.finetune.recorded` and :mod:`training.rl.zoo_config` look fields up in them), and the
schema of an entry: one frozen dataclass, :class:`ManifestEntry`, every field typed and checked.

An entry says what an agent is (its algorithm, seed, file and recipe) and everything its env needs
(the env id, task, observation, amplitude mode, scenario family and noise it was trained in, and the
package version it was trained under). :func:`training.agents.policies.load_manifest` reads every entry
through :meth:`ManifestEntry.of`, so a wrong field is refused when the manifest is read, by name:
the agent, the field and the value, never later as an agent that acts wrong.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from gymnasium.envs.registration import registry

import actuator_env
from actuator_env.errors import ConfigError, ModelFileError
from actuator_env.step.actions import AMPLITUDE_MODES, AmplitudeMode
from actuator_env.step.observation import OBSERVATION_KINDS, ObservationKind
from actuator_env.step.params import TASK_SPECS, TASKS, TaskKind
from training.rl.config import ALGOS, Algo

__all__ = ["MANIFEST", "NAME", "ManifestEntry", "check_name", "manifest_entries"]

MANIFEST = "manifest.json"

NAME = re.compile(r"^[A-Za-z0-9-]+$")  # a policy name: it becomes a file name (training.ship)
VERSION = re.compile(r"^\d+\.\d+\.\d+$")
GOAL_ENV_ID = "ActuatorNetGoal-v0"  # HER runs' env (actuator_env.envs.registration)
_NUMBER = (int, float)


def manifest_entries(agents_dir: Path) -> list[dict[str, Any]]:
    """The entries of ``agents_dir/manifest.json`` as written (none if the file is absent); entries
    written before recipes were recorded are not migrated here (:func:`training.recipes.migrate_entry`)."""
    path = Path(agents_dir) / MANIFEST
    if not path.exists():
        return []
    return list(json.loads(path.read_text(encoding="utf-8")).get("agents", []))


def check_name(name: object, where: str) -> str:
    """``name`` if it is a policy name (letters, digits, ``-``).

    Raises:
        ConfigError: naming ``where`` and the value.
    """
    if not isinstance(name, str) or not NAME.match(name):
        raise ConfigError(f"{where}: name must be letters, digits and '-', got {name!r}")
    return name


@dataclass(frozen=True)
class ManifestEntry:
    """One manifest entry, checked (:meth:`of`); the defaults are those of an entry that omits a field.

    Attributes:
        algo: The SB3 algorithm of the file (``ppo``, ``sac``, ``td3``).
        seed: The training seed (a non-negative integer).
        file: The model file's name in the manifest's folder (it must exist there).
        recipe: The recipe that made it and loads it (:mod:`training.recipes`).
        name: The policy name (default: ``algo``).
        recipe_params: What makes it within its recipe (checked by the recipe's ``param_types``).
        env_id: The Gymnasium id it builds under (its task's, :data:`~actuator_env.step.params.TASK_SPECS`).
        trained_env_id: The id it was trained under, as that snapshot called it (informative).
        package_version: The ``actuator_env`` version it was trained under (``X.Y.Z``).
        task: The task it was trained on.
        tasks: The tasks the comparison runs it on (empty: every task; else its own ``task``).
        observation: The observation kind it reads.
        amplitude_mode: The amplitude mode its actions are in.
        scenario: The scenario family (or file) it was trained on (``""``: the env's default).
        noise: The noise level it was trained at.
        num_actuators: The actuator count it was trained on, where recorded (a set policy runs any).
        command: The command that trained it.
        overrides: Hyperparameters a sweep set beyond the YAML file.
        timesteps: Environment steps trained, where recorded.
        wall_time_s: Training wall time [s], where recorded.
        result: The run's last validation, as its trainer wrote it.
    """

    algo: Algo
    seed: int
    file: str
    recipe: str
    name: str = ""
    recipe_params: dict[str, Any] = field(default_factory=dict)
    env_id: str = ""
    trained_env_id: str = ""
    package_version: str = actuator_env.__version__
    task: TaskKind = "reach"
    tasks: tuple[TaskKind, ...] = ()
    observation: ObservationKind = "vector"
    amplitude_mode: AmplitudeMode = "repulsive"
    scenario: str = ""
    noise: float = 1.0
    num_actuators: int | None = None
    command: str = ""
    overrides: dict[str, Any] = field(default_factory=dict)
    timesteps: int | None = None
    wall_time_s: float | None = None
    result: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def of(cls, record: Mapping[str, Any], agents_dir: Path, check_file: bool = True) -> ManifestEntry:
        """The entry of ``record`` (a manifest entry with ``"recipe"``, :func:`~training.recipes.migrate_entry`)
        in ``agents_dir``, every field checked.

        Raises:
            ConfigError: an unknown field, a missing required one, or a value of the wrong type or
                outside its choices (naming the agent, the field and the value).
            ModelFileError: ``check_file`` and the file is not in ``agents_dir``.
        """
        where = f"manifest entry {record.get('file')!r} in {agents_dir}"
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(record) - known)
        if unknown:
            raise ConfigError(f"{where}: unknown fields {unknown}; an entry's fields are {sorted(known)}")
        missing = [name for name in ("algo", "seed", "file", "recipe") if name not in record]
        if missing:
            raise ConfigError(f"{where}: missing the required fields {missing}")
        tasks = record.get("tasks") or []
        if not isinstance(tasks, list):
            raise ConfigError(f"{where}: tasks must be a list of task names, got {tasks!r}")
        values = {**record, "tasks": tuple(tasks)}
        values.setdefault("name", record["algo"])
        task = values.setdefault("task", values["tasks"][0] if values["tasks"] else "reach")
        values.setdefault("env_id", TASK_SPECS[task].env_id if task in TASK_SPECS else "")
        values.setdefault("trained_env_id", values["env_id"])
        entry = cls(**values)
        entry._check(f"{where} (agent {entry.name!r})", agents_dir, check_file)
        return entry

    def _check(self, where: str, agents_dir: Path, check_file: bool) -> None:
        def field_error(name: str, expected: str) -> ConfigError:
            return ConfigError(f"{where}: {name} must be {expected}, got {getattr(self, name)!r}")

        for name, kinds, expected in (
            ("seed", int, "a non-negative integer"), ("file", str, "a file name"), ("name", str, "a string"),
            ("recipe_params", dict, "a mapping"), ("env_id", str, "a string"), ("trained_env_id", str, "a string"),
            ("package_version", str, "a version X.Y.Z"), ("scenario", str, "a preset name or a file"),
            ("noise", _NUMBER, "a non-negative number"), ("command", str, "a string"),
            ("overrides", dict, "a mapping"), ("result", dict, "a mapping"),
            ("num_actuators", (int, type(None)), "a positive integer"), ("timesteps", (int, type(None)), "an integer"),
            ("wall_time_s", (*_NUMBER, type(None)), "a number"),
        ):  # fmt: skip
            value = getattr(self, name)
            if not isinstance(value, kinds) or isinstance(value, bool):
                raise field_error(name, expected)
        for name, choices in (
            ("algo", ALGOS), ("task", TASKS), ("observation", OBSERVATION_KINDS), ("amplitude_mode", AMPLITUDE_MODES),
        ):  # fmt: skip
            if getattr(self, name) not in choices:
                raise field_error(name, f"one of {list(choices)}")
        check_name(self.name, where)
        if self.seed < 0:
            raise field_error("seed", "a non-negative integer")
        if self.noise < 0:
            raise field_error("noise", "a non-negative number")
        if self.num_actuators is not None and self.num_actuators < 1:
            raise field_error("num_actuators", "a positive integer")
        if not VERSION.match(self.package_version):
            raise field_error("package_version", "a version X.Y.Z")
        if self.tasks and list(self.tasks) != [self.task]:
            raise field_error("tasks", f"[] (every task) or its own task [{self.task!r}]")
        if self.env_id not in (TASK_SPECS[self.task].env_id, GOAL_ENV_ID) or self.env_id not in registry:
            raise field_error("env_id", f"its task's registered id {TASK_SPECS[self.task].env_id!r}")
        if Path(self.file).name != self.file:
            raise field_error("file", "a file name in the manifest's folder (no folder)")
        if check_file and not (agents_dir / self.file).is_file():
            raise ModelFileError(f"{where}: file {self.file!r} is not in {agents_dir}")

    @property
    def runs_on_every_task(self) -> bool:
        """Whether the comparison runs it on every task (a vector agent), not only its own."""
        return not self.tasks
