"""The reference generated from the declarations: the docs' tables and one page per registered env.

``python -m actuator_env.envs.reference`` rewrites

- every generated block of the files in :data:`TARGETS` (the env card, ``ObservationLayout``'s and
  ``RewardParams``' docstrings, ``docs/environment.md``) from the step's declarations
  (:data:`~actuator_env.step.observation_tables.TABLES`: observation blocks, set columns, scenario
  presets, reward terms) and the registry (:data:`TABLES`' ``registered ids``);
- the Farama-style pages of :data:`PAGES`, one per id: a header table of the live env's action and
  observation spaces (default configuration) and its import, then the env card's sections
  (:data:`SECTIONS`: the class docstring's ``## ...`` sections, a subclass's own in place of its
  parent's), their generated blocks filled in.

``--check`` only reports the stale files (exit 1), as the tests do.
"""

from __future__ import annotations

import argparse
import inspect
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator, registry

from actuator_env.envs.registration import ENV_IDS, GOAL_ENV_ID, register_envs
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.step import observation_tables
from actuator_env.step.params import TASK_SPECS, TASKS, TaskKind

COMMAND = "python -m actuator_env.envs.reference"
ROOT = Path(__file__).resolve().parents[2]
# Files with generated blocks, relative to the repository's root (a source checkout).
TARGETS = (
    "actuator_env/step/observation.py",
    "actuator_env/step/rewards.py",
    "actuator_env/envs/single.py",
    "docs/environment.md",
)
# The generated pages and the id each describes.
PAGES: dict[str, str] = {
    "docs/envs/reach.md": TASK_SPECS["reach"].env_id,
    "docs/envs/hold.md": TASK_SPECS["hold"].env_id,
    "docs/envs/goal.md": GOAL_ENV_ID,
}
# A page's sections, in Gymnasium's order; a card's other sections go before "Version History".
SECTIONS = (
    "Description",
    "Action Space",
    "Observation Space",
    "Rewards",
    "Starting State",
    "Episode End",
    "Arguments",
    "Version History",
)
HEADER_ROWS = ("Action Space", "Observation Space", "import")
_HEADING = re.compile(r"^## (?P<title>.+)$", re.MULTILINE)
_ROLE = re.compile(r":(?:class|mod|func|data|meth|attr|exc):`(?P<short>~?)(?P<target>[^`]+)`")
_LITERAL = re.compile(r"``(?P<code>[^`]+)``")


def env_class(env_id: str) -> type[ActuatorNetEnv]:
    """The class registered as ``env_id``'s entry point."""
    register_envs()
    creator: object = load_env_creator(registry[env_id].entry_point)  # type: ignore[arg-type]
    if not (isinstance(creator, type) and issubclass(creator, ActuatorNetEnv)):
        raise TypeError(f"{env_id}'s entry point is not an ActuatorNetEnv: {creator!r}")
    return creator


def default_arguments(env_id: str) -> dict[str, Any]:
    """The arguments that ``gymnasium.make(env_id)`` passes or its class defaults otherwise than
    :class:`ActuatorNetEnv`: the registered ``kwargs`` over the class's ``ARGUMENT_DEFAULTS``."""
    register_envs()
    return {**env_class(env_id).ARGUMENT_DEFAULTS, **registry[env_id].kwargs}


def env_task(env_id: str) -> TaskKind:
    """The task ``gymnasium.make(env_id)`` runs."""
    default = inspect.signature(ActuatorNetEnv.__init__).parameters["task"].default
    task = default_arguments(env_id).get("task", default)
    for kind in TASKS:
        if task == kind:
            return kind
    raise ValueError(f"{env_id} registers an unknown task {task!r}")


def _arguments_cell(arguments: Mapping[str, Any]) -> str:
    return ", ".join(f"`{name}={value!r}`" for name, value in arguments.items()) or "none"


def _registered_ids_table() -> list[str]:
    register_envs()
    rows = [
        (
            f"`{env_id}`",
            str(registry[env_id].entry_point),  # no backticks: the goal env's row is 119 characters
            env_task(env_id),
            str(TASK_SPECS[env_task(env_id)].max_episode_steps),
            _arguments_cell(default_arguments(env_id)),
        )
        for env_id in ENV_IDS
    ]
    return observation_tables.rows_table(("id", "entry point", "task", "episode limit", "default arguments"), rows)


# Every table the generated blocks may name.
TABLES: dict[str, Callable[[], list[str]]] = {
    **observation_tables.TABLES,
    "registered ids": _registered_ids_table,
}


def regenerate(text: str) -> str:
    """``text`` with every generated block rewritten from the declarations."""
    return observation_tables.regenerate(text, TABLES)


