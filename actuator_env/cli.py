"""What the project's command-line tools share: one help style (the module's docstring kept as
written, and every option's default shown), one way to report a user's error, and progress output
that suits where it goes."""

from __future__ import annotations

import argparse
import ast
import contextlib
import dataclasses
import inspect
import itertools
import math
import signal
import sys
import textwrap
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from types import FrameType
from typing import Any, TypeVar

from actuator_env.errors import ActuatorNetError

T = TypeVar("T")
USAGE_ERROR = 2  # exit status of a user's error (argparse's own for a bad option)
PROGRESS_LINES = 10  # plain progress lines over a run when stderr is not a terminal
PROGRESS_SECONDS = 60.0  # ... and at least one line this often [s]


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` keeps the description's layout and lists each option's default, unless the
    option's help states its own (``(default: ...)``: a default argparse would print as ``None``)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        return text if "(default:" in text else super()._get_help_string(action)


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def non_negative_int(text: str) -> int:
    """An argparse type: an integer >= 0."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return value


def noise_level(text: str) -> float:
    """An argparse type: a finite noise level >= 0."""
    value = float(text)
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"a noise level must be a finite number >= 0, got {text}")
    return value


def open_fraction(text: str) -> float:
    """An argparse type: a number strictly between 0 and 1."""
    value = float(text)
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"must lie strictly between 0 and 1, got {text}")
    return value


def field_docs(cls: type) -> dict[str, str]:
    """The string literal under each field of the dataclass ``cls`` (CleanRL's convention)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for node, nxt in itertools.pairwise(body):
        if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant):
            docs[node.target.id] = str(nxt.value.value)  # type: ignore[union-attr]
    return docs


def dataclass_parser(
    cls: type, description: str | None, choices: Mapping[str, Sequence[str]] | None = None
) -> argparse.ArgumentParser:
    """A parser with one option per field of the dataclass ``cls``: ``--field-name``, typed by the
    field's default, its help the string under the field (every field must have one), a boolean
    as ``--flag / --no-flag``."""
    parser = argparse.ArgumentParser(description=description, formatter_class=HelpFormatter)
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if f.name not in docs:
            raise TypeError(f"{cls.__name__}.{f.name} has no help string under it")
        flag = "--" + f.name.replace("_", "-")
        kwargs: dict[str, Any] = {"default": f.default, "help": docs[f.name]}
        if isinstance(f.default, bool):
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, **kwargs)
            continue
        if choices and f.name in choices:
            kwargs["choices"] = list(choices[f.name])
        parser.add_argument(flag, type=type(f.default), **kwargs)
    return parser


SIGNAL_STATUS_BASE = 128  # exit status of a process ended by signal k: 128 + k, as the shells report it


def run_cli(main: Callable[[list[str] | None], T], argv: list[str] | None = None) -> T:
    """Run a tool's ``main``; this project's own errors (:class:`~actuator_env.errors.ActuatorNetError`:
    a bad option value, scenario, file or configuration) and the operating system's (``OSError``: a
    missing file, a folder that cannot be written) end as one line ``error: ...`` on stderr and exit
    status 2, like argparse's; a stop signal caught by :func:`stop_signals` ends with status 128 + its
    number after the tool's clean-up. Any other exception is a bug and keeps its traceback."""
    try:
        return main(argv)
    except (ActuatorNetError, OSError) as error:
        print(f"error: {error}", file=sys.stderr, flush=True)
        raise SystemExit(USAGE_ERROR) from None
    except Stopped as stop:  # a stop signal, after the tool's own clean-up: the shell's 128 + signal
        print(f"stopped by {stop}", file=sys.stderr, flush=True)
        raise SystemExit(SIGNAL_STATUS_BASE + signal.Signals[str(stop)].value) from None


def progress(items: Iterable[T], total: int, desc: str) -> Iterator[T]:
    """``items`` with progress on stderr: tqdm's bar on a terminal; elsewhere (a log file, CI, a
    scheduler) a plain line ``desc: k/total (p%), t s`` about :data:`PROGRESS_LINES` times a run
    and at least every :data:`PROGRESS_SECONDS`, with no carriage returns."""
    if sys.stderr.isatty():
        from tqdm import tqdm

        yield from tqdm(items, total=total, desc=desc)
        return
    started = last = time.perf_counter()
    every = max(1, total // PROGRESS_LINES)
    for done, item in enumerate(items, start=1):
        yield item
        now = time.perf_counter()
        if done % every == 0 or done == total or now - last >= PROGRESS_SECONDS:
            last = now
            share = f" ({done / total:.0%})" if total else ""
            print(f"{desc}: {done}/{total}{share}, {now - started:.0f} s", file=sys.stderr, flush=True)


class Stopped(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived inside :func:`stop_signals` (a KeyboardInterrupt, so it is not swallowed)."""


@contextlib.contextmanager
def stop_signals() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into :class:`Stopped` inside the block, whatever disposition the process
    inherited: a process started with SIGINT ignored (``nohup``, ``cmd &`` in a script) gets no
    KeyboardInterrupt from Python, and SIGTERM (SLURM, Kubernetes, Ray) would kill it outright,
    skipping the ``finally`` blocks and context exits that save a checkpoint or stop worker processes.
    The previous handlers are restored afterwards."""

    def handler(signum: int, frame: FrameType | None) -> None:
        raise Stopped(signal.Signals(signum).name)

    if threading.current_thread() is not threading.main_thread():
        # Signal handlers belong to the main thread; a host that runs this in a thread (a Ray Tune
        # trial) stops it its own way.
        yield
        return
    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
