"""The commands the README and the docs show parse as written, with the run folders they name.

The Python examples themselves run as tests through pytest-markdown-docs (``--markdown-docs`` in
pyproject's addopts: every ```python block of README.md and docs/, each on its own)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


COMMAND_PAGES = ("README.md", "docs/training.md")  # each has commands of every parser
# The dated lab notes (docs/lab/) keep the commands of the runs they record: those they have must parse too.
LAB_PAGES = tuple(sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs" / "lab").glob("*.md")))
PARSERS = ("training.train", "training.imitate")


def _commands(page: str, module: str) -> list[list[str]]:
    """The ``python -m <module> ...`` command lines of the page's bash blocks, continuations joined and
    comments cut; lines written as patterns (``[...]``, ``{0,1,2}``, ``<seed>``, ``...``) left out."""
    import shlex

    commands = []
    for block in re.findall(r"```bash\n(.*?)```", (ROOT / page).read_text(encoding="utf-8"), re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split(" # ")[0].strip()
            if line.startswith(f"python -m {module} ") and not any(c in line for c in "[{<") and "..." not in line:
                commands.append(shlex.split(line)[3:])
    return commands


@pytest.mark.parametrize("page", COMMAND_PAGES + LAB_PAGES)
@pytest.mark.parametrize("module", PARSERS)
def test_every_training_command_of_the_page_parses(page: str, module: str) -> None:
    import importlib

    parse_args = importlib.import_module(module).parse_args
    commands = _commands(page, module)
    for words in commands:
        if "--help" in words:
            continue
        try:
            parse_args(words)  # the options exist and fit together (Args' checks)
        except SystemExit:
            pytest.fail(f"{page}: python -m {module} {' '.join(words)} does not parse")
    assert commands or page in LAB_PAGES, f"{page} has no python -m {module} command to check"


def test_the_lab_notes_have_commands_to_check() -> None:
    assert sum(len(_commands(page, module)) for page in LAB_PAGES for module in PARSERS) > 0


def test_the_evaluate_pages_commands_parse_and_find_their_agents(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """docs/evaluate.md as a user runs it: its trainings' commands parse; with their run folders in
    place (the shipped ppo-set's models, as those runs would leave them), its comparisons and the
    README's parse and bring the two seeds of ``mine``."""
    import dataclasses
    import json
    import shutil

    from training.agents.entries import AGENTS_DIR
    from training.comparison.arguments import parse_arguments
    from training.train import parse_args

    page = "docs/evaluate.md"
    trainings = _commands(page, "training.train")
    comparisons = _commands(page, "training.comparison")
    readme = [words for words in _commands("README.md", "training.comparison") if "--agent" in words]
    assert len(trainings) == 2
    assert len(comparisons) == 2
    assert len(readme) == 1  # the README's "Enter your own agent" runs the same folders
    monkeypatch.chdir(tmp_path)
    for words in trainings:
        args = parse_args(words)
        run = Path(args.out) / args.run_name
        run.mkdir(parents=True)
        (run / "args.json").write_text(json.dumps(dataclasses.asdict(args)), encoding="utf-8")
        shutil.copy(AGENTS_DIR / f"ppo-set_reach_s{args.seed}.zip", run / "model.zip")
    for words in comparisons + readme:
        options = parse_arguments(words)
        assert [(a.name, a.seed) for a in options.agents if a.name == "mine"] == [("mine", 0), ("mine", 1)]
        assert "mine" in options.args.policies
