"""``actuatornet COMMAND ...``: the project's tools as one console script.

Each command runs the ``main`` of its ``python -m`` module with the arguments after the command, so
``actuatornet compare --quick`` is ``python -m training.comparison --quick`` and
``actuatornet train --help`` shows the training's own options. The modules are named in
:data:`COMMANDS` and imported only when their command runs (``actuatornet --help`` loads no torch).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence
from typing import NamedTuple

from actuator_env import __version__
from actuator_env.cli import run_cli

PROG = "actuatornet"
HELP_WIDTH = 100  # wide enough for every command's line on one line
DESCRIPTION = f"""ActuatorNet's tools as one command. Each COMMAND runs its python -m module with the arguments
after it: '{PROG} compare --quick' is 'python -m training.comparison --quick'."""


class Command(NamedTuple):
    """A subcommand: the module whose ``main(argv)`` it runs, and its one line in ``--help``."""

    module: str
    summary: str


COMMANDS: dict[str, Command] = {
    "train": Command("training.train", "train an SB3 agent (PPO, SAC, TD3) on an ActuatorNet env"),
    "compare": Command("training.comparison.compare", "PCS, the baselines and the agents on the benchmark suite"),
    "imitate": Command("training.imitate", "DAgger from a scripted teacher, then PPO fine-tuning"),
    "ship": Command("training.ship", "copy trained runs into an agents folder with its manifest"),
    "datasets": Command("training.datasets", "Minari datasets of the scripted teachers' episodes"),
    "animate": Command("training.animate", "an agent's episode as an animated GIF"),
}


def parser() -> argparse.ArgumentParser:
    """The top-level parser: ``--help`` lists the commands with one line each."""
    top = argparse.ArgumentParser(
        prog=PROG,
        description=DESCRIPTION,
        formatter_class=lambda prog: argparse.RawDescriptionHelpFormatter(prog, width=HELP_WIDTH),
        epilog=f"'{PROG} COMMAND --help' shows a command's own options.",
    )
    top.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = top.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, command in COMMANDS.items():
        commands.add_parser(name, help=command.summary, add_help=False)
    return top


def command_main(name: str) -> Callable[[list[str] | None], object]:
    """The ``main`` of ``name``'s module (imported now)."""
    main: Callable[[list[str] | None], object] = importlib.import_module(COMMANDS[name].module).main
    return main


def main(argv: Sequence[str] | None = None) -> None:
    """Run ``actuatornet``: ``argv`` (default: the command line) is a command and its arguments."""
    words = list(sys.argv[1:] if argv is None else argv)
    if not words or words[0] not in COMMANDS:
        parser().parse_args(words)  # --help, --version, or argparse's error for a missing or unknown command
        return
    name, rest = words[0], words[1:]
    shown = sys.argv[0]
    sys.argv[0] = f"{PROG} {name}"  # the usage line of a parser without its own prog: "actuatornet train ..."
    try:
        run_cli(command_main(name), rest)  # its return value (rows, paths) is for Python callers, not the shell
    finally:
        sys.argv[0] = shown