def _markdown(text: str) -> str:
    """A docstring's text as Markdown: Sphinx roles and ````literals```` as code spans, a ``::``
    literal block as a fenced Python block, the generated blocks' markers dropped."""
    text = _ROLE.sub(lambda m: f"`{m['target'].split('.')[-1] if m['short'] else m['target']}`", text)
    text = _LITERAL.sub(lambda m: f"`{m['code']}`", text)
    lines: list[str] = []
    source = text.split("\n")
    at = 0
    while at < len(source):
        line = source[at]
        at += 1
        if observation_tables.BLOCK_MARKER.match(line):
            continue
        if not line.endswith("::"):
            lines.append(line)
            continue
        lines += [line[:-1], "", "```python"]
        while at < len(source) and not source[at].strip():
            at += 1
        while at < len(source) and (not source[at].strip() or source[at].startswith("    ")):
            lines.append(source[at][4:])
            at += 1
        while lines[-1] == "":
            lines.pop()
        lines += ["```", ""]
    return "\n".join(lines)


def card(cls: type[ActuatorNetEnv]) -> tuple[str, dict[str, str]]:
    """The summary line of ``cls``'s env card and its sections (title: Markdown text): the class's
    own, then those it inherits from an ActuatorNet parent that it does not replace."""
    summary = ""
    sections: dict[str, str] = {}
    for klass in cls.__mro__:
        if not (isinstance(klass, type) and issubclass(klass, ActuatorNetEnv)) or not klass.__doc__:
            continue
        doc = _markdown(inspect.cleandoc(regenerate(klass.__doc__)))
        parts = _HEADING.split(doc)
        summary = summary or parts[0].strip()
        for title, body in zip(parts[1::2], parts[2::2], strict=True):
            sections.setdefault(title.strip(), body.strip())
    return summary, sections


def page(env_id: str) -> str:
    """The generated page of ``env_id``: header table, lead, then the env card's sections."""
    env = gym.make(env_id, disable_env_checker=True).unwrapped
    try:
        spaces = {"Action Space": repr(env.action_space), "Observation Space": repr(env.observation_space)}
    finally:
        env.close()
    cls = env_class(env_id)
    summary, sections = card(cls)
    header = {**spaces, "import": f'gymnasium.make("{env_id}")'}
    arguments = _arguments_cell(default_arguments(env_id))
    lines = [
        f"# {env_id}",
        "",
        f"<!-- generated by {COMMAND} from the env card ({cls.__module__}.{cls.__qualname__}) "
        "and the declarations: do not edit -->",
        "",
        *observation_tables.rows_table(("", ""), [(name, f"`{header[name]}`") for name in HEADER_ROWS]),
        "",
        summary,
        "",
        f"`{env_id}` is `{registry[env_id].entry_point}` with the default arguments {arguments}: "
        f"the task `{env_task(env_id)}`, an episode limit of "
        f"{TASK_SPECS[env_task(env_id)].max_episode_steps} steps. "
        "Import `actuator_env` (it registers the ids) before `gymnasium.make`.",
    ]
    extra = [title for title in sections if title not in SECTIONS]
    order = [*SECTIONS[:-1], *extra, SECTIONS[-1]]
    for title in order:
        if title in sections:
            lines += ["", f"## {title}", "", sections[title]]
    return "\n".join(lines) + "\n"


def stale_files(root: Path = ROOT, write: bool = False) -> list[str]:
    """The files of :data:`TARGETS` and :data:`PAGES` under ``root`` that differ from what the
    declarations generate (rewritten when ``write``; a missing page counts as stale)."""
    fresh: dict[str, str] = {}
    for name in TARGETS:
        fresh[name] = regenerate((root / name).read_text(encoding="utf-8"))
    for name, env_id in PAGES.items():
        fresh[name] = page(env_id)
    stale = []
    for name, text in fresh.items():
        path = root / name
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            stale.append(name)
            if write:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text, encoding="utf-8")
    return stale


def main(argv: Sequence[str] | None = None) -> int:
    """Rewrite (or with ``--check`` report) the generated tables and pages; returns the exit status."""
    parser = argparse.ArgumentParser(prog=COMMAND, description=__doc__)
    parser.add_argument("--check", action="store_true", help="report stale files and exit 1 instead of writing")
    parser.add_argument("--root", type=Path, default=ROOT, help="the repository's root (default: this checkout)")
    args = parser.parse_args(argv)
    stale = stale_files(args.root, write=not args.check)
    for name in stale:
        print(f"{name}: {'stale' if args.check else 'rewritten'}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
